//! `pkm optimize` and `pkm study`.

use super::traj_cmds::{LimitsArgs, LoadArgs, TrajArgs};
use super::{outln, print_json, print_text, ModelArgs};
use clap::Args;
use pkm_core::design::{
    self, DesignSpace, OptimizeOptions, OptimizeOutcome, SolverKind, SOLVER_NAMES,
};
use pkm_core::error::{Error, Result};
use pkm_core::feasibility::Profile;
use pkm_core::robot::{parse_list, MobilePlatform};
use pkm_core::statics::ExternalLoad;
use pkm_core::workflow::{self, MobileRule};

/// Arguments of `pkm optimize`.
#[derive(Debug, Args)]
pub struct OptimizeArgs {
    #[command(flatten)]
    pub traj: TrajArgs,
    /// Free variables: 7 (R, Rm, ds, βFD, βFI, βMD, βMI), 4 (R, ds, βFD, βFI) or 11 (every
    /// anchor: R1..R4, β2, β3, r1..r3, α2, α3).
    #[arg(long, default_value_t = 7, value_parser = parse_vars)]
    pub vars: usize,
    /// With --vars 4: the fixed mobile platform Rm,βMD,βMI (m, rad); default the paper's median
    /// 0.23 m, 90°, 100°.
    #[arg(long, allow_hyphen_values = true, value_name = "RM,BMD,BMI")]
    pub fixed_mobile: Option<String>,
    /// Number of via points p.
    #[arg(long, default_value_t = 11)]
    pub via: usize,
    /// Number of starts (the start layout plus Sobol points over the bounds).
    #[arg(long, default_value_t = 160)]
    pub starts: usize,
    /// Seed of the quasi-random starts.
    #[arg(long, default_value_t = 1)]
    pub seed: u32,
    /// Run this many consecutive seeds from --seed and keep the best, reporting their spread.
    #[arg(long, default_value_t = 1, value_name = "N")]
    pub seeds: usize,
    /// The paper's set-up: single start from the robot's design start (CF0 on the 3UPS-RPU, or
    /// --geometry), via-point constraints only.
    #[arg(long)]
    pub paper: bool,
    /// Local solver.
    #[arg(long, default_value = "slsqp", value_parser = clap::builder::PossibleValuesParser::new(SOLVER_NAMES))]
    pub solver: String,
    /// Evaluations allowed per local solve.
    #[arg(long, default_value_t = 400)]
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
    /// Rounds of dense verification.
    #[arg(long, default_value_t = 8)]
    pub dense_rounds: usize,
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

fn parse_bounds(spec: &str, n: usize) -> Result<Vec<(f64, f64)>> {
    let parts: Vec<&str> = spec.split(',').map(str::trim).collect();
    if parts.len() != n {
        return Err(Error::input(format!(
            "--bounds: expected {n} lo:hi pairs, got {}",
            parts.len()
        )));
    }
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
            Ok((parse(lo)?, parse(hi)?))
        })
        .collect()
}

/// The design space from `--vars`, `--fixed-mobile` and `--bounds`.
pub fn design_space(
    robot: &pkm_core::robot::Robot,
    vars: usize,
    fixed_mobile: &Option<String>,
    bounds: &Option<String>,
) -> Result<DesignSpace> {
    let mobile = match fixed_mobile {
        Some(s) => {
            let m = parse_list::<3>(s, "--fixed-mobile")?;
            Some(MobilePlatform {
                platform_radius: m[0],
                beta_md: m[1],
                beta_mi: m[2],
            })
        }
        None => None,
    };
    if vars != 4 && mobile.is_some() {
        return Err(Error::input("--fixed-mobile applies to --vars 4 only"));
    }
    let space =
        DesignSpace::for_robot(vars, mobile, robot).map_err(|e| e.context("--fixed-mobile"))?;
    match bounds {
        Some(b) => {
            let n = space.dim();
            space
                .with_bounds(parse_bounds(b, n)?)
                .map_err(|e| e.context("--bounds"))
        }
        None => Ok(space),
    }
}

