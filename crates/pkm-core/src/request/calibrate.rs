//! `calibrate`: the layout's 11 numbers and the encoders' offsets from recorded sessions, kept
//! only when they do better than the nominal on sessions the fit did not see.

use super::question::{Question, RunContext};
use super::spec::ModelSpec;
use crate::error::{RequestError, Result};
use crate::robot::{Calibration, Robot};
use crate::session::calibrate::{
    correlation_rows, fit, judge, mean_rms, nominal, Fit, FitOptions, SessionData, DEFAULT_STRIDE,
    PARAMETER_NAMES,
};
use serde::{Deserialize, Serialize};
use std::path::PathBuf;

/// Most sessions one calibration reads.
pub const MAX_CALIBRATION_SESSIONS: usize = 32;

/// Calibrate a robot's layout from recorded sessions (`pkm calibrate DIR…`).
#[derive(Debug, Clone, Default, PartialEq, Serialize, Deserialize, schemars::JsonSchema)]
#[serde(default, deny_unknown_fields)]
pub struct CalibrateRequest {
    /// Robot and the nominal layout the sessions ran on.
    pub model: ModelSpec,
    /// Recorder folders to fit (each with `x_mocap.txt` and `joint_position.txt`).
    pub sessions: Vec<PathBuf>,
    /// Recorder folders to judge the fit on, never fitted. Without them, two or more sessions
    /// are cross-validated (each left out of a fit in turn).
    pub validate: Vec<PathBuf>,
    /// Every how many mocap rows one is fitted (default 5).
    #[serde(skip_serializing_if = "Option::is_none")]
    pub stride: Option<usize>,
    /// Fit each session's motion-capture registration (an offset of its poses) as a nuisance,
    /// in training and again, the robot held, on each session it is judged on (default true).
    #[serde(skip_serializing_if = "Option::is_none")]
    pub registration: Option<bool>,
    /// Fitted rows that count as one independent observation (default 10).
    #[serde(skip_serializing_if = "Option::is_none")]
    pub correlated_rows: Option<f64>,
}

/// One session's residual, IK(mocap pose) − (measured + offset), before and after.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize, schemars::JsonSchema)]
pub struct SessionResidual {
    /// The folder.
    pub dir: String,
    /// `training` (fitted), `validation` (never fitted) or `held_out` (left out of one
    /// cross-validation fit and judged by it).
    pub role: String,
    /// The mocap's delay behind the encoders that best aligns them under the nominal (s).
    pub lag_before_s: f64,
    /// The same under the calibration (s).
    pub lag_s: f64,
    /// Mocap rows compared.
    pub rows: usize,
    /// Rms per limb under the nominal (m).
    pub before_rms_m: [f64; 4],
    /// Rms per limb under the calibration (m).
    pub after_rms_m: [f64; 4],
    /// Their means over the limbs (m).
    pub before_mean_m: f64,
    /// After (m).
    pub after_mean_m: f64,
}

/// The answer of `pkm calibrate`.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize, schemars::JsonSchema)]
pub struct CalibrateAnswer {
    /// The robot calibrated.
    pub robot: String,
    /// The nominal layout's name.
    pub layout: String,
    /// The fit on every training session.
    pub fit: Fit,
    /// Fitted rows counted as one independent observation (the residuals' autocorrelation
    /// time under the nominal unless given).
    pub correlated_rows: f64,
    /// The parameters' names, in the order of `fit.parameters`.
    pub parameter_names: Vec<String>,
    /// Each session's residual before and after (training and validation).
    pub sessions: Vec<SessionResidual>,
    /// Without validation sessions: each session judged by the fit that left it out.
    #[serde(skip_serializing_if = "Vec::is_empty")]
    pub cross_validation: Vec<SessionResidual>,
    /// Mean residual on the sessions the fits did not see, under the nominal (m).
    pub unseen_before_m: f64,
    /// The same under the calibration (m).
    pub unseen_after_m: f64,
    /// (before − after) / before on the unseen sessions (%).
    pub unseen_improvement_percent: f64,
    /// True when the calibration does no worse than the nominal on unseen sessions: only then
    /// is a robot given.
    pub accepted: bool,
    /// Why it was refused, when it was.
    #[serde(skip_serializing_if = "Option::is_none")]
    pub reason: Option<String>,
    /// The calibrated robot (its default layout the calibrated one, with the offsets), when
    /// accepted.
    #[serde(skip_serializing_if = "Option::is_none")]
    pub calibrated_robot: Option<Robot>,
}

impl CalibrateRequest {}

impl Question for CalibrateRequest {
    const NAME: &'static str = "calibrate";
    const SUMMARY: &'static str =
        "The 11 numbers and 4 length offsets fitted to recorded sessions, validated on others";
    type Answer = CalibrateAnswer;

