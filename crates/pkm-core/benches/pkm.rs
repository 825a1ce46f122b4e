//! Speed targets (see BENCHMARKS.md): one pose evaluation, one local SQP solve, a dense check, the
//! whole study, and scaling with the number of via points and of starts.

use criterion::{criterion_group, criterion_main, BenchmarkId, Criterion};
use pkm_core::check::{check, CheckOptions};
use pkm_core::design::{optimize, DesignProblem, DesignSpace, LocalSolver, OptimizeOptions, Slsqp};
use pkm_core::dynamics::Dynamics;
use pkm_core::feasibility::{Limits, Profile, Tolerance};
use pkm_core::kinematics::{Pose, PoseKinematics};
use pkm_core::linalg::det4;
use pkm_core::model::Model;
use pkm_core::request::{Question, RunContext};
use pkm_core::robot::{Geometry, Robot};
use pkm_core::singularity::ots_index;
use pkm_core::statics::{
    actuator_forces, forces_and_det, ExternalLoad, PoseMotion, StaticsOptions,
};
use pkm_core::trajectory::{builtin, dense, DENSE_STEP_S};
use pkm_core::workflow::{run_study, MobileRule, StudySetup};
use pkm_core::wrench::{WrenchBox, WrenchFrame};
use std::hint::black_box;
use std::time::Duration;

fn problem(name: &str, p: usize) -> DesignProblem {
    let traj = builtin(name).unwrap();
    DesignProblem::paper(&Robot::upv_3ups_rpu(), DesignSpace::seven(), &traj, p).unwrap()
}

fn pose_evaluation(c: &mut Criterion) {
    let robot = Robot::upv_3ups_rpu();
    let g = Geometry::preset("cf1").unwrap();
    let x = Pose::new(0.02, 0.71, 0.1, -0.05);
    let v = Pose::new(0.02, 0.0, 0.01, 0.0);
    let load = ExternalLoad::paper();
    let opts = StaticsOptions::default();
    let model = Model::new(robot.clone(), g).unwrap();
    c.bench_function("pose evaluation: IK + Φx + det + OTS + forces", |b| {
        b.iter(|| {
            let k = PoseKinematics::new(black_box(&g), black_box(&x));
            let det = det4(&k.jacobian);
            let ots = ots_index(&k.jacobian);
            let f = actuator_forces(&robot, &k, &v, &load, &opts);
            black_box((det, ots, f))
        })
    });
    c.bench_function("pose evaluation, full report (PoseEvaluation)", |b| {
        b.iter(|| model.evaluate(black_box(&x), &v, &load, &opts).unwrap())
    });
    // Full inverse dynamics: every body's inertia at a velocity and acceleration (target 2 µs).
    let full = StaticsOptions {
        dynamics: Dynamics::Full,
        ..opts
    };
    let motion = PoseMotion {
        rate: v,
        acceleration: Pose::new(0.5, -0.3, 0.8, 0.4),
    };
    c.bench_function(
        "pose evaluation with full dynamics: IK + Φx + det + OTS + forces",
        |b| {
            b.iter(|| {
                let k = PoseKinematics::new(black_box(&g), black_box(&x));
                let det = det4(&k.jacobian);
                let ots = ots_index(&k.jacobian);
                let f = forces_and_det(&robot, &k, black_box(&motion), &load, &full);
                black_box((det, ots, f))
            })
        },
    );
}

fn local_solve(c: &mut Criterion) {
    let pr = problem("tr5", 11);
    let x0 = DesignSpace::seven()
        .project(&Geometry::preset("cf0").unwrap())
        .unwrap();
    c.bench_function("7-variable SLSQP solve, Tr5 from CF0, 11 via points", |b| {
        b.iter(|| Slsqp::default().minimize(black_box(&pr), black_box(&x0), 400))
    });
    let x = vec![0.38, 0.23, -0.06, 0.44, 0.32, 1.65, 1.08];
    let mut group = c.benchmark_group("problem values and exact gradients vs via points");
    for p in [11, 67, 150] {
        let pr = problem("tr5", p);
        group.bench_with_input(BenchmarkId::from_parameter(p), &pr, |b, pr| {
            b.iter(|| pr.values_and_gradients(black_box(&x)))
        });
    }
    group.finish();
}

