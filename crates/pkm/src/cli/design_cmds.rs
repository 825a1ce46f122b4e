//! `pkm optimize` (and, later, `pkm study`).

use super::traj_cmds::{LoadArgs, TrajArgs};
use super::{print_json, ModelArgs};
use clap::Args;
use pkm_core::design::{
    self, solver_by_name, DesignSpace, OptimizeOptions, OptimizeOutcome, SOLVER_NAMES,
};
use pkm_core::error::{Error, Result};
use pkm_core::robot::{parse_list, Geometry, MobilePlatform};
use pkm_core::statics::ExternalLoad;
use serde_json::json;

/// The paper's median mobile platform of its stage 1 (Rm = 0.23 m, β_MD = 90°, β_MI = 100°).
pub const PAPER_MEDIAN_MOBILE: [f64; 3] = [0.23, 90.0, 100.0];

/// Arguments of `pkm optimize`.
#[derive(Debug, Args)]
pub struct OptimizeArgs {
    #[command(flatten)]
    pub traj: TrajArgs,
    /// Free variables: 7 (R, Rm, ds, βFD, βFI, βMD, βMI) or 4 (R, ds, βFD, βFI).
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
    #[arg(long, default_value_t = 64)]
    pub starts: usize,
    /// Seed of the quasi-random starts.
    #[arg(long, default_value_t = 1)]
    pub seed: u32,
    /// The paper's set-up: single start from CF0 (or --geometry), via-point constraints only.
    #[arg(long)]
    pub paper: bool,
    /// Local solver.
    #[arg(long, default_value = "slsqp", value_parser = clap::builder::PossibleValuesParser::new(SOLVER_NAMES))]
    pub solver: String,
    /// Evaluations allowed per local solve.
    #[arg(long, default_value_t = 400)]
    pub max_evals: usize,
    /// Rounds of dense verification.
    #[arg(long, default_value_t = 8)]
    pub dense_rounds: usize,
    /// Bounds lo:hi for each free variable, comma-separated (m, rad); default the paper's.
    #[arg(long, allow_hyphen_values = true, value_name = "LO:HI,...")]
    pub bounds: Option<String>,
    #[command(flatten)]
    pub load: LoadArgs,
    /// JSON output.
    #[arg(long)]
    pub json: bool,
}

fn parse_vars(s: &str) -> std::result::Result<usize, String> {
    match s {
        "7" => Ok(7),
        "4" => Ok(4),
        _ => Err(format!("--vars takes 7 or 4, not '{s}'")),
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
    vars: usize,
    fixed_mobile: &Option<String>,
    bounds: &Option<String>,
) -> Result<DesignSpace> {
    let space = if vars == 7 {
        if fixed_mobile.is_some() {
            return Err(Error::input("--fixed-mobile applies to --vars 4 only"));
        }
        DesignSpace::seven()
    } else {
        let m = match fixed_mobile {
            Some(s) => parse_list::<3>(s, "--fixed-mobile")?,
            None => [
                PAPER_MEDIAN_MOBILE[0],
                PAPER_MEDIAN_MOBILE[1].to_radians(),
                PAPER_MEDIAN_MOBILE[2].to_radians(),
            ],
        };
        if m[0] <= 0.0 {
            return Err(Error::input(format!(
                "--fixed-mobile: Rm must be positive, got {}",
                m[0]
            )));
        }
        DesignSpace::four(MobilePlatform {
            platform_radius: m[0],
            beta_md: m[1],
            beta_mi: m[2],
        })
    };
    match bounds {
        Some(b) => {
            let n = space.dim();
            space.with_bounds(parse_bounds(b, n)?)
        }
        None => Ok(space),
    }
}

/// The design as named SI values, `{"R": .., "Rm": .., ...}` (all 7).
pub fn design_json(space: &DesignSpace, x: &[f64]) -> serde_json::Value {
    let d = space.design7(x);
    let m: serde_json::Map<String, serde_json::Value> = pkm_core::robot::DESIGN7_NAMES
        .iter()
        .zip(d.to_array())
        .map(|(n, v)| (n.to_string(), json!(v)))
        .collect();
    serde_json::Value::Object(m)
}

/// The outcome as JSON (the keys `pkm optimize --json` prints).
pub fn outcome_json(space: &DesignSpace, o: &OptimizeOutcome) -> serde_json::Value {
    let mut v = serde_json::to_value(o).expect("outcome serializes");
    v["design"] = design_json(space, &o.x);
    v
}

/// A human-readable summary of an outcome.
pub fn outcome_text(space: &DesignSpace, o: &OptimizeOutcome) -> String {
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
        "objective Σ F² = {:.4e} N² over the via points; {} starts (best from start {}), {} evaluations, {:.2} s, solver {}",
        o.objective_n2, o.starts, o.start_index, o.evaluations, o.seconds, o.solver
    );
    let d = space.design7(&o.x);
    let _ = writeln!(
        s,
        "layout: R = {:.1} mm, Rm = {:.1} mm, ds = {:.1} mm, βFD = {:.1}°, βFI = {:.1}°, βMD = {:.1}°, βMI = {:.1}°",
        d.base_radius * 1e3,
        d.platform_radius * 1e3,
        d.strut_offset * 1e3,
        d.beta_fd.to_degrees(),
        d.beta_fi.to_degrees(),
        d.beta_md.to_degrees(),
        d.beta_mi.to_degrees()
    );
    let g: Vec<String> = o.geometry.iter().map(|v| format!("{v:.6}")).collect();
    let _ = writeln!(s, "--geometry-values {}", g.join(","));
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
    let _ = write!(s, "dense check: {}", o.check.to_text());
    s
}

