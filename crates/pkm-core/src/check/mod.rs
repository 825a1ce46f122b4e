//! Can this robot, in this layout, run this exercise? The dense feasibility check along a
//! trajectory, and forward-kinematics tracking (the paper's Figure 8).
//!
//! The check evaluates every sample (default every 10 ms, the controller's tick) and reports the
//! paper's difficulties: (1) Type-II singularity — a sign change of det Φx, bracketed between
//! samples and refined to the time of the zero; (2) actuator out of stroke; and (3) a joint angle
//! over its limit. It also reports the lab's near-singular warnings (|det Φx| < 0.015 or OTS <
//! 2°), which do not by themselves make an exercise infeasible.

pub mod builds;
pub mod track;

use crate::error::{Error, Result};
use crate::evaluation::PoseEvaluation;
use crate::feasibility::{values_of, Constraint, Difficulty, Limits};
use crate::kinematics::Pose;
use crate::linalg::det4;
use crate::model::Model;
use crate::robot::Geometry;
use crate::statics::{ExternalLoad, StaticsOptions};
use crate::trajectory::{Samples, Trajectory};
use crate::wrench::WrenchBox;
use serde::{Deserialize, Serialize};

pub use builds::{check_builds, check_builds_with_progress, ToleranceReport, WorstBuild};
pub use track::{track, TrackOptions, TrackReport};

/// Load, model options and limits of a check.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize, schemars::JsonSchema)]
pub struct CheckOptions {
    /// External wrench on the platform.
    pub load: ExternalLoad,
    /// Payload and friction switches.
    pub statics: StaticsOptions,
    /// What the exercise must respect.
    pub limits: Limits,
}

impl CheckOptions {
    /// The paper's load F = (45, 0, −45) N at the platform origin (the one default load of
    /// every command), friction on, and the model's robot limits (the paper's profile).
    pub fn of(model: &Model) -> CheckOptions {
        CheckOptions {
            load: ExternalLoad::paper(),
            statics: StaticsOptions::default(),
            limits: Limits::of_layout(model.robot(), model.geometry()),
        }
    }
}

/// Which end of its stroke a limb leaves.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Serialize, Deserialize, schemars::JsonSchema)]
#[serde(rename_all = "snake_case")]
pub enum StrokeSide {
    /// Shorter than its shortest length.
    BelowMin,
    /// Longer than its longest length.
    AboveMax,
}

impl StrokeSide {
    /// `below min` or `above max`.
    pub fn describe(&self) -> &'static str {
        match self {
            StrokeSide::BelowMin => "below min",
            StrokeSide::AboveMax => "above max",
        }
    }
}

/// A Type-II crossing: det Φx changes sign.
#[derive(Debug, Clone, Serialize, Deserialize, PartialEq, schemars::JsonSchema)]
pub struct Crossing {
    /// Time of the zero (s), refined between the bracketing samples.
    pub t: f64,
    /// Pose at that time (m, rad).
    pub pose: [f64; 4],
    /// Limb pair the OTS index points at there.
    pub ots_pair: [usize; 2],
}

/// Samples of one limb outside its stroke on one side.
#[derive(Debug, Clone, Serialize, Deserialize, PartialEq, schemars::JsonSchema)]
pub struct StrokeViolation {
    /// Limb 1-4.
    pub limb: usize,
    /// `below_min` or `above_max`.
    pub side: StrokeSide,
    /// First and last sample time outside (s).
    pub first_t: f64,
    /// Last sample time outside (s).
    pub last_t: f64,
    /// Largest excess beyond the limit (mm, positive).
    pub worst_excess_mm: f64,
    /// Time of the largest excess (s).
    pub worst_t: f64,
    /// The limit crossed (m).
    pub limit_m: f64,
    /// Number of samples outside.
    pub samples: usize,
    /// The stretches of consecutive samples outside, `[first, last]` (s).
    #[serde(default)]
    pub intervals: Vec<[f64; 2]>,
}

/// Samples of one limb over its joint-angle limit.
#[derive(Debug, Clone, Serialize, Deserialize, PartialEq, schemars::JsonSchema)]
pub struct AngleViolation {
    /// Limb 1-4.
    pub limb: usize,
    /// First sample time over the limit (s).
    pub first_t: f64,
    /// Last sample time over the limit (s).
    pub last_t: f64,
    /// Largest angle reached (deg).
    pub worst_angle_deg: f64,
    /// Time of the largest angle (s).
    pub worst_t: f64,
    /// The limit (deg).
    pub limit_deg: f64,
    /// Number of samples over the limit.
    pub samples: usize,
    /// The stretches of consecutive samples over the limit, `[first, last]` (s).
    #[serde(default)]
    pub intervals: Vec<[f64; 2]>,
}

/// Samples where a near-singular floor or a force cap is violated.
#[derive(Debug, Clone, Serialize, Deserialize, PartialEq, schemars::JsonSchema)]
pub struct LimitViolation {
    /// The constraint.
    pub constraint: Constraint,
    /// First sample time in violation (s).
    pub first_t: f64,
    /// Last sample time in violation (s).
    pub last_t: f64,
    /// Time of the worst value (s).
    pub worst_t: f64,
    /// The worst value of the constrained quantity: |det Φx|, the OTS angle (deg) or |F| (N).
    pub worst: f64,
    /// The floor or cap.
    pub limit: f64,
    /// Number of samples in violation.
    pub samples: usize,
    /// The stretches of consecutive samples in violation, `[first, last]` (s).
    #[serde(default)]
    pub intervals: Vec<[f64; 2]>,
}

