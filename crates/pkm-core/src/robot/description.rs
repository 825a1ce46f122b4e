//! The robot's physical description: strokes, joint-angle limits, masses, friction, gravity.
//!
//! It is read from TOML (units in every key name) or taken from a built-in preset. The
//! description is immutable; per-evaluation state lives in the kinematics and statics workspaces.

use crate::error::{Error, Result};
use crate::robot::Geometry;
use serde::{Deserialize, Serialize};

/// A rigid body's mass, centre of mass and (optionally) inertia, in its own frame.
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize, schemars::JsonSchema)]
#[serde(deny_unknown_fields)]
pub struct Body {
    /// Mass (kg).
    pub mass_kg: f64,
    /// Centre of mass in the body's frame (m).
    pub com_m: [f64; 3],
    /// Inertia tensor about the centre of mass, in the body's frame axes: the entries Ixx, Ixy,
    /// Ixz, Iyy, Iyz, Izz (kg·m², in the lab's order; Ixy is the tensor's entry, as in URDF).
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub inertia_kg_m2: Option<[f64; 6]>,
}

impl Body {
    /// A body with mass and centre of mass, and no inertia data.
    pub const fn point(mass_kg: f64, com_m: [f64; 3]) -> Body {
        Body {
            mass_kg,
            com_m,
            inertia_kg_m2: None,
        }
    }

    /// From the lab's ten numbers: m, cx, cy, cz, Ixx, Ixy, Ixz, Iyy, Iyz, Izz.
    pub const fn from_lab(p: [f64; 10]) -> Body {
        Body {
            mass_kg: p[0],
            com_m: [p[1], p[2], p[3]],
            inertia_kg_m2: Some([p[4], p[5], p[6], p[7], p[8], p[9]]),
        }
    }

    /// The inertia tensor about the centre of mass as a symmetric 3×3 matrix (kg·m²).
    pub fn inertia_matrix(&self) -> Option<nalgebra::Matrix3<f64>> {
        self.inertia_kg_m2.map(|[xx, xy, xz, yy, yz, zz]| {
            nalgebra::Matrix3::new(xx, xy, xz, xy, yy, yz, xz, yz, zz)
        })
    }
}

/// Check one body: finite numbers, a positive mass, and an inertia tensor that is positive
/// semi-definite (to round-off of the data: eigenvalues ≥ −1e-6 kg·m²) with its principal moments
/// obeying the triangle inequality a rigid body needs.
fn validate_body(name: &str, b: &Body) -> Result<()> {
    if !(b.mass_kg.is_finite() && b.mass_kg > 0.0) {
        return Err(Error::input(format!(
            "field {name}.mass_kg: must be a positive number of kg, got {}",
            b.mass_kg
        )));
    }
    for (k, c) in b.com_m.iter().enumerate() {
        if !c.is_finite() {
            return Err(Error::input(format!(
                "field {name}.com_m[{k}]: {c} is not a finite number"
            )));
        }
    }
    if let Some(i) = b.inertia_kg_m2 {
        if let Some(k) = i.iter().position(|v| !v.is_finite()) {
            return Err(Error::input(format!(
                "field {name}.inertia_kg_m2[{k}]: {} is not a finite number",
                i[k]
            )));
        }
        let m = b.inertia_matrix().unwrap_or_else(nalgebra::Matrix3::zeros);
        let eig = m.symmetric_eigenvalues();
        let least = eig.min();
        if least < -INERTIA_TOL_KG_M2 {
            return Err(Error::input(format!(
                "field {name}.inertia_kg_m2: not positive semi-definite (an eigenvalue is {least:.3e} kg·m²): [Ixx, Ixy, Ixz, Iyy, Iyz, Izz] = {i:?}"
            )));
        }
        let mut p = [eig[0], eig[1], eig[2]];
        p.sort_by(f64::total_cmp);
        if p[0] + p[1] < p[2] - INERTIA_TOL_KG_M2 {
            return Err(Error::input(format!(
                "field {name}.inertia_kg_m2: no rigid body has these principal moments \
                 ({:.4}, {:.4}, {:.4} kg·m²: the two smaller must add up to the largest)",
                p[0], p[1], p[2]
            )));
        }
    }
    Ok(())
}

