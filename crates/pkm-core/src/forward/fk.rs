//! Forward kinematics: the pose from the actuator lengths, by Newton-Raphson, and continuation
//! along a sequence of lengths that watches for assembly-mode changes (the paper's Figure 8).

use crate::error::{Error, Result};
use crate::kinematics::Pose;
use crate::linalg::{det4, solve4};
use crate::model::Model;
use crate::singularity::ots_index;
use nalgebra::Vector4;
use serde::{Deserialize, Serialize};

/// Newton-Raphson settings.
#[derive(Debug, Clone, Copy)]
pub struct FkOptions {
    /// Largest number of Newton iterations.
    pub max_iterations: usize,
    /// Convergence when max |q(x) − q_target| falls below this (m).
    pub tolerance_m: f64,
    /// Largest step in each pose coordinate per iteration (m or rad), to keep Newton in its basin.
    pub max_step: f64,
}

impl Default for FkOptions {
    fn default() -> Self {
        FkOptions {
            max_iterations: 60,
            tolerance_m: 1e-12,
            max_step: 0.1,
        }
    }
}

/// A converged forward-kinematics solution.
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize, schemars::JsonSchema)]
pub struct FkSolution {
    /// The pose (xm, zm, θ, ψ).
    #[schemars(with = "[f64; 4]")]
    pub pose: Pose,
    /// Newton iterations used.
    pub iterations: usize,
    /// Final max |q(x) − q_target| (m).
    pub residual_m: f64,
    /// det Φx at the solution; its sign labels the assembly mode.
    pub det: f64,
}

/// An angle wrapped into (−π, π] (rad): the platform's θ and ψ are periodic, and a controller
/// that does not wrap would turn the platform a whole revolution for 2π.
pub(crate) fn wrap_angle(a: f64) -> f64 {
    let w = a.rem_euclid(std::f64::consts::TAU);
    if w > std::f64::consts::PI {
        w - std::f64::consts::TAU
    } else {
        w
    }
}

/// The pose with θ and ψ wrapped into (−π, π].
pub(crate) fn wrap_pose(x: &Pose) -> Pose {
    Pose::new(x[0], x[1], wrap_angle(x[2]), wrap_angle(x[3]))
}

/// `x` with its angles moved by whole turns to lie nearest `near`'s (the same platform pose).
fn unwrap_near(x: &Pose, near: &Pose) -> Pose {
    let shift = |a: f64, b: f64| b + wrap_angle(a - b);
    Pose::new(x[0], x[1], shift(x[2], near[2]), shift(x[3], near[3]))
}

/// Solve q(x) = `lengths` from `guess`; θ and ψ of the solution are wrapped into (−π, π], and
/// a guess angle outside ±2π is refused (degrees typed as radians?).
pub fn solve(
    model: &Model,
    lengths: &Vector4<f64>,
    guess: &Pose,
    opts: &FkOptions,
) -> Result<FkSolution> {
    for (i, l) in lengths.iter().enumerate() {
        if !l.is_finite() || *l <= 0.0 {
            return Err(Error::input(format!(
                "actuator length q{} must be a positive finite number, got {l}",
                i + 1
            )));
        }
    }
    if guess.iter().any(|v| !v.is_finite()) {
        return Err(Error::input("forward kinematics guess must be finite"));
    }
    for (i, name) in [(2, "θ"), (3, "ψ")] {
        if guess[i].abs() > std::f64::consts::TAU {
            return Err(Error::input(format!(
                "forward kinematics guess: {name} = {} rad is outside ±2π (angles are in \
                 radians; degrees typed as radians?)",
                crate::text::number(guess[i])
            )));
        }
    }
    let mut x = *guess;
    let mut k = model.kinematics(&x);
    let mut r = k.lengths - lengths;
    let mut res = r.amax();
    for it in 0..=opts.max_iterations {
        if res <= opts.tolerance_m {
            if x[1] <= 0.0 {
                return Err(Error::NoConvergence(format!(
                    "forward kinematics: the lengths are met with the platform origin below the base \
                     plane (zm = {:.4} m), which the robot cannot reach; try another guess",
                    x[1]
                )));
            }
            return Ok(FkSolution {
                pose: wrap_pose(&x),
                iterations: it,
                residual_m: res,
                det: det4(&k.jacobian),
            });
        }
        if it == opts.max_iterations {
            break;
        }
        let Some(step) = solve4(&k.jacobian, &r) else {
            return Err(Error::NoConvergence(format!(
                "forward kinematics: singular Jacobian at iteration {it} (pose {:.6}, {:.6}, {:.6}, {:.6}); \
                 try another guess",
                x[0], x[1], x[2], x[3]
            )));
        };
        let largest = step.amax();
        let mut step = if largest > opts.max_step {
            step * (opts.max_step / largest)
        } else {
            step
        };
        // Backtrack until the residual decreases, so a far guess cannot diverge.
        let mut accepted = false;
        for _ in 0..30 {
            let trial = x - step;
            let kt = model.kinematics(&trial);
            let rt = kt.lengths - lengths;
            if rt.iter().all(|v| v.is_finite()) && rt.norm() < r.norm() {
                x = trial;
                k = kt;
                r = rt;
                res = r.amax();
                accepted = true;
                break;
            }
            step *= 0.5;
        }
        if !accepted {
            break;
        }
    }
    Err(Error::NoConvergence(format!(
        "forward kinematics did not converge: residual {res:.3e} m after Newton iterations from guess \
         ({:.4}, {:.4}, {:.4}, {:.4}); the lengths may be unreachable, or try another guess",
        guess[0], guess[1], guess[2], guess[3]
    )))
}

