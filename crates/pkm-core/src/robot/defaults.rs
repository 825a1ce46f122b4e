//! What a robot file that leaves out a section gets: the 3UPS-RPU's hole configurations and
//! actuator capacity, and the lab controller's force-to-voltage factors they come from. Both
//! the file format ([`super::description`]) and the presets ([`super::presets`]) use these.

use super::description::{Actuators, Layouts};
use super::geometry::HOLE_CONFIGS;

/// Newtons per volt of the lab controller's force command, limbs 1-4.
pub const LAB_NEWTON_PER_VOLT: [f64; 4] = [28.4628, 28.4628, 28.4628, 246.6779];

/// The lab controller's clamp on the actuator command (V).
pub const LAB_COMMAND_CLAMP_V: f64 = 5.0;

/// The actuator capacity the controller's clamp gives (N): 142.3 N on limbs 1-3, 1233.4 N on
/// limb 4.
pub(crate) fn lab_capacity_n() -> [f64; 4] {
    LAB_NEWTON_PER_VOLT.map(|k| k * LAB_COMMAND_CLAMP_V)
}

pub(crate) const SOURCE: &str =
    "the lab controller's config_params.yaml (src/pr_bringup/config of the lab's \
                      ROS 2 repository)";

/// The 3UPS-RPU's hole configurations CF0-CF8 (default CF1, the lab's; the optimizer starts
/// from CF0, the paper's original layout (25)).
pub(crate) fn upv_3ups_rpu_layouts() -> Layouts {
    Layouts {
        default: "cf1".into(),
        design_start: "cf0".into(),
        hole_configs_deg: HOLE_CONFIGS
            .iter()
            .map(|(n, v)| (n.to_string(), *v))
            .collect(),
        design_bounds: None,
        note: format!("CF0 is the paper's original layout (25); CF1-CF8 as in {SOURCE}"),
    }
}

/// The 3UPS-RPU's actuator capacity: the controller's force-to-voltage factors and its clamp.
pub(crate) fn upv_3ups_rpu_actuators() -> Option<Actuators> {
    Some(Actuators {
        capacity_n: lab_capacity_n(),
        verified: true,
        note: format!(
            "the controller's force-to-voltage factors 28.4628 N/V (limbs 1-3) and 246.6779 N/V \
             (limb 4) with its ±5 V clamp, in {SOURCE}"
        ),
    })
}
