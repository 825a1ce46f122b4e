//! The patient's leg: a patient file and the leg's geometry at a platform pose.

use crate::error::{Error, Result};
use crate::kinematics::rotation;
use crate::trajectory::Pose;
use nalgebra::Vector3;
use serde::{Deserialize, Serialize};

/// Which leg is in the boot. Tibial rotation is internal-positive for the right leg: ψ = +r on
/// the right, ψ = −r on the left.
#[derive(
    Clone, Copy, Debug, PartialEq, Eq, Serialize, Deserialize, Default, schemars::JsonSchema,
)]
#[serde(rename_all = "lowercase")]
pub enum Side {
    /// The right leg (ψ = tibial rotation).
    #[default]
    Right,
    /// The left leg (ψ = −tibial rotation).
    Left,
}

impl Side {
    /// `right` or `left`.
    pub fn as_str(self) -> &'static str {
        match self {
            Side::Right => "right",
            Side::Left => "left",
        }
    }

    /// +1 for the right leg, −1 for the left: ψ = sign · (internal tibial rotation).
    pub fn sign(self) -> f64 {
        match self {
            Side::Right => 1.0,
            Side::Left => -1.0,
        }
    }
}

/// Masses of the segments the boot carries. The thigh rests on the seat or the bed and is not
/// carried by the platform; shank and foot hang from the knee and rest in the boot. pkm counts
/// their whole weight on the platform (the knee carrying none of it), the conservative bound.
#[derive(Clone, Copy, Debug, PartialEq, Serialize, Deserialize, schemars::JsonSchema)]
#[serde(deny_unknown_fields)]
pub struct Masses {
    /// Shank (lower leg) mass (kg), its centre of mass at [`SHANK_COM_FROM_KNEE`] of the tibia
    /// from the knee.
    pub shank_kg: f64,
    /// Foot mass (kg), its centre of mass at the ankle centre.
    pub foot_kg: f64,
}

/// Standard gravity (m/s²) for the leg's weight.
pub const STANDARD_GRAVITY: f64 = 9.81;

/// The shank's centre of mass as a fraction of the tibia from the knee (Winter's anthropometric
/// tables: 0.433).
pub const SHANK_COM_FROM_KNEE: f64 = 0.433;

/// A patient file: the leg's dimensions and where it lies (metres, fixed and platform frames;
/// see the [module](super) for the model).
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize, schemars::JsonSchema)]
#[serde(deny_unknown_fields)]
pub struct Patient {
    /// A name or code for the patient (shown in reports; optional).
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub name: Option<String>,
    /// Which leg is in the boot (`right` or `left`).
    #[serde(default)]
    pub side: Side,
    /// Hip centre H = (hx, hz) in the fixed frame (m); y = 0.
    pub hip_m: [f64; 2],
    /// Thigh length Lf, hip to knee centre (m).
    pub thigh_m: f64,
    /// Tibia length Lt, knee to ankle centre (m).
    pub tibia_m: f64,
    /// Ankle centre `a` in the platform frame (m).
    pub ankle_m: [f64; 3],
    /// The tibia's direction `e` (ankle to knee) in the platform frame, a unit vector in the
    /// platform's XZ plane; default the platform normal (0, 0, 1).
    #[serde(default = "default_tibia_dir")]
    pub tibia_dir: [f64; 3],
    /// Shank and foot masses, when their weight on the platform is to be counted.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub mass: Option<Masses>,
    /// Where the dimensions come from (e.g. the anthropometric table and the height), for the
    /// record; optional.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub source: Option<String>,
    /// The seat's adjustable range (`[seat]`), searched by a prescription's `seat = auto`;
    /// default the robot file's, else the hip ± 0.15 m in height.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub seat: Option<crate::robot::SeatRange>,
}