/// Round-off allowed on an inertia tensor's eigenvalues (kg·m²): the lab's data have 4 decimals.
const INERTIA_TOL_KG_M2: f64 = 1e-6;

/// Masses and centres of mass of the 9 moving bodies (and the optional boot payload).
///
/// Body frames follow the paper's DH table (see the crate docs): the cylinder of limb i has its
/// origin at the base anchor A_i and z along the limb axis u; the rod of a UPS limb has the same
/// axes with its origin at the moving end, so its centre of mass lies at `q_i + rod_com_m[2]`
/// along u; the RPU rod's centre of mass lies on the axis, `rpu_rod_offset_m` behind the
/// platform joint.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize, schemars::JsonSchema)]
#[serde(deny_unknown_fields)]
pub struct MassModel {
    /// Cylinders of the UPS limbs 1-3 (on the base universal joints).
    pub ups_cylinders: [Body; 3],
    /// Rod of each UPS limb (all three alike), centre of mass from the rod's moving end.
    pub ups_rod: Body,
    /// Cylinder of limb 4 (RPU).
    pub rpu_cylinder: Body,
    /// Mass of limb 4's rod (kg).
    pub rpu_rod_mass_kg: f64,
    /// Distance of limb 4's rod centre of mass behind the platform joint, along the limb (m).
    pub rpu_rod_offset_m: f64,
    /// Inertia of limb 4's rod about its centre of mass with z along the limb (kg·m²; Ixx, Ixy,
    /// Ixz, Iyy, Iyz, Izz). The lab's file gives it with the limb along y; y and z are swapped.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub rpu_rod_inertia_kg_m2: Option<[f64; 6]>,
    /// The mobile platform, centre of mass in the platform frame.
    pub platform: Body,
    /// Optional payload rigidly on the platform (the patient boot), platform frame.
    pub boot: Body,
}

/// Actuator stroke limits.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize, schemars::JsonSchema)]
#[serde(deny_unknown_fields)]
pub struct Strokes {
    /// Shortest length of each actuator, limbs 1-4 (m).
    pub min_length_m: [f64; 4],
    /// Stroke of each actuator (m); the longest length is `min + stroke`.
    pub stroke_m: [f64; 4],
    /// True when the source marks these limits as still to be confirmed.
    #[serde(default)]
    pub provisional: bool,
    /// Where the numbers come from.
    #[serde(default, skip_serializing_if = "String::is_empty")]
    pub note: String,
}

impl Strokes {
    /// Longest admissible length of actuator `i` (m).
    pub fn max_length(&self, i: usize) -> f64 {
        self.min_length_m[i] + self.stroke_m[i]
    }
}

/// Joint-angle limits: the angle between each limb and the platform normal.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize, schemars::JsonSchema)]
#[serde(deny_unknown_fields)]
pub struct JointLimits {
    /// Active limit per limb (deg).
    pub max_angle_deg: [f64; 4],
    /// The paper's limit (22): 45° on every limb.
    pub paper_deg: [f64; 4],
    /// The lab's hardware: 38° for the spherical joints (limbs 1-3), 90° for limb 4's U joint.
    pub lab_deg: [f64; 4],
}

/// Actuator friction (the paper's eq. 9): `f += sign(q̇)·(coulomb + viscous·|q̇|)`.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize, schemars::JsonSchema)]
#[serde(deny_unknown_fields)]
pub struct Friction {
    /// Coulomb term per actuator (N).
    #[serde(rename = "coulomb_N", alias = "coulomb_n")]
    pub coulomb_n: [f64; 4],
    /// Viscous term per actuator (N·s/m).
    #[serde(rename = "viscous_N_s_per_m", alias = "viscous_n_s_per_m")]
    pub viscous_n_s_per_m: [f64; 4],
    /// True when the coefficients are assumed rather than identified on the robot.
    pub assumed: bool,
    /// Where the numbers come from.
    pub note: String,
}

