//! The HTML report of a recorded session (`pkm session DIR --report OUT`): the margins the
//! robot reached, tracking, the motion capture, the evader and the forces against time, pkm's
//! values beside the controller's (the paper's Figure 17 is the OTS panel).

use crate::html::{Figure, Report, Section};
use crate::plot::{self, Format, HLine, LinePlot, Series, Span};
use crate::table::{Cell, CellStatus, Table};
use pkm_core::error::{Error, Result};
use pkm_core::session::SessionAnswer;
use std::path::{Path, PathBuf};

fn plot_of(title: String, y_label: &str) -> LinePlot {
    crate::figures::line_plot(title, "time from the session's start (s)", y_label)
}

fn line(label: &str, x: Vec<f64>, y: Vec<f64>, color: usize, dashed: bool) -> Series {
    Series {
        label: label.into(),
        x,
        y,
        color,
        dashed,
    }
}

/// One panel per limb of `rows` (t, four values), each value times `scale`.
fn limb_panels(
    what: &str,
    y_label: &str,
    sets: &[(&str, &[[f64; 5]], bool)],
    scale: f64,
) -> Vec<LinePlot> {
    (0..4)
        .map(|i| {
            let mut p = plot_of(format!("limb {}: {what}", i + 1), y_label);
            for (k, (label, rows, dashed)) in sets.iter().enumerate() {
                p.series.push(line(
                    label,
                    rows.iter().map(|r| r[0]).collect(),
                    rows.iter().map(|r| r[i + 1] * scale).collect(),
                    k,
                    *dashed,
                ));
            }
            p
        })
        .collect()
}

fn figure(file: &str, caption: &str, bytes: Vec<u8>) -> Result<Figure> {
    Ok(Figure {
        file: file.into(),
        caption: caption.into(),
        svg: String::from_utf8(bytes).map_err(|_| Error::Output("a figure is not UTF-8".into()))?,
    })
}

fn mm(v: f64) -> Cell {
    Cell::new(format!("{:.2}", v * 1000.0), CellStatus::Plain)
}

