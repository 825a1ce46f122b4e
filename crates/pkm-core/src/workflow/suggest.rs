//! New holes to bore: when a catalogue cannot serve an exercise, the fewest new holes from a
//! grid of candidates that make it (and every other exercise asked for) feasible, then the
//! least Σ F².
//!
//! First one new hole per exercise: for every anchor in turn, the grid's positions are added to
//! the catalogue's holes of that anchor and the search keeps the layouts that use exactly one of
//! them. The fewest new holes serving every exercise that one new hole can serve is then an
//! exact cover ([`crate::holes::cover`]): a session of several exercises may need several new holes,
//! each exercise on a layout with one of them.
//!
//! Then each exercise no single new hole serves, in turn: the holes chosen so far count as
//! bored (a later exercise may share them, or combine two of them), and the search adds 0, 1,
//! 2, then 3 ([`MAX_NEW_HOLES`]) new holes on as many anchors, every combination of anchors
//! exactly on the whole grid, until a layout passes; the layout of least Σ F² with that number
//! is kept. For one exercise the count is the fewest (every smaller count was searched
//! exhaustively); for a session it is the exact cover of the one-hole exercises, then greedy
//! for the others, in the order given.

use crate::check::MarginsAchieved;
use crate::error::{Error, Result};
use crate::feasibility::Profile;
use crate::holes::catalogue::{Catalogue, Hole, Platform, SLOTS};
use crate::holes::cover::{fewest_cover, MAX_COVER_EXERCISES};
use crate::holes::search::{
    describe_layout, feasible_layouts_bounded, search, verify, Candidates, HoleLayout, HoleOptions,
};
use crate::robot::Robot;
use crate::trajectory::Trajectory;
use serde::{Deserialize, Serialize};
use std::collections::BTreeMap;
use std::sync::Arc;
use std::time::Instant;

/// A hole to bore.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize, schemars::JsonSchema)]
pub struct NewHole {
    /// The platform to bore it in.
    pub platform: Platform,
    /// The limb whose anchor goes there (1-4).
    pub limb: usize,
    /// Radius (m); for limb 4's base hinge, the offset ds along x.
    pub radius_m: f64,
    /// Angle (deg), limbs 2 and 3.
    #[serde(skip_serializing_if = "Option::is_none", default)]
    pub angle_deg: Option<f64>,
    /// Position on its platform (mm).
    pub x_mm: f64,
    /// Position on its platform (mm).
    pub y_mm: f64,
    /// The exercises it serves.
    pub serves: Vec<String>,
}

impl NewHole {
    /// `hole` in slot `s` (an index of [`SLOTS`]), serving `serves`.
    fn at(s: usize, hole: &Hole, serves: Vec<String>) -> NewHole {
        let slot = SLOTS[s];
        let [x, y] = hole.position(slot);
        NewHole {
            platform: slot.platform(),
            limb: slot.limb(),
            radius_m: hole.radius_m,
            angle_deg: hole.angle_deg,
            x_mm: x * 1e3,
            y_mm: y * 1e3,
            serves,
        }
    }
}

/// The answer of a suggestion.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize, schemars::JsonSchema)]
pub struct Suggestion {
    /// The catalogue.
    pub catalogue: String,
    /// The grid of candidates.
    pub grid: String,
    /// The exercises asked for, in order.
    #[serde(default)]
    pub exercises: Vec<String>,
    /// The profile of the limits.
    pub profile: Profile,
    /// The fewest new holes to bore.
    pub new_holes: Vec<NewHole>,
    /// Each exercise's layout (with a new hole or on the catalogue alone), keyed by exercise.
    pub layouts: BTreeMap<String, HoleLayout>,
    /// The margins each exercise's layout keeps along it (its dense check), keyed by exercise:
    /// a layout that passes may still pass by a hair, or need large forces.
    pub margins: BTreeMap<String, MarginsAchieved>,
    /// Exercises that the catalogue serves without a new hole.
    pub served_already: Vec<String>,
    /// Exercises that no layout with up to [`MAX_NEW_HOLES`] new holes (beyond the chosen ones)
    /// serves.
    pub unserved: Vec<String>,
    /// True when the number of new holes is proven the fewest on the grid for the whole list:
    /// every exercise is served and the count equals a lower bound (the largest of the
    /// exercises' own fewest counts known exactly). A session whose exercises need several new
    /// holes each may be served with fewer than the greedy order found: then false.
    pub fewest_proven: bool,
    /// Per exercise, the searches of new holes not run because they would examine more than
    /// [`MAX_SUGGEST_LAYOUTS`] layouts (tight force caps or floors leave too many layouts that
    /// pass det Φx on a grid): its count and Σ F² are then not proven, and "unserved" means
    /// undecided.
    pub incomplete: BTreeMap<String, usize>,
    /// Candidate new holes: the grid's positions that are not bored already.
    pub candidates: usize,
    /// Wall-clock time (s).
    pub seconds: f64,
}

