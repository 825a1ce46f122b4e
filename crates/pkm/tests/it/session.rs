//! `pkm session`: the lab's two recorded sessions of the 3UPS-RPU on CF1, each figure checked
//! against a computation written here from the raw files (its own parser, alignment and
//! sums), and hostile folders refused with file, line and column.

use crate::common::{lab_file, pkm, pkm_fails, pkm_json};
use pkm_core::kinematics::Pose;
use pkm_core::linalg::det4;
use pkm_core::model::Model;
use pkm_core::singularity::ots_index;
use std::path::{Path, PathBuf};

const SESSIONS: [&str; 2] = ["exp_16_03_2021-13_22_25", "exp_24_03_2021-14_23_09"];

/// A recorder file: (absolute time in ns, values).
fn table(dir: &Path, name: &str) -> Vec<(i128, Vec<f64>)> {
    let text = std::fs::read_to_string(dir.join(format!("{name}.txt"))).unwrap();
    text.lines()
        .skip(1)
        .filter(|l| !l.trim().is_empty())
        .map(|l| {
            let f: Vec<&str> = l.split('\t').collect();
            let t = f[0].parse::<i128>().unwrap() * 1_000_000_000 + f[1].parse::<i128>().unwrap();
            (t, f[2..].iter().map(|v| v.parse().unwrap()).collect())
        })
        .collect()
}

/// The session's time zero: the earliest stamp of any file.
fn start(dir: &Path) -> i128 {
    [
        "joint_position",
        "joint_velocity",
        "x_coord",
        "x_mocap",
        "ref_pose",
        "ref_pose_mod",
        "vc_des",
        "control_action",
        "ang_ots",
        "jac_det",
    ]
    .iter()
    .map(|n| table(dir, n)[0].0)
    .min()
    .unwrap()
}

/// `rows` linearly interpolated at `t` (None outside).
fn interp(rows: &[(i128, Vec<f64>)], t: i128) -> Option<Vec<f64>> {
    let k = rows.iter().position(|r| r.0 >= t)?;
    if rows[k].0 == t || k == 0 {
        return (rows[k].0 == t).then(|| rows[k].1.clone());
    }
    let (a, b) = (&rows[k - 1], &rows[k]);
    let w = (t - a.0) as f64 / (b.0 - a.0) as f64;
    Some(a.1.iter().zip(&b.1).map(|(x, y)| x + w * (y - x)).collect())
}

fn latest(rows: &[(i128, Vec<f64>)], t: i128) -> Option<&Vec<f64>> {
    rows.iter().rev().find(|r| r.0 <= t).map(|r| &r.1)
}

fn session(name: &str) -> Option<(PathBuf, serde_json::Value)> {
    let dir = lab_file(&format!("sessions/{name}"))?;
    let v = pkm_json(
        &[
            "session",
            dir.to_str().unwrap(),
            "--geometry",
            "cf1",
            "--json",
        ],
        0,
    );
    Some((dir, v))
}

fn f(v: &serde_json::Value) -> f64 {
    v.as_f64().unwrap_or_else(|| panic!("not a number: {v}"))
}

#[test]
fn forward_kinematics_of_the_encoders_meets_the_controllers_poses() {
    for name in SESSIONS {
        let Some((_, v)) = session(name) else { return };
        let fk = &v["fk"];
        assert!(f(&fk["max_residual_m"]) <= 1e-4, "{name}: {fk}");
        assert!(f(&fk["max_residual_deg"]) <= 0.01, "{name}: {fk}");
        assert_eq!(fk["mode_changes"], 0, "{name}");
        assert!(fk["compared_rows"].as_u64().unwrap() > 4000);
        assert!(fk.get("lost_at_s").is_none());
    }
}

