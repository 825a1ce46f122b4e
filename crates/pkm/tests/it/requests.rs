//! The core's requests are what the command line runs: the same JSON, the same verdict, the same
//! exit code, and the same refusals, with the request's field shown as its flag.

use crate::common::{pkm, pkm_fails, pkm_json};
use pkm_core::acceptance::Stage;
use pkm_core::feasibility::Profile;
use pkm_core::request::{
    CertifyRequest, CheckRequest, ExerciseSpec, LimitsSpec, ModelSpec, PoseRequest, SamplingSpec,
    TrackRequest,
};
use pkm_core::request::{Question, RunContext};
use serde_json::Value;

fn cf(name: &str) -> ModelSpec {
    ModelSpec {
        layout: Some(pkm_core::request::LayoutSource::Preset(name.into())),
        ..ModelSpec::default()
    }
}

#[test]
fn check_through_the_library_equals_the_cli_on_a_crossing_and_on_a_feasible_layout() {
    for (geometry, code) in [("cf0", 1), ("cf1", 0)] {
        let cli = pkm_json(&["check", "tr1", "--geometry", geometry, "--json"], code);
        let request = CheckRequest {
            model: cf(geometry),
            exercise: ExerciseSpec::named("tr1"),
            ..CheckRequest::default()
        };
        let answer = request.run(&RunContext::new()).unwrap();
        let lib: Value = serde_json::to_value(&answer).unwrap();
        assert_eq!(cli, lib, "{geometry}");
        assert_eq!(answer.acceptance().exit_code(), code);
        assert_eq!(cli["usable"], Value::Bool(code == 0));
    }
    // The crossing is the reason, at the time the check finds it.
    let cli = pkm_json(&["check", "tr1", "--geometry", "cf0", "--json"], 1);
    assert_eq!(cli["reason"]["kind"], "nominal");
    let t = cli["reason"]["t"].as_f64().unwrap();
    let crossing = cli["crossings"][0]["t"].as_f64().unwrap();
    assert_eq!(t, crossing);
    assert!((t - 2.40).abs() < 0.01, "{t}");
}

#[test]
fn a_check_whose_builds_fail_is_not_usable_and_names_the_build() {
    // CF1 runs Tr2 nominally under the lab profile; a ±8 mm / ±4° box has builds that do not.
    let args = [
        "check",
        "tr2",
        "--profile",
        "lab",
        "--tolerance",
        "8,4",
        "--builds",
        "16",
        "--json",
    ];
    let cli = pkm_json(&args, 1);
    assert_eq!(
        cli["feasible"],
        Value::Bool(true),
        "the nominal build passes"
    );
    assert_eq!(cli["usable"], Value::Bool(false));
    assert_eq!(cli["reason"]["kind"], "build");
    assert_eq!(cli["reason"]["build"].as_array().map(Vec::len), Some(11));
    assert!(cli["reason"]["text"]
        .as_str()
        .unwrap()
        .contains("±8 mm / ±4°"));
    let request = CheckRequest {
        exercise: ExerciseSpec::named("tr2"),
        limits: LimitsSpec {
            profile: Some(pkm_core::feasibility::Profile::Lab),
            tolerance: Some([8.0, 4.0]),
            ..LimitsSpec::default()
        },
        builds: Some(16),
        ..CheckRequest::default()
    };
    let answer = request.run(&RunContext::new()).unwrap();
    assert_eq!(answer.reason.as_ref().map(|r| r.kind), Some(Stage::Build));
    assert_eq!(serde_json::to_value(&answer).unwrap(), cli);
}

#[test]
fn certify_and_pose_through_the_library_equal_the_cli() {
    let cli = pkm_json(&["certify", "tr1", "--geometry", "cf0", "--json"], 1);
    let answer = CertifyRequest {
        model: cf("cf0"),
        exercise: ExerciseSpec::named("tr1"),
        ..CertifyRequest::default()
    }
    .run(&RunContext::new())
    .unwrap();
    let mut lib = serde_json::to_value(&answer).unwrap();
    let mut cli = cli;
    for v in [&mut lib, &mut cli] {
        v.as_object_mut().unwrap().remove("seconds");
    }
    assert_eq!(cli, lib);
    assert_eq!(cli["usable"], Value::Bool(false));
    assert_eq!(cli["reason"]["kind"], "certificate");

    let cli = pkm_json(
        &[
            "pose",
            "--pose",
            "0,0.7,0.1,-0.05",
            "--velocity",
            "0.01,0,0,0.1",
            "--json",
        ],
        0,
    );
    let lib = PoseRequest {
        pose: [0.0, 0.7, 0.1, -0.05],
        velocity: Some([0.01, 0.0, 0.0, 0.1]),
        ..PoseRequest::default()
    }
    .run(&RunContext::new())
    .unwrap();
    assert_eq!(cli, serde_json::to_value(&lib).unwrap());
}

