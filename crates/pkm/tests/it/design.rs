//! The optimizer and the study: the problem computed two ways, gradients against finite
//! differences, the paper's Tr5 case, reproducibility, dense verification, the study, bad input.

use crate::common::{geometry_values, pkm, pkm_fails, pkm_json};
use pkm_core::design::{optimize, DesignProblem, DesignSpace, OptimizeOptions};
use pkm_core::evaluation::PoseEvaluation;
use pkm_core::feasibility::Limits;
use pkm_core::model::Model;
use pkm_core::robot::{Geometry, MobilePlatform, Robot};
use pkm_core::statics::{ExternalLoad, StaticsOptions};
use pkm_core::trajectory::{builtin, via_points, Trajectory};

/// The paper's problem with (20) exactly: no margin on the normalized singularity constraint.
fn problem(traj: &Trajectory, space: DesignSpace, p: usize) -> DesignProblem {
    let robot = Robot::upv_3ups_rpu();
    let limits = Limits {
        det_ratio_margin: 0.0,
        ..Limits::of(&robot)
    };
    let via = via_points(traj, p).unwrap();
    DesignProblem::new(
        robot,
        space,
        limits,
        &via,
        ExternalLoad::paper(),
        StaticsOptions::default(),
    )
    .unwrap()
}

#[test]
fn objective_and_constraints_two_ways() {
    let traj = builtin("tr2").unwrap();
    let g = Geometry::preset("cf1").unwrap();
    for space in [
        DesignSpace::seven(),
        DesignSpace::four(MobilePlatform {
            platform_radius: 0.3,
            beta_md: 50f64.to_radians(),
            beta_mi: 90f64.to_radians(),
        }),
    ] {
        let pr = problem(&traj, space.clone(), 11);
        let x = space.project(&g).unwrap();
        let v = pr.values(&x);
        let robot = Robot::upv_3ups_rpu();
        let model = Model::new(robot.clone(), g).unwrap();
        let evals: Vec<PoseEvaluation> = pr
            .points()
            .iter()
            .map(|s| {
                model
                    .evaluate(
                        &s.pose,
                        &s.velocity,
                        &ExternalLoad::paper(),
                        &StaticsOptions::default(),
                    )
                    .unwrap()
            })
            .collect();
        let direct: f64 = evals.iter().map(|e| e.forces.unwrap().norm_squared()).sum();
        assert!(
            (v.objective_n2 - direct).abs() < 1e-9 * direct,
            "{} vs {direct}",
            v.objective_n2
        );
        let det_ref = evals
            .iter()
            .map(|e| e.det)
            .max_by(|a, b| a.abs().total_cmp(&b.abs()))
            .unwrap();
        let per = pr.constraints_per_point();
        assert_eq!(per, 13);
        for (k, e) in evals.iter().enumerate() {
            let block = &v.constraints[k * per..(k + 1) * per];
            // (20) written as the paper does, divided by det_ref².
            let paper20 = 2.0 * det_ref * e.det - e.det * e.det;
            assert!((block[0] - paper20 / (det_ref * det_ref)).abs() < 1e-12);
            for i in 0..4 {
                let lmin = robot.strokes.min_length_m[i];
                assert!((block[1 + i] - (e.lengths[i] - lmin) / 0.28).abs() < 1e-12);
                assert!((block[5 + i] - (lmin + 0.28 - e.lengths[i]) / 0.28).abs() < 1e-12);
                let angle = e.joint_angles_deg[i].to_radians();
                assert!((block[9 + i] - (angle.cos() - 45f64.to_radians().cos())).abs() < 1e-12);
            }
        }
    }
}

#[test]
fn gradients_match_finite_differences() {
    for (name, space) in [
        ("tr5", DesignSpace::seven()),
        (
            "tr8",
            DesignSpace::four(MobilePlatform {
                platform_radius: 0.23,
                beta_md: 90f64.to_radians(),
                beta_mi: 100f64.to_radians(),
            }),
        ),
    ] {
        let traj = builtin(name).unwrap();
        let pr = problem(&traj, space.clone(), 11);
        // A non-singular layout inside the bounds.
        let x: Vec<f64> = match space.dim() {
            7 => vec![0.38, 0.23, -0.06, 0.44, 0.32, 1.65, 1.08],
            _ => vec![0.38, 0.10, 1.40, 0.60],
        };
        let v = pr.values_and_gradients(&x);
        assert!(v.forces_defined);
        let h = 1e-6;
        for j in 0..x.len() {
            let mut xp = x.clone();
            xp[j] += h;
            let mut xm = x.clone();
            xm[j] -= h;
            let (vp, vm) = (pr.values(&xp), pr.values(&xm));
            let fd = (vp.objective_n2 - vm.objective_n2) / (2.0 * h);
            let exact = v.objective_grad[j];
            assert!(
                (fd - exact).abs() <= 1e-5 * exact.abs().max(1.0),
                "{name} ∂f/∂x{j}: {exact} vs FD {fd}"
            );
            for c in 0..v.constraints.len() {
                let fd = (vp.constraints[c] - vm.constraints[c]) / (2.0 * h);
                let exact = v.constraint_gradient(c)[j];
                assert!(
                    (fd - exact).abs() <= 1e-6 * exact.abs().max(1.0),
                    "{name} ∂g{c}/∂x{j}: {exact} vs FD {fd}"
                );
            }
        }
    }
}