#[test]
fn singularity_margins_match_the_model_on_the_controllers_poses_and_its_own_log() {
    let model = Model::preset("cf1").unwrap();
    for name in SESSIONS {
        let Some((dir, v)) = session(name) else {
            return;
        };
        let s = &v["singularity"];
        // Every fifth x_coord row, the model's indices computed here.
        let rows = table(&dir, "x_coord");
        let (mut det, mut ots) = (f64::INFINITY, f64::INFINITY);
        for (_, p) in rows.iter().step_by(5) {
            let j = model
                .kinematics(&Pose::new(p[0], p[1], p[2], p[3]))
                .jacobian;
            det = det.min(det4(&j).abs());
            ots = ots.min(ots_index(&j).min_deg);
        }
        let got = f(&s["min_abs_det"]);
        assert!((got - det).abs() <= 0.03 * det, "{name}: {got} vs {det}");
        assert!(
            got <= det * (1.0 + 1e-4),
            "the full sampling finds no larger minimum"
        );
        let got = f(&s["min_ots_deg"]);
        assert!(
            (got - ots).abs() <= 0.3 && got <= ots + 1e-12,
            "{name}: {got} vs {ots}"
        );
        // MODEL.md: the robot passes |det Φx| ≈ 0.013.
        assert!(
            (0.012..0.014).contains(&f(&s["min_abs_det"])),
            "{name}: {s}"
        );
        // The controller's own minima, read exactly.
        let ang = table(&dir, "ang_ots");
        let min_ots = ang
            .iter()
            .flat_map(|r| r.1.iter().copied())
            .fold(f64::INFINITY, f64::min);
        assert_eq!(f(&s["controller_min_ots_deg"]), min_ots, "{name}");
        let jac = table(&dir, "jac_det");
        let min_det = jac
            .iter()
            .map(|r| r.1[0].abs())
            .fold(f64::INFINITY, f64::min);
        assert_eq!(f(&s["controller_min_abs_det"]), min_det, "{name}");
        // The controller computes both at the motion-capture pose: the model there agrees with
        // its log to the files' rounding.
        let m = &s["at_mocap"];
        assert!(f(&m["controller_det_max_difference"]) < 1e-6, "{name}: {m}");
        assert!(
            f(&m["controller_ots_max_difference_deg"]) < 1e-3,
            "{name}: {m}"
        );
        assert!((f(&m["min_abs_det"]) - min_det).abs() < 1e-6, "{name}: {m}");
        let near = f(&s["near_singular_s"]);
        assert!(near > 10.0 && near < f(&v["duration_s"]), "{name}: {near}");
    }
}

