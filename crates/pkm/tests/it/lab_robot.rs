//! The lab's robot as it runs today from the command line: `--robot upv-5p`, lab exercise
//! folders with the patient's force, actuator capacity and its headroom, the import of the lab's
//! configuration, bad files.

use crate::common::{lab_file, pkm, pkm_fails, pkm_json};
use serde_json::Value;
use std::path::{Path, PathBuf};

fn temp_dir(tag: &str) -> PathBuf {
    let d = std::env::temp_dir().join(format!("pkm-lab-{tag}-{}", std::process::id()));
    let _ = std::fs::remove_dir_all(&d);
    std::fs::create_dir_all(&d).unwrap();
    d
}

/// A copy of a lab triplet with its force rows scaled by `k` (the pose and length files as
/// they are).
fn scaled_triplet(src: &Path, k: f64, tag: &str) -> PathBuf {
    let d = temp_dir(tag);
    for f in ["TrayCart.txt", "TrayPatas.txt"] {
        std::fs::copy(src.join(f), d.join(f)).unwrap();
    }
    let text = std::fs::read_to_string(src.join("TrayFuerza.txt")).unwrap();
    let scaled: String = text
        .lines()
        .map(|l| {
            l.split_whitespace()
                .map(|v| format!("{:.6}", v.parse::<f64>().unwrap() * k))
                .collect::<Vec<_>>()
                .join(" ")
                + "\n"
        })
        .collect();
    std::fs::write(d.join("TrayFuerza.txt"), scaled).unwrap();
    d
}

fn arr(v: &Value) -> Vec<f64> {
    v.as_array()
        .unwrap()
        .iter()
        .map(|x| x.as_f64().unwrap())
        .collect()
}

#[test]
fn the_labs_exercises_run_on_the_5p_with_their_forces_and_report_headroom() {
    let Some(mus12) = lab_file("bio/mus12") else {
        return;
    };
    let dir = mus12.to_str().unwrap();
    let j = pkm_json(
        &[
            "check",
            "--robot",
            "upv-5p",
            "--geometry",
            "cf1",
            "--lab-dir",
            dir,
            "--profile",
            "lab",
            "--json",
        ],
        0,
    );
    assert_eq!(j["feasible"], true);
    assert_eq!(j["samples"], 1531);
    let ff = &j["force_file"];
    assert!(ff["source"].as_str().unwrap().ends_with("TrayFuerza.txt"));
    assert!(
        (ff["peak_force_N"].as_f64().unwrap() - 28.5).abs() < 0.1,
        "{ff}"
    );
    assert!(ff["frame"].as_str().unwrap().contains("fixed-frame axes"));
    let cap = arr(&j["limits"]["capacity_N"]);
    assert!((cap[0] - 142.314).abs() < 1e-9 && (cap[3] - 1233.3895).abs() < 1e-9);
    let m = &j["margins"];
    let limb = arr(&m["limb_max_abs_force_N"]);
    let head = arr(&m["force_headroom_N"]);
    for i in 0..4 {
        assert!((head[i] - (cap[i] - limb[i])).abs() < 1e-9);
        assert!(head[i] > 0.0, "{head:?}");
    }
    // The 5p's criterion keeps the det test only (its symmetric layouts read OTS = 0 at ψ = 0).
    assert_eq!(m["lab_near_singular"]["ots"], false);
    assert!(j["min_ots_deg"].as_f64().unwrap() < 1e-6);
    // The forces differ from the constant default load's: the file's wrench replaced it.
    let plain = pkm_json(
        &[
            "check",
            "--robot",
            "upv-5p",
            "--cart",
            mus12.join("TrayCart.txt").to_str().unwrap(),
            "--profile",
            "lab",
            "--json",
        ],
        0,
    );
    assert!(plain.get("force_file").is_none());
    assert_ne!(plain["max_abs_force_N"], j["max_abs_force_N"]);
    // And the same file given with --force-file gives the same report.
    let again = pkm_json(
        &[
            "check",
            "--robot",
            "upv-5p",
            "--cart",
            mus12.join("TrayCart.txt").to_str().unwrap(),
            "--force-file",
            mus12.join("TrayFuerza.txt").to_str().unwrap(),
            "--profile",
            "lab",
            "--json",
        ],
        0,
    );
    assert_eq!(again["max_abs_force_N"], j["max_abs_force_N"]);
    // Certified over every instant with the patient's force.
    let c = pkm_json(
        &[
            "certify",
            "--robot",
            "upv-5p",
            "--lab-dir",
            dir,
            "--profile",
            "lab",
            "--json",
        ],
        0,
    );
    assert_eq!(c["certified"], true, "{c}");
    assert!(c["force_file"].is_object());
}

