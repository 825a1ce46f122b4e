//! Local solvers behind one small trait: SLSQP (default, exact gradients) and COBYLA
//! (derivative-free).
//!
//! Neither crate's own Ok/Err outcome is trusted: SLSQP's constraint tolerance is hard-coded to
//! zero, so it may report failure after converging or return its start. Every evaluated point is
//! tracked instead, and the best one is returned: the feasible point of lowest objective, or, if
//! none was feasible, the point of least violation.

use super::problem::{DesignProblem, ProblemValues, OBJECTIVE_SCALE};
use crate::error::{Error, Result};
use serde::{Deserialize, Serialize};
use std::cell::RefCell;

/// A point counts as feasible when no constraint is violated by more than this (normalized
/// constraint units).
pub const FEASIBILITY_TOLERANCE: f64 = 0.0;

/// Tolerances of the local solvers.
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize, schemars::JsonSchema)]
pub struct SolverSettings {
    /// Slack the solvers are asked to keep on every constraint, so that their tiny violations
    /// stay on the safe side (normalized constraint units).
    pub constraint_margin: f64,
    /// A point counts as feasible when no constraint is violated by more than this.
    pub feasibility_tolerance: f64,
    /// SLSQP: stop when the objective changes by less than this fraction.
    pub ftol_rel: f64,
    /// SLSQP: stop when every variable changes by less than this (m or rad).
    pub xtol_abs: f64,
    /// COBYLA: its relative objective tolerance.
    pub cobyla_ftol_rel: f64,
    /// COBYLA: its variable tolerance (m or rad).
    pub cobyla_xtol_abs: f64,
    /// COBYLA: the initial trust radius as a fraction of each variable's range.
    pub cobyla_rho_fraction: f64,
}

impl Default for SolverSettings {
    fn default() -> Self {
        SolverSettings {
            constraint_margin: 1e-6,
            feasibility_tolerance: FEASIBILITY_TOLERANCE,
            ftol_rel: 1e-6,
            xtol_abs: 1e-6,
            cobyla_ftol_rel: 1e-10,
            cobyla_xtol_abs: 1e-9,
            cobyla_rho_fraction: 0.1,
        }
    }
}

/// How a local solve ended.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Serialize, Deserialize, schemars::JsonSchema)]
#[serde(rename_all = "snake_case")]
pub enum SolveStatus {
    /// The solver's own stopping test was met (objective or step tolerance).
    Converged,
    /// The evaluation budget ran out first.
    EvaluationLimit,
    /// The line search (or the trust region) could not make progress: roundoff limited.
    LineSearchFailure,
    /// The model returned non-finite values at the best point (e.g. an exactly singular pose).
    NonFinite,
    /// The solver gave up for another reason.
    Failed,
}

/// The result of one local solve.
#[derive(Debug, Clone, PartialEq)]
pub struct LocalResult {
    /// Best design vector found.
    pub x: Vec<f64>,
    /// The problem's values there.
    pub values: ProblemValues,
    /// Whether it satisfies every constraint (and its values are finite).
    pub feasible: bool,
    /// Problem evaluations used.
    pub evaluations: usize,
    /// How the solve ended.
    pub status: SolveStatus,
}

/// A local optimizer of a [`DesignProblem`] from a start point.
pub trait LocalSolver: Sync {
    /// Which solver this is.
    fn kind(&self) -> SolverKind;
    /// Minimize the objective subject to the constraints from `x0`, within `max_evals`
    /// evaluations.
    fn minimize(&self, problem: &DesignProblem, x0: &[f64], max_evals: usize) -> LocalResult;
}

/// The local solvers there are.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Serialize, Deserialize, schemars::JsonSchema)]
#[serde(rename_all = "snake_case")]
pub enum SolverKind {
    /// SLSQP with exact gradients (default).
    Slsqp,
    /// COBYLA, derivative-free.
    Cobyla,
}

impl SolverKind {
    /// Every kind, by name.
    pub const ALL: [SolverKind; 2] = [SolverKind::Slsqp, SolverKind::Cobyla];

    /// The name (`slsqp`, `cobyla`).
    pub fn as_str(&self) -> &'static str {
        match self {
            SolverKind::Slsqp => "slsqp",
            SolverKind::Cobyla => "cobyla",
        }
    }

    /// The solver with these settings.
    pub fn solver(&self, settings: SolverSettings) -> Box<dyn LocalSolver> {
        match self {
            SolverKind::Slsqp => Box::new(Slsqp { settings }),
            SolverKind::Cobyla => Box::new(Cobyla { settings }),
        }
    }
}

impl std::str::FromStr for SolverKind {
    type Err = Error;
    fn from_str(s: &str) -> Result<Self> {
        SolverKind::ALL
            .into_iter()
            .find(|k| k.as_str().eq_ignore_ascii_case(s.trim()))
            .ok_or_else(|| Error::input(format!("unknown solver '{s}' (known: slsqp, cobyla)")))
    }
}

/// Names of the solvers.
pub const SOLVER_NAMES: [&str; 2] = ["slsqp", "cobyla"];

