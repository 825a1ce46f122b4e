//! Reconfiguring on real holes: hole catalogues, the exact best layout of a catalogue for an
//! exercise, new holes to bore, and the fewest layouts for a session of exercises.

pub mod answer;
pub mod catalogue;
pub mod cover;
pub mod plan;
pub mod search;
pub mod suggest;

pub use answer::{answer, AnswerOptions, HolesAnswer};
pub use catalogue::{
    default_grid, default_grid_for, Catalogue, Extent, Hole, Platform, Slot, SLOTS,
};
pub use plan::{plan, Plan, PlanGroup};
pub use search::{
    describe_layout, feasible_layouts, feasible_layouts_bounded, search, search_candidates, verify,
    Candidates, CoupledCounts, HoleLayout, HoleOptions, HoleSearch, LimbPrune, UsedHole,
};
pub use suggest::{suggest, NewHole, Suggestion, MAX_NEW_HOLES, MAX_SUGGEST_LAYOUTS};
