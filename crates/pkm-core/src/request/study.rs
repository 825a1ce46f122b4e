//! `study`: the paper's two-stage study over a set of exercises (Tr1-Tr8 by default), with the
//! buildable layouts and a catalogue's best beside it.

use super::question::{Question, RunContext};
use super::spec::{CatalogueSpec, LimitsSpec, LoadSpec, SamplingSpec};
use crate::design::Objective;
use crate::design::{SolverKind, MAX_STARTS, MAX_VIA_POINTS};
use crate::error::{RequestError, Result};
use crate::feasibility::Limits;
use crate::workflow::{run_study, MobileRule, StudyProgress, StudyResults, StudySetup};
use serde::{Deserialize, Serialize};
use std::path::PathBuf;

/// Why the study's model takes no layout.
const OWN_LAYOUTS: &str = "the study finds its own layouts";

/// The study (`pkm study`); what is not given comes from the study file, else the defaults.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize, schemars::JsonSchema)]
#[serde(default, deny_unknown_fields)]
pub struct StudyRequest {
    /// The robot (default `upv-3ups-rpu`) and its joint limits; no layout: the study finds its
    /// own.
    pub model: super::spec::ModelSpec,
    /// A study file (TOML): exercises, via, starts, seed, load_N, `[rounding]`, `[bounds]`.
    #[serde(skip_serializing_if = "Option::is_none")]
    pub file: Option<PathBuf>,
    /// The shared mobile platform of stage 2: `median` (the paper's) or `optimize`.
    pub mobile: MobileRule,
    /// Starts per optimization (over the file's).
    #[serde(skip_serializing_if = "Option::is_none")]
    pub starts: Option<usize>,
    /// Sobol seed (over the file's).
    #[serde(skip_serializing_if = "Option::is_none")]
    pub seed: Option<u32>,
    /// Via points p (over the file's).
    #[serde(skip_serializing_if = "Option::is_none")]
    pub via: Option<usize>,
    /// The local solver.
    pub solver: SolverKind,
    /// The limits: profile, margins, capacity, tolerance (over the file's).
    pub limits: LimitsSpec,
    /// Skip the buildable layouts (lab profile, ±1 mm / ±0.5° builds).
    pub no_buildable: bool,
    /// The catalogue whose exact best layout each exercise gets: `built`, a file, a file's text
    /// (as every question's catalogue), or `none`.
    pub catalogue: CatalogueSpec,
    /// The load every exercise is optimized under (default the study file's `load_N`, else the
    /// paper's), the wrench set every layout's force limits must hold for, the model switches
    /// and the force model (as every question's `load`).
    pub load: LoadSpec,
    /// What every optimization minimizes (default the paper's Σ F²).
    pub objective: Objective,
    /// The dense grid of the whole exercise every layout is verified on: a step `dt_s` (s;
    /// default 0.01) or a number of `samples`; no window.
    pub sampling: SamplingSpec,
}

impl Default for StudyRequest {
    fn default() -> Self {
        StudyRequest {
            model: super::spec::ModelSpec::default(),
            file: None,
            mobile: MobileRule::Median,
            starts: None,
            seed: None,
            via: None,
            solver: SolverKind::Slsqp,
            limits: LimitsSpec::default(),
            no_buildable: false,
            catalogue: CatalogueSpec::default(),
            load: LoadSpec::default(),
            objective: Objective::SumSquares,
            sampling: SamplingSpec::default(),
        }
    }
}

/// The answer: `results.json`, with the gate's verdict (every exercise served by a usable
/// layout).
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize, schemars::JsonSchema)]
pub struct StudyAnswer {
    /// The study's results.
    #[serde(flatten)]
    pub results: StudyResults,
    /// Every exercise has a usable layout (4-variable, or its 7-variable fallback).
    pub usable: bool,
}

