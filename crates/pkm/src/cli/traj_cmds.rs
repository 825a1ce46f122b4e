//! `pkm traj`, `pkm check`, `pkm track`: exercises and the feasibility answer.

use super::{outln, print_json, print_text, ModelArgs};
use clap::{Args, Subcommand};
use pkm_core::check::CheckOptions;
use pkm_core::error::{Error, Result};
use pkm_core::feasibility::{Limits, Profile};
use pkm_core::model::Model;
use pkm_core::request::{
    CheckRequest, ExerciseSpec, LimitsSpec, LoadSpec, SamplingSpec, TrackRequest,
};
use pkm_core::robot::parse_list;
use pkm_core::statics::{ExternalLoad, StaticsOptions};
use pkm_core::trajectory::{
    builtin_description, builtin_names, summarize, BuiltinList, Samples, Trajectory, DENSE_STEP_S,
};
use std::path::PathBuf;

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
        self.spec().given()
    }

    /// The exercise part of a request.
    pub fn spec(&self) -> ExerciseSpec {
        ExerciseSpec {
            name: self.traj.clone(),
            cart: self.cart.clone(),
            qinde: self.qinde.clone(),
            lab_dir: self.lab_dir.clone(),
            inline: None,
            force_file: self.force_file.clone(),
        }
    }

    /// Resolve to a trajectory; the model is needed for `--qinde` and lab folders.
    pub fn load(&self, model: &Model) -> Result<Trajectory> {
        let r = self.spec().resolve(model)?;
        for n in &r.notes {
            eprintln!("note: {n}");
        }
        Ok(r.trajectory)
    }
}

