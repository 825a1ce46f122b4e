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
//! recording's come from its filter, see [`crate::trajectory::recorded`]):
//! - the platform: ω = θ̇·e_y + ψ̇·n, α = θ̈·e_y + ψ̈·n + ψ̇·θ̇·(e_y × n) (R = Ry(θ)·Rz(ψ),
//!   n = R·e_z); a platform point r from the origin O moves with `a = a_O + α×r + ω×(ω×r)`;
//! - a limb: its frame (the paper's DH table, z along the unit axis u; the universal joint fixes
//!   the spin about u) is a function of u = (p − A)/|p − A| alone, p the platform anchor; its
//!   first two time derivatives are carried exactly by Taylor jets in time, and with f_k the
//!   frame's three axes `ω = ½·Σ f_k × ḟ_k`, `α = ½·Σ f_k × f̈_k`. A limb moves with p only:
//!   u̇ = (I − u·uᵀ)·ṗ/q, and its bodies' wrenches reduce to one force at p, as gravity does.
//!
//! A body without inertia data is a point mass at its centre of mass (the boot: the lab gives
//! its mass and centre only). Zero velocity and acceleration give Q_in = 0 exactly, so full
//! dynamics at rest is the quasi-static model to the bit.

use crate::error::{Error, Result};
use crate::kinematics::{LimbKinematics, PoseKinematics};
use crate::linalg::mat3_vec;
use crate::robot::{Body, Robot};
use crate::scalar::Scalar;
use crate::statics::StaticsOptions;
use nalgebra::{Matrix3, Vector3, Vector4};
use serde::{Deserialize, Serialize};
use std::ops::{Add, Mul, Sub};

/// Which force model the actuator forces come from.
#[derive(Debug, Clone, Copy, Default, PartialEq, Eq, Serialize, Deserialize)]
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

/// A value and its first two derivatives in time (a second-order Taylor jet). num-dual's
/// `Dual2` asks its number type for `DualNum`, which an enclosure cannot implement soundly; this
/// needs the four operations and `sqrt` only, so it runs over every [`Scalar`] (f64, dual numbers
/// in the design variables, intervals).
#[derive(Debug, Clone, Copy)]
struct Jet<T> {
    v: T,
    d: T,
    dd: T,
}

impl<T: Scalar> Jet<T> {
    fn constant(v: T) -> Self {
        Jet {
            v,
            d: T::zero(),
            dd: T::zero(),
        }
    }

    fn recip(self) -> Self {
        let r = T::one() / self.v;
        let r2 = r * r;
        Jet {
            v: r,
            d: -(self.d * r2),
            dd: (self.d * self.d * r * 2.0 - self.dd) * r2,
        }
    }

    fn sqrt(self) -> Self {
        let s = self.v.sqrt();
        let is = T::one() / s;
        let d = self.d * is * 0.5;
        Jet {
            v: s,
            d,
            dd: (self.dd - d * d * 2.0) * is * 0.5,
        }
    }
}

impl<T: Scalar> Add for Jet<T> {
    type Output = Jet<T>;
    fn add(self, o: Jet<T>) -> Jet<T> {
        Jet {
            v: self.v + o.v,
            d: self.d + o.d,
            dd: self.dd + o.dd,
        }
    }
}

impl<T: Scalar> Sub for Jet<T> {
    type Output = Jet<T>;
    fn sub(self, o: Jet<T>) -> Jet<T> {
        Jet {
            v: self.v - o.v,
            d: self.d - o.d,
            dd: self.dd - o.dd,
        }
    }
}

impl<T: Scalar> Mul for Jet<T> {
    type Output = Jet<T>;
    fn mul(self, o: Jet<T>) -> Jet<T> {
        Jet {
            v: self.v * o.v,
            d: self.d * o.v + self.v * o.d,
            dd: self.dd * o.v + self.d * o.d * 2.0 + self.v * o.dd,
        }
    }
}

impl<T: Scalar> Mul<T> for Jet<T> {
    type Output = Jet<T>;
    fn mul(self, k: T) -> Jet<T> {
        Jet {
            v: self.v * k,
            d: self.d * k,
            dd: self.dd * k,
        }
    }
}

/// A vector of jets.
type Jet3<T> = [Jet<T>; 3];

fn jet3<T: Scalar>(v: &Vector3<T>, d: &Vector3<T>, dd: &Vector3<T>) -> Jet3<T> {
    std::array::from_fn(|k| Jet {
        v: v[k],
        d: d[k],
        dd: dd[k],
    })
}

fn parts<T: Scalar>(j: &Jet3<T>) -> [Vector3<T>; 3] {
    [
        Vector3::new(j[0].v, j[1].v, j[2].v),
        Vector3::new(j[0].d, j[1].d, j[2].d),
        Vector3::new(j[0].dd, j[1].dd, j[2].dd),
    ]
}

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

