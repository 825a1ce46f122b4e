//! Quasi-static actuator forces by virtual power (the paper's section 3).
//!
//! With V(x) the potential energy of the nine moving bodies (plus the optional boot), Q_ext the
//! generalized external force on the platform and f the actuator forces,
//! `Φxᵀ·f = ∇ₓV − Q_ext`; then friction is added along each actuator's velocity (eq. 9):
//! `f_i += sign(q̇_i)·(μc_i + μv_i·|q̇_i|)`, with sign(0) = 0. This is the paper's
//! coordinate-partitioning form (eq. 15) written in the platform coordinates.
//!
//! The generalized forces are kept as separate terms ([`GeneralizedForces`]); under full
//! dynamics ([`Dynamics::Full`]) the bodies' inertia Q_in joins them:
//! `Φxᵀ·f = ∇ₓV − Q_ext + Q_in` (see [`crate::dynamics`]).

use crate::dynamics::inertial_forces;
pub use crate::dynamics::Dynamics;
use crate::error::{Error, Result};
use crate::kinematics::{LimbKinematics, PoseKinematics};
use crate::linalg::{det_adjugate4, mat3_vec, mat4_tr_vec, mat4_vec};
use crate::robot::{Body, Robot};
use crate::scalar::Scalar;
use nalgebra::{Matrix4, Vector3, Vector4};
use serde::{Deserialize, Serialize};

fn cast<T: Scalar>(x: f64) -> T {
    T::from_f64(x)
}

fn vec3<T: Scalar>(v: [f64; 3]) -> Vector3<T> {
    Vector3::new(cast(v[0]), cast(v[1]), cast(v[2]))
}

/// An external wrench on the platform, given in the platform frame.
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize, schemars::JsonSchema)]
pub struct ExternalLoad {
    /// Force (N), platform frame.
    #[serde(rename = "force_N")]
    pub force_n: [f64; 3],
    /// Torque (N·m), platform frame.
    #[serde(rename = "torque_N_m")]
    pub torque_n_m: [f64; 3],
    /// Point of application of the force, platform frame (m).
    pub point_m: [f64; 3],
}

impl ExternalLoad {
    /// No load.
    pub fn none() -> Self {
        ExternalLoad {
            force_n: [0.0; 3],
            torque_n_m: [0.0; 3],
            point_m: [0.0; 3],
        }
    }

    /// Check the wrench's domain: finite, |F| and |T| components at most 1e6 N (N·m), the
    /// point within 10 m of the platform origin; the message names the part.
    pub fn validate(&self) -> Result<()> {
        for (what, v, hi, unit) in [
            ("force", self.force_n, 1e6, "N"),
            ("torque", self.torque_n_m, 1e6, "N·m"),
            ("force point", self.point_m, 10.0, "m"),
        ] {
            if let Some(x) = v.iter().find(|x| !(x.is_finite() && x.abs() <= hi)) {
                return Err(Error::input(format!(
                    "{what}: component {x} {unit} is not plausible (finite, at most {hi:e} {unit})"
                )));
            }
        }
        Ok(())
    }

    /// The load for a person: `load F = (45, 0, -45) N in the platform frame`, with the torque
    /// and point when given.
    pub fn describe(&self) -> String {
        let f = self.force_n;
        let mut s = format!(
            "load F = ({}, {}, {}) N in the platform frame",
            f[0], f[1], f[2]
        );
        if self.torque_n_m != [0.0; 3] {
            let t = self.torque_n_m;
            s.push_str(&format!(", torque ({}, {}, {}) N·m", t[0], t[1], t[2]));
        }
        if self.point_m != [0.0; 3] {
            let p = self.point_m;
            s.push_str(&format!(" at ({}, {}, {}) m", p[0], p[1], p[2]));
        }
        s
    }

    /// The paper's patient load: F = (45, 0, −45) N in the platform frame at its origin.
    pub fn paper() -> Self {
        ExternalLoad {
            force_n: [45.0, 0.0, -45.0],
            ..ExternalLoad::none()
        }
    }
}