/// What the actuators can give: the largest force each can exert in either direction.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize, schemars::JsonSchema)]
#[serde(deny_unknown_fields)]
pub struct Actuators {
    /// Capacity per actuator, limbs 1-4 (N): `|f_i| ≤ capacity_N[i]` at every instant.
    #[serde(rename = "capacity_N")]
    pub capacity_n: [f64; 4],
    /// False when the numbers are carried over from another robot or otherwise not confirmed.
    pub verified: bool,
    /// Where the numbers come from.
    pub note: String,
}

/// The hole configurations built on this robot, and the layouts its commands start from.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize, schemars::JsonSchema)]
#[serde(deny_unknown_fields)]
pub struct Layouts {
    /// The layout used when none is named (`--geometry`).
    pub default: String,
    /// The optimizer's start when none is given (the paper starts from its original layout).
    pub design_start: String,
    /// Each configuration's 11 numbers: R1 R2 R3 R4 (m), β2 β3 (deg), r1 r2 r3 (m), α2 α3 (deg).
    pub hole_configs_deg: std::collections::BTreeMap<String, [f64; 11]>,
    /// Bounds of the paper's 7 design variables for this robot: R, Rm, ds (m), β_FD, β_FI, β_MD,
    /// β_MI (deg); the paper's (16) when absent.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub design_bounds: Option<[[f64; 2]; 7]>,
    /// Where the configurations and bounds come from.
    #[serde(default, skip_serializing_if = "String::is_empty")]
    pub note: String,
}

impl Layouts {
    /// Names of the hole configurations, in order.
    pub fn names(&self) -> Vec<&str> {
        self.hole_configs_deg.keys().map(String::as_str).collect()
    }

    /// A configuration by name, case-insensitive (`original` is the paper's `cf0`, where the
    /// robot has one).
    pub fn geometry(&self, name: &str) -> Option<Geometry> {
        let key = name.to_ascii_lowercase();
        let key = if key == "original" { "cf0".into() } else { key };
        self.hole_configs_deg
            .get(&key)
            .map(|v| Geometry::from_degrees(*v))
    }

    /// The bounds of the paper's 7 variables (m, rad).
    pub fn design7_bounds(&self) -> [(f64, f64); 7] {
        match self.design_bounds {
            None => crate::robot::DESIGN7_BOUNDS,
            Some(b) => std::array::from_fn(|i| {
                let [lo, hi] = b[i];
                if i >= 3 {
                    (lo.to_radians(), hi.to_radians())
                } else {
                    (lo, hi)
                }
            }),
        }
    }
}

/// What the feasibility profiles mean for this robot (text for people; the numbers are the
/// joint limits above and the lab controller's near-singular criterion).
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize, schemars::JsonSchema)]
#[serde(deny_unknown_fields)]
pub struct ProfileNotes {
    /// The `paper` profile.
    pub paper: String,
    /// The `lab` profile.
    pub lab: String,
}

impl Default for ProfileNotes {
    fn default() -> Self {
        ProfileNotes {
            paper: "the paper's constraints (20)-(22): joint angles within joint_limits.paper_deg \
                    (45°), det Φx keeps its sign, strokes as built"
                .into(),
            lab: "the real robot: joint angles within joint_limits.lab_deg (38° for the spherical \
                  joints of limbs 1-3, 90° for limb 4's universal joint), strokes as built, the \
                  actuator capacity (actuators.capacity_N), and the lab controller's \
                  near-singular criterion as a hard limit at every instant: OTS angle ≥ 2° and \
                  |det Φx| ≥ 0.015 (a configuration of near_singular_by_layout its own: CF3 \
                  0.005)"
                .into(),
        }
    }
}

