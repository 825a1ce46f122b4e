//! Closed-form inverse kinematics and the analytic forward Jacobian Φx.
//!
//! For a pose `x = (xm, zm, θ, ψ)` the platform origin is O = (xm, 0, zm), its rotation
//! R = Ry(θ)·Rz(ψ), and each actuator's length is `q_i = |O + R·P_i − A_i|` (the paper's eq. 1).
//! Row i of Φx = ∂q/∂x is `u_iᵀ·∂(O + R·P_i)/∂x`, with u_i the unit limb axis.

use crate::linalg::{mat3_vec, mat4_vec, norm3};
use crate::robot::Geometry;
use crate::scalar::Scalar;
use nalgebra::{Matrix3, Matrix3x4, Matrix4, Vector3, Vector4};

/// A platform pose (xm, zm, θ, ψ) in m and rad.
pub type Pose<T = f64> = Vector4<T>;

/// The platform rotation R = Ry(θ)·Rz(ψ).
pub fn rotation<T: Scalar>(theta: T, psi: T) -> Matrix3<T> {
    rotation_and_derivatives(theta, psi)[0]
}

/// R and its partial derivatives ∂R/∂θ, ∂R/∂ψ, in closed form (R = Ry(θ)·Rz(ψ)).
#[inline]
fn rotation_and_derivatives<T: Scalar>(theta: T, psi: T) -> [Matrix3<T>; 3] {
    let (st, ct) = theta.sin_cos();
    let (sp, cp) = psi.sin_cos();
    let z = T::zero();
    let r = Matrix3::new(ct * cp, -ct * sp, st, sp, cp, z, -st * cp, st * sp, ct);
    let dr_dtheta = Matrix3::new(-st * cp, st * sp, ct, z, z, z, -ct * cp, ct * sp, -st);
    let dr_dpsi = Matrix3::new(-ct * sp, -ct * cp, z, cp, -sp, z, st * sp, st * cp, z);
    [r, dr_dtheta, dr_dpsi]
}

/// What a pose alone fixes, whatever the layout: the platform rotation and its derivatives.
#[derive(Debug, Clone, Copy)]
pub struct PoseFrame<T = f64> {
    /// The pose (xm, zm, θ, ψ).
    pub pose: Pose<T>,
    /// Platform rotation R.
    pub rotation: Matrix3<T>,
    /// ∂R/∂θ.
    pub rotation_dtheta: Matrix3<T>,
    /// ∂R/∂ψ.
    pub rotation_dpsi: Matrix3<T>,
}

/// One limb's part of the inverse kinematics: everything that depends on its own two anchors
/// only (the row of Φx among them), so that a search over holes computes each limb once per
/// anchor pair and pose.
#[derive(Debug, Clone, Copy)]
pub struct LimbKinematics<T = f64> {
    /// The platform anchor in the fixed frame, O + R·P.
    pub point: Vector3<T>,
    /// Unit limb axis u, from the base anchor towards the platform.
    pub axis: Vector3<T>,
    /// Actuator length q (m).
    pub length: T,
    /// The limb's row of Φx: (u_x, u_z, u·∂p/∂θ, u·∂p/∂ψ).
    pub row: [T; 4],
    /// ∂(O + R·P)/∂θ (fixed frame).
    pub anchor_dtheta: Vector3<T>,
    /// ∂(O + R·P)/∂ψ (fixed frame).
    pub anchor_dpsi: Vector3<T>,
}

impl<T: Scalar> PoseFrame<T> {
    /// The frame of `pose`.
    #[inline]
    pub fn new(pose: &Pose<T>) -> Self {
        let [rotation, rotation_dtheta, rotation_dpsi] = rotation_and_derivatives(pose[2], pose[3]);
        PoseFrame {
            pose: *pose,
            rotation,
            rotation_dtheta,
            rotation_dpsi,
        }
    }

    /// The platform normal n = R·e_z = (sin θ, 0, cos θ).
    pub fn normal(&self) -> Vector3<T> {
        self.rotation.column(2).into_owned()
    }

