//! Regression tests of the second hardening pass: each asserts the corrected value.

use crate::common::{lab_file, pkm, pkm_fails, pkm_json};

#[test]
fn forward_kinematics_wraps_angles_and_compares_modes_on_wrapped_angles() {
    // A guess one turn away reaches the level pose: θ wrapped to 0, the working mode.
    let j = pkm_json(
        &[
            "fk",
            "--lengths",
            "0.707107,0.745754,0.755178,0.715891",
            "--guess",
            "0,0.7,6.2,0",
            "--json",
        ],
        0,
    );
    let theta = j["pose"][2].as_f64().unwrap();
    assert!(theta.abs() < 1e-5, "θ = {theta}");
    assert_eq!(j["working_assembly_mode"], true);
    assert_eq!(j["same_assembly_mode_as_guess"], true);
    // 100 rad is refused, not solved as 5760°.
    pkm_fails(
        &[
            "fk",
            "--lengths",
            "0.707107,0.745754,0.755178,0.715891",
            "--guess",
            "0,0.7,100,0",
        ],
        2,
        "θ = 100 rad is outside ±2π",
    );
    // Continuation along the lab's joint file from a guess a turn away writes wrapped poses
    // that pkm (and the controller) read back: the lab's own poses.
    let Some(qinde) = lab_file("ref_qinde_TRR8_CF1_V1.txt") else {
        return;
    };
    let cart = lab_file("ref_cart_TRR8_CF1_V1.txt").unwrap();
    let d = std::env::temp_dir().join(format!("pkm-wrap-{}", std::process::id()));
    std::fs::create_dir_all(&d).unwrap();
    let rows: String = std::fs::read_to_string(&qinde)
        .unwrap()
        .lines()
        .take(200)
        .map(|l| format!("{l}\n"))
        .collect();
    let q = d.join("q200.txt");
    std::fs::write(&q, rows).unwrap();
    let p = d.join("p200.txt");
    let out = pkm(&[
        "fk",
        "--qinde",
        q.to_str().unwrap(),
        "--guess",
        "0,0.67,6.28,0",
        "--out",
        p.to_str().unwrap(),
    ]);
    assert_eq!(
        out.status.code(),
        Some(0),
        "{}",
        String::from_utf8_lossy(&out.stderr)
    );
    let written = std::fs::read_to_string(&p).unwrap();
    let lab = std::fs::read_to_string(&cart).unwrap();
    for (w, l) in written.lines().zip(lab.lines()).take(200) {
        let w: Vec<f64> = w.split_whitespace().map(|v| v.parse().unwrap()).collect();
        let l: Vec<f64> = l.split_whitespace().map(|v| v.parse().unwrap()).collect();
        for k in 0..4 {
            assert!((w[k] - l[k]).abs() < 1e-5, "{w:?} against {l:?}");
        }
    }
    let back = pkm(&["check", "--cart", p.to_str().unwrap()]);
    assert_eq!(
        back.status.code(),
        Some(0),
        "{}",
        String::from_utf8_lossy(&back.stderr)
    );
    std::fs::remove_dir_all(&d).ok();
}

#[test]
fn an_unknown_robot_is_refused_by_commands_that_did_not_read_it() {
    pkm_fails(
        &["--robot", "no-such-robot", "geometry", "list"],
        2,
        "neither a preset",
    );
}