/// The whole robot.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize, schemars::JsonSchema)]
#[serde(deny_unknown_fields)]
pub struct Robot {
    /// Name (e.g. the preset's).
    pub name: String,
    /// Free text: where the data come from.
    #[serde(default)]
    pub description: String,
    /// Gravity in the fixed frame (m/s²); Z is up.
    pub gravity_m_s2: [f64; 3],
    /// Actuator strokes.
    pub strokes: Strokes,
    /// Joint-angle limits.
    pub joint_limits: JointLimits,
    /// Masses and centres of mass.
    pub mass: MassModel,
    /// Actuator friction.
    pub friction: Friction,
    /// What the `paper` and `lab` feasibility profiles mean.
    #[serde(default)]
    pub profiles: ProfileNotes,
    /// The hole configurations of this robot (a file without them gets the 3UPS-RPU's CF0-CF8).
    #[serde(default = "crate::robot::defaults::upv_3ups_rpu_layouts")]
    pub layouts: Layouts,
    /// The lab controller's near-singular criterion for this robot (the `lab` profile's floors
    /// and the flags every report shows); the 3UPS-RPU's when absent.
    #[serde(default)]
    pub near_singular: crate::singularity::LabCriterion,
    /// The criterion of the hole configurations whose controller settings differ from
    /// `near_singular`, by configuration name (the 3UPS-RPU controller's `sing.yaml` holds CF3
    /// to |det Φx| ≥ 0.005): a layout equal to one of them is judged by its own. Searches over
    /// layouts (optimize, holes, study) hold every layout to `near_singular`. None in a file
    /// without the table.
    #[serde(default, skip_serializing_if = "std::collections::BTreeMap::is_empty")]
    pub near_singular_by_layout:
        std::collections::BTreeMap<String, crate::singularity::LabCriterion>,
    /// Where the near-singular criterion comes from, for a person (the controller's settings,
    /// or pkm's own choice where it departs from them).
    #[serde(default, skip_serializing_if = "String::is_empty")]
    pub near_singular_source: String,
    /// Actuator capacity (a file without it gets the 3UPS-RPU's, as for the layouts).
    #[serde(
        default = "crate::robot::defaults::upv_3ups_rpu_actuators",
        skip_serializing_if = "Option::is_none"
    )]
    pub actuators: Option<Actuators>,
    /// What a calibration from recorded sessions found (`pkm calibrate`); none for a preset.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub calibration: Option<Calibration>,
    /// The patient's seat beside the robot (`[seat]`): where its hip may be placed, for a
    /// prescription's `seat = auto` when the patient file states no range of its own. None in
    /// the presets (the lab's chair is not measured): pkm then moves the hip ± 0.15 m in height.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub seat: Option<super::seat::SeatRange>,
}

/// A calibration of the robot from recorded sessions: the encoders' length offsets, and where
/// they come from. The calibrated layout itself is one of the robot's layouts (its default).
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize, schemars::JsonSchema)]
#[serde(deny_unknown_fields)]
pub struct Calibration {
    /// Added to each encoder's length to give the model's length, limbs 1-4 (m): a session's
    /// measured lengths are read as `measured + offset`.
    pub length_offsets_m: [f64; 4],
    /// The layout calibrated, by name in `layouts`.
    pub layout: String,
    /// How it was found (sessions, residuals, what was identifiable).
    pub note: String,
}

impl Robot {
    /// The near-singular criterion of a layout: its hole configuration's own when it equals
    /// one listed in `near_singular_by_layout` (to 1e-9 in every number), else the robot's.
    pub fn near_singular_for(&self, geometry: &Geometry) -> crate::singularity::LabCriterion {
        let g = geometry.to_array();
        self.near_singular_by_layout
            .iter()
            .find(|(name, _)| {
                self.layouts.geometry(name).is_some_and(|l| {
                    l.to_array()
                        .iter()
                        .zip(&g)
                        .all(|(a, b)| (a - b).abs() <= 1e-9)
                })
            })
            .map_or(self.near_singular, |(_, c)| *c)
    }

