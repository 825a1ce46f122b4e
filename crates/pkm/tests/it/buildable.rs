//! Layouts the real robot can run: the lab profile on the lab's own files, margins against
//! hand-computed values, robustness to build errors, export under the lab profile, bad input.

use crate::common::{geometry_values, lab_file, pkm, pkm_fails, pkm_json};
use serde_json::Value;

fn f(v: &Value) -> f64 {
    v.as_f64().unwrap()
}

#[test]
fn profiles_judge_the_lab_recordings_as_the_lab_does() {
    let (Some(vs), Some(vns)) = (
        lab_file("ref_cart_TRR15_CF1_VS1.txt"),
        lab_file("ref_cart_TRR15_CF1_VNS1.txt"),
    ) else {
        return;
    };
    let (vs, vns) = (vs.to_str().unwrap(), vns.to_str().unwrap());
    // The paper's profile keeps only the sign of det Φx: both recordings run.
    for file in [vs, vns] {
        let v = pkm_json(&["check", "--cart", file, "--geometry", "cf1", "--json"], 0);
        assert_eq!(v["profile"], "paper");
    }
    // The lab's: the recording driven towards the singularity is refused, the one kept away
    // from it is not; and the flags of the lab's criterion say so under any profile.
    let v = pkm_json(
        &[
            "check",
            "--cart",
            vs,
            "--geometry",
            "cf1",
            "--profile",
            "lab",
            "--json",
        ],
        1,
    );
    assert_eq!(v["difficulties"], serde_json::json!(["near_singular"]));
    assert!(f(&v["margins"]["min_ots_deg"]) < 0.5);
    assert_eq!(v["margins"]["lab_near_singular"]["ots"], true);
    let kinds: Vec<&str> = v["limit_violations"]
        .as_array()
        .unwrap()
        .iter()
        .map(|l| l["constraint"]["kind"].as_str().unwrap())
        .collect();
    assert!(
        kinds.contains(&"ots") && kinds.contains(&"near_singular_det"),
        "{kinds:?}"
    );
    let v = pkm_json(
        &[
            "check",
            "--cart",
            vns,
            "--geometry",
            "cf1",
            "--profile",
            "lab",
            "--json",
        ],
        0,
    );
    assert_eq!(v["feasible"], true);
    assert_eq!(v["margins"]["lab_near_singular"]["ots"], false);
    assert!((f(&v["margins"]["min_ots_deg"]) - 1.995).abs() < 0.001);
    let v = pkm_json(&["check", "--cart", vs, "--geometry", "cf1", "--json"], 0);
    assert_eq!(v["margins"]["lab_near_singular"]["ots"], true);
}