/// Keeps the best point seen and caches the last evaluation (solvers evaluate the objective and
/// then each constraint at the same x).
struct Tracker<'a> {
    problem: &'a DesignProblem,
    tolerance: f64,
    saw_non_finite: bool,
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
    fn new(problem: &'a DesignProblem, settings: &SolverSettings) -> Self {
        Tracker {
            problem,
            tolerance: settings.feasibility_tolerance,
            saw_non_finite: false,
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
            self.saw_non_finite |= !v.forces_defined;
            let feasible = v.max_violation() <= self.tolerance && v.forces_defined;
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

    /// The best point seen, and how the solve ended given the solver's own word.
    fn finish(mut self, x0: &[f64], solver_status: SolveStatus) -> LocalResult {
        if self.best.is_none() {
            self.at(x0, false);
        }
        let evaluations = self.evaluations;
        let Some((x, values, feasible)) = self.best else {
            unreachable!("x0 was just evaluated")
        };
        let status = if !values.forces_defined {
            SolveStatus::NonFinite
        } else {
            solver_status
        };
        LocalResult {
            x,
            values,
            feasible,
            evaluations,
            status,
        }
    }
}

macro_rules! status_of {
    ($crate_name:ident, $r:expr) => {
        match $r {
            Ok(($crate_name::SuccessStatus::MaxEvalReached, ..))
            | Ok(($crate_name::SuccessStatus::MaxTimeReached, ..)) => SolveStatus::EvaluationLimit,
            Ok(_) => SolveStatus::Converged,
            Err(($crate_name::FailStatus::RoundoffLimited, ..)) => SolveStatus::LineSearchFailure,
            Err(_) => SolveStatus::Failed,
        }
    };
}

/// SLSQP (the `slsqp` crate, a pure-Rust port of NLopt's), with exact gradients from dual
/// numbers; an SQP method of the same family as the paper's NLPQLP.
#[derive(Debug, Clone, Copy, Default)]
pub struct Slsqp {
    /// Tolerances.
    pub settings: SolverSettings,
}

impl LocalSolver for Slsqp {
    fn kind(&self) -> SolverKind {
        SolverKind::Slsqp
    }

    fn minimize(&self, problem: &DesignProblem, x0: &[f64], max_evals: usize) -> LocalResult {
        let margin = self.settings.constraint_margin;
        let tracker = RefCell::new(Tracker::new(problem, &self.settings));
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
                    margin - v.constraints[i]
                }
            })
            .collect();
        let tols = slsqp::StopTols {
            ftol_rel: self.settings.ftol_rel,
            xtol_abs: vec![self.settings.xtol_abs; n],
            ..Default::default()
        };
        let r = slsqp::minimize(
            objective,
            x0,
            problem.space().bounds(),
            &constraints,
            (),
            max_evals,
            Some(tols),
        );
        drop(constraints);
        tracker.into_inner().finish(x0, status_of!(slsqp, r))
    }
}

/// COBYLA (the `cobyla` crate): derivative-free, linear approximations.
#[derive(Debug, Clone, Copy, Default)]
pub struct Cobyla {
    /// Tolerances.
    pub settings: SolverSettings,
}

impl LocalSolver for Cobyla {
    fn kind(&self) -> SolverKind {
        SolverKind::Cobyla
    }

    fn minimize(&self, problem: &DesignProblem, x0: &[f64], max_evals: usize) -> LocalResult {
        let margin = self.settings.constraint_margin;
        let tracker = RefCell::new(Tracker::new(problem, &self.settings));
        let objective = |x: &[f64], _: &mut ()| -> f64 {
            tracker.borrow_mut().at(x, false).objective_n2 * OBJECTIVE_SCALE
        };
        let constraints: Vec<_> = (0..problem.constraint_count())
            .map(|i| {
                let tracker = &tracker;
                move |x: &[f64], _: &mut ()| -> f64 {
                    tracker.borrow_mut().at(x, false).constraints[i] - margin
                }
            })
            .collect();
        let rho: Vec<f64> = problem
            .space()
            .bounds()
            .iter()
            .map(|(lo, hi)| self.settings.cobyla_rho_fraction * (hi - lo))
            .collect();
        let tols = cobyla::StopTols {
            ftol_rel: self.settings.cobyla_ftol_rel,
            xtol_abs: vec![self.settings.cobyla_xtol_abs; x0.len()],
            ..Default::default()
        };
        let r = cobyla::minimize(
            objective,
            x0,
            problem.space().bounds(),
            &constraints,
            (),
            max_evals,
            cobyla::RhoBeg::Set(rho),
            Some(tols),
        );
        drop(constraints);
        tracker.into_inner().finish(x0, status_of!(cobyla, r))
    }
}

/// A plain SLSQP constraint function (none are used by the feasibility phase).
type SlsqpConstraint = fn(&[f64], Option<&mut [f64]>, &mut ()) -> f64;

/// The feasibility phase: minimize `Σ max(0, τ − g_i)²` over the bounds (SLSQP, exact gradients)
/// so that a local solve can start from a point that satisfies every constraint.
pub(crate) fn restore_feasibility(
    problem: &DesignProblem,
    x0: &[f64],
    max_evals: usize,
    settings: &SolverSettings,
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
        let key = (v.max_violation() > settings.feasibility_tolerance, total);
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
        problem.space().bounds(),
        &no_constraints,
        (),
        max_evals,
        Some(tols),
    );
    let x = best.into_inner().1;
    (x, evaluations.into_inner())
}
