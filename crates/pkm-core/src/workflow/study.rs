//! The paper's two-stage study (its Figure 6): stage 1 solves the 7-variable problem for every
//! exercise; the mobile platform (Rm, β_MD, β_MI) is then fixed to the median over the exercises,
//! rounded as the paper does; stage 2 solves the 4-variable problem for each exercise. Optionally
//! the shared mobile platform is itself optimized, so every exercise gets a feasible 4-variable
//! layout with the lowest summed objective.

use crate::certify::{certify, Certificate, CertifyOptions};
use crate::check::CheckOptions;
use crate::design::optimize::{optimize, OptimizeOptions, OptimizeOutcome};
use crate::design::space::DesignSpace;
use crate::error::{Error, Result};
use crate::feasibility::{Limits, Margins, Profile, Tolerance};
use crate::model::Model;
use crate::robot::{Geometry, MobilePlatform, Robot, DESIGN7_NAMES};
use crate::statics::ExternalLoad;
use crate::trajectory::Trajectory;
use rayon::prelude::*;
use serde::{Deserialize, Serialize};
use std::collections::HashMap;

/// How the shared mobile platform of stage 2 is chosen.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Serialize, Deserialize, schemars::JsonSchema)]
#[serde(rename_all = "snake_case")]
pub enum MobileRule {
    /// The paper's: median of the stage-1 values, rounded.
    Median,
    /// The median, and also a search over the rounded lattice for the platform that gives every
    /// exercise a feasible 4-variable layout with the lowest summed objective.
    Optimize,
}

/// A study file (TOML). Every key is optional.
#[derive(Debug, Clone, Default, Deserialize, Serialize, schemars::JsonSchema)]
#[serde(deny_unknown_fields)]
pub struct StudyFile {
    /// Exercises: built-in names or trajectory files (default tr1..tr8).
    pub exercises: Option<Vec<String>>,
    /// Via points p (default 11).
    pub via: Option<usize>,
    /// Starts per optimization (default 64).
    pub starts: Option<usize>,
    /// Sobol seed (default 1).
    pub seed: Option<u32>,
    /// External force on the platform (N, platform frame; default 45, 0, −45).
    #[serde(rename = "load_N")]
    pub load_n: Option<[f64; 3]>,
    /// Rounding of the median mobile platform.
    pub rounding: Option<RoundingFile>,
    /// Bounds of the 7 variables: `R = [lo, hi]` etc. (m, rad); missing ones keep the paper's.
    pub bounds: Option<HashMap<String, [f64; 2]>>,
    /// Feasibility profile: `paper` (default) or `lab`.
    pub profile: Option<String>,
    /// Margins on top of the profile.
    pub margins: Option<Margins>,
    /// Build tolerance `[mm, deg]`.
    pub tolerance: Option<[f64; 2]>,
    /// The buildable layouts added beside the paper's (profile, margins, tolerance).
    pub buildable: Option<BuildableFile>,
}

/// The rules of the buildable layouts in a study file.
#[derive(Debug, Clone, Default, Deserialize, Serialize, schemars::JsonSchema)]
#[serde(deny_unknown_fields)]
pub struct BuildableFile {
    /// Profile (default `lab`).
    pub profile: Option<String>,
    /// Margins (default none).
    pub margins: Option<Margins>,
    /// Build tolerance `[mm, deg]` (default `[1.0, 0.5]`).
    pub tolerance: Option<[f64; 2]>,
}

/// The rules a buildable layout is found under: a profile, margins and a build tolerance.
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize, schemars::JsonSchema)]
pub struct BuildableRule {
    /// The profile (default `lab`).
    pub profile: Profile,
    /// Margins on top of it.
    pub margins: Margins,
    /// The build tolerance (default ±1 mm, ±0.5°).
    pub tolerance: Tolerance,
}

impl Default for BuildableRule {
    fn default() -> Self {
        BuildableRule {
            profile: Profile::Lab,
            margins: Margins::default(),
            tolerance: Tolerance { mm: 1.0, deg: 0.5 },
        }
    }
}

/// Rounding steps of the median mobile platform.
#[derive(Debug, Clone, Copy, PartialEq, Deserialize, Serialize, schemars::JsonSchema)]
#[serde(deny_unknown_fields)]
pub struct RoundingFile {
    /// Step of Rm (mm); the paper's 10.
    #[serde(rename = "Rm_mm")]
    pub rm_mm: f64,
    /// Step of the angles (deg); the paper's 10.
    pub angle_deg: f64,
}

impl Default for RoundingFile {
    fn default() -> Self {
        RoundingFile {
            rm_mm: 10.0,
            angle_deg: 10.0,
        }
    }
}

impl MobileRule {
    /// The name (`median`, `optimize`).
    pub fn as_str(&self) -> &'static str {
        match self {
            MobileRule::Median => "median",
            MobileRule::Optimize => "optimize",
        }
    }
}

impl std::str::FromStr for MobileRule {
    type Err = Error;
    fn from_str(s: &str) -> Result<Self> {
        match s.trim().to_ascii_lowercase().as_str() {
            "median" => Ok(MobileRule::Median),
            "optimize" => Ok(MobileRule::Optimize),
            _ => Err(Error::input(format!(
                "unknown mobile-platform rule '{s}' (known: median, optimize)"
            ))),
        }
    }
}

/// The starts of the study's 7-variable stage (the 4-variable stage gets half, the 11-number
/// stage 3/16 and two at each corner of the anchor angles' box, the buildable layouts a
/// quarter, from the 7-variable answer). On Tr1-Tr8 every optimum of the study lies within
/// 0.5 % of the best of long runs (`examples/study_quality.rs`; the 7- and 4-variable ones
/// equal those of 160 starts, which took twice as long).
pub const DEFAULT_STUDY_STARTS: usize = 64;

