//! The lab's robots as they are: the second prototype's inverse kinematics against the lab's own
//! files, both robots' gravity forces against a virtual-work projection written out here, the
//! patient's force files (frame conversion), the import of the lab's configuration, capacity.

use nalgebra::{Matrix3, Matrix4, Vector3, Vector4};
use pkm_core::feasibility::{Limits, Profile};
use pkm_core::kinematics::Pose;
use pkm_core::model::Model;
use pkm_core::robot::{import::import_lab_config_file, Geometry, Robot};
use pkm_core::statics::{ExternalLoad, StaticsOptions};
use pkm_core::trajectory::{lab, read_triplet, ForceSeries, Trajectory};
use std::path::PathBuf;

/// A file of the lab's data beside the repository (`$PKM_LAB_DATA` overrides); `None` with a
/// notice outside CI, a failure in CI.
fn lab_file(name: &str) -> Option<PathBuf> {
    let dir = std::env::var_os("PKM_LAB_DATA")
        .map(PathBuf::from)
        .unwrap_or_else(|| {
            PathBuf::from(env!("CARGO_MANIFEST_DIR")).join("../../../shared/data/upv-lab")
        });
    let path = dir.join(name);
    if path.exists() {
        return Some(path);
    }
    assert!(
        std::env::var_os("CI").is_none(),
        "lab file {} is missing in CI",
        path.display()
    );
    eprintln!("notice: skipping, lab file {} is absent", path.display());
    None
}

fn rot(x: &Pose) -> Matrix3<f64> {
    let (st, ct) = x[2].sin_cos();
    let (sp, cp) = x[3].sin_cos();
    let ry = Matrix3::new(ct, 0.0, st, 0.0, 1.0, 0.0, -st, 0.0, ct);
    let rz = Matrix3::new(cp, -sp, 0.0, sp, cp, 0.0, 0.0, 0.0, 1.0);
    ry * rz
}

/// Anchors written out from MODEL.md's table (not the library's).
fn anchors(g: &Geometry) -> ([Vector3<f64>; 4], [Vector3<f64>; 4]) {
    let a = [
        Vector3::new(-g.base_radius[0], 0.0, 0.0),
        Vector3::new(
            g.base_radius[1] * g.beta2.cos(),
            g.base_radius[1] * g.beta2.sin(),
            0.0,
        ),
        Vector3::new(
            g.base_radius[2] * g.beta3.cos(),
            -g.base_radius[2] * g.beta3.sin(),
            0.0,
        ),
        Vector3::new(g.strut_offset, 0.0, 0.0),
    ];
    let p = [
        Vector3::new(-g.platform_radius[0], 0.0, 0.0),
        Vector3::new(
            g.platform_radius[1] * g.alpha2.cos(),
            g.platform_radius[1] * g.alpha2.sin(),
            0.0,
        ),
        Vector3::new(
            g.platform_radius[2] * g.alpha3.cos(),
            -g.platform_radius[2] * g.alpha3.sin(),
            0.0,
        ),
        Vector3::zeros(),
    ];
    (a, p)
}

fn lengths_of(g: &Geometry, x: &Pose) -> Vector4<f64> {
    let (a, p) = anchors(g);
    let o = Vector3::new(x[0], 0.0, x[1]);
    let r = rot(x);
    Vector4::from_fn(|i, _| (o + r * p[i] - a[i]).norm())
}

/// The potential energy of the nine bodies, each placed by MODEL.md's body frames.
fn potential(robot: &Robot, g: &Geometry, x: &Pose) -> f64 {
    let (a, p) = anchors(g);
    let o = Vector3::new(x[0], 0.0, x[1]);
    let r = rot(x);
    let m = &robot.mass;
    let gz = -robot.gravity_m_s2[2];
    let mut v = 0.0;
    for i in 0..3 {
        let d = o + r * p[i] - a[i];
        let q = d.norm();
        let u = d / q;
        // u = (cos q1 sin q2, −cos q2, sin q1 sin q2).
        let q1 = u.z.atan2(u.x);
        let q2 = u.x.hypot(u.z).atan2(-u.y);
        let ex = Vector3::new(q1.cos() * q2.cos(), q2.sin(), q1.sin() * q2.cos());
        let ey = Vector3::new(-q1.sin(), 0.0, q1.cos());
        let c = m.ups_cylinders[i].com_m;
        let cyl = a[i] + ex * c[0] + ey * c[1] + u * c[2];
        let rc = m.ups_rod.com_m;
        let rod = a[i] + u * q + ex * rc[0] + ey * rc[1] + u * rc[2];
        v += gz * (m.ups_cylinders[i].mass_kg * cyl.z + m.ups_rod.mass_kg * rod.z);
    }
    let d = o - a[3];
    let q = d.norm();
    let u = d / q;
    // u = (−sin q41, 0, cos q41): x = (cos q41, 0, sin q41).
    let ex = Vector3::new(u.z, 0.0, -u.x);
    let c = m.rpu_cylinder.com_m;
    let cyl = a[3] + ex * c[0] + Vector3::y() * c[1] + u * c[2];
    let rod = a[3] + u * (q - m.rpu_rod_offset_m);
    v += gz * (m.rpu_cylinder.mass_kg * cyl.z + m.rpu_rod_mass_kg * rod.z);
    let pc = o + r * Vector3::from(m.platform.com_m);
    v + gz * m.platform.mass_kg * pc.z
}

