//! Reconfiguration design: the problem of the paper's section 4, local solvers, multistart with
//! dense verification, and the two-stage study.

pub mod optimize;
pub mod problem;
pub mod solver;
pub mod space;

pub use optimize::{optimize, OptimizeOptions, OptimizeOutcome, Violation};
pub use problem::{ConstraintKind, DesignProblem, ProblemValues, CONSTRAINTS_PER_POINT};
pub use solver::{solver_by_name, Cobyla, LocalResult, LocalSolver, Slsqp, SOLVER_NAMES};
pub use space::{DesignSpace, Variables};
pub mod study;
pub use study::{run_study, MobileRule, StudyResults, StudySetup};