/// The study's settings.
#[derive(Debug, Clone)]
pub struct StudySetup {
    /// The exercises.
    pub exercises: Vec<Trajectory>,
    /// Optimizer settings shared by all solves.
    pub options: OptimizeOptions,
    /// Bounds of the 7 variables.
    pub bounds7: Vec<(f64, f64)>,
    /// Rounding of the median.
    pub rounding: RoundingFile,
    /// The mobile-platform rule.
    pub mobile: MobileRule,
    /// The feasibility profile of both stages.
    pub profile: Profile,
    /// Margins on top of it.
    pub margins: Margins,
    /// Hold every actuator within the robot's capacity under any profile (the lab profile
    /// always does).
    pub capacity: bool,
    /// A build tolerance every layout must be robust to.
    pub tolerance: Option<Tolerance>,
    /// The buildable layouts added per exercise beside the paper's; none when the study itself
    /// is run under a tolerance.
    pub buildable: Option<BuildableRule>,
    /// A hole catalogue whose exact best layout is reported per exercise beside the optimized
    /// ones (default the lab's built catalogue); none: no catalogue row.
    pub catalogue: Option<crate::holes::Catalogue>,
    /// A wrench box every layout's force limits must hold for.
    pub wrench_box: Option<crate::wrench::WrenchBox>,
}

fn tolerance_of(v: [f64; 2], source: &str, key: &str) -> Result<Tolerance> {
    Tolerance::new(v[0], v[1]).map_err(|e| e.context(format!("{source}: {key}")))
}

impl StudySetup {
    /// Defaults (Tr1..Tr8, p = 11, 64 starts, the paper's load and bounds), then a study file,
    /// for the 3UPS-RPU.
    pub fn new(file: Option<(&str, &str)>, mobile: MobileRule) -> Result<Self> {
        StudySetup::new_for(&Robot::upv_3ups_rpu(), file, mobile)
    }

    /// [`StudySetup::new`] for a robot: its design bounds, its design start and its own
    /// catalogue of bored holes (every hole of its configurations).
    pub fn new_for(robot: &Robot, file: Option<(&str, &str)>, mobile: MobileRule) -> Result<Self> {
        let parsed: StudyFile = match file {
            Some((text, source)) => {
                let parsed: StudyFile =
                    toml::from_str(text).map_err(|e| crate::error::toml_error(text, source, &e))?;
                crate::error::check_toml_array_lengths(text, source, &parsed)?;
                parsed
            }
            None => StudyFile::default(),
        };
        let source = file.map_or("study", |f| f.1);
        let names = parsed
            .exercises
            .unwrap_or_else(|| (1..=8).map(|i| format!("tr{i}")).collect());
        if names.is_empty() {
            return Err(Error::input(format!(
                "{source}: exercises: the list is empty"
            )));
        }
        // Relative file names in a study file are relative to the file, not to the caller.
        let base_dir = file
            .and_then(|f| std::path::Path::new(f.1).parent())
            .filter(|d| !d.as_os_str().is_empty());
        let exercises = names
            .iter()
            .map(|n| {
                let relative = base_dir
                    .map(|d| d.join(n))
                    .filter(|p| crate::files::exists(p));
                match relative {
                    Some(p) if std::path::Path::new(n).is_relative() => {
                        Trajectory::resolve_for(&p.display().to_string(), robot)
                    }
                    _ => Trajectory::resolve_for(n, robot),
                }
                .map_err(|e| e.context(format!("{source}: exercises")))
            })
            .collect::<Result<Vec<_>>>()?;
        // The study accepts a layout only with its interval certificate.
        let mut options = OptimizeOptions::default().with_starts(DEFAULT_STUDY_STARTS);
        options.verification.certify = true;
        options.multistart.start = robot.design_start()?;
        if let Some(v) = parsed.via {
            if v < 2 {
                return Err(Error::input(format!(
                    "{source}: via: must be at least 2, got {v}"
                )));
            }
            options.problem.via = v;
        }
        if let Some(s) = parsed.starts {
            if !(1..=crate::design::MAX_STARTS).contains(&s) {
                return Err(Error::input(format!(
                    "{source}: starts: must be between 1 and {}, got {s}",
                    crate::design::MAX_STARTS
                )));
            }
            options.multistart.starts = s;
        }
        if let Some(s) = parsed.seed {
            options.multistart.seed = s;
        }
        if let Some(f) = parsed.load_n {
            if let Some(t) = exercises.iter().find(|t| t.force().is_some()) {
                return Err(Error::input(format!(
                    "{source}: load_N: exercise {} carries the patient's force, which replaces \
                     the constant load",
                    t.name()
                )));
            }
            options.problem.load = ExternalLoad {
                force_n: f,
                ..ExternalLoad::none()
            };
            options
                .problem
                .load
                .validate()
                .map_err(|e| e.context(format!("{source}: load_N")))?;
        }
        let rounding = parsed.rounding.unwrap_or_default();
        if !(rounding.rm_mm > 0.0 && rounding.angle_deg > 0.0) {
            return Err(Error::input(format!(
                "{source}: rounding: steps must be positive"
            )));
        }
        let mut bounds7 = robot.layouts.design7_bounds().to_vec();
        if let Some(b) = parsed.bounds {
            for (name, [lo, hi]) in b {
                let i = DESIGN7_NAMES
                    .iter()
                    .position(|n| *n == name)
                    .ok_or_else(|| {
                        Error::input(format!(
                            "{source}: bounds: unknown variable '{name}' (known: {})",
                            DESIGN7_NAMES.join(", ")
                        ))
                    })?;
                bounds7[i] = (lo, hi);
            }
            DesignSpace::seven()
                .with_bounds(bounds7.clone())
                .map_err(|e| Error::input(format!("{source}: {e}")))?;
        }
        let key = |prefix: &'static str| {
            let source = source.to_string();
            move |field: &str| format!("{source}: {prefix}{field}")
        };
        let profile = match &parsed.profile {
            Some(p) => p
                .parse()
                .map_err(|e: Error| e.context(format!("{source}: profile")))?,
            None => Profile::Paper,
        };
        let margins = parsed.margins.unwrap_or_default();
        margins.validate(&key("margins."))?;
        let tolerance = parsed
            .tolerance
            .map(|t| tolerance_of(t, source, "tolerance"))
            .transpose()?;
        let b = parsed.buildable.unwrap_or_default();
        let mut buildable = BuildableRule::default();
        if let Some(p) = &b.profile {
            buildable.profile = p
                .parse()
                .map_err(|e: Error| e.context(format!("{source}: buildable.profile")))?;
        }
        if let Some(m) = b.margins {
            m.validate(&key("buildable.margins."))?;
            buildable.margins = m;
        }
        if let Some(t) = b.tolerance {
            buildable.tolerance = tolerance_of(t, source, "buildable.tolerance")?;
        }
        Ok(StudySetup {
            exercises,
            options,
            bounds7,
            rounding,
            mobile,
            profile,
            margins,
            capacity: false,
            tolerance,
            buildable: Some(buildable),
            catalogue: Some(crate::holes::Catalogue::built_for(robot)),
            wrench_box: None,
        })
    }

    /// The 4-variable space of stage 2 for a mobile platform, with this study's base bounds.
    pub fn space4(&self, m: MobilePlatform) -> Result<DesignSpace> {
        DesignSpace::four(m).with_bounds7(&self.bounds7)
    }

    /// The 7-variable space of stage 1 (and of the buildable layouts), with this study's bounds.
    pub fn space7(&self) -> Result<DesignSpace> {
        DesignSpace::seven().with_bounds(self.bounds7.clone())
    }

    /// The 11-number space, with this study's bounds on the 7 variables.
    pub fn space11(&self) -> Result<DesignSpace> {
        DesignSpace::eleven().with_bounds7(&self.bounds7)
    }

    /// The optimizer options of the buildable layouts (7 variables): the buildable rule's
    /// profile, margins and tolerance with the study's load and wrench box; none when the study
    /// adds no buildable layouts. The starts are the study's.
    pub fn buildable_options(&self, robot: &Robot) -> Result<Option<OptimizeOptions>> {
        let Some(rule) = self.buildable_rule() else {
            return Ok(None);
        };
        let mut opts = self.options.clone();
        let mut limits = buildable_limits(robot, &rule)?;
        limits.wrench_box = self.wrench_box.clone();
        opts.problem.limits = Some(limits);
        opts.problem.tolerance = Some(rule.tolerance);
        Ok(Some(opts))
    }

    /// The settings as recorded in `results.json`.
    pub fn settings(&self, robot: &Robot) -> Result<StudySettings> {
        Ok(StudySettings {
            exercises: self
                .exercises
                .iter()
                .map(|t| t.name().to_string())
                .collect(),
            options: self.options_for(robot)?,
            bounds7: self.bounds7.clone(),
            rounding: self.rounding,
            mobile: self.mobile,
            buildable: self.buildable_rule(),
            catalogue: self.catalogue.as_ref().map(|c| c.name.clone()),
        })
    }

    /// The optimizer options of both stages: the study's, with its limits and tolerance.
    pub fn options_for(&self, robot: &Robot) -> Result<OptimizeOptions> {
        let mut limits = Limits::profile(robot, self.profile).with_margins(self.margins)?;
        if self.capacity {
            limits.capacity_n = robot.actuators.as_ref().map(|a| a.capacity_n);
        }
        limits.wrench_box = self.wrench_box.clone();
        let mut options = self.options.clone();
        options.problem.limits = Some(limits);
        options.problem.tolerance = self.tolerance;
        Ok(options)
    }

    /// The buildable rule, unless the study itself already runs under a tolerance.
    fn buildable_rule(&self) -> Option<BuildableRule> {
        self.buildable.filter(|_| self.tolerance.is_none())
    }
}

