//! `pkm exercise`: knee prescriptions turned into checked platform trajectories.

use super::args::{check_options, LimitsArgs, LoadArgs, TrajArgs};
use super::args::{outln, print_json, print_text, ModelArgs};
use clap::{Args, Subcommand};
use pkm_core::error::{Error, Result};
use pkm_core::exercise::SeatRange;
use pkm_core::exercise::{
    inspect, Kind, Motion, Patient, PatientSource, Prescription, Side, EXAMPLE_PATIENT_TOML,
};
use pkm_core::feasibility::Profile;
use pkm_core::request::{ExerciseAnswer, ExerciseRequest, ReachRequest, SeatSpec};
use pkm_core::request::{Question, RunContext};
use pkm_core::robot::parse_list;
use pkm_report::export::ExportOutcome;
use serde::Serialize;
use std::path::{Path, PathBuf};

/// `pkm exercise ...`
#[derive(Debug, Subcommand)]
pub enum ExerciseCommand {
    /// A patient file: from the patient's height (Winter's segment lengths, Dempster's masses,
    /// seated for the robot's home pose), or without --height the commented example (the lab's
    /// typical leg). Printed, or written with --out.
    Patient {
        /// Body height (m): thigh 0.245 H, tibia 0.246 H (Winter 2009).
        #[arg(long, value_name = "M", allow_hyphen_values = true)]
        height: Option<f64>,
        /// Body mass (kg): the shank (0.0465 M) and foot (0.0145 M) weigh on the platform
        /// (Dempster 1955). Needs --height.
        #[arg(long, value_name = "KG", allow_hyphen_values = true)]
        mass: Option<f64>,
        /// The leg in the boot. Needs --height.
        #[arg(long, value_parser = clap::builder::TypedValueParser::map(
            clap::builder::PossibleValuesParser::new(["right", "left"]),
            |s: String| if s == "left" { Side::Left } else { Side::Right },
        ))]
        side: Option<Side>,
        /// Write the file here instead of printing it.
        #[arg(long, value_name = "FILE")]
        out: Option<PathBuf>,
    },
    /// Seated knee extension, thigh held: knee flexion --from → --to and back (degrees).
    KneeExtension(SweepArgs),
    /// Supine heel slide: the foot's height fixed, the hip following; knee flexion --from →
    /// --to and back (degrees).
    HeelSlide(SweepArgs),
    /// Knee angles reached and held in turn, thigh held (proprioception).
    Targets(TargetsArgs),
    /// Tibial rotation (internal positive) --from → --to and back at a fixed knee angle.
    TibialRotation(RotationArgs),
    /// Anterior drawer (Lachman-like): the tibia shifted anteriorly at a fixed knee angle while
    /// a force along the shift is ramped and held.
    Drawer(DrawerArgs),
    /// How far this patient can go: the farthest end of a sweep from --from that the layout
    /// (--geometry) runs, or with --catalogue any layout of those holes, within --step degrees;
    /// the layout, the margins it keeps there and what stops it going further. Exit 1 when not
    /// even a sweep of one step runs.
    Reach(ReachArgs),
    /// Generate a prescription file (TOML with `kind = ...` and the patient).
    Run(RunArgs),
    /// The knee and hip angles and the thigh-length residual of any exercise for a patient.
    Inspect(InspectArgs),
    /// Refused: varus/valgus is a rotation the 2T2R robot cannot make.
    #[command(name = "varus-valgus")]
    VarusValgus(RefusedArgs),
    /// Refused: the tibia's axial translation with the thigh held would pull the knee apart.
    AxialTranslation(RefusedArgs),
}

/// Arguments of a refused kind (whatever they are).
#[derive(Debug, Args)]
pub struct RefusedArgs {
    /// Anything.
    #[arg(trailing_var_arg = true, allow_hyphen_values = true, hide = true)]
    pub rest: Vec<String>,
}

