//! `pkm check` and `pkm track`: the paper's Table 1 difficulties, the experiment of section 7.2,
//! Tr8-paper, the lab's recordings, and bad input.

use crate::common::{lab_file, pkm, pkm_fails, pkm_json};
use pkm_core::check::{check, track, CheckOptions, TrackOptions};
use pkm_core::model::Model;
use pkm_core::robot::GEOMETRY_PRESETS;
use pkm_core::trajectory::{builtin, dense, DENSE_STEP_S};
use pkm_core::{check::StrokeSide, Difficulty};
use serde_json::Value;

fn difficulties(v: &Value) -> Vec<String> {
    v["difficulties"]
        .as_array()
        .unwrap()
        .iter()
        .map(|d| d.as_str().unwrap().to_string())
        .collect()
}

#[test]
fn cf0_shows_the_difficulties_of_table_1() {
    let expected: [(&str, &[&str]); 8] = [
        ("tr1", &["singularity"]),
        ("tr2", &["singularity"]),
        ("tr3", &["stroke"]),
        ("tr4", &["singularity"]),
        ("tr5", &["stroke"]),
        ("tr6", &["singularity", "stroke"]),
        ("tr7", &["singularity", "stroke"]),
        ("tr8", &["singularity", "joint_angle"]),
    ];
    for (name, want) in expected {
        let v = pkm_json(&["check", name, "--geometry", "cf0", "--json"], 1);
        assert_eq!(difficulties(&v), want, "{name}");
        assert_eq!(v["feasible"], false);
        // Singular means det Φx changes sign, or vanishes (Tr4 starts exactly on CF0's
        // singular pose at xm = 0 and leaves it without a sign change).
        let crossed = !v["crossings"].as_array().unwrap().is_empty();
        let touches_zero = v["min_abs_det"].as_f64().unwrap() < 1e-9;
        assert_eq!(
            crossed || touches_zero,
            want.contains(&"singularity"),
            "{name}: crossings {}",
            v["crossings"]
        );
        if name == "tr4" {
            assert_eq!(v["t_min_abs_det"], 0.0);
        }
    }
}

#[test]
fn experiment_crosses_at_xm_zero_with_cf0_only() {
    let traj = builtin("tr1-experiment").unwrap();
    let samples = dense(&traj, DENSE_STEP_S).unwrap();
    let cf0 = Model::preset("cf0").unwrap();
    let cf1 = Model::preset("cf1").unwrap();
    let (r0, _) = check(&cf0, &traj, &samples, &CheckOptions::of(&cf0)).unwrap();
    assert_eq!(r0.crossings.len(), 2, "{:?}", r0.crossings);
    let c = &r0.crossings[0];
    assert!((c.t - 12.4).abs() < 0.01 && c.pose[0].abs() < 1e-6, "{c:?}");
    assert!(
        (r0.crossings[1].t - 32.6).abs() < 0.01,
        "{:?}",
        r0.crossings[1]
    );
    let (r1, _) = check(&cf1, &traj, &samples, &CheckOptions::of(&cf1)).unwrap();
    assert!(r1.crossings.is_empty());
    for r in [&r0, &r1] {
        let low = r
            .stroke_violations
            .iter()
            .find(|v| v.limb == 1 && v.side == StrokeSide::BelowMin)
            .expect("limb 1 short");
        assert_eq!(low.first_t, 0.0);
        assert!(r.difficulties.contains(&Difficulty::Stroke));
    }
    // Limb 1 at the first pose: 0.649 m with CF0, 0.633 m with CF1, against 0.6537 m.
    let first = |r: &pkm_core::check::CheckReport| {
        r.stroke_violations
            .iter()
            .find(|v| v.limb == 1)
            .unwrap()
            .limit_m
    };
    assert_eq!(first(&r0), 0.6537);
}

