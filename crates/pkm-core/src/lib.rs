//! `pkm`: reconfiguration design of the UPV 3UPS-RPU knee-rehabilitation parallel robot.
//!
//! Data flow: robot + geometry + trajectory → samples → evaluation (kinematics, singularity
//! indices, statics) → design problem → solver → verification → report.
//!
//! Conventions (fixed frame Z up, pose `x = (xm, zm, θ, ψ)`, rotation `R = Ry(θ)·Rz(ψ)`, anchor
//! tables) are those of the project's model reference; every length is in metres and every angle
//! in radians unless a name says otherwise (`_deg`, `_mm`).

#![warn(missing_docs)]

pub mod check;
pub mod design;
pub mod error;
pub mod evaluation;
pub mod feasibility;
pub mod kinematics;
pub mod linalg;
pub mod model;
pub mod robot;
pub mod scalar;
pub mod singularity;
pub mod statics;
pub mod trajectory;

pub use error::{Error, Result};
pub use feasibility::{Constraint, Difficulty, Limits};
pub use model::Model;
pub use scalar::Scalar;
