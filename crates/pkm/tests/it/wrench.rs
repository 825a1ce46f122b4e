//! Wrench sets: the patient's force known within a box, the worst actuator force over it, the
//! capacity held for every wrench of the box — checked against brute force, dense sampling of
//! wrenches, the certificate and the command line.

use crate::common::{pkm_fails, pkm_json};
use pkm_core::certify::{certify, CertifyOptions};
use pkm_core::check::{check, CheckOptions};
use pkm_core::design::{optimize, DesignSpace, OptimizeOptions};
use pkm_core::feasibility::Limits;
use pkm_core::model::Model;
use pkm_core::request::{CheckRequest, ExerciseSpec, LimitsSpec, LoadSpec, ModelSpec};
use pkm_core::request::{Question, RunContext};
use pkm_core::statics::{ExternalLoad, StaticsOptions};
use pkm_core::trajectory::{builtin, dense, Trajectory};
use pkm_core::wrench::{WrenchBox, WrenchFrame};

const WIDE: [f64; 6] = [134.0, 50.0, 134.0, 5.0, 5.0, 5.0];

fn capacity_limits(m: &Model, b: Option<WrenchBox>) -> Limits {
    let mut l = Limits::of(m.robot()).with_capacity(m.robot()).unwrap();
    l.wrench_box = b;
    l
}

/// |f_i| under the nominal load moved by `offset` (platform frame), evaluated directly.
fn forces_with_offset(m: &Model, traj: &Trajectory, t: f64, offset: [f64; 6]) -> [f64; 4] {
    let state = traj.state(t).unwrap();
    let mut load = ExternalLoad::paper();
    for k in 0..3 {
        load.force_n[k] += offset[k];
        load.torque_n_m[k] += offset[3 + k];
    }
    let e = m
        .evaluate(
            &state.pose,
            &state.velocity,
            &load,
            &StaticsOptions::default(),
        )
        .unwrap();
    let f = e.forces.unwrap();
    [f[0].abs(), f[1].abs(), f[2].abs(), f[3].abs()]
}

#[test]
fn the_checks_worst_case_is_the_largest_corner_at_every_sample_and_holds_the_capacity() {
    let m = Model::preset("cf1").unwrap();
    let tr1 = builtin("tr1").unwrap();
    let samples = dense(&tr1, 0.5).unwrap();
    let b = WrenchBox::new(WIDE, WrenchFrame::Platform).unwrap();
    let opts = CheckOptions {
        load: ExternalLoad::paper(),
        statics: StaticsOptions::default(),
        limits: capacity_limits(&m, Some(b)),
    };
    let (r, evals) = check(&m, &tr1, &samples, &opts).unwrap();
    // Brute force: every corner of the box at every sample.
    let mut largest = [0.0f64; 4];
    for (k, t) in samples.times.iter().enumerate() {
        let mut corners = [0.0f64; 4];
        for c in 0..64u32 {
            let offset: [f64; 6] =
                std::array::from_fn(|j| if c & (1 << j) != 0 { WIDE[j] } else { -WIDE[j] });
            let f = forces_with_offset(&m, &tr1, *t, offset);
            for i in 0..4 {
                corners[i] = corners[i].max(f[i]);
            }
        }
        let w = evals[k].worst_case.unwrap();
        for i in 0..4 {
            assert!(
                (w.forces_n[i] - corners[i]).abs() < 1e-8 * corners[i],
                "t {t} limb {}: {} against {}",
                i + 1,
                w.forces_n[i],
                corners[i]
            );
            largest[i] = largest[i].max(corners[i]);
        }
    }
    let worst = r.margins.worst_case.as_ref().unwrap();
    let capacity = m.robot().actuators.as_ref().unwrap().capacity_n;
    for i in 0..4 {
        assert!((worst.forces_n[i] - largest[i]).abs() < 1e-8 * largest[i]);
        // The attaining wrench reproduces it at its time.
        let at = forces_with_offset(&m, &tr1, worst.t[i], worst.attaining_offsets[i]);
        assert!((at[i] - worst.forces_n[i]).abs() < 1e-8 * worst.forces_n[i]);
        // The headroom is the capacity minus the worst case.
        let h = r.margins.force_headroom_n.unwrap()[i];
        assert!((h - (capacity[i] - largest[i])).abs() < 1e-9);
    }
    // The nominal load keeps CF1 within capacity on Tr1; the patient who pushes does not.
    assert!(!r.feasible);
    assert!(r.violated.contains(&pkm_core::Constraint::Force(1)));
    let nominal = CheckOptions {
        limits: capacity_limits(&m, None),
        ..opts.clone()
    };
    assert!(check(&m, &tr1, &samples, &nominal).unwrap().0.feasible);
    // A box of zero widths is the nominal load.
    let zero = CheckOptions {
        limits: capacity_limits(
            &m,
            Some(WrenchBox::new([0.0; 6], WrenchFrame::Fixed).unwrap()),
        ),
        ..opts
    };
    let (z, _) = check(&m, &tr1, &samples, &zero).unwrap();
    let (n, _) = check(&m, &tr1, &samples, &nominal).unwrap();
    assert!(z.feasible);
    assert_eq!(z.margins.force_headroom_n, n.margins.force_headroom_n);
}

