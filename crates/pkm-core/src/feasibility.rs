//! The one definition of feasibility: the limits an exercise must respect and the constraint
//! values, `g ≥ 0` feasible, at one point of it.
//!
//! The per-pose report, the dense check, the design problem and the report's animation all read
//! their verdicts from [`Constraint::value`] here, generic over the number type so the optimizer
//! gets exact gradients of the very values the check judges by.
//!
//! - Singularity, the paper's (20): `2r − r² − ε ≥ 0` with `r = det Φx / det_ref`, det_ref the det
//!   of largest magnitude over the points considered (sign kept) and ε = [`Limits::det_ratio_margin`]:
//!   det keeps its sign and never comes within ε/2 of zero relative to det_ref.
//! - Strokes (21): `(q − l_min)/stroke ≥ 0` and `(l_max − q)/stroke ≥ 0`.
//! - Joint angles (22): `cos α − cos α_max ≥ 0`, smooth where the angle itself is not.

use crate::error::{Error, Result};
use crate::robot::Robot;
use crate::scalar::{Scalar, Sign};
use crate::singularity::LabCriterion;
use crate::wrench::WrenchBox;
use nalgebra::Vector4;
use serde::{Deserialize, Serialize};
use std::fmt;

/// Required value of the normalized singularity constraint by default (the paper asks > 0).
pub const DEFAULT_DET_RATIO_MARGIN: f64 = 1e-6;

/// Which set of limits an exercise must respect.
#[derive(
    Debug, Clone, Copy, PartialEq, Eq, Default, Serialize, Deserialize, schemars::JsonSchema,
)]
#[serde(rename_all = "snake_case")]
pub enum Profile {
    /// The paper's constraints: joint angles within 45°, det Φx keeps its sign.
    #[default]
    Paper,
    /// The real robot: the lab's joint limits (38°, 38°, 38°, 90°) and the lab controller's
    /// near-singular criterion (OTS ≥ 2°, |det Φx| ≥ 0.015) at every instant.
    Lab,
}

impl Profile {
    /// The name (`paper`, `lab`).
    pub fn as_str(&self) -> &'static str {
        match self {
            Profile::Paper => "paper",
            Profile::Lab => "lab",
        }
    }
}

impl std::str::FromStr for Profile {
    type Err = Error;
    fn from_str(s: &str) -> Result<Self> {
        match s.trim().to_ascii_lowercase().as_str() {
            "paper" => Ok(Profile::Paper),
            "lab" => Ok(Profile::Lab),
            _ => Err(Error::input(format!(
                "unknown profile '{s}' (known: paper, lab)"
            ))),
        }
    }
}

impl fmt::Display for Profile {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        f.write_str(self.as_str())
    }
}

/// Margins required on top of a profile's limits (all zero by default).
#[derive(Debug, Clone, Copy, PartialEq, Default, Serialize, Deserialize, schemars::JsonSchema)]
#[serde(deny_unknown_fields)]
pub struct Margins {
    /// Distance kept from both ends of every stroke (mm).
    #[serde(default)]
    pub stroke_mm: f64,
    /// Angle kept below every joint-angle limit (deg).
    #[serde(default)]
    pub joint_angle_deg: f64,
    /// Smallest OTS angle allowed at any instant (deg); the larger of this and the profile's.
    #[serde(default)]
    pub min_ots_deg: f64,
    /// Smallest |det Φx| allowed at any instant; the larger of this and the profile's.
    #[serde(default)]
    pub min_abs_det: f64,
    /// Largest |actuator force| allowed at any instant (N); none when absent.
    #[serde(
        default,
        rename = "max_force_N",
        skip_serializing_if = "Option::is_none"
    )]
    pub max_force_n: Option<f64>,
}