/// Suggest new holes for `exercises` (at most 12) on `catalogue`, from the candidates of `grid`.
pub fn suggest(
    robot: &Arc<Robot>,
    catalogue: &Catalogue,
    grid: &Catalogue,
    exercises: &[Trajectory],
    opts: &HoleOptions,
    on_step: &(dyn Fn(&str) + Sync),
) -> Result<Suggestion> {
    let clock = Instant::now();
    let n = exercises.len();
    if n == 0 || n > MAX_COVER_EXERCISES {
        return Err(Error::input(format!(
            "suggest: between 1 and {MAX_COVER_EXERCISES} exercises, got {n}"
        )));
    }
    for (i, t) in exercises.iter().enumerate() {
        if exercises[..i].iter().any(|u| u.name() == t.name()) {
            return Err(Error::input(format!(
                "suggest: exercise '{}' is given twice",
                t.name()
            )));
        }
    }
    catalogue.validate()?;
    for (s, slot) in SLOTS.iter().enumerate() {
        if grid.holes[s].is_empty() {
            return Err(Error::input(format!(
                "{}: {}: no candidate holes",
                grid.name,
                slot.key()
            )));
        }
    }
    // The feasible layouts of some candidates, best first, or `None` when the search would
    // examine more than `budget` layouts. Each search is a step.
    let bounded = |cands: &Candidates, traj: &Trajectory, budget: f64| {
        on_step(traj.name());
        crate::interrupt::check()?;
        feasible_layouts_bounded(robot, cands, &catalogue.configurations, traj, opts, budget)
            .map(|found| found.map(|(_, all)| all))
            .map_err(|err| err.context(traj.name()))
    };
    let ranked = |cands: &Candidates, traj: &Trajectory| {
        bounded(cands, traj, f64::INFINITY).map(Option::unwrap_or_default)
    };
    let mut layouts = BTreeMap::new();
    let mut served_already = Vec::new();
    // Candidate new holes: (slot, hole) → its index among `items`.
    let mut items: Vec<(usize, Hole)> = Vec::new();
    let mut item_of: std::collections::HashMap<(usize, usize), usize> = Default::default();
    let mut costs: Vec<Vec<Option<f64>>> = Vec::new();
    // Per (item, exercise): the best layout with that new hole.
    let mut best_layout: BTreeMap<(usize, usize), HoleLayout> = BTreeMap::new();
    let candidates = (0..SLOTS.len())
        .map(|s| {
            grid.holes[s]
                .iter()
                .filter(|h| catalogue.index_of(s, h).is_none())
                .count()
        })
        .sum();
    for (e, traj) in exercises.iter().enumerate() {
        on_step(traj.name());
        crate::interrupt::check()?;
        let plain = search(robot, catalogue, traj, opts, &|_, _| {})
            .map_err(|err| err.context(traj.name()))?;
        if let Some(best) = plain.best {
            served_already.push(traj.name().to_string());
            layouts.insert(traj.name().to_string(), best);
            continue;
        }
        for (s, _) in SLOTS.iter().enumerate() {
            let fresh: Vec<Hole> = grid.holes[s]
                .iter()
                .filter(|h| catalogue.index_of(s, h).is_none())
                .copied()
                .collect();
            let bored = catalogue.holes[s].len();
            let mut cands = Candidates::of(catalogue).with_new(s, &fresh);
            cands.new_holes = Some(1);
            let all = ranked(&cands, traj)?;
            // `all` is best first: the first layout with each new hole is its best.
            for (idx, f) in all {
                let hole = cands.holes[s][idx[s]];
                debug_assert!(idx[s] >= bored);
                // A slot's candidates are the same for every exercise: index them by position.
                let item = *item_of.entry((s, idx[s])).or_insert_with(|| {
                    items.push((s, hole));
                    costs.push(vec![None; n]);
                    items.len() - 1
                });
                if costs[item][e].is_none() {
                    costs[item][e] = Some(f);
                    best_layout.insert(
                        (item, e),
                        describe_layout(&cands, &catalogue.configurations, &idx, f),
                    );
                }
            }
        }
    }
    let cover = fewest_cover(&costs, n);
    let mut new_holes = Vec::new();
    // The holes the cover bores, usable by every later layout at no cost.
    let mut chosen: Vec<(usize, Hole)> = Vec::new();
    for c in &cover {
        let (s, hole) = items[c.item];
        let serves: Vec<String> = (0..n)
            .filter(|e| c.mask >> e & 1 == 1)
            .map(|e| exercises[e].name().to_string())
            .collect();
        for e in (0..n).filter(|e| c.mask >> e & 1 == 1) {
            if let Some(l) = best_layout.get(&(c.item, e)) {
                layouts.insert(exercises[e].name().to_string(), l.clone());
            }
        }
        new_holes.push(NewHole::at(s, &hole, serves));
        chosen.push((s, hole));
    }
    // A lower bound on the new holes of any answer: the largest count some exercise needs on
    // its own, as far as it is known exactly.
    let mut lower_bound = usize::from(served_already.len() < n);
    let mut incomplete = BTreeMap::new();
    // Exercises that no single new hole serves, in turn: the holes chosen so far are free, then
    // the fewest further new holes (0 to MAX_NEW_HOLES, on that many anchors, the whole grid),
    // then the least Σ F².
    for traj in exercises {
        let name = traj.name().to_string();
        if layouts.contains_key(&name) {
            continue;
        }
        // No single new hole serves it (the first stage searched them all).
        lower_bound = lower_bound.max(2);
        let alone = chosen.is_empty();
        let mut with_chosen = Candidates::of(catalogue);
        for (s, hole) in &chosen {
            with_chosen.holes[*s].push(*hole);
            with_chosen.new[*s].push(false);
        }
        let fresh: [Vec<Hole>; 7] = std::array::from_fn(|s| {
            grid.holes[s]
                .iter()
                .filter(|h| catalogue.index_of(s, h).is_none())
                .filter(|h| !chosen.iter().any(|(cs, c)| *cs == s && c == *h))
                .copied()
                .collect()
        });
        let mut answer: Option<(Vec<(usize, Hole)>, HoleLayout)> = None;
        // Searches of anchor combinations over the layout budget, not run.
        let mut skipped = 0usize;
        for k in 0..=MAX_NEW_HOLES {
            // Without chosen holes, none and one new hole were searched already.
            if k <= 1 && chosen.is_empty() {
                continue;
            }
            for slots in subsets(SLOTS.len(), k) {
                let mut cands = with_chosen.clone();
                for &s in &slots {
                    cands = cands.with_new(s, &fresh[s]);
                }
                cands.new_holes = Some(k);
                let Some(all) = bounded(&cands, traj, MAX_SUGGEST_LAYOUTS)? else {
                    skipped += 1;
                    continue;
                };
                let Some((idx, f)) = all.first().copied() else {
                    continue;
                };
                if answer.as_ref().is_some_and(|(_, l)| l.objective_n2 <= f) {
                    continue;
                }
                // The report marks the chosen holes new as well: none is bored yet.
                let mut report = cands.clone();
                for (s, flags) in report.new.iter_mut().enumerate() {
                    let bored = catalogue.holes[s].len();
                    flags.iter_mut().skip(bored).for_each(|f| *f = true);
                }
                let added = slots.iter().map(|&s| (s, cands.holes[s][idx[s]])).collect();
                answer = Some((
                    added,
                    describe_layout(&report, &catalogue.configurations, &idx, f),
                ));
            }
            if answer.is_some() {
                break;
            }
        }
        if skipped > 0 {
            incomplete.insert(traj.name().to_string(), skipped);
        }
        let Some((added, layout)) = answer else {
            continue;
        };
        if alone && skipped == 0 {
            // Searched alone: every smaller count was searched exhaustively.
            lower_bound = lower_bound.max(added.len());
        }
        // The chosen holes this layout uses serve it too.
        for (k, (s, hole)) in chosen.iter().enumerate() {
            if *hole == cands_hole(&layout, *s) {
                new_holes[k].serves.push(name.clone());
            }
        }
        for (s, hole) in added {
            new_holes.push(NewHole::at(s, &hole, vec![name.clone()]));
            chosen.push((s, hole));
        }
        layouts.insert(name, layout);
    }
    // With every hole fixed, each exercise's layout is chosen again among all of them (bored
    // and to bore): a hole chosen for a later exercise may serve an earlier one better.
    if !chosen.is_empty() {
        let mut all = Candidates::of(catalogue);
        for (s, hole) in &chosen {
            all.holes[*s].push(*hole);
            all.new[*s].push(true);
        }
        for traj in exercises {
            let name = traj.name().to_string();
            let Some(old) = layouts.get(&name) else {
                continue;
            };
            if let Some((idx, f)) = ranked(&all, traj)?.first() {
                if *f < old.objective_n2 {
                    let better = describe_layout(&all, &catalogue.configurations, idx, *f);
                    // Which chosen holes serve which exercise follows the new layout.
                    for (k, (s, hole)) in chosen.iter().enumerate() {
                        let was = cands_hole(old, *s) == *hole;
                        let is = cands_hole(&better, *s) == *hole;
                        let serves = &mut new_holes[k].serves;
                        if is && !was {
                            serves.push(name.clone());
                        } else if was && !is {
                            serves.retain(|e| *e != name);
                        }
                    }
                    if served_already.contains(&name) && better.new_holes > 0 {
                        served_already.retain(|e| *e != name);
                    }
                    layouts.insert(name, better);
                }
            }
        }
        // A hole no layout uses any more is not bored.
        new_holes.retain(|h| !h.serves.is_empty());
        // Keep each hole's exercises in the order given.
        for h in &mut new_holes {
            h.serves
                .sort_by_key(|e| exercises.iter().position(|t| t.name() == e));
        }
    }
    let unserved: Vec<String> = exercises
        .iter()
        .map(|t| t.name().to_string())
        .filter(|name| !layouts.contains_key(name))
        .collect();
    let fewest_proven =
        unserved.is_empty() && incomplete.is_empty() && new_holes.len() == lower_bound;
    let mut margins = BTreeMap::new();
    for traj in exercises {
        if let Some(l) = layouts.get(traj.name()) {
            margins.insert(
                traj.name().to_string(),
                verify(robot, l, traj, opts)?.margins,
            );
        }
    }
    Ok(Suggestion {
        exercises: exercises.iter().map(|t| t.name().to_string()).collect(),
        catalogue: catalogue.name.clone(),
        grid: grid.name.clone(),
        profile: opts.limits.profile,
        new_holes,
        layouts,
        margins,
        served_already,
        fewest_proven,
        incomplete,
        unserved,
        candidates,
        seconds: clock.elapsed().as_secs_f64(),
    })
}

