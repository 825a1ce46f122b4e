//! `pkm certify` and the certificates of optimize and holes, end to end.

use crate::common::{geometry_values, lab_file, pkm, pkm_fails, pkm_json};

#[test]
fn cf0_on_tr1_is_not_certified_and_cf1_is() {
    let j = pkm_json(&["--geometry", "cf0", "certify", "tr1", "--json"], 1);
    assert_eq!(j["certified"], false);
    let f = &j["failures"][0];
    assert_eq!(f["kind"], "singularity");
    let t = [f["t"][0].as_f64().unwrap(), f["t"][1].as_f64().unwrap()];
    assert!(
        (t[0] - 2.4).abs() < 1e-3 || (t[1] - 2.4).abs() < 1e-3,
        "{t:?}"
    );
    assert!(f["witness"]["value_at_most"].as_f64().unwrap() < 0.0);
    assert!(j["boxes"].as_u64().unwrap() > 0);
    let out = pkm(&["--geometry", "cf1", "certify", "tr1"]);
    assert_eq!(out.status.code(), Some(0));
    let text = String::from_utf8_lossy(&out.stdout);
    assert!(text.contains("verdict: CERTIFIED"), "{text}");
    // Under which load, and how far from the limits the layout runs.
    assert!(
        text.contains("load F = (45, 0, -45) N") && text.contains("stroke margin"),
        "{text}"
    );
    // The lab profile adds the near-singular floors; tr5 leaves limb 1's stroke on cf1.
    let j = pkm_json(
        &[
            "--geometry",
            "cf1",
            "certify",
            "tr5",
            "--profile",
            "lab",
            "--json",
        ],
        1,
    );
    let kinds: Vec<&str> = j["failures"]
        .as_array()
        .unwrap()
        .iter()
        .map(|f| f["kind"].as_str().unwrap())
        .collect();
    assert!(
        kinds.contains(&"stroke") && kinds.contains(&"joint_angle"),
        "{kinds:?}"
    );
    assert_eq!(j["profile"], "lab");
}

#[test]
fn a_small_budget_is_undecided_and_bad_input_is_refused() {
    let out = pkm(&["--geometry", "cf1", "certify", "tr1", "--boxes", "2"]);
    assert_eq!(out.status.code(), Some(1));
    let text = String::from_utf8_lossy(&out.stdout);
    assert!(
        text.contains("UNDECIDED") && text.contains("raise --boxes"),
        "{text}"
    );
    pkm_fails(&["certify", "tr1", "--boxes", "0"], 2, "--boxes");
    pkm_fails(&["certify", "tr1", "--tolerance", "1"], 2, "--tolerance");
    pkm_fails(&["certify", "nosuch"], 2, "nosuch");
    pkm_fails(&["holes", "tr1", "--suggest", "--certify"], 2, "--certify");
}

#[test]
fn a_lab_recording_is_certified_between_its_rows_as_the_check_judges_its_samples() {
    let Some(f) = lab_file("ref_cart_TRR15_CF1_VS1.txt") else {
        return;
    };
    let f = f.to_str().unwrap();
    let check = pkm_json(
        &[
            "--geometry",
            "cf1",
            "check",
            "--cart",
            f,
            "--profile",
            "lab",
            "--json",
        ],
        1,
    );
    assert_eq!(check["feasible"], false);
    let j = pkm_json(
        &[
            "--geometry",
            "cf1",
            "certify",
            "--cart",
            f,
            "--profile",
            "lab",
            "--json",
        ],
        1,
    );
    assert_eq!(j["certified"], false);
    assert!(j["failures"]
        .as_array()
        .unwrap()
        .iter()
        .any(|f| f["kind"] != "undecided"));
    // The recording kept away from the singularity passes the paper's limits, at every instant.
    let Some(g) = lab_file("ref_cart_TRR15_CF1_VNS1.txt") else {
        return;
    };
    let g = g.to_str().unwrap();
    let check = pkm_json(&["--geometry", "cf1", "check", "--cart", g, "--json"], 0);
    assert_eq!(check["feasible"], true);
    let j = pkm_json(&["--geometry", "cf1", "certify", "--cart", g, "--json"], 0);
    assert_eq!(j["certified"], true);
}

