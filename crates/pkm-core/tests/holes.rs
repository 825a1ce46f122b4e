//! The hole search against brute force: every layout of small catalogues checked densely.

use pkm_core::check::check;
use pkm_core::design::{DesignProblem, DesignSpace};
use pkm_core::feasibility::{Limits, Margins, Profile};
use pkm_core::holes::{search, Catalogue, CoupledCounts, HoleOptions, SLOTS};
use pkm_core::model::Model;
use pkm_core::robot::Robot;
use pkm_core::trajectory::{builtin, dense, via_points};
use std::sync::Arc;

/// The built catalogue cut down to the holes `keep[s]` of each slot.
fn small(keep: [&[usize]; 7]) -> Catalogue {
    let built = Catalogue::built();
    let holes = std::array::from_fn(|s| keep[s].iter().map(|&i| built.holes[s][i]).collect());
    Catalogue {
        name: "small".into(),
        holes,
        configurations: Vec::new(),
        extent: built.extent,
    }
}

/// 2 × 3 × 3 × 2 × 2 × 3 × 3 = 648 layouts of the built catalogue, some crossing a singularity
/// on tr1.
fn tr1_648() -> Catalogue {
    small([
        &[0, 1],
        &[0, 1, 3],
        &[0, 1, 4],
        &[0, 1],
        &[0, 1],
        &[0, 1, 5],
        &[0, 2, 4],
    ])
}

fn all_layouts(c: &Catalogue) -> Vec<[usize; 7]> {
    let mut out = vec![[0usize; 7]];
    for s in 0..7 {
        out = out
            .into_iter()
            .flat_map(|idx| {
                (0..c.holes[s].len()).map(move |i| {
                    let mut j = idx;
                    j[s] = i;
                    j
                })
            })
            .collect();
    }
    out
}

/// Brute force: the dense check of every layout, and the design problem's objective.
fn brute_force(c: &Catalogue, exercise: &str, opts: &HoleOptions) -> Vec<([usize; 7], f64)> {
    let robot = Arc::new(Robot::upv_3ups_rpu());
    let traj = builtin(exercise).unwrap();
    let samples = opts.grid.sample(&traj).unwrap();
    let via = via_points(&traj, opts.via).unwrap();
    let problem = DesignProblem::new(
        robot.clone(),
        DesignSpace::eleven(),
        opts.limits.clone(),
        &via,
        opts.load,
        opts.statics,
    )
    .unwrap();
    let mut out = Vec::new();
    for idx in all_layouts(c) {
        let g = c.geometry(&idx);
        let model = Model::new(robot.clone(), g).unwrap();
        let (report, _) = check(&model, &traj, &samples, &opts.check_options()).unwrap();
        if report.feasible {
            out.push((idx, problem.values(&g.to_array()).objective_n2));
        }
    }
    out.sort_by(|a, b| a.1.total_cmp(&b.1).then(a.0.cmp(&b.0)));
    out
}

fn agree(c: &Catalogue, exercise: &str, opts: &HoleOptions) -> (usize, CoupledCounts) {
    let robot = Arc::new(Robot::upv_3ups_rpu());
    let traj = builtin(exercise).unwrap();
    let found = search(&robot, c, &traj, opts, &|_, _| {}).unwrap();
    let expect = brute_force(c, exercise, opts);
    assert_eq!(found.searched as usize, all_layouts(c).len());
    assert_eq!(
        found.feasible as usize,
        expect.len(),
        "{exercise}: feasible count"
    );
    let listed: Vec<_> = found.best.iter().chain(&found.ranking).collect();
    assert_eq!(listed.len(), expect.len().min(opts.ranking + 1));
    for (got, (idx, f)) in listed.iter().zip(&expect) {
        assert_eq!(&got.indices, idx, "{exercise}: order");
        assert!(
            (got.objective_n2 - f).abs() <= 1e-9 * f,
            "{} vs {f}",
            got.objective_n2
        );
        for (s, slot) in SLOTS.iter().enumerate() {
            let h = &got.holes[&slot.key()];
            assert_eq!(h.hole, idx[s] + 1);
        }
    }
    (expect.len(), found.coupled)
}

