//! Full inverse dynamics at the command line and through the requests: the inertial share of the
//! forces, the energies, the check's "quasi-static valid to X %", and every search and proof
//! using the same forces (the core's own tests check the mechanics: power balance, Newton–Euler,
//! rest).

use crate::common::{pkm, pkm_fails, pkm_json};
use pkm_core::dynamics::Dynamics;
use pkm_core::model::Model;
use pkm_core::request::{Question, RunContext};
use pkm_core::statics::StaticsOptions;
use pkm_core::trajectory::{via_points, Trajectory};

fn numbers(v: &serde_json::Value) -> Vec<f64> {
    v.as_array()
        .unwrap_or_else(|| panic!("not an array: {v}"))
        .iter()
        .map(|x| x.as_f64().unwrap())
        .collect()
}

#[test]
fn pose_adds_the_inertial_share_under_full_dynamics_and_reports_the_energies() {
    let base = [
        "--geometry",
        "cf1",
        "pose",
        "--pose",
        "0.01,0.71,0.05,-0.03",
        "--velocity",
        "0.05,0.02,0.1,0.1",
        "--acceleration",
        "0.8,0.5,1,1",
        "--json",
    ];
    let quasi = pkm_json(&base, 0);
    let mut args = base.to_vec();
    args.extend(["--dynamics", "full"]);
    let full = pkm_json(&args, 0);
    assert_eq!(quasi["dynamics"], "quasi-static");
    assert_eq!(full["dynamics"], "full");
    let (fq, ff) = (numbers(&quasi["forces_N"]), numbers(&full["forces_N"]));
    let fi = numbers(&full["inertial_forces_N"]);
    assert_eq!(fi, numbers(&quasi["inertial_forces_N"]));
    for i in 0..4 {
        assert!(
            (ff[i] - fq[i] - fi[i]).abs() < 1e-9,
            "limb {}: {} = {} + {}?",
            i + 1,
            ff[i],
            fq[i],
            fi[i]
        );
        let share = full["inertial_share"][i].as_f64().unwrap();
        assert!((share - fi[i].abs() / ff[i].abs()).abs() < 1e-12);
    }
    // 0.8 m/s² on this robot asks about ten newtons of some limb (the issue's 13 N on 16 kg).
    let largest = fi.iter().fold(0.0f64, |a, b| a.max(b.abs()));
    assert!((5.0..40.0).contains(&largest), "{fi:?}");
    // T = ½·Σ m·v² + ½·ω·I·ω > 0, V from the CAD masses, alike under both models.
    let t = full["kinetic_energy_J"].as_f64().unwrap();
    assert!(t > 0.0 && t == quasi["kinetic_energy_J"].as_f64().unwrap());
    let m = Model::preset("cf1").unwrap();
    let k = m.kinematics(&nalgebra::Vector4::new(0.01, 0.71, 0.05, -0.03));
    let v = pkm_core::statics::potential_energy(m.robot(), &k, &StaticsOptions::default());
    assert!((full["potential_energy_J"].as_f64().unwrap() - v).abs() < 1e-9);
    // At rest the two models agree to the bit and inertia asks nothing.
    let rest = |d: &str| {
        pkm_json(
            &[
                "--geometry",
                "cf1",
                "pose",
                "--pose",
                "0.01,0.71,0.05,-0.03",
                "--dynamics",
                d,
                "--json",
            ],
            0,
        )
    };
    let (a, b) = (rest("quasi-static"), rest("full"));
    assert_eq!(a["forces_N"], b["forces_N"]);
    assert_eq!(numbers(&b["inertial_forces_N"]), vec![0.0; 4]);
    assert_eq!(b["kinetic_energy_J"].as_f64(), Some(0.0));
    // The text says which model the forces are from.
    let out = pkm(&args[..args.len() - 3]
        .iter()
        .chain(&["--dynamics", "full"])
        .copied()
        .collect::<Vec<_>>());
    let text = String::from_utf8_lossy(&out.stdout);
    assert!(
        text.contains("inertial (N)") && text.contains("full inverse dynamics"),
        "{text}"
    );
}

