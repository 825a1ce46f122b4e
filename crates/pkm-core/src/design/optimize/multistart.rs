//! The search: starts, screening and polishing in parallel, tight refinement, basin hops, and
//! the re-solves verification asks for.

use super::settings::OptimizeOptions;
use crate::design::problem::{DesignProblem, ProblemValues};
use crate::design::solver::{restore_feasibility, LocalResult, LocalSolver, SolverSettings};
use crate::design::space::DesignSpace;
use crate::error::{Error, Result};
use rayon::prelude::*;

pub(super) fn start_points(space: &DesignSpace, opts: &OptimizeOptions) -> Result<Vec<Vec<f64>>> {
    let mut first = space.project(&opts.multistart.start)?;
    space.clamp(&mut first);
    let mut out = vec![first];
    if opts.paper {
        return Ok(out);
    }
    let d = space.dim() as u32;
    for i in 0..opts.multistart.starts.saturating_sub(1) {
        let index = u32::try_from(i)
            .map_err(|_| Error::input(format!("starts: {} is too many", opts.multistart.starts)))?;
        let u: Vec<f64> = (0..d)
            .map(|j| f64::from(sobol_burley::sample(index, j, opts.multistart.seed)))
            .collect();
        out.push(space.from_unit(&u));
    }
    if opts.multistart.angle_corners > 0 {
        out.extend(angle_corner_starts(
            space,
            opts.multistart.angle_corners,
            opts.multistart.seed,
        ));
    }
    Ok(out)
}

/// `per_corner` starts at each corner of the anchor angles' box (each β and α of the space at
/// its lower or upper bound: the anchors on the sagittal line), the other variables at
/// quasi-random values of a second scramble of the seed. `per_corner`·2^k starts for k angles.
fn angle_corner_starts(space: &DesignSpace, per_corner: usize, seed: u32) -> Vec<Vec<f64>> {
    let angles: Vec<usize> = (0..space.dim()).filter(|&i| space.is_angle(i)).collect();
    let d = space.dim() as u32;
    let scramble = seed.wrapping_mul(0x2545_f491) ^ 0x6c07_8965;
    let corners = space.angle_corner_count();
    (0..corners * per_corner)
        .map(|k| {
            let corner = k % corners;
            let index = u32::try_from(k).unwrap_or(u32::MAX);
            let u: Vec<f64> = (0..d)
                .map(|j| f64::from(sobol_burley::sample(index, j, scramble)))
                .collect();
            let mut x = space.from_unit(&u);
            for (bit, &i) in angles.iter().enumerate() {
                let (lo, hi) = space.bounds()[i];
                x[i] = if corner >> bit & 1 == 1 { hi } else { lo };
            }
            x
        })
        .collect()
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
    let tol = opts.multistart.solver_settings.feasibility_tolerance;
    if !opts.paper && problem.values(x0).max_violation() > tol {
        let (x, n) = restore_feasibility(
            problem,
            x0,
            opts.multistart.max_evals.min(4 * max_evals),
            &opts.multistart.solver_settings,
        );
        start = x;
        evaluations += n;
    }
    let mut r = solver.minimize(problem, &start, max_evals);
    r.evaluations += evaluations;
    r
}

/// A local result and the index of the start it came from.
pub(super) type Tracked = (usize, LocalResult);

/// Indices of `results`, best first (feasible before infeasible, then objective or violation;
/// ties keep the start order, so the ranking is reproducible).
pub(super) fn ranking(results: &[Tracked]) -> Vec<usize> {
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

/// The state the phases share: the problem as verification grows it, every answer so far (with
/// the index of its start) and the best of them.
pub(super) struct Search<'a> {
    /// The problem, with the points and the robust slack verification added.
    pub(super) problem: DesignProblem,
    solver: &'a dyn LocalSolver,
    opts: &'a OptimizeOptions,
    /// Every local answer, each with the index of the start it came from.
    pub(super) results: Vec<Tracked>,
    /// The best answer's index in `results`.
    pub(super) best: usize,
    /// Problem evaluations spent, all phases.
    pub(super) evaluations: usize,
    /// Times of the dense samples added to the constraint points (s).
    pub(super) added_times: Vec<f64>,
}