impl Margins {
    /// Check every margin's domain; `name` maps a field to the name the caller gave it (a flag
    /// or a key).
    pub fn validate(&self, name: &dyn Fn(&str) -> String) -> Result<()> {
        let check = |v: f64, field: &str, hi: f64, unit: &str| -> Result<()> {
            if !v.is_finite() || v < 0.0 {
                return Err(crate::error::RequestError::new(
                    name(field),
                    crate::text::number(v),
                    format!("must be a non-negative number of {unit}"),
                )
                .into());
            }
            if v >= hi {
                return Err(crate::error::RequestError::new(
                    name(field),
                    format!("{v:e} {unit}"),
                    format!("not plausible (must be below {hi} {unit})"),
                )
                .into());
            }
            Ok(())
        };
        check(self.stroke_mm, "stroke_mm", 140.0, "mm")?;
        check(self.joint_angle_deg, "joint_angle_deg", 90.0, "deg")?;
        check(self.min_ots_deg, "min_ots_deg", 45.0, "deg")?;
        check(self.min_abs_det, "min_abs_det", 1.0, "(det Φx)")?;
        if let Some(f) = self.max_force_n {
            if !(f.is_finite() && f > 0.0 && f < 1e6) {
                return Err(crate::error::RequestError::new(
                    name("max_force_N"),
                    crate::text::number(f),
                    "must be a positive number of N below 1e6",
                )
                .into());
            }
        }
        Ok(())
    }
}

/// The limits an exercise must respect along its whole length: a profile's, with margins.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize, schemars::JsonSchema)]
pub struct Limits {
    /// The profile the limits come from.
    #[serde(default)]
    pub profile: Profile,
    /// Shortest actuator length per limb as built (m).
    pub min_length_m: [f64; 4],
    /// Longest actuator length per limb as built (m).
    pub max_length_m: [f64; 4],
    /// Stroke per limb (m): the unit the stroke constraints are measured in.
    pub stroke_m: [f64; 4],
    /// The profile's largest joint angle per limb (deg).
    pub max_joint_angle_deg: [f64; 4],
    /// The profile's smallest |det Φx| (0: only the sign is kept).
    #[serde(default)]
    pub min_abs_det: f64,
    /// The profile's smallest OTS angle (deg; 0: none).
    #[serde(default)]
    pub min_ots_deg: f64,
    /// Actuator capacity per limb (N) when it is a limit (the lab profile, from the robot's
    /// actuators): |f_i| ≤ capacity at every instant.
    #[serde(
        default,
        rename = "capacity_N",
        skip_serializing_if = "Option::is_none"
    )]
    pub capacity_n: Option<[f64; 4]>,
    /// The wrenches the force limits (cap and capacity) must hold for: every wrench within this
    /// box around the nominal one (see [`crate::wrench`]); none: the nominal wrench only.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub wrench_box: Option<WrenchBox>,
    /// The robot's lab near-singular criterion: the floors of the `lab` profile, and the flags
    /// reported under any profile.
    #[serde(default)]
    pub lab_criterion: LabCriterion,
    /// Margins required on top.
    #[serde(default)]
    pub margins: Margins,
    /// Required value of the normalized singularity constraint `2r − r²`.
    pub det_ratio_margin: f64,
    /// det_ref taken from outside the points judged: a window of an exercise is judged against
    /// the whole exercise's reference (its sign says which side of det Φx = 0 the exercise runs
    /// on), not its own. None: the points' own det of largest magnitude.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub reference_det: Option<f64>,
}

impl Limits {
    /// The robot's strokes as built and its active joint-angle limits: the paper's profile
    /// (unless the robot's active limits were changed).
    pub fn of(robot: &Robot) -> Limits {
        Limits::of_criterion(robot, robot.near_singular)
    }

    /// [`Limits::of`] for one layout: the near-singular flags of its hole configuration (see
    /// [`Robot::near_singular_for`]).
    pub fn of_layout(robot: &Robot, geometry: &crate::robot::Geometry) -> Limits {
        Limits::of_criterion(robot, robot.near_singular_for(geometry))
    }

    fn of_criterion(robot: &Robot, lab_criterion: crate::singularity::LabCriterion) -> Limits {
        let s = &robot.strokes;
        Limits {
            profile: Profile::Paper,
            min_length_m: s.min_length_m,
            max_length_m: std::array::from_fn(|i| s.max_length(i)),
            stroke_m: s.stroke_m,
            max_joint_angle_deg: robot.joint_limits.max_angle_deg,
            min_abs_det: 0.0,
            min_ots_deg: 0.0,
            capacity_n: None,
            wrench_box: None,
            lab_criterion,
            margins: Margins::default(),
            det_ratio_margin: DEFAULT_DET_RATIO_MARGIN,
            reference_det: None,
        }
    }

