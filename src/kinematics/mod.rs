//! Inverse kinematics, the forward Jacobian Φx and forward kinematics.

pub mod fk;
pub mod ik;

pub use fk::{FkOptions, FkSolution, TrackedStep};
pub use ik::{actuator_accelerations, jacobian_rate, lengths, rotation, Pose, PoseKinematics};

use crate::error::{Error, Result};
use crate::robot::Geometry;

/// Smallest limb length accepted at a pose (m): below it the limb axis is undefined.
pub const MIN_LIMB_LENGTH_M: f64 = 1e-6;

/// Reject poses that are not finite or that collapse a limb; names the coordinate at fault.
pub fn check_pose(geometry: &Geometry, pose: &Pose) -> Result<PoseKinematics> {
    for (v, name) in pose.iter().zip(["xm", "zm", "theta", "psi"]) {
        if !v.is_finite() {
            return Err(Error::input(format!(
                "pose {name}: {v} is not a finite number"
            )));
        }
    }
    let k = PoseKinematics::new(geometry, pose);
    for i in 0..4 {
        if k.lengths[i].is_nan() || k.lengths[i] < MIN_LIMB_LENGTH_M {
            return Err(Error::input(format!(
                "pose ({}, {}, {}, {}) puts limb {}'s platform anchor on its base anchor",
                pose[0],
                pose[1],
                pose[2],
                pose[3],
                i + 1
            )));
        }
    }
    Ok(k)
}