/// The report's page and figures.
pub fn report(s: &SessionAnswer) -> Result<Report> {
    let tr = s
        .traces
        .as_ref()
        .ok_or_else(|| Error::Output("the session's answer carries no traces to plot".into()))?;
    let (w, h) = (900, 520);
    let mut sections = Vec::new();
    let mut tables = Vec::new();
    let limbs: Vec<Cell> = std::iter::once(Cell::new("", CellStatus::Plain))
        .chain((1..=4).map(|i| Cell::new(format!("limb {i}"), CellStatus::Plain)))
        .collect();
    let mut per_limb = Table {
        title: "Per limb (mm, N)".into(),
        header: limbs[1..].to_vec(),
        rows: Vec::new(),
        notes: Vec::new(),
    };
    if let Some(t) = &s.tracking {
        for e in std::iter::once(&t.planned).chain(&t.modified) {
            per_limb.rows.push((
                format!("{} − measured, max |·|", e.reference),
                e.max_error_m.iter().map(|v| mm(*v)).collect(),
            ));
            per_limb.rows.push((
                format!("{} − measured, rms", e.reference),
                e.rms_error_m.iter().map(|v| mm(*v)).collect(),
            ));
        }
    }
    if let Some(m) = &s.mocap {
        per_limb.rows.push((
            "IK(mocap) − measured, rms".into(),
            m.ik_rms_m.iter().map(|v| mm(*v)).collect(),
        ));
        per_limb.rows.push((
            "IK(mocap) − measured, mean".into(),
            m.ik_mean_m.iter().map(|v| mm(*v)).collect(),
        ));
    }
    if let Some(e) = &s.evader {
        per_limb.rows.push((
            "evader's largest change".into(),
            e.max_change_m.iter().map(|v| mm(*v)).collect(),
        ));
    }
    if let Some(f) = &s.forces {
        per_limb.rows.push((
            "largest |commanded force| (N)".into(),
            f.max_abs_n
                .iter()
                .zip(f.capacity_n.unwrap_or([f64::INFINITY; 4]))
                .map(|(v, c)| {
                    let st = if *v >= c * (1.0 - 1e-6) {
                        CellStatus::Infeasible
                    } else {
                        CellStatus::Plain
                    };
                    Cell::new(format!("{v:.1}"), st)
                })
                .collect(),
        ));
        if let Some(c) = &f.capacity_n {
            per_limb.rows.push((
                "capacity (N)".into(),
                c.iter()
                    .map(|v| Cell::new(format!("{v:.1}"), CellStatus::Plain))
                    .collect(),
            ));
        }
        per_limb.rows.push((
            "time at the clamp (s)".into(),
            f.saturated_limb_s
                .iter()
                .map(|v| Cell::new(format!("{v:.2}"), CellStatus::Plain))
                .collect(),
        ));
    }
    if !per_limb.rows.is_empty() {
        tables.push(per_limb);
    }

    if let Some(g) = &s.singularity {
        let mut det = plot_of(
            "det Phi_x: pkm's model of the measured lengths and the controller's log".into(),
            "det Phi_x",
        );
        det.series.push(line(
            "pkm (FK of joint_position)",
            tr.fk_t.clone(),
            tr.det.clone(),
            0,
            false,
        ));
        if !tr.controller_det.is_empty() {
            det.series.push(line(
                "controller (jac_det)",
                tr.controller_det.iter().map(|r| r[0]).collect(),
                tr.controller_det.iter().map(|r| r[1]).collect(),
                1,
                true,
            ));
        }
        for y in [g.criterion.min_abs_det, -g.criterion.min_abs_det] {
            det.hlines.push(HLine {
                y,
                label: format!("|det| = {} (near-singular floor)", g.criterion.min_abs_det),
            });
        }
        let mut ots = plot_of(
            "smallest OTS angle: pkm and the controller (the paper's Figure 17)".into(),
            "OTS angle (deg)",
        );
        ots.series.push(line(
            "pkm (FK of joint_position)",
            tr.fk_t.clone(),
            tr.ots_deg.clone(),
            0,
            false,
        ));
        if !tr.controller_ots_deg.is_empty() {
            ots.series.push(line(
                "controller (ang_ots, smallest of six)",
                tr.controller_ots_deg.iter().map(|r| r[0]).collect(),
                tr.controller_ots_deg.iter().map(|r| r[1]).collect(),
                1,
                true,
            ));
        }
        if g.criterion.min_ots_deg > 0.0 {
            ots.hlines.push(HLine {
                y: g.criterion.min_ots_deg,
                label: format!("{:.3}° (near-singular floor)", g.criterion.min_ots_deg),
            });
        }
        if let Some(e) = &s.evader {
            for iv in &e.intervals {
                ots.spans.push(Span {
                    x0: iv[0],
                    x1: iv[1],
                    label: "evader modifying the reference".into(),
                });
            }
        }
        let verdict = vec![format!(
            "min |det Φx| {:.4} at {:.2} s, min OTS {:.2}° at {:.2} s; near singular ({}) for {:.2} s{}",
            g.min_abs_det,
            g.t_min_abs_det,
            g.min_ots_deg,
            g.t_min_ots,
            g.criterion.describe(),
            g.near_singular_s,
            match (g.controller_min_abs_det, g.controller_min_ots_deg) {
                (Some(d), Some(o)) => format!("; the controller logged {d:.4} and {o:.2}°"),
                _ => String::new(),
            }
        )];
        sections.push(Section {
            title: "Singularity margins reached".into(),
            verdict,
            tables: Vec::new(),
            figures: vec![
                figure(
                    "session_det.svg",
                    "det Φx against time",
                    plot::render_line_plot(&det, Format::Svg, w, h)?,
                )?,
                figure(
                    "session_ots.svg",
                    "the smallest OTS angle against time; shaded where the evader acted",
                    plot::render_line_plot(&ots, Format::Svg, w, h)?,
                )?,
            ],
            animations: Vec::new(),
        });
    }
    let panels = |title: &str, file: &str, caption: &str, plots: Vec<LinePlot>| -> Result<Figure> {
        figure(
            file,
            caption,
            plot::render_panels(title, &plots, 2, Format::Svg, w, 560)?,
        )
    };
    let mut figs = Vec::new();
    if !tr.tracking_error.is_empty() {
        figs.push(panels(
            "reference − measured lengths",
            "session_tracking.svg",
            "tracking error per limb (the reference in joint space minus the encoders' length)",
            limb_panels(
                "reference − measured",
                "mm",
                &[("error", &tr.tracking_error, false)],
                1000.0,
            ),
        )?);
    }
    if !tr.mocap_ik_error.is_empty() {
        figs.push(panels(
            "IK(mocap pose) − measured lengths",
            "session_mocap.svg",
            "the model against the motion capture: the lengths the model gives the mocap pose, minus the encoders'",
            limb_panels("IK(mocap) − measured", "mm", &[("residual", &tr.mocap_ik_error, false)], 1000.0),
        )?);
    }
    if !tr.evader_change.is_empty() {
        figs.push(panels(
            "the evader's change of the reference",
            "session_evader.svg",
            "ref_pose_mod − ref_pose per limb",
            limb_panels(
                "modified − planned",
                "mm",
                &[("change", &tr.evader_change, false)],
                1000.0,
            ),
        )?);
    }
    if !tr.force.is_empty() {
        let mut p = limb_panels(
            "force",
            "N",
            &[
                ("commanded", &tr.force, false),
                ("model: gravity only", &tr.gravity_force, true),
            ],
            1.0,
        );
        if let Some(f) = &s.forces {
            if let Some(c) = f.capacity_n {
                for (i, pl) in p.iter_mut().enumerate() {
                    for y in [c[i], -c[i]] {
                        pl.hlines.push(HLine {
                            y,
                            label: format!("capacity ±{:.1} N", c[i]),
                        });
                    }
                }
            }
        }
        figs.push(panels(
            "commanded actuator forces",
            "session_forces.svg",
            "the command times the controller's N/V factor, the model's gravity force, the capacity",
            p,
        )?);
    }
    if !figs.is_empty() {
        sections.push(Section {
            title: "Tracking, motion capture, evader, forces".into(),
            verdict: Vec::new(),
            tables: Vec::new(),
            figures: figs,
            animations: Vec::new(),
        });
    }
    let mut intro = vec![format!(
        "Session {}: {:.2} s recorded, analysed {:.2}..{:.2} s; robot {}, layout {}. Times are \
         seconds from the first stamp; each signal is aligned by its own stamps.",
        s.dir, s.duration_s, s.window_s[0], s.window_s[1], s.robot, s.layout
    )];
    intro.extend(s.notes.iter().cloned());
    Ok(Report {
        title: format!("pkm session: {}", s.dir),
        intro,
        tables,
        figures: Vec::new(),
        sections,
    })
}

/// Write the report into the folder `dir` (`report.html` and the SVG figures).
pub fn write_report(s: &SessionAnswer, dir: &Path) -> Result<PathBuf> {
    crate::fs::ensure_output_dir(dir, "--report")?;
    crate::html::write(dir, &report(s)?)
}
