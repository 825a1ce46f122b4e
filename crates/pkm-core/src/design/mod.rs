//! Reconfiguration design: the design space, the problem of the paper's section 4, local
//! solvers, and multistart with dense verification. What combines a design with catalogues and
//! certificates (the two-stage study) lives in [`crate::workflow`].

pub mod optimize;
pub mod problem;
pub mod solver;
pub mod space;

pub use crate::robot::NamedDesign;
pub use optimize::{
    optimize, optimize_seeds, Alternative, AlternativeSettings, Confidence, MultistartSettings,
    OptimizeOptions, OptimizeOutcome, ProblemSettings, SeedSpread, VerificationSettings, Violation,
    MAX_ANGLE_CORNERS, MAX_STARTS, MAX_VIA_POINTS,
};
pub use problem::{DesignProblem, Objective, ProblemValues, SMOOTH_MAX_WIDTH_N};
pub use solver::{
    Cobyla, LocalResult, LocalSolver, Slsqp, SolveStatus, SolverKind, SolverSettings, SOLVER_NAMES,
};
pub use space::{DesignSpace, Variables};