/// Near-singular samples closer than this (s) belong to one stretch.
pub const NEAR_SINGULAR_MERGE_GAP_S: f64 = 0.5;

/// A stretch of near-singular samples (lab thresholds), gaps under
/// [`NEAR_SINGULAR_MERGE_GAP_S`] included.
#[derive(Debug, Clone, Serialize, Deserialize, PartialEq, schemars::JsonSchema)]
pub struct NearSingularStretch {
    /// First sample time (s).
    pub t_start: f64,
    /// Last sample time (s).
    pub t_end: f64,
    /// Smallest OTS angle in the stretch (deg).
    pub min_ots_deg: f64,
    /// The limb pair at the smallest OTS angle.
    pub ots_pair: [usize; 2],
    /// Smallest |det Φx| in the stretch.
    pub min_abs_det: f64,
}

/// Which of the lab controller's near-singular criteria fire somewhere (whatever the profile).
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize, schemars::JsonSchema)]
pub struct LabFlags {
    /// The OTS angle falls below the criterion's floor (2° on the 3UPS-RPU).
    pub ots: bool,
    /// |det Φx| falls below the criterion's floor (0.015 on the 3UPS-RPU).
    pub det: bool,
    /// The robot's criterion the flags were judged by.
    #[serde(default)]
    pub criterion: crate::singularity::LabCriterion,
}

/// The margins a layout keeps along an exercise, against the strokes as built and the profile's
/// joint-angle limits (before any required margin): how far from each limit the exercise stays.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize, schemars::JsonSchema)]
pub struct MarginsAchieved {
    /// Per limb, the least distance to either end of the stroke (mm; negative: outside).
    pub stroke_mm: [f64; 4],
    /// When it is least (s).
    pub stroke_t: [f64; 4],
    /// Per limb, the largest joint angle (deg).
    pub max_joint_angle_deg: [f64; 4],
    /// Per limb, the profile's limit minus that angle (deg; negative: over the limit).
    pub joint_angle_margin_deg: [f64; 4],
    /// The smallest OTS angle (deg).
    pub min_ots_deg: f64,
    /// The smallest |det Φx|.
    pub min_abs_det: f64,
    /// The largest |actuator force| over the limbs (N).
    #[serde(rename = "max_abs_force_N")]
    pub max_abs_force_n: f64,
    /// Per limb, the largest |actuator force| (N).
    #[serde(rename = "limb_max_abs_force_N", default)]
    pub limb_max_abs_force_n: [f64; 4],
    /// Per limb, the actuator's capacity minus that force (N; negative: beyond the capacity),
    /// whenever the robot states a capacity (under any profile); absent where some sample is
    /// exactly singular (forces unbounded there).
    #[serde(
        rename = "force_headroom_N",
        default,
        skip_serializing_if = "Option::is_none"
    )]
    pub force_headroom_n: Option<[f64; 4]>,
    /// Over a wrench box, when one was given: the worst case per limb; the headroom above is
    /// then the capacity minus the worst-case force.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub worst_case: Option<WorstCaseMargins>,
    /// Which of the lab controller's near-singular criteria fire.
    pub lab_near_singular: LabFlags,
}

/// The worst case over a wrench box along an exercise, per limb.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize, schemars::JsonSchema)]
pub struct WorstCaseMargins {
    /// The box.
    pub wrench_box: WrenchBox,
    /// The largest worst-case |f| over the exercise (N).
    #[serde(rename = "forces_N")]
    pub forces_n: [f64; 4],
    /// When (s).
    pub t: [f64; 4],
    /// The wrench offset from the nominal that attains it there (the box's frame; N, N·m).
    pub attaining_offsets: [[f64; 6]; 4],
}

impl MarginsAchieved {
    /// The least stroke margin over the limbs (mm).
    pub fn least_stroke_mm(&self) -> f64 {
        self.stroke_mm.iter().copied().fold(f64::INFINITY, f64::min)
    }

    /// The least joint-angle margin over the limbs (deg).
    pub fn least_joint_angle_deg(&self) -> f64 {
        self.joint_angle_margin_deg
            .iter()
            .copied()
            .fold(f64::INFINITY, f64::min)
    }

