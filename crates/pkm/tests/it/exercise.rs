//! `pkm exercise`: prescriptions at the command line keep the leg model exactly, become files
//! every command reads and the lab's controller files, and are checked; the refusals.

use crate::common::{lab_file, pkm, pkm_fails, pkm_json};
use pkm_core::exercise::{Patient, EXAMPLE_PATIENT_TOML};
use pkm_core::trajectory::Pose;
use std::path::PathBuf;

fn dir(name: &str) -> PathBuf {
    let d = std::env::temp_dir().join(format!("pkm-exercise-{}-{name}", std::process::id()));
    let _ = std::fs::remove_dir_all(&d);
    std::fs::create_dir_all(&d).unwrap();
    d
}

/// The example patient, and the same leg placed for a drawer at 25° (knee above the platform
/// origin at the home pose), left leg.
fn patient_files(d: &std::path::Path) -> (String, String) {
    let seated = d.join("seated.toml");
    std::fs::write(&seated, EXAMPLE_PATIENT_TOML).unwrap();
    let supine = d.join("supine.toml");
    std::fs::write(
        &supine,
        EXAMPLE_PATIENT_TOML
            .replace("hip_m = [0.45, 1.214]", "hip_m = [0.19, 1.622]")
            .replace("side = \"right\"", "side = \"left\""),
    )
    .unwrap();
    (seated.display().to_string(), supine.display().to_string())
}

fn numbers(v: &serde_json::Value) -> Vec<f64> {
    v.as_array()
        .unwrap_or_else(|| panic!("not an array: {v}"))
        .iter()
        .map(|x| x.as_f64().unwrap_or_else(|| panic!("not a number: {x}")))
        .collect()
}

#[test]
fn every_prescription_at_the_command_line_keeps_the_leg_model() {
    let d = dir("kinds");
    let (seated, supine) = patient_files(&d);
    let cases: Vec<(Vec<&str>, &str)> = vec![
        (
            vec![
                "knee-extension",
                "--from",
                "90",
                "--to",
                "80",
                "--speed",
                "10",
                "--hold",
                "2",
                "--reps",
                "3",
            ],
            seated.as_str(),
        ),
        (
            vec![
                "heel-slide",
                "--from",
                "90",
                "--to",
                "100",
                "--duration",
                "3",
                "--motion",
                "sinusoidal",
            ],
            seated.as_str(),
        ),
        (
            vec![
                "targets",
                "--angles",
                "85,80",
                "--hold",
                "5",
                "--speed",
                "10",
                "--motion",
                "trapezoidal",
                "--accel",
                "30",
            ],
            seated.as_str(),
        ),
        (
            vec![
                "tibial-rotation",
                "--knee",
                "25",
                "--from",
                "-15",
                "--to",
                "15",
                "--speed",
                "10",
            ],
            supine.as_str(),
        ),
        (
            vec![
                "drawer",
                "--knee",
                "25",
                "--shift-mm",
                "6",
                "--force",
                "134",
            ],
            supine.as_str(),
        ),
    ];
    for (args, patient_file) in cases {
        let patient = Patient::from_file(std::path::Path::new(patient_file)).unwrap();
        let mut a = vec!["exercise"];
        a.extend(&args);
        a.extend(["--patient", patient_file, "--json"]);
        let j = pkm_json(&a, 0);
        let s = &j["samples"];
        let t = numbers(&s["t"]);
        let knee = numbers(&s["knee_deg"]);
        let poses = s["pose"].as_array().unwrap();
        assert_eq!(t.len(), j["derived"]["samples"].as_u64().unwrap() as usize);
        assert_eq!(poses.len(), t.len());
        for (k, w) in t.windows(2).enumerate() {
            assert!((w[1] - w[0] - 0.01).abs() < 1e-12, "{args:?} step at {k}");
        }
        let drawer = args[0] == "drawer";
        for (k, x) in poses.iter().enumerate() {
            let x = numbers(x);
            let leg = patient.measure(&Pose::new(x[0], x[1], x[2], x[3]));
            if !drawer {
                assert!(leg.thigh_residual_m.abs() < 1e-9, "{args:?} at {}", t[k]);
                assert!((leg.knee_flexion.to_degrees() - knee[k]).abs() < 1e-9);
            }
        }
        let derived = &j["derived"];
        let peak = derived["peak_speed"].as_f64().unwrap();
        match args[0] {
            "drawer" => {
                // 6 mm over a 2 s minimum-jerk ramp: 1.875·6/2 mm/s.
                assert!((peak - 5.625).abs() < 1e-9, "{peak}");
                let f = s["force"].as_array().unwrap();
                assert_eq!(f.len(), t.len());
                let last_ramp = numbers(&f[250]);
                // Full force at the hold (t = 2..3 s): 134 N, posterior on the platform.
                assert!((last_ramp[0].hypot(last_ramp[1]) - 134.0).abs() < 1e-9);
                assert!(knee.iter().all(|k| (k - 25.0).abs() < 1e-12));
            }
            "heel-slide" => {
                // By duration: a 10° half-cosine in 3 s peaks at (π/2)·10/3 °/s.
                assert!((peak - std::f64::consts::FRAC_PI_2 * 10.0 / 3.0).abs() < 1e-9);
                assert!(s.get("force").is_none());
            }
            _ => assert!((peak - 10.0).abs() < 1e-6, "{args:?}: {peak}"),
        }
        if args[0] == "tibial-rotation" {
            // The left leg: ψ = −(internal rotation); it starts at 15° external.
            let psi0 = numbers(&poses[0])[3].to_degrees();
            assert!((psi0 - 15.0).abs() < 1e-9, "{psi0}");
        }
    }
    std::fs::remove_dir_all(&d).ok();
}