#[test]
fn tr8_paper_is_infeasible_for_every_builtin_geometry() {
    for g in &GEOMETRY_PRESETS {
        let v = pkm_json(&["check", "tr8-paper", "--geometry", g, "--json"], 1);
        assert_eq!(v["feasible"], false, "{g}");
        assert!(difficulties(&v).contains(&"stroke".to_string()), "{g}");
    }
}

#[test]
fn lab_recordings_near_and_away_from_the_singularity() {
    let (Some(vs), Some(vns), Some(trr6)) = (
        lab_file("ref_cart_TRR15_CF1_VS1.txt"),
        lab_file("ref_cart_TRR15_CF1_VNS1.txt"),
        lab_file("ref_cart_TRR6_CF3_VS1.txt"),
    ) else {
        return;
    };
    let v = pkm_json(
        &[
            "check",
            "--cart",
            vs.to_str().unwrap(),
            "--geometry",
            "cf1",
            "--json",
        ],
        0,
    );
    let min_ots = v["min_ots_deg"].as_f64().unwrap();
    assert!(min_ots < 0.5, "VS1 min OTS {min_ots}");
    assert!(!v["near_singular"].as_array().unwrap().is_empty());
    let v = pkm_json(
        &[
            "check",
            "--cart",
            vns.to_str().unwrap(),
            "--geometry",
            "cf1",
            "--json",
        ],
        0,
    );
    let min_ots = v["min_ots_deg"].as_f64().unwrap();
    assert!(min_ots >= 1.9, "VNS1 min OTS {min_ots}");
    let v = pkm_json(
        &[
            "check",
            "--cart",
            trr6.to_str().unwrap(),
            "--geometry",
            "cf3",
            "--json",
        ],
        0,
    );
    let stretches = v["near_singular"].as_array().unwrap();
    assert!(!stretches.is_empty());
    assert!(stretches[0]["min_ots_deg"].as_f64().unwrap() < 2.0);
    assert_eq!(v["samples"], 5201);
}

#[test]
fn qinde_files_enter_through_forward_kinematics() {
    let (Some(cart), Some(qinde)) = (
        lab_file("ref_cart_TRR8_CF1_V1.txt"),
        lab_file("ref_qinde_TRR8_CF1_V1.txt"),
    ) else {
        return;
    };
    let a = pkm_json(
        &[
            "check",
            "--cart",
            cart.to_str().unwrap(),
            "--geometry",
            "cf1",
            "--json",
        ],
        0,
    );
    let b = pkm_json(
        &[
            "check",
            "--qinde",
            qinde.to_str().unwrap(),
            "--geometry",
            "cf1",
            "--json",
        ],
        0,
    );
    assert_eq!(a["samples"], b["samples"]);
    // The joint file has 6 decimals: the poses from FK agree with the cart file to ~1e-5.
    let (oa, ob) = (
        a["min_ots_deg"].as_f64().unwrap(),
        b["min_ots_deg"].as_f64().unwrap(),
    );
    assert!((oa - ob).abs() < 0.05, "{oa} vs {ob}");
    let (da, db) = (
        a["min_abs_det"].as_f64().unwrap(),
        b["min_abs_det"].as_f64().unwrap(),
    );
    assert!((da - db).abs() < 1e-4, "{da} vs {db}");
}

#[test]
fn tracking_leaves_the_reference_at_the_crossing() {
    let traj = builtin("tr1-experiment").unwrap();
    let samples = dense(&traj, DENSE_STEP_S).unwrap();
    let r0 = track(
        &Model::preset("cf0").unwrap(),
        &samples,
        &TrackOptions::default(),
    )
    .unwrap();
    assert!(!r0.follows_reference);
    let d = r0.departure.as_ref().unwrap();
    assert!((d.t - 12.4).abs() < 0.05, "departure at {}", d.t);
    let r1 = track(
        &Model::preset("cf1").unwrap(),
        &samples,
        &TrackOptions::default(),
    )
    .unwrap();
    assert!(
        r1.follows_reference && r1.max_deviation < 1e-8,
        "{}",
        r1.max_deviation
    );
    let v = pkm_json(
        &["track", "tr1-experiment", "--geometry", "cf0", "--json"],
        1,
    );
    assert_eq!(v["follows_reference"], false);
    let v = pkm_json(
        &["track", "tr1-experiment", "--geometry", "cf1", "--json"],
        0,
    );
    assert_eq!(v["follows_reference"], true);
}