/// How each sweep moves.
#[derive(Debug, Args, Clone)]
pub struct PaceArgs {
    /// Peak angular speed of each sweep (°/s).
    #[arg(long, value_name = "DEG/S", allow_hyphen_values = true)]
    pub speed: Option<f64>,
    /// Duration of each sweep (s), instead of --speed.
    #[arg(
        long,
        value_name = "S",
        allow_hyphen_values = true,
        conflicts_with = "speed"
    )]
    pub duration: Option<f64>,
    /// Sweep shape: min-jerk (default), trapezoidal or sinusoidal.
    #[arg(long, value_name = "SHAPE")]
    pub motion: Option<String>,
    /// Trapezoidal sweeps: acceleration (°/s², default 20).
    #[arg(long, value_name = "DEG/S2", allow_hyphen_values = true)]
    pub accel: Option<f64>,
    /// Hold at each end of a sweep, or at each target (s, default 1).
    #[arg(long, value_name = "S", allow_hyphen_values = true)]
    pub hold: Option<f64>,
    /// Repetitions (default 1).
    #[arg(long, value_name = "N")]
    pub reps: Option<u32>,
    /// Extra rest at the start between repetitions (s, default 0); for targets, the hold at the
    /// start angle.
    #[arg(long, value_name = "S", allow_hyphen_values = true)]
    pub rest: Option<f64>,
    /// Hip flexion (thigh from the downward vertical, °; 90 = thigh horizontal): held, or at the
    /// start of a heel slide (default: the angle that puts the platform level, θ = 0, at the
    /// start angle).
    #[arg(long, value_name = "DEG", allow_hyphen_values = true)]
    pub hip: Option<f64>,
}

impl PaceArgs {
    fn apply(&self, p: &mut Prescription) -> Result<()> {
        p.speed_deg_s = self.speed;
        p.duration_s = self.duration;
        p.motion = motion(&self.motion)?;
        p.accel_deg_s2 = self.accel;
        p.hold_s = self.hold;
        p.reps = self.reps;
        p.rest_s = self.rest;
        p.hip_deg = self.hip;
        Ok(())
    }
}

fn motion(m: &Option<String>) -> Result<Option<Motion>> {
    m.as_deref()
        .map(|m| m.parse().map_err(|e: Error| e.context("--motion")))
        .transpose()
}

/// `pkm exercise knee-extension|heel-slide`
#[derive(Debug, Args)]
pub struct SweepArgs {
    /// Knee flexion at the start (°, 0 = straight).
    #[arg(long, value_name = "DEG", allow_hyphen_values = true)]
    pub from: f64,
    /// Knee flexion at the sweep's far end (°).
    #[arg(long, value_name = "DEG", allow_hyphen_values = true)]
    pub to: f64,
    #[command(flatten)]
    pub pace: PaceArgs,
    #[command(flatten)]
    pub output: OutputArgs,
}

/// `pkm exercise targets`
#[derive(Debug, Args)]
pub struct TargetsArgs {
    /// Knee angles reached and held in turn (°), e.g. `30,50`.
    #[arg(long, value_name = "DEG,...", allow_hyphen_values = true)]
    pub angles: String,
    /// Knee angle the exercise starts from (°, default 90).
    #[arg(long, value_name = "DEG", allow_hyphen_values = true)]
    pub start: Option<f64>,
    /// Stay at the last target instead of returning to the start angle.
    #[arg(long)]
    pub no_return: bool,
    #[command(flatten)]
    pub pace: PaceArgs,
    #[command(flatten)]
    pub output: OutputArgs,
}

/// `pkm exercise tibial-rotation`
#[derive(Debug, Args)]
pub struct RotationArgs {
    /// The fixed knee flexion (°).
    #[arg(long, value_name = "DEG", allow_hyphen_values = true)]
    pub knee: f64,
    /// Tibial rotation at the start (°, internal positive).
    #[arg(long, value_name = "DEG", allow_hyphen_values = true)]
    pub from: f64,
    /// Tibial rotation at the sweep's far end (°, internal positive).
    #[arg(long, value_name = "DEG", allow_hyphen_values = true)]
    pub to: f64,
    #[command(flatten)]
    pub pace: PaceArgs,
    #[command(flatten)]
    pub output: OutputArgs,
}

/// `pkm exercise drawer`
#[derive(Debug, Args)]
pub struct DrawerArgs {
    /// The fixed knee flexion (°).
    #[arg(long, value_name = "DEG", allow_hyphen_values = true)]
    pub knee: f64,
    /// The tibia's anterior translation (mm).
    #[arg(long, value_name = "MM", allow_hyphen_values = true)]
    pub shift_mm: f64,
    /// The anterior force reached with the translation (N).
    #[arg(long, value_name = "N", allow_hyphen_values = true)]
    pub force: f64,
    /// Duration of the ramp to full translation and force, and of the release (s, default 2).
    #[arg(long, value_name = "S", allow_hyphen_values = true)]
    pub ramp: Option<f64>,
    /// Ramp shape: min-jerk (default), trapezoidal or sinusoidal.
    #[arg(long, value_name = "SHAPE")]
    pub motion: Option<String>,
    /// Hold at full translation (s, default 1).
    #[arg(long, value_name = "S", allow_hyphen_values = true)]
    pub hold: Option<f64>,
    /// Repetitions (default 1).
    #[arg(long, value_name = "N")]
    pub reps: Option<u32>,
    /// Rest between repetitions (s, default the hold).
    #[arg(long, value_name = "S", allow_hyphen_values = true)]
    pub rest: Option<f64>,
    /// Hip flexion held (°; default: the angle that puts the platform level, θ = 0, at the
    /// start angle).
    #[arg(long, value_name = "DEG", allow_hyphen_values = true)]
    pub hip: Option<f64>,
    #[command(flatten)]
    pub output: OutputArgs,
}

