//! The whole optimizer: feasibility phase, seeded multistart in parallel, and dense verification
//! that adds the worst violating samples to the constraint set and solves again.

use super::problem::DesignProblem;
use super::solver::{
    restore_feasibility, LocalResult, LocalSolver, SolveStatus, SolverKind, SolverSettings,
};
use super::space::DesignSpace;
use crate::acceptance::{build_reason, certificate_reason, Acceptance, Reason, Stage};
use crate::certify::{certify, Certificate, CertifyOptions};
use crate::check::{
    check, check_builds, CheckOptions, CheckReport, MarginsAchieved, ToleranceReport,
};
use crate::error::{Error, Result};
use crate::feasibility::{Constraint, Limits, Tolerance};
use crate::model::Model;
use crate::robot::{Geometry, NamedDesign, Robot};
use crate::statics::{ExternalLoad, StaticsOptions};
use crate::trajectory::{dense, via_points, Samples, Trajectory, DENSE_STEP_S};
use rayon::prelude::*;
use serde::{Deserialize, Serialize};
use std::sync::Arc;
use std::time::Instant;

/// Most starts an optimization may be asked for (about 15 minutes on 2 cores).
pub const MAX_STARTS: usize = 100_000;

/// Most via points (each costs a constraint block in every local solve).
pub const MAX_VIA_POINTS: usize = 10_000;

/// Settings of one optimization.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct OptimizeOptions {
    /// Number of via points p (the paper's 11).
    pub via: usize,
    /// Number of starts: the start layout plus quasi-random (Sobol) points over the bounds.
    pub starts: usize,
    /// Seed of the Sobol scramble.
    pub seed: u32,
    /// The paper's set-up: one start (the start layout), no feasibility phase, via-point
    /// constraints only (the dense verdict is still reported).
    pub paper: bool,
    /// Evaluations allowed per local solve.
    pub max_evals: usize,
    /// Evaluations of the screening solve every start gets; only the best
    /// [`OptimizeOptions::polish`] screened points are then solved to convergence. 0 solves every
    /// start to convergence.
    pub screen_evals: usize,
    /// How many screened starts are solved to convergence (the best of distinct basins).
    pub polish: usize,
    /// Screened points closer than this (max over the variables, as a fraction of each
    /// variable's range) to one already chosen for polishing share its basin and are skipped.
    #[serde(default = "default_cluster_radius")]
    pub cluster_radius: f64,
    /// How many of the best distinct polished answers are solved once more with tight
    /// tolerances.
    #[serde(default = "default_refine")]
    pub refine: usize,
    /// Basin hops from the best answer (perturbed copies solved to convergence).
    #[serde(default = "default_hops")]
    pub hops: usize,
    /// Largest hop, as a fraction of each variable's range.
    #[serde(default = "default_hop_radius")]
    pub hop_radius: f64,
    /// Hops solved in parallel before the centre moves.
    #[serde(default = "default_hop_batch")]
    pub hop_batch: usize,
    /// Dense verification step (s).
    pub dense_dt: f64,
    /// Rounds of dense verification (each adds violating samples and solves again).
    pub max_dense_rounds: usize,
    /// The limits to respect; `None`: the robot's own (strokes as built, active joint limits).
    pub limits: Option<Limits>,
    /// External load (default the paper's F = (45, 0, −45) N).
    pub load: ExternalLoad,
    /// Payload and friction.
    pub statics: StaticsOptions,
    /// The start layout (the paper's: CF0).
    pub start: Geometry,
    /// The local solver.
    pub solver: SolverKind,
    /// Its tolerances.
    pub solver_settings: SolverSettings,
    /// A build tolerance the layout must be robust to (every build in the box keeps the limits
    /// along the exercise); none: the nominal layout only.
    #[serde(default)]
    pub tolerance: Option<Tolerance>,
    /// Accept the answer only with an interval certificate ([`crate::certify`]) of the
    /// limits over every instant (and every build within the tolerance, if any).
    #[serde(default)]
    pub certify: bool,
    /// Quasi-random builds checked beyond the nominal one and the sensitivity corners.
    #[serde(default = "default_robust_builds")]
    pub robust_builds: usize,
    /// Safety factor on the first-order slack a build error needs (curvature).
    #[serde(default = "default_robust_kappa")]
    pub robust_kappa: f64,
    /// Rounds of robust re-solves (each adds the failing builds' worst samples).
    #[serde(default = "default_robust_rounds")]
    pub max_robust_rounds: usize,
    /// Alternatives reported, at most.
    #[serde(default = "default_alternatives")]
    pub alternatives: usize,
    /// How far above the best objective an alternative may be (%).
    #[serde(default = "default_alternative_percent")]
    pub alternative_percent: f64,
    /// How far apart from the best and from one another alternatives must be: a length by more
    /// than `[0]` mm or an angle by more than `[1]` deg.
    #[serde(default = "default_alternative_apart")]
    pub alternative_apart: [f64; 2],
}