    /// The kinematics of a limb from base anchor `a` (fixed frame) to platform anchor `p`
    /// (platform frame).
    #[inline]
    pub fn limb(&self, a: &Vector3<T>, p: &Vector3<T>) -> LimbKinematics<T> {
        let origin = Vector3::new(self.pose[0], T::zero(), self.pose[1]);
        let point = origin + mat3_vec(&self.rotation, p);
        let d = point - a;
        let length = norm3(&d);
        let axis = d / length;
        let anchor_dtheta = mat3_vec(&self.rotation_dtheta, p);
        let anchor_dpsi = mat3_vec(&self.rotation_dpsi, p);
        LimbKinematics {
            point,
            axis,
            length,
            row: [
                axis.x,
                axis.z,
                axis.dot(&anchor_dtheta),
                axis.dot(&anchor_dpsi),
            ],
            anchor_dtheta,
            anchor_dpsi,
        }
    }
}

impl<T: Scalar> LimbKinematics<T> {
    /// cos of the limb's joint angle to the platform normal `n`, u·n.
    #[inline]
    pub fn cos_joint_angle(&self, n: &Vector3<T>) -> T {
        self.axis.dot(n)
    }

    /// `vᵀ·∂(O + R·P)/∂x`: the generalized force of a fixed-frame force v at the anchor.
    #[inline]
    pub fn anchor_force(&self, v: &Vector3<T>) -> Vector4<T> {
        Vector4::new(
            v.x,
            v.z,
            v.dot(&self.anchor_dtheta),
            v.dot(&self.anchor_dpsi),
        )
    }
}

/// Everything the inverse kinematics of one pose yields: the per-evaluation workspace that the
/// singularity indices and the statics read from.
#[derive(Debug, Clone, Copy)]
pub struct PoseKinematics<T = f64> {
    /// The pose (xm, zm, θ, ψ).
    pub pose: Pose<T>,
    /// Platform rotation R.
    pub rotation: Matrix3<T>,
    /// ∂R/∂θ.
    pub rotation_dtheta: Matrix3<T>,
    /// ∂R/∂ψ.
    pub rotation_dpsi: Matrix3<T>,
    /// Base anchors A_i (fixed frame).
    pub base_anchors: [Vector3<T>; 4],
    /// Platform anchors P_i (platform frame).
    pub platform_anchors: [Vector3<T>; 4],
    /// Platform anchors in the fixed frame, O + R·P_i.
    pub platform_points: [Vector3<T>; 4],
    /// Actuator lengths q13, q23, q33, q42 (m).
    pub lengths: Vector4<T>,
    /// Unit limb axes u_i, from A_i towards the platform.
    pub axes: [Vector3<T>; 4],
    /// ∂(O + R·P_i)/∂θ of each platform anchor (fixed frame).
    pub anchor_dtheta: [Vector3<T>; 4],
    /// ∂(O + R·P_i)/∂ψ of each platform anchor (fixed frame).
    pub anchor_dpsi: [Vector3<T>; 4],
    /// Forward Jacobian Φx = ∂q/∂x (rows: limbs; columns: xm, zm, θ, ψ).
    pub jacobian: Matrix4<T>,
}

impl<T: Scalar> PoseKinematics<T> {
    /// Solve the inverse kinematics of `pose` for `geometry`.
    ///
    /// A limb of zero length (platform anchor on its base anchor) has no axis; callers at the
    /// f64 boundary reject such poses with [`crate::Model::checked_kinematics`].
    pub fn new(geometry: &Geometry<T>, pose: &Pose<T>) -> Self {
        Self::from_anchors(&geometry.base_anchors(), &geometry.platform_anchors(), pose)
    }