#[test]
fn margins_match_hand_computed_values_at_one_pose() {
    // A 1 s hold at (0, 0.70, 0, 0) on CF1: every sample is that pose.
    let dir = std::env::temp_dir().join(format!("pkm-margins-{}", std::process::id()));
    std::fs::create_dir_all(&dir).unwrap();
    let file = dir.join("hold.toml");
    std::fs::write(
        &file,
        "[start]\nx_m = 0.0\nz_m = 0.70\n[[segment]]\nkind = \"hold\"\nduration_s = 1\n",
    )
    .unwrap();
    let v = pkm_json(
        &[
            "check",
            file.to_str().unwrap(),
            "--geometry",
            "cf1",
            "--json",
        ],
        0,
    );
    let m = &v["margins"];
    // CF1: A1 = (−0.4, 0, 0), P1 = (−0.3, 0, 0); A2 = (0, 0.4, 0), P2 = 0.3 (cos 50°, sin 50°, 0);
    // A3 = 0.4 (cos 45°, −sin 45°, 0), P3 = (0, −0.3, 0); A4 = (0.15, 0, 0), P4 = 0.
    let (c50, s50) = (50f64.to_radians().cos(), 50f64.to_radians().sin());
    let s45 = 45f64.to_radians().sin();
    let q = [
        (0.1f64.powi(2) + 0.7f64.powi(2)).sqrt(),
        ((0.3 * c50).powi(2) + (0.3 * s50 - 0.4).powi(2) + 0.49).sqrt(),
        ((0.4 * s45).powi(2) + (0.4 * s45 - 0.3).powi(2) + 0.49).sqrt(),
        (0.15f64.powi(2) + 0.49).sqrt(),
    ];
    let lmin = [0.6537, 0.6474, 0.6502, 0.5490];
    for i in 0..4 {
        let expect = (q[i] - lmin[i]).min(lmin[i] + 0.28 - q[i]) * 1e3;
        assert!(
            (f(&m["stroke_mm"][i]) - expect).abs() < 1e-9,
            "limb {}: {} vs {expect}",
            i + 1,
            m["stroke_mm"][i]
        );
    }
    // Joint angles: a level platform, so α_i = angle of the limb to the vertical.
    let rise = [0.7 / q[0], 0.7 / q[1], 0.7 / q[2], 0.7 / q[3]];
    for i in 0..4 {
        let angle = rise[i].acos().to_degrees();
        assert!((f(&m["max_joint_angle_deg"][i]) - angle).abs() < 1e-9);
        assert!((f(&m["joint_angle_margin_deg"][i]) - (45.0 - angle)).abs() < 1e-9);
    }
    // OTS and det: the check values of the model reference at this pose.
    assert!((f(&m["min_abs_det"]) - 0.0273146).abs() < 1e-6);
    assert!((f(&m["min_ots_deg"]) - 3.53).abs() < 0.01);
    assert_eq!(m["lab_near_singular"]["det"], false);
    // The largest force is the pose's largest, under the paper's default load.
    let p = pkm_json(
        &[
            "pose",
            "--pose",
            "0,0.70,0,0",
            "--geometry",
            "cf1",
            "--load",
            "45,0,-45",
            "--json",
        ],
        0,
    );
    let fmax = p["forces_N"]
        .as_array()
        .unwrap()
        .iter()
        .map(|x| f(x).abs())
        .fold(0.0, f64::max);
    assert!((f(&m["max_abs_force_N"]) - fmax).abs() < 1e-9);
    std::fs::remove_dir_all(&dir).ok();
}

#[test]
fn robust_layouts_survive_a_thousand_builds_and_knife_edges_do_not() {
    let v = pkm_json(
        &[
            "optimize",
            "tr3",
            "--profile",
            "lab",
            "--tolerance",
            "1,0.5",
            "--json",
        ],
        0,
    );
    let t = &v["tolerance"];
    assert_eq!(t["robust"], true);
    assert_eq!(t["mm"], 1.0);
    assert_eq!(t["builds_feasible"], t["builds_checked"]);
    assert!(t["builds_checked"].as_u64().unwrap() > 256);
    let g = geometry_values(&v["geometry"]);
    // The check itself, on 1,000 other builds.
    let c = pkm_json(
        &[
            "check",
            "tr3",
            "--geometry-values",
            &g,
            "--profile",
            "lab",
            "--tolerance",
            "1,0.5",
            "--builds",
            "1000",
            "--json",
        ],
        0,
    );
    assert_eq!(c["tolerance"]["robust"], true);
    assert!(c["tolerance"]["builds_checked"].as_u64().unwrap() >= 1001);
    // The paper's optimum for tr3 sits on a stroke end (no margin): its builds fail.
    let paper = pkm_json(&["optimize", "tr3", "--json"], 0);
    assert!(
        f(&paper["margins"]["stroke_mm"][0]).min(f(&paper["margins"]["stroke_mm"][1])) < 0.01
            || paper["margins"]["stroke_mm"]
                .as_array()
                .unwrap()
                .iter()
                .any(|m| f(m) < 0.01)
    );
    let knife = geometry_values(&paper["geometry"]);
    let out = pkm(&[
        "check",
        "tr3",
        "--geometry-values",
        &knife,
        "--tolerance",
        "1,0.5",
        "--json",
    ]);
    assert_eq!(out.status.code(), Some(1));
    let c: Value = serde_json::from_slice(&out.stdout).unwrap();
    assert_eq!(c["feasible"], true, "the nominal layout runs");
    assert_eq!(c["tolerance"]["robust"], false);
    assert!(c["tolerance"]["builds_feasible"].as_u64() < c["tolerance"]["builds_checked"].as_u64());
    let kind = c["tolerance"]["worst"]["constraint"]["kind"]
        .as_str()
        .unwrap();
    assert!(kind.starts_with("stroke"), "{kind}");
}