/// `pkm exercise run`
#[derive(Debug, Args)]
pub struct RunArgs {
    /// The prescription file (TOML: `kind`, its fields, and `patient`).
    #[arg(value_name = "PRESCRIPTION.toml")]
    pub file: PathBuf,
    #[command(flatten)]
    pub output: OutputArgs,
}

/// `pkm exercise inspect`
#[derive(Debug, Args)]
pub struct InspectArgs {
    #[command(flatten)]
    pub layout: super::args::LayoutArgs,
    #[command(flatten)]
    pub traj: TrajArgs,
    /// The patient file.
    #[arg(long, value_name = "FILE")]
    pub patient: PathBuf,
    /// Include the per-sample series in the JSON output.
    #[arg(long, requires = "json")]
    pub series: bool,
    /// JSON output.
    #[arg(long)]
    pub json: bool,
}

/// Arguments of `pkm exercise reach`.
#[derive(Debug, Args)]
pub struct ReachArgs {
    #[command(flatten)]
    pub layout: super::args::LayoutArgs,
    /// The sweep.
    #[arg(value_name = "KIND", value_parser = super::args::typed::<Kind>(&["knee-extension", "heel-slide", "tibial-rotation"]))]
    pub kind: Kind,
    /// The sweep's start: knee flexion, or the tibial rotation (internal positive), degrees.
    #[arg(long, value_name = "DEG", allow_hyphen_values = true)]
    pub from: f64,
    /// The farthest end to try (default full extension, 0°, for a knee extension; the knee's
    /// flexion limit, 160°, for a heel slide; ±45° away from --from for a tibial rotation).
    #[arg(long, value_name = "DEG", allow_hyphen_values = true)]
    pub to: Option<f64>,
    /// A tibial rotation's fixed knee flexion (degrees).
    #[arg(long, value_name = "DEG", allow_hyphen_values = true)]
    pub knee: Option<f64>,
    #[command(flatten)]
    pub pace: PaceArgs,
    /// The patient file (`pkm exercise patient --height H` writes one).
    #[arg(long, value_name = "FILE")]
    pub patient: PathBuf,
    /// Search every layout of these holes instead of the --geometry layout: `built` (the holes
    /// the robot has) or a catalogue file.
    #[arg(long, value_name = "built|FILE")]
    pub catalogue: Option<String>,
    /// The answer's resolution (degrees, default 0.25).
    #[arg(long, value_name = "DEG")]
    pub step: Option<f64>,
    #[command(flatten)]
    pub seat: SeatArgs,
    /// Samples per second of the exercises tried (default 100, the lab's controller).
    #[arg(long, value_name = "HZ", allow_hyphen_values = true)]
    pub rate: Option<f64>,
    #[command(flatten)]
    pub load: LoadArgs,
    #[command(flatten)]
    pub limits: LimitsArgs,
    /// JSON output (`reach_deg`, `layout`, `hip_m`, `reason`, the margins and every end tried).
    #[arg(long)]
    pub json: bool,
}

/// How the patient is seated.
#[derive(Debug, Clone, Copy, PartialEq, Eq, clap::ValueEnum)]
pub enum SeatChoice {
    /// The patient file's hip.
    Patient,
    /// Chosen with the layout.
    Auto,
}

/// The seat's options.
#[derive(Debug, Args)]
pub struct SeatArgs {
    /// `auto` chooses the seat — the hip's height (and fore-aft position when the seat slides)
    /// and, unless --hip is given, the thigh's held angle — so that the layout (or, with
    /// --catalogue, some layout of the holes) runs the exercise with the largest smallest margin
    /// share; the chosen hip is written into the exercise's patient. Default `patient`: the
    /// patient file's hip.
    #[arg(long, value_enum, value_name = "patient|auto")]
    pub seat: Option<SeatChoice>,
    /// With --seat auto: the hip heights the seat reaches, LOWEST,HIGHEST (m, fixed frame; default
    /// the patient file's [seat], else the robot file's, else the patient's hip ± 0.15 m).
    #[arg(long, value_name = "LO,HI", allow_hyphen_values = true)]
    pub seat_height: Option<String>,
    /// With --seat-height: the hip's fore-aft positions when the seat slides, LO,HI (m, fixed
    /// frame; default the patient's hx).
    #[arg(
        long,
        value_name = "LO,HI",
        requires = "seat_height",
        allow_hyphen_values = true
    )]
    pub seat_fore_aft: Option<String>,
    /// With --seat-height: the angles the thigh support holds the thigh at, LO,HI (hip flexion,
    /// degrees; default the prescription's ± 20°).
    #[arg(
        long,
        value_name = "LO,HI",
        requires = "seat_height",
        allow_hyphen_values = true
    )]
    pub seat_thigh: Option<String>,
}