/// True when det Φx keeps its sign (and never vanishes) along the straight segment from pose `a`
/// to pose `b`, sampled at `samples` points: then `b` lies in the same assembly mode as `a` as
/// far as the segment can tell. A sign change means a Type-II singularity separates them.
pub fn same_assembly_mode(model: &Model, a: &Pose, b: &Pose, samples: usize) -> bool {
    let det_at = |s: f64| det4(&model.kinematics(&(a + (b - a) * s)).jacobian);
    let d0 = det_at(0.0);
    let n = samples.max(2);
    (0..=n).all(|k| {
        let d = det_at(k as f64 / n as f64);
        d.is_finite() && d != 0.0 && d.signum() == d0.signum()
    })
}

/// Starting poses for the robot's working assembly mode: a level platform above limb 4's base
/// joint, then slightly tilted variants.
pub(crate) fn level_guesses(model: &Model, lengths: &Vector4<f64>) -> Vec<Pose> {
    let ds = model.geometry().strut_offset;
    let mut out = vec![Pose::new(ds, lengths[3], 0.0, 0.0)];
    for (dt, dp) in [
        (0.2, 0.0),
        (-0.2, 0.0),
        (0.0, 0.2),
        (0.0, -0.2),
        (0.2, 0.2),
        (-0.2, -0.2),
    ] {
        out.push(Pose::new(ds, lengths[3] * 0.98, dt, dp));
    }
    out
}

/// The solution in the working assembly mode: Newton from `level_guesses`, first that
/// converges. Returns the solution and the guess that reached it.
pub fn solve_working_mode(
    model: &Model,
    lengths: &Vector4<f64>,
    opts: &FkOptions,
) -> Result<(FkSolution, Pose)> {
    let mut last_err = Error::NoConvergence("forward kinematics: no start pose".into());
    for guess in level_guesses(model, lengths) {
        match solve(model, lengths, &guess, opts) {
            Ok(s) => return Ok((s, guess)),
            Err(e) => last_err = e,
        }
    }
    Err(last_err)
}

/// One step of a continuation run.
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize, schemars::JsonSchema)]
pub struct TrackedStep {
    /// The solution at this step.
    pub solution: FkSolution,
    /// True when det Φx changed sign since the previous step: the solution crossed a Type-II
    /// singularity or jumped to another assembly mode.
    pub mode_change: bool,
}

/// Where each Newton solve of a continuation starts.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Serialize, Deserialize, schemars::JsonSchema)]
#[serde(rename_all = "snake_case")]
pub enum Predictor {
    /// The previous pose, as the paper's (and the lab controller's) Newton-Raphson does.
    Previous,
    /// A linear prediction from the two previous poses, falling back to the previous pose when
    /// Newton does not converge from the prediction.
    Linear,
}

