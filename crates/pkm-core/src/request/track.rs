//! `track`: feed an exercise's IK lengths to forward kinematics with continuation, as the robot's
//! controller would, and find where the tracked pose leaves the reference (another assembly
//! mode) or, under a profile, where the controller would stop it.

use super::question::{Question, RunContext};
use super::spec::{ExerciseSpec, LoadSpec, ModelSpec, SamplingSpec};
use crate::check::{track, TrackOptions, TrackReport};
use crate::error::{RequestError, Result};
use crate::feasibility::{Limits, Profile};
use crate::statics::ExternalLoad;
use serde::{Deserialize, Serialize};

/// The departure threshold by default (m or rad).
pub const DEFAULT_TRACK_TOLERANCE: f64 = 1e-4;

/// FK tracking of one exercise on one layout (`pkm track`).
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize, schemars::JsonSchema)]
#[serde(default, deny_unknown_fields)]
pub struct TrackRequest {
    /// Robot and layout.
    pub model: ModelSpec,
    /// The exercise.
    pub exercise: ExerciseSpec,
    /// The time grid (default every 10 ms over the whole exercise).
    pub sampling: SamplingSpec,
    /// Watch the tracked platform against this profile's limits (none: not watched).
    #[serde(skip_serializing_if = "Option::is_none")]
    pub profile: Option<Profile>,
    /// The load the watched forces are computed under (only with a profile; default the
    /// paper's F = (45, 0, −45) N).
    pub load: LoadSpec,
    /// The tracked pose has left the reference when a coordinate differs by more than this
    /// (m or rad; default 1e-4).
    pub tolerance: f64,
    /// Start each Newton solve from a linear extrapolation of the two previous poses.
    pub extrapolate: bool,
    /// Keep the sampled series (reference and tracked poses) in the answer.
    pub series: bool,
}

impl Default for TrackRequest {
    fn default() -> Self {
        TrackRequest {
            model: ModelSpec::default(),
            exercise: ExerciseSpec::default(),
            sampling: SamplingSpec::default(),
            profile: None,
            load: LoadSpec::default(),
            tolerance: DEFAULT_TRACK_TOLERANCE,
            extrapolate: false,
            series: false,
        }
    }
}

impl TrackRequest {
    /// The report as this request answers it: its series only when asked for.
    pub fn shown(&self, report: TrackReport) -> TrackReport {
        if self.series {
            report
        } else {
            report.without_series()
        }
    }
}

impl Question for TrackRequest {
    const NAME: &'static str = "track";
    const SUMMARY: &'static str = "Follow an exercise by Newton steps from pose to pose, as the controller does: where it leaves the reference";
    type Answer = TrackReport;

    /// Check every field that can be checked before any work.
    fn validate(&self) -> Result<()> {
        self.sampling.validate()?;
        self.load.wrench_box()?;
        if !(self.tolerance.is_finite() && self.tolerance > 0.0) {
            return Err(RequestError::new("tolerance", self.tolerance, "must be positive").into());
        }
        let load = &self.load;
        if self.profile.is_none()
            && (load.given() || load.payload || load.no_friction || load.wrench_set.is_some())
        {
            return Err(RequestError::new(
                "load",
                "",
                "the forces are watched only under a profile: give one, or leave out the load, \
                 payload, friction and wrench box",
            )
            .into());
        }
        load.load_or(ExternalLoad::paper())?;
        Ok(())
    }

    /// Track the exercise; the report keeps its series (for a file of them), whatever
    /// [`TrackRequest::series`] says.
    fn compute(&self, _cx: &RunContext) -> Result<TrackReport> {
        let model = self.model.model()?;
        let exercise = self.exercise.resolve(&model)?;
        let t = &exercise.trajectory;
        self.load.refuse_beside_force([t])?;
        let samples = self.sampling.sample(t)?;
        let mut report = track(
            &model,
            &samples,
            &TrackOptions {
                load: self.load.load_or(ExternalLoad::paper())?,
                statics: self.load.statics(),
                tolerance: self.tolerance,
                extrapolate: self.extrapolate,
                limits: match self.profile {
                    Some(p) => {
                        let mut l = Limits::profile_of_layout(model.robot(), model.geometry(), p);
                        l.wrench_box = self.load.wrench_box()?;
                        Some(l)
                    }
                    None => None,
                },
            },
        )?;
        report.trajectory = t.name().to_string();
        Ok(self.shown(report))
    }
}
