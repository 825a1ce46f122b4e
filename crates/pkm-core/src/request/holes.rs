//! `holes` and `plan`: the exact best layout of a hole catalogue for an exercise (with its
//! continuous bound, builds and certificate), the fewest new holes to bore, and the fewest
//! layouts for a session.

use super::question::{Question, RunContext};
use super::spec::{
    catalogue_for, CatalogueSpec, ExerciseSpec, LimitsSpec, LoadSpec, ModelSpec, SamplingSpec,
};
use crate::error::{RequestError, Result};
use crate::feasibility::Profile;
use crate::holes::{default_grid_for, HoleOptions};
use crate::model::Model;
use crate::robot::Robot;
use crate::statics::ExternalLoad;
use crate::trajectory::{DenseGrid, Trajectory};
use crate::workflow::{answer, plan, suggest, AnswerOptions, HolesAnswer, Plan, Suggestion};
use serde::{Deserialize, Serialize};
use std::sync::Arc;

/// The runners-up a hole search lists by default.
pub const DEFAULT_RANKING: usize = 5;
/// The most runners-up a hole search may list.
pub const MAX_RANKING: usize = 1000;
/// The sampling steps a hole search takes (s): the search evaluates every sample of every
/// limb's hole pairs, so its step is bounded on both sides (the sample count by
/// [`crate::trajectory::MAX_SAMPLES`]).
pub const HOLES_DT_RANGE_S: [f64; 2] = [1e-4, 1.0];

/// A catalogue search (`pkm holes`): the best layout for one exercise or, with `suggest`, the
/// fewest new holes for one or several.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize, schemars::JsonSchema)]
#[serde(default, deny_unknown_fields)]
pub struct HolesRequest {
    /// The robot (default `upv-3ups-rpu`) and its joint limits; no layout: the search is over
    /// the catalogue's.
    pub model: ModelSpec,
    /// The catalogue: `built` (the holes bored for the robot's configurations), a file, or a
    /// file's text.
    pub catalogue: CatalogueSpec,
    /// The exercise (several only with `suggest`).
    pub exercises: Vec<ExerciseSpec>,
    /// The dense grid of the whole exercise every layout must keep: a step `dt_s` (s, in
    /// [1e-4, 1]; default 0.01) or a number of `samples`; no window.
    pub sampling: SamplingSpec,
    /// The load (default the paper's) and the model switches.
    pub load: LoadSpec,
    /// The limits (default profile `paper`), the tolerance every build must keep.
    pub limits: LimitsSpec,
    /// Runners-up listed after the best (default 5, at most 1000).
    pub ranking: usize,
    /// The fewest new holes to bore when the catalogue cannot serve the exercises.
    pub suggest: bool,
    /// With `suggest`: the candidate new holes (a catalogue file; default the robot's grid).
    #[serde(skip_serializing_if = "Option::is_none")]
    pub grid: Option<String>,
    /// Skip the continuous 11-number optimum beside the catalogue's best.
    pub no_continuous: bool,
    /// Accept a layout only with an interval certificate.
    pub certify: bool,
    /// The most layouts the search examines (default 2e7, at most 1e9); a larger search is
    /// refused with its estimate.
    #[serde(skip_serializing_if = "Option::is_none")]
    pub max_layouts: Option<f64>,
}

impl Default for HolesRequest {
    fn default() -> Self {
        HolesRequest {
            model: ModelSpec::default(),
            catalogue: CatalogueSpec::default(),
            exercises: Vec::new(),
            sampling: SamplingSpec::default(),
            load: LoadSpec::default(),
            limits: LimitsSpec::default(),
            ranking: DEFAULT_RANKING,
            suggest: false,
            grid: None,
            no_continuous: false,
            certify: false,
            max_layouts: None,
        }
    }
}

/// The answer of a catalogue search: the best layout, or the new holes.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize, schemars::JsonSchema)]
#[serde(untagged)]
pub enum HolesReply {
    /// `pkm holes --json`.
    Best(Box<BestLayout>),
    /// `pkm holes --suggest --json`.
    Suggest(Box<NewHoles>),
}

/// The best layout of a catalogue, with the gate's verdict (a layout found that passes every
/// test asked for).
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize, schemars::JsonSchema)]
pub struct BestLayout {
    /// The search's answer.
    #[serde(flatten)]
    pub answer: HolesAnswer,
    /// A layout passes the dense check, every build and the certificate asked for.
    pub usable: bool,
}

/// The new holes, with the verdict (every exercise served).
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize, schemars::JsonSchema)]
pub struct NewHoles {
    /// The suggestion.
    #[serde(flatten)]
    pub suggestion: Suggestion,
    /// Every exercise is served.
    pub usable: bool,
}

impl HolesReply {
    /// The gate's verdict.
    pub fn usable(&self) -> bool {
        match self {
            HolesReply::Best(b) => b.usable,
            HolesReply::Suggest(s) => s.usable,
        }
    }
}

