//! The optimizer's settings, split as the work is: what is asked ([`ProblemSettings`]), how the
//! search looks for it ([`MultistartSettings`]), how an answer is verified
//! ([`VerificationSettings`]) and which near-best layouts are reported beside it
//! ([`AlternativeSettings`]). In JSON they read as one flat object (`settings.options` of
//! `results.json`), with the keys they have always had.

use crate::design::problem::Objective;
use crate::design::solver::{SolverKind, SolverSettings};
use crate::error::{Error, Result};
use crate::feasibility::{Limits, Tolerance};
use crate::robot::Geometry;
use crate::statics::{ExternalLoad, StaticsOptions};
use crate::trajectory::{DenseGrid, DENSE_STEP_S};
use serde::{Deserialize, Serialize};

/// Most starts an optimization may be asked for (about 15 minutes on 2 cores).
pub const MAX_STARTS: usize = 100_000;
/// The most starts per corner of the anchor angles' box
/// ([`MultistartSettings::angle_corners`]; 1,024 starts with 16 corners).
pub const MAX_ANGLE_CORNERS: usize = 64;

/// Most via points (each costs a constraint block in every local solve).
pub const MAX_VIA_POINTS: usize = 10_000;

/// What is asked, beside the exercise and the design space: the via points p, the limits, the
/// load and the build tolerance the layout must keep them under.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize, schemars::JsonSchema)]
pub struct ProblemSettings {
    /// Number of via points p (the paper's 11).
    pub via: usize,
    /// The limits to respect; `None`: the robot's own (strokes as built, active joint limits).
    pub limits: Option<Limits>,
    /// External load (default the paper's F = (45, 0, −45) N).
    pub load: ExternalLoad,
    /// Payload and friction.
    pub statics: StaticsOptions,
    /// A build tolerance the layout must be robust to (every build in the box keeps the limits
    /// along the exercise); none: the nominal layout only.
    #[serde(default)]
    pub tolerance: Option<Tolerance>,
    /// What is minimized (default the paper's Σ F²).
    #[serde(default)]
    pub objective: Objective,
}

impl Default for ProblemSettings {
    fn default() -> Self {
        ProblemSettings {
            via: 11,
            limits: None,
            load: ExternalLoad::paper(),
            statics: StaticsOptions::default(),
            tolerance: None,
            objective: Objective::SumSquares,
        }
    }
}

/// How the search runs: starts, screening and polishing, refinement, basin hops, the local
/// solver.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize, schemars::JsonSchema)]
pub struct MultistartSettings {
    /// The start layout (the paper's: CF0), always the first start.
    pub start: Geometry,
    /// Number of starts: the start layout plus quasi-random (Sobol) points over the bounds.
    pub starts: usize,
    /// Seed of the Sobol scramble.
    pub seed: u32,
    /// Evaluations allowed per local solve.
    pub max_evals: usize,
    /// Evaluations of the screening solve every start gets; only the best
    /// [`MultistartSettings::polish`] screened points are then solved to convergence. 0 solves
    /// every start to convergence.
    pub screen_evals: usize,
    /// How many screened starts are solved to convergence (the best of distinct basins).
    pub polish: usize,
    /// Screened points closer than this (max over the variables, as a fraction of each
    /// variable's range) to one already chosen for polishing share its basin and are skipped.
    #[serde(default = "default_cluster_radius")]
    pub cluster_radius: f64,
    /// How many of the best distinct polished answers are solved once more with tight
    /// tolerances.
    #[serde(default = "default_refine")]
    pub refine: usize,
    /// Basin hops from the best answer (perturbed copies solved to convergence).
    #[serde(default = "default_hops")]
    pub hops: usize,
    /// Largest hop, as a fraction of each variable's range.
    #[serde(default = "default_hop_radius")]
    pub hop_radius: f64,
    /// Hops solved in parallel before the centre moves.
    #[serde(default = "default_hop_batch")]
    pub hop_batch: usize,
    /// Starts at each corner of the anchor angles' box, beyond [`MultistartSettings::starts`]:
    /// every β and α at one of its bounds (2^k corners for k angles, 16 for 7 or 11
    /// variables), the other variables quasi-random. 0: none. The 11-number problem's best
    /// layouts often lie in narrow basins with their angles at the bounds, which uniform starts
    /// reach rarely (Tr1: 3 of 512).
    #[serde(default)]
    pub angle_corners: usize,
    /// The local solver.
    pub solver: SolverKind,
    /// Its tolerances.
    pub solver_settings: SolverSettings,
}