/// The frame axes (x, y) of limb `limb`'s bodies as jets of the unit axis u (see
/// [`crate::statics`] for the frames: UPS x = (−u_y·u_x/s, s, −u_y·u_z/s),
/// y = (−u_z/s, 0, u_x/s) with s = √(u_x² + u_z²); RPU x = (u_z, 0, −u_x), y = e_y).
fn frame_jets<T: Scalar>(limb: usize, u: &Jet3<T>) -> (Jet3<T>, Jet3<T>) {
    let zero = Jet::constant(T::zero());
    if limb < 3 {
        let s = (u[0] * u[0] + u[2] * u[2]).sqrt();
        let is = s.recip();
        let (xs, zs) = (u[0] * is, u[2] * is);
        let neg = |j: Jet<T>| j * T::from_f64(-1.0);
        ([neg(u[1] * xs), s, neg(u[1] * zs)], [neg(zs), zero, xs])
    } else {
        (
            [u[2], zero, u[0] * T::from_f64(-1.0)],
            [zero, Jet::constant(T::one()), zero],
        )
    }
}

/// (∂x/∂u)ᵀ·vx and (∂y/∂u)ᵀ·vy of limb `limb`'s frame axes at u (written as functions of u off
/// the unit sphere too; only their action on tangent directions is used).
fn frame_gradients<T: Scalar>(
    limb: usize,
    u: &Vector3<T>,
    vx: &Vector3<T>,
    vy: &Vector3<T>,
) -> (Vector3<T>, Vector3<T>) {
    let z = T::zero();
    if limb < 3 {
        let (ux, uy, uz) = (u.x, u.y, u.z);
        let s = (ux * ux + uz * uz).sqrt();
        let is = T::one() / s;
        let is3 = is * is * is;
        let dex = Vector3::new(-uy * uz * uz * is3, -ux * is, uy * ux * uz * is3) * vx.x
            + Vector3::new(ux * is, z, uz * is) * vx.y
            + Vector3::new(uy * ux * uz * is3, -uz * is, -uy * ux * ux * is3) * vx.z;
        let dey = Vector3::new(uz * ux * is3, z, -ux * ux * is3) * vy.x
            + Vector3::new(uz * uz * is3, z, -ux * uz * is3) * vy.z;
        (dex, dey)
    } else {
        (Vector3::new(-vx.z, z, vx.x), Vector3::zeros())
    }
}

/// The two bodies of limb `limb` (0-based): body, origin at the platform anchor (else at the
/// base anchor), and inertia about the centre of mass in the body frame.
fn limb_bodies(robot: &Robot, limb: usize) -> [(Body, bool); 2] {
    let m = &robot.mass;
    if limb < 3 {
        [(m.ups_cylinders[limb], false), (m.ups_rod, true)]
    } else {
        [
            (m.rpu_cylinder, false),
            (
                Body {
                    mass_kg: m.rpu_rod_mass_kg,
                    com_m: [0.0, 0.0, -m.rpu_rod_offset_m],
                    inertia_kg_m2: m.rpu_rod_inertia_kg_m2,
                },
                true,
            ),
        ]
    }
}

fn mat3<T: Scalar>(m: &Matrix3<f64>) -> Matrix3<T> {
    m.map(T::from_f64)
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

    /// I·α + ω × I·ω in the body frame (Euler's equations), for the body-frame inertia `i`.
    fn euler_torque(&self, i: &Matrix3<f64>) -> Vector3<T> {
        let i: Matrix3<T> = mat3(i);
        mat3_vec(&i, &self.alpha_b) + cross(&self.omega_b, &mat3_vec(&i, &self.omega_b))
    }

    /// ω·I·ω (J, twice the rotational kinetic energy).
    fn omega_i_omega(&self, i: &Matrix3<f64>) -> T {
        let i: Matrix3<T> = mat3(i);
        self.omega_b.dot(&mat3_vec(&i, &self.omega_b))
    }

    /// A body-frame vector in the fixed frame.
    fn to_fixed(&self, v: &Vector3<T>) -> Vector3<T> {
        mat3_vec(&self.frame, v)
    }
}

/// A limb's motion: its frame (x, y, u), its rotation, and per body the centre of mass's
/// velocity and acceleration.
struct LimbMotion<T> {
    rotor: Rotor<T>,
    bodies: [(Body, bool, Vector3<T>, Vector3<T>); 2],
}