/// The time grid.
#[derive(Debug, Args, Clone)]
pub struct SamplingArgs {
    /// Dense grid step (s); default 0.01, the controller's tick.
    #[arg(long, value_name = "SECONDS", allow_hyphen_values = true)]
    pub dt: Option<f64>,
    /// Instead of a step, this many samples evenly in time (both ends included).
    #[arg(long, value_name = "N", conflicts_with = "dt")]
    pub samples: Option<usize>,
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
            dt: self.dt,
            samples: self.samples,
            from: self.from,
            to: self.to,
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
            wrench_box: self
                .wrench_box
                .as_deref()
                .map(|s| parse_list::<6>(s, "--wrench-box"))
                .transpose()?,
            wrench_frame: match &polytope {
                Some(p) => Some(p.frame),
                None => self
                    .wrench_frame
                    .as_deref()
                    .map(|s| s.parse().map_err(|e: Error| e.context("--wrench-frame")))
                    .transpose()?,
            },
            wrench_vertices: polytope.map(|p| p.vertices),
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

/// `pkm traj ...`
#[derive(Debug, Subcommand)]
pub enum TrajCommand {
    /// List the built-in exercises.
    List {
        /// JSON output.
        #[arg(long)]
        json: bool,
    },
    /// Duration, ranges and definition (TOML) of an exercise.
    Show {
        #[command(flatten)]
        traj: TrajArgs,
        /// JSON output.
        #[arg(long)]
        json: bool,
    },
}

/// Arguments of `pkm check`.
#[derive(Debug, Args)]
pub struct CheckArgs {
    #[command(flatten)]
    pub traj: TrajArgs,
    #[command(flatten)]
    pub sampling: SamplingArgs,
    #[command(flatten)]
    pub load: LoadArgs,
    #[command(flatten)]
    pub limits: LimitsArgs,
    /// Builds checked within --tolerance beyond the nominal one and the sensitivity corners
    /// (default 256; needs --tolerance).
    #[arg(long, value_name = "N")]
    pub builds: Option<usize>,
    /// Add the per-sample values (lengths, det Φx, OTS, joint angles, forces, platform points)
    /// to the JSON output, thinned to at most N samples.
    #[arg(long, value_name = "N", requires = "json")]
    pub series: Option<usize>,
    /// JSON output.
    #[arg(long)]
    pub json: bool,
}

/// Arguments of `pkm track`.
#[derive(Debug, Args)]
pub struct TrackArgs {
    #[command(flatten)]
    pub traj: TrajArgs,
    #[command(flatten)]
    pub sampling: SamplingArgs,
    /// Feasibility profile: with `lab`, also report where the lab controller would stop the
    /// tracked platform (near singular, a limb at a limit, or an actuator past its capacity).
    #[arg(long, value_name = "paper|lab")]
    pub profile: Option<String>,
    /// The load the watched forces are computed under (with --profile; default the paper's).
    #[command(flatten)]
    pub load: LoadArgs,
    /// Departure threshold on any pose coordinate (m or rad).
    #[arg(long, default_value_t = 1e-4, value_name = "TOL")]
    pub tolerance: f64,
    /// Start each Newton solve from a linear extrapolation of the two previous poses instead of
    /// the previous pose.
    #[arg(long)]
    pub extrapolate: bool,
    /// Write `t x_ref z_ref θ_ref ψ_ref x z θ ψ` rows of the tracking here.
    #[arg(long, value_name = "FILE")]
    pub out: Option<PathBuf>,
    /// Include the sampled series in the JSON.
    #[arg(long)]
    pub series: bool,
    /// JSON output.
    #[arg(long)]
    pub json: bool,
}

pub(super) fn traj(model: &ModelArgs, cmd: &TrajCommand) -> Result<i32> {
    match cmd {
        TrajCommand::List { json: as_json } => {
            let robot = model.robot()?;
            let made = pkm_core::exercise::robot_exercises(&robot)?;
            if !made.is_empty() {
                // The robot's own exercises, each generated to state its duration.
                let mut rows = Vec::new();
                for e in &made {
                    let ex = pkm_core::exercise::generate(&e.prescription, &e.patient)?;
                    rows.push(serde_json::json!({
                        "name": e.name,
                        "duration_s": ex.derived.duration_s,
                        "description": e.description,
                        "kind": e.prescription.kind.as_str(),
                    }));
                }
                if *as_json {
                    print_json(&serde_json::json!({
                        "robot": robot.name,
                        "patient": format!(
                            "standard: {} m, {} kg, right leg, seated for the robot's home pose",
                            pkm_core::exercise::library::STANDARD_HEIGHT_M,
                            pkm_core::exercise::library::STANDARD_MASS_KG
                        ),
                        "exercises": rows,
                    }))?;
                } else {
                    outln!(
                        "exercises made for {} (a standard patient: {} m, {} kg, right leg, seated \
                         for its home pose; the paper's tr1..tr8 are the 3UPS-RPU's):",
                        robot.name,
                        pkm_core::exercise::library::STANDARD_HEIGHT_M,
                        pkm_core::exercise::library::STANDARD_MASS_KG
                    );
                    for r in &rows {
                        outln!(
                            "{:<20} {:>6.2} s  {}",
                            r["name"].as_str().unwrap_or(""),
                            r["duration_s"].as_f64().unwrap_or(0.0),
                            r["description"].as_str().unwrap_or("")
                        );
                    }
                }
                return Ok(0);
            }
            let list = BuiltinList::all()?;
            if *as_json {
                print_json(&list)?;
            } else {
                for n in builtin_names() {
                    let t = pkm_core::trajectory::builtin(n)?;
                    outln!(
                        "{n:<15} {:>6.2} s  {}",
                        t.duration(),
                        builtin_description(n)?
                    );
                }
            }
            Ok(0)
        }
        TrajCommand::Show {
            traj,
            json: as_json,
        } => {
            let m = model.model()?;
            let t = traj.load(&m)?;
            let summary = summarize(&t, DENSE_STEP_S)?;
            if *as_json {
                print_json(&summary)?;
            } else {
                outln!("{summary}");
                if let Some(d) = &summary.definition_toml {
                    outln!("\ndefinition (TOML):\n{d}");
                }
            }
            Ok(0)
        }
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

pub(super) fn check_cmd(model: &ModelArgs, a: &CheckArgs) -> Result<i32> {
    let request = CheckRequest {
        model: model.spec()?,
        exercise: a.traj.spec(),
        sampling: a.sampling.spec(),
        load: a.load.spec()?,
        limits: a.limits.spec()?,
        builds: a.builds,
        series: a.series,
    };
    if super::print_request(&request)? {
        return Ok(0);
    }
    let bar =
        super::progress::Progress::delayed(0, "check", a.json, std::time::Duration::from_secs(1));
    let answer = request.run(&|k, n| bar.set_of(k as u64, n as u64))?;
    bar.finish();
    for n in &answer.notes {
        eprintln!("note: {n}");
    }
    if a.json {
        print_json(&answer)?;
    } else {
        outln!(
            "geometry {}, robot {}",
            answer.report.geometry_label,
            answer.robot
        );
        print_text(&pkm_report::text::check_text(&answer.report))?;
    }
    Ok(answer.acceptance().exit_code())
}

pub(super) fn track_cmd(model: &ModelArgs, a: &TrackArgs) -> Result<i32> {
    let request = TrackRequest {
        model: model.spec()?,
        exercise: a.traj.spec(),
        sampling: a.sampling.spec(),
        profile: match &a.profile {
            Some(p) => Some(p.parse().map_err(|e: Error| e.context("--profile"))?),
            None => None,
        },
        load: a.load.spec()?,
        tolerance: a.tolerance,
        extrapolate: a.extrapolate,
        series: a.series,
    };
    let report = request.run_with_series()?;
    let m = request.model.model()?;
    let samples = report.times.len();
    if let Some(path) = &a.out {
        let mut text = String::new();
        for (k, x) in report.tracked.iter().enumerate() {
            let r = report.reference[k];
            text.push_str(&format!(
                "{:.6} {:.6} {:.6} {:.6} {:.6} {:.6} {:.6} {:.6} {:.6}\n",
                report.times[k], r[0], r[1], r[2], r[3], x[0], x[1], x[2], x[3]
            ));
        }
        pkm_report::fs::write_atomic(path, text.as_bytes())?;
    }
    if a.json {
        print_json(&request.shown(report.clone()))?;
    } else {
        outln!(
            "FK tracking of {} on geometry {} ({samples} samples)",
            report.trajectory,
            m.label(),
        );
        match &report.departure {
            None => outln!(
                "the tracked pose follows the reference (max deviation {:.2e})",
                report.max_deviation
            ),
            Some(d) => {
                outln!(
                    "the tracked pose leaves the reference at t = {:.2} s: reference {}, tracked {} — \
                     another assembly mode",
                    d.t,
                    pkm_core::kinematics::describe_pose(&d.reference_pose, 4),
                    pkm_core::kinematics::describe_pose(&d.tracked_pose, 4)
                );
                if let Some(j) = &d.jump {
                    outln!("{}", j.describe());
                }
            }
        }
        if !report.det_sign_changes.is_empty() {
            let n = report.det_sign_changes.len();
            let ts: Vec<String> = report
                .det_sign_changes
                .iter()
                .take(8)
                .map(|t| format!("{t:.2}"))
                .collect();
            let more = if n > 8 {
                format!(" and {} more times", n - 8)
            } else {
                String::new()
            };
            outln!(
                "det Φx of the tracked pose changes sign at t = {} s{more}",
                ts.join(", ")
            );
        }
        if let Some(stop) = &report.controller_stop {
            let names: Vec<String> = stop.constraints.iter().map(|c| c.to_string()).collect();
            outln!(
                "the controller would stop the tracked platform at t = {:.2} s: {}",
                stop.t,
                names.join(", ")
            );
        }
        if let Some(t) = report.lost_at {
            outln!(
                "forward kinematics lost the platform at t = {t:.2} s (Newton did not converge)"
            );
        }
    }
    Ok(report.exit_code())
}

/// Arguments of `pkm export`.
#[derive(Debug, Args)]
pub struct ExportArgs {
    #[command(flatten)]
    pub traj: TrajArgs,
    /// Rows per second (the lab's controller: 100).
    #[arg(long, default_value_t = 100.0, allow_hyphen_values = true)]
    pub rate: f64,
    /// Directory for `ref_cart_<name>.txt` and `ref_qinde_<name>.txt`.
    #[arg(long, value_name = "DIR")]
    pub out: PathBuf,
    /// File name part (default: the exercise's name and the geometry's).
    #[arg(long)]
    pub name: Option<String>,
    /// Also write `config_params_<name>.yaml`: the lab controller's configuration entries for
    /// the layout (robot key, the layout as a numbered configuration in m and rad, bodies,
    /// strokes), which `pkm robot import` reads back. A layout of no hole configuration gets the
    /// first number the robot does not use.
    #[arg(long)]
    pub controller_config: bool,
    #[command(flatten)]
    pub load: LoadArgs,
    #[command(flatten)]
    pub limits: LimitsArgs,
    /// JSON output.
    #[arg(long)]
    pub json: bool,
}

pub(super) fn export_cmd(model: &ModelArgs, a: &ExportArgs) -> Result<i32> {
    use pkm_report::export::{export, file_stem};
    let request = pkm_core::request::ExportRequest {
        model: model.spec()?,
        exercise: a.traj.spec(),
        load: a.load.spec()?,
        limits: a.limits.spec()?,
        rate_hz: Some(a.rate),
        name: a.name.clone(),
        controller_config: a.controller_config,
    };
    if super::print_request(&request)? {
        return Ok(0);
    }
    let prepared = request.prepare()?;
    for n in &prepared.notes {
        eprintln!("note: {n}");
    }
    let (m, t, opts) = (&prepared.model, &prepared.trajectory, &prepared.options);
    let name = file_stem(
        &prepared
            .name
            .clone()
            .unwrap_or_else(|| format!("{}_{}", t.name(), m.label())),
    );
    if opts.limits.profile == Profile::Paper {
        eprintln!(
            "pkm: warning: exporting under the paper's profile: the lab's 38° joints and its \
             controller's near-singular criterion are not checked"
        );
    }
    let outcome = export(
        m,
        t,
        prepared.rate_hz,
        opts,
        prepared.tolerance.as_ref(),
        &a.out,
        &name,
        prepared.controller_config,
    )?;
    if a.json {
        print_json(&outcome)?;
    }
    if let Some(reason) = &outcome.reason {
        if !a.json {
            eprintln!("pkm: {reason}; see `pkm check`");
        }
        return Ok(1);
    }
    let report = &outcome.check;
    if !report.near_singular.is_empty() {
        eprintln!(
            "pkm: warning: {} near-singular stretch(es) ({}), min OTS {:.2}°",
            report.near_singular.len(),
            report.limits.lab_criterion.describe(),
            report.min_ots_deg
        );
    }
    if !a.json {
        outln!(
            "wrote {}, {}{} and {} ({} rows every {} s, profile {}, {})",
            outcome.cart.as_deref().unwrap_or("?"),
            outcome.qinde.as_deref().unwrap_or("?"),
            outcome
                .force
                .as_deref()
                .map_or(String::new(), |f| format!(", {f}")),
            outcome.metadata.as_deref().unwrap_or("?"),
            outcome.rows,
            outcome.period_s,
            opts.limits.profile,
            pkm_report::sections::describe_load(opts, t.force())
        );
        outln!("margins: {}", report.margins.summary());
        if let (Some(f), Some(n)) = (&outcome.controller_config, outcome.controller_config_number) {
            outln!("wrote {f}: the controller's configuration {n} for this layout");
        }
    }
    Ok(0)
}
