//! Requests: each question the library answers, stated once as a serde type that holds every
//! input, default and cap, and answered through the one [`Question`] trait: `validate()` refuses
//! a bad field with a [`RequestError`] naming it (`{field, value, reason}`), `run(&RunContext)`
//! validates, then answers with the type the JSON output serializes, judged by the one
//! [`crate::acceptance`] gate, reporting its progress and stopped by its job's cancel token.
//! Front ends (the command line, Python, a server) only map their arguments into a request; a
//! request round-trips through JSON, and its JSON Schema comes from the same type.
//!
//! ```
//! use pkm_core::request::{CheckRequest, ExerciseSpec, ModelSpec, Question, RobotSpec, RunContext};
//!
//! # fn main() -> pkm_core::Result<()> {
//! let request: CheckRequest = serde_json::from_str(
//!     r#"{"model": {"geometry": "cf0"}, "exercise": {"name": "tr1"}}"#,
//! )?;
//! request.validate()?;
//! let answer = request.run(&RunContext::new())?;
//! assert!(!answer.usable);
//! assert_eq!(answer.reason.unwrap().t.map(|t| (t * 100.0).round() / 100.0), Some(2.4));
//!
//! let again = CheckRequest {
//!     model: ModelSpec::preset(RobotSpec::default(), "cf1"),
//!     exercise: ExerciseSpec::named("tr1"),
//!     ..CheckRequest::default()
//! };
//! assert!(again.run(&RunContext::new())?.usable);
//! # Ok(())
//! # }
//! ```

pub mod calibrate;
pub mod certify;
pub mod check;
pub mod exercise;
pub mod export;
pub mod fk;
pub mod holes;
pub mod optimize;
pub mod patient;
pub mod pose;
pub mod question;
pub mod reach;
pub mod seat;
pub mod session;
pub mod spec;
pub mod study;
pub mod track;

pub use crate::error::RequestError;
pub use calibrate::{CalibrateAnswer, CalibrateRequest, SessionResidual, MAX_CALIBRATION_SESSIONS};
pub use certify::{CertifyAnswer, CertifyRequest, MAX_BOXES};
pub use check::{CheckAnswer, CheckRequest, CheckVerdict, DEFAULT_BUILDS, MAX_BUILDS};
pub use exercise::{ExerciseAnswer, ExerciseRequest, OnHoles};
pub use export::{
    ExportRequest, PreparedExport, ReportRequest, DEFAULT_EXPORT_RATE_HZ, MAX_REPORT_EXERCISES,
};
pub use fk::{FkAnswer, FkFileRequest, FkRequest};
pub use holes::{
    BestLayout, HolesReply, HolesRequest, NewHoles, PlanAnswer, PlanRequest, DEFAULT_RANKING,
    HOLES_DT_RANGE_S, MAX_RANKING,
};
pub use optimize::{
    OptimizeRequest, DEFAULT_DENSE_ROUNDS, DEFAULT_MAX_EVALS, DEFAULT_SEED, DEFAULT_STARTS,
    DEFAULT_VARS, DEFAULT_VIA, MAX_DENSE_ROUNDS, MAX_EVALS, MAX_HOPS, MAX_SEEDS,
};
pub use patient::{PatientAnswer, PatientRequest};
pub use pose::{check_acceleration, check_rate, PoseRequest, MAX_ACCELERATION, MAX_RATE};
pub use question::{
    from_json, listed, AnyQuestion, Listed, Progress, Question, RunContext, CORE_QUESTIONS,
};
pub use reach::{ReachAnswer, ReachRequest, ReachTrial, DEFAULT_REACH_STEP_DEG};
pub use seat::{SeatAnswer, SeatSpec};
pub use session::{SessionFile, SessionRequest};
pub use spec::{
    catalogue_for, one_layout, one_source, wrench_set, CatalogueSpec, CatalogueText,
    ExerciseSource, ExerciseSpec, LayoutSource, LimitsSpec, LoadSpec, ModelSpec, ResolvedExercise,
    RobotSpec, SamplingSpec, DEFAULT_ROBOT, MIN_DT_S,
};
pub use study::{StudyAnswer, StudyRequest};
pub use track::{TrackRequest, DEFAULT_TRACK_TOLERANCE};