#[test]
fn no_robust_layout_names_the_binding_constraint() {
    let out = pkm(&[
        "optimize",
        "tr8",
        "--profile",
        "lab",
        "--tolerance",
        "1,0.5",
        "--starts",
        "16",
    ]);
    assert_eq!(out.status.code(), Some(1));
    let err = String::from_utf8_lossy(&out.stderr);
    assert!(
        err.contains("no usable layout:") && err.contains(" at t = "),
        "{err}"
    );
    assert!(
        err.contains("limb") || err.contains("OTS") || err.contains("det"),
        "{err}"
    );
}

#[test]
fn export_runs_under_the_lab_profile_and_records_what_it_checked() {
    let dir = std::env::temp_dir().join(format!("pkm-export-lab-{}", std::process::id()));
    let d = dir.to_str().unwrap();
    // tr5 on CF3 runs under the paper's profile but not the lab's: refused by default.
    let out = pkm(&["export", "tr5", "--geometry", "cf3", "--out", d]);
    assert_eq!(out.status.code(), Some(1));
    let err = String::from_utf8_lossy(&out.stderr);
    assert!(err.contains("refusing to export tr5"), "{err}");
    assert!(!dir.join("ref_cart_tr5_cf3.txt").exists());
    // --profile paper overrides it, with a warning, and the metadata says so.
    let out = pkm(&[
        "export",
        "tr5",
        "--geometry",
        "cf3",
        "--profile",
        "paper",
        "--out",
        d,
    ]);
    assert_eq!(out.status.code(), Some(0));
    assert!(String::from_utf8_lossy(&out.stderr)
        .contains("warning: exporting under the paper's profile"));
    let meta: Value =
        serde_json::from_str(&std::fs::read_to_string(dir.join("pkm_tr5_cf3.json")).unwrap())
            .unwrap();
    assert_eq!(meta["profile"], "paper");
    assert_eq!(
        meta["load"]["force_N"],
        serde_json::json!([45.0, 0.0, -45.0])
    );
    assert_eq!(meta["geometry"].as_array().unwrap().len(), 11);
    assert!(meta["margins"]["stroke_mm"].is_array());
    assert_eq!(meta["pkm_version"], env!("CARGO_PKG_VERSION"));
    assert!(dir.join("ref_qinde_tr5_cf3.txt").exists());
    std::fs::remove_dir_all(&dir).ok();
}

#[test]
fn bad_margins_and_tolerances_name_the_flag() {
    pkm_fails(
        &["check", "tr1", "--stroke-margin-mm", "-1"],
        2,
        "--stroke-margin-mm",
    );
    pkm_fails(
        &["check", "tr1", "--angle-margin-deg", "nan"],
        2,
        "--angle-margin-deg",
    );
    pkm_fails(&["check", "tr1", "--min-ots-deg", "60"], 2, "--min-ots-deg");
    pkm_fails(
        &["optimize", "tr1", "--max-force-n", "0"],
        2,
        "--max-force-n",
    );
    pkm_fails(&["check", "tr1", "--tolerance", "60,1"], 2, "--tolerance");
    pkm_fails(&["check", "tr1", "--tolerance", "1,25"], 2, "--tolerance");
    pkm_fails(&["check", "tr1", "--tolerance", "-1,0.5"], 2, "--tolerance");
    pkm_fails(&["check", "tr1", "--tolerance", "1"], 2, "--tolerance");
    pkm_fails(&["study", "--profile", "factory"], 2, "--profile");
    pkm_fails(&["check", "tr1", "--builds", "1000000"], 2, "--builds");
}