/// What the force model includes.
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize, schemars::JsonSchema)]
pub struct StaticsOptions {
    /// Add the patient boot's weight to the platform.
    pub payload: bool,
    /// Add actuator friction along q̇.
    pub friction: bool,
    /// Leave inertia out (the paper's quasi-static model, default) or add every body's
    /// (full inverse dynamics, see [`crate::dynamics`]).
    #[serde(default)]
    pub dynamics: Dynamics,
}

impl Default for StaticsOptions {
    fn default() -> Self {
        StaticsOptions {
            payload: false,
            friction: true,
            dynamics: Dynamics::QuasiStatic,
        }
    }
}

/// The generalized forces in the platform coordinates (xm, zm, θ, ψ): N, N, N·m, N·m.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct GeneralizedForces<T> {
    /// ∇ₓV, the gradient of the potential energy.
    pub gravity: Vector4<T>,
    /// Q_ext = (∂D/∂x)ᵀ·F + (∂ω/∂ẋ)ᵀ·T, world-frame F and T.
    pub external: Vector4<T>,
    /// Q_in, the bodies' inertia (zero under the quasi-static model).
    pub inertial: Vector4<T>,
}

impl<T: Scalar> GeneralizedForces<T> {
    /// The right-hand side of Φxᵀ·f = ∇ₓV − Q_ext + Q_in.
    pub fn actuation_demand(&self) -> Vector4<T> {
        self.gravity - self.external + self.inertial
    }
}

/// Frame axes (x, y) of a limb body as functions of the unit limb axis u (z = u), and the
/// gravity projections `(∂ex/∂u)ᵀ·g`, `(∂ey/∂u)ᵀ·g`, from which ∂(body point)/∂x follows.
struct LimbFrame<T> {
    ex: Vector3<T>,
    ey: Vector3<T>,
    dex_g: Vector3<T>,
    dey_g: Vector3<T>,
}

/// UPS limb: x = (cos q1 cos q2, sin q2, sin q1 cos q2), y = (−sin q1, 0, cos q1) with
/// u = (cos q1 sin q2, −cos q2, sin q1 sin q2), so s = sin q2 = √(ux² + uz²). The gradients of
/// the frame components in u (as written, extended off the sphere) are summed against the
/// non-zero components of g only: gravity is usually vertical.
#[inline(always)]
fn ups_frame<T: Scalar>(u: &Vector3<T>, g: &[f64; 3]) -> LimbFrame<T> {
    let (ux, uy, uz) = (u.x, u.y, u.z);
    let s = (ux * ux + uz * uz).sqrt();
    // Divisions are dear with dual numbers: take the two reciprocals once.
    let is = T::one() / s;
    let is3 = is * is * is;
    let z = T::zero();
    let (xs, zs) = (ux * is, uz * is);
    let mut dex_g = Vector3::zeros();
    let mut dey_g = Vector3::zeros();
    if g[0] != 0.0 {
        dex_g += scaled(
            &Vector3::new(-uy * uz * uz * is3, -xs, uy * ux * uz * is3),
            g[0],
        );
        dey_g += scaled(&Vector3::new(uz * ux * is3, z, -ux * ux * is3), g[0]);
    }
    if g[1] != 0.0 {
        dex_g += scaled(&Vector3::new(xs, z, zs), g[1]);
    }
    if g[2] != 0.0 {
        dex_g += scaled(
            &Vector3::new(uy * uz * ux * is3, -zs, -uy * ux * ux * is3),
            g[2],
        );
        dey_g += scaled(&Vector3::new(uz * uz * is3, z, -ux * uz * is3), g[2]);
    }
    LimbFrame {
        ex: Vector3::new(-uy * xs, s, -uy * zs),
        ey: Vector3::new(-zs, z, xs),
        dex_g,
        dey_g,
    }
}

/// RPU limb: u = (−sin q41, 0, cos q41), x = (cos q41, 0, sin q41) = (uz, 0, −ux), y = e_y.
#[inline]
fn rpu_frame<T: Scalar>(u: &Vector3<T>, g: &[f64; 3]) -> LimbFrame<T> {
    let z = T::zero();
    let o = T::one();
    LimbFrame {
        ex: Vector3::new(u.z, z, -u.x),
        ey: Vector3::new(z, o, z),
        // ∂ex/∂u = [[0,0,1],[0,0,0],[−1,0,0]], so (∂ex/∂u)ᵀ·g = (−g_z, 0, g_x).
        dex_g: Vector3::new(cast(-g[2]), z, cast(g[0])),
        dey_g: Vector3::zeros(),
    }
}

