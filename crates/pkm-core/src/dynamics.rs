//! Full inverse dynamics of the closed chain, by the same virtual-power projection as the
//! statics (Kane's form).
//!
//! Each moving body (the platform, the boot when carried, the cylinder and the rod of every
//! limb) needs the inertial wrench `(m·a_c, I·α + ω × I·ω)` about its centre of mass, with a_c
//! the centre of mass's acceleration, ω and α the body's angular velocity and acceleration and
//! I its inertia tensor, all in the fixed frame. Projected on the platform coordinates with the
//! partial velocities gravity uses (∂c/∂x and ∂ω/∂ẋ), their sum Q_in joins the statics:
//!
//! `Φxᵀ·f = ∇ₓV − Q_ext + Q_in`, and then friction along q̇ as in [`crate::statics`].
//!
//! Q_in is exact for the trajectory's ẋ and ẍ (an analytic exercise gives both exactly; a
//! recording's come from its filter, see [`crate::trajectory::recorded`]), in closed form:
//! - the platform: ω = θ̇·e_y + ψ̇·n, α = θ̈·e_y + ψ̈·n + ψ̇·θ̇·(e_y × n) (R = Ry(θ)·Rz(ψ),
//!   n = R·e_z); a platform point r from the origin O moves with `a = a_O + α×r + ω×(ω×r)`;
//! - a limb: its frame (the paper's DH table, z along the unit axis u) is a function of
//!   u = (p − A)/|p − A| alone, p the platform anchor: u̇ = (ṗ − u·q̇)/q,
//!   ü = (p̈ − 2·u̇·q̇ − u·q̈)/q, and ω = u × u̇ + σ·u with the spin σ about u that the universal
//!   joint imposes (σ = −u_y·φ̇ on a UPS limb, φ = atan2(u_z, u_x); 0 on the RPU limb),
//!   α = u × ü + σ̇·u + σ·u̇. A limb moves with p only, so its bodies' wrenches reduce to one
//!   force at p, as gravity does: a force f at r from a body's origin does power f·ṗ (the rod's
//!   origin is p) + (r × f)·ω, and a torque τ does (τ × u + (τ·u)·∂σ/∂u̇)·u̇.
//!
//! A body without inertia data is a point mass at its centre of mass (the boot: the lab gives
//! its mass and centre only). Zero velocity and acceleration give Q_in = 0 exactly, so full
//! dynamics at rest is the quasi-static model to the bit.

use crate::error::{Error, Result};
use crate::kinematics::{LimbKinematics, PoseKinematics};
use crate::linalg::mat3_vec;
use crate::robot::{Body, Robot};
use crate::scalar::Scalar;
use nalgebra::{Matrix3, Vector3, Vector4};
use serde::{Deserialize, Serialize};

/// Which force model the actuator forces come from.
#[derive(
    Debug, Clone, Copy, Default, PartialEq, Eq, Serialize, Deserialize, schemars::JsonSchema,
)]
#[serde(rename_all = "kebab-case")]
pub enum Dynamics {
    /// The paper's model: gravity, the external load and friction; inertia left out.
    #[default]
    QuasiStatic,
    /// Inverse dynamics: the quasi-static forces plus every body's inertia.
    Full,
}

impl Dynamics {
    /// The name used in files and on the command line.
    pub fn name(self) -> &'static str {
        match self {
            Dynamics::QuasiStatic => "quasi-static",
            Dynamics::Full => "full",
        }
    }
}

impl std::fmt::Display for Dynamics {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        f.write_str(self.name())
    }
}

impl std::str::FromStr for Dynamics {
    type Err = Error;
    fn from_str(s: &str) -> Result<Dynamics> {
        match s {
            "quasi-static" | "quasistatic" | "static" => Ok(Dynamics::QuasiStatic),
            "full" => Ok(Dynamics::Full),
            other => Err(Error::input(format!(
                "'{other}' is not a force model: quasi-static (inertia left out) or full \
                 (inverse dynamics)"
            ))),
        }
    }
}

