//! `export`: the lab controller's reference files for an exercise on a layout. The core states
//! the question and its defaults; `pkm-report` computes and writes the rows.

use super::check::check_options;
use super::spec::{ExerciseSpec, LimitsSpec, LoadSpec, ModelSpec};
use crate::check::CheckOptions;
use crate::error::{RequestError, Result};
use crate::feasibility::{Profile, Tolerance};
use crate::model::Model;
use crate::trajectory::Trajectory;
use serde::{Deserialize, Serialize};

/// The controller's row rate (Hz).
pub const DEFAULT_EXPORT_RATE_HZ: f64 = 100.0;

/// The lab controller's files of one exercise on one layout (`pkm export`), checked under the
/// lab profile unless another is given.
#[derive(Debug, Clone, Default, PartialEq, Serialize, Deserialize, schemars::JsonSchema)]
#[serde(default, deny_unknown_fields)]
pub struct ExportRequest {
    /// Robot and layout.
    pub model: ModelSpec,
    /// The exercise.
    pub exercise: ExerciseSpec,
    /// The load (default the paper's) and the model switches.
    pub load: LoadSpec,
    /// The limits (default profile `lab`).
    pub limits: LimitsSpec,
    /// Rows per second (default 100, in (0, 10000]).
    #[serde(skip_serializing_if = "Option::is_none")]
    pub rate_hz: Option<f64>,
    /// The files' name part (default `<exercise>_<layout>`).
    #[serde(skip_serializing_if = "Option::is_none")]
    pub name: Option<String>,
    /// Also the lab controller's `config_params.yaml` entries for the layout
    /// (`config_params_<name>.yaml`): the robot's key, the layout as a numbered configuration,
    /// the bodies and the strokes.
    pub controller_config: bool,
}

/// What an export works on: the layout, the exercise, the check's options, the rate and the
/// name asked for.
pub struct PreparedExport {
    /// The layout.
    pub model: Model,
    /// The exercise.
    pub trajectory: Trajectory,
    /// The check the replayed rows must pass.
    pub options: CheckOptions,
    /// Rows per second.
    pub rate_hz: f64,
    /// The name asked for, if any.
    pub name: Option<String>,
    /// Write the controller's configuration entries too.
    pub controller_config: bool,
    /// Notes on reading the exercise.
    pub notes: Vec<String>,
    /// The builds that must run the rows too (`limits.tolerance`).
    pub tolerance: Option<Tolerance>,
}

impl ExportRequest {
    /// Check every field that can be checked before any work.
    pub fn validate(&self) -> Result<()> {
        if let Some(r) = self.rate_hz {
            if !(r.is_finite() && r > 0.0 && r <= 10_000.0) {
                return Err(
                    RequestError::new("rate_hz", r, "the rate must be in (0, 10000] Hz").into(),
                );
            }
        }
        if let Some(n) = &self.name {
            if n.trim().is_empty() || n.chars().any(|c| c.is_control()) {
                return Err(
                    RequestError::new("name", n, "a file name part: printable text").into(),
                );
            }
        }
        self.limits.margins()?;
        self.limits.tolerance()?;
        self.load.wrench_box()?;
        Ok(())
    }

    /// Resolve the layout, the exercise and the check's options.
    pub fn prepare(&self) -> Result<PreparedExport> {
        self.validate()?;
        let model = self.model.model()?;
        let exercise = self.exercise.resolve(&model)?;
        self.load.refuse_beside_force([&exercise.trajectory])?;
        let options = check_options(&self.model, &model, &self.load, &self.limits, Profile::Lab)?;
        Ok(PreparedExport {
            model,
            trajectory: exercise.trajectory,
            options,
            rate_hz: self.rate_hz.unwrap_or(DEFAULT_EXPORT_RATE_HZ),
            name: self.name.clone(),
            controller_config: self.controller_config,
            notes: exercise.notes,
            tolerance: self.limits.tolerance()?,
        })
    }
}

/// A report of exercises on one layout (`pkm report`; the page's HTML download): the layout, the
/// exercises and the load and limits they are checked under (default profile `paper`).
#[derive(Debug, Clone, Default, PartialEq, Serialize, Deserialize, schemars::JsonSchema)]
#[serde(default, deny_unknown_fields)]
pub struct ReportRequest {
    /// Robot and layout.
    pub model: ModelSpec,
    /// A second layout drawn beside the first: its 11 numbers (m and rad).
    #[serde(skip_serializing_if = "Option::is_none")]
    pub compare: Option<crate::robot::Geometry>,
    /// The second layout's name (default `compared`).
    #[serde(skip_serializing_if = "Option::is_none")]
    pub compare_label: Option<String>,
    /// The exercises (at least one, at most 16).
    pub exercises: Vec<ExerciseSpec>,
    /// The load (default the paper's) and the model switches.
    pub load: LoadSpec,
    /// The limits (default profile `paper`).
    pub limits: LimitsSpec,
}

/// The most exercises one report may hold.
pub const MAX_REPORT_EXERCISES: usize = 16;

impl ReportRequest {
    /// The layouts the report draws: the model's, and the compared one when given.
    pub fn layouts(&self, model: &Model) -> Result<Vec<Model>> {
        let mut v = vec![model.clone()];
        if let Some(g) = self.compare {
            g.validate()
                .map_err(|e| RequestError::from_error("compare", "", &e))?;
            let label = self
                .compare_label
                .clone()
                .unwrap_or_else(|| "compared".into());
            v.push(model.with_geometry(g)?.with_label(label));
        } else if self.compare_label.is_some() {
            return Err(RequestError::new("compare_label", "", "names the compared layout").into());
        }
        Ok(v)
    }

    /// Check every field that can be checked before any work.
    pub fn validate(&self) -> Result<()> {
        if self.exercises.is_empty() || self.exercises.len() > MAX_REPORT_EXERCISES {
            return Err(RequestError::new(
                "exercises",
                self.exercises.len(),
                format!("a report holds 1 to {MAX_REPORT_EXERCISES} exercises"),
            )
            .into());
        }
        self.limits.margins()?;
        self.load.wrench_box()?;
        Ok(())
    }

    /// Resolve the layout, the exercises and the check's options.
    pub fn prepare(&self) -> Result<(Model, Vec<Trajectory>, CheckOptions)> {
        self.validate()?;
        let model = self.model.model()?;
        let exercises = self
            .exercises
            .iter()
            .map(|e| Ok(e.resolve(&model)?.trajectory))
            .collect::<Result<Vec<_>>>()?;
        self.load.refuse_beside_force(&exercises)?;
        let options = check_options(
            &self.model,
            &model,
            &self.load,
            &self.limits,
            Profile::Paper,
        )?;
        Ok((model, exercises, options))
    }
}