#[test]
fn a_patient_beyond_the_capacity_is_refused_under_the_lab_profile() {
    let Some(ramp) = lab_file("bio/ramp") else {
        return;
    };
    // ramp's force reaches 85 N; three times that drives limb 1 past its 142.3 N.
    let d = scaled_triplet(&ramp, 3.0, "strong");
    let dir = d.to_str().unwrap();
    let j = pkm_json(
        &[
            "check",
            "--robot",
            "upv-5p",
            "--lab-dir",
            dir,
            "--profile",
            "lab",
            "--json",
        ],
        1,
    );
    assert_eq!(j["feasible"], false);
    assert!(
        j["difficulties"]
            .as_array()
            .unwrap()
            .iter()
            .any(|d| d == "force"),
        "{}",
        j["difficulties"]
    );
    let over: Vec<&Value> = j["limit_violations"]
        .as_array()
        .unwrap()
        .iter()
        .filter(|v| v["constraint"].to_string().contains("force"))
        .collect();
    assert!(!over.is_empty());
    for v in &over {
        assert!(v["worst"].as_f64().unwrap() > v["limit"].as_f64().unwrap());
        assert!((v["limit"].as_f64().unwrap() - 142.314).abs() < 1e-9, "{v}");
    }
    let head = arr(&j["margins"]["force_headroom_N"]);
    assert!(head.iter().any(|h| *h < 0.0), "{head:?}");
    // The paper's profile does not hold the capacity, but reports the headroom lost...
    let p = pkm_json(
        &["check", "--robot", "upv-5p", "--lab-dir", dir, "--json"],
        0,
    );
    assert_eq!(arr(&p["margins"]["force_headroom_N"]), head);
    // ... and --capacity holds it under any profile.
    let c = pkm(&["check", "--robot", "upv-5p", "--lab-dir", dir, "--capacity"]);
    assert_eq!(c.status.code(), Some(1));
    assert!(String::from_utf8_lossy(&c.stdout).contains("capacity headroom -"));
    // certify agrees: not certified.
    let out = pkm(&[
        "certify",
        "--robot",
        "upv-5p",
        "--lab-dir",
        dir,
        "--profile",
        "lab",
    ]);
    assert_eq!(out.status.code(), Some(1));
    std::fs::remove_dir_all(&d).ok();
}

#[test]
fn a_force_file_gives_the_forces_of_pose_with_that_wrench() {
    let Some(mus12) = lab_file("bio/mus12") else {
        return;
    };
    // Row 1 of mus12, held: one pose at rest under the file's wrench.
    let cart = std::fs::read_to_string(mus12.join("TrayCart.txt")).unwrap();
    let pose: Vec<f64> = cart
        .lines()
        .next()
        .unwrap()
        .split_whitespace()
        .map(|v| v.parse().unwrap())
        .collect();
    let d = temp_dir("row");
    let row = cart.lines().next().unwrap();
    std::fs::write(d.join("cart.txt"), format!("{row}\n{row}\n")).unwrap();
    let (fx, fz, my, mz) = (24.7, -10.5, 1.5, -0.8);
    std::fs::write(
        d.join("f.txt"),
        format!("{fx} {fz} {my} {mz}\n{fx} {fz} {my} {mz}\n"),
    )
    .unwrap();
    let c = pkm_json(
        &[
            "check",
            "--robot",
            "upv-5p",
            "--cart",
            d.join("cart.txt").to_str().unwrap(),
            "--force-file",
            d.join("f.txt").to_str().unwrap(),
            "--json",
        ],
        0,
    );
    // The fixed-frame wrench in platform axes: Rᵀ·F, Rᵀ·M with R = Ry(θ) (ψ = 0 here).
    let th = pose[2];
    let (s, co) = th.sin_cos();
    let to_platform = |x: f64, z: f64| (co * x - s * z, s * x + co * z);
    let (fpx, fpz) = to_platform(fx, fz);
    let (mpx, mpz) = to_platform(0.0, mz);
    let p = pkm_json(
        &[
            "pose",
            "--robot",
            "upv-5p",
            "--pose",
            &format!("{},{},{},{}", pose[0], pose[1], pose[2], pose[3]),
            "--force",
            &format!("{fpx},0,{fpz}"),
            "--torque",
            &format!("{mpx},{my},{mpz}"),
            "--json",
        ],
        0,
    );
    let want = arr(&p["forces_N"]);
    let got = arr(&c["max_abs_force_N"]);
    for i in 0..4 {
        assert!(
            (got[i] - want[i].abs()).abs() < 1e-6,
            "{got:?} against {want:?}"
        );
    }
    std::fs::remove_dir_all(&d).ok();
}