#[test]
fn check_options_and_window() {
    let v = pkm_json(
        &[
            "check",
            "tr5",
            "--geometry",
            "cf3",
            "--samples",
            "11",
            "--json",
        ],
        0,
    );
    assert_eq!(v["samples"], 11);
    let v = pkm_json(
        &[
            "check",
            "tr1",
            "--geometry",
            "cf0",
            "--from",
            "3",
            "--to",
            "10",
            "--json",
        ],
        0,
    );
    assert_eq!(
        v["feasible"], true,
        "the crossing at 2.4 s lies outside the window"
    );
    assert_eq!(v["samples"], 701);
    // The answer says it judged a window, not the exercise: in the JSON and on stderr.
    assert_eq!(v["window_s"], serde_json::json!([3.0, 10.0]));
    let out = pkm(&[
        "check",
        "tr1",
        "--geometry",
        "cf0",
        "--from",
        "3",
        "--to",
        "10",
    ]);
    let said = String::from_utf8_lossy(&out.stderr);
    assert!(
        said.contains("checked over the window 3 to 10 s of the exercise's 10 s"),
        "{said}"
    );
    let whole = pkm_json(&["check", "tr1", "--json"], 0);
    assert!(whole.get("window_s").is_none());
    // A window shorter than the default step is checked at its ends, not refused for a --dt
    // nobody gave (and a window ending at the exercise's end within roundoff is the window).
    let short = pkm_json(&["check", "tr1", "--from", "9.99", "--json"], 0);
    assert_eq!(short["samples"], 2);
    let a = pkm_json(&["check", "tr5", "--geometry", "cf3", "--json"], 0);
    let b = pkm_json(
        &[
            "check",
            "tr5",
            "--geometry",
            "cf3",
            "--load",
            "0,0,0",
            "--json",
        ],
        0,
    );
    // The default load is the paper's F = (45, 0, −45) N, as in optimize: `--load 0,0,0` for none.
    assert_ne!(a["max_abs_force_N"], b["max_abs_force_N"]);
    let c = pkm_json(
        &[
            "check",
            "tr5",
            "--geometry",
            "cf3",
            "--load",
            "45,0,-45",
            "--json",
        ],
        0,
    );
    assert_eq!(a["max_abs_force_N"], c["max_abs_force_N"]);
    let out = pkm(&["check", "tr1", "--geometry", "cf0"]);
    let text = String::from_utf8_lossy(&out.stdout);
    assert!(
        text.contains("INFEASIBLE: singularity") && text.contains("t = 2.4000 s"),
        "{text}"
    );
}

#[test]
fn traj_list_and_show() {
    let v = pkm_json(&["traj", "list", "--json"], 0);
    assert_eq!(v.as_object().unwrap().len(), 10);
    assert_eq!(v["tr1-experiment"]["duration_s"], 45.0);
    let v = pkm_json(&["traj", "show", "tr5", "--json"], 0);
    assert!((v["duration_s"].as_f64().unwrap() - 0.1f64.hypot(0.1) / 0.02).abs() < 1e-9);
    assert!(v["definition_toml"]
        .as_str()
        .unwrap()
        .contains("kind = \"line\""));
    let out = pkm(&["traj", "show", "tr7"]);
    assert_eq!(out.status.code(), Some(0));
    assert!(String::from_utf8_lossy(&out.stdout).contains("[[segment]]"));
}