/// Gravity forces by virtual work: Φxᵀ f = ∇V, both by central differences of the functions
/// above.
fn virtual_work_forces(robot: &Robot, g: &Geometry, x: &Pose) -> Vector4<f64> {
    let h = 1e-6;
    let mut jac = Matrix4::zeros();
    let mut grad = Vector4::zeros();
    for k in 0..4 {
        let mut a = *x;
        let mut b = *x;
        a[k] += h;
        b[k] -= h;
        jac.set_column(k, &((lengths_of(g, &a) - lengths_of(g, &b)) / (2.0 * h)));
        grad[k] = (potential(robot, g, &a) - potential(robot, g, &b)) / (2.0 * h);
    }
    jac.transpose().lu().solve(&grad).expect("a regular pose")
}

fn gravity_forces(model: &Model, x: &Pose) -> Vector4<f64> {
    let opts = StaticsOptions {
        payload: false,
        friction: false,
        ..StaticsOptions::default()
    };
    model
        .evaluate(x, &Pose::zeros(), &ExternalLoad::none(), &opts)
        .unwrap()
        .forces
        .unwrap()
}

#[test]
fn gravity_forces_of_both_robots_equal_the_virtual_work_of_the_body_weights() {
    let cases = [
        (Robot::upv_3ups_rpu(), "cf1", Pose::new(0.0, 0.70, 0.0, 0.0)),
        (
            Robot::upv_3ups_rpu(),
            "cf3",
            Pose::new(0.03, 0.72, 0.12, -0.1),
        ),
        (
            Robot::upv_5p(),
            "cf1",
            Pose::new(-0.172553, 0.821345, 0.0022772, 0.0),
        ),
        (Robot::upv_5p(), "cf4", Pose::new(0.02, 0.85, -0.15, 0.2)),
        (Robot::upv_5p(), "cf8", Pose::new(-0.05, 0.90, 0.2, -0.1)),
    ];
    for (robot, layout, x) in cases {
        let g = robot.layout(layout).unwrap();
        let model = Model::new(robot.clone(), g).unwrap();
        let lib = gravity_forces(&model, &x);
        let mine = virtual_work_forces(&robot, &g, &x);
        for i in 0..4 {
            assert!(
                (lib[i] - mine[i]).abs() < 2e-4 * (1.0 + mine[i].abs()),
                "{} {layout}: limb {}: {} against {}",
                robot.name,
                i + 1,
                lib[i],
                mine[i]
            );
        }
    }
    // The paper's CF1 check value is unchanged by the inertia data.
    let cf1 = Model::preset("cf1").unwrap();
    let f = gravity_forces(&cf1, &Pose::new(0.0, 0.70, 0.0, 0.0));
    for (v, want) in f.iter().zip([21.82, 33.91, -49.35, 139.18]) {
        assert!((v - want).abs() < 0.01, "{f:?}");
    }
}

