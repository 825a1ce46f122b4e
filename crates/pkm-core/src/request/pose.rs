//! `pose`: everything about one pose of one layout.

use super::question::{Question, RunContext};
use super::spec::{LoadSpec, ModelSpec};
use crate::error::{RequestError, Result};
use crate::evaluation::PoseReport;
use crate::feasibility::Limits;
use crate::kinematics::Pose;
use crate::statics::ExternalLoad;
use serde::{Deserialize, Serialize};

/// The largest |pose rate| component a request may give (m/s, rad/s): far beyond any exercise
/// of a knee robot, and small enough that powers stay finite.
pub const MAX_RATE: f64 = 100.0;

/// One pose (`pkm pose`): lengths, det Φx, OTS angle, joint angles, forces, and with a rate the
/// actuator velocities, friction and powers.
#[derive(Debug, Clone, Default, PartialEq, Serialize, Deserialize, schemars::JsonSchema)]
#[serde(default, deny_unknown_fields)]
pub struct PoseRequest {
    /// Robot and layout.
    pub model: ModelSpec,
    /// The pose xm, zm, θ, ψ (m, m, rad, rad).
    pub pose: [f64; 4],
    /// The pose rate ẋm, żm, θ̇, ψ̇ (m/s, rad/s); default at rest.
    #[serde(skip_serializing_if = "Option::is_none")]
    pub velocity: Option<[f64; 4]>,
    /// The pose acceleration ẍm, z̈m, θ̈, ψ̈ (m/s², rad/s²); default none. Inertia asks a force
    /// of it (reported under either force model, included under full dynamics).
    #[serde(skip_serializing_if = "Option::is_none")]
    pub acceleration: Option<[f64; 4]>,
    /// The load (default none: gravity only) and the model switches.
    pub load: LoadSpec,
}

/// The largest |pose acceleration| component a request may give (m/s², rad/s²): a hundred
/// times what a therapist's demonstration reaches, small enough that forces stay finite.
pub const MAX_ACCELERATION: f64 = 100.0;

/// Check a pose acceleration: finite and within [`MAX_ACCELERATION`]; `field` names it.
pub fn check_acceleration(a: &[f64], field: &str) -> Result<()> {
    match a
        .iter()
        .position(|x| !(x.is_finite() && x.abs() <= MAX_ACCELERATION))
    {
        None => Ok(()),
        Some(i) => Err(RequestError::new(
            field,
            crate::text::number(a[i]),
            format!(
                "component {} is not a plausible acceleration (finite, at most \
                 {MAX_ACCELERATION} m/s² or rad/s²)",
                i + 1
            ),
        )
        .into()),
    }
}

/// Check a pose rate: finite and within [`MAX_RATE`]; `field` names it.
pub fn check_rate(rate: &[f64], field: &str) -> Result<()> {
    match rate
        .iter()
        .position(|x| !(x.is_finite() && x.abs() <= MAX_RATE))
    {
        None => Ok(()),
        Some(i) => Err(RequestError::new(
            field,
            crate::text::number(rate[i]),
            format!(
                "component {} is not a plausible rate (finite, at most {MAX_RATE} m/s or rad/s)",
                i + 1
            ),
        )
        .into()),
    }
}

impl PoseRequest {}

impl Question for PoseRequest {
    const NAME: &'static str = "pose";
    const SUMMARY: &'static str =
        "One pose: lengths, the determinant of Φx, the transmission angle, forces and limits";
    type Answer = PoseReport;

    /// Check every field that can be checked before any work.
    fn validate(&self) -> Result<()> {
        if let Some(i) = self.pose.iter().position(|x| !x.is_finite()) {
            return Err(RequestError::new(
                "pose",
                crate::text::number(self.pose[i]),
                format!("component {} is not a finite number", i + 1),
            )
            .into());
        }
        if let Some(v) = &self.velocity {
            check_rate(v, "velocity")?;
        }
        if let Some(a) = &self.acceleration {
            check_acceleration(a, "acceleration")?;
        }
        self.load.wrench_box()?;
        Ok(())
    }

    /// Evaluate the pose.
    fn compute(&self, _cx: &RunContext) -> Result<PoseReport> {
        let model = self.model.model()?;
        let x = Pose::from(self.pose);
        let v = self.velocity.map_or_else(Pose::zeros, Pose::from);
        let load = self.load.load_or(ExternalLoad::none())?;
        let mut limits = Limits::of_layout(model.robot(), model.geometry());
        limits.wrench_box = self.load.wrench_box()?;
        let state = crate::trajectory::MotionState {
            pose: x,
            velocity: v,
            acceleration: self.acceleration.map_or_else(Pose::zeros, Pose::from),
            wrench: None,
        };
        let statics = self.load.statics();
        let e = model.evaluate_state_over(&state, &load, &statics, limits.wrench_box.as_ref())?;
        let mut report = PoseReport::new(&model, &e, &v, &limits, statics.dynamics);
        report.add_energies(&model, &state, &statics);
        Ok(report)
    }
}