#[test]
fn tracking_mocap_evader_and_forces_match_an_independent_computation() {
    let model = Model::preset("cf1").unwrap();
    for name in SESSIONS {
        let Some((dir, v)) = session(name) else {
            return;
        };
        let t0 = start(&dir);
        assert!((f(&v["start_epoch_s"]) - t0 as f64 * 1e-9).abs() < 1e-6);
        let q = table(&dir, "joint_position");
        // Tracking: ref_pose − the encoders interpolated at each reference stamp.
        let r = table(&dir, "ref_pose");
        let (mut sq, mut max, mut n) = ([0.0; 4], [0.0f64; 4], 0.0);
        for (t, row) in &r {
            let Some(m) = interp(&q, *t) else { continue };
            n += 1.0;
            for i in 0..4 {
                let d = row[i] - m[i];
                sq[i] += d * d;
                max[i] = max[i].max(d.abs());
            }
        }
        let tr = &v["tracking"];
        assert_eq!(tr["reference"], "ref_pose");
        for i in 0..4 {
            assert!(
                (f(&tr["max_error_m"][i]) - max[i]).abs() < 1e-9,
                "{name} limb {i}"
            );
            assert!((f(&tr["rms_error_m"][i]) - (sq[i] / n).sqrt()).abs() < 1e-9);
        }
        // The measured lengths lag the reference by a few control ticks.
        let lag = f(&tr["lag_s"]);
        assert!((0.02..=0.1).contains(&lag), "{name}: lag {lag}");
        assert_eq!(tr["modified"]["reference"], "ref_pose_mod");

        // Motion capture: IK of the mocap pose − the encoders at its stamp.
        let x = table(&dir, "x_mocap");
        let (mut sq, mut n) = ([0.0; 4], 0.0);
        for (t, p) in &x {
            let Some(m) = interp(&q, *t) else { continue };
            let l = model.kinematics(&Pose::new(p[0], p[1], p[2], p[3])).lengths;
            n += 1.0;
            for i in 0..4 {
                sq[i] += (l[i] - m[i]).powi(2);
            }
        }
        let mc = &v["mocap"];
        let rms: Vec<f64> = sq.iter().map(|s| (s / n).sqrt()).collect();
        for i in 0..4 {
            assert!(
                (f(&mc["ik_rms_m"][i]) - rms[i]).abs() < 1e-9,
                "{name} limb {i}"
            );
        }
        // MODEL.md: the model and the mocap disagree by about 1-2 mm per limb.
        let mean = rms.iter().sum::<f64>() / 4.0;
        assert!((0.0008..0.003).contains(&mean), "{name}: {rms:?}");

        // The evader: each modified row against the latest planned row at or before it.
        let md = table(&dir, "ref_pose_mod");
        let (mut rows, mut secs, mut change) = (0, 0.0, [0.0f64; 4]);
        for (k, (t, row)) in md.iter().enumerate() {
            let Some(p) = latest(&r, *t) else { continue };
            let d: Vec<f64> = (0..4).map(|i| row[i] - p[i]).collect();
            if d.iter().any(|x| x.abs() > 5e-7) {
                rows += 1;
                if let Some(next) = md.get(k + 1) {
                    secs += (next.0 - t) as f64 * 1e-9;
                }
                for i in 0..4 {
                    change[i] = change[i].max(d[i].abs());
                }
            }
        }
        let e = &v["evader"];
        assert_eq!(e["modified_rows"], rows, "{name}");
        assert!((f(&e["modified_s"]) - secs).abs() < 1e-9, "{name}");
        // MODEL.md: about 15 s, up to 6 mm on limbs 3 and 4 only.
        assert!((14.0..16.0).contains(&secs), "{name}: {secs}");
        for i in 0..4 {
            assert!((f(&e["max_change_m"][i]) - change[i]).abs() < 1e-12);
        }
        assert!(change[0] < 1e-6 && change[1] < 1e-6);
        assert!(change[2] > 0.005 && change[2] <= 0.0061 && change[3] > 0.005);
        assert!(
            (f(&e["vc_des_nonzero_s"]) - secs).abs() < 0.1,
            "{name}: {e}"
        );

        // Forces: the command times the controller's factors.
        let c = table(&dir, "control_action");
        let k = [28.4628, 28.4628, 28.4628, 246.6779];
        let fo = &v["forces"];
        let mut clamp = false;
        for i in 0..4 {
            let m = c.iter().map(|r| (r.1[i] * k[i]).abs()).fold(0.0, f64::max);
            assert!((f(&fo["max_abs_N"][i]) - m).abs() < 1e-9, "{name} limb {i}");
            assert!((f(&fo["headroom_N"][i]) - (5.0 * k[i] - m)).abs() < 1e-6);
            clamp |= c.iter().any(|r| r.1[i].abs() >= 5.0 - 1e-9);
        }
        assert_eq!(fo["saturated"], clamp, "{name}");
        assert_eq!(fo["saturated_s"], 0.0);
        assert!(fo["predicted_gravity_max_abs_N"][3].as_f64().unwrap() > 100.0);
    }
}

fn copy_session(name: &str, files: &[&str]) -> Option<PathBuf> {
    let src = lab_file(&format!("sessions/{}", SESSIONS[0]))?;
    let dir = std::env::temp_dir().join(format!("pkm_session_{name}_{}", std::process::id()));
    let _ = std::fs::remove_dir_all(&dir);
    std::fs::create_dir_all(&dir).unwrap();
    for f in files {
        std::fs::copy(src.join(f), dir.join(f)).unwrap();
    }
    Some(dir)
}

#[test]
fn missing_files_leave_their_sections_out_and_say_so() {
    let Some(dir) = copy_session("partial", &["joint_position.txt", "control_action.txt"]) else {
        return;
    };
    let v = pkm_json(&["session", dir.to_str().unwrap(), "--json"], 0);
    assert!(v["fk"]["rows"].as_u64().unwrap() > 4000);
    assert!(v["fk"].get("max_residual_m").is_none());
    assert!(v["singularity"].get("controller_min_ots_deg").is_none());
    for absent in ["tracking", "mocap", "evader"] {
        assert!(v.get(absent).is_none(), "{absent}: {v}");
    }
    assert!(v["forces"]["max_abs_N"][0].as_f64().unwrap() > 0.0);
    let notes = v["notes"].to_string();
    assert!(
        notes.contains("tracking: left out, ref_pose and ref_pose_mod not recorded"),
        "{notes}"
    );
    assert!(notes.contains("x_mocap not recorded"), "{notes}");
    assert_eq!(v["missing"].as_array().unwrap().len(), 9);
    let text = String::from_utf8(pkm(&["session", dir.to_str().unwrap()]).stdout).unwrap();
    assert!(text.contains("note: the evader: left out"), "{text}");
}

