//! `pkm pose`, `pkm fk`, `pkm ik`, `pkm robot`, `pkm geometry` end to end, with bad input.

use crate::common::{geometry_values, lab_file, pkm, pkm_fails, pkm_json};

fn num(v: &serde_json::Value) -> f64 {
    v.as_f64().expect("a number")
}

#[test]
fn pose_json_carries_the_check_values() {
    let v = pkm_json(
        &[
            "pose",
            "--geometry",
            "cf1",
            "--pose",
            "0,0.70,0,0",
            "--json",
        ],
        0,
    );
    let f: Vec<f64> = v["forces_N"].as_array().unwrap().iter().map(num).collect();
    for (a, b) in f.iter().zip([21.82, 33.91, -49.35, 139.18]) {
        assert!((a - b).abs() < 0.01, "{a} vs {b}");
    }
    assert!((num(&v["det"]) - 0.0273146).abs() < 1e-6);
    assert!((num(&v["ots_min_deg"]) - 3.53).abs() < 0.01);
    assert_eq!(v["q"].as_array().unwrap().len(), 4);
    assert_eq!(v["joint_angles_deg"].as_array().unwrap().len(), 4);
    let pair: Vec<u64> = v["ots_pair"]
        .as_array()
        .unwrap()
        .iter()
        .map(|x| x.as_u64().unwrap())
        .collect();
    assert!(pair.len() == 2 && pair[0] < pair[1] && pair[1] <= 4);
}

#[test]
fn pose_with_load_and_velocity_adds_friction_and_power() {
    let still = pkm_json(
        &[
            "pose",
            "--pose",
            "0.05,0.72,0.1,0",
            "--force",
            "45,0,-45",
            "--json",
        ],
        0,
    );
    let moving = pkm_json(
        &[
            "pose",
            "--pose",
            "0.05,0.72,0.1,0",
            "--force",
            "45,0,-45",
            "--velocity",
            "0.02,0,0,0",
            "--json",
        ],
        0,
    );
    let fs: Vec<f64> = still["forces_N"]
        .as_array()
        .unwrap()
        .iter()
        .map(num)
        .collect();
    let fm: Vec<f64> = moving["forces_N"]
        .as_array()
        .unwrap()
        .iter()
        .map(num)
        .collect();
    let qd: Vec<f64> = moving["qdot"].as_array().unwrap().iter().map(num).collect();
    let coulomb = [10.0, 10.0, 10.0, 20.0];
    let viscous = [50.0, 50.0, 50.0, 100.0];
    for i in 0..4 {
        // Coulomb's sign rounded off over 0.1 mm/s (pkm_core::statics::smooth_sign).
        let sign = (qd[i] / 1e-4).tanh();
        let expect = fs[i] + sign * coulomb[i] + viscous[i] * qd[i];
        assert!(
            (fm[i] - expect).abs() < 1e-9,
            "limb {i}: {} vs {expect}",
            fm[i]
        );
        let p = num(&moving["power_W"][i]);
        assert!((p - fm[i] * qd[i]).abs() < 1e-9);
    }
}

#[test]
fn singular_pose_reports_null_forces_not_nan() {
    let out = pkm(&[
        "pose",
        "--geometry",
        "cf0",
        "--pose",
        "0,0.70,0,0",
        "--json",
    ]);
    assert_eq!(out.status.code(), Some(0));
    let text = String::from_utf8_lossy(&out.stdout);
    assert!(!text.to_lowercase().contains("nan"), "{text}");
    let v: serde_json::Value = serde_json::from_str(&text).unwrap();
    assert!(v["forces_N"].is_null());
    assert!(num(&v["det"]).abs() < 1e-9 && num(&v["ots_min_deg"]) < 0.01);
}

#[test]
fn fk_round_trip_and_other_assembly_mode() {
    let p = pkm_json(
        &[
            "pose",
            "--geometry",
            "cf3",
            "--pose",
            "0.02,0.71,0.1,-0.05",
            "--json",
        ],
        0,
    );
    let q: Vec<String> = p["q"]
        .as_array()
        .unwrap()
        .iter()
        .map(|x| format!("{:.12}", num(x)))
        .collect();
    let lengths = q.join(",");
    let v = pkm_json(
        &["fk", "--geometry", "cf3", "--lengths", &lengths, "--json"],
        0,
    );
    let pose: Vec<f64> = v["pose"].as_array().unwrap().iter().map(num).collect();
    for (a, b) in pose.iter().zip([0.02, 0.71, 0.1, -0.05]) {
        assert!((a - b).abs() < 1e-9, "{pose:?}");
    }
    assert!(num(&v["residual"]) < 1e-11);
    assert!(v["iterations"].as_u64().unwrap() > 0);
    assert_eq!(v["working_assembly_mode"], true);
    let lengths = "0.707107,0.745754,0.755178,0.715891"; // cf1 at (0, 0.70, 0, 0)
    let v = pkm_json(
        &[
            "fk",
            "--geometry",
            "cf1",
            "--lengths",
            lengths,
            "--guess=0,0.7,-0.6,0",
            "--json",
        ],
        0,
    );
    assert_eq!(v["working_assembly_mode"], false, "{v}");
    assert!(num(&v["det"]) < 0.0);
    let out = pkm(&[
        "fk",
        "--geometry",
        "cf1",
        "--lengths",
        lengths,
        "--guess=0,0.7,-0.6,0",
    ]);
    assert!(String::from_utf8_lossy(&out.stdout).contains("another assembly mode"));
}