#[test]
fn bad_force_and_triplet_files_exit_2_naming_file_and_line() {
    let d = temp_dir("bad");
    let cart = d.join("cart.txt");
    std::fs::write(&cart, "0 0.85 0 0\n0 0.85 0 0\n0 0.85 0 0\n").unwrap();
    let f = d.join("f.txt");
    let c = cart.to_str().unwrap();
    let ff = f.to_str().unwrap();
    let run = |text: &str, needle: &str| {
        std::fs::write(&f, text).unwrap();
        pkm_fails(
            &[
                "check",
                "--robot",
                "upv-5p",
                "--cart",
                c,
                "--force-file",
                ff,
            ],
            2,
            needle,
        );
    };
    run(
        "1 2 3\n1 2 3\n1 2 3\n",
        "f.txt:1: a force file has 4 columns",
    );
    run("1 2 3 4\n1 2 NaN 4\n1 2 3 4\n", "f.txt:2: column 3");
    run("1 2 3 4\n1 2 3 4 5\n1 2 3 4\n", "f.txt:2:");
    run(
        "1 2 3 4\n1 2 3 4\n",
        "2 rows, but the exercise cart has 3 pose rows",
    );
    run("1e7 2 3 4\n1 2 3 4\n1 2 3 4\n", "row 1: Fx");
    // A triplet folder with unequal counts, and one made for another layout.
    let t = d.join("trip");
    std::fs::create_dir_all(&t).unwrap();
    std::fs::write(t.join("TrayCart.txt"), "0 0.85 0 0\n0 0.85 0 0\n").unwrap();
    std::fs::write(t.join("TrayPatas.txt"), "0.9 0.9 0.9 0.9\n").unwrap();
    std::fs::write(t.join("TrayFuerza.txt"), "0 0 0 0\n0 0 0 0\n").unwrap();
    let td = t.to_str().unwrap();
    pkm_fails(
        &["check", "--robot", "upv-5p", "--lab-dir", td],
        2,
        "unequal row counts: 2 poses (TrayCart.txt), 1 lengths (TrayPatas.txt), 2 forces",
    );
    // The refusal says how to run the poses and the force anyway, and that way runs.
    let (cart, force) = (t.join("TrayCart.txt"), t.join("TrayFuerza.txt"));
    let (cart, force) = (cart.to_str().unwrap(), force.to_str().unwrap());
    let anyway = format!("give {cart} as the exercise with {force} as its force file");
    pkm_fails(&["check", "--robot", "upv-5p", "--lab-dir", td], 2, &anyway);
    let out = pkm(&["check", "--robot", "upv-5p", cart, "--force-file", force]);
    assert!(
        matches!(out.status.code(), Some(0 | 1)),
        "{}",
        String::from_utf8_lossy(&out.stderr)
    );
    std::fs::write(
        t.join("TrayPatas.txt"),
        "0.9 0.9 0.9 0.9\n0.9 0.9 0.9 0.9\n",
    )
    .unwrap();
    pkm_fails(
        &["check", "--robot", "upv-5p", "--lab-dir", td],
        2,
        "TrayPatas.txt:1: limb 2's length differs",
    );
    pkm_fails(&["check", "--robot", "upv-5p", "--lab-dir", td], 2, &anyway);
    std::fs::remove_file(t.join("TrayFuerza.txt")).unwrap();
    pkm_fails(
        &["check", "--robot", "upv-5p", "--lab-dir", td],
        2,
        "no force file",
    );
    // Robot files: a non-positive mass, an indefinite inertia.
    let robot = String::from_utf8(pkm(&["--robot", "upv-5p", "robot", "show"]).stdout).unwrap();
    let r = d.join("r.toml");
    let rs = r.to_str().unwrap();
    std::fs::write(&r, robot.replacen("mass_kg = 8.5558", "mass_kg = -1.0", 1)).unwrap();
    pkm_fails(
        &["--robot", rs, "robot", "show"],
        2,
        "mass.platform.mass_kg",
    );
    std::fs::write(
        &r,
        robot.replacen(
            "    0.0444,\n    0.0,\n    0.0,\n",
            "    0.0444,\n    0.5,\n    0.0,\n",
            1,
        ),
    )
    .unwrap();
    pkm_fails(
        &["--robot", rs, "robot", "show"],
        2,
        "mass.ups_rod.inertia_kg_m2",
    );
    // The 5p has no CF0.
    pkm_fails(
        &["--robot", "upv-5p", "--geometry", "cf0", "geometry", "show"],
        2,
        "cf1, cf2",
    );
    std::fs::remove_dir_all(&d).ok();
}