/// Above this share of a limb's largest force, inertia is not negligible: the check warns that
/// the quasi-static model is not valid for the exercise (5 %, the order of the CAD masses'
/// and the friction model's own uncertainty).
pub const INERTIA_WARNING_SHARE: f64 = 0.05;

fn cross<T: Scalar>(a: &Vector3<T>, b: &Vector3<T>) -> Vector3<T> {
    Vector3::new(
        a.y * b.z - a.z * b.y,
        a.z * b.x - a.x * b.z,
        a.x * b.y - a.y * b.x,
    )
}

/// The platform's motion at an instant (fixed frame).
#[derive(Debug, Clone, Copy)]
pub struct PlatformMotion<T> {
    /// The platform origin O = (xm, 0, zm) (m).
    pub origin: Vector3<T>,
    /// Its velocity (m/s).
    pub velocity: Vector3<T>,
    /// Its acceleration (m/s²).
    pub acceleration: Vector3<T>,
    /// Angular velocity ω = θ̇·e_y + ψ̇·n (rad/s).
    pub omega: Vector3<T>,
    /// Angular acceleration (rad/s²).
    pub alpha: Vector3<T>,
}

impl<T: Scalar> PlatformMotion<T> {
    /// The motion at `kin`'s pose with rate ẋ and acceleration ẍ.
    pub fn new(kin: &PoseKinematics<T>, rate: &Vector4<T>, accel: &Vector4<T>) -> Self {
        let z = T::zero();
        let n = kin.normal();
        let ey = Vector3::new(z, T::one(), z);
        // e_y × n = (cos θ, 0, −sin θ) = ∂n/∂θ.
        let ey_n = Vector3::new(n.z, z, -n.x);
        PlatformMotion {
            origin: Vector3::new(kin.pose[0], z, kin.pose[1]),
            velocity: Vector3::new(rate[0], z, rate[1]),
            acceleration: Vector3::new(accel[0], z, accel[1]),
            omega: ey * rate[2] + n * rate[3],
            alpha: ey * accel[2] + n * accel[3] + ey_n * (rate[3] * rate[2]),
        }
    }

    /// Velocity and acceleration of the fixed-frame point `p` rigid with the platform.
    fn point(&self, p: &Vector3<T>) -> (Vector3<T>, Vector3<T>) {
        let r = p - self.origin;
        let w_r = cross(&self.omega, &r);
        (
            self.velocity + w_r,
            self.acceleration + cross(&self.alpha, &r) + cross(&self.omega, &w_r),
        )
    }
}

/// The frame axes (x, y) of limb `limb`'s bodies at the unit axis u (the paper's DH table: UPS
/// x = (−u_y·u_x/s, s, −u_y·u_z/s), y = (−u_z/s, 0, u_x/s) with s = √(u_x² + u_z²); RPU
/// x = (u_z, 0, −u_x), y = e_y).
fn frame_axes<T: Scalar>(limb: usize, u: &Vector3<T>) -> (Vector3<T>, Vector3<T>) {
    let z = T::zero();
    if limb < 3 {
        let s = (u.x * u.x + u.z * u.z).sqrt();
        let is = T::one() / s;
        let (xs, zs) = (u.x * is, u.z * is);
        (
            Vector3::new(-u.y * xs, s, -u.y * zs),
            Vector3::new(-zs, z, xs),
        )
    } else {
        (Vector3::new(u.z, z, -u.x), Vector3::new(z, T::one(), z))
    }
}

/// One limb body as the dynamics reads it: mass, centre of mass in the body frame, inertia
/// entries about it (lab order), and whether its origin is the platform anchor (else the base
/// anchor). Borrowed, so a pose's evaluation copies no body data.
#[derive(Clone, Copy)]
struct LimbBody<'a> {
    mass_kg: f64,
    com_m: [f64; 3],
    inertia: Option<&'a [f64; 6]>,
    at_platform: bool,
}