/// A human-readable summary of an outcome.
pub fn outcome_text(o: &OptimizeOutcome) -> String {
    use std::fmt::Write;
    let mut s = String::new();
    let verdict = match (o.feasible, o.dense_feasible) {
        (true, true) => "feasible layout found (via points and dense grid)",
        (true, false) => "feasible at the via points only: the dense check fails",
        _ => "no feasible layout found",
    };
    let _ = writeln!(s, "{verdict}");
    let _ = writeln!(
        s,
        "objective Σ F² = {:.4e} N² over the via points; {} starts (best from start {}, {}), {} evaluations, {:.2} s, solver {}",
        o.objective_n2,
        o.starts,
        o.start_index,
        serde_json::to_value(o.status).ok().and_then(|v| v.as_str().map(String::from)).unwrap_or_default(),
        o.evaluations,
        o.seconds,
        o.solver.as_str()
    );
    match &o.design {
        Some(d) => {
            let _ = writeln!(
                s,
                "layout: R = {:.1} mm, Rm = {:.1} mm, ds = {:.1} mm, βFD = {:.1}°, βFI = {:.1}°, βMD = {:.1}°, βMI = {:.1}°",
                d.r * 1e3,
                d.rm * 1e3,
                d.ds * 1e3,
                d.beta_fd.to_degrees(),
                d.beta_fi.to_degrees(),
                d.beta_md.to_degrees(),
                d.beta_mi.to_degrees()
            );
        }
        None => {
            let a = o.geometry.to_array();
            let _ = writeln!(
                s,
                "layout: R1..R4 = {:.1}, {:.1}, {:.1}, {:.1} mm, β2 = {:.1}°, β3 = {:.1}°, r1..r3 = {:.1}, {:.1}, {:.1} mm, α2 = {:.1}°, α3 = {:.1}°",
                a[0] * 1e3, a[1] * 1e3, a[2] * 1e3, a[3] * 1e3,
                a[4].to_degrees(), a[5].to_degrees(),
                a[6] * 1e3, a[7] * 1e3, a[8] * 1e3,
                a[9].to_degrees(), a[10].to_degrees()
            );
        }
    }
    let g: Vec<String> = o
        .geometry
        .to_array()
        .iter()
        .map(|v| format!("{v:.6}"))
        .collect();
    let _ = writeln!(s, "--geometry-values {}", g.join(","));
    let c = &o.confidence;
    let _ = writeln!(
        s,
        "confidence: {} local answers, {} distinct, {} reached the best{}",
        c.local_answers,
        c.distinct_optima,
        c.reached_best,
        if c.active_bounds.is_empty() {
            String::new()
        } else {
            format!("; at a bound: {}", c.active_bounds.join(", "))
        }
    );
    if let Some(sp) = &o.seeds {
        let objs: Vec<String> = sp
            .objectives_n2
            .iter()
            .map(|v| format!("{v:.4e}"))
            .collect();
        let _ = writeln!(
            s,
            "seeds {:?}: Σ F² = {} N², spread {:.2} %",
            sp.seeds,
            objs.join(", "),
            sp.spread_percent
        );
    }
    for a in &o.alternatives {
        let _ = writeln!(s, "alternative: {}", a.summary());
    }
    if o.dense_rounds > 0 {
        let _ = writeln!(
            s,
            "dense verification: {} round(s), {} sample(s) added to the constraints",
            o.dense_rounds,
            o.added_times.len()
        );
    }
    for v in o.violations.iter().take(12) {
        let _ = writeln!(
            s,
            "violated: {} at t = {:.2} s (value {:.3e})",
            v.constraint, v.t, v.value
        );
    }
    if o.violations.len() > 12 {
        let _ = writeln!(s, "... and {} more violations", o.violations.len() - 12);
    }
    if let Some(t) = &o.tolerance {
        let _ = writeln!(s, "{}", t.summary());
    }
    if let Some(c) = &o.certificate {
        let _ = writeln!(s, "certificate: {}", c.summary());
    }
    let _ = write!(s, "dense check: {}", o.check.to_text());
    s
}