    /// A hole configuration of this robot by name (see [`Layouts::geometry`]).
    pub fn layout(&self, name: &str) -> Result<Geometry> {
        self.layouts.geometry(name).ok_or_else(|| {
            Error::input(format!(
                "unknown geometry preset '{name}' for robot {} (known: {})",
                self.name,
                self.layouts.names().join(", ")
            ))
        })
    }

    /// The layout used when none is named, and its name.
    pub fn default_layout(&self) -> Result<(Geometry, String)> {
        let name = self.layouts.default.to_ascii_lowercase();
        Ok((self.layout(&name)?, name))
    }

    /// The optimizer's default start.
    pub fn design_start(&self) -> Result<Geometry> {
        self.layout(&self.layouts.design_start)
    }

    /// Parse a robot description from TOML; `source` names the file in messages.
    pub fn from_toml_str(text: &str, source: &str) -> Result<Robot> {
        let robot: Robot =
            toml::from_str(text).map_err(|e| crate::error::toml_error(text, source, &e))?;
        crate::error::check_toml_array_lengths(text, source, &robot)?;
        robot
            .validate()
            .map_err(|e| Error::input(format!("{source}: {e}")))?;
        Ok(robot)
    }

    /// The description as TOML.
    pub fn to_toml_string(&self) -> String {
        toml::to_string_pretty(self).expect("a robot always serializes")
    }