impl Default for MultistartSettings {
    fn default() -> Self {
        MultistartSettings {
            start: Geometry::preset("cf0").unwrap_or_else(|_| unreachable!("cf0 is built in")),
            starts: 160,
            seed: 1,
            max_evals: 400,
            screen_evals: 80,
            polish: 16,
            cluster_radius: default_cluster_radius(),
            refine: default_refine(),
            hops: default_hops(),
            hop_radius: default_hop_radius(),
            hop_batch: default_hop_batch(),
            angle_corners: 0,
            solver: SolverKind::Slsqp,
            solver_settings: SolverSettings::default(),
        }
    }
}

/// How an answer is verified: rounds on the dense grid, rounds over the builds within the
/// tolerance, the interval certificate.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize, schemars::JsonSchema)]
pub struct VerificationSettings {
    /// Dense verification step (s).
    pub dense_dt: f64,
    /// Instead of the step, this many instants evenly in time (both ends included).
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub dense_samples: Option<usize>,
    /// Rounds of dense verification (each adds violating samples and solves again).
    pub max_dense_rounds: usize,
    /// Accept the answer only with an interval certificate ([`crate::certify`]) of the
    /// limits over every instant (and every build within the tolerance, if any).
    #[serde(default)]
    pub certify: bool,
    /// Quasi-random builds checked beyond the nominal one and the sensitivity corners.
    #[serde(default = "default_robust_builds")]
    pub robust_builds: usize,
    /// Safety factor on the first-order slack a build error needs (curvature).
    #[serde(default = "default_robust_kappa")]
    pub robust_kappa: f64,
    /// Rounds of robust re-solves (each adds the failing builds' worst samples).
    #[serde(default = "default_robust_rounds")]
    pub max_robust_rounds: usize,
}

impl Default for VerificationSettings {
    fn default() -> Self {
        VerificationSettings {
            dense_dt: DENSE_STEP_S,
            dense_samples: None,
            max_dense_rounds: 8,
            certify: false,
            robust_builds: default_robust_builds(),
            robust_kappa: default_robust_kappa(),
            max_robust_rounds: default_robust_rounds(),
        }
    }
}

impl VerificationSettings {
    /// These settings verifying on `grid`.
    pub fn on(self, grid: DenseGrid) -> Self {
        let (dense_dt, dense_samples) = match grid {
            DenseGrid::Step(dt) => (dt, None),
            DenseGrid::Count(n) => (DENSE_STEP_S, Some(n)),
        };
        VerificationSettings {
            dense_dt,
            dense_samples,
            ..self
        }
    }

    /// The dense grid the answer is verified on.
    pub fn dense_grid(&self) -> DenseGrid {
        match self.dense_samples {
            Some(n) => DenseGrid::Count(n),
            None => DenseGrid::Step(self.dense_dt),
        }
    }
}

/// Which near-best layouts are reported beside the answer.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize, schemars::JsonSchema)]
pub struct AlternativeSettings {
    /// Alternatives reported, at most.
    #[serde(rename = "alternatives", default = "default_alternatives")]
    pub count: usize,
    /// How far above the best objective an alternative may be (%).
    #[serde(
        rename = "alternative_percent",
        default = "default_alternative_percent"
    )]
    pub within_percent: f64,
    /// How far apart from the best and from one another alternatives must be: a length by more
    /// than `[0]` mm or an angle by more than `[1]` deg.
    #[serde(rename = "alternative_apart", default = "default_alternative_apart")]
    pub apart: [f64; 2],
}