#[test]
fn optimize_and_holes_accept_only_certified_layouts() {
    let o = pkm_json(
        &[
            "optimize",
            "tr5",
            "--starts",
            "24",
            "--certify",
            "--tolerance",
            "0.5,0.2",
            "--json",
        ],
        0,
    );
    assert_eq!(o["certificate"]["certified"], true);
    assert_eq!(o["certificate"]["tolerance"]["mm"], 0.5);
    // The certified layout passes `pkm certify` on its own.
    let g = geometry_values(&o["geometry"]);
    let c = pkm_json(
        &[
            "--geometry-values",
            &g,
            "certify",
            "tr5",
            "--tolerance",
            "0.5,0.2",
            "--json",
        ],
        0,
    );
    assert_eq!(c["certified"], true);
    let h = pkm_json(
        &["holes", "tr1", "--certify", "--no-continuous", "--json"],
        0,
    );
    assert_eq!(h["certificate"]["certified"], true);
    assert!(h["certify_tried"].as_u64().unwrap() >= 1);
    let g = geometry_values(&h["best"]["geometry"]);
    pkm_json(&["--geometry-values", &g, "certify", "tr1", "--json"], 0);
}

#[test]
fn fk_all_lists_every_assembly_mode_and_track_names_the_one_it_jumps_to() {
    for pose in ["0,0.7,0,0", "0.05,0.72,0.1,-0.05", "-0.06,0.66,-0.1,0.15"] {
        let p = pkm_json(&["pose", "--pose", pose, "--json"], 0);
        let q: Vec<String> = p["q"]
            .as_array()
            .unwrap()
            .iter()
            .map(|v| format!("{}", v.as_f64().unwrap()))
            .collect();
        let q = q.join(",");
        let all = pkm_json(&["fk", "--all", "--lengths", &q, "--json"], 0);
        assert_eq!(all["complete"], true, "{all}");
        let target: Vec<f64> = pose.split(',').map(|v| v.parse().unwrap()).collect();
        let sols = all["solutions"].as_array().unwrap();
        assert!(sols.len() >= 2, "{all}");
        let ik = sols
            .iter()
            .position(|s| (0..4).all(|i| (s["pose"][i].as_f64().unwrap() - target[i]).abs() < 1e-7))
            .expect("the IK pose is among the solutions");
        assert_eq!(all["level_start"].as_u64(), Some(ik as u64));
        for s in sols {
            assert!(s["pose"][1].as_f64().unwrap() > 0.0);
            assert!(s["residual_m"].as_f64().unwrap() < 1e-9);
            assert!(s["det"].is_number() && s["within_limits"].is_boolean());
        }
    }
    pkm_fails(&["fk", "--all", "--lengths", "0.7,0.7,0.7"], 2, "--lengths");
    pkm_fails(
        &["fk", "--all", "--lengths", "0.7,0.7,0.7,-1"],
        2,
        "--lengths",
    );
    // CF0 on the paper's experiment: the tracked platform jumps at xm = 0 into the mode of the
    // other det Φx sign.
    let t = pkm_json(
        &["--geometry", "cf0", "track", "tr1-experiment", "--json"],
        1,
    );
    let j = &t["departure"]["jump"];
    let (tracked, reference) = (
        j["tracked"].as_u64().unwrap(),
        j["reference"].as_u64().unwrap(),
    );
    assert_ne!(tracked, reference);
    let det = |k: u64| j["modes"]["solutions"][k as usize]["det"].as_f64().unwrap();
    assert!(det(tracked) * det(reference) < 0.0, "{j}");
    let out = pkm(&["--geometry", "cf0", "track", "tr1-experiment"]);
    let text = String::from_utf8_lossy(&out.stdout);
    assert!(text.contains("the platform is in mode"), "{text}");
}

/// CF0 crosses det Φx = 0 at t = 10 s of Tr7 and Tr8 (xm = 0, a sample exactly on the
/// singularity): the certificate lists that crossing as the check does, bracketing the zero.
#[test]
fn a_crossing_that_lands_on_a_sample_is_listed() {
    for tr in ["tr7", "tr8"] {
        let check = pkm_json(&["--geometry", "cf0", "check", tr, "--json"], 1);
        let sampled: Vec<f64> = check["crossings"]
            .as_array()
            .unwrap()
            .iter()
            .map(|c| c["t"].as_f64().unwrap())
            .collect();
        assert!(sampled.contains(&10.0), "{tr}: {sampled:?}");
        let cert = pkm_json(&["--geometry", "cf0", "certify", tr, "--json"], 1);
        let crossings = cert["det_crossings"].as_array().unwrap();
        assert_eq!(crossings.len(), sampled.len(), "{tr}: {crossings:?}");
        let at10 = crossings
            .iter()
            .find(|c| {
                let (a, b) = (c["t"][0].as_f64().unwrap(), c["t"][1].as_f64().unwrap());
                a < 10.0 && 10.0 < b && b - a < 0.01
            })
            .unwrap_or_else(|| panic!("{tr}: no crossing bracketing t = 10 s: {crossings:?}"));
        assert_eq!(at10["proven"], true);
        assert_eq!(at10["sign_before"], -at10["sign_after"].as_i64().unwrap());
    }
}