#[test]
fn a_window_analyses_only_its_rows() {
    let Some((dir, _)) = session(SESSIONS[0]) else {
        return;
    };
    let v = pkm_json(
        &[
            "session",
            dir.to_str().unwrap(),
            "--from",
            "10",
            "--to",
            "20",
            "--json",
        ],
        0,
    );
    for s in v["signals"].as_array().unwrap() {
        assert!(f(&s["first_s"]) >= 10.0 && f(&s["last_s"]) <= 20.0, "{s}");
        assert!((990..=1010).contains(&s["rows"].as_u64().unwrap()), "{s}");
    }
    // The evader acts only after 30 s in this session.
    assert_eq!(v["evader"]["modified_rows"], 0);
    pkm_fails(
        &[
            "session",
            dir.to_str().unwrap(),
            "--from",
            "20",
            "--to",
            "10",
        ],
        2,
        "--to: must not be before the window's start, 20 s, got 10",
    );
    pkm_fails(
        &["session", dir.to_str().unwrap(), "--from", "100"],
        2,
        "the window from 100 s to 44.9",
    );
}

#[test]
fn a_command_at_the_clamp_is_reported_as_saturation() {
    let Some(dir) = copy_session("clamp", &["joint_position.txt"]) else {
        return;
    };
    let mut text = String::from("time_sec\ttime_nanosec\tcontrol_action_0\tcontrol_action_1\tcontrol_action_2\tcontrol_action_3\n");
    for k in 0..100 {
        let v2 = if (40..60).contains(&k) { -5.0 } else { 1.0 };
        text.push_str(&format!(
            "1615897356\t{}\t0.5\t{v2}\t0\t0.1\n",
            k * 10_000_000
        ));
    }
    std::fs::write(dir.join("control_action.txt"), text).unwrap();
    let v = pkm_json(&["session", dir.to_str().unwrap(), "--json"], 0);
    let fo = &v["forces"];
    assert_eq!(fo["saturated"], true);
    assert!((f(&fo["saturated_s"]) - 0.2).abs() < 1e-9, "{fo}");
    assert!((f(&fo["saturated_limb_s"][1]) - 0.2).abs() < 1e-9);
    assert_eq!(fo["saturated_limb_s"][0], 0.0);
    assert!((f(&fo["max_abs_N"][1]) - 5.0 * 28.4628).abs() < 1e-9);
    assert!(f(&fo["headroom_N"][1]).abs() < 1e-9);
}

#[test]
fn hostile_recordings_are_refused_naming_file_line_and_column() {
    let Some(dir) = copy_session("hostile", &["joint_position.txt", "x_coord.txt"]) else {
        return;
    };
    let file = dir.join("x_coord.txt");
    let good = std::fs::read_to_string(&file).unwrap();
    let mut lines: Vec<String> = good.lines().map(String::from).collect();
    let shown = format!("{}:", file.display());
    let cases: Vec<(Vec<String>, String)> = vec![
        (
            {
                let mut l = lines.clone();
                l[3] = "1615897356\t338752427\tnan\t0.653756\t0.0978822\t0.121931".into();
                l
            },
            format!("{shown}4: column 3 (x_coord_0): 'nan' is not a finite number"),
        ),
        (
            {
                let mut l = lines.clone();
                l[5] = "1615897356\t358752427\t0.07".into();
                l
            },
            format!("{shown}6: expected 6 tab-separated fields"),
        ),
        (
            {
                let mut l = lines.clone();
                l[0] = "time_sec\ttime_nanosec\tx\tz\ttheta\tpsi".into();
                l
            },
            format!("{shown}1: the header reads"),
        ),
        (
            {
                let mut l = lines.clone();
                l.swap(10, 20);
                l
            },
            format!("{shown}12: the stamp"),
        ),
    ];
    for (text, want) in cases {
        std::fs::write(&file, text.join("\n")).unwrap();
        pkm_fails(&["session", dir.to_str().unwrap()], 2, &want);
    }
    lines.truncate(1);
    std::fs::write(&file, lines.join("\n")).unwrap();
    let v = pkm_json(&["session", dir.to_str().unwrap(), "--json"], 0);
    assert!(v["missing"].to_string().contains("x_coord"), "{v}");
    pkm_fails(
        &["session", "/nonexistent/session"],
        2,
        "/nonexistent/session",
    );
    let empty = std::env::temp_dir().join(format!("pkm_session_empty_{}", std::process::id()));
    std::fs::create_dir_all(&empty).unwrap();
    pkm_fails(
        &["session", empty.to_str().unwrap()],
        2,
        "no recorder file with rows",
    );
}