fn default_alternatives() -> usize {
    5
}

fn default_alternative_percent() -> f64 {
    2.0
}

fn default_alternative_apart() -> [f64; 2] {
    [10.0, 5.0]
}

fn default_cluster_radius() -> f64 {
    0.05
}

fn default_refine() -> usize {
    3
}

fn default_hops() -> usize {
    24
}

fn default_hop_radius() -> f64 {
    0.1
}

fn default_hop_batch() -> usize {
    8
}

fn default_robust_builds() -> usize {
    256
}

fn default_robust_kappa() -> f64 {
    1.5
}

fn default_robust_rounds() -> usize {
    4
}

impl Default for OptimizeOptions {
    fn default() -> Self {
        OptimizeOptions {
            via: 11,
            starts: 160,
            seed: 1,
            paper: false,
            max_evals: 400,
            screen_evals: 80,
            polish: 16,
            cluster_radius: default_cluster_radius(),
            refine: default_refine(),
            hops: default_hops(),
            hop_radius: default_hop_radius(),
            hop_batch: default_hop_batch(),
            dense_dt: DENSE_STEP_S,
            max_dense_rounds: 8,
            limits: None,
            load: ExternalLoad::paper(),
            statics: StaticsOptions::default(),
            start: Geometry::preset("cf0").unwrap_or_else(|_| unreachable!("cf0 is built in")),
            solver: SolverKind::Slsqp,
            solver_settings: SolverSettings::default(),
            tolerance: None,
            certify: false,
            robust_builds: default_robust_builds(),
            robust_kappa: default_robust_kappa(),
            max_robust_rounds: default_robust_rounds(),
            alternatives: default_alternatives(),
            alternative_percent: default_alternative_percent(),
            alternative_apart: default_alternative_apart(),
        }
    }
}

/// A violated constraint of the best attempt.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(into = "ViolationJson", from = "ViolationJson")]
pub struct Violation {
    /// Time of the constraint point (s).
    pub t: f64,
    /// What is violated.
    pub constraint: Constraint,
    /// The constraint's value (negative: violated), in its normalized units.
    pub value: f64,
}

/// JSON shape of a violation: `constraint` is the description people read, `constraint_kind`
/// the typed kind programs read.
#[derive(Serialize, Deserialize)]
struct ViolationJson {
    t: f64,
    constraint: String,
    constraint_kind: Constraint,
    value: f64,
}

impl From<Violation> for ViolationJson {
    fn from(v: Violation) -> Self {
        ViolationJson {
            t: v.t,
            constraint: v.constraint.describe(),
            constraint_kind: v.constraint,
            value: v.value,
        }
    }
}

impl From<ViolationJson> for Violation {
    fn from(v: ViolationJson) -> Self {
        Violation {
            t: v.t,
            constraint: v.constraint_kind,
            value: v.value,
        }
    }
}

/// How sure an answer is.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct Confidence {
    /// Local solves run to convergence that ended feasible.
    pub local_answers: usize,
    /// Distinct ones among them (apart by more than 1 % of a variable's range).
    pub distinct_optima: usize,
    /// How many of them reached the best objective (within 0.1 %).
    pub reached_best: usize,
    /// Variables of the answer at a bound, e.g. `R at its upper bound 0.5`.
    pub active_bounds: Vec<String>,
}

/// A distinct layout near the best.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct Alternative {
    /// The layout (its 11 numbers).
    pub geometry: Geometry,
    /// Its design vector.
    pub x: Vec<f64>,
    /// Its objective (N²).
    #[serde(rename = "objective_N2")]
    pub objective_n2: f64,
    /// How far above the best objective (%).
    pub above_best_percent: f64,
    /// Its largest difference from the best layout: lengths (mm) and angles (deg).
    pub differs_by: [f64; 2],
    /// The margins it keeps on the dense grid.
    pub margins: MarginsAchieved,
}

impl Alternative {
    /// One line for a person, with the layout as `--geometry-values`.
    pub fn summary(&self) -> String {
        let g: Vec<String> = self
            .geometry
            .to_array()
            .iter()
            .map(|v| format!("{v:.6}"))
            .collect();
        format!(
            "Σ F² = {:.4e} N² (+{:.2} %), differs by up to {:.0} mm / {:.0}°; {}; --geometry-values {}",
            self.objective_n2,
            self.above_best_percent,
            self.differs_by[0],
            self.differs_by[1],
            self.margins.summary(),
            g.join(",")
        )
    }
}

/// Answers over several seeds.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct SeedSpread {
    /// The seeds run.
    pub seeds: Vec<u32>,
    /// The objective each reached (N²; infinite where none was usable).
    #[serde(rename = "objectives_N2")]
    pub objectives_n2: Vec<f64>,
    /// (largest − smallest) / smallest over the usable ones (%).
    pub spread_percent: f64,
}

