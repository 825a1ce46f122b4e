//! `pkm session`: a session the lab controller recorded, read back against the model;
//! `pkm calibrate`: the layout and the encoders' offsets from such sessions.

use super::args::{print_json, print_request, print_text, ModelArgs};
use clap::Args;
use pkm_core::error::Result;
use pkm_core::request::{CalibrateAnswer, CalibrateRequest, SessionRequest};
use pkm_core::request::{Question, RunContext};
use pkm_core::session::SessionAnswer;
use std::fmt::Write;
use std::path::PathBuf;

/// Arguments of `pkm session`.
#[derive(Debug, Args)]
pub struct SessionArgs {
    #[command(flatten)]
    pub layout: super::args::LayoutArgs,
    /// The recorder folder: `joint_position.txt`, `x_coord.txt`, `x_mocap.txt`, `ref_pose.txt`,
    /// `ref_pose_mod.txt`, `vc_des.txt`, `control_action.txt`, `ang_ots.txt`, `jac_det.txt`, …
    /// (tab-separated, a header, the ROS clock's `time_sec time_nanosec` then the values); a
    /// missing file leaves its section out.
    pub dir: PathBuf,
    /// Analyse from this time on (s from the session's first stamp).
    #[arg(long, value_name = "S")]
    pub from: Option<f64>,
    /// Up to this time (s from the session's first stamp).
    #[arg(long, value_name = "S")]
    pub to: Option<f64>,
    /// The controller's force per command volt, limbs 1-4 (N/V).
    #[arg(
        long,
        value_name = "K1,K2,K3,K4",
        default_value = "28.4628,28.4628,28.4628,246.6779"
    )]
    pub newton_per_volt: String,
    /// Write an HTML report (`report.html` and its SVG figures) into this folder: the session's
    /// margins, tracking, motion capture, evader and forces against time (the paper's Figure 17
    /// is its OTS plot).
    #[arg(long, value_name = "DIR")]
    pub report: Option<PathBuf>,
    /// JSON output.
    #[arg(long)]
    pub json: bool,
}

/// Arguments of `pkm calibrate`.
#[derive(Debug, Args)]
pub struct CalibrateArgs {
    #[command(flatten)]
    pub layout: super::args::LayoutArgs,
    /// Recorder folders to fit (each with `x_mocap.txt` and `joint_position.txt`).
    #[arg(required = true, value_name = "DIR")]
    pub sessions: Vec<PathBuf>,
    /// Recorder folders to judge the fit on, never fitted (repeat or comma-separate). Without
    /// them, two or more sessions are cross-validated, each left out of a fit in turn.
    #[arg(long, value_name = "DIR", value_delimiter = ',')]
    pub validate: Vec<PathBuf>,
    /// Every how many motion-capture rows one is fitted.
    #[arg(long, default_value_t = pkm_core::session::calibrate::DEFAULT_STRIDE)]
    pub stride: usize,
    /// Do not fit each session's motion-capture registration (an offset of its poses in x,
    /// z, θ, ψ): read the mocap poses as they are.
    #[arg(long)]
    pub no_registration: bool,
    /// Fitted rows that count as one independent observation (the data's weight against the
    /// prior is divided by it); default the residuals' autocorrelation time under the nominal.
    #[arg(long, value_name = "ROWS")]
    pub correlated_rows: Option<f64>,
    /// Write the calibrated robot here (TOML: the calibrated layout as its default, the
    /// encoders' offsets in `[calibration]`), only when it does no worse than the nominal on
    /// the sessions it did not see.
    #[arg(long, value_name = "ROBOT.toml")]
    pub out: Option<PathBuf>,
    /// JSON output.
    #[arg(long)]
    pub json: bool,
}

pub(super) fn calibrate_cmd(model: &ModelArgs, a: &CalibrateArgs) -> Result<i32> {
    let request = CalibrateRequest {
        model: model.spec()?,
        sessions: a.sessions.clone(),
        validate: a.validate.clone(),
        stride: Some(a.stride),
        registration: Some(!a.no_registration),
        correlated_rows: a.correlated_rows,
    };
    if print_request(&request)? {
        return Ok(0);
    }
    let answer = request.run(&RunContext::new())?;
    if let (Some(path), Some(robot)) = (&a.out, &answer.calibrated_robot) {
        pkm_report::fs::write_atomic(path, robot.to_toml_string().as_bytes())?;
    }
    if a.json {
        print_json(&answer)?;
    } else {
        print_text(&describe_calibration(&answer))?;
        match (&a.out, answer.accepted) {
            (Some(path), true) => eprintln!("pkm: wrote {}", path.display()),
            (Some(path), false) => eprintln!("pkm: {} not written", path.display()),
            _ => {}
        }
    }
    Ok(if answer.accepted { 0 } else { 1 })
}