impl Default for AlternativeSettings {
    fn default() -> Self {
        AlternativeSettings {
            count: default_alternatives(),
            within_percent: default_alternative_percent(),
            apart: default_alternative_apart(),
        }
    }
}

/// Settings of one optimization.
#[derive(Debug, Clone, PartialEq, Default, Serialize, Deserialize, schemars::JsonSchema)]
pub struct OptimizeOptions {
    /// What is asked.
    #[serde(flatten)]
    pub problem: ProblemSettings,
    /// How the search runs.
    #[serde(flatten)]
    pub multistart: MultistartSettings,
    /// How the answer is verified.
    #[serde(flatten)]
    pub verification: VerificationSettings,
    /// The near-best layouts reported.
    #[serde(flatten)]
    pub alternatives: AlternativeSettings,
    /// The paper's set-up: one start (the start layout), no feasibility phase, via-point
    /// constraints only (the dense verdict is still reported), no robust rounds, no
    /// alternatives.
    pub paper: bool,
}

impl OptimizeOptions {
    /// The paper's set-up ([`OptimizeOptions::paper`]) from `start`, with everything else
    /// default.
    pub fn papers_setup(start: Geometry) -> OptimizeOptions {
        OptimizeOptions {
            multistart: MultistartSettings {
                start,
                starts: 1,
                ..MultistartSettings::default()
            },
            paper: true,
            ..OptimizeOptions::default()
        }
    }

    /// These settings with `starts` starts.
    pub fn with_starts(&self, starts: usize) -> OptimizeOptions {
        let mut out = self.clone();
        out.multistart.starts = starts;
        out
    }

    /// These settings from the start layout `start` with `starts` starts.
    pub fn started_from(&self, start: Geometry, starts: usize) -> OptimizeOptions {
        let mut out = self.with_starts(starts);
        out.multistart.start = start;
        out
    }

    /// Refuse what cannot run: fewer than 2 or more than [`MAX_VIA_POINTS`] via points, no
    /// start or more than [`MAX_STARTS`], a load that is not finite.
    pub fn validate(&self) -> Result<()> {
        let via = self.problem.via;
        if via < 2 {
            return Err(Error::input(format!(
                "via points: at least 2 are needed, got {via}"
            )));
        }
        if via > MAX_VIA_POINTS {
            return Err(Error::input(format!(
                "via points: at most {MAX_VIA_POINTS}, got {via}"
            )));
        }
        let starts = self.multistart.starts;
        if !(1..=MAX_STARTS).contains(&starts) {
            return Err(Error::input(format!(
                "starts: between 1 and {MAX_STARTS}, got {starts}"
            )));
        }
        let corners = self.multistart.angle_corners;
        if corners > MAX_ANGLE_CORNERS {
            return Err(Error::input(format!(
                "angle corners: at most {MAX_ANGLE_CORNERS} starts per corner, got {corners}"
            )));
        }
        if corners > 0 && self.paper {
            return Err(Error::input(
                "angle corners: the paper's set-up has a single start",
            ));
        }
        self.problem.load.validate()
    }
}

fn default_alternatives() -> usize {
    5
}

fn default_alternative_percent() -> f64 {
    2.0
}

fn default_alternative_apart() -> [f64; 2] {
    [10.0, 5.0]
}

fn default_cluster_radius() -> f64 {
    0.05
}

fn default_refine() -> usize {
    3
}

fn default_hops() -> usize {
    24
}

fn default_hop_radius() -> f64 {
    0.1
}

fn default_hop_batch() -> usize {
    8
}

fn default_robust_builds() -> usize {
    256
}

fn default_robust_kappa() -> f64 {
    1.5
}