impl SeatArgs {
    /// The request's seat.
    pub fn spec(&self) -> Result<SeatSpec> {
        let auto = self.seat == Some(SeatChoice::Auto);
        let range = match &self.seat_height {
            None => None,
            Some(z) => Some(SeatRange {
                hip_z_m: parse_list::<2>(z, "--seat-height")?,
                hip_x_m: self
                    .seat_fore_aft
                    .as_deref()
                    .map(|s| parse_list::<2>(s, "--seat-fore-aft"))
                    .transpose()?,
                hip_deg: self
                    .seat_thigh
                    .as_deref()
                    .map(|s| parse_list::<2>(s, "--seat-thigh"))
                    .transpose()?,
            }),
        };
        if range.is_some() && !auto {
            return Err(Error::input(
                "--seat-height and the seat's ranges are searched by --seat auto only",
            ));
        }
        Ok(SeatSpec { auto, range })
    }
}

/// What to do with a generated exercise.
#[derive(Debug, Args)]
pub struct OutputArgs {
    #[command(flatten)]
    pub layout: super::args::LayoutArgs,
    /// The patient file (`pkm exercise patient` prints an example).
    #[arg(long, value_name = "FILE")]
    pub patient: Option<PathBuf>,
    /// The exercise's name (default the --out file's stem, else the kind).
    #[arg(long)]
    pub name: Option<String>,
    /// Samples per second (default 100, the lab's controller).
    #[arg(long, value_name = "HZ", allow_hyphen_values = true)]
    pub rate: Option<f64>,
    /// Write the prescription, its defaults and the patient included, as a trajectory file every
    /// command reads (`pkm check FILE.toml`).
    #[arg(long, value_name = "FILE.toml")]
    pub out: Option<PathBuf>,
    /// Write the lab controller's files (ref_cart, ref_qinde, ref_Fent when there is a force)
    /// for the layout --geometry names, after checking them under the lab profile.
    #[arg(long, value_name = "DIR")]
    pub lab: Option<PathBuf>,
    /// Check the exercise on the layout (strokes, joint angles, singularities, forces) and
    /// print the verdict; exit 1 when the layout cannot run it.
    #[arg(long)]
    pub check: bool,
    /// Write an HTML report (knee and hip angles, the check's figures) into this directory.
    #[arg(long, value_name = "DIR")]
    pub report: Option<PathBuf>,
    /// Run the exercise on the best layout of these holes instead of the --geometry layout:
    /// `built` (the holes the robot has) or a catalogue file; implies --check, and --lab and
    /// --report use the layout found.
    #[arg(long, value_name = "built|FILE")]
    pub catalogue: Option<String>,
    #[command(flatten)]
    pub seat: SeatArgs,
    #[command(flatten)]
    pub load: LoadArgs,
    #[command(flatten)]
    pub limits: LimitsArgs,
    /// JSON output: the prescription, its derived values and the samples (and the check).
    #[arg(long)]
    pub json: bool,
}

impl OutputArgs {
    /// True when the layout, load or limit options are read (a check, a search of the holes,
    /// an export or a report).
    fn uses_layout(&self) -> bool {
        self.check || self.catalogue.is_some() || self.lab.is_some() || self.report.is_some()
    }
}

/// The JSON output of a generation.
#[derive(Serialize)]
struct Generated<'a> {
    #[serde(flatten)]
    answer: &'a ExerciseAnswer,
    /// The prescription file written.
    #[serde(skip_serializing_if = "Option::is_none")]
    out: Option<String>,
    /// The lab files written (or why not).
    #[serde(skip_serializing_if = "Option::is_none")]
    export: Option<ExportOutcome>,
    /// The report page written.
    #[serde(skip_serializing_if = "Option::is_none")]
    report: Option<String>,
}

