//! Local solvers behind one small trait: SLSQP (default, exact gradients) and COBYLA
//! (derivative-free).
//!
//! Neither crate's own Ok/Err outcome is trusted: SLSQP's constraint tolerance is hard-coded to
//! zero, so it may report failure after converging or return its start. Every evaluated point is
//! tracked instead, and the best one is returned: the feasible point of lowest objective, or, if
//! none was feasible, the point of least violation.

use super::problem::{DesignProblem, ProblemValues, OBJECTIVE_SCALE};
use std::cell::RefCell;

/// A point counts as feasible when no constraint is violated by more than this (normalized
/// constraint units).
pub const FEASIBILITY_TOLERANCE: f64 = 1e-7;

/// Solvers are asked for this much slack, so that their tiny violations stay on the safe side.
const SOLVER_MARGIN: f64 = 1e-6;

/// The result of one local solve.
#[derive(Debug, Clone, PartialEq)]
pub struct LocalResult {
    /// Best design vector found.
    pub x: Vec<f64>,
    /// The problem's values there.
    pub values: ProblemValues,
    /// Whether it satisfies every constraint.
    pub feasible: bool,
    /// Problem evaluations used.
    pub evaluations: usize,
}

/// A local optimizer of a [`DesignProblem`] from a start point.
pub trait LocalSolver: Sync {
    /// The solver's name, as `--solver` spells it.
    fn name(&self) -> &'static str;
    /// Minimize the objective subject to the constraints from `x0`, within `max_evals`
    /// evaluations.
    fn minimize(&self, problem: &DesignProblem, x0: &[f64], max_evals: usize) -> LocalResult;
}

/// Which solver, by name.
pub fn solver_by_name(name: &str) -> Option<Box<dyn LocalSolver>> {
    match name.to_ascii_lowercase().as_str() {
        "slsqp" => Some(Box::new(Slsqp)),
        "cobyla" => Some(Box::new(Cobyla)),
        _ => None,
    }
}

/// Names accepted by [`solver_by_name`].
pub const SOLVER_NAMES: [&str; 2] = ["slsqp", "cobyla"];

/// Keeps the best point seen and caches the last evaluation (solvers evaluate the objective and
/// then each constraint at the same x).
struct Tracker<'a> {
    problem: &'a DesignProblem,
    last: Option<(Vec<f64>, ProblemValues, bool)>,
    best: Option<(Vec<f64>, ProblemValues, bool)>,
    evaluations: usize,
}

fn better(a: &ProblemValues, a_feasible: bool, b: &ProblemValues, b_feasible: bool) -> bool {
    match (a_feasible, b_feasible) {
        (true, false) => true,
        (false, true) => false,
        (true, true) => a.objective_n2 < b.objective_n2,
        (false, false) => a.max_violation() < b.max_violation(),
    }
}

impl<'a> Tracker<'a> {
    fn new(problem: &'a DesignProblem) -> Self {
        Tracker {
            problem,
            last: None,
            best: None,
            evaluations: 0,
        }
    }

    /// The values at x (with gradients when asked), from the cache when possible.
    fn at(&mut self, x: &[f64], gradients: bool) -> &ProblemValues {
        let cached = matches!(&self.last, Some((lx, _, lg)) if lx == x && (*lg || !gradients));
        if !cached {
            let v = if gradients {
                self.problem.values_and_gradients(x)
            } else {
                self.problem.values(x)
            };
            self.evaluations += 1;
            let feasible = v.max_violation() <= FEASIBILITY_TOLERANCE && v.forces_defined;
            let replace = match &self.best {
                None => true,
                Some((_, b, bf)) => better(&v, feasible, b, *bf),
            };
            if replace {
                self.best = Some((x.to_vec(), v.clone(), feasible));
            }
            self.last = Some((x.to_vec(), v, gradients));
        }
        &self.last.as_ref().expect("just set").1
    }

    fn finish(self) -> LocalResult {
        let (x, values, feasible) = self.best.expect("at least one evaluation");
        LocalResult {
            x,
            values,
            feasible,
            evaluations: self.evaluations,
        }
    }
}

/// SLSQP (the `slsqp` crate, a pure-Rust port of NLopt's), with exact gradients from dual
/// numbers; an SQP method of the same family as the paper's NLPQLP.
pub struct Slsqp;