#[test]
fn every_cap_is_refused_by_the_request_with_its_field_and_by_the_cli_with_its_flag() {
    let refused = |e: pkm_core::Error, field: &str| match e {
        pkm_core::Error::Request(r) => assert_eq!(r.field, field, "{r}"),
        other => panic!("expected a request error on {field}, got {other}"),
    };
    let pose = PoseRequest {
        pose: [0.0, 0.7, 0.0, 0.0],
        velocity: Some([1e200, 0.0, 0.0, 0.0]),
        ..PoseRequest::default()
    };
    refused(pose.validate().unwrap_err(), "velocity");
    pkm_fails(
        &["pose", "--pose", "0,0.7,0,0", "--velocity", "1e200,0,0,0"],
        2,
        "--velocity: component 1 is not a plausible rate",
    );

    let check = |f: &dyn Fn(&mut CheckRequest)| {
        let mut r = CheckRequest {
            exercise: ExerciseSpec::named("tr1"),
            ..CheckRequest::default()
        };
        f(&mut r);
        r.validate().unwrap_err()
    };
    refused(
        check(&|r| {
            r.limits.tolerance = Some([1.0, 0.5]);
            r.builds = Some(1_000_000_000);
        }),
        "builds",
    );
    pkm_fails(
        &[
            "check",
            "tr1",
            "--tolerance",
            "1,0.5",
            "--builds",
            "1000000000",
        ],
        2,
        "--builds: at most 100000, got 1000000000",
    );
    refused(check(&|r| r.builds = Some(10)), "builds");
    refused(
        check(&|r| {
            r.sampling = SamplingSpec {
                dt: Some(0.0),
                ..SamplingSpec::default()
            }
        }),
        "sampling.dt_s",
    );
    pkm_fails(
        &["check", "tr1", "--dt", "0"],
        2,
        "--dt: must be a time step",
    );
    refused(
        check(&|r| r.limits.tolerance = Some([0.0, 0.0])),
        "limits.tolerance",
    );
    pkm_fails(&["check", "tr1", "--tolerance", "0,0"], 2, "--tolerance");
    refused(
        check(&|r| r.limits.stroke_margin_mm = Some(-1.0)),
        "limits.stroke_margin_mm",
    );
    pkm_fails(
        &["check", "tr1", "--stroke-margin-mm", "-1"],
        2,
        "--stroke-margin-mm: must be a non-negative number of mm",
    );
    let certify = CertifyRequest {
        exercise: ExerciseSpec::named("tr1"),
        boxes: Some(0),
        ..CertifyRequest::default()
    };
    refused(certify.validate().unwrap_err(), "boxes");
    pkm_fails(&["certify", "tr1", "--boxes", "0"], 2, "--boxes");
    // A layout that does not exist: the request names its field, the CLI its flag.
    let bad = CheckRequest {
        model: cf("cf42"),
        exercise: ExerciseSpec::named("tr1"),
        ..CheckRequest::default()
    };
    refused(bad.run(&RunContext::new()).unwrap_err(), "model.geometry");
    pkm_fails(&["check", "tr1", "--geometry", "cf42"], 2, "--geometry:");
}

#[test]
fn every_request_round_trips_through_json_and_refuses_unknown_keys() {
    let check: CheckRequest = serde_json::from_str(
        r#"{"model": {"robot": "upv-5p", "geometry": "cf2", "set": "R1=0.3", "joint_limits": "lab"},
            "exercise": {"name": "tr3", "force_file": "f.txt"},
            "sampling": {"dt": 0.02, "from": 1.0, "to": 3.0},
            "load": {"force": [10, 0, -20], "torque": [0, 1, 0], "point": [0, 0, 0.1],
                     "payload": true, "no_friction": true},
            "limits": {"profile": "lab", "stroke_margin_mm": 2, "angle_margin_deg": 1,
                       "min_ots_deg": 3, "min_abs_det": 0.02, "max_force_n": 200,
                       "capacity": true, "tolerance": [1, 0.5]},
            "builds": 64}"#,
    )
    .unwrap();
    let text = serde_json::to_string(&check).unwrap();
    assert_eq!(serde_json::from_str::<CheckRequest>(&text).unwrap(), check);
    assert_eq!(check.builds, Some(64));
    assert_eq!(check.limits.tolerance, Some([1.0, 0.5]));

    let certify = CertifyRequest {
        model: ModelSpec {
            layout: Some(pkm_core::request::LayoutSource::Values(
                *pkm_core::Model::preset("cf3").unwrap().geometry(),
            )),
            ..ModelSpec::default()
        },
        exercise: ExerciseSpec::inline(pkm_core::trajectory::builtin("tr5").unwrap()),
        boxes: Some(1000),
        ..CertifyRequest::default()
    };
    let text = serde_json::to_string(&certify).unwrap();
    assert_eq!(
        serde_json::from_str::<CertifyRequest>(&text).unwrap(),
        certify
    );
    let pose = PoseRequest {
        pose: [0.01, 0.7, 0.1, 0.2],
        velocity: Some([0.0, 0.1, 0.0, 0.0]),
        ..PoseRequest::default()
    };
    let text = serde_json::to_string(&pose).unwrap();
    assert_eq!(serde_json::from_str::<PoseRequest>(&text).unwrap(), pose);

    for bad in [
        r#"{"exercise": {"name": "tr1"}, "bogus": 1}"#,
        r#"{"exercise": {"name": "tr1", "dt": 0.01}}"#,
        r#"{"exercise": {"name": "tr1"}, "limits": {"tolerance": [1]}}"#,
    ] {
        assert!(serde_json::from_str::<CheckRequest>(bad).is_err(), "{bad}");
    }
}

