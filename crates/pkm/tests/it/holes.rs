//! `pkm holes` and `pkm plan` end to end: answers that `pkm check` accepts, honest negatives,
//! new holes that make an exercise pass, and catalogue errors naming file, line and key.

use crate::common::{geometry_values, pkm, pkm_fails, pkm_json};
use serde_json::Value;

fn passes(exercise: &str, geometry: &Value, profile: &str) {
    let g = geometry_values(geometry);
    let v = pkm_json(
        &[
            "check",
            exercise,
            "--geometry-values",
            &g,
            "--profile",
            profile,
            "--json",
        ],
        0,
    );
    assert_eq!(v["feasible"], true, "{exercise} on {g}");
}

#[test]
fn the_best_layout_of_the_built_catalogue_passes_the_check() {
    let v = pkm_json(&["holes", "tr1", "--json"], 0);
    assert_eq!(v["searched"], 112_896);
    assert!(v["feasible"].as_u64().unwrap() > 1000);
    let best = &v["best"];
    assert_eq!(best["geometry"].as_array().unwrap().len(), 11);
    let f = best["objective_N2"].as_f64().unwrap();
    assert!(f > 1e5 && f < 2e5, "{f}");
    let holes = best["holes"].as_object().unwrap();
    assert_eq!(holes.len(), 7);
    assert!(holes["base.limb2"]["angle_deg"].is_number());
    assert!(holes["base.limb1"]["x_mm"].as_f64().unwrap() < 0.0);
    let ranking = v["ranking"].as_array().unwrap();
    assert_eq!(ranking.len(), 5);
    assert!(ranking[0]["objective_N2"].as_f64().unwrap() >= f);
    assert!(v["continuous_optimum_N2"].as_f64().unwrap().is_finite());
    assert!(v["seconds"].as_f64().unwrap() > 0.0);
    assert!(v["margins"]["stroke_mm"].is_array());
    passes("tr1", &best["geometry"], "paper");
    for r in ranking {
        passes("tr1", &r["geometry"], "paper");
    }

    let v = pkm_json(
        &[
            "holes",
            "tr5",
            "--profile",
            "lab",
            "--stroke-margin-mm",
            "2",
            "--no-continuous",
            "--json",
        ],
        0,
    );
    assert_eq!(v["profile"], "lab");
    assert!(v["continuous_optimum_N2"].is_null());
    let g = geometry_values(&v["best"]["geometry"]);
    let c = pkm_json(
        &[
            "check",
            "tr5",
            "--geometry-values",
            &g,
            "--profile",
            "lab",
            "--stroke-margin-mm",
            "2",
            "--json",
        ],
        0,
    );
    assert_eq!(c["feasible"], true);
}

#[test]
fn an_exercise_no_layout_runs_gets_its_reason_and_new_holes_that_make_it_pass() {
    let out = pkm(&["holes", "tr6", "--no-continuous"]);
    assert_eq!(out.status.code(), Some(1));
    let text = String::from_utf8_lossy(&out.stdout);
    assert!(
        text.contains("limb 1: 0 of 16 hole pairs pass on their own (limb 1 below its stroke"),
        "{text}"
    );
    let v = pkm_json(&["holes", "tr6", "--suggest", "--json"], 0);
    let new = v["new_holes"].as_array().unwrap();
    assert_eq!(new.len(), 1);
    assert_eq!(new[0]["platform"], "base");
    assert_eq!(new[0]["limb"], 1);
    let layout = &v["layouts"]["tr6"];
    assert_eq!(layout["new_holes"], 1);
    passes("tr6", &layout["geometry"], "paper");
    // Served already, or with new holes: every exercise of the list passes on its layout.
    let v = pkm_json(&["holes", "tr1,tr6", "--suggest", "--json"], 0);
    assert_eq!(v["served_already"], serde_json::json!(["tr1"]));
    for e in ["tr1", "tr6"] {
        passes(e, &v["layouts"][e]["geometry"], "paper");
    }
}

