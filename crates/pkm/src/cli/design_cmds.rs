//! `pkm optimize` and `pkm study`.

use super::args::{outln, print_json, print_text, ModelArgs};
use super::args::{GridArgs, LimitsArgs, LoadArgs, TrajArgs};
use clap::Args;
use pkm_core::design::{Objective, SolverKind, SOLVER_NAMES};
use pkm_core::error::{Error, Result};
use pkm_core::request::Question;
use pkm_core::request::{
    OptimizeRequest, StudyRequest, DEFAULT_DENSE_ROUNDS, DEFAULT_MAX_EVALS, DEFAULT_SEED,
    DEFAULT_STARTS, DEFAULT_VARS, DEFAULT_VIA,
};
use pkm_core::robot::parse_list;
use pkm_core::workflow::MobileRule;

/// Arguments of `pkm optimize`.
#[derive(Debug, Args)]
pub struct OptimizeArgs {
    #[command(flatten)]
    pub layout: super::args::LayoutArgs,
    #[command(flatten)]
    pub traj: TrajArgs,
    /// Free variables: 7 (R, Rm, ds, βFD, βFI, βMD, βMI), 4 (R, ds, βFD, βFI) or 11 (every
    /// anchor: R1..R4, β2, β3, r1..r3, α2, α3).
    #[arg(long, default_value_t = DEFAULT_VARS, value_parser = parse_vars)]
    pub vars: usize,
    /// With --vars 4: the fixed mobile platform Rm,βMD,βMI (m, rad); default the paper's median
    /// 0.23 m, 90°, 100°.
    #[arg(long, allow_hyphen_values = true, value_name = "RM,BMD,BMI")]
    pub fixed_mobile: Option<String>,
    /// Number of via points p.
    #[arg(long, default_value_t = DEFAULT_VIA)]
    pub via: usize,
    /// Number of starts (the start layout plus Sobol points over the bounds).
    #[arg(long, default_value_t = DEFAULT_STARTS)]
    pub starts: usize,
    /// Seed of the quasi-random starts.
    #[arg(long, default_value_t = DEFAULT_SEED)]
    pub seed: u32,
    /// Run this many consecutive seeds from --seed and keep the best, reporting their spread.
    #[arg(long, default_value_t = 1, value_name = "N")]
    pub seeds: usize,
    /// The paper's set-up: single start from the robot's design start (CF0 on the 3UPS-RPU, or
    /// --geometry), via-point constraints only.
    #[arg(long)]
    pub paper: bool,
    /// Local solver.
    #[arg(long, default_value = "slsqp", value_parser = super::args::typed::<SolverKind>(&SOLVER_NAMES))]
    pub solver: SolverKind,
    /// Evaluations allowed per local solve.
    #[arg(long, default_value_t = DEFAULT_MAX_EVALS)]
    pub max_evals: usize,
    /// Screened starts (best of distinct basins) solved to convergence.
    #[arg(long, value_name = "N")]
    pub polish: Option<usize>,
    /// Evaluations of the screening solve every start gets (0: solve every start to convergence).
    #[arg(long, value_name = "N")]
    pub screen_evals: Option<usize>,
    /// Basin hops from the best answer.
    #[arg(long, value_name = "N")]
    pub hops: Option<usize>,
    /// Starts at each corner of the anchor angles' box (every β and α at one of its bounds, the other variables quasi-random), beyond --starts: N × 16 more starts with 7 or 11 variables, N × 4 with 4.
    #[arg(long, value_name = "N")]
    pub angle_corners: Option<usize>,
    /// Rounds of dense verification.
    #[arg(long, default_value_t = DEFAULT_DENSE_ROUNDS)]
    pub dense_rounds: usize,
    /// The dense grid the layout is verified on, over the whole exercise.
    #[command(flatten)]
    pub sampling: GridArgs,
    /// Bounds lo:hi for each free variable, comma-separated (m, rad); default the paper's.
    #[arg(long, allow_hyphen_values = true, value_name = "LO:HI,...")]
    pub bounds: Option<String>,
    #[command(flatten)]
    pub load: LoadArgs,
    #[command(flatten)]
    pub limits: LimitsArgs,
    /// Accept the layout only with an interval certificate (`pkm certify`) of the limits over
    /// every instant, and every build within --tolerance if given.
    #[arg(long)]
    pub certify: bool,
    /// What to minimize over the via points: `sum-squares` (the paper's Σ F² at the nominal
    /// wrench), `worst-case` (the largest actuator force, the worst case over --wrench-box
    /// when given) or `headroom` (the smallest capacity headroom, maximized).
    #[arg(long, default_value = "sum-squares", value_parser = super::args::typed::<Objective>(&Objective::NAMES))]
    pub objective: Objective,
    /// JSON output.
    #[arg(long)]
    pub json: bool,
}