/// The layout is one of three sources, the joint limits and the layout's changes typed forms;
/// the command line's text forms are read too and give the same model.
#[test]
fn keys_carry_their_units_and_the_keys_of_earlier_versions_are_still_read() {
    let new: CheckRequest = serde_json::from_str(
        r#"{"exercise": {"name": "tr1"}, "sampling": {"dt_s": 0.02, "from_s": 1, "to_s": 3},
            "load": {"force_N": [10, 0, -20], "torque_N_m": [0, 0, 1], "point_m": [0, 0, 0.1]},
            "limits": {"max_force_N": 300}}"#,
    )
    .unwrap();
    let old: CheckRequest = serde_json::from_str(
        r#"{"exercise": {"name": "tr1"}, "sampling": {"dt": 0.02, "from": 1, "to": 3},
            "load": {"force": [10, 0, -20], "torque": [0, 0, 1], "point": [0, 0, 0.1]},
            "limits": {"max_force_n": 300}}"#,
    )
    .unwrap();
    assert_eq!(old, new);
    assert_eq!(new.load.force, Some([10.0, 0.0, -20.0]));
    assert_eq!(new.limits.max_force_n, Some(300.0));
    // Written with the units, as every answer writes them.
    let v = serde_json::to_value(&old).unwrap();
    assert_eq!(
        v["sampling"],
        serde_json::json!({"dt_s": 0.02, "from_s": 1.0, "to_s": 3.0})
    );
    assert_eq!(v["load"]["force_N"], serde_json::json!([10.0, 0.0, -20.0]));
    assert_eq!(v["limits"]["max_force_N"], 300.0);
    // A layout's name is one line.
    for label in ["", "  ", "a\nb"] {
        let r = CheckRequest {
            model: ModelSpec {
                label: Some(label.to_string()),
                ..ModelSpec::default()
            },
            exercise: ExerciseSpec::named("tr1"),
            ..CheckRequest::default()
        };
        let e = r.run(&RunContext::new()).unwrap_err();
        assert!(
            matches!(&e, pkm_core::Error::Request(r) if r.field == "model.label"),
            "{e}"
        );
    }
    let long = ModelSpec {
        label: Some("x".repeat(1001)),
        ..ModelSpec::default()
    };
    assert!(long.model().is_err());
    // One quantity under both names is refused, not resolved silently.
    let both = serde_json::from_str::<CheckRequest>(
        r#"{"exercise": {"name": "tr1"}, "sampling": {"dt": 0.02, "dt_s": 0.01}}"#,
    );
    assert!(both.unwrap_err().to_string().contains("duplicate field"));
    let printed = pkm_json(
        &[
            "check",
            "tr1",
            "--load",
            "10,0,-20",
            "--dt",
            "0.02",
            "--print-request",
        ],
        0,
    );
    assert_eq!(
        printed["load"]["force_N"],
        serde_json::json!([10.0, 0.0, -20.0])
    );
    assert_eq!(printed["sampling"]["dt_s"], 0.02);
    // track is a question like the others: its request printed, read back the same.
    let track = pkm_json(&["track", "tr1", "--dt", "0.02", "--print-request"], 0);
    assert_eq!(track["sampling"]["dt_s"], 0.02);
    let back: pkm_core::request::TrackRequest = serde_json::from_value(track.clone()).unwrap();
    assert_eq!(serde_json::to_value(&back).unwrap(), track);
}

#[test]
fn the_model_s_choices_are_typed_in_json_and_agree_with_the_text_forms() {
    let parse = |s: &str| pkm_core::request::from_json::<CheckRequest>(s.as_bytes());
    let typed = parse(
        r#"{"model": {"geometry": "cf2", "joint_limits": [40, 40, 40, 80],
                      "set": {"R": 0.3, "betaFD": 1.0471975511965976}},
            "exercise": {"name": "tr1"}}"#,
    )
    .unwrap();
    let text = parse(
        r#"{"model": {"geometry": "cf2", "joint_limits": "40,40,40,80",
                      "set": "R=0.3,betaFD=60deg"}, "exercise": {"name": "tr1"}}"#,
    )
    .unwrap();
    let (a, b) = (typed.model.model().unwrap(), text.model.model().unwrap());
    assert_eq!(a.geometry(), b.geometry());
    assert_eq!(a.geometry().base_radius, [0.3; 3]);
    assert_eq!(
        a.robot().joint_limits.max_angle_deg,
        [40.0, 40.0, 40.0, 80.0]
    );
    assert_eq!(a.label(), "cf2 with R=0.3,betaFD=60deg");
    assert_eq!(
        typed.model.layout,
        Some(pkm_core::request::LayoutSource::Preset("cf2".into()))
    );
    // What --print-request prints is the typed form, read back to the same request.
    let cli = pkm_json(
        &[
            "check",
            "tr1",
            "--geometry",
            "cf2",
            "--joint-limits",
            "40,40,40,80",
            "--set",
            "R=0.3,betaFD=60deg",
            "--print-request",
        ],
        0,
    );
    assert_eq!(
        cli["model"]["joint_limits"],
        serde_json::json!([40.0, 40.0, 40.0, 80.0])
    );
    assert_eq!(cli["model"]["set"]["R"], 0.3);
    let back: CheckRequest = serde_json::from_value(cli).unwrap();
    assert_eq!(back.model.model().unwrap().geometry(), a.geometry());
    // Refusals name the field: two layouts, an unknown variable, a limit that is no limit.
    for (bad, field, says) in [
        (
            r#"{"model": {"geometry": "cf1", "geometry_file": "x.toml"}}"#,
            "model",
            "give only one of",
        ),
        (
            r#"{"model": {"set": {"R": 0.3, "Q": 1}}}"#,
            "model.set",
            "unknown geometry variable 'Q'",
        ),
        (
            r#"{"model": {"set": "ds=0.1,R4=0.12"}}"#,
            "model.set",
            "sets R4 again",
        ),
        (
            r#"{"model": {"joint_limits": "nope"}}"#,
            "model.joint_limits",
            "neither `paper`, `lab`",
        ),
        (
            r#"{"model": {"joint_limits": [40, 40]}}"#,
            "model.joint_limits",
            "four joint-angle limits",
        ),
    ] {
        match parse(bad).unwrap_err() {
            pkm_core::error::Error::Request(e) => {
                assert_eq!(e.field, field, "{bad}: {e}");
                assert!(e.reason.contains(says), "{bad}: {e}");
            }
            e => panic!("{bad}: {e}"),
        }
    }
    // Radians typed for degrees are refused when the robot is made, by field.
    let rad = parse(r#"{"model": {"joint_limits": [0.7, 0.7, 0.7, 1.5]}}"#).unwrap();
    match rad.model.robot().unwrap_err() {
        pkm_core::error::Error::Request(e) => {
            assert_eq!(e.field, "model.joint_limits");
            assert!(e.reason.contains("look like radians"), "{e}");
        }
        e => panic!("{e}"),
    }
}