    /// Check every number's domain; the message names the field.
    pub fn validate(&self) -> Result<()> {
        crate::error::refuse_control_chars("field name", &self.name)?;
        let finite = |v: f64, f: &str| -> Result<()> {
            if v.is_finite() {
                Ok(())
            } else {
                Err(Error::input(format!(
                    "field {f}: {v} is not a finite number"
                )))
            }
        };
        for (i, g) in self.gravity_m_s2.iter().enumerate() {
            finite(*g, &format!("gravity_m_s2[{i}]"))?;
        }
        for i in 0..4 {
            let lmin = self.strokes.min_length_m[i];
            finite(lmin, &format!("strokes.min_length_m[{i}]"))?;
            if lmin <= 0.0 {
                return Err(Error::input(format!(
                    "field strokes.min_length_m[{i}]: must be positive, got {lmin}"
                )));
            }
            let s = self.strokes.stroke_m[i];
            finite(s, &format!("strokes.stroke_m[{i}]"))?;
            if s <= 0.0 {
                return Err(Error::input(format!(
                    "field strokes.stroke_m[{i}]: must be positive, got {s}"
                )));
            }
            for (name, arr) in [
                ("max_angle_deg", &self.joint_limits.max_angle_deg),
                ("paper_deg", &self.joint_limits.paper_deg),
                ("lab_deg", &self.joint_limits.lab_deg),
            ] {
                let a = arr[i];
                if !(a.is_finite() && a > 0.0 && a <= 180.0) {
                    return Err(Error::input(format!(
                        "field joint_limits.{name}[{i}]: must be in (0, 180] deg, got {a}"
                    )));
                }
            }
            for (name, v) in [
                ("friction.coulomb_N", self.friction.coulomb_n[i]),
                (
                    "friction.viscous_N_s_per_m",
                    self.friction.viscous_n_s_per_m[i],
                ),
            ] {
                finite(v, &format!("{name}[{i}]"))?;
                if v < 0.0 {
                    return Err(Error::input(format!(
                        "field {name}[{i}]: must not be negative, got {v}"
                    )));
                }
            }
        }
        let m = &self.mass;
        let mut bodies: Vec<(String, &Body)> = m
            .ups_cylinders
            .iter()
            .enumerate()
            .map(|(i, b)| (format!("mass.ups_cylinders[{i}]"), b))
            .collect();
        bodies.push(("mass.ups_rod".into(), &m.ups_rod));
        bodies.push(("mass.rpu_cylinder".into(), &m.rpu_cylinder));
        bodies.push(("mass.platform".into(), &m.platform));
        bodies.push(("mass.boot".into(), &m.boot));
        for (name, b) in &bodies {
            validate_body(name, b)?;
        }
        validate_body(
            "mass.rpu_rod",
            &Body {
                mass_kg: m.rpu_rod_mass_kg,
                com_m: [0.0, 0.0, m.rpu_rod_offset_m],
                inertia_kg_m2: m.rpu_rod_inertia_kg_m2,
            },
        )
        .map_err(|e| {
            Error::input(
                e.to_string()
                    .replace("mass.rpu_rod.mass_kg", "mass.rpu_rod_mass_kg")
                    .replace("mass.rpu_rod.com_m[2]", "mass.rpu_rod_offset_m")
                    .replace("mass.rpu_rod.inertia_kg_m2", "mass.rpu_rod_inertia_kg_m2"),
            )
        })?;
        if let Some(a) = &self.actuators {
            for (i, c) in a.capacity_n.iter().enumerate() {
                if !(c.is_finite() && *c > 0.0 && *c < 1e6) {
                    return Err(Error::input(format!(
                        "field actuators.capacity_N[{i}]: must be a positive number of N below \
                         1e6, got {}",
                        crate::text::number(*c)
                    )));
                }
            }
        }
        self.near_singular.validate("near_singular")?;
        for (name, c) in &self.near_singular_by_layout {
            if self.layouts.geometry(name).is_none() {
                return Err(Error::input(format!(
                    "field near_singular_by_layout.{name}: no hole configuration of that name \
                     (the robot has {})",
                    self.layouts.names().join(", ")
                )));
            }
            c.validate(&format!("near_singular_by_layout.{name}"))?;
        }
        crate::error::refuse_control_chars("near_singular_source", &self.near_singular_source)?;
        if let Some(c) = &self.calibration {
            for (i, o) in c.length_offsets_m.iter().enumerate() {
                if !(o.is_finite() && o.abs() <= 0.05) {
                    return Err(Error::input(format!(
                        "field calibration.length_offsets_m[{i}]: {o} m is not an encoder offset \
                         (finite, at most 50 mm)"
                    )));
                }
            }
            if self.layouts.geometry(&c.layout).is_none() {
                return Err(Error::input(format!(
                    "field calibration.layout: no layout named {} in [layouts]",
                    c.layout
                )));
            }
            crate::error::refuse_control_chars("calibration.note", &c.note)?;
        }
        if let Some(seat) = &self.seat {
            seat.validate_in_file()?;
        }
        let l = &self.layouts;
        if l.hole_configs_deg.is_empty() {
            return Err(Error::input(
                "field layouts.hole_configs_deg: the robot needs at least one hole configuration",
            ));
        }
        for (name, v) in &l.hole_configs_deg {
            if name.is_empty() || name.chars().any(|c| c.is_control() || c.is_whitespace()) {
                return Err(Error::input(format!(
                    "field layouts.hole_configs_deg: name {} must be a non-empty word",
                    crate::error::quoted(name)
                )));
            }
            Geometry::from_degrees(*v)
                .validate()
                .map_err(|e| Error::input(format!("field layouts.hole_configs_deg.{name}: {e}")))?;
        }
        for (field, n) in [("default", &l.default), ("design_start", &l.design_start)] {
            if l.geometry(n).is_none() {
                return Err(Error::input(format!(
                    "field layouts.{field}: '{n}' is not one of the robot's hole configurations ({})",
                    l.names().join(", ")
                )));
            }
        }
        if let Some(b) = l.design_bounds {
            for (i, [lo, hi]) in b.iter().enumerate() {
                if !(lo.is_finite() && hi.is_finite() && lo < hi) {
                    return Err(Error::input(format!(
                        "field layouts.design_bounds[{i}] ({}): needs lower < upper, got \
                         [{lo}, {hi}]",
                        crate::robot::DESIGN7_NAMES[i]
                    )));
                }
            }
        }
        Ok(())
    }

