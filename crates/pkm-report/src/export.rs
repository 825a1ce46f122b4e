//! Controller export: the lab's reference files for an exercise on a layout.
//!
//! `ref_cart_<name>.txt` holds the poses `x z θ ψ` (m, rad) and `ref_qinde_<name>.txt` the
//! actuator lengths `q13 q23 q33 q42` (m), one row per control tick, 6 decimals, space-separated:
//! the format of the lab's reference server. The joint rows are the inverse kinematics of the
//! pose rows exactly as written (after rounding), so the two files agree to the last digit. An
//! exercise with the patient's force also gets `ref_Fent_<name>.txt`: the lab's 4 columns
//! `Fx Fz My Mz` (N, N·m; by the patient on the platform, fixed-frame axes, about the platform
//! origin), one row per pose row. Fy does no work on the platform and is not written; Mx does work
//! when θ ≠ 0 (the platform's ω_x = ψ̇·sin θ), but the lab's format has no column for it: the
//! replay checked is the rows as written, so its forces are the controller's, without Mx.
//! [`export`] checks exactly the rows the controller would replay and refuses an exercise the
//! layout cannot run.

use pkm_core::acceptance::check_with_builds_reason;
use pkm_core::check::{check, check_builds, CheckOptions, CheckReport};
use pkm_core::error::{Error, Result};
use pkm_core::feasibility::Tolerance;
use pkm_core::kinematics::Pose;
use pkm_core::model::Model;
use pkm_core::trajectory::{lab, sample_at, ForceSeries, Recorded, Trajectory};
use serde::{Deserialize, Serialize};
use std::path::Path;

/// The rows of both files.
#[derive(Debug, Clone, PartialEq)]
pub struct ControllerRows {
    /// Poses as written (rounded to 6 decimals).
    pub cart: Vec<[f64; 4]>,
    /// Actuator lengths of those poses as the encoders read them (m), before rounding: the
    /// model's lengths, minus the robot's calibrated offsets when it has them.
    pub qinde: Vec<[f64; 4]>,
    /// Row period (s).
    pub period_s: f64,
    /// The patient's force at each row (`Fx Fz My Mz`), when the exercise carries one.
    pub force: Option<Vec<[f64; 4]>>,
    /// The exercise's own velocity and acceleration at each row, when its source gives them
    /// exactly (an analytic path, a prescription): the replay is checked with them, not with
    /// differences of the rounded rows.
    pub derivatives: Option<(Vec<Pose>, Vec<Pose>)>,
}

fn round6(v: f64) -> f64 {
    // Parse the formatted text back so the rows equal what the file holds.
    format!("{v:.6}").parse().unwrap_or(v)
}

/// Sample `traj` at `rate_hz` (t = k/rate) and compute both files' rows; the last row is the
/// exercise's end T, less than one period after the row before it when T is off the grid.
pub fn controller_rows(model: &Model, traj: &Trajectory, rate_hz: f64) -> Result<ControllerRows> {
    check_rate(rate_hz)?;
    let period = 1.0 / rate_hz;
    // Counted before anything is allocated: an exercise of 2e8 s at 10 kHz is refused here.
    let rows = (traj.duration() / period - 1e-9).ceil().max(0.0) + 1.0;
    let limit = pkm_core::trajectory::sampling::sample_limit();
    if rows.is_nan() || rows > limit as f64 {
        return Err(Error::input(format!(
            "{}: {} s at {} Hz is {} rows, more than the {limit} an export may hold",
            traj.name(),
            pkm_core::text::number(traj.duration()),
            pkm_core::text::number(rate_hz),
            pkm_core::text::number(rows)
        )));
    }
    let n = rows as usize;
    let mut cart = Vec::with_capacity(n);
    let mut qinde = Vec::with_capacity(n);
    let mut force = traj.force().map(|_| Vec::with_capacity(n));
    let exact = match traj {
        Trajectory::Analytic(_) => true,
        Trajectory::Recorded(r) => r.has_exact_derivatives(),
    };
    let mut derivatives = exact.then(|| (Vec::with_capacity(n), Vec::with_capacity(n)));
    // A calibrated robot's encoders read the model's length minus their offset: the joint
    // file is what the encoders must read.
    let offsets = model
        .robot()
        .calibration
        .as_ref()
        .map_or([0.0; 4], |c| c.length_offsets_m);
    for k in 0..n {
        let t = (k as f64 * period).min(traj.duration());
        let state = traj.state(t)?;
        if let Some((v, a)) = derivatives.as_mut() {
            v.push(state.velocity);
            a.push(state.acceleration);
        }
        if let (Some(rows), Some(w)) = (force.as_mut(), state.wrench) {
            rows.push([w[0], w[2], w[4], w[5]].map(round6));
        }
        let p = state.pose;
        let row = [round6(p[0]), round6(p[1]), round6(p[2]), round6(p[3])];
        let q = model
            .checked_kinematics(&Pose::from(row))
            .map_err(|e| e.context(format!("t = {t} s")))?
            .lengths;
        cart.push(row);
        qinde.push(std::array::from_fn(|i| q[i] - offsets[i]));
    }
    Ok(ControllerRows {
        cart,
        qinde,
        period_s: period,
        force,
        derivatives,
    })
}

