//! What the robot really did: a session the lab controller recorded, read back and set against
//! the model (`pkm session`). Each section needs some of the recorder's signals and is absent
//! when they were not recorded.
//!
//! Times are seconds from the session's first stamp; lengths m, poses (x, z, θ, ψ) in m and rad,
//! angles in reports deg, forces N.

pub mod align;
pub mod calibrate;
pub mod recording;

use crate::error::{Error, Result};
use crate::forward::fk::{continuation, Predictor, Start};
use crate::forward::FkOptions;
use crate::kinematics::Pose;
use crate::model::Model;
use crate::singularity::{ots_index, LabCriterion};
use crate::statics::{actuator_forces, ExternalLoad, StaticsOptions};
use align::{at_or_before, best_lag, difference_stats, interpolate_sorted};
use nalgebra::Vector4;
pub use recording::{Recording, Signal, SignalKind};
use serde::{Deserialize, Serialize};

/// The largest lag searched when aligning the reference or the motion capture with the
/// encoders (s).
pub const MAX_LAG_S: f64 = 0.5;

/// An actuator command at or beyond this fraction of the clamp counts as saturated (the
/// recorder writes the clamped value itself; the fraction only absorbs its rounding).
const SATURATION_FRACTION: f64 = 1.0 - 1e-6;

/// A reference row the evader changed by less than this (m) is unchanged: the recorder writes
/// 6 decimals.
const EVADER_RESOLUTION_M: f64 = 5e-7;

/// Rows of a modified stretch closer than this (s) belong to one interval.
const EVADER_GAP_S: f64 = 0.1;

/// Largest number of points per plotted trace (longer sessions are decimated for plots only).
pub const MAX_TRACE_POINTS: usize = 5000;

/// How to read a session.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct SessionOptions {
    /// Analyse from this time on (s from the session's start).
    pub from_s: Option<f64>,
    /// Up to this time (s).
    pub to_s: Option<f64>,
    /// The controller's force per command volt, limbs 1-4 (N/V).
    pub newton_per_volt: [f64; 4],
    /// The controller's clamp on the command (V).
    pub clamp_v: f64,
    /// Keep the time series for plots ([`SessionTraces`]).
    pub traces: bool,
}

impl Default for SessionOptions {
    fn default() -> Self {
        SessionOptions {
            from_s: None,
            to_s: None,
            newton_per_volt: crate::robot::defaults::LAB_NEWTON_PER_VOLT,
            clamp_v: crate::robot::defaults::LAB_COMMAND_CLAMP_V,
            traces: false,
        }
    }
}

/// One signal's rows in the analysed window.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize, schemars::JsonSchema)]
pub struct SignalSummary {
    /// The signal (file stem).
    pub name: String,
    /// Rows in the window.
    pub rows: usize,
    /// First and last row times (s).
    pub first_s: f64,
    /// Last row time (s).
    pub last_s: f64,
    /// Mean row rate (Hz).
    pub rate_hz: f64,
}

/// Forward kinematics of the measured lengths, row by row from the previous pose, against the
/// controller's own `x_coord`.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize, schemars::JsonSchema)]
pub struct FkSection {
    /// `joint_position` rows solved.
    pub rows: usize,
    /// Where Newton lost the sequence (s), if it did; later rows are not analysed.
    #[serde(skip_serializing_if = "Option::is_none")]
    pub lost_at_s: Option<f64>,
    /// Sign changes of det Φx along the solutions (a singularity crossed or a jump of assembly
    /// mode).
    pub mode_changes: usize,
    /// Their times (s).
    pub mode_change_t: Vec<f64>,
    /// `x_coord` rows compared, each with the pose of the latest `joint_position` row at or
    /// before its stamp.
    #[serde(skip_serializing_if = "Option::is_none")]
    pub compared_rows: Option<usize>,
    /// Largest |Δx|, |Δz| between pkm's pose and `x_coord` (m).
    #[serde(skip_serializing_if = "Option::is_none")]
    pub max_residual_m: Option<f64>,
    /// Largest |Δθ|, |Δψ| (deg).
    #[serde(skip_serializing_if = "Option::is_none")]
    pub max_residual_deg: Option<f64>,
    /// When the largest residual occurs (s).
    #[serde(skip_serializing_if = "Option::is_none")]
    pub t_max_residual: Option<f64>,
}