fn confidence_of(
    space: &DesignSpace,
    answers: &[Tracked],
    best: &[f64],
    best_obj: f64,
) -> Confidence {
    let feasible: Vec<&LocalResult> = answers
        .iter()
        .map(|r| &r.1)
        .filter(|r| r.feasible)
        .collect();
    let mut distinct: Vec<&[f64]> = Vec::new();
    for r in &feasible {
        if distinct
            .iter()
            .all(|d| distance_in_box(space, d, &r.x) > 0.01)
        {
            distinct.push(&r.x);
        }
    }
    let reached_best = feasible
        .iter()
        .filter(|r| r.values.objective_n2 <= best_obj * 1.001)
        .count();
    let active_bounds = space
        .names()
        .iter()
        .zip(best)
        .zip(space.bounds())
        .filter_map(|((name, v), (lo, hi))| {
            let tol = 1e-6 * (hi - lo).max(1e-9);
            if (v - lo).abs() <= tol {
                Some(format!("{name} at its lower bound {lo}"))
            } else if (hi - v).abs() <= tol {
                Some(format!("{name} at its upper bound {hi}"))
            } else {
                None
            }
        })
        .collect();
    Confidence {
        local_answers: feasible.len(),
        distinct_optima: distinct.len(),
        reached_best,
        active_bounds,
    }
}

/// Lengths (mm) and angles (deg) of the largest difference between two layouts.
fn differs_by(a: &Geometry, b: &Geometry) -> [f64; 2] {
    let (a, b) = (a.to_array(), b.to_array());
    let mut out = [0.0f64; 2];
    for i in 0..11 {
        let d = (a[i] - b[i]).abs();
        if matches!(i, 4 | 5 | 9 | 10) {
            out[1] = out[1].max(d.to_degrees());
        } else {
            out[0] = out[0].max(d * 1e3);
        }
    }
    out
}

/// Up to `opts.alternatives` layouts within `opts.alternative_percent` of the best, each apart
/// from the best and from one another by more than `opts.alternative_apart` (mm, deg), each
/// passing the dense check.
fn alternatives_of(
    problem: &DesignProblem,
    answers: &[Tracked],
    best: &[f64],
    best_obj: f64,
    opts: &OptimizeOptions,
    dense_check: &dyn Fn(&[f64]) -> Result<CheckReport>,
) -> Result<Vec<Alternative>> {
    let space = problem.space();
    let best_g = space.geometry(best)?;
    let apart = |a: &Geometry, b: &Geometry| {
        let d = differs_by(a, b);
        d[0] > opts.alternative_apart[0] || d[1] > opts.alternative_apart[1]
    };
    let mut order: Vec<&LocalResult> = answers
        .iter()
        .map(|r| &r.1)
        .filter(|r| {
            r.feasible
                && r.values.objective_n2 <= best_obj * (1.0 + opts.alternative_percent / 100.0)
        })
        .collect();
    order.sort_by(|a, b| a.values.objective_n2.total_cmp(&b.values.objective_n2));
    let mut out: Vec<Alternative> = Vec::new();
    for r in order {
        if out.len() == opts.alternatives {
            break;
        }
        let g = space.geometry(&r.x)?;
        if !apart(&g, &best_g) || out.iter().any(|a| !apart(&g, &a.geometry)) {
            continue;
        }
        let report = dense_check(&r.x)?;
        if !report.feasible {
            continue;
        }
        out.push(Alternative {
            geometry: g,
            x: r.x.clone(),
            objective_n2: r.values.objective_n2,
            above_best_percent: 100.0 * (r.values.objective_n2 / best_obj - 1.0),
            differs_by: differs_by(&g, &best_g),
            margins: report.margins,
        });
    }
    Ok(out)
}