/// Where a continuation's first solve starts.
#[derive(Debug, Clone, Copy, PartialEq)]
pub enum Start {
    /// From this pose.
    Guess(Pose),
    /// In the robot's working assembly mode ([`solve_working_mode`]).
    WorkingMode,
}

/// The result of [`continuation`]: the steps solved, and where (0-based row) and why it stopped
/// early, if it did.
#[derive(Debug, Clone)]
pub struct Continuation {
    /// One step per solved row.
    pub steps: Vec<TrackedStep>,
    /// The row Newton could not solve, and its error.
    pub lost: Option<(usize, Error)>,
}

impl Continuation {
    /// The steps, or the error of the row that stopped the run (rows named 1-based).
    pub fn into_result(self) -> Result<Vec<TrackedStep>> {
        match self.lost {
            None => Ok(self.steps),
            Some((row, e)) => Err(e.context(format!("row {}", row + 1))),
        }
    }
}

/// Follow a sequence of actuator lengths with forward kinematics, each row solved from the
/// predicted pose, reporting sign changes of det Φx; stops at the first row that does not
/// converge.
pub fn continuation(
    model: &Model,
    lengths: &[Vector4<f64>],
    start: Start,
    predictor: Predictor,
    opts: &FkOptions,
) -> Continuation {
    let mut steps: Vec<TrackedStep> = Vec::with_capacity(lengths.len());
    for (i, l) in lengths.iter().enumerate() {
        let solved = match (steps.len(), start) {
            (0, Start::WorkingMode) => solve_working_mode(model, l, opts).map(|(s, _)| s),
            (0, Start::Guess(g)) => solve(model, l, &g, opts),
            (n, _) => {
                let prev = steps[n - 1].solution.pose;
                match predictor {
                    Predictor::Linear if n >= 2 => {
                        // The step between wrapped solutions, taken the short way round.
                        let before = unwrap_near(&steps[n - 2].solution.pose, &prev);
                        let guess = wrap_pose(&(2.0 * prev - before));
                        solve(model, l, &guess, opts).or_else(|_| solve(model, l, &prev, opts))
                    }
                    _ => solve(model, l, &prev, opts),
                }
            }
        };
        match solved {
            Ok(solution) => {
                let mode_change = steps
                    .last()
                    .is_some_and(|p| p.solution.det.signum() != solution.det.signum());
                steps.push(TrackedStep {
                    solution,
                    mode_change,
                });
            }
            Err(e) => {
                return Continuation {
                    steps,
                    lost: Some((i, e)),
                }
            }
        }
    }
    Continuation { steps, lost: None }
}

/// Forward kinematics of one set of lengths, with the assembly-mode facts a user needs
/// (`pkm fk --json`).
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize, schemars::JsonSchema)]
pub struct FkReport {
    /// The pose found (m, rad).
    #[schemars(with = "[f64; 4]")]
    pub pose: Pose,
    /// Newton iterations.
    pub iterations: usize,
    /// Final max |q(x) − q| (m).
    pub residual: f64,
    /// det Φx at the pose.
    pub det: f64,
    /// Smallest OTS angle there (deg).
    pub ots_min_deg: f64,
    /// The start pose of Newton.
    #[schemars(with = "[f64; 4]")]
    pub guess: Pose,
    /// False when det Φx changes sign between guess and solution: a Type-II singularity
    /// separates them.
    pub same_assembly_mode_as_guess: bool,
    /// True when the solution is the working assembly mode (the one a level start reaches);
    /// null when no level start converges.
    pub working_assembly_mode: Option<bool>,
    /// The working mode's pose, when a level start converges.
    #[schemars(with = "Option<[f64; 4]>")]
    pub working_mode_pose: Option<Pose>,
}

