//! FK tracking: feed the IK lengths of a trajectory to forward kinematics with continuation, as
//! the robot's controller would, and find where the tracked pose leaves the reference (an
//! assembly-mode change: the paper's Figure 8).

use crate::error::{Error, Result};
use crate::evaluation::JudgedModes;
use crate::feasibility::{Constraint, Limits};
use crate::forward::fk::{self, Predictor, Start};
use crate::forward::fk_all::{all_modes, DEFAULT_FK_BOXES};
use crate::kinematics::Pose;
use crate::model::Model;
use crate::statics::{ExternalLoad, StaticsOptions};
use crate::trajectory::Samples;
use serde::{Deserialize, Serialize};

/// Tracking settings.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize, schemars::JsonSchema)]
pub struct TrackOptions {
    /// The tracked pose has left the reference when any coordinate differs by more than this
    /// (m or rad).
    pub tolerance: f64,
    /// Predict each Newton start by linear extrapolation of the two previous poses; otherwise
    /// start from the previous pose, as the paper's Newton-Raphson does.
    pub extrapolate: bool,
    /// Limits the tracked platform is watched against: the first tracked pose that violates
    /// them is where the controller would stop (none: not watched).
    #[serde(default)]
    pub limits: Option<Limits>,
    /// The load the watched forces are computed under (a force file of the exercise replaces
    /// it); default the paper's.
    #[serde(default = "ExternalLoad::paper")]
    pub load: ExternalLoad,
    /// Payload and friction switches of those forces.
    #[serde(default)]
    pub statics: StaticsOptions,
}

impl Default for TrackOptions {
    fn default() -> Self {
        TrackOptions {
            tolerance: 1e-4,
            extrapolate: false,
            limits: None,
            load: ExternalLoad::paper(),
            statics: StaticsOptions::default(),
        }
    }
}

/// Where the tracked platform first violates the watched limits.
#[derive(Debug, Clone, Serialize, Deserialize, PartialEq, schemars::JsonSchema)]
pub struct ControllerStop {
    /// Sample time (s).
    pub t: f64,
    /// The constraints violated there.
    pub constraints: Vec<Constraint>,
}

/// Where and how the tracked pose left the reference.
#[derive(Debug, Clone, Serialize, Deserialize, PartialEq, schemars::JsonSchema)]
pub struct Departure {
    /// First sample time off the reference (s).
    pub t: f64,
    /// The reference pose there.
    pub reference_pose: [f64; 4],
    /// The tracked (forward-kinematics) pose there.
    pub tracked_pose: [f64; 4],
    /// The assembly mode the platform jumps to, named among every forward-kinematics solution
    /// of the reference lengths where it is clearly away from the reference.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub jump: Option<ModeJump>,
}

/// The assembly mode the tracked platform jumps to.
#[derive(Debug, Clone, Serialize, Deserialize, PartialEq, schemars::JsonSchema)]
pub struct ModeJump {
    /// Sample time (s) where it is named: the first where the tracked pose is at least
    /// [`MODE_JUMP_DEVIATION`] from the reference (or the departure itself).
    pub t: f64,
    /// Every solution of the reference lengths there (`pkm fk --all`).
    pub modes: JudgedModes,
    /// The tracked platform's mode (index in `modes.solutions`).
    pub tracked: Option<usize>,
    /// The reference's mode.
    pub reference: Option<usize>,
}

impl ModeJump {
    /// One line for a person.
    pub fn describe(&self) -> String {
        let n = self.modes.solutions.len();
        let name = |k: Option<usize>| match k {
            Some(k) => {
                let s = &self.modes.solutions[k];
                format!(
                    "mode {} of {n} (det Φx {:+.4}{})",
                    k + 1,
                    s.solution.det,
                    if s.within_limits {
                        ""
                    } else {
                        ", joint angles beyond the limits"
                    }
                )
            }
            None => "a pose not among the modes found".to_string(),
        };
        format!(
            "at t = {:.2} s the platform is in {}; the reference is {}{}",
            self.t,
            name(self.tracked),
            name(self.reference),
            if self.modes.complete {
                ""
            } else {
                " (the list of modes may be incomplete)"
            }
        )
    }
}

/// Deviation from the reference (m or rad) beyond which the tracked pose is named as another
/// assembly mode.
pub const MODE_JUMP_DEVIATION: f64 = 1e-2;

fn nearest_mode(modes: &JudgedModes, pose: &Pose) -> Option<usize> {
    let gap = |a: &Pose| {
        (0..4)
            .map(|i| {
                let d = a[i] - pose[i];
                if i >= 2 {
                    (d + std::f64::consts::PI).rem_euclid(std::f64::consts::TAU)
                        - std::f64::consts::PI
                } else {
                    d
                }
                .abs()
            })
            .fold(0.0f64, f64::max)
    };
    modes
        .solutions
        .iter()
        .enumerate()
        .map(|(k, s)| (k, gap(&s.solution.pose)))
        .filter(|(_, g)| *g < 1e-5)
        .min_by(|a, b| a.1.total_cmp(&b.1))
        .map(|(k, _)| k)
}

