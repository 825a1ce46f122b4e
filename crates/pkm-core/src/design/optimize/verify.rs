//! Verification of an answer: the dense grid's worst samples, the violations left, and the
//! rounds that add them (and the failing builds' samples) to the problem.

use super::multistart::Search;
use super::outcome::Violation;
use super::settings::OptimizeOptions;
use crate::check::{check, check_builds, CheckOptions, CheckReport, ToleranceReport};
use crate::design::problem::DesignProblem;
use crate::design::space::DesignSpace;
use crate::error::Result;
use crate::feasibility::{Limits, Tolerance};
use crate::model::Model;
use crate::robot::Geometry;
use crate::trajectory::{Samples, Trajectory};

/// What verification checks a design vector with: the exercise on its dense grid, the limits,
/// load and statics of the problem, the builds within a tolerance.
pub(super) struct Verifier<'a> {
    base: Model,
    traj: &'a Trajectory,
    space: &'a DesignSpace,
    samples: Samples,
    options: CheckOptions,
    robust_builds: usize,
    seed: u32,
}

impl<'a> Verifier<'a> {
    pub(super) fn new(
        base: Model,
        traj: &'a Trajectory,
        space: &'a DesignSpace,
        limits: &Limits,
        opts: &OptimizeOptions,
    ) -> Result<Verifier<'a>> {
        Ok(Verifier {
            base,
            traj,
            space,
            samples: opts.verification.dense_grid().sample(traj)?,
            options: CheckOptions {
                load: opts.problem.load,
                statics: opts.problem.statics,
                limits: limits.clone(),
            },
            robust_builds: opts.verification.robust_builds,
            seed: opts.multistart.seed,
        })
    }

    /// The check's options (limits, load, statics).
    pub(super) fn check_options(&self) -> &CheckOptions {
        &self.options
    }

    /// The model of a layout, labelled as the optimizer's.
    pub(super) fn model(&self, geometry: Geometry) -> Result<Model> {
        Ok(self.base.with_geometry(geometry)?.with_label("optimized"))
    }

    /// The dense check of design vector `x`.
    pub(super) fn dense_check(&self, x: &[f64]) -> Result<CheckReport> {
        let model = self.model(self.space.geometry(x)?)?;
        Ok(check(&model, self.traj, &self.samples, &self.options)?.0)
    }

    /// The builds of `x` within `tolerance`: the sensitivity corners first (the first layout
    /// usually sits on its constraints, and they alone show it), the quasi-random builds once
    /// the corners pass.
    pub(super) fn builds(&self, x: &[f64], tolerance: &Tolerance) -> Result<ToleranceReport> {
        let model = self.model(self.space.geometry(x)?)?;
        let verify = |random: usize| {
            check_builds(
                &model,
                self.traj,
                &self.samples,
                &self.options,
                tolerance,
                random,
                self.seed,
            )
        };
        let corners = verify(0)?;
        if !corners.robust {
            return Ok(corners);
        }
        verify(self.robust_builds)
    }
}

/// Phase 2a: while the best answer is feasible at its points but not on the dense grid, add
/// each violated constraint's worst dense sample to the points and solve again from the best
/// few answers. Updates `report` to the dense check of the final best; returns the rounds run.
pub(super) fn dense_rounds(
    search: &mut Search,
    verifier: &Verifier,
    report: &mut CheckReport,
) -> Result<usize> {
    let opts = search.opts();
    let mut rounds = 0;
    while search.best_feasible() && !report.feasible && rounds < opts.verification.max_dense_rounds
    {
        rounds += 1;
        let picks = worst_dense_samples(&search.problem, search.x(), &verifier.samples);
        if picks.is_empty() {
            break;
        }
        let times: Vec<f64> = picks.iter().map(|&k| verifier.samples.times[k]).collect();
        let states: Vec<_> = picks.iter().map(|&k| verifier.samples.states[k]).collect();
        search.added_times.extend(&times);
        search.problem.add_points(&times, &states);
        // Solve again from the best few finishing points of the previous round.
        search.resolve(opts.multistart.polish.max(1));
        *report = verifier.dense_check(search.x())?;
    }
    Ok(rounds)
}

/// Phase 2b: while a build within `tolerance` fails, add the worst build's binding sample to
/// the points, require of every constraint the first-order slack the tolerance box needs (times
/// a safety factor that grows each round) and solve again. Updates `report`; returns the builds'
/// report of the final best (none when the search found nothing feasible).
pub(super) fn robust_rounds(
    search: &mut Search,
    verifier: &Verifier,
    tolerance: &Tolerance,
    report: &mut CheckReport,
) -> Result<Option<ToleranceReport>> {
    let opts = search.opts();
    let mut kappa = opts.verification.robust_kappa;
    let mut out = None;
    for round in 0..=opts.verification.max_robust_rounds {
        if !search.best_feasible() {
            break;
        }
        let builds = verifier.builds(search.x(), tolerance)?;
        let (robust, worst_t) = (builds.robust, builds.worst.t);
        out = Some(builds);
        if robust || round == opts.verification.max_robust_rounds {
            break;
        }
        if let Some(k) = verifier.samples.times.iter().position(|s| *s == worst_t) {
            search
                .problem
                .add_points(&[worst_t], &[verifier.samples.states[k]]);
            search.added_times.push(worst_t);
        }
        let offsets = search
            .problem
            .robust_offsets(search.x(), tolerance, kappa)?;
        search.problem.set_offsets(offsets)?;
        kappa *= 1.5;
        // The robust slack moves the answer little: the best few answers are enough seeds.
        search.resolve(opts.multistart.polish.clamp(1, 4));
        *report = verifier.dense_check(search.x())?;
    }
    Ok(out)
}

