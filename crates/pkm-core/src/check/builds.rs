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
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize, schemars::JsonSchema)]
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
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize, schemars::JsonSchema)]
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

/// The least constraint value a build may have for its verdict to be read from its constraint
/// values alone (normalized units): far above the rounding between the two ways of evaluating a
/// pose, so that a build within it of a limit, or past it, gets the full check.
const LEAN_VERDICT_SLACK: f64 = 1e-6;

/// The least constraint value over `points` (one per sample), with its sample and constraint
/// indices, and whether every value is a number (a NaN is never the least).
fn least_of(
    limits: &crate::feasibility::Limits,
    constraints: &[Constraint],
    points: &[PointValues<f64>],
) -> ((f64, usize, usize), bool) {
    let mut least = (f64::INFINITY, 0usize, 0usize);
    let mut defined = true;
    values_of(limits, constraints, points, |k, j, v| {
        defined &= !v.is_nan();
        if v < least.0 {
            least = (v, k, j);
        }
    });
    (least, defined)
}

/// [`least_of`] the constraints' own per-point values of `build` at every sample (none when a
/// value is not a number): no per-sample report (a dense check of a build costs several times
/// more).
fn least_value(
    build: &Model,
    samples: &Samples,
    opts: &CheckOptions,
    constraints: &[Constraint],
) -> Option<(f64, usize, usize)> {
    let points: Vec<PointValues<f64>> = samples
        .states
        .iter()
        .map(|s| point_values(build, s, &opts.load, &opts.statics, &opts.limits, false))
        .collect();
    let (least, defined) = least_of(&opts.limits, constraints, &points);
    defined.then_some(least)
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
    check_builds_with_progress(
        model,
        traj,
        samples,
        opts,
        tolerance,
        random,
        seed,
        &|_, _| {},
    )
}

