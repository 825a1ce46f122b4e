//! How good the default study's optima are: for every exercise and every column of the study
//! (7 variables, 4 variables on the study's median platform, all 11 numbers, the buildable
//! layout), the study's Σ F² against long runs of the same problem (2,048 starts, 64 polished,
//! seeds 1 and 2; the 11-number runs start from the study's 7-variable answer, as the study
//! does). The best known is the least of the long runs and the study's own answer; the study
//! passes when each of its optima lies within 0.5 % of it. Takes several minutes; the figures
//! are in BENCHMARKS.md.
//!
//! `cargo run --release -p pkm-core --example study_quality [-- --long-starts N] [--cache F]`
//!
//! `--cache F` keeps the long runs' objectives in F (JSON) and reads them back on the next run,
//! so that the study's own settings can be compared against them in seconds.

use pkm_core::design::{optimize, DesignSpace, OptimizeOptions};
use pkm_core::robot::Robot;
use pkm_core::trajectory::Trajectory;
use pkm_core::workflow::{run_study, MobileRule, StudySetup};
use std::collections::BTreeMap;
use std::time::Instant;

/// The study's allowance over the best known optimum (%).
const WITHIN_PERCENT: f64 = 0.5;

fn usable_objective(o: &pkm_core::design::OptimizeOutcome) -> Option<f64> {
    o.usable().then_some(o.objective_n2)
}

fn long_run(
    robot: &Robot,
    traj: &Trajectory,
    space: &DesignSpace,
    opts: &OptimizeOptions,
    starts: usize,
) -> pkm_core::Result<Option<f64>> {
    let mut best: Option<f64> = None;
    for seed in 1..=2 {
        let mut o = opts.with_starts(starts);
        o.multistart.polish = 64;
        o.multistart.seed = seed;
        // The long runs only rank objectives: the certificate is the study's business.
        o.verification.certify = false;
        let found = usable_objective(&optimize(robot, traj, space, &o, &|| {})?);
        best = match (best, found) {
            (Some(a), Some(b)) => Some(a.min(b)),
            (a, b) => a.or(b),
        };
    }
    Ok(best)
}

fn main() -> pkm_core::Result<()> {
    let args: Vec<String> = std::env::args().collect();
    let value = |flag: &str| {
        args.iter()
            .position(|a| a == flag)
            .and_then(|i| args.get(i + 1))
            .cloned()
    };
    let long_starts: usize = value("--long-starts")
        .map(|v| v.parse().expect("--long-starts: a whole number"))
        .unwrap_or(2048);
    let cache_path = value("--cache");
    let mut cache: BTreeMap<String, Option<f64>> = cache_path
        .as_ref()
        .and_then(|p| std::fs::read_to_string(p).ok())
        .and_then(|t| serde_json::from_str(&t).ok())
        .unwrap_or_default();

    let robot = Robot::upv_3ups_rpu();
    let setup = StudySetup::new(None, MobileRule::Median)?;
    let clock = Instant::now();
    let results = run_study(&robot, &setup, &|_| {})?;
    let study_s = clock.elapsed().as_secs_f64();

    let options = setup.options_for(&robot)?;
    let buildable = setup.buildable_options(&robot)?;
    let space7 = setup.space7()?;
    let space4 = setup.space4(results.median_mobile.platform())?;
    let space11 = setup.space11()?;
    println!(
        "study: {study_s:.1} s; long runs: {long_starts} starts, 64 polished, seeds 1-2; median \
         platform Rm = {:.0} mm, βMD = {:.0}°, βMI = {:.0}°\n",
        results.median_mobile.rm_m * 1e3,
        results.median_mobile.beta_md_deg,
        results.median_mobile.beta_mi_deg
    );
    println!("| exercise | column | study Σ F² (N²) | best known (N²) | study over best |");
    println!("|---|---|---|---|---|");
    let mut worst_gap: f64 = 0.0;
    let mut failures = Vec::new();
    for ((name, e), traj) in results.exercises.iter().zip(&setup.exercises) {
        let mut columns: Vec<(&str, Option<f64>, DesignSpace, OptimizeOptions)> = vec![
            (
                "7v",
                usable_objective(&e.seven),
                space7.clone(),
                options.clone(),
            ),
            (
                "4v",
                usable_objective(&e.four),
                space4.clone(),
                options.clone(),
            ),
        ];
        if let Some(o) = &e.eleven {
            let from7 = options.started_from(e.seven.geometry, 1);
            columns.push(("11v", usable_objective(o), space11.clone(), from7));
        }
        if let (Some(o), Some(b)) = (&e.buildable, &buildable) {
            columns.push(("buildable", usable_objective(o), space7.clone(), b.clone()));
        }
        for (column, study, space, opts) in columns {
            let key = format!("{name}/{column}/{long_starts}");
            let long = match cache.get(&key) {
                Some(v) => *v,
                None => {
                    let v = long_run(&robot, traj, &space, &opts, long_starts)?;
                    cache.insert(key, v);
                    v
                }
            };
            let best = match (study, long) {
                (Some(a), Some(b)) => Some(a.min(b)),
                (a, b) => a.or(b),
            };
            let gap = match (study, best) {
                (Some(s), Some(b)) => format!("{:+.4} %", 100.0 * (s / b - 1.0)),
                (None, Some(_)) => "none found (a long run found one)".into(),
                (_, None) => "none found by either".into(),
            };
            match (study, best) {
                (Some(s), Some(b)) => {
                    let g = 100.0 * (s / b - 1.0);
                    worst_gap = worst_gap.max(g);
                    if g > WITHIN_PERCENT {
                        failures.push(format!("{name} {column}: {g:+.3} %"));
                    }
                }
                (None, Some(_)) => failures.push(format!("{name} {column}: missed")),
                _ => {}
            }
            let show = |v: Option<f64>| v.map_or("—".to_string(), |v| format!("{v:.6e}"));
            println!(
                "| {name} | {column} | {} | {} | {gap} |",
                show(study),
                show(best)
            );
        }
    }
    if let Some(p) = &cache_path {
        let text = serde_json::to_string_pretty(&cache).expect("a map of numbers");
        std::fs::write(p, text).map_err(|e| pkm_core::Error::Output(format!("{p}: {e}")))?;
    }
    println!("\nworst: {worst_gap:+.4} % over the best known (allowed {WITHIN_PERCENT} %)");
    if failures.is_empty() {
        println!("every optimum within {WITHIN_PERCENT} % of the best known");
        Ok(())
    } else {
        println!("beyond {WITHIN_PERCENT} %: {}", failures.join("; "));
        std::process::exit(1)
    }
}