/// The dense samples that violate the constraints worst: one per violated constraint, on the
/// given design.
pub(super) fn worst_dense_samples(
    problem: &DesignProblem,
    x: &[f64],
    dense_samples: &Samples,
) -> Vec<usize> {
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

/// The constraints of `problem` that `x` violates by more than `tolerance` (or cannot evaluate).
pub(super) fn violations_of(problem: &DesignProblem, x: &[f64], tolerance: f64) -> Vec<Violation> {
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

#[cfg(test)]
mod tests {
    use super::*;
    use crate::design::optimize::multistart::{multistart, start_points};
    use crate::robot::Robot;
    use crate::trajectory::{builtin, via_points};
    use std::sync::Arc;

    struct Case {
        problem: DesignProblem,
        traj: Trajectory,
        space: DesignSpace,
        base: Model,
        limits: Limits,
        x: Vec<f64>,
    }

    /// CF0 on Tr1: feasible at the 11 via points of the paper, yet on the dense grid it
    /// crosses the singularity near t = 2.4 s.
    fn cf0_on_tr1() -> Case {
        let robot = Arc::new(Robot::upv_3ups_rpu());
        let traj = builtin("tr1").unwrap();
        let space = DesignSpace::seven();
        let limits = Limits::of(&robot);
        let cf0 = Geometry::preset("cf0").unwrap();
        let problem = DesignProblem::new(
            robot.clone(),
            space.clone(),
            limits.clone(),
            &via_points(&traj, 11).unwrap(),
            crate::statics::ExternalLoad::paper(),
            crate::statics::StaticsOptions::default(),
        )
        .unwrap();
        Case {
            x: space.project(&cf0).unwrap(),
            base: Model::new(robot, cf0).unwrap(),
            problem,
            traj,
            space,
            limits,
        }
    }

    #[test]
    fn the_worst_dense_samples_are_each_violated_constraints_minimum_by_brute_force() {
        let c = cf0_on_tr1();
        let opts = OptimizeOptions::default();
        let v = Verifier::new(c.base.clone(), &c.traj, &c.space, &c.limits, &opts).unwrap();
        let report = v.dense_check(&c.x).unwrap();
        assert!(!report.feasible, "CF0 is infeasible on Tr1's dense grid");
        let picks = worst_dense_samples(&c.problem, &c.x, &v.samples);
        assert!(!picks.is_empty());
        // Brute force: the same samples appended, each constraint's minimum over them.
        let probe = c.problem.with_points(&v.samples.times, &v.samples.states);
        let values = probe.values(&c.x);
        let per = c.problem.constraints_per_point();
        let offset = c.problem.points().len();
        let dense_points = probe.points().len() - offset;
        let mut expected = Vec::new();
        for j in 0..per {
            let column = (0..dense_points).map(|k| (k, values.constraints[(offset + k) * per + j]));
            if let Some((k, g)) = column.min_by(|a, b| a.1.total_cmp(&b.1)) {
                if g < 0.0 {
                    let t = probe.times()[offset + k];
                    let i = v.samples.times.iter().position(|s| *s == t).unwrap();
                    if !expected.contains(&i) {
                        expected.push(i);
                    }
                }
            }
        }
        assert_eq!(picks, expected);
        // One pick per violated constraint at most, and the dense check agrees there is one.
        assert!(picks.len() <= per && !report.violated.is_empty());
    }

    #[test]
    fn the_violations_left_are_the_constraints_below_the_tolerance() {
        let c = cf0_on_tr1();
        let mut x = c.x.clone();
        // A mobile radius far too small makes some via-point constraint fail.
        x[1] = c.space.bounds()[1].0;
        let values = c.problem.values(&x);
        for tol in [0.0, 1e-3] {
            let found = violations_of(&c.problem, &x, tol);
            let count = values
                .constraints
                .iter()
                .filter(|g| g.is_nan() || **g < -tol)
                .count();
            assert_eq!(found.len(), count);
            for f in &found {
                assert!(f.value.is_nan() || f.value < -tol);
                assert!(c.problem.times().contains(&f.t));
            }
        }
    }

    #[test]
    fn dense_rounds_add_the_worst_samples_until_the_dense_grid_passes() {
        let c = cf0_on_tr1();
        let mut opts = OptimizeOptions::default().with_starts(1);
        opts.multistart.hops = 0;
        let solver = opts
            .multistart
            .solver
            .solver(opts.multistart.solver_settings);
        let v = Verifier::new(c.base.clone(), &c.traj, &c.space, &c.limits, &opts).unwrap();
        let starts = start_points(&c.space, &opts).unwrap();
        let mut search = Search::new(c.problem, solver.as_ref(), &opts);
        multistart(&mut search, &starts, &|| {});
        let mut report = v.dense_check(search.x()).unwrap();
        let points_before = search.problem.points().len();
        let rounds = dense_rounds(&mut search, &v, &mut report).unwrap();
        // Whatever the rounds, the report is the dense check of the final best.
        let again = v.dense_check(search.x()).unwrap();
        assert_eq!(report.feasible, again.feasible);
        assert_eq!(report.margins, again.margins);
        assert!(report.feasible, "the rounds end on a dense-feasible layout");
        assert_eq!(
            search.problem.points().len(),
            points_before + search.added_times.len()
        );
        assert!(rounds <= opts.verification.max_dense_rounds);
        for t in &search.added_times {
            assert!(v.samples.times.contains(t));
        }
    }
}
