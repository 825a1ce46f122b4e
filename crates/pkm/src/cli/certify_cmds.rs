//! `pkm certify`: an interval proof of a layout's feasibility over every instant of an
//! exercise (and every build within a tolerance).

use super::traj_cmds::{check_options, LimitsArgs, LoadArgs, TrajArgs};
use super::{outln, print_json, ModelArgs};
use clap::Args;
use pkm_core::certify::{certify, CertifyOptions, DEFAULT_MAX_BOXES};
use pkm_core::feasibility::Profile;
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
    let m = model.model()?;
    let t = a.traj.load(&m)?;
    a.load.refuse_beside_force([&t])?;
    let mut opts = CertifyOptions::new(check_options(
        model,
        &m,
        &a.load,
        &a.limits,
        Profile::Paper,
    )?);
    opts.tolerance = a.limits.tolerance()?;
    opts.max_boxes = a.boxes;
    let c = certify(&m, &t, &opts)?;
    if a.json {
        print_json(&c)?;
    } else {
        outln!("geometry {}, robot {}", m.label(), m.robot().name);
        super::print_text(&c.to_text())?;
    }
    Ok(if c.certified { 0 } else { 1 })
}