/// The tracking result.
#[derive(Debug, Clone, Serialize, Deserialize, PartialEq, schemars::JsonSchema)]
pub struct TrackReport {
    /// The exercise's name (set by the caller; empty when unknown).
    #[serde(default)]
    pub trajectory: String,
    /// The layout's name.
    pub geometry_label: String,
    /// True when the tracked pose stays on the reference throughout.
    pub follows_reference: bool,
    /// The first departure from the reference.
    pub departure: Option<Departure>,
    /// Times (s) where det Φx of the tracked pose changes sign between samples: the tracked
    /// platform crossed a Type-II singularity.
    pub det_sign_changes: Vec<f64>,
    /// Time (s) where Newton could no longer converge from the previous pose, if it happened.
    pub lost_at: Option<f64>,
    /// Largest deviation from the reference over the tracked samples (m or rad).
    pub max_deviation: f64,
    /// Where the tracked platform first violates the watched limits (with `limits`).
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub controller_stop: Option<ControllerStop>,
    /// Sample times (s); empty after [`TrackReport::without_series`].
    #[serde(default, skip_serializing_if = "Vec::is_empty")]
    pub times: Vec<f64>,
    /// Reference poses.
    #[serde(default, skip_serializing_if = "Vec::is_empty")]
    pub reference: Vec<[f64; 4]>,
    /// Tracked poses (up to `lost_at`).
    #[serde(default, skip_serializing_if = "Vec::is_empty")]
    pub tracked: Vec<[f64; 4]>,
}

impl TrackReport {
    /// The exit code of a command answering with this report: 0 when the tracked pose follows
    /// the reference throughout, 1 when it leaves it (another assembly mode, or lost).
    pub fn exit_code(&self) -> i32 {
        if self.follows_reference {
            0
        } else {
            1
        }
    }

    /// The report without its sampled series (a short summary).
    pub fn without_series(mut self) -> Self {
        self.times.clear();
        self.reference.clear();
        self.tracked.clear();
        self
    }
}

/// Track `samples` with forward kinematics, starting from the reference's first pose.
pub fn track(model: &Model, samples: &Samples, opts: &TrackOptions) -> Result<TrackReport> {
    if samples.is_empty() {
        return Err(Error::input("nothing to track: no samples"));
    }
    let lengths = samples
        .times
        .iter()
        .zip(&samples.states)
        .map(|(t, s)| {
            model
                .checked_kinematics(&s.pose)
                .map(|k| k.lengths)
                .map_err(|e| e.context(format!("t = {t} s")))
        })
        .collect::<Result<Vec<_>>>()?;
    let predictor = if opts.extrapolate {
        Predictor::Linear
    } else {
        Predictor::Previous
    };
    let run = fk::continuation(
        model,
        &lengths,
        Start::Guess(samples.states[0].pose),
        predictor,
        &fk::FkOptions::default(),
    );
    let lost_at = run.lost.as_ref().map(|(k, _)| samples.times[*k]);
    let tracked: Vec<_> = run.steps.iter().map(|s| s.solution.pose).collect();
    let mut departure = None;
    let mut max_deviation: f64 = 0.0;
    for (k, x) in tracked.iter().enumerate() {
        let r = samples.states[k].pose;
        let dev = (x - r).amax();
        max_deviation = max_deviation.max(dev);
        if departure.is_none() && dev > opts.tolerance {
            departure = Some((
                k,
                Departure {
                    t: samples.times[k],
                    reference_pose: r.into(),
                    tracked_pose: (*x).into(),
                    jump: None,
                },
            ));
        }
    }
    let departure = match departure {
        Some((k0, mut d)) => {
            let k = (k0..tracked.len())
                .find(|&k| (tracked[k] - samples.states[k].pose).amax() >= MODE_JUMP_DEVIATION)
                .unwrap_or(k0);
            let limits = opts
                .limits
                .clone()
                .unwrap_or_else(|| Limits::of_layout(model.robot(), model.geometry()));
            let modes = JudgedModes::of(
                model,
                all_modes(model, &lengths[k], DEFAULT_FK_BOXES)?,
                &limits,
            );
            d.jump = Some(ModeJump {
                t: samples.times[k],
                tracked: nearest_mode(&modes, &tracked[k]),
                reference: nearest_mode(&modes, &samples.states[k].pose),
                modes,
            });
            Some(d)
        }
        None => None,
    };
    let mut controller_stop = None;
    if let Some(limits) = &opts.limits {
        for (k, x) in tracked.iter().enumerate() {
            // The tracked pose with the reference's rate and the patient's wrench at that instant.
            let state = crate::trajectory::MotionState {
                pose: *x,
                ..samples.states[k]
            };
            let violated = model
                .evaluate_state_over(
                    &state,
                    &opts.load,
                    &opts.statics,
                    limits.wrench_box.as_ref(),
                )
                .map_err(|e| e.context(format!("tracked pose at t = {} s", samples.times[k])))?
                .violated(limits);
            if !violated.is_empty() {
                controller_stop = Some(ControllerStop {
                    t: samples.times[k],
                    constraints: violated,
                });
                break;
            }
        }
    }
    let det_sign_changes = run
        .steps
        .iter()
        .enumerate()
        .filter(|(_, s)| s.mode_change)
        .map(|(k, _)| samples.times[k])
        .collect();
    Ok(TrackReport {
        trajectory: String::new(),
        geometry_label: model.label().to_string(),
        follows_reference: departure.is_none() && lost_at.is_none(),
        departure,
        det_sign_changes,
        lost_at,
        max_deviation,
        controller_stop,
        times: samples.times.clone(),
        reference: samples.states.iter().map(|s| s.pose.into()).collect(),
        tracked: tracked.iter().map(|x| (*x).into()).collect(),
    })
}