/// The layout options of an exercise command that reads a layout (the generated exercise is
/// checked on it, the reach searched on it); the command's name on the others.
pub(super) fn layout_of(
    c: &ExerciseCommand,
) -> std::result::Result<&super::args::LayoutArgs, &'static str> {
    match c {
        ExerciseCommand::KneeExtension(a) | ExerciseCommand::HeelSlide(a) => Ok(&a.output.layout),
        ExerciseCommand::Targets(a) => Ok(&a.output.layout),
        ExerciseCommand::TibialRotation(a) => Ok(&a.output.layout),
        ExerciseCommand::Drawer(a) => Ok(&a.output.layout),
        ExerciseCommand::Run(a) => Ok(&a.output.layout),
        ExerciseCommand::Reach(a) => Ok(&a.layout),
        ExerciseCommand::Inspect(a) => Ok(&a.layout),
        ExerciseCommand::Patient { .. } => Err("exercise patient"),
        ExerciseCommand::VarusValgus(_) => Err("exercise varus-valgus"),
        ExerciseCommand::AxialTranslation(_) => Err("exercise axial-translation"),
    }
}

pub(super) fn exercise_cmd(model: &ModelArgs, c: &ExerciseCommand) -> Result<i32> {
    match c {
        ExerciseCommand::Patient {
            height,
            mass,
            side,
            out,
        } => {
            let text = match height {
                None => {
                    if mass.is_some() || side.is_some() {
                        return Err(Error::input(
                            "--mass and --side describe a patient made from --height: give it \
                             (or edit the example patient file)",
                        ));
                    }
                    EXAMPLE_PATIENT_TOML.to_string()
                }
                Some(h) => {
                    let side = side.unwrap_or_default();
                    let request = pkm_core::request::PatientRequest {
                        robot: model.spec()?.robot,
                        height_m: *h,
                        mass_kg: *mass,
                        side,
                    };
                    if super::args::print_request(&request)? {
                        return Ok(0);
                    }
                    let answer = request.run(&RunContext::new())?;
                    let (p, seat) = (answer.patient, answer.seating);
                    format!(
                        "# pkm patient file made from the patient's height (metres; fixed frame Z up,\n\
                         # platform frame of the robot); see `pkm exercise patient` for the model.\n\
                         # Seated for {} on {}: home pose (0, {:.3} m, 0, 0), {:.1} mm of stroke\n\
                         # left there; move hip_m to seat the patient elsewhere. [seat] bounds the hip\n\
                         # heights `--seat auto` may choose (pkm's assumption, the hip ± 0.15 m: state\n\
                         # your seat's travel; `hip_deg = [lo, hi]` bounds the thigh support's angle).\n{}",
                        seat.robot,
                        seat.layout,
                        seat.home_pose[1],
                        seat.home_stroke_margin_mm,
                        p.to_toml_string()?
                    )
                }
            };
            match out {
                Some(path) => {
                    pkm_report::fs::write_atomic(path, text.as_bytes())?;
                    outln!("wrote {}", path.display());
                }
                None => print_text(&text)?,
            }
            Ok(0)
        }
        ExerciseCommand::KneeExtension(a) | ExerciseCommand::HeelSlide(a) => {
            let kind = if matches!(c, ExerciseCommand::KneeExtension(_)) {
                Kind::KneeExtension
            } else {
                Kind::HeelSlide
            };
            let mut p = Prescription::new(kind);
            p.from_deg = Some(a.from);
            p.to_deg = Some(a.to);
            a.pace.apply(&mut p)?;
            run_prescription(model, p, None, &a.output)
        }
        ExerciseCommand::Targets(a) => {
            let mut p = Prescription::new(Kind::Targets);
            p.angles_deg = Some(angle_list(&a.angles)?);
            p.start_deg = a.start;
            p.return_to_start = a.no_return.then_some(false);
            a.pace.apply(&mut p)?;
            run_prescription(model, p, None, &a.output)
        }
        ExerciseCommand::TibialRotation(a) => {
            let mut p = Prescription::new(Kind::TibialRotation);
            p.knee_deg = Some(a.knee);
            p.from_deg = Some(a.from);
            p.to_deg = Some(a.to);
            a.pace.apply(&mut p)?;
            run_prescription(model, p, None, &a.output)
        }
        ExerciseCommand::Drawer(a) => {
            let mut p = Prescription::new(Kind::Drawer);
            p.knee_deg = Some(a.knee);
            p.shift_mm = Some(a.shift_mm);
            p.force_n = Some(a.force);
            p.ramp_s = a.ramp;
            p.motion = motion(&a.motion)?;
            p.hold_s = a.hold;
            p.reps = a.reps;
            p.rest_s = a.rest;
            p.hip_deg = a.hip;
            run_prescription(model, p, None, &a.output)
        }
        ExerciseCommand::Reach(a) => reach_cmd(model, a),
        ExerciseCommand::Run(a) => {
            let text = pkm_core::files::read_text(&a.file)?;
            let source = a.file.display().to_string();
            let mut p = Prescription::from_toml_str(&text, &source)?;
            if p.name.is_none() && a.output.name.is_none() && a.output.out.is_none() {
                p.name = a.file.file_stem().map(|s| s.to_string_lossy().into_owned());
            }
            run_prescription(model, p, a.file.parent(), &a.output)
        }
        ExerciseCommand::Inspect(a) => inspect_cmd(model, a),
        ExerciseCommand::VarusValgus(_) => Err(kind_refusal("varus-valgus")),
        ExerciseCommand::AxialTranslation(_) => Err(kind_refusal("axial-translation")),
    }
}