fn limb_motion<T: Scalar>(
    robot: &Robot,
    limb: usize,
    base: &Vector3<T>,
    kin: &LimbKinematics<T>,
    platform: &PlatformMotion<T>,
) -> LimbMotion<T> {
    let (pd, pdd) = platform.point(&kin.point);
    let z = Vector3::zeros();
    let d = jet3(&(kin.point - base), &pd, &pdd);
    let il = (d[0] * d[0] + d[1] * d[1] + d[2] * d[2]).sqrt().recip();
    let u = [d[0] * il, d[1] * il, d[2] * il];
    let (ex, ey) = frame_jets(limb, &u);
    let [exv, exd, exdd] = parts(&ex);
    let [eyv, eyd, eydd] = parts(&ey);
    let [uv, ud, udd] = parts(&u);
    let half = T::from_f64(0.5);
    let omega = (cross(&exv, &exd) + cross(&eyv, &eyd) + cross(&uv, &ud)) * half;
    let alpha = (cross(&exv, &exdd) + cross(&eyv, &eydd) + cross(&uv, &udd)) * half;
    let origin_p = jet3(&kin.point, &pd, &pdd);
    let origin_a = jet3(base, &z, &z);
    let bodies = limb_bodies(robot, limb).map(|(b, at_platform)| {
        let o = if at_platform { &origin_p } else { &origin_a };
        let [cx, cy, cz] = b.com_m.map(T::from_f64);
        let c: Jet3<T> = std::array::from_fn(|k| o[k] + ex[k] * cx + ey[k] * cy + u[k] * cz);
        let [_, v, a] = parts(&c);
        (b, at_platform, v, a)
    });
    LimbMotion {
        rotor: Rotor::new(Matrix3::from_columns(&[exv, eyv, uv]), &omega, &alpha),
        bodies,
    }
}

/// Limb `limb`'s part of Q_in: it depends on the limb's own anchors (`base`, and the platform
/// anchor in `kin`) and the platform's motion only.
pub(crate) fn limb_inertial_force<T: Scalar>(
    robot: &Robot,
    limb: usize,
    base: &Vector3<T>,
    kin: &LimbKinematics<T>,
    platform: &PlatformMotion<T>,
) -> Vector4<T> {
    let m = limb_motion(robot, limb, base, kin, platform);
    let u = kin.axis;
    let ey: Vector3<T> = m.rotor.frame.column(1).into_owned();
    // Both bodies turn with the limb's frame: their Euler torques add in it.
    let mut torque_b = Vector3::zeros();
    let mut at_anchor = Vector3::zeros();
    // Σ c_x·f, Σ c_y·f, Σ c_z·f over the bodies: (∂x/∂u)ᵀ and (∂y/∂u)ᵀ are linear.
    let (mut sx, mut sy, mut sz) = (Vector3::zeros(), Vector3::zeros(), Vector3::zeros());
    for (b, at_platform, _, a) in &m.bodies {
        let f = a * T::from_f64(b.mass_kg);
        if *at_platform {
            at_anchor += f;
        }
        sx += f * T::from_f64(b.com_m[0]);
        sy += f * T::from_f64(b.com_m[1]);
        sz += f * T::from_f64(b.com_m[2]);
        if let Some(i) = b.inertia_matrix() {
            torque_b += m.rotor.euler_torque(&i);
        }
    }
    let torque = m.rotor.to_fixed(&torque_b);
    // ω = u × u̇ + (ẋ_axis·y)·u: a torque τ does power (τ × u + (τ·u)·(∂x/∂u)ᵀ·y)·u̇.
    let (dex, dey) = frame_gradients(limb, &u, &(sx + ey * torque.dot(&u)), &sy);
    let w = dex + dey + sz + cross(&torque, &u);
    let tangential = (w - u * u.dot(&w)) / kin.length;
    kin.anchor_force(&(tangential + at_anchor))
}

fn platform_bodies(robot: &Robot, opts: &StaticsOptions) -> impl Iterator<Item = Body> {
    std::iter::once(robot.mass.platform).chain(opts.payload.then_some(robot.mass.boot))
}

/// The platform's (and the boot's, when carried) part of Q_in, which no anchor changes.
pub(crate) fn platform_inertial_force<T: Scalar>(
    robot: &Robot,
    kin: &PoseKinematics<T>,
    platform: &PlatformMotion<T>,
    opts: &StaticsOptions,
) -> Vector4<T> {
    let rotor = Rotor::new(kin.rotation, &platform.omega, &platform.alpha);
    let mut q = Vector4::zeros();
    let mut torque_b = Vector3::zeros();
    for b in platform_bodies(robot, opts) {
        let c = vec3(b.com_m);
        let (_, a) = platform.point(&(platform.origin + mat3_vec(&kin.rotation, &c)));
        q += kin.point_force(&c, &(a * T::from_f64(b.mass_kg)));
        if let Some(i) = b.inertia_matrix() {
            torque_b += rotor.euler_torque(&i);
        }
    }
    let tau = rotor.to_fixed(&torque_b);
    q + Vector4::new(T::zero(), T::zero(), tau.y, kin.normal().dot(&tau))
}