/// The bodies of limb i: (mass, com in the body frame, origin at the platform point?).
#[inline]
fn limb_bodies(robot: &Robot, limb: usize) -> [(f64, [f64; 3], bool); 2] {
    let m = &robot.mass;
    if limb < 3 {
        let c = m.ups_cylinders[limb];
        [
            (c.mass_kg, c.com_m, false),
            (m.ups_rod.mass_kg, m.ups_rod.com_m, true),
        ]
    } else {
        [
            (m.rpu_cylinder.mass_kg, m.rpu_cylinder.com_m, false),
            (m.rpu_rod_mass_kg, [0.0, 0.0, -m.rpu_rod_offset_m], true),
        ]
    }
}

/// `v·k` for a constant `k`.
#[inline(always)]
fn scaled<T: Scalar>(v: &Vector3<T>, k: f64) -> Vector3<T> {
    Vector3::new(v.x * k, v.y * k, v.z * k)
}

#[inline(always)]
fn frame_of<T: Scalar>(limb: usize, u: &Vector3<T>, g: &[f64; 3]) -> LimbFrame<T> {
    if limb < 3 {
        ups_frame(u, g)
    } else {
        rpu_frame(u, g)
    }
}

/// The bodies rigid with the platform: the platform, and the boot when carried.
fn platform_bodies(robot: &Robot, opts: &StaticsOptions) -> impl Iterator<Item = Body> {
    std::iter::once(robot.mass.platform).chain(opts.payload.then_some(robot.mass.boot))
}

/// Potential energy V = −Σ m·g·c of all bodies (J), for checks.
pub fn potential_energy<T: Scalar>(
    robot: &Robot,
    kin: &PoseKinematics<T>,
    opts: &StaticsOptions,
) -> T {
    let g: Vector3<T> = vec3(robot.gravity_m_s2);
    let mut v = T::zero();
    for limb in 0..4 {
        let u = kin.axes[limb];
        let f = frame_of(limb, &u, &robot.gravity_m_s2);
        for (mass, c, at_platform) in limb_bodies(robot, limb) {
            let origin = if at_platform {
                kin.platform_points[limb]
            } else {
                kin.base_anchors[limb]
            };
            let pos = origin + scaled(&f.ex, c[0]) + scaled(&f.ey, c[1]) + scaled(&u, c[2]);
            v -= g.dot(&pos) * mass;
        }
    }
    let origin = Vector3::new(kin.pose[0], T::zero(), kin.pose[1]);
    for b in platform_bodies(robot, opts) {
        let pos = origin + mat3_vec(&kin.rotation, &vec3::<T>(b.com_m));
        v -= cast::<T>(b.mass_kg) * g.dot(&pos);
    }
    v
}

/// ∇ₓV, analytic.
///
/// For a limb body with centre c = origin + F(u)·c_local, `gᵀ·∂c/∂x` splits into the origin's
/// term and `wᵀ·∂u/∂x` with `w = (∂(F·c_local)/∂u)ᵀ·g`; since ∂u/∂x = (I − u·uᵀ)·∂p/∂x / q, the
/// whole limb reduces to one fixed-frame vector applied at its platform anchor p.
#[inline]
pub fn potential_gradient<T: Scalar>(
    robot: &Robot,
    kin: &PoseKinematics<T>,
    opts: &StaticsOptions,
) -> Vector4<T> {
    // Written out so that the four limbs inline (see `PoseKinematics::from_anchors`).
    let limb = |i: usize| limb_gravity_force(robot, i, &kin.limb(i));
    let limbs: [Vector4<T>; 4] = [limb(0), limb(1), limb(2), limb(3)];
    sum_gravity(&limbs, &platform_gravity_forces(robot, kin, opts))
}