#[test]
fn the_search_equals_brute_force_on_small_catalogues() {
    let robot = Robot::upv_3ups_rpu();
    // 2 × 3 × 3 × 2 × 2 × 3 × 3 = 648 layouts, some crossing a singularity on tr1.
    let c = tr1_648();
    let paper = HoleOptions::of(&robot);
    let (n, _) = agree(&c, "tr1", &paper);
    assert!(n > 0 && n < 648, "{n} feasible: the test must discriminate");

    // The lab's profile (near-singular det and OTS floors) with margins and a force cap: every
    // kind of coupled constraint is exercised.
    let c = small([
        &[0, 1],
        &[1, 2],
        &[0, 1],
        &[0, 1],
        &[1, 3],
        &[1, 2],
        &[0, 1],
    ]);
    let mut lab = HoleOptions::of(&robot);
    lab.limits = Limits::profile(&robot, Profile::Lab)
        .with_margins(Margins {
            stroke_mm: 2.0,
            max_force_n: Some(250.0),
            ..Margins::default()
        })
        .unwrap();
    for exercise in ["tr2", "tr4"] {
        let (n, coupled) = agree(&c, exercise, &lab);
        assert!(n > 0, "{exercise}: some layouts pass");
        assert!(coupled.ots > 0 && coupled.force > 0 && coupled.near_singular_det > 0);
    }
}

#[test]
fn a_limb_with_many_pairs_is_screened_by_det_and_the_search_still_equals_brute_force() {
    let robot = Robot::upv_3ups_rpu();
    // Limb 2 has 7 × 9 = 63 pairs, the other limbs 4 × 1 × 2 = 8 combinations: limb 2's pairs
    // are followed with the det of each combination (504 layouts).
    let c = small([
        &[0, 1],
        &[0, 1, 2, 3, 4, 5, 6],
        &[0],
        &[0, 1],
        &[0, 1],
        &[0, 1, 2, 3, 4, 5, 6, 7, 8],
        &[0],
    ]);
    let screened = "singular (det Φx) with every layout of the other limbs";
    let mut seen = 0;
    for (exercise, profile) in [
        ("tr1", Profile::Paper),
        ("tr5", Profile::Paper),
        ("tr3", Profile::Lab),
    ] {
        let mut opts = HoleOptions::of(&robot);
        opts.limits = Limits::profile(&robot, profile);
        agree(&c, exercise, &opts);
        let traj = builtin(exercise).unwrap();
        let found = search(&Arc::new(robot.clone()), &c, &traj, &opts, &|_, _| {}).unwrap();
        seen += found.limbs[1].ruled_out.get(screened).copied().unwrap_or(0);
    }
    assert!(
        seen > 0,
        "the screen must rule pairs out for the test to mean anything"
    );
}

#[test]
fn the_built_catalogues_best_layouts_pass_the_check() {
    let robot = Arc::new(Robot::upv_3ups_rpu());
    let built = Catalogue::built();
    for (exercise, profile) in [("tr1", Profile::Paper), ("tr5", Profile::Lab)] {
        let traj = builtin(exercise).unwrap();
        let mut opts = HoleOptions::of(&robot);
        opts.limits = Limits::profile(&robot, profile);
        let r = search(&robot, &built, &traj, &opts, &|_, _| {}).unwrap();
        let best = r.best.as_ref().expect("a layout");
        let report = pkm_core::holes::verify(&robot, best, &traj, &opts).unwrap();
        assert!(report.feasible, "{exercise}");
        assert_eq!(r.searched, 112_896);
        for w in r.ranking.windows(2) {
            assert!(w[0].objective_n2 <= w[1].objective_n2);
        }
        assert!(best.objective_n2 <= r.ranking[0].objective_n2);
        // Every named configuration that passes is no better than the best.
        for (name, idx) in &built.configurations {
            let model = Model::new(robot.clone(), built.geometry(idx)).unwrap();
            let samples = dense(&traj, 0.01).unwrap();
            let (rep, _) = check(&model, &traj, &samples, &opts.check_options()).unwrap();
            if rep.feasible {
                let via = via_points(&traj, 11).unwrap();
                let p = DesignProblem::new(
                    robot.clone(),
                    DesignSpace::eleven(),
                    opts.limits.clone(),
                    &via,
                    opts.load,
                    opts.statics,
                )
                .unwrap();
                let f = p.values(&built.geometry(idx).to_array()).objective_n2;
                assert!(best.objective_n2 <= f, "{exercise}: {name} beats the best");
            }
        }
    }
}