    /// The smallest margin as a share of its range, one number to rank layouts and seats by
    /// how far they keep from every limit: each limb's stroke margin over half its stroke (1 at
    /// mid-stroke, 0 at an end), its joint-angle margin over its limit (1 with the limb along
    /// the normal, 0 at the limit), each actuator's force headroom over its capacity when the
    /// robot states one, and the distance from a Type-II singularity by the tests of the
    /// robot's near-singular `criterion`: the least OTS angle over 90° when it tests OTS (the
    /// upv-5p's does not: its OTS is near 0° at its level poses, where it would rank every seat
    /// alike), and 1 − floor / least |det Φx| when it tests |det Φx| (0 at the floor). Negative
    /// when a limit is passed.
    pub fn least_share(
        &self,
        strokes: &crate::robot::Strokes,
        criterion: &crate::singularity::LabCriterion,
    ) -> f64 {
        let mut least = f64::INFINITY;
        if criterion.min_ots_deg > 0.0 {
            least = least.min(self.min_ots_deg / 90.0);
        }
        if criterion.min_abs_det > 0.0 && self.min_abs_det > 0.0 {
            least = least.min(1.0 - criterion.min_abs_det / self.min_abs_det);
        }
        for i in 0..4 {
            least = least.min(self.stroke_mm[i] / (strokes.stroke_m[i] * 1e3 / 2.0));
            let limit = self.max_joint_angle_deg[i] + self.joint_angle_margin_deg[i];
            if limit > 0.0 {
                least = least.min(self.joint_angle_margin_deg[i] / limit);
            }
            if let Some(h) = self.force_headroom_n {
                // The headroom is left above the worst case when a wrench set was given.
                let force = self
                    .worst_case
                    .as_ref()
                    .map_or(self.limb_max_abs_force_n[i], |w| w.forces_n[i]);
                let capacity = h[i] + force;
                if capacity > 0.0 {
                    least = least.min(h[i] / capacity);
                }
            }
        }
        least
    }

    /// True when the lab controller would call some instant near singular.
    pub fn lab_flagged(&self) -> bool {
        self.lab_near_singular.ots || self.lab_near_singular.det
    }

    /// One line for a person: `stroke ≥ 1.2 mm, joint angles ≤ 44.9° (0.1° left), OTS ≥ 3.29°,
    /// |det Φx| ≥ 0.0160, |F| ≤ 152 N`, with the lab's flags.
    pub fn summary(&self) -> String {
        let worst_angle = self
            .max_joint_angle_deg
            .iter()
            .copied()
            .fold(f64::NEG_INFINITY, f64::max);
        let mut s = format!(
            "stroke margin {:.1} mm, joint angle ≤ {:.1}° ({:.1}° left), OTS ≥ {:.2}°, |det Φx| ≥ {:.4}, |F| ≤ {:.0} N",
            self.least_stroke_mm(),
            worst_angle,
            self.least_joint_angle_deg(),
            self.min_ots_deg,
            self.min_abs_det,
            self.max_abs_force_n
        );
        if let Some(w) = &self.worst_case {
            let worst = w.forces_n.iter().copied().fold(0.0, f64::max);
            s.push_str(&format!(
                ", worst case |F| ≤ {worst:.0} N over the wrench box"
            ));
        }
        if let Some(h) = self.force_headroom_n {
            let least = h.iter().copied().fold(f64::INFINITY, f64::min);
            let limb = h.iter().position(|v| *v == least).map_or(1, |i| i + 1);
            s.push_str(&format!(
                ", capacity headroom {} N (limb {limb}{})",
                crate::text::fixed(least, 1),
                if self.worst_case.is_some() {
                    ", worst case"
                } else {
                    ""
                }
            ));
        }
        if self.lab_flagged() {
            let f = &self.lab_near_singular;
            let why = f.criterion.labels(f.ots, f.det);
            s.push_str(&format!(
                "; the lab controller flags it near singular ({})",
                why.join(", ")
            ));
        }
        s
    }
}

fn margins_achieved(
    times: &[f64],
    evals: &[PoseEvaluation],
    limits: &Limits,
    capacity: Option<[f64; 4]>,
) -> MarginsAchieved {
    let mut stroke_mm = [f64::INFINITY; 4];
    let mut stroke_t = [0.0; 4];
    let mut max_angle = [f64::NEG_INFINITY; 4];
    let mut limb_force = [0.0f64; 4];
    let mut forceless = false;
    for (k, e) in evals.iter().enumerate() {
        for i in 0..4 {
            let q = e.lengths[i];
            let m = (q - limits.min_length_m[i]).min(limits.max_length_m[i] - q) * 1e3;
            if m < stroke_mm[i] {
                stroke_mm[i] = m;
                stroke_t[i] = times[k];
            }
            max_angle[i] = max_angle[i].max(e.joint_angles_deg[i]);
            match e.forces {
                Some(f) => limb_force[i] = limb_force[i].max(f[i].abs()),
                None => forceless = true,
            }
        }
    }
    let worst_case = limits.wrench_box.as_ref().map(|b| {
        let mut w = WorstCaseMargins {
            wrench_box: b.clone(),
            forces_n: [0.0; 4],
            t: [times[0]; 4],
            attaining_offsets: [[0.0; 6]; 4],
        };
        for (k, e) in evals.iter().enumerate() {
            if let Some(c) = &e.worst_case {
                for i in 0..4 {
                    if c.forces_n[i] > w.forces_n[i] {
                        w.forces_n[i] = c.forces_n[i];
                        w.t[i] = times[k];
                        w.attaining_offsets[i] = c.attaining_offsets[i];
                    }
                }
            }
        }
        w
    });
    let judged_force = worst_case.as_ref().map_or(limb_force, |w| w.forces_n);
    let min_ots = evals
        .iter()
        .map(|e| e.ots.min_deg)
        .fold(f64::INFINITY, f64::min);
    let min_det = evals
        .iter()
        .map(|e| e.det.abs())
        .fold(f64::INFINITY, f64::min);
    MarginsAchieved {
        stroke_mm,
        stroke_t,
        max_joint_angle_deg: max_angle,
        joint_angle_margin_deg: std::array::from_fn(|i| {
            limits.max_joint_angle_deg[i] - max_angle[i]
        }),
        min_ots_deg: min_ots,
        min_abs_det: min_det,
        max_abs_force_n: limb_force.iter().copied().fold(0.0, f64::max),
        limb_max_abs_force_n: limb_force,
        // A sample without forces (exactly singular: they are unbounded there) leaves no
        // headroom to speak of.
        force_headroom_n: capacity
            .filter(|_| !forceless)
            .map(|c| std::array::from_fn(|i| c[i] - judged_force[i])),
        worst_case,
        lab_near_singular: {
            let (ots, det) = limits.lab_criterion.flags(min_ots, min_det);
            LabFlags {
                ots,
                det,
                criterion: limits.lab_criterion,
            }
        },
    }
}