impl StudyRequest {
    /// The study's set-up: the file's, with what the request gives over it.
    pub fn setup(&self, robot: &crate::robot::Robot) -> Result<StudySetup> {
        self.validate()?;
        let text = match &self.file {
            Some(f) => Some(crate::files::read_text(f)?),
            None => None,
        };
        let source = self.file.as_ref().map(|f| f.display().to_string());
        let mut setup =
            StudySetup::new_for(robot, text.as_deref().zip(source.as_deref()), self.mobile)?;
        if let Some(s) = self.starts {
            setup.options.multistart.starts = s;
        }
        if let Some(s) = self.seed {
            setup.options.multistart.seed = s;
        }
        if let Some(v) = self.via {
            setup.options.problem.via = v;
        }
        setup.options.multistart.solver = self.solver;
        let l = &self.limits;
        setup.profile = l.profile.unwrap_or(setup.profile);
        if l.capacity {
            Limits::of(robot)
                .with_capacity(robot)
                .map_err(|e| RequestError::from_error("limits.capacity", "", &e))?;
            setup.capacity = true;
        }
        if l.stroke_margin_mm.is_some()
            || l.angle_margin_deg.is_some()
            || l.min_ots_deg.is_some()
            || l.min_abs_det.is_some()
            || l.max_force_n.is_some()
        {
            setup.margins = l.margins()?;
        }
        if let Some(t) = l.tolerance()? {
            setup.tolerance = Some(t);
        }
        if self.no_buildable {
            setup.buildable = None;
        }
        setup.wrench_box = self.load.wrench_box()?;
        setup.options.problem.objective = self.objective;
        let grid = self
            .sampling
            .whole_exercise(super::optimize::VERIFIES_WHOLE)?;
        for t in &setup.exercises {
            SamplingSpec::check_grid(grid, t, None)?;
        }
        setup.options.verification = setup.options.verification.clone().on(grid);
        setup.options.problem.load = self.load.load_or(setup.options.problem.load)?;
        setup.options.problem.statics = self.load.statics();
        setup.catalogue = match &self.catalogue {
            CatalogueSpec::Named(n) if n.eq_ignore_ascii_case("none") => None,
            c => Some(c.catalogue(robot, "catalogue")?),
        };
        Ok(setup)
    }

    /// The robot the study is of.
    pub fn robot(&self) -> Result<crate::robot::Robot> {
        self.model.refuse_layout(OWN_LAYOUTS)?;
        self.model.robot()
    }

    /// Run the study on `setup` (from [`StudyRequest::setup`]); `on_step()` after each start.
    pub fn run_setup(
        robot: &crate::robot::Robot,
        setup: &StudySetup,
        progress: &(dyn Fn(StudyProgress) + Sync),
    ) -> Result<StudyAnswer> {
        let results = run_study(robot, setup, progress)?;
        Ok(StudyAnswer {
            usable: results.every_exercise_served(),
            results,
        })
    }
}

impl Question for StudyRequest {
    const NAME: &'static str = "study";
    const SUMMARY: &'static str =
        "The paper's study: optimized layouts for its exercises, their median, holes and results";
    const LONG: bool = true;
    const OWN_LAYOUTS: bool = true;
    type Answer = StudyAnswer;

    /// Check every field that can be checked before any work.
    fn validate(&self) -> Result<()> {
        self.model.refuse_layout(OWN_LAYOUTS)?;
        self.sampling
            .whole_exercise(super::optimize::VERIFIES_WHOLE)?;
        if let Some(s) = self.starts {
            if !(1..=MAX_STARTS).contains(&s) {
                return Err(RequestError::new(
                    "starts",
                    s,
                    format!("must be between 1 and {MAX_STARTS}"),
                )
                .into());
            }
        }
        if let Some(v) = self.via {
            if !(2..=MAX_VIA_POINTS).contains(&v) {
                return Err(RequestError::new(
                    "via",
                    v,
                    format!("must be between 2 and {MAX_VIA_POINTS}"),
                )
                .into());
            }
        }
        self.limits.margins()?;
        self.limits.tolerance()?;
        self.load.wrench_box()?;
        if self.load.given() {
            self.load.load_or(crate::statics::ExternalLoad::paper())?;
        }
        Ok(())
    }

    /// Run the study; `progress` is told each stage's work as it goes.
    fn compute(&self, cx: &RunContext) -> Result<StudyAnswer> {
        let progress = &|p: StudyProgress| cx.stage(p.stage, p.done, p.total);
        let robot = self.robot()?;
        let setup = self.setup(&robot)?;
        StudyRequest::run_setup(&robot, &setup, progress)
    }
}