/// Reject a row rate outside (0, 10000] Hz.
pub fn check_rate(rate_hz: f64) -> Result<()> {
    if rate_hz.is_finite() && rate_hz > 0.0 && rate_hz <= 10_000.0 {
        Ok(())
    } else {
        Err(Error::input(format!(
            "the rate must be in (0, 10000] Hz, got {rate_hz}"
        )))
    }
}

impl ControllerRows {
    /// The exported poses as a recorded exercise (what the controller will replay), with the
    /// force rows as written.
    pub fn as_recorded(&self, name: &str) -> Result<Recorded> {
        let poses = self.cart.iter().map(|r| Pose::from(*r)).collect();
        let r = Recorded::from_poses(name, self.period_s, poses)?;
        let r = match &self.derivatives {
            Some((v, a)) => r.with_derivatives(v.clone(), a.clone())?,
            None => r,
        };
        match &self.force {
            None => Ok(r),
            Some(rows) => r.with_force(ForceSeries {
                source: format!("ref_Fent_{name}.txt"),
                dt_s: self.period_s,
                rows: rows
                    .iter()
                    .map(|[fx, fz, my, mz]| [*fx, 0.0, *fz, 0.0, *my, *mz])
                    .collect(),
            }),
        }
    }
}

/// Rows as the lab's text.
fn lab_text(rows: &[[f64; 4]]) -> Vec<u8> {
    let mut t = Vec::new();
    // Writing into memory cannot fail.
    let _ = lab::write_rows(&mut t, rows);
    t
}

/// A file-name-safe version of an exercise name.
pub fn file_stem(name: &str) -> String {
    name.chars()
        .map(|c| {
            if c.is_ascii_alphanumeric() || c == '-' || c == '_' {
                c
            } else {
                '_'
            }
        })
        .collect()
}

/// What the exported files are for, written beside them as `pkm_<name>.json`.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct ExportMetadata {
    /// The pkm version that wrote the files.
    pub pkm_version: String,
    /// The exercise.
    pub exercise: String,
    /// The layout's name.
    pub geometry_label: String,
    /// The layout (its 11 numbers, m and rad).
    pub geometry: pkm_core::robot::Geometry,
    /// The profile checked against.
    pub profile: pkm_core::feasibility::Profile,
    /// The limits checked against (the profile's, with the margins required).
    pub limits: pkm_core::feasibility::Limits,
    /// The margins the replayed rows keep.
    pub margins: pkm_core::check::MarginsAchieved,
    /// The load the forces were computed under; absent when a force file replaces it.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub load: Option<pkm_core::statics::ExternalLoad>,
    /// The patient's force along the exercise, when it carries one.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub force_file: Option<pkm_core::trajectory::ForceFileInfo>,
    /// Payload and friction.
    pub statics: pkm_core::statics::StaticsOptions,
    /// Rows per second.
    pub rate_hz: f64,
    /// Rows in each file.
    pub rows: usize,
    /// The reference files: poses, lengths, and forces when the exercise carries them.
    pub files: Vec<String>,
}

