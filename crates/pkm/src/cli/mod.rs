//! The `pkm` command line: argument parsing (clap) and dispatch.
//!
//! Exit codes: 0 success, 1 an honest negative answer (infeasible), 2 bad input or a numerical
//! failure the user must act on.

mod args;
mod certify_cmds;
mod design_cmds;
mod exercise_cmds;
mod holes_cmds;
mod model_cmds;
mod progress;
#[cfg(test)]
mod reach;
#[cfg(test)]
mod reference;
mod report_cmds;
mod session_cmds;
mod traj_cmds;

use args::{print_json, refuse_layout_options, LayoutArgs, ModelArgs, RobotArgs};
use clap::{Parser, Subcommand};
use pkm_core::error::{Error, RequestError, Result};
use std::path::PathBuf;

/// Reconfiguration design of the 3UPS-RPU knee-rehabilitation parallel robot.
///
/// Units: metres and radians on input (`--pose`, `--geometry-values`, `--lengths`), unless an
/// option says otherwise; outputs name their units.
#[derive(Debug, Parser)]
#[command(name = "pkm", version, about, long_about = None)]
pub struct Cli {
    /// The robot and its joint limits, shared by every command.
    #[command(flatten)]
    pub robot: RobotArgs,
    /// The layout given before the command's name (as after it, on the commands that read one).
    #[command(flatten)]
    pub layout: LayoutArgs,
    /// Print the request JSON this command line states (the body `pkm serve` answers at
    /// `POST /api/<question>`) instead of answering it.
    #[arg(long, global = true)]
    pub print_request: bool,
    /// The command to run.
    #[command(subcommand)]
    pub command: Command,
}

/// The commands.
#[derive(Debug, Subcommand)]
pub enum Command {
    /// The robot description.
    #[command(subcommand)]
    Robot(RobotCommand),
    /// Anchor layouts: presets and the active one.
    #[command(subcommand)]
    Geometry(GeometryCommand),
    /// Evaluate one pose: lengths, det Φx, OTS angle, joint angles, actuator forces.
    Pose(model_cmds::PoseArgs),
    /// Forward kinematics: the pose from four actuator lengths.
    Fk(model_cmds::FkArgs),
    /// Inverse kinematics of a lab `ref_cart` file, written as `ref_qinde` rows.
    Ik(model_cmds::IkArgs),
    /// Exercises: the built-in library and trajectory files.
    #[command(subcommand)]
    Traj(traj_cmds::TrajCommand),
    /// Exercises as clinicians prescribe them: knee angles, speeds, holds and repetitions for a
    /// patient's leg, turned into a checked trajectory and the lab's files.
    #[command(subcommand)]
    Exercise(exercise_cmds::ExerciseCommand),
    /// Can this layout run this exercise? Singularity crossings, strokes, joint angles, forces.
    /// Exit 0 feasible, 1 infeasible, 2 bad input.
    Check(traj_cmds::CheckArgs),
    /// Prove (interval arithmetic) that a layout runs an exercise: det Φx keeps its sign and
    /// margin, strokes, joint angles and the profile's floors hold at every instant, and with
    /// --tolerance for every build. Exit 0 certified, 1 not certified or undecided, 2 bad input.
    Certify(certify_cmds::CertifyArgs),
    /// Follow the exercise's actuator lengths with forward kinematics, as the controller would,
    /// and report where the platform leaves the reference (another assembly mode).
    Track(traj_cmds::TrackArgs),
    /// Find the anchor layout for an exercise: least Σ F² subject to the paper's constraints,
    /// with multistart and dense verification. Exit 0 feasible, 1 none found, 2 bad input.
    Optimize(design_cmds::OptimizeArgs),
    /// The paper's two-stage study over Tr1-Tr8: 7 variables, median mobile platform, then 4
    /// variables; writes table2.md, table3.md, results.json and report.html with --out.
    Study(design_cmds::StudyArgs),
    /// Write the lab controller's reference files (`ref_cart_*.txt`, `ref_qinde_*.txt`) for an
    /// exercise on a layout; refuses (exit 1) an exercise the layout cannot run.
    Export(traj_cmds::ExportArgs),
    /// Draw one figure (SVG or PNG): det, ots, forces, power, lengths, angles, track, layout,
    /// map, holes.
    Plot(report_cmds::PlotArgs),
    /// The best layout of a hole catalogue for an exercise (an exact search over every
    /// combination of bored holes), or with --suggest the fewest new holes to bore. Exit 0 found,
    /// 1 none, 2 bad input.
    Holes(holes_cmds::HolesArgs),
    /// Split a session's exercises into the fewest catalogue layouts (fewest reconfigurations).
    /// Exit 0 all served, 1 some unserved, 2 bad input.
    Plan(holes_cmds::PlanArgs),
    /// Write a self-contained HTML report (with its SVG figures) for exercises on a layout.
    Report(report_cmds::ReportArgs),
    /// Read a session the lab controller recorded back against the model: forward kinematics
    /// of the measured lengths against the controller's, the singularity margins reached,
    /// tracking, the motion capture, the singularity evader, the forces commanded.
    Session(session_cmds::SessionArgs),
    /// Identify the layout's 11 numbers and the encoders' four length offsets from recorded
    /// sessions (motion capture against the encoders), regularized towards the nominal, and
    /// write the calibrated robot only when it does no worse on sessions it did not see. Exit
    /// 0 accepted, 1 refused, 2 bad input.
    Calibrate(session_cmds::CalibrateArgs),
    /// A local web server: the interactive designer page and a JSON API over the same
    /// questions (`POST /api/<question>` with a request JSON, see --print-request).
    Serve(crate::serve::ServeArgs),
    /// Print the JSON Schema of the questions' requests and answers (what `GET /api/schema`
    /// serves): every question keyed by name, or the one named.
    Schema {
        /// Only this question (pose, check, optimize, …).
        #[arg(value_name = "QUESTION")]
        question: Option<String>,
    },
}

