//! The arguments and helpers every command shares: the layout (`ModelArgs`), the exercise, the
//! time grid, the load and the limits as flags mapped into the requests' parts, and the output
//! (`--print-request`, JSON, text). Command files use this module and the core, never the
//! dispatcher (`cli/mod.rs`) or each other.

use clap::Args;
use pkm_core::check::CheckOptions;
use pkm_core::error::{Error, Result};
use pkm_core::feasibility::{Limits, Profile};
use pkm_core::model::Model;
use pkm_core::request::*;
use pkm_core::robot::{parse_list, Geometry, JointLimitsChoice, LayoutChanges, Robot};
use pkm_core::statics::{ExternalLoad, StaticsOptions};
use pkm_core::trajectory::*;
use std::path::PathBuf;

/// Set by `--print-request` (the dispatcher): commands print their request instead of running
/// it.
pub(crate) fn ask_to_print_requests() {
    PRINT_REQUEST.store(true, std::sync::atomic::Ordering::Relaxed);
}

/// The robot and its joint limits: every command takes them, before or after its name.
#[derive(Debug, Args, Clone)]
pub struct RobotArgs {
    /// Robot description: a preset (upv-3ups-rpu, the paper's; upv-5p, the lab's second
    /// prototype) or a TOML file.
    #[arg(
        long,
        global = true,
        default_value = "upv-3ups-rpu",
        value_name = "PRESET|FILE"
    )]
    pub robot: String,
    /// Joint-angle limits: `paper` (45°, default), `lab` (38° limbs 1-3, 90° limb 4) or four
    /// numbers in degrees.
    #[arg(
        long,
        global = true,
        value_name = "paper|lab|A,B,C,D",
        allow_hyphen_values = true,
        value_parser = parsed::<JointLimitsChoice>
    )]
    pub joint_limits: Option<JointLimitsChoice>,
}

/// The anchor layout: only the commands that read one take these (after their name; before it
/// too, `pkm --geometry cf0 check …`, refused by the commands that do not read a layout).
#[derive(Debug, Args, Clone, Default)]
pub struct LayoutArgs {
    /// Anchor layout preset of the robot: cf0..cf8 on the 3UPS-RPU (`original` = cf0), cf1..cf8
    /// on upv-5p. Default cf1, the lab's.
    #[arg(long, value_name = "PRESET")]
    pub geometry: Option<String>,
    /// Anchor layout from a TOML file (`preset = ...`, `[anchors]` or `[design]`).
    #[arg(long, value_name = "FILE")]
    pub geometry_file: Option<PathBuf>,
    /// Anchor layout as the 11 numbers R1,R2,R3,R4,β2,β3,r1,r2,r3,α2,α3 (m and rad).
    #[arg(
        long,
        allow_hyphen_values = true,
        value_name = "11 NUMBERS",
        value_parser = |s: &str| Geometry::from_values(s).map_err(|e| e.to_string())
    )]
    pub geometry_values: Option<Geometry>,
    /// Change layout variables: e.g. `R=0.3,ds=0.1,betaFD=90deg` (m, rad, or deg with suffix).
    #[arg(
        long,
        allow_hyphen_values = true,
        value_name = "NAME=VALUE,...",
        value_parser = parsed::<LayoutChanges>
    )]
    pub set: Option<LayoutChanges>,
}

