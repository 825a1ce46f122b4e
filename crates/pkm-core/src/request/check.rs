//! `check`: can this layout run this exercise? The dense check, and with a tolerance its builds.

use super::question::{Question, RunContext};
use super::spec::{ExerciseSpec, LimitsSpec, LoadSpec, ModelSpec, SamplingSpec};
use crate::acceptance::{check_with_builds_reason, Acceptance, Reason};
use crate::check::{check_builds_with_progress, check_with_progress, CheckOptions, CheckReport};
use crate::error::{RequestError, Result};
use crate::feasibility::Profile;
use crate::model::Model;
use crate::statics::ExternalLoad;
use serde::{Deserialize, Serialize};

/// Builds checked within a tolerance by default (beyond the nominal one and the corners).
pub const DEFAULT_BUILDS: usize = 256;

/// The most builds a check may ask for.
pub const MAX_BUILDS: usize = 100_000;

/// A dense check of one exercise on one layout (`pkm check`).
#[derive(Debug, Clone, Default, PartialEq, Serialize, Deserialize, schemars::JsonSchema)]
#[serde(default, deny_unknown_fields)]
pub struct CheckRequest {
    /// Robot and layout.
    pub model: ModelSpec,
    /// The exercise.
    pub exercise: ExerciseSpec,
    /// The time grid (default every 10 ms over the whole exercise).
    pub sampling: SamplingSpec,
    /// The load (default the paper's F = (45, 0, −45) N) and the model switches.
    pub load: LoadSpec,
    /// The limits (default profile `paper`).
    pub limits: LimitsSpec,
    /// Builds within `limits.tolerance` (default 256, at most 100,000).
    #[serde(skip_serializing_if = "Option::is_none")]
    pub builds: Option<usize>,
    /// Return the per-sample values too, thinned to at most this many samples (2..=100,000):
    /// what an interactive page draws.
    #[serde(skip_serializing_if = "Option::is_none")]
    pub series: Option<usize>,
}

/// The most samples a check's series may return.
pub const MAX_SERIES: usize = 100_000;

/// A check's per-sample values (thinned to `series` samples, both ends kept): lengths, det Φx,
/// OTS, joint angles, forces and the platform's anchor points for drawing.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize, schemars::JsonSchema)]
pub struct CheckSeries {
    /// Times (s).
    pub t: Vec<f64>,
    /// Poses `[xm, zm, θ, ψ]` (m, rad).
    pub pose: Vec<[f64; 4]>,
    /// Actuator lengths q13 q23 q33 q42 (m).
    pub lengths_m: Vec<[f64; 4]>,
    /// det Φx.
    pub det: Vec<f64>,
    /// Smallest OTS angle (deg).
    pub ots_deg: Vec<f64>,
    /// Joint angles of the four limbs (deg).
    pub joint_angles_deg: Vec<[f64; 4]>,
    /// Actuator forces (N); null where det Φx = 0.
    #[serde(rename = "forces_N")]
    pub forces_n: Vec<Option<[f64; 4]>>,
    /// The platform anchor points P1..P4 in the fixed frame (m).
    pub platform_points: Vec<[[f64; 3]; 4]>,
    /// The base anchors A1..A4 in the fixed frame (m).
    pub base_anchors: [[f64; 3]; 4],
}

impl CheckSeries {
    /// The series of `evals` at `times`, every `stride`-th sample and the last.
    fn of(
        model: &Model,
        times: &[f64],
        evals: &[crate::evaluation::PoseEvaluation],
        max: usize,
    ) -> CheckSeries {
        let n = evals.len();
        let stride = n.div_ceil(max.max(2) - 1).max(1);
        let mut picks: Vec<usize> = (0..n).step_by(stride).collect();
        if picks.last() != Some(&(n - 1)) {
            picks.push(n - 1);
        }
        let v3 = |v: &nalgebra::Vector3<f64>| [v.x, v.y, v.z];
        CheckSeries {
            t: picks.iter().map(|&k| times[k]).collect(),
            pose: picks.iter().map(|&k| evals[k].pose.into()).collect(),
            lengths_m: picks.iter().map(|&k| evals[k].lengths.into()).collect(),
            det: picks.iter().map(|&k| evals[k].det).collect(),
            ots_deg: picks.iter().map(|&k| evals[k].ots.min_deg).collect(),
            joint_angles_deg: picks.iter().map(|&k| evals[k].joint_angles_deg).collect(),
            forces_n: picks
                .iter()
                .map(|&k| evals[k].forces.map(|f| f.into()))
                .collect(),
            platform_points: picks
                .iter()
                .map(|&k| {
                    model
                        .kinematics(&evals[k].pose)
                        .platform_points
                        .map(|p| v3(&p))
                })
                .collect(),
            base_anchors: model.base_anchors().map(|a| v3(&a)),
        }
    }
}