/// The verdict and everything behind it.
#[derive(Debug, Clone, Serialize, Deserialize, PartialEq, schemars::JsonSchema)]
pub struct CheckReport {
    /// Trajectory name.
    pub trajectory: String,
    /// The layout's name.
    pub geometry_label: String,
    /// The layout's 11 numbers (m, rad).
    pub geometry: Geometry,
    /// Exercise duration (s).
    pub duration_s: f64,
    /// Number of samples checked.
    pub samples: usize,
    /// True when none of the difficulties occurs.
    pub feasible: bool,
    /// The profile checked against.
    pub profile: crate::feasibility::Profile,
    /// The patient's force along the exercise, when it carries a force file (it replaces `load`).
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub force_file: Option<crate::trajectory::ForceFileInfo>,
    /// The external load the forces were computed under; absent when a force file replaces it
    /// (`force_file` then says which).
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub load: Option<ExternalLoad>,
    /// The limits checked against (the profile's, with the margins required).
    pub limits: Limits,
    /// The force model (and payload, friction) the forces come from.
    #[serde(default)]
    pub statics: StaticsOptions,
    /// The margins kept (always reported, whatever the verdict).
    pub margins: MarginsAchieved,
    /// The difficulties found: `singularity`, `stroke`, `joint_angle`, `near_singular`,
    /// `force`.
    pub difficulties: Vec<Difficulty>,
    /// Every constraint violated somewhere.
    pub violated: Vec<Constraint>,
    /// Sign changes of det Φx.
    pub crossings: Vec<Crossing>,
    /// Smallest |det Φx| over the samples (0 at a sampled singular pose).
    pub min_abs_det: f64,
    /// Time of the smallest |det Φx| (s).
    pub t_min_abs_det: f64,
    /// Smallest and largest det Φx.
    pub det_range: [f64; 2],
    /// Smallest OTS angle over the samples (deg).
    pub min_ots_deg: f64,
    /// Time of the smallest OTS angle (s).
    pub t_min_ots: f64,
    /// Limb pair at the smallest OTS angle.
    pub ots_pair: [usize; 2],
    /// The lab's near-singular stretches (the robot's criterion: |det Φx| < 0.015 or OTS < 2°
    /// on the 3UPS-RPU).
    pub near_singular: Vec<NearSingularStretch>,
    /// Stroke violations, per limb and side.
    pub stroke_violations: Vec<StrokeViolation>,
    /// Joint-angle violations, per limb.
    pub angle_violations: Vec<AngleViolation>,
    /// Near-singular floors and force caps violated (profile `lab`, or required margins).
    pub limit_violations: Vec<LimitViolation>,
    /// Largest |actuator force| per limb (N).
    #[serde(rename = "max_abs_force_N")]
    pub max_abs_force_n: [f64; 4],
    /// Time of the largest |force| per limb (s).
    pub t_max_abs_force: [f64; 4],
    /// Largest |actuator power| per limb (W).
    #[serde(rename = "max_abs_power_W")]
    pub max_abs_power_w: [f64; 4],
    /// Samples at exactly singular poses, where forces are undefined.
    pub samples_without_forces: usize,
    /// The builds within a tolerance, when asked for (see [`check_builds`]).
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub tolerance: Option<ToleranceReport>,
    /// How much of the forces the bodies' inertia asks along the exercise, under either force
    /// model (absent when no sample has defined forces).
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub inertia: Option<InertiaSummary>,
}