impl LayoutArgs {
    /// The options given, by flag.
    fn given(&self) -> [(&'static str, bool); 4] {
        [
            ("--geometry", self.geometry.is_some()),
            ("--geometry-file", self.geometry_file.is_some()),
            ("--geometry-values", self.geometry_values.is_some()),
            ("--set", self.set.is_some()),
        ]
    }

    /// These options, with those given before the command's name: an option given in both
    /// places is refused (one would win unseen).
    pub fn with_before(&self, before: &LayoutArgs) -> Result<LayoutArgs> {
        for ((flag, here), (_, there)) in self.given().iter().zip(before.given()) {
            if *here && there {
                return Err(Error::input(format!(
                    "{flag} is given twice (before the command and after it, where the later \
                     would win unseen): give it once"
                )));
            }
        }
        Ok(LayoutArgs {
            geometry: self.geometry.clone().or_else(|| before.geometry.clone()),
            geometry_file: (self.geometry_file.clone()).or_else(|| before.geometry_file.clone()),
            geometry_values: self.geometry_values.or(before.geometry_values),
            set: self.set.clone().or_else(|| before.set.clone()),
        })
    }
}

/// The robot and its layout as a command reads them.
#[derive(Debug, Clone)]
pub struct ModelArgs {
    /// The robot: a preset or a TOML file.
    pub robot: String,
    /// The joint-angle limits.
    pub joint_limits: Option<JointLimitsChoice>,
    /// The layout preset.
    pub geometry: Option<String>,
    /// The layout file.
    pub geometry_file: Option<PathBuf>,
    /// The layout's 11 numbers.
    pub geometry_values: Option<Geometry>,
    /// Changes to the layout's numbers.
    pub set: Option<LayoutChanges>,
}

impl ModelArgs {
    /// The robot with a layout.
    pub fn of(robot: &RobotArgs, layout: LayoutArgs) -> ModelArgs {
        ModelArgs {
            robot: robot.robot.clone(),
            joint_limits: robot.joint_limits,
            geometry: layout.geometry,
            geometry_file: layout.geometry_file,
            geometry_values: layout.geometry_values,
            set: layout.set,
        }
    }
}

impl ModelArgs {
    /// The robot-and-layout part of a request.
    pub fn spec(&self) -> Result<ModelSpec> {
        Ok(ModelSpec {
            robot: RobotSpec::Named(self.robot.clone()),
            joint_limits: self.joint_limits,
            layout: one_layout(
                self.geometry.clone(),
                self.geometry_file.clone(),
                self.geometry_values,
            )?,
            set: self.set.clone(),
            label: None,
        })
    }

    /// The robot, with the chosen joint limits.
    pub fn robot(&self) -> Result<Robot> {
        self.spec()?.robot()
    }

    /// The robot with the chosen layout, labelled.
    pub fn model(&self) -> Result<Model> {
        self.spec()?.model()
    }

    /// The anchor layout and a label for it, presets resolved against the chosen robot.
    pub fn geometry(&self) -> Result<(Geometry, String)> {
        self.geometry_for(&self.robot()?)
    }