/// Segment lengths as fractions of body height H (Winter, *Biomechanics and Motor Control of
/// Human Movement*, 4th ed., 2009, figure 4.1, after Drillis and Contini): thigh (hip to knee
/// centre) 0.245 H, leg (knee to ankle centre) 0.246 H, ankle height above the sole 0.039 H.
pub const WINTER_THIGH_OF_HEIGHT: f64 = 0.245;
/// See [`WINTER_THIGH_OF_HEIGHT`].
pub const WINTER_LEG_OF_HEIGHT: f64 = 0.246;
/// See [`WINTER_THIGH_OF_HEIGHT`].
pub const WINTER_ANKLE_HEIGHT_OF_HEIGHT: f64 = 0.039;
/// Segment masses as fractions of body mass M (Dempster, 1955, as tabulated by Winter 2009,
/// table 4.1): leg (shank) 0.0465 M, foot 0.0145 M.
pub const DEMPSTER_SHANK_OF_MASS: f64 = 0.0465;
/// See [`DEMPSTER_SHANK_OF_MASS`].
pub const DEMPSTER_FOOT_OF_MASS: f64 = 0.0145;
/// The boot's sole under the foot (m): the ankle centre lies this much higher above the
/// platform than above the ground (the lab's boot: 0.118 m for a 1.75 m patient).
pub const BOOT_SOLE_M: f64 = 0.05;

/// The body heights a patient may be made from (m).
pub const HEIGHT_RANGE_M: (f64, f64) = (1.0, 2.3);
/// The body masses a patient may be made from (kg).
pub const MASS_RANGE_KG: (f64, f64) = (20.0, 250.0);

/// Where a patient made from height was seated: the robot's home pose and how it was chosen.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize, schemars::JsonSchema)]
pub struct Seating {
    /// The level home pose `(0, z, 0, 0)` (m, rad) the hip is placed for.
    pub home_pose: [f64; 4],
    /// Its smallest stroke margin over the limbs (mm) on the robot's default layout.
    pub home_stroke_margin_mm: f64,
    /// The robot and layout.
    pub robot: String,
    /// The layout.
    pub layout: String,
}