/// What a study ran with, recorded beside its results so the file alone says how to reproduce
/// them.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize, schemars::JsonSchema)]
pub struct StudySettings {
    /// The exercises, by name.
    pub exercises: Vec<String>,
    /// Optimizer settings shared by all solves (load, via points, starts, seed, solver, ...).
    pub options: OptimizeOptions,
    /// Bounds of the 7 variables (m, rad).
    pub bounds7: Vec<(f64, f64)>,
    /// Rounding of the median mobile platform.
    pub rounding: RoundingFile,
    /// The mobile-platform rule.
    pub mobile: MobileRule,
    /// The rule of the buildable layouts, when they were added.
    #[serde(default)]
    pub buildable: Option<BuildableRule>,
    /// The hole catalogue searched per exercise, when one was.
    #[serde(default)]
    pub catalogue: Option<String>,
}

/// One exercise's results.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize, schemars::JsonSchema)]
pub struct ExerciseResult {
    /// Stage 1.
    #[serde(rename = "7v")]
    pub seven: OptimizeOutcome,
    /// Stage 2 with the median mobile platform.
    #[serde(rename = "4v")]
    pub four: OptimizeOutcome,
    /// Stage 2 with the optimized mobile platform (with `MobileRule::Optimize`).
    #[serde(
        rename = "4v_optimized_mobile",
        default,
        skip_serializing_if = "Option::is_none"
    )]
    pub four_optimized: Option<OptimizeOutcome>,
    /// All 11 numbers free, started from the 7-variable answer (never above it).
    #[serde(rename = "11v", default, skip_serializing_if = "Option::is_none")]
    pub eleven: Option<OptimizeOutcome>,
    /// The buildable layout (7 variables, the buildable rule), when the study adds one.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub buildable: Option<OptimizeOutcome>,
    /// The exact best layout of the study's hole catalogue under the study's limits (nominal
    /// builds), when the study searches one (`pkm holes`).
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub catalogue: Option<crate::holes::HoleSearch>,
    /// The interval certificate of the catalogue's best layout, when there is one; none for a
    /// layout a sampled build already refutes (see `catalogue_builds`).
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub catalogue_certificate: Option<Certificate>,
    /// The sampled builds of the catalogue's best layout within the study's tolerance (the
    /// sensitivity corners and the quasi-random builds the optimizer verifies its answers on),
    /// when the study runs under one.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub catalogue_builds: Option<crate::check::ToleranceReport>,
}