pub(super) fn optimize_cmd(model: &ModelArgs, a: &OptimizeArgs) -> Result<i32> {
    let robot = model.robot()?;
    let start_model = if model.any_layout() {
        model.model()?
    } else {
        let name = robot.layouts.design_start.clone();
        pkm_core::model::Model::new(robot.clone(), robot.design_start()?)?.with_label(name)
    };
    if a.via < 2 {
        return Err(Error::input(format!(
            "--via must be at least 2, got {}",
            a.via
        )));
    }
    if !(1..=design::MAX_STARTS).contains(&a.starts) {
        return Err(Error::input(format!(
            "--starts must be between 1 and {}, got {}",
            design::MAX_STARTS,
            a.starts
        )));
    }
    if a.hops.unwrap_or(0) > 10_000 || a.polish.unwrap_or(0) > design::MAX_STARTS {
        return Err(Error::input(
            "--hops: at most 10000; --polish: at most the starts' limit",
        ));
    }
    if a.via > design::MAX_VIA_POINTS {
        return Err(Error::input(format!(
            "--via: at most {}, got {}",
            design::MAX_VIA_POINTS,
            a.via
        )));
    }
    // A lab recording (--qinde, --lab-dir) belongs to the layout it was made on: the one named,
    // else the robot's default (the lab's), not the optimizer's start.
    let traj = if model.any_layout() {
        a.traj.load(&start_model)?
    } else {
        a.traj.load(&model.model()?)?
    };
    a.load.refuse_beside_force([&traj])?;
    let space = design_space(&robot, a.vars, &a.fixed_mobile, &a.bounds)?;
    let opts = OptimizeOptions {
        via: a.via,
        starts: if a.paper { 1 } else { a.starts },
        seed: a.seed,
        paper: a.paper,
        max_evals: a.max_evals,
        max_dense_rounds: a.dense_rounds,
        load: a.load.load_or(ExternalLoad::paper())?,
        statics: a.load.statics(),
        start: *start_model.geometry(),
        solver: a.solver.parse::<SolverKind>()?,
        polish: a.polish.unwrap_or(OptimizeOptions::default().polish),
        screen_evals: a
            .screen_evals
            .unwrap_or(OptimizeOptions::default().screen_evals),
        limits: Some(a.limits.limits(model, &start_model, Profile::Paper)?),
        tolerance: a.limits.tolerance()?,
        certify: a.certify,
        ..OptimizeOptions::default()
    };
    let bar = super::progress::Progress::new(
        (opts.starts * a.seeds.clamp(1, 1000)) as u64,
        "starts",
        a.json,
    );
    if a.seeds == 0 || a.seeds > 1000 {
        return Err(Error::input(format!(
            "--seeds must be between 1 and 1000, got {}",
            a.seeds
        )));
    }
    if a.seeds.saturating_mul(opts.starts) > design::MAX_STARTS {
        return Err(Error::input(format!(
            "--seeds × --starts: at most {} starts in all, got {} × {}",
            design::MAX_STARTS,
            a.seeds,
            opts.starts
        )));
    }
    let outcome = design::optimize_seeds(&robot, &traj, &space, &opts, a.seeds, &|| bar.inc())?;
    bar.finish();
    if a.json {
        print_json(&outcome)?;
    } else {
        outln!(
            "optimize {} ({} variables, {} via points)",
            traj.name(),
            space.dim(),
            opts.via
        );
        print_text(&outcome_text(&outcome))?;
    }
    if let Some(why) = outcome.binding() {
        eprintln!("pkm: no usable layout: {why}");
    }
    let ok = if a.paper {
        outcome.feasible
    } else {
        outcome.usable()
    };
    Ok(if ok { 0 } else { 1 })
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
    #[arg(long, default_value = "median", value_parser = clap::builder::PossibleValuesParser::new(["median", "optimize"]))]
    pub mobile: String,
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
    #[arg(long, default_value = "slsqp", value_parser = clap::builder::PossibleValuesParser::new(SOLVER_NAMES))]
    pub solver: String,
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
    /// Print results.json instead of the tables.
    #[arg(long)]
    pub json: bool,
}