/// The two bodies of limb `limb` (0-based): its cylinder, then its rod.
#[inline(always)]
fn limb_bodies(robot: &Robot, limb: usize) -> [LimbBody<'_>; 2] {
    let m = &robot.mass;
    let of = |b: &'_ Body, at_platform| LimbBody {
        mass_kg: b.mass_kg,
        com_m: b.com_m,
        inertia: None,
        at_platform,
    };
    if limb < 3 {
        let (c, r) = (&m.ups_cylinders[limb], &m.ups_rod);
        [
            LimbBody {
                inertia: c.inertia_kg_m2.as_ref(),
                ..of(c, false)
            },
            LimbBody {
                inertia: r.inertia_kg_m2.as_ref(),
                ..of(r, true)
            },
        ]
    } else {
        [
            LimbBody {
                inertia: m.rpu_cylinder.inertia_kg_m2.as_ref(),
                ..of(&m.rpu_cylinder, false)
            },
            LimbBody {
                mass_kg: m.rpu_rod_mass_kg,
                com_m: [0.0, 0.0, -m.rpu_rod_offset_m],
                inertia: m.rpu_rod_inertia_kg_m2.as_ref(),
                at_platform: true,
            },
        ]
    }
}

/// The symmetric inertia tensor of the lab's six entries Ixx, Ixy, Ixz, Iyy, Iyz, Izz.
#[inline(always)]
fn inertia_tensor<T: Scalar>(i: &[f64; 6]) -> Matrix3<T> {
    let [xx, xy, xz, yy, yz, zz] = i.map(T::from_f64);
    Matrix3::new(xx, xy, xz, xy, yy, yz, xz, yz, zz)
}

fn vec3<T: Scalar>(v: [f64; 3]) -> Vector3<T> {
    Vector3::new(T::from_f64(v[0]), T::from_f64(v[1]), T::from_f64(v[2]))
}

/// A rigid body's rotational inertia about its centre of mass, in its own frame `frame` (axes
/// as columns, fixed-frame components): what it asks of a motion (ω, α), both fixed frame.
struct Rotor<T> {
    frame: Matrix3<T>,
    omega_b: Vector3<T>,
    alpha_b: Vector3<T>,
}

impl<T: Scalar> Rotor<T> {
    fn new(frame: Matrix3<T>, omega: &Vector3<T>, alpha: &Vector3<T>) -> Self {
        let ft = frame.transpose();
        Rotor {
            omega_b: mat3_vec(&ft, omega),
            alpha_b: mat3_vec(&ft, alpha),
            frame,
        }
    }

    /// I·α + ω × I·ω in the body frame (Euler's equations), for the body-frame inertia entries
    /// `i` (Ixx, Ixy, Ixz, Iyy, Iyz, Izz).
    #[inline(always)]
    fn euler_torque(&self, i: &[f64; 6]) -> Vector3<T> {
        let i: Matrix3<T> = inertia_tensor(i);
        mat3_vec(&i, &self.alpha_b) + cross(&self.omega_b, &mat3_vec(&i, &self.omega_b))
    }

    /// ω·I·ω (J, twice the rotational kinetic energy).
    fn omega_i_omega(&self, i: &[f64; 6]) -> T {
        let i: Matrix3<T> = inertia_tensor(i);
        self.omega_b.dot(&mat3_vec(&i, &self.omega_b))
    }

    /// A body-frame vector in the fixed frame.
    fn to_fixed(&self, v: &Vector3<T>) -> Vector3<T> {
        mat3_vec(&self.frame, v)
    }
}

/// A limb's motion: its frame and rotation, the direction g with spin = g·u̇ (the rotation
/// about u the universal joint imposes), and per body its centre of mass's offset r from the
/// body origin (fixed frame), velocity and acceleration.
struct LimbMotion<'a, T> {
    rotor: Rotor<T>,
    spin_direction: Vector3<T>,
    bodies: [MovingBody<'a, T>; 2],
}

/// A limb body with its centre of mass's offset r from the body origin, velocity and
/// acceleration (fixed frame).
type MovingBody<'a, T> = (LimbBody<'a>, Vector3<T>, Vector3<T>, Vector3<T>);