/// [`check_builds`], calling `on_build(done, total)` as each build is checked (builds are
/// checked on every core, so calls may come from any thread).
#[allow(clippy::too_many_arguments)]
pub fn check_builds_with_progress(
    model: &Model,
    traj: &Trajectory,
    samples: &Samples,
    opts: &CheckOptions,
    tolerance: &Tolerance,
    random: usize,
    seed: u32,
    on_build: &(dyn Fn(usize, usize) + Sync),
) -> Result<ToleranceReport> {
    let deviations = build_deviations(model, samples, opts, tolerance, random, seed)?;
    let constraints = opts.limits.constraints();
    let nominal = model.geometry().to_array();
    let total = deviations.len();
    let done = std::sync::atomic::AtomicUsize::new(0);
    let results: Vec<Result<(bool, WorstBuild)>> = deviations
        .par_iter()
        .map(|d| {
            // Up to 100,000 builds of a long exercise take minutes: Ctrl-C (or a server's
            // cancel) ends them within one build's check.
            crate::interrupt::check()?;
            let _counted = ProgressOnDrop {
                done: &done,
                total,
                on_build,
            };
            let g = Geometry::from_array(std::array::from_fn(|i| nominal[i] + d[i]));
            let build = model.with_geometry(g)?;
            let (feasible, least) = match least_value(&build, samples, opts, &constraints) {
                // Clear of every limit: the check's verdict is certain (it reads the same
                // values), and the full report is not needed.
                Some(least) if least.0 >= LEAN_VERDICT_SLACK && least.0.is_finite() => {
                    (true, least)
                }
                // Near a limit, past it or not evaluable: the full check decides.
                _ => {
                    let (report, evals) = check(&build, traj, samples, opts)?;
                    let points: Vec<_> = evals.iter().map(|e| e.point_values()).collect();
                    (
                        report.feasible,
                        least_of(&opts.limits, &constraints, &points).0,
                    )
                }
            };
            Ok((
                feasible,
                WorstBuild {
                    deviation: *d,
                    geometry: g,
                    constraint: constraints[least.2],
                    t: samples.times[least.1],
                    value: least.0,
                    feasible,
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

/// Counts a checked build when dropped (on every path out of its check).
struct ProgressOnDrop<'a> {
    done: &'a std::sync::atomic::AtomicUsize,
    total: usize,
    on_build: &'a (dyn Fn(usize, usize) + Sync),
}

impl Drop for ProgressOnDrop<'_> {
    fn drop(&mut self) {
        let k = self.done.fetch_add(1, std::sync::atomic::Ordering::Relaxed) + 1;
        (self.on_build)(k, self.total);
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::feasibility::{Limits, Profile};
    use crate::trajectory::{builtin, dense};

    /// Brute force: every build checked in full, as before the lean verdict.
    fn full_verdicts(
        model: &Model,
        traj: &Trajectory,
        samples: &Samples,
        opts: &CheckOptions,
        deviations: &[[f64; 11]],
    ) -> (usize, f64, f64, Constraint) {
        let nominal = model.geometry().to_array();
        let mut feasible = 0;
        let mut worst = (f64::INFINITY, 0.0, Constraint::Singularity);
        for d in deviations {
            let g = Geometry::from_array(std::array::from_fn(|i| nominal[i] + d[i]));
            let (report, evals) =
                check(&model.with_geometry(g).unwrap(), traj, samples, opts).unwrap();
            feasible += usize::from(report.feasible);
            let constraints = opts.limits.constraints();
            for (k, row) in constraint_values(&evals, &opts.limits).iter().enumerate() {
                for (j, v) in row.iter().enumerate() {
                    if *v < worst.0 {
                        worst = (*v, samples.times[k], constraints[j]);
                    }
                }
            }
        }
        (feasible, worst.0, worst.1, worst.2)
    }

    #[test]
    fn the_builds_check_counts_every_build_once_up_to_its_total() {
        let model = Model::preset("cf1").unwrap();
        let opts = CheckOptions::of(&model);
        let tr1 = builtin("tr1").unwrap();
        let samples = dense(&tr1, 0.05).unwrap();
        let tol = Tolerance::new(1.0, 0.5).unwrap();
        let seen = std::sync::Mutex::new(Vec::new());
        let report =
            check_builds_with_progress(&model, &tr1, &samples, &opts, &tol, 40, 1, &|k, total| {
                seen.lock().unwrap().push((k, total))
            })
            .unwrap();
        let seen = seen.into_inner().unwrap();
        let total = report.builds_checked;
        assert!(total > 40, "{total}");
        assert!(seen.iter().all(|&(_, t)| t == total));
        let mut done: Vec<usize> = seen.iter().map(|&(k, _)| k).collect();
        done.sort_unstable();
        assert_eq!(done, (1..=total).collect::<Vec<_>>());
        assert_eq!(
            report,
            check_builds(&model, &tr1, &samples, &opts, &tol, 40, 1).unwrap()
        );
    }

    #[test]
    fn lean_verdicts_of_builds_equal_a_full_check_of_each() {
        // CF1 on Tr1 (paper profile) within ±1 mm / ±0.5°, on Tr5 under the lab profile within
        // ±3 mm / ±1.5°, and on Tr1 with limb lengths capped 0.4 mm above their peak (so that
        // some builds pass and some do not): the verdicts and the worst build must be those
        // of a full check of every build.
        let model = Model::preset("cf1").unwrap();
        let paper = CheckOptions::of(&model);
        let mut lab = paper.clone();
        lab.limits = Limits::profile_of_layout(model.robot(), model.geometry(), Profile::Lab);
        let mut knife = paper.clone();
        let tr1 = builtin("tr1").unwrap();
        let samples1 = dense(&tr1, 0.01).unwrap();
        let (_, evals) = check(&model, &tr1, &samples1, &paper).unwrap();
        for i in 0..4 {
            let peak = evals.iter().map(|e| e.lengths[i]).fold(0.0, f64::max);
            knife.limits.max_length_m[i] = peak + 0.4e-3;
        }
        let cases = [
            ("tr1", paper, 1.0, 0.5),
            ("tr5", lab, 3.0, 1.5),
            ("tr1", knife, 1.0, 0.5),
        ];
        let mut mixed = 0;
        for (name, opts, mm, deg) in cases {
            let traj = builtin(name).unwrap();
            let samples = dense(&traj, 0.01).unwrap();
            let tol = Tolerance::new(mm, deg).unwrap();
            let report = check_builds(&model, &traj, &samples, &opts, &tol, 48, 7).unwrap();
            let deviations = build_deviations(&model, &samples, &opts, &tol, 48, 7).unwrap();
            let (feasible, value, t, constraint) =
                full_verdicts(&model, &traj, &samples, &opts, &deviations);
            assert_eq!(report.builds_checked, deviations.len(), "{name}");
            assert_eq!(report.builds_feasible, feasible, "{name}");
            assert!(
                (report.worst.value - value).abs() <= 1e-12,
                "{name}: {report:?}"
            );
            assert_eq!(
                (report.worst.t, report.worst.constraint),
                (t, constraint),
                "{name}"
            );
            if feasible > 0 && feasible < deviations.len() {
                mixed += 1;
            }
        }
        // A case must mix passing and failing builds for the test to mean something.
        assert!(mixed >= 1);
    }
}
