//! Forward kinematics over a [`crate::Model`]: the pose from the actuator lengths by Newton,
//! continuation along a sequence of lengths (the paper's Figure 8), and every assembly mode by
//! interval branch-and-prune. It sits above the model; the closed-form inverse kinematics and
//! Φx ([`crate::kinematics`]) sit below it.

pub mod fk;
pub mod fk_all;

pub use fk::{Continuation, FkOptions, FkReport, FkSolution, Predictor, TrackedStep};
pub use fk_all::{all_modes, AllModes, ModeSolution, DEFAULT_FK_BOXES};