/// The inertial share of the forces along an exercise: per limb, the largest |inertial force|
/// over the samples against the largest |force| the check reports (under its own force model:
/// the quasi-static force under quasi-static, the full-dynamics force under full dynamics). Below
/// [`crate::dynamics::INERTIA_WARNING_SHARE`] the quasi-static model is valid for the exercise.
#[derive(Debug, Clone, Serialize, Deserialize, PartialEq, schemars::JsonSchema)]
pub struct InertiaSummary {
    /// The force model the check's forces come from.
    pub dynamics: crate::dynamics::Dynamics,
    /// Per limb, max |inertial force| / max |force| over the samples, the force being the one
    /// the check reports under `dynamics` (0 where a limb carries no force).
    pub share: [f64; 4],
    /// The largest of them.
    pub largest_share: f64,
    /// Its limb (1-4).
    pub limb: usize,
    /// Per limb, the largest |inertial force| (N).
    #[serde(rename = "max_abs_inertial_force_N")]
    pub max_abs_inertial_force_n: [f64; 4],
    /// Time of each (s).
    pub t_max_abs_inertial_force: [f64; 4],
    /// The share above which the quasi-static model is not valid.
    pub threshold: f64,
    /// `largest_share` ≤ `threshold`: leaving inertia out is safe for this exercise.
    pub quasi_static_valid: bool,
    /// The bodies taken as point masses (no inertia tensor in the robot file).
    #[serde(default, skip_serializing_if = "Vec::is_empty")]
    pub point_masses: Vec<String>,
}

impl InertiaSummary {
    /// The summary of the evaluations at `times` (`None` when no forces are defined).
    pub fn of(
        times: &[f64],
        evals: &[PoseEvaluation],
        dynamics: crate::dynamics::Dynamics,
    ) -> Option<InertiaSummary> {
        // `dynamics` only labels the summary: the check's forces `f` are under it already.
        let mut max_force = [0.0f64; 4];
        let mut max_inertial = [0.0f64; 4];
        let mut t_max = [0.0; 4];
        let mut any = false;
        for (t, e) in times.iter().zip(evals) {
            let (Some(f), Some(fi)) = (e.forces, e.inertial_forces) else {
                continue;
            };
            any = true;
            for i in 0..4 {
                // The share of the force printed beside it: the check's own.
                max_force[i] = max_force[i].max(f[i].abs());
                if fi[i].abs() > max_inertial[i] {
                    max_inertial[i] = fi[i].abs();
                    t_max[i] = *t;
                }
            }
        }
        if !any {
            return None;
        }
        let share: [f64; 4] = std::array::from_fn(|i| {
            if max_force[i] > 0.0 {
                max_inertial[i] / max_force[i]
            } else {
                0.0
            }
        });
        let limb = (0..4).fold(0, |b, i| if share[i] > share[b] { i } else { b });
        let threshold = crate::dynamics::INERTIA_WARNING_SHARE;
        Some(InertiaSummary {
            dynamics,
            share,
            largest_share: share[limb],
            limb: limb + 1,
            max_abs_inertial_force_n: max_inertial,
            t_max_abs_inertial_force: t_max,
            threshold,
            quasi_static_valid: share[limb] <= threshold,
            point_masses: Vec::new(),
        })
    }
}

/// Evaluate every sample; `on_progress(done)` is called every 1024 samples.
pub fn evaluate_samples(
    model: &Model,
    samples: &Samples,
    opts: &CheckOptions,
    on_progress: &dyn Fn(usize),
) -> Result<Vec<PoseEvaluation>> {
    samples
        .times
        .iter()
        .zip(&samples.states)
        .enumerate()
        .map(|(k, (t, s))| {
            if k % 1024 == 1023 {
                on_progress(k + 1);
            }
            model
                .evaluate_state_over(
                    s,
                    &opts.load,
                    &opts.statics,
                    opts.limits.wrench_box.as_ref(),
                )
                .map_err(|e| e.context(format!("t = {t} s")))
        })
        .collect::<Result<Vec<_>>>()
        .inspect(|e| {
            // The progress ends at its total.
            if e.len() % 1024 != 0 {
                on_progress(e.len())
            }
        })
}

fn det_at(model: &Model, traj: &Trajectory, t: f64) -> Result<(f64, Pose)> {
    let pose = traj.state(t)?.pose;
    Ok((det4(&model.checked_kinematics(&pose)?.jacobian), pose))
}

/// Refine the zero of det Φx(t) bracketed by `[a, b]` (Illinois regula falsi, to 1e-9 s).
fn refine_crossing(
    model: &Model,
    traj: &Trajectory,
    (mut a, mut fa): (f64, f64),
    (mut b, mut fb): (f64, f64),
) -> Result<f64> {
    let mut side = 0;
    for _ in 0..200 {
        if (b - a).abs() < 1e-9 {
            break;
        }
        let c = if fa != fb {
            b - fb * (b - a) / (fb - fa)
        } else {
            0.5 * (a + b)
        };
        let c = if c > a.min(b) && c < a.max(b) {
            c
        } else {
            0.5 * (a + b)
        };
        let (fc, _) = det_at(model, traj, c)?;
        if fc == 0.0 {
            return Ok(c);
        }
        if fc.signum() == fb.signum() {
            b = c;
            fb = fc;
            if side == -1 {
                fa *= 0.5;
            }
            side = -1;
        } else {
            a = c;
            fa = fc;
            if side == 1 {
                fb *= 0.5;
            }
            side = 1;
        }
    }
    Ok(0.5 * (a + b))
}