#[test]
fn no_layout_of_the_built_catalogue_runs_tr6_and_the_reason_names_limb_1() {
    let robot = Arc::new(Robot::upv_3ups_rpu());
    let r = search(
        &robot,
        &Catalogue::built(),
        &builtin("tr6").unwrap(),
        &HoleOptions::of(&robot),
        &|_, _| {},
    )
    .unwrap();
    assert!(r.best.is_none() && r.feasible == 0);
    let reasons = r.reasons();
    assert!(
        reasons[0].starts_with("limb 1: 0 of 16 hole pairs pass on their own"),
        "{reasons:?}"
    );
}

#[test]
fn a_search_too_large_for_memory_is_refused() {
    use pkm_core::holes::{default_grid, search_candidates, Candidates};
    let robot = Arc::new(Robot::upv_3ups_rpu());
    // Every grid position of every anchor: 607,600 pairs for limb 2 alone.
    let grid = default_grid();
    let cands = Candidates::of(&grid);
    let search = |opts: &HoleOptions| {
        search_candidates(
            &robot,
            &cands,
            &[],
            &builtin("tr1").unwrap(),
            opts,
            &|_, _| {},
        )
        .unwrap_err()
        .to_string()
    };
    // Under the default layout cap it is refused up front, with its count and time.
    let e = search(&HoleOptions::of(&robot));
    assert!(
        e.contains("max_layouts") && e.contains("4.257e15 layouts") && e.contains("years"),
        "{e}"
    );
    // With the cap lifted, the pairs' memory refuses it.
    let lifted = HoleOptions {
        max_examined: f64::INFINITY,
        ..HoleOptions::of(&robot)
    };
    let e = search(&lifted);
    assert!(e.contains("more than the hole search's limit"), "{e}");
}

#[test]
fn a_search_for_the_best_alone_finds_the_brute_forces_best_and_follows_fewer_layouts() {
    let robot = Arc::new(Robot::upv_3ups_rpu());
    // Brute force on a small catalogue: the best alone is the first of the full ranking.
    let c = tr1_648();
    let paper = HoleOptions::of(&robot);
    let best_only = HoleOptions {
        ranking: 0,
        best_only: true,
        ..paper.clone()
    };
    let expect = brute_force(&c, "tr1", &paper);
    let found = search(&robot, &c, &builtin("tr1").unwrap(), &best_only, &|_, _| {}).unwrap();
    let best = found.best.as_ref().unwrap();
    assert_eq!(best.indices, expect[0].0);
    assert!((best.objective_n2 - expect[0].1).abs() <= 1e-9 * expect[0].1);
    assert!(found.ranking.is_empty());
    // The built catalogue (112,896 layouts) on three exercises and two profiles: the same best
    // as the full search, the same layouts examined, most of them not followed.
    let mut lab = paper.clone();
    lab.limits = Limits::profile(&robot, Profile::Lab);
    for (exercise, opts) in [("tr1", &paper), ("tr7", &paper), ("tr5", &lab)] {
        let traj = builtin(exercise).unwrap();
        let full = search(&robot, &Catalogue::built(), &traj, opts, &|_, _| {}).unwrap();
        let alone = HoleOptions {
            ranking: 0,
            best_only: true,
            ..opts.clone()
        };
        let quick = search(&robot, &Catalogue::built(), &traj, &alone, &|_, _| {}).unwrap();
        let (a, b) = (full.best.as_ref().unwrap(), quick.best.as_ref().unwrap());
        assert_eq!(a.indices, b.indices, "{exercise}");
        assert_eq!(a.objective_n2, b.objective_n2, "{exercise}");
        assert_eq!(full.coupled.layouts, quick.coupled.layouts, "{exercise}");
        assert_eq!(full.coupled.above_best, 0);
        assert!(quick.feasible < full.feasible, "{exercise}");
        assert!(
            quick.coupled.above_best > quick.coupled.layouts / 2,
            "{exercise}: {:?}",
            quick.coupled
        );
    }
    // Runners-up cannot be ranked without following every layout.
    let both = HoleOptions {
        ranking: 3,
        best_only: true,
        ..paper
    };
    let e = search(&robot, &c, &builtin("tr1").unwrap(), &both, &|_, _| {}).unwrap_err();
    assert!(e.to_string().contains("ranks no runners-up"), "{e}");
}