impl Patient {
    /// A patient from what a clinic measures: height `height_m` (and body mass `mass_kg`, for
    /// the shank's and foot's weight on the platform), the segment lengths from Winter's table
    /// and the masses from Dempster's ([`WINTER_THIGH_OF_HEIGHT`], [`DEMPSTER_SHANK_OF_MASS`]),
    /// seated for `robot`: at the robot's home pose — the level pose `(0, z, 0, 0)` of its
    /// default layout with the largest smallest stroke margin — the knee at 90° of flexion, the
    /// thigh horizontal and the tibia along the platform normal, the hip behind the foot along
    /// +X (as the example patient).
    pub fn from_height(
        height_m: f64,
        mass_kg: Option<f64>,
        side: Side,
        robot: &crate::robot::Robot,
    ) -> Result<(Patient, Seating)> {
        finite_in("height", height_m, HEIGHT_RANGE_M.0, HEIGHT_RANGE_M.1, "m")?;
        if let Some(m) = mass_kg {
            finite_in("mass", m, MASS_RANGE_KG.0, MASS_RANGE_KG.1, "kg")?;
        }
        let (layout, label) = robot.default_layout()?;
        let model = crate::model::Model::new(robot.clone(), layout)?;
        let strokes = &robot.strokes;
        let margin = |z: f64| -> Option<f64> {
            let q = model
                .checked_kinematics(&Pose::new(0.0, z, 0.0, 0.0))
                .ok()?
                .lengths;
            (0..4)
                .map(|i| (q[i] - strokes.min_length_m[i]).min(strokes.max_length(i) - q[i]))
                .reduce(f64::min)
        };
        // Millimetre steps over every height the strokes could allow.
        let (mut best_z, mut best) = (f64::NAN, f64::NEG_INFINITY);
        for k in 0..=2000 {
            let z = 0.2 + k as f64 * 1e-3;
            if let Some(m) = margin(z).filter(|m| *m > best) {
                (best_z, best) = (z, m);
            }
        }
        if best <= 0.0 {
            return Err(Error::input(format!(
                "{}: no level pose (0, z, 0, 0) keeps every limb within its stroke on layout \
                 {label}: the patient cannot be seated for it",
                robot.name
            )));
        }
        let thigh = WINTER_THIGH_OF_HEIGHT * height_m;
        let tibia = WINTER_LEG_OF_HEIGHT * height_m;
        let ankle_z = WINTER_ANKLE_HEIGHT_OF_HEIGHT * height_m + BOOT_SOLE_M;
        let knee_z = best_z + ankle_z + tibia;
        let mut source = format!(
            "height {} m: segment lengths from Winter (2009, fig. 4.1: thigh {} H, leg {} H, ankle \
             height {} H + a {} m boot sole)",
            crate::text::number(height_m),
            WINTER_THIGH_OF_HEIGHT,
            WINTER_LEG_OF_HEIGHT,
            WINTER_ANKLE_HEIGHT_OF_HEIGHT,
            BOOT_SOLE_M
        );
        if let Some(m) = mass_kg {
            source.push_str(&format!(
                "; mass {} kg: shank {} M, foot {} M (Dempster 1955, in Winter 2009, table 4.1)",
                crate::text::number(m),
                DEMPSTER_SHANK_OF_MASS,
                DEMPSTER_FOOT_OF_MASS
            ));
        }
        source.push_str(&format!(
            "; seated for {} at its home pose (0, {} m, 0, 0) on {label}: knee at 90°, thigh \
             horizontal",
            robot.name,
            crate::text::fixed(best_z, 3)
        ));
        let round = |v: f64| (v * 1e6).round() / 1e6;
        let patient = Patient {
            name: None,
            side,
            hip_m: [round(thigh), round(knee_z)],
            thigh_m: round(thigh),
            tibia_m: round(tibia),
            ankle_m: [0.0, 0.0, round(ankle_z)],
            tibia_dir: default_tibia_dir(),
            mass: mass_kg.map(|m| Masses {
                shank_kg: round(DEMPSTER_SHANK_OF_MASS * m),
                foot_kg: round(DEMPSTER_FOOT_OF_MASS * m),
            }),
            source: Some(source),
            seat: Some(crate::robot::SeatRange::around(
                [round(thigh), round(knee_z)],
                None,
            )),
        }
        .validated()?;
        Ok((
            patient,
            Seating {
                home_pose: [0.0, best_z, 0.0, 0.0],
                home_stroke_margin_mm: best * 1e3,
                robot: robot.name.clone(),
                layout: label,
            },
        ))
    }
}

fn default_tibia_dir() -> [f64; 3] {
    [0.0, 0.0, 1.0]
}

/// A commented example patient file with the lab's typical values (`pkm exercise patient`).
pub const EXAMPLE_PATIENT_TOML: &str = r#"# pkm patient file: the leg in the boot (metres; fixed frame Z up, platform frame of the robot).
# The leg lies in the robot's sagittal XZ plane, the foot strapped in the boot with the ankle
# locked. Knee K = O + R·(ankle_m + tibia_m·tibia_dir) moves with the platform; a pose is
# reachable when |K − H| = thigh_m.
name = "example"
side = "right"            # right | left (tibial rotation is internal-positive for the right leg)
# Hip centre H = (hx, hz) in the fixed frame: seated, the thigh horizontal at the knee's height
# when the platform is at (0, 0.70 m, 0, 0); the hip lies behind the foot along X. For a drawer
# at 25° of knee flexion with the knee above the platform origin: hip_m = [0.19, 1.622].
hip_m = [0.45, 1.214]
thigh_m = 0.45            # hip to knee centre (typical adult)
tibia_m = 0.396           # knee to ankle centre (the lab's typical value)
ankle_m = [0.0, 0.0, 0.118]   # ankle centre in the platform frame: the foot's height in the boot
tibia_dir = [0.0, 0.0, 1.0]   # ankle to knee in the platform frame (the platform normal)
# Shank and foot masses: with them, their weight is counted on the platform (all of it, the knee
# carrying none: the conservative bound). Typical adult of 80 kg:
# [mass]
# shank_kg = 3.7
# foot_kg = 1.2
"#;