/// The text answer of `pkm calibrate`.
pub(crate) fn describe_calibration(c: &CalibrateAnswer) -> String {
    let mut o = String::new();
    let f = &c.fit;
    let _ = writeln!(
        o,
        "calibration of {} ({}) on {} residual rows ({:.1} rows per independent observation): \
         {} Gauss-Newton iteration(s){}, condition number {:.3e} (columns scaled by their prior)",
        c.layout,
        c.robot,
        f.residuals,
        c.correlated_rows,
        f.iterations,
        if f.converged { "" } else { " (not converged)" },
        f.condition_number
    );
    let _ = writeln!(
        o,
        "identifiable (uncertainty below half the prior's): {}",
        if f.identifiable.is_empty() {
            "none".to_string()
        } else {
            f.identifiable.join(", ")
        }
    );
    for (j, name) in c.parameter_names.iter().enumerate() {
        let angle = matches!(j, 4 | 5 | 9 | 10);
        let (scale, unit) = if angle {
            (180.0 / std::f64::consts::PI, "°")
        } else {
            (1000.0, " mm")
        };
        let _ = writeln!(
            o,
            "  {name:>8}: {:+.3}{unit} ± {:.3}{unit} ({:.0} % of the prior's uncertainty left)",
            f.change[j] * scale,
            f.standard_errors[j] * scale,
            100.0 * f.shrinkage[j]
        );
    }
    for s in c.sessions.iter().chain(&c.cross_validation) {
        let _ = writeln!(
            o,
            "{} {}: mocap residual per limb {} → {} mm (mean {:.3} → {:.3} mm, lag {:.3} s)",
            s.role,
            s.dir,
            mm4(&s.before_rms_m),
            mm4(&s.after_rms_m),
            s.before_mean_m * 1000.0,
            s.after_mean_m * 1000.0,
            s.lag_s
        );
    }
    let _ = writeln!(
        o,
        "on sessions it did not see: {:.3} → {:.3} mm ({:+.1} %): {}",
        c.unseen_before_m * 1000.0,
        c.unseen_after_m * 1000.0,
        -c.unseen_improvement_percent,
        if c.accepted { "accepted" } else { "refused" }
    );
    if let Some(r) = &c.reason {
        let _ = writeln!(o, "{r}");
    }
    o
}

pub(super) fn session_cmd(model: &ModelArgs, a: &SessionArgs) -> Result<i32> {
    let request = SessionRequest {
        model: model.spec()?,
        dir: a.dir.clone(),
        files: Vec::new(),
        name: None,
        from_s: a.from,
        to_s: a.to,
        newton_per_volt: Some(pkm_core::robot::parse_list::<4>(
            &a.newton_per_volt,
            "--newton-per-volt",
        )?),
        traces: a.report.is_some(),
    };
    if print_request(&request)? {
        return Ok(0);
    }
    let mut answer = request.run(&RunContext::new())?;
    if let Some(path) = &a.report {
        pkm_report::session::write_report(&answer, path)?;
        answer.traces = None;
    }
    if a.json {
        print_json(&answer)?;
    } else {
        print_text(&describe(&answer))?;
        if let Some(path) = &a.report {
            eprintln!("pkm: wrote {}", path.display());
        }
    }
    Ok(0)
}

fn mm4(v: &[f64; 4]) -> String {
    v.iter()
        .map(|x| format!("{:.2}", x * 1000.0))
        .collect::<Vec<_>>()
        .join(" / ")
}

fn n4(v: &[f64; 4]) -> String {
    v.iter()
        .map(|x| format!("{x:.1}"))
        .collect::<Vec<_>>()
        .join(" / ")
}