    /// [`PoseKinematics::new`] from anchors already computed (they depend on the layout only, so
    /// a loop over many poses of one layout computes them once).
    #[inline]
    pub fn from_anchors(
        base_anchors: &[Vector3<T>; 4],
        platform_anchors: &[Vector3<T>; 4],
        pose: &Pose<T>,
    ) -> Self {
        let frame = PoseFrame::new(pose);
        // Written out: array::from_fn's and map's closures are not always inlined, and the four
        // limbs' sqrt/div chains then cannot overlap.
        let limb = |i: usize| frame.limb(&base_anchors[i], &platform_anchors[i]);
        let limbs: [LimbKinematics<T>; 4] = [limb(0), limb(1), limb(2), limb(3)];
        PoseKinematics {
            pose: *pose,
            rotation: frame.rotation,
            rotation_dtheta: frame.rotation_dtheta,
            rotation_dpsi: frame.rotation_dpsi,
            base_anchors: *base_anchors,
            platform_anchors: *platform_anchors,
            platform_points: limbs.map(|l| l.point),
            lengths: Vector4::from_fn(|i, _| limbs[i].length),
            axes: limbs.map(|l| l.axis),
            anchor_dtheta: limbs.map(|l| l.anchor_dtheta),
            anchor_dpsi: limbs.map(|l| l.anchor_dpsi),
            jacobian: Matrix4::from_fn(|i, c| limbs[i].row[c]),
        }
    }

    /// Limb `i`'s part of the kinematics (0-based).
    pub fn limb(&self, i: usize) -> LimbKinematics<T> {
        LimbKinematics {
            point: self.platform_points[i],
            axis: self.axes[i],
            length: self.lengths[i],
            row: [0, 1, 2, 3].map(|c| self.jacobian[(i, c)]),
            anchor_dtheta: self.anchor_dtheta[i],
            anchor_dpsi: self.anchor_dpsi[i],
        }
    }

    /// The platform normal n = R·e_z = (sin θ, 0, cos θ).
    pub fn normal(&self) -> Vector3<T> {
        self.rotation.column(2).into_owned()
    }

    /// ∂W/∂x (3×4) of the fixed-frame position W = O + R·p of a platform-frame point p.
    pub fn point_jacobian(&self, p: &Vector3<T>) -> Matrix3x4<T> {
        let z = T::zero();
        let o = T::one();
        let dt = mat3_vec(&self.rotation_dtheta, p);
        let dp = mat3_vec(&self.rotation_dpsi, p);
        Matrix3x4::new(o, z, dt.x, dp.x, z, z, dt.y, dp.y, z, o, dt.z, dp.z)
    }

    /// `vᵀ·∂W/∂x` for W = O + R·p (a platform-frame point p): the generalized force of a
    /// fixed-frame force v applied at p. Cheaper than forming [`Self::point_jacobian`].
    pub fn point_force(&self, p: &Vector3<T>, v: &Vector3<T>) -> Vector4<T> {
        Vector4::new(
            v.x,
            v.z,
            v.dot(&mat3_vec(&self.rotation_dtheta, p)),
            v.dot(&mat3_vec(&self.rotation_dpsi, p)),
        )
    }

    /// `vᵀ·∂(O + R·P_i)/∂x` for platform anchor i.
    pub fn anchor_force(&self, i: usize, v: &Vector3<T>) -> Vector4<T> {
        self.limb(i).anchor_force(v)
    }

    /// ∂ω/∂ẋ (3×4): the platform's angular velocity is ω = θ̇·e_y + ψ̇·n.
    pub fn angular_jacobian(&self) -> Matrix3x4<T> {
        let n = self.normal();
        let z = T::zero();
        Matrix3x4::new(z, z, z, n.x, z, z, T::one(), n.y, z, z, z, n.z)
    }

    /// Actuator velocities q̇ = Φx·ẋ.
    pub fn actuator_velocities(&self, pose_rate: &Pose<T>) -> Vector4<T> {
        mat4_vec(&self.jacobian, pose_rate)
    }

    /// cos α_j = u_j·n of each limb: the smooth form of the joint-angle constraint (22).
    pub fn cos_joint_angles(&self) -> [T; 4] {
        let n = self.normal();
        let [a, b, c, d] = &self.axes;
        [a.dot(&n), b.dot(&n), c.dot(&n), d.dot(&n)]
    }

    /// Universal-joint angles at the base: (q_i1, q_i2) of limbs 1-3 and q41 of limb 4 (rad),
    /// from u = (cos q1·sin q2, −cos q2, sin q1·sin q2) and u4 = (−sin q41, 0, cos q41).
    pub fn base_joint_angles(&self) -> ([[T; 2]; 3], T) {
        let ups = [0, 1, 2].map(|i| {
            let u = self.axes[i];
            let s = (u.x * u.x + u.z * u.z).sqrt();
            [u.z.atan2(u.x), s.atan2(-u.y)]
        });
        let u4 = self.axes[3];
        (ups, (-u4.x).atan2(u4.z))
    }
}

