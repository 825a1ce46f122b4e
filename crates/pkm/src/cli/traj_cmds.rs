//! `pkm traj`, `pkm check`, `pkm track`: exercises and the feasibility answer.

use super::args::{
    outln, print_json, print_text, LimitsArgs, LoadArgs, ModelArgs, SamplingArgs, TrajArgs,
};
use clap::{Args, Subcommand};
use pkm_core::error::{Error, Result};
use pkm_core::feasibility::Profile;
use pkm_core::request::{CheckRequest, TrackRequest};
use pkm_core::request::{Question, RunContext};
use pkm_core::trajectory::{
    builtin_description, builtin_names, summarize, BuiltinList, DENSE_STEP_S,
};
use std::path::PathBuf;

/// `pkm traj ...`
#[derive(Debug, Subcommand)]
// Parsed once per run: the size of a variant does not matter.
#[allow(clippy::large_enum_variant)]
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
        #[command(flatten)]
        layout: super::args::LayoutArgs,
        /// JSON output.
        #[arg(long)]
        json: bool,
    },
}

/// Arguments of `pkm check`.
#[derive(Debug, Args)]
pub struct CheckArgs {
    #[command(flatten)]
    pub layout: super::args::LayoutArgs,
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
    pub layout: super::args::LayoutArgs,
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
            ..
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

pub(super) fn check_cmd(model: &ModelArgs, a: &CheckArgs) -> Result<i32> {
    let request = CheckRequest {
        model: model.spec()?,
        exercise: a.traj.spec()?,
        sampling: a.sampling.spec(),
        load: a.load.spec()?,
        limits: a.limits.spec()?,
        builds: a.builds,
        series: a.series,
    };
    if super::args::print_request(&request)? {
        return Ok(0);
    }
    let bar =
        super::progress::Progress::delayed(0, "check", a.json, std::time::Duration::from_secs(1));
    let answer = bar.run(&request)?;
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
        exercise: a.traj.spec()?,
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
    if super::args::print_request(&request)? {
        return Ok(0);
    }
    // The series are kept for the files; the JSON shows them only when asked for.
    let report = TrackRequest {
        series: true,
        ..request.clone()
    }
    .run(&RunContext::new())?;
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
    pub layout: super::args::LayoutArgs,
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
        exercise: a.traj.spec()?,
        load: a.load.spec()?,
        limits: a.limits.spec()?,
        rate_hz: Some(a.rate),
        name: a.name.clone(),
        controller_config: a.controller_config,
    };
    if super::args::print_checked(&request, || request.validate())? {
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
