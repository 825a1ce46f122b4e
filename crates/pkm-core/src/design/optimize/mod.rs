//! The whole optimizer, phase by phase (one file each): the search (`multistart`: feasibility
//! phase, seeded multistart in parallel, refinement, basin hops), verification (`verify`: dense
//! rounds that add the worst violating samples to the constraint set and solve again, robust
//! rounds over the builds within a tolerance), the evidence (`alternatives`: confidence,
//! near-best layouts) and the answer ([`OptimizeOutcome`], judged by the one acceptance gate).
//! The settings are split the same way ([`OptimizeOptions`]).

mod alternatives;
mod multistart;
mod outcome;
mod settings;
mod verify;

pub use outcome::{Alternative, Confidence, OptimizeOutcome, SeedSpread, Violation};
pub use settings::{
    AlternativeSettings, MultistartSettings, OptimizeOptions, ProblemSettings,
    VerificationSettings, MAX_ANGLE_CORNERS, MAX_STARTS, MAX_VIA_POINTS,
};

use super::problem::DesignProblem;
use super::space::DesignSpace;
use crate::certify::{certify, CertifyOptions};
use crate::error::{Error, Result};
use crate::feasibility::Limits;
use crate::model::Model;
use crate::robot::{NamedDesign, Robot};
use crate::trajectory::{via_points, Trajectory};
use multistart::{multistart, start_points, Search};
use std::sync::Arc;
use std::time::Instant;
use verify::{violations_of, Verifier};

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
    opts.validate()?;
    crate::interrupt::check()?;
    let robot = Arc::new(robot.clone());
    let asked = &opts.problem;
    let limits = asked.limits.clone().unwrap_or_else(|| Limits::of(&robot));
    let base = Model::new(robot.clone(), opts.multistart.start)?.with_label("optimized");
    let verifier = Verifier::new(base, traj, space, &limits, opts)?;
    let problem = DesignProblem::new(
        robot.clone(),
        space.clone(),
        limits,
        &via_points(traj, asked.via)?,
        asked.load,
        asked.statics,
    )?
    .with_objective(asked.objective)?;
    let solver = opts
        .multistart
        .solver
        .solver(opts.multistart.solver_settings);

    // Phase 1: the search.
    let starts = start_points(space, opts)?;
    let mut search = Search::new(problem, solver.as_ref(), opts);
    let polished = multistart(&mut search, &starts, on_start_done);
    crate::interrupt::check()?;
    let mut local_answers = polished;

    // Phase 2: verification on the dense grid, then over the builds within the tolerance.
    let mut report = verifier.dense_check(search.x())?;
    let rounds = if opts.paper {
        0
    } else {
        verify::dense_rounds(&mut search, &verifier, &mut report)?
    };
    let tolerance_report = match (asked.tolerance, opts.paper) {
        (Some(tol), false) => verify::robust_rounds(&mut search, &verifier, &tol, &mut report)?,
        _ => None,
    };
    // The objective and the verdicts are those of the nominal layout: drop the robust slack.
    search.problem.set_offsets(Vec::new())?;
    if rounds > 0 || tolerance_report.is_some() {
        local_answers = search.results.clone();
    }

    // Phase 3: the answer's evidence.
    let x = search.x().to_vec();
    let problem = &search.problem;
    let final_values = problem.values(&x);
    let tol = opts.multistart.solver_settings.feasibility_tolerance;
    // The via-point verdict is the paper's: the via points only.
    let via_feasible =
        problem.via_only().values(&x).max_violation() <= tol && final_values.forces_defined;
    let geometry = space.geometry(&x)?;
    let confidence =
        alternatives::confidence_of(space, &local_answers, &x, final_values.objective_n2);
    // Alternatives are ranked by their Σ F² above the best: the paper's objective only.
    let alternatives = if opts.alternatives.count == 0
        || opts.paper
        || asked.objective != super::problem::Objective::SumSquares
    {
        Vec::new()
    } else {
        alternatives::alternatives_of(
            problem,
            &local_answers,
            &x,
            final_values.objective_n2,
            &opts.alternatives,
            &|x: &[f64]| verifier.dense_check(x),
        )?
    };
    // A layout the samples already refute (the dense check, or a build) gets no certificate:
    // the failing sample is the proof, and a box search on it would spend its whole budget
    // (minutes over builds) to say so again.
    let refuted = !report.feasible || tolerance_report.as_ref().is_some_and(|t| !t.robust);
    let certificate = if opts.verification.certify && !refuted {
        let mut c = CertifyOptions::new(verifier.check_options().clone());
        c.tolerance = asked.tolerance;
        Some(certify(&verifier.model(geometry)?, traj, &c)?)
    } else {
        None
    };

    // Phase 4: the answer (the gate judges it when asked: usable(), failure()).
    let best = &search.results[search.best];
    Ok(OptimizeOutcome {
        exercise: traj.name().to_string(),
        feasible: via_feasible,
        dense_feasible: report.feasible,
        objective_n2: problem.sum_squares(&x),
        objective: asked.objective,
        objective_value: final_values.objective_n2,
        variables: space.names().iter().map(|s| s.to_string()).collect(),
        space: space.clone(),
        design: geometry.to_design7().map(NamedDesign::from),
        geometry,
        x: x.clone(),
        starts: starts.len(),
        start_index: best.0,
        evaluations: search.evaluations,
        seconds: clock.elapsed().as_secs_f64(),
        status: best.1.status,
        dense_rounds: rounds,
        added_times: search.added_times.clone(),
        violations: violations_of(problem, &x, tol),
        check: report,
        tolerance: tolerance_report,
        certificate,
        confidence,
        alternatives,
        seeds: None,
        solver: opts.multistart.solver,
        paper: opts.paper,
    })
}

