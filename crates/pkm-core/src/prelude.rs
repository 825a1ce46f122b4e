//! What a front end needs, in one import: the requests and their answers, the acceptance gate,
//! the model and its parts, exercises, and the direct entry points behind the requests.
//!
//! ```
//! use pkm_core::prelude::*;
//!
//! # fn main() -> pkm_core::Result<()> {
//! let request = CheckRequest {
//!     model: ModelSpec::preset(RobotSpec::default(), "cf1"),
//!     exercise: ExerciseSpec::named("tr1"),
//!     ..CheckRequest::default()
//! };
//! let answer = request.run(&RunContext::new())?;
//! assert!(answer.usable);
//! assert_eq!(answer.acceptance().verdict(), Verdict::Usable);
//! # Ok(())
//! # }
//! ```

pub use crate::acceptance::{Acceptance, Reason, Stage, Verdict};
pub use crate::certify::{certify, Certificate, CertifyOptions};
pub use crate::check::{check, CheckOptions, CheckReport, MarginsAchieved, TrackReport};
pub use crate::design::{
    optimize, DesignSpace, OptimizeOptions, OptimizeOutcome, SolverKind, Violation,
};
pub use crate::error::{Error, RequestError, Result};
pub use crate::feasibility::{Constraint, Limits, Margins, Profile, Tolerance};
pub use crate::holes::{Catalogue, HoleLayout};
pub use crate::interrupt;
pub use crate::kinematics::Pose;
pub use crate::model::Model;
pub use crate::request::{
    CertifyAnswer, CertifyRequest, CheckAnswer, CheckRequest, ExerciseSpec, FkAnswer, FkRequest,
    HolesReply, HolesRequest, LimitsSpec, LoadSpec, ModelSpec, OptimizeRequest, PlanAnswer,
    PlanRequest, PoseRequest, Progress as QuestionProgress, Question, RobotSpec, RunContext,
    SamplingSpec, StudyAnswer, StudyRequest, TrackRequest,
};
pub use crate::robot::{Geometry, Robot};
pub use crate::statics::{ExternalLoad, StaticsOptions};
pub use crate::trajectory::{builtin, dense, Samples, Trajectory};