#[test]
fn options_that_would_be_silently_ignored_are_refused() {
    pkm_fails(
        &["check", "tr1", "--builds", "10"],
        2,
        "the builds lie within a tolerance box",
    );
    pkm_fails(
        &["check", "tr1", "--tolerance", "0,0"],
        2,
        "0 mm and 0° is the nominal layout alone",
    );
    pkm_fails(
        &["--set", "R=0.3,R=0.35", "geometry", "show"],
        2,
        "'R=0.35' sets R1 again after 'R=0.3'",
    );
    pkm_fails(
        &["--set", "r1=0.2,Rm=0.25", "geometry", "show"],
        2,
        "'Rm=0.25' sets r1 again after 'r1=0.2'",
    );
    pkm_fails(&["--set", "", "geometry", "show"], 2, "no assignment");
    pkm_fails(
        &["--set", "R=0.3,,ds=0.1", "geometry", "show"],
        2,
        "an empty assignment",
    );
    // Distinct variables still combine.
    let j = pkm_json(
        &[
            "--set",
            "R=0.3,ds=0.1,r2=0.25",
            "geometry",
            "show",
            "--json",
        ],
        0,
    );
    assert_eq!(j["geometry"][0], 0.3);
    assert_eq!(j["geometry"][3], 0.1);
    assert_eq!(j["geometry"][7], 0.25);
}

fn temp_file(name: &str, text: &str) -> std::path::PathBuf {
    let dir = std::env::temp_dir().join(format!("pkm-hardening-{}-{name}", std::process::id()));
    std::fs::create_dir_all(&dir).unwrap();
    let path = dir.join(name);
    std::fs::write(&path, text).unwrap();
    path
}

#[test]
fn negative_zeros_never_reach_a_message() {
    let out = pkm(&[
        "--geometry",
        "cf1",
        "check",
        "tr1",
        "--tolerance",
        "-0,0.5",
        "--stroke-margin-mm",
        "-0",
    ]);
    let text = String::from_utf8_lossy(&out.stdout);
    assert!(text.contains("±0 mm / ±0.5°"), "{text}");
    assert!(!text.contains("-0 mm") && !text.contains("±-0"), "{text}");
    let out = pkm(&[
        "--geometry",
        "cf1",
        "pose",
        "--pose",
        "0,0.7,0,0",
        "--wrench-box",
        "-0,0,1,0,0,0",
    ]);
    let text = String::from_utf8_lossy(&out.stdout);
    assert!(text.contains("±(0, 0, 1) N"), "{text}");
}

#[test]
fn an_unwritable_output_directory_is_refused_before_the_work() {
    let start = std::time::Instant::now();
    pkm_fails(
        &["holes", "tr1", "--out", "/proc/nonexist/holes"],
        2,
        "--out: cannot create",
    );
    pkm_fails(
        &["study", "--out", "/proc/nonexist/study"],
        2,
        "--out: cannot create",
    );
    // Both before any search: a study takes seconds, this a fraction of one.
    assert!(start.elapsed().as_secs_f64() < 5.0);
    let file = temp_file("a-file", "x");
    pkm_fails(
        &["holes", "tr1", "--out", file.to_str().unwrap()],
        2,
        "is a file, not a directory",
    );
}

#[test]
fn a_recording_with_implausible_speeds_is_refused() {
    // Rows 1 µs apart moving 1 mm each: 1000 m/s, friction in kilonewtons.
    let rows: String = (0..50)
        .map(|k| format!("{} {} 0.7 0 0\n", k as f64 * 1e-6, k as f64 * 1e-3))
        .collect();
    let file = temp_file("fast.txt", &rows);
    pkm_fails(
        &["--geometry", "cf1", "check", file.to_str().unwrap()],
        2,
        "not a plausible exercise (at most 10)",
    );
    // The same rows 10 ms apart are an exercise (0.1 m/s).
    let rows: String = (0..50)
        .map(|k| format!("{} {} 0.7 0 0\n", k as f64 * 1e-2, k as f64 * 1e-3))
        .collect();
    let file = temp_file("slow.txt", &rows);
    let out = pkm(&["--geometry", "cf1", "check", file.to_str().unwrap()]);
    assert!(
        matches!(out.status.code(), Some(0 | 1)),
        "{}",
        String::from_utf8_lossy(&out.stderr)
    );
}