#[test]
fn a_five_line_prescription_becomes_a_file_every_command_reads() {
    let d = dir("file");
    let _ = patient_files(&d);
    let file = d.join("ke.toml");
    std::fs::write(
        &file,
        "kind = \"knee-extension\"\nfrom_deg = 90\nto_deg = 80\nspeed_deg_s = 10\n\
         patient = \"seated.toml\"\n",
    )
    .unwrap();
    let f = file.display().to_string();
    let out = d.join("ke_full.toml").display().to_string();
    let j = pkm_json(&["exercise", "run", &f, "--out", &out, "--json"], 0);
    assert_eq!(j["name"], "ke_full");
    // hold 1 s, sweep 1.875 s, hold, sweep, hold.
    assert!((j["derived"]["duration_s"].as_f64().unwrap() - 6.75).abs() < 1e-9);
    // The written file is self-contained (the patient inline) and is a trajectory file.
    let written = std::fs::read_to_string(&out).unwrap();
    assert!(
        written.contains("[patient]") && written.contains("hip_deg = 90.0"),
        "{written}"
    );
    let seated = d.join("seated.toml").display().to_string();
    let i = pkm_json(
        &["exercise", "inspect", &out, "--patient", &seated, "--json"],
        0,
    );
    assert_eq!(i["reachable"], true);
    assert!((i["knee_deg"]["min"].as_f64().unwrap() - 80.0).abs() < 1e-9);
    assert!((i["knee_deg"]["max"].as_f64().unwrap() - 90.0).abs() < 1e-9);
    assert!(i["max_abs_thigh_residual_m"].as_f64().unwrap() < 1e-9);
    for file in [&f, &out] {
        let c = pkm_json(&["check", file, "--geometry", "cf1", "--json"], 0);
        assert_eq!(c["samples"], 676);
        assert_eq!(c["feasible"], true);
    }
    let h = pkm_json(&["holes", &out, "--json"], 0);
    assert!(h["best"].is_object(), "{h}");
    let o = pkm(&["optimize", &out, "--json"]);
    assert!(matches!(o.status.code(), Some(0 | 1)), "{o:?}");
    let o: serde_json::Value = serde_json::from_slice(&o.stdout).unwrap();
    assert!(o["geometry"].is_array(), "{o}");
    std::fs::remove_dir_all(&d).ok();
}

#[test]
fn a_layout_that_cannot_run_it_gets_a_verdict_and_the_way_out() {
    let d = dir("verdict");
    let (seated, _) = patient_files(&d);
    let out = d.join("wide.toml").display().to_string();
    let o = pkm(&[
        "--geometry",
        "cf1",
        "exercise",
        "knee-extension",
        "--from",
        "90",
        "--to",
        "70",
        "--speed",
        "10",
        "--patient",
        &seated,
        "--check",
        "--out",
        &out,
    ]);
    let text = String::from_utf8_lossy(&o.stdout);
    assert_eq!(o.status.code(), Some(1), "{text}");
    assert!(text.contains("INFEASIBLE: joint_angle"), "{text}");
    assert!(
        text.contains(&format!("pkm holes {out}")) && text.contains(&format!("pkm optimize {out}")),
        "{text}"
    );
    let j = pkm_json(
        &[
            "--geometry",
            "cf1",
            "exercise",
            "run",
            &out,
            "--check",
            "--json",
        ],
        1,
    );
    assert_eq!(j["check"]["usable"], false);
    let reason = &j["check"]["reason"];
    assert_eq!(reason["constraint"], "limb 3 joint angle", "{reason}");
    assert_eq!(reason["kind"], "nominal");
    // The same crossing as with a 2 s first hold (4.40 s), one second earlier.
    assert!(
        (reason["t"].as_f64().unwrap() - 3.40).abs() < 0.011,
        "{reason}"
    );
    std::fs::remove_dir_all(&d).ok();
}