    /// Select the joint-angle limits: the paper's (45°), the lab's (38°/90°) or four of one's
    /// own in degrees, checked (in (0, 180]°, and not four radians typed for degrees).
    pub fn with_joint_limits(mut self, choice: &JointLimitsChoice) -> Result<Robot> {
        self.joint_limits.max_angle_deg = match choice {
            JointLimitsChoice::Paper => self.joint_limits.paper_deg,
            JointLimitsChoice::Lab => self.joint_limits.lab_deg,
            JointLimitsChoice::Degrees(v) => {
                // No joint of this robot moves only a few degrees: four positive numbers under
                // π are radians typed for degrees (0.785 is 45°, not 0.785°).
                if v.iter().all(|a| *a > 0.0 && *a <= std::f64::consts::PI) {
                    return Err(Error::input(format!(
                        "joint limits: {} look like radians ({} in degrees); the limits are in \
                         degrees",
                        v.map(crate::text::number).join(", "),
                        v.map(|a| crate::text::fixed(a.to_degrees(), 1)).join(", ")
                    )));
                }
                for (i, a) in v.iter().enumerate() {
                    if !(*a > 0.0 && *a <= 180.0) {
                        return Err(Error::input(format!(
                            "joint limits: limb {} limit must be in (0, 180] deg, got {a}",
                            i + 1
                        )));
                    }
                }
                *v
            }
        };
        Ok(self)
    }
}

/// Which joint-angle limits a request puts on the robot. JSON: `"paper"`, `"lab"`, or four
/// numbers in degrees (`[38, 38, 38, 90]`; the command line's text `"38,38,38,90"` is read too).
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize, schemars::JsonSchema)]
#[serde(try_from = "JointLimitsJson", into = "JointLimitsJson")]
pub enum JointLimitsChoice {
    /// The paper's limits (45° on every joint).
    Paper,
    /// The lab's (38° on limbs 1 to 3, 90° on limb 4).
    Lab,
    /// Four limits of one's own, limbs 1 to 4 (degrees).
    Degrees([f64; 4]),
}

/// The JSON forms of [`JointLimitsChoice`].
#[derive(Serialize, Deserialize, schemars::JsonSchema)]
#[serde(
    untagged,
    expecting = "`paper`, `lab` or four joint-angle limits in degrees"
)]
enum JointLimitsJson {
    /// `paper`, `lab`, or the command line's `A,B,C,D` (degrees).
    Named(String),
    /// Four limits, limbs 1 to 4 (degrees).
    Degrees([f64; 4]),
}

impl TryFrom<JointLimitsJson> for JointLimitsChoice {
    type Error = Error;
    fn try_from(j: JointLimitsJson) -> Result<JointLimitsChoice> {
        match j {
            JointLimitsJson::Named(s) => s.parse(),
            JointLimitsJson::Degrees(v) => Ok(JointLimitsChoice::Degrees(v)),
        }
    }
}

impl From<JointLimitsChoice> for JointLimitsJson {
    fn from(c: JointLimitsChoice) -> JointLimitsJson {
        match c {
            JointLimitsChoice::Paper => JointLimitsJson::Named("paper".into()),
            JointLimitsChoice::Lab => JointLimitsJson::Named("lab".into()),
            JointLimitsChoice::Degrees(v) => JointLimitsJson::Degrees(v),
        }
    }
}