/// Deterministic pseudo-random numbers in [0, 1).
fn uniform(seed: &mut u64) -> f64 {
    *seed = seed
        .wrapping_mul(6364136223846793005)
        .wrapping_add(1442695040888963407);
    (*seed >> 11) as f64 / (1u64 << 53) as f64
}

#[test]
fn the_certificate_over_a_box_agrees_with_sampled_wrenches() {
    let m = Model::preset("cf1").unwrap();
    let tr1 = builtin("tr1").unwrap();
    let capacity = m.robot().actuators.as_ref().unwrap().capacity_n;
    let mut seed = 11u64;
    // Tr1 on CF1 keeps limb 3 about 38 N within its capacity under the nominal load: a box of
    // 5 % of the wide one keeps it, 30 % does not (limb 3 reaches about 220 N at t = 10 s).
    for (scale, expect_certified) in [(0.05, true), (0.3, false)] {
        let half = WIDE.map(|r| r * scale);
        let b = WrenchBox::new(half, WrenchFrame::Platform).unwrap();
        let opts = CheckOptions {
            load: ExternalLoad::paper(),
            statics: StaticsOptions::default(),
            limits: capacity_limits(&m, Some(b)),
        };
        let cert = certify(&m, &tr1, &CertifyOptions::new(opts)).unwrap();
        // Sample wrenches at random instants: a saturating one is never certified.
        let mut saturated = false;
        for _ in 0..2000 {
            let t = tr1.duration() * uniform(&mut seed);
            // Three in four at a random corner (the worst case sits at one), the rest inside.
            let corner = uniform(&mut seed) < 0.75;
            let offset: [f64; 6] = std::array::from_fn(|j| {
                let u = uniform(&mut seed);
                if corner {
                    half[j] * if u < 0.5 { -1.0 } else { 1.0 }
                } else {
                    half[j] * (2.0 * u - 1.0)
                }
            });
            let f = forces_with_offset(&m, &tr1, t, offset);
            saturated |= (0..4).any(|i| f[i] > capacity[i]);
        }
        assert_eq!(cert.certified, expect_certified, "{}", cert.summary());
        if saturated {
            assert!(!cert.certified);
        }
        if expect_certified {
            assert!(!saturated);
        } else {
            assert!(
                saturated,
                "a sampled wrench of the larger box saturates an actuator"
            );
        }
    }
}