#[test]
fn lab_files_and_a_report_for_the_controller() {
    let d = dir("lab");
    let (_, supine) = patient_files(&d);
    let lab = d.join("lab").display().to_string();
    let report = d.join("report").display().to_string();
    let o = pkm(&[
        "--geometry",
        "cf1",
        "exercise",
        "drawer",
        "--knee",
        "25",
        "--shift-mm",
        "6",
        "--force",
        "134",
        "--patient",
        &supine,
        "--lab",
        &lab,
        "--report",
        &report,
    ]);
    let text = String::from_utf8_lossy(&o.stdout);
    assert_eq!(
        o.status.code(),
        Some(0),
        "{text} {}",
        String::from_utf8_lossy(&o.stderr)
    );
    let read = |f: &str| std::fs::read_to_string(d.join("lab").join(f)).unwrap();
    let cart = read("ref_cart_drawer_cf1.txt");
    let qinde = read("ref_qinde_drawer_cf1.txt");
    let force = read("ref_Fent_drawer_cf1.txt");
    assert_eq!(cart.lines().count(), 501);
    assert_eq!(qinde.lines().count(), 501);
    assert_eq!(force.lines().count(), 501);
    // At the hold the patient pushes the boot back with 134 N (Fx, Fz columns).
    let row: Vec<f64> = force
        .lines()
        .nth(250)
        .unwrap()
        .split_whitespace()
        .map(|v| v.parse().unwrap())
        .collect();
    assert!((row[0].hypot(row[1]) - 134.0).abs() < 1e-5, "{row:?}");
    // The joint file is the inverse kinematics of the pose file.
    let m = pkm_core::request::ModelSpec {
        layout: Some(pkm_core::request::LayoutSource::Preset("cf1".into())),
        ..Default::default()
    }
    .model()
    .unwrap();
    for (c, q) in cart.lines().zip(qinde.lines()).step_by(50) {
        let x: Vec<f64> = c.split_whitespace().map(|v| v.parse().unwrap()).collect();
        let l: Vec<f64> = q.split_whitespace().map(|v| v.parse().unwrap()).collect();
        let k = m.kinematics(&Pose::new(x[0], x[1], x[2], x[3]));
        for (i, li) in l.iter().enumerate() {
            assert!((k.lengths[i] - li).abs() < 1e-6);
        }
    }
    let page = std::fs::read_to_string(d.join("report").join("report.html")).unwrap();
    assert!(page.contains("drawer_knee.svg") && page.contains("knee and hip flexion"));
    assert!(d.join("report").join("drawer_knee.svg").exists());
    std::fs::remove_dir_all(&d).ok();
}

#[test]
fn refusals_name_the_reason() {
    let d = dir("refusals");
    let (seated, _) = patient_files(&d);
    pkm_fails(&["exercise", "varus-valgus", "--angle", "5"], 2, "2T2R");
    pkm_fails(&["exercise", "axial-translation"], 2, "|K - H| = Lf");
    // The knee flexes past what the leg can reach with the foot's height held.
    pkm_fails(
        &[
            "exercise",
            "heel-slide",
            "--from",
            "90",
            "--to",
            "150",
            "--speed",
            "10",
            "--patient",
            &seated,
        ],
        2,
        "the leg cannot reach the prescription at t = 7.09 s",
    );
    pkm_fails(
        &[
            "exercise",
            "knee-extension",
            "--from",
            "90",
            "--to",
            "80",
            "--speed",
            "10",
        ],
        2,
        "--patient FILE is required",
    );
    pkm_fails(
        &[
            "exercise",
            "knee-extension",
            "--from",
            "90",
            "--to",
            "170",
            "--speed",
            "10",
            "--patient",
            &seated,
        ],
        2,
        "--to must be in [0, 160]",
    );
    pkm_fails(
        &[
            "--geometry",
            "cf2",
            "exercise",
            "knee-extension",
            "--from",
            "90",
            "--to",
            "80",
            "--speed",
            "10",
            "--patient",
            &seated,
        ],
        2,
        "--geometry names the layout of --check",
    );
    pkm_fails(
        &[
            "exercise",
            "knee-extension",
            "--from",
            "90",
            "--to",
            "80",
            "--speed",
            "10",
            "--patient",
            &seated,
            "--profile",
            "lab",
        ],
        2,
        "used by --check, --lab and --report only",
    );
    pkm_fails(
        &[
            "exercise",
            "targets",
            "--angles",
            "85,80",
            "--speed",
            "10",
            "--motion",
            "trapezoidal",
            "--accel",
            "2",
            "--patient",
            &seated,
        ],
        2,
        "never reaches",
    );
    pkm_fails(
        &[
            "exercise",
            "targets",
            "--angles",
            "85,x",
            "--speed",
            "10",
            "--patient",
            &seated,
        ],
        2,
        "--angles: 'x' is not a number",
    );
    pkm_fails(
        &[
            "exercise",
            "drawer",
            "--knee",
            "25",
            "--shift-mm",
            "6",
            "--force",
            "134",
            "--patient",
            &seated,
            "--check",
            "--load",
            "10,0,0",
        ],
        2,
        "force",
    );
    // Degrees typed as radians: generated, with a warning naming the flags.
    let o = pkm(&[
        "exercise",
        "knee-extension",
        "--from",
        "1.57",
        "--to",
        "0.5",
        "--speed",
        "10",
        "--patient",
        &seated,
    ]);
    let err = String::from_utf8_lossy(&o.stderr);
    assert_eq!(o.status.code(), Some(0), "{err}");
    assert!(
        err.contains("--from = 1.57") && err.contains("typed in radians"),
        "{err}"
    );
    // A huge duration is said in scientific notation, not 300 digits.
    pkm_fails(
        &[
            "exercise",
            "knee-extension",
            "--from",
            "90",
            "--to",
            "80",
            "--speed",
            "1e-300",
            "--patient",
            &seated,
        ],
        2,
        "more than the 720000 allowed",
    );
    let o = pkm(&[
        "exercise",
        "knee-extension",
        "--from",
        "90",
        "--to",
        "80",
        "--speed",
        "1e-300",
        "--patient",
        &seated,
    ]);
    assert!(String::from_utf8_lossy(&o.stderr).len() < 200);
    let bad = d.join("bad.toml");
    std::fs::write(&bad, "kind = \"knee-extension\"\nfrom_deg = 90\nto_deg = 80\nspeed_deg_s = 10\nshift_mm = 3\npatient = \"seated.toml\"\n").unwrap();
    pkm_fails(
        &["check", &bad.display().to_string()],
        2,
        "shift_mm does not apply to a knee-extension",
    );
    std::fs::remove_dir_all(&d).ok();
}

