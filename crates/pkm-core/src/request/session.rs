//! `session`: a recorder folder of the lab controller read back against the model.

use super::question::{Question, RunContext};
use super::spec::ModelSpec;
use crate::error::{RequestError, Result};
use crate::session::{analyse, Recording, SessionAnswer, SessionOptions};
use serde::{Deserialize, Serialize};
use std::path::PathBuf;

/// One recorder file sent inline.
#[derive(Debug, Clone, Default, PartialEq, Serialize, Deserialize, schemars::JsonSchema)]
#[serde(deny_unknown_fields)]
pub struct SessionFile {
    /// Its file name (`joint_position.txt`, …).
    pub name: String,
    /// Its text.
    pub text: String,
}

/// What the robot did in a recorded session (`pkm session DIR`).
#[derive(Debug, Clone, Default, PartialEq, Serialize, Deserialize, schemars::JsonSchema)]
#[serde(default, deny_unknown_fields)]
pub struct SessionRequest {
    /// Robot and layout the session ran on (default: the robot's default layout).
    pub model: ModelSpec,
    /// The recorder folder (`joint_position.txt`, `x_coord.txt`, …).
    pub dir: PathBuf,
    /// Instead of `dir`: the folder's files themselves (as a page sends a chosen folder), each
    /// `{name, text}`; `name` names the session.
    #[serde(skip_serializing_if = "Vec::is_empty")]
    pub files: Vec<SessionFile>,
    /// The session's name in answers when `files` are given.
    #[serde(skip_serializing_if = "Option::is_none")]
    pub name: Option<String>,
    /// Analyse from this time on (s from the session's first stamp).
    #[serde(skip_serializing_if = "Option::is_none")]
    pub from_s: Option<f64>,
    /// Up to this time (s).
    #[serde(skip_serializing_if = "Option::is_none")]
    pub to_s: Option<f64>,
    /// The controller's force per command volt, limbs 1-4 (N/V; default the lab controller's
    /// 28.4628 ×3 and 246.6779).
    #[serde(skip_serializing_if = "Option::is_none")]
    pub newton_per_volt: Option<[f64; 4]>,
    /// Keep the time series for plots in the answer (`traces`).
    pub traces: bool,
}

impl SessionRequest {}

impl Question for SessionRequest {
    const NAME: &'static str = "session";
    const SUMMARY: &'static str = "A recorded session read back: FK of the encoders, singularity, tracking, motion capture, evader, forces";
    type Answer = SessionAnswer;

    /// Check every field that can be checked before reading.
    fn validate(&self) -> Result<()> {
        match (self.dir.as_os_str().is_empty(), self.files.is_empty()) {
            (true, true) => {
                return Err(RequestError::new(
                    "dir",
                    "",
                    "give the session's recorder folder (or its files)",
                )
                .into())
            }
            (false, false) => {
                return Err(RequestError::new(
                    "files",
                    "",
                    "give the folder or its files, not both",
                )
                .into())
            }
            _ => {}
        }
        if self.name.is_some() && self.files.is_empty() {
            return Err(RequestError::new("name", "", "names a session given by its files").into());
        }
        for (field, v) in [("from_s", self.from_s), ("to_s", self.to_s)] {
            if let Some(v) = v {
                if !(v.is_finite() && v >= 0.0) {
                    return Err(RequestError::new(
                        field,
                        crate::text::number(v),
                        "must be a time ≥ 0 s from the session's start",
                    )
                    .into());
                }
            }
        }
        if let (Some(a), Some(b)) = (self.from_s, self.to_s) {
            if a > b {
                return Err(RequestError::new(
                    "to_s",
                    crate::text::number(b),
                    format!(
                        "must not be before the window's start, {} s",
                        crate::text::number(a)
                    ),
                )
                .into());
            }
        }
        if let Some(k) = self.newton_per_volt {
            if k.iter().any(|v| !(v.is_finite() && *v > 0.0 && *v <= 1e5)) {
                return Err(RequestError::new(
                    "newton_per_volt",
                    format!("{k:?}"),
                    "must be four numbers in (0, 100000] N/V",
                )
                .into());
            }
        }
        Ok(())
    }

    /// Read the folder and analyse it.
    fn compute(&self, _cx: &RunContext) -> Result<SessionAnswer> {
        let model = self.model.model()?;
        let (rec, others) = if self.files.is_empty() {
            (
                Recording::read(&self.dir).map_err(|e| e.in_field("dir"))?,
                Vec::new(),
            )
        } else {
            let files: Vec<(String, String)> = self
                .files
                .iter()
                .map(|f| (f.name.clone(), f.text.clone()))
                .collect();
            Recording::from_texts(self.name.as_deref().unwrap_or("session"), &files)?
        };
        let defaults = SessionOptions::default();
        let mut answer = analyse(
            &model,
            &rec,
            &SessionOptions {
                from_s: self.from_s,
                to_s: self.to_s,
                newton_per_volt: self.newton_per_volt.unwrap_or(defaults.newton_per_volt),
                clamp_v: defaults.clamp_v,
                traces: self.traces,
            },
        )?;
        if !others.is_empty() {
            answer.notes.push(format!(
                "not recorder signals, left out: {}",
                others.join(", ")
            ));
        }
        Ok(answer)
    }
}