/// Q_in, the generalized inertial force (N, N, N·m, N·m), at `kin`'s pose moving with ẋ =
/// `rate` and ẍ = `accel`.
pub fn inertial_forces<T: Scalar>(
    robot: &Robot,
    kin: &PoseKinematics<T>,
    rate: &Vector4<T>,
    accel: &Vector4<T>,
    opts: &StaticsOptions,
) -> Vector4<T> {
    let platform = PlatformMotion::new(kin, rate, accel);
    let mut q = platform_inertial_force(robot, kin, &platform, opts);
    for i in 0..4 {
        q += limb_inertial_force(robot, i, &kin.base_anchors[i], &kin.limb(i), &platform);
    }
    q
}

/// Kinetic energy T of every moving body (J) at `kin`'s pose moving with ẋ = `rate`:
/// Σ ½·m·|v_c|² + ½·ω·I·ω.
pub fn kinetic_energy<T: Scalar>(
    robot: &Robot,
    kin: &PoseKinematics<T>,
    rate: &Vector4<T>,
    opts: &StaticsOptions,
) -> T {
    let platform = PlatformMotion::new(kin, rate, &Vector4::zeros());
    let body = |b: &Body, v: &Vector3<T>, rotor: &Rotor<T>| {
        let spin = b
            .inertia_matrix()
            .map_or(T::zero(), |i| rotor.omega_i_omega(&i));
        (v.dot(v) * T::from_f64(b.mass_kg) + spin) * T::from_f64(0.5)
    };
    let rotor = Rotor::new(kin.rotation, &platform.omega, &platform.alpha);
    let mut e = T::zero();
    for b in platform_bodies(robot, opts) {
        let c = platform.origin + mat3_vec(&kin.rotation, &vec3(b.com_m));
        e += body(&b, &platform.point(&c).0, &rotor);
    }
    for i in 0..4 {
        let m = limb_motion(robot, i, &kin.base_anchors[i], &kin.limb(i), &platform);
        for (b, _, v, _) in &m.bodies {
            e += body(b, v, &m.rotor);
        }
    }
    e
}

/// The bodies that are point masses under full dynamics (no inertia data), by name.
pub fn point_mass_bodies(robot: &Robot, opts: &StaticsOptions) -> Vec<&'static str> {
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
        (opts.payload && m.boot.inertia_kg_m2.is_none(), "boot"),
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
    use crate::statics::{
        forces_and_det, generalized_forces, potential_energy, ExternalLoad, PoseMotion,
    };
    use crate::trajectory::{builtin, Trajectory};
    use nalgebra::Vector4;

    fn full() -> StaticsOptions {
        StaticsOptions {
            friction: false,
            dynamics: Dynamics::Full,
            ..StaticsOptions::default()
        }
    }

    /// Interior instants of an exercise, away from its segment junctions (where ẍ jumps).
    fn instants(traj: &Trajectory, n: usize) -> Vec<f64> {
        let junctions = traj.junction_times();
        (1..n)
            .map(|k| traj.duration() * k as f64 / n as f64 + 0.0137)
            .filter(|t| *t < traj.duration() - 1e-3)
            .filter(|t| junctions.iter().all(|j| (j - t).abs() > 1e-2))
            .collect()
    }

    #[test]
    fn at_rest_full_dynamics_is_the_quasi_static_model_to_the_bit() {
        let m = Model::preset("cf1").unwrap();
        let k = m.kinematics(&Vector4::new(0.02, 0.71, 0.1, -0.05));
        let rest = PoseMotion::steady(Vector4::zeros());
        let q = inertial_forces(m.robot(), &k, &rest.rate, &rest.acceleration, &full());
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
        assert_eq!(kinetic_energy(m.robot(), &k, &rest.rate, &quasi), 0.0);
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
                    kinetic_energy(m.robot(), &k, &s.velocity, &opts),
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
        let opts = full();
        for t in instants(&traj, 7) {
            let s = traj.state(t).unwrap();
            let k = m.kinematics(&s.pose);
            let motion = PlatformMotion::new(&k, &s.velocity, &s.acceleration);
            let q = platform_inertial_force(robot, &k, &motion, &opts);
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
        let opts = full();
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
        let q = inertial_forces(&robot, &k, &rate, &accel, &opts);
        assert!(q.amax() < 1e-15, "{q:?}");
        let real = inertial_forces(m.robot(), &k, &rate, &accel, &opts);
        assert!(real.amax() > 1e-3, "the limbs swing: {real:?}");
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