#[test]
fn control_characters_in_names_are_refused() {
    let catalogue = temp_file(
        "catalogue.toml",
        "name = \"holes\\u001b[31m red\"\n[base]\nlimb1 = [0.40]\nlimb2 = [[0.40, 50]]\nlimb3 = [[0.40, 40]]\n\
         limb4 = [0.0]\n[mobile]\nlimb1 = [0.20]\nlimb2 = [[0.20, 30]]\nlimb3 = [[0.20, 40]]\n",
    );
    pkm_fails(
        &["holes", "tr1", "--catalogue", catalogue.to_str().unwrap()],
        2,
        "name: holds the control character U+001B",
    );
    let mut toml = pkm_core::trajectory::builtin_toml("tr1").unwrap();
    toml = toml.replacen("name = \"tr1\"", "name = \"tr1\\u0000\"", 1);
    assert!(toml.contains("\\u0000"), "{toml}");
    let traj = temp_file("traj.toml", &toml);
    pkm_fails(
        &["check", traj.to_str().unwrap()],
        2,
        "name: holds the control character U+0000",
    );
}

#[test]
fn radians_typed_for_degrees_are_refused() {
    pkm_fails(
        &[
            "plot",
            "map",
            "tr1",
            "--orientation",
            "20,10",
            "--out",
            "/tmp/never.svg",
        ],
        2,
        "--orientation: 20 rad is outside ±2π",
    );
    pkm_fails(
        &[
            "plot",
            "map",
            "tr1",
            "--orientation",
            "1e300,0",
            "--out",
            "/tmp/never.svg",
        ],
        2,
        "1e300 rad",
    );
    pkm_fails(
        &["--joint-limits", "0.785,0.785,0.785,1.571", "check", "tr1"],
        2,
        "look like radians (45.0, 45.0, 45.0, 90.0 in degrees)",
    );
    // Degrees are taken.
    let v = pkm_json(
        &[
            "--joint-limits",
            "38,38,38,90",
            "--geometry",
            "cf1",
            "check",
            "tr1",
            "--json",
        ],
        0,
    );
    assert_eq!(
        v["limits"]["max_joint_angle_deg"],
        serde_json::json!([38.0, 38.0, 38.0, 90.0])
    );
}

#[test]
fn a_study_file_with_degrees_for_radians_names_the_file_and_the_key_at_once() {
    let file = temp_file(
        "study.toml",
        "exercises = [\"tr1\"]\nstarts = 4\n[bounds]\nbeta_FD = [60, 120]\n",
    );
    let start = std::time::Instant::now();
    pkm_fails(
        &[
            "study",
            "--file",
            file.to_str().unwrap(),
            "--catalogue",
            "none",
        ],
        2,
        "study.toml: bounds of beta_FD: 60 rad is outside ±2π",
    );
    assert!(start.elapsed().as_secs_f64() < 1.0);
}

/// A window of an exercise is judged against the whole exercise's det_ref: CF0 crosses
/// det Φx = 0 on Tr1 at t = 2.4 s, so exactly one side of the crossing runs opposite the
/// exercise's reference sign — before, each window took its own reference and both passed.
#[test]
fn a_window_is_judged_against_the_whole_exercises_reference_sign() {
    let window = |from: &str, to: &str| {
        let out = pkm(&[
            "--geometry",
            "cf0",
            "check",
            "tr1",
            "--from",
            from,
            "--to",
            to,
            "--json",
        ]);
        let v: serde_json::Value = serde_json::from_slice(&out.stdout).unwrap();
        let singular = v["violated"]
            .as_array()
            .unwrap()
            .iter()
            .any(|c| c["kind"] == "singularity");
        (
            out.status.code(),
            singular,
            v["limits"]["reference_det"].as_f64(),
        )
    };
    let (before, after) = (window("0", "2.3"), window("2.5", "10"));
    assert!(
        before.2.is_some() && before.2 == after.2,
        "{before:?} {after:?}"
    );
    assert_ne!(before.1, after.1, "exactly one side: {before:?} {after:?}");
    for (code, singular, _) in [before, after] {
        assert_eq!(code, Some(if singular { 1 } else { 0 }));
    }
}