#[test]
fn the_labs_configuration_imports_and_runs() {
    let Some(yaml) = lab_file("config_params.yaml") else {
        return;
    };
    let d = temp_dir("import");
    let out = d.join("r5p.toml");
    let o = pkm(&[
        "robot",
        "import",
        yaml.to_str().unwrap(),
        "--robot",
        "robot_5p",
        "--out",
        out.to_str().unwrap(),
    ]);
    assert_eq!(
        o.status.code(),
        Some(0),
        "{}",
        String::from_utf8_lossy(&o.stderr)
    );
    let mine = pkm_json(
        &[
            "--robot",
            out.to_str().unwrap(),
            "geometry",
            "list",
            "--json",
        ],
        0,
    );
    let preset = pkm_json(&["--robot", "upv-5p", "geometry", "list", "--json"], 0);
    let (a, b) = (mine.as_object().unwrap(), preset.as_object().unwrap());
    assert_eq!(a.keys().collect::<Vec<_>>(), b.keys().collect::<Vec<_>>());
    for (k, v) in a {
        for (x, y) in arr(v).iter().zip(arr(&b[k])) {
            assert!((x - y).abs() < 1e-6, "{k}: {x} against {y}");
        }
    }
    // The imported robot runs a check as the preset does.
    let Some(mus12) = lab_file("bio/mus12") else {
        return;
    };
    let args = |r: &str| {
        pkm_json(
            &[
                "check",
                "--robot",
                r,
                "--lab-dir",
                mus12.to_str().unwrap(),
                "--json",
            ],
            0,
        )
    };
    let (x, y) = (args(out.to_str().unwrap()), args("upv-5p"));
    for (p, q) in arr(&x["max_abs_force_N"])
        .iter()
        .zip(arr(&y["max_abs_force_N"]))
    {
        assert!((p - q).abs() < 1e-3, "{p} against {q}");
    }
    pkm_fails(
        &[
            "robot",
            "import",
            yaml.to_str().unwrap(),
            "--robot",
            "robot_7p",
        ],
        2,
        "--robot: not a robot of the lab's configuration (known: robot_3ups_rpu, robot_5p), got \
         robot_7p",
    );
    std::fs::write(
        d.join("bad.yaml"),
        "robot_5p:\n  geometry:\n    1: [0.5, 0.45]\n",
    )
    .unwrap();
    pkm_fails(
        &[
            "robot",
            "import",
            d.join("bad.yaml").to_str().unwrap(),
            "--robot",
            "robot_5p",
        ],
        2,
        "robot_5p.geometry.1: 2 numbers, expected 11",
    );
    std::fs::remove_dir_all(&d).ok();
}