    /// The anchor layout of `robot` the options name (its default layout when none), labelled.
    pub fn geometry_for(&self, robot: &Robot) -> Result<(Geometry, String)> {
        self.spec()?.geometry_for(robot)
    }
}

/// Refuse layout options a command does not read (they would be silently ignored).
pub(crate) fn refuse_layout_options(model: &ModelArgs, command: &str) -> Result<()> {
    let given = LayoutArgs {
        geometry: model.geometry.clone(),
        geometry_file: model.geometry_file.clone(),
        geometry_values: model.geometry_values,
        set: model.set.clone(),
    }
    .given();
    match given.iter().find(|(_, g)| *g) {
        Some((flag, _)) => {
            let why = if ["holes", "plan", "study"].contains(&command) {
                "it searches its own layouts"
            } else {
                "it reads no layout"
            };
            Err(Error::input(format!(
                "{flag} is not used by `pkm {command}`: {why}"
            )))
        }
        None => Ok(()),
    }
}

/// Set by `--print-request`: commands print their request instead of running it.
static PRINT_REQUEST: std::sync::atomic::AtomicBool = std::sync::atomic::AtomicBool::new(false);

/// Whether `--print-request` was given.
pub(crate) fn printing_requests() -> bool {
    PRINT_REQUEST.load(std::sync::atomic::Ordering::Relaxed)
}

/// With `--print-request`, check `request` as a run would before any work — its fields and its
/// model's layout (the changes applied) — then print it as JSON and return true (the command
/// then stops): a request printed is one the server takes.
pub(crate) fn print_request<Q: Question>(request: &Q) -> Result<bool> {
    print_checked(request, || request.validate())
}

/// [`print_request`] for a request that is not a question of its own (export's, report's):
/// `check` is its validation.
pub(crate) fn print_checked<T: serde::Serialize>(
    request: &T,
    check: impl FnOnce() -> Result<()>,
) -> Result<bool> {
    if !printing_requests() {
        return Ok(false);
    }
    check()?;
    let json = serde_json::to_value(request)
        .map_err(|e| Error::Output(format!("cannot write JSON: {e}")))?;
    // What a run reads first: the model, its exercises (a name that is no exercise, a file that
    // is not there) and their grid (a step longer than the exercise).
    let of = |key: &str| json.get(key).cloned();
    if let Some(spec) = of("model").and_then(|m| serde_json::from_value::<ModelSpec>(m).ok()) {
        let model = spec.model()?;
        let sampling = of("sampling").and_then(|s| serde_json::from_value::<SamplingSpec>(s).ok());
        let mut exercises: Vec<ExerciseSpec> = Vec::new();
        if let Some(e) = of("exercise").and_then(|e| serde_json::from_value(e).ok()) {
            exercises.push(e);
        }
        if let Some(list) = of("exercises").and_then(|e| serde_json::from_value(e).ok()) {
            exercises.extend::<Vec<ExerciseSpec>>(list);
        }
        for e in exercises.iter().filter(|e| e.source.is_some()) {
            let resolved = e.resolve(&model)?;
            if let Some(s) = &sampling {
                if s.from.is_some() || s.to.is_some() || s.dt.is_some() {
                    s.sample(&resolved.trajectory)?;
                }
            }
        }
    }
    print_json(request)?;
    Ok(true)
}

/// Print a library result as JSON to stdout.
pub(crate) fn print_json<T: serde::Serialize>(v: &T) -> Result<()> {
    let text = serde_json::to_string_pretty(v)
        .map_err(|e| Error::Output(format!("cannot write JSON: {e}")))?;
    print_text(&format!("{text}\n"))
}

/// Print to stdout; a closed pipe (`| head`) or a full device ends the output quietly, as Unix
/// tools do, never with a panic.
pub(crate) fn print_text(text: &str) -> Result<()> {
    use std::io::Write;
    let mut out = std::io::stdout().lock();
    match out.write_all(text.as_bytes()).and_then(|_| out.flush()) {
        Err(e) if e.kind() == std::io::ErrorKind::BrokenPipe => Ok(()),
        r => r.map_err(|e| Error::io("stdout", "write", e)),
    }
}

/// `println!` through [`print_text`].
macro_rules! outln {
    ($($arg:tt)*) => {
        $crate::cli::args::print_text(&format!("{}\n", format!($($arg)*)))?
    };
}
pub(crate) use outln;

/// Which exercise: a built-in name or a file, or a lab recording.
#[derive(Debug, Args, Clone)]
pub struct TrajArgs {
    /// Built-in exercise (see `pkm traj list`) or a trajectory file (`.toml`, or a lab pose file).
    #[arg(value_name = "TRAJ")]
    pub traj: Option<String>,
    /// A lab `ref_cart` file (rows x z θ ψ at 100 Hz, m and rad) instead of TRAJ.
    #[arg(long, value_name = "FILE")]
    pub cart: Option<PathBuf>,
    /// A lab `ref_qinde` file (rows q13 q23 q33 q42 at 100 Hz, m), turned into poses by forward
    /// kinematics with continuation on the chosen geometry, instead of TRAJ.
    #[arg(long, value_name = "FILE")]
    pub qinde: Option<PathBuf>,
    /// A lab exercise folder instead of TRAJ: pose, length and force files of equal row counts
    /// (TrayCart/TrayPatas/TrayFuerza or ref_cart_/ref_qinde_/ref_Fent_); the lengths are checked
    /// against the inverse kinematics on the chosen layout (within 0.1 mm).
    #[arg(long, value_name = "DIR")]
    pub lab_dir: Option<PathBuf>,
    /// The patient's force along the exercise, replacing the constant load: the lab's 4 columns
    /// Fx Fz My Mz or 6 columns Fx Fy Fz Mx My Mz (N, N·m) by the patient on the platform,
    /// fixed-frame axes, about the platform origin; one row per pose row (100 Hz).
    #[arg(long, value_name = "FILE")]
    pub force_file: Option<PathBuf>,
}

impl TrajArgs {
    /// True when an exercise is named (TRAJ, --cart, --qinde or --lab-dir).
    pub fn given(&self) -> bool {
        self.traj.is_some() || self.cart.is_some() || self.qinde.is_some() || self.lab_dir.is_some()
    }

