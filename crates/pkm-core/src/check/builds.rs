//! Tolerance to build errors: the dense check of a layout's builds within a tolerance box.
//!
//! The builds checked are the nominal layout, the box's corner that first-order sensitivities
//! (exact, from 11-number dual numbers) point at as the worst for each constraint at its least
//! slack sample, and a number of quasi-random builds (scrambled Sobol, seeded) over the box.

use super::{check, constraint_values, CheckOptions};
use crate::error::Result;
use crate::evaluation::point_values;
use crate::feasibility::{values_of, Constraint, PointValues, Tolerance};
use crate::model::Model;
use crate::robot::Geometry;
use crate::scalar::Gradient;
use crate::trajectory::{Samples, Trajectory};
use num_dual::DualSVec64;
use rayon::prelude::*;
use serde::{Deserialize, Serialize};

/// The build of least slack.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct WorstBuild {
    /// Its deviation from the nominal layout, each of the 11 numbers (m, rad).
    pub deviation: [f64; 11],
    /// The build's layout (its 11 numbers).
    pub geometry: Geometry,
    /// Its binding constraint: the one of least value.
    pub constraint: Constraint,
    /// When (s).
    pub t: f64,
    /// The constraint's value there (normalized; negative: violated).
    pub value: f64,
    /// Whether that build passes the check.
    pub feasible: bool,
}

/// The verdict over a tolerance box (`"tolerance"` in JSON).
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct ToleranceReport {
    /// Length tolerance (mm).
    pub mm: f64,
    /// Angle tolerance (deg).
    pub deg: f64,
    /// Builds checked (the nominal one included).
    pub builds_checked: usize,
    /// Builds that pass the check.
    pub builds_feasible: usize,
    /// True when every build checked passes.
    pub robust: bool,
    /// The build of least slack.
    pub worst: WorstBuild,
}

impl ToleranceReport {
    /// One line for a person.
    pub fn summary(&self) -> String {
        format!(
            "builds within ±{} mm / ±{}°: {} of {} pass{}; least slack: {} at t = {:.2} s (value {:.3e})",
            self.mm,
            self.deg,
            self.builds_feasible,
            self.builds_checked,
            if self.robust { " (robust)" } else { " (NOT robust)" },
            self.worst.constraint,
            self.worst.t,
            self.worst.value
        )
    }
}

/// The deviations of the builds to check: none (nominal), the sensitivity corners, then
/// `random` scrambled-Sobol builds seeded by `seed`.
fn build_deviations(
    model: &Model,
    samples: &Samples,
    opts: &CheckOptions,
    tolerance: &Tolerance,
    random: usize,
    seed: u32,
) -> Result<Vec<[f64; 11]>> {
    let delta = tolerance.half_widths();
    let mut out = vec![[0.0; 11]];
    let nominal = super::evaluate_samples(model, samples, opts, &|_| {})?;
    let values = constraint_values(&nominal, &opts.limits);
    let constraints = opts.limits.constraints();
    // The least-slack sample of each constraint, and the reference sample for det_ref.
    let worst_k: Vec<usize> = (0..constraints.len())
        .map(|j| {
            (0..values.len())
                .min_by(|&a, &b| values[a][j].total_cmp(&values[b][j]))
                .unwrap_or(0)
        })
        .collect();
    let ref_k = crate::feasibility::reference_index(nominal.iter().map(|e| e.det));
    let g = model.geometry().to_array();
    let gd = Geometry::from_array(std::array::from_fn(|i| {
        DualSVec64::<11>::from_re(g[i]).derivative(i)
    }));
    let md = Model::derived(model.shared_robot().clone(), gd);
    let at = |k: usize| -> PointValues<DualSVec64<11>> {
        point_values(
            &md,
            &samples.states[k],
            &opts.load,
            &opts.statics,
            &opts.limits,
            false,
        )
    };
    let reference = at(ref_k);
    for (j, c) in constraints.iter().enumerate() {
        // det_ref rides along as the first point, so the singularity value sees it.
        let pts = [reference, at(worst_k[j])];
        let mut grad = [0.0; 11];
        values_of(&opts.limits, &[*c], &pts, |k, _, v| {
            if k == 1 {
                v.gradient_into(&mut grad);
            }
        });
        let corner: [f64; 11] =
            std::array::from_fn(|i| if grad[i] > 0.0 { -delta[i] } else { delta[i] });
        if grad.iter().any(|v| *v != 0.0) && !out.contains(&corner) {
            out.push(corner);
        }
    }
    for i in 0..random {
        let index = u32::try_from(i).unwrap_or(u32::MAX);
        out.push(std::array::from_fn(|d| {
            let u = f64::from(sobol_burley::sample(index, d as u32, seed ^ 0x9e37_79b9));
            (2.0 * u - 1.0) * delta[d]
        }));
    }
    Ok(out)
}

/// Check every build of `model` within `tolerance` along `samples` (see the module docs).
pub fn check_builds(
    model: &Model,
    traj: &Trajectory,
    samples: &Samples,
    opts: &CheckOptions,
    tolerance: &Tolerance,
    random: usize,
    seed: u32,
) -> Result<ToleranceReport> {
    let deviations = build_deviations(model, samples, opts, tolerance, random, seed)?;
    let constraints = opts.limits.constraints();
    let nominal = model.geometry().to_array();
    let results: Vec<Result<(bool, WorstBuild)>> = deviations
        .par_iter()
        .map(|d| {
            // Up to 100,000 builds of a long exercise take minutes: Ctrl-C (or a server's
            // cancel) ends them within one build's check.
            crate::interrupt::check()?;
            let g = Geometry::from_array(std::array::from_fn(|i| nominal[i] + d[i]));
            let build = model.with_geometry(g)?;
            let (report, evals) = check(&build, traj, samples, opts)?;
            let values = constraint_values(&evals, &opts.limits);
            let mut least = (f64::INFINITY, 0usize, 0usize);
            for (k, row) in values.iter().enumerate() {
                for (j, v) in row.iter().enumerate() {
                    if *v < least.0 {
                        least = (*v, k, j);
                    }
                }
            }
            Ok((
                report.feasible,
                WorstBuild {
                    deviation: *d,
                    geometry: g,
                    constraint: constraints[least.2],
                    t: samples.times[least.1],
                    value: least.0,
                    feasible: report.feasible,
                },
            ))
        })
        .collect();
    let mut feasible = 0;
    let mut worst: Option<WorstBuild> = None;
    for r in results {
        let (ok, w) = r?;
        feasible += usize::from(ok);
        if worst.as_ref().is_none_or(|b| w.value < b.value) {
            worst = Some(w);
        }
    }
    let worst = worst.ok_or_else(|| crate::error::Error::input("no builds to check"))?;
    Ok(ToleranceReport {
        mm: tolerance.mm,
        deg: tolerance.deg,
        builds_checked: deviations.len(),
        builds_feasible: feasible,
        robust: feasible == deviations.len(),
        worst,
    })
}