impl std::str::FromStr for JointLimitsChoice {
    type Err = Error;
    /// `paper`, `lab` (any case) or four comma-separated numbers in degrees.
    fn from_str(spec: &str) -> Result<JointLimitsChoice> {
        Ok(match spec.trim().to_ascii_lowercase().as_str() {
            "paper" => JointLimitsChoice::Paper,
            "lab" => JointLimitsChoice::Lab,
            _ if !spec.contains(',') => {
                return Err(Error::input(format!(
                    "joint limits: {} is neither `paper`, `lab` nor four numbers in degrees \
                     (A,B,C,D)",
                    crate::error::quoted(spec)
                )))
            }
            _ => JointLimitsChoice::Degrees(crate::robot::parse_list::<4>(spec, "joint limits")?),
        })
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn preset_round_trips_through_toml() {
        let r = Robot::upv_3ups_rpu();
        let back = Robot::from_toml_str(&r.to_toml_string(), "x.toml").unwrap();
        assert_eq!(r, back);
        assert!((r.strokes.max_length(0) - 0.9337).abs() < 1e-12);
    }

    #[test]
    fn bad_robot_files_name_the_field() {
        let mut text = Robot::upv_3ups_rpu().to_toml_string();
        text = text.replacen("name = ", "nmae = ", 1);
        let e = Robot::from_toml_str(&text, "r.toml")
            .unwrap_err()
            .to_string();
        assert!(e.starts_with("r.toml:"), "{e}");
        assert!(e.contains("nmae"), "{e}");
        // Too many items is an error naming the key and the count.
        let good = Robot::upv_3ups_rpu().to_toml_string();
        let i = good.find("gravity_m_s2 = [").unwrap();
        let j = i + good[i..].find(']').unwrap();
        let long = format!(
            "{}gravity_m_s2 = [1.0, 0.0, 0.0, -9.81{}",
            &good[..i],
            &good[j..]
        );
        let e = Robot::from_toml_str(&long, "g.toml")
            .unwrap_err()
            .to_string();
        assert_eq!(e, "g.toml: gravity_m_s2: 4 items, expected 3");
        let five = good.replacen("0.549,", "0.549,\n    0.6,", 1);
        let e = Robot::from_toml_str(&five, "s.toml")
            .unwrap_err()
            .to_string();
        assert!(e.contains("strokes.min_length_m: 5 items"), "{e}");
        let mut r = Robot::upv_3ups_rpu();
        r.strokes.min_length_m[2] = -1.0;
        let e = r.validate().unwrap_err().to_string();
        assert!(e.contains("strokes.min_length_m[2]"), "{e}");
        assert!(Robot::preset("nope")
            .unwrap_err()
            .to_string()
            .contains("upv-3ups-rpu"));
    }

    #[test]
    fn joint_limit_choices() {
        let choice = |s: &str| s.parse::<JointLimitsChoice>();
        let r = Robot::upv_3ups_rpu()
            .with_joint_limits(&choice("lab").unwrap())
            .unwrap();
        assert_eq!(r.joint_limits.max_angle_deg, [38.0, 38.0, 38.0, 90.0]);
        let r = r
            .with_joint_limits(&choice("40,40,40,80").unwrap())
            .unwrap();
        assert_eq!(r.joint_limits.max_angle_deg, [40.0, 40.0, 40.0, 80.0]);
        assert!(choice("40,40").is_err());
        // Radians typed for degrees, and a limit past 180°, are refused when applied.
        let e = Robot::upv_3ups_rpu()
            .with_joint_limits(&choice("0.7,0.7,0.7,1.5").unwrap())
            .unwrap_err();
        assert!(e.to_string().contains("look like radians"), "{e}");
        assert!(Robot::upv_3ups_rpu()
            .with_joint_limits(&JointLimitsChoice::Degrees([40.0, 40.0, 40.0, 200.0]))
            .is_err());
        // Zeros are out of range, not radians.
        let e = Robot::upv_3ups_rpu()
            .with_joint_limits(&JointLimitsChoice::Degrees([0.0; 4]))
            .unwrap_err();
        assert!(e.to_string().contains("must be in (0, 180] deg"), "{e}");
        // JSON: a name, four numbers, or the command line's text; written back typed.
        let j = |s: &str| serde_json::from_str::<JointLimitsChoice>(s);
        assert_eq!(j(r#""LAB""#).unwrap(), JointLimitsChoice::Lab);
        assert_eq!(
            j("[40, 40, 40, 80]").unwrap(),
            j(r#""40,40,40,80""#).unwrap()
        );
        assert_eq!(
            serde_json::to_string(&JointLimitsChoice::Degrees([40.0, 40.0, 40.0, 80.0])).unwrap(),
            "[40.0,40.0,40.0,80.0]"
        );
        let e = j(r#""nope""#).unwrap_err().to_string();
        assert!(e.contains("joint limits"), "{e}");
        assert!(j("true").unwrap_err().to_string().contains("paper"));
    }
}
