//! Platform trajectories: the exercises the robot must follow.
//!
//! A pose is `x = (xm, zm, θ, ψ)` in (m, m, rad, rad). A [`Trajectory`] gives the pose, velocity and
//! acceleration at any time `t ∈ [0, T]` (s). Two sources:
//! - [`Path`]: analytic, a start pose plus line / ellipse / hold segments described in TOML, with
//!   closed-form derivatives;
//! - [`Recorded`]: samples at a fixed step (e.g. the lab's 100 Hz `ref_cart_*.txt` files),
//!   interpolated linearly, derivatives by finite differences of the samples.
//!
//! The study's exercises (Tr1..Tr8, Tr8-paper, Tr1-experiment) are built in ([`builtin`]).

pub mod force;
pub mod lab;
pub mod library;
pub mod path;
pub mod recorded;
pub mod sampling;
pub mod summary;
pub mod triplet;

pub use force::{ForceFileInfo, ForceSeries, FORCE_FILE_FRAME};
pub use library::{builtin, builtin_description, builtin_names, builtin_toml};
pub use path::{Path, PathSpec, SegmentKind, SegmentSpec, StartSpec, ELLIPSE_START_TOL_M};
pub use recorded::Recorded;
pub use sampling::{
    dense, dense_window, sample_at, via_points, DenseGrid, Samples, DENSE_STEP_S, MAX_SAMPLES,
};
pub use summary::{summarize, BuiltinEntry, BuiltinList, PoseReport, Range, Summary};
pub use triplet::{read_triplet, read_triplet_texts, TripletReport, TRIPLET_LENGTH_TOLERANCE_M};

use crate::error::{Error, Result};
use crate::scalar::Scalar;

/// A platform pose `(xm, zm, θ, ψ)` in (m, m, rad, rad); also used for its time derivatives
/// (m/s, rad/s) and (m/s², rad/s²).
pub type Pose<T = f64> = nalgebra::Vector4<T>;

/// Pose and its first two time derivatives at one instant (over any [`Scalar`]: a dual number
/// in time gives the derivatives exactly, an interval of times encloses the states over it).
#[derive(
    Clone, Copy, Debug, PartialEq, serde::Serialize, serde::Deserialize, schemars::JsonSchema,
)]
pub struct MotionState<T: Scalar = f64> {
    /// `(xm, zm, θ, ψ)` in (m, m, rad, rad).
    #[schemars(with = "[f64; 4]")]
    pub pose: Pose<T>,
    /// Time derivative of the pose, (m/s, m/s, rad/s, rad/s).
    #[schemars(with = "[f64; 4]")]
    pub velocity: Pose<T>,
    /// Second time derivative of the pose, (m/s², m/s², rad/s², rad/s²).
    #[schemars(with = "[f64; 4]")]
    pub acceleration: Pose<T>,
    /// The patient's wrench at this instant when the exercise carries a force file:
    /// `[Fx, Fy, Fz, Mx, My, Mz]` (N, N·m) by the patient on the platform, fixed-frame axes,
    /// about the platform origin (see [`force`]); it replaces the constant load.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub wrench: Option<[T; 6]>,
}

/// Any exercise: analytic or recorded. Serialized as `{"analytic": <the TOML description as
/// data>}` or `{"recorded": {"name", "description", "times", "poses"}}`; deserializing
/// validates it as reading a file does.
#[derive(Clone, Debug, PartialEq, serde::Serialize, serde::Deserialize, schemars::JsonSchema)]
#[serde(rename_all = "snake_case")]
pub enum Trajectory {
    /// An analytic path (built-in or from a TOML file).
    Analytic(Path),
    /// A recorded exercise (samples at a fixed step).
    Recorded(Recorded),
}

impl Trajectory {
    /// The exercise's name (e.g. `tr1`, or a file stem).
    pub fn name(&self) -> &str {
        match self {
            Trajectory::Analytic(p) => p.name(),
            Trajectory::Recorded(r) => r.name(),
        }
    }

    /// A one-line description (may be empty for a user file without one).
    pub fn description(&self) -> &str {
        match self {
            Trajectory::Analytic(p) => p.description(),
            Trajectory::Recorded(r) => r.description(),
        }
    }

    /// Total duration `T` (s); the exercise is defined on `[0, T]`.
    pub fn duration(&self) -> f64 {
        match self {
            Trajectory::Analytic(p) => p.duration(),
            Trajectory::Recorded(r) => r.duration(),
        }
    }

    /// Pose, velocity and acceleration at time `t` (s), `0 ≤ t ≤ T`; other `t` give an
    /// [`Error::Input`] naming `t` and the range.
    pub fn state(&self, t: f64) -> Result<MotionState> {
        self.state_at(t)
    }

    /// [`Trajectory::state`] over any number type. The piece (segment, or pair of recorded
    /// samples) is chosen by `t.value()`: an enclosure of times must lie within one piece (see
    /// [`Trajectory::breakpoints`]).
    pub fn state_at<T: Scalar>(&self, t: T) -> Result<MotionState<T>> {
        match self {
            Trajectory::Analytic(p) => p.state_at(t),
            Trajectory::Recorded(r) => r.state_at(t),
        }
    }

