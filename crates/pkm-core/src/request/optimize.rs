//! `optimize`: the layout of least Σ F² for one exercise (the paper's section 4), with
//! multistart, dense verification, and optionally builds and a certificate.

use super::check::check_options;
use super::question::{Question, RunContext};
use super::spec::{ExerciseSpec, LimitsSpec, LoadSpec, ModelSpec, SamplingSpec};
use crate::design::{
    optimize_seeds, DesignSpace, MultistartSettings, Objective, OptimizeOptions, OptimizeOutcome,
    ProblemSettings, SolverKind, VerificationSettings, MAX_ANGLE_CORNERS, MAX_STARTS,
    MAX_VIA_POINTS,
};
use crate::error::{RequestError, Result};
use crate::feasibility::Profile;
use crate::model::Model;
use crate::robot::MobilePlatform;
use serde::{Deserialize, Serialize};

/// The most basin hops a request may ask for.
pub const MAX_HOPS: usize = 10_000;

/// An optimization's defaults, stated once: the request's, the CLI's help and Python's keywords
/// show these. The paper's 7 variables and 11 via points.
pub const DEFAULT_VARS: usize = 7;
/// The default via points p (the paper's 11).
pub const DEFAULT_VIA: usize = 11;
/// The default starts of the multistart.
pub const DEFAULT_STARTS: usize = 160;
/// The default Sobol seed.
pub const DEFAULT_SEED: u32 = 1;
/// The default evaluations per local solve.
pub const DEFAULT_MAX_EVALS: usize = 400;
/// The default rounds of dense verification.
pub const DEFAULT_DENSE_ROUNDS: usize = 8;
/// The most consecutive seeds a request may ask for.
pub const MAX_SEEDS: usize = 1000;
/// The most evaluations a local solve may be given.
pub const MAX_EVALS: usize = 1_000_000;
/// The most rounds of dense verification.
pub const MAX_DENSE_ROUNDS: usize = 100;

/// One design problem and how to search it (`pkm optimize`).
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize, schemars::JsonSchema)]
#[serde(default, deny_unknown_fields)]
pub struct OptimizeRequest {
    /// Robot, and the start layout (default the robot's design start, CF0 on the 3UPS-RPU).
    pub model: ModelSpec,
    /// The exercise (a lab recording is read on the layout named, else the robot's default).
    pub exercise: ExerciseSpec,
    /// The load (default the paper's) and the model switches.
    pub load: LoadSpec,
    /// The limits (default profile `paper`), the tolerance every build must keep.
    pub limits: LimitsSpec,
    /// Free variables: 7 (R, Rm, ds, βFD, βFI, βMD, βMI), 4 (R, ds, βFD, βFI) or 11 (every
    /// anchor).
    pub vars: usize,
    /// With 4 variables: the fixed mobile platform Rm, βMD, βMI (m, rad); default the paper's
    /// median 0.23 m, 90°, 100°.
    #[serde(skip_serializing_if = "Option::is_none")]
    pub fixed_mobile: Option<[f64; 3]>,
    /// Bounds [lo, hi] per free variable (m, rad); default the robot's design bounds.
    #[serde(skip_serializing_if = "Option::is_none")]
    pub bounds: Option<Vec<[f64; 2]>>,
    /// Via points p (default 11).
    pub via: usize,
    /// Starts: the start layout plus Sobol points over the bounds (default 160).
    pub starts: usize,
    /// Seed of the Sobol starts (default 1).
    pub seed: u32,
    /// Consecutive seeds from `seed`; the best answer is kept, with the spread (default 1).
    pub seeds: usize,
    /// The paper's set-up: one start from the start layout, via-point constraints only.
    pub paper: bool,
    /// The local solver (default SLSQP).
    pub solver: SolverKind,
    /// Evaluations allowed per local solve (default 400).
    pub max_evals: usize,
    /// Screened starts solved to convergence (default the optimizer's).
    #[serde(skip_serializing_if = "Option::is_none")]
    pub polish: Option<usize>,
    /// Evaluations of the screening solve of every start (0: every start solved to
    /// convergence; default the optimizer's).
    #[serde(skip_serializing_if = "Option::is_none")]
    pub screen_evals: Option<usize>,
    /// Basin hops from the best answer (default the optimizer's).
    #[serde(skip_serializing_if = "Option::is_none")]
    pub hops: Option<usize>,
    /// Starts at each corner of the anchor angles' box, beyond `starts` (default none; the
    /// study's 11-number stage takes 2).
    #[serde(skip_serializing_if = "Option::is_none")]
    pub angle_corners: Option<usize>,
    /// Rounds of dense verification (default 8).
    pub dense_rounds: usize,
    /// The dense grid of the whole exercise the layout is verified on: a step `dt_s` (s; default
    /// 0.01) or a number of `samples`; no window.
    pub sampling: SamplingSpec,
    /// Accept the layout only with an interval certificate.
    pub certify: bool,
    /// What is minimized: the paper's Σ F² (default), the largest (worst-case) force, or the
    /// smallest capacity headroom, maximized.
    pub objective: Objective,
}