/// `30,50` as knee angles.
fn angle_list(spec: &str) -> Result<Vec<f64>> {
    spec.split(',')
        .map(|v| {
            v.trim().parse::<f64>().map_err(|_| {
                Error::input(format!(
                    "--angles: '{}' is not a number (give knee angles in degrees, e.g. 30,50)",
                    v.trim()
                ))
            })
        })
        .collect()
}

/// True for the subcommands that generate (and state an exercise request).
pub(super) fn states_a_request(c: &ExerciseCommand) -> bool {
    !matches!(
        c,
        ExerciseCommand::Patient { height: None, .. }
            | ExerciseCommand::Inspect(_)
            | ExerciseCommand::VarusValgus(_)
            | ExerciseCommand::AxialTranslation(_)
    )
}

fn kind_refusal(kind: &str) -> Error {
    match kind.parse::<Kind>() {
        Err(e) => e,
        Ok(_) => Error::input(format!("{kind} is not refused")),
    }
}

/// Flags of the prescription's fields, for messages.
fn flag_message(e: Error) -> Error {
    let Error::Input(m) = &e else { return e };
    let mut m = m.clone();
    for (field, flag) in [
        ("from_deg", "--from"),
        ("to_deg", "--to"),
        ("angles_deg", "--angles"),
        ("start_deg", "--start"),
        ("knee_deg", "--knee"),
        ("hip_deg", "--hip"),
        ("speed_deg_s", "--speed"),
        ("duration_s", "--duration"),
        ("accel_deg_s2", "--accel"),
        ("hold_s", "--hold"),
        ("rest_s", "--rest"),
        ("shift_mm", "--shift-mm"),
        ("force_n", "--force"),
        ("ramp_s", "--ramp"),
        ("rate_hz", "--rate"),
        ("reps", "--reps"),
    ] {
        m = m.replace(field, flag);
    }
    Error::Input(m)
}