/// Limb `limb`'s (0-based) part of ∇ₓV: it depends on the limb's own anchors only.
#[inline(always)]
pub(crate) fn limb_gravity_force<T: Scalar>(
    robot: &Robot,
    limb: usize,
    kin: &LimbKinematics<T>,
) -> Vector4<T> {
    let g = robot.gravity_m_s2;
    let u = kin.axis;
    let f = frame_of(limb, &u, &g);
    // Σ over the limb's bodies of m·(∂c/∂u)ᵀ·g, and m·g for bodies riding on the anchor. The
    // bodies' masses and centres are constants: they scale the frame's terms as plain numbers
    // (a product of two dual numbers costs a whole gradient).
    let (mut kx, mut ky, mut kz, mut at_anchor) = (0.0, 0.0, 0.0, 0.0);
    for (mass, c, at_platform) in limb_bodies(robot, limb) {
        kx += mass * c[0];
        ky += mass * c[1];
        kz += mass * c[2];
        if at_platform {
            at_anchor += mass;
        }
    }
    let w = scaled(&f.dex_g, kx) + scaled(&f.dey_g, ky) + vec3::<T>(g.map(|v| v * kz));
    let tangential = (w - u * u.dot(&w)) / kin.length;
    kin.anchor_force(&(tangential + vec3::<T>(g.map(|v| v * at_anchor))))
}

/// The platform's (and the boot's, when carried) part of ∇ₓV, which no anchor changes:
/// `(∂c/∂x)ᵀ·m·g` of each body rigid with the platform.
#[inline]
pub(crate) fn platform_gravity_forces<T: Scalar>(
    robot: &Robot,
    kin: &PoseKinematics<T>,
    opts: &StaticsOptions,
) -> [Option<Vector4<T>>; 2] {
    let g: Vector3<T> = vec3(robot.gravity_m_s2);
    let mut out = [None, None];
    for (slot, b) in out.iter_mut().zip(platform_bodies(robot, opts)) {
        *slot = Some(kin.point_force(&vec3(b.com_m), &(g * cast::<T>(b.mass_kg))));
    }
    out
}

/// ∇ₓV from its parts, summed in one fixed order (limbs 1-4, then the platform's bodies) so
/// that every caller gets the same bits.
#[inline]
pub(crate) fn sum_gravity<T: Scalar>(
    limbs: &[Vector4<T>; 4],
    platform: &[Option<Vector4<T>>; 2],
) -> Vector4<T> {
    let mut grad = Vector4::zeros();
    for l in limbs {
        grad -= l;
    }
    for p in platform.iter().flatten() {
        grad -= p;
    }
    grad
}

/// Q_ext of a platform-frame wrench.
#[inline]
pub(crate) fn external_generalized<T: Scalar>(
    kin: &PoseKinematics<T>,
    load: &ExternalLoad,
) -> Vector4<T> {
    let f_world = mat3_vec(&kin.rotation, &vec3::<T>(load.force_n));
    let t_world = mat3_vec(&kin.rotation, &vec3::<T>(load.torque_n_m));
    let n = kin.normal();
    kin.point_force(&vec3(load.point_m), &f_world)
        + Vector4::new(T::zero(), T::zero(), t_world.y, n.dot(&t_world))
}

/// Q_ext of the patient's wrench `[Fx, Fy, Fz, Mx, My, Mz]` (N, N·m) in fixed-frame axes about
/// the platform origin (a force file's row): the origin moves in XZ, so Q = (Fx, Fz, My, n·M);
/// Fy and Mx do no work.
#[inline]
pub fn wrench_generalized<T: Scalar>(kin: &PoseKinematics<T>, w: &[T; 6]) -> Vector4<T> {
    let n = kin.normal();
    Vector4::new(w[0], w[2], w[4], n.x * w[3] + n.y * w[4] + n.z * w[5])
}

/// Q_ext at an instant: the exercise's own wrench when it carries one (see
/// [`wrench_generalized`]), else the constant `load`.
#[inline]
pub(crate) fn external_at<T: Scalar>(
    kin: &PoseKinematics<T>,
    load: &ExternalLoad,
    wrench: Option<&[T; 6]>,
) -> Vector4<T> {
    match wrench {
        Some(w) => wrench_generalized(kin, w),
        None if load.force_n == [0.0; 3] && load.torque_n_m == [0.0; 3] => Vector4::zeros(),
        None => external_generalized(kin, load),
    }
}