#[test]
fn holes_and_export_on_the_5p_carry_the_patients_force() {
    let Some(mus12) = lab_file("bio/mus12") else {
        return;
    };
    let dir = mus12.to_str().unwrap();
    let h = pkm_json(
        &[
            "holes",
            dir,
            "--robot",
            "upv-5p",
            "--profile",
            "lab",
            "--no-continuous",
            "--json",
        ],
        0,
    );
    // The 5p's bored holes: 1 × 7 × 7 × 1 × 1 × 1 × 1 = 49 layouts.
    assert_eq!(h["searched"], 49, "{}", h["searched"]);
    assert!(h["feasible"].as_u64().unwrap() >= 1, "{}", h["feasible"]);
    assert!(h["best"]["objective_N2"].as_f64().unwrap() > 0.0);
    let head = arr(&h["margins"]["force_headroom_N"]);
    assert!(head.iter().all(|v| *v > 0.0), "{head:?}");
    // Export writes the force file beside the pose and length files, row for row.
    let out = temp_dir("export");
    let e = pkm_json(
        &[
            "export",
            "--robot",
            "upv-5p",
            "--lab-dir",
            dir,
            "--out",
            out.to_str().unwrap(),
            "--name",
            "mus12",
            "--json",
        ],
        0,
    );
    let written = std::fs::read_to_string(e["force"].as_str().unwrap()).unwrap();
    let source = std::fs::read_to_string(mus12.join("TrayFuerza.txt")).unwrap();
    let (a, b): (Vec<&str>, Vec<&str>) = (written.lines().collect(), source.lines().collect());
    assert_eq!(a.len(), 1531);
    for (x, y) in a.iter().zip(&b) {
        let xs: Vec<f64> = x.split_whitespace().map(|v| v.parse().unwrap()).collect();
        let ys: Vec<f64> = y.split_whitespace().map(|v| v.parse().unwrap()).collect();
        for (p, q) in xs.iter().zip(&ys) {
            assert!((p - q).abs() <= 1e-6, "{x} against {y}");
        }
    }
    std::fs::remove_dir_all(&out).ok();
}

#[test]
fn a_lab_folder_runs_on_any_layout_of_its_robot_but_not_on_another_robot() {
    let Some(mus12) = lab_file("bio/mus12") else {
        return;
    };
    let dir = mus12.to_str().unwrap();
    // mus12 was made on CF1; checking it on CF4 (the layout holes recommends) uses its poses
    // and force, and says on which layout its lengths were made.
    let out = pkm(&[
        "check",
        "--robot",
        "upv-5p",
        "--geometry",
        "cf4",
        "--lab-dir",
        dir,
    ]);
    let err = String::from_utf8_lossy(&out.stderr);
    assert!(
        out.status.code() == Some(0) || out.status.code() == Some(1),
        "{err}"
    );
    assert!(err.contains("inverse kinematics on cf1 within"), "{err}");
    // The note says which layout is checked and what of the folder it uses there.
    assert!(
        err.contains(
            "the layout the exercise was made on; on cf4, the layout checked here, its \
                      poses and the patient's force are used and its lengths are not"
        ),
        "{err}"
    );
    // The check's JSON names the force file in place of the constant load.
    let v = pkm_json(
        &[
            "check",
            "--robot",
            "upv-5p",
            "--geometry",
            "cf1",
            "--lab-dir",
            dir,
            "--json",
        ],
        0,
    );
    assert!(v.get("load").is_none(), "{}", v["load"]);
    assert!(
        v["force_file"]["source"]
            .as_str()
            .unwrap()
            .ends_with("TrayFuerza.txt"),
        "{}",
        v["force_file"]
    );
    let tr1 = pkm_json(&["check", "tr1", "--json"], 0);
    assert_eq!(tr1["load"]["force_N"][0], 45.0);
    assert!(tr1.get("force_file").is_none());
    // Lengths off by 1 mm everywhere match no configuration of the 5p: refused everywhere a
    // folder is an exercise.
    let d = temp_dir("off");
    std::fs::copy(mus12.join("TrayCart.txt"), d.join("TrayCart.txt")).unwrap();
    std::fs::copy(mus12.join("TrayFuerza.txt"), d.join("TrayFuerza.txt")).unwrap();
    let patas = std::fs::read_to_string(mus12.join("TrayPatas.txt")).unwrap();
    let off: String = patas
        .lines()
        .map(|l| {
            l.split_whitespace()
                .map(|v| format!("{:.8}", v.parse::<f64>().unwrap() + 1e-3))
                .collect::<Vec<_>>()
                .join(" ")
                + "\n"
        })
        .collect();
    std::fs::write(d.join("TrayPatas.txt"), off).unwrap();
    let od = d.to_str().unwrap();
    pkm_fails(
        &["check", "--robot", "upv-5p", "--lab-dir", od],
        2,
        "matches no hole configuration of upv-5p",
    );
    pkm_fails(
        &["holes", od, "--robot", "upv-5p"],
        2,
        "matches no hole configuration of upv-5p",
    );
    pkm_fails(
        &[
            "check",
            "--robot",
            "upv-5p",
            "--lab-dir",
            dir,
            "--force-file",
            dir,
        ],
        2,
        "a lab folder brings its own force file",
    );
    std::fs::remove_dir_all(&d).ok();
}

