//! `session`: a recorder folder of the lab controller read back against the model.

use super::spec::ModelSpec;
use crate::error::{RequestError, Result};
use crate::session::{analyse, Recording, SessionAnswer, SessionOptions};
use serde::{Deserialize, Serialize};
use std::path::PathBuf;

/// What the robot did in a recorded session (`pkm session DIR`).
#[derive(Debug, Clone, Default, PartialEq, Serialize, Deserialize)]
#[serde(default, deny_unknown_fields)]
pub struct SessionRequest {
    /// Robot and layout the session ran on (default: the robot's default layout).
    pub model: ModelSpec,
    /// The recorder folder (`joint_position.txt`, `x_coord.txt`, …).
    pub dir: PathBuf,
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

impl SessionRequest {
    /// Check every field that can be checked before reading.
    pub fn validate(&self) -> Result<()> {
        if self.dir.as_os_str().is_empty() {
            return Err(RequestError::new("dir", "", "give the session's recorder folder").into());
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
            if k.iter().any(|v| !(v.is_finite() && *v > 0.0)) {
                return Err(RequestError::new(
                    "newton_per_volt",
                    format!("{k:?}"),
                    "must be four positive numbers (N/V)",
                )
                .into());
            }
        }
        Ok(())
    }

    /// Read the folder and analyse it.
    pub fn run(&self) -> Result<SessionAnswer> {
        self.validate()?;
        let model = self.model.model()?;
        let rec = Recording::read(&self.dir).map_err(|e| e.in_field("dir"))?;
        let defaults = SessionOptions::default();
        analyse(
            &model,
            &rec,
            &SessionOptions {
                from_s: self.from_s,
                to_s: self.to_s,
                newton_per_volt: self.newton_per_volt.unwrap_or(defaults.newton_per_volt),
                clamp_v: defaults.clamp_v,
                traces: self.traces,
            },
        )
    }
}