    /// A profile's limits for the robot: `paper` keeps the robot's active joint limits (the
    /// paper's 45° unless changed); `lab` takes the lab's joint limits, the lab controller's
    /// near-singular criterion and the actuators' capacity (when the robot states one).
    pub fn profile(robot: &Robot, profile: Profile) -> Limits {
        Limits::profile_of(Limits::of(robot), robot, profile)
    }

    /// [`Limits::profile`] for one layout: under `lab`, the near-singular floors of its hole
    /// configuration (CF3 of the 3UPS-RPU: |det Φx| ≥ 0.005), see [`Robot::near_singular_for`].
    pub fn profile_of_layout(
        robot: &Robot,
        geometry: &crate::robot::Geometry,
        profile: Profile,
    ) -> Limits {
        Limits::profile_of(Limits::of_layout(robot, geometry), robot, profile)
    }

    fn profile_of(base: Limits, robot: &Robot, profile: Profile) -> Limits {
        match profile {
            Profile::Paper => base,
            Profile::Lab => Limits {
                profile,
                max_joint_angle_deg: robot.joint_limits.lab_deg,
                min_abs_det: base.lab_criterion.min_abs_det,
                min_ots_deg: base.lab_criterion.min_ots_deg,
                capacity_n: robot.actuators.as_ref().map(|a| a.capacity_n),
                ..base
            },
        }
    }

    /// The same limits with these margins on top; a margin that leaves no room is refused: a
    /// stroke margin kept from both ends that covers a whole stroke, a joint-angle margin at or
    /// above a limb's limit (the allowed angle would turn negative, and the cosine test would
    /// read it as its opposite).
    pub fn with_margins(mut self, margins: Margins) -> Result<Limits> {
        for i in 0..4 {
            let stroke_mm = self.stroke_m[i] * 1e3;
            if 2.0 * margins.stroke_mm >= stroke_mm {
                return Err(Error::input(format!(
                    "stroke margin {} mm from both ends leaves no room in limb {}'s {} mm stroke",
                    crate::text::number(margins.stroke_mm),
                    i + 1,
                    crate::text::fixed(stroke_mm, 1)
                )));
            }
            if margins.joint_angle_deg >= self.max_joint_angle_deg[i] {
                return Err(Error::input(format!(
                    "joint-angle margin {}° leaves no room below limb {}'s {}° limit (profile {})",
                    crate::text::number(margins.joint_angle_deg),
                    i + 1,
                    self.max_joint_angle_deg[i],
                    self.profile
                )));
            }
        }
        self.margins = margins;
        Ok(self)
    }

    /// Shortest length allowed for limb `i` (0-based): as built plus the stroke margin (m).
    pub fn min_length(&self, i: usize) -> f64 {
        self.min_length_m[i] + self.margins.stroke_mm * 1e-3
    }

    /// Longest length allowed for limb `i` (0-based) (m).
    pub fn max_length(&self, i: usize) -> f64 {
        self.max_length_m[i] - self.margins.stroke_mm * 1e-3
    }

    /// Largest joint angle allowed for limb `i` (0-based) (deg).
    pub fn max_joint_angle(&self, i: usize) -> f64 {
        self.max_joint_angle_deg[i] - self.margins.joint_angle_deg
    }

    /// Smallest |det Φx| allowed (0: only the sign is kept).
    pub fn abs_det_floor(&self) -> f64 {
        self.min_abs_det.max(self.margins.min_abs_det)
    }

    /// Smallest OTS angle allowed (deg; 0: none).
    pub fn ots_floor_deg(&self) -> f64 {
        self.min_ots_deg.max(self.margins.min_ots_deg)
    }

    /// The same limits with the robot's actuator capacity as a limit (the lab profile has it).
    pub fn with_capacity(mut self, robot: &Robot) -> Result<Limits> {
        match &robot.actuators {
            Some(a) => {
                self.capacity_n = Some(a.capacity_n);
                Ok(self)
            }
            None => Err(Error::input(format!(
                "capacity: robot {} states no actuator capacity (an [actuators] table with \
                 capacity_N)",
                robot.name
            ))),
        }
    }