#[test]
fn a_margin_that_leaves_no_room_is_refused() {
    // 45° − 74° would be −29°, which the cosine test reads as 29°: a wrong FEASIBLE.
    pkm_fails(
        &["check", "tr1", "--angle-margin-deg", "74"],
        2,
        "joint-angle margin 74° leaves no room below limb 1's 45° limit",
    );
    pkm_fails(
        &[
            "certify",
            "tr1",
            "--profile",
            "lab",
            "--angle-margin-deg",
            "38",
        ],
        2,
        "leaves no room below limb 1's 38° limit (profile lab)",
    );
    // A robot with 0.2 m strokes has no room for 100 mm kept from both ends.
    let robot = String::from_utf8(pkm(&["robot", "show"]).stdout).unwrap();
    let d = temp_dir("short");
    let r = d.join("short.toml");
    std::fs::write(
        &r,
        robot
            .replace("    0.28,\n", "    0.2,\n")
            .replace("    0.28\n", "    0.2\n"),
    )
    .unwrap();
    pkm_fails(
        &[
            "--robot",
            r.to_str().unwrap(),
            "optimize",
            "tr1",
            "--stroke-margin-mm",
            "100",
        ],
        2,
        "stroke margin 100 mm from both ends leaves no room in limb 1's 200.0 mm stroke",
    );
    std::fs::remove_dir_all(&d).ok();
    pkm_fails(
        &["holes", "tr1", "--angle-margin-deg", "50"],
        2,
        "leaves no room",
    );
    pkm_fails(
        &["export", "tr1", "--out", "/tmp", "--angle-margin-deg", "80"],
        2,
        "leaves no room",
    );
    // A margin with room left still checks as before.
    let j = pkm_json(&["check", "tr1", "--angle-margin-deg", "10", "--json"], 0);
    assert_eq!(j["feasible"], true);
}

#[test]
fn a_trajectory_file_names_its_force_file() {
    let d = temp_dir("toml");
    // A 2 s hold of the 5p at its CF1 pose, with a force file of 201 rows beside it.
    std::fs::write(
        d.join("hold.toml"),
        "name = \"hold\"\nforce_file = \"push.txt\"\n[start]\nx_m = -0.1\nz_m = 0.85\n\
         [[segment]]\nkind = \"hold\"\nduration_s = 2.0\n",
    )
    .unwrap();
    let rows: String = (0..201)
        .map(|k| format!("{} 0 0 0\n", k as f64 * 0.5))
        .collect();
    std::fs::write(d.join("push.txt"), rows).unwrap();
    let file = d.join("hold.toml");
    let f = file.to_str().unwrap();
    let j = pkm_json(&["check", "--robot", "upv-5p", f, "--json"], 0);
    assert_eq!(j["force_file"]["rows"], 201);
    assert!((j["force_file"]["peak_force_N"].as_f64().unwrap() - 100.0).abs() < 1e-9);
    // Forces are affine in the push (0 to 100 N forward; platform axes = fixed axes at θ = 0),
    // so the largest |force| of the hold is at its first or last row: `pose` without load and
    // with 100 N.
    let at = |force: &str| {
        let p = pkm_json(
            &[
                "pose",
                "--robot",
                "upv-5p",
                "--pose",
                "-0.1,0.85,0,0",
                "--force",
                force,
                "--json",
            ],
            0,
        );
        arr(&p["forces_N"])
    };
    let (first, last) = (at("0,0,0"), at("100,0,0"));
    let got = arr(&j["max_abs_force_N"]);
    for i in 0..4 {
        let want = first[i].abs().max(last[i].abs());
        assert!(
            (got[i] - want).abs() < 1e-6,
            "{got:?} against {first:?} / {last:?}"
        );
    }
    // A short file is refused naming the trajectory file and its key.
    std::fs::write(d.join("push.txt"), "1 0 0 0\n2 0 0 0\n").unwrap();
    pkm_fails(
        &["check", "--robot", "upv-5p", f],
        2,
        "hold.toml: force_file",
    );
    std::fs::write(
        d.join("hold.toml"),
        "name = \"hold\"\nforce_file = \"nope.txt\"\n[start]\nx_m = -0.1\nz_m = 0.85\n\
         [[segment]]\nkind = \"hold\"\nduration_s = 2.0\n",
    )
    .unwrap();
    pkm_fails(&["check", "--robot", "upv-5p", f], 2, "force_file: ");
    std::fs::remove_dir_all(&d).ok();
}

