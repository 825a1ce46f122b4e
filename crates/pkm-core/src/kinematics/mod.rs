//! The pose and its closed-form inverse kinematics: limb vectors, lengths, the forward
//! Jacobian Φx and the joint angles. Forward kinematics, which needs a [`crate::Model`], is in
//! [`crate::forward`].

pub mod ik;

pub use ik::{
    actuator_accelerations, jacobian_rate, lengths, rotation, LimbKinematics, Pose, PoseFrame,
    PoseKinematics,
};

/// A pose for a person: `xm = … m, zm = … m, θ = …°, ψ = …°` (lengths to `digits` decimals).
pub fn describe_pose(p: &[f64; 4], digits: usize) -> String {
    use crate::text::fixed;
    format!(
        "xm = {} m, zm = {} m, θ = {}°, ψ = {}°",
        fixed(p[0], digits),
        fixed(p[1], digits),
        fixed(p[2].to_degrees(), 2),
        fixed(p[3].to_degrees(), 2)
    )
}