/// The motion of a pose: its rate ẋ and acceleration ẍ ((m/s, rad/s) and (m/s², rad/s²)).
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct PoseMotion<T> {
    /// ẋ.
    pub rate: Vector4<T>,
    /// ẍ.
    pub acceleration: Vector4<T>,
}

impl<T: Scalar> PoseMotion<T> {
    /// Moving at `rate` with no acceleration.
    pub fn steady(rate: Vector4<T>) -> Self {
        PoseMotion {
            rate,
            acceleration: Vector4::zeros(),
        }
    }
}

/// All generalized-force terms at a pose moving with `motion`, under the constant `load` or,
/// when given, the exercise's wrench at that instant (which replaces it). The inertial term is
/// computed under full dynamics only.
#[inline]
pub fn generalized_forces<T: Scalar>(
    robot: &Robot,
    kin: &PoseKinematics<T>,
    motion: &PoseMotion<T>,
    load: &ExternalLoad,
    wrench: Option<&[T; 6]>,
    opts: &StaticsOptions,
) -> GeneralizedForces<T> {
    let external = external_at(kin, load, wrench);
    GeneralizedForces {
        gravity: potential_gradient(robot, kin, opts),
        external,
        inertial: match opts.dynamics {
            Dynamics::QuasiStatic => Vector4::zeros(),
            Dynamics::Full => {
                inertial_forces(robot, kin, &motion.rate, &motion.acceleration, opts.payload)
            }
        },
    }
}

/// Actuator forces (N) at a pose moving with ẋ = `pose_rate` (no acceleration); `None` where Φx
/// is singular.
pub fn actuator_forces<T: Scalar>(
    robot: &Robot,
    kin: &PoseKinematics<T>,
    pose_rate: &Vector4<T>,
    load: &ExternalLoad,
    opts: &StaticsOptions,
) -> Option<Vector4<T>> {
    forces_and_det(robot, kin, &PoseMotion::steady(*pose_rate), load, opts).1
}

/// det Φx and the actuator forces, from one adjugate of Φx.
pub fn forces_and_det<T: Scalar>(
    robot: &Robot,
    kin: &PoseKinematics<T>,
    motion: &PoseMotion<T>,
    load: &ExternalLoad,
    opts: &StaticsOptions,
) -> (T, Option<Vector4<T>>) {
    let (det, adj) = det_adjugate4(&kin.jacobian);
    let f = forces_with_adjugate(robot, kin, det, &adj, motion, load, None, opts);
    (det, f)
}

/// The forces from det Φx and adj(Φx) already computed: Φxᵀ·f = demand gives
/// f = adj(Φx)ᵀ·demand / det; then friction along q̇ in the form
/// `μc·sign(q̇) + μv·q̇` (sign(0) = 0), which an enclosure can evaluate without branching. The
/// exercise's `wrench`, when given, replaces `load` (see [`generalized_forces`]).
#[allow(clippy::too_many_arguments)]
pub(crate) fn forces_with_adjugate<T: Scalar>(
    robot: &Robot,
    kin: &PoseKinematics<T>,
    det: T,
    adjugate: &Matrix4<T>,
    motion: &PoseMotion<T>,
    load: &ExternalLoad,
    wrench: Option<&[T; 6]>,
    opts: &StaticsOptions,
) -> Option<Vector4<T>> {
    if det.value() == 0.0 || !det.is_finite() {
        return None;
    }
    let demand = generalized_forces(robot, kin, motion, load, wrench, opts).actuation_demand();
    forces_from_demand(
        robot,
        &kin.jacobian,
        det,
        adjugate,
        &demand,
        &motion.rate,
        opts,
    )
}