#[test]
fn the_cli_exit_code_is_the_gate_s_for_check_and_certify() {
    for (args, code) in [
        (vec!["check", "tr1", "--geometry", "cf1"], 0),
        (vec!["check", "tr3", "--geometry", "cf1"], 1),
        (vec!["check", "tr1", "--geometry", "cf0"], 1),
        (vec!["certify", "tr1", "--geometry", "cf0"], 1),
    ] {
        let out = pkm(&args);
        assert_eq!(out.status.code(), Some(code), "{args:?}");
    }
}

#[test]
fn a_robust_search_that_fails_says_why_in_its_json_as_the_library_does() {
    // Tr5 has a nominal layout under the lab profile, but none whose every build within
    // ±8 mm / ±4° keeps its limits from 8 starts (the search is chaotic there: 12 starts
    // find one).
    let args = [
        "optimize",
        "tr5",
        "--starts",
        "8",
        "--profile",
        "lab",
        "--tolerance",
        "8,4",
        "--json",
    ];
    let out = pkm(&args);
    assert_eq!(out.status.code(), Some(1));
    let stderr = String::from_utf8_lossy(&out.stderr);
    let mut cli: Value = serde_json::from_slice(&out.stdout).unwrap();
    assert_eq!(cli["feasible"], Value::Bool(true));
    assert_eq!(cli["usable"], Value::Bool(false));
    let reason = &cli["reason"];
    assert_eq!(reason["kind"], "build");
    assert!(reason["limb"]
        .as_u64()
        .is_some_and(|l| (1..=4).contains(&l)));
    assert!(reason["t"].as_f64().is_some());
    assert_eq!(reason["build"].as_array().map(Vec::len), Some(11));
    // The same words on stderr as in the JSON.
    assert!(
        stderr.contains(reason["text"].as_str().unwrap()),
        "{stderr}"
    );
    let request = pkm_core::request::OptimizeRequest {
        exercise: ExerciseSpec::named("tr5"),
        starts: 8,
        limits: LimitsSpec {
            profile: Some(pkm_core::feasibility::Profile::Lab),
            tolerance: Some([8.0, 4.0]),
            ..LimitsSpec::default()
        },
        ..pkm_core::request::OptimizeRequest::default()
    };
    let o = request.run(&RunContext::new()).unwrap();
    assert!(!o.usable() && o.acceptance().exit_code() == 1);
    let mut lib = serde_json::to_value(&o).unwrap();
    for v in [&mut lib, &mut cli] {
        v.as_object_mut().unwrap().remove("seconds");
    }
    assert_eq!(lib, cli);
}