#[test]
fn inspect_reads_the_lab_recordings_without_nan() {
    let d = dir("inspect");
    let (seated, _) = patient_files(&d);
    for (name, robot) in [
        ("bio/mus12", "upv-5p"),
        ("bio/ramp", "upv-5p"),
        ("ref_cart_TRR8_CF1_V1.txt", "upv-3ups-rpu"),
        ("ref_cart_TRR15_CF1_VS1.txt", "upv-3ups-rpu"),
        ("ref_cart_TRR6_CF3_VS1.txt", "upv-3ups-rpu"),
    ] {
        let Some(path) = lab_file(name) else { continue };
        let p = path.display().to_string();
        let mut args = vec![
            "--robot",
            robot,
            "exercise",
            "inspect",
            "--patient",
            &seated,
            "--json",
            "--series",
        ];
        if path.is_dir() {
            args.extend(["--lab-dir", &p]);
        } else {
            args.push(&p);
        }
        let i = pkm_json(&args, 0);
        let n = i["samples"].as_u64().unwrap() as usize;
        for key in [
            "knee_deg",
            "hip_deg",
            "tibial_rotation_deg",
            "thigh_residual_m",
        ] {
            let v = numbers(&i["series"][key]);
            assert_eq!(v.len(), n);
            assert!(v.iter().all(|x| x.is_finite()), "{name} {key}");
        }
        assert!(i["max_abs_thigh_residual_m"].as_f64().unwrap().is_finite());
        // The example leg does not fit the lab's recordings: reported, not hidden.
        assert_eq!(i["reachable"], false, "{name}");
        assert!(i["unreachable_samples"].as_u64().unwrap() > 0);
    }
    std::fs::remove_dir_all(&d).ok();
}

/// A fast sweep under full dynamics: the exercise carries the prescription's exact
/// accelerations, not a filter's, so the capacity test does not depend on the rate. A 10°
/// minimum-jerk knee extension at 55 °/s needs 144.6 N on limb 2 of CF1 (capacity 142.31 N);
/// the smoothed accelerations of a 100 Hz recording made it 139.2 N and CERTIFIED.
#[test]
fn a_fast_sweep_is_judged_on_its_exact_accelerations_at_any_rate() {
    let d = dir("fast-sweep");
    let (seated, _) = patient_files(&d);
    let mut peaks = Vec::new();
    for rate in ["100", "1000"] {
        let file = d.join(format!("f55-{rate}.toml")).display().to_string();
        let out = pkm(&[
            "exercise",
            "knee-extension",
            "--from",
            "90",
            "--to",
            "80",
            "--speed",
            "55",
            "--patient",
            &seated,
            "--rate",
            rate,
            "--out",
            &file,
        ]);
        assert!(out.status.success(), "{out:?}");
        let check = pkm_json(
            &[
                "--geometry",
                "cf1",
                "check",
                &file,
                "--capacity",
                "--dynamics",
                "full",
                "--json",
            ],
            1,
        );
        let limb2 = numbers(&check["max_abs_force_N"])[1];
        assert!((limb2 - 144.6).abs() < 0.5, "{rate} Hz: limb 2 {limb2} N");
        peaks.push(limb2);
        let cert = pkm_json(
            &[
                "--geometry",
                "cf1",
                "certify",
                &file,
                "--capacity",
                "--dynamics",
                "full",
                "--json",
            ],
            1,
        );
        assert_eq!(cert["certified"], false, "{rate} Hz: {cert}");
        let failure = &cert["failures"][0];
        assert_eq!(failure["kind"], "force", "{cert}");
        assert_eq!(failure["limb"], 2, "{cert}");
    }
    assert!((peaks[0] - peaks[1]).abs() < 0.3, "{peaks:?}");
}