/// The limb's rigid-body kinematics, closed form. With d = p − A, q = |d|, u = d/q:
/// u̇ = (ḋ − u·q̇)/q, ü = (d̈ − 2·u̇·q̇ − u·q̈)/q; ω = u × u̇ + σ·u, where the spin σ = ω·u is
/// −u_y·φ̇ for a UPS limb (φ = atan2(u_z, u_x), the frame's x·y-rotation: σ = ẋ·y) and 0 for the
/// RPU limb; α = u × ü + σ̇·u + σ·u̇. A body point r from the body origin moves with
/// v = v_origin + ω × r, a = a_origin + α × r + ω × (ω × r).
#[inline(always)]
fn limb_motion<'a, T: Scalar>(
    robot: &'a Robot,
    limb: usize,
    kin: &LimbKinematics<T>,
    platform: &PlatformMotion<T>,
) -> LimbMotion<'a, T> {
    let (pd, pdd) = platform.point(&kin.point);
    let u = kin.axis;
    let iq = T::one() / kin.length;
    let qd = u.dot(&pd);
    let ud = (pd - u * qd) * iq;
    let qdd = ud.dot(&pd) + u.dot(&pdd);
    let udd = (pdd - ud * (qd * 2.0) - u * qdd) * iq;
    let z = T::zero();
    let (spin, spin_rate, spin_direction) = if limb < 3 {
        let is2 = T::one() / (u.x * u.x + u.z * u.z);
        let phid = (u.x * ud.z - u.z * ud.x) * is2;
        let phidd = ((u.x * udd.z - u.z * udd.x) - phid * (u.x * ud.x + u.z * ud.z) * 2.0) * is2;
        (
            -(u.y * phid),
            -(ud.y * phid + u.y * phidd),
            Vector3::new(u.y * u.z * is2, z, -(u.y * u.x * is2)),
        )
    } else {
        (z, z, Vector3::zeros())
    };
    let omega = cross(&u, &ud) + u * spin;
    let alpha = cross(&u, &udd) + u * spin_rate + ud * spin;
    let (ex, ey) = frame_axes(limb, &u);
    let bodies = limb_bodies(robot, limb).map(|b| {
        let [cx, cy, cz] = b.com_m.map(T::from_f64);
        let r = ex * cx + ey * cy + u * cz;
        let w_r = cross(&omega, &r);
        let (v, a) = (w_r, cross(&alpha, &r) + cross(&omega, &w_r));
        let (v, a) = if b.at_platform {
            (pd + v, pdd + a)
        } else {
            (v, a)
        };
        (b, r, v, a)
    });
    LimbMotion {
        rotor: Rotor::new(Matrix3::from_columns(&[ex, ey, u]), &omega, &alpha),
        spin_direction,
        bodies,
    }
}

/// Limb `limb`'s part of Q_in: it depends on the limb's own kinematics `kin` (its anchors) and
/// the platform's motion only.
pub(crate) fn limb_inertial_force<T: Scalar>(
    robot: &Robot,
    limb: usize,
    kin: &LimbKinematics<T>,
    platform: &PlatformMotion<T>,
) -> Vector4<T> {
    let m = limb_motion(robot, limb, kin, platform);
    let u = kin.axis;
    // Both bodies turn with the limb's frame: their Euler torques add in it. A force f at a
    // centre of mass r from its body's origin does power f·ṗ (the rod's origin is p) plus
    // (r × f)·ω.
    let mut torque_b = Vector3::zeros();
    let mut torque = Vector3::zeros();
    let mut at_anchor = Vector3::zeros();
    for (b, r, _, a) in &m.bodies {
        let f = a * T::from_f64(b.mass_kg);
        if b.at_platform {
            at_anchor += f;
        }
        torque += cross(r, &f);
        if let Some(i) = b.inertia {
            torque_b += m.rotor.euler_torque(i);
        }
    }
    torque += m.rotor.to_fixed(&torque_b);
    // τ·ω = (τ × u + (τ·u)·g)·u̇ with u̇ = (I − u·uᵀ)·ṗ/q; both terms are normal to u.
    let w = cross(&torque, &u) + m.spin_direction * torque.dot(&u);
    kin.anchor_force(&(w / kin.length + at_anchor))
}