    /// Largest |force| allowed on limb `i` (0-based) (N): the smaller of the force cap and the
    /// actuator's capacity; none when neither applies.
    pub fn force_cap(&self, i: usize) -> Option<f64> {
        match (self.margins.max_force_n, self.capacity_n.map(|c| c[i])) {
            (Some(a), Some(b)) => Some(a.min(b)),
            (a, b) => a.or(b),
        }
    }

    /// The constraints at each point, in a fixed order: singularity, the four stroke minima, the
    /// four stroke maxima, the four joint angles; then, when the profile or the margins ask for
    /// them, the near-singular det and OTS floors and the four force caps.
    pub fn constraints(&self) -> Vec<Constraint> {
        let mut v = vec![Constraint::Singularity];
        v.extend((1..=4).map(Constraint::StrokeMin));
        v.extend((1..=4).map(Constraint::StrokeMax));
        v.extend((1..=4).map(Constraint::JointAngle));
        if self.abs_det_floor() > 0.0 {
            v.push(Constraint::NearSingularDet);
        }
        if self.ots_floor_deg() > 0.0 {
            v.push(Constraint::Ots);
        }
        if self.needs_forces() {
            v.extend((1..=4).map(Constraint::Force));
        }
        v
    }

    /// True when every limb's joint angle keeps its limit ([`Constraint::JointAngle`]'s own
    /// test), given cos α of each limb.
    pub fn joint_angles_within(&self, cos_joint_angles: &[f64; 4]) -> bool {
        (1..=4).all(|l| {
            Constraint::JointAngle(l).limb_value(self, 0.0, cos_joint_angles[l - 1]) >= 0.0
        })
    }

    /// True when the OTS angle enters the constraints.
    pub fn needs_ots(&self) -> bool {
        self.ots_floor_deg() > 0.0
    }

    /// True when forces enter the constraints at every point (a force cap or the capacity).
    pub fn needs_forces(&self) -> bool {
        self.margins.max_force_n.is_some() || self.capacity_n.is_some()
    }
}

/// What the constraints read at one point.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct PointValues<T: Scalar> {
    /// det Φx.
    pub det: T,
    /// Actuator lengths (m).
    pub lengths: Vector4<T>,
    /// cos α of each limb's joint angle.
    pub cos_joint_angles: [T; 4],
    /// The OTS angle (rad), when the constraints need it.
    pub ots_angle: Option<T>,
    /// The actuator forces (N), when the constraints need them; `None` inside also when they
    /// are undefined.
    pub forces: Option<Option<Vector4<T>>>,
    /// The largest |f_i| over the limits' wrench box (N), when there is one: what the force
    /// limits judge instead of the nominal forces.
    pub worst_forces: Option<Vector4<T>>,
}

/// A paper's difficulty: the kind of limit an exercise runs into.
#[derive(
    Debug,
    Clone,
    Copy,
    PartialEq,
    Eq,
    Hash,
    PartialOrd,
    Ord,
    Serialize,
    Deserialize,
    schemars::JsonSchema,
)]
#[serde(rename_all = "snake_case")]
pub enum Difficulty {
    /// (1) A Type-II singularity: det Φx changes sign or vanishes.
    Singularity,
    /// (2) An actuator out of its stroke.
    Stroke,
    /// (3) A joint angle over its limit.
    JointAngle,
    /// The lab controller's near-singular criterion (|det Φx| or OTS angle below its floor).
    NearSingular,
    /// An actuator force over its cap.
    Force,
}

impl Difficulty {
    /// The name used in JSON and text.
    pub fn as_str(&self) -> &'static str {
        match self {
            Difficulty::Singularity => "singularity",
            Difficulty::Stroke => "stroke",
            Difficulty::JointAngle => "joint_angle",
            Difficulty::NearSingular => "near_singular",
            Difficulty::Force => "force",
        }
    }
}

impl fmt::Display for Difficulty {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        f.write_str(self.as_str())
    }
}