#[test]
fn bad_force_models_and_accelerations_are_refused_naming_the_option() {
    pkm_fails(
        &["pose", "--pose", "0,0.7,0,0", "--dynamics", "fast"],
        2,
        "--dynamics: 'fast' is not a force model",
    );
    pkm_fails(
        &["pose", "--pose", "0,0.7,0,0", "--acceleration", "0,1e9,0,0"],
        2,
        "acceleration",
    );
    pkm_fails(&["check", "tr1", "--dynamics", "inertial"], 2, "--dynamics");
    pkm_fails(&["study", "--dynamics", "nope"], 2, "--dynamics");
    let bad: Result<pkm_core::request::PoseRequest, _> =
        serde_json::from_str(r#"{"pose": [0, 0.7, 0, 0], "load": {"dynamics": "fast"}}"#);
    assert!(bad.is_err());
}

/// The lab's TRR8 recording on CF1: its accelerations (up to about 1 m/s² in the reference)
/// make inertia reach about 9 % of limb 1's largest force: the quasi-static check warns and says
/// by how much; under full dynamics the forces include it. The share is taken against the force
/// each check reports (its `max_abs_force_N`): 6.426 N of 68.74 N quasi-static on limb 1.
#[test]
fn check_says_whether_ignoring_inertia_is_safe() {
    let Some(trr8) = crate::common::lab_file("ref_cart_TRR8_CF1_V1.txt") else {
        return;
    };
    let file = trr8.to_str().unwrap();
    let check = |d: &str| {
        pkm_json(
            &[
                "--geometry",
                "cf1",
                "check",
                file,
                "--dynamics",
                d,
                "--json",
            ],
            0,
        )
    };
    let (quasi, full) = (check("quasi-static"), check("full"));
    let (iq, iff) = (&quasi["inertia"], &full["inertia"]);
    assert_eq!(iq["dynamics"], "quasi-static");
    assert_eq!(iff["dynamics"], "full");
    for (answer, i) in [(&quasi, iq), (&full, iff)] {
        let (share, inertial, force) = (
            numbers(&i["share"]),
            numbers(&i["max_abs_inertial_force_N"]),
            numbers(&answer["max_abs_force_N"]),
        );
        for l in 0..4 {
            let want = inertial[l] / force[l];
            assert!((share[l] - want).abs() < 1e-12, "limb {}: {share:?}", l + 1);
        }
    }
    let share = iq["largest_share"].as_f64().unwrap();
    assert_eq!(iq["limb"], 1);
    assert!((0.090..0.097).contains(&share), "{share}");
    assert_eq!(iq["quasi_static_valid"], false);
    assert_eq!(iq["threshold"].as_f64(), Some(0.05));
    // Inertia adds to the forces under full dynamics: the largest |force| moves.
    let (mq, mf) = (
        numbers(&quasi["max_abs_force_N"]),
        numbers(&full["max_abs_force_N"]),
    );
    assert!(
        mq.iter().zip(&mf).any(|(a, b)| (a - b).abs() > 1.0),
        "{mq:?} {mf:?}"
    );
    let text = |d: &str| {
        String::from_utf8_lossy(&pkm(&["--geometry", "cf1", "check", file, "--dynamics", d]).stdout)
            .into_owned()
    };
    let t = text("quasi-static");
    assert!(
        t.contains("inertia: at most") && t.contains("warning: inertia asks"),
        "{t}"
    );
    let t = text("full");
    assert!(
        t.contains("included (full dynamics)") && !t.contains("warning: inertia"),
        "{t}"
    );
    // A slow analytic exercise: quasi-static valid, no warning.
    let tr1 = pkm_json(&["--geometry", "cf1", "check", "tr1", "--json"], 0);
    assert_eq!(tr1["inertia"]["quasi_static_valid"], true);
    assert!(tr1["inertia"]["largest_share"].as_f64().unwrap() < 0.01);
}

/// The bored-hole search ranks by Σ F² at the via points: under full dynamics its objective is
/// the via points' forces with inertia, as the evaluation computes them one by one.
#[test]
fn the_hole_search_ranks_by_the_forces_of_full_dynamics() {
    let Some(mus12) = crate::common::lab_file("bio/mus12") else {
        return;
    };
    let dir = mus12.to_str().unwrap();
    let holes = |d: &str| {
        pkm_json(
            &[
                "holes",
                dir,
                "--robot",
                "upv-5p",
                "--profile",
                "lab",
                "--no-continuous",
                "--dynamics",
                d,
                "--json",
            ],
            0,
        )
    };
    let (quasi, full) = (holes("quasi-static"), holes("full"));
    let robot = std::sync::Arc::new(pkm_core::robot::Robot::upv_5p());
    let traj = Trajectory::resolve_for(dir, &robot).unwrap();
    let via = via_points(&traj, 11).unwrap();
    for (answer, dynamics) in [(&quasi, Dynamics::QuasiStatic), (&full, Dynamics::Full)] {
        let g: Vec<f64> = numbers(&answer["best"]["geometry"]);
        let m = Model::new(
            robot.clone(),
            pkm_core::robot::Geometry::from_array(g.try_into().unwrap()),
        )
        .unwrap();
        let opts = StaticsOptions {
            dynamics,
            ..StaticsOptions::default()
        };
        let direct: f64 = via
            .states
            .iter()
            .map(|s| {
                let f = m
                    .evaluate_state(s, &pkm_core::statics::ExternalLoad::paper(), &opts)
                    .unwrap()
                    .forces
                    .unwrap();
                f.dot(&f)
            })
            .sum();
        let reported = answer["best"]["objective_N2"].as_f64().unwrap();
        assert!(
            (reported - direct).abs() < 1e-9 * direct,
            "{dynamics}: holes {reported} against {direct}"
        );
    }
    assert_ne!(
        quasi["best"]["objective_N2"], full["best"]["objective_N2"],
        "inertia changes the objective"
    );
}

/// Optimize and certify use full dynamics when asked, and say so; the certificate's force
/// failure under full dynamics is where the dense check under full dynamics finds the limb over
/// its capacity.
#[test]
fn optimize_and_certify_use_full_dynamics_when_asked() {
    let o = pkm_json(
        &[
            "optimize",
            "tr8",
            "--starts",
            "8",
            "--capacity",
            "--dynamics",
            "full",
            "--json",
        ],
        0,
    );
    assert_eq!(o["check"]["statics"]["dynamics"], "full");
    let cert = |d: &str| {
        pkm_json(
            &[
                "--geometry",
                "cf1",
                "certify",
                "tr8",
                "--capacity",
                "--dynamics",
                d,
                "--json",
            ],
            1,
        )
    };
    let (cq, cf) = (cert("quasi-static"), cert("full"));
    assert_eq!(cf["statics"]["dynamics"], "full");
    let force_end = |c: &serde_json::Value| -> f64 {
        c["failures"]
            .as_array()
            .unwrap()
            .iter()
            .find(|f| f["kind"] == "force")
            .map(|f| f["t"][1].as_f64().unwrap())
            .expect("a force failure")
    };
    assert!(force_end(&cq) != force_end(&cf));
    // The dense check under full dynamics violates the force limit inside that failure only.
    let check = pkm_json(
        &[
            "--geometry",
            "cf1",
            "check",
            "tr8",
            "--capacity",
            "--dynamics",
            "full",
            "--json",
        ],
        1,
    );
    let end = force_end(&cf);
    let mut seen = 0;
    for v in check["limit_violations"].as_array().unwrap() {
        if v["constraint"]["kind"] == "force" {
            assert!(
                v["last_t"].as_f64().unwrap() <= end + 1e-9,
                "{v} after {end}"
            );
            seen += 1;
        }
    }
    assert!(
        seen > 0,
        "the dense check finds the force over the capacity too"
    );
}

/// The study under full dynamics records it, and each layout's check (and the catalogue's best)
/// is the check under full dynamics.
#[test]
fn the_study_runs_under_full_dynamics_and_records_it() {
    let dir = std::env::temp_dir().join(format!("pkm-dynamics-study-{}", std::process::id()));
    std::fs::create_dir_all(&dir).unwrap();
    let file = dir.join("study.toml");
    std::fs::write(&file, "exercises = [\"tr1\", \"tr8\"]\nstarts = 8\n").unwrap();
    let request = pkm_core::request::StudyRequest {
        file: Some(file.clone()),
        no_buildable: true,
        load: pkm_core::request::LoadSpec {
            dynamics: Some(Dynamics::Full),
            ..Default::default()
        },
        ..Default::default()
    };
    let answer = request.run(&RunContext::new()).unwrap();
    let v = serde_json::to_value(&answer).unwrap();
    assert_eq!(v["settings"]["options"]["statics"]["dynamics"], "full");
    for (name, e) in &answer.results.exercises {
        for o in [&e.seven, &e.four] {
            assert_eq!(o.check.statics.dynamics, Dynamics::Full, "{name}");
            assert_eq!(
                o.check.inertia.as_ref().map(|i| i.dynamics),
                Some(Dynamics::Full),
                "{name}"
            );
        }
    }
    let cli = pkm_json(
        &[
            "study",
            "--file",
            file.to_str().unwrap(),
            "--no-buildable",
            "--dynamics",
            "full",
            "--json",
        ],
        if answer.usable { 0 } else { 1 },
    );
    assert_eq!(
        cli["exercises"]["tr8"]["7v"]["objective_N2"],
        v["exercises"]["tr8"]["7v"]["objective_N2"]
    );
    std::fs::remove_dir_all(&dir).ok();
}