#[test]
fn the_5p_inverse_kinematics_reproduces_the_labs_length_files() {
    let robot = Robot::upv_5p();
    let model = Model::new(robot.clone(), robot.layout("cf1").unwrap()).unwrap();
    for (folder, tol) in [("mus12", 1e-7), ("ramp", 5e-5)] {
        let Some(cart) = lab_file(&format!("bio/{folder}/TrayCart.txt")) else {
            return;
        };
        let patas = lab_file(&format!("bio/{folder}/TrayPatas.txt")).unwrap();
        let poses = lab::read_rows(&cart).unwrap();
        let lengths = lab::read_rows(&patas).unwrap();
        assert_eq!(poses.len(), lengths.len());
        let mut worst: f64 = 0.0;
        for (p, q) in poses.iter().zip(&lengths) {
            let k = model.checked_kinematics(&Pose::from(*p)).unwrap();
            for (i, qi) in q.iter().enumerate() {
                worst = worst.max((k.lengths[i] - qi).abs());
            }
        }
        assert!(worst <= tol, "{folder}: {worst:e} m");
        // The triplet reader reports the same figure.
        let dir = cart.parent().unwrap();
        let (t, report) = read_triplet(dir, None, Some(&model)).unwrap();
        assert_eq!(report.rows, poses.len());
        assert_eq!(report.max_length_mismatch_m, Some(worst));
        assert!(t.force().is_some());
        // On another layout of the 5p the exercise runs, and says the layout it was made on.
        let cf4 = Model::new(robot.clone(), robot.layout("cf4").unwrap())
            .unwrap()
            .with_label("cf4");
        let (_, on4) = read_triplet(dir, None, Some(&cf4)).unwrap();
        assert_eq!(on4.made_for.as_deref(), Some("cf1"));
        let (_, by_robot) = read_triplet(dir, Some(&robot), None).unwrap();
        assert_eq!(by_robot.made_for.as_deref(), Some("cf1"));
        // On the 3UPS-RPU it is refused, naming the row and limb.
        let other = Model::preset("cf1").unwrap().with_label("cf1");
        let e = read_triplet(dir, None, Some(&other))
            .unwrap_err()
            .to_string();
        assert!(
            e.contains("TrayPatas.txt:") && e.contains("no hole configuration of upv-3ups-rpu"),
            "{e}"
        );
    }
}

#[test]
fn a_force_file_row_gives_the_forces_of_its_wrench_in_platform_axes() {
    let Some(dir) = lab_file("bio/ramp") else {
        return;
    };
    let robot = Robot::upv_5p();
    let model = Model::new(robot.clone(), robot.layout("cf1").unwrap()).unwrap();
    let (traj, _) = read_triplet(&dir, None, Some(&model)).unwrap();
    let rows = lab::read_rows(&dir.join("TrayFuerza.txt")).unwrap();
    let opts = StaticsOptions::default();
    let Trajectory::Recorded(rec) = &traj else {
        panic!("a recording");
    };
    let mut with_moment = 0;
    for (k, t) in rec.times().iter().enumerate().step_by(37) {
        let s = traj.state(*t).unwrap();
        let [fx, fz, my, mz] = rows[k];
        assert_eq!(s.wrench, Some([fx, 0.0, fz, 0.0, my, mz]));
        // The same wrench given as `pkm pose --force --torque` takes it: platform axes, at the
        // origin.
        let rt = rot(&s.pose).transpose();
        let f = rt * Vector3::new(fx, 0.0, fz);
        let m = rt * Vector3::new(0.0, my, mz);
        let load = ExternalLoad {
            force_n: f.into(),
            torque_n_m: m.into(),
            point_m: [0.0; 3],
        };
        let a = model
            .evaluate_state(&s, &ExternalLoad::paper(), &opts)
            .unwrap();
        let b = model.evaluate(&s.pose, &s.velocity, &load, &opts).unwrap();
        let (fa, fb) = (a.forces.unwrap(), b.forces.unwrap());
        assert!((fa - fb).amax() < 1e-9 * (1.0 + fb.amax()), "{fa} {fb}");
        if my.abs() > 0.1 || mz.abs() > 0.1 {
            with_moment += 1;
        }
    }
    assert!(with_moment > 10, "the rows compared carry moments");
}

#[test]
fn force_files_on_analytic_exercises_cover_them_and_interpolate_between_rows() {
    let tr1 = pkm_core::trajectory::builtin("tr1").unwrap();
    let n = (tr1.duration() / 0.01).round() as usize + 1;
    let mut rows: Vec<[f64; 6]> = (0..n)
        .map(|k| [k as f64, 0.0, -1.0, 0.0, 0.5, 0.0])
        .collect();
    let series = ForceSeries {
        source: "ramp.txt".into(),
        dt_s: 0.01,
        rows: rows.clone(),
    };
    let t = tr1.clone().with_force(series).unwrap();
    let w = t.state(1.234).unwrap().wrench.unwrap();
    assert!((w[0] - 123.4).abs() < 1e-9, "{w:?}");
    // Breakpoints include every row, so enclosures never straddle two rows.
    assert!(t.breakpoints().len() >= n);
    rows.truncate(n / 2);
    let short = ForceSeries {
        source: "short.txt".into(),
        dt_s: 0.01,
        rows,
    };
    let e = tr1.with_force(short).unwrap_err().to_string();
    assert!(e.contains("short.txt") && e.contains("lasts"), "{e}");
}

