//! Inverse kinematics, the forward Jacobian Φx and forward kinematics.

pub mod fk;
pub mod ik;

pub use fk::{FkOptions, FkSolution, TrackedStep};
pub use ik::{actuator_accelerations, jacobian_rate, lengths, rotation, Pose, PoseKinematics};

use crate::error::{Error, Result};
use crate::robot::Geometry;

/// A pose for a person: `xm = … m, zm = … m, θ = …°, ψ = …°` (lengths to `digits` decimals).
pub fn describe_pose(p: &[f64; 4], digits: usize) -> String {
    format!(
        "xm = {:.digits$} m, zm = {:.digits$} m, θ = {:.2}°, ψ = {:.2}°",
        p[0],
        p[1],
        p[2].to_degrees(),
        p[3].to_degrees()
    )
}

/// Smallest limb length accepted at a pose (m): below it the limb axis is undefined.
pub const MIN_LIMB_LENGTH_M: f64 = 1e-6;

/// Reject poses that are not finite, that put the platform origin on or below the base plane,
/// or that collapse a limb; names the coordinate at fault.
pub fn check_pose(geometry: &Geometry, pose: &Pose) -> Result<PoseKinematics> {
    check_pose_with(
        &(geometry.base_anchors(), geometry.platform_anchors()),
        pose,
    )
}

/// [`check_pose`] with the layout's anchors already computed (base, platform).
pub fn check_pose_with(
    anchors: &([nalgebra::Vector3<f64>; 4], [nalgebra::Vector3<f64>; 4]),
    pose: &Pose,
) -> Result<PoseKinematics> {
    for (v, name) in pose.iter().zip(["xm", "zm", "theta", "psi"]) {
        if !v.is_finite() {
            return Err(Error::input(format!(
                "pose {name}: {v} is not a finite number"
            )));
        }
    }
    if pose[1] <= 0.0 {
        return Err(Error::input(format!(
            "pose zm = {} m: the platform origin must lie above the base plane (zm > 0)",
            pose[1]
        )));
    }
    let k = PoseKinematics::from_anchors(&anchors.0, &anchors.1, pose);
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