fn dense_check(c: &mut Criterion) {
    let model = Model::preset("cf3").unwrap();
    let traj = builtin("tr7").unwrap();
    let samples = dense(&traj, DENSE_STEP_S).unwrap();
    assert_eq!(samples.len(), 2001);
    c.bench_function("dense check, 20 s at 100 Hz (2001 samples)", |b| {
        b.iter(|| {
            check(
                &model,
                &traj,
                black_box(&samples),
                &CheckOptions::of(&model),
            )
            .unwrap()
        })
    });
}

/// The wrench box's cost: the dense check with the capacity held over a box (the worst case per
/// limb and sample from the adjugate), against the target of 3 ms for a 20 s exercise.
fn dense_check_over_a_wrench_box(c: &mut Criterion) {
    let model = Model::preset("cf3").unwrap();
    let traj = builtin("tr7").unwrap();
    let samples = dense(&traj, DENSE_STEP_S).unwrap();
    let mut opts = CheckOptions::of(&model);
    opts.limits = opts.limits.with_capacity(model.robot()).unwrap();
    opts.limits.wrench_box =
        Some(WrenchBox::new([134.0, 0.0, 134.0, 5.0, 5.0, 5.0], WrenchFrame::Platform).unwrap());
    c.bench_function(
        "dense check over a wrench box, capacity held, 20 s at 100 Hz",
        |b| b.iter(|| check(&model, &traj, black_box(&samples), &opts).unwrap()),
    );
}

/// The dense check over a wrench box with full dynamics (target 3 ms for a 20 s exercise).
fn dense_check_with_full_dynamics(c: &mut Criterion) {
    let model = Model::preset("cf3").unwrap();
    let traj = builtin("tr7").unwrap();
    let samples = dense(&traj, DENSE_STEP_S).unwrap();
    let mut opts = CheckOptions::of(&model);
    opts.limits = opts.limits.with_capacity(model.robot()).unwrap();
    opts.limits.wrench_box =
        Some(WrenchBox::new([134.0, 0.0, 134.0, 5.0, 5.0, 5.0], WrenchFrame::Platform).unwrap());
    opts.statics.dynamics = Dynamics::Full;
    c.bench_function(
        "dense check over a wrench box with full dynamics, 20 s at 100 Hz",
        |b| b.iter(|| check(&model, &traj, black_box(&samples), &opts).unwrap()),
    );
}

fn multistart(c: &mut Criterion) {
    let robot = Robot::upv_3ups_rpu();
    let traj = builtin("tr5").unwrap();
    let mut group = c.benchmark_group("optimize Tr5 (7 variables) vs starts");
    group.sample_size(10);
    for starts in [1, 8, 32, 64] {
        let opts = OptimizeOptions::default().with_starts(starts);
        group.bench_with_input(BenchmarkId::from_parameter(starts), &opts, |b, opts| {
            b.iter(|| optimize(&robot, &traj, &DesignSpace::seven(), opts, &|| {}).unwrap())
        });
    }
    group.finish();
}

fn default_optimize(c: &mut Criterion) {
    let robot = Robot::upv_3ups_rpu();
    let mut group = c.benchmark_group("default optimize (7 variables, 160 starts) per exercise");
    group.sample_size(10);
    for name in ["tr1", "tr2", "tr3", "tr4", "tr5", "tr6", "tr7", "tr8"] {
        let traj = builtin(name).unwrap();
        group.bench_function(name, |b| {
            b.iter(|| {
                optimize(
                    &robot,
                    &traj,
                    &DesignSpace::seven(),
                    &OptimizeOptions::default(),
                    &|| {},
                )
                .unwrap()
            })
        });
    }
    group.finish();
}

