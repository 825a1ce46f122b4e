//! `pkm-core`: the model, the feasibility checks and the layout design of the UPV 3UPS-RPU
//! knee-rehabilitation parallel robot (2 translations + 2 rotations).
//!
//! It implements the method of *Reconfiguration of a parallel kinematic manipulator with 2T2R
//! motions for avoiding singularities through minimizing actuator forces* (Valero et al.): find
//! the anchor layout for which an exercise stays away from Type-II singularities (det Φx = 0),
//! inside the actuator strokes and joint-angle limits, with the least squared actuator forces.
//! The crate does no printing and no command-line parsing; the only files it touches are those
//! a caller names (a robot, geometry, trajectory or lab file).
//!
//! # Data flow
//!
//! robot + layout → [`Model`] → trajectory → samples → per-pose [`evaluation`] → constraints
//! ([`feasibility`], one definition with the [`Limits`]) → [`check`] (the dense verdict) or
//! [`design::DesignProblem`] → local solver → multistart and dense verification
//! ([`design::optimize()`]) → the two-stage study ([`workflow::run_study`]).
//!
//! ```
//! use pkm_core::check::{check, CheckOptions};
//! use pkm_core::design::{optimize, DesignSpace, OptimizeOptions};
//! use pkm_core::kinematics::Pose;
//! use pkm_core::statics::{ExternalLoad, StaticsOptions};
//! use pkm_core::trajectory::{builtin, dense};
//! use pkm_core::{Difficulty, Model};
//!
//! # fn main() -> pkm_core::Result<()> {
//! // The lab's robot on its default layout CF1; one pose, gravity only.
//! let cf1 = Model::preset("cf1")?;
//! let e = cf1.evaluate(
//!     &Pose::new(0.0, 0.70, 0.0, 0.0),
//!     &Pose::zeros(),
//!     &ExternalLoad::none(),
//!     &StaticsOptions::default(),
//! )?;
//! assert!((e.det - 0.0273146).abs() < 1e-6);
//!
//! // The paper's original layout CF0 on exercise Tr1: a Type-II crossing at xm = 0.
//! let cf0 = Model::preset("cf0")?;
//! let tr1 = builtin("tr1")?;
//! let samples = dense(&tr1, 0.01)?;
//! let (report, _evaluations) = check(&cf0, &tr1, &samples, &CheckOptions::of(&cf0))?;
//! assert_eq!(report.difficulties, vec![Difficulty::Singularity]);
//!
//! // The layout of least Σ F² for Tr1 (the paper's 7 variables), verified every 10 ms.
//! let options = OptimizeOptions::default().with_starts(8);
//! let best = optimize(cf0.robot(), &tr1, &DesignSpace::seven(), &options, &|| {})?;
//! assert!(best.usable() && best.check.feasible);
//! let layout = cf0.with_geometry(best.geometry)?;
//! let (again, _) = check(&layout, &tr1, &samples, &CheckOptions::of(&layout))?;
//! assert!(again.feasible);
//! # Ok(())
//! # }
//! ```
//!
//! # Numbers
//!
//! Kinematics, statics, the constraints and trajectory evaluation are written once over the
//! [`Scalar`] trait and evaluated with `f64`, with `num-dual` dual numbers (exact gradients of
//! the design problem) and with enclosures ([`interval`]: the certificates of [`certify`] and
//! every assembly mode of [`forward::fk_all`]); nothing branches on a comparison of two
//! generic numbers, and the 4×4 determinant and solve come from the adjugate ([`linalg`]).
//!
//! # Conventions
//!
//! Fixed frame Z up, base plane z = 0, gravity (0, 0, −9.81) m/s²; pose `x = (xm, zm, θ, ψ)` with
//! the platform origin at (xm, 0, zm) and rotation `R = Ry(θ)·Rz(ψ)`; actuated lengths
//! `q_i = |O + R·P_i − A_i|` (the paper's eq. 1). Every length is in metres and every angle in
//! radians unless a name says otherwise (`_deg`, `_mm`).

#![warn(missing_docs)]
#![forbid(unsafe_code)]

pub mod acceptance;
pub mod certify;
pub mod check;
pub mod design;
pub mod dynamics;
pub mod error;
pub mod evaluation;
pub mod exercise;
pub mod feasibility;
pub mod files;
pub mod forward;
pub mod holes;
pub mod interrupt;
pub mod interval;
pub mod kinematics;
pub mod linalg;
pub mod model;
pub mod prelude;
pub mod request;
pub mod robot;
pub mod scalar;
pub mod session;
pub mod singularity;
pub mod sources;
pub mod statics;
pub mod text;
pub mod trajectory;
pub mod workflow;
pub mod wrench;

pub use error::{Error, Result};
pub use feasibility::{Constraint, Difficulty, Limits};
pub use model::Model;
pub use scalar::Scalar;