/// Most layouts one search of new holes examines (those whose limbs each pass on their own):
/// some 10-60 s on 2 cores.
pub const MAX_SUGGEST_LAYOUTS: f64 = 2e9;

/// Most new holes one exercise may add to those already chosen for the others.
pub const MAX_NEW_HOLES: usize = 3;

/// The hole a layout uses in slot `s`.
fn cands_hole(layout: &HoleLayout, s: usize) -> Hole {
    let h = &layout.holes[&SLOTS[s].key()];
    Hole {
        radius_m: h.radius_m,
        angle_deg: h.angle_deg,
    }
}

/// Every k-element subset of 0..n, in lexicographic order.
fn subsets(n: usize, k: usize) -> Vec<Vec<usize>> {
    let mut out = Vec::new();
    let mut pick = Vec::with_capacity(k);
    fn go(start: usize, n: usize, k: usize, pick: &mut Vec<usize>, out: &mut Vec<Vec<usize>>) {
        if pick.len() == k {
            out.push(pick.clone());
            return;
        }
        for i in start..n {
            pick.push(i);
            go(i + 1, n, k, pick, out);
            pick.pop();
        }
    }
    go(0, n, k, &mut pick, &mut out);
    out
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn subsets_are_all_and_distinct() {
        assert_eq!(subsets(7, 0), vec![Vec::<usize>::new()]);
        assert_eq!(subsets(7, 1).len(), 7);
        assert_eq!(subsets(7, 2).len(), 21);
        let three = subsets(7, 3);
        assert_eq!(three.len(), 35);
        assert!(three.iter().all(|s| s.windows(2).all(|w| w[0] < w[1])));
        assert_eq!(subsets(3, 3), vec![vec![0, 1, 2]]);
    }
}