/// The outcome of [`optimize`].
#[derive(Debug, Clone, Serialize, Deserialize, PartialEq)]
pub struct OptimizeOutcome {
    /// The exercise's name.
    pub exercise: String,
    /// Feasible at the via points (the paper's criterion).
    pub feasible: bool,
    /// Feasible on the dense grid too (`pkm check`'s verdict).
    pub dense_feasible: bool,
    /// Objective Σ F² over the via points (N²).
    #[serde(rename = "objective_N2")]
    pub objective_n2: f64,
    /// The free design vector (m, rad), in the order of `variables`.
    pub x: Vec<f64>,
    /// Names of the free variables.
    pub variables: Vec<String>,
    /// The design space searched.
    pub space: DesignSpace,
    /// The layout (serialized as its 11 numbers, m and rad).
    pub geometry: Geometry,
    /// The layout as the paper's 7 variables, when it is in that family.
    pub design: Option<NamedDesign>,
    /// Starts tried.
    pub starts: usize,
    /// Index of the start that gave the answer (0 = the start layout).
    pub start_index: usize,
    /// Problem evaluations, all starts and rounds.
    pub evaluations: usize,
    /// Wall-clock time (s).
    pub seconds: f64,
    /// How the local solve of the answer ended.
    pub status: SolveStatus,
    /// Dense verification rounds run.
    pub dense_rounds: usize,
    /// Dense samples added to the constraint set (s).
    pub added_times: Vec<f64>,
    /// Violated constraints of the returned design (empty when feasible at the via points and
    /// the added points).
    pub violations: Vec<Violation>,
    /// The dense check of the returned design.
    pub check: CheckReport,
    /// The margins the design keeps (as in `check`).
    pub margins: MarginsAchieved,
    /// Its builds within the tolerance, when one was asked for.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub tolerance: Option<ToleranceReport>,
    /// The interval certificate of the answer, when one was asked for
    /// ([`OptimizeOptions::certify`]).
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub certificate: Option<Certificate>,
    /// How sure the answer is: the local answers behind it.
    pub confidence: Confidence,
    /// Distinct layouts within a few percent of the best, each dense-feasible.
    pub alternatives: Vec<Alternative>,
    /// The spread over seeds, when several were run.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub seeds: Option<SeedSpread>,
    /// The solver used.
    pub solver: SolverKind,
    /// The paper's set-up (one start, via-point constraints only): its nominal test is the via
    /// points alone.
    #[serde(default)]
    pub paper: bool,
    /// The acceptance gate's verdict ([`OptimizeOutcome::acceptance`]): what the exit code says.
    #[serde(default)]
    pub usable: bool,
    /// Why the answer is not usable (none when it is).
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub reason: Option<Reason>,
}

impl OptimizeOutcome {
    /// The tests the answer went through: via points and dense grid (the via points alone in
    /// the paper's set-up), the builds within the tolerance, the certificate.
    pub fn acceptance(&self) -> Acceptance {
        Acceptance {
            nominal: Some(self.feasible && (self.paper || self.dense_feasible)),
            builds: self.tolerance.as_ref().map(|t| t.robust),
            certified: self.certificate.as_ref().map(|c| c.certified),
        }
    }

    /// Feasible at the via points and on the dense grid, robust to the tolerance and certified
    /// when those were asked for: a layout that can be used ([`Acceptance::usable`]).
    pub fn usable(&self) -> bool {
        self.acceptance().usable()
    }

    /// Record the gate's verdict and its reason in the outcome (`usable`, `reason`).
    fn judge(mut self) -> OptimizeOutcome {
        self.usable = self.usable();
        self.reason = self.failure();
        self
    }

    /// Why the answer is not usable, structured: the first failing test's binding constraint.
    pub fn failure(&self) -> Option<Reason> {
        match self.acceptance().failed_stage()? {
            Stage::Nominal => {
                if let Some(v) = self.violations.first() {
                    return Some(Reason {
                        kind: Stage::Nominal,
                        constraint: v.constraint.describe(),
                        limb: v.constraint.limb(),
                        t: Some(v.t),
                        build: None,
                        text: format!("{} at t = {:.2} s", v.constraint, v.t),
                    });
                }
                let c = self.check.violated.first();
                Some(Reason {
                    kind: Stage::Nominal,
                    constraint: c.map(|c| c.describe()).unwrap_or_default(),
                    limb: c.and_then(|c| c.limb()),
                    t: None,
                    build: None,
                    text: match c {
                        Some(c) => format!("{c} on the dense grid"),
                        None => "infeasible on the dense grid".into(),
                    },
                })
            }
            Stage::Build => self.tolerance.as_ref().map(build_reason),
            Stage::Certificate => self.certificate.as_ref().map(certificate_reason),
        }
    }

    /// What stands in the way, for a person: the binding constraint (kind, limb, time) of the
    /// best attempt, or of its worst build; `None` when usable.
    pub fn binding(&self) -> Option<String> {
        self.failure().map(|r| r.text)
    }
}

fn start_points(space: &DesignSpace, opts: &OptimizeOptions) -> Result<Vec<Vec<f64>>> {
    let mut first = space.project(&opts.start)?;
    space.clamp(&mut first);
    let mut out = vec![first];
    if opts.paper {
        return Ok(out);
    }
    let d = space.dim() as u32;
    for i in 0..opts.starts.saturating_sub(1) {
        let index = u32::try_from(i)
            .map_err(|_| Error::input(format!("starts: {} is too many", opts.starts)))?;
        let u: Vec<f64> = (0..d)
            .map(|j| f64::from(sobol_burley::sample(index, j, opts.seed)))
            .collect();
        out.push(space.from_unit(&u));
    }
    Ok(out)
}

fn solve_from(
    problem: &DesignProblem,
    solver: &dyn LocalSolver,
    x0: &[f64],
    opts: &OptimizeOptions,
    max_evals: usize,
) -> LocalResult {
    let mut evaluations = 0;
    let mut start = x0.to_vec();
    let tol = opts.solver_settings.feasibility_tolerance;
    if !opts.paper && problem.values(x0).max_violation() > tol {
        let (x, n) = restore_feasibility(
            problem,
            x0,
            opts.max_evals.min(4 * max_evals),
            &opts.solver_settings,
        );
        start = x;
        evaluations += n;
    }
    let mut r = solver.minimize(problem, &start, max_evals);
    r.evaluations += evaluations;
    r
}