fn buildable(c: &mut Criterion) {
    let robot = Robot::upv_3ups_rpu();
    let mut group = c.benchmark_group("buildable");
    group.sample_size(10);
    let mut opts = OptimizeOptions::default();
    opts.problem.limits = Some(Limits::profile(&robot, Profile::Lab));
    opts.problem.tolerance = Some(Tolerance::new(1.0, 0.5).unwrap());
    for name in ["tr1", "tr5", "tr7"] {
        let traj = builtin(name).unwrap();
        group.bench_function(
            BenchmarkId::new("optimize, lab profile, builds within 1 mm / 0.5 deg", name),
            |b| b.iter(|| optimize(&robot, &traj, &DesignSpace::seven(), &opts, &|| {}).unwrap()),
        );
    }
    let mut setup = StudySetup::new(None, MobileRule::Median).unwrap();
    setup.profile = Profile::Lab;
    setup.tolerance = Some(Tolerance::new(1.0, 0.5).unwrap());
    group.measurement_time(Duration::from_secs(60));
    group.bench_function("study, lab profile, builds within 1 mm / 0.5 deg", |b| {
        b.iter(|| run_study(&robot, &setup, &|_| {}).unwrap())
    });
    group.finish();
}

fn study(c: &mut Criterion) {
    let robot = Robot::upv_3ups_rpu();
    let full = StudySetup::new(None, MobileRule::Median).unwrap();
    // The paper's study: 7, 4 and 11 variables, without the buildable and catalogue columns.
    let mut paper = full.clone();
    paper.buildable = None;
    paper.catalogue = None;
    let mut group = c.benchmark_group("study");
    group
        .sample_size(10)
        .measurement_time(Duration::from_secs(40));
    group.bench_function(
        "two-stage study, 8 exercises x (7v + 4v + 11v), 64 starts, dense verification",
        |b| b.iter(|| run_study(&robot, &paper, &|_| {}).unwrap()),
    );
    // `pkm study` as it runs by default: every column, every certificate.
    group.bench_function(
        "the default study: 7v, 4v, 11v, buildable, catalogue row, certificates",
        |b| b.iter(|| run_study(&robot, &full, &|_| {}).unwrap()),
    );
    group.finish();
}

fn holes(c: &mut Criterion) {
    use pkm_core::holes::{search, Catalogue, HoleOptions};
    use pkm_core::workflow::plan;
    use std::sync::Arc;
    let robot = Arc::new(Robot::upv_3ups_rpu());
    let built = Catalogue::built();
    let opts = HoleOptions::of(&robot);
    let mut group = c.benchmark_group("holes");
    group
        .sample_size(10)
        .measurement_time(Duration::from_secs(10));
    for name in ["tr1", "tr2", "tr7"] {
        let traj = builtin(name).unwrap();
        group.bench_function(
            BenchmarkId::new(
                "exact search of the built catalogue (112,896 layouts)",
                name,
            ),
            |b| b.iter(|| search(&robot, &built, &traj, &opts, &|_, _| {}).unwrap()),
        );
    }
    let all: Vec<_> = ["tr1", "tr2", "tr3", "tr4", "tr5", "tr6", "tr7", "tr8"]
        .iter()
        .map(|n| builtin(n).unwrap())
        .collect();
    group.bench_function("plan of the eight exercises on the built catalogue", |b| {
        b.iter(|| plan(&robot, &built, &all, &opts, &|_| {}).unwrap())
    });
    group.finish();
}