fn parse_vars(s: &str) -> std::result::Result<usize, String> {
    match s {
        "7" => Ok(7),
        "4" => Ok(4),
        "11" => Ok(11),
        _ => Err(format!("--vars takes 7, 4 or 11, not '{s}'")),
    }
}

fn parse_bounds(spec: &str) -> Result<Vec<[f64; 2]>> {
    let parts: Vec<&str> = spec.split(',').map(str::trim).collect();
    parts
        .iter()
        .enumerate()
        .map(|(i, p)| {
            let (lo, hi) = p.split_once(':').ok_or_else(|| {
                Error::input(format!("--bounds: pair {} '{p}' is not lo:hi", i + 1))
            })?;
            let parse = |s: &str| {
                s.trim().parse::<f64>().map_err(|_| {
                    Error::input(format!(
                        "--bounds: pair {} '{p}': '{s}' is not a number",
                        i + 1
                    ))
                })
            };
            Ok([parse(lo)?, parse(hi)?])
        })
        .collect()
}

pub(super) fn optimize_cmd(model: &ModelArgs, a: &OptimizeArgs) -> Result<i32> {
    let request = OptimizeRequest {
        model: model.spec()?,
        exercise: a.traj.spec()?,
        load: a.load.spec()?,
        limits: a.limits.spec()?,
        vars: a.vars,
        fixed_mobile: a
            .fixed_mobile
            .as_deref()
            .map(|s| parse_list::<3>(s, "--fixed-mobile"))
            .transpose()?,
        bounds: a.bounds.as_deref().map(parse_bounds).transpose()?,
        via: a.via,
        starts: a.starts,
        seed: a.seed,
        seeds: a.seeds,
        paper: a.paper,
        solver: a.solver,
        max_evals: a.max_evals,
        polish: a.polish,
        screen_evals: a.screen_evals,
        hops: a.hops,
        angle_corners: a.angle_corners,
        dense_rounds: a.dense_rounds,
        sampling: a.sampling.spec(),
        certify: a.certify,
        objective: a.objective,
    };
    request.validate()?;
    if super::args::print_request(&request)? {
        return Ok(0);
    }
    let total = request.total()?.unwrap_or(0);
    let outcome = super::progress::Progress::new(total as u64, "starts", a.json).run(&request)?;
    if a.json {
        print_json(&outcome)?;
    } else {
        outln!(
            "optimize {} ({} variables, {} via points)",
            outcome.exercise,
            outcome.variables.len(),
            a.via
        );
        print_text(&pkm_report::text::outcome_text(&outcome))?;
    }
    if let Some(why) = outcome.binding() {
        eprintln!("pkm: no usable layout: {why}");
    }
    Ok(outcome.acceptance().exit_code())
}

