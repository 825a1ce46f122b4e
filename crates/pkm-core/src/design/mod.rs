//! Reconfiguration design: the design space, the problem of the paper's section 4, local
//! solvers, multistart with dense verification, and the two-stage study.

pub mod optimize;
pub mod problem;
pub mod solver;
pub mod space;
pub mod study;
pub mod table;

pub use crate::robot::NamedDesign;
pub use optimize::{
    optimize, optimize_seeds, Alternative, Confidence, OptimizeOptions, OptimizeOutcome,
    SeedSpread, Violation, MAX_STARTS, MAX_VIA_POINTS,
};
pub use problem::{DesignProblem, ProblemValues};
pub use solver::{
    Cobyla, LocalResult, LocalSolver, Slsqp, SolveStatus, SolverKind, SolverSettings, SOLVER_NAMES,
};
pub use space::{DesignSpace, Variables};
pub use study::{
    paper_median_mobile, run_study, ExerciseResult, MobileChoice, MobileRule, StudyResults,
    StudySettings, StudySetup,
};
pub use table::{Cell, CellStatus, Table};
