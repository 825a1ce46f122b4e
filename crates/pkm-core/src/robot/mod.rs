//! The robot: physical description (masses, strokes, limits) and anchor geometry.

pub mod defaults;
pub mod description;
pub mod geometry;
pub mod import;
pub mod layout_changes;
pub mod presets;
pub mod seat;

pub use description::{
    Actuators, Body, Calibration, Friction, JointLimits, JointLimitsChoice, Layouts, MassModel,
    ProfileNotes, Robot, Strokes,
};
pub use geometry::{
    Design4, Design7, Geometry, GeometryReport, MobilePlatform, NamedDesign, PresetList,
    DESIGN4_NAMES, DESIGN7_BOUNDS, DESIGN7_NAMES, GEOMETRY_NAMES, GEOMETRY_PRESETS,
};
pub use layout_changes::LayoutChanges;
pub use presets::ROBOT_PRESETS;
pub use seat::{SeatPosition, SeatRange};

use crate::error::{Error, Result};

/// Parse exactly `N` comma-separated finite numbers; `what` names the option in messages.
pub fn parse_list<const N: usize>(spec: &str, what: &str) -> Result<[f64; N]> {
    let parts: Vec<&str> = spec.split(',').map(str::trim).collect();
    if parts.len() != N {
        return Err(Error::input(format!(
            "{what}: expected {N} comma-separated numbers, got {} ('{spec}')",
            parts.len()
        )));
    }
    let mut out = [0.0; N];
    for (i, p) in parts.iter().enumerate() {
        let v: f64 = p.parse().map_err(|_| {
            Error::input(format!(
                "{what}: value {} {} is not a number",
                i + 1,
                crate::error::quoted(p)
            ))
        })?;
        if !v.is_finite() {
            return Err(Error::input(format!(
                "{what}: value {} '{p}' is not a finite number",
                i + 1
            )));
        }
        out[i] = v;
    }
    Ok(out)
}