/// The leg at one platform pose (fixed frame, metres and radians).
#[derive(Clone, Copy, Debug, PartialEq, Serialize, Deserialize, schemars::JsonSchema)]
pub struct LegState {
    /// Ankle centre A.
    pub ankle: [f64; 3],
    /// The tibia's knee point K (moves with the platform).
    pub knee: [f64; 3],
    /// Knee flexion φ (rad): the angle between thigh K − H and tibia A − K, 0 = straight.
    pub knee_flexion: f64,
    /// Hip flexion (rad): the thigh's angle from the downward vertical.
    pub hip_flexion: f64,
    /// Tibial rotation (rad), internal positive.
    pub tibial_rotation: f64,
    /// |K − H| − Lf (m): zero when the leg reaches the pose.
    pub thigh_residual_m: f64,
}

fn finite_in(field: &str, v: f64, lo: f64, hi: f64, unit: &str) -> Result<()> {
    if v.is_finite() && v >= lo && v <= hi {
        Ok(())
    } else {
        Err(Error::input(format!(
            "{field} must be in [{lo}, {hi}] {unit}, got {}",
            crate::text::number(v)
        )))
    }
}

impl Patient {
    /// The example patient ([`EXAMPLE_PATIENT_TOML`]).
    pub fn example() -> Patient {
        // The example is part of the library and parsed by its tests.
        Patient::from_toml_str(EXAMPLE_PATIENT_TOML, "example patient")
            .unwrap_or_else(|e| unreachable!("the example patient is valid: {e}"))
    }

    /// Parse and validate a patient file's text; `source` names it in messages.
    pub fn from_toml_str(text: &str, source: &str) -> Result<Patient> {
        let p: Patient =
            toml::from_str(text).map_err(|e| crate::error::toml_error(text, source, &e))?;
        crate::error::check_toml_array_lengths(text, source, &p)?;
        p.validated().map_err(|e| e.context(source))
    }

    /// Read a patient file.
    pub fn from_file(path: &std::path::Path) -> Result<Patient> {
        let text = crate::files::read_text(path)?;
        Patient::from_toml_str(&text, &path.display().to_string())
    }

    /// Check every field's domain; the tibia direction is normalized.
    pub fn validated(mut self) -> Result<Patient> {
        /// cos 60°: the largest angle between the tibia and the platform's normal.
        const TIBIA_MIN_COS: f64 = 0.5;
        if let Some(n) = &self.name {
            crate::error::refuse_control_chars("name", n)?;
        }
        if let Some(n) = &self.source {
            crate::error::refuse_control_chars("source", n)?;
        }
        finite_in("hip_m[0] (hx)", self.hip_m[0], -3.0, 3.0, "m")?;
        finite_in("hip_m[1] (hz)", self.hip_m[1], -3.0, 3.0, "m")?;
        finite_in("thigh_m", self.thigh_m, 0.2, 0.8, "m")?;
        finite_in("tibia_m", self.tibia_m, 0.2, 0.7, "m")?;
        for (i, v) in self.ankle_m.iter().enumerate() {
            finite_in(&format!("ankle_m[{i}]"), *v, -0.5, 0.5, "m")?;
        }
        let e = Vector3::from(self.tibia_dir);
        let norm = e.norm();
        if !norm.is_finite() || (norm - 1.0).abs() > 1e-3 {
            return Err(Error::input(format!(
                "tibia_dir must be a unit vector, got length {}",
                crate::text::number(norm)
            )));
        }
        let e = e / norm;
        if e.y.abs() > 1e-9 {
            return Err(Error::input(format!(
                "tibia_dir must lie in the platform's XZ plane (the leg is in the sagittal plane), \
                 got y = {}",
                e.y
            )));
        }
        // The boot holds the shank up from the platform: a tibia pointing into it (the
        // platform upside down, θ near ±180°) is a typing error.
        if e.z < TIBIA_MIN_COS {
            return Err(Error::input(format!(
                "tibia_dir = [{}, {}, {}] points {}° from the platform's normal: the tibia rises \
                 from the boot along it (within 60°, e.g. [0, 0, 1])",
                crate::text::number(e.x),
                crate::text::number(e.y),
                crate::text::number(e.z),
                crate::text::fixed(e.z.clamp(-1.0, 1.0).acos().to_degrees(), 1)
            )));
        }
        self.tibia_dir = [e.x, 0.0, e.z];
        // An ankle off the platform's XZ plane puts the leg out of the sagittal plane, which
        // the leg model does not follow (a tibial rotation would swing the knee sideways and
        // move the held hip).
        if self.ankle_m[1].abs() > 1e-6 {
            return Err(Error::input(format!(
                "ankle_m[1] (y) = {} m: the ankle must lie in the platform's XZ plane (y = 0), \
                 the leg in the sagittal plane",
                crate::text::number(self.ankle_m[1])
            )));
        }
        if (self.hip_m[0] - self.ankle_m[0]).abs() < 1e-3 {
            return Err(Error::input(
                "hip_m: the hip must lie behind the foot along X (hx differs from the ankle's x)",
            ));
        }
        if let Some(s) = &self.seat {
            s.validate_in_file()?;
        }
        if let Some(m) = &self.mass {
            finite_in("mass.shank_kg", m.shank_kg, 0.0, 20.0, "kg")?;
            finite_in("mass.foot_kg", m.foot_kg, 0.0, 10.0, "kg")?;
        }
        Ok(self)
    }

