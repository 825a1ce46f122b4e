//! Proof instead of samples: interval-certified feasibility of a layout over every instant of
//! an exercise and, with a tolerance, over every build in the tolerance box at once.
//!
//! The constraints are the one definition of [`crate::feasibility`], evaluated over boxes of
//! (t, the 11 numbers of the layout) in interval arithmetic ([`crate::interval`]): each box
//! gets the natural enclosure and the mean-value form `g(c) + ∇g(B)·(B − c)` (interval
//! derivatives through the same model code), intersected. A constraint whose enclosure lies at
//! or above 0 is proven on the box; one whose enclosure lies below 0, or whose value at the
//! box's centre is provably negative, is genuinely violated there; anything else is bisected
//! (along the variable of largest derivative × width) down to a resolution, within a box
//! budget. What is neither proven nor violated at the end is **undecided**, never certified.
//!
//! Conventions that differ from the dense check by construction:
//! - det_ref of the singularity constraint (20) is the nominal layout's det of largest
//!   magnitude over the samples every [`DET_REF_DT_S`] (the check's default grid), the same
//!   number for every build;
//! - the OTS floor is proven for each of the six limb pairs, as
//!   `|ω_i × ω_j|·cos a_min − |ω_i·ω_j|·sin a_min ≥ 0`, with no pair skipped;
//! - the pose between two rows of a recorded exercise is the linear interpolation of the rows
//!   (what [`Trajectory::state_at`] evaluates), analytic exercises their closed form.

mod crossings;
mod search;

pub use crossings::DetCrossing;
pub use search::Progress;

use crate::check::{check, CheckOptions, MarginsAchieved};
use crate::error::{Error, Result};
use crate::feasibility::{reference_index, Constraint, Tolerance};
use crate::model::Model;
use crate::robot::Geometry;
use crate::statics::ExternalLoad;
use crate::trajectory::{dense, Trajectory};
use serde::{Deserialize, Serialize};
use std::fmt::Write as _;

/// Sample step (s) of the grid det_ref is taken from: the dense check's default.
pub const DET_REF_DT_S: f64 = 0.01;

/// Boxes a certification may evaluate by default.
pub const DEFAULT_MAX_BOXES: usize = 2_000_000;

/// Most boxes a certification may be asked to evaluate.
pub const MAX_BOXES: usize = 100_000_000;

/// Boxes a certification of one layout evaluates per second on the build machine (2 cores;
/// the lab recording TRR8 on CF1: 8,792 boxes in 0.25 s).
pub const BOXES_PER_S: f64 = 30_000.0;

/// The same over every build within a tolerance, whose boxes carry the 11 numbers' widths
/// (Tr1's 2.6 s under the lab profile within ±2 mm / ±1°: 354,440 boxes in 53 s).
pub const BUILD_BOXES_PER_S: f64 = 6_000.0;

/// The longest a certification with a budget of `max_boxes` can run (s, on the build
/// machine), over every build within a tolerance when `builds`: the work a budget allows,
/// said before it runs. A layout far from its limits needs a small part of it.
pub fn budget_seconds(max_boxes: usize, builds: bool) -> f64 {
    max_boxes as f64
        / if builds {
            BUILD_BOXES_PER_S
        } else {
            BOXES_PER_S
        }
}

/// Options of a certification.
#[derive(Debug, Clone, PartialEq)]
pub struct CertifyOptions {
    /// Load, statics and the limits (with their margins) to prove.
    pub check: CheckOptions,
    /// Build tolerance: prove for every build in the box at once.
    pub tolerance: Option<Tolerance>,
    /// Box budget; when it runs out, what is left is undecided.
    pub max_boxes: usize,
    /// Boxes narrower than this in time (s) are not bisected further in time.
    pub time_resolution_s: f64,
    /// A box of this width in time (s) or less where a violating point is known is a failure
    /// leaf: failure intervals are delimited to about this.
    pub failure_resolution_s: f64,
    /// With a tolerance, a layout number's range is not bisected below its full width divided
    /// by this.
    pub build_resolution: f64,
}