impl Default for OptimizeRequest {
    fn default() -> Self {
        OptimizeRequest {
            model: ModelSpec::default(),
            exercise: ExerciseSpec::default(),
            load: LoadSpec::default(),
            limits: LimitsSpec::default(),
            vars: DEFAULT_VARS,
            fixed_mobile: None,
            bounds: None,
            via: DEFAULT_VIA,
            starts: DEFAULT_STARTS,
            seed: DEFAULT_SEED,
            seeds: 1,
            paper: false,
            solver: SolverKind::Slsqp,
            max_evals: DEFAULT_MAX_EVALS,
            polish: None,
            screen_evals: None,
            hops: None,
            angle_corners: None,
            dense_rounds: DEFAULT_DENSE_ROUNDS,
            sampling: SamplingSpec::default(),
            certify: false,
            objective: Objective::SumSquares,
        }
    }
}

/// Why an optimization's grid takes no window.
pub(crate) const VERIFIES_WHOLE: &str =
    "a layout is verified over the whole exercise (its det_ref and via points are the whole \
     exercise's)";

fn range(field: &str, v: usize, lo: usize, hi: usize) -> Result<()> {
    if (lo..=hi).contains(&v) {
        Ok(())
    } else {
        Err(RequestError::new(field, v, format!("must be between {lo} and {hi}")).into())
    }
}

impl OptimizeRequest {
    /// The design space: the variables, the fixed mobile platform, the bounds.
    pub fn space(&self, robot: &crate::robot::Robot) -> Result<DesignSpace> {
        let mobile = self.fixed_mobile.map(|[rm, md, mi]| MobilePlatform {
            platform_radius: rm,
            beta_md: md,
            beta_mi: mi,
        });
        let space = DesignSpace::for_robot(self.vars, mobile, robot)
            .map_err(|e| RequestError::from_error("fixed_mobile", "", &e))?;
        match &self.bounds {
            Some(b) => Ok(space
                .with_bounds(b.iter().map(|[lo, hi]| (*lo, *hi)).collect())
                .map_err(|e| RequestError::from_error("bounds", "", &e))?),
            None => Ok(space),
        }
    }

    /// The start layout's model: the layout named, else the robot's design start.
    pub fn start_model(&self) -> Result<Model> {
        let robot = self.model.robot()?;
        if self.model.any_layout() {
            return self.model.model();
        }
        let name = robot.layouts.design_start.clone();
        Ok(Model::new(robot.clone(), robot.design_start()?)?.with_label(name))
    }
}

impl Question for OptimizeRequest {
    const NAME: &'static str = "optimize";
    const SUMMARY: &'static str =
        "The layout with the smallest actuator forces that keeps an exercise feasible";
    const LONG: bool = true;
    type Answer = OptimizeOutcome;

    /// The starts the search solves, every seed's and every angle corner's: the total its
    /// progress counts up to, known before it runs (its progress reaches exactly this).
    fn total(&self) -> Result<Option<usize>> {
        let seeds = self.seeds.max(1);
        if self.paper {
            return Ok(Some(seeds));
        }
        let robot = self.model.robot()?;
        let corners = self.space(&robot)?.angle_corner_count();
        let per_corner = self
            .angle_corners
            .unwrap_or(OptimizeOptions::default().multistart.angle_corners);
        // The start layout, starts − 1 Sobol points, and the corners' starts (see the
        // multistart's start points).
        Ok(Some(seeds * (self.starts.max(1) + corners * per_corner)))
    }