/// A sweep given by its duration is held to the same speed cap as one given by its speed.
#[test]
fn a_duration_cannot_buy_a_speed_over_the_cap() {
    let d = dir("duration-cap");
    let (seated, _) = patient_files(&d);
    let out = pkm(&[
        "exercise",
        "knee-extension",
        "--from",
        "90",
        "--to",
        "80",
        "--duration",
        "0.001",
        "--patient",
        &seated,
    ]);
    let err = String::from_utf8_lossy(&out.stderr);
    assert_eq!(out.status.code(), Some(2), "{err}");
    // 1.875 · 10° / 0.001 s = 18,750 °/s; 1.875 · 10° / 360 °/s = 0.052 s is the shortest.
    for needle in [
        "--duration = 0.001 s",
        "18750.0 °/s",
        "360 °/s",
        "at least 0.052 s",
    ] {
        assert!(err.contains(needle), "{needle}: {err}");
    }
}

/// A patient from height and mass: Winter's segment lengths (thigh 0.245 H, tibia 0.246 H),
/// Dempster's masses (shank 0.0465 M, foot 0.0145 M), the source named, seated for each robot
/// at its home pose, where the leg sits with the knee at 90° and the thigh horizontal; a knee
/// extension for that patient runs on each robot's default layout.
#[test]
fn a_patient_made_from_height_fits_each_robot_at_its_home_pose() {
    let d = dir("from-height");
    for robot in ["upv-3ups-rpu", "upv-5p"] {
        let file = d.join(format!("{robot}.toml"));
        let f = file.to_str().unwrap();
        let out = pkm(&[
            "--robot", robot, "exercise", "patient", "--height", "1.75", "--mass", "80", "--side",
            "left", "--out", f,
        ]);
        assert!(out.status.success(), "{out:?}");
        let text = std::fs::read_to_string(&file).unwrap();
        let p = Patient::from_toml_str(&text, f).unwrap();
        assert!((p.thigh_m - 0.245 * 1.75).abs() < 1e-6, "{}", p.thigh_m);
        assert!((p.tibia_m - 0.246 * 1.75).abs() < 1e-6, "{}", p.tibia_m);
        let m = p.mass.unwrap();
        assert!((m.shank_kg - 3.72).abs() < 1e-9 && (m.foot_kg - 1.16).abs() < 1e-9);
        assert_eq!(p.side.as_str(), "left");
        let source = p.source.as_deref().unwrap();
        assert!(
            source.contains("Winter") && source.contains("Dempster"),
            "{source}"
        );
        // The home pose the file states; the leg there: knee 90°, hip 90°, |K − H| = Lf.
        let z: f64 = text
            .split("home pose (0, ")
            .nth(1)
            .and_then(|r| r.split(' ').next())
            .unwrap()
            .parse()
            .unwrap();
        let leg = p.measure(&Pose::new(0.0, z, 0.0, 0.0));
        assert!(
            (leg.knee_flexion.to_degrees() - 90.0).abs() < 1e-3,
            "{robot}: {leg:?}"
        );
        assert!(
            (leg.hip_flexion.to_degrees() - 90.0).abs() < 1e-3,
            "{robot}: {leg:?}"
        );
        assert!(leg.thigh_residual_m.abs() < 1e-5, "{robot}: {leg:?}");
        // Every limb within its stroke there, by the robot's own inverse kinematics.
        let pose = pkm_json(
            &[
                "--robot",
                robot,
                "pose",
                "--pose",
                &format!("0,{z},0,0"),
                "--json",
            ],
            0,
        );
        assert_eq!(
            numbers(&pose["stroke_excess_m"]),
            vec![0.0; 4],
            "{robot}: {pose}"
        );
        assert_eq!(pose["violated"], serde_json::json!([]), "{robot}: {pose}");
        // A knee extension for this patient runs on the robot's default layout.
        let out = pkm(&[
            "--robot",
            robot,
            "exercise",
            "knee-extension",
            "--from",
            "90",
            "--to",
            "80",
            "--speed",
            "10",
            "--patient",
            f,
            "--check",
        ]);
        let said = String::from_utf8_lossy(&out.stdout);
        assert_eq!(out.status.code(), Some(0), "{robot}: {said}");
        assert!(said.contains("verdict: FEASIBLE"), "{said}");
    }
    pkm_fails(
        &["exercise", "patient", "--mass", "80"],
        2,
        "--mass and --side describe",
    );
    for (args, said) in [
        (["--height", "3"], "--height: must be in [1, 2.3] m, got 3"),
        (
            ["--height", "NaN"],
            "--height: must be in [1, 2.3] m, got NaN",
        ),
        (
            ["--height", "-1.7"],
            "--height: must be in [1, 2.3] m, got -1.7",
        ),
        (
            ["--height", "1e308"],
            "--height: must be in [1, 2.3] m, got 1e308",
        ),
    ] {
        pkm_fails(&[&["exercise", "patient"][..], &args].concat(), 2, said);
    }
    pkm_fails(
        &["exercise", "patient", "--height", "1.75", "--mass", "-5"],
        2,
        "--mass: must be in [20, 250] kg, got -5",
    );
}