/// `pkm export --controller-config` → `pkm robot import`: the layout, the bodies and the
/// strokes come back.
#[test]
fn the_controller_config_written_by_export_round_trips_through_robot_import() {
    let dir = std::env::temp_dir().join(format!("pkm_ctrl_cfg_{}", std::process::id()));
    let _ = std::fs::remove_dir_all(&dir);
    let out = dir.to_str().unwrap();
    let geometry = |robot: &str, name: &str| -> Vec<f64> {
        let v = crate::common::pkm_json(
            &[
                "--robot",
                robot,
                "--geometry",
                name,
                "geometry",
                "show",
                "--json",
            ],
            0,
        );
        v["geometry"]
            .as_array()
            .unwrap()
            .iter()
            .map(|x| x.as_f64().unwrap())
            .collect()
    };
    // A hole configuration keeps its number; another layout gets the first free one (9).
    for (args, number, name) in [
        (vec!["--geometry", "cf1"], 1, "tr1_cf1"),
        (
            vec!["--geometry", "cf1", "--set", "R1=0.401,betaFD=88deg"],
            9,
            "mine",
        ),
    ] {
        let mut a = args.clone();
        a.extend([
            "export",
            "tr1",
            "--profile",
            "paper",
            "--out",
            out,
            "--name",
            name,
            "--controller-config",
            "--json",
        ]);
        let v = crate::common::pkm_json(&a, 0);
        assert_eq!(v["controller_config_number"], number, "{v}");
        let file = dir.join(format!("config_params_{name}.yaml"));
        assert_eq!(v["controller_config"], file.display().to_string());
        let text = std::fs::read_to_string(&file).unwrap();
        assert!(
            text.starts_with("# The lab controller's configuration"),
            "{text}"
        );
        assert!(
            text.contains(&format!("robot_3ups_rpu:\n  geometry:\n    {number}: [")),
            "{text}"
        );
        let robot = dir.join(format!("{name}.toml"));
        let o = crate::common::pkm(&[
            "robot",
            "import",
            file.to_str().unwrap(),
            "--out",
            robot.to_str().unwrap(),
        ]);
        assert_eq!(
            o.status.code(),
            Some(0),
            "{}",
            String::from_utf8_lossy(&o.stderr)
        );
        let mut want_args = args.clone();
        want_args.extend(["geometry", "show", "--json"]);
        let want: Vec<f64> = crate::common::pkm_json(&want_args, 0)["geometry"]
            .as_array()
            .unwrap()
            .iter()
            .map(|x| x.as_f64().unwrap())
            .collect();
        let back = geometry(robot.to_str().unwrap(), &format!("cf{number}"));
        for (w, b) in want.iter().zip(&back) {
            assert!((w - b).abs() <= 1e-4, "{want:?} vs {back:?}");
        }
        // The bodies and strokes are the robot's: a check on the imported robot answers the
        // same forces as on the preset.
        let mut check = args.clone();
        check.extend(["check", "tr1", "--json"]);
        let a = crate::common::pkm_json(&check, 0);
        let b = crate::common::pkm_json(
            &[
                "--robot",
                robot.to_str().unwrap(),
                "--geometry",
                &format!("cf{number}"),
                "check",
                "tr1",
                "--json",
            ],
            0,
        );
        let f = |v: &serde_json::Value| v["margins"]["max_abs_force_N"].as_f64().unwrap();
        assert!((f(&a) - f(&b)).abs() < 0.01, "{} vs {}", f(&a), f(&b));
    }
    // The lab's second robot keeps its own key.
    if let Some(mus12) = crate::common::lab_file("bio/mus12") {
        let v = crate::common::pkm_json(
            &[
                "--robot",
                "upv-5p",
                "--geometry",
                "cf1",
                "export",
                "--lab-dir",
                mus12.to_str().unwrap(),
                "--out",
                out,
                "--name",
                "p5",
                "--controller-config",
                "--json",
            ],
            0,
        );
        assert_eq!(v["controller_config_number"], 1);
        let text = std::fs::read_to_string(dir.join("config_params_p5.yaml")).unwrap();
        assert!(text.contains("\nrobot_5p:\n"), "{text}");
        assert!(
            text.contains("min: [0.791000000, 0.787000000, 0.789000000, 0.717000000]"),
            "{text}"
        );
    }
    // An export refused writes no configuration either.
    let o = crate::common::pkm(&[
        "--geometry",
        "cf0",
        "export",
        "tr1",
        "--out",
        out,
        "--name",
        "bad",
        "--controller-config",
    ]);
    assert_eq!(o.status.code(), Some(1));
    assert!(!dir.join("config_params_bad.yaml").exists());
    // A robot the controller does not know is refused by name.
    let robot = dir.join("other.toml");
    let shown = crate::common::pkm(&["robot", "show"]);
    let text = String::from_utf8(shown.stdout).unwrap().replacen(
        "name = \"upv-3ups-rpu\"",
        "name = \"my-robot\"",
        1,
    );
    std::fs::write(&robot, text).unwrap();
    crate::common::pkm_fails(
        &[
            "--robot",
            robot.to_str().unwrap(),
            "--geometry",
            "cf1",
            "export",
            "tr1",
            "--profile",
            "paper",
            "--out",
            out,
            "--name",
            "other",
            "--controller-config",
        ],
        2,
        "robot my-robot: the lab's controller knows robot_3ups_rpu and robot_5p",
    );
    std::fs::remove_dir_all(&dir).ok();
}

