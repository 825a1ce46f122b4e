//! The paper's two-stage study through the library alone: stage 1 optimizes the 7 variables for
//! each exercise Tr1..Tr8, the mobile platform is set to the rounded median, stage 2 optimizes
//! the 4 base variables; prints each exercise's layout (`pkm study` also writes Tables 2 and 3).
//!
//! `cargo run --release -p pkm-core --example study`

use pkm_core::robot::Robot;
use pkm_core::workflow::{run_study, MobileRule, StudySetup};

fn main() -> pkm_core::Result<()> {
    let robot = Robot::upv_3ups_rpu();
    let setup = StudySetup::new(None, MobileRule::Median)?;
    let results = run_study(&robot, &setup, &|_| {})?;
    for (name, e) in &results.exercises {
        match e.chosen() {
            Some((o, fallback)) => println!(
                "{name}: Σ F² = {:.4e} N², {} layout, min |det Φx| {:.4}, min OTS {:.2}°",
                o.objective_n2,
                if fallback {
                    "7-variable (fallback)"
                } else {
                    "4-variable"
                },
                o.check.min_abs_det,
                o.check.min_ots_deg
            ),
            None => println!("{name}: no feasible layout"),
        }
    }
    println!("study time {:.1} s", results.seconds);
    Ok(())
}