impl ExerciseResult {
    /// The cost of robustness: the buildable layout's Σ F² over the 7-variable optimum's, in %.
    pub fn robustness_cost_percent(&self) -> Option<f64> {
        let b = self.buildable.as_ref().filter(|b| b.usable())?;
        self.seven
            .usable()
            .then(|| 100.0 * (b.objective_n2 / self.seven.objective_n2 - 1.0))
    }

    /// The layout to use: the 4-variable one when usable, else the 7-variable fallback (marked
    /// `true`), else none.
    pub fn chosen(&self) -> Option<(&OptimizeOutcome, bool)> {
        if self.four.usable() {
            Some((&self.four, false))
        } else if self.seven.usable() {
            Some((&self.seven, true))
        } else {
            None
        }
    }
}

/// A shared mobile platform and how it was found.
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize, schemars::JsonSchema)]
pub struct MobileChoice {
    /// Rm (m).
    #[serde(rename = "Rm_m")]
    pub rm_m: f64,
    /// β_MD (deg).
    #[serde(rename = "beta_MD_deg")]
    pub beta_md_deg: f64,
    /// β_MI (deg).
    #[serde(rename = "beta_MI_deg")]
    pub beta_mi_deg: f64,
    /// Before rounding (median rule), m and deg.
    pub unrounded: [f64; 3],
}

impl MobileChoice {
    /// As the model's type (m, rad).
    pub fn platform(&self) -> MobilePlatform {
        MobilePlatform {
            platform_radius: self.rm_m,
            beta_md: self.beta_md_deg.to_radians(),
            beta_mi: self.beta_mi_deg.to_radians(),
        }
    }
}

/// The whole study; serialized as `results.json`:
/// `{"exercises": {"tr1": {"7v": .., "4v": ..}, ..}, "median_mobile": .., ...}`.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize, schemars::JsonSchema)]
pub struct StudyResults {
    /// Per exercise, in order (a JSON object keyed by exercise name, in this order).
    #[schemars(with = "std::collections::HashMap<String, ExerciseResult>")]
    #[serde(with = "ordered_map")]
    pub exercises: Vec<(String, ExerciseResult)>,
    /// The median rule's mobile platform.
    pub median_mobile: MobileChoice,
    /// The optimized mobile platform, with `MobileRule::Optimize`.
    pub optimized_mobile: Option<MobileChoice>,
    /// Wall-clock time (s).
    pub seconds: f64,
    /// The settings the study ran with.
    pub settings: StudySettings,
}

/// A list of (name, value) pairs as a JSON object that keeps its order both ways.
mod ordered_map {
    use serde::de::{MapAccess, Visitor};
    use serde::ser::SerializeMap;
    use serde::{Deserialize, Deserializer, Serialize, Serializer};
    use std::fmt;
    use std::marker::PhantomData;

    pub fn serialize<S: Serializer, V: Serialize>(
        v: &[(String, V)],
        s: S,
    ) -> Result<S::Ok, S::Error> {
        let mut m = s.serialize_map(Some(v.len()))?;
        for (k, x) in v {
            m.serialize_entry(k, x)?;
        }
        m.end()
    }

    pub fn deserialize<'de, D: Deserializer<'de>, V: Deserialize<'de>>(
        d: D,
    ) -> Result<Vec<(String, V)>, D::Error> {
        struct Pairs<V>(PhantomData<V>);
        impl<'de, V: Deserialize<'de>> Visitor<'de> for Pairs<V> {
            type Value = Vec<(String, V)>;
            fn expecting(&self, f: &mut fmt::Formatter) -> fmt::Result {
                f.write_str("an object keyed by exercise name")
            }
            fn visit_map<A: MapAccess<'de>>(self, mut a: A) -> Result<Self::Value, A::Error> {
                let mut out = Vec::new();
                while let Some((k, v)) = a.next_entry()? {
                    out.push((k, v));
                }
                Ok(out)
            }
        }
        d.deserialize_map(Pairs(PhantomData))
    }
}

fn median(mut v: Vec<f64>) -> f64 {
    v.sort_by(f64::total_cmp);
    let n = v.len();
    if n % 2 == 1 {
        v[n / 2]
    } else {
        0.5 * (v[n / 2 - 1] + v[n / 2])
    }
}

fn round_to(v: f64, step: f64) -> f64 {
    (v / step).round() * step
}

/// The score of a shared mobile platform, compared in order: infeasible exercises, their summed
/// worst violation (so the search can walk towards feasibility), summed objective (N²).
type MobileScore = (usize, f64, f64);

/// A 7-variable outcome as an 11-number one (the same layout and verdict).
fn as_eleven(o: &OptimizeOutcome, space: &DesignSpace) -> Result<OptimizeOutcome> {
    let mut e = o.clone();
    e.x = space.project(&o.geometry)?;
    e.variables = space.names().iter().map(|s| s.to_string()).collect();
    e.space = space.clone();
    Ok(e)
}

/// The mobile platform (Rm, β_MD, β_MI) of a layout in the paper's family: r1 and α2, α3.
fn mobile_of(g: &Geometry) -> (f64, f64, f64) {
    (g.platform_radius[0], g.alpha2, g.alpha3)
}

/// The limits of the buildable column: its profile and margins, without the actuator capacity
/// the lab profile adds. Certifying force enclosures over every build of the tolerance box made
/// the default study about ten times slower; the column's dense check still reports each limb's
/// capacity headroom.
fn buildable_limits(robot: &Robot, rule: &BuildableRule) -> Result<Limits> {
    let mut limits = Limits::profile(robot, rule.profile).with_margins(rule.margins)?;
    limits.capacity_n = None;
    Ok(limits)
}