/// A local result and the index of the start it came from.
type Tracked = (usize, LocalResult);

/// Indices of `results`, best first (feasible before infeasible, then objective or violation;
/// ties keep the start order, so the ranking is reproducible).
fn ranking(results: &[Tracked]) -> Vec<usize> {
    let mut order: Vec<usize> = (0..results.len()).collect();
    order.sort_by(|&a, &b| {
        let (ra, rb) = (&results[a].1, &results[b].1);
        rb.feasible.cmp(&ra.feasible).then(if ra.feasible {
            ra.values.objective_n2.total_cmp(&rb.values.objective_n2)
        } else {
            ra.values
                .max_violation()
                .total_cmp(&rb.values.max_violation())
        })
    });
    order
}

/// Local solves from `starts`: every start screened with a short budget, the best few then
/// continued to convergence (or, with `screen_evals = 0`, all solved to convergence).
fn multistart(
    problem: &DesignProblem,
    solver: &dyn LocalSolver,
    starts: &[Vec<f64>],
    opts: &OptimizeOptions,
    on_start_done: &(dyn Fn() + Sync),
) -> (Vec<Tracked>, usize, Vec<usize>) {
    let screening = opts.screen_evals > 0 && starts.len() > opts.polish;
    let budget = if screening {
        opts.screen_evals
    } else {
        opts.max_evals
    };
    let screened: Vec<Tracked> = starts
        .par_iter()
        .enumerate()
        .map(|(i, x0)| {
            let r = solve_from(problem, solver, x0, opts, budget);
            on_start_done();
            (i, r)
        })
        .collect();
    let mut evaluations: usize = screened.iter().map(|r| r.1.evaluations).sum();
    if !screening {
        let all = (0..screened.len()).collect();
        let mut results = screened;
        evaluations += refine(problem, &mut results, opts);
        return (results, evaluations, all);
    }
    // Polish the best feasible screened points; when none is feasible, only a few of the least
    // violating ones (for an honest best attempt), since SLSQP spends its whole budget there.
    let any_feasible = screened.iter().any(|r| r.1.feasible);
    let count = if any_feasible {
        opts.polish
    } else {
        opts.polish.min(3)
    };
    // One start per basin: a screened point close to one already chosen (in the unit box of
    // the bounds) is left out, so the polishing budget goes to distinct basins.
    let mut chosen: Vec<usize> = Vec::with_capacity(count);
    for i in ranking(&screened) {
        if chosen.len() == count {
            break;
        }
        if !screened[i].1.feasible && any_feasible {
            continue;
        }
        let near = chosen.iter().any(|&j| {
            distance_in_box(problem.space(), &screened[i].1.x, &screened[j].1.x)
                < opts.cluster_radius
        });
        if !near {
            chosen.push(i);
        }
    }
    let polished: Vec<LocalResult> = chosen
        .par_iter()
        .map(|&i| solver.minimize(problem, &screened[i].1.x, opts.max_evals))
        .collect();
    evaluations += polished.iter().map(|r| r.evaluations).sum::<usize>();
    // Each polished result replaces its screened start, keeping the start indices.
    let mut results = screened;
    for (k, &i) in chosen.iter().enumerate() {
        results[i].1 = polished[k].clone();
    }
    evaluations += refine(problem, &mut results, opts);
    evaluations += basin_hops(problem, solver, &mut results, &mut chosen, opts);
    (results, evaluations, chosen)
}

/// Monotone basin hopping from the best answer: batches of perturbed copies (scrambled Sobol
/// steps of up to `hop_radius` of each variable's range, seeded) are solved to convergence in
/// parallel, and the best improvement becomes the next centre. Returns the evaluations spent;
/// every hop's answer joins `results` (and `polished`).
fn basin_hops(
    problem: &DesignProblem,
    solver: &dyn LocalSolver,
    results: &mut Vec<Tracked>,
    polished: &mut Vec<usize>,
    opts: &OptimizeOptions,
) -> usize {
    let Some(&first) = ranking(results).first() else {
        return 0;
    };
    if opts.hops == 0 || !results[first].1.feasible {
        return 0;
    }
    let space = problem.space();
    let (origin, mut centre) = (results[first].0, results[first].1.clone());
    let mut spent = 0;
    let batch = opts.hop_batch.max(1);
    let mut done = 0;
    while done < opts.hops {
        let n = batch.min(opts.hops - done);
        let candidates: Vec<Vec<f64>> = (0..n)
            .map(|k| {
                let index = u32::try_from(done + k).unwrap_or(u32::MAX);
                let mut x: Vec<f64> = centre
                    .x
                    .iter()
                    .zip(space.bounds())
                    .enumerate()
                    .map(|(d, (v, (lo, hi)))| {
                        let u = f64::from(sobol_burley::sample(
                            index,
                            d as u32,
                            opts.seed.wrapping_mul(0x9e37_79b9) ^ 0x5bd1_e995,
                        ));
                        v + (2.0 * u - 1.0) * opts.hop_radius * (hi - lo)
                    })
                    .collect();
                space.clamp(&mut x);
                x
            })
            .collect();
        let solved: Vec<LocalResult> = candidates
            .par_iter()
            .map(|x0| solve_from(problem, solver, x0, opts, opts.max_evals))
            .collect();
        done += n;
        for r in solved {
            spent += r.evaluations;
            if r.feasible && r.values.objective_n2 < centre.values.objective_n2 {
                centre = r.clone();
            }
            results.push((origin, r));
            polished.push(results.len() - 1);
        }
    }
    spent
}