#[test]
fn the_labs_configuration_imports_as_the_presets() {
    let Some(file) = lab_file("config_params.yaml") else {
        return;
    };
    for (key, preset) in [
        ("robot_3ups_rpu", Robot::upv_3ups_rpu()),
        ("robot_5p", Robot::upv_5p()),
    ] {
        let r = import_lab_config_file(&file, key).unwrap();
        let close = |a: f64, b: f64, tol: f64, what: &str| {
            assert!((a - b).abs() <= tol, "{key} {what}: {a} against {b}");
        };
        for i in 0..4 {
            close(
                r.strokes.min_length_m[i],
                preset.strokes.min_length_m[i],
                1e-12,
                "l_min",
            );
            close(
                r.strokes.stroke_m[i],
                preset.strokes.stroke_m[i],
                1e-12,
                "stroke",
            );
        }
        assert_eq!(r.mass, preset.mass, "{key}: bodies");
        assert_eq!(r.layouts.names(), preset.layouts.names(), "{key}");
        for (name, v) in &preset.layouts.hole_configs_deg {
            let got = r.layouts.hole_configs_deg[name];
            for (a, b) in got.iter().zip(v) {
                // The lab's file holds radians to 5 or 6 decimals (CF8's β2 = 0.61086 rad
                // reads 34.9997°).
                close(*a, *b, 5e-4, name);
            }
        }
        assert_eq!(r.actuators, preset.actuators);
        assert_eq!(r.near_singular, preset.near_singular);
        assert_eq!(r.strokes.provisional, preset.strokes.provisional);
    }
    let e = import_lab_config_file(&file, "robot_9p")
        .unwrap_err()
        .to_string();
    assert!(e.contains("robot_5p"), "{e}");
}

#[test]
fn bad_bodies_are_refused_naming_the_field() {
    let mut r = Robot::upv_5p();
    r.mass.platform.mass_kg = 0.0;
    let e = r.validate().unwrap_err().to_string();
    assert!(e.contains("mass.platform.mass_kg"), "{e}");
    let mut r = Robot::upv_5p();
    // Ixx = Iyy = 0.01 with Ixy = 0.05: an eigenvalue of −0.04 kg·m².
    r.mass.ups_rod.inertia_kg_m2 = Some([0.01, 0.05, 0.0, 0.01, 0.0, 0.01]);
    let e = r.validate().unwrap_err().to_string();
    assert!(
        e.contains("mass.ups_rod.inertia_kg_m2") && e.contains("semi-definite"),
        "{e}"
    );
    let mut r = Robot::upv_3ups_rpu();
    r.mass.rpu_rod_inertia_kg_m2 = Some([0.01, 0.0, 0.0, 0.01, 0.0, 0.05]);
    let e = r.validate().unwrap_err().to_string();
    assert!(
        e.contains("mass.rpu_rod_inertia_kg_m2") && e.contains("principal"),
        "{e}"
    );
    let mut r = Robot::upv_5p();
    r.actuators.as_mut().unwrap().capacity_n[2] = -1.0;
    assert!(r
        .validate()
        .unwrap_err()
        .to_string()
        .contains("capacity_N[2]"));
    // Both presets' own data pass, and round-trip through TOML.
    for r in [Robot::upv_3ups_rpu(), Robot::upv_5p()] {
        let back = Robot::from_toml_str(&r.to_toml_string(), "r.toml").unwrap();
        assert_eq!(back, r);
    }
}

#[test]
fn the_lab_profile_holds_the_actuators_to_their_capacity() {
    let r = Robot::upv_3ups_rpu();
    let lab = Limits::profile(&r, Profile::Lab);
    let cap = lab.capacity_n.unwrap();
    assert!((cap[0] - 28.4628 * 5.0).abs() < 1e-12 && (cap[3] - 246.6779 * 5.0).abs() < 1e-12);
    assert!((cap[0] - 142.3).abs() < 0.05 && (cap[3] - 1233.4).abs() < 0.05);
    assert_eq!(lab.force_cap(0), Some(cap[0]));
    assert!(Limits::profile(&r, Profile::Paper).capacity_n.is_none());
    // A force cap below the capacity wins; above it, the capacity does.
    let mut m = lab.clone();
    m.margins.max_force_n = Some(100.0);
    assert_eq!((m.force_cap(0), m.force_cap(3)), (Some(100.0), Some(100.0)));
    m.margins.max_force_n = Some(500.0);
    assert_eq!(
        (m.force_cap(0), m.force_cap(3)),
        (Some(cap[0]), Some(500.0))
    );
    assert!(lab
        .constraints()
        .contains(&pkm_core::feasibility::Constraint::Force(4)));
    // The 5p keeps the det test of the lab's criterion, not its OTS floor (see the preset).
    let five = Limits::profile(&Robot::upv_5p(), Profile::Lab);
    assert_eq!((five.min_ots_deg, five.min_abs_det), (0.0, 0.015));
}