/// Actuator lengths of a pose, q(x).
pub fn lengths<T: Scalar>(geometry: &Geometry<T>, pose: &Pose<T>) -> Vector4<T> {
    PoseKinematics::new(geometry, pose).lengths
}

/// The time derivative Φ̇x along the pose rate ẋ, exact (forward-mode dual numbers).
pub fn jacobian_rate(geometry: &Geometry, pose: &Pose, pose_rate: &Pose) -> Matrix4<f64> {
    use num_dual::Dual64;
    let g: Geometry<Dual64> = geometry.cast();
    let x = Pose::<Dual64>::from_fn(|i, _| Dual64::new(pose[i], pose_rate[i]));
    PoseKinematics::new(&g, &x).jacobian.map(|d| d.eps)
}

/// Actuator accelerations q̈ = Φx·ẍ + Φ̇x·ẋ.
pub fn actuator_accelerations(
    geometry: &Geometry,
    pose: &Pose,
    pose_rate: &Pose,
    pose_accel: &Pose,
) -> Vector4<f64> {
    let k = PoseKinematics::new(geometry, pose);
    mat4_vec(&k.jacobian, pose_accel)
        + mat4_vec(&jacobian_rate(geometry, pose, pose_rate), pose_rate)
}

impl PoseKinematics<f64> {
    /// Angle between each limb's axis and the platform normal (rad), the paper's α_j in (22).
    pub fn joint_angles(&self) -> [f64; 4] {
        let n = self.normal();
        let angle = |u: &Vector3<f64>| {
            let c = u.dot(&n);
            // Each inverse function where it is well conditioned (slope ≤ √2): asin of |u × n|
            // within 45° of the normal (acos loses half the digits near 0°), acos beyond.
            // Twice as fast as atan2 of the two, which the evaluation of a pose feels.
            if c.abs() >= std::f64::consts::FRAC_1_SQRT_2 {
                let a = norm3(&u.cross(&n)).min(1.0).asin();
                if c > 0.0 {
                    a
                } else {
                    std::f64::consts::PI - a
                }
            } else {
                c.acos()
            }
        };
        let [a, b, c, d] = &self.axes;
        [angle(a), angle(b), angle(c), angle(d)]
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::robot::Geometry;

    #[test]
    fn lengths_rotation_and_jacobian_rows() {
        let g = Geometry::preset("cf1").unwrap();
        let x = Pose::new(0.03, 0.71, 0.2, -0.1);
        let k = PoseKinematics::new(&g, &x);
        // R = Ry(θ)·Rz(ψ) is a rotation whose third column is the normal (sin θ, 0, cos θ).
        assert!((k.rotation.transpose() * k.rotation - Matrix3::identity()).amax() < 1e-15);
        assert!((k.normal() - Vector3::new(0.2f64.sin(), 0.0, 0.2f64.cos())).amax() < 1e-15);
        // Limb 4 hinges at (R4, 0, 0) on the platform origin.
        assert!((k.lengths[3] - (0.03f64 - 0.15).hypot(0.71)).abs() < 1e-15);
        // Row i of Φx is ∂q_i/∂x: central differences.
        for c in 0..4 {
            let h = 1e-7;
            let mut e = Pose::zeros();
            e[c] = h;
            let fd = (lengths(&g, &(x + e)) - lengths(&g, &(x - e))) / (2.0 * h);
            assert!((fd - k.jacobian.column(c)).amax() < 1e-7, "column {c}");
        }
        // Joint angles: the angle form and the cos form agree; sine and cosine both.
        for ((a, c), u) in k
            .joint_angles()
            .iter()
            .zip(k.cos_joint_angles())
            .zip(k.axes)
        {
            assert!((a.cos() - c).abs() < 1e-14);
            assert!((a.sin() - u.cross(&k.normal()).norm()).abs() < 1e-14);
        }
        assert!((actuator_accelerations(&g, &x, &Pose::zeros(), &Pose::zeros())).amax() == 0.0);
    }
}