/// Solve `problem` (changed since `results` were found) again from the `count` best results,
/// each keeping the index of the start it came from.
fn resolve_from_best(
    problem: &DesignProblem,
    solver: &dyn LocalSolver,
    results: &[Tracked],
    opts: &OptimizeOptions,
    count: usize,
) -> Vec<Tracked> {
    let seeds: Vec<(usize, Vec<f64>)> = ranking(results)
        .iter()
        .take(count)
        .map(|&i| (results[i].0, results[i].1.x.clone()))
        .collect();
    seeds
        .par_iter()
        .map(|(origin, x0)| {
            (
                *origin,
                solve_from(problem, solver, x0, opts, opts.max_evals),
            )
        })
        .collect()
}

/// Solve the best few distinct feasible answers once more with tight tolerances (the landscape
/// is flat along some directions, where the default tolerances stop early); returns the
/// evaluations spent.
fn refine(problem: &DesignProblem, results: &mut [Tracked], opts: &OptimizeOptions) -> usize {
    if opts.refine == 0 {
        return 0;
    }
    let tight = SolverSettings {
        ftol_rel: 1e-12,
        xtol_abs: 1e-10,
        ..opts.solver_settings
    };
    let solver = opts.solver.solver(tight);
    let mut picked: Vec<usize> = Vec::new();
    for i in ranking(results) {
        if picked.len() == opts.refine || !results[i].1.feasible {
            break;
        }
        let far = picked
            .iter()
            .all(|&j| distance_in_box(problem.space(), &results[i].1.x, &results[j].1.x) > 1e-3);
        if far {
            picked.push(i);
        }
    }
    let refined: Vec<LocalResult> = picked
        .par_iter()
        .map(|&i| solver.minimize(problem, &results[i].1.x, 2 * opts.max_evals))
        .collect();
    let spent = refined.iter().map(|r| r.evaluations).sum();
    for (k, &i) in picked.iter().enumerate() {
        let r = &refined[k];
        if r.feasible && r.values.objective_n2 <= results[i].1.values.objective_n2 {
            results[i].1 = r.clone();
        }
    }
    spent
}

/// The largest difference of two design vectors, each variable as a fraction of its range.
fn distance_in_box(space: &DesignSpace, a: &[f64], b: &[f64]) -> f64 {
    a.iter()
        .zip(b)
        .zip(space.bounds())
        .map(|((x, y), (lo, hi))| {
            if hi > lo {
                (x - y).abs() / (hi - lo)
            } else {
                0.0
            }
        })
        .fold(0.0, f64::max)
}

/// The dense samples that violate the constraints worst: one per violated constraint, on the
/// given design.
fn worst_dense_samples(problem: &DesignProblem, x: &[f64], dense_samples: &Samples) -> Vec<usize> {
    // The singularity constraint needs det_ref over every point: evaluate the dense samples
    // appended to the current points and read their block.
    let probe = problem.with_points(&dense_samples.times, &dense_samples.states);
    let v = probe.values(x);
    let per = problem.constraints_per_point();
    let offset = problem.points().len();
    let mut picks = Vec::new();
    for j in 0..per {
        let mut worst: Option<(usize, f64)> = None;
        for k in 0..probe.points().len() - offset {
            let g = v.constraints[(offset + k) * per + j];
            if g < 0.0 && worst.is_none_or(|(_, w)| g < w) {
                worst = Some((k, g));
            }
        }
        if let Some((k, _)) = worst {
            // `with_points` skipped samples already present: map back by time.
            let t = probe.times()[offset + k];
            if let Some(i) = dense_samples.times.iter().position(|s| *s == t) {
                if !picks.contains(&i) {
                    picks.push(i);
                }
            }
        }
    }
    picks
}