#[test]
fn optimize_under_a_box_finds_a_layout_whose_worst_case_keeps_the_capacity() {
    let tr1 = builtin("tr1").unwrap();
    let m = Model::preset("cf1").unwrap();
    let b = WrenchBox::new([60.0, 0.0, 60.0, 2.0, 2.0, 2.0], WrenchFrame::Platform).unwrap();
    let mut opts = OptimizeOptions::default().with_starts(16);
    opts.problem.limits = Some(capacity_limits(&m, Some(b)));
    let o = optimize(m.robot(), &tr1, &DesignSpace::seven(), &opts, &|| {}).unwrap();
    assert!(o.usable(), "{:?}", o.failure());
    let w = o.check.margins.worst_case.as_ref().unwrap();
    let capacity = m.robot().actuators.as_ref().unwrap().capacity_n;
    for (i, (f, c)) in w.forces_n.iter().zip(capacity).enumerate() {
        assert!(*f <= c, "limb {}: {f} N over {c} N", i + 1);
    }
    // The objective stays the paper's Σ F² at the nominal wrench: the same layout under no box
    // has the same objective.
    let again = pkm_core::design::DesignProblem::new(
        std::sync::Arc::new(m.robot().clone()),
        DesignSpace::seven(),
        capacity_limits(&m, None),
        &pkm_core::trajectory::via_points(&tr1, 11).unwrap(),
        ExternalLoad::paper(),
        StaticsOptions::default(),
    )
    .unwrap()
    .values(&o.x);
    assert!((again.objective_n2 - o.objective_n2).abs() < 1e-6 * o.objective_n2);
}

#[test]
fn the_box_through_the_request_equals_the_cli_and_bad_boxes_are_refused() {
    let request = CheckRequest {
        model: ModelSpec {
            layout: Some(pkm_core::request::LayoutSource::Preset("cf1".into())),
            ..ModelSpec::default()
        },
        exercise: ExerciseSpec::named("tr1"),
        load: LoadSpec {
            wrench_set: Some(WrenchBox::new(WIDE, WrenchFrame::Platform).unwrap()),
            ..LoadSpec::default()
        },
        limits: LimitsSpec {
            capacity: true,
            ..LimitsSpec::default()
        },
        ..CheckRequest::default()
    };
    let library = serde_json::to_value(request.run(&RunContext::new()).unwrap()).unwrap();
    let cli = pkm_json(
        &[
            "check",
            "tr1",
            "--capacity",
            "--wrench-box",
            "134,50,134,5,5,5",
            "--json",
        ],
        1,
    );
    assert_eq!(library, cli);
    assert_eq!(cli["usable"], false);
    assert_eq!(
        cli["reason"]["constraint"],
        "limb 1 force over its cap or capacity"
    );
    assert_eq!(
        cli["margins"]["worst_case"]["wrench_box"]["frame"],
        "platform"
    );
    let round: CheckRequest =
        serde_json::from_str(&serde_json::to_string(&request).unwrap()).unwrap();
    assert_eq!(round, request);
    // The pose reports its worst case and headroom.
    let pose = pkm_json(
        &[
            "pose",
            "--pose",
            "0,0.7,0,0",
            "--wrench-box",
            "0,0,134,0,5,0",
            "--wrench-frame",
            "fixed",
            "--json",
        ],
        0,
    );
    let worst: Vec<f64> = pose["worst_case"]["forces_N"]
        .as_array()
        .unwrap()
        .iter()
        .map(|v| v.as_f64().unwrap())
        .collect();
    let nominal: Vec<f64> = pose["forces_N"]
        .as_array()
        .unwrap()
        .iter()
        .map(|v| v.as_f64().unwrap())
        .collect();
    for i in 0..4 {
        assert!(worst[i] >= nominal[i].abs());
    }
    assert!(pose["force_headroom_N"].is_array());
    pkm_fails(
        &["check", "tr1", "--wrench-frame", "fixed"],
        2,
        "--wrench-frame: is the frame of a wrench box: give the box",
    );
    pkm_fails(
        &["check", "tr1", "--wrench-box", "0,-1,0,0,0,0"],
        2,
        "--wrench-box: wrench box: half-width 2 (Fy) is -1",
    );
    pkm_fails(
        &[
            "check",
            "tr1",
            "--wrench-frame",
            "world",
            "--wrench-box",
            "1,1,1,1,1,1",
        ],
        2,
        "--wrench-frame",
    );
    // Tracking watches the worst case under a profile: CF1 runs Tr1 under the lab's limits, but
    // a patient who may push ±134 N stops the controller at once; without a profile no force is
    // watched, and the box is refused rather than ignored.
    let track = |extra: &[&str]| {
        let mut args = vec![
            "track",
            "tr1",
            "--geometry",
            "cf1",
            "--profile",
            "lab",
            "--json",
        ];
        args.extend(extra);
        pkm_json(&args, 0)
    };
    assert!(track(&[])["controller_stop"].is_null());
    let stop = track(&["--wrench-box", "134,50,134,5,5,5"]);
    assert_eq!(stop["controller_stop"]["t"].as_f64(), Some(0.0));
    assert!(stop["controller_stop"]["constraints"]
        .as_array()
        .unwrap()
        .iter()
        .all(|c| c["kind"] == "force"));
    pkm_fails(
        &["track", "tr1", "--wrench-box", "1,1,1,1,1,1"],
        2,
        "the forces are watched only under a profile",
    );
}

