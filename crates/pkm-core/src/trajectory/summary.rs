//! A trajectory's summary for `pkm traj show`: duration and the range of each pose coordinate.

use super::{sampling, Pose, Trajectory};
use crate::error::Result;
use crate::text::fixed;
use serde::Serialize;
use std::fmt;

/// The smallest and largest value of one coordinate.
#[derive(Clone, Copy, Debug, PartialEq, Serialize, serde::Deserialize, schemars::JsonSchema)]
pub struct Range {
    /// Smallest value.
    pub min: f64,
    /// Largest value.
    pub max: f64,
}

impl Range {
    /// The range of `values` (min +∞, max −∞ when empty).
    pub fn of(values: impl Iterator<Item = f64>) -> Range {
        values.fold(
            Range {
                min: f64::INFINITY,
                max: f64::NEG_INFINITY,
            },
            |r, v| Range {
                min: r.min.min(v),
                max: r.max.max(v),
            },
        )
    }
}

/// A pose in display units: metres and degrees.
#[derive(Clone, Copy, Debug, PartialEq, Serialize, schemars::JsonSchema)]
pub struct PoseReport {
    /// xm (m).
    pub x_m: f64,
    /// zm (m).
    pub z_m: f64,
    /// θ (deg).
    pub theta_deg: f64,
    /// ψ (deg).
    pub psi_deg: f64,
}

impl From<Pose> for PoseReport {
    fn from(p: Pose) -> PoseReport {
        PoseReport {
            x_m: p[0],
            z_m: p[1],
            theta_deg: p[2].to_degrees(),
            psi_deg: p[3].to_degrees(),
        }
    }
}

/// What `pkm traj show` prints (and writes as JSON).
#[derive(Clone, Debug, PartialEq, Serialize, schemars::JsonSchema)]
pub struct Summary {
    /// Exercise name.
    pub name: String,
    /// One-line description.
    pub description: String,
    /// `"analytic"` or `"recorded"`.
    pub kind: String,
    /// Number of segments (analytic) or samples (recorded).
    pub parts: usize,
    /// Duration `T` (s).
    pub duration_s: f64,
    /// Step of the grid the ranges were taken on (s).
    pub step_s: f64,
    /// Number of grid samples.
    pub samples: usize,
    /// Pose at t = 0.
    pub start: PoseReport,
    /// Pose at t = T.
    pub end: PoseReport,
    /// Range of xm over the grid (m).
    pub x_m: Range,
    /// Range of zm over the grid (m).
    pub z_m: Range,
    /// Range of θ over the grid (deg).
    pub theta_deg: Range,
    /// Range of ψ over the grid (deg).
    pub psi_deg: Range,
    /// Largest speed of the platform origin, `|(ẋm, żm)|`, over the grid (m/s).
    pub max_speed_m_s: f64,
    /// The definition as TOML (analytic paths; null for a recording).
    pub definition_toml: Option<String>,
}

/// One built-in exercise in `pkm traj list --json`.
#[derive(Clone, Debug, PartialEq, Serialize, schemars::JsonSchema)]
pub struct BuiltinEntry {
    /// One-line description.
    pub description: String,
    /// Duration (s).
    pub duration_s: f64,
}

/// The built-in exercises, serialized as an object keyed by name in the library's order.
#[derive(Clone, Debug, PartialEq)]
pub struct BuiltinList(pub Vec<(String, BuiltinEntry)>);

impl BuiltinList {
    /// Every built-in exercise.
    pub fn all() -> Result<Self> {
        super::builtin_names()
            .iter()
            .map(|n| {
                Ok((
                    n.to_string(),
                    BuiltinEntry {
                        description: super::builtin_description(n)?.to_string(),
                        duration_s: super::builtin(n)?.duration(),
                    },
                ))
            })
            .collect::<Result<Vec<_>>>()
            .map(BuiltinList)
    }
}

impl Serialize for BuiltinList {
    fn serialize<S: serde::Serializer>(&self, s: S) -> std::result::Result<S::Ok, S::Error> {
        use serde::ser::SerializeMap;
        let mut m = s.serialize_map(Some(self.0.len()))?;
        for (k, v) in &self.0 {
            m.serialize_entry(k, v)?;
        }
        m.end()
    }
}

/// Summarize a trajectory over a dense grid of step `dt` (s), e.g.
/// [`sampling::DENSE_STEP_S`].
pub fn summarize(traj: &Trajectory, dt: f64) -> Result<Summary> {
    let samples = sampling::dense(traj, dt)?;
    let poses = samples.poses();
    let coord = |i: usize| poses.iter().map(move |p| p[i]);
    let (kind, parts) = match traj {
        Trajectory::Analytic(p) => ("analytic", p.segment_count()),
        Trajectory::Recorded(r) => ("recorded", r.len()),
    };
    // Analytic paths have exact ranges; a recording's extremes lie on its rows (the pose is
    // linear between them), which the samples need not hit.
    let exact = |i: usize| -> Option<Range> {
        match traj {
            Trajectory::Analytic(p) => {
                let (min, max) = p.ranges()[i];
                Some(Range { min, max })
            }
            Trajectory::Recorded(r) => Some(Range::of(r.poses().iter().map(|p| p[i]))),
        }
    };
    let deg = |r: Range| Range {
        min: r.min.to_degrees(),
        max: r.max.to_degrees(),
    };
    let max_speed = samples
        .states
        .iter()
        .map(|s| s.velocity[0].hypot(s.velocity[1]))
        .fold(0.0, f64::max);
    Ok(Summary {
        name: traj.name().to_string(),
        description: traj.description().to_string(),
        kind: kind.to_string(),
        parts,
        duration_s: traj.duration(),
        step_s: dt,
        samples: samples.len(),
        start: poses[0].into(),
        end: poses[poses.len() - 1].into(),
        x_m: exact(0).unwrap_or_else(|| Range::of(coord(0))),
        z_m: exact(1).unwrap_or_else(|| Range::of(coord(1))),
        theta_deg: deg(exact(2).unwrap_or_else(|| Range::of(coord(2)))),
        psi_deg: deg(exact(3).unwrap_or_else(|| Range::of(coord(3)))),
        max_speed_m_s: max_speed,
        definition_toml: match traj {
            Trajectory::Analytic(p) => Some(p.to_toml_string()?),
            Trajectory::Recorded(_) => None,
        },
    })
}