/// The singularity margins the robot actually reached.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize, schemars::JsonSchema)]
pub struct SingularitySection {
    /// The near-singular criterion applied (the robot's lab criterion for this layout).
    pub criterion: LabCriterion,
    /// Smallest |det Φx| along pkm's poses of the measured lengths.
    pub min_abs_det: f64,
    /// When (s).
    pub t_min_abs_det: f64,
    /// Smallest OTS angle along them (deg).
    pub min_ots_deg: f64,
    /// When (s).
    pub t_min_ots: f64,
    /// Time spent near singular under `criterion` (s; each row counts until the next).
    pub near_singular_s: f64,
    /// Smallest |jac_det| the controller logged.
    #[serde(skip_serializing_if = "Option::is_none")]
    pub controller_min_abs_det: Option<f64>,
    /// When (s).
    #[serde(skip_serializing_if = "Option::is_none")]
    pub controller_t_min_abs_det: Option<f64>,
    /// Smallest of the six OTS angles the controller logged (deg).
    #[serde(skip_serializing_if = "Option::is_none")]
    pub controller_min_ots_deg: Option<f64>,
    /// When (s).
    #[serde(skip_serializing_if = "Option::is_none")]
    pub controller_t_min_ots: Option<f64>,
    /// Time near singular by the controller's own logged values under `criterion` (s; needs
    /// both `ang_ots` and `jac_det`).
    #[serde(skip_serializing_if = "Option::is_none")]
    pub controller_near_singular_s: Option<f64>,
    /// The same indices at the motion-capture poses (the controller computes its `jac_det` and
    /// `ang_ots` there), when `x_mocap` is recorded.
    #[serde(skip_serializing_if = "Option::is_none")]
    pub at_mocap: Option<MocapSingularity>,
}

/// The singularity indices of the model at the motion-capture poses.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize, schemars::JsonSchema)]
pub struct MocapSingularity {
    /// Smallest |det Φx|.
    pub min_abs_det: f64,
    /// When (s).
    pub t_min_abs_det: f64,
    /// Smallest OTS angle (deg).
    pub min_ots_deg: f64,
    /// When (s).
    pub t_min_ots: f64,
    /// Sign changes of det Φx between consecutive mocap poses.
    pub det_sign_changes: usize,
    /// Time near singular under the criterion (s).
    pub near_singular_s: f64,
    /// Largest |jac_det − det Φx(latest mocap pose at or before its stamp)|, when `jac_det` is
    /// recorded: near zero when the controller's value is the model's at the mocap pose.
    #[serde(skip_serializing_if = "Option::is_none")]
    pub controller_det_max_difference: Option<f64>,
    /// The same for the smallest logged OTS angle (deg), when `ang_ots` is recorded.
    #[serde(skip_serializing_if = "Option::is_none")]
    pub controller_ots_max_difference_deg: Option<f64>,
}

/// Reference minus measured lengths, per limb.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize, schemars::JsonSchema)]
pub struct TrackingErrors {
    /// The reference signal (`ref_pose` or `ref_pose_mod`).
    pub reference: String,
    /// Reference rows compared (measured lengths interpolated at each stamp).
    pub rows: usize,
    /// Largest |reference − measured| per limb (m).
    pub max_error_m: [f64; 4],
    /// Rms per limb (m).
    pub rms_error_m: [f64; 4],
    /// The delay of the measured lengths behind the reference that best aligns them (s).
    pub lag_s: f64,
    /// Rms per limb with the measured lengths taken `lag_s` later (m).
    pub rms_error_at_lag_m: [f64; 4],
}

/// Tracking: against the reference, and against the reference the evader modified.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize, schemars::JsonSchema)]
pub struct TrackingSection {
    /// Against `ref_pose` (the planned reference) when recorded, else `ref_pose_mod`.
    #[serde(flatten)]
    pub planned: TrackingErrors,
    /// Against `ref_pose_mod` (what the controller was asked to follow), when both are recorded.
    #[serde(skip_serializing_if = "Option::is_none")]
    pub modified: Option<TrackingErrors>,
}

/// The model against the motion capture.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize, schemars::JsonSchema)]
pub struct MocapSection {
    /// `x_mocap` rows compared.
    pub rows: usize,
    /// IK(mocap pose) − measured lengths (interpolated at the mocap stamp): rms per limb (m).
    pub ik_rms_m: [f64; 4],
    /// Largest |·| per limb (m).
    pub ik_max_m: [f64; 4],
    /// Mean per limb (m): a constant part is a length offset or a frame error.
    pub ik_mean_m: [f64; 4],
    /// FK(measured) − mocap: rms per coordinate x, z (m), θ, ψ (rad).
    pub pose_rms: [f64; 4],
    /// The delay of the mocap behind the encoders that best aligns them (s).
    pub lag_s: f64,
    /// IK residual rms per limb at that lag (m).
    pub ik_rms_at_lag_m: [f64; 4],
}

/// The controller's singularity evader.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize, schemars::JsonSchema)]
pub struct EvaderSection {
    /// `ref_pose_mod` rows compared, each with the latest `ref_pose` row at or before its stamp.
    pub rows: usize,
    /// Rows the evader changed.
    pub modified_rows: usize,
    /// Time the reference was modified (s; each row counts until the next).
    pub modified_s: f64,
    /// Largest |change| per limb (m).
    pub max_change_m: [f64; 4],
    /// The modified stretches [start, end] (s).
    pub intervals: Vec<[f64; 2]>,
    /// Time the evader's count vector `vc_des` was non-zero (s), when recorded.
    #[serde(skip_serializing_if = "Option::is_none")]
    pub vc_des_nonzero_s: Option<f64>,
}