/// The layouts a `holes --json` answer names: its best, then its ranking (geometry, 11 numbers).
fn named_layouts(v: &serde_json::Value) -> Vec<[f64; 11]> {
    let as_geometry = |g: &serde_json::Value| -> [f64; 11] {
        let a: Vec<f64> = g
            .as_array()
            .unwrap()
            .iter()
            .map(|x| x.as_f64().unwrap())
            .collect();
        a.try_into().unwrap()
    };
    let mut out: Vec<[f64; 11]> = Vec::new();
    for g in std::iter::once(&v["best"]["geometry"]).chain(
        v["ranking"]
            .as_array()
            .unwrap()
            .iter()
            .map(|r| &r["geometry"]),
    ) {
        let g = as_geometry(g);
        if !out.contains(&g) {
            out.push(g);
        }
    }
    out
}

#[test]
fn the_hole_search_under_a_box_keeps_exactly_the_layouts_the_check_passes() {
    let Some(mus12) = crate::common::lab_file("bio/mus12") else {
        return;
    };
    let dir = mus12.to_str().unwrap();
    let holes = |extra: &[&str]| {
        let mut args = vec![
            "holes",
            dir,
            "--robot",
            "upv-5p",
            "--profile",
            "lab",
            "--no-continuous",
            "--ranking",
            "49",
            "--json",
        ];
        args.extend(extra);
        pkm_json(&args, 0)
    };
    let free = holes(&[]);
    let pushed = holes(&["--wrench-box", "100,0,100,3,3,3"]);
    // Without a box every one of the 5p's 49 bored layouts runs mus12; the box keeps a few.
    assert_eq!(
        (free["searched"].as_u64(), free["feasible"].as_u64()),
        (Some(49), Some(49))
    );
    let all = named_layouts(&free);
    assert_eq!(all.len(), 49);
    let kept = named_layouts(&pushed);
    assert_eq!(kept.len() as u64, pushed["feasible"].as_u64().unwrap());
    assert!(kept.len() < 49 && !kept.is_empty());
    // Brute force: the dense check of each layout under the same box and profile.
    for g in &all {
        let request = CheckRequest {
            model: ModelSpec {
                robot: pkm_core::request::RobotSpec::Named("upv-5p".into()),
                layout: Some(pkm_core::request::LayoutSource::Values(
                    pkm_core::robot::Geometry::from_array(*g),
                )),
                ..ModelSpec::default()
            },
            exercise: ExerciseSpec::from_source(pkm_core::request::ExerciseSource::LabDir(
                mus12.clone(),
            )),
            load: LoadSpec {
                wrench_set: Some(
                    WrenchBox::new([100.0, 0.0, 100.0, 3.0, 3.0, 3.0], WrenchFrame::Platform)
                        .unwrap(),
                ),
                ..LoadSpec::default()
            },
            limits: LimitsSpec {
                profile: Some(pkm_core::feasibility::Profile::Lab),
                ..LimitsSpec::default()
            },
            ..CheckRequest::default()
        };
        let answer = request.run(&RunContext::new()).unwrap();
        assert_eq!(
            answer.usable,
            kept.contains(g),
            "layout {g:?}: the check says {}",
            answer.usable
        );
    }
}