    /// Check every field that can be checked before reading.
    fn validate(&self) -> Result<()> {
        if self.sessions.is_empty() {
            return Err(
                RequestError::new("sessions", "", "give at least one recorder folder").into(),
            );
        }
        if self.sessions.len() + self.validate.len() > MAX_CALIBRATION_SESSIONS {
            return Err(RequestError::new(
                "sessions",
                (self.sessions.len() + self.validate.len()).to_string(),
                format!("at most {MAX_CALIBRATION_SESSIONS} sessions in all"),
            )
            .into());
        }
        if self.sessions.len() < 2 && self.validate.is_empty() {
            return Err(RequestError::new(
                "validate",
                "",
                "one session cannot judge its own fit: give sessions to validate on, or two or \
                 more sessions to cross-validate",
            )
            .into());
        }
        // The same folder twice (by another path, a link) is not an independent session.
        let mut seen: Vec<(PathBuf, &PathBuf)> = Vec::new();
        for d in self.sessions.iter().chain(&self.validate) {
            let real = std::fs::canonicalize(crate::files::locate(d)).unwrap_or_else(|_| d.clone());
            if let Some((_, first)) = seen.iter().find(|(r, _)| *r == real) {
                return Err(RequestError::new(
                    if self.validate.contains(d) {
                        "validate"
                    } else {
                        "sessions"
                    },
                    d.display(),
                    format!(
                        "is the same folder as {}: each session must be another recording",
                        first.display()
                    ),
                )
                .into());
            }
            seen.push((real, d));
        }
        if let Some(c) = self.correlated_rows {
            if !(c.is_finite() && (1.0..=1e6).contains(&c)) {
                return Err(RequestError::new(
                    "correlated_rows",
                    crate::text::number(c),
                    "must be a number of rows in 1..1e6",
                )
                .into());
            }
        }
        if let Some(s) = self.stride {
            if s == 0 || s > 1000 {
                return Err(RequestError::new("stride", s.to_string(), "must be 1..1000").into());
            }
        }
        Ok(())
    }