    /// The exercise part of a request (more than one source refused).
    pub fn spec(&self) -> Result<ExerciseSpec> {
        Ok(ExerciseSpec {
            source: one_source([
                self.traj.clone().map(ExerciseSource::Named),
                self.cart.clone().map(ExerciseSource::Cart),
                self.qinde.clone().map(ExerciseSource::Qinde),
                self.lab_dir.clone().map(ExerciseSource::LabDir),
            ])?,
            force_file: self.force_file.clone(),
        })
    }

    /// Resolve to a trajectory; the model is needed for `--qinde` and lab folders.
    pub fn load(&self, model: &Model) -> Result<Trajectory> {
        let r = self.spec()?.resolve(model)?;
        for n in &r.notes {
            eprintln!("note: {n}");
        }
        Ok(r.trajectory)
    }
}

/// The dense grid of a whole exercise: a step or a number of samples.
#[derive(Debug, Args, Clone)]
pub struct GridArgs {
    /// Dense grid step (s); default 0.01, the controller's tick.
    #[arg(long, value_name = "SECONDS", allow_hyphen_values = true)]
    pub dt: Option<f64>,
    /// Instead of a step, this many samples evenly in time (both ends included).
    #[arg(long, value_name = "N", conflicts_with = "dt")]
    pub samples: Option<usize>,
}

impl GridArgs {
    /// The time-grid part of a request (the whole exercise).
    pub fn spec(&self) -> SamplingSpec {
        SamplingSpec {
            dt: self.dt,
            samples: self.samples,
            ..SamplingSpec::default()
        }
    }
}

/// The time grid, over the whole exercise or a window of it.
#[derive(Debug, Args, Clone)]
pub struct SamplingArgs {
    #[command(flatten)]
    pub grid: GridArgs,
    /// Start of the time window (s).
    #[arg(long, value_name = "SECONDS", allow_hyphen_values = true)]
    pub from: Option<f64>,
    /// End of the time window (s).
    #[arg(long, value_name = "SECONDS", allow_hyphen_values = true)]
    pub to: Option<f64>,
}

impl SamplingArgs {
    /// The time-grid part of a request.
    pub fn spec(&self) -> SamplingSpec {
        SamplingSpec {
            from: self.from,
            to: self.to,
            ..self.grid.spec()
        }
    }

    /// Sample `traj` on the requested grid.
    pub fn sample(&self, traj: &Trajectory) -> Result<Samples> {
        self.spec().sample(traj)
    }
}

/// The external load and model switches.
#[derive(Debug, Args, Clone)]
pub struct LoadArgs {
    /// External force on the platform Fx,Fy,Fz (N, platform frame); the paper's is 45,0,-45.
    #[arg(
        long,
        visible_alias = "force",
        allow_hyphen_values = true,
        value_name = "FX,FY,FZ"
    )]
    pub load: Option<String>,
    /// External torque on the platform (N·m, platform frame).
    #[arg(long, allow_hyphen_values = true, value_name = "TX,TY,TZ")]
    pub torque: Option<String>,
    /// Point of application of the force (m, platform frame); default the platform origin.
    #[arg(long, allow_hyphen_values = true, value_name = "X,Y,Z")]
    pub force_point: Option<String>,
    /// Add the patient boot to the platform.
    #[arg(long)]
    pub payload: bool,
    /// Leave out actuator friction.
    #[arg(long)]
    pub no_friction: bool,
    /// The patient's wrench known within a box around the nominal one (the load, or the force
    /// file's): half-widths Fx,Fy,Fz (N), Tx,Ty,Tz (N·m). The force limits must hold for every
    /// wrench in it (exactly: the forces are affine in the wrench), and the margins report the
    /// worst case per limb and the wrench that attains it.
    #[arg(long, value_name = "FX,FY,FZ,TX,TY,TZ", allow_hyphen_values = true)]
    pub wrench_box: Option<String>,
    /// The frame of the box's components: platform (default, as the load) or fixed (the
    /// fixed frame's axes about the platform origin, as the lab's force files).
    #[arg(long, value_name = "platform|fixed")]
    pub wrench_frame: Option<String>,
    /// Instead of a box, a polytope of wrenches: a TOML file with `frame = "platform"|"fixed"`
    /// and `vertices = [[Fx, Fy, Fz, Tx, Ty, Tz], …]`, offsets (N, N·m) from the nominal
    /// wrench; the force limits hold over its convex hull (exactly, at its vertices).
    #[arg(long, value_name = "FILE", conflicts_with_all = ["wrench_box", "wrench_frame"])]
    pub wrench_polytope: Option<std::path::PathBuf>,
    /// The force model: quasi-static (default, the paper's: inertia left out) or full
    /// (inverse dynamics with every body's mass and inertia, at the exercise's velocity and
    /// acceleration).
    #[arg(long, value_name = "quasi-static|full")]
    pub dynamics: Option<String>,
}