#[test]
fn the_study_holds_every_layout_to_the_box_and_records_it() {
    let dir = std::env::temp_dir().join(format!("pkm-wrench-study-{}", std::process::id()));
    std::fs::create_dir_all(&dir).unwrap();
    let file = dir.join("study.toml");
    std::fs::write(&file, "exercises = [\"tr1\", \"tr5\"]\nstarts = 8\n").unwrap();
    let request = pkm_core::request::StudyRequest {
        file: Some(file.clone()),
        limits: LimitsSpec {
            capacity: true,
            ..LimitsSpec::default()
        },
        no_buildable: true,
        catalogue: "built".into(),
        load: LoadSpec {
            wrench_set: Some(
                WrenchBox::new([20.0, 0.0, 20.0, 1.0, 1.0, 1.0], WrenchFrame::Platform).unwrap(),
            ),
            ..LoadSpec::default()
        },
        ..Default::default()
    };
    let answer = request.run(&RunContext::new()).unwrap();
    let v = serde_json::to_value(&answer).unwrap();
    assert_eq!(
        v["settings"]["options"]["limits"]["wrench_box"]["half_widths"],
        serde_json::json!([20.0, 0.0, 20.0, 1.0, 1.0, 1.0])
    );
    let robot = pkm_core::robot::Robot::upv_3ups_rpu();
    let capacity = robot.actuators.as_ref().unwrap().capacity_n;
    for (name, e) in &answer.results.exercises {
        for o in [&e.seven, &e.four] {
            if !o.usable() {
                continue;
            }
            let w = o
                .check
                .margins
                .worst_case
                .as_ref()
                .expect("margins over the box");
            for (f, c) in w.forces_n.iter().zip(capacity) {
                assert!(*f <= c, "{name}: {f} N over {c} N");
            }
        }
        // The catalogue's best layout is searched under the box too.
        if let Some(best) = e.catalogue.as_ref().and_then(|c| c.best.as_ref()) {
            let m = Model::new(std::sync::Arc::new(robot.clone()), best.geometry).unwrap();
            let t = builtin(name).unwrap();
            let opts = CheckOptions {
                load: ExternalLoad::paper(),
                statics: StaticsOptions::default(),
                limits: capacity_limits(
                    &m,
                    Some(
                        WrenchBox::new([20.0, 0.0, 20.0, 1.0, 1.0, 1.0], WrenchFrame::Platform)
                            .unwrap(),
                    ),
                ),
            };
            assert!(
                check(&m, &t, &dense(&t, 0.01).unwrap(), &opts)
                    .unwrap()
                    .0
                    .feasible
            );
        }
    }
    let cli = pkm_json(
        &[
            "study",
            "--file",
            file.to_str().unwrap(),
            "--capacity",
            "--no-buildable",
            "--wrench-box",
            "20,0,20,1,1,1",
            "--json",
        ],
        if answer.usable { 0 } else { 1 },
    );
    assert_eq!(cli["usable"], v["usable"]);
    assert_eq!(
        cli["exercises"]["tr1"]["7v"]["objective_N2"],
        v["exercises"]["tr1"]["7v"]["objective_N2"]
    );
    std::fs::remove_dir_all(&dir).ok();
}