/// One constraint at a point; limbs are numbered 1-4.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Hash, Serialize, Deserialize, schemars::JsonSchema)]
#[serde(tag = "kind", content = "limb", rename_all = "snake_case")]
pub enum Constraint {
    /// The paper's (20): det Φx keeps det_ref's sign.
    Singularity,
    /// (21): the limb's actuator at or above its shortest length.
    StrokeMin(usize),
    /// (21): the limb's actuator at or below its longest length.
    StrokeMax(usize),
    /// (22): the limb's joint angle within its limit.
    JointAngle(usize),
    /// |det Φx| at or above its floor, sign kept.
    NearSingularDet,
    /// The OTS angle at or above its floor.
    Ots,
    /// The limb's |actuator force| at or below the cap.
    Force(usize),
}

impl Constraint {
    /// The difficulty this constraint guards against.
    pub fn difficulty(&self) -> Difficulty {
        match self {
            Constraint::Singularity => Difficulty::Singularity,
            Constraint::StrokeMin(_) | Constraint::StrokeMax(_) => Difficulty::Stroke,
            Constraint::JointAngle(_) => Difficulty::JointAngle,
            Constraint::NearSingularDet | Constraint::Ots => Difficulty::NearSingular,
            Constraint::Force(_) => Difficulty::Force,
        }
    }

    /// The limb (1-4), when the constraint is about one.
    pub fn limb(&self) -> Option<usize> {
        match self {
            Constraint::Singularity | Constraint::NearSingularDet | Constraint::Ots => None,
            Constraint::StrokeMin(l)
            | Constraint::StrokeMax(l)
            | Constraint::JointAngle(l)
            | Constraint::Force(l) => Some(*l),
        }
    }

    /// A short description naming the paper's equation.
    pub fn describe(&self) -> String {
        match self {
            Constraint::Singularity => "singularity (20)".into(),
            Constraint::StrokeMin(l) => format!("limb {l} below its stroke (21)"),
            Constraint::StrokeMax(l) => format!("limb {l} above its stroke (21)"),
            Constraint::JointAngle(l) => format!("limb {l} joint angle (22)"),
            Constraint::NearSingularDet => "|det Φx| below its floor (near singular)".into(),
            Constraint::Ots => "OTS angle below its floor (near singular)".into(),
            Constraint::Force(l) => format!("limb {l} force over its cap or capacity"),
        }
    }

    /// The constraint's value at a point, `g ≥ 0` feasible, in its normalized unit (see the
    /// module docs); `det_ref` is the reference det of the points considered together.
    #[inline]
    pub fn value<T: Scalar>(&self, limits: &Limits, p: &PointValues<T>, det_ref: T) -> T {
        match *self {
            Constraint::Singularity => {
                if det_ref.value() == 0.0 {
                    T::from_f64(-1.0)
                } else {
                    let r = p.det / det_ref;
                    r + r - r.sq() - limits.det_ratio_margin
                }
            }
            Constraint::StrokeMin(l) | Constraint::StrokeMax(l) | Constraint::JointAngle(l) => {
                self.limb_value(limits, p.lengths[l - 1], p.cos_joint_angles[l - 1])
            }
            Constraint::NearSingularDet => {
                let floor = limits.abs_det_floor();
                match det_ref.sign() {
                    Sign::Positive => p.det / floor - 1.0,
                    Sign::Negative => -p.det / floor - 1.0,
                    _ => T::from_f64(-1.0),
                }
            }
            Constraint::Ots => {
                // sin(a − a_min)/cos(a_min): 0 at the floor, 1 at 90°, smooth in a.
                let floor = limits.ots_floor_deg().to_radians();
                match p.ots_angle {
                    Some(a) => {
                        let (s, c) = a.sin_cos();
                        (s * floor.cos() - c * floor.sin()) / floor.cos()
                    }
                    None => T::from_f64(-1.0),
                }
            }
            Constraint::Force(l) => match (
                p.worst_forces.map(Some).or(p.forces),
                limits.force_cap(l - 1),
            ) {
                (Some(Some(f)), Some(cap)) => -(f[l - 1] / cap).sq() + 1.0,
                (_, None) => T::one(),
                _ => T::from_f64(-1.0),
            },
        }
    }

