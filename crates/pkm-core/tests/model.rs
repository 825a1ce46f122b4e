//! Model core checks: eq. (1) verbatim, Jacobians against finite differences, virtual power,
//! the lab's check values, forward kinematics.

use nalgebra::{Vector3, Vector4};
use pkm_core::forward::{fk, FkOptions};
use pkm_core::kinematics::{jacobian_rate, lengths, Pose, PoseKinematics};
use pkm_core::model::Model;
use pkm_core::robot::{Design7, Geometry, Robot};
use pkm_core::singularity::ots_index;
use pkm_core::statics::{actuator_forces, potential_energy, ExternalLoad, StaticsOptions};
use proptest::prelude::*;

/// The paper's eq. (1), typed verbatim (the line breaks of the typeset equation put the last
/// term of q23 and q33 under the square root, where it belongs).
fn paper_eq1(d: &Design7, x: &Pose) -> [f64; 4] {
    let (r, rm, ds) = (d.base_radius, d.platform_radius, d.strut_offset);
    let (xm, zm) = (x[0], x[1]);
    let (c_t, s_t) = (x[2].cos(), x[2].sin());
    let (c_p, s_p) = (x[3].cos(), x[3].sin());
    let (c_fd, s_fd) = (d.beta_fd.cos(), d.beta_fd.sin());
    let (c_fi, s_fi) = (d.beta_fi.cos(), d.beta_fi.sin());
    let (c_md, s_md) = (d.beta_md.cos(), d.beta_md.sin());
    let (c_mi, s_mi) = (d.beta_mi.cos(), d.beta_mi.sin());
    let q13 = (r * r
        + (2.0 * xm - 2.0 * c_t * c_p * rm) * r
        + rm * rm
        + (2.0 * zm * c_p * s_t - 2.0 * c_t * c_p * xm) * rm
        + xm * xm
        + zm * zm)
        .sqrt();
    let q23 = (r * r
        + rm * rm
        + xm * xm
        + zm * zm
        + 2.0
            * rm
            * (r * (c_fd * c_t * s_md * s_p
                - c_fd * c_md * c_p * c_t
                - c_md * s_fd * s_p
                - c_p * s_fd * s_md)
                + c_t * c_p * c_md * xm
                - c_md * c_p * s_t * zm
                - c_t * s_md * s_p * xm
                + s_t * s_p * s_md * zm)
        - 2.0 * r * xm * c_fd)
        .sqrt();
    let q33 = (r * r
        + rm * rm
        + xm * xm
        + zm * zm
        + 2.0
            * rm
            * (r * (-c_fi * c_t * s_mi * s_p - c_fi * c_mi * c_p * c_t + c_mi * s_fi * s_p
                - c_p * s_fi * s_mi)
                + c_t * c_p * c_mi * xm
                - c_mi * c_p * s_t * zm
                + c_t * s_mi * s_p * xm
                - s_t * s_p * s_mi * zm)
        - 2.0 * r * xm * c_fi)
        .sqrt();
    let q42 = (ds * ds - 2.0 * ds * xm + xm * xm + zm * zm).sqrt();
    [q13, q23, q33, q42]
}

fn design_strategy() -> impl Strategy<Value = Design7> {
    (
        0.20..0.50f64,
        0.15..0.30f64,
        -0.15..0.15f64,
        0.1..std::f64::consts::PI,
        0.1..std::f64::consts::PI,
        0.1..std::f64::consts::PI,
        0.1..std::f64::consts::PI,
    )
        .prop_map(|(a, b, c, d, e, f, g)| Design7::from_array([a, b, c, d, e, f, g]))
}

fn pose_strategy() -> impl Strategy<Value = Pose> {
    (-0.2..0.2f64, 0.55..0.85f64, -0.5..0.5f64, -0.5..0.5f64)
        .prop_map(|(a, b, c, d)| Pose::new(a, b, c, d))
}

fn general_geometry_strategy() -> impl Strategy<Value = Geometry> {
    proptest::array::uniform11(0.0..1.0f64).prop_map(|u| {
        Geometry::from_array([
            0.2 + 0.3 * u[0],
            0.2 + 0.3 * u[1],
            0.2 + 0.3 * u[2],
            -0.15 + 0.3 * u[3],
            0.1 + 3.0 * u[4],
            0.1 + 3.0 * u[5],
            0.15 + 0.15 * u[6],
            0.15 + 0.15 * u[7],
            0.15 + 0.15 * u[8],
            0.1 + 3.0 * u[9],
            0.1 + 3.0 * u[10],
        ])
    })
}