fn run_prescription(
    model: &ModelArgs,
    mut p: Prescription,
    dir: Option<&Path>,
    o: &OutputArgs,
) -> Result<i32> {
    let from_file = dir.is_some();
    if let Some(r) = o.rate {
        p.rate_hz = Some(r);
    }
    if let Some(n) = &o.name {
        p.name = Some(n.clone());
    } else if p.name.is_none() {
        p.name = o
            .out
            .as_deref()
            .and_then(|f| f.file_stem())
            .map(|s| s.to_string_lossy().into_owned());
    }
    let patient = match (&o.patient, &p.patient) {
        (Some(file), None) => Patient::from_file(file).map_err(|e| e.context("--patient"))?,
        (Some(_), Some(_)) => {
            return Err(Error::input(
                "--patient: the prescription file names its patient already",
            ))
        }
        (None, Some(_)) => p.patient_in(dir)?,
        (None, None) => {
            return Err(Error::input(
                "--patient FILE is required: the leg's dimensions and where it lies \
                 (`pkm exercise patient` prints an example)",
            ))
        }
    };
    p.patient = Some(PatientSource::Inline(Box::new(patient)));
    p.validate()
        .map_err(|e| if from_file { e } else { flag_message(e) })?;
    if !o.uses_layout() {
        let load = o.load.spec()?;
        let limits = o.limits.spec()?;
        if load != Default::default() || limits != Default::default() {
            return Err(Error::input(
                "the load and limit options are used by --check, --lab and --report only",
            ));
        }
        let layout = [
            ("--geometry", model.geometry.is_some()),
            ("--geometry-file", model.geometry_file.is_some()),
            ("--geometry-values", model.geometry_values.is_some()),
            ("--set", model.set.is_some()),
        ];
        if let Some((flag, _)) = layout.iter().find(|(_, g)| *g) {
            return Err(Error::input(format!(
                "{flag} names the layout of --check, --lab and --report; give one of them"
            )));
        }
    }
    if o.catalogue.is_some() {
        // The holes' layouts are searched: a layout named too would be ignored.
        super::args::refuse_layout_options(model, "exercise --catalogue")?;
    }
    let seat = o.seat.spec()?;
    let mut limits = o.limits.spec()?;
    if seat.auto && o.lab.is_some() && limits.profile.is_none() {
        // The seat is chosen for the controller's files: under their profile.
        limits.profile = Some(Profile::Lab);
    }
    let request = ExerciseRequest {
        prescription: p,
        check: o.check || (seat.auto && o.uses_layout()),
        model: model.spec()?,
        load: o.load.spec()?,
        limits,
        catalogue: o.catalogue.as_deref().map(Into::into),
        seat,
    };
    if super::args::print_request(&request)? {
        // Printing the request writes nothing: no directory is made.
        return Ok(0);
    }
    if let Some(dir) = &o.lab {
        pkm_report::fs::ensure_output_dir(dir, "--lab")?;
    }
    if let Some(dir) = &o.report {
        pkm_report::fs::ensure_output_dir(dir, "--report")?;
    }
    let answer =
        request
            .run(&RunContext::new())
            .map_err(|e| if from_file { e } else { flag_message(e) })?;
    let ex = &answer.exercise;
    for n in &ex.notes {
        eprintln!(
            "pkm: warning: {}",
            if from_file {
                n.clone()
            } else {
                flag_message(Error::Input(n.clone())).to_string()
            }
        );
    }
    let traj = ex.trajectory()?;
    let mut code = if answer.usable() { 0 } else { 1 };
    let out = match &o.out {
        Some(path) => {
            let text = format!(
                "# pkm prescription: {} (a trajectory file every pkm command reads)\n{}",
                ex.description,
                ex.prescription.to_toml_string()?
            );
            pkm_report::fs::write_atomic(path, text.as_bytes())?;
            Some(path.display().to_string())
        }
        None => None,
    };
    let mut export = None;
    let mut report_page = None;
    if o.lab.is_some() || o.report.is_some() {
        // The layout the answer ran on (with a catalogue, the one found on the holes).
        let m = match (&request.catalogue, &answer.check) {
            (Some(_), Some(c)) => Some(
                request
                    .model
                    .on_values(c.report.geometry, Some(c.report.geometry_label.clone()))
                    .model()?,
            ),
            // No layout of the holes runs it: no files, the answer says why.
            (Some(_), None) => None,
            _ => Some(model.model()?),
        };
        if let Some(m) = m {
            o.load.refuse_beside_force([&traj])?;
            if let Some(dir) = &o.lab {
                let opts = check_options(model, &m, &o.load, &o.limits, Profile::Lab)?;
                let name = pkm_report::export::file_stem(&format!("{}_{}", ex.name, m.label()));
                let tolerance = o.limits.spec()?.tolerance()?;
                let outcome = pkm_report::export::export(
                    &m,
                    &traj,
                    ex.derived.rate_hz,
                    &opts,
                    tolerance.as_ref(),
                    dir,
                    &name,
                    false,
                )?;
                if outcome.reason.is_some() {
                    code = 1;
                }
                export = Some(outcome);
            }
            if let Some(dir) = &o.report {
                let opts = check_options(model, &m, &o.load, &o.limits, Profile::Paper)?;
                let report = pkm_report::sections::exercise_report(&m, ex, &traj, &opts)?;
                report_page = Some(pkm_report::html::write(dir, &report)?.display().to_string());
            }
        }
    }
    if o.json {
        print_json(&Generated {
            answer: &answer,
            out,
            export,
            report: report_page,
        })?;
        return Ok(code);
    }
    print_text(&pkm_report::text::exercise_text(ex))?;
    if let Some(f) = &out {
        outln!("wrote {f}");
    }
    if let Some(seat) = &answer.seat {
        print_text(&pkm_report::text::seat_text(seat))?;
    }
    if let Some(h) = &answer.on_holes {
        match (&h.layout, &h.holes) {
            (Some(layout), Some(holes)) => {
                outln!("on the holes: layout {layout}");
                print_text(&pkm_report::text::anchor_hole_table(holes))?;
            }
            _ => outln!(
                "on the holes: {}",
                h.reason.as_deref().unwrap_or("no layout runs it")
            ),
        }
    }
    if let Some(check) = &answer.check {
        outln!(
            "check on geometry {}, robot {}:",
            check.report.geometry_label,
            check.robot
        );
        print_text(&pkm_report::text::check_text(&check.report))?;
    }
    if let Some(outcome) = &export {
        match &outcome.reason {
            Some(reason) => outln!("{reason}"),
            None => outln!(
                "wrote {}, {}{} ({} rows at {} Hz, checked under the lab profile: {})",
                outcome.cart.as_deref().unwrap_or("?"),
                outcome.qinde.as_deref().unwrap_or("?"),
                outcome
                    .force
                    .as_deref()
                    .map_or(String::new(), |f| format!(", {f}")),
                outcome.rows,
                pkm_core::text::number(ex.derived.rate_hz),
                outcome.check.margins.summary()
            ),
        }
    }
    if let Some(page) = &report_page {
        outln!("wrote {page}");
    }
    if code != 0 {
        let file = out.as_deref().unwrap_or("FILE.toml");
        let write = if out.is_none() {
            "write it with --out FILE.toml, then "
        } else {
            ""
        };
        outln!(
            "this layout cannot run the exercise: {write}look for one that can with `pkm holes \
             {file}` (the bored holes) or `pkm optimize {file}` (any anchors)"
        );
    }
    Ok(code)
}