#[test]
fn the_report_draws_each_section() {
    let Some((dir, _)) = session(SESSIONS[1]) else {
        return;
    };
    let out = std::env::temp_dir().join(format!("pkm_session_report_{}", std::process::id()));
    let o = pkm(&[
        "session",
        dir.to_str().unwrap(),
        "--report",
        out.to_str().unwrap(),
    ]);
    assert_eq!(
        o.status.code(),
        Some(0),
        "{}",
        String::from_utf8_lossy(&o.stderr)
    );
    let page = std::fs::read_to_string(out.join("report.html")).unwrap();
    for f in [
        "session_det.svg",
        "session_ots.svg",
        "session_tracking.svg",
        "session_mocap.svg",
        "session_evader.svg",
        "session_forces.svg",
    ] {
        let svg = std::fs::read_to_string(out.join(f)).unwrap();
        assert!(svg.contains("<svg"), "{f}");
        assert!(
            page.contains(&svg[..200.min(svg.len())]) || page.contains(f),
            "{f}"
        );
    }
    assert!(page.contains("Singularity margins reached"));
    assert!(page.contains("capacity"));
}

/// A synthetic session: session A's mocap poses (every 10th row, 10 ms apart on a clean clock)
/// and the encoders a robot of layout `g` and offsets `o` would read there.
fn synthetic(
    name: &str,
    source: &str,
    g: &pkm_core::robot::Geometry,
    o: [f64; 4],
) -> Option<PathBuf> {
    let src = lab_file(&format!("sessions/{source}"))?;
    let dir = std::env::temp_dir().join(format!("pkm_synth_{name}_{}", std::process::id()));
    let _ = std::fs::remove_dir_all(&dir);
    std::fs::create_dir_all(&dir).unwrap();
    let mocap = table(&src, "x_mocap");
    let mut x =
        String::from("time_sec\ttime_nanosec\tx_mocap_0\tx_mocap_1\tx_mocap_2\tx_mocap_3\n");
    let mut q = String::from(
        "time_sec\ttime_nanosec\tjoint_position_0\tjoint_position_1\tjoint_position_2\tjoint_position_3\n",
    );
    for (k, (_, p)) in mocap.iter().enumerate() {
        let (s, ns) = (1000 + k / 100, (k % 100) * 10_000_000);
        x.push_str(&format!(
            "{s}\t{ns}\t{}\t{}\t{}\t{}\n",
            p[0], p[1], p[2], p[3]
        ));
        let l = pkm_core::kinematics::lengths(g, &Pose::new(p[0], p[1], p[2], p[3]));
        q.push_str(&format!(
            "{s}\t{ns}\t{:.9}\t{:.9}\t{:.9}\t{:.9}\n",
            l[0] - o[0],
            l[1] - o[1],
            l[2] - o[2],
            l[3] - o[3]
        ));
    }
    std::fs::write(dir.join("x_mocap.txt"), x).unwrap();
    std::fs::write(dir.join("joint_position.txt"), q).unwrap();
    Some(dir)
}

