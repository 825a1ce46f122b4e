//! `pkm certify`: an interval proof of a layout's feasibility over every instant of an
//! exercise (and every build within a tolerance).

use super::args::{outln, print_json, ModelArgs};
use super::args::{LimitsArgs, LoadArgs, TrajArgs};
use clap::Args;
use pkm_core::acceptance::Acceptance;
use pkm_core::certify::DEFAULT_MAX_BOXES;
use pkm_core::request::CertifyRequest;
use pkm_core::request::{Question, RunContext};
use pkm_core::Result;

/// Arguments of `pkm certify`.
#[derive(Debug, Args)]
pub struct CertifyArgs {
    #[command(flatten)]
    pub layout: super::args::LayoutArgs,
    #[command(flatten)]
    pub traj: TrajArgs,
    #[command(flatten)]
    pub load: LoadArgs,
    #[command(flatten)]
    pub limits: LimitsArgs,
    /// Box budget: when it runs out, what is not yet proven is reported undecided.
    #[arg(long, default_value_t = DEFAULT_MAX_BOXES, value_name = "N")]
    pub boxes: usize,
    /// JSON output.
    #[arg(long)]
    pub json: bool,
}

pub(super) fn certify_cmd(model: &ModelArgs, a: &CertifyArgs) -> Result<i32> {
    let request = CertifyRequest {
        model: model.spec()?,
        exercise: a.traj.spec()?,
        load: a.load.spec()?,
        limits: a.limits.spec()?,
        boxes: Some(a.boxes),
    };
    if super::args::print_request(&request)? {
        return Ok(0);
    }
    let bar = super::progress::Progress::delayed(
        1,
        "pieces proven",
        a.json,
        std::time::Duration::from_millis(500),
    );
    let on_progress = |p| bar.show(p);
    let on_note = |note: &str| eprintln!("certify: {note} (--boxes sets the budget)");
    let answer = request.run(
        &RunContext::new()
            .on_progress(&on_progress)
            .on_note(&on_note),
    );
    bar.finish();
    let answer = answer?;
    for n in &answer.notes {
        eprintln!("note: {n}");
    }
    if a.json {
        print_json(&answer)?;
    } else {
        outln!("geometry {}, robot {}", answer.geometry_label, answer.robot);
        super::args::print_text(&pkm_report::text::certificate_text(&answer.certificate))?;
    }
    Ok(Acceptance::of_certificate(&answer.certificate).exit_code())
}