/// The forces from Φx, its det and adjugate and the demand ∇ₓV − Q_ext (see
/// [`forces_with_adjugate`]); `None` where det is zero or not finite.
pub(crate) fn forces_from_demand<T: Scalar>(
    robot: &Robot,
    jacobian: &Matrix4<T>,
    det: T,
    adjugate: &Matrix4<T>,
    demand: &Vector4<T>,
    pose_rate: &Vector4<T>,
    opts: &StaticsOptions,
) -> Option<Vector4<T>> {
    if det.value() == 0.0 || !det.is_finite() {
        return None;
    }
    let mut f = mat4_tr_vec(adjugate, demand) * (T::one() / det);
    if opts.friction {
        let qdot = mat4_vec(jacobian, pose_rate);
        for i in 0..4 {
            let v = qdot[i];
            f[i] += smooth_sign(v) * robot.friction.coulomb_n[i]
                + v * robot.friction.viscous_n_s_per_m[i];
        }
    }
    Some(f)
}

/// Below this actuator speed (m/s) Coulomb friction's sign is rounded off.
pub const FRICTION_SIGN_WIDTH_M_S: f64 = 1e-4;

/// The sign of an actuator velocity for Coulomb friction, `tanh(v / w)` with
/// w = [`FRICTION_SIGN_WIDTH_M_S`]: 0 at rest, within 5e-9 of ±1 from 1 mm/s on. The exact
/// sign jumps where a limb's velocity crosses zero at a via point, which makes the design
/// objective discontinuous in the layout (an optimizer then parks a limb at rest exactly on a
/// via point, where sign(0) = 0 saves its Coulomb term); rounded off over 0.1 mm/s it is smooth,
/// and no force differs by more than μc·5e-9 where the actuator moves faster than 1 mm/s.
pub fn smooth_sign<T: Scalar>(v: T) -> T {
    let a = v / FRICTION_SIGN_WIDTH_M_S;
    // Past 20 widths tanh is ±1 to 1e-17 (and a dual number's tanh would overflow far out).
    // The test is on the sign of |a| − 20, so an enclosure takes the constant only when all of
    // it lies past 20 widths.
    if (a.abs() - 20.0).sign() == crate::scalar::Sign::Positive {
        T::from_f64(a.value().signum())
    } else {
        a.tanh()
    }
}