#[test]
fn calibration_recovers_a_known_layout_and_offsets_from_synthetic_sessions() {
    let mut g = pkm_core::robot::Geometry::preset("cf1").unwrap().to_array();
    g[1] += 0.003; // R2 +3 mm
    g[10] += 0.5f64.to_radians(); // α3 +0.5°
    let g = pkm_core::robot::Geometry::from_array(g);
    let o = [0.002, -0.001, 0.0015, 0.0];
    let (Some(a), Some(b)) = (
        synthetic("a", SESSIONS[0], &g, o),
        synthetic("b", SESSIONS[1], &g, o),
    ) else {
        return;
    };
    let out = a.join("robot.toml");
    let v = pkm_json(
        &[
            "calibrate",
            a.to_str().unwrap(),
            "--validate",
            b.to_str().unwrap(),
            "--no-registration",
            "--correlated-rows",
            "1",
            "--out",
            out.to_str().unwrap(),
            "--json",
        ],
        0,
    );
    assert_eq!(v["accepted"], true, "{v}");
    let val = &v["sessions"][1];
    assert_eq!(val["role"], "validation");
    // The synthetic encoders disagree with the nominal by millimetres; the fit explains them,
    // on the session it never saw too.
    assert!(f(&val["before_mean_m"]) > 1e-3, "{val}");
    assert!(
        f(&val["after_mean_m"]) < 0.05 * f(&val["before_mean_m"]),
        "{val}"
    );
    assert!(f(&v["unseen_improvement_percent"]) > 95.0, "{v}");
    // The lag found on a clean clock is none.
    assert_eq!(f(&val["lag_s"]), 0.0);
    let text = std::fs::read_to_string(&out).unwrap();
    assert!(text.contains("[calibration]") && text.contains("name = \"upv-3ups-rpu-calibrated\""));
    // The robot file reads back, and a session analysed with it uses its layout and offsets:
    // IK(mocap) − (measured + offset) is the fit's residual.
    let s = pkm_json(
        &[
            "--robot",
            out.to_str().unwrap(),
            "session",
            b.to_str().unwrap(),
            "--json",
        ],
        0,
    );
    assert_eq!(s["layout"], "cf1");
    let rms: f64 = (0..4).map(|i| f(&s["mocap"]["ik_rms_m"][i])).sum::<f64>() / 4.0;
    assert!(
        rms < 0.05 * f(&val["before_mean_m"]),
        "{rms}: {}",
        s["mocap"]
    );
    assert!(
        s["notes"].to_string().contains("calibrated offsets"),
        "{}",
        s["notes"]
    );
    // Its exports: the joint file is what the encoders must read (the model's lengths minus
    // the offsets), the controller's q_lim the encoders' strokes.
    let robot = pkm_core::robot::Robot::from_toml_str(&text, "robot.toml").unwrap();
    let off = robot.calibration.as_ref().unwrap().length_offsets_m;
    let (cal, _) = robot.default_layout().unwrap();
    let ex = a.join("export");
    let o = pkm(&[
        "--robot",
        out.to_str().unwrap(),
        "export",
        "tr1",
        "--profile",
        "paper",
        "--out",
        ex.to_str().unwrap(),
        "--name",
        "c",
        "--controller-config",
    ]);
    assert_eq!(
        o.status.code(),
        Some(0),
        "{}",
        String::from_utf8_lossy(&o.stderr)
    );
    let rows = |f: &str| -> Vec<Vec<f64>> {
        std::fs::read_to_string(ex.join(f))
            .unwrap()
            .lines()
            .map(|l| l.split_whitespace().map(|v| v.parse().unwrap()).collect())
            .collect()
    };
    for (c, q) in rows("ref_cart_c.txt")
        .iter()
        .zip(rows("ref_qinde_c.txt"))
        .step_by(50)
    {
        let l = pkm_core::kinematics::lengths(&cal, &Pose::new(c[0], c[1], c[2], c[3]));
        for i in 0..4 {
            assert!(
                (l[i] - off[i] - q[i]).abs() < 1e-6,
                "limb {i}: {} vs {}",
                l[i] - off[i],
                q[i]
            );
        }
    }
    let cfg = std::fs::read_to_string(ex.join("config_params_c.yaml")).unwrap();
    assert!(
        cfg.contains("min: [0.653700000, 0.647400000, 0.650200000, 0.549000000]"),
        "{cfg}"
    );
    assert!(cfg.contains("# The robot is calibrated"), "{cfg}");
    let preset = pkm_core::robot::Robot::preset("upv-3ups-rpu").unwrap();
    for (i, o) in off.iter().enumerate() {
        let shift = robot.strokes.min_length_m[i] - preset.strokes.min_length_m[i];
        assert!((shift - o).abs() < 1e-12, "limb {i}: {shift} vs {o}");
    }
}

