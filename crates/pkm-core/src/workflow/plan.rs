//! A session on as few layouts as possible: the session's exercises split into the fewest
//! catalogue layouts (fewest reconfigurations), each running every exercise of its group, ties
//! broken by the total Σ F².

use crate::error::{Error, Result};
use crate::feasibility::Profile;
use crate::holes::catalogue::Catalogue;
use crate::holes::cover::{fewest_cover, MAX_COVER_EXERCISES};
use crate::holes::search::{
    describe_layout, feasible_layouts, Candidates, HoleLayout, HoleOptions,
};
use crate::robot::Robot;
use crate::trajectory::Trajectory;
use serde::{Deserialize, Serialize};
use std::collections::{BTreeMap, HashMap};
use std::sync::Arc;
use std::time::Instant;

/// One layout of a plan and the exercises it runs.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize, schemars::JsonSchema)]
pub struct PlanGroup {
    /// The exercises run on this layout, in the session's order.
    pub exercises: Vec<String>,
    /// Its 11 numbers.
    pub geometry: crate::robot::Geometry,
    /// Σ F² of each exercise on it (N²).
    #[serde(rename = "objective_N2")]
    pub objective_n2: BTreeMap<String, f64>,
    /// The layout: holes and named configuration.
    pub layout: HoleLayout,
}

/// A session's plan.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize, schemars::JsonSchema)]
pub struct Plan {
    /// The catalogue.
    pub catalogue: String,
    /// The session's exercises, in order.
    #[serde(default)]
    pub exercises: Vec<String>,
    /// The profile of the limits.
    pub profile: Profile,
    /// The groups, in the order of their first exercise.
    pub groups: Vec<PlanGroup>,
    /// Exercises no layout of the catalogue runs.
    pub unserved: Vec<String>,
    /// Why, per unserved exercise.
    pub reasons: BTreeMap<String, Vec<String>>,
    /// Wall-clock time (s).
    pub seconds: f64,
}

/// Plan a session of `exercises` (at most 12) on `catalogue`.
pub fn plan(
    robot: &Arc<Robot>,
    catalogue: &Catalogue,
    exercises: &[Trajectory],
    opts: &HoleOptions,
    on_exercise_done: &(dyn Fn(usize) + Sync),
) -> Result<Plan> {
    let clock = Instant::now();
    let n = exercises.len();
    if n == 0 || n > MAX_COVER_EXERCISES {
        return Err(Error::input(format!(
            "plan: between 1 and {MAX_COVER_EXERCISES} exercises, got {n}"
        )));
    }
    catalogue.validate()?;
    let cands = Candidates::of(catalogue);
    let mut index: HashMap<[usize; 7], usize> = HashMap::new();
    let mut layouts: Vec<[usize; 7]> = Vec::new();
    let mut costs: Vec<Vec<Option<f64>>> = Vec::new();
    let mut reasons = BTreeMap::new();
    let mut served = vec![false; n];
    for (e, traj) in exercises.iter().enumerate() {
        let (found, all) = feasible_layouts(
            robot,
            &cands,
            &catalogue.configurations,
            traj,
            opts,
            &|_, _| {},
        )
        .map_err(|err| err.context(traj.name()))?;
        served[e] = !all.is_empty();
        if all.is_empty() {
            reasons.insert(traj.name().to_string(), found.reasons());
        }
        for (idx, f) in all {
            let i = *index.entry(idx).or_insert_with(|| {
                layouts.push(idx);
                costs.push(vec![None; n]);
                layouts.len() - 1
            });
            costs[i][e] = Some(f);
        }
        on_exercise_done(e + 1);
    }
    // Ties between layouts of equal cost go to the lowest hole indices.
    let mut order: Vec<usize> = (0..layouts.len()).collect();
    order.sort_by_key(|&i| layouts[i]);
    let sorted_costs: Vec<Vec<Option<f64>>> = order.iter().map(|&i| costs[i].clone()).collect();
    let cover = fewest_cover(&sorted_costs, n);
    let groups = cover
        .iter()
        .map(|c| {
            let idx = layouts[order[c.item]];
            let members: Vec<usize> = (0..n).filter(|e| c.mask >> e & 1 == 1).collect();
            let objective_n2: BTreeMap<String, f64> = members
                .iter()
                .map(|&e| {
                    (
                        exercises[e].name().to_string(),
                        sorted_costs[c.item][e].unwrap_or(f64::NAN),
                    )
                })
                .collect();
            let layout = describe_layout(&cands, &catalogue.configurations, &idx, c.cost);
            PlanGroup {
                exercises: members
                    .iter()
                    .map(|&e| exercises[e].name().to_string())
                    .collect(),
                geometry: layout.geometry,
                objective_n2,
                layout,
            }
        })
        .collect();
    Ok(Plan {
        exercises: exercises.iter().map(|t| t.name().to_string()).collect(),
        catalogue: catalogue.name.clone(),
        profile: opts.limits.profile,
        groups,
        unserved: (0..n)
            .filter(|&e| !served[e])
            .map(|e| exercises[e].name().to_string())
            .collect(),
        reasons,
        seconds: clock.elapsed().as_secs_f64(),
    })
}
