//! Regression tests of the second hardening pass: each asserts the corrected value.

mod common;
use common::{lab_file, pkm, pkm_fails, pkm_json};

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