/// The bodies rigid with the platform: the platform, and the boot when `payload` is carried.
fn platform_bodies(robot: &Robot, payload: bool) -> impl Iterator<Item = Body> {
    std::iter::once(robot.mass.platform).chain(payload.then_some(robot.mass.boot))
}

/// The platform's (and the boot's, when carried) part of Q_in, which no anchor changes.
pub(crate) fn platform_inertial_force<T: Scalar>(
    robot: &Robot,
    kin: &PoseKinematics<T>,
    platform: &PlatformMotion<T>,
    payload: bool,
) -> Vector4<T> {
    let rotor = Rotor::new(kin.rotation, &platform.omega, &platform.alpha);
    let mut q = Vector4::zeros();
    let mut torque_b = Vector3::zeros();
    for b in platform_bodies(robot, payload) {
        let c = vec3(b.com_m);
        let (_, a) = platform.point(&(platform.origin + mat3_vec(&kin.rotation, &c)));
        q += kin.point_force(&c, &(a * T::from_f64(b.mass_kg)));
        if let Some(i) = &b.inertia_kg_m2 {
            torque_b += rotor.euler_torque(i);
        }
    }
    let tau = rotor.to_fixed(&torque_b);
    q + Vector4::new(T::zero(), T::zero(), tau.y, kin.normal().dot(&tau))
}

/// Q_in, the generalized inertial force (N, N, N·m, N·m), at `kin`'s pose moving with ẋ =
/// `rate` and ẍ = `accel`, with the boot on the platform when `payload`.
pub fn inertial_forces<T: Scalar>(
    robot: &Robot,
    kin: &PoseKinematics<T>,
    rate: &Vector4<T>,
    accel: &Vector4<T>,
    payload: bool,
) -> Vector4<T> {
    let platform = PlatformMotion::new(kin, rate, accel);
    let mut q = platform_inertial_force(robot, kin, &platform, payload);
    for i in 0..4 {
        q += limb_inertial_force(robot, i, &kin.limb(i), &platform);
    }
    q
}

/// Kinetic energy T of every moving body (J) at `kin`'s pose moving with ẋ = `rate`:
/// Σ ½·m·|v_c|² + ½·ω·I·ω.
pub fn kinetic_energy<T: Scalar>(
    robot: &Robot,
    kin: &PoseKinematics<T>,
    rate: &Vector4<T>,
    payload: bool,
) -> T {
    let platform = PlatformMotion::new(kin, rate, &Vector4::zeros());
    let body = |mass: f64, inertia: Option<&[f64; 6]>, v: &Vector3<T>, rotor: &Rotor<T>| {
        let spin = inertia.map_or(T::zero(), |i| rotor.omega_i_omega(i));
        (v.dot(v) * T::from_f64(mass) + spin) * T::from_f64(0.5)
    };
    let rotor = Rotor::new(kin.rotation, &platform.omega, &platform.alpha);
    let mut e = T::zero();
    for b in platform_bodies(robot, payload) {
        let c = platform.origin + mat3_vec(&kin.rotation, &vec3(b.com_m));
        e += body(
            b.mass_kg,
            b.inertia_kg_m2.as_ref(),
            &platform.point(&c).0,
            &rotor,
        );
    }
    for i in 0..4 {
        let m = limb_motion(robot, i, &kin.limb(i), &platform);
        for (b, _, v, _) in &m.bodies {
            e += body(b.mass_kg, b.inertia, v, &m.rotor);
        }
    }
    e
}

