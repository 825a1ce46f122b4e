//! Workflows that combine the design problem, hole searches and certificates: the paper's
//! two-stage study (with its catalogue row), the whole answer of a hole search (with its
//! continuous bound, builds and certificate), new holes to bore, and the fewest layouts for a
//! session. [`crate::design`] and [`crate::holes`] stay independent of each other; only this
//! layer uses both.

pub mod holes_answer;
pub mod plan;
pub mod study;
pub mod suggest;

pub use holes_answer::{answer, AnswerOptions, HolesAnswer};
pub use plan::{plan, Plan, PlanGroup};
pub use study::{
    run_study, ExerciseResult, MobileChoice, MobileRule, StudyProgress, StudyResults,
    StudySettings, StudySetup, DEFAULT_STUDY_STARTS,
};
pub use suggest::{suggest, NewHole, Suggestion, MAX_NEW_HOLES, MAX_SUGGEST_LAYOUTS};