/// `pkm robot ...`
#[derive(Debug, Subcommand)]
pub enum RobotCommand {
    /// Print the active robot description (TOML, or JSON with --json).
    Show {
        /// JSON instead of TOML.
        #[arg(long)]
        json: bool,
    },
    /// Read the lab controller's `config_params.yaml` and write a pkm robot file of the robot
    /// named by --robot (`robot_3ups_rpu`, the default, or `robot_5p`; the presets' names
    /// upv-3ups-rpu and upv-5p work too): its hole configurations, bodies with their inertia and
    /// strokes; the rest (joint limits, friction, boot, capacity) from the matching preset.
    Import {
        /// The lab's configuration file.
        #[arg(value_name = "CONFIG.yaml")]
        file: PathBuf,
        /// Write the robot file here instead of printing it.
        #[arg(long, value_name = "FILE")]
        out: Option<PathBuf>,
    },
}

/// `pkm geometry ...`
#[derive(Debug, Subcommand)]
pub enum GeometryCommand {
    /// Print the active layout: the 11 numbers, the paper's 7 when they apply, TOML.
    Show {
        #[command(flatten)]
        layout: LayoutArgs,
        /// JSON output.
        #[arg(long)]
        json: bool,
    },
    /// List the robot's hole configurations (CF0-CF8 of the 3UPS-RPU, CF1-CF8 of upv-5p).
    List {
        /// JSON output.
        #[arg(long)]
        json: bool,
    },
}

/// Parse the arguments, run, and return the process exit code.
pub fn main_with_args<I, T>(args: I) -> i32
where
    I: IntoIterator<Item = T>,
    T: Into<std::ffi::OsString> + Clone,
{
    let args: Vec<std::ffi::OsString> = args.into_iter().map(Into::into).collect();
    if let Some(flag) = global_given_twice(&args) {
        eprintln!(
            "pkm: error: {flag} is given twice (before the command and after it, where the later \
             would win unseen): give it once"
        );
        return 2;
    }
    let cli = match Cli::try_parse_from(args) {
        Ok(c) => c,
        Err(e) => {
            let code = if e.use_stderr() { 2 } else { 0 };
            let _ = e.print();
            return code;
        }
    };
    match run(&cli) {
        Ok(code) => code,
        Err(e) => {
            eprintln!("pkm: error: {}", message(&e));
            e.exit_code()
        }
    }
}

/// The first global option (`--robot`, `--geometry`, `--set` …) given more than once: clap
/// takes an option given both before the command and after it silently, keeping the later.
fn global_given_twice(args: &[std::ffi::OsString]) -> Option<String> {
    use clap::CommandFactory;
    let command = Cli::command();
    let globals = command
        .get_arguments()
        .filter(|a| a.is_global_set())
        .filter_map(|a| a.get_long());
    for long in globals {
        let (flag, with_value) = (format!("--{long}"), format!("--{long}="));
        let given = (args.iter().skip(1))
            .map(|a| a.to_string_lossy())
            .filter(|a| *a == flag || a.starts_with(&with_value))
            .count();
        if given > 1 {
            return Some(flag);
        }
    }
    None
}

/// An error for the command line: a request's field shown as the flag that sets it.
fn message(e: &Error) -> String {
    match e {
        Error::Request(r) => r.message_as(&flag_of(&r.field)),
        e => e.to_string(),
    }
}