#[test]
fn optimize_and_study_caps_are_the_request_s() {
    let request = |f: &dyn Fn(&mut pkm_core::request::OptimizeRequest)| {
        let mut r = pkm_core::request::OptimizeRequest {
            exercise: ExerciseSpec::named("tr1"),
            ..pkm_core::request::OptimizeRequest::default()
        };
        f(&mut r);
        match r.validate().unwrap_err() {
            pkm_core::Error::Request(e) => e.field,
            e => panic!("{e}"),
        }
    };
    assert_eq!(request(&|r| r.starts = 200_000), "starts");
    assert_eq!(request(&|r| r.via = 1), "via");
    assert_eq!(request(&|r| r.hops = Some(20_000)), "hops");
    assert_eq!(request(&|r| r.angle_corners = Some(65)), "angle_corners");
    assert_eq!(
        request(&|r| {
            r.seeds = 1000;
            r.starts = 50;
            r.angle_corners = Some(64)
        }),
        "angle_corners"
    );
    assert_eq!(
        request(&|r| {
            r.paper = true;
            r.angle_corners = Some(1)
        }),
        "angle_corners"
    );
    assert_eq!(
        request(&|r| {
            r.seeds = 200;
            r.starts = 1000
        }),
        "seeds"
    );
    assert_eq!(request(&|r| r.vars = 5), "vars");
    assert_eq!(
        request(&|r| r.fixed_mobile = Some([0.2, 1.5, 1.7])),
        "fixed_mobile"
    );
    pkm_fails(
        &["optimize", "tr1", "--starts", "200000"],
        2,
        "--starts: must be between 1 and",
    );
    pkm_fails(
        &["optimize", "tr1", "--seeds", "200", "--starts", "1000"],
        2,
        "--seeds: at most",
    );
    pkm_fails(
        &["optimize", "tr1", "--hops", "20000"],
        2,
        "--hops: must be between 0 and 10000",
    );
    pkm_fails(
        &["optimize", "tr1", "--paper", "--angle-corners", "2"],
        2,
        "--angle-corners: not with the paper's set-up",
    );
    let study = pkm_core::request::StudyRequest {
        starts: Some(0),
        ..pkm_core::request::StudyRequest::default()
    };
    assert!(matches!(study.validate(), Err(pkm_core::Error::Request(e)) if e.field == "starts"));
    pkm_fails(
        &["study", "--starts", "0"],
        2,
        "--starts: must be between 1 and",
    );
    pkm_fails(&["study", "--catalogue", "no-such.toml"], 2, "--catalogue");
}

#[test]
fn track_watches_the_forces_under_the_load_it_is_given() {
    // Under the lab profile the controller stops the platform where an actuator passes its
    // capacity: never under the paper's load on CF1's Tr1, at once under 3 kN.
    let quiet = pkm_json(
        &[
            "track",
            "tr1",
            "--geometry",
            "cf1",
            "--profile",
            "lab",
            "--json",
        ],
        0,
    );
    assert!(
        quiet["controller_stop"].is_null(),
        "{}",
        quiet["controller_stop"]
    );
    let heavy = pkm_json(
        &[
            "track",
            "tr1",
            "--geometry",
            "cf1",
            "--profile",
            "lab",
            "--load",
            "0,0,-3000",
            "--json",
        ],
        0,
    );
    let stop = &heavy["controller_stop"];
    assert_eq!(stop["t"].as_f64(), Some(0.0));
    assert!(stop["constraints"]
        .as_array()
        .unwrap()
        .iter()
        .any(|c| c["kind"] == "force"));
    // A load where no force is watched would be ignored: refused.
    pkm_fails(
        &["track", "tr1", "--load", "1,2,3"],
        2,
        "--load/--torque/--force-point: the forces are watched only under a profile",
    );
    pkm_fails(
        &["track", "tr1", "--tolerance", "0"],
        2,
        "--tolerance: must be positive",
    );
}

#[test]
fn track_through_the_library_equals_the_cli() {
    for (geometry, profile) in [("cf0", None), ("cf1", Some(Profile::Lab))] {
        let request = TrackRequest {
            model: ModelSpec {
                layout: Some(pkm_core::request::LayoutSource::Preset(geometry.into())),
                ..ModelSpec::default()
            },
            exercise: ExerciseSpec::named("tr1-experiment"),
            profile,
            ..TrackRequest::default()
        };
        let answer = request.run(&RunContext::new()).unwrap();
        let library = serde_json::to_value(&answer).unwrap();
        let mut args = vec!["track", "tr1-experiment", "--geometry", geometry, "--json"];
        if profile.is_some() {
            args.extend(["--profile", "lab"]);
        }
        // CF0 leaves the reference (exit 1), CF1 follows it.
        assert_eq!(answer.exit_code(), i32::from(geometry == "cf0"));
        let cli = pkm_json(&args, answer.exit_code());
        assert_eq!(library, cli, "{geometry}");
        let back: TrackRequest =
            serde_json::from_str(&serde_json::to_string(&request).unwrap()).unwrap();
        assert_eq!(back, request);
    }
    // CF0 leaves the reference on the experiment (the paper's Figure 8); the series are kept
    // only when asked for.
    let request = TrackRequest {
        model: ModelSpec {
            layout: Some(pkm_core::request::LayoutSource::Preset("cf0".into())),
            ..ModelSpec::default()
        },
        exercise: ExerciseSpec::named("tr1-experiment"),
        series: true,
        ..TrackRequest::default()
    };
    let r = request.run(&RunContext::new()).unwrap();
    assert!(r.departure.is_some());
    assert_eq!(r.tracked.len(), r.times.len());
    assert!(!r.times.is_empty());
    let bare = TrackRequest {
        series: false,
        ..request
    }
    .run(&RunContext::new())
    .unwrap();
    assert!(bare.tracked.is_empty() && bare.departure == r.departure);
}

fn without_times(v: &mut Value) {
    match v {
        Value::Object(m) => {
            m.remove("seconds");
            m.remove("search_seconds");
            m.values_mut().for_each(without_times);
        }
        Value::Array(a) => a.iter_mut().for_each(without_times),
        _ => {}
    }
}