    /// Read, fit, validate.
    fn compute(&self, _cx: &RunContext) -> Result<CalibrateAnswer> {
        let model = self.model.model()?;
        let robot = model.robot().clone();
        let offsets0 = robot
            .calibration
            .as_ref()
            .map_or([0.0; 4], |c| c.length_offsets_m);
        let p0 = nominal(model.geometry(), offsets0);
        let stride = self.stride.unwrap_or(DEFAULT_STRIDE);
        let read = |dirs: &[PathBuf], field: &str| -> Result<Vec<SessionData>> {
            dirs.iter()
                .map(|d| SessionData::read(d, &p0, stride).map_err(|e| e.in_field(field)))
                .collect()
        };
        let train = read(&self.sessions, "sessions")?;
        let valid = read(&self.validate, "validate")?;
        let defaults = FitOptions::default();
        let opts = FitOptions {
            registration: self.registration.unwrap_or(defaults.registration),
            correlated_rows: self
                .correlated_rows
                .unwrap_or_else(|| correlation_rows(&train, &p0)),
            ..defaults
        };
        // The mocap lag and the layout are found in turn: the lag under the nominal, the fit,
        // the lag again under the fit, and the fit again.
        let first = fit(&train, &p0, &opts)?;
        let p1: [f64; 15] = std::array::from_fn(|j| first.parameters[j]);
        let train: Vec<SessionData> = train.iter().map(|d| d.aligned(&p1)).collect();
        let all_fit = fit(&train, &p0, &opts)?;
        let p: [f64; 15] = std::array::from_fn(|j| all_fit.parameters[j]);
        let residual =
            |d: &SessionData, role: &str, after: &[f64; 15]| -> Result<SessionResidual> {
                let one = std::slice::from_ref(d);
                let (b, a) = (judge(one, &p0, &opts)?[0], judge(one, after, &opts)?[0]);
                Ok(SessionResidual {
                    dir: d.dir.clone(),
                    role: role.into(),
                    lag_before_s: d.aligned(&p0).lag_s,
                    lag_s: d.aligned(after).lag_s,
                    rows: d.poses.len(),
                    before_rms_m: b,
                    after_rms_m: a,
                    before_mean_m: mean_rms(&b),
                    after_mean_m: mean_rms(&a),
                })
            };
        let mut sessions: Vec<SessionResidual> = train
            .iter()
            .map(|d| residual(d, "training", &p))
            .collect::<Result<_>>()?;
        for d in &valid {
            sessions.push(residual(d, "validation", &p)?);
        }
        let mut cross_validation = Vec::new();
        let unseen: Vec<&SessionResidual> = if valid.is_empty() {
            for k in 0..train.len() {
                let others: Vec<SessionData> = train
                    .iter()
                    .enumerate()
                    .filter(|(i, _)| *i != k)
                    .map(|(_, d)| d.clone())
                    .collect();
                let f0 = fit(&others, &p0, &opts)?;
                let pk0: [f64; 15] = std::array::from_fn(|j| f0.parameters[j]);
                let others: Vec<SessionData> = others.iter().map(|d| d.aligned(&pk0)).collect();
                let f = fit(&others, &p0, &opts)?;
                let pk: [f64; 15] = std::array::from_fn(|j| f.parameters[j]);
                cross_validation.push(residual(&train[k], "held_out", &pk)?);
            }
            cross_validation.iter().collect()
        } else {
            sessions.iter().filter(|s| s.role == "validation").collect()
        };
        let n = unseen.len() as f64;
        let before = unseen.iter().map(|s| s.before_mean_m).sum::<f64>() / n;
        let after = unseen.iter().map(|s| s.after_mean_m).sum::<f64>() / n;
        let improvement = 100.0 * (before - after) / before;
        let calibrated_layout = crate::robot::Geometry::from_array(std::array::from_fn(|j| p[j]));
        let offsets_ok = (11..15).all(|j| p[j].abs() <= 0.05);
        let reason = if !all_fit.converged {
            Some(format!(
                "the fit did not converge in {} Gauss-Newton iterations: no robot written",
                crate::session::calibrate::MAX_ITERATIONS
            ))
        } else if let Err(e) = calibrated_layout.validate() {
            Some(format!(
                "the fitted layout is not a layout the robot can have ({e}): no robot written"
            ))
        } else if !offsets_ok {
            Some(
                "a fitted length offset exceeds 50 mm, which no encoder zero explains: no robot \
                 written"
                    .to_string(),
            )
        } else if after > before {
            Some(format!(
                "the calibration is worse than the nominal on the sessions it did not see \
                 ({:.3} mm against {:.3} mm mean residual per limb): no robot written",
                after * 1000.0,
                before * 1000.0
            ))
        } else {
            None
        };
        let accepted = reason.is_none();
        let calibrated_robot = accepted.then(|| {
            let mut r = robot.clone();
            let label = model.label().to_string();
            let name = if r.layouts.hole_configs_deg.contains_key(&label) {
                label.clone()
            } else {
                "calibrated".to_string()
            };
            let g = crate::robot::Geometry::from_array(std::array::from_fn(|j| p[j]));
            r.layouts
                .hole_configs_deg
                .insert(name.clone(), g.to_degrees());
            r.layouts.default = name.clone();
            // The strokes are the encoders' (the controller's q_lim); the model's lengths are
            // the encoders' plus the offsets, and so are their limits.
            for i in 0..4 {
                r.strokes.min_length_m[i] += p[11 + i] - offsets0[i];
            }
            r.strokes.note = format!(
                "{} (in the model's lengths: the encoders' limits plus the calibrated offsets)",
                r.strokes.note
            );
            let base = r.name.trim_end_matches("-calibrated").to_string();
            r.name = format!("{base}-calibrated");
            r.calibration = Some(Calibration {
                length_offsets_m: std::array::from_fn(|i| p[11 + i]),
                layout: name.clone(),
                note: format!(
                    "pkm calibrate of {label} on {} (validated on {}): mean mocap residual per \
                     limb on unseen sessions {:.3} → {:.3} mm ({:+.1} %); identifiable: {}",
                    self.sessions
                        .iter()
                        .map(|d| d.display().to_string())
                        .collect::<Vec<_>>()
                        .join(", "),
                    if valid.is_empty() {
                        "each session left out in turn".to_string()
                    } else {
                        self.validate
                            .iter()
                            .map(|d| d.display().to_string())
                            .collect::<Vec<_>>()
                            .join(", ")
                    },
                    before * 1000.0,
                    after * 1000.0,
                    -improvement,
                    if all_fit.identifiable.is_empty() {
                        "none (each parameter's uncertainty stays above half its prior's)"
                            .to_string()
                    } else {
                        all_fit.identifiable.join(", ")
                    }
                ),
            });
            r
        });
        Ok(CalibrateAnswer {
            robot: robot.name.clone(),
            layout: model.label().to_string(),
            fit: all_fit,
            correlated_rows: opts.correlated_rows,
            parameter_names: PARAMETER_NAMES.iter().map(|s| s.to_string()).collect(),
            sessions,
            cross_validation,
            unseen_before_m: before,
            unseen_after_m: after,
            unseen_improvement_percent: improvement,
            accepted,
            reason,
            calibrated_robot,
        })
    }
}
