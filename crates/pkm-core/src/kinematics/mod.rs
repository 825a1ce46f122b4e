//! Inverse kinematics, the forward Jacobian Φx and forward kinematics.

pub mod fk;
pub mod fk_all;
pub mod ik;

pub use fk::{Continuation, FkOptions, FkReport, FkSolution, Predictor, TrackedStep};
pub use fk_all::{all_modes, AllModes, ModeSolution};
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
