//! Everything the tool reports about one pose of one layout: the shared evaluation that `pkm
//! pose`, the trajectory check and the optimizer's verification read.

use crate::error::Result;
use crate::kinematics::{check_pose, Pose};
use crate::robot::{Geometry, Robot};
use crate::singularity::{ots_index, OtsIndex, NEAR_SINGULAR_DET, NEAR_SINGULAR_OTS_DEG};
use crate::statics::{actuator_forces, actuator_powers, ExternalLoad, StaticsOptions};
use nalgebra::{Matrix4, Vector4};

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
    /// Base universal-joint angles (q_i1, q_i2) of limbs 1-3 and q41 of limb 4 (deg).
    pub base_joint_angles_deg: ([[f64; 2]; 3], f64),
    /// Actuator velocities q̇ (m/s).
    pub actuator_velocities: Vector4<f64>,
    /// Quasi-static actuator forces (N); `None` at an exactly singular pose.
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
        let k = check_pose(geometry, pose)?;
        let det = k.jacobian.determinant();
        let qdot = k.jacobian * pose_rate;
        let forces = if det == 0.0 {
            None
        } else {
            actuator_forces(robot, &k, pose_rate, load, opts)
                .filter(|f| f.iter().all(|v| v.is_finite()))
        };
        let (ups, q41) = k.base_joint_angles();
        Ok(PoseEvaluation {
            pose: *pose,
            lengths: k.lengths,
            jacobian: k.jacobian,
            det,
            ots: ots_index(&k.jacobian),
            joint_angles_deg: k.joint_angles().map(f64::to_degrees),
            base_joint_angles_deg: (ups.map(|a| a.map(f64::to_degrees)), q41.to_degrees()),
            actuator_velocities: qdot,
            powers: forces.map(|f| actuator_powers(&f, &qdot)),
            forces,
        })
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