#[test]
fn bad_trajectory_input() {
    let dir = std::env::temp_dir().join(format!("pkm-badtraj-{}", std::process::id()));
    std::fs::create_dir_all(&dir).unwrap();
    let f = dir.join("bad_cart.txt");
    let p = f.to_str().unwrap();
    std::fs::write(&f, "0 0.7 0 0\n0 0.7 0\n").unwrap();
    pkm_fails(&["check", "--cart", p], 2, "bad_cart.txt:2: expected 4");
    std::fs::write(&f, "0 0.7 0 0\n0 0.7 zero 0\n").unwrap();
    pkm_fails(&["check", "--cart", p], 2, "bad_cart.txt:2: column 3");
    std::fs::write(&f, "0 0.7 0 0\nNaN 0.7 0 0\n").unwrap();
    pkm_fails(&["check", "--cart", p], 2, "bad_cart.txt:2: column 1");
    std::fs::write(&f, "0 0 0.7 0 0\n0 0 0.7 0 0\n").unwrap();
    pkm_fails(&["check", "--cart", p], 2, "does not increase");
    std::fs::write(&f, "").unwrap();
    pkm_fails(&["check", "--cart", p], 2, "no rows");
    // A pose that collapses a limb is rejected with the time.
    std::fs::write(&f, "0 0 0 0\n0 0.7 0 0\n").unwrap();
    pkm_fails(&["check", "--cart", p, "--geometry", "cf0"], 2, "t = 0 s");
    let t = dir.join("t.toml");
    let tp = t.to_str().unwrap();
    std::fs::write(&t, "[start]\nx_m = 0.0\nz_m = 0.7\n[[segment]]\nkind = \"line\"\nto_x_m = 0.0\nto_z_m = 0.7\nspeed_m_s = 0.02\n").unwrap();
    pkm_fails(&["check", tp], 2, "t.toml");
    std::fs::write(&t, "[start]\nx_m = 0.0\nz_m = 0.7\n").unwrap();
    pkm_fails(&["check", tp], 2, "t.toml");
    std::fs::write(
        &t,
        "[start]\nx_m = 0.0\nz_m = 0.7\nbogus = 1\n[[segment]]\nkind = \"hold\"\nduration_s = 1\n",
    )
    .unwrap();
    pkm_fails(&["check", tp], 2, "bogus");
    pkm_fails(&["check", "tr99"], 2, "tr1-experiment");
    pkm_fails(&["check"], 2, "no exercise");
    pkm_fails(&["check", "tr1", "--cart", p], 2, "only one of");
    pkm_fails(&["check", "tr1", "--dt", "0"], 2, "--dt");
    pkm_fails(&["check", "tr1", "--samples", "1"], 2, "at least 2");
    pkm_fails(&["check", "tr1", "--from", "5", "--to", "3"], 2, "window");
    pkm_fails(&["check", "tr1", "--load", "1,2"], 2, "--load");
    std::fs::remove_dir_all(&dir).ok();
}