fn vec3(spec: &Option<String>, what: &str) -> Result<Option<[f64; 3]>> {
    spec.as_deref()
        .map(|s| parse_list::<3>(s, what))
        .transpose()
}

impl LoadArgs {
    /// The first load option given, by its flag.
    pub fn first_given(&self) -> Option<&'static str> {
        [
            ("--load", self.load.is_some()),
            ("--torque", self.torque.is_some()),
            ("--force-point", self.force_point.is_some()),
            ("--payload", self.payload),
            ("--no-friction", self.no_friction),
            ("--wrench-box", self.wrench_box.is_some()),
            ("--wrench-frame", self.wrench_frame.is_some()),
            ("--wrench-polytope", self.wrench_polytope.is_some()),
            ("--dynamics", self.dynamics.is_some()),
        ]
        .into_iter()
        .find_map(|(flag, given)| given.then_some(flag))
    }

    /// The load part of a request.
    pub fn spec(&self) -> Result<LoadSpec> {
        let polytope = self
            .wrench_polytope
            .as_deref()
            .map(pkm_core::wrench::WrenchBox::from_toml_file)
            .transpose()
            .map_err(|e| e.context("--wrench-polytope"))?;
        Ok(LoadSpec {
            force: vec3(&self.load, "--load")?,
            torque: vec3(&self.torque, "--torque")?,
            point: vec3(&self.force_point, "--force-point")?,
            payload: self.payload,
            no_friction: self.no_friction,
            wrench_set: match polytope {
                Some(p) => Some(p),
                None => wrench_set(
                    (self.wrench_box.as_deref())
                        .map(|s| parse_list::<6>(s, "--wrench-box"))
                        .transpose()?,
                    None,
                    (self.wrench_frame.as_deref())
                        .map(|s| s.parse().map_err(|e: Error| e.context("--wrench-frame")))
                        .transpose()?,
                )?,
            },
            dynamics: self
                .dynamics
                .as_deref()
                .map(|s| s.parse().map_err(|e: Error| e.context("--dynamics")))
                .transpose()?,
        })
    }

    /// The external wrench, or `default` when neither --load nor --torque is given.
    pub fn load_or(&self, default: ExternalLoad) -> Result<ExternalLoad> {
        self.spec()?.load_or(default)
    }

    /// Refuse --load, --torque or --force-point beside an exercise that carries the patient's
    /// force: its force file replaces the constant load, which would be silently ignored.
    pub fn refuse_beside_force<'a>(
        &self,
        exercises: impl IntoIterator<Item = &'a Trajectory>,
    ) -> Result<()> {
        self.spec()?.refuse_beside_force(exercises)
    }

    /// Payload, friction and dynamics switches.
    pub fn statics(&self) -> Result<StaticsOptions> {
        Ok(self.spec()?.statics())
    }
}

