//! `certify`: an interval proof that a layout runs an exercise at every instant (and every build
//! within a tolerance).

use super::check::check_options;
use super::question::{Question, RunContext};
use super::spec::{ExerciseSpec, LimitsSpec, LoadSpec, ModelSpec};
use crate::acceptance::{certificate_reason, Acceptance, Reason};
use crate::certify::{certify_with_progress, Certificate, CertifyOptions, DEFAULT_MAX_BOXES};
use crate::error::{RequestError, Result};
use crate::feasibility::Profile;
use serde::{Deserialize, Serialize};

/// The largest box budget a request may ask for: the certification's own cap (a request above
/// it passed validation and failed only when the proof started).
pub const MAX_BOXES: usize = crate::certify::MAX_BOXES;

/// A certification whose box budget allows more than this (s) is said before it runs
/// ([`CertifyRequest::budget_note`]).
pub const SAY_BUDGET_ABOVE_S: f64 = 120.0;

/// A certificate of one exercise on one layout (`pkm certify`).
#[derive(Debug, Clone, Default, PartialEq, Serialize, Deserialize, schemars::JsonSchema)]
#[serde(default, deny_unknown_fields)]
pub struct CertifyRequest {
    /// Robot and layout.
    pub model: ModelSpec,
    /// The exercise.
    pub exercise: ExerciseSpec,
    /// The load (default the paper's) and the model switches.
    pub load: LoadSpec,
    /// The limits (default profile `paper`), with the tolerance every build must keep.
    pub limits: LimitsSpec,
    /// Box budget (default 2,000,000): when it runs out, what is not proven is undecided.
    #[serde(skip_serializing_if = "Option::is_none")]
    pub boxes: Option<usize>,
}

/// The answer: the certificate (`pkm certify --json`), the gate's verdict and its reason.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize, schemars::JsonSchema)]
pub struct CertifyAnswer {
    /// The certificate.
    #[serde(flatten)]
    pub certificate: Certificate,
    /// The acceptance gate's verdict.
    pub usable: bool,
    /// Why not usable.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub reason: Option<Reason>,
    /// Notes on reading the exercise, for the user.
    #[serde(skip)]
    pub notes: Vec<String>,
    /// The layout's name.
    #[serde(skip)]
    pub geometry_label: String,
    /// The robot's name.
    #[serde(skip)]
    pub robot: String,
}

impl CertifyRequest {
    /// The longest the proof can run under its box budget (s, on the build machine; see
    /// [`crate::certify::budget_seconds`]), and whether it is over builds.
    pub fn budget_seconds(&self) -> Result<(f64, bool)> {
        let builds = self.limits.tolerance()?.is_some();
        Ok((
            crate::certify::budget_seconds(self.boxes.unwrap_or(DEFAULT_MAX_BOXES), builds),
            builds,
        ))
    }

    /// What the box budget allows, to say before the proof runs, when that is more than
    /// [`SAY_BUDGET_ABOVE_S`]: e.g. "the box budget of 2000000 boxes allows up to about 6 min on
    /// 2 cores over the builds; a layout far from its limits needs a small part of it".
    pub fn budget_note(&self) -> Result<Option<String>> {
        let (bound, builds) = self.budget_seconds()?;
        Ok((bound > SAY_BUDGET_ABOVE_S).then(|| {
            format!(
                "the box budget of {} boxes allows up to about {} on 2 cores{}; a layout far \
                 from its limits needs a small part of it",
                self.boxes.unwrap_or(DEFAULT_MAX_BOXES),
                crate::text::duration(bound),
                if builds { " over the builds" } else { "" }
            )
        }))
    }
}

impl Question for CertifyRequest {
    const NAME: &'static str = "certify";
    const SUMMARY: &'static str = "A proof over every instant of an exercise (interval arithmetic) that the layout keeps its margins";
    const LONG: bool = true;
    type Answer = CertifyAnswer;

    /// Check every field that can be checked before any work.
    fn validate(&self) -> Result<()> {
        self.limits.margins()?;
        self.load.wrench_box()?;
        self.limits.tolerance()?;
        if let Some(b) = self.boxes {
            if !(1..=MAX_BOXES).contains(&b) {
                return Err(RequestError::new(
                    "boxes",
                    b,
                    format!("must be between 1 and {MAX_BOXES}"),
                )
                .into());
            }
        }
        Ok(())
    }

    /// Run the proof, calling `on_progress` as each piece of the exercise is proven.
    fn compute(&self, cx: &RunContext) -> Result<CertifyAnswer> {
        if let Some(note) = self.budget_note()? {
            cx.note(&note);
        }
        let on_progress = &|p: crate::certify::Progress| cx.progress(p.pieces_done, p.pieces);
        let model = self.model.model()?;
        let exercise = self.exercise.resolve(&model)?;
        let t = &exercise.trajectory;
        self.load.refuse_beside_force([t])?;
        let mut opts = CertifyOptions::new(check_options(
            &self.model,
            &model,
            &self.load,
            &self.limits,
            Profile::Paper,
        )?);
        opts.tolerance = self.limits.tolerance()?;
        opts.max_boxes = self.boxes.unwrap_or(DEFAULT_MAX_BOXES);
        let c = certify_with_progress(&model, t, &opts, on_progress)?;
        let usable = Acceptance::of_certificate(&c).usable();
        Ok(CertifyAnswer {
            reason: (!usable).then(|| certificate_reason(&c)),
            usable,
            certificate: c,
            notes: exercise.notes,
            geometry_label: model.label().to_string(),
            robot: model.robot().name.clone(),
        })
    }
}