/// Actuator forces from the command.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize, schemars::JsonSchema)]
pub struct ForcesSection {
    /// `control_action` rows.
    pub rows: usize,
    /// The factors used (N/V).
    #[serde(rename = "newton_per_volt")]
    pub newton_per_volt: [f64; 4],
    /// The clamp (V).
    pub clamp_v: f64,
    /// Largest |force| per limb (N).
    #[serde(rename = "max_abs_N")]
    pub max_abs_n: [f64; 4],
    /// When, per limb (s).
    pub t_max_abs: [f64; 4],
    /// The robot's capacity per limb (N), when it has one.
    #[serde(rename = "capacity_N", skip_serializing_if = "Option::is_none")]
    pub capacity_n: Option<[f64; 4]>,
    /// Capacity − largest |force| per limb (N).
    #[serde(rename = "headroom_N", skip_serializing_if = "Option::is_none")]
    pub headroom_n: Option<[f64; 4]>,
    /// Some command reached the clamp.
    pub saturated: bool,
    /// Time any limb was at the clamp (s).
    pub saturated_s: f64,
    /// Time each limb was at the clamp (s).
    pub saturated_limb_s: [f64; 4],
    /// The model's quasi-static force against the robot's own weight at pkm's pose (no boot, no
    /// patient, at rest): largest |·| per limb (N).
    #[serde(
        rename = "predicted_gravity_max_abs_N",
        skip_serializing_if = "Option::is_none"
    )]
    pub predicted_gravity_max_abs_n: Option<[f64; 4]>,
    /// Mean of (commanded − predicted gravity force) per limb (N).
    #[serde(
        rename = "mean_minus_gravity_N",
        skip_serializing_if = "Option::is_none"
    )]
    pub mean_minus_gravity_n: Option<[f64; 4]>,
}

/// Time series for plots (decimated to [`MAX_TRACE_POINTS`]).
#[derive(Debug, Clone, Default, PartialEq, Serialize, Deserialize, schemars::JsonSchema)]
pub struct SessionTraces {
    /// Times of pkm's poses (s).
    pub fk_t: Vec<f64>,
    /// det Φx at them.
    pub det: Vec<f64>,
    /// OTS at them (deg).
    pub ots_deg: Vec<f64>,
    /// The controller's `jac_det` (t, value).
    pub controller_det: Vec<[f64; 2]>,
    /// The controller's smallest logged OTS angle (t, deg).
    pub controller_ots_deg: Vec<[f64; 2]>,
    /// Reference − measured per limb at the reference's stamps (t, 4 values, m).
    pub tracking_error: Vec<[f64; 5]>,
    /// IK(mocap) − measured per limb (t, 4 values, m).
    pub mocap_ik_error: Vec<[f64; 5]>,
    /// Evader's change per limb (t, 4 values, m).
    pub evader_change: Vec<[f64; 5]>,
    /// Commanded force per limb (t, 4 values, N).
    pub force: Vec<[f64; 5]>,
    /// Predicted gravity force per limb (t, 4 values, N).
    pub gravity_force: Vec<[f64; 5]>,
}

/// The answer of `pkm session`.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize, schemars::JsonSchema)]
pub struct SessionAnswer {
    /// The folder read.
    pub dir: String,
    /// The robot.
    pub robot: String,
    /// The layout the model uses.
    pub layout: String,
    /// The session's first stamp (s of the ROS clock, the Unix epoch).
    pub start_epoch_s: f64,
    /// From the first to the last stamp of any signal (s).
    pub duration_s: f64,
    /// The window analysed [from, to] (s).
    pub window_s: [f64; 2],
    /// Each recorded signal.
    pub signals: Vec<SignalSummary>,
    /// Signals not recorded (file absent or empty); the sections needing them are absent.
    pub missing: Vec<String>,
    /// What a reader should know (sections left out and why).
    pub notes: Vec<String>,
    /// See [`FkSection`].
    #[serde(skip_serializing_if = "Option::is_none")]
    pub fk: Option<FkSection>,
    /// See [`SingularitySection`].
    #[serde(skip_serializing_if = "Option::is_none")]
    pub singularity: Option<SingularitySection>,
    /// See [`TrackingSection`].
    #[serde(skip_serializing_if = "Option::is_none")]
    pub tracking: Option<TrackingSection>,
    /// See [`MocapSection`].
    #[serde(skip_serializing_if = "Option::is_none")]
    pub mocap: Option<MocapSection>,
    /// See [`EvaderSection`].
    #[serde(skip_serializing_if = "Option::is_none")]
    pub evader: Option<EvaderSection>,
    /// See [`ForcesSection`].
    #[serde(skip_serializing_if = "Option::is_none")]
    pub forces: Option<ForcesSection>,
    /// Time series for plots, when asked for.
    #[serde(skip_serializing_if = "Option::is_none")]
    pub traces: Option<SessionTraces>,
}

/// A four-column signal inside the window: times (s) and rows.
#[derive(Debug, Clone)]
pub(crate) struct Series {
    pub t: Vec<f64>,
    pub rows: Vec<[f64; 4]>,
}

/// The rows of `s` inside `[from, to]`.
pub(crate) fn series(rec: &Recording, s: &Signal, window: [f64; 2]) -> Series {
    let mut t = Vec::new();
    let mut rows = Vec::new();
    for (i, &st) in s.stamps.iter().enumerate() {
        let ti = rec.seconds(st);
        if ti >= window[0] && ti <= window[1] {
            t.push(ti);
            rows.push(s.row4(i));
        }
    }
    Series { t, rows }
}