/// The fewest layouts of a catalogue for a session of exercises (`pkm plan`).
#[derive(Debug, Clone, Default, PartialEq, Serialize, Deserialize, schemars::JsonSchema)]
#[serde(default, deny_unknown_fields)]
pub struct PlanRequest {
    /// The robot (default `upv-3ups-rpu`) and its joint limits; no layout: the search is over
    /// the catalogue's.
    pub model: ModelSpec,
    /// The catalogue: `built`, a file, or a file's text.
    pub catalogue: CatalogueSpec,
    /// The session's exercises.
    pub exercises: Vec<ExerciseSpec>,
    /// The dense grid of the whole exercise every layout must keep: a step `dt_s` (s, in
    /// [1e-4, 1]; default 0.01) or a number of `samples`; no window.
    pub sampling: SamplingSpec,
    /// The load (default the paper's) and the model switches.
    pub load: LoadSpec,
    /// The limits (default profile `paper`; no tolerance).
    pub limits: LimitsSpec,
    /// The most layouts each exercise's search examines (default 2e7, at most 1e9).
    #[serde(skip_serializing_if = "Option::is_none")]
    pub max_layouts: Option<f64>,
}

/// The plan, with the verdict (every exercise served).
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize, schemars::JsonSchema)]
pub struct PlanAnswer {
    /// The plan.
    #[serde(flatten)]
    pub plan: Plan,
    /// Every exercise is served by one of the layouts.
    pub usable: bool,
}

/// The largest layout cap a search may be given: the catalogues' own limit.
pub const MAX_LAYOUT_CAP: f64 = crate::holes::catalogue::MAX_LAYOUTS;

fn check_max_layouts(cap: Option<f64>) -> Result<f64> {
    match cap {
        None => Ok(crate::holes::DEFAULT_MAX_EXAMINED),
        Some(c) if c.is_finite() && (1.0..=MAX_LAYOUT_CAP).contains(&c) => Ok(c.floor()),
        Some(c) => Err(RequestError::new(
            "max_layouts",
            crate::text::number(c),
            format!("the layout cap must be between 1 and {MAX_LAYOUT_CAP:e}"),
        )
        .into()),
    }
}

/// Why a hole search takes no window.
const WHOLE_EXERCISE: &str = "a hole search checks the whole exercise (its det_ref and via \
                              points are the whole exercise's)";

/// The search's grid: the whole exercise, its step within [`HOLES_DT_RANGE_S`].
fn grid_of(sampling: &SamplingSpec) -> Result<DenseGrid> {
    let grid = sampling.whole_exercise(WHOLE_EXERCISE)?;
    let [lo, hi] = HOLES_DT_RANGE_S;
    match grid {
        DenseGrid::Step(dt) if !(dt.is_finite() && (lo..=hi).contains(&dt)) => {
            Err(RequestError::new(
                "sampling.dt_s",
                crate::text::number(dt),
                format!("the sampling step must be between {lo} and {hi} s"),
            )
            .into())
        }
        g => Ok(g),
    }
}

/// Why a hole search's model takes no layout.
const SEARCHES_LAYOUTS: &str = "the search is over the catalogue's layouts";

/// The robot, the exercises (read on the robot's default layout; each named once) and the
/// search options shared by `holes` and `plan`.
fn set_up(
    spec: &ModelSpec,
    exercises: &[ExerciseSpec],
    sampling: &SamplingSpec,
    load: &LoadSpec,
    limits: &LimitsSpec,
) -> Result<(Arc<Robot>, Vec<Trajectory>, HoleOptions)> {
    let grid = grid_of(sampling)?;
    if exercises.is_empty() {
        return Err(RequestError::new("exercises", "", "no exercise given").into());
    }
    spec.refuse_layout(SEARCHES_LAYOUTS)?;
    let model = spec.model()?;
    let robot = Arc::new(model.robot().clone());
    let mut list: Vec<Trajectory> = Vec::new();
    for (i, e) in exercises.iter().enumerate() {
        let t = e
            .resolve(&model)
            .map_err(|err| err.context(format!("exercise {}", i + 1)))?
            .trajectory;
        if list.iter().any(|o| o.name() == t.name()) {
            return Err(RequestError::new(
                "exercises",
                t.name(),
                "the same exercise is given twice",
            )
            .into());
        }
        SamplingSpec::check_grid(grid, &t, Some(HOLES_DT_RANGE_S))?;
        list.push(t);
    }
    load.refuse_beside_force(&list)?;
    let m = Model::new(robot.clone(), robot.default_layout()?.0)?;
    let mut limits = limits.limits(spec, &m, Profile::Paper)?;
    limits.wrench_box = load.wrench_box()?;
    let opts = HoleOptions {
        limits,
        load: load.load_or(ExternalLoad::paper())?,
        statics: load.statics(),
        grid,
        ..HoleOptions::of(&robot)
    };
    Ok((robot, list, opts))
}