/// Interval certification of tr7 (20 s) on its optimized layout, alone and under a tolerance;
/// and of a lab recording (20 s, 2,000 rows) under the lab profile.
fn certification(c: &mut Criterion) {
    use pkm_core::certify::{certify, CertifyOptions};
    let cf0 = Model::preset("cf0").unwrap();
    let tr7 = builtin("tr7").unwrap();
    let best = optimize(
        cf0.robot(),
        &tr7,
        &DesignSpace::seven(),
        &OptimizeOptions::default(),
        &|| {},
    )
    .unwrap();
    let model = cf0.with_geometry(best.geometry).unwrap();
    let mut group = c.benchmark_group("certify");
    group.sample_size(10);
    let opts = CertifyOptions::new(CheckOptions::of(&model));
    group.bench_function("tr7 on its optimized layout, every instant", |b| {
        b.iter(|| assert!(certify(&model, &tr7, &opts).unwrap().certified))
    });
    let mut tol = opts.clone();
    tol.tolerance = Some(Tolerance::new(1.0, 0.5).unwrap());
    group.bench_function(
        "tr7 on its optimized layout, every build within 1 mm / 0.5 deg",
        |b| b.iter(|| certify(&model, &tr7, &tol).unwrap()),
    );
    let lab = std::path::Path::new(env!("CARGO_MANIFEST_DIR"))
        .join("../../../shared/data/upv-lab/ref_cart_TRR8_CF1_V1.txt");
    if let Ok(t) = pkm_core::trajectory::Trajectory::from_file(&lab) {
        let cf1 = Model::preset("cf1").unwrap();
        let mut o = CheckOptions::of(&cf1);
        o.limits = Limits::profile(cf1.robot(), Profile::Lab);
        let opts = CertifyOptions::new(o);
        group.bench_function("lab recording TRR8 on cf1, lab profile", |b| {
            b.iter(|| certify(&cf1, &t, &opts).unwrap())
        });
    }
    group.finish();
}

/// A 10-minute session at 100 Hz (60,001 samples): knee extension 90° → 80° at 10 °/s with 2 s
/// holds, repeated; every sample solved on the leg model, then turned into a trajectory.
fn exercise_generation(c: &mut Criterion) {
    use pkm_core::exercise::{generate, Kind, Patient, Prescription};
    let patient = Patient::example();
    let mut p = Prescription::new(Kind::KneeExtension);
    p.from_deg = Some(90.0);
    p.to_deg = Some(80.0);
    p.speed_deg_s = Some(10.0);
    p.hold_s = Some(2.0);
    // 2 s + reps × (2 × 1.875 s + 2 × 2 s) = 600 s.
    p.reps = Some(77);
    p.rest_s = Some(0.0);
    let ex = generate(&p, &patient).unwrap();
    assert!((ex.derived.duration_s - 598.75).abs() < 1e-9);
    let mut group = c.benchmark_group("exercise");
    group.sample_size(20);
    group.bench_function(
        "10-minute knee-extension session at 100 Hz, with its trajectory",
        |b| {
            b.iter(|| {
                let ex = generate(black_box(&p), &patient).unwrap();
                black_box(ex.trajectory().unwrap())
            })
        },
    );
    group.finish();
}

/// What `pkm serve` does for one slider move of its page: parse the check request (a layout's 11
/// numbers, a 20 s exercise at 100 Hz, the series for drawing), check, write the answer's JSON.
fn slider_move(c: &mut Criterion) {
    use pkm_core::request::CheckRequest;
    let body = r#"{"model": {"robot": "upv-3ups-rpu", "geometry_values": [0.4, 0.4, 0.4, 0.1,
        1.5707963, 0.7853982, 0.3, 0.3, 0.3, 0.8726646, 1.5707963]}, "exercise": {"name": "tr7"},
        "load": {"force": [45, 0, -45]}, "limits": {"profile": "paper"}, "series": 800}"#;
    let mut group = c.benchmark_group("serve");
    group.bench_function(
        "slider move: check request on a 20 s exercise at 100 Hz, with series, as JSON",
        |b| {
            b.iter(|| {
                let r: CheckRequest = serde_json::from_str(black_box(body)).unwrap();
                let a = r.run(&RunContext::new()).unwrap();
                black_box(serde_json::to_string(&a).unwrap())
            })
        },
    );
    group.finish();
}