#[test]
fn ik_reproduces_the_lab_joint_file() {
    let (Some(cart), Some(qinde)) = (
        lab_file("ref_cart_TRR8_CF1_V1.txt"),
        lab_file("ref_qinde_TRR8_CF1_V1.txt"),
    ) else {
        return;
    };
    let out = pkm(&["ik", "--geometry", "cf1", "--cart", cart.to_str().unwrap()]);
    assert_eq!(out.status.code(), Some(0));
    let ours =
        pkm_core::trajectory::lab::parse_rows(&String::from_utf8_lossy(&out.stdout), "stdout")
            .unwrap();
    let lab = pkm_core::trajectory::lab::read_rows(&qinde).unwrap();
    assert_eq!(ours.len(), 8793);
    assert_eq!(lab.len(), 8793);
    let worst = ours
        .iter()
        .zip(&lab)
        .flat_map(|(a, b)| (0..4).map(move |i| (a[i] - b[i]).abs()))
        .fold(0.0, f64::max);
    assert!(worst <= 2e-6, "worst difference {worst} m");
    // Same format: 6 decimals, single spaces.
    let first = String::from_utf8_lossy(&out.stdout)
        .lines()
        .next()
        .unwrap()
        .to_string();
    assert_eq!(first.split(' ').count(), 4);
    assert!(first
        .split(' ')
        .all(|f| f.split('.').nth(1).map(str::len) == Some(6)));
}

#[test]
fn ik_writes_to_out_file() {
    let dir = std::env::temp_dir().join(format!("pkm-ik-{}", std::process::id()));
    std::fs::create_dir_all(&dir).unwrap();
    let cart = dir.join("cart.txt");
    std::fs::write(&cart, "0.000000 0.700000 0.000000 0.000000\n").unwrap();
    let out_file = dir.join("q.txt");
    let out = pkm(&[
        "ik",
        "--geometry",
        "cf1",
        "--cart",
        cart.to_str().unwrap(),
        "--out",
        out_file.to_str().unwrap(),
    ]);
    assert_eq!(out.status.code(), Some(0));
    assert_eq!(
        std::fs::read_to_string(&out_file).unwrap(),
        "0.707107 0.745754 0.755178 0.715891\n"
    );
    std::fs::write(&cart, "0 0.7 0 0\n0 0.7 zero 0\n").unwrap();
    pkm_fails(
        &["ik", "--cart", cart.to_str().unwrap()],
        2,
        "cart.txt:2: column 3",
    );
    std::fs::remove_dir_all(&dir).ok();
}

#[test]
fn robot_and_geometry_commands() {
    let r = pkm_json(&["robot", "show", "--json"], 0);
    assert_eq!(r["strokes"]["min_length_m"][3], 0.549);
    assert_eq!(r["friction"]["assumed"], true);
    let r = pkm_json(&["robot", "show", "--json", "--joint-limits", "lab"], 0);
    assert_eq!(r["joint_limits"]["max_angle_deg"][0], 38.0);
    let g = pkm_json(
        &[
            "geometry",
            "show",
            "--geometry",
            "cf0",
            "--set",
            "ds=0.1",
            "--json",
        ],
        0,
    );
    assert_eq!(g["geometry"][3], 0.1);
    assert_eq!(g["design7"]["R"], 0.4);
    let l = pkm_json(&["geometry", "list", "--json"], 0);
    assert_eq!(l["cf6"][0], 0.25);
}

#[test]
fn geometry_sources_agree() {
    let dir = std::env::temp_dir().join(format!("pkm-geo-{}", std::process::id()));
    std::fs::create_dir_all(&dir).unwrap();
    let file = dir.join("g.toml");
    std::fs::write(&file, "[design]\nR_m = 0.4\nRm_m = 0.3\nds_m = 0.15\nbeta_FD_deg = 90\nbeta_FI_deg = 45\nbeta_MD_deg = 50\nbeta_MI_deg = 90\n").unwrap();
    let a = pkm_json(
        &[
            "pose",
            "--geometry",
            "cf1",
            "--pose",
            "0.01,0.7,0.1,0.1",
            "--json",
        ],
        0,
    );
    let b = pkm_json(
        &[
            "pose",
            "--geometry-file",
            file.to_str().unwrap(),
            "--pose",
            "0.01,0.7,0.1,0.1",
            "--json",
        ],
        0,
    );
    let vals = geometry_values(&a["geometry"]);
    let c = pkm_json(
        &[
            "pose",
            "--geometry-values",
            &vals,
            "--pose",
            "0.01,0.7,0.1,0.1",
            "--json",
        ],
        0,
    );
    let d = pkm_json(
        &[
            "pose",
            "--geometry",
            "cf0",
            "--set",
            "ds=0.15,betaFD=90deg,betaFI=45deg,Rm=0.3,betaMD=50deg,betaMI=90deg",
            "--pose",
            "0.01,0.7,0.1,0.1",
            "--json",
        ],
        0,
    );
    for other in [&b, &c, &d] {
        assert!((num(&a["det"]) - num(&other["det"])).abs() < 1e-12);
        for i in 0..4 {
            assert!((num(&a["q"][i]) - num(&other["q"][i])).abs() < 1e-12);
        }
    }
    std::fs::write(&file, "[design]\nR_m = 0.4\n").unwrap();
    pkm_fails(
        &[
            "pose",
            "--geometry-file",
            file.to_str().unwrap(),
            "--pose",
            "0,0.7,0,0",
        ],
        2,
        "g.toml",
    );
    std::fs::write(&file, "[anchors\nR1_m = 0.4\n").unwrap();
    pkm_fails(
        &[
            "pose",
            "--geometry-file",
            file.to_str().unwrap(),
            "--pose",
            "0,0.7,0,0",
        ],
        2,
        "g.toml",
    );
    std::fs::remove_dir_all(&dir).ok();
}