impl CertifyOptions {
    /// The check's options, no tolerance, [`DEFAULT_MAX_BOXES`], 1e-5 s in time (1e-3 s for
    /// delimiting failures) and 1/8 of the tolerance box.
    pub fn new(check: CheckOptions) -> CertifyOptions {
        CertifyOptions {
            check,
            tolerance: None,
            max_boxes: DEFAULT_MAX_BOXES,
            time_resolution_s: 1e-5,
            failure_resolution_s: 1e-3,
            build_resolution: 8.0,
        }
    }

    fn validate(&self) -> Result<()> {
        if self.max_boxes == 0 || self.max_boxes > MAX_BOXES {
            return Err(crate::error::RequestError::new(
                "boxes",
                self.max_boxes,
                format!("the budget must be between 1 and {MAX_BOXES}"),
            )
            .into());
        }
        for (v, name) in [
            (self.time_resolution_s, "time resolution"),
            (self.failure_resolution_s, "failure resolution"),
        ] {
            if !(v.is_finite() && v > 0.0) {
                return Err(Error::input(format!(
                    "{name} must be a positive number of s, got {v}"
                )));
            }
        }
        if !(self.build_resolution.is_finite() && self.build_resolution >= 1.0) {
            return Err(Error::input(format!(
                "build resolution must be at least 1, got {}",
                self.build_resolution
            )));
        }
        Ok(())
    }
}

/// What went wrong in a failure's interval.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Hash, Serialize, Deserialize, schemars::JsonSchema)]
#[serde(rename_all = "snake_case")]
pub enum FailureKind {
    /// det Φx loses its sign or comes within the margin (the paper's (20), or the near-singular
    /// |det Φx| floor).
    Singularity,
    /// An actuator leaves its stroke (with margin).
    Stroke,
    /// A joint angle over its limit.
    JointAngle,
    /// The OTS angle below its floor.
    Ots,
    /// An actuator force over its cap.
    Force,
    /// Neither proven nor violated within the resolution and the box budget.
    Undecided,
}

impl FailureKind {
    /// The kind of a genuine violation of `c`.
    pub fn of(c: &Constraint) -> FailureKind {
        match c {
            Constraint::Singularity | Constraint::NearSingularDet => FailureKind::Singularity,
            Constraint::StrokeMin(_) | Constraint::StrokeMax(_) => FailureKind::Stroke,
            Constraint::JointAngle(_) => FailureKind::JointAngle,
            Constraint::Ots => FailureKind::Ots,
            Constraint::Force(_) => FailureKind::Force,
        }
    }

    /// The name used in JSON and text.
    pub fn as_str(&self) -> &'static str {
        match self {
            FailureKind::Singularity => "singularity",
            FailureKind::Stroke => "stroke",
            FailureKind::JointAngle => "joint_angle",
            FailureKind::Ots => "ots",
            FailureKind::Force => "force",
            FailureKind::Undecided => "undecided",
        }
    }
}

/// A point where a constraint is provably violated.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize, schemars::JsonSchema)]
pub struct Witness {
    /// When (s).
    pub t: f64,
    /// The build's deviation from the nominal layout, each of the 11 numbers (m, rad); zeros
    /// without a tolerance.
    pub deviation: [f64; 11],
    /// An upper bound of the constraint's value there (normalized as in
    /// [`Constraint::value`]; the OTS pair form for the OTS floor), negative.
    pub value_at_most: f64,
}

/// A time interval where a constraint is not proven.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize, schemars::JsonSchema)]
pub struct Failure {
    /// From and to (s).
    pub t: [f64; 2],
    /// Genuine violation (its kind), or undecided.
    pub kind: FailureKind,
    /// The limb (1-4), when the constraint is about one.
    #[serde(skip_serializing_if = "Option::is_none")]
    pub limb: Option<usize>,
    /// The constraint.
    pub constraint: Constraint,
    /// A point of the interval where it is provably violated (none when undecided).
    #[serde(skip_serializing_if = "Option::is_none")]
    pub witness: Option<Witness>,
}

