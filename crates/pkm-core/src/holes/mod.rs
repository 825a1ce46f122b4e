//! Reconfiguring on real holes: hole catalogues, the exact best layout of a catalogue for an
//! exercise, new holes to bore, and the fewest layouts for a session of exercises.

pub mod catalogue;
pub mod search;

pub use catalogue::{default_grid, Catalogue, Extent, Hole, Platform, Slot, SLOTS};
pub use search::{
    search, search_candidates, verify, Candidates, CoupledCounts, HoleLayout, HoleOptions,
    HoleSearch, LimbPrune, UsedHole,
};