fn violations_of(problem: &DesignProblem, x: &[f64], tolerance: f64) -> Vec<Violation> {
    let v = problem.values(x);
    v.constraints
        .iter()
        .enumerate()
        .filter(|(_, g)| g.is_nan() || **g < -tolerance)
        .filter_map(|(i, g)| {
            problem.constraint_at(i).map(|(t, constraint)| Violation {
                t,
                constraint,
                value: *g,
            })
        })
        .collect()
}

/// Find the layout for `traj`: the design of least Σ F² that satisfies the constraints at the via
/// points and, unless `paper`, on the dense grid. `on_start_done` is called after each local
/// solve (for a progress bar).
pub fn optimize(
    robot: &Robot,
    traj: &Trajectory,
    space: &DesignSpace,
    opts: &OptimizeOptions,
    on_start_done: &(dyn Fn() + Sync),
) -> Result<OptimizeOutcome> {
    let clock = Instant::now();
    if opts.via < 2 {
        return Err(Error::input(format!(
            "via points: at least 2 are needed, got {}",
            opts.via
        )));
    }
    if opts.starts < 1 || opts.starts > MAX_STARTS {
        return Err(Error::input(format!(
            "starts: between 1 and {MAX_STARTS}, got {}",
            opts.starts
        )));
    }
    if opts.via > MAX_VIA_POINTS {
        return Err(Error::input(format!(
            "via points: at most {MAX_VIA_POINTS}, got {}",
            opts.via
        )));
    }
    opts.load.validate()?;
    crate::interrupt::check()?;
    let robot = Arc::new(robot.clone());
    let base = Model::new(robot.clone(), opts.start)?.with_label("optimized");
    let limits = opts.limits.clone().unwrap_or_else(|| Limits::of(&robot));
    let solver = opts.solver.solver(opts.solver_settings);
    let solver = solver.as_ref();
    let via = via_points(traj, opts.via)?;
    let mut problem = DesignProblem::new(
        robot.clone(),
        space.clone(),
        limits.clone(),
        &via,
        opts.load,
        opts.statics,
    )?;
    let dense_samples = dense(traj, opts.dense_dt)?;
    let check_opts = CheckOptions {
        load: opts.load,
        statics: opts.statics,
        limits,
    };
    let starts = start_points(space, opts)?;
    let (mut results, mut evaluations, polished) =
        multistart(&problem, solver, &starts, opts, on_start_done);
    crate::interrupt::check()?;
    let mut local_answers: Vec<Tracked> = polished.iter().map(|&i| results[i].clone()).collect();
    let mut best = ranking(&results)[0];
    let mut x = results[best].1.x.clone();
    let mut rounds = 0;
    let mut added_times = Vec::new();
    let dense_check = |x: &[f64]| -> Result<CheckReport> {
        let model = base
            .with_geometry(space.geometry(x)?)?
            .with_label("optimized");
        Ok(check(&model, traj, &dense_samples, &check_opts)?.0)
    };
    let mut report = dense_check(&x)?;
    while !opts.paper
        && results[best].1.feasible
        && !report.feasible
        && rounds < opts.max_dense_rounds
    {
        rounds += 1;
        let picks = worst_dense_samples(&problem, &x, &dense_samples);
        if picks.is_empty() {
            break;
        }
        let times: Vec<f64> = picks.iter().map(|&k| dense_samples.times[k]).collect();
        let states: Vec<_> = picks.iter().map(|&k| dense_samples.states[k]).collect();
        added_times.extend(&times);
        problem.add_points(&times, &states);
        // Solve again from the best few finishing points of the previous round.
        results = resolve_from_best(&problem, solver, &results, opts, opts.polish.max(1));
        evaluations += results.iter().map(|r| r.1.evaluations).sum::<usize>();
        best = ranking(&results)[0];
        x = results[best].1.x.clone();
        report = dense_check(&x)?;
    }
    let mut tolerance_report = None;
    if let (Some(tol), false) = (opts.tolerance, opts.paper) {
        let mut kappa = opts.robust_kappa;
        for round in 0..=opts.max_robust_rounds {
            if !results[best].1.feasible {
                break;
            }
            let model = base
                .with_geometry(space.geometry(&x)?)?
                .with_label("optimized");
            let verify = |random: usize| {
                check_builds(
                    &model,
                    traj,
                    &dense_samples,
                    &check_opts,
                    &tol,
                    random,
                    opts.seed,
                )
            };
            // The first layout usually sits on its constraints: its sensitivity corners alone
            // show it; the quasi-random builds are checked once the corners pass.
            let mut builds = verify(0)?;
            if builds.robust {
                builds = verify(opts.robust_builds)?;
            }
            let robust = builds.robust;
            tolerance_report = Some(builds);
            if robust || round == opts.max_robust_rounds {
                break;
            }
            // The worst build's binding sample joins the constraint points; the slack every
            // constraint needs for the box is recomputed at the current design and required.
            if let Some(t) = tolerance_report.as_ref().map(|b| b.worst.t) {
                if let Some(k) = dense_samples.times.iter().position(|s| *s == t) {
                    problem.add_points(&[t], &[dense_samples.states[k]]);
                    added_times.push(t);
                }
            }
            let offsets = problem.robust_offsets(&x, &tol, kappa)?;
            problem.set_offsets(offsets)?;
            kappa *= 1.5;
            // The robust slack moves the answer little: the best few answers are enough seeds.
            results = resolve_from_best(&problem, solver, &results, opts, opts.polish.clamp(1, 4));
            evaluations += results.iter().map(|r| r.1.evaluations).sum::<usize>();
            best = ranking(&results)[0];
            x = results[best].1.x.clone();
            report = dense_check(&x)?;
        }
    }
    // The objective and the verdicts are those of the nominal layout: drop the robust slack.
    problem.set_offsets(Vec::new())?;
    if rounds > 0 || tolerance_report.is_some() {
        local_answers = results.clone();
    }
    let final_values = problem.values(&x);
    let tol = opts.solver_settings.feasibility_tolerance;
    // The via-point verdict is the paper's: the via points only.
    let via_feasible =
        problem.via_only().values(&x).max_violation() <= tol && final_values.forces_defined;
    let geometry = space.geometry(&x)?;
    let confidence = confidence_of(space, &local_answers, &x, final_values.objective_n2);
    let alternatives = if opts.alternatives == 0 || opts.paper {
        Vec::new()
    } else {
        alternatives_of(
            &problem,
            &local_answers,
            &x,
            final_values.objective_n2,
            opts,
            &|x: &[f64]| dense_check(x),
        )?
    };
    let certificate = if opts.certify {
        let mut c = CertifyOptions::new(check_opts.clone());
        c.tolerance = opts.tolerance;
        Some(certify(&base.with_geometry(geometry)?, traj, &c)?)
    } else {
        None
    };
    Ok(OptimizeOutcome {
        exercise: traj.name().to_string(),
        feasible: via_feasible,
        dense_feasible: report.feasible,
        objective_n2: final_values.objective_n2,
        variables: space.names().iter().map(|s| s.to_string()).collect(),
        space: space.clone(),
        design: geometry.to_design7().map(NamedDesign::from),
        geometry,
        x: x.clone(),
        starts: starts.len(),
        start_index: results[best].0,
        evaluations,
        seconds: clock.elapsed().as_secs_f64(),
        status: results[best].1.status,
        dense_rounds: rounds,
        added_times,
        violations: violations_of(&problem, &x, tol),
        margins: report.margins.clone(),
        check: report,
        tolerance: tolerance_report,
        certificate,
        confidence,
        alternatives,
        seeds: None,
        solver: opts.solver,
        paper: opts.paper,
        usable: false,
        reason: None,
    }
    .judge())
}