    /// The value of a constraint that reads one limb only (its stroke ends and joint angle)
    /// from that limb's length `q` (m) and cos α; `g ≥ 0` feasible. Other constraints, which
    /// couple the limbs, give 0 here.
    #[inline]
    pub fn limb_value<T: Scalar>(&self, limits: &Limits, q: T, cos_angle: T) -> T {
        match *self {
            Constraint::StrokeMin(l) => (q - limits.min_length(l - 1)) / limits.stroke_m[l - 1],
            Constraint::StrokeMax(l) => (-q + limits.max_length(l - 1)) / limits.stroke_m[l - 1],
            Constraint::JointAngle(l) => {
                cos_angle - limits.max_joint_angle(l - 1).to_radians().cos()
            }
            _ => T::zero(),
        }
    }

    /// True for the constraints that read one limb only (strokes and joint angles).
    pub fn is_per_limb(&self) -> bool {
        matches!(
            self,
            Constraint::StrokeMin(_) | Constraint::StrokeMax(_) | Constraint::JointAngle(_)
        )
    }

    /// How far a point is from this limit as a fraction in [0, 1]: 1 at mid-stroke or with the
    /// limb along the normal, 0 at (or beyond) the limit. The animation colours limbs by it.
    pub fn fraction(&self, limits: &Limits, value: f64) -> f64 {
        let full = match *self {
            Constraint::Singularity
            | Constraint::NearSingularDet
            | Constraint::Ots
            | Constraint::Force(_) => 1.0,
            Constraint::StrokeMin(l) | Constraint::StrokeMax(l) => {
                0.5 * (limits.max_length(l - 1) - limits.min_length(l - 1)) / limits.stroke_m[l - 1]
            }
            Constraint::JointAngle(l) => 1.0 - limits.max_joint_angle(l - 1).to_radians().cos(),
        };
        if full > 0.0 {
            (value / full).clamp(0.0, 1.0)
        } else {
            0.0
        }
    }
}

impl fmt::Display for Constraint {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        f.write_str(&self.describe())
    }
}

/// The constraint values of points considered together, point by point and in the order of
/// `constraints`: det_ref is the det of largest magnitude among them (by value, sign kept).
pub(crate) fn values_of<T: Scalar>(
    limits: &Limits,
    constraints: &[Constraint],
    points: &[PointValues<T>],
    mut emit: impl FnMut(usize, usize, T),
) {
    let Some(det_ref) = points
        .get(reference_index(points.iter().map(|p| p.det.value())))
        .map(|p| limits.reference_det.map_or(p.det, T::from_f64))
    else {
        return;
    };
    for (k, p) in points.iter().enumerate() {
        for (j, c) in constraints.iter().enumerate() {
            emit(k, j, c.value(limits, p, det_ref));
        }
    }
}

/// A build tolerance: each of the 11 numbers of a layout may be off independently, the 7
/// lengths by ±`mm` and the 4 angles by ±`deg` (an ordinary boring and assembly error).
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize, schemars::JsonSchema)]
#[serde(deny_unknown_fields)]
pub struct Tolerance {
    /// Length tolerance (mm).
    pub mm: f64,
    /// Angle tolerance (deg).
    pub deg: f64,
}

impl Tolerance {
    /// A validated tolerance: 0 ≤ mm ≤ 50, 0 ≤ deg ≤ 20.
    pub fn new(mm: f64, deg: f64) -> Result<Tolerance> {
        if !(mm.is_finite() && (0.0..=50.0).contains(&mm)) {
            return Err(Error::input(format!(
                "tolerance: the length tolerance must be in [0, 50] mm, got {mm}"
            )));
        }
        if !(deg.is_finite() && (0.0..=20.0).contains(&deg)) {
            return Err(Error::input(format!(
                "tolerance: the angle tolerance must be in [0, 20] deg, got {deg}"
            )));
        }
        if mm == 0.0 && deg == 0.0 {
            return Err(Error::input(
                "tolerance: 0 mm and 0° is the nominal layout alone: give a tolerance with room, \
                 or none",
            ));
        }
        // −0 prints as "±-0 mm".
        Ok(Tolerance {
            mm: mm + 0.0,
            deg: deg + 0.0,
        })
    }