/// `pkm traj list --robot upv-5p`: exercises made for the lab's robot (the paper's fit none of its
/// layouts), each running on its CF1 under both profiles, each what it says it is.
#[test]
fn the_lab_robot_lists_exercises_of_its_own_that_run_on_its_cf1() {
    let v = pkm_json(&["--robot", "upv-5p", "traj", "list", "--json"], 0);
    assert_eq!(v["robot"], "upv-5p");
    let list = v["exercises"].as_array().unwrap();
    assert!(list.len() >= 3, "{v}");
    let kinds: Vec<&str> = list.iter().map(|e| e["kind"].as_str().unwrap()).collect();
    for k in [
        "knee-extension",
        "heel-slide",
        "targets",
        "tibial-rotation",
        "drawer",
    ] {
        assert!(kinds.contains(&k), "{kinds:?}");
    }
    for e in list {
        let name = e["name"].as_str().unwrap();
        for profile in ["paper", "lab"] {
            let c = pkm_json(
                &[
                    "--robot",
                    "upv-5p",
                    "--geometry",
                    "cf1",
                    "check",
                    name,
                    "--profile",
                    profile,
                    "--json",
                ],
                0,
            );
            assert_eq!(
                c["verdict"], "FEASIBLE",
                "{name} under {profile}: {}",
                c["reason"]
            );
        }
    }
    // The knee extension moves the standard patient's knee from 90° to 75° and back, read back
    // from the poses with the patient's leg model (not from the prescription).
    let dir = std::env::temp_dir().join(format!("pkm_5p_list_{}", std::process::id()));
    std::fs::create_dir_all(&dir).unwrap();
    let patient = dir.join("p.toml");
    let o = pkm(&[
        "--robot",
        "upv-5p",
        "exercise",
        "patient",
        "--height",
        "1.75",
        "--mass",
        "75",
        "--out",
        patient.to_str().unwrap(),
    ]);
    assert_eq!(
        o.status.code(),
        Some(0),
        "{}",
        String::from_utf8_lossy(&o.stderr)
    );
    let i = pkm_json(
        &[
            "--robot",
            "upv-5p",
            "exercise",
            "inspect",
            "5p-knee-extension",
            "--patient",
            patient.to_str().unwrap(),
            "--json",
        ],
        0,
    );
    let knee = &i["knee_deg"];
    let (lo, hi) = (knee["min"].as_f64().unwrap(), knee["max"].as_f64().unwrap());
    assert_eq!(i["reachable"], true, "{i}");
    assert!((lo - 75.0).abs() < 0.01 && (hi - 90.0).abs() < 0.01, "{i}");
    // On the 3UPS-RPU the names are unknown, and the message says whose they are.
    pkm_fails(
        &["check", "5p-knee-extension"],
        2,
        "made for the robot upv-5p",
    );
    // The paper's list is the 3UPS-RPU's.
    let v = pkm_json(&["traj", "list", "--json"], 0);
    assert!(v.to_string().contains("tr1") && !v.to_string().contains("5p-"));
    std::fs::remove_dir_all(&dir).ok();
}