#[test]
fn exercises_one_new_hole_cannot_serve_get_the_fewest_more_and_a_session_shares_them() {
    // A catalogue of CF0's holes alone: Tr6 needs two new holes at once.
    let dir = std::env::temp_dir().join(format!("pkm-two-holes-{}", std::process::id()));
    std::fs::create_dir_all(&dir).unwrap();
    let cat = dir.join("only-cf0.toml");
    std::fs::write(
        &cat,
        "name = \"only cf0\"\n[base]\nlimb1 = [0.40]\nlimb2 = [[0.40, 50]]\nlimb3 = [[0.40, 40]]\n\
         limb4 = [0.0]\n[mobile]\nlimb1 = [0.20]\nlimb2 = [[0.20, 30]]\nlimb3 = [[0.20, 40]]\n",
    )
    .unwrap();
    let c = cat.to_str().unwrap();
    let v = pkm_json(
        &["holes", "tr6", "--catalogue", c, "--suggest", "--json"],
        0,
    );
    let new = v["new_holes"].as_array().unwrap();
    assert_eq!(new.len(), 2, "{v}");
    assert!(new
        .iter()
        .all(|h| h["serves"] == serde_json::json!(["tr6"])));
    let layout = &v["layouts"]["tr6"];
    assert_eq!(layout["new_holes"], 2);
    passes("tr6", &layout["geometry"], "paper");
    // Under the lab profile, Tr6 on CF0's holes is served by no layout with up to three new
    // holes: an honest exit 1 naming it.
    let v = pkm_json(
        &[
            "holes",
            "tr6",
            "--catalogue",
            c,
            "--profile",
            "lab",
            "--suggest",
            "--json",
        ],
        1,
    );
    assert_eq!(v["unserved"], serde_json::json!(["tr6"]));
    assert!(v["new_holes"].as_array().unwrap().is_empty());
    assert_eq!(v["fewest_proven"], false);

    // Under the lab profile Tr5 needs three new holes on CF0's holes (none, one and two were
    // searched on the whole grid first).
    let v = pkm_json(
        &[
            "holes",
            "tr5",
            "--catalogue",
            c,
            "--profile",
            "lab",
            "--suggest",
            "--json",
        ],
        0,
    );
    assert_eq!(v["new_holes"].as_array().unwrap().len(), 3, "{v}");
    assert_eq!(v["layouts"]["tr5"]["new_holes"], 3);
    assert_eq!(v["fewest_proven"], true);
    passes("tr5", &v["layouts"]["tr5"]["geometry"], "lab");

    // A session shares them: Tr3 runs on the two holes bored for Tr1 (each needs two alone).
    let v = pkm_json(
        &[
            "holes",
            "tr1,tr3",
            "--catalogue",
            c,
            "--profile",
            "lab",
            "--suggest",
            "--json",
        ],
        0,
    );
    let new = v["new_holes"].as_array().unwrap();
    assert_eq!(new.len(), 2, "{v}");
    // Tr1 alone needs two: two for the session is the fewest.
    assert_eq!(v["fewest_proven"], true);
    for h in new {
        assert_eq!(h["serves"], serde_json::json!(["tr1", "tr3"]), "{h}");
    }
    for e in ["tr1", "tr3"] {
        assert_eq!(v["layouts"][e]["new_holes"], 2);
        passes(e, &v["layouts"][e]["geometry"], "lab");
    }
    // Each layout is the best on CF0's holes and the ones to bore: the exact search of that
    // catalogue finds the same Σ F².
    let mut holes: std::collections::BTreeMap<String, Vec<String>> = Default::default();
    for (key, first) in [
        ("base.limb1", "0.40"),
        ("base.limb2", "[0.40, 50]"),
        ("base.limb3", "[0.40, 40]"),
        ("base.limb4", "0.0"),
        ("mobile.limb1", "0.20"),
        ("mobile.limb2", "[0.20, 30]"),
        ("mobile.limb3", "[0.20, 40]"),
    ] {
        holes.entry(key.into()).or_default().push(first.into());
    }
    for h in new {
        let key = format!("{}.limb{}", h["platform"].as_str().unwrap(), h["limb"]);
        let r = h["radius_m"].as_f64().unwrap();
        holes
            .get_mut(&key)
            .unwrap()
            .push(match h["angle_deg"].as_f64() {
                Some(a) => format!("[{r}, {a}]"),
                None => format!("{r}"),
            });
    }
    let mut text = String::from("name = \"with the new holes\"\n");
    for platform in ["base", "mobile"] {
        text += &format!("[{platform}]\n");
        for (key, list) in holes.iter().filter(|(k, _)| k.starts_with(platform)) {
            text += &format!("{} = [{}]\n", &key[platform.len() + 1..], list.join(", "));
        }
    }
    let merged = dir.join("with-new.toml");
    std::fs::write(&merged, text).unwrap();
    for e in ["tr1", "tr3"] {
        let best = pkm_json(
            &[
                "holes",
                e,
                "--catalogue",
                merged.to_str().unwrap(),
                "--profile",
                "lab",
                "--no-continuous",
                "--json",
            ],
            0,
        );
        let (a, b) = (
            best["best"]["objective_N2"].as_f64().unwrap(),
            v["layouts"][e]["objective_N2"].as_f64().unwrap(),
        );
        assert!(
            (a - b).abs() <= 1e-9 * a,
            "{e}: {a} on the holes, {b} suggested"
        );
    }
    std::fs::remove_dir_all(&dir).ok();
}