impl LocalSolver for Slsqp {
    fn name(&self) -> &'static str {
        "slsqp"
    }

    fn minimize(&self, problem: &DesignProblem, x0: &[f64], max_evals: usize) -> LocalResult {
        let tracker = RefCell::new(Tracker::new(problem));
        let n = x0.len();
        let objective = |x: &[f64], grad: Option<&mut [f64]>, _: &mut ()| -> f64 {
            let mut t = tracker.borrow_mut();
            let v = t.at(x, grad.is_some());
            if let Some(g) = grad {
                for (gi, vi) in g.iter_mut().zip(&v.objective_grad) {
                    *gi = vi * OBJECTIVE_SCALE;
                }
            }
            v.objective_n2 * OBJECTIVE_SCALE
        };
        let constraints: Vec<_> = (0..problem.constraint_count())
            .map(|i| {
                let tracker = &tracker;
                move |x: &[f64], grad: Option<&mut [f64]>, _: &mut ()| -> f64 {
                    let mut t = tracker.borrow_mut();
                    let v = t.at(x, grad.is_some());
                    if let Some(g) = grad {
                        for (gi, vi) in g.iter_mut().zip(v.constraint_gradient(i)) {
                            *gi = -vi;
                        }
                    }
                    SOLVER_MARGIN - v.constraints[i]
                }
            })
            .collect();
        let tols = slsqp::StopTols {
            ftol_rel: 1e-6,
            xtol_abs: vec![1e-6; n],
            ..Default::default()
        };
        let _ = slsqp::minimize(
            objective,
            x0,
            &problem.space.bounds,
            &constraints,
            (),
            max_evals,
            Some(tols),
        );
        drop(constraints);
        tracker.into_inner().finish()
    }
}

/// COBYLA (the `cobyla` crate): derivative-free, linear approximations.
pub struct Cobyla;

impl LocalSolver for Cobyla {
    fn name(&self) -> &'static str {
        "cobyla"
    }

    fn minimize(&self, problem: &DesignProblem, x0: &[f64], max_evals: usize) -> LocalResult {
        let tracker = RefCell::new(Tracker::new(problem));
        let objective = |x: &[f64], _: &mut ()| -> f64 {
            tracker.borrow_mut().at(x, false).objective_n2 * OBJECTIVE_SCALE
        };
        let constraints: Vec<_> = (0..problem.constraint_count())
            .map(|i| {
                let tracker = &tracker;
                move |x: &[f64], _: &mut ()| -> f64 {
                    tracker.borrow_mut().at(x, false).constraints[i] - SOLVER_MARGIN
                }
            })
            .collect();
        let rho: Vec<f64> = problem
            .space
            .bounds
            .iter()
            .map(|(lo, hi)| 0.1 * (hi - lo))
            .collect();
        let tols = cobyla::StopTols {
            ftol_rel: 1e-10,
            xtol_abs: vec![1e-9; x0.len()],
            ..Default::default()
        };
        let _ = cobyla::minimize(
            objective,
            x0,
            &problem.space.bounds,
            &constraints,
            (),
            max_evals,
            cobyla::RhoBeg::Set(rho),
            Some(tols),
        );
        drop(constraints);
        tracker.into_inner().finish()
    }
}

/// A plain SLSQP constraint function (none are used by the feasibility phase).
type SlsqpConstraint = fn(&[f64], Option<&mut [f64]>, &mut ()) -> f64;

/// The feasibility phase: minimize `Σ max(0, τ − g_i)²` over the bounds (SLSQP, exact gradients)
/// so that a local solve can start from a point that satisfies every constraint.
pub fn restore_feasibility(
    problem: &DesignProblem,
    x0: &[f64],
    max_evals: usize,
) -> (Vec<f64>, usize) {
    const TARGET: f64 = 1e-4;
    let evaluations = RefCell::new(0usize);
    // Best so far, ranked by (violated at all, Σ shortfall²).
    let best: RefCell<((bool, f64), Vec<f64>)> = RefCell::new(((true, f64::INFINITY), x0.to_vec()));
    let phi = |x: &[f64], grad: Option<&mut [f64]>, _: &mut ()| -> f64 {
        *evaluations.borrow_mut() += 1;
        let v = if grad.is_some() {
            problem.values_and_gradients(x)
        } else {
            problem.values(x)
        };
        let mut total = 0.0;
        let mut g_out = vec![0.0; x.len()];
        for (i, g) in v.constraints.iter().enumerate() {
            let short = TARGET - g;
            if short > 0.0 {
                total += short * short;
                if grad.is_some() {
                    for (o, d) in g_out.iter_mut().zip(v.constraint_gradient(i)) {
                        *o -= 2.0 * short * d;
                    }
                }
            }
        }
        if let Some(g) = grad {
            g.copy_from_slice(&g_out);
        }
        let key = (v.max_violation() > FEASIBILITY_TOLERANCE, total);
        let mut b = best.borrow_mut();
        if (key.0, key.1).partial_cmp(&b.0) == Some(std::cmp::Ordering::Less) {
            *b = (key, x.to_vec());
        }
        total
    };
    let no_constraints: Vec<SlsqpConstraint> = Vec::new();
    let tols = slsqp::StopTols {
        ftol_abs: 1e-14,
        xtol_abs: vec![1e-10; x0.len()],
        ..Default::default()
    };
    let _ = slsqp::minimize(
        phi,
        x0,
        &problem.space.bounds,
        &no_constraints,
        (),
        max_evals,
        Some(tols),
    );
    let x = best.into_inner().1;
    (x, evaluations.into_inner())
}