/// [`optimize`] with `seeds` consecutive seeds from `opts.seed`: the best usable answer, with
/// the spread of the seeds' objectives (`seeds` in the outcome).
pub fn optimize_seeds(
    robot: &Robot,
    traj: &Trajectory,
    space: &DesignSpace,
    opts: &OptimizeOptions,
    seeds: usize,
    on_start_done: &(dyn Fn() + Sync),
) -> Result<OptimizeOutcome> {
    if seeds == 0 {
        return Err(Error::input("seeds: at least 1 is needed"));
    }
    let mut outcomes = Vec::with_capacity(seeds);
    for k in 0..seeds {
        let seed = opts
            .seed
            .checked_add(u32::try_from(k).unwrap_or(u32::MAX))
            .ok_or_else(|| Error::input("seeds: the seeds run past 2^32"))?;
        let o = optimize(
            robot,
            traj,
            space,
            &OptimizeOptions {
                seed,
                ..opts.clone()
            },
            on_start_done,
        )?;
        outcomes.push((seed, o));
    }
    let objective = |o: &OptimizeOutcome| {
        if o.usable() {
            o.objective_n2
        } else {
            f64::INFINITY
        }
    };
    let objectives: Vec<f64> = outcomes.iter().map(|(_, o)| objective(o)).collect();
    let usable: Vec<f64> = objectives
        .iter()
        .copied()
        .filter(|v| v.is_finite())
        .collect();
    let spread = match (
        usable.iter().copied().reduce(f64::min),
        usable.iter().copied().reduce(f64::max),
    ) {
        (Some(lo), Some(hi)) => 100.0 * (hi - lo) / lo,
        _ => 0.0,
    };
    let seeds_run: Vec<u32> = outcomes.iter().map(|(s, _)| *s).collect();
    let best = (0..outcomes.len())
        .min_by(|&a, &b| objectives[a].total_cmp(&objectives[b]))
        .unwrap_or(0);
    let mut out = outcomes.swap_remove(best).1;
    if seeds == 1 {
        return Ok(out);
    }
    out.seeds = Some(SeedSpread {
        seeds: seeds_run,
        objectives_n2: objectives,
        spread_percent: spread,
    });
    Ok(out)
}