#[test]
fn every_group_of_a_plan_runs_each_of_its_exercises() {
    let v = pkm_json(&["plan", "tr1,tr2,tr3,tr4,tr5,tr7,tr8", "--json"], 0);
    let groups = v["groups"].as_array().unwrap();
    assert!(!groups.is_empty() && groups.len() <= 3, "{}", groups.len());
    let mut seen = Vec::new();
    for g in groups {
        for e in g["exercises"].as_array().unwrap() {
            let e = e.as_str().unwrap();
            passes(e, &g["geometry"], "paper");
            assert!(g["objective_N2"][e].as_f64().unwrap() > 0.0);
            seen.push(e.to_string());
        }
    }
    seen.sort();
    assert_eq!(seen, ["tr1", "tr2", "tr3", "tr4", "tr5", "tr7", "tr8"]);
    assert!(v["unserved"].as_array().unwrap().is_empty());
    // One unserved exercise: exit 1, named.
    let v = pkm_json(&["plan", "tr1,tr6", "--json"], 1);
    assert_eq!(v["unserved"], serde_json::json!(["tr6"]));
    assert_eq!(v["groups"].as_array().unwrap().len(), 1);
}

#[test]
fn a_hole_search_takes_the_sampling_of_every_question() {
    // Tr1 lasts 10 s: 1001 instants evenly in time are the 10 ms grid, so the search is the
    // same one, layout for layout; a tenth of them searches the 101 samples only.
    let by_step = pkm_json(&["holes", "tr1", "--no-continuous", "--json"], 0);
    let by_count = pkm_json(
        &[
            "holes",
            "tr1",
            "--no-continuous",
            "--samples",
            "1001",
            "--json",
        ],
        0,
    );
    let coarse = pkm_json(
        &[
            "holes",
            "tr1",
            "--no-continuous",
            "--samples",
            "101",
            "--json",
        ],
        0,
    );
    assert_eq!(by_step["samples"], 1001);
    assert_eq!(by_count["samples"], 1001);
    assert_eq!(coarse["samples"], 101);
    for key in ["best", "ranking", "feasible", "margins", "limbs", "reasons"] {
        assert_eq!(by_step[key], by_count[key], "{key}");
    }
    assert_eq!(
        by_step["best"]["objective_N2"],
        coarse["best"]["objective_N2"]
    );
    // The request carries it as every question's sampling.
    let request = pkm_json(
        &["plan", "tr1,tr2", "--samples", "101", "--print-request"],
        0,
    );
    assert_eq!(request["sampling"], serde_json::json!({"samples": 101}));
    let request = pkm_json(&["optimize", "tr1", "--dt", "0.02", "--print-request"], 0);
    assert_eq!(request["sampling"], serde_json::json!({"dt_s": 0.02}));
    let request = pkm_json(&["study", "--samples", "401", "--print-request"], 0);
    assert_eq!(request["sampling"], serde_json::json!({"samples": 401}));
}