/// `pkm exercise reach` on the 5p's bored holes for a 1.75 m patient: the reach it answers is
/// checked independently — the exercise to 0.5° short of it, written as a file, runs on a layout
/// of the holes by `pkm holes`; 2° beyond it, none does (exit 1).
#[test]
fn the_reach_on_the_bored_holes_runs_short_of_it_and_not_beyond() {
    let d = dir("reach");
    let patient = d.join("p175.toml");
    let pf = patient.to_str().unwrap();
    let out = pkm(&[
        "--robot", "upv-5p", "exercise", "patient", "--height", "1.75", "--out", pf,
    ]);
    assert!(out.status.success(), "{out:?}");
    let base = ["--robot", "upv-5p", "exercise"];
    let sweep = ["--from", "90", "--speed", "10", "--patient", pf];
    let reach = pkm_json(
        &[
            &base[..],
            &["reach", "knee-extension"],
            &sweep,
            &["--catalogue", "built", "--json"],
        ]
        .concat(),
        0,
    );
    let r = reach["reach_deg"].as_f64().unwrap();
    // Knee extension from 90° goes down: short of the reach is above it.
    assert!(r < 90.0 && r > 0.0, "{reach}");
    assert!(
        reach["layout"].is_string() && reach["reason"].is_string(),
        "{reach}"
    );
    assert_eq!(numbers(&reach["hip_m"]).len(), 2);
    let fails = reach["fails_at_deg"].as_f64().unwrap();
    assert!(fails < r && r - fails <= 0.25 + 1e-9, "{reach}");
    let holes_exit = |to: f64| {
        let file = d.join(format!("ke_{to}.toml"));
        let f = file.to_str().unwrap();
        let out = pkm(&[
            &base[..],
            &["knee-extension", "--to", &to.to_string()],
            &sweep[..2],
            &sweep[2..],
            &["--out", f],
        ]
        .concat());
        assert!(out.status.success(), "{out:?}");
        pkm(&["--robot", "upv-5p", "holes", f, "--json"])
            .status
            .code()
    };
    assert_eq!(holes_exit(r + 0.5), Some(0), "{reach}");
    assert_eq!(holes_exit(r - 2.0), Some(1), "{reach}");
}

