//! Everything the tool reports about one pose of one layout: the shared evaluation that `pkm
//! pose`, the trajectory check and the optimizer's verification read.

use crate::error::Result;
use crate::kinematics::{check_pose_with, Pose};
use crate::robot::{Geometry, Robot};
use crate::singularity::{ots_index, OtsIndex, NEAR_SINGULAR_DET, NEAR_SINGULAR_OTS_DEG};
use crate::statics::{actuator_powers, forces_and_det, ExternalLoad, StaticsOptions};
use nalgebra::{Matrix4, Vector3, Vector4};

/// Below this ratio of |det Φx| to Hadamard's bound (the product of the row norms) a pose counts
/// as numerically singular and its forces as undefined.
pub const SINGULAR_RATIO: f64 = 1e-12;

/// The evaluation of one pose (f64).
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct PoseEvaluation {
    /// The pose (m, rad).
    pub pose: Pose,
    /// Actuator lengths q (m).
    pub lengths: Vector4<f64>,
    /// Forward Jacobian Φx.
    pub jacobian: Matrix4<f64>,
    /// det Φx.
    pub det: f64,
    /// OTS angle index.
    pub ots: OtsIndex,
    /// Angle of each limb to the platform normal (deg).
    pub joint_angles_deg: [f64; 4],
    /// Unit limb axes u_i (fixed frame).
    pub axes: [Vector3<f64>; 4],
    /// Actuator velocities q̇ (m/s).
    pub actuator_velocities: Vector4<f64>,
    /// Quasi-static actuator forces (N); `None` at a numerically singular pose.
    pub forces: Option<Vector4<f64>>,
    /// Actuator powers f·q̇ (W); `None` with the forces.
    pub powers: Option<Vector4<f64>>,
}

impl PoseEvaluation {
    /// Evaluate `pose` moving at `pose_rate` under `load`.
    pub fn new(
        robot: &Robot,
        geometry: &Geometry,
        pose: &Pose,
        pose_rate: &Pose,
        load: &ExternalLoad,
        opts: &StaticsOptions,
    ) -> Result<Self> {
        let anchors = (geometry.base_anchors(), geometry.platform_anchors());
        Self::with_anchors(robot, &anchors, pose, pose_rate, load, opts)
    }

    /// [`PoseEvaluation::new`] with the layout's anchors (base, platform) already computed, for
    /// loops over many poses of one layout.
    pub fn with_anchors(
        robot: &Robot,
        anchors: &([Vector3<f64>; 4], [Vector3<f64>; 4]),
        pose: &Pose,
        pose_rate: &Pose,
        load: &ExternalLoad,
        opts: &StaticsOptions,
    ) -> Result<Self> {
        let k = check_pose_with(anchors, pose)?;
        let qdot = k.jacobian * pose_rate;
        let (det, forces) = forces_and_det(robot, &k, pose_rate, load, opts);
        // Numerically singular (|det| tiny against Hadamard's bound): forces are undefined there.
        // The rows of Φx are short (unit limb axes, lever arms under a metre): only a tiny det
        // needs the bound.
        let singular = det.abs() < 1e-9
            && det.abs()
                <= SINGULAR_RATIO * (0..4).map(|i| k.jacobian.row(i).norm()).product::<f64>();
        let forces = forces.filter(|f| !singular && f.iter().all(|v| v.is_finite()));
        Ok(PoseEvaluation {
            pose: *pose,
            lengths: k.lengths,
            jacobian: k.jacobian,
            det,
            ots: ots_index(&k.jacobian),
            joint_angles_deg: k.joint_angles().map(f64::to_degrees),
            axes: k.axes,
            actuator_velocities: qdot,
            powers: forces.map(|f| actuator_powers(&f, &qdot)),
            forces,
        })
    }

    /// Base universal-joint angles (q_i1, q_i2) of limbs 1-3 and q41 of limb 4 (deg), from the
    /// limb axes u = (cos q1·sin q2, −cos q2, sin q1·sin q2) and u4 = (−sin q41, 0, cos q41).
    pub fn base_joint_angles_deg(&self) -> ([[f64; 2]; 3], f64) {
        let ups = [0, 1, 2].map(|i| {
            let u = self.axes[i];
            let s = u.x.hypot(u.z);
            [u.z.atan2(u.x).to_degrees(), s.atan2(-u.y).to_degrees()]
        });
        let u4 = self.axes[3];
        (ups, (-u4.x).atan2(u4.z).to_degrees())
    }

    /// The lab controller's near-singular test: |det Φx| < 0.015 or OTS angle < 2°.
    pub fn near_singular(&self) -> bool {
        self.det.abs() < NEAR_SINGULAR_DET || self.ots.min_deg < NEAR_SINGULAR_OTS_DEG
    }

    /// Per limb: how far the length lies outside its stroke (m; negative below, positive above,
    /// 0 inside).
    pub fn stroke_excess(&self, robot: &Robot) -> [f64; 4] {
        std::array::from_fn(|i| {
            let q = self.lengths[i];
            let lo = robot.strokes.min_length_m[i];
            let hi = robot.strokes.max_length(i);
            if q < lo {
                q - lo
            } else if q > hi {
                q - hi
            } else {
                0.0
            }
        })
    }

    /// Per limb: how far the joint angle exceeds its limit (deg, 0 when within).
    pub fn angle_excess(&self, robot: &Robot) -> [f64; 4] {
        std::array::from_fn(|i| {
            (self.joint_angles_deg[i] - robot.joint_limits.max_angle_deg[i]).max(0.0)
        })
    }
}