/// Check `samples` of `traj` (which must be the samples' source, used to refine crossings).
pub fn check(
    model: &Model,
    traj: &Trajectory,
    samples: &Samples,
    opts: &CheckOptions,
) -> Result<(CheckReport, Vec<PoseEvaluation>)> {
    check_with_progress(model, traj, samples, opts, &|_| {})
}

/// [`check`], reporting the number of samples evaluated so far.
pub fn check_with_progress(
    model: &Model,
    traj: &Trajectory,
    samples: &Samples,
    opts: &CheckOptions,
    on_progress: &dyn Fn(usize),
) -> Result<(CheckReport, Vec<PoseEvaluation>)> {
    if samples.is_empty() {
        return Err(Error::input(format!(
            "{}: no samples to check",
            traj.name()
        )));
    }
    let evals = evaluate_samples(model, samples, opts, on_progress)?;
    let report = summarize(model, traj, samples, &evals, opts)?;
    Ok((report, evals))
}

/// The constraint values of every sample, `g ≥ 0` feasible (see [`crate::feasibility`]): one row
/// per sample, one column per constraint of `limits.constraints()`, with the det of largest
/// magnitude over the samples as det_ref.
pub(crate) fn constraint_values(evals: &[PoseEvaluation], limits: &Limits) -> Vec<Vec<f64>> {
    let constraints = limits.constraints();
    let points: Vec<_> = evals.iter().map(|e| e.point_values()).collect();
    let mut out = vec![Vec::with_capacity(constraints.len()); evals.len()];
    values_of(limits, &constraints, &points, |k, _, g| out[k].push(g));
    out
}

/// The stretches of consecutive sample indices in `at` (sorted), as `[first, last]` times.
fn intervals(times: &[f64], at: &[usize]) -> Vec<[f64; 2]> {
    let mut out: Vec<[f64; 2]> = Vec::new();
    let mut prev: Option<usize> = None;
    for &k in at {
        match (prev, out.last_mut()) {
            (Some(p), Some(last)) if k == p + 1 => last[1] = times[k],
            _ => out.push([times[k], times[k]]),
        }
        prev = Some(k);
    }
    out
}