impl<'a> Search<'a> {
    pub(super) fn new(
        problem: DesignProblem,
        solver: &'a dyn LocalSolver,
        opts: &'a OptimizeOptions,
    ) -> Search<'a> {
        Search {
            problem,
            solver,
            opts,
            results: Vec::new(),
            best: 0,
            evaluations: 0,
            added_times: Vec::new(),
        }
    }

    /// The settings the search runs with.
    pub(super) fn opts(&self) -> &'a OptimizeOptions {
        self.opts
    }

    /// The best design vector so far (empty before the first solve).
    pub(super) fn x(&self) -> &[f64] {
        self.results
            .get(self.best)
            .map(|r| r.1.x.as_slice())
            .unwrap_or(&[])
    }

    /// Whether the best answer so far is feasible on the problem's points.
    pub(super) fn best_feasible(&self) -> bool {
        self.results.get(self.best).is_some_and(|r| r.1.feasible)
    }

    /// Record `results` as the answers, counting their evaluations, and rank them.
    fn take(&mut self, results: Vec<Tracked>) {
        self.results = results;
        self.best = ranking(&self.results).first().copied().unwrap_or(0);
    }

    /// Solve the problem (changed since the answers were found) again from the `count` best
    /// answers; they replace the answers.
    pub(super) fn resolve(&mut self, count: usize) {
        let again = resolve_from_best(&self.problem, self.solver, &self.results, self.opts, count);
        self.evaluations += again.iter().map(|r| r.1.evaluations).sum::<usize>();
        self.take(again);
    }
}

/// Phase 1: local solves from `starts` into `search` (see [`multistart_results`]); returns the
/// answers solved to convergence.
pub(super) fn multistart(
    search: &mut Search,
    starts: &[Vec<f64>],
    on_start_done: &(dyn Fn() + Sync),
) -> Vec<Tracked> {
    let (results, evaluations, polished) = multistart_results(
        &search.problem,
        search.solver,
        starts,
        search.opts,
        on_start_done,
    );
    search.evaluations += evaluations;
    search.take(results);
    polished
        .iter()
        .map(|&i| search.results[i].clone())
        .collect()
}

/// A start not solved (the search was asked to stop). Not evaluated either: thousands of
/// starts may remain, and the caller discards them.
fn skipped(problem: &DesignProblem, x0: &[f64]) -> LocalResult {
    LocalResult {
        x: x0.to_vec(),
        values: ProblemValues::undefined(problem.space().dim(), problem.constraint_count(), false),
        feasible: false,
        evaluations: 0,
        status: crate::design::solver::SolveStatus::Failed,
    }
}

/// Local solves from `starts`: every start screened with a short budget, the best few then
/// continued to convergence (or, with `screen_evals = 0`, all solved to convergence).
fn multistart_results(
    problem: &DesignProblem,
    solver: &dyn LocalSolver,
    starts: &[Vec<f64>],
    opts: &OptimizeOptions,
    on_start_done: &(dyn Fn() + Sync),
) -> (Vec<Tracked>, usize, Vec<usize>) {
    let screening = opts.multistart.screen_evals > 0 && starts.len() > opts.multistart.polish;
    let budget = if screening {
        opts.multistart.screen_evals
    } else {
        opts.multistart.max_evals
    };
    let screened: Vec<Tracked> = starts
        .par_iter()
        .enumerate()
        .map(|(i, x0)| {
            // Asked to stop: the remaining starts are skipped (each takes milliseconds, so
            // the search ends within a fraction of a second); the caller returns the error.
            if crate::interrupt::requested() {
                return (i, skipped(problem, x0));
            }
            let r = solve_from(problem, solver, x0, opts, budget);
            on_start_done();
            (i, r)
        })
        .collect();
    let mut evaluations: usize = screened.iter().map(|r| r.1.evaluations).sum();
    if crate::interrupt::requested() {
        return (screened, evaluations, Vec::new());
    }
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
        opts.multistart.polish
    } else {
        opts.multistart.polish.min(3)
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
                < opts.multistart.cluster_radius
        });
        if !near {
            chosen.push(i);
        }
    }
    let polished: Vec<LocalResult> = chosen
        .par_iter()
        .map(|&i| solver.minimize(problem, &screened[i].1.x, opts.multistart.max_evals))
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
    if opts.multistart.hops == 0 || !results[first].1.feasible {
        return 0;
    }
    let space = problem.space();
    let (origin, mut centre) = (results[first].0, results[first].1.clone());
    let mut spent = 0;
    let batch = opts.multistart.hop_batch.max(1);
    let mut done = 0;
    while done < opts.multistart.hops {
        let n = batch.min(opts.multistart.hops - done);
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
                            opts.multistart.seed.wrapping_mul(0x9e37_79b9) ^ 0x5bd1_e995,
                        ));
                        v + (2.0 * u - 1.0) * opts.multistart.hop_radius * (hi - lo)
                    })
                    .collect();
                space.clamp(&mut x);
                x
            })
            .collect();
        let solved: Vec<LocalResult> = candidates
            .par_iter()
            .map(|x0| solve_from(problem, solver, x0, opts, opts.multistart.max_evals))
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
                solve_from(problem, solver, x0, opts, opts.multistart.max_evals),
            )
        })
        .collect()
}