#[test]
fn paper_setup_converges_on_tr5_from_cf0() {
    let v = pkm_json(&["optimize", "tr5", "--paper", "--json"], 0);
    assert_eq!(v["feasible"], true);
    assert_eq!(v["starts"], 1);
    assert_eq!(v["start_index"], 0);
    // CF0 itself is infeasible on Tr5 (limb 1 over its stroke): the answer moved away from it.
    let cf0 = pkm_json(&["check", "tr5", "--geometry", "cf0", "--json"], 1);
    assert!(cf0["difficulties"]
        .as_array()
        .unwrap()
        .iter()
        .any(|d| d == "stroke"));
    assert_ne!(v["geometry"], cf0["geometry"]);
    for key in [
        "objective_N2",
        "design",
        "geometry",
        "evaluations",
        "seconds",
        "dense_feasible",
    ] {
        assert!(!v[key].is_null(), "missing {key}");
    }
}

#[test]
fn same_seed_same_result() {
    let traj = builtin("tr3").unwrap();
    let robot = Robot::upv_3ups_rpu();
    let mut opts = OptimizeOptions::default().with_starts(12);
    opts.multistart.seed = 7;
    let a = optimize(&robot, &traj, &DesignSpace::seven(), &opts, &|| {}).unwrap();
    let b = optimize(&robot, &traj, &DesignSpace::seven(), &opts, &|| {}).unwrap();
    assert_eq!(a.x, b.x);
    assert_eq!(a.objective_n2, b.objective_n2);
    assert_eq!(a.start_index, b.start_index);
    let c = pkm_json(
        &["optimize", "tr3", "--starts", "12", "--seed", "7", "--json"],
        0,
    );
    let xs: Vec<f64> = c["x"]
        .as_array()
        .unwrap()
        .iter()
        .map(|v| v.as_f64().unwrap())
        .collect();
    assert_eq!(xs, a.x);
}

#[test]
fn dense_verification_adds_samples_until_the_grid_is_clean() {
    let dir = std::env::temp_dir().join(format!("pkm-dense-{}", std::process::id()));
    std::fs::create_dir_all(&dir).unwrap();
    let f = dir.join("outback.toml");
    std::fs::write(
        &f,
        "[start]\nx_m = -0.15\nz_m = 0.70\ntheta_deg = -15\npsi_deg = -15\n\
         [[segment]]\nkind = \"line\"\nto_x_m = 0.15\nto_z_m = 0.78\nspeed_m_s = 0.02\nto_theta_deg = 15\nto_psi_deg = 15\n\
         [[segment]]\nkind = \"line\"\nto_x_m = -0.15\nto_z_m = 0.70\nspeed_m_s = 0.02\nto_theta_deg = -15\nto_psi_deg = -15\n",
    )
    .unwrap();
    let p = f.to_str().unwrap();
    // Three via points (both ends and the far end of the out-and-back) let the paper's set-up
    // put a singularity between them: feasible at the via points, not on the dense grid.
    let paper = pkm_json(&["optimize", p, "--via", "3", "--paper", "--json"], 0);
    assert_eq!(paper["feasible"], true);
    assert_eq!(paper["dense_feasible"], false);
    let v = pkm_json(&["optimize", p, "--via", "3", "--starts", "1", "--json"], 0);
    assert_eq!(v["feasible"], true);
    assert_eq!(v["dense_feasible"], true);
    assert!(v["dense_rounds"].as_u64().unwrap() >= 1);
    assert!(!v["added_times"].as_array().unwrap().is_empty());
    // pkm check agrees with the optimizer's dense verdict.
    let geom = geometry_values(&v["geometry"]);
    let c = pkm_json(
        &[
            "check",
            p,
            "--geometry-values",
            &geom,
            "--load",
            "45,0,-45",
            "--json",
        ],
        0,
    );
    assert_eq!(c["feasible"], true);
    std::fs::remove_dir_all(&dir).ok();
}