/// `--seat auto --catalogue built` (issue: the seat as a design variable): for the 1.75 m
/// patient, knee extension 90° → 60° runs on no bored layout of the 5p at the patient file's seat,
/// and on one at the seat pkm chooses. Checked independently: the exercise file written runs by
/// `pkm holes` (exit 0) on the layout the answer names, with the hip the answer reports; the seat
/// lies in the patient file's `[seat]` range. The reach over seats goes farther than at the
/// patient's own seat, and an exercise 0.5° short of it at the seat it reports runs on the holes.
#[test]
fn the_seat_chosen_on_the_bored_holes_runs_an_exercise_the_patients_own_seat_cannot() {
    let d = dir("seat");
    let patient = d.join("p175.toml");
    let pf = patient.to_str().unwrap();
    let out = pkm(&[
        "--robot", "upv-5p", "exercise", "patient", "--height", "1.75", "--out", pf,
    ]);
    assert!(out.status.success(), "{out:?}");
    let leg = Patient::from_file(&patient).unwrap();
    let range = leg
        .seat
        .expect("a patient made from height states its seat");
    assert!(
        (range.hip_z_m[0] - (leg.hip_m[1] - 0.15)).abs() < 1e-9,
        "{range:?}"
    );
    assert!(
        (range.hip_z_m[1] - (leg.hip_m[1] + 0.15)).abs() < 1e-9,
        "{range:?}"
    );
    let base = ["--robot", "upv-5p", "exercise", "knee-extension"];
    let sweep = [
        "--from",
        "90",
        "--to",
        "60",
        "--speed",
        "10",
        "--patient",
        pf,
    ];
    let own = d.join("own.toml");
    let out = pkm(&[&base[..], &sweep, &["--out", own.to_str().unwrap()]].concat());
    assert!(out.status.success(), "{out:?}");
    assert_eq!(
        pkm(&["--robot", "upv-5p", "holes", own.to_str().unwrap()])
            .status
            .code(),
        Some(1),
        "the patient's own seat is expected to fail: the test would prove nothing"
    );
    let auto = d.join("auto.toml");
    let answer = pkm_json(
        &[
            &base[..],
            &sweep,
            &["--seat", "auto", "--catalogue", "built", "--json"],
            &["--out", auto.to_str().unwrap()],
        ]
        .concat(),
        0,
    );
    let seat = &answer["seat"];
    assert_eq!(seat["range_from"], "the patient's [seat]", "{seat}");
    let hip = numbers(&seat["hip_m"]);
    assert!(
        hip[1] >= range.hip_z_m[0] - 1e-9 && hip[1] <= range.hip_z_m[1] + 1e-9,
        "{seat}"
    );
    assert!(seat["running"].as_u64().unwrap() >= 1, "{seat}");
    // Ranked by the 5p's own near-singular tests (its OTS, near 0° at level poses, left out):
    // the seat chosen keeps more than a tenth of its tightest range (13.9 %, 6.3° of joint
    // angle), where counting OTS would tie every seat at 0 and keep the first that runs.
    assert!(seat["least_share"].as_f64().unwrap() > 0.1, "{seat}");
    assert_eq!(answer["check"]["usable"], true, "{answer}");
    // The exercise's patient carries the seat chosen.
    let written = numbers(&answer["prescription"]["patient"]["hip_m"]);
    assert_eq!(written, hip);
    let text = std::fs::read_to_string(&auto).unwrap();
    assert!(
        text.contains(&format!("hip_m = [{}, {}]", hip[0], hip[1])),
        "{text}"
    );
    let holes = pkm_json(
        &[
            "--robot",
            "upv-5p",
            "holes",
            auto.to_str().unwrap(),
            "--json",
        ],
        0,
    );
    let layout = &answer["on_holes"];
    assert!(layout["holes"].is_object(), "{layout}");
    assert_eq!(holes["best"]["geometry"], answer["check"]["geometry"]);

    // How far over the seats; 0.5° short of it, at its seat, runs on the holes.
    let sweep = ["--from", "90", "--speed", "10", "--patient", pf];
    let reach_of = |extra: &[&str]| {
        let r = pkm_json(
            &[
                &["--robot", "upv-5p", "exercise", "reach", "knee-extension"][..],
                &sweep,
                &["--catalogue", "built", "--json"],
                extra,
            ]
            .concat(),
            0,
        );
        (r["reach_deg"].as_f64().unwrap(), r)
    };
    let (at_own, _) = reach_of(&[]);
    let (over_seats, reach) = reach_of(&["--seat", "auto"]);
    assert!(
        over_seats < at_own - 1.0,
        "{over_seats} vs {at_own}: {reach}"
    );
    let seated = d.join("seated.toml");
    let mut moved = leg.clone();
    moved.hip_m = [numbers(&reach["hip_m"])[0], numbers(&reach["hip_m"])[1]];
    std::fs::write(&seated, moved.to_toml_string().unwrap()).unwrap();
    let short = d.join("short.toml");
    let thigh = reach["seat"]["hip_deg"].as_f64().unwrap().to_string();
    let to = (over_seats + 0.5).to_string();
    let out = pkm(&[
        &base[..],
        &[
            "--from", "90", "--to", &to, "--speed", "10", "--hip", &thigh,
        ],
        &[
            "--patient",
            seated.to_str().unwrap(),
            "--out",
            short.to_str().unwrap(),
        ],
    ]
    .concat());
    assert!(out.status.success(), "{out:?}");
    assert_eq!(
        pkm(&["--robot", "upv-5p", "holes", short.to_str().unwrap()])
            .status
            .code(),
        Some(0),
        "{reach}"
    );
}

