//! The robot's physical description: strokes, joint-angle limits, masses, friction, gravity.
//!
//! It is read from TOML (units in every key name) or taken from a built-in preset. The
//! description is immutable; per-evaluation state lives in the kinematics and statics workspaces.

use crate::error::{Error, Result};
use serde::{Deserialize, Serialize};

/// A rigid body's mass and centre of mass in its own frame.
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct Body {
    /// Mass (kg).
    pub mass_kg: f64,
    /// Centre of mass in the body's frame (m).
    pub com_m: [f64; 3],
}

/// Masses and centres of mass of the 9 moving bodies (and the optional boot payload).
///
/// Body frames follow the paper's DH table (see the crate docs): the cylinder of limb i has its
/// origin at the base anchor A_i and z along the limb axis u; the rod of a UPS limb has the same
/// axes with its origin at the moving end, so its centre of mass lies at `q_i + rod_com_m[2]`
/// along u; the RPU rod's centre of mass lies on the axis, `rpu_rod_offset_m` behind the
/// platform joint.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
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
    /// The mobile platform, centre of mass in the platform frame.
    pub platform: Body,
    /// Optional payload rigidly on the platform (the patient boot), platform frame.
    pub boot: Body,
}

/// Actuator stroke limits.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct Strokes {
    /// Shortest length of each actuator, limbs 1-4 (m).
    pub min_length_m: [f64; 4],
    /// Stroke of each actuator (m); the longest length is `min + stroke`.
    pub stroke_m: [f64; 4],
}

impl Strokes {
    /// Longest admissible length of actuator `i` (m).
    pub fn max_length(&self, i: usize) -> f64 {
        self.min_length_m[i] + self.stroke_m[i]
    }
}

/// Joint-angle limits: the angle between each limb and the platform normal.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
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
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct Friction {
    /// Coulomb term per actuator (N).
    pub coulomb_n: [f64; 4],
    /// Viscous term per actuator (N·s/m).
    pub viscous_n_s_per_m: [f64; 4],
    /// True when the coefficients are assumed rather than identified on the robot.
    pub assumed: bool,
    /// Where the numbers come from.
    pub note: String,
}

/// What the feasibility profiles mean for this robot (text for people; the numbers are the
/// joint limits above and the lab controller's near-singular criterion).
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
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
                  joints of limbs 1-3, 90° for limb 4's universal joint), strokes as built, and \
                  the lab controller's near-singular criterion as a hard limit at every instant: \
                  OTS angle ≥ 2° and |det Φx| ≥ 0.015"
                .into(),
        }
    }
}

/// The whole robot.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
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
}

/// Names of the built-in robot presets.
pub const ROBOT_PRESETS: &[&str] = &["upv-3ups-rpu"];

impl Robot {
    /// The UPV lab's 3UPS-RPU knee robot (CAD masses, lab strokes, paper joint limits).
    pub fn upv_3ups_rpu() -> Robot {
        let ups_cyl = |cx: f64, cy: f64| Body {
            mass_kg: 8.57287,
            com_m: [cx, cy, 0.19460],
        };
        Robot {
            name: "upv-3ups-rpu".into(),
            description: "UPV 3UPS-RPU knee rehabilitation robot: CAD masses and centres of mass, \
                          lab stroke limits (0.28 m strokes)"
                .into(),
            gravity_m_s2: [0.0, 0.0, -9.81],
            strokes: Strokes {
                min_length_m: [0.6537, 0.6474, 0.6502, 0.5490],
                stroke_m: [0.28; 4],
            },
            joint_limits: JointLimits {
                max_angle_deg: [45.0; 4],
                paper_deg: [45.0; 4],
                lab_deg: [38.0, 38.0, 38.0, 90.0],
            },
            mass: MassModel {
                ups_cylinders: [
                    ups_cyl(-0.03389, 0.00102),
                    ups_cyl(0.03389, -0.00102),
                    ups_cyl(0.03389, -0.00102),
                ],
                ups_rod: Body {
                    mass_kg: 0.86261,
                    com_m: [0.0, 0.0, -0.26250],
                },
                rpu_cylinder: Body {
                    mass_kg: 8.81275,
                    com_m: [0.00098, 0.01742, 0.13758],
                },
                rpu_rod_mass_kg: 1.73524,
                rpu_rod_offset_m: 0.15148,
                platform: Body {
                    mass_kg: 9.82033,
                    com_m: [0.00393, -0.00181, 0.03710],
                },
                boot: Body {
                    mass_kg: 2.2816,
                    com_m: [0.1201, 0.0007, 0.0453],
                },
            },
            friction: Friction {
                coulomb_n: [10.0, 10.0, 10.0, 20.0],
                viscous_n_s_per_m: [50.0, 50.0, 50.0, 100.0],
                assumed: true,
                note: "assumed: the identified coefficients are not published".into(),
            },
            profiles: ProfileNotes::default(),
        }
    }

