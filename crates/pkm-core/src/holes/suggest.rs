//! New holes to bore: when a catalogue cannot serve an exercise, the fewest new holes from a
//! grid of candidates that make it (and every other exercise asked for) feasible, then the
//! least Σ F².
//!
//! First one new hole per exercise: for every anchor in turn, the grid's positions are added to
//! the catalogue's holes of that anchor and the search keeps the layouts that use exactly one of
//! them. The fewest new holes serving every exercise that one new hole can serve is then an
//! exact cover ([`super::cover`]): a session of several exercises may need several new holes,
//! each exercise on a layout with one of them. An exercise no single new hole serves then gets
//! two, on two anchors: every pair of anchors is searched exactly on a coarser grid (every third
//! radius and angle), per exercise.

use super::catalogue::{Catalogue, Hole, Platform, SLOTS};
use super::cover::{fewest_cover, MAX_COVER_EXERCISES};
use super::search::{
    describe_layout, feasible_layouts, search, Candidates, HoleLayout, HoleOptions,
};
use crate::error::{Error, Result};
use crate::feasibility::Profile;
use crate::robot::Robot;
use crate::trajectory::Trajectory;
use serde::{Deserialize, Serialize};
use std::collections::BTreeMap;
use std::sync::Arc;
use std::time::Instant;

/// Two new holes: (slot, hole) each.
type HolePair = [(usize, Hole); 2];

/// A hole to bore.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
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
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct Suggestion {
    /// The catalogue.
    pub catalogue: String,
    /// The grid of candidates.
    pub grid: String,
    /// The profile of the limits.
    pub profile: Profile,
    /// The fewest new holes to bore.
    pub new_holes: Vec<NewHole>,
    /// Each exercise's layout (with a new hole or on the catalogue alone), keyed by exercise.
    pub layouts: BTreeMap<String, HoleLayout>,
    /// Exercises that the catalogue serves without a new hole.
    pub served_already: Vec<String>,
    /// Exercises that no layout with one or two new holes serves.
    pub unserved: Vec<String>,
    /// Candidate new holes tried (per exercise that needed one).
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
    // The feasible layouts of some candidates, best first.
    let ranked = |cands: &Candidates, traj: &Trajectory| {
        feasible_layouts(
            robot,
            cands,
            &catalogue.configurations,
            traj,
            opts,
            &|_, _| {},
        )
        .map(|(_, all)| all)
        .map_err(|err| err.context(traj.name()))
    };
    let mut layouts = BTreeMap::new();
    let mut served_already = Vec::new();
    // Candidate new holes: (slot, hole) → its index among `items`.
    let mut items: Vec<(usize, Hole)> = Vec::new();
    let mut item_of: std::collections::HashMap<(usize, usize), usize> = Default::default();
    let mut costs: Vec<Vec<Option<f64>>> = Vec::new();
    // Per (item, exercise): the best layout with that new hole.
    let mut best_layout: BTreeMap<(usize, usize), HoleLayout> = BTreeMap::new();
    let mut candidates = 0;
    for (e, traj) in exercises.iter().enumerate() {
        on_step(traj.name());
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
            candidates += fresh.len();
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
    // Exercises that no layout with one new hole serves: two new holes (two anchors) at once, on
    // a coarser grid (every third radius and angle), each exercise on its own pair.
    let mut pairs: Vec<(usize, HolePair, HoleLayout)> = Vec::new();
    let coarse: [Vec<Hole>; 7] = std::array::from_fn(|s| {
        coarser(
            &grid.holes[s]
                .iter()
                .filter(|h| catalogue.index_of(s, h).is_none())
                .copied()
                .collect::<Vec<_>>(),
        )
    });
    for (e, traj) in exercises.iter().enumerate() {
        let served = layouts.contains_key(traj.name()) || costs.iter().any(|c| c[e].is_some());
        if served {
            continue;
        }
        on_step(traj.name());
        let mut best: Option<(HolePair, HoleLayout)> = None;
        for s1 in 0..SLOTS.len() {
            for s2 in s1 + 1..SLOTS.len() {
                candidates += coarse[s1].len() + coarse[s2].len();
                let mut cands = Candidates::of(catalogue)
                    .with_new(s1, &coarse[s1])
                    .with_new(s2, &coarse[s2]);
                cands.new_holes = Some(2);
                let all = ranked(&cands, traj)?;
                if let Some((idx, f)) = all.first() {
                    if best.as_ref().is_none_or(|(_, l)| *f < l.objective_n2) {
                        let holes = [s1, s2].map(|s| (s, cands.holes[s][idx[s]]));
                        best = Some((
                            holes,
                            describe_layout(&cands, &catalogue.configurations, idx, *f),
                        ));
                    }
                }
            }
        }
        if let Some((holes, layout)) = best {
            pairs.push((e, holes, layout));
        }
    }
    let mut new_holes = Vec::new();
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
    }
    for (e, holes, layout) in pairs {
        let name = exercises[e].name().to_string();
        for (s, hole) in holes {
            new_holes.push(NewHole::at(s, &hole, vec![name.clone()]));
        }
        layouts.insert(name, layout);
    }
    let unserved = exercises
        .iter()
        .map(|t| t.name().to_string())
        .filter(|name| !layouts.contains_key(name))
        .collect();
    Ok(Suggestion {
        catalogue: catalogue.name.clone(),
        grid: grid.name.clone(),
        profile: opts.limits.profile,
        new_holes,
        layouts,
        served_already,
        unserved,
        candidates,
        seconds: clock.elapsed().as_secs_f64(),
    })
}

/// Every third radius and every third angle of a slot's candidate holes (the two-hole stage's
/// grid: its pairs of candidates grow as the square of the grid).
fn coarser(holes: &[Hole]) -> Vec<Hole> {
    let every_third = |mut v: Vec<f64>| -> Vec<f64> {
        v.sort_by(f64::total_cmp);
        v.dedup();
        v.into_iter().step_by(3).collect()
    };
    let radii = every_third(holes.iter().map(|h| h.radius_m).collect());
    let angles = every_third(holes.iter().filter_map(|h| h.angle_deg).collect());
    holes
        .iter()
        .filter(|h| radii.contains(&h.radius_m))
        .filter(|h| h.angle_deg.is_none_or(|a| angles.contains(&a)))
        .copied()
        .collect()
}