#[test]
fn each_objective_improves_what_it_names_over_the_papers() {
    // Tr1 with the capacity held: the paper's Σ F², the largest force, the smallest headroom.
    let run = |objective: &str| {
        pkm_json(
            &[
                "optimize",
                "tr1",
                "--starts",
                "16",
                "--capacity",
                "--objective",
                objective,
                "--json",
            ],
            0,
        )
    };
    let numbers = |v: &serde_json::Value, key: &str| -> Vec<f64> {
        v["margins"][key]
            .as_array()
            .unwrap()
            .iter()
            .map(|x| x.as_f64().unwrap())
            .collect()
    };
    let paper = run("sum-squares");
    let worst = run("worst-case");
    let headroom = run("headroom");
    for (v, name) in [
        (&paper, "sum-squares"),
        (&worst, "worst-case"),
        (&headroom, "headroom"),
    ] {
        assert_eq!(v["objective"], name);
        assert_eq!(v["usable"], true);
    }
    assert_eq!(paper["objective_value"], paper["objective_N2"]);
    let max_force = |v: &serde_json::Value| {
        numbers(v, "limb_max_abs_force_N")
            .into_iter()
            .fold(0.0, f64::max)
    };
    let least_headroom = |v: &serde_json::Value| {
        numbers(v, "force_headroom_N")
            .into_iter()
            .fold(f64::INFINITY, f64::min)
    };
    // Each is best at its own measure (dense grid; the via points are what was minimized, so a
    // newton's worth of slack).
    assert!(
        max_force(&worst) < max_force(&paper) - 5.0,
        "{} vs {}",
        max_force(&worst),
        max_force(&paper)
    );
    assert!(least_headroom(&headroom) > least_headroom(&paper) + 5.0);
    let f2 = |v: &serde_json::Value| v["objective_N2"].as_f64().unwrap();
    assert!(f2(&paper) < f2(&worst) && f2(&paper) < f2(&headroom));
    // The smallest headroom is the objective's own, within the smooth minimum's width.
    let h = -headroom["objective_value"].as_f64().unwrap();
    assert!(h <= least_headroom(&headroom) + 1.0 && h >= least_headroom(&headroom) - 3.0);
    pkm_fails(&["optimize", "tr1", "--objective", "max"], 2, "--objective");
}

/// A drawer test's wrenches as a polytope: the anterior force anywhere from 0 to 134 N, with a
/// rotational torque of ±5 N·m (platform frame), offsets from the paper's load.
const DRAWER: [[f64; 6]; 4] = [
    [0.0, 0.0, 0.0, 0.0, 0.0, 5.0],
    [0.0, 0.0, 0.0, 0.0, 0.0, -5.0],
    [134.0, 0.0, 0.0, 0.0, 0.0, 5.0],
    [134.0, 0.0, 0.0, 0.0, 0.0, -5.0],
];

fn polytope_file(name: &str, text: &str) -> std::path::PathBuf {
    let dir = std::env::temp_dir().join(format!("pkm-polytope-{}-{name}", std::process::id()));
    std::fs::create_dir_all(&dir).unwrap();
    let path = dir.join("wrenches.toml");
    std::fs::write(&path, text).unwrap();
    path
}

