//! `fk`: the pose from four actuator lengths — one solution by Newton from a guess, or every
//! assembly mode, each judged against the profile's joint limits.

use super::question::{Question, RunContext};
use super::spec::ModelSpec;
use crate::error::{RequestError, Result};
use crate::evaluation::JudgedModes;
use crate::feasibility::{Limits, Profile};
use crate::forward::fk::{ContinuationReport, Predictor, Start};
use crate::forward::{all_modes, fk, FkOptions, FkReport, DEFAULT_FK_BOXES};
use crate::kinematics::Pose;
use crate::trajectory::lab;
use nalgebra::Vector4;
use serde::{Deserialize, Serialize};

/// Forward kinematics of four lengths (`pkm fk --lengths`).
#[derive(Debug, Clone, Default, PartialEq, Serialize, Deserialize, schemars::JsonSchema)]
#[serde(default, deny_unknown_fields)]
pub struct FkRequest {
    /// Robot and layout.
    pub model: ModelSpec,
    /// The actuator lengths q13, q23, q33, q42 (m).
    #[serde(rename = "lengths_m", alias = "lengths")]
    pub lengths: [f64; 4],
    /// Newton's starting pose (m, rad; angles within ±2π); default above limb 4's base, level.
    #[serde(skip_serializing_if = "Option::is_none")]
    pub guess: Option<[f64; 4]>,
    /// Every assembly mode instead of one solution.
    pub all: bool,
    /// With `all`: the profile whose joint limits judge each mode (default `paper`).
    #[serde(skip_serializing_if = "Option::is_none")]
    pub profile: Option<Profile>,
}

/// The answer: one solution, or every assembly mode.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize, schemars::JsonSchema)]
#[serde(untagged)]
pub enum FkAnswer {
    /// `pkm fk --json`.
    One(Box<FkReport>),
    /// `pkm fk --all --json`.
    All(JudgedModes),
}

impl FkAnswer {
    /// A solution was found (for `all`: at least one mode).
    pub fn found(&self) -> bool {
        match self {
            FkAnswer::One(_) => true,
            FkAnswer::All(m) => !m.solutions.is_empty(),
        }
    }
}

impl FkRequest {}

impl Question for FkRequest {
    const NAME: &'static str = "fk";
    const SUMMARY: &'static str =
        "Forward kinematics: the pose of four actuator lengths, or every assembly mode";
    type Answer = FkAnswer;

    /// Check every field that can be checked before any work.
    fn validate(&self) -> Result<()> {
        if let Some(i) = self
            .lengths
            .iter()
            .position(|q| !(q.is_finite() && *q > 0.0))
        {
            return Err(RequestError::new(
                "lengths_m",
                crate::text::number(self.lengths[i]),
                format!("q{} must be a positive number of metres", i + 1),
            )
            .into());
        }
        if self.all && self.guess.is_some() {
            return Err(RequestError::new(
                "guess",
                "",
                "is not used when every assembly mode is asked for",
            )
            .into());
        }
        if !self.all && self.profile.is_some() {
            return Err(RequestError::new("profile", "", "judges the modes of `all` only").into());
        }
        Ok(())
    }

    /// Solve.
    fn compute(&self, _cx: &RunContext) -> Result<FkAnswer> {
        let model = self.model.model()?;
        let q = Vector4::from(self.lengths);
        if self.all {
            let limits = Limits::profile_of_layout(
                model.robot(),
                model.geometry(),
                self.profile.unwrap_or(Profile::Paper),
            );
            let modes = all_modes(&model, &q, DEFAULT_FK_BOXES)
                .map_err(|e| RequestError::from_error("lengths_m", "", &e))?;
            return Ok(FkAnswer::All(JudgedModes::of(&model, modes, &limits)));
        }
        let guess = self.guess.map(Pose::from);
        Ok(FkAnswer::One(Box::new(fk::report(
            &model,
            &q,
            guess,
            &FkOptions::default(),
        )?)))
    }
}

/// Forward kinematics with continuation along a lab joint file (`pkm fk --qinde FILE`): one
/// Newton solve per 10 ms row from the previous pose, as the robot's controller does.
#[derive(Debug, Clone, Default, PartialEq, Serialize, Deserialize, schemars::JsonSchema)]
#[serde(default, deny_unknown_fields)]
pub struct FkFileRequest {
    /// Robot and layout.
    pub model: ModelSpec,
    /// The lab's `ref_qinde_*.txt` (rows of q13 q23 q33 q42, m, every 10 ms).
    pub qinde: std::path::PathBuf,
    /// The first row's starting pose (m, rad); default the working assembly mode.
    #[serde(skip_serializing_if = "Option::is_none")]
    pub guess: Option<[f64; 4]>,
}

impl FkFileRequest {
    /// Solve every row; a row Newton cannot follow is an error naming the file and the row.
    pub fn run(&self) -> Result<ContinuationReport> {
        if self.qinde.as_os_str().is_empty() {
            return Err(RequestError::new("qinde", "", "give the joint file").into());
        }
        if let Some(g) = self.guess {
            if g.iter().any(|v| !v.is_finite()) {
                return Err(RequestError::new("guess", "", "must be four finite numbers").into());
            }
        }
        let model = self.model.model()?;
        let rows = lab::read_rows(&self.qinde)?;
        let lengths: Vec<Vector4<f64>> = rows.iter().map(|r| Vector4::from(*r)).collect();
        let start = match self.guess {
            Some(g) => Start::Guess(Pose::from(g)),
            None => Start::WorkingMode,
        };
        let run = fk::continuation(
            &model,
            &lengths,
            start,
            Predictor::Linear,
            &FkOptions::default(),
        );
        if let Some((row, e)) = run.lost {
            return Err(e.context(format!("{}:{}", self.qinde.display(), row + 1)));
        }
        Ok(ContinuationReport::new(&run.steps, lab::LAB_TICK_S))
    }
}