/// Starts at each corner of the anchor angles' box in the study's 11-number stage
/// ([`crate::design::MultistartSettings::angle_corners`]).
pub const ELEVEN_ANGLE_CORNER_STARTS: usize = 2;

/// The box budget of the certificate over builds of a catalogue layout in the study (see
/// [`run_study`]): seconds of proof; the default of `pkm certify` is 40 times more.
pub const STUDY_BUILD_CERTIFICATE_BOXES: usize = 50_000;

/// Where a study is: the stage it runs and how much of that stage's work is done. Each
/// stage's `total` is known when the stage begins (the starts its searches solve, or the
/// searches themselves) and `done` never exceeds it; a stage ends at `done == total`.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Serialize, Deserialize, schemars::JsonSchema)]
pub struct StudyProgress {
    /// The stage: `7 variables`, `4 variables`, `7 variables again`, `11 numbers`, `mobile
    /// platform`, `4 variables on the optimized platform`, `buildable`, `catalogue`.
    pub stage: &'static str,
    /// Work done in this stage.
    pub done: usize,
    /// The stage's whole work.
    pub total: usize,
}

/// A stage's counter: reported at its start, at each step, and completed at its end.
struct Stage<'a> {
    name: &'static str,
    total: usize,
    done: std::sync::atomic::AtomicUsize,
    report: &'a (dyn Fn(StudyProgress) + Sync),
}

impl<'a> Stage<'a> {
    fn begin(
        name: &'static str,
        total: usize,
        report: &'a (dyn Fn(StudyProgress) + Sync),
    ) -> Stage<'a> {
        report(StudyProgress {
            stage: name,
            done: 0,
            total,
        });
        Stage {
            name,
            total,
            done: std::sync::atomic::AtomicUsize::new(0),
            report,
        }
    }

    fn step(&self) {
        let d = self.done.fetch_add(1, std::sync::atomic::Ordering::Relaxed) + 1;
        if d <= self.total {
            (self.report)(StudyProgress {
                stage: self.name,
                done: d,
                total: self.total,
            });
        }
    }

    /// The stage is over: its bar ends full even when a search stopped early.
    fn end(self) {
        if self.done.load(std::sync::atomic::Ordering::Relaxed) < self.total {
            (self.report)(StudyProgress {
                stage: self.name,
                done: self.total,
                total: self.total,
            });
        }
    }
}

/// The starts one search solves (each calls its progress once): the start layout and the
/// Sobol points, and the starts at the anchor angles' corners.
fn starts_of(space: &DesignSpace, o: &OptimizeOptions) -> usize {
    o.multistart.starts.max(1) + space.angle_corner_count() * o.multistart.angle_corners
}