/// Holes, plan and the study take the model as every question does: the joint limits reach
/// them (they were dropped once, silently), a layout is refused.
#[test]
fn the_study_takes_a_catalogue_as_every_question_does() {
    use pkm_core::request::StudyRequest;
    let robot = pkm_core::robot::Robot::upv_3ups_rpu();
    let setup = |json: &str| {
        serde_json::from_str::<StudyRequest>(json)
            .unwrap()
            .setup(&robot)
    };
    let built = setup("{}").unwrap();
    assert_eq!(
        built.catalogue.as_ref().map(|c| c.name.as_str()),
        Some("built")
    );
    assert!(setup(r#"{"catalogue": "none"}"#)
        .unwrap()
        .catalogue
        .is_none());
    // A file's text, as a page hands a chosen file over, read and checked as the file would be:
    // CF1's holes alone.
    let text = "[base]\nlimb1 = [0.40]\nlimb2 = [[0.40, 90]]\nlimb3 = [[0.40, 45]]\n\
                limb4 = [0.15]\n[mobile]\nlimb1 = [0.30]\nlimb2 = [[0.30, 50]]\n\
                limb3 = [[0.30, 90]]\n[configurations]\n\
                cf1 = [0.40, 0.40, 0.40, 0.15, 90, 45, 0.30, 0.30, 0.30, 50, 90]\n";
    let json = serde_json::json!({"catalogue": {"source": "mine.toml", "toml": text}});
    let given = setup(&json.to_string()).unwrap();
    let c = given.catalogue.expect("the text's catalogue");
    assert_eq!(c.configurations.len(), 1);
    assert_eq!(c.configurations[0].0, "cf1");
    let bad = serde_json::json!({"catalogue": {"source": "mine.toml", "toml": "holes = 3"}});
    let e = setup(&bad.to_string()).unwrap_err().to_string();
    assert!(e.contains("mine.toml"), "{e}");
}

#[test]
fn holes_plan_and_study_keep_the_joint_limits_given() {
    let tight = pkm_json(
        &[
            "holes",
            "tr1",
            "--no-continuous",
            "--joint-limits",
            "10,10,10,10",
            "--json",
        ],
        1,
    );
    assert_eq!(
        tight["limits"]["max_joint_angle_deg"],
        serde_json::json!([10.0, 10.0, 10.0, 10.0])
    );
    assert_eq!(tight["usable"], false);
    let paper = pkm_json(&["holes", "tr1", "--no-continuous", "--json"], 0);
    assert_eq!(
        paper["limits"]["max_joint_angle_deg"],
        serde_json::json!([45.0, 45.0, 45.0, 45.0])
    );
    for args in [
        vec!["holes", "tr1", "--joint-limits", "lab", "--print-request"],
        vec![
            "plan",
            "tr1,tr2",
            "--joint-limits",
            "lab",
            "--print-request",
        ],
        vec!["study", "--joint-limits", "lab", "--print-request"],
    ] {
        let r = pkm_json(&args, 0);
        assert_eq!(r["model"]["joint_limits"], "lab", "{args:?}");
        assert!(r.get("robot").is_none(), "{args:?}");
    }
    // The study's load is a load as every question's: given, it replaces the paper's for
    // every exercise; the wrench set and the force model come with it.
    let r = pkm_json(
        &[
            "study",
            "--load",
            "10,0,-20",
            "--wrench-box",
            "20,0,20,1,1,1",
            "--dynamics",
            "full",
            "--print-request",
        ],
        0,
    );
    assert_eq!(r["load"]["force_N"], serde_json::json!([10.0, 0.0, -20.0]));
    assert_eq!(r["load"]["dynamics"], "full");
    let study: pkm_core::request::StudyRequest = serde_json::from_value(r).unwrap();
    let robot = pkm_core::robot::Robot::upv_3ups_rpu();
    let setup = study.setup(&robot).unwrap();
    assert_eq!(setup.options.problem.load.force_n, [10.0, 0.0, -20.0]);
    assert_eq!(
        setup.options.problem.statics.dynamics,
        pkm_core::dynamics::Dynamics::Full
    );
    assert_eq!(
        setup.wrench_box.map(|b| b.half_widths),
        Some([20.0, 0.0, 20.0, 1.0, 1.0, 1.0])
    );
    let paper = pkm_core::request::StudyRequest::default()
        .setup(&robot)
        .unwrap();
    assert_eq!(
        paper.options.problem.load,
        pkm_core::statics::ExternalLoad::paper()
    );
    let with_layout = pkm_core::request::from_json::<pkm_core::request::StudyRequest>(
        br#"{"model": {"geometry": "cf1"}}"#,
    )
    .unwrap();
    match with_layout.validate().unwrap_err() {
        pkm_core::Error::Request(e) => {
            assert_eq!(e.field, "model.geometry");
            assert!(e.reason.contains("finds its own layouts"), "{e}");
        }
        e => panic!("{e}"),
    }
}

#[test]
fn holes_and_plan_through_the_library_equal_the_cli() {
    use pkm_core::request::{HolesRequest, PlanRequest};
    let mut cli = pkm_json(&["holes", "tr1", "--no-continuous", "--json"], 0);
    let reply = HolesRequest {
        exercises: vec![ExerciseSpec::named("tr1")],
        no_continuous: true,
        ..HolesRequest::default()
    }
    .run(&RunContext::new())
    .unwrap();
    assert!(reply.usable());
    let mut lib = serde_json::to_value(&reply).unwrap();
    without_times(&mut cli);
    without_times(&mut lib);
    assert_eq!(cli, lib);
    assert_eq!(cli["usable"], Value::Bool(true));

    let mut cli = pkm_json(&["plan", "tr1,tr2", "--json"], 0);
    let answer = PlanRequest {
        exercises: vec![ExerciseSpec::named("tr1"), ExerciseSpec::named("tr2")],
        ..PlanRequest::default()
    }
    .run(&RunContext::new())
    .unwrap();
    let mut lib = serde_json::to_value(&answer).unwrap();
    without_times(&mut cli);
    without_times(&mut lib);
    assert_eq!(cli, lib);
    assert_eq!(lib["exercises"], serde_json::json!(["tr1", "tr2"]));

    let field = |e: pkm_core::Error| match e {
        pkm_core::Error::Request(r) => r.field,
        e => panic!("{e}"),
    };
    let bad = |f: &dyn Fn(&mut HolesRequest)| {
        let mut r = HolesRequest {
            exercises: vec![ExerciseSpec::named("tr1")],
            ..HolesRequest::default()
        };
        f(&mut r);
        field(r.validate().unwrap_err())
    };
    assert_eq!(bad(&|r| r.ranking = 2000), "ranking");
    assert_eq!(bad(&|r| r.sampling.dt = Some(0.0)), "sampling.dt_s");
    // Above the hole search's own bound on its step, and any window: the search checks the whole
    // exercise.
    assert_eq!(bad(&|r| r.sampling.dt = Some(2.0)), "sampling.dt_s");
    assert_eq!(bad(&|r| r.sampling.from = Some(1.0)), "sampling.from_s");
    assert_eq!(bad(&|r| r.sampling.samples = Some(1)), "sampling.samples");
    // The search is over the catalogue's layouts: the model names none.
    assert_eq!(
        bad(&|r| r.model = ModelSpec::preset(Default::default(), "cf1")),
        "model.geometry"
    );
    assert_eq!(bad(&|r| r.grid = Some("g.toml".into())), "grid");
    assert_eq!(
        bad(&|r| r.exercises.push(ExerciseSpec::named("tr2"))),
        "exercises"
    );
    pkm_fails(
        &["holes", "tr1", "--ranking", "2000"],
        2,
        "--ranking: at most 1000",
    );
    pkm_fails(&["plan", "tr1,tr1"], 2, "given twice");
}

#[test]
fn fk_through_the_library_equals_the_cli() {
    use pkm_core::request::{FkAnswer, FkRequest};
    let cf1 = pkm_core::Model::preset("cf1").unwrap();
    let pose = pkm_core::kinematics::Pose::new(0.02, 0.70, 0.05, 0.1);
    let lengths: [f64; 4] = cf1.kinematics(&pose).lengths.into();
    let q = lengths.map(|v| format!("{v:?}")).join(",");
    let q = q.as_str();
    let cli = pkm_json(
        &["fk", "--lengths", q, "--all", "--profile", "lab", "--json"],
        0,
    );
    let all = FkRequest {
        lengths,
        all: true,
        profile: Some(pkm_core::feasibility::Profile::Lab),
        ..FkRequest::default()
    }
    .run(&RunContext::new())
    .unwrap();
    assert!(matches!(all, FkAnswer::All(_)) && all.found());
    assert_eq!(cli, serde_json::to_value(&all).unwrap());
    let cli = pkm_json(&["fk", "--lengths", q, "--json"], 0);
    let one = FkRequest {
        lengths,
        ..FkRequest::default()
    }
    .run(&RunContext::new())
    .unwrap();
    assert_eq!(cli, serde_json::to_value(&one).unwrap());
    let bad = FkRequest {
        lengths: [0.7, -0.7, 0.7, 0.7],
        ..FkRequest::default()
    };
    assert!(matches!(bad.validate(), Err(pkm_core::Error::Request(e)) if e.field == "lengths_m"));
}

#[test]
fn the_design_and_hole_requests_round_trip_through_json_and_refuse_unknown_keys() {
    use pkm_core::request::{FkRequest, HolesRequest, OptimizeRequest, PlanRequest, StudyRequest};
    fn round_trip<T>(v: &T)
    where
        T: serde::Serialize + serde::de::DeserializeOwned + PartialEq + std::fmt::Debug,
    {
        let text = serde_json::to_string(v).unwrap();
        assert_eq!(&serde_json::from_str::<T>(&text).unwrap(), v, "{text}");
    }
    let optimize: OptimizeRequest = serde_json::from_str(
        r#"{"model": {"robot": "upv-5p"}, "exercise": {"name": "tr2"}, "vars": 4,
            "fixed_mobile": [0.2, 1.5, 1.7], "bounds": [[0.3, 0.5], [-0.1, 0.1], [0.5, 1.5], [0.5, 1.5]],
            "via": 7, "starts": 12, "seed": 3, "seeds": 2, "solver": "cobyla", "max_evals": 100,
            "polish": 2, "screen_evals": 0, "hops": 4, "angle_corners": 1, "dense_rounds": 3,
            "certify": true, "limits": {"profile": "lab", "tolerance": [1, 0.5]}}"#,
    )
    .unwrap();
    assert_eq!(
        (
            optimize.vars,
            optimize.hops,
            optimize.angle_corners,
            optimize.seeds
        ),
        (4, Some(4), Some(1), 2)
    );
    round_trip(&optimize);
    round_trip(&OptimizeRequest::default());
    let study: StudyRequest = serde_json::from_str(
        r#"{"model": {"robot": "upv-3ups-rpu", "joint_limits": "lab"}, "mobile": "optimize",
            "starts": 8, "seed": 2, "via": 5,
            "solver": "slsqp", "no_buildable": true, "catalogue": "none",
            "limits": {"stroke_margin_mm": 2}}"#,
    )
    .unwrap();
    round_trip(&study);
    let holes: HolesRequest = serde_json::from_str(
        r#"{"catalogue": "built", "exercises": [{"name": "tr1"}, {"name": "tr6"}],
            "sampling": {"dt": 0.02},
            "ranking": 3, "suggest": true, "grid": "grid.toml", "load": {"force": [0, 0, -45]}}"#,
    )
    .unwrap();
    round_trip(&holes);
    let plan: PlanRequest = serde_json::from_str(
        r#"{"exercises": [{"name": "tr1"}, {"name": "tr2"}], "sampling": {"samples": 201}}"#,
    )
    .unwrap();
    round_trip(&plan);
    let fk: FkRequest = serde_json::from_str(
        r#"{"model": {"geometry": "cf2"}, "lengths": [0.7, 0.74, 0.75, 0.71], "all": true,
            "profile": "lab"}"#,
    )
    .unwrap();
    round_trip(&fk);
    let track: TrackRequest = serde_json::from_str(
        r#"{"model": {"geometry": "cf0"}, "exercise": {"name": "tr1-experiment"},
            "profile": "lab", "load": {"force": [0, 0, -90]}, "tolerance": 1e-3,
            "extrapolate": true, "series": true, "sampling": {"dt": 0.02}}"#,
    )
    .unwrap();
    assert_eq!((track.tolerance, track.extrapolate), (1e-3, true));
    round_trip(&track);
    assert!(serde_json::from_str::<TrackRequest>(r#"{"tol": 1}"#).is_err());
    for bad in [
        r#"{"exercise": {"name": "tr1"}, "start": 3}"#,
        r#"{"exercise": {"name": "tr1"}, "solver": "newton"}"#,
    ] {
        assert!(
            serde_json::from_str::<OptimizeRequest>(bad).is_err(),
            "{bad}"
        );
    }
    assert!(serde_json::from_str::<StudyRequest>(r#"{"mobile": "mean"}"#).is_err());
    assert!(serde_json::from_str::<HolesRequest>(r#"{"exercise": "tr1"}"#).is_err());
    assert!(serde_json::from_str::<PlanRequest>(r#"{"exercises": "tr1"}"#).is_err());
    assert!(serde_json::from_str::<FkRequest>(r#"{"lengths": [0.7, 0.7, 0.7]}"#).is_err());
}

#[test]
fn fk_along_a_joint_file_through_the_library_equals_the_cli() {
    use pkm_core::request::FkFileRequest;
    let Some(qinde) = crate::common::lab_file("ref_qinde_TRR8_CF1_V1.txt") else {
        return;
    };
    let request = FkFileRequest {
        model: cf("cf1"),
        qinde: qinde.clone(),
        guess: None,
    };
    let library = serde_json::to_value(request.run().unwrap()).unwrap();
    let cli = pkm_json(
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
    assert_eq!(library, cli);
    assert_eq!(cli["rows"], 8793);
    let text = serde_json::to_string(&request).unwrap();
    assert_eq!(
        serde_json::from_str::<FkFileRequest>(&text).unwrap(),
        request
    );
    let missing = FkFileRequest {
        qinde: "no-such-qinde.txt".into(),
        ..request
    };
    assert!(missing
        .run()
        .unwrap_err()
        .to_string()
        .contains("no-such-qinde.txt"));
}

#[test]
fn options_are_validated_where_given_and_steps_never_skip_the_exercise() {
    // A robot that does not exist is refused by every command, not only those that use it.
    for args in [
        vec!["--robot", "no-such-robot", "geometry", "list"],
        vec!["--robot", "no-such-robot", "traj", "show", "tr1"],
        vec!["--robot", "no-such-robot", "pose", "--pose", "0,0.7,0,0"],
    ] {
        pkm_fails(&args, 2, "--robot");
    }
    // `traj list` reads --robot (it lists that robot's exercises), not the joint limits.
    pkm_fails(
        &["--joint-limits", "lab", "traj", "list"],
        2,
        "--joint-limits is not used by `pkm traj list`",
    );
    pkm_fails(&["--robot", "no-such-robot", "traj", "list"], 2, "--robot");
    pkm_fails(
        &["--joint-limits", "1,2,3", "plan", "tr1"],
        2,
        "--joint-limits",
    );
    // A step longer than the exercise would check its two ends only.
    pkm_fails(
        &["check", "tr1", "--dt", "1e308"],
        2,
        "--dt: must be at most the 10 s checked (a longer step checks its ends only), got 1e308",
    );
    pkm_fails(
        &["check", "tr1", "--from", "2", "--to", "3", "--dt", "1.5"],
        2,
        "at most the 1 s checked",
    );
    assert_eq!(
        pkm_json(
            &["check", "tr1", "--geometry", "cf1", "--dt", "10", "--json"],
            0
        )["samples"],
        2
    );
    // Huge numbers in messages read in scientific notation.
    pkm_fails(
        &["fk", "--lengths", "1e308,0.7,0.7,0.7", "--all"],
        2,
        "length of limb 1: 1e308 m is not a plausible actuator length",
    );
}