#[test]
fn calibration_on_the_lab_sessions_is_judged_on_what_it_did_not_see() {
    let (Some(a), Some(b)) = (
        lab_file(&format!("sessions/{}", SESSIONS[0])),
        lab_file(&format!("sessions/{}", SESSIONS[1])),
    ) else {
        return;
    };
    let (a, b) = (a.to_str().unwrap(), b.to_str().unwrap());
    let dir = std::env::temp_dir().join(format!("pkm_calib_{}", std::process::id()));
    std::fs::create_dir_all(&dir).unwrap();
    // A naive fit of all 15 parameters to one session (no registration, every row counted as
    // independent) explains it better and the other session worse: refused, nothing written.
    let naive = dir.join("naive.toml");
    let v = pkm_json(
        &[
            "calibrate",
            a,
            "--validate",
            b,
            "--no-registration",
            "--correlated-rows",
            "1",
            "--out",
            naive.to_str().unwrap(),
            "--json",
        ],
        1,
    );
    assert_eq!(v["accepted"], false);
    assert!(
        f(&v["sessions"][0]["after_mean_m"]) < 0.6 * f(&v["sessions"][0]["before_mean_m"]),
        "{v}"
    );
    assert!(
        f(&v["unseen_after_m"]) > 1.3 * f(&v["unseen_before_m"]),
        "{v}"
    );
    assert!(
        v["reason"]
            .as_str()
            .unwrap()
            .contains("worse than the nominal"),
        "{v}"
    );
    assert!(!naive.exists());
    // The default: each session's mocap registration fitted, the data weighed by the
    // residuals' autocorrelation, both sessions cross-validated: no worse on either held-out
    // session's mean, better on average.
    let out = dir.join("cal.toml");
    let v = pkm_json(
        &["calibrate", a, b, "--out", out.to_str().unwrap(), "--json"],
        0,
    );
    assert_eq!(v["accepted"], true, "{v}");
    assert_eq!(v["cross_validation"].as_array().unwrap().len(), 2);
    assert!(f(&v["unseen_after_m"]) < f(&v["unseen_before_m"]), "{v}");
    assert!(f(&v["correlated_rows"]) > 10.0, "{v}");
    assert_eq!(v["fit"]["shrinkage"].as_array().unwrap().len(), 15);
    let offsets = &v["calibrated_robot"]["calibration"]["length_offsets_m"];
    for i in 0..4 {
        assert_eq!(offsets[i], v["fit"]["parameters"][11 + i]);
    }
    assert!(out.exists());
    // The residual before, computed here: IK of every 5th mocap pose on CF1 minus the
    // encoders interpolated at the mocap stamp plus the session's lag (no registration).
    // (Refused or not, the answer states both residuals.)
    let o = pkm(&[
        "calibrate",
        a,
        "--validate",
        b,
        "--no-registration",
        "--json",
    ]);
    assert!(matches!(o.status.code(), Some(0 | 1)));
    let v: serde_json::Value = serde_json::from_slice(&o.stdout).unwrap();
    let model = Model::preset("cf1").unwrap();
    let dir_a = PathBuf::from(a);
    let lag = f(&v["sessions"][0]["lag_before_s"]);
    let q = table(&dir_a, "joint_position");
    let (mut sq, mut n) = ([0.0; 4], 0.0);
    for (t, p) in table(&dir_a, "x_mocap").iter().step_by(5) {
        let Some(m) = interp(&q, t + (lag * 1e9).round() as i128) else {
            continue;
        };
        let l = model.kinematics(&Pose::new(p[0], p[1], p[2], p[3])).lengths;
        n += 1.0;
        for i in 0..4 {
            sq[i] += (l[i] - m[i]).powi(2);
        }
    }
    for i in 0..4 {
        let want = (sq[i] / n).sqrt();
        let got = f(&v["sessions"][0]["before_rms_m"][i]);
        assert!(
            (got - want).abs() < 1e-3 * want,
            "limb {i}: {got} vs {want}"
        );
    }
    // Bad input.
    pkm_fails(
        &["calibrate", a],
        2,
        "--validate: one session cannot judge its own fit",
    );
    pkm_fails(
        &["calibrate", a, "--validate", a],
        2,
        "--validate: is the same folder as",
    );
    let partial = copy_session("nomocap", &["joint_position.txt"]).unwrap();
    pkm_fails(
        &["calibrate", partial.to_str().unwrap(), "--validate", b],
        2,
        "calibration needs x_mocap.txt",
    );
    std::fs::remove_dir_all(&dir).ok();
}