/// The text answer: one paragraph per section, limbs 1-4 separated by slashes.
pub(crate) fn describe(s: &SessionAnswer) -> String {
    let mut o = String::new();
    let _ = writeln!(
        o,
        "session {}: {:.2} s (analysed {:.2}..{:.2} s), robot {}, layout {}",
        s.dir, s.duration_s, s.window_s[0], s.window_s[1], s.robot, s.layout
    );
    let sig: Vec<String> = s
        .signals
        .iter()
        .map(|g| format!("{} {} rows ({:.0} Hz)", g.name, g.rows, g.rate_hz))
        .collect();
    let _ = writeln!(o, "signals: {}", sig.join(", "));
    if !s.missing.is_empty() {
        let _ = writeln!(o, "not recorded: {}", s.missing.join(", "));
    }
    if let Some(f) = &s.fk {
        let _ = write!(
            o,
            "forward kinematics: {} rows solved from the previous pose, det Φx changes sign {} time(s)",
            f.rows, f.mode_changes
        );
        if let (Some(n), Some(p), Some(a)) = (f.compared_rows, f.max_residual_m, f.max_residual_deg)
        {
            let _ = write!(
                o,
                "; against the controller's x_coord ({n} rows): ≤ {:.4} mm in x, z and ≤ {:.5}° in θ, ψ",
                p * 1000.0,
                a
            );
        }
        let _ = writeln!(o);
    }
    if let Some(g) = &s.singularity {
        let _ = write!(
            o,
            "singularity: min |det Φx| {:.4} at t = {:.2} s, min OTS {:.2}° at t = {:.2} s",
            g.min_abs_det, g.t_min_abs_det, g.min_ots_deg, g.t_min_ots
        );
        if let (Some(d), Some(ot)) = (g.controller_min_abs_det, g.controller_min_ots_deg) {
            let _ = write!(o, " (the controller logged {d:.4} and {ot:.2}°)");
        }
        let _ = write!(
            o,
            "; near singular ({}) for {:.2} s",
            g.criterion.describe(),
            g.near_singular_s
        );
        if let Some(c) = g.controller_near_singular_s {
            let _ = write!(o, " ({c:.2} s by the controller's own values)");
        }
        let _ = writeln!(o);
        if let Some(m) = &g.at_mocap {
            let _ = write!(
                o,
                "at the motion-capture poses: min |det Φx| {:.4} at t = {:.2} s, min OTS {:.2}° at \
                 t = {:.2} s, det Φx changes sign {} time(s), near singular for {:.2} s",
                m.min_abs_det, m.t_min_abs_det, m.min_ots_deg, m.t_min_ots, m.det_sign_changes,
                m.near_singular_s
            );
            if let (Some(d), Some(a)) = (
                m.controller_det_max_difference,
                m.controller_ots_max_difference_deg,
            ) {
                let _ = write!(
                    o,
                    " (the controller's jac_det and ang_ots are these within {d:.1e} and {a:.1e}°: \
                     it computes them at the mocap pose)"
                );
            }
            let _ = writeln!(o);
        }
    }
    if let Some(t) = &s.tracking {
        for e in std::iter::once(&t.planned).chain(&t.modified) {
            let _ = writeln!(
                o,
                "tracking ({} − measured, mm, limbs 1-4): max {}, rms {}; measured {:.3} s behind \
                 at best (rms {})",
                e.reference,
                mm4(&e.max_error_m),
                mm4(&e.rms_error_m),
                e.lag_s,
                mm4(&e.rms_error_at_lag_m)
            );
        }
    }
    if let Some(m) = &s.mocap {
        let _ = writeln!(
            o,
            "motion capture ({} rows): IK(mocap) − measured rms {} mm, max {} mm, mean {} mm; \
             FK(measured) − mocap rms x {:.2} mm, z {:.2} mm, θ {:.3}°, ψ {:.3}°; best lag {:.3} s \
             (rms {} mm)",
            m.rows,
            mm4(&m.ik_rms_m),
            mm4(&m.ik_max_m),
            mm4(&m.ik_mean_m),
            m.pose_rms[0] * 1000.0,
            m.pose_rms[1] * 1000.0,
            m.pose_rms[2].to_degrees(),
            m.pose_rms[3].to_degrees(),
            m.lag_s,
            mm4(&m.ik_rms_at_lag_m)
        );
    }
    if let Some(e) = &s.evader {
        let spans: Vec<String> = e
            .intervals
            .iter()
            .take(6)
            .map(|[a, b]| format!("{a:.2}-{b:.2} s"))
            .collect();
        let _ = writeln!(
            o,
            "evader: changed the reference on {} of {} rows, {:.2} s{}{}; largest change {} mm{}",
            e.modified_rows,
            e.rows,
            e.modified_s,
            if spans.is_empty() { "" } else { " in " },
            spans.join(", "),
            mm4(&e.max_change_m),
            e.vc_des_nonzero_s
                .map(|v| format!("; vc_des non-zero {v:.2} s"))
                .unwrap_or_default()
        );
    }
    if let Some(f) = &s.forces {
        let _ = write!(o, "forces (command × N/V): max |F| {} N", n4(&f.max_abs_n));
        if let (Some(c), Some(h)) = (&f.capacity_n, &f.headroom_n) {
            let _ = write!(o, ", capacity {} N, headroom {} N", n4(c), n4(h));
        }
        if f.saturated {
            let limbs: Vec<String> = f
                .saturated_limb_s
                .iter()
                .enumerate()
                .filter(|(_, s)| **s > 0.0)
                .map(|(i, s)| format!("limb {} {s:.2} s", i + 1))
                .collect();
            let _ = write!(
                o,
                "; at the ±{} V clamp for {:.2} s ({})",
                f.clamp_v,
                f.saturated_s,
                limbs.join(", ")
            );
        } else {
            let _ = write!(o, "; never at the ±{} V clamp", f.clamp_v);
        }
        if let (Some(g), Some(d)) = (&f.predicted_gravity_max_abs_n, &f.mean_minus_gravity_n) {
            let _ = write!(
                o,
                "; the model's gravity force ≤ {} N, commanded − gravity on average {} N",
                n4(g),
                n4(d)
            );
        }
        let _ = writeln!(o);
    }
    for n in &s.notes {
        let _ = writeln!(o, "note: {n}");
    }
    o
}