/// Actuator powers P_i = f_i·q̇_i (W).
pub fn actuator_powers<T: Scalar>(forces: &Vector4<T>, qdot: &Vector4<T>) -> Vector4<T> {
    forces.component_mul(qdot)
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::model::Model;

    #[test]
    fn friction_acts_along_the_actuator_velocity_and_vanishes_at_rest() {
        let m = Model::preset("cf1").unwrap();
        let k = m.kinematics(&Vector4::new(0.02, 0.72, 0.05, -0.03));
        let load = ExternalLoad::paper();
        let with = StaticsOptions::default();
        let without = StaticsOptions {
            friction: false,
            ..with
        };
        let rate = Vector4::new(0.02, -0.01, 0.0, 0.0);
        let f1 = actuator_forces(m.robot(), &k, &rate, &load, &with).unwrap();
        let f0 = actuator_forces(m.robot(), &k, &rate, &load, &without).unwrap();
        let qdot = mat4_vec(&k.jacobian, &rate);
        let fr = &m.robot().friction;
        for i in 0..4 {
            let expect = smooth_sign(qdot[i]) * fr.coulomb_n[i] + fr.viscous_n_s_per_m[i] * qdot[i];
            // This motion moves every actuator faster than 1 mm/s: the sign is the sign.
            assert!(qdot[i].abs() > 1e-3 && (smooth_sign(qdot[i]) - qdot[i].signum()).abs() < 5e-9);
            assert!((f1[i] - f0[i] - expect).abs() < 1e-9, "limb {}", i + 1);
        }
        // Fast enough, the rounded sign is the sign; at rest, no friction at all (sign(0) = 0).
        for v in [1e-3, 0.02, -0.5] {
            assert!((smooth_sign(v) - v.signum()).abs() < 5e-9, "{v}");
        }
        assert_eq!(smooth_sign(0.0), 0.0);
        let rest = actuator_forces(m.robot(), &k, &Vector4::zeros(), &load, &with).unwrap();
        let rest0 = actuator_forces(m.robot(), &k, &Vector4::zeros(), &load, &without).unwrap();
        assert_eq!(rest, rest0);
        // Φxᵀ·f equals the demand ∇V − Q_ext without friction.
        let demand = generalized_forces(
            m.robot(),
            &k,
            &PoseMotion::steady(rate),
            &load,
            None,
            &without,
        )
        .actuation_demand();
        assert!((k.jacobian.transpose() * f0 - demand).amax() < 1e-9);
    }

    // Full dynamics joins the statics here: the demand and the power balance of the whole model.
    use crate::dynamics::kinetic_energy;
    use crate::trajectory::{builtin, interior_instants as instants};

    fn full() -> StaticsOptions {
        StaticsOptions {
            friction: false,
            dynamics: Dynamics::Full,
            ..StaticsOptions::default()
        }
    }

    #[test]
    fn at_rest_full_dynamics_is_the_quasi_static_model_to_the_bit() {
        let m = Model::preset("cf1").unwrap();
        let k = m.kinematics(&Vector4::new(0.02, 0.71, 0.1, -0.05));
        let rest = PoseMotion::steady(Vector4::zeros());
        let q = inertial_forces(m.robot(), &k, &rest.rate, &rest.acceleration, false);
        assert_eq!(q, Vector4::zeros());
        let load = ExternalLoad::paper();
        let quasi = StaticsOptions::default();
        let with = StaticsOptions {
            dynamics: Dynamics::Full,
            ..quasi
        };
        let a = forces_and_det(m.robot(), &k, &rest, &load, &quasi)
            .1
            .unwrap();
        let b = forces_and_det(m.robot(), &k, &rest, &load, &with)
            .1
            .unwrap();
        assert_eq!(a, b);
        assert_eq!(kinetic_energy(m.robot(), &k, &rest.rate, false), 0.0);
    }

    /// Σ f_i·q̇_i = d/dt(T + V) − P_ext with friction off, and Q_in·ẋ = dT/dt, along several
    /// exercises (T + V differentiated by central differences in time).
    #[test]
    fn power_balance_along_exercises() {
        for (layout, name, payload) in [
            ("cf1", "tr1", false),
            ("cf1", "tr3", true),
            ("cf3", "tr5", false),
            ("cf1", "tr8", false),
        ] {
            let m = Model::preset(layout).unwrap();
            let traj = builtin(name).unwrap();
            let opts = StaticsOptions { payload, ..full() };
            let load = ExternalLoad::paper();
            let energy = |t: f64| {
                let s = traj.state(t).unwrap();
                let k = m.kinematics(&s.pose);
                (
                    kinetic_energy(m.robot(), &k, &s.velocity, opts.payload),
                    potential_energy(m.robot(), &k, &opts),
                )
            };
            let mut checked = 0;
            for t in instants(&traj, 9) {
                let s = traj.state(t).unwrap();
                let k = m.kinematics(&s.pose);
                let motion = PoseMotion {
                    rate: s.velocity,
                    acceleration: s.acceleration,
                };
                let h = 1e-4;
                let (tp, vp) = energy(t + h);
                let (tm, vm) = energy(t - h);
                let dt_kin = (tp - tm) / (2.0 * h);
                let dv = (vp - vm) / (2.0 * h);
                let g = generalized_forces(m.robot(), &k, &motion, &load, None, &opts);
                let p_in = g.inertial.dot(&s.velocity);
                let scale = dt_kin.abs().max(1e-3);
                assert!(
                    (p_in - dt_kin).abs() < 1e-6 * scale,
                    "{layout} {name} t = {t}: Q_in·ẋ = {p_in}, dT/dt = {dt_kin}"
                );
                let f = forces_and_det(m.robot(), &k, &motion, &load, &opts)
                    .1
                    .unwrap();
                let p_act = f.dot(&k.actuator_velocities(&s.velocity));
                let p_ext = g.external.dot(&s.velocity);
                let expect = dt_kin + dv - p_ext;
                let scale = dt_kin.abs() + dv.abs() + p_ext.abs();
                assert!(
                    (p_act - expect).abs() < 1e-6 * scale,
                    "{layout} {name} t = {t}: Σ f·q̇ = {p_act}, d(T+V)/dt − P_ext = {expect}"
                );
                checked += 1;
            }
            assert!(checked >= 5, "{name}: {checked} instants");
        }
    }
}