/// What [`export`] did (`pkm export --json`).
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize, schemars::JsonSchema)]
pub struct ExportOutcome {
    /// True when the files were written.
    pub exported: bool,
    /// Why not, when they were not.
    #[serde(skip_serializing_if = "Option::is_none", default)]
    pub reason: Option<String>,
    /// Rows in each file.
    pub rows: usize,
    /// Row period (s).
    pub period_s: f64,
    /// The pose file, when written.
    #[serde(skip_serializing_if = "Option::is_none", default)]
    pub cart: Option<String>,
    /// The joint file, when written.
    #[serde(skip_serializing_if = "Option::is_none", default)]
    pub qinde: Option<String>,
    /// The metadata file, when written.
    #[serde(skip_serializing_if = "Option::is_none", default)]
    pub metadata: Option<String>,
    /// The force file, when written (the exercise carries the patient's force).
    #[serde(skip_serializing_if = "Option::is_none", default)]
    pub force: Option<String>,
    /// The controller's configuration entries, when asked for and written
    /// (`config_params_<name>.yaml`).
    #[serde(skip_serializing_if = "Option::is_none", default)]
    pub controller_config: Option<String>,
    /// The configuration number the layout is written under there.
    #[serde(skip_serializing_if = "Option::is_none", default)]
    pub controller_config_number: Option<u32>,
    /// The check of the rows as the controller replays them.
    pub check: CheckReport,
}

/// Check the rows the controller would replay (and, with a tolerance, the builds within it)
/// and, when the layout can run them, write both files into `dir` as `ref_cart_<name>.txt` and
/// `ref_qinde_<name>.txt`.
#[allow(clippy::too_many_arguments)]
pub fn export(
    model: &Model,
    traj: &Trajectory,
    rate_hz: f64,
    opts: &CheckOptions,
    tolerance: Option<&Tolerance>,
    dir: &Path,
    name: &str,
    controller_config: bool,
) -> Result<ExportOutcome> {
    let (mut outcome, mut files) =
        export_contents(model, traj, rate_hz, opts, tolerance, dir, name)?;
    if outcome.reason.is_none() {
        if controller_config {
            add_controller_config(&mut outcome, &mut files, model, dir, name)?;
        }
        crate::fs::write_all_atomic(&files)?;
        outcome.exported = true;
    }
    Ok(outcome)
}

/// A file to write: its path and its bytes.
pub type FileContents = (std::path::PathBuf, Vec<u8>);

/// Add the controller's configuration file to an export that will be written.
pub fn add_controller_config(
    outcome: &mut ExportOutcome,
    files: &mut Vec<FileContents>,
    model: &Model,
    dir: &Path,
    name: &str,
) -> Result<()> {
    let ((path, bytes), c) = controller_config_file(model, dir, name)?;
    outcome.controller_config = Some(path.display().to_string());
    outcome.controller_config_number = Some(c.number);
    files.push((path, bytes));
    Ok(())
}

/// The lab controller's `config_params.yaml` entries for the model's layout, as
/// `config_params_<name>.yaml` in `dir` (see [`pkm_core::robot::import::controller_config`]),
/// with what was written.
pub fn controller_config_file(
    model: &Model,
    dir: &Path,
    name: &str,
) -> Result<(FileContents, pkm_core::robot::import::ControllerConfig)> {
    let c =
        pkm_core::robot::import::controller_config(model.robot(), model.geometry(), model.label())?;
    let path = dir.join(format!("config_params_{name}.yaml"));
    Ok(((path, c.text.clone().into_bytes()), c))
}