/// Run the study; `progress` is told each stage's work as it goes (for a progress bar).
pub fn run_study(
    robot: &Robot,
    setup: &StudySetup,
    progress: &(dyn Fn(StudyProgress) + Sync),
) -> Result<StudyResults> {
    let clock = std::time::Instant::now();
    if setup.exercises.is_empty() {
        return Err(Error::input("study: no exercises"));
    }
    let n = setup.exercises.len();
    let seven = setup.space7()?;
    let options = setup.options_for(robot)?;
    // Exercises are solved side by side: each search is parallel inside, but its serial
    // stretches (polishing the last basins, dense verification, the certificate) would leave
    // a core idle.
    let stage = Stage::begin("7 variables", n * starts_of(&seven, &options), progress);
    let stage1: Vec<OptimizeOutcome> = setup
        .exercises
        .par_iter()
        .map(|t| optimize(robot, t, &seven, &options, &|| stage.step()))
        .collect::<Result<_>>()?;
    stage.end();
    // The median over the exercises whose 7-variable layout is usable (all of them, if none).
    let usable: Vec<&OptimizeOutcome> = {
        let ok: Vec<&OptimizeOutcome> = stage1.iter().filter(|o| o.usable()).collect();
        if ok.is_empty() {
            stage1.iter().collect()
        } else {
            ok
        }
    };
    let mobiles: Vec<(f64, f64, f64)> = usable.iter().map(|o| mobile_of(&o.geometry)).collect();
    let raw = [
        median(mobiles.iter().map(|m| m.0).collect()),
        median(mobiles.iter().map(|m| m.1.to_degrees()).collect()),
        median(mobiles.iter().map(|m| m.2.to_degrees()).collect()),
    ];
    let clamp_to = |v: f64, i: usize, deg: bool| {
        let (lo, hi) = setup.bounds7[i];
        let (lo, hi) = if deg {
            (lo.to_degrees(), hi.to_degrees())
        } else {
            (lo, hi)
        };
        v.clamp(lo, hi)
    };
    let r = setup.rounding;
    let median_mobile = MobileChoice {
        rm_m: clamp_to(round_to(raw[0] * 1e3, r.rm_mm) / 1e3, 1, false),
        beta_md_deg: clamp_to(round_to(raw[1], r.angle_deg), 5, true),
        beta_mi_deg: clamp_to(round_to(raw[2], r.angle_deg), 6, true),
        unrounded: raw,
    };
    let stage2 = |m: &MobileChoice,
                  opts: &OptimizeOptions,
                  step: &(dyn Fn() + Sync)|
     -> Result<Vec<OptimizeOutcome>> {
        let space = setup.space4(m.platform())?;
        setup
            .exercises
            .par_iter()
            .map(|t| optimize(robot, t, &space, opts, step))
            .collect()
    };
    // Four variables need fewer starts than seven: half of them.
    let options4 = options.with_starts((options.multistart.starts / 2).max(1));
    let space4 = setup.space4(median_mobile.platform())?;
    let stage = Stage::begin("4 variables", n * starts_of(&space4, &options4), progress);
    let mut four = stage2(&median_mobile, &options4, &|| stage.step())?;
    stage.end();
    // The 4-variable family lies inside the 7-variable one: a 4-variable answer below the
    // 7-variable one means stage 1 missed it, so stage 1 is solved again from there.
    let mut stage1 = stage1;
    let again_for: Vec<usize> = (0..n)
        .filter(|&i| {
            four[i].usable()
                && (!stage1[i].usable() || four[i].objective_value < stage1[i].objective_value)
        })
        .collect();
    let one_start = options.with_starts(1);
    let stage = Stage::begin(
        "7 variables again",
        again_for.len() * starts_of(&seven, &one_start),
        progress,
    );
    for (i, t) in setup.exercises.iter().enumerate() {
        if again_for.contains(&i) {
            let from4 = options.started_from(four[i].geometry, 1);
            let again = optimize(robot, t, &seven, &from4, &|| stage.step())?;
            if again.usable()
                && (!stage1[i].usable() || again.objective_value < stage1[i].objective_value)
            {
                stage1[i] = again;
            }
        }
    }
    stage.end();
    // All 11 numbers, from each 7-variable answer: never above it.
    let eleven_space = setup.space11()?;
    let eleven_options = |start: Geometry| {
        // Warm-started from the 7-variable answer with 3/16 of the starts and two starts at
        // each corner of the anchor angles' box, screened with 40 evaluations; 8 polished,
        // 8 hops. The best 11-number layouts of Tr1 and Tr2 lie in narrow basins (most
        // numbers at their bounds) that uniform starts reach rarely (3 of 512 each); the
        // corners reach Tr1's in 7 seeds of 10 where 24 uniform starts did in 2, for a
        // fifth more evaluations (BENCHMARKS.md).
        let mut from7 = options.started_from(start, (options.multistart.starts * 3 / 16).max(1));
        from7.multistart.angle_corners = ELEVEN_ANGLE_CORNER_STARTS;
        from7.multistart.screen_evals = from7.multistart.screen_evals.min(40);
        from7.multistart.polish = from7.multistart.polish.min(8);
        from7.multistart.hops = from7.multistart.hops.min(8);
        from7
    };
    let stage = Stage::begin(
        "11 numbers",
        n * starts_of(&eleven_space, &eleven_options(stage1[0].geometry)),
        progress,
    );
    let eleven: Vec<OptimizeOutcome> = setup
        .exercises
        .par_iter()
        .enumerate()
        .map(|(i, t)| {
            let from7 = eleven_options(stage1[i].geometry);
            let o = optimize(robot, t, &eleven_space, &from7, &|| stage.step())?;
            Ok(
                if stage1[i].usable()
                    && !(o.usable() && o.objective_value <= stage1[i].objective_value)
                {
                    // The 7-variable layout is an 11-number layout too.
                    as_eleven(&stage1[i], &eleven_space)?
                } else {
                    o
                },
            )
        })
        .collect::<Result<_>>()?;
    stage.end();
    four.shrink_to_fit();
    let (optimized_mobile, four_optimized) = match setup.mobile {
        MobileRule::Median => (None, None),
        MobileRule::Optimize => {
            let best = search_mobile(setup, &options, &stage1, &median_mobile, &stage2, progress)?;
            let space = setup.space4(best.platform())?;
            let stage = Stage::begin(
                "4 variables on the optimized platform",
                n * starts_of(&space, &options4),
                progress,
            );
            let outcomes = stage2(&best, &options4, &|| stage.step())?;
            stage.end();
            (Some(best), Some(outcomes))
        }
    };
    let buildable: Option<Vec<OptimizeOutcome>> = match setup.buildable_options(robot)? {
        None => None,
        Some(opts) => {
            // A quarter of the starts, from the exercise's 7-variable answer: the buildable
            // column is a companion of the paper's, and each robust answer is verified on its
            // builds (from the design start instead, Tr1's ended 6.7 % above its best).
            let starts = (setup.options.multistart.starts / 4).max(1);
            let stage = Stage::begin(
                "buildable",
                n * starts_of(&seven, &opts.with_starts(starts)),
                progress,
            );
            let outcomes = setup
                .exercises
                .par_iter()
                .zip(&stage1)
                .map(|(t, s1)| {
                    let from7 = opts.started_from(s1.geometry, starts);
                    optimize(robot, t, &seven, &from7, &|| stage.step())
                })
                .collect::<Result<_>>()?;
            stage.end();
            Some(outcomes)
        }
    };
    type CatalogueRow = (
        crate::holes::HoleSearch,
        Option<Certificate>,
        Option<crate::check::ToleranceReport>,
    );
    let catalogue: Option<Vec<CatalogueRow>> = match &setup.catalogue {
        None => None,
        Some(c) => {
            let robot = std::sync::Arc::new(robot.clone());
            let o = setup.options_for(&robot)?;
            let opts = crate::holes::HoleOptions {
                limits: o
                    .problem
                    .limits
                    .clone()
                    .unwrap_or_else(|| Limits::of(&robot)),
                load: o.problem.load,
                statics: o.problem.statics,
                grid: o.verification.dense_grid(),
                via: o.problem.via,
                ranking: 0,
                max_examined: crate::holes::DEFAULT_MAX_EXAMINED,
                // The row reports the best layout alone.
                best_only: true,
            };
            let stage = Stage::begin("catalogue", n, progress);
            let rows = setup
                .exercises
                .par_iter()
                .map(|t| {
                    let found = crate::holes::search(&robot, c, t, &opts, &|_, _| {})?;
                    let best = found
                        .best
                        .as_ref()
                        .map(|b| Model::new(robot.clone(), b.geometry))
                        .transpose()?;
                    let check = CheckOptions {
                        load: o.problem.load,
                        statics: o.problem.statics,
                        limits: opts.limits.clone(),
                    };
                    // Under a tolerance the builds are sampled first, as for the
                    // optimized layouts: a failing build is the refutation, and a box
                    // search would spend its whole budget to say so again.
                    let builds = match (&best, o.problem.tolerance) {
                        (Some(model), Some(tol)) => Some(crate::check::check_builds(
                            model,
                            t,
                            &o.verification.dense_grid().sample(t)?,
                            &check,
                            &tol,
                            o.verification.robust_builds,
                            o.multistart.seed,
                        )?),
                        _ => None,
                    };
                    let refuted = builds.as_ref().is_some_and(|b| !b.robust);
                    let certificate = match best {
                        Some(model) if o.verification.certify && !refuted => {
                            let mut c = CertifyOptions::new(check);
                            c.tolerance = o.problem.tolerance;
                            // The catalogue's best was chosen on the nominal layout:
                            // over builds its proof gets the study's budget, beyond
                            // which it is undecided (`pkm certify --boxes` goes on).
                            if c.tolerance.is_some() {
                                c.max_boxes = STUDY_BUILD_CERTIFICATE_BOXES;
                            }
                            Some(certify(&model, t, &c)?)
                        }
                        _ => None,
                    };
                    stage.step();
                    Ok((found, certificate, builds))
                })
                .collect::<Result<Vec<_>>>()?;
            stage.end();
            Some(rows)
        }
    };
    let exercises = setup
        .exercises
        .iter()
        .enumerate()
        .map(|(i, t)| {
            (
                t.name().to_string(),
                ExerciseResult {
                    seven: stage1[i].clone(),
                    four: four[i].clone(),
                    four_optimized: four_optimized.as_ref().map(|f| f[i].clone()),
                    eleven: Some(eleven[i].clone()),
                    buildable: buildable.as_ref().map(|b| b[i].clone()),
                    catalogue: catalogue.as_ref().map(|c| c[i].0.clone()),
                    catalogue_certificate: catalogue.as_ref().and_then(|c| c[i].1.clone()),
                    catalogue_builds: catalogue.as_ref().and_then(|c| c[i].2.clone()),
                },
            )
        })
        .collect();
    Ok(StudyResults {
        exercises,
        median_mobile,
        optimized_mobile,
        seconds: clock.elapsed().as_secs_f64(),
        settings: setup.settings(robot)?,
    })
}

