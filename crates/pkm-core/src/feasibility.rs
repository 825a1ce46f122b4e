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

use crate::robot::Robot;
use crate::scalar::Scalar;
use nalgebra::Vector4;
use serde::{Deserialize, Serialize};
use std::fmt;

/// Required value of the normalized singularity constraint by default (the paper asks > 0).
pub const DEFAULT_DET_RATIO_MARGIN: f64 = 1e-6;

/// The limits an exercise must respect along its whole length.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct Limits {
    /// Shortest admissible actuator length per limb (m).
    pub min_length_m: [f64; 4],
    /// Longest admissible actuator length per limb (m).
    pub max_length_m: [f64; 4],
    /// Stroke per limb (m): the unit the stroke constraints are measured in.
    pub stroke_m: [f64; 4],
    /// Largest joint angle per limb (deg).
    pub max_joint_angle_deg: [f64; 4],
    /// Required value of the normalized singularity constraint `2r − r²`.
    pub det_ratio_margin: f64,
}

impl Limits {
    /// The robot's strokes as built and its active joint-angle limits.
    pub fn of(robot: &Robot) -> Limits {
        let s = &robot.strokes;
        Limits {
            min_length_m: s.min_length_m,
            max_length_m: std::array::from_fn(|i| s.max_length(i)),
            stroke_m: s.stroke_m,
            max_joint_angle_deg: robot.joint_limits.max_angle_deg,
            det_ratio_margin: DEFAULT_DET_RATIO_MARGIN,
        }
    }

    /// The constraints at each point, in a fixed order: singularity, the four stroke minima, the
    /// four stroke maxima, the four joint angles.
    pub fn constraints(&self) -> Vec<Constraint> {
        let mut v = vec![Constraint::Singularity];
        v.extend((1..=4).map(Constraint::StrokeMin));
        v.extend((1..=4).map(Constraint::StrokeMax));
        v.extend((1..=4).map(Constraint::JointAngle));
        v
    }
}

/// What the constraints read at one point.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct PointValues<T> {
    /// det Φx.
    pub det: T,
    /// Actuator lengths (m).
    pub lengths: Vector4<T>,
    /// cos α of each limb's joint angle.
    pub cos_joint_angles: [T; 4],
}

/// A paper's difficulty: the kind of limit an exercise runs into.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Hash, PartialOrd, Ord, Serialize, Deserialize)]
#[serde(rename_all = "snake_case")]
pub enum Difficulty {
    /// (1) A Type-II singularity: det Φx changes sign or vanishes.
    Singularity,
    /// (2) An actuator out of its stroke.
    Stroke,
    /// (3) A joint angle over its limit.
    JointAngle,
}

impl Difficulty {
    /// The name used in JSON and text.
    pub fn as_str(&self) -> &'static str {
        match self {
            Difficulty::Singularity => "singularity",
            Difficulty::Stroke => "stroke",
            Difficulty::JointAngle => "joint_angle",
        }
    }
}

impl fmt::Display for Difficulty {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        f.write_str(self.as_str())
    }
}

/// One constraint at a point; limbs are numbered 1-4.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Hash, Serialize, Deserialize)]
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
}

impl Constraint {
    /// The difficulty this constraint guards against.
    pub fn difficulty(&self) -> Difficulty {
        match self {
            Constraint::Singularity => Difficulty::Singularity,
            Constraint::StrokeMin(_) | Constraint::StrokeMax(_) => Difficulty::Stroke,
            Constraint::JointAngle(_) => Difficulty::JointAngle,
        }
    }

    /// The limb (1-4), when the constraint is about one.
    pub fn limb(&self) -> Option<usize> {
        match self {
            Constraint::Singularity => None,
            Constraint::StrokeMin(l) | Constraint::StrokeMax(l) | Constraint::JointAngle(l) => {
                Some(*l)
            }
        }
    }

    /// A short description naming the paper's equation.
    pub fn describe(&self) -> String {
        match self {
            Constraint::Singularity => "singularity (20)".into(),
            Constraint::StrokeMin(l) => format!("limb {l} below its stroke (21)"),
            Constraint::StrokeMax(l) => format!("limb {l} above its stroke (21)"),
            Constraint::JointAngle(l) => format!("limb {l} joint angle (22)"),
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
            Constraint::StrokeMin(l) => {
                (p.lengths[l - 1] - limits.min_length_m[l - 1]) / limits.stroke_m[l - 1]
            }
            Constraint::StrokeMax(l) => {
                (-p.lengths[l - 1] + limits.max_length_m[l - 1]) / limits.stroke_m[l - 1]
            }
            Constraint::JointAngle(l) => {
                p.cos_joint_angles[l - 1] - limits.max_joint_angle_deg[l - 1].to_radians().cos()
            }
        }
    }

    /// How far a point is from this limit as a fraction in [0, 1]: 1 at mid-stroke or with the
    /// limb along the normal, 0 at (or beyond) the limit. The animation colours limbs by it.
    pub fn fraction(&self, limits: &Limits, value: f64) -> f64 {
        let full = match *self {
            Constraint::Singularity => 1.0,
            Constraint::StrokeMin(l) | Constraint::StrokeMax(l) => {
                0.5 * (limits.max_length_m[l - 1] - limits.min_length_m[l - 1])
                    / limits.stroke_m[l - 1]
            }
            Constraint::JointAngle(l) => 1.0 - limits.max_joint_angle_deg[l - 1].to_radians().cos(),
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

/// The index of the det of largest magnitude (the paper's det_ref), by value; 0 when empty.
pub fn reference_index(dets: impl IntoIterator<Item = f64>) -> usize {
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