    /// The half-width of the box for each of the 11 numbers, in the order of
    /// [`crate::robot::GEOMETRY_NAMES`] (m and rad).
    pub fn half_widths(&self) -> [f64; 11] {
        std::array::from_fn(|i| {
            if matches!(i, 4 | 5 | 9 | 10) {
                self.deg.to_radians()
            } else {
                self.mm * 1e-3
            }
        })
    }
}

/// The index of the det of largest magnitude (the paper's det_ref), by value; 0 when empty.
pub(crate) fn reference_index(dets: impl IntoIterator<Item = f64>) -> usize {
    let mut best = (0, f64::NEG_INFINITY);
    for (k, d) in dets.into_iter().enumerate() {
        if d.abs() > best.1 {
            best = (k, d.abs());
        }
    }
    best.0
}

#[cfg(test)]
mod tests {
    use super::*;

    fn point(det: f64, q: [f64; 4], angles_deg: [f64; 4]) -> PointValues<f64> {
        PointValues {
            det,
            lengths: Vector4::from(q),
            cos_joint_angles: angles_deg.map(|a: f64| a.to_radians().cos()),
            worst_forces: None,
            ots_angle: None,
            forces: None,
        }
    }

    #[test]
    fn values_follow_the_papers_constraints() {
        let robot = Robot::upv_3ups_rpu();
        let limits = Limits::of(&robot);
        let cs = limits.constraints();
        assert_eq!(cs.len(), 13);
        let p = point(0.02, [0.70, 0.6474, 0.95, 0.60], [10.0, 20.0, 30.0, 46.0]);
        let g: Vec<f64> = cs.iter().map(|c| c.value(&limits, &p, 0.04)).collect();
        // r = 0.5: 2r − r² = 0.75.
        assert!((g[0] - (0.75 - 1e-6)).abs() < 1e-15);
        assert!((g[1] - (0.70 - 0.6537) / 0.28).abs() < 1e-15);
        assert_eq!(g[2], 0.0, "exactly at l_min is feasible");
        // Limb 3 at 0.95 m is above l_max = 0.9302 m.
        assert!((g[7] - (0.9302 - 0.95) / 0.28).abs() < 1e-12 && g[7] < 0.0);
        assert!((g[9] - (10f64.to_radians().cos() - 45f64.to_radians().cos())).abs() < 1e-15);
        assert!(g[12] < 0.0, "46° is over the paper's 45°");
        let violated: Vec<Difficulty> = cs
            .iter()
            .zip(&g)
            .filter(|(_, v)| **v < 0.0)
            .map(|(c, _)| c.difficulty())
            .collect();
        assert_eq!(violated, vec![Difficulty::Stroke, Difficulty::JointAngle]);
        // Opposite sign to det_ref, or zero: singular.
        assert!(
            Constraint::Singularity.value(&limits, &point(-0.01, [0.7; 4], [0.0; 4]), 0.04) < 0.0
        );
        assert!(
            Constraint::Singularity.value(&limits, &point(0.0, [0.7; 4], [0.0; 4]), 0.04) < 0.0
        );
        assert!(
            Constraint::Singularity.value(&limits, &point(-0.03, [0.7; 4], [0.0; 4]), -0.04) > 0.0
        );
        assert_eq!(reference_index([0.01, -0.05, 0.03]), 1);
    }

    #[test]
    fn kinds_serialize_by_name() {
        let j = serde_json::to_string(&Constraint::StrokeMax(3)).unwrap();
        assert_eq!(j, r#"{"kind":"stroke_max","limb":3}"#);
        let back: Constraint = serde_json::from_str(&j).unwrap();
        assert_eq!(back, Constraint::StrokeMax(3));
        assert_eq!(
            serde_json::to_string(&Difficulty::JointAngle).unwrap(),
            "\"joint_angle\""
        );
        let limits = Limits::of(&Robot::upv_3ups_rpu());
        assert_eq!(Constraint::StrokeMin(1).fraction(&limits, 0.5), 1.0);
        assert_eq!(Constraint::StrokeMin(1).fraction(&limits, -0.1), 0.0);
    }
}