/// Solve `lengths` from `guess` (or in the working mode without one) and say which assembly
/// mode the solution is in.
pub fn report(
    model: &Model,
    lengths: &Vector4<f64>,
    guess: Option<Pose>,
    opts: &FkOptions,
) -> Result<FkReport> {
    let working = solve_working_mode(model, lengths, opts);
    let (sol, guess) = match guess {
        Some(g) => (solve(model, lengths, &g, opts)?, g),
        None => working.clone()?,
    };
    let working_pose = working.as_ref().ok().map(|(w, _)| w.pose);
    Ok(FkReport {
        pose: sol.pose,
        iterations: sol.iterations,
        residual: sol.residual_m,
        det: sol.det,
        ots_min_deg: ots_index(&model.kinematics(&sol.pose).jacobian).min_deg,
        guess,
        // Whole turns apart are the same pose: compare along the short way round.
        same_assembly_mode_as_guess: same_assembly_mode(
            model,
            &guess,
            &unwrap_near(&sol.pose, &guess),
            200,
        ),
        working_assembly_mode: working_pose
            .map(|w| (unwrap_near(&w, &sol.pose) - sol.pose).amax() < 1e-8),
        working_mode_pose: working_pose,
    })
}

/// Continuation along a lab joint file (`pkm fk --qinde --json`).
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize, schemars::JsonSchema)]
pub struct ContinuationReport {
    /// Rows solved.
    pub rows: usize,
    /// Times (s) of the rows where det Φx changed sign.
    pub det_sign_changes_t: Vec<f64>,
    /// Largest Newton residual (m).
    pub max_residual: f64,
    /// The poses, one per row (absent when they were written to a file).
    #[schemars(with = "Option<Vec<[f64; 4]>>")]
    pub poses: Option<Vec<Pose>>,
}

impl ContinuationReport {
    /// Summarize the steps of rows `tick_s` apart.
    pub fn new(steps: &[TrackedStep], tick_s: f64) -> Self {
        ContinuationReport {
            rows: steps.len(),
            det_sign_changes_t: steps
                .iter()
                .enumerate()
                .filter(|(_, s)| s.mode_change)
                .map(|(k, _)| k as f64 * tick_s)
                .collect(),
            max_residual: steps
                .iter()
                .map(|s| s.solution.residual_m)
                .fold(0.0, f64::max),
            poses: Some(steps.iter().map(|s| s.solution.pose).collect()),
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn newton_inverts_ik_and_continuation_follows_a_path() {
        let m = Model::preset("cf1").unwrap();
        let poses: Vec<Pose> = (0..50)
            .map(|k| Pose::new(-0.02 + 0.001 * k as f64, 0.72, 0.01 * k as f64 / 50.0, 0.0))
            .collect();
        let lengths: Vec<Vector4<f64>> = poses.iter().map(|p| m.kinematics(p).lengths).collect();
        let s = solve(&m, &lengths[10], &poses[9], &FkOptions::default()).unwrap();
        assert!((s.pose - poses[10]).amax() < 1e-10 && s.residual_m <= 1e-12);
        for predictor in [Predictor::Previous, Predictor::Linear] {
            let c = continuation(
                &m,
                &lengths,
                Start::WorkingMode,
                predictor,
                &FkOptions::default(),
            );
            let steps = c.into_result().unwrap();
            assert_eq!(steps.len(), 50);
            assert!(steps.iter().all(|s| !s.mode_change));
            for (st, p) in steps.iter().zip(&poses) {
                assert!((st.solution.pose - p).amax() < 1e-9);
            }
        }
        let r = report(&m, &lengths[0], None, &FkOptions::default()).unwrap();
        assert_eq!(r.working_assembly_mode, Some(true));
        assert!(r.same_assembly_mode_as_guess);
        let cr = ContinuationReport::new(
            &continuation(
                &m,
                &lengths,
                Start::Guess(poses[0]),
                Predictor::Linear,
                &FkOptions::default(),
            )
            .steps,
            0.01,
        );
        assert_eq!(cr.rows, 50);
        assert!(cr.det_sign_changes_t.is_empty() && cr.max_residual <= 1e-12);
    }

    #[test]
    fn unreachable_lengths_stop_the_continuation_with_the_row() {
        let m = Model::preset("cf1").unwrap();
        let good = m.kinematics(&Pose::new(0.0, 0.72, 0.0, 0.0)).lengths;
        let bad = Vector4::new(5.0, 0.1, 0.1, 5.0);
        let c = continuation(
            &m,
            &[good, bad],
            Start::WorkingMode,
            Predictor::Linear,
            &FkOptions::default(),
        );
        assert_eq!(c.steps.len(), 1);
        let e = c.into_result().unwrap_err().to_string();
        assert!(e.starts_with("row 2: "), "{e}");
    }
}