/// The lab controller's near-singular thresholds per hole configuration: CF3 of the 3UPS-RPU is
/// flagged below |det Φx| = 0.005, every other layout below 0.015. Tr2 on CF3 reaches 0.0089:
/// within the controller's CF3 floor, and refused on a layout 1 mm off CF3.
#[test]
fn the_lab_profile_holds_each_configuration_to_its_own_near_singular_floor() {
    let cf3 = pkm_json(
        &[
            "--geometry",
            "cf3",
            "check",
            "tr2",
            "--profile",
            "lab",
            "--json",
        ],
        0,
    );
    assert_eq!(cf3["limits"]["min_abs_det"], 0.005);
    assert_eq!(cf3["limits"]["lab_criterion"]["min_abs_det"], 0.005);
    let d = cf3["min_abs_det"].as_f64().unwrap();
    assert!((0.005..0.015).contains(&d), "{d}");
    // The same 11 numbers typed out are CF3; 1 mm off R1 is another layout.
    let values = |r1: &str| {
        format!("{r1},0.3,0.3,0,0.0872664626,1.5707963268,0.2,0.2,0.2,1.2217304764,0.5235987756")
    };
    let typed = pkm_json(
        &[
            "--geometry-values",
            &values("0.3"),
            "check",
            "tr2",
            "--profile",
            "lab",
            "--json",
        ],
        0,
    );
    assert_eq!(typed["limits"]["min_abs_det"], 0.005);
    let off = pkm_json(
        &[
            "--geometry-values",
            &values("0.301"),
            "check",
            "tr2",
            "--profile",
            "lab",
            "--json",
        ],
        1,
    );
    assert_eq!(off["limits"]["min_abs_det"], 0.015);
    assert!(difficulties(&off).contains(&"near_singular".to_string()));
    let cf1 = pkm_json(
        &[
            "--geometry",
            "cf1",
            "check",
            "tr1",
            "--profile",
            "lab",
            "--json",
        ],
        0,
    );
    assert_eq!(cf1["limits"]["min_abs_det"], 0.015);
    // The robot file states them and where they come from; read back, it keeps them.
    let shown = String::from_utf8(pkm(&["robot", "show"]).stdout).unwrap();
    assert!(
        shown.contains("[near_singular_by_layout.cf3]\nmin_abs_det = 0.005")
            && shown.contains("sing.yaml"),
        "{shown}"
    );
    let d = std::env::temp_dir().join(format!("pkm-sing-{}", std::process::id()));
    std::fs::create_dir_all(&d).unwrap();
    let file = d.join("robot.toml");
    std::fs::write(&file, &shown).unwrap();
    let again = pkm_json(
        &[
            "--robot",
            file.to_str().unwrap(),
            "--geometry",
            "cf3",
            "check",
            "tr2",
            "--profile",
            "lab",
            "--json",
        ],
        0,
    );
    assert_eq!(again["limits"]["min_abs_det"], 0.005);
    // A criterion for a configuration the robot does not have is refused, naming the field.
    std::fs::write(
        &file,
        shown.replace("near_singular_by_layout.cf3", "near_singular_by_layout.cf9"),
    )
    .unwrap();
    pkm_fails(
        &["--robot", file.to_str().unwrap(), "robot", "show"],
        2,
        "near_singular_by_layout.cf9: no hole configuration of that name",
    );
    // The 5p's det floor is pkm's own: its controller flags no pose.
    let five = String::from_utf8(pkm(&["--robot", "upv-5p", "robot", "show"]).stdout).unwrap();
    assert!(
        five.contains("near_singular_source = \"pkm's own"),
        "{five}"
    );
    std::fs::remove_dir_all(&d).ok();
}

/// The check states the gate's verdict in words, as the page shows it: FEASIBLE, NEAR SINGULAR
/// (usable, with the lab's near-singular stretches), INFEASIBLE (the nominal layout fails) and
/// NOT USABLE (it passes, a build within the tolerance does not: CF1 on Tr2 under lab within
/// ±8 mm / ±4°, whose nominal check is feasible).
#[test]
fn the_check_states_the_gates_verdict() {
    let cases: [(&[&str], i32, &str); 4] = [
        (&["--geometry", "cf1", "check", "tr1"], 0, "FEASIBLE"),
        (&["--geometry", "cf2", "check", "tr1"], 0, "NEAR SINGULAR"),
        (
            &["--geometry", "cf1", "check", "tr5", "--profile", "lab"],
            1,
            "INFEASIBLE",
        ),
        (
            &[
                "--geometry",
                "cf1",
                "check",
                "tr2",
                "--profile",
                "lab",
                "--tolerance",
                "8,4",
            ],
            1,
            "NOT USABLE",
        ),
    ];
    for (args, code, verdict) in cases {
        let v = pkm_json(&[args, &["--json"]].concat(), code);
        assert_eq!(v["verdict"], verdict, "{args:?}");
        match verdict {
            "NEAR SINGULAR" => assert!(!v["near_singular"].as_array().unwrap().is_empty()),
            "NOT USABLE" => {
                assert_eq!(v["feasible"], true);
                assert_eq!(v["reason"]["kind"], "build");
            }
            "INFEASIBLE" => assert_eq!(v["feasible"], false),
            _ => assert_eq!(v["usable"], true),
        }
    }
}