    /// The patient file's text (TOML).
    pub fn to_toml_string(&self) -> Result<String> {
        toml::to_string(self).map_err(|e| Error::Output(format!("cannot write the patient: {e}")))
    }

    /// +1 when the foot lies towards +X of the hip, −1 otherwise.
    pub(crate) fn facing(&self) -> f64 {
        if self.ankle_m[0] > self.hip_m[0] {
            1.0
        } else {
            -1.0
        }
    }

    /// The knee point in the platform frame: a + Lt·e.
    pub(crate) fn knee_in_platform(&self) -> Vector3<f64> {
        Vector3::from(self.ankle_m) + self.tibia_m * Vector3::from(self.tibia_dir)
    }

    /// The hip centre in the fixed frame.
    pub(crate) fn hip(&self) -> Vector3<f64> {
        Vector3::new(self.hip_m[0], 0.0, self.hip_m[1])
    }

    /// The leg at platform pose `x`.
    pub fn measure(&self, x: &Pose) -> LegState {
        let r = rotation(x[2], x[3]);
        let o = Vector3::new(x[0], 0.0, x[1]);
        let ankle = o + r * Vector3::from(self.ankle_m);
        let knee = o + r * self.knee_in_platform();
        let thigh = knee - self.hip();
        let tibia = ankle - knee;
        let down = Vector3::new(0.0, 0.0, -1.0);
        LegState {
            ankle: ankle.into(),
            knee: knee.into(),
            knee_flexion: angle_between(&thigh, &tibia),
            hip_flexion: angle_between(&thigh, &down),
            tibial_rotation: self.side.sign() * x[3],
            thigh_residual_m: thigh.norm() - self.thigh_m,
        }
    }

    /// The weight of shank and foot as the patient's wrench on the platform at pose `x`:
    /// `[Fx, Fy, Fz, Mx, My, Mz]` (N, N·m), fixed-frame axes, about the platform origin.
    pub fn leg_weight_wrench(&self, x: &Pose) -> Option<[f64; 6]> {
        let m = self.mass?;
        let leg = self.measure(x);
        let ankle = Vector3::from(leg.ankle);
        let knee = Vector3::from(leg.knee);
        let shank_c = knee + SHANK_COM_FROM_KNEE * (ankle - knee);
        let total = m.shank_kg + m.foot_kg;
        let o = Vector3::new(x[0], 0.0, x[1]);
        let c = if total > 0.0 {
            (m.shank_kg * shank_c + m.foot_kg * ankle) / total
        } else {
            ankle
        };
        let f = Vector3::new(0.0, 0.0, -STANDARD_GRAVITY * total);
        let moment = (c - o).cross(&f);
        Some([f.x, f.y, f.z, moment.x, moment.y, moment.z])
    }
}