#[test]
fn tr8_paper_has_no_feasible_layout() {
    let out = pkm(&["optimize", "tr8-paper", "--starts", "16", "--json"]);
    assert_eq!(out.status.code(), Some(1));
    let v: serde_json::Value = serde_json::from_slice(&out.stdout).unwrap();
    assert_eq!(v["dense_feasible"], false);
    assert!(!v["violations"].as_array().unwrap().is_empty());
    let text = String::from_utf8_lossy(&pkm(&["optimize", "tr8-paper", "--starts", "4"]).stdout)
        .to_string();
    assert!(text.contains("no feasible layout found"), "{text}");
}

#[test]
fn study_finds_dense_feasible_layouts_and_check_agrees() {
    let dir = std::env::temp_dir().join(format!("pkm-study-{}", std::process::id()));
    let out = pkm(&["study", "--out", dir.to_str().unwrap()]);
    assert_eq!(
        out.status.code(),
        Some(0),
        "{}",
        String::from_utf8_lossy(&out.stderr)
    );
    let text = String::from_utf8_lossy(&out.stdout);
    assert!(text.contains("Table 2") && text.contains("Table 3"));
    // Not on a terminal: no progress bar, at most a plain line every 10 s with the time left.
    let err = String::from_utf8_lossy(&out.stderr);
    for line in err.lines() {
        assert!(
            line.starts_with("progress: study: ") && line.contains(" after "),
            "{err}"
        );
    }
    assert!(!err.contains('\r') && !err.contains('\u{1b}'), "{err}");
    let results: serde_json::Value =
        serde_json::from_str(&std::fs::read_to_string(dir.join("results.json")).unwrap()).unwrap();
    let t2 = std::fs::read_to_string(dir.join("table2.md")).unwrap();
    let t3 = std::fs::read_to_string(dir.join("table3.md")).unwrap();
    let f7 = t2.lines().find(|l| l.starts_with("| F 7v |")).unwrap();
    assert_eq!(f7.matches(" ✓").count(), 8, "{f7}");
    assert!(t2.contains("✓: interval-certified"));
    let cf0 = Geometry::preset("cf0").unwrap();
    for i in 1..=8 {
        let name = format!("tr{i}");
        let e = &results["exercises"][&name];
        let seven = &e["7v"];
        assert_eq!(seven["feasible"], true, "{name}");
        assert_eq!(seven["dense_feasible"], true, "{name}");
        // Accepted only with its interval certificate, marked in Table 2.
        assert_eq!(seven["certificate"]["certified"], true, "{name}");
        // A layout the dense check refutes is not certified again; every other one is.
        assert_eq!(
            e["4v"]["certificate"].is_object(),
            e["4v"]["dense_feasible"] == true,
            "{name}"
        );
        // Wherever CF0 is feasible at the via points, the optimum is below CF0's objective.
        let traj = builtin(&name).unwrap();
        let pr = problem(&traj, DesignSpace::seven(), 11);
        let x0 = DesignSpace::seven().project(&cf0).unwrap();
        let v0 = pr.values(&x0);
        if v0.max_violation() <= 1e-7 && v0.forces_defined {
            assert!(
                seven["objective_N2"].as_f64().unwrap() < v0.objective_n2,
                "{name}"
            );
        }
        // Re-checking the returned layout agrees with the dense verdict.
        let geom = geometry_values(&seven["geometry"]);
        let c = pkm_json(
            &[
                "check",
                &name,
                "--geometry-values",
                &geom,
                "--load",
                "45,0,-45",
                "--json",
            ],
            0,
        );
        assert_eq!(c["feasible"], true, "{name}");
        // An exercise without a feasible 4v layout says so and keeps its 7v layout.
        let four = &e["4v"];
        if four["dense_feasible"] != true || four["feasible"] != true {
            assert!(
                t2.contains(&format!("{name}: no feasible 4-variable layout")),
                "{t2}"
            );
            assert!(t3.contains(&format!("{name} (7v fallback)")), "{t3}");
        } else {
            assert_eq!(four["design"]["Rm"], results["median_mobile"]["Rm_m"]);
        }
    }
    let m = &results["median_mobile"];
    let rm_mm = m["Rm_m"].as_f64().unwrap() * 1000.0;
    assert!(
        (rm_mm / 10.0 - (rm_mm / 10.0).round()).abs() < 1e-9,
        "Rm rounded to 10 mm: {rm_mm}"
    );
    let md = m["beta_MD_deg"].as_f64().unwrap();
    assert!((md / 10.0 - (md / 10.0).round()).abs() < 1e-9);
    std::fs::remove_dir_all(&dir).ok();
}