/// The flag (or argument) that sets a request's field.
fn flag_of(field: &str) -> String {
    // A prescription's fields are its generator's flags.
    let field = field.strip_prefix("prescription.").unwrap_or(field);
    match field {
        "from_deg" => "--from".into(),
        "to_deg" => "--to".into(),
        "angles_deg" => "--angles".into(),
        "start_deg" => "--start".into(),
        "return_to_start" => "--no-return".into(),
        "knee_deg" => "--knee".into(),
        "hip_deg" => "--hip".into(),
        "speed_deg_s" => "--speed".into(),
        "duration_s" => "--duration".into(),
        "accel_deg_s2" => "--accel".into(),
        "hold_s" => "--hold".into(),
        "rest_s" => "--rest".into(),
        "ramp_s" => "--ramp".into(),
        "force_N" => "--force".into(),
        "load.wrench_vertices" | "wrench_vertices" => "--wrench-polytope".into(),
        "registration" => "--no-registration".into(),
        "exercise" | "exercise.name" => "TRAJ".into(),
        "exercises" => "TRAJ...".into(),
        "sessions" => "DIR...".into(),
        "load" => "--load/--torque/--force-point".into(),
        "load.force_N" => "--load".into(),
        "load.torque_N_m" => "--torque".into(),
        "load.point_m" => "--force-point".into(),
        "limits.max_force_N" => "--max-force-n".into(),
        "lengths_m" => "--lengths".into(),
        "sampling.dt_s" => "--dt".into(),
        "sampling.to_s" => "--to".into(),
        "limits" => "--stroke-margin-mm/--angle-margin-deg".into(),
        "sampling.from_s" => "--from/--to".into(),
        "rate_hz" => "--rate".into(),
        "from_s" => "--from".into(),
        "to_s" => "--to".into(),
        "dir" => "DIR".into(),
        "step_deg" => "--step".into(),
        "seat.auto" => "--seat".into(),
        "height_m" => "--height".into(),
        "mass_kg" => "--mass".into(),
        "seat.range" | "seat.range.hip_z_m" => "--seat-height".into(),
        "seat.range.hip_x_m" => "--seat-fore-aft".into(),
        "seat.range.hip_deg" => "--seat-thigh".into(),
        "question" => "QUESTION".into(),
        f if f.starts_with('-') => f.into(),
        f => format!("--{}", f.rsplit('.').next().unwrap_or(f).replace('_', "-")),
    }
}

impl Command {
    /// The layout options given after the command's name, on the commands that read a layout;
    /// the command's name on the others.
    fn layout(&self) -> std::result::Result<&LayoutArgs, &'static str> {
        match self {
            Command::Geometry(GeometryCommand::Show { layout, .. })
            | Command::Traj(traj_cmds::TrajCommand::Show { layout, .. }) => Ok(layout),
            Command::Exercise(c) => exercise_cmds::layout_of(c),
            Command::Pose(a) => Ok(&a.layout),
            Command::Fk(a) => Ok(&a.layout),
            Command::Ik(a) => Ok(&a.layout),
            Command::Check(a) => Ok(&a.layout),
            Command::Certify(a) => Ok(&a.layout),
            Command::Track(a) => Ok(&a.layout),
            Command::Optimize(a) => Ok(&a.layout),
            Command::Export(a) => Ok(&a.layout),
            Command::Plot(a) => Ok(&a.layout),
            Command::Report(a) => Ok(&a.layout),
            Command::Session(a) => Ok(&a.layout),
            Command::Calibrate(a) => Ok(&a.layout),
            Command::Robot(RobotCommand::Show { .. }) => Err("robot show"),
            Command::Robot(RobotCommand::Import { .. }) => Err("robot import"),
            Command::Geometry(GeometryCommand::List { .. }) => Err("geometry list"),
            Command::Traj(traj_cmds::TrajCommand::List { .. }) => Err("traj list"),
            Command::Study(_) => Err("study"),
            Command::Holes(_) => Err("holes"),
            Command::Plan(_) => Err("plan"),
            Command::Serve(_) => Err("serve"),
            Command::Schema { .. } => Err("schema"),
        }
    }
}