impl Failure {
    /// One line for a person.
    pub fn describe(&self) -> String {
        let what = match self.kind {
            FailureKind::Undecided => format!("undecided: {}", self.constraint.describe()),
            _ => format!("{}: {}", self.kind.as_str(), self.constraint.describe()),
        };
        let mut s = format!("{what} from {:.6} to {:.6} s", self.t[0], self.t[1]);
        if let Some(w) = &self.witness {
            let _ = write!(
                s,
                " (violated at t = {:.6} s, value ≤ {:.3e}",
                w.t, w.value_at_most
            );
            if w.deviation.iter().any(|d| *d != 0.0) {
                s.push_str(", on a build within the tolerance");
            }
            s.push(')');
        }
        s
    }
}

/// The answer of a certification (`pkm certify --json`).
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize, schemars::JsonSchema)]
pub struct Certificate {
    /// True when every constraint is proven over every instant (and build).
    pub certified: bool,
    /// Where it is not, merged per constraint into time intervals; a loss of det Φx's sign is
    /// reported at each crossing, as an interval that holds the zero.
    pub failures: Vec<Failure>,
    /// The sign of det Φx at the start of the exercise (−1 or 1; 0 exactly singular).
    #[serde(default)]
    pub starting_sign: i8,
    /// The sampled crossings of det Φx = 0, each narrowed to the failure resolution between
    /// proven opposite signs.
    #[serde(default)]
    pub det_crossings: Vec<DetCrossing>,
    /// Where det Φx crosses zero: the whole stretches (s) where the singularity constraint (20)
    /// fails — det Φx of the sign opposite det_ref's, or within the margin of zero — of which
    /// `failures` keeps the crossings. Every violating instant of (20) lies in one of them.
    #[serde(default, skip_serializing_if = "Vec::is_empty")]
    pub singularity_stretches: Vec<[f64; 2]>,
    /// Boxes evaluated.
    pub boxes: usize,
    /// Wall time (s).
    pub seconds: f64,
    /// The exercise.
    pub trajectory: String,
    /// The nominal layout.
    pub geometry: Geometry,
    /// The profile whose limits were proven.
    pub profile: String,
    /// The constraints proven (the limits' list).
    pub constraints: Vec<Constraint>,
    /// det_ref of the singularity constraint (see the module docs).
    pub det_ref: f64,
    /// The tolerance box proven, if any.
    #[serde(skip_serializing_if = "Option::is_none")]
    pub tolerance: Option<Tolerance>,
    /// True when the box budget ran out (what was left is undecided).
    pub budget_exhausted: bool,
    /// The external load on the platform (it enters the force caps); absent when a force file
    /// replaces it (`force_file` then says which).
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub load: Option<ExternalLoad>,
    /// The patient's force along the exercise, when it carries a force file.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub force_file: Option<crate::trajectory::ForceFileInfo>,
    /// The margins the nominal layout keeps on the samples every [`DET_REF_DT_S`] (what is
    /// proven is the limits; these say how far from them the layout runs).
    pub sampled_margins: MarginsAchieved,
    /// The force model the force limits were proven under (and payload, friction).
    #[serde(default)]
    pub statics: crate::statics::StaticsOptions,
}

impl Certificate {
    /// True when some failure is a genuine violation (not only undecided).
    pub fn violated(&self) -> bool {
        self.failures
            .iter()
            .any(|f| f.kind != FailureKind::Undecided)
    }

    /// A short verdict: `certified`, `not certified` or `undecided`.
    pub fn verdict(&self) -> &'static str {
        if self.certified {
            "certified"
        } else if self.violated() {
            "not certified"
        } else {
            "undecided"
        }
    }

    /// One line for a person: the verdict, what it covers, and the first failure.
    pub fn summary(&self) -> String {
        let over = match &self.tolerance {
            Some(t) => format!("every instant and build within ±{} mm / ±{}°", t.mm, t.deg),
            None => "every instant".to_string(),
        };
        let mut s = format!(
            "{} over {over} ({} boxes, {:.2} s)",
            self.verdict(),
            self.boxes,
            self.seconds
        );
        if let Some(f) = self.failures.first() {
            let _ = write!(s, ": {}", f.describe());
            if self.failures.len() > 1 {
                let _ = write!(s, " (+{} more)", self.failures.len() - 1);
            }
        }
        s
    }
}