    /// The patient's force along the exercise, when it carries one.
    pub fn force(&self) -> Option<&ForceSeries> {
        match self {
            Trajectory::Analytic(p) => p.force(),
            Trajectory::Recorded(r) => r.force(),
        }
    }

    /// The same exercise with the patient's force along it (replacing any it had). A recording
    /// needs one row per pose row; an analytic path needs rows covering its whole duration at
    /// the series' step.
    pub fn with_force(self, force: ForceSeries) -> Result<Trajectory> {
        Ok(match self {
            Trajectory::Analytic(p) => Trajectory::Analytic(p.with_force(force)?),
            Trajectory::Recorded(r) => Trajectory::Recorded(r.with_force(force)?),
        })
    }

    /// Times (s) where the closed form changes: segment junctions of an analytic path (and the
    /// rows of its force file), every sample of a recorded exercise; both ends included.
    pub fn breakpoints(&self) -> Vec<f64> {
        let mut v = vec![0.0];
        match self {
            Trajectory::Analytic(p) => {
                let mut t = p.junction_times();
                if let Some(f) = p.force() {
                    t.extend(f.interior_times(p.duration()));
                    t.sort_by(f64::total_cmp);
                    t.dedup_by(|a, b| (*a - *b).abs() < 1e-9);
                }
                v.extend(t)
            }
            Trajectory::Recorded(r) => v.extend(r.times().iter().skip(1).copied()),
        }
        if v.last() != Some(&self.duration()) {
            v.push(self.duration());
        }
        v
    }

    /// Times (s) where the analytic path switches segment (empty for a recorded exercise); the
    /// velocity may jump there.
    pub fn junction_times(&self) -> Vec<f64> {
        match self {
            Trajectory::Analytic(p) => p.junction_times(),
            Trajectory::Recorded(_) => Vec::new(),
        }
    }
}

/// Check `t` against `[0, duration]`, allowing a rounding slack of 1e-12·max(1, T) s (the returned
/// time is clamped into the range).
pub(crate) fn check_time(name: &str, t: f64, duration: f64) -> Result<f64> {
    let slack = 1e-12 * duration.max(1.0);
    if t.is_finite() && t >= -slack && t <= duration + slack {
        Ok(t.clamp(0.0, duration))
    } else {
        Err(Error::input(format!(
            "{name}: time t = {t} s is outside the trajectory's range [0, {duration}] s"
        )))
    }
}

/// Interior instants of an exercise for tests that differentiate along it: `n − 1` times away
/// from its ends and its segment junctions (where ẍ jumps).
#[cfg(test)]
pub(crate) fn interior_instants(traj: &Trajectory, n: usize) -> Vec<f64> {
    let junctions = traj.junction_times();
    (1..n)
        .map(|k| traj.duration() * k as f64 / n as f64 + 0.0137)
        .filter(|t| *t < traj.duration() - 1e-3)
        .filter(|t| junctions.iter().all(|j| (j - t).abs() > 1e-2))
        .collect()
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn trajectories_round_trip_through_json() {
        for name in ["tr1", "tr7", "tr1-experiment"] {
            let t = builtin(name).unwrap();
            let json = serde_json::to_string(&t).unwrap();
            let back: Trajectory = serde_json::from_str(&json).unwrap();
            assert_eq!(back, t, "{name}");
            assert_eq!(back.state(1.234).unwrap(), t.state(1.234).unwrap());
        }
        let r = Recorded::from_poses(
            "rec",
            0.01,
            vec![
                Pose::new(0.0, 0.7, 0.0, 0.0),
                Pose::new(0.001, 0.7, 0.0, 0.01),
            ],
        )
        .unwrap();
        let t = Trajectory::Recorded(r);
        let back: Trajectory = serde_json::from_str(&serde_json::to_string(&t).unwrap()).unwrap();
        assert_eq!(back, t);
        // Invalid data is refused as a file would be.
        let bad = r#"{"recorded":{"name":"x","description":"","times":[0.0,0.0],"poses":[[0,0.7,0,0],[0,0.7,0,0]]}}"#;
        let e = serde_json::from_str::<Trajectory>(bad)
            .unwrap_err()
            .to_string();
        assert!(e.contains("does not increase"), "{e}");
        let bad = r#"{"analytic":{"start":{"x_m":0.0,"z_m":0.7},"segment":[]}}"#;
        assert!(serde_json::from_str::<Trajectory>(bad).is_err());
    }

    #[test]
    fn time_outside_range_is_an_error() {
        let t = builtin("tr1").unwrap();
        for bad in [-0.1, 10.5, f64::NAN, f64::INFINITY] {
            let e = t.state(bad).unwrap_err();
            let msg = e.to_string();
            assert!(
                msg.contains("tr1") && msg.contains("t = ") && msg.contains("[0, 10]"),
                "{msg}"
            );
        }
        assert!(t.state(10.0 + 1e-13).is_ok());
    }
}