impl Question for HolesRequest {
    const NAME: &'static str = "holes";
    const SUMMARY: &'static str =
        "The best layout of bored holes for exercises, or new holes to bore";
    const LONG: bool = true;
    const OWN_LAYOUTS: bool = true;
    type Answer = HolesReply;

    /// Check every field that can be checked before any work.
    fn validate(&self) -> Result<()> {
        self.model.refuse_layout(SEARCHES_LAYOUTS)?;
        grid_of(&self.sampling)?;
        check_max_layouts(self.max_layouts)?;
        self.load.wrench_box()?;
        if self.ranking > MAX_RANKING {
            return Err(RequestError::new(
                "ranking",
                self.ranking,
                format!("at most {MAX_RANKING}"),
            )
            .into());
        }
        if self.grid.is_some() && !self.suggest {
            return Err(RequestError::new("grid", "", "is used only with suggest").into());
        }
        if self.suggest {
            for (on, field) in [
                (self.certify, "certify"),
                (self.no_continuous, "no_continuous"),
                (self.max_layouts.is_some(), "max_layouts"),
                (self.limits.tolerance.is_some(), "limits.tolerance"),
            ] {
                if on {
                    return Err(RequestError::new(
                        field,
                        "",
                        "is not used by suggest (check or certify a suggested layout on a \
                         catalogue with the new holes)",
                    )
                    .into());
                }
            }
        } else if self.exercises.len() > 1 {
            return Err(RequestError::new(
                "exercises",
                self.exercises.len(),
                "one exercise at a time (several only with suggest; a session is a plan)",
            )
            .into());
        }
        self.limits.margins()?;
        self.limits.tolerance()?;
        Ok(())
    }

    /// Run the search; `on_progress(done, total)` follows the layouts (or the exercises).
    fn compute(&self, cx: &RunContext) -> Result<HolesReply> {
        let on_progress = &|done: usize, total: usize| cx.progress(done, total);
        let (robot, list, mut opts) = set_up(
            &self.model,
            &self.exercises,
            &self.sampling,
            &self.load,
            &self.limits,
        )?;
        opts.max_examined = check_max_layouts(self.max_layouts)?;
        let catalogue = self.catalogue.catalogue(&robot, "catalogue")?;
        if self.suggest {
            let grid = match &self.grid {
                Some(g) => catalogue_for(g, &robot, "grid")?,
                None => default_grid_for(&robot),
            };
            let done = std::sync::atomic::AtomicUsize::new(0);
            let n = list.len();
            let s = suggest(&robot, &catalogue, &grid, &list, &opts, &|_| {
                let k = done.fetch_add(1, std::sync::atomic::Ordering::Relaxed) + 1;
                on_progress(k, n)
            })?;
            return Ok(HolesReply::Suggest(Box::new(NewHoles {
                usable: s.unserved.is_empty(),
                suggestion: s,
            })));
        }
        let options = AnswerOptions {
            search: HoleOptions {
                ranking: self.ranking,
                ..opts
            },
            tolerance: self.limits.tolerance()?,
            continuous_starts: (!self.no_continuous).then_some(40),
            certify: self.certify,
            ..AnswerOptions::of(&robot)
        };
        let a = answer(&robot, &catalogue, &list[0], &options, on_progress)?;
        Ok(HolesReply::Best(Box::new(BestLayout {
            usable: a.acceptance().usable(),
            answer: a,
        })))
    }
}

impl Question for PlanRequest {
    const NAME: &'static str = "plan";
    const SUMMARY: &'static str =
        "A plan: the fewest layouts of bored holes that serve a list of exercises";
    const LONG: bool = true;
    const OWN_LAYOUTS: bool = true;
    type Answer = PlanAnswer;

    /// Check every field that can be checked before any work.
    fn validate(&self) -> Result<()> {
        self.model.refuse_layout(SEARCHES_LAYOUTS)?;
        grid_of(&self.sampling)?;
        check_max_layouts(self.max_layouts)?;
        self.load.wrench_box()?;
        if self.limits.tolerance.is_some() {
            return Err(RequestError::new(
                "limits.tolerance",
                "",
                "is not used by a plan (check a planned layout's builds on its own)",
            )
            .into());
        }
        self.limits.margins()?;
        Ok(())
    }

    /// Run the plan; `on_exercise(done)` after each exercise's search.
    fn compute(&self, cx: &RunContext) -> Result<PlanAnswer> {
        let on_exercise = &|done: usize| cx.progress(done, self.exercises.len());
        let (robot, list, mut opts) = set_up(
            &self.model,
            &self.exercises,
            &self.sampling,
            &self.load,
            &self.limits,
        )?;
        opts.max_examined = check_max_layouts(self.max_layouts)?;
        let catalogue = self.catalogue.catalogue(&robot, "catalogue")?;
        let p = plan(&robot, &catalogue, &list, &opts, on_exercise)?;
        Ok(PlanAnswer {
            usable: p.unserved.is_empty(),
            plan: p,
        })
    }
}