pub(super) fn optimize_cmd(model: &ModelArgs, a: &OptimizeArgs) -> Result<i32> {
    let robot = model.robot()?;
    let any_geometry = model.geometry.is_some()
        || model.geometry_file.is_some()
        || model.geometry_values.is_some()
        || model.set.is_some();
    let start = if any_geometry {
        model.geometry()?.0
    } else {
        Geometry::preset("cf0")?
    };
    let traj = a.traj.load(&start)?;
    let space = design_space(a.vars, &a.fixed_mobile, &a.bounds)?;
    let solver = solver_by_name(&a.solver).expect("clap checked the name");
    let opts = OptimizeOptions {
        via: a.via,
        starts: if a.paper { 1 } else { a.starts },
        seed: a.seed,
        paper: a.paper,
        max_evals: a.max_evals,
        max_dense_rounds: a.dense_rounds,
        det_margin: OptimizeOptions::default().det_margin,
        load: if a.load.load.is_some() || a.load.torque.is_some() {
            a.load.load()?
        } else {
            ExternalLoad::paper()
        },
        statics: a.load.statics(),
        start,
        ..OptimizeOptions::default()
    };
    let bar = super::progress::Progress::new(opts.starts as u64, "starts", a.json);
    let outcome = design::optimize(&robot, &traj, &space, solver.as_ref(), &opts, &|| bar.inc())?;
    bar.finish();
    if a.json {
        let mut v = outcome_json(&space, &outcome);
        v["exercise"] = json!(traj.name());
        print_json(&v);
    } else {
        println!(
            "optimize {} ({} variables, {} via points)",
            traj.name(),
            space.dim(),
            opts.via
        );
        print!("{}", outcome_text(&space, &outcome));
    }
    let ok = if a.paper {
        outcome.feasible
    } else {
        outcome.feasible && outcome.dense_feasible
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
    /// Print results.json instead of the tables.
    #[arg(long)]
    pub json: bool,
}

/// `results.json`: `{"exercises": {"tr1": {"7v": .., "4v": ..}}, "median_mobile": ..}`.
pub fn study_json(results: &design::StudyResults) -> serde_json::Value {
    let seven = DesignSpace::seven();
    let space4 = |m: &design::study::MobileChoice| DesignSpace::four(m.platform());
    let mut ex = serde_json::Map::new();
    for (name, e) in &results.exercises {
        let mut v = json!({
            "7v": outcome_json(&seven, &e.seven),
            "4v": outcome_json(&space4(&results.median_mobile), &e.four),
        });
        if let (Some(o), Some(m)) = (&e.four_optimized, &results.optimized_mobile) {
            v["4v_optimized_mobile"] = outcome_json(&space4(m), o);
        }
        ex.insert(name.clone(), v);
    }
    json!({
        "exercises": ex,
        "median_mobile": results.median_mobile,
        "optimized_mobile": results.optimized_mobile,
        "seconds": results.seconds,
    })
}

pub(super) fn study_cmd(model: &ModelArgs, a: &StudyArgs) -> Result<i32> {
    let robot = model.robot()?;
    let text = match &a.file {
        Some(f) => Some(
            std::fs::read_to_string(f)
                .map_err(|e| Error::Io(format!("{}: cannot read: {e}", f.display())))?,
        ),
        None => None,
    };
    let source = a.file.as_ref().map(|f| f.display().to_string());
    let rule = if a.mobile == "optimize" {
        design::MobileRule::Optimize
    } else {
        design::MobileRule::Median
    };
    let mut setup = design::StudySetup::new(text.as_deref().zip(source.as_deref()), rule)?;
    if let Some(s) = a.starts {
        if s < 1 {
            return Err(Error::input("--starts must be at least 1"));
        }
        setup.options.starts = s;
    }
    if let Some(s) = a.seed {
        setup.options.seed = s;
    }
    if let Some(v) = a.via {
        if v < 2 {
            return Err(Error::input(format!("--via must be at least 2, got {v}")));
        }
        setup.options.via = v;
    }
    let solver = solver_by_name(&a.solver).expect("clap checked the name");
    let per_exercise = setup.options.starts as u64 * 2;
    let bar = super::progress::Progress::new(
        per_exercise * setup.exercises.len() as u64,
        "study",
        a.json,
    );
    let results = design::run_study(&robot, &setup, solver.as_ref(), &|| bar.inc())?;
    bar.finish();
    let t2 = results.table2();
    let t3 = results.table3();
    let js = study_json(&results);
    if let Some(dir) = &a.out {
        std::fs::create_dir_all(dir)
            .map_err(|e| Error::Io(format!("{}: cannot create: {e}", dir.display())))?;
        let write = |name: &str, body: &str| {
            let p = dir.join(name);
            std::fs::write(&p, body)
                .map_err(|e| Error::Io(format!("{}: cannot write: {e}", p.display())))
        };
        write("table2.md", &t2)?;
        write("table3.md", &t3)?;
        write(
            "results.json",
            &serde_json::to_string_pretty(&js).expect("serializes"),
        )?;
        study_report(&robot, &setup, &results, &t2, &t3, dir)?;
    }
    if a.json {
        print_json(&js);
    } else {
        println!("{t2}\n{t3}");
        println!(
            "study: {} exercises in {:.1} s",
            results.exercises.len(),
            results.seconds
        );
        if let Some(dir) = &a.out {
            println!(
                "wrote {0}/table2.md, {0}/table3.md, {0}/results.json, {0}/report.html",
                dir.display()
            );
        }
    }
    let every_exercise_has_a_layout = results.exercises.iter().all(|(_, e)| {
        (e.seven.feasible && e.seven.dense_feasible) || (e.four.feasible && e.four.dense_feasible)
    });
    Ok(if every_exercise_has_a_layout { 0 } else { 1 })
}

/// The study's HTML report: both tables, then per exercise the original layout (CF0) against the
/// chosen one (the 4-variable layout, or the 7-variable fallback).
fn study_report(
    robot: &pkm_core::robot::Robot,
    setup: &design::StudySetup,
    results: &design::StudyResults,
    t2: &str,
    t3: &str,
    dir: &std::path::Path,
) -> Result<()> {
    use super::report_cmds::{exercise_section, holes_figure};
    use pkm_report::html;
    let opts = pkm_core::check::CheckOptions {
        load: setup.options.load,
        statics: setup.options.statics,
    };
    let mut sections = Vec::new();
    for ((name, e), traj) in results.exercises.iter().zip(&setup.exercises) {
        let ok = |o: &OptimizeOutcome| o.feasible && o.dense_feasible;
        let chosen = if ok(&e.four) {
            Some(("4v layout".to_string(), &e.four))
        } else if ok(&e.seven) {
            Some(("7v fallback".to_string(), &e.seven))
        } else {
            None
        };
        let mut layouts = vec![("cf0 (original)".to_string(), Geometry::preset("cf0")?)];
        if let Some((label, o)) = chosen {
            layouts.push((label, Geometry::from_array(o.geometry)));
        }
        let mut section = exercise_section(robot, traj, &layouts, &opts)?;
        if layouts.len() == 1 {
            section
                .verdict
                .insert(0, format!("{name}: no feasible layout was found"));
        }
        sections.push(section);
    }
    let m = &results.median_mobile;
    let report = html::Report {
        title: "pkm study: reconfiguration of the 3UPS-RPU for the test exercises".into(),
        intro: vec![
            format!(
                "Robot {}; {} exercises; {} via points, {} starts, seed {}; load F = ({}, {}, {}) N in the platform frame.",
                robot.name,
                results.exercises.len(),
                setup.options.via,
                setup.options.starts,
                setup.options.seed,
                setup.options.load.force_n.x,
                setup.options.load.force_n.y,
                setup.options.load.force_n.z
            ),
            format!(
                "Median mobile platform: Rm = {:.0} mm, βMD = {:.0}°, βMI = {:.0}°. Each section compares the original layout CF0 with the chosen one; study time {:.1} s.",
                m.rm_m * 1e3,
                m.beta_md_deg,
                m.beta_mi_deg,
                results.seconds
            ),
        ],
        tables_markdown: vec![t2.to_string(), t3.to_string()],
        figures: vec![holes_figure()?],
        sections,
    };
    html::write(dir, &report)?;
    Ok(())
}