/// `pkm session` on a one-hour recording at 100 Hz (every signal, 360,000 rows each): a slow
/// sway of the platform on CF1, written as the recorder writes it, read and analysed.
fn session_analysis(c: &mut Criterion) {
    use pkm_core::kinematics::Pose;
    use pkm_core::model::Model;
    use pkm_core::request::SessionRequest;
    use pkm_core::singularity::ots_index;
    use std::fmt::Write;
    let dir = std::env::temp_dir().join(format!("pkm_bench_session_{}", std::process::id()));
    std::fs::create_dir_all(&dir).unwrap();
    let m = Model::preset("cf1").unwrap();
    let rows = 360_000;
    let mut files: Vec<(&str, usize, String)> = [
        ("joint_position", 4),
        ("joint_velocity", 4),
        ("x_coord", 4),
        ("x_mocap", 4),
        ("ref_pose", 4),
        ("ref_pose_mod", 4),
        ("vc_des", 4),
        ("control_action", 4),
        ("ang_ots", 6),
        ("jac_det", 1),
    ]
    .into_iter()
    .map(|(n, w)| {
        let mut h = String::from("time_sec\ttime_nanosec");
        if w == 1 {
            h.push_str(&format!("\t{n}"));
        } else {
            for i in 0..w {
                h.push_str(&format!("\t{n}_{i}"));
            }
        }
        h.push('\n');
        (n, w, h)
    })
    .collect();
    for k in 0..rows {
        let t = k as f64 * 0.01;
        let pose = Pose::new(0.03 * (0.2 * t).sin(), 0.72, 0.2 * (0.13 * t).sin(), 0.05);
        let kin = m.kinematics(&pose);
        let q = kin.lengths;
        let det = pkm_core::linalg::det4(&kin.jacobian);
        let ots = ots_index(&kin.jacobian).min_deg;
        let (s, ns) = (1_600_000_000 + k / 100, (k % 100) * 10_000_000 + 1234);
        for (name, _, text) in files.iter_mut() {
            let _ = write!(text, "{s}\t{ns}");
            let vals: Vec<f64> = match *name {
                "x_coord" => pose.iter().copied().collect(),
                "x_mocap" => pose.iter().map(|v| v + 1e-4).collect(),
                "ang_ots" => vec![ots, 40.0, 50.0, 60.0, 70.0, 80.0],
                "jac_det" => vec![det],
                "vc_des" | "joint_velocity" => vec![0.0; 4],
                "control_action" => vec![0.5, 0.6, 0.7, 0.1],
                _ => q.iter().copied().collect(),
            };
            for v in vals {
                let _ = write!(text, "\t{v:.6}");
            }
            text.push('\n');
        }
    }
    for (name, _, text) in &files {
        std::fs::write(dir.join(format!("{name}.txt")), text).unwrap();
    }
    let request = SessionRequest {
        dir: dir.clone(),
        ..SessionRequest::default()
    };
    let mut group = c.benchmark_group("session");
    group.sample_size(10);
    group.bench_function("one hour at 100 Hz, every signal: read and analyse", |b| {
        b.iter(|| black_box(request.run(&pkm_core::request::RunContext::new()).unwrap()))
    });
    group.finish();
    std::fs::remove_dir_all(&dir).ok();
}

criterion_group!(
    benches,
    session_analysis,
    slider_move,
    exercise_generation,
    certification,
    holes,
    pose_evaluation,
    local_solve,
    dense_check,
    dense_check_over_a_wrench_box,
    dense_check_with_full_dynamics,
    multistart,
    study,
    buildable,
    default_optimize
);
criterion_main!(benches);