fn default_robust_rounds() -> usize {
    4
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn the_settings_read_as_one_flat_object_with_their_keys() {
        let o = OptimizeOptions::default();
        let v = serde_json::to_value(&o).unwrap();
        let keys: Vec<&str> = v.as_object().unwrap().keys().map(String::as_str).collect();
        for k in [
            "via",
            "limits",
            "load",
            "statics",
            "tolerance",
            "objective",
            "start",
            "starts",
            "seed",
            "max_evals",
            "screen_evals",
            "polish",
            "cluster_radius",
            "refine",
            "hops",
            "hop_radius",
            "hop_batch",
            "angle_corners",
            "solver",
            "solver_settings",
            "dense_dt",
            "max_dense_rounds",
            "certify",
            "robust_builds",
            "robust_kappa",
            "max_robust_rounds",
            "alternatives",
            "alternative_percent",
            "alternative_apart",
            "paper",
        ] {
            assert!(keys.contains(&k), "{k} missing from {keys:?}");
        }
        assert_eq!(keys.len(), 30, "{keys:?}");
        assert_eq!(v["starts"], 160);
        assert_eq!(v["via"], 11);
        assert_eq!(v["alternative_apart"], serde_json::json!([10.0, 5.0]));
        let back: OptimizeOptions = serde_json::from_value(v).unwrap();
        assert_eq!(back, o);
    }

    #[test]
    fn older_settings_without_the_later_keys_read_with_their_defaults() {
        let mut v = serde_json::to_value(OptimizeOptions::default()).unwrap();
        let m = v.as_object_mut().unwrap();
        for k in [
            "hops",
            "angle_corners",
            "robust_kappa",
            "alternatives",
            "certify",
            "tolerance",
        ] {
            m.remove(k);
        }
        m.insert("starts".into(), 7.into());
        let o: OptimizeOptions = serde_json::from_value(v).unwrap();
        assert_eq!(o.multistart.starts, 7);
        assert_eq!(o.multistart.hops, 24);
        assert_eq!(o.multistart.angle_corners, 0);
        assert_eq!(o.verification.robust_kappa, 1.5);
        assert_eq!(o.alternatives.count, 5);
        assert!(!o.verification.certify && o.problem.tolerance.is_none());
    }

    #[test]
    fn validation_refuses_what_cannot_run() {
        assert!(OptimizeOptions::default().validate().is_ok());
        let mut o = OptimizeOptions::default();
        o.problem.via = 1;
        assert!(o.validate().unwrap_err().to_string().contains("at least 2"));
        o.problem.via = MAX_VIA_POINTS + 1;
        assert!(o.validate().unwrap_err().to_string().contains("at most"));
        let o = OptimizeOptions::default().with_starts(0);
        assert!(o.validate().unwrap_err().to_string().contains("starts"));
        let o = OptimizeOptions::default().with_starts(MAX_STARTS + 1);
        assert!(o.validate().is_err());
        let mut o = OptimizeOptions::default();
        o.problem.load.force_n[2] = f64::NAN;
        assert!(o.validate().is_err());
        let mut o = OptimizeOptions::default();
        o.multistart.angle_corners = MAX_ANGLE_CORNERS;
        assert!(o.validate().is_ok());
        o.multistart.angle_corners = MAX_ANGLE_CORNERS + 1;
        assert!(o.validate().unwrap_err().to_string().contains("at most 64"));
        let mut o = OptimizeOptions::papers_setup(Geometry::preset("cf1").unwrap());
        o.multistart.angle_corners = 1;
        assert!(o
            .validate()
            .unwrap_err()
            .to_string()
            .contains("single start"));
    }

    #[test]
    fn the_papers_setup_is_one_start_from_its_layout() {
        let cf1 = Geometry::preset("cf1").unwrap();
        let o = OptimizeOptions::papers_setup(cf1);
        assert!(o.paper);
        assert_eq!(o.multistart.starts, 1);
        assert_eq!(o.multistart.start, cf1);
        let moved = o.started_from(Geometry::preset("cf0").unwrap(), 9);
        assert_eq!(moved.multistart.starts, 9);
        assert_ne!(moved.multistart.start, cf1);
        assert!(moved.paper);
    }
}