/// Solve the best few distinct feasible answers once more with tight tolerances (the landscape
/// is flat along some directions, where the default tolerances stop early); returns the
/// evaluations spent.
fn refine(problem: &DesignProblem, results: &mut [Tracked], opts: &OptimizeOptions) -> usize {
    if opts.multistart.refine == 0 {
        return 0;
    }
    let tight = SolverSettings {
        ftol_rel: 1e-12,
        xtol_abs: 1e-10,
        ..opts.multistart.solver_settings
    };
    let solver = opts.multistart.solver.solver(tight);
    let mut picked: Vec<usize> = Vec::new();
    for i in ranking(results) {
        if picked.len() == opts.multistart.refine || !results[i].1.feasible {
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
        .map(|&i| solver.minimize(problem, &results[i].1.x, 2 * opts.multistart.max_evals))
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
pub(super) fn distance_in_box(space: &DesignSpace, a: &[f64], b: &[f64]) -> f64 {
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

#[cfg(test)]
mod tests {
    use super::*;
    use crate::design::problem::ProblemValues;
    use crate::design::solver::SolveStatus;
    use crate::feasibility::Limits;
    use crate::robot::{Geometry, Robot};
    use crate::statics::StaticsOptions;
    use crate::trajectory::{builtin, via_points};
    use std::sync::Arc;

    fn answer(x: Vec<f64>, objective_n2: f64, violation: f64) -> LocalResult {
        LocalResult {
            x,
            values: ProblemValues {
                objective_n2,
                objective_grad: Vec::new(),
                constraints: vec![-violation],
                constraint_grads: Vec::new(),
                dets: Vec::new(),
                forces_defined: true,
            },
            feasible: violation <= 0.0,
            evaluations: 10,
            status: SolveStatus::Converged,
        }
    }

    fn tr1_problem() -> DesignProblem {
        let robot = Arc::new(Robot::upv_3ups_rpu());
        let tr1 = builtin("tr1").unwrap();
        DesignProblem::new(
            robot.clone(),
            DesignSpace::seven(),
            Limits::of(&robot),
            &via_points(&tr1, 11).unwrap(),
            crate::statics::ExternalLoad::paper(),
            StaticsOptions::default(),
        )
        .unwrap()
    }

    #[test]
    fn the_starts_are_the_start_layout_then_seeded_sobol_points_inside_the_bounds() {
        let space = DesignSpace::seven();
        let opts = OptimizeOptions::default().with_starts(40);
        let starts = start_points(&space, &opts).unwrap();
        assert_eq!(starts.len(), 40);
        let mut cf0 = space.project(&Geometry::preset("cf0").unwrap()).unwrap();
        space.clamp(&mut cf0);
        assert_eq!(starts[0], cf0);
        for x in &starts {
            for (v, (lo, hi)) in x.iter().zip(space.bounds()) {
                assert!(lo <= v && v <= hi, "{v} outside [{lo}, {hi}]");
            }
        }
        // Distinct points, the same for the same seed, others for another seed (but the start).
        assert!(distance_in_box(&space, &starts[1], &starts[2]) > 1e-3);
        assert_eq!(starts, start_points(&space, &opts).unwrap());
        let mut other = opts.clone();
        other.multistart.seed = 2;
        let moved = start_points(&space, &other).unwrap();
        assert_eq!(moved[0], starts[0]);
        assert!(distance_in_box(&space, &moved[1], &starts[1]) > 1e-3);
        let paper = OptimizeOptions::papers_setup(Geometry::preset("cf0").unwrap());
        assert_eq!(
            start_points(&space, &paper.with_starts(40)).unwrap().len(),
            1
        );
    }

    #[test]
    fn angle_corner_starts_put_every_angle_at_each_of_its_bounds_the_rest_inside() {
        let space = DesignSpace::eleven();
        let mut opts = OptimizeOptions::default().with_starts(5);
        opts.multistart.angle_corners = 2;
        let starts = start_points(&space, &opts).unwrap();
        assert_eq!(starts.len(), 5 + 2 * 16);
        assert_eq!(space.angle_corner_count(), 16);
        assert_eq!(DesignSpace::seven().angle_corner_count(), 16);
        let angles = [4, 5, 9, 10];
        let mut seen = std::collections::BTreeMap::new();
        for x in &starts[5..] {
            let mut corner = 0;
            for (bit, &i) in angles.iter().enumerate() {
                let (lo, hi) = space.bounds()[i];
                assert!(
                    x[i] == lo || x[i] == hi,
                    "angle {i} = {} not at a bound",
                    x[i]
                );
                corner |= usize::from(x[i] == hi) << bit;
            }
            for (i, (v, (lo, hi))) in x.iter().zip(space.bounds()).enumerate() {
                assert!(lo <= v && v <= hi, "variable {i} = {v} outside its bounds");
            }
            *seen.entry(corner).or_insert(0) += 1;
        }
        // Each of the 16 corners twice, with different other numbers.
        assert_eq!(seen.len(), 16);
        assert!(seen.values().all(|&n| n == 2));
        let first: Vec<_> = starts[5..]
            .iter()
            .filter(|x| x[4] == 0.1 && x[5] == 0.1 && x[9] == 0.1 && x[10] == 0.1)
            .collect();
        assert_eq!(first.len(), 2);
        assert_ne!(first[0][0], first[1][0]);
        // The same seed gives the same starts; four variables have 2 angles, 4 corners.
        assert_eq!(starts, start_points(&space, &opts).unwrap());
        let four = DesignSpace::four(crate::robot::MobilePlatform::paper_median());
        assert_eq!(
            start_points(&four, &opts.with_starts(1)).unwrap().len(),
            1 + 2 * 4
        );
    }

    #[test]
    fn the_ranking_puts_feasible_answers_first_by_objective_then_the_least_violating() {
        let results: Vec<Tracked> = vec![
            (0, answer(vec![0.0], 5.0, 0.3)),
            (1, answer(vec![0.1], 9.0, 0.0)),
            (2, answer(vec![0.2], 2.0, 0.1)),
            (3, answer(vec![0.3], 4.0, 0.0)),
            (4, answer(vec![0.4], 4.0, 0.0)),
        ];
        // 3 and 4 tie: the start order decides.
        assert_eq!(ranking(&results), vec![3, 4, 1, 2, 0]);
        assert!(ranking(&[]).is_empty());
    }

    #[test]
    fn the_distance_in_the_box_is_the_largest_fraction_of_a_range() {
        let space = DesignSpace::seven();
        let b = space.bounds();
        let lo: Vec<f64> = b.iter().map(|r| r.0).collect();
        let mut x = lo.clone();
        assert_eq!(distance_in_box(&space, &lo, &x), 0.0);
        x[3] += 0.25 * (b[3].1 - b[3].0);
        x[5] += 0.1 * (b[5].1 - b[5].0);
        assert!((distance_in_box(&space, &lo, &x) - 0.25).abs() < 1e-12);
    }

    #[test]
    fn the_search_screens_every_start_polishes_the_best_and_ranks_the_answers() {
        let problem = tr1_problem();
        let mut opts = OptimizeOptions::default().with_starts(6);
        opts.multistart.polish = 2;
        opts.multistart.hops = 0;
        opts.multistart.refine = 0;
        let solver = opts
            .multistart
            .solver
            .solver(opts.multistart.solver_settings);
        let starts = start_points(problem.space(), &opts).unwrap();
        let mut search = Search::new(problem, solver.as_ref(), &opts);
        assert!(search.x().is_empty() && !search.best_feasible());
        let polished = multistart(&mut search, &starts, &|| {});
        assert_eq!(search.results.len(), 6);
        assert!(!polished.is_empty() && polished.len() <= 2);
        // Every start is counted once, and the polished ones twice (screen, then polish).
        let spent: usize = search.results.iter().map(|r| r.1.evaluations).sum();
        assert!(
            search.evaluations > spent,
            "{} vs {spent}",
            search.evaluations
        );
        // The paper's Tr1 has feasible layouts in the 7 variables: the best is one of them, and
        // no feasible answer is better.
        assert!(search.best_feasible());
        let best = search.results[search.best].1.values.objective_n2;
        for r in search.results.iter().filter(|r| r.1.feasible) {
            assert!(best <= r.1.values.objective_n2);
        }
        assert_eq!(search.x(), search.results[search.best].1.x.as_slice());
        // Solving again from the best answers keeps a feasible best, no worse.
        search.resolve(1);
        assert_eq!(search.results.len(), 1);
        assert!(search.best_feasible());
        assert!(search.results[0].1.values.objective_n2 <= best * (1.0 + 1e-6));
    }
}