/// What a check answers, for a person: the acceptance gate's verdict, with the lab's
/// near-singular warning on a usable layout. Serialized as the words a page shows.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Serialize, Deserialize, schemars::JsonSchema)]
pub enum CheckVerdict {
    /// The gate passes (nominal and every build asked for), no near-singular stretch.
    #[serde(rename = "FEASIBLE")]
    Feasible,
    /// The gate passes, but the robot passes stretches the lab's criterion calls near
    /// singular (a warning: its controller's evader would act there).
    #[serde(rename = "NEAR SINGULAR")]
    NearSingular,
    /// The nominal layout fails the check.
    #[serde(rename = "INFEASIBLE")]
    Infeasible,
    /// The nominal layout passes, a build within the tolerance does not.
    #[serde(rename = "NOT USABLE")]
    NotUsable,
}

impl CheckVerdict {
    /// The verdict of a check's report (with its builds, when checked), from the gate.
    pub fn of(report: &CheckReport) -> CheckVerdict {
        use crate::acceptance::Verdict;
        match Acceptance::of_check(report).verdict() {
            Verdict::Infeasible => CheckVerdict::Infeasible,
            Verdict::NotRobust | Verdict::NotCertified => CheckVerdict::NotUsable,
            Verdict::Usable if !report.near_singular.is_empty() => CheckVerdict::NearSingular,
            Verdict::Usable => CheckVerdict::Feasible,
        }
    }
}

/// The answer: the check's report (`pkm check --json`), the gate's verdict and its reason.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize, schemars::JsonSchema)]
pub struct CheckAnswer {
    /// The dense check, with its builds.
    #[serde(flatten)]
    pub report: CheckReport,
    /// The verdict to show: the gate's, with the near-singular warning.
    pub verdict: CheckVerdict,
    /// The acceptance gate's verdict: nominal check and every build.
    pub usable: bool,
    /// Why not usable.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub reason: Option<Reason>,
    /// The per-sample values, when asked for.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub series: Option<CheckSeries>,
    /// The window checked, first and last sample (s), when the check was of a window of the
    /// exercise: the verdict is the window's, not the exercise's.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub window_s: Option<[f64; 2]>,
    /// Notes on reading the exercise, for the user.
    #[serde(skip)]
    pub notes: Vec<String>,
    /// The robot's name.
    #[serde(skip)]
    pub robot: String,
}

impl CheckAnswer {
    /// The tests behind the verdict.
    pub fn acceptance(&self) -> Acceptance {
        Acceptance::of_check(&self.report)
    }
}

/// The check options of a question: its load (the paper's unless given) and its limits.
pub(crate) fn check_options(
    model_spec: &ModelSpec,
    model: &Model,
    load: &LoadSpec,
    limits: &LimitsSpec,
    default_profile: Profile,
) -> Result<CheckOptions> {
    let mut limits = limits.limits(model_spec, model, default_profile)?;
    limits.wrench_box = load.wrench_box()?;
    Ok(CheckOptions {
        load: load.load_or(ExternalLoad::paper())?,
        statics: load.statics(),
        limits,
    })
}

/// A warning per segment of an analytic exercise shorter than the step between samples: the
/// samples may step over what it does (an interval certificate checks every instant).
fn short_segments(
    t: &crate::trajectory::Trajectory,
    samples: &crate::trajectory::Samples,
) -> Vec<String> {
    let step = samples
        .times
        .windows(2)
        .map(|w| w[1] - w[0])
        .fold(0.0f64, f64::max);
    let mut ends = vec![0.0];
    ends.extend(t.junction_times());
    ends.push(t.duration());
    ends.windows(2)
        .filter(|w| w[1] - w[0] < step && w[1] > w[0])
        .map(|w| {
            format!(
                "{}: the segment from {} to {} s lasts {:.1} ms, less than the {:.1} ms between \
                 samples: they may step over what it does (an interval certificate checks every \
                 instant)",
                t.name(),
                crate::text::number(w[0]),
                crate::text::number(w[1]),
                (w[1] - w[0]) * 1e3,
                step * 1e3
            )
        })
        .collect()
}