/// Arguments of `pkm study`.
#[derive(Debug, Args)]
pub struct StudyArgs {
    /// Write table2.md, table3.md and results.json here.
    #[arg(long, value_name = "DIR")]
    pub out: Option<std::path::PathBuf>,
    /// A study file (TOML): exercises, via, starts, seed, load_N, [rounding], [bounds].
    #[arg(long, value_name = "FILE")]
    pub file: Option<std::path::PathBuf>,
    /// Shared mobile platform of stage 2: `median` (the paper's rule) or `optimize` (also search
    /// the platform that gives every exercise a feasible 4-variable layout at least total cost).
    #[arg(long, default_value = "median", value_parser = super::args::typed::<MobileRule>(&["median", "optimize"]))]
    pub mobile: MobileRule,
    /// Starts per optimization (overrides the file).
    #[arg(long)]
    pub starts: Option<usize>,
    /// Sobol seed (overrides the file).
    #[arg(long)]
    pub seed: Option<u32>,
    /// Via points p (overrides the file).
    #[arg(long)]
    pub via: Option<usize>,
    /// Local solver.
    #[arg(long, default_value = "slsqp", value_parser = super::args::typed::<SolverKind>(&SOLVER_NAMES))]
    pub solver: SolverKind,
    #[command(flatten)]
    pub limits: LimitsArgs,
    /// Skip the buildable layouts (lab profile, ±1 mm / ±0.5° builds) the default study adds.
    #[arg(long)]
    pub no_buildable: bool,
    /// The hole catalogue whose exact best layout (`pkm holes`) each exercise gets beside the
    /// optimized ones: `built` (the holes bored for the robot's configurations), a catalogue
    /// file, or `none`.
    #[arg(long, default_value = "built", value_name = "built|FILE|none")]
    pub catalogue: String,
    /// The load every exercise is optimized under (default the study file's load_N, else the
    /// paper's), the wrench set every layout's force limits must hold for, the model switches
    /// and the force model (as `pkm check`'s).
    #[command(flatten)]
    pub load: LoadArgs,
    /// What every optimization of the study minimizes (see `pkm optimize --objective`).
    #[arg(long, default_value = "sum-squares", value_parser = super::args::typed::<Objective>(&Objective::NAMES))]
    pub objective: Objective,
    /// The dense grid every layout is verified on, over the whole exercise.
    #[command(flatten)]
    pub sampling: GridArgs,
    /// Print results.json instead of the tables.
    #[arg(long)]
    pub json: bool,
}

pub(super) fn study_cmd(model: &ModelArgs, a: &StudyArgs) -> Result<i32> {
    let limits = a.limits.spec()?;
    let request = StudyRequest {
        model: model.spec()?.robot_only(),
        file: a.file.clone(),
        mobile: a.mobile,
        starts: a.starts,
        seed: a.seed,
        via: a.via,
        solver: a.solver,
        limits,
        no_buildable: a.no_buildable,
        catalogue: a.catalogue.as_str().into(),
        load: a.load.spec()?,
        objective: a.objective,
        sampling: a.sampling.spec(),
    };
    if super::args::print_request(&request)? {
        // Printing the request writes nothing: the directory is not made.
        return Ok(0);
    }
    if let Some(dir) = &a.out {
        // Before the study's seconds of work, not after them.
        pkm_report::fs::ensure_output_dir(dir, "--out")?;
    }
    let robot = model.robot()?;
    let setup = request.setup(&robot)?;
    // Each stage's work is known when it begins (its searches' starts): the bar follows the
    // stages, each ending full.
    let bar = super::progress::Progress::new(0, "study", a.json);
    let answer = StudyRequest::run_setup(&robot, &setup, &|p| {
        bar.set_stage(
            &format!("study: {}", p.stage),
            p.done as u64,
            p.total as u64,
        )
    })?;
    bar.finish();
    let results = &answer.results;
    let t2 = pkm_report::study_tables::table2_markdown(results);
    let t3 = pkm_report::study_tables::table3_markdown(results);
    if let Some(dir) = &a.out {
        let json = serde_json::to_string_pretty(&answer)
            .map_err(|e| Error::Output(format!("cannot write results.json: {e}")))?;
        let bar = super::progress::Progress::new(setup.exercises.len() as u64, "report", a.json);
        let report =
            pkm_report::sections::study_report(&robot, &setup.exercises, results, &|| bar.inc())?;
        bar.finish();
        pkm_report::html::write_with(
            dir,
            &report,
            &[
                ("table2.md", t2.clone().into_bytes()),
                ("table3.md", t3.clone().into_bytes()),
                ("results.json", json.into_bytes()),
            ],
        )?;
    }
    if a.json {
        print_json(&answer)?;
    } else {
        // Table 2 carries the notes; Table 3 is shown without repeating them.
        let mut t3_tables = pkm_report::study_tables::table3(results);
        if let Some(last) = t3_tables.last_mut() {
            last.notes.clear();
        }
        let t3_shown: Vec<String> = t3_tables.iter().map(|t| t.to_markdown()).collect();
        outln!("{t2}\n{}", t3_shown.join("\n"));
        outln!(
            "study: {} exercises in {:.1} s",
            results.exercises.len(),
            results.seconds
        );
        if let Some(dir) = &a.out {
            outln!(
                "wrote {0}/table2.md, {0}/table3.md, {0}/results.json, {0}/report.html",
                dir.display()
            );
        }
    }
    Ok(if answer.usable { 0 } else { 1 })
}