/// [`optimize`] with `seeds` consecutive seeds from the settings' seed: the best usable answer,
/// with the spread of the seeds' objectives (`seeds` in the outcome).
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
            .multistart
            .seed
            .checked_add(u32::try_from(k).unwrap_or(u32::MAX))
            .ok_or_else(|| Error::input("seeds: the seeds run past 2^32"))?;
        let mut run = opts.clone();
        run.multistart.seed = seed;
        outcomes.push((seed, optimize(robot, traj, space, &run, on_start_done)?));
    }
    let objective = |o: &OptimizeOutcome| {
        if o.usable() {
            o.objective_value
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

#[cfg(test)]
mod tests {
    use super::*;
    use crate::acceptance::{Stage, Verdict};
    use crate::robot::Geometry;
    use crate::trajectory::builtin;

    #[test]
    fn the_answer_is_judged_by_the_gate_with_its_status_and_reason() {
        let robot = Robot::upv_3ups_rpu();
        let tr1 = builtin("tr1").unwrap();
        let space = DesignSpace::seven();
        let paper = OptimizeOptions::papers_setup(Geometry::preset("cf0").unwrap());
        let o = optimize(&robot, &tr1, &space, &paper, &|| {}).unwrap();
        assert_eq!(o.starts, 1);
        assert!(o.alternatives.is_empty() && o.dense_rounds == 0);
        assert_eq!(
            o.usable(),
            o.feasible,
            "the paper's verdict is the via points'"
        );
        assert_eq!(o.verdict() == Verdict::Usable, o.usable());
        assert_eq!(o.failure().is_none(), o.usable());
        // Read back, the gate's fields are derived again: the same outcome, the same JSON.
        let json = serde_json::to_value(&o).unwrap();
        assert_eq!(json["usable"], o.usable());
        let back: OptimizeOutcome = serde_json::from_value(json.clone()).unwrap();
        assert_eq!(back, o);
        assert_eq!(serde_json::to_value(&back).unwrap(), json);

        // Actuators that can push 1 N: nothing is feasible, and the reason says when, and which
        // limb when it is about one (where the search ends, a force or the singularity binds).
        let mut weak = paper.clone();
        let mut limits = Limits::of(&robot);
        limits.capacity_n = Some([1.0; 4]);
        weak.problem.limits = Some(limits);
        let o = optimize(&robot, &tr1, &space, &weak, &|| {}).unwrap();
        assert!(!o.usable());
        assert_eq!(o.verdict(), Verdict::Infeasible);
        let reason = o.failure().expect("a negative answer carries its reason");
        assert_eq!(reason.kind, Stage::Nominal);
        assert!(reason.t.is_some(), "{reason:?}");
        assert_eq!(
            reason.limb.is_some(),
            reason.constraint.starts_with("limb "),
            "{reason:?}"
        );
        assert!(reason.text.contains(" at t = "), "{}", reason.text);
        // The JSON carries the gate's fields, derived when written and again when read back.
        let json = serde_json::to_value(&o).unwrap();
        assert_eq!(json["verdict"], "infeasible");
        assert_eq!(json["usable"], false);
        assert_eq!(json["reason"]["text"], reason.text.as_str());
        assert_eq!(
            json["margins"],
            serde_json::to_value(&o.check.margins).unwrap()
        );
        // The schema lists them with the outcome's own fields.
        let schema = serde_json::to_value(schemars::schema_for!(OptimizeOutcome)).unwrap();
        for f in [
            "usable", "verdict", "reason", "margins", "check", "geometry",
        ] {
            assert!(schema["properties"].get(f).is_some(), "{f}");
        }
        assert!(schema["required"]
            .as_array()
            .unwrap()
            .contains(&"usable".into()));
    }

    #[test]
    fn angle_corner_starts_reach_tr1s_narrow_eleven_number_basin() {
        // Tr1's best 11-number layout (Σ F² = 106,057.7 N² in long runs: 2,048 starts × 2
        // seeds) has its four angles and five other numbers at their bounds; 3 of 512 uniform
        // starts solved to convergence reach its basin, and CF0 alone ends at 187,271 N².
        let robot = Robot::upv_3ups_rpu();
        let tr1 = builtin("tr1").unwrap();
        let mut opts = OptimizeOptions::default().with_starts(1);
        let alone = optimize(&robot, &tr1, &DesignSpace::eleven(), &opts, &|| {}).unwrap();
        assert!(
            alone.usable() && alone.objective_n2 > 1.5e5,
            "{}",
            alone.objective_n2
        );
        opts.multistart.angle_corners = 2;
        let o = optimize(&robot, &tr1, &DesignSpace::eleven(), &opts, &|| {}).unwrap();
        assert_eq!(o.starts, 33);
        assert!(o.usable(), "{:?}", o.verdict());
        let best_known = 106_057.7;
        assert!(
            o.objective_n2 <= best_known * 1.005,
            "{} is more than 0.5 % above {best_known}",
            o.objective_n2
        );
        let g = o.geometry.to_array();
        assert!((g[9] - 0.1).abs() < 1e-6 && (g[10] - std::f64::consts::PI).abs() < 1e-6);
    }

    #[test]
    fn seeds_are_run_in_turn_and_the_best_usable_is_kept() {
        let robot = Robot::upv_3ups_rpu();
        let tr1 = builtin("tr1").unwrap();
        let mut opts = OptimizeOptions::default().with_starts(4);
        opts.multistart.hops = 0;
        opts.alternatives.count = 0;
        let o = optimize_seeds(&robot, &tr1, &DesignSpace::seven(), &opts, 3, &|| {}).unwrap();
        let spread = o.seeds.as_ref().unwrap();
        assert_eq!(spread.seeds, vec![1, 2, 3]);
        let best = spread
            .objectives_n2
            .iter()
            .copied()
            .fold(f64::INFINITY, f64::min);
        assert!(o.usable() && o.objective_n2 == best);
        assert!(optimize_seeds(&robot, &tr1, &DesignSpace::seven(), &opts, 0, &|| {}).is_err());
    }
}