proptest! {
    #![proptest_config(ProptestConfig::with_cases(400))]

    #[test]
    fn ik_equals_paper_eq1(d in design_strategy(), x in pose_strategy()) {
        let q = lengths(&d.geometry(), &x);
        let p = paper_eq1(&d, &x);
        for i in 0..4 {
            prop_assert!((q[i] - p[i]).abs() < 1e-12, "limb {}: {} vs eq.(1) {}", i + 1, q[i], p[i]);
        }
    }

    #[test]
    fn jacobian_matches_central_differences(g in general_geometry_strategy(), x in pose_strategy()) {
        let k = PoseKinematics::new(&g, &x);
        let h = 1e-6;
        for c in 0..4 {
            let mut xp = x; xp[c] += h;
            let mut xm = x; xm[c] -= h;
            let col = (lengths(&g, &xp) - lengths(&g, &xm)) / (2.0 * h);
            for r in 0..4 {
                prop_assert!((k.jacobian[(r, c)] - col[r]).abs() < 1e-8,
                    "Φx[{r},{c}] = {} vs FD {}", k.jacobian[(r, c)], col[r]);
            }
        }
    }

    #[test]
    fn jacobian_rate_matches_differences(g in general_geometry_strategy(), x in pose_strategy(),
                                         v in proptest::array::uniform4(-0.5..0.5f64)) {
        let v = Pose::from(v);
        let h = 1e-6;
        let jp = PoseKinematics::new(&g, &(x + v * h)).jacobian;
        let jm = PoseKinematics::new(&g, &(x - v * h)).jacobian;
        let fd = (jp - jm) / (2.0 * h);
        let exact = jacobian_rate(&g, &x, &v);
        prop_assert!((exact - fd).amax() < 1e-7, "Φ̇x {exact} vs FD {fd}");
    }

    #[test]
    fn virtual_power_balances(g in general_geometry_strategy(), x in pose_strategy(),
                              v in proptest::array::uniform4(-0.3..0.3f64),
                              f in proptest::array::uniform3(-60.0..60.0f64),
                              t in proptest::array::uniform3(-5.0..5.0f64),
                              d in proptest::array::uniform3(-0.1..0.1f64),
                              payload in any::<bool>(),
                              tilt in proptest::array::uniform2(-3.0..3.0f64)) {
        // Gravity tilted off the vertical exercises every branch of the limb-frame gradients.
        let mut robot = Robot::upv_3ups_rpu();
        robot.gravity_m_s2 = [tilt[0], tilt[1], -9.81];
        let v = Pose::from(v);
        let opts = StaticsOptions { payload, friction: false, ..StaticsOptions::default() };
        let load = ExternalLoad { force_n: f, torque_n_m: t, point_m: d };
        let k = PoseKinematics::new(&g, &x);
        prop_assume!(k.jacobian.determinant().abs() > 1e-3);
        let forces = actuator_forces(&robot, &k, &v, &load, &opts).unwrap();
        let actuator_power = forces.dot(&(k.jacobian * v));
        // dV/dt by central differences along the motion.
        let h = 1e-6;
        let vp = potential_energy(&robot, &PoseKinematics::new(&g, &(x + v * h)), &opts);
        let vm = potential_energy(&robot, &PoseKinematics::new(&g, &(x - v * h)), &opts);
        let dv_dt = (vp - vm) / (2.0 * h);
        // External power: F·v_D + T·ω in the world frame.
        let ext = |s: f64| {
            let ks = PoseKinematics::new(&g, &(x + v * s));
            Vector3::new(ks.pose[0], 0.0, ks.pose[1]) + ks.rotation * Vector3::from(load.point_m)
        };
        let v_d = (ext(h) - ext(-h)) / (2.0 * h);
        let omega = k.angular_jacobian() * v;
        let external_power = (k.rotation * Vector3::from(load.force_n)).dot(&v_d) + (k.rotation * Vector3::from(load.torque_n_m)).dot(&omega);
        let expect = dv_dt - external_power;
        prop_assert!((actuator_power - expect).abs() < 1e-6 * (1.0 + expect.abs()),
            "Σ f q̇ = {actuator_power}, dV/dt − P_ext = {expect}");
    }

    /// Near a Type-II singularity (a sign change of det Φx along xm, bisected to the last bit)
    /// the forces are either undefined (`None`) or a genuine solution of Φxᵀ·f = ∇ₓV − Q_ext,
    /// however large: never garbage.
    #[test]
    fn forces_near_a_singularity_are_undefined_or_solve_the_statics(
        g in general_geometry_strategy(), x in pose_strategy(), k in 0usize..12
    ) {
        let m = Model::new(Robot::upv_3ups_rpu(), g).unwrap();
        let det_at = |xm: f64| {
            let p = Pose::new(xm, x[1], x[2], x[3]);
            PoseKinematics::new(&g, &p).jacobian.determinant()
        };
        let grid: Vec<f64> = (0..=80).map(|i| -0.2 + 0.4 * i as f64 / 80.0).collect();
        let Some(w) = grid.windows(2).find(|w| det_at(w[0]).signum() != det_at(w[1]).signum()) else {
            return Ok(());
        };
        let (mut a, mut b) = (w[0], w[1]);
        for _ in 0..200 {
            let c = 0.5 * (a + b);
            if c <= a || c >= b { break; }
            if det_at(c).signum() == det_at(a).signum() { a = c } else { b = c }
        }
        // At the crossing and 10^-k m away from it.
        let xm = a + (b - a) * 0.5 + 10f64.powi(-(k as i32)) * if k % 2 == 0 { 1.0 } else { -1.0 };
        let pose = Pose::new(xm, x[1], x[2], x[3]);
        let opts = StaticsOptions { payload: false, friction: false, ..StaticsOptions::default() };
        let load = ExternalLoad::paper();
        let Ok(e) = m.evaluate(&pose, &Pose::zeros(), &load, &opts) else { return Ok(()); };
        if let Some(f) = e.forces {
            prop_assert!(f.iter().all(|v| v.is_finite()));
            let kin = PoseKinematics::new(&g, &pose);
            let demand = pkm_core::statics::generalized_forces(m.robot(), &kin, &pkm_core::statics::PoseMotion::steady(Vector4::zeros()), &load, None, &opts)
                .actuation_demand();
            let residual = (kin.jacobian.transpose() * f - demand).amax();
            let scale = kin.jacobian.amax() * f.amax() + demand.amax();
            prop_assert!(residual <= 1e-6 * scale,
                "det {:e}: residual {residual:e} against {scale:e}", e.det);
        }
    }
}