/// [`export`] without writing: the outcome (with the files' paths under `dir`, `exported`
/// false) and the files' contents, none when the layout cannot run the rows, or a build within
/// the tolerance cannot (for a download).
pub fn export_contents(
    model: &Model,
    traj: &Trajectory,
    rate_hz: f64,
    opts: &CheckOptions,
    tolerance: Option<&Tolerance>,
    dir: &Path,
    name: &str,
) -> Result<(ExportOutcome, Vec<FileContents>)> {
    let rows = controller_rows(model, traj, rate_hz)?;
    let replay = Trajectory::Recorded(rows.as_recorded(name)?);
    let times: Vec<f64> = (0..rows.cart.len())
        .map(|k| k as f64 * rows.period_s)
        .collect();
    let samples = sample_at(&replay, &times)?;
    let (report, _) = check(model, &replay, &samples, opts)?;
    let mut outcome = ExportOutcome {
        exported: false,
        reason: None,
        rows: rows.cart.len(),
        period_s: rows.period_s,
        cart: None,
        qinde: None,
        metadata: None,
        force: None,
        controller_config: None,
        controller_config_number: None,
        check: report,
    };
    if !outcome.check.feasible {
        let names: Vec<&str> = outcome
            .check
            .difficulties
            .iter()
            .map(|d| d.as_str())
            .collect();
        outcome.reason = Some(format!(
            "refusing to export {}: geometry {} cannot run it ({})",
            traj.name(),
            model.label(),
            names.join(", ")
        ));
        return Ok((outcome, Vec::new()));
    }
    if let Some(tol) = tolerance {
        let builds = check_builds(
            model,
            &replay,
            &samples,
            opts,
            tol,
            pkm_core::request::DEFAULT_BUILDS,
            1,
        )?;
        outcome.check.tolerance = Some(builds);
        if let Some(why) = check_with_builds_reason(&outcome.check) {
            let t = outcome.check.tolerance.as_ref().expect("just set");
            outcome.reason = Some(format!(
                "refusing to export {}: {} of {} builds of geometry {} within ±{} mm / ±{}° cannot \
                 run it ({})",
                traj.name(),
                t.builds_checked - t.builds_feasible,
                t.builds_checked,
                model.label(),
                t.mm,
                t.deg,
                why.text
            ));
            return Ok((outcome, Vec::new()));
        }
    }
    let cart = dir.join(format!("ref_cart_{name}.txt"));
    let qinde = dir.join(format!("ref_qinde_{name}.txt"));
    let meta_path = dir.join(format!("pkm_{name}.json"));
    let force_path = rows
        .force
        .as_ref()
        .map(|_| dir.join(format!("ref_Fent_{name}.txt")));
    let mut files = vec![cart.display().to_string(), qinde.display().to_string()];
    files.extend(force_path.iter().map(|p| p.display().to_string()));
    let metadata = ExportMetadata {
        pkm_version: env!("CARGO_PKG_VERSION").to_string(),
        exercise: traj.name().to_string(),
        geometry_label: model.label().to_string(),
        geometry: *model.geometry(),
        profile: opts.limits.profile,
        limits: opts.limits.clone(),
        margins: outcome.check.margins.clone(),
        load: outcome.check.load,
        force_file: outcome.check.force_file.clone(),
        statics: opts.statics,
        rate_hz,
        rows: rows.cart.len(),
        files,
    };
    let json = serde_json::to_string_pretty(&metadata)
        .map_err(|e| Error::Output(format!("cannot write the export metadata: {e}")))?;
    let mut written = vec![
        (cart.clone(), lab_text(&rows.cart)),
        (qinde.clone(), lab_text(&rows.qinde)),
        (meta_path.clone(), json.into_bytes()),
    ];
    if let (Some(p), Some(f)) = (&force_path, &rows.force) {
        written.push((p.clone(), lab_text(f)));
    }
    outcome.force = force_path.map(|p| p.display().to_string());
    outcome.cart = Some(cart.display().to_string());
    outcome.qinde = Some(qinde.display().to_string());
    outcome.metadata = Some(meta_path.display().to_string());
    Ok((outcome, written))
}