/// A segment shorter than the step between samples gets a warning (the samples may step over
/// it); the certificate, which checks every instant, is the way to see it.
#[test]
fn a_segment_shorter_than_the_step_is_warned_about() {
    let toml = "name = \"jerk\"\n[start]\nx_m = 0.0\nz_m = 0.72\n\
                [[segment]]\nkind = \"line\"\nto_x_m = 0.02\nto_z_m = 0.72\nduration_s = 1.0\n\
                [[segment]]\nkind = \"line\"\nto_x_m = 0.25\nto_z_m = 0.72\nduration_s = 0.002\n\
                [[segment]]\nkind = \"line\"\nto_x_m = 0.02\nto_z_m = 0.72\nduration_s = 0.002\n\
                [[segment]]\nkind = \"line\"\nto_x_m = 0.04\nto_z_m = 0.72\nduration_s = 1.0\n";
    let file = temp_file("jerk.toml", toml);
    let out = pkm(&["--geometry", "cf1", "check", file.to_str().unwrap()]);
    let err = String::from_utf8_lossy(&out.stderr);
    assert!(
        err.contains("note: jerk: the segment from 1 to 1.002 s lasts 2.0 ms, less than the 10.0 ms between samples"),
        "{err}"
    );
    // A finer grid has no such note.
    let out = pkm(&[
        "--geometry",
        "cf1",
        "check",
        file.to_str().unwrap(),
        "--dt",
        "0.001",
    ]);
    assert!(!String::from_utf8_lossy(&out.stderr).contains("lasts"));
}

#[test]
fn a_mirrored_limb_angle_is_refused_as_catalogues_refuse_it() {
    pkm_fails(
        &[
            "--geometry-values",
            "0.4,0.4,0.4,0.15,-0.5,0.78,0.3,0.3,0.3,0.87,1.57",
            "check",
            "tr1",
        ],
        2,
        "geometry beta2: -0.5 rad (-28.6°) is outside [0, π]",
    );
    pkm_fails(
        &[
            "--geometry-values",
            "0.4,0.4,0.4,0.15,1.57,0.78,0.3,0.3,0.3,0.87,3.5",
            "check",
            "tr1",
        ],
        2,
        "geometry alpha3: 3.5 rad",
    );
}

/// Nineteen holes per anchor: 8.9e8 layouts, under the catalogues' 1e9 limit.
const NINETEEN_HOLES: &str = r#"name = "nineteen holes per anchor"
[base]
limb1 = { radii_m = [0.22, 0.235, 0.25, 0.265, 0.28, 0.295, 0.31, 0.325, 0.34, 0.355, 0.37, 0.385, 0.40, 0.415, 0.43, 0.445, 0.46, 0.475, 0.49] }
limb2 = { radii_m = [0.40], angles_deg = { from = 45, to = 135, step = 5 } }
limb3 = { radii_m = [0.40], angles_deg = { from = 0, to = 90, step = 5 } }
limb4 = { ds_m = [0.0, 0.0075, 0.015, 0.0225, 0.03, 0.0375, 0.045, 0.0525, 0.06, 0.0675, 0.075, 0.0825, 0.09, 0.0975, 0.105, 0.1125, 0.12, 0.1275, 0.135] }
[mobile]
limb1 = { radii_m = [0.15, 0.158, 0.166, 0.174, 0.182, 0.19, 0.198, 0.206, 0.214, 0.222, 0.23, 0.238, 0.246, 0.254, 0.262, 0.27, 0.278, 0.286, 0.294] }
limb2 = { radii_m = [0.30], angles_deg = { from = 0, to = 90, step = 5 } }
limb3 = { radii_m = [0.30], angles_deg = { from = 45, to = 135, step = 5 } }
"#;