/// Each row's share of time: until the next row (the last row none).
fn durations(t: &[f64]) -> Vec<f64> {
    (0..t.len())
        .map(|k| t.get(k + 1).map_or(0.0, |n| n - t[k]))
        .collect()
}

fn decimate<T: Copy>(v: impl Iterator<Item = T>, len: usize) -> Vec<T> {
    let stride = len.div_ceil(MAX_TRACE_POINTS).max(1);
    v.step_by(stride).collect()
}

/// pkm's poses of a session's measured lengths, for the analyses that need them.
pub(crate) struct FkTrack {
    pub t: Vec<f64>,
    pub poses: Vec<Pose>,
    pub det: Vec<f64>,
}

/// Solve the measured lengths row by row from the previous pose (the controller's own method),
/// starting in the working assembly mode; `offsets` are added to each measured length.
pub(crate) fn track_lengths(
    model: &Model,
    lengths: &Series,
    offsets: &[f64; 4],
) -> (FkTrack, Vec<usize>, Option<f64>) {
    let q: Vec<Vector4<f64>> = lengths
        .rows
        .iter()
        .map(|r| Vector4::from(std::array::from_fn::<f64, 4, _>(|i| r[i] + offsets[i])))
        .collect();
    let run = continuation(
        model,
        &q,
        Start::WorkingMode,
        Predictor::Linear,
        &FkOptions::default(),
    );
    let n = run.steps.len();
    let changes = run
        .steps
        .iter()
        .enumerate()
        .filter(|(_, s)| s.mode_change)
        .map(|(k, _)| k)
        .collect();
    let lost = run.lost.as_ref().map(|(row, _)| lengths.t[*row]);
    (
        FkTrack {
            t: lengths.t[..n].to_vec(),
            poses: run.steps.iter().map(|s| s.solution.pose).collect(),
            det: run.steps.iter().map(|s| s.solution.det).collect(),
        },
        changes,
        lost,
    )
}

fn min_at(t: &[f64], v: impl Iterator<Item = f64>) -> (f64, f64) {
    v.zip(t).fold(
        (f64::INFINITY, f64::NAN),
        |b, (x, &ti)| if x < b.0 { (x, ti) } else { b },
    )
}

