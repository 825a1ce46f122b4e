//! Reconfiguring on real holes: hole catalogues, the exact best layout of a catalogue for an
//! exercise, and exact covers. What combines a search with the continuous optimum, certificates
//! or new holes (`pkm holes`' whole answer, suggest, plan) lives in [`crate::workflow`].

pub mod catalogue;
pub mod cover;
pub mod search;

pub(crate) use catalogue::default_grid_for;
pub use catalogue::{default_grid, Catalogue, Extent, Hole, Platform, Slot, SLOTS};
pub use search::{
    feasible_layouts, search, search_candidates, verify, Candidates, CoupledCounts, HoleLayout,
    HoleOptions, HoleSearch, LimbPrune, UsedHole, DEFAULT_MAX_EXAMINED,
    EXAMINED_LAYOUT_OVERHEAD_SAMPLES, EXAMINED_SAMPLES_PER_S,
};