    /// A built-in preset by name.
    pub fn preset(name: &str) -> Result<Robot> {
        match name.to_ascii_lowercase().as_str() {
            "upv-3ups-rpu" | "upv" => Ok(Robot::upv_3ups_rpu()),
            _ => Err(Error::input(format!(
                "unknown robot preset '{name}' (known: {})",
                ROBOT_PRESETS.join(", ")
            ))),
        }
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

    /// Load a preset name or a TOML file path.
    pub fn load(spec: &str) -> Result<Robot> {
        if ROBOT_PRESETS.contains(&spec.to_ascii_lowercase().as_str())
            || spec.eq_ignore_ascii_case("upv")
        {
            return Robot::preset(spec);
        }
        let path = std::path::Path::new(spec);
        if path.exists() {
            let text = crate::error::read_text(path)?;
            return Robot::from_toml_str(&text, spec);
        }
        Err(Error::input(format!(
            "robot '{spec}' is neither a preset ({}) nor an existing file",
            ROBOT_PRESETS.join(", ")
        )))
    }

    /// The description as TOML.
    pub fn to_toml_string(&self) -> String {
        toml::to_string_pretty(self).expect("a robot always serializes")
    }

    /// Check every number's domain; the message names the field.
    pub fn validate(&self) -> Result<()> {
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
                ("friction.coulomb_n", self.friction.coulomb_n[i]),
                (
                    "friction.viscous_n_s_per_m",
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
        for (name, b) in bodies {
            finite(b.mass_kg, &format!("{name}.mass_kg"))?;
            if b.mass_kg < 0.0 {
                return Err(Error::input(format!(
                    "field {name}.mass_kg: must not be negative, got {}",
                    b.mass_kg
                )));
            }
            for (k, c) in b.com_m.iter().enumerate() {
                finite(*c, &format!("{name}.com_m[{k}]"))?;
            }
        }
        finite(m.rpu_rod_mass_kg, "mass.rpu_rod_mass_kg")?;
        finite(m.rpu_rod_offset_m, "mass.rpu_rod_offset_m")?;
        if m.rpu_rod_mass_kg < 0.0 {
            return Err(Error::input(
                "field mass.rpu_rod_mass_kg: must not be negative",
            ));
        }
        Ok(())
    }

    /// Select the joint-angle limits: `paper` (45°), `lab` (38°/90°) or four numbers in degrees.
    pub fn with_joint_limits(mut self, spec: &str) -> Result<Robot> {
        self.joint_limits.max_angle_deg = match spec.to_ascii_lowercase().as_str() {
            "paper" => self.joint_limits.paper_deg,
            "lab" => self.joint_limits.lab_deg,
            _ => {
                let v = crate::robot::parse_list::<4>(spec, "joint limits")?;
                for (i, a) in v.iter().enumerate() {
                    if !(*a > 0.0 && *a <= 180.0) {
                        return Err(Error::input(format!(
                            "joint limits: limb {} limit must be in (0, 180] deg, got {a}",
                            i + 1
                        )));
                    }
                }
                v
            }
        };
        Ok(self)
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
        let r = Robot::upv_3ups_rpu().with_joint_limits("lab").unwrap();
        assert_eq!(r.joint_limits.max_angle_deg, [38.0, 38.0, 38.0, 90.0]);
        let r = r.with_joint_limits("40,40,40,80").unwrap();
        assert_eq!(r.joint_limits.max_angle_deg, [40.0, 40.0, 40.0, 80.0]);
        assert!(Robot::upv_3ups_rpu().with_joint_limits("40,40").is_err());
    }
}