#[test]
fn a_polytope_holds_its_vertices_and_the_box_is_the_polytope_of_its_corners() {
    let m = Model::preset("cf1").unwrap();
    let tr1 = builtin("tr1").unwrap();
    let samples = dense(&tr1, 0.5).unwrap();
    let run = |b: WrenchBox| {
        let opts = CheckOptions {
            load: ExternalLoad::paper(),
            statics: StaticsOptions::default(),
            limits: capacity_limits(&m, Some(b)),
        };
        check(&m, &tr1, &samples, &opts).unwrap()
    };
    // The drawer polytope: the worst case is the largest |force| over the vertices, evaluated
    // one by one, and no convex combination of them asks more.
    let p = WrenchBox::polytope(DRAWER.to_vec(), WrenchFrame::Platform).unwrap();
    assert_eq!(p.half_widths, [134.0, 0.0, 0.0, 0.0, 0.0, 5.0]);
    let (r, evals) = run(p.clone());
    let mut seed = 7u64;
    for (k, t) in samples.times.iter().enumerate() {
        let w = evals[k].worst_case.unwrap();
        for i in 0..4 {
            let by_vertex = DRAWER
                .iter()
                .map(|v| forces_with_offset(&m, &tr1, *t, *v)[i])
                .fold(0.0f64, f64::max);
            assert!((w.forces_n[i] - by_vertex).abs() < 1e-8 * by_vertex.max(1.0));
            // The attaining offset is a vertex that reaches it.
            assert!(DRAWER.contains(&w.attaining_offsets[i]));
            let at = forces_with_offset(&m, &tr1, *t, w.attaining_offsets[i])[i];
            assert!((at - w.forces_n[i]).abs() < 1e-8 * at.max(1.0));
            for _ in 0..8 {
                let mut weights: Vec<f64> = (0..4).map(|_| uniform(&mut seed)).collect();
                let total: f64 = weights.iter().sum();
                weights.iter_mut().for_each(|x| *x /= total);
                let inside: [f64; 6] =
                    std::array::from_fn(|j| (0..4).map(|v| weights[v] * DRAWER[v][j]).sum::<f64>());
                let f = forces_with_offset(&m, &tr1, *t, inside)[i];
                assert!(
                    f <= w.forces_n[i] + 1e-9,
                    "t {t} limb {}: {f} inside",
                    i + 1
                );
            }
        }
    }
    // It differs from its bounding box, which also holds the wrenches opposite the drawer's.
    let (bounding, _) = run(WrenchBox::new(p.half_widths, WrenchFrame::Platform).unwrap());
    let (pw, bw) = (
        r.margins.worst_case.as_ref().unwrap().forces_n,
        bounding.margins.worst_case.as_ref().unwrap().forces_n,
    );
    assert!((0..4).all(|i| pw[i] <= bw[i] + 1e-9) && (0..4).any(|i| pw[i] < bw[i] - 1.0));
    // The box as the polytope of its 64 corners gives the same worst case.
    let corners: Vec<[f64; 6]> = (0..64u32)
        .map(|c| std::array::from_fn(|j| if c & (1 << j) != 0 { WIDE[j] } else { -WIDE[j] }))
        .collect();
    let (a, _) = run(WrenchBox::polytope(corners, WrenchFrame::Platform).unwrap());
    let (b, _) = run(WrenchBox::new(WIDE, WrenchFrame::Platform).unwrap());
    let (wa, wb) = (
        a.margins.worst_case.as_ref().unwrap().forces_n,
        b.margins.worst_case.as_ref().unwrap().forces_n,
    );
    for i in 0..4 {
        assert!(
            (wa[i] - wb[i]).abs() < 1e-8 * wb[i],
            "{wa:?} against {wb:?}"
        );
    }
}