/// The angle between two vectors in [0, π], accurate near 0 and π.
pub(crate) fn angle_between(a: &Vector3<f64>, b: &Vector3<f64>) -> f64 {
    a.cross(b).norm().atan2(a.dot(b))
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn example_patient_parses_and_sits_at_ninety_degrees() {
        let p = Patient::example();
        assert_eq!(p.tibia_m, 0.396);
        assert_eq!(p.ankle_m[2], 0.118);
        let leg = p.measure(&Pose::new(0.0, 0.70, 0.0, 0.0));
        assert!(leg.thigh_residual_m.abs() < 1e-12, "{leg:?}");
        assert!((leg.knee_flexion.to_degrees() - 90.0).abs() < 1e-9);
        assert!((leg.hip_flexion.to_degrees() - 90.0).abs() < 1e-9);
        assert!((leg.knee[2] - 1.214).abs() < 1e-12);
    }

    #[test]
    fn bad_patient_files_name_the_field() {
        let base = EXAMPLE_PATIENT_TOML;
        for (from, to, needle) in [
            ("thigh_m = 0.45", "thigh_m = 4.5", "thigh_m"),
            ("tibia_m = 0.396", "tibia_m = nan", "tibia_m"),
            (
                "tibia_dir = [0.0, 0.0, 1.0]",
                "tibia_dir = [0.0, 0.6, 0.8]",
                "XZ plane",
            ),
            (
                "tibia_dir = [0.0, 0.0, 1.0]",
                "tibia_dir = [0.0, 0.0, 2.0]",
                "unit",
            ),
            ("side = \"right\"", "side = \"both\"", "side"),
            (
                "hip_m = [0.45, 1.214]",
                "hip_m = [0.0, 1.214]",
                "behind the foot",
            ),
            ("name = \"example\"", "name = \"x\"\nknee_m = 1", "knee_m"),
        ] {
            let text = base.replace(from, to);
            assert_ne!(text, base);
            let e = Patient::from_toml_str(&text, "p.toml")
                .unwrap_err()
                .to_string();
            assert!(e.contains("p.toml") && e.contains(needle), "{needle}: {e}");
        }
        let e = Patient::from_toml_str(
            &format!("{base}\n[mass]\nshank_kg = -1\nfoot_kg = 1\n"),
            "p.toml",
        )
        .unwrap_err()
        .to_string();
        assert!(e.contains("mass.shank_kg"), "{e}");
    }

    #[test]
    fn leg_weight_is_a_downward_force_at_the_segments_centre() {
        let mut p = Patient::example();
        p.mass = Some(Masses {
            shank_kg: 3.0,
            foot_kg: 1.0,
        });
        let x = Pose::new(0.0, 0.7, 0.0, 0.0);
        let w = p.leg_weight_wrench(&x).unwrap();
        assert!((w[2] + 4.0 * STANDARD_GRAVITY).abs() < 1e-12);
        // Tibia vertical above the origin: no moment.
        assert!(w[4].abs() < 1e-12 && w[3].abs() < 1e-12);
        // Tilted: My = rz·Fx − rx·Fz with the centre's offset.
        let x = Pose::new(0.0, 0.7, 0.2, 0.0);
        let w = p.leg_weight_wrench(&x).unwrap();
        let h = (3.0 * (0.118 + 0.396 * (1.0 - SHANK_COM_FROM_KNEE)) + 1.0 * 0.118) / 4.0;
        let rx = h * 0.2f64.sin();
        assert!((w[4] - (-rx * w[2])).abs() < 1e-9, "{w:?}");
        assert!(Patient::example().leg_weight_wrench(&x).is_none());
    }
}