    /// Check every field that can be checked before any work.
    fn validate(&self) -> Result<()> {
        self.load.wrench_box()?;
        if ![4, 7, 11].contains(&self.vars) {
            return Err(RequestError::new("vars", self.vars, "takes 7, 4 or 11").into());
        }
        if self.vars != 4 && self.fixed_mobile.is_some() {
            return Err(
                RequestError::new("fixed_mobile", "", "applies to 4 variables only").into(),
            );
        }
        if let Some(b) = &self.bounds {
            if let Some((i, [lo, hi])) = b
                .iter()
                .enumerate()
                .find(|(_, [lo, hi])| !(lo.is_finite() && hi.is_finite()))
            {
                return Err(RequestError::new(
                    "bounds",
                    format!("{}:{}", crate::text::number(*lo), crate::text::number(*hi)),
                    format!("variable {}: a bound is two finite numbers", i + 1),
                )
                .into());
            }
            if b.len() != self.vars {
                return Err(RequestError::new(
                    "bounds",
                    b.len(),
                    format!("expected {} lo:hi pairs, one per variable", self.vars),
                )
                .into());
            }
        }
        range("via", self.via, 2, MAX_VIA_POINTS)?;
        range("starts", self.starts, 1, MAX_STARTS)?;
        range("seeds", self.seeds, 1, MAX_SEEDS)?;
        if self.seeds.saturating_mul(self.starts) > MAX_STARTS {
            return Err(RequestError::new(
                "seeds",
                format!("{} × {} starts", self.seeds, self.starts),
                format!("at most {MAX_STARTS} starts in all (seeds × starts)"),
            )
            .into());
        }
        if let Some(c) = self.angle_corners.filter(|&c| c > 0) {
            // Each corner start is a start.
            let corners = DesignSpace::for_vars(self.vars, None)?.angle_corner_count();
            let per_seed = self.starts.saturating_add(c.saturating_mul(corners));
            if self.seeds.saturating_mul(per_seed) > MAX_STARTS {
                return Err(RequestError::new(
                    "angle_corners",
                    format!(
                        "{} × ({} + {c} × {corners}) starts",
                        self.seeds, self.starts
                    ),
                    format!(
                        "at most {MAX_STARTS} starts in all (seeds × (starts + angle corners × \
                         {corners}))"
                    ),
                )
                .into());
            }
        }
        range("max_evals", self.max_evals, 1, MAX_EVALS)?;
        if let Some(p) = self.polish {
            range("polish", p, 1, MAX_STARTS)?;
        }
        if let Some(e) = self.screen_evals {
            range("screen_evals", e, 0, MAX_EVALS)?;
        }
        if let Some(h) = self.hops {
            range("hops", h, 0, MAX_HOPS)?;
        }
        if let Some(c) = self.angle_corners {
            range("angle_corners", c, 0, MAX_ANGLE_CORNERS)?;
            if c > 0 && self.paper {
                return Err(RequestError::new(
                    "angle_corners",
                    c.to_string(),
                    "not with the paper's set-up (a single start)",
                )
                .into());
            }
        }
        range("dense_rounds", self.dense_rounds, 0, MAX_DENSE_ROUNDS)?;
        self.sampling.whole_exercise(VERIFIES_WHOLE)?;
        self.limits.margins()?;
        self.limits.tolerance()?;
        Ok(())
    }

    /// Run the search; `on_start()` is called after each start.
    fn compute(&self, cx: &RunContext) -> Result<OptimizeOutcome> {
        let total = self.total()?.unwrap_or(0);
        let started = std::sync::atomic::AtomicUsize::new(0);
        let on_start = &|| {
            let done = started.fetch_add(1, std::sync::atomic::Ordering::Relaxed) + 1;
            cx.progress(done, total)
        };
        let start = self.start_model()?;
        let robot = start.robot().clone();
        // A lab recording belongs to the layout it was made on: the one named, else the robot's
        // default (the lab's), not the optimizer's start.
        let exercise = if self.model.any_layout() {
            self.exercise.resolve(&start)?
        } else {
            self.exercise.resolve(&self.model.model()?)?
        };
        let traj = &exercise.trajectory;
        self.load.refuse_beside_force([traj])?;
        SamplingSpec::check_grid(self.sampling.whole_exercise(VERIFIES_WHOLE)?, traj, None)?;
        let space = self.space(&robot)?;
        let check = check_options(
            &self.model,
            &start,
            &self.load,
            &self.limits,
            Profile::Paper,
        )?;
        let defaults = OptimizeOptions::default();
        let opts = OptimizeOptions {
            problem: ProblemSettings {
                via: self.via,
                limits: Some(check.limits),
                load: check.load,
                statics: check.statics,
                tolerance: self.limits.tolerance()?,
                objective: self.objective,
            },
            multistart: MultistartSettings {
                start: *start.geometry(),
                starts: if self.paper { 1 } else { self.starts },
                seed: self.seed,
                max_evals: self.max_evals,
                solver: self.solver,
                polish: self.polish.unwrap_or(defaults.multistart.polish),
                screen_evals: self
                    .screen_evals
                    .unwrap_or(defaults.multistart.screen_evals),
                hops: self.hops.unwrap_or(defaults.multistart.hops),
                angle_corners: self
                    .angle_corners
                    .unwrap_or(defaults.multistart.angle_corners),
                ..defaults.multistart
            },
            verification: VerificationSettings {
                max_dense_rounds: self.dense_rounds,
                certify: self.certify,
                ..defaults.verification
            }
            .on(self.sampling.whole_exercise(VERIFIES_WHOLE)?),
            paper: self.paper,
            ..defaults
        };
        optimize_seeds(&robot, traj, &space, &opts, self.seeds, on_start)
    }
}

#[cfg(test)]
mod defaults {
    use super::*;

    #[test]
    fn the_request_s_defaults_are_the_optimizer_s() {
        let o = OptimizeOptions::default();
        assert_eq!(DEFAULT_DENSE_ROUNDS, o.verification.max_dense_rounds);
        assert_eq!(DEFAULT_STARTS, o.multistart.starts);
        assert_eq!(DEFAULT_VIA, o.problem.via);
        assert_eq!(DEFAULT_MAX_EVALS, o.multistart.max_evals);
        assert_eq!(DEFAULT_SEED, o.multistart.seed);
        let r = OptimizeRequest::default();
        assert_eq!((r.vars, r.starts, r.via), (7, 160, 11));
    }
}