#[test]
fn a_polytope_file_at_the_command_line_certifies_and_bad_files_are_refused() {
    let text = "# a drawer test\nframe = \"platform\"\nvertices = [\n  [0, 0, 0, 0, 0, 5],\n  [0, 0, 0, 0, 0, -5],\n  [134, 0, 0, 0, 0, 5],\n  [134, 0, 0, 0, 0, -5],\n]\n";
    let file = polytope_file("good", text);
    let f = file.to_str().unwrap();
    let lib = WrenchBox::from_toml_file(&file).unwrap();
    assert_eq!(lib.vertices, DRAWER.to_vec());
    let v = pkm_json(
        &[
            "--geometry",
            "cf1",
            "check",
            "tr1",
            "--capacity",
            "--wrench-polytope",
            f,
            "--json",
        ],
        1,
    );
    assert_eq!(
        v["limits"]["wrench_box"]["vertices"]
            .as_array()
            .unwrap()
            .len(),
        4
    );
    // CLI = request: the file's vertices travel inline in the request JSON.
    let request = CheckRequest {
        model: ModelSpec {
            layout: Some(pkm_core::request::LayoutSource::Preset("cf1".into())),
            ..ModelSpec::default()
        },
        exercise: ExerciseSpec::named("tr1"),
        load: LoadSpec {
            wrench_set: Some(WrenchBox::polytope(DRAWER.to_vec(), WrenchFrame::Platform).unwrap()),
            ..LoadSpec::default()
        },
        limits: LimitsSpec {
            capacity: true,
            ..LimitsSpec::default()
        },
        ..CheckRequest::default()
    };
    let answer = serde_json::to_value(request.run(&RunContext::new()).unwrap()).unwrap();
    assert_eq!(
        answer["margins"]["worst_case"]["forces_N"],
        v["margins"]["worst_case"]["forces_N"]
    );
    // A tenth of it is certified; the whole is not (its check fails too).
    let small = polytope_file(
        "small",
        "vertices = [[0, 0, 0, 0, 0, 0.5], [13.4, 0, 0, 0, 0, -0.5]]\n",
    );
    let c = pkm_json(
        &[
            "--geometry",
            "cf1",
            "certify",
            "tr1",
            "--capacity",
            "--wrench-polytope",
            small.to_str().unwrap(),
            "--json",
        ],
        0,
    );
    assert_eq!(c["certified"], true);
    let c = pkm_json(
        &[
            "--geometry",
            "cf1",
            "certify",
            "tr1",
            "--capacity",
            "--wrench-polytope",
            f,
            "--json",
        ],
        1,
    );
    assert_eq!(c["certified"], false);
    // Bad files name the file and the field.
    let short = polytope_file("short", "vertices = [[1, 2, 3]]\n");
    pkm_fails(
        &["check", "tr1", "--wrench-polytope", short.to_str().unwrap()],
        2,
        "vertices[0]: 3 numbers, expected 6",
    );
    let empty = polytope_file("empty", "vertices = []\n");
    pkm_fails(
        &["check", "tr1", "--wrench-polytope", empty.to_str().unwrap()],
        2,
        "no vertices",
    );
    let typo = polytope_file(
        "typo",
        "frame = \"platform\"\nvertex = [[0, 0, 0, 0, 0, 0]]\n",
    );
    pkm_fails(
        &["check", "tr1", "--wrench-polytope", typo.to_str().unwrap()],
        2,
        "wrenches.toml:2:1",
    );
    let huge = polytope_file("huge", "vertices = [[1e9, 0, 0, 0, 0, 0]]\n");
    pkm_fails(
        &["check", "tr1", "--wrench-polytope", huge.to_str().unwrap()],
        2,
        "vertices[0] component 1 (Fx)",
    );
    pkm_fails(
        &[
            "check",
            "tr1",
            "--wrench-polytope",
            f,
            "--wrench-box",
            "1,1,1,1,1,1",
        ],
        2,
        "cannot be used with",
    );
    pkm_fails(
        &["check", "tr1", "--wrench-polytope", "/no/such/file.toml"],
        2,
        "--wrench-polytope",
    );
    // Both a box and a polytope: refused by the request's parser, by field.
    let both = pkm_core::request::from_json::<pkm_core::request::CheckRequest>(
        format!(
            r#"{{"exercise": {{"name": "tr1"}}, "load": {{"wrench_box": [1, 1, 1, 1, 1, 1],
                 "wrench_vertices": {}}}}}"#,
            serde_json::to_string(&DRAWER.to_vec()).unwrap()
        )
        .as_bytes(),
    )
    .unwrap_err()
    .to_string();
    assert!(
        both.contains("load: wrench_vertices: a wrench set is a box or a polytope, not both"),
        "{both}"
    );
    for d in ["good", "small", "short", "empty", "typo", "huge"] {
        let dir = std::env::temp_dir().join(format!("pkm-polytope-{}-{d}", std::process::id()));
        std::fs::remove_dir_all(dir).ok();
    }
}