/// The limits an exercise must respect: a profile, margins on top, a build tolerance.
#[derive(Debug, Args, Clone)]
pub struct LimitsArgs {
    /// Feasibility profile: `paper` (45° joint angles, det Φx keeps its sign) or `lab` (the
    /// robot's lab joint limits, 38°/90° on the 3UPS-RPU, its actuator capacity, and its
    /// controller's near-singular criterion, OTS ≥ 2° and |det Φx| ≥ 0.015 on the 3UPS-RPU, at
    /// every instant). Default `paper` (`lab` for export).
    #[arg(long, value_name = "paper|lab")]
    pub profile: Option<String>,
    /// Keep every actuator this far from both ends of its stroke (mm).
    #[arg(long, value_name = "MM", allow_hyphen_values = true)]
    pub stroke_margin_mm: Option<f64>,
    /// Keep every joint angle this far below its limit (deg).
    #[arg(long, value_name = "DEG", allow_hyphen_values = true)]
    pub angle_margin_deg: Option<f64>,
    /// Smallest OTS angle allowed at any instant (deg).
    #[arg(long, value_name = "DEG", allow_hyphen_values = true)]
    pub min_ots_deg: Option<f64>,
    /// Smallest |det Φx| allowed at any instant.
    #[arg(long, value_name = "DET", allow_hyphen_values = true)]
    pub min_abs_det: Option<f64>,
    /// Largest |actuator force| allowed at any instant (N).
    #[arg(long = "max-force-n", value_name = "N", allow_hyphen_values = true)]
    pub max_force_n: Option<f64>,
    /// Hold every actuator within the robot's capacity (`pkm robot show`: ±142.3 N on limbs
    /// 1-3, ±1233.4 N on limb 4 of the 3UPS-RPU) under any profile; `lab` always does.
    #[arg(long)]
    pub capacity: bool,
    /// Build tolerance: each of the 11 numbers off by up to ±MM (lengths) or ±DEG (angles).
    #[arg(long, value_name = "MM,DEG", allow_hyphen_values = true)]
    pub tolerance: Option<String>,
}

impl LimitsArgs {
    /// The limits part of a request.
    pub fn spec(&self) -> Result<LimitsSpec> {
        Ok(LimitsSpec {
            profile: self
                .profile
                .as_deref()
                .map(|p| p.parse().map_err(|e: Error| e.context("--profile")))
                .transpose()?,
            stroke_margin_mm: self.stroke_margin_mm,
            angle_margin_deg: self.angle_margin_deg,
            min_ots_deg: self.min_ots_deg,
            min_abs_det: self.min_abs_det,
            max_force_n: self.max_force_n,
            capacity: self.capacity,
            tolerance: self
                .tolerance
                .as_deref()
                .map(|s| parse_list::<2>(s, "--tolerance"))
                .transpose()?,
        })
    }

    /// The limits for `model`'s robot: the profile's (an explicit `--joint-limits` wins over the
    /// profile's joint limits), with the margins.
    pub fn limits(&self, model: &ModelArgs, m: &Model, default: Profile) -> Result<Limits> {
        self.spec()?.limits(&model.spec()?, m, default)
    }
}

/// The check options of a command: its load (the paper's F = (45, 0, −45) N unless given) and
/// the limits of its profile and margins.
pub fn check_options(
    model: &ModelArgs,
    m: &Model,
    load: &LoadArgs,
    limits: &LimitsArgs,
    default_profile: Profile,
) -> Result<CheckOptions> {
    let mut limits = limits.limits(model, m, default_profile)?;
    limits.wrench_box = load.spec()?.wrench_box()?;
    Ok(CheckOptions {
        load: load.load_or(ExternalLoad::paper())?,
        statics: load.statics()?,
        limits,
    })
}

/// A typed clap value parsed once by a core type's own `FromStr` (its message on a bad value).
pub fn parsed<T>(s: &str) -> std::result::Result<T, String>
where
    T: std::str::FromStr<Err = Error>,
{
    s.parse::<T>().map_err(|e| e.to_string())
}

/// A typed clap value read from one of a core type's names: the help lists the names, the
/// command gets the value, parsed once by the type's own `FromStr`.
pub fn typed<T>(names: &'static [&'static str]) -> impl clap::builder::TypedValueParser<Value = T>
where
    T: std::str::FromStr<Err = Error> + Clone + Send + Sync + 'static,
{
    use clap::builder::TypedValueParser;
    clap::builder::PossibleValuesParser::new(names).try_map(|s: String| s.parse::<T>())
}