impl Summary {
    /// The summary as pretty-printed JSON.
    pub fn to_json(&self) -> String {
        serde_json::to_string_pretty(self).unwrap_or_else(|e| format!("{{\"error\": \"{e}\"}}"))
    }
}

impl fmt::Display for Summary {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        let parts = if self.kind == "analytic" {
            "segment(s)"
        } else {
            "sample(s)"
        };
        writeln!(f, "{}: {}", self.name, self.description)?;
        writeln!(
            f,
            "  {} trajectory, {} {parts}, duration {:.3} s ({} grid samples at {} s)",
            self.kind, self.parts, self.duration_s, self.samples, self.step_s
        )?;
        let pose = |p: &PoseReport| {
            format!(
                "x = {} m, z = {} m, θ = {}°, ψ = {}°",
                fixed(p.x_m, 4),
                fixed(p.z_m, 4),
                fixed(p.theta_deg, 3),
                fixed(p.psi_deg, 3)
            )
        };
        writeln!(f, "  start: {}", pose(&self.start))?;
        writeln!(f, "  end:   {}", pose(&self.end))?;
        writeln!(
            f,
            "  x: [{}, {}] m",
            fixed(self.x_m.min, 4),
            fixed(self.x_m.max, 4)
        )?;
        writeln!(
            f,
            "  z: [{}, {}] m",
            fixed(self.z_m.min, 4),
            fixed(self.z_m.max, 4)
        )?;
        writeln!(
            f,
            "  θ: [{}, {}]°",
            fixed(self.theta_deg.min, 3),
            fixed(self.theta_deg.max, 3)
        )?;
        writeln!(
            f,
            "  ψ: [{}, {}]°",
            fixed(self.psi_deg.min, 3),
            fixed(self.psi_deg.max, 3)
        )?;
        write!(f, "  max origin speed: {:.4} m/s", self.max_speed_m_s)
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::trajectory::{builtin, sampling::DENSE_STEP_S};

    #[test]
    fn tr5_and_tr7() {
        let s = summarize(&builtin("tr5").unwrap(), DENSE_STEP_S).unwrap();
        assert_eq!(s.kind, "analytic");
        assert_eq!(s.parts, 1);
        assert!((s.duration_s - 0.02f64.sqrt() / 0.02).abs() < 1e-12);
        assert!((s.x_m.min - 0.05).abs() < 1e-12 && (s.x_m.max - 0.15).abs() < 1e-12);
        assert!((s.z_m.min - 0.70).abs() < 1e-12 && (s.z_m.max - 0.80).abs() < 1e-12);
        assert!((s.theta_deg.min - 20.0).abs() < 1e-12 && (s.theta_deg.max - 20.0).abs() < 1e-12);
        assert!((s.psi_deg.min + 10.0).abs() < 1e-12);
        assert!((s.max_speed_m_s - 0.02).abs() < 1e-12);
        assert_eq!(s.samples, 709);

        let s = summarize(&builtin("tr7").unwrap(), DENSE_STEP_S).unwrap();
        assert!((s.z_m.max - 0.80).abs() < 1e-12);
        assert!((s.z_m.min - 0.6374901573277509).abs() < 1e-12);
        assert!((s.x_m.min + 0.15).abs() < 1e-12 && (s.x_m.max - 0.15).abs() < 1e-12);
        let text = s.to_string();
        assert!(
            text.starts_with("tr7: ellipse") && text.contains("duration 20.000 s"),
            "{text}"
        );
        let json: serde_json::Value = serde_json::from_str(&s.to_json()).unwrap();
        assert_eq!(json["name"], "tr7");
        assert_eq!(json["duration_s"], 20.0);
        assert_eq!(json["samples"], 2001);
        assert_eq!(
            json["z_m"]["max"].as_f64().map(|v| (v - 0.8).abs() < 1e-12),
            Some(true)
        );
    }

    #[test]
    fn tr8_angles_in_degrees() {
        let s = summarize(&builtin("tr8").unwrap(), DENSE_STEP_S).unwrap();
        assert!((s.theta_deg.max - 0.25f64.to_degrees()).abs() < 1e-9);
        assert!((s.theta_deg.min + 0.25f64.to_degrees()).abs() < 1e-9);
        assert!((s.start.theta_deg - 14.3239).abs() < 1e-4);
    }
}
