//! An optimum that agrees with itself: seeds agree, the families nest (4v ≥ 7v ≥ 11v), the
//! alternatives are distinct and dense-feasible, and the run says how sure it is.

use crate::common::{geometry_values, pkm, pkm_json};
use pkm_core::design::{optimize, DesignSpace, OptimizeOptions};
use pkm_core::robot::Robot;
use pkm_core::trajectory::builtin;
use serde_json::Value;

#[test]
fn seeds_one_to_five_agree_within_half_a_percent_on_every_exercise() {
    let robot = Robot::upv_3ups_rpu();
    for name in ["tr1", "tr2", "tr3", "tr4", "tr5", "tr6", "tr7", "tr8"] {
        let traj = builtin(name).unwrap();
        let objectives: Vec<f64> = (1..=5)
            .map(|seed| {
                let mut opts = OptimizeOptions::default();
                opts.multistart.seed = seed;
                let o = optimize(&robot, &traj, &DesignSpace::seven(), &opts, &|| {}).unwrap();
                assert!(o.usable(), "{name} seed {seed}");
                o.objective_n2
            })
            .collect();
        let lo = objectives.iter().copied().fold(f64::INFINITY, f64::min);
        let hi = objectives.iter().copied().fold(0.0, f64::max);
        assert!(
            hi <= lo * 1.005,
            "{name}: seeds 1-5 give {objectives:?} (spread {:.2} %)",
            100.0 * (hi / lo - 1.0)
        );
    }
}

#[test]
fn the_families_nest_and_alternatives_are_distinct_and_dense_feasible() {
    let dir = std::env::temp_dir().join(format!("pkm-optimum-{}", std::process::id()));
    std::fs::create_dir_all(&dir).unwrap();
    let file = dir.join("study.toml");
    std::fs::write(&file, "exercises = [\"tr1\", \"tr2\", \"tr6\"]\n").unwrap();
    let v = pkm_json(
        &[
            "study",
            "--file",
            file.to_str().unwrap(),
            "--no-buildable",
            "--json",
        ],
        0,
    );
    let mut improved = 0;
    for (name, e) in v["exercises"].as_object().unwrap() {
        let obj = |k: &str| e[k]["objective_N2"].as_f64().unwrap();
        // 11v falls back to the 7v answer when its own search does worse, so ≤ holds by
        // construction; what says something is that the freedom pays somewhere.
        if obj("11v") < obj("7v") * (1.0 - 1e-3) {
            improved += 1;
        }
        let usable = |k: &str| e[k]["feasible"] == true && e[k]["dense_feasible"] == true;
        assert!(usable("7v") && usable("11v"), "{name}");
        assert!(
            obj("11v") <= obj("7v"),
            "{name}: 11v {} above 7v {}",
            obj("11v"),
            obj("7v")
        );
        if usable("4v") {
            assert!(
                obj("4v") >= obj("7v"),
                "{name}: 4v {} below 7v {}",
                obj("4v"),
                obj("7v")
            );
        }
        // Alternatives: within 2 %, apart by more than 10 mm or 5°, each dense-feasible.
        let best = &e["7v"];
        let alts = best["alternatives"].as_array().unwrap();
        assert!(alts.len() <= 5);
        for (i, a) in alts.iter().enumerate() {
            let above = a["above_best_percent"].as_f64().unwrap();
            assert!((0.0..=2.0).contains(&above), "{name}: {above}");
            let d = &a["differs_by"];
            assert!(d[0].as_f64().unwrap() > 10.0 || d[1].as_f64().unwrap() > 5.0);
            let g = geometry_values(&a["geometry"]);
            let c = pkm_json(&["check", name, "--geometry-values", &g, "--json"], 0);
            assert_eq!(c["feasible"], true, "{name} alternative {i}");
            for b in &alts[..i] {
                assert_ne!(a["geometry"], b["geometry"]);
            }
        }
        let conf = &best["confidence"];
        assert!(
            conf["local_answers"].as_u64().unwrap() >= conf["distinct_optima"].as_u64().unwrap()
        );
        assert!(conf["reached_best"].as_u64().unwrap() >= 1);
    }
    assert!(
        improved >= 1,
        "no exercise gains from freeing every anchor (11v = 7v everywhere)"
    );
    assert!(!v["exercises"]["tr1"]["7v"]["alternatives"]
        .as_array()
        .unwrap()
        .is_empty());
    // The run's settings are in the file: starts, seed, load, solver and its tolerances.
    let s = &v["settings"]["options"];
    assert_eq!(s["starts"], 64);
    assert_eq!(pkm_core::workflow::DEFAULT_STUDY_STARTS, 64);
    assert_eq!(s["load"]["force_N"], serde_json::json!([45.0, 0.0, -45.0]));
    assert!(s["solver_settings"]["ftol_rel"].is_number());
    std::fs::remove_dir_all(&dir).ok();
}

#[test]
fn seeds_flag_reports_the_spread() {
    let v: Value = pkm_json(&["optimize", "tr5", "--seeds", "3", "--json"], 0);
    let sp = &v["seeds"];
    assert_eq!(sp["seeds"], serde_json::json!([1, 2, 3]));
    assert!(sp["spread_percent"].as_f64().unwrap() < 0.5);
    let text =
        String::from_utf8_lossy(&pkm(&["optimize", "tr5", "--seeds", "2"]).stdout).to_string();
    assert!(
        text.contains("spread") && text.contains("confidence:"),
        "{text}"
    );
    let out = pkm(&["optimize", "tr5", "--seeds", "0"]);
    assert_eq!(out.status.code(), Some(2));
}

#[test]
fn angle_corners_add_sixteen_starts_each_and_reach_tr1s_eleven_number_optimum() {
    // Tr1's best 11-number layout: 106,057.7 N² in long runs (GUIDE.md, BENCHMARKS.md).
    let v: Value = pkm_json(
        &[
            "optimize",
            "tr1",
            "--vars",
            "11",
            "--starts",
            "1",
            "--angle-corners",
            "2",
            "--json",
        ],
        0,
    );
    assert_eq!(v["starts"], 33);
    let f = v["objective_N2"].as_f64().unwrap();
    assert!(f <= 106_057.7 * 1.005, "{f}");
    let request = pkm(&["optimize", "tr1", "--angle-corners", "3", "--print-request"]);
    let r: Value = serde_json::from_slice(&request.stdout).unwrap();
    assert_eq!(r["angle_corners"], 3);
}