/// The 4-variable stage on a mobile platform, with the options and the progress step given.
type Stage2<'a> = dyn Fn(&MobileChoice, &OptimizeOptions, &(dyn Fn() + Sync)) -> Result<Vec<OptimizeOutcome>>
    + 'a;

/// Pattern search over the rounded lattice of (Rm, β_MD, β_MI), from the median and from every
/// exercise's own stage-1 platform, minimizing (infeasible exercises, Σ objective) with cheaper
/// inner solves (a quarter of the starts).
fn search_mobile(
    setup: &StudySetup,
    options: &OptimizeOptions,
    stage1: &[OptimizeOutcome],
    median_mobile: &MobileChoice,
    stage2: &Stage2,
    progress: &(dyn Fn(StudyProgress) + Sync),
) -> Result<MobileChoice> {
    let r = setup.rounding;
    let mut inner = options.clone();
    inner.multistart.starts = (options.multistart.starts / 4).max(4);
    let lattice = |rm_mm: f64, md: f64, mi: f64| -> MobileChoice {
        let b = &setup.bounds7;
        MobileChoice {
            rm_m: round_to(rm_mm, r.rm_mm).clamp(b[1].0 * 1e3, b[1].1 * 1e3) / 1e3,
            beta_md_deg: round_to(md, r.angle_deg).clamp(b[5].0.to_degrees(), b[5].1.to_degrees()),
            beta_mi_deg: round_to(mi, r.angle_deg).clamp(b[6].0.to_degrees(), b[6].1.to_degrees()),
            unrounded: [rm_mm / 1e3, md, mi],
        }
    };
    let key = |m: &MobileChoice| {
        (
            (m.rm_m * 1e6).round() as i64,
            (m.beta_md_deg * 1e6).round() as i64,
            (m.beta_mi_deg * 1e6).round() as i64,
        )
    };
    let mut scores: HashMap<(i64, i64, i64), MobileScore> = HashMap::new();
    let mut score = |m: &MobileChoice| -> Result<MobileScore> {
        if let Some(s) = scores.get(&key(m)) {
            return Ok(*s);
        }
        let outcomes = stage2(m, &inner, &|| {})?;
        let infeasible = outcomes.iter().filter(|o| !o.usable()).count();
        let violation: f64 = outcomes
            .iter()
            .filter(|o| !o.usable())
            .map(|o| o.violations.iter().map(|v| -v.value).fold(1e-9, f64::max))
            .sum();
        let total: f64 = outcomes
            .iter()
            .filter(|o| o.usable())
            .map(|o| o.objective_value)
            .sum();
        let s = (infeasible, violation, total);
        scores.insert(key(m), s);
        Ok(s)
    };
    let better = |a: MobileScore, b: MobileScore| {
        a.0 < b.0 || (a.0 == b.0 && (a.1 < b.1 || (a.1 == b.1 && a.2 < b.2)))
    };
    let mut candidates = vec![*median_mobile];
    // The median with the smallest platform: short lateral limbs are the usual obstacle.
    candidates.push(lattice(
        setup.bounds7[1].0 * 1e3,
        median_mobile.beta_md_deg,
        median_mobile.beta_mi_deg,
    ));
    for o in stage1.iter().filter(|o| o.usable()) {
        let (rm, md, mi) = mobile_of(&o.geometry);
        candidates.push(lattice(rm * 1e3, md.to_degrees(), mi.to_degrees()));
    }
    // Progress in platforms scored: the candidates, then each round's six moves.
    let stage = Stage::begin("mobile platform", candidates.len(), progress);
    let mut best = candidates[0];
    let mut best_score = score(&best)?;
    stage.step();
    for c in &candidates[1..] {
        let s = score(c)?;
        stage.step();
        if better(s, best_score) {
            best = *c;
            best_score = s;
        }
    }
    stage.end();
    // Coordinate moves of one lattice step until none improves.
    for round in 0..40 {
        let stage = Stage::begin(
            if round == 0 {
                "mobile platform, moves"
            } else {
                "mobile platform, more moves"
            },
            6,
            progress,
        );
        let mut improved = false;
        let base = best;
        let rm = base.rm_m * 1e3;
        let (md, mi) = (base.beta_md_deg, base.beta_mi_deg);
        let moves = [
            (r.rm_mm, 0.0, 0.0),
            (-r.rm_mm, 0.0, 0.0),
            (0.0, r.angle_deg, 0.0),
            (0.0, -r.angle_deg, 0.0),
            (0.0, 0.0, r.angle_deg),
            (0.0, 0.0, -r.angle_deg),
        ];
        for (a, b, c) in moves {
            let m = lattice(rm + a, md + b, mi + c);
            let s = score(&m)?;
            stage.step();
            if better(s, best_score) {
                best = m;
                best_score = s;
                improved = true;
            }
        }
        stage.end();
        if !improved {
            break;
        }
    }
    Ok(best)
}