/// Build the report from evaluated samples (one per sample, at least one), evaluated under
/// `opts`.
pub fn summarize(
    model: &Model,
    traj: &Trajectory,
    samples: &Samples,
    evals: &[PoseEvaluation],
    opts: &CheckOptions,
) -> Result<CheckReport> {
    let limits = &opts.limits;
    if evals.is_empty() || evals.len() != samples.len() {
        return Err(Error::input(format!(
            "{}: {} evaluations for {} samples (at least one needed)",
            traj.name(),
            evals.len(),
            samples.len()
        )));
    }
    let times = &samples.times;
    // Crossings: sign changes between consecutive nonzero dets; exact zeros in between are the
    // crossing itself.
    let mut crossings = Vec::new();
    let mut last_nonzero: Option<usize> = None;
    for (k, e) in evals.iter().enumerate() {
        if e.det == 0.0 {
            continue;
        }
        if let Some(j) = last_nonzero {
            let dj = evals[j].det;
            if dj.signum() != e.det.signum() {
                let t = if k == j + 1 {
                    refine_crossing(model, traj, (times[j], dj), (times[k], e.det))?
                } else {
                    0.5 * (times[j + 1] + times[k - 1])
                };
                let (_, pose) = det_at(model, traj, t)?;
                let ots = crate::singularity::ots_index(&model.checked_kinematics(&pose)?.jacobian);
                crossings.push(Crossing {
                    t,
                    pose: pose.into(),
                    ots_pair: ots.pair,
                });
            }
        }
        last_nonzero = Some(k);
    }

    // The verdict: every constraint's value at every sample.
    let constraints = limits.constraints();
    let values = constraint_values(evals, limits);
    let violated_at =
        |c: usize| -> Vec<usize> { (0..evals.len()).filter(|&k| values[k][c] < 0.0).collect() };
    let mut violated = Vec::new();
    let mut difficulties: Vec<Difficulty> = Vec::new();
    let mut stroke_violations = Vec::new();
    let mut angle_violations = Vec::new();
    let mut limit_violations = Vec::new();
    for (ci, c) in constraints.iter().enumerate() {
        let at = violated_at(ci);
        let (Some(&first), Some(&last)) = (at.first(), at.last()) else {
            continue;
        };
        violated.push(*c);
        if !difficulties.contains(&c.difficulty()) {
            difficulties.push(c.difficulty());
        }
        match *c {
            Constraint::StrokeMin(l) | Constraint::StrokeMax(l) => {
                let i = l - 1;
                let (side, limit) = match c {
                    Constraint::StrokeMin(_) => (StrokeSide::BelowMin, limits.min_length(i)),
                    _ => (StrokeSide::AboveMax, limits.max_length(i)),
                };
                let excess = |k: usize| (evals[k].lengths[i] - limit).abs();
                let worst = at
                    .iter()
                    .copied()
                    .max_by(|&a, &b| excess(a).total_cmp(&excess(b)))
                    .unwrap_or(first);
                stroke_violations.push(StrokeViolation {
                    limb: l,
                    side,
                    first_t: times[first],
                    last_t: times[last],
                    worst_excess_mm: excess(worst) * 1000.0,
                    worst_t: times[worst],
                    limit_m: limit,
                    samples: at.len(),
                    intervals: intervals(times, &at),
                });
            }
            Constraint::JointAngle(l) => {
                let i = l - 1;
                let angle = |k: usize| evals[k].joint_angles_deg[i];
                let worst = at
                    .iter()
                    .copied()
                    .max_by(|&a, &b| angle(a).total_cmp(&angle(b)))
                    .unwrap_or(first);
                angle_violations.push(AngleViolation {
                    limb: l,
                    first_t: times[first],
                    last_t: times[last],
                    worst_angle_deg: angle(worst),
                    worst_t: times[worst],
                    limit_deg: limits.max_joint_angle(i),
                    samples: at.len(),
                    intervals: intervals(times, &at),
                });
            }
            Constraint::NearSingularDet | Constraint::Ots | Constraint::Force(_) => {
                let (quantity, limit, lower_is_worse): (&dyn Fn(usize) -> f64, f64, bool) = match c
                {
                    Constraint::NearSingularDet => {
                        (&|k| evals[k].det.abs(), limits.abs_det_floor(), true)
                    }
                    Constraint::Ots => (&|k| evals[k].ots.min_deg, limits.ots_floor_deg(), true),
                    _ => {
                        let i = c.limb().unwrap_or(1) - 1;
                        (
                            // Over a wrench box the limit is judged on the worst case.
                            &move |k: usize| match (&evals[k].worst_case, evals[k].forces) {
                                (Some(w), _) => w.forces_n[i],
                                (None, f) => f.map_or(f64::INFINITY, |f| f[i].abs()),
                            },
                            limits.force_cap(i).unwrap_or(f64::INFINITY),
                            false,
                        )
                    }
                };
                let worst = at
                    .iter()
                    .copied()
                    .min_by(|&a, &b| {
                        let o = quantity(a).total_cmp(&quantity(b));
                        if lower_is_worse {
                            o
                        } else {
                            o.reverse()
                        }
                    })
                    .unwrap_or(first);
                limit_violations.push(LimitViolation {
                    constraint: *c,
                    first_t: times[first],
                    last_t: times[last],
                    worst_t: times[worst],
                    worst: quantity(worst),
                    limit,
                    samples: at.len(),
                    intervals: intervals(times, &at),
                });
            }
            Constraint::Singularity => {}
        }
    }
    difficulties.sort();

    let argmin = |f: &dyn Fn(&PoseEvaluation) -> f64| -> usize {
        (0..evals.len())
            .min_by(|&a, &b| f(&evals[a]).total_cmp(&f(&evals[b])))
            .unwrap_or(0)
    };
    let k_det = argmin(&|e| e.det.abs());
    let k_ots = argmin(&|e| e.ots.min_deg);
    let det_min = evals.iter().map(|e| e.det).fold(f64::INFINITY, f64::min);
    let det_max = evals
        .iter()
        .map(|e| e.det)
        .fold(f64::NEG_INFINITY, f64::max);

    // Near-singular stretches; gaps shorter than NEAR_SINGULAR_MERGE_GAP_S join neighbours so a
    // pose hovering at the threshold reads as one stretch.
    let mut near_singular: Vec<NearSingularStretch> = Vec::new();
    for (k, e) in evals.iter().enumerate() {
        if !e.near_singular_by(&limits.lab_criterion) {
            continue;
        }
        let joins = near_singular
            .last()
            .is_some_and(|s| times[k] - s.t_end <= NEAR_SINGULAR_MERGE_GAP_S);
        if !joins {
            near_singular.push(NearSingularStretch {
                t_start: times[k],
                t_end: times[k],
                min_ots_deg: e.ots.min_deg,
                ots_pair: e.ots.pair,
                min_abs_det: e.det.abs(),
            });
        }
        let Some(s) = near_singular.last_mut() else {
            continue;
        };
        s.t_end = times[k];
        if e.ots.min_deg < s.min_ots_deg {
            s.min_ots_deg = e.ots.min_deg;
            s.ots_pair = e.ots.pair;
        }
        s.min_abs_det = s.min_abs_det.min(e.det.abs());
    }

    // Forces and power.
    let mut max_abs_force_n = [0.0; 4];
    let mut t_max_abs_force = [times[0]; 4];
    let mut max_abs_power_w = [0.0; 4];
    let mut samples_without_forces = 0;
    for (k, e) in evals.iter().enumerate() {
        match (e.forces, e.powers) {
            (Some(f), Some(p)) => {
                for i in 0..4 {
                    if f[i].abs() > max_abs_force_n[i] {
                        max_abs_force_n[i] = f[i].abs();
                        t_max_abs_force[i] = times[k];
                    }
                    max_abs_power_w[i] = f64::max(max_abs_power_w[i], p[i].abs());
                }
            }
            _ => samples_without_forces += 1,
        }
    }

    Ok(CheckReport {
        trajectory: traj.name().to_string(),
        geometry_label: model.label().to_string(),
        geometry: *model.geometry(),
        profile: limits.profile,
        load: traj.force().is_none().then_some(opts.load),
        statics: opts.statics,
        force_file: traj.force().map(|f| f.info()),
        limits: limits.clone(),
        margins: margins_achieved(
            times,
            evals,
            limits,
            model.robot().actuators.as_ref().map(|a| a.capacity_n),
        ),
        duration_s: traj.duration(),
        samples: evals.len(),
        feasible: difficulties.is_empty(),
        difficulties,
        violated,
        crossings,
        min_abs_det: evals[k_det].det.abs(),
        t_min_abs_det: times[k_det],
        det_range: [det_min, det_max],
        min_ots_deg: evals[k_ots].ots.min_deg,
        t_min_ots: times[k_ots],
        ots_pair: evals[k_ots].ots.pair,
        near_singular,
        stroke_violations,
        angle_violations,
        limit_violations,
        max_abs_force_n,
        t_max_abs_force,
        max_abs_power_w,
        samples_without_forces,
        tolerance: None,
        inertia: InertiaSummary::of(times, evals, opts.statics.dynamics).map(|mut i| {
            i.point_masses =
                crate::dynamics::point_mass_bodies(model.robot(), opts.statics.payload)
                    .into_iter()
                    .map(String::from)
                    .collect();
            i
        }),
    })
}