#[test]
fn bad_catalogues_and_options_exit_2_naming_the_place() {
    let dir = std::env::temp_dir().join(format!("pkm_holes_{}", std::process::id()));
    std::fs::create_dir_all(&dir).unwrap();
    let good =
        "[base]\nlimb1 = [0.40]\nlimb2 = [[0.40, 90]]\nlimb3 = [[0.40, 45]]\nlimb4 = [0.15]\n\
                [mobile]\nlimb1 = [0.30]\nlimb2 = [[0.30, 50]]\nlimb3 = [[0.30, 90]]\n";
    let write = |name: &str, text: &str| {
        let p = dir.join(name);
        std::fs::write(&p, text).unwrap();
        p.to_str().unwrap().to_string()
    };
    // CF1 alone: its one layout, reported as such.
    let one = write("one.toml", &format!("{good}[configurations]\ncf1 = [0.40, 0.40, 0.40, 0.15, 90, 45, 0.30, 0.30, 0.30, 50, 90]\n"));
    let v = pkm_json(
        &[
            "holes",
            "tr1",
            "--catalogue",
            &one,
            "--no-continuous",
            "--json",
        ],
        0,
    );
    assert_eq!(v["searched"], 1);
    assert_eq!(v["best"]["configuration"], "cf1");
    for (name, text, needle) in [
        (
            "empty.toml",
            good.replace("limb4 = [0.15]", "limb4 = []"),
            "empty.toml:5:9: base.limb4: no holes",
        ),
        (
            "dup.toml",
            good.replace("[[0.40, 90]]", "[[0.40, 90], [0.4, 90.0]]"),
            "base.limb2: hole 2 (0.4 m, 90°) duplicates hole 1",
        ),
        (
            "outside.toml",
            good.replace("limb1 = [0.30]", "limb1 = [0.45]"),
            "mobile.limb1: hole 1: radius 0.45 m is outside the platform",
        ),
        (
            "angle.toml",
            good.replace("[[0.30, 50]]", "[[0.30, 250]]"),
            "mobile.limb2: hole 1: angle 250° is outside [0°, 180°]",
        ),
        (
            "limb5.toml",
            good.replace(
                "limb3 = [[0.30, 90]]\n",
                "limb3 = [[0.30, 90]]\nlimb5 = [1.0]\n",
            ),
            "limb5",
        ),
        ("key.toml", format!("{good}colour = 3\n"), "colour"),
    ] {
        let p = write(name, &text);
        pkm_fails(&["holes", "tr1", "--catalogue", &p], 2, needle);
    }
    pkm_fails(
        &["holes", "tr1", "--catalogue", "nosuch"],
        2,
        "neither `built` nor an existing file",
    );
    pkm_fails(&["holes", "tr1,tr2"], 2, "one exercise at a time");
    // A hole search has no layout flags; given before its name, one is refused by name.
    pkm_fails(
        &["holes", "tr1", "--geometry", "cf0"],
        2,
        "unexpected argument '--geometry'",
    );
    pkm_fails(
        &["--geometry", "cf0", "holes", "tr1"],
        2,
        "--geometry is not used by `pkm holes`",
    );
    pkm_fails(
        &["holes", "tr1", "--grid", &one],
        2,
        "--grid: is used only with suggest",
    );
    pkm_fails(&["plan", "tr1,tr1"], 2, "given twice");
    pkm_fails(&["holes", "tr1", "--dt", "0"], 2, "--dt");
    pkm_fails(
        &["holes", "tr1", "--dt", "2"],
        2,
        "--dt: the sampling step must be between",
    );
    pkm_fails(
        &["plan", "tr1,tr2", "--samples", "1"],
        2,
        "--samples: must be at least 2",
    );
    // A search checks the whole exercise: no window (clap knows no --from here).
    pkm_fails(&["holes", "tr1", "--from", "1"], 2, "--from");
    pkm_fails(&["holes", "tr1,,tr2", "--suggest"], 2, "an empty name");
    pkm_fails(
        &["holes", "tr6", "--suggest", "--no-continuous"],
        2,
        "--no-continuous: is not used by suggest",
    );
    // An --out that is a file is refused before the search.
    pkm_fails(
        &["holes", "tr1", "--out", &one],
        2,
        "is a file, not a directory",
    );
    std::fs::remove_dir_all(&dir).ok();
}

#[test]
fn a_tolerance_keeps_only_layouts_whose_every_build_passes() {
    let v = pkm_json(
        &[
            "holes",
            "tr1",
            "--profile",
            "lab",
            "--tolerance",
            "1,0.5",
            "--no-continuous",
            "--json",
        ],
        0,
    );
    assert_eq!(v["tolerance"]["robust"], true);
    assert!(v["robust_tried"].as_u64().unwrap() >= 1);
    let g = geometry_values(&v["best"]["geometry"]);
    let c = pkm_json(
        &[
            "check",
            "tr1",
            "--geometry-values",
            &g,
            "--profile",
            "lab",
            "--tolerance",
            "1,0.5",
            "--builds",
            "512",
            "--json",
        ],
        0,
    );
    assert_eq!(c["tolerance"]["robust"], true);
}

#[test]
fn the_readmes_catalogue_example_is_a_valid_catalogue() {
    let readme =
        std::fs::read_to_string(concat!(env!("CARGO_MANIFEST_DIR"), "/../../GUIDE.md")).unwrap();
    let at = readme.find("**Catalogue files**").expect("the section");
    let start = readme[at..].find("```toml").unwrap() + at + 8;
    let end = readme[start..].find("```").unwrap() + start;
    let path = std::env::temp_dir().join(format!("pkm_readme_cat_{}.toml", std::process::id()));
    std::fs::write(&path, &readme[start..end]).unwrap();
    let v = pkm_json(
        &[
            "holes",
            "tr1",
            "--catalogue",
            path.to_str().unwrap(),
            "--no-continuous",
            "--json",
        ],
        0,
    );
    assert_eq!(v["catalogue"], "lab, with two new holes");
    assert_eq!(v["searched"], 4 * 3 * 18 * 2 * 4 * 3 * 2);
    std::fs::remove_file(&path).ok();
}

#[test]
fn tr8_under_the_lab_profile_needs_three_new_holes_in_the_built_platforms() {
    // No layout of the built catalogue, none with one or two new holes: three, on the whole
    // default grid, and the layout passes the lab's check.
    let v = pkm_json(
        &["holes", "tr8", "--profile", "lab", "--suggest", "--json"],
        0,
    );
    assert_eq!(v["new_holes"].as_array().unwrap().len(), 3, "{v}");
    assert_eq!(v["layouts"]["tr8"]["new_holes"], 3);
    assert!(v["unserved"].as_array().unwrap().is_empty());
    passes("tr8", &v["layouts"]["tr8"]["geometry"], "lab");
}
