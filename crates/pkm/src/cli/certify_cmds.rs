//! `pkm certify`: an interval proof of a layout's feasibility over every instant of an
//! exercise (and every build within a tolerance).

use super::traj_cmds::{LimitsArgs, LoadArgs, TrajArgs};
use super::{outln, print_json, ModelArgs};
use clap::Args;
use pkm_core::acceptance::Acceptance;
use pkm_core::certify::DEFAULT_MAX_BOXES;
use pkm_core::request::CertifyRequest;
use pkm_core::Result;

/// Arguments of `pkm certify`.
#[derive(Debug, Args)]
pub struct CertifyArgs {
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
        exercise: a.traj.spec(),
        load: a.load.spec()?,
        limits: a.limits.spec()?,
        boxes: Some(a.boxes),
    };
    if super::print_request(&request)? {
        return Ok(0);
    }
    request.validate()?;
    if let Some(note) = request.budget_note()? {
        eprintln!("certify: {note} (--boxes sets the budget)");
    }
    let bar = super::progress::Progress::delayed(
        1,
        "pieces proven",
        a.json,
        std::time::Duration::from_millis(500),
    );
    let answer = request.run_with(&|p| bar.set_of(p.pieces_done as u64, p.pieces as u64))?;
    bar.finish();
    for n in &answer.notes {
        eprintln!("note: {n}");
    }
    if a.json {
        print_json(&answer)?;
    } else {
        outln!("geometry {}, robot {}", answer.geometry_label, answer.robot);
        super::print_text(&pkm_report::text::certificate_text(&answer.certificate))?;
    }
    Ok(Acceptance::of_certificate(&answer.certificate).exit_code())
}