/// The bodies that are point masses under full dynamics (no inertia data), by name.
pub fn point_mass_bodies(robot: &Robot, payload: bool) -> Vec<&'static str> {
    let m = &robot.mass;
    let mut out = Vec::new();
    let names = ["limb 1 cylinder", "limb 2 cylinder", "limb 3 cylinder"];
    for (b, name) in m.ups_cylinders.iter().zip(names) {
        if b.inertia_kg_m2.is_none() {
            out.push(name);
        }
    }
    for (missing, name) in [
        (m.ups_rod.inertia_kg_m2.is_none(), "limbs 1-3 rod"),
        (m.rpu_cylinder.inertia_kg_m2.is_none(), "limb 4 cylinder"),
        (m.rpu_rod_inertia_kg_m2.is_none(), "limb 4 rod"),
        (m.platform.inertia_kg_m2.is_none(), "platform"),
        (payload && m.boot.inertia_kg_m2.is_none(), "boot"),
    ] {
        if missing {
            out.push(name);
        }
    }
    out
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::model::Model;
    use crate::trajectory::{builtin, interior_instants as instants};
    use nalgebra::Vector4;

    /// The platform alone against a hand-written Newton–Euler of one rigid body, its motion
    /// differentiated numerically from R(t) and c(t).
    #[test]
    fn platform_matches_newton_euler_of_one_rigid_body() {
        let m = Model::preset("cf1").unwrap();
        let robot = m.robot();
        let body = robot.mass.platform;
        let inertia = body.inertia_matrix().unwrap();
        let c_local = Vector3::from(body.com_m);
        let traj = builtin("tr6").unwrap();
        for t in instants(&traj, 7) {
            let s = traj.state(t).unwrap();
            let k = m.kinematics(&s.pose);
            let motion = PlatformMotion::new(&k, &s.velocity, &s.acceleration);
            let q = platform_inertial_force(robot, &k, &motion, false);
            // c(t) and R(t) along the exercise.
            let at = |t: f64| {
                let k = m.kinematics(&traj.state(t).unwrap().pose);
                let c = Vector3::new(k.pose[0], 0.0, k.pose[1]) + k.rotation * c_local;
                (c, k.rotation)
            };
            let h = 1e-3;
            let ((cp, rp), (c0, r0), (cm, rm)) = (at(t + h), at(t), at(t - h));
            let acc = (cp - 2.0 * c0 + cm) / (h * h);
            let vee = |w: Matrix3<f64>| Vector3::new(w[(2, 1)], w[(0, 2)], w[(1, 0)]);
            let omega_at =
                |t: f64| vee((at(t + h).1 - at(t - h).1) / (2.0 * h) * at(t).1.transpose());
            let omega = vee((rp - rm) / (2.0 * h) * r0.transpose());
            let alpha = (omega_at(t + h) - omega_at(t - h)) / (2.0 * h);
            let iw = r0 * inertia * r0.transpose();
            let force = acc * body.mass_kg;
            let torque = iw * alpha + omega.cross(&(iw * omega));
            let r = r0 * c_local;
            let moment = torque + r.cross(&force);
            let n = k.normal();
            let hand = Vector4::new(force.x, force.z, moment.y, moment.dot(&n));
            let scale = hand.amax().max(1e-2);
            assert!(
                (q - hand).amax() < 1e-4 * scale,
                "t = {t}: Kane {q:?} against Newton–Euler {hand:?}"
            );
        }
    }

    /// A straight translation at constant velocity: the platform needs no inertial force; with
    /// massless limbs nothing does, while the real limbs (which swing) do.
    #[test]
    fn constant_velocity_translation_with_massless_limbs_needs_no_inertial_force() {
        let m = Model::preset("cf1").unwrap();
        let k = m.kinematics(&Vector4::new(0.01, 0.70, 0.05, 0.02));
        let rate = Vector4::new(0.03, -0.02, 0.0, 0.0);
        let accel = Vector4::zeros();
        let mut robot = m.robot().clone();
        for b in robot.mass.ups_cylinders.iter_mut() {
            b.mass_kg = 0.0;
            b.inertia_kg_m2 = None;
        }
        robot.mass.ups_rod.mass_kg = 0.0;
        robot.mass.ups_rod.inertia_kg_m2 = None;
        robot.mass.rpu_cylinder.mass_kg = 0.0;
        robot.mass.rpu_cylinder.inertia_kg_m2 = None;
        robot.mass.rpu_rod_mass_kg = 0.0;
        robot.mass.rpu_rod_inertia_kg_m2 = None;
        let q = inertial_forces(&robot, &k, &rate, &accel, false);
        assert!(q.amax() < 1e-15, "{q:?}");
        let real = inertial_forces(m.robot(), &k, &rate, &accel, false);
        assert!(real.amax() > 1e-3, "the limbs swing: {real:?}");
    }

    /// Each limb's ω, α and its bodies' velocities against central differences of its frame
    /// F(t) = [x y u] and centres of mass c(t) along an exercise: the closed form's spin is the
    /// universal joint's (the power balance alone would not see a consistent but wrong spin).
    #[test]
    fn limb_rotation_matches_the_frame_differentiated_in_time() {
        let m = Model::preset("cf1").unwrap();
        let traj = builtin("tr6").unwrap();
        let frame_at = |limb: usize, t: f64| {
            let k = m.kinematics(&traj.state(t).unwrap().pose);
            let u = k.axes[limb];
            let (ex, ey) = frame_axes(limb, &u);
            (Matrix3::from_columns(&[ex, ey, u]), k)
        };
        let vee = |w: Matrix3<f64>| {
            let s = (w - w.transpose()) * 0.5;
            Vector3::new(s[(2, 1)], s[(0, 2)], s[(1, 0)])
        };
        let h = 1e-4;
        let omega_fd = |limb: usize, t: f64| {
            let (fp, _) = frame_at(limb, t + h);
            let (fm, _) = frame_at(limb, t - h);
            let (f0, _) = frame_at(limb, t);
            vee((fp - fm) / (2.0 * h) * f0.transpose())
        };
        for t in instants(&traj, 6) {
            let s = traj.state(t).unwrap();
            let k = m.kinematics(&s.pose);
            let platform = PlatformMotion::new(&k, &s.velocity, &s.acceleration);
            for limb in 0..4 {
                let lm = limb_motion(m.robot(), limb, &k.limb(limb), &platform);
                let omega = lm.rotor.to_fixed(&lm.rotor.omega_b);
                let alpha = lm.rotor.to_fixed(&lm.rotor.alpha_b);
                let w_fd = omega_fd(limb, t);
                let a_fd = (omega_fd(limb, t + h) - omega_fd(limb, t - h)) / (2.0 * h);
                let scale = w_fd.amax().max(1e-3);
                assert!(
                    (omega - w_fd).amax() < 1e-6 * scale,
                    "t {t} limb {limb}: ω {omega:?} against {w_fd:?}"
                );
                assert!(
                    (alpha - a_fd).amax() < 1e-4 * a_fd.amax().max(1e-2),
                    "t {t} limb {limb}: α {alpha:?} against {a_fd:?}"
                );
                for (b, _, v, _) in &lm.bodies {
                    let c_at = |t: f64| {
                        let (f, k) = frame_at(limb, t);
                        let origin = if b.at_platform {
                            k.platform_points[limb]
                        } else {
                            k.base_anchors[limb]
                        };
                        origin + f * Vector3::from(b.com_m)
                    };
                    let v_fd = (c_at(t + h) - c_at(t - h)) / (2.0 * h);
                    assert!(
                        (v - v_fd).amax() < 1e-6 * v_fd.amax().max(1e-3),
                        "t {t} limb {limb}: v {v:?} against {v_fd:?}"
                    );
                }
            }
        }
    }

    #[test]
    fn names_round_trip() {
        for d in [Dynamics::QuasiStatic, Dynamics::Full] {
            assert_eq!(d.name().parse::<Dynamics>().unwrap(), d);
            let json = serde_json::to_string(&d).unwrap();
            assert_eq!(json, format!("\"{}\"", d.name()));
        }
        assert!("inertial".parse::<Dynamics>().is_err());
    }
}