fn inspect_cmd(model: &ModelArgs, a: &InspectArgs) -> Result<i32> {
    let patient = Patient::from_file(&a.patient).map_err(|e| e.context("--patient"))?;
    let m = model.model()?;
    let traj = a.traj.load(&m)?;
    let i = inspect(&traj, &patient, a.series)?;
    if a.json {
        print_json(&i)?;
        return Ok(0);
    }
    print_text(&pkm_report::text::inspection_text(&i, &patient))?;
    Ok(0)
}

fn reach_cmd(model: &ModelArgs, a: &ReachArgs) -> Result<i32> {
    let kind = a.kind;
    let mut p = Prescription::new(kind);
    p.from_deg = Some(a.from);
    p.to_deg = a.to;
    p.knee_deg = a.knee;
    p.rate_hz = a.rate;
    a.pace.apply(&mut p)?;
    let patient = Patient::from_file(&a.patient).map_err(|e| e.context("--patient"))?;
    p.patient = Some(PatientSource::Inline(Box::new(patient)));
    if a.catalogue.is_some() {
        // The holes' layouts are searched: a layout named too would be ignored.
        super::args::refuse_layout_options(model, "exercise reach --catalogue")?;
    }
    let request = ReachRequest {
        prescription: p,
        model: model.spec()?,
        catalogue: a.catalogue.as_deref().map(Into::into),
        load: a.load.spec()?,
        limits: a.limits.spec()?,
        step_deg: a.step,
        seat: a.seat.spec()?,
    };
    if super::args::print_request(&request)? {
        return Ok(0);
    }
    let answer = super::progress::Progress::delayed(
        0,
        "ends tried",
        a.json,
        std::time::Duration::from_millis(500),
    )
    .run(&request)
    .map_err(flag_message)?;
    if a.json {
        print_json(&answer)?;
    } else {
        let layout = answer.layout.as_deref().unwrap_or("none");
        match answer.reach_deg {
            Some(r) => outln!(
                "{} from {}°: reaches {r:.2}° (layout: {layout}; tried up to {}°, within {}°)",
                kind.as_str(),
                answer.from_deg,
                answer.limit_deg,
                request
                    .step_deg
                    .unwrap_or(pkm_core::request::DEFAULT_REACH_STEP_DEG)
            ),
            None => outln!(
                "{} from {}°: not even a sweep to {}° runs",
                kind.as_str(),
                answer.from_deg,
                answer.fails_at_deg.unwrap_or(answer.from_deg)
            ),
        }
        match &answer.seat {
            Some(seat) => print_text(&pkm_report::text::seat_text(seat))?,
            None => outln!(
                "hip at x = {:.3} m, z = {:.3} m",
                answer.hip_m[0],
                answer.hip_m[1]
            ),
        }
        if let Some(holes) = &answer.holes {
            print_text(&pkm_report::text::anchor_hole_table(holes))?;
        }
        if let Some(m) = &answer.margins {
            let least = |v: &[f64; 4]| v.iter().copied().fold(f64::INFINITY, f64::min);
            outln!(
                "margins there: stroke {:.1} mm, joint angle {:.1}°, min OTS {:.1}°, min |det Φx| \
                 {:.4}, max |F| {:.1} N",
                least(&m.stroke_mm),
                least(&m.joint_angle_margin_deg),
                m.min_ots_deg,
                m.min_abs_det,
                m.max_abs_force_n
            );
        }
        if let (Some(at), Some(why)) = (answer.fails_at_deg, &answer.reason) {
            outln!("at {at:.2}°: {why}");
        }
    }
    Ok(if answer.reached() { 0 } else { 1 })
}