/// The dense check every [`DET_REF_DT_S`] of the nominal layout: det_ref of the singularity
/// constraint (the det of largest magnitude, sign kept, the check's own) and the margins kept
/// on those samples.
fn sampled(model: &Model, traj: &Trajectory, opts: &CertifyOptions) -> Result<Sampled> {
    let samples = dense(traj, DET_REF_DT_S)?;
    let (report, evals) = check(model, traj, &samples, &opts.check)?;
    let dets: Vec<f64> = evals.iter().map(|e| e.det).collect();
    let det_ref = dets[reference_index(dets.iter().copied())];
    Ok(Sampled {
        det_ref,
        margins: report.margins,
        times: samples.times,
        dets,
    })
}

/// What the samples every [`DET_REF_DT_S`] give the certificate.
struct Sampled {
    det_ref: f64,
    margins: MarginsAchieved,
    times: Vec<f64>,
    dets: Vec<f64>,
}

/// Report the sign-loss failures at the crossings: each crossing becomes a failure interval that
/// holds the zero (its witness at the end with the wrong sign), and the whole stretches where
/// (20) fails are kept apart.
fn at_crossings(
    model: &Model,
    traj: &Trajectory,
    opts: &CertifyOptions,
    failures: Vec<Failure>,
    crossings: &[DetCrossing],
    det_ref: f64,
) -> Result<(Vec<Failure>, Vec<[f64; 2]>)> {
    if crossings.is_empty() {
        return Ok((failures, Vec::new()));
    }
    let mut out = Vec::with_capacity(failures.len());
    let mut stretches = Vec::new();
    let mut template = None;
    for f in failures {
        if f.constraint == Constraint::Singularity && f.kind == FailureKind::Singularity {
            stretches.push(f.t);
            template.get_or_insert(f);
        } else {
            out.push(f);
        }
    }
    if let Some(t) = template {
        for c in crossings {
            // The end of the bracket whose sign differs from det_ref's is where the constraint
            // fails: its witness, when interval arithmetic proves it there.
            let wrong_end = if (c.sign_after as f64) * det_ref < 0.0 {
                c.t[1]
            } else {
                c.t[0]
            };
            let bound =
                crossings::singularity_bound(model, traj, &opts.check.limits, wrong_end, det_ref)?;
            out.push(Failure {
                t: c.t,
                witness: (bound < 0.0).then_some(Witness {
                    t: wrong_end,
                    deviation: [0.0; 11],
                    value_at_most: bound,
                }),
                ..t.clone()
            });
        }
    }
    out.sort_by(|a, b| a.t[0].total_cmp(&b.t[0]));
    Ok((out, stretches))
}

/// Certify `model` on `traj` (see the module docs).
pub fn certify(model: &Model, traj: &Trajectory, opts: &CertifyOptions) -> Result<Certificate> {
    certify_with_progress(model, traj, opts, &|_| {})
}

/// [`certify`], calling `on_progress` as each piece of the exercise is proven.
pub fn certify_with_progress(
    model: &Model,
    traj: &Trajectory,
    opts: &CertifyOptions,
    on_progress: &(dyn Fn(Progress) + Sync),
) -> Result<Certificate> {
    opts.validate()?;
    let start = std::time::Instant::now();
    let s = sampled(model, traj, opts)?;
    let det_ref = s.det_ref;
    let outcome = search::run(model, traj, opts, det_ref, on_progress)?;
    let limits = &opts.check.limits;
    let det_crossings =
        crossings::locate(model, traj, &s.times, &s.dets, opts.failure_resolution_s)?;
    let certified = outcome.failures.is_empty();
    let (failures, singularity_stretches) =
        at_crossings(model, traj, opts, outcome.failures, &det_crossings, det_ref)?;
    Ok(Certificate {
        certified,
        failures,
        starting_sign: s.dets.first().map_or(0, |d| d.signum() as i8),
        det_crossings,
        singularity_stretches,
        boxes: outcome.boxes,
        seconds: start.elapsed().as_secs_f64(),
        trajectory: traj.name().to_string(),
        geometry: *model.geometry(),
        profile: limits.profile.as_str().to_string(),
        constraints: limits.constraints(),
        det_ref,
        tolerance: opts.tolerance,
        budget_exhausted: outcome.budget_exhausted,
        load: traj.force().is_none().then_some(opts.check.load),
        force_file: traj.force().map(|f| f.info()),
        sampled_margins: s.margins,
        statics: opts.check.statics,
    })
}