#[test]
fn what_a_recording_cannot_give_is_left_out_and_said_never_a_nan() {
    let Some(dir) = copy_session(
        "unreachable",
        &[
            "joint_position.txt",
            "x_mocap.txt",
            "control_action.txt",
            "ref_pose.txt",
        ],
    ) else {
        return;
    };
    // The encoders' first row out of reach: no pose, so no FK, margins, mocap or gravity.
    let file = dir.join("joint_position.txt");
    let mut lines: Vec<String> = std::fs::read_to_string(&file)
        .unwrap()
        .lines()
        .map(String::from)
        .collect();
    let mut f: Vec<String> = lines[1].split('\t').map(String::from).collect();
    f.splice(2..6, ["5", "0.01", "9", "0.001"].map(String::from));
    lines[1] = f.join("\t");
    std::fs::write(&file, lines.join("\n")).unwrap();
    let o = pkm(&["session", dir.to_str().unwrap(), "--json"]);
    assert_eq!(o.status.code(), Some(0));
    let text = String::from_utf8(o.stdout).unwrap();
    assert!(!text.contains("null") && !text.contains("NaN"), "{text}");
    let v: serde_json::Value = serde_json::from_str(&text).unwrap();
    for absent in ["fk", "singularity", "mocap"] {
        assert!(v.get(absent).is_none(), "{absent}");
    }
    assert!(v["forces"].get("predicted_gravity_max_abs_N").is_none());
    assert!(v["tracking"]["rows"].as_u64().unwrap() > 4000);
    assert!(v["notes"]
        .to_string()
        .contains("found no pose for the encoders' first row"));
    // Options that would be ignored, windows with nothing in them, paths that are no folders.
    let d = dir.to_str().unwrap();
    pkm_fails(
        &["session", d, "--joint-limits", "lab"],
        2,
        "--joint-limits is not used",
    );
    pkm_fails(
        &["session", d, "--from", "10", "--to", "10"],
        2,
        "holds fewer than two rows",
    );
    pkm_fails(
        &["session", file.to_str().unwrap()],
        2,
        "is a file, not a recorder folder",
    );
    pkm_fails(
        &["session", "/no/such/session"],
        2,
        "DIR: no such folder, got /no/such/session",
    );
    pkm_fails(
        &["session", d, "--newton-per-volt", "1e308,1,1,1"],
        2,
        "--newton-per-volt: must be four numbers in (0, 100000] N/V",
    );
    std::fs::create_dir_all(dir.join("jac_det.txt")).unwrap();
    pkm_fails(&["session", d], 2, "jac_det.txt: is not a readable file");
    // Calibration: the same recording twice, by another path, is not a second session.
    let Some(a) = lab_file(&format!("sessions/{}", SESSIONS[0])) else {
        return;
    };
    let link = std::env::temp_dir().join(format!("pkm_session_link_{}", std::process::id()));
    let _ = std::fs::remove_file(&link);
    std::os::unix::fs::symlink(&a, &link).unwrap();
    pkm_fails(
        &["calibrate", a.to_str().unwrap(), a.to_str().unwrap()],
        2,
        "DIR...: is the same folder as",
    );
    pkm_fails(
        &[
            "calibrate",
            a.to_str().unwrap(),
            "--validate",
            link.to_str().unwrap(),
        ],
        2,
        "--validate: is the same folder as",
    );
    std::fs::remove_file(&link).ok();
}