pub(super) fn study_cmd(model: &ModelArgs, a: &StudyArgs) -> Result<i32> {
    let robot = model.robot()?;
    let text = match &a.file {
        Some(f) => Some(pkm_core::error::read_text(f)?),
        None => None,
    };
    let source = a.file.as_ref().map(|f| f.display().to_string());
    let rule: MobileRule = a.mobile.parse()?;
    let mut setup =
        workflow::StudySetup::new_for(&robot, text.as_deref().zip(source.as_deref()), rule)?;
    if let Some(s) = a.starts {
        if !(1..=design::MAX_STARTS).contains(&s) {
            return Err(Error::input(format!(
                "--starts must be between 1 and {}, got {s}",
                design::MAX_STARTS
            )));
        }
        setup.options.starts = s;
    }
    if let Some(s) = a.seed {
        setup.options.seed = s;
    }
    if let Some(v) = a.via {
        if !(2..=design::MAX_VIA_POINTS).contains(&v) {
            return Err(Error::input(format!(
                "--via must be between 2 and {}, got {v}",
                design::MAX_VIA_POINTS
            )));
        }
        setup.options.via = v;
    }
    setup.options.solver = a.solver.parse()?;
    setup.profile = a.limits.profile_or(setup.profile)?;
    if a.limits.capacity {
        pkm_core::feasibility::Limits::of(&robot)
            .with_capacity(&robot)
            .map_err(|e| e.context("--capacity"))?;
        setup.capacity = true;
    }
    let l = &a.limits;
    if l.stroke_margin_mm.is_some()
        || l.angle_margin_deg.is_some()
        || l.min_ots_deg.is_some()
        || l.min_abs_det.is_some()
        || l.max_force_n.is_some()
    {
        setup.margins = l.margins()?;
    }
    if let Some(t) = l.tolerance()? {
        setup.tolerance = Some(t);
    }
    if a.no_buildable {
        setup.buildable = None;
    }
    setup.catalogue = match a.catalogue.to_ascii_lowercase().as_str() {
        "none" => None,
        "built" => Some(pkm_core::holes::Catalogue::built_for(&robot)),
        _ => {
            let path = std::path::Path::new(&a.catalogue);
            if !path.exists() {
                return Err(Error::input(format!(
                    "--catalogue: '{}' is neither `built`, `none` nor an existing file",
                    a.catalogue
                )));
            }
            Some(pkm_core::holes::Catalogue::from_toml_str(
                &pkm_core::error::read_text(path)?,
                &a.catalogue,
            )?)
        }
    };
    let per_exercise = setup.options.starts as u64 * 2;
    let bar = super::progress::Progress::new(
        per_exercise * setup.exercises.len() as u64,
        "study",
        a.json,
    );
    let results = workflow::run_study(&robot, &setup, &|| bar.inc())?;
    bar.finish();
    let t2 = results.table2_markdown();
    let t3 = results.table3_markdown();
    if let Some(dir) = &a.out {
        let json = serde_json::to_string_pretty(&results)
            .map_err(|e| Error::Output(format!("cannot write results.json: {e}")))?;
        let bar = super::progress::Progress::new(setup.exercises.len() as u64, "report", a.json);
        let report =
            pkm_report::sections::study_report(&robot, &setup.exercises, &results, &|| bar.inc())?;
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
        print_json(&results)?;
    } else {
        // Table 2 carries the notes; Table 3 is shown without repeating them.
        let mut t3_tables = results.table3();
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
    Ok(if results.every_exercise_served() {
        0
    } else {
        1
    })
}