/// det_ref of a whole exercise: the det Φx of largest magnitude on its dense samples.
fn whole_exercise_det_ref(model: &Model, t: &crate::trajectory::Trajectory) -> Result<f64> {
    let samples = crate::trajectory::dense(t, crate::trajectory::DENSE_STEP_S)?;
    let mut best = 0.0f64;
    for s in &samples.states {
        let det = crate::linalg::det4(&model.checked_kinematics(&s.pose)?.jacobian);
        if det.abs() > best.abs() {
            best = det;
        }
    }
    Ok(best)
}

impl Question for CheckRequest {
    const NAME: &'static str = "check";
    const SUMMARY: &'static str =
        "Is this layout safe for this exercise: singularity, strokes, joint angles, forces, builds";
    type Answer = CheckAnswer;

    /// Check every field that can be checked before any work.
    fn validate(&self) -> Result<()> {
        self.sampling.validate()?;
        self.limits.margins()?;
        self.load.wrench_box()?;
        let tolerance = self.limits.tolerance()?;
        if let Some(b) = self.builds {
            if tolerance.is_none() {
                return Err(RequestError::new(
                    "builds",
                    b,
                    "the builds lie within a tolerance box: give the tolerance",
                )
                .into());
            }
            if b > MAX_BUILDS {
                return Err(RequestError::new("builds", b, format!("at most {MAX_BUILDS}")).into());
            }
        }
        if let Some(s) = self.series {
            if !(2..=MAX_SERIES).contains(&s) {
                return Err(RequestError::new(
                    "series",
                    s,
                    format!("the series keeps 2 to {MAX_SERIES} samples"),
                )
                .into());
            }
        }
        Ok(())
    }

    /// Run the check; `on_progress(done, total)` follows the samples, then the builds within
    /// the tolerance (total: the samples and the builds; builds are checked on every core).
    fn compute(&self, cx: &RunContext) -> Result<CheckAnswer> {
        let on_progress = &|done: usize, total: usize| cx.progress(done, total);
        let model = self.model.model()?;
        let exercise = self.exercise.resolve(&model)?;
        let t = &exercise.trajectory;
        self.load.refuse_beside_force([t])?;
        let samples = self.sampling.sample(t)?;
        let mut opts = check_options(
            &self.model,
            &model,
            &self.load,
            &self.limits,
            Profile::Paper,
        )?;
        if self.sampling.from.is_some() || self.sampling.to.is_some() {
            // A window is judged against the whole exercise's det_ref: otherwise a window on the
            // far side of a crossing would take that side for the exercise's own.
            opts.limits.reference_det = Some(whole_exercise_det_ref(&model, t)?);
        }
        let mut notes = exercise.notes;
        let windowed = self.sampling.from.is_some() || self.sampling.to.is_some();
        let window_s = windowed.then(|| {
            [
                samples.times[0],
                *samples.times.last().unwrap_or(&samples.times[0]),
            ]
        });
        if windowed {
            notes.push(format!(
                "checked over the window {} to {} s of the exercise's {} s: the verdict is the \
                 window's",
                crate::text::number(samples.times[0]),
                crate::text::number(*samples.times.last().unwrap_or(&0.0)),
                crate::text::number(t.duration())
            ));
        }
        notes.extend(short_segments(t, &samples));
        let n = samples.len();
        let (mut report, evals) =
            check_with_progress(&model, t, &samples, &opts, &|k| on_progress(k, n))?;
        let series = self
            .series
            .map(|max| CheckSeries::of(&model, &samples.times, &evals, max));
        if let Some(tol) = self.limits.tolerance()? {
            let builds = self.builds.unwrap_or(DEFAULT_BUILDS);
            report.tolerance = Some(check_builds_with_progress(
                &model,
                t,
                &samples,
                &opts,
                &tol,
                builds,
                1,
                &|k, total| on_progress(n + k, n + total),
            )?);
        }
        let acceptance = Acceptance::of_check(&report);
        Ok(CheckAnswer {
            verdict: CheckVerdict::of(&report),
            usable: acceptance.usable(),
            reason: check_with_builds_reason(&report),
            report,
            series,
            window_s,
            notes,
            robot: model.robot().name.clone(),
        })
    }
}
