//! Forward kinematics: the pose from the actuator lengths, by Newton-Raphson, and continuation
//! along a sequence of lengths that watches for assembly-mode changes (the paper's Figure 8).

use super::ik::{Pose, PoseKinematics};
use crate::error::{Error, Result};
use crate::robot::Geometry;
use nalgebra::Vector4;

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
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct FkSolution {
    /// The pose (xm, zm, θ, ψ).
    pub pose: Pose,
    /// Newton iterations used.
    pub iterations: usize,
    /// Final max |q(x) − q_target| (m).
    pub residual_m: f64,
    /// det Φx at the solution; its sign labels the assembly mode.
    pub det: f64,
}

/// Solve q(x) = `lengths` from `guess`.
pub fn solve(
    geometry: &Geometry,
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
    let mut x = *guess;
    let mut k = PoseKinematics::new(geometry, &x);
    let mut r = k.lengths - lengths;
    let mut res = r.amax();
    for it in 0..=opts.max_iterations {
        if res <= opts.tolerance_m {
            return Ok(FkSolution {
                pose: x,
                iterations: it,
                residual_m: res,
                det: k.jacobian.determinant(),
            });
        }
        if it == opts.max_iterations {
            break;
        }
        let Some(step) = k.jacobian.lu().solve(&r) else {
            return Err(Error::NoConvergence(format!(
                "forward kinematics: singular Jacobian at iteration {it} (pose {:.6}, {:.6}, {:.6}, {:.6}); \
                 try another --guess",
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
            let kt = PoseKinematics::new(geometry, &trial);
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
         ({:.4}, {:.4}, {:.4}, {:.4}); the lengths may be unreachable, or try another --guess",
        guess[0], guess[1], guess[2], guess[3]
    )))
}

/// True when det Φx keeps its sign (and never vanishes) along the straight segment from pose `a`
/// to pose `b`, sampled at `samples` points: then `b` lies in the same assembly mode as `a` as
/// far as the segment can tell. A sign change means a Type-II singularity separates them.
pub fn same_assembly_mode(geometry: &Geometry, a: &Pose, b: &Pose, samples: usize) -> bool {
    let det_at = |s: f64| {
        PoseKinematics::new(geometry, &(a + (b - a) * s))
            .jacobian
            .determinant()
    };
    let d0 = det_at(0.0);
    let n = samples.max(2);
    (0..=n).all(|k| {
        let d = det_at(k as f64 / n as f64);
        d.is_finite() && d != 0.0 && d.signum() == d0.signum()
    })
}

/// Starting poses for the robot's working assembly mode: a level platform above limb 4's base
/// joint, then slightly tilted variants.
pub fn level_guesses(geometry: &Geometry, lengths: &Vector4<f64>) -> Vec<Pose> {
    let mut out = vec![Pose::new(geometry.strut_offset, lengths[3], 0.0, 0.0)];
    for (dt, dp) in [
        (0.2, 0.0),
        (-0.2, 0.0),
        (0.0, 0.2),
        (0.0, -0.2),
        (0.2, 0.2),
        (-0.2, -0.2),
    ] {
        out.push(Pose::new(geometry.strut_offset, lengths[3] * 0.98, dt, dp));
    }
    out
}

/// The solution in the working assembly mode: Newton from [`level_guesses`], first that
/// converges. Returns the solution and the guess that reached it.
pub fn solve_working_mode(
    geometry: &Geometry,
    lengths: &Vector4<f64>,
    opts: &FkOptions,
) -> Result<(FkSolution, Pose)> {
    let mut last_err = None;
    for guess in level_guesses(geometry, lengths) {
        match solve(geometry, lengths, &guess, opts) {
            Ok(s) => return Ok((s, guess)),
            Err(e) => last_err = Some(e),
        }
    }
    Err(last_err.expect("at least one guess is tried"))
}

/// One step of a continuation run.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct TrackedStep {
    /// The solution at this step.
    pub solution: FkSolution,
    /// True when det Φx changed sign since the previous step: the solution crossed a Type-II
    /// singularity or jumped to another assembly mode.
    pub mode_change: bool,
}

/// Continuation: solve each length vector warm-started from the previous solution (linearly
/// extrapolated from the two previous ones), reporting sign changes of det Φx.
pub fn track(
    geometry: &Geometry,
    lengths: &[Vector4<f64>],
    first_guess: &Pose,
    opts: &FkOptions,
) -> Result<Vec<TrackedStep>> {
    let mut out: Vec<TrackedStep> = Vec::with_capacity(lengths.len());
    for (i, l) in lengths.iter().enumerate() {
        let guess = match out.len() {
            0 => *first_guess,
            1 => out[0].solution.pose,
            n => 2.0 * out[n - 1].solution.pose - out[n - 2].solution.pose,
        };
        let solution = solve(geometry, l, &guess, opts)
            .or_else(|e| match out.last() {
                Some(prev) => solve(geometry, l, &prev.solution.pose, opts),
                None => Err(e),
            })
            .map_err(|e| Error::NoConvergence(format!("row {}: {e}", i + 1)))?;
        let mode_change = out
            .last()
            .is_some_and(|prev| prev.solution.det.signum() != solution.det.signum());
        out.push(TrackedStep {
            solution,
            mode_change,
        });
    }
    Ok(out)
}