/// The seat's options are refused where they cannot be used, by flag.
#[test]
fn seat_options_are_refused_by_flag_where_unused() {
    let d = dir("seat-bad");
    let patient = d.join("p.toml");
    let pf = patient.to_str().unwrap();
    assert!(
        pkm(&["exercise", "patient", "--height", "1.75", "--out", pf])
            .status
            .success()
    );
    let ke = [
        "exercise",
        "knee-extension",
        "--from",
        "90",
        "--to",
        "80",
        "--speed",
        "10",
        "--patient",
        pf,
    ];
    pkm_fails(&[&ke[..], &["--seat", "auto"]].concat(), 2, "--seat");
    pkm_fails(
        &[&ke[..], &["--seat-height", "1.2,1.4", "--check"]].concat(),
        2,
        "--seat auto only",
    );
    pkm_fails(
        &[
            &ke[..],
            &["--seat", "auto", "--check", "--seat-height", "1.4,1.2"],
        ]
        .concat(),
        2,
        "--seat-height",
    );
    pkm_fails(
        &[
            &ke[..],
            &["--seat", "auto", "--check", "--seat-thigh", "70,100"],
        ]
        .concat(),
        2,
        "--seat-height",
    );
    pkm_fails(
        &[&["--geometry", "cf2"][..], &ke, &["--catalogue", "built"]].concat(),
        2,
        "--geometry",
    );
    // Radians typed for the thigh's degrees; a range too large to search, refused unmade.
    pkm_fails(
        &[
            &ke[..],
            &[
                "--seat",
                "auto",
                "--check",
                "--seat-height",
                "1.3,1.6",
                "--seat-thigh",
                "1.4,1.6",
            ],
        ]
        .concat(),
        2,
        "--seat-thigh: must be [lowest, highest] within [20, 160] degrees",
    );
    pkm_fails(
        &[
            &ke[..],
            &[
                "--seat",
                "auto",
                "--check",
                "--seat-height",
                "-3,3",
                "--seat-fore-aft",
                "-3,3",
            ],
        ]
        .concat(),
        2,
        "more than the 2000 allowed",
    );
    // Seats that put the platform below its base run nothing: an answer, not a failed request
    // — the patient file's own seat is kept, and on CF1 it runs this exercise (exit 0).
    let out = pkm(&[
        &ke[..],
        &["--seat", "auto", "--check", "--seat-height", "0.2,0.6"],
    ]
    .concat());
    let said = String::from_utf8_lossy(&out.stdout);
    assert_eq!(out.status.code(), Some(0), "{out:?}");
    assert!(
        said.contains("none of the 198 seat positions runs it (the patient file's hip is kept)")
            && said.contains("verdict: FEASIBLE"),
        "{said}"
    );
    let bad = d.join("bad-seat.toml");
    std::fs::write(
        &bad,
        format!("{}\n[seat]\nhip_z_m = [1.6, 1.2]\n", EXAMPLE_PATIENT_TOML),
    )
    .unwrap();
    pkm_fails(
        &[
            "exercise",
            "knee-extension",
            "--from",
            "90",
            "--to",
            "80",
            "--speed",
            "10",
            "--patient",
            bad.to_str().unwrap(),
        ],
        2,
        "seat.hip_z_m",
    );
}

/// Reach refuses what it cannot search, by flag, and answers "not even a step" with exit 1.
#[test]
fn reach_refuses_by_flag_and_answers_nothing_reachable_with_exit_1() {
    let d = dir("reach-bad");
    let patient = d.join("p.toml");
    let pf = patient.to_str().unwrap();
    assert!(
        pkm(&["exercise", "patient", "--height", "1.75", "--out", pf])
            .status
            .success()
    );
    pkm_fails(
        &[
            "exercise",
            "reach",
            "targets",
            "--from",
            "90",
            "--patient",
            pf,
        ],
        2,
        "knee-extension",
    );
    pkm_fails(
        &[
            "exercise",
            "reach",
            "knee-extension",
            "--from",
            "90",
            "--patient",
            pf,
            "--step",
            "9",
        ],
        2,
        "--step",
    );
    pkm_fails(
        &[
            "--geometry",
            "cf1",
            "exercise",
            "reach",
            "knee-extension",
            "--from",
            "90",
            "--patient",
            pf,
            "--catalogue",
            "built",
        ],
        2,
        "--geometry",
    );
    pkm_fails(
        &[
            "exercise",
            "reach",
            "knee-extension",
            "--from",
            "90",
            "--to",
            "90",
            "--patient",
            pf,
        ],
        2,
        "--to",
    );
    // A patient seated for the 5p on the 3UPS-RPU: its platform is out of reach from the
    // start, so not even a step of the sweep runs — exit 1, with the check's own reason.
    let high = d.join("p5.toml");
    let hf = high.to_str().unwrap();
    assert!(
        pkm(&["--robot", "upv-5p", "exercise", "patient", "--height", "1.75", "--out", hf,])
            .status
            .success()
    );
    let v = pkm_json(
        &[
            "--geometry",
            "cf1",
            "exercise",
            "reach",
            "knee-extension",
            "--from",
            "90",
            "--speed",
            "10",
            "--patient",
            hf,
            "--json",
        ],
        1,
    );
    assert!(v["reach_deg"].is_null(), "{v}");
    assert_eq!(v["fails_at_deg"].as_f64(), Some(89.75), "{v}");
    assert_eq!(v["trials"].as_array().unwrap().len(), 1, "{v}");
    assert!(
        v["reason"].as_str().unwrap().contains("leaves its stroke"),
        "{v}"
    );
}