#[test]
fn bad_input_is_a_clear_error_with_exit_2() {
    pkm_fails(
        &["pose", "--geometry", "cf9", "--pose", "0,0.7,0,0"],
        2,
        "unknown geometry preset 'cf9'",
    );
    pkm_fails(&["pose", "--pose", "0,nan,0,0"], 2, "--pose: value 2");
    pkm_fails(&["pose", "--pose", "0,abc,0,0"], 2, "'abc' is not a number");
    pkm_fails(&["pose", "--pose", "0,0.7,0"], 2, "expected 4");
    pkm_fails(&["pose", "--pose", "0,0.7,0,0", "--set", "R=-0.3"], 2, "R1");
    pkm_fails(
        &[
            "pose",
            "--pose",
            "0,0.7,0,0",
            "--geometry-values",
            "0.4,0.4,0.4,0,1,1,0,0.2,0.2,1,1",
        ],
        2,
        "r1",
    );
    pkm_fails(
        &["pose", "--pose", "0,0.7,0,0", "--robot", "nosuch"],
        2,
        "--robot: robot 'nosuch' is neither",
    );
    pkm_fails(
        &[
            "pose",
            "--pose",
            "0,0.7,0,0",
            "--geometry",
            "cf1",
            "--geometry-values",
            "0.4,0.4,0.4,0.15,1.5707963,0.7,0.3,0.3,0.3,0.87266,1.5707963",
        ],
        2,
        "only one of",
    );
    // A malformed value is refused when read, by its flag.
    pkm_fails(
        &["pose", "--pose", "0,0.7,0,0", "--geometry-values", "1,2"],
        2,
        "'--geometry-values <11 NUMBERS>': geometry values: expected 11",
    );
    pkm_fails(&["fk", "--lengths", "5,0.7,0.7,0.7"], 2, "did not converge");
    pkm_fails(&["fk", "--lengths", "0.7,0,0.7,0.7"], 2, "q2");
    pkm_fails(&["pose"], 2, "--pose");
}

#[test]
fn fk_continuation_along_the_lab_joint_file_recovers_the_poses() {
    let (Some(cart), Some(qinde)) = (
        lab_file("ref_cart_TRR8_CF1_V1.txt"),
        lab_file("ref_qinde_TRR8_CF1_V1.txt"),
    ) else {
        return;
    };
    let dir = std::env::temp_dir().join(format!("pkm-fkc-{}", std::process::id()));
    std::fs::create_dir_all(&dir).unwrap();
    let out = dir.join("poses.txt");
    let o = pkm(&[
        "fk",
        "--geometry",
        "cf1",
        "--qinde",
        qinde.to_str().unwrap(),
        "--out",
        out.to_str().unwrap(),
    ]);
    assert_eq!(
        o.status.code(),
        Some(0),
        "{}",
        String::from_utf8_lossy(&o.stderr)
    );
    let ours = pkm_core::trajectory::lab::read_rows(&out).unwrap();
    let lab = pkm_core::trajectory::lab::read_rows(&cart).unwrap();
    assert_eq!(ours.len(), lab.len());
    // The joint file has 6 decimals, so the poses agree to a few 1e-6 (m, rad).
    let worst = ours
        .iter()
        .zip(&lab)
        .flat_map(|(a, b)| (0..4).map(move |i| (a[i] - b[i]).abs()))
        .fold(0.0, f64::max);
    assert!(worst < 2e-5, "worst {worst}");
    let v = pkm_json(
        &[
            "fk",
            "--geometry",
            "cf1",
            "--qinde",
            qinde.to_str().unwrap(),
            "--json",
        ],
        0,
    );
    assert_eq!(v["rows"], 8793);
    assert!(v["det_sign_changes_t"].as_array().unwrap().is_empty());
    pkm_fails(&["fk", "--geometry", "cf1"], 2, "--lengths");
    std::fs::remove_dir_all(&dir).ok();
}