#[test]
fn cf1_check_values() {
    let robot = Robot::upv_3ups_rpu();
    let g = Geometry::preset("cf1").unwrap();
    let x = Pose::new(0.0, 0.70, 0.0, 0.0);
    let k = PoseKinematics::new(&g, &x);
    let opts = StaticsOptions::default();
    let f = actuator_forces(&robot, &k, &Vector4::zeros(), &ExternalLoad::none(), &opts).unwrap();
    let expect = [21.82, 33.91, -49.35, 139.18];
    for i in 0..4 {
        assert!(
            (f[i] - expect[i]).abs() < 0.01,
            "limb {}: {} vs {}",
            i + 1,
            f[i],
            expect[i]
        );
    }
    let det = k.jacobian.determinant();
    assert!((det - 0.0273146).abs() < 1e-6, "det {det}");
    let ots = ots_index(&k.jacobian);
    assert!((ots.min_deg - 3.53).abs() < 0.01, "OTS {}", ots.min_deg);
}

#[test]
fn cf0_is_singular_at_the_home_pose() {
    let g = Geometry::preset("cf0").unwrap();
    let k = PoseKinematics::new(&g, &Pose::new(0.0, 0.70, 0.0, 0.0));
    let det = k.jacobian.determinant();
    assert!(det.abs() < 1e-9, "det {det}");
    assert!(ots_index(&k.jacobian).min_deg < 0.01);
}