#[test]
fn study_file_and_bad_design_input() {
    let dir = std::env::temp_dir().join(format!("pkm-studyfile-{}", std::process::id()));
    std::fs::create_dir_all(&dir).unwrap();
    let f = dir.join("s.toml");
    let p = f.to_str().unwrap();
    std::fs::write(&f, "exercises = [\"tr1\", \"tr3\"]\nstarts = 8\nvia = 6\nload_N = [0, 0, -45]\n[rounding]\nRm_mm = 5\nangle_deg = 5\n[bounds]\nds = [-0.1, 0.1]\n").unwrap();
    let v = pkm_json(&["study", "--file", p, "--json"], 0);
    assert_eq!(v["exercises"].as_object().unwrap().len(), 2);
    let ds = v["exercises"]["tr1"]["7v"]["design"]["ds"]
        .as_f64()
        .unwrap();
    assert!(ds.abs() <= 0.1 + 1e-12);
    assert_eq!(v["exercises"]["tr3"]["7v"]["starts"], 8);
    std::fs::write(&f, "exercises = [\"tr1\"]\nstartz = 8\n").unwrap();
    pkm_fails(&["study", "--file", p], 2, "startz");
    std::fs::write(&f, "exercises = [\"tr99\"]\n").unwrap();
    pkm_fails(&["study", "--file", p], 2, "tr99");
    std::fs::write(&f, "[bounds]\nR = [0.5, 0.2]\n").unwrap();
    pkm_fails(
        &["study", "--file", p],
        2,
        "lower bound 0.5 is above upper bound 0.2",
    );
    std::fs::write(&f, "[bounds]\nQ = [0.1, 0.2]\n").unwrap();
    pkm_fails(&["study", "--file", p], 2, "unknown variable 'Q'");
    std::fs::write(&f, "via = 1\n").unwrap();
    pkm_fails(&["study", "--file", p], 2, "via");
    pkm_fails(
        &["optimize", "tr1", "--via", "1"],
        2,
        "--via: must be between 2 and",
    );
    pkm_fails(&["optimize", "tr99"], 2, "tr99");
    pkm_fails(&["optimize", "tr1", "--vars", "5"], 2, "7, 4 or 11");
    pkm_fails(
        &[
            "optimize",
            "tr1",
            "--bounds",
            "0.5:0.2,0.15:0.3,-0.15:0.15,0.1:3,0.1:3,0.1:3,0.1:3",
        ],
        2,
        "above upper bound",
    );
    pkm_fails(&["optimize", "tr1", "--bounds", "0.2:0.5"], 2, "expected 7");
    pkm_fails(
        &["optimize", "tr1", "--fixed-mobile", "0.2,1,1"],
        2,
        "--fixed-mobile: applies to 4 variables only",
    );
    pkm_fails(
        &["optimize", "tr1", "--vars", "4", "--fixed-mobile", "0.2,1"],
        2,
        "--fixed-mobile",
    );
    std::fs::remove_dir_all(&dir).ok();
}

#[test]
fn optimized_mobile_platform_gives_every_exercise_a_4v_layout() {
    let dir = std::env::temp_dir().join(format!("pkm-mobile-{}", std::process::id()));
    std::fs::create_dir_all(&dir).unwrap();
    let f = dir.join("s.toml");
    std::fs::write(&f, "exercises = [\"tr6\", \"tr7\", \"tr8\"]\nstarts = 16\n").unwrap();
    let v = pkm_json(
        &[
            "study",
            "--file",
            f.to_str().unwrap(),
            "--mobile",
            "optimize",
            "--json",
        ],
        0,
    );
    let m = &v["optimized_mobile"];
    assert!(m["Rm_m"].as_f64().is_some());
    for name in ["tr6", "tr7", "tr8"] {
        let e = &v["exercises"][name]["4v_optimized_mobile"];
        assert_eq!(e["feasible"], true, "{name}");
        assert_eq!(e["dense_feasible"], true, "{name}");
        assert_eq!(e["design"]["Rm"], m["Rm_m"], "{name}");
    }
    std::fs::remove_dir_all(&dir).ok();
}

#[test]
fn cobyla_is_a_drop_in_solver() {
    let v = pkm_json(
        &[
            "optimize", "tr1", "--solver", "cobyla", "--starts", "4", "--json",
        ],
        0,
    );
    assert_eq!(v["solver"], "cobyla");
    assert_eq!(v["feasible"], true);
    assert_eq!(v["dense_feasible"], true);
    let s = pkm_json(&["optimize", "tr1", "--starts", "4", "--json"], 0);
    assert_eq!(s["solver"], "slsqp");
    // Both land in the same region of cost (the paper's optima are ~1.5e5 N² here).
    let (a, b) = (
        v["objective_N2"].as_f64().unwrap(),
        s["objective_N2"].as_f64().unwrap(),
    );
    assert!(a < 3e5 && b < 3e5, "{a} {b}");
    pkm_fails(&["optimize", "tr1", "--solver", "nlopt"], 2, "nlopt");
}