/// Run a parsed command line; `Ok(code)` is 0 (success) or 1 (an honest negative answer).
pub fn run(cli: &Cli) -> Result<i32> {
    // The layout given before the command's name stands beside the one given after it; a
    // command without layout options refuses one given before.
    let model = &match cli.command.layout() {
        Ok(after) => ModelArgs::of(&cli.robot, after.with_before(&cli.layout)?),
        Err(command) => {
            let before = ModelArgs::of(&cli.robot, cli.layout.clone());
            refuse_layout_options(&before, command)?;
            before
        }
    };
    if cli.print_request {
        let asks = matches!(
            &cli.command,
            Command::Pose(_)
                | Command::Fk(_)
                | Command::Check(_)
                | Command::Certify(_)
                | Command::Track(_)
                | Command::Optimize(_)
                | Command::Study(_)
                | Command::Holes(_)
                | Command::Plan(_)
                | Command::Export(_)
                | Command::Session(_)
                | Command::Calibrate(_)
                | Command::Report(_)
        ) || matches!(
            &cli.command,
            Command::Exercise(c) if exercise_cmds::states_a_request(c)
        );
        if !asks {
            let names: Vec<&str> = pkm_report::questions::ALL_QUESTIONS
                .iter()
                .map(|q| q.name())
                .collect();
            return Err(Error::input(format!(
                "--print-request: this command is not a question the server answers ({})",
                names.join(", ")
            )));
        }
        args::ask_to_print_requests();
    }
    if let Command::Serve(a) = &cli.command {
        return crate::serve::serve_cmd(a);
    }
    if let Command::Schema { question } = &cli.command {
        return schema_cmd(question.as_deref());
    }
    // --joint-limits where nothing reads them (the layout options are refused above).
    let unread_limits = match &cli.command {
        Command::Robot(RobotCommand::Import { .. }) => {
            Some("robot import`: edit the file it writes")
        }
        // --robot chooses the list (a robot with its own exercises lists those).
        Command::Traj(traj_cmds::TrajCommand::List { .. }) => {
            Some("traj list`: it lists exercises, not limits")
        }
        Command::Session(_) | Command::Calibrate(_) => {
            Some("session` or `pkm calibrate`: a recording is read as it is")
        }
        _ => None,
    };
    if let (Some(why), Some(_)) = (unread_limits, model.joint_limits) {
        return Err(Error::input(format!(
            "--joint-limits is not used by `pkm {why}"
        )));
    }
    // Every other command reads the robot: a bad --robot or --joint-limits is refused even where
    // the command then uses little of it. (`robot import` reads --robot as the lab file's key.)
    if !matches!(&cli.command, Command::Robot(RobotCommand::Import { .. })) {
        model.robot()?;
    }
    match &cli.command {
        Command::Robot(RobotCommand::Show { json }) => model_cmds::robot_show(model, *json),
        Command::Robot(RobotCommand::Import { file, out }) => {
            model_cmds::robot_import(model, file, out.as_deref())
        }
        Command::Geometry(GeometryCommand::Show { json, .. }) => {
            model_cmds::geometry_show(model, *json)
        }
        Command::Geometry(GeometryCommand::List { json }) => {
            model_cmds::geometry_list(model, *json)
        }
        Command::Pose(a) => model_cmds::pose(model, a),
        Command::Fk(a) => model_cmds::fk(model, a),
        Command::Ik(a) => model_cmds::ik(model, a),
        Command::Traj(c) => traj_cmds::traj(model, c),
        Command::Exercise(c) => exercise_cmds::exercise_cmd(model, c),
        Command::Check(a) => traj_cmds::check_cmd(model, a),
        Command::Track(a) => traj_cmds::track_cmd(model, a),
        Command::Certify(a) => certify_cmds::certify_cmd(model, a),
        Command::Optimize(a) => design_cmds::optimize_cmd(model, a),
        Command::Study(a) => design_cmds::study_cmd(model, a),
        Command::Export(a) => traj_cmds::export_cmd(model, a),
        Command::Plot(a) => report_cmds::plot_cmd(model, a),
        Command::Report(a) => report_cmds::report_cmd(model, a),
        Command::Session(a) => session_cmds::session_cmd(model, a),
        Command::Calibrate(a) => session_cmds::calibrate_cmd(model, a),
        Command::Holes(a) => holes_cmds::holes_cmd(model, a),
        Command::Plan(a) => holes_cmds::plan_cmd(model, a),
        Command::Serve(a) => crate::serve::serve_cmd(a),
        Command::Schema { question } => schema_cmd(question.as_deref()),
    }
}

/// `pkm schema [QUESTION]`.
fn schema_cmd(question: Option<&str>) -> Result<i32> {
    let doc = pkm_report::questions::schema_document();
    match question {
        None => print_json(&doc)?,
        Some(q) => match doc.get(q) {
            Some(entry) => print_json(entry)?,
            None => {
                let names: Vec<&str> = pkm_report::questions::ALL_QUESTIONS
                    .iter()
                    .map(|q| q.name())
                    .collect();
                return Err(Error::Request(RequestError::new(
                    "question",
                    q,
                    format!("not a question: expected one of {}", names.join(", ")),
                )));
            }
        },
    }
    Ok(0)
}