/// Analyse a recording with `model` (its robot's near-singular criterion and capacity).
pub fn analyse(model: &Model, rec: &Recording, opts: &SessionOptions) -> Result<SessionAnswer> {
    let end = rec
        .signals
        .iter()
        .map(|s| rec.seconds(*s.stamps.last().expect("signals have rows")))
        .fold(0.0, f64::max);
    let window = [
        opts.from_s.unwrap_or(0.0),
        opts.to_s.unwrap_or(end).min(end),
    ];
    if window[0] > window[1] {
        return Err(Error::input(format!(
            "the window from {} s to {} s is empty (the session lasts {} s)",
            crate::text::number(window[0]),
            crate::text::number(window[1]),
            crate::text::number(end)
        )));
    }
    let mut notes = Vec::new();
    let mut signals = Vec::new();
    for s in &rec.signals {
        let t: Vec<f64> = rec
            .times(s)
            .into_iter()
            .filter(|t| *t >= window[0] && *t <= window[1])
            .collect();
        if let (Some(a), Some(b)) = (t.first(), t.last()) {
            signals.push(SignalSummary {
                name: s.kind.name().into(),
                rows: t.len(),
                first_s: *a,
                last_s: *b,
                rate_hz: if b > a {
                    (t.len() - 1) as f64 / (b - a)
                } else {
                    0.0
                },
            });
        }
    }
    if signals.iter().all(|g| g.rows < 2) {
        return Err(Error::input(format!(
            "the window from {} s to {} s holds fewer than two rows of any signal: nothing to \
             analyse",
            crate::text::number(window[0]),
            crate::text::number(window[1])
        )));
    }
    if opts.to_s.is_some_and(|t| t > end) {
        notes.push(format!(
            "the window ends at the session's last stamp, {} s",
            crate::text::number(end)
        ));
    }
    let get = |k: SignalKind| -> Option<&Signal> { rec.get(k) };
    let four = |k: SignalKind| -> Option<Series> {
        get(k)
            .map(|s| series(rec, s, window))
            .filter(|s| !s.t.is_empty())
    };
    let need = |notes: &mut Vec<String>, what: &str, names: &[SignalKind]| {
        let absent: Vec<&str> = names
            .iter()
            .filter(|k| get(**k).is_none())
            .map(|k| k.name())
            .collect();
        if !absent.is_empty() {
            notes.push(format!(
                "{what}: left out, {} not recorded",
                absent.join(" and ")
            ));
        }
    };
    let measured = four(SignalKind::JointPosition);
    let criterion = model.robot().near_singular_for(model.geometry());
    let mut traces = SessionTraces::default();

    // Forward kinematics and the margins reached.
    // A calibrated robot reads the encoders with its offsets (model length = measured +
    // offset); tracking compares the reference with the raw encoders, both the controller's.
    let offsets = model
        .robot()
        .calibration
        .as_ref()
        .map_or([0.0; 4], |c| c.length_offsets_m);
    let corrected = measured.as_ref().map(|m| Series {
        t: m.t.clone(),
        rows: m
            .rows
            .iter()
            .map(|r| std::array::from_fn(|i| r[i] + offsets[i]))
            .collect(),
    });
    if offsets != [0.0; 4] {
        notes.push(format!(
            "the encoders are read with the robot's calibrated offsets {} mm",
            offsets
                .iter()
                .map(|o| format!("{:+.3}", o * 1000.0))
                .collect::<Vec<_>>()
                .join(" / ")
        ));
    }
    let track = measured
        .as_ref()
        .map(|m| track_lengths(model, m, &offsets))
        .filter(|(tr, _, _)| !tr.t.is_empty());
    if let (Some(m), None) = (&measured, &track) {
        notes.push(format!(
            "forward kinematics found no pose for the encoders' first row (t = {:.3} s: its \
             lengths are out of the robot's reach in the working assembly mode); forward \
             kinematics, the singularity margins, the motion-capture comparison and the gravity \
             forces are left out",
            m.t[0]
        ));
    }
    let mut fk = None;
    let mut singularity = None;
    if let (Some(m), Some((tr, changes, lost))) = (&measured, &track) {
        if let Some(t) = lost {
            notes.push(format!(
                "forward kinematics lost the encoders at t = {t:.3} s (that row is out of reach \
                 from the pose before it): forward kinematics, the singularity margins, the \
                 motion-capture comparison and the gravity forces use the {} rows before it, of \
                 {}",
                tr.t.len(),
                m.t.len()
            ));
        }
        let mut section = FkSection {
            rows: tr.t.len(),
            lost_at_s: *lost,
            mode_changes: changes.len(),
            mode_change_t: changes.iter().map(|k| tr.t[*k]).collect(),
            compared_rows: None,
            max_residual_m: None,
            max_residual_deg: None,
            t_max_residual: None,
        };
        if let Some(xc) = four(SignalKind::XCoord) {
            let (mut n, mut pos, mut ang, mut worst, mut t_worst) = (0, 0.0f64, 0.0f64, -1.0, 0.0);
            // Only while the track holds: after a loss the last pose is not the robot's.
            let last = tr.t[tr.t.len() - 1] + if lost.is_some() { 0.0 } else { f64::INFINITY };
            for (t, x) in xc.t.iter().zip(&xc.rows) {
                if *t > last {
                    continue;
                }
                let Some(j) = at_or_before(&tr.t, *t) else {
                    continue;
                };
                let p = tr.poses[j];
                let dp = (p[0] - x[0]).abs().max((p[1] - x[1]).abs());
                let da = crate::forward::fk::wrap_angle(p[2] - x[2])
                    .abs()
                    .max(crate::forward::fk::wrap_angle(p[3] - x[3]).abs());
                n += 1;
                pos = pos.max(dp);
                ang = ang.max(da);
                if dp > worst {
                    worst = dp;
                    t_worst = *t;
                }
            }
            if n > 0 {
                section.compared_rows = Some(n);
                section.max_residual_m = Some(pos);
                section.max_residual_deg = Some(ang.to_degrees());
                section.t_max_residual = Some(t_worst);
            }
        } else {
            need(
                &mut notes,
                "the comparison with the controller's poses",
                &[SignalKind::XCoord],
            );
        }
        fk = Some(section);

        let ots: Vec<f64> = tr
            .poses
            .iter()
            .map(|p| ots_index(&model.kinematics(p).jacobian).min_deg)
            .collect();
        let (min_abs_det, t_min_abs_det) = min_at(&tr.t, tr.det.iter().map(|d| d.abs()));
        let (min_ots_deg, t_min_ots) = min_at(&tr.t, ots.iter().copied());
        let near_singular_s = durations(&tr.t)
            .iter()
            .zip(tr.det.iter().zip(&ots))
            .filter(|(_, (d, o))| criterion.near_singular(**o, d.abs()))
            .map(|(dt, _)| dt)
            .sum();
        let mut s = SingularitySection {
            criterion,
            min_abs_det,
            t_min_abs_det,
            min_ots_deg,
            t_min_ots,
            near_singular_s,
            controller_min_abs_det: None,
            controller_t_min_abs_det: None,
            controller_min_ots_deg: None,
            controller_t_min_ots: None,
            controller_near_singular_s: None,
            at_mocap: None,
        };
        let logged = |k: SignalKind| -> Option<(Vec<f64>, Vec<f64>)> {
            let sig = get(k)?;
            let (mut t, mut v) = (Vec::new(), Vec::new());
            for (i, st) in sig.stamps.iter().enumerate() {
                let ti = rec.seconds(*st);
                if ti >= window[0] && ti <= window[1] {
                    t.push(ti);
                    v.push(sig.row(i).iter().copied().fold(f64::INFINITY, f64::min));
                }
            }
            (!t.is_empty()).then_some((t, v))
        };
        // One column: the row's smallest value is the signed det itself.
        let jac = logged(SignalKind::JacDet);
        let ang = logged(SignalKind::AngOts);
        if let Some((t, d)) = &jac {
            let (m, at) = min_at(t, d.iter().map(|x| x.abs()));
            s.controller_min_abs_det = Some(m);
            s.controller_t_min_abs_det = Some(at);
            if opts.traces {
                traces.controller_det = decimate(t.iter().zip(d).map(|(a, b)| [*a, *b]), t.len());
            }
        }
        if let Some((t, o)) = &ang {
            let (m, at) = min_at(t, o.iter().copied());
            s.controller_min_ots_deg = Some(m);
            s.controller_t_min_ots = Some(at);
            if opts.traces {
                traces.controller_ots_deg =
                    decimate(t.iter().zip(o).map(|(a, b)| [*a, *b]), t.len());
            }
        }
        if let (Some((tj, d)), Some((ta, o))) = (&jac, &ang) {
            // Each OTS row against the latest det row at or before it.
            let dur = durations(ta);
            let near: f64 = ta
                .iter()
                .zip(o)
                .zip(&dur)
                .filter_map(|((t, o), dt)| {
                    let j = at_or_before(tj, *t)?;
                    criterion.near_singular(*o, d[j].abs()).then_some(*dt)
                })
                .sum();
            s.controller_near_singular_s = Some(near);
        }
        if let Some(x) = four(SignalKind::XMocap) {
            let (det, ots): (Vec<f64>, Vec<f64>) = x
                .rows
                .iter()
                .map(|p| {
                    let j = model.kinematics(&Pose::from(*p)).jacobian;
                    (crate::linalg::det4(&j), ots_index(&j).min_deg)
                })
                .unzip();
            let (min_abs_det, t_min_abs_det) = min_at(&x.t, det.iter().map(|d| d.abs()));
            let (min_ots_deg, t_min_ots) = min_at(&x.t, ots.iter().copied());
            let against = |logged: &Option<(Vec<f64>, Vec<f64>)>, model_values: &[f64]| {
                logged.as_ref().map(|(t, v)| {
                    t.iter()
                        .zip(v)
                        .filter_map(|(t, v)| {
                            Some((v - model_values[at_or_before(&x.t, *t)?]).abs())
                        })
                        .fold(0.0, f64::max)
                })
            };
            s.at_mocap = Some(MocapSingularity {
                min_abs_det,
                t_min_abs_det,
                min_ots_deg,
                t_min_ots,
                det_sign_changes: det
                    .windows(2)
                    .filter(|w| w[0].signum() != w[1].signum())
                    .count(),
                near_singular_s: durations(&x.t)
                    .iter()
                    .zip(det.iter().zip(&ots))
                    .filter(|(_, (d, o))| criterion.near_singular(**o, d.abs()))
                    .map(|(dt, _)| dt)
                    .sum(),
                controller_det_max_difference: against(&jac, &det),
                controller_ots_max_difference_deg: against(&ang, &ots),
            });
        }
        need(
            &mut notes,
            "the controller's own singularity values",
            &[SignalKind::JacDet, SignalKind::AngOts],
        );
        if opts.traces {
            traces.fk_t = decimate(tr.t.iter().copied(), tr.t.len());
            traces.det = decimate(tr.det.iter().copied(), tr.t.len());
            traces.ots_deg = decimate(ots.iter().copied(), tr.t.len());
        }
        singularity = Some(s);
    } else {
        need(
            &mut notes,
            "forward kinematics, singularity margins, tracking, motion capture",
            &[SignalKind::JointPosition],
        );
    }

    // Tracking.
    let reference = four(SignalKind::RefPose);
    let modified_ref = four(SignalKind::RefPoseMod);
    let tracking = measured.as_ref().and_then(|m| {
        let errors = |r: &Series, name: &str| {
            let (rms, max, n) = difference_stats(&r.t, &r.rows, &m.t, &m.rows, 0.0);
            let lag = best_lag(&r.t, &r.rows, &m.t, &m.rows, MAX_LAG_S);
            let (at_lag, _, _) = difference_stats(&r.t, &r.rows, &m.t, &m.rows, lag);
            (n > 0).then(|| TrackingErrors {
                reference: name.into(),
                rows: n,
                max_error_m: max,
                rms_error_m: rms,
                lag_s: lag,
                rms_error_at_lag_m: at_lag,
            })
        };
        let planned = match (&reference, &modified_ref) {
            (Some(r), _) => errors(r, "ref_pose"),
            (None, Some(r)) => errors(r, "ref_pose_mod"),
            _ => None,
        }?;
        if opts.traces {
            let r = reference.as_ref().or(modified_ref.as_ref()).expect("one");
            let at = interpolate_sorted(&m.t, &m.rows, &r.t);
            let rows: Vec<[f64; 5]> =
                r.t.iter()
                    .zip(&r.rows)
                    .zip(&at)
                    .filter_map(|((t, a), b)| {
                        b.map(|b| [*t, a[0] - b[0], a[1] - b[1], a[2] - b[2], a[3] - b[3]])
                    })
                    .collect();
            traces.tracking_error = decimate(rows.iter().copied(), rows.len());
        }
        Some(TrackingSection {
            planned,
            modified: reference
                .as_ref()
                .and(modified_ref.as_ref())
                .and_then(|r| errors(r, "ref_pose_mod")),
        })
    });
    if tracking.is_none() && measured.is_some() {
        need(
            &mut notes,
            "tracking",
            &[SignalKind::RefPose, SignalKind::RefPoseMod],
        );
    }

    // The model against the motion capture.
    let mocap = match (&corrected, &track, four(SignalKind::XMocap)) {
        (Some(m), Some((tr, _, _)), Some(x)) => {
            let ik: Vec<[f64; 4]> = x
                .rows
                .iter()
                .map(|p| model.kinematics(&Pose::from(*p)).lengths.into())
                .collect();
            let (ik_rms_m, ik_max_m, n) = difference_stats(&x.t, &ik, &m.t, &m.rows, 0.0);
            let at = interpolate_sorted(&m.t, &m.rows, &x.t);
            let mut mean = [0.0; 4];
            for (a, b) in ik.iter().zip(&at) {
                if let Some(b) = b {
                    for i in 0..4 {
                        mean[i] += (a[i] - b[i]) / n as f64;
                    }
                }
            }
            let fk_rows: Vec<[f64; 4]> = tr.poses.iter().map(|p| (*p).into()).collect();
            let (pose_rms, _, _) = difference_stats(&x.t, &x.rows, &tr.t, &fk_rows, 0.0);
            let lag = best_lag(&x.t, &ik, &m.t, &m.rows, MAX_LAG_S);
            let (at_lag, _, _) = difference_stats(&x.t, &ik, &m.t, &m.rows, lag);
            if opts.traces {
                let rows: Vec<[f64; 5]> =
                    x.t.iter()
                        .zip(&ik)
                        .zip(&at)
                        .filter_map(|((t, a), b)| {
                            b.map(|b| [*t, a[0] - b[0], a[1] - b[1], a[2] - b[2], a[3] - b[3]])
                        })
                        .collect();
                traces.mocap_ik_error = decimate(rows.iter().copied(), rows.len());
            }
            (n > 0).then_some(MocapSection {
                rows: n,
                ik_rms_m,
                ik_max_m,
                ik_mean_m: mean,
                pose_rms,
                lag_s: lag,
                ik_rms_at_lag_m: at_lag,
            })
        }
        _ => {
            if measured.is_some() {
                need(
                    &mut notes,
                    "the motion-capture comparison",
                    &[SignalKind::XMocap],
                );
            }
            None
        }
    };

    // The evader.
    let evader = match (&reference, &modified_ref) {
        (Some(r), Some(md)) => {
            let dur = durations(&md.t);
            let mut max_change_m = [0.0f64; 4];
            let (mut rows, mut modified_rows, mut modified_s) = (0, 0, 0.0);
            let mut intervals: Vec<[f64; 2]> = Vec::new();
            let mut change_rows = Vec::new();
            for (k, (t, row)) in md.t.iter().zip(&md.rows).enumerate() {
                let Some(j) = at_or_before(&r.t, *t) else {
                    continue;
                };
                rows += 1;
                let d: [f64; 4] = std::array::from_fn(|i| row[i] - r.rows[j][i]);
                change_rows.push([*t, d[0], d[1], d[2], d[3]]);
                if d.iter().any(|x| x.abs() > EVADER_RESOLUTION_M) {
                    modified_rows += 1;
                    modified_s += dur[k];
                    for i in 0..4 {
                        max_change_m[i] = max_change_m[i].max(d[i].abs());
                    }
                    match intervals.last_mut() {
                        Some(last) if *t - last[1] <= EVADER_GAP_S => last[1] = *t,
                        _ => intervals.push([*t, *t]),
                    }
                }
            }
            if opts.traces {
                traces.evader_change = decimate(change_rows.iter().copied(), change_rows.len());
            }
            let vc_des_nonzero_s = four(SignalKind::VcDes).map(|v| {
                durations(&v.t)
                    .iter()
                    .zip(&v.rows)
                    .filter(|(_, r)| r.iter().any(|x| *x != 0.0))
                    .map(|(d, _)| d)
                    .sum()
            });
            (rows > 0).then_some(EvaderSection {
                rows,
                modified_rows,
                modified_s,
                max_change_m,
                intervals,
                vc_des_nonzero_s,
            })
        }
        _ => {
            need(
                &mut notes,
                "the evader",
                &[SignalKind::RefPose, SignalKind::RefPoseMod],
            );
            None
        }
    };

    // Forces from the command.
    let forces = match four(SignalKind::ControlAction) {
        Some(c) => {
            let dur = durations(&c.t);
            let k = opts.newton_per_volt;
            let clamp = opts.clamp_v * SATURATION_FRACTION;
            let mut max_abs_n = [0.0f64; 4];
            let mut t_max_abs = [c.t[0]; 4];
            let (mut saturated_s, mut saturated_limb_s) = (0.0, [0.0; 4]);
            let mut force_rows = Vec::with_capacity(c.t.len());
            for ((t, v), dt) in c.t.iter().zip(&c.rows).zip(&dur) {
                let mut any = false;
                let f: [f64; 4] = std::array::from_fn(|i| v[i] * k[i]);
                for i in 0..4 {
                    if f[i].abs() > max_abs_n[i] {
                        max_abs_n[i] = f[i].abs();
                        t_max_abs[i] = *t;
                    }
                    if v[i].abs() >= clamp {
                        any = true;
                        saturated_limb_s[i] += dt;
                    }
                }
                if any {
                    saturated_s += dt;
                }
                force_rows.push(f);
            }
            let capacity_n = model.robot().actuators.as_ref().map(|a| a.capacity_n);
            let headroom_n = capacity_n.map(|cap| std::array::from_fn(|i| cap[i] - max_abs_n[i]));
            let (mut predicted, mut mean_minus) = (None, None);
            if let Some((tr, _, _)) = &track {
                let fk_rows: Vec<[f64; 4]> = tr.poses.iter().map(|p| (*p).into()).collect();
                let poses = interpolate_sorted(&tr.t, &fk_rows, &c.t);
                let (mut max, mut sum, mut n) = ([0.0f64; 4], [0.0; 4], 0usize);
                let mut grav_rows = Vec::new();
                for ((t, p), f) in c.t.iter().zip(&poses).zip(&force_rows) {
                    let Some(p) = p else { continue };
                    let kin = model.kinematics(&Pose::from(*p));
                    let Some(g) = actuator_forces(
                        model.robot(),
                        &kin,
                        &Vector4::zeros(),
                        &ExternalLoad::none(),
                        &StaticsOptions::default(),
                    ) else {
                        continue;
                    };
                    n += 1;
                    for i in 0..4 {
                        max[i] = max[i].max(g[i].abs());
                        sum[i] += f[i] - g[i];
                    }
                    grav_rows.push([*t, g[0], g[1], g[2], g[3]]);
                }
                if n > 0 {
                    predicted = Some(max);
                    mean_minus = Some(sum.map(|s| s / n as f64));
                }
                if opts.traces {
                    traces.gravity_force = decimate(grav_rows.iter().copied(), grav_rows.len());
                }
            }
            if opts.traces {
                let rows: Vec<[f64; 5]> =
                    c.t.iter()
                        .zip(&force_rows)
                        .map(|(t, f)| [*t, f[0], f[1], f[2], f[3]])
                        .collect();
                traces.force = decimate(rows.iter().copied(), rows.len());
            }
            Some(ForcesSection {
                rows: c.t.len(),
                newton_per_volt: k,
                clamp_v: opts.clamp_v,
                max_abs_n,
                t_max_abs,
                capacity_n,
                headroom_n,
                saturated: saturated_s > 0.0
                    || c.rows.iter().any(|v| v.iter().any(|x| x.abs() >= clamp)),
                saturated_s,
                saturated_limb_s,
                predicted_gravity_max_abs_n: predicted,
                mean_minus_gravity_n: mean_minus,
            })
        }
        None => {
            need(&mut notes, "the forces", &[SignalKind::ControlAction]);
            None
        }
    };

    let mut forces = forces;
    if let Some(f) = &mut forces {
        if let Some(cap) = f.capacity_n {
            let clamp: [f64; 4] = std::array::from_fn(|i| f.clamp_v * f.newton_per_volt[i]);
            if (0..4).any(|i| (clamp[i] - cap[i]).abs() > 1e-3 * cap[i]) {
                notes.push(format!(
                    "the robot's capacity ({} N) is not the ±{} V clamp times the factors given \
                     ({} N): the headroom is against the robot's capacity",
                    cap.map(|c| format!("{c:.1}")).join(" / "),
                    f.clamp_v,
                    clamp.map(|c| format!("{c:.1}")).join(" / ")
                ));
            }
        }
        f.saturated_s += 0.0;
        f.saturated_limb_s = f.saturated_limb_s.map(|v| v + 0.0);
    }
    let at_bound = |lag: f64| lag.abs() >= MAX_LAG_S - 1e-9;
    if let Some(t) = &tracking {
        if at_bound(t.planned.lag_s) {
            notes.push(format!(
                "tracking: the best lag sits at the search bound (±{MAX_LAG_S} s): the \
                 reference and the encoders do not align, or move too little to say"
            ));
        }
    }
    if let Some(m) = &mocap {
        if at_bound(m.lag_s) {
            notes.push(format!(
                "motion capture: the best lag sits at the search bound (±{MAX_LAG_S} s): the \
                 mocap and the encoders do not align, or move too little to say"
            ));
        }
    }
    // An empty sum of f64 is −0: shown as 0.
    if let Some(g) = &mut singularity {
        g.near_singular_s += 0.0;
        g.controller_near_singular_s = g.controller_near_singular_s.map(|v| v + 0.0);
        if let Some(m) = &mut g.at_mocap {
            m.near_singular_s += 0.0;
        }
    }
    let mut evader = evader;
    if let Some(e) = &mut evader {
        e.modified_s += 0.0;
        e.vc_des_nonzero_s = e.vc_des_nonzero_s.map(|v| v + 0.0);
    }
    Ok(SessionAnswer {
        dir: rec.dir.display().to_string(),
        robot: model.robot().name.clone(),
        layout: model.label().to_string(),
        start_epoch_s: rec.start.0 as f64 + rec.start.1 as f64 * 1e-9,
        duration_s: end,
        window_s: window,
        signals,
        missing: rec.missing.iter().map(|k| k.name().to_string()).collect(),
        notes,
        fk,
        singularity,
        tracking,
        mocap,
        evader,
        forces,
        traces: opts.traces.then_some(traces),
    })
}