#[test]
fn fk_inverts_ik() {
    let opts = FkOptions::default();
    for name in ["cf1", "cf3", "cf5", "cf8"] {
        let g = Geometry::preset(name).unwrap();
        let m = Model::preset(name).unwrap();
        for x in [
            Pose::new(0.05, 0.72, 0.1, -0.05),
            Pose::new(-0.08, 0.66, -0.15, 0.2),
            Pose::new(0.12, 0.80, 0.25, 0.1),
        ] {
            let q = lengths(&g, &x);
            let guess = x + Pose::new(0.02, -0.02, 0.05, -0.05);
            let s = fk::solve(&m, &q, &guess, &opts).unwrap();
            assert!((s.pose - x).amax() < 1e-9, "{name}: {} vs {}", s.pose, x);
            assert!(s.residual_m <= 1e-12 && s.iterations < 20);
        }
    }
}

#[test]
fn fk_far_guess_lands_in_another_assembly_mode() {
    // From a guess on the other side of the singular surface, Newton converges to a second
    // solution of the same lengths: det Φx has the other sign.
    let g = Geometry::preset("cf1").unwrap();
    let m = Model::preset("cf1").unwrap();
    let x = Pose::new(0.0, 0.70, 0.0, 0.0);
    let q = lengths(&g, &x);
    let det_ref = PoseKinematics::new(&g, &x).jacobian.determinant();
    let opts = FkOptions::default();
    let mut found_other = false;
    for guess in [
        Pose::new(0.0, 0.70, 0.6, 0.0),
        Pose::new(0.0, 0.70, -0.6, 0.0),
        Pose::new(0.0, 0.70, 0.0, 1.2),
        Pose::new(0.0, 0.70, 0.0, -1.2),
        Pose::new(0.2, 0.6, 0.5, 0.8),
    ] {
        if let Ok(s) = fk::solve(&m, &q, &guess, &opts) {
            assert!((lengths(&g, &s.pose) - q).amax() < 1e-11);
            if s.det.signum() != det_ref.signum() {
                assert!((s.pose - x).amax() > 1e-3);
                found_other = true;
            }
        }
    }
    assert!(found_other, "no far guess reached another assembly mode");
    // The working mode, reached from a level start, is the reference pose itself.
    let (w, _) = fk::solve_working_mode(&m, &q, &opts).unwrap();
    assert!((w.pose - x).amax() < 1e-9);
    let far = fk::solve(&m, &q, &Pose::new(0.0, 0.70, -0.6, 0.0), &opts).unwrap();
    assert!((far.pose - x).amax() > 0.05 && far.det < 0.0);
    assert!(!fk::same_assembly_mode(&m, &x, &far.pose, 200));
}

#[test]
fn fk_rejects_unreachable_lengths() {
    let g = Model::preset("cf1").unwrap();
    let opts = FkOptions::default();
    let guess = Pose::new(0.0, 0.7, 0.0, 0.0);
    // Limb 4 hinges in the XZ plane at (0.15, 0, 0); limb 1 can't be 5 m while limb 4 is 0.7 m.
    let e = fk::solve(&g, &Vector4::new(5.0, 0.7, 0.7, 0.7), &guess, &opts).unwrap_err();
    assert!(e.to_string().contains("did not converge"), "{e}");
    let e = fk::solve(&g, &Vector4::new(0.7, -0.7, 0.7, 0.7), &guess, &opts).unwrap_err();
    assert!(e.to_string().contains("q2"), "{e}");
}

#[test]
fn continuation_reports_the_mode_change_through_a_singularity() {
    // CF0 along Tr1's line crosses det Φx = 0 at xm = 0: lengths from the IK of that line fed
    // to FK with continuation flag the crossing.
    let g = Geometry::preset("cf0").unwrap();
    let poses: Vec<Pose> = (0..=200)
        .map(|k| Pose::new(-0.048 + 0.2 * k as f64 / 200.0, 0.72, 0.0, 0.0))
        .collect();
    let qs: Vec<Vector4<f64>> = poses.iter().map(|x| lengths(&g, x)).collect();
    let m = Model::preset("cf0").unwrap();
    let steps = fk::continuation(
        &m,
        &qs,
        fk::Start::Guess(poses[0]),
        fk::Predictor::Linear,
        &FkOptions::default(),
    )
    .into_result()
    .unwrap();
    let changes: Vec<usize> = steps
        .iter()
        .enumerate()
        .filter(|(_, s)| s.mode_change)
        .map(|(i, _)| i)
        .collect();
    assert!(!changes.is_empty(), "no assembly-mode change reported");
    let t = changes[0];
    assert!(
        (poses[t][0]).abs() < 0.01,
        "first change at xm = {}",
        poses[t][0]
    );
}