impl CheckReport {
    /// The load the forces were computed under, for a person (and the force model when it is
    /// full dynamics).
    pub fn load_text(&self) -> String {
        let load = match (&self.force_file, &self.load) {
            (Some(f), _) => f.describe(),
            (None, Some(l)) => l.describe(),
            (None, None) => "no load stated".to_string(),
        };
        match self.statics.dynamics {
            crate::dynamics::Dynamics::QuasiStatic => load,
            crate::dynamics::Dynamics::Full => format!("{load}, full inverse dynamics"),
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::trajectory::{builtin, dense};

    #[test]
    fn cf0_on_tr1_crosses_at_xm_zero_and_the_report_round_trips() {
        let m = Model::preset("cf0").unwrap();
        let traj = builtin("tr1").unwrap();
        let samples = dense(&traj, 0.01).unwrap();
        let (r, evals) = check(&m, &traj, &samples, &CheckOptions::of(&m)).unwrap();
        assert_eq!(evals.len(), samples.len());
        assert!(!r.feasible);
        assert_eq!(r.difficulties, vec![Difficulty::Singularity]);
        assert_eq!(r.violated, vec![Constraint::Singularity]);
        assert_eq!(r.crossings.len(), 1);
        // xm = −0.048 + 0.02·t is 0 at t = 2.4 s.
        assert!((r.crossings[0].t - 2.4).abs() < 1e-6, "{:?}", r.crossings);
        assert!(r.crossings[0].pose[0].abs() < 1e-8);
        assert_eq!(r.geometry_label, "cf0");
        let json = serde_json::to_string(&r).unwrap();
        assert!(json.contains("\"difficulties\":[\"singularity\"]"));
        let back: CheckReport = serde_json::from_str(&json).unwrap();
        assert_eq!(back, r);
        // The constraint values the verdict comes from: only singularity is ever negative.
        let g = constraint_values(&evals, &CheckOptions::of(&m).limits);
        assert!(g.iter().any(|row| row[0] < 0.0));
        assert!(g.iter().all(|row| row[1..].iter().all(|v| *v >= 0.0)));
    }

    #[test]
    fn violations_list_their_stretches() {
        let t = [0.0, 0.1, 0.2, 0.3, 0.4, 0.5];
        assert_eq!(intervals(&t, &[0, 1, 2, 4]), vec![[0.0, 0.2], [0.4, 0.4]]);
        assert_eq!(intervals(&t, &[]), Vec::<[f64; 2]>::new());
    }

    #[test]
    fn summarize_needs_one_evaluation_per_sample() {
        let m = Model::preset("cf1").unwrap();
        let traj = builtin("tr1").unwrap();
        let samples = dense(&traj, 1.0).unwrap();
        let e = summarize(&m, &traj, &samples, &[], &CheckOptions::of(&m)).unwrap_err();
        assert!(e.to_string().contains("0 evaluations"), "{e}");
        let e = check(&m, &traj, &Samples::default(), &CheckOptions::of(&m)).unwrap_err();
        assert!(e.to_string().contains("no samples"), "{e}");
    }

    #[test]
    fn joint_limits_of_the_profile_decide_the_verdict() {
        // Tr8 on CF0 bends a limb past 45°: with the limit raised to 60° that difficulty goes.
        let m = Model::preset("cf0").unwrap();
        let traj = builtin("tr8").unwrap();
        let samples = dense(&traj, 0.05).unwrap();
        let mut opts = CheckOptions::of(&m);
        let (r, _) = check(&m, &traj, &samples, &opts).unwrap();
        assert!(r.difficulties.contains(&Difficulty::JointAngle));
        let worst = r
            .angle_violations
            .iter()
            .map(|v| v.worst_angle_deg)
            .fold(0.0, f64::max);
        opts.limits.max_joint_angle_deg = [worst + 1.0; 4];
        let (r, _) = check(&m, &traj, &samples, &opts).unwrap();
        assert!(!r.difficulties.contains(&Difficulty::JointAngle));
        assert!(r.angle_violations.is_empty());
    }
}