impl StudyResults {
    /// True when every exercise has a usable layout (4-variable, or its 7-variable fallback).
    pub fn every_exercise_served(&self) -> bool {
        self.exercises.iter().all(|(_, e)| e.chosen().is_some())
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn each_stage_of_the_study_counts_to_its_total_exactly() {
        // Two exercises, the buildable column and the catalogue: every search's starts are
        // counted before it runs, and its progress calls reach that count, never beyond.
        let text = "exercises = [\"tr1\", \"tr3\"]\nstarts = 8\n";
        let setup = StudySetup::new(Some((text, "small.toml")), MobileRule::Median).unwrap();
        let robot = Robot::upv_3ups_rpu();
        let events = std::sync::Mutex::new(Vec::new());
        run_study(&robot, &setup, &|p| events.lock().unwrap().push(p)).unwrap();
        let events = events.into_inner().unwrap();
        let mut stages: Vec<&str> = Vec::new();
        for e in &events {
            if stages.last() != Some(&e.stage) {
                stages.push(e.stage);
            }
        }
        assert_eq!(
            stages[..4],
            [
                "7 variables",
                "4 variables",
                "7 variables again",
                "11 numbers"
            ]
        );
        for stage in &stages {
            let of: Vec<&StudyProgress> = events.iter().filter(|e| e.stage == *stage).collect();
            let total = of[0].total;
            assert!(
                of.iter().all(|e| e.total == total && e.done <= total),
                "{stage}"
            );
            assert_eq!(of[0].done, 0, "{stage} begins at 0");
            // Every step reported once, 1..=total: the count made beforehand was exact.
            let mut done: Vec<usize> = of[1..].iter().map(|e| e.done).collect();
            done.sort_unstable();
            assert_eq!(done, (1..=total).collect::<Vec<_>>(), "{stage}");
        }
        // 7 variables: 8 starts per exercise (no corners); 4 variables: half; 11 numbers:
        // 3/16 of them and 2 at each of the 16 angle corners.
        let total = |stage: &str| events.iter().find(|e| e.stage == stage).unwrap().total;
        assert_eq!(total("7 variables"), 16);
        assert_eq!(total("4 variables"), 8);
        assert_eq!(total("11 numbers"), 2 * (1 + 16 * 2));
    }

    #[test]
    fn a_small_study_round_trips_and_reads_layouts_by_name() {
        let text = "exercises = [\"tr1\", \"tr3\"]\nstarts = 8\n";
        let setup = StudySetup::new(Some((text, "small.toml")), MobileRule::Median).unwrap();
        let robot = Robot::upv_3ups_rpu();
        let r = run_study(&robot, &setup, &|_| {}).unwrap();
        assert_eq!(r.exercises.len(), 2);
        assert!(r.every_exercise_served());
        for (_, e) in &r.exercises {
            let (o, _) = e.chosen().unwrap();
            assert!(o.usable() && o.check.feasible);
            assert!(o.start_index < o.starts);
            assert!(matches!(
                o.status,
                crate::design::SolveStatus::Converged
                    | crate::design::SolveStatus::LineSearchFailure
            ));
        }
        // The median platform is the median of the 7-variable layouts' r1, α2, α3, rounded.
        let rms: Vec<f64> = r
            .exercises
            .iter()
            .map(|(_, e)| e.seven.geometry.platform_radius[0])
            .collect();
        assert!((r.median_mobile.unrounded[0] - 0.5 * (rms[0] + rms[1])).abs() < 1e-12);
        assert_eq!((r.median_mobile.rm_m * 1e3).round() % 10.0, 0.0);
        let json = serde_json::to_string(&r).unwrap();
        let v: serde_json::Value = serde_json::from_str(&json).unwrap();
        assert!(v["exercises"]["tr1"]["7v"]["objective_N2"].is_number());
        assert_eq!(v["settings"]["options"]["starts"], 8);
        let back: StudyResults = serde_json::from_str(&json).unwrap();
        assert_eq!(back, r);
        assert_eq!(back.exercises[0].0, "tr1");
        // Every layout reports its margins; a buildable layout is robust and lab-clean.
        for (_, e) in &r.exercises {
            let b = e.buildable.as_ref().unwrap();
            if b.usable() {
                let t = b.tolerance.as_ref().unwrap();
                assert!(t.robust && t.builds_checked > 256, "{t:?}");
                assert!(!b.margins().lab_flagged());
                assert!(b.margins().stroke_mm.iter().all(|m| *m >= 0.0));
            }
        }
    }

    #[test]
    fn study_setups_are_checked() {
        let e =
            StudySetup::new(Some(("exercises = []\n", "s.toml")), MobileRule::Median).unwrap_err();
        assert!(e.to_string().contains("empty"), "{e}");
        let mut setup = StudySetup::new(None, MobileRule::Median).unwrap();
        setup.exercises.clear();
        let e = run_study(&Robot::upv_3ups_rpu(), &setup, &|_| {}).unwrap_err();
        assert!(e.to_string().contains("no exercises"), "{e}");
        assert_eq!(
            "optimize".parse::<MobileRule>().unwrap(),
            MobileRule::Optimize
        );
        assert!("best".parse::<MobileRule>().is_err());
    }
}