#[test]
fn a_search_beyond_the_default_cap_is_refused_up_front_with_its_estimate() {
    let d = std::env::temp_dir().join(format!("pkm-cap-{}", std::process::id()));
    std::fs::create_dir_all(&d).unwrap();
    let file = d.join("nineteen.toml");
    std::fs::write(&file, NINETEEN_HOLES).unwrap();
    let f = file.to_str().unwrap();
    let start = std::time::Instant::now();
    let out = pkm(&["holes", "tr1", "--catalogue", f]);
    assert_eq!(out.status.code(), Some(2));
    let err = String::from_utf8_lossy(&out.stderr);
    // Said before the work (the per-limb pruning only): the count, the samples, the time.
    assert!(start.elapsed() < std::time::Duration::from_secs(5));
    assert!(
        err.contains("--max-layouts") && err.contains("6.578e8 layouts") && err.contains("8.939e8"),
        "{err}"
    );
    assert!(
        err.contains("over 1001 samples") && err.contains(" min on 2 cores"),
        "{err}"
    );
    // Plan searches each exercise under the same cap.
    pkm_fails(
        &["plan", "tr1,tr2", "--catalogue", f],
        2,
        "more than the cap of 2e7 layouts",
    );
    // The cap's own domain, and suggest (which bounds its own searches) refuses it.
    pkm_fails(
        &["holes", "tr1", "--max-layouts", "0"],
        2,
        "--max-layouts: the layout cap must be between 1 and 1e9",
    );
    pkm_fails(
        &["holes", "tr1", "--max-layouts", "2e9"],
        2,
        "between 1 and 1e9",
    );
    pkm_fails(
        &["holes", "tr1", "--suggest", "--max-layouts", "1e8"],
        2,
        "max-layouts",
    );
    // Under the cap the built catalogue runs as before.
    let j = pkm_json(
        &[
            "holes",
            "tr1",
            "--max-layouts",
            "112896",
            "--no-continuous",
            "--json",
        ],
        0,
    );
    assert_eq!(j["feasible"], 81282);
    pkm_fails(
        &["holes", "tr1", "--max-layouts", "1000"],
        2,
        "would examine",
    );
    std::fs::remove_dir_all(&d).ok();
}

#[test]
fn certify_says_what_its_box_budget_allows_before_it_runs() {
    // Over builds the default budget allows minutes: said up front, with the rate's figure
    // (CF1 on Tr1 is then proven in 20 boxes).
    let out = pkm(&["certify", "tr1", "--tolerance", "1,0.5", "--json"]);
    let err = String::from_utf8_lossy(&out.stderr);
    assert_eq!(out.status.code(), Some(0), "{err}");
    let bound = pkm_core::certify::budget_seconds(2_000_000, true);
    assert!((bound - 2e6 / 6000.0).abs() < 1e-9);
    let said = format!(
        "allows up to about {} on 2 cores over the builds",
        pkm_core::text::duration(bound)
    );
    assert!(
        err.lines().next().is_some_and(|l| l.contains(&said)),
        "{err}"
    );
    // A budget over the certification's own cap is refused as the request's, before a word of
    // what it would allow.
    let out = pkm(&[
        "certify",
        "tr1",
        "--tolerance",
        "1,0.5",
        "--boxes",
        "1000000000",
    ]);
    let err = String::from_utf8_lossy(&out.stderr);
    assert_eq!(out.status.code(), Some(2), "{err}");
    assert!(
        err.contains("--boxes: must be between 1 and 100000000, got 1000000000")
            && !err.contains("box budget"),
        "{err}"
    );
    // A small budget, or one layout alone under the default, runs without the line.
    for args in [
        &[
            "certify",
            "tr1",
            "--profile",
            "lab",
            "--tolerance",
            "1,0.5",
            "--boxes",
            "1000",
            "--json",
        ][..],
        &["certify", "tr1", "--json"][..],
    ] {
        let out = pkm(args);
        let err = String::from_utf8_lossy(&out.stderr);
        assert!(!err.contains("box budget"), "{args:?}: {err}");
    }
}
