//! `pkm optimize` (and, later, `pkm study`).

use super::traj_cmds::{LoadArgs, TrajArgs};
use super::{print_json, ModelArgs};
use crate::design::{
    self, solver_by_name, DesignSpace, OptimizeOptions, OptimizeOutcome, SOLVER_NAMES,
};
use crate::error::{Error, Result};
use crate::robot::{parse_list, Geometry, MobilePlatform};
use crate::statics::ExternalLoad;
use clap::Args;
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
    let m: serde_json::Map<String, serde_json::Value> = crate::robot::DESIGN7_NAMES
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
