//! How good the default optimizer is: for each exercise Tr1-Tr8, the default `optimize` (seeds
//! 1-5) against long runs (4,096 starts, 64 polished, seeds 1-3), as the ratio to the best
//! objective found. Takes a few minutes; the figures are in BENCHMARKS.md.
//!
//! `cargo run --release -p pkm-core --example quality`

use pkm_core::design::{optimize, DesignSpace, OptimizeOptions};
use pkm_core::robot::Robot;
use pkm_core::trajectory::builtin;
use std::time::Instant;

fn main() -> pkm_core::Result<()> {
    let robot = Robot::upv_3ups_rpu();
    let space = DesignSpace::seven();
    println!("| exercise | best of long runs (N²) | default, seeds 1-5: worst ratio − 1 | spread over seeds | time per default run |");
    println!("|---|---|---|---|---|");
    for name in ["tr1", "tr2", "tr3", "tr4", "tr5", "tr6", "tr7", "tr8"] {
        let traj = builtin(name)?;
        let objective = |opts: &OptimizeOptions| -> pkm_core::Result<f64> {
            let o = optimize(&robot, &traj, &space, opts, &|| {})?;
            Ok(if o.usable() {
                o.objective_n2
            } else {
                f64::INFINITY
            })
        };
        let mut long = f64::INFINITY;
        for seed in 1..=3 {
            let mut opts = OptimizeOptions::default().with_starts(4096);
            opts.multistart.polish = 64;
            opts.multistart.seed = seed;
            long = long.min(objective(&opts)?);
        }
        let clock = Instant::now();
        let default: Vec<f64> = (1..=5)
            .map(|seed| {
                let mut opts = OptimizeOptions::default();
                opts.multistart.seed = seed;
                objective(&opts)
            })
            .collect::<pkm_core::Result<_>>()?;
        let per_run = clock.elapsed().as_secs_f64() / 5.0;
        let best = default.iter().copied().fold(long, f64::min);
        let worst = default.iter().copied().fold(0.0, f64::max);
        let lo = default.iter().copied().fold(f64::INFINITY, f64::min);
        println!(
            "| {name} | {best:.6e} | {:+.4} % | {:.4} % | {per_run:.2} s |",
            100.0 * (worst / best - 1.0),
            100.0 * (worst / lo - 1.0)
        );
    }
    Ok(())
}
