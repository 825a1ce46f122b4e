//! The report's pages: one section per exercise (verdicts, figures, animations), the study's
//! page, and the report of exercises on chosen layouts. Every check is run once: figures are
//! drawn from thinned copies of the dense evaluations, and layouts the study already verified
//! keep the study's own verdict.

use crate::check_tables;
use crate::export::file_stem;
use crate::figures::{self, Run};
use crate::html::{Animation, Figure, Frame, Report, Section};
use crate::plot::{self, Format};
use pkm_core::check::{self, CheckOptions, CheckReport, TrackOptions};
use pkm_core::design::OptimizeOutcome;
use pkm_core::error::{Error, Result};
use pkm_core::feasibility::{Constraint, Limits};
use pkm_core::kinematics::Pose;
use pkm_core::model::Model;
use pkm_core::robot::Robot;
use pkm_core::trajectory::{dense, Samples, Trajectory, DENSE_STEP_S};
use pkm_core::workflow::StudyResults;
use rayon::prelude::*;

/// Samples drawn per figure.
const DRAWN_SAMPLES: usize = 1200;

/// Frames per animation, at most.
const FRAMES: usize = 400;

/// Check `model` along `samples` and keep the evaluations for the figures.
pub fn check_run(
    model: &Model,
    traj: &Trajectory,
    samples: &Samples,
    opts: &CheckOptions,
) -> Result<Run> {
    let (report, evals) = check::check(model, traj, samples, opts)?;
    Ok(run_of(model, samples, evals, report))
}

/// A run from evaluations and a verdict already made (e.g. by the optimizer's dense check).
pub fn verified_run(
    model: &Model,
    samples: &Samples,
    opts: &CheckOptions,
    report: CheckReport,
) -> Result<Run> {
    let evals = check::evaluate_samples(model, samples, opts, &|_| {})?;
    Ok(run_of(model, samples, evals, report))
}

fn run_of(
    model: &Model,
    samples: &Samples,
    evals: Vec<pkm_core::evaluation::PoseEvaluation>,
    report: CheckReport,
) -> Run {
    Run {
        label: model.label().to_string(),
        geometry: *model.geometry(),
        times: samples.times.clone(),
        evals,
        report,
    }
}

/// Animation frames of one layout along an exercise (at most `FRAMES`); each limb is coloured
/// by the fraction of its nearest limit left, read from the feasibility constraints.
pub fn animation(model: &Model, run: &Run, limits: &Limits) -> Animation {
    let base = model.base_anchors().map(|a| [a.x, a.y, a.z]);
    let n = run.evals.len();
    let step = n.div_ceil(FRAMES).max(1);
    let frames = (0..n)
        .step_by(step)
        .map(|k| {
            let e = &run.evals[k];
            let kin = model.kinematics(&e.pose);
            let p = e.point_values();
            let margin = std::array::from_fn(|i| {
                let l = i + 1;
                [
                    Constraint::StrokeMin(l),
                    Constraint::StrokeMax(l),
                    Constraint::JointAngle(l),
                ]
                .iter()
                .map(|c| c.fraction(limits, c.value(limits, &p, e.det)))
                .fold(1.0, f64::min)
            });
            Frame {
                t: run.times[k],
                p: kin.platform_points.map(|p| [p.x, p.y, p.z]),
                margin,
                near: e.near_singular_by(&limits.lab_criterion),
            }
        })
        .collect();
    Animation {
        base,
        frames,
        near: run
            .report
            .near_singular
            .iter()
            .map(|s| [s.t_start, s.t_end])
            .collect(),
    }
}

fn svg(bytes: Vec<u8>) -> Result<String> {
    String::from_utf8(bytes).map_err(|_| Error::Output("a figure is not UTF-8".into()))
}

fn poses_at(traj: &Trajectory, times: &[f64]) -> Result<Vec<(String, Pose)>> {
    times
        .iter()
        .map(|&s| Ok((format!("t = {s:.1} s"), traj.state(s)?.pose)))
        .collect()
}

/// Start, middle and end poses of an exercise, labelled with their times.
pub fn start_mid_end(traj: &Trajectory) -> Result<Vec<(String, Pose)>> {
    let t = traj.duration();
    poses_at(traj, &[0.0, 0.5 * t, t])
}

/// The actuators' capacity of the robot of `layouts`, and whether `limits` hold the forces to it.
fn capacity_of(layouts: &[(Model, Run)], limits: &Limits) -> Option<([f64; 4], bool)> {
    let (model, _) = layouts.first()?;
    let cap = model.robot().actuators.as_ref()?.capacity_n;
    Some((cap, limits.capacity_n.is_some()))
}

/// The section of one exercise on the given layouts, each with its run along `samples` (the
/// dense grid). `stem` names the figure files (unique per section).
pub fn exercise_section(
    traj: &Trajectory,
    layouts: &[(Model, Run)],
    samples: &Samples,
    opts: &CheckOptions,
    stem: &str,
) -> Result<Section> {
    let limits = &opts.limits;
    let load = describe_load(opts, traj.force());
    let name = traj.name();
    let drawn: Vec<Run> = layouts
        .iter()
        .map(|(_, r)| r.thinned(DRAWN_SAMPLES))
        .collect();
    let mut verdict = Vec::new();
    let mut tables = Vec::new();
    for (_, r) in layouts {
        verdict.push(check_tables::verdict_line(&r.label, &r.report));
        tables.push(check_tables::margins_table(
            &r.label,
            &r.report.margins,
            r.report.profile,
            r.report.limits.capacity_n.is_some(),
        ));
        tables.extend(check_tables::events_table(&r.label, &r.report));
    }
    let (w, h) = (900, 560);
    let ots_caption = match limits.lab_criterion.ots_label() {
        Some(l) => format!("minimum OTS angle; the lab's near-singular threshold: {l}"),
        None => "minimum OTS angle (this robot's lab criterion does not test it)".to_string(),
    };
    let mut figs: Vec<(String, &str, Vec<u8>)> = vec![
        (
            format!("{stem}_det.svg"),
            "det Φx along the exercise (zero crossings marked, near-singular stretches shaded)",
            plot::render_line_plot(&figures::det_plot(name, &drawn), Format::Svg, w, h)?,
        ),
        (
            format!("{stem}_ots.svg"),
            &ots_caption,
            plot::render_line_plot(&figures::ots_plot(name, &drawn), Format::Svg, w, h)?,
        ),
        (
            format!("{stem}_forces.svg"),
            "quasi-static actuator forces",
            plot::render_panels(
                &figures::panels_title(name, "actuator forces", &load),
                &figures::force_panels(&drawn, capacity_of(layouts, limits)),
                2,
                Format::Svg,
                w,
                h,
            )?,
        ),
        (
            format!("{stem}_power.svg"),
            "actuator power",
            plot::render_panels(
                &figures::panels_title(name, "actuator power", &load),
                &figures::power_panels(&drawn),
                2,
                Format::Svg,
                w,
                h,
            )?,
        ),
        (
            format!("{stem}_lengths.svg"),
            "actuator lengths inside their strokes",
            plot::render_panels(
                &format!("{name}: actuator lengths and strokes"),
                &figures::length_panels(&drawn, limits),
                2,
                Format::Svg,
                w,
                h,
            )?,
        ),
        (
            format!("{stem}_angles.svg"),
            "joint angles against their limit",
            plot::render_panels(
                &format!("{name}: joint angles"),
                &figures::angle_panels(&drawn, limits),
                2,
                Format::Svg,
                w,
                h,
            )?,
        ),
    ];
    let poses = start_mid_end(traj)?;
    let geometries: Vec<(String, pkm_core::robot::Geometry)> = layouts
        .iter()
        .map(|(m, _)| (m.label().to_string(), *m.geometry()))
        .collect();
    let mut drawings = vec![figures::layout_top_view(&geometries)];
    for (label, g) in &geometries {
        drawings.push(figures::side_view(label, g, &poses));
    }
    let cols = drawings.len().min(3);
    figs.push((
        format!("{stem}_layout.svg"),
        "the layouts: anchors from above, the robot from the side at start, middle and end",
        plot::render_sheet(
            &format!("{name}: layout"),
            &drawings,
            cols,
            Format::Svg,
            420 * cols as u32,
            plot::sheet_height(&drawings, cols, 420 * cols as u32),
        )?,
    ));
    let mut panels = Vec::new();
    for (m, _) in layouts {
        let tr = check::track(m, samples, &TrackOptions::default())?;
        panels.extend(figures::track_panels(m.label(), &tr));
    }
    figs.push((
        format!("{stem}_track.svg"),
        "forward-kinematics tracking of the exercise's actuator lengths at the check's step, \
         each solve from the previous pose (assembly-mode changes marked)",
        plot::render_panels(
            &format!("{name}: forward-kinematics tracking"),
            &panels,
            2,
            Format::Svg,
            w,
            280 * panels.len().div_ceil(2) as u32,
        )?,
    ));
    let figures = figs
        .into_iter()
        .map(|(file, caption, bytes)| {
            Ok(Figure {
                file,
                caption: caption.to_string(),
                svg: svg(bytes)?,
            })
        })
        .collect::<Result<Vec<_>>>()?;
    let animations = layouts
        .iter()
        .map(|(m, r)| {
            (
                format!(
                    "{name} on {}: limbs green far from their limits, red at a limit; red background when near singular",
                    r.label
                ),
                animation(m, r, limits),
            )
        })
        .collect();
    Ok(Section {
        title: format!("{name}: {}", traj.description()),
        verdict,
        tables,
        figures,
        animations,
    })
}

/// The robot's hole-configurations sheet as a figure.
pub fn holes_figure(robot: &Robot) -> Result<Figure> {
    let bytes = plot::render_sheet(
        &figures::hole_sheet_title(robot),
        &figures::hole_configurations_of(robot),
        3,
        Format::Svg,
        900,
        900,
    )?;
    Ok(Figure {
        file: "holes.svg".into(),
        caption: format!(
            "the hole configurations of {} ({})",
            robot.name,
            robot.layouts.names().join(", ")
        ),
        svg: svg(bytes)?,
    })
}

/// Figure-file stems for exercises, unique even when two exercises share a name.
fn unique_stems<'a>(names: impl Iterator<Item = &'a str>) -> Vec<String> {
    let mut seen: Vec<String> = Vec::new();
    names
        .map(|n| {
            let base = file_stem(n);
            let mut stem = base.clone();
            let mut k = 2;
            while seen.contains(&stem) {
                stem = format!("{base}_{k}");
                k += 1;
            }
            seen.push(stem.clone());
            stem
        })
        .collect()
}

/// The report of exercises on the given layouts (`pkm report`); `on_exercise` is called after
/// each exercise.
pub fn exercises_report(
    layouts: &[Model],
    exercises: &[Trajectory],
    opts: &CheckOptions,
    on_exercise: &dyn Fn(),
) -> Result<Report> {
    let Some(first) = layouts.first() else {
        return Err(Error::input("report: no layout given"));
    };
    let stems = unique_stems(exercises.iter().map(|t| t.name()));
    let mut sections = Vec::new();
    for (traj, stem) in exercises.iter().zip(&stems) {
        let samples = dense(traj, DENSE_STEP_S)?;
        let runs = layouts
            .iter()
            .map(|m| Ok((m.clone(), check_run(m, traj, &samples, opts)?)))
            .collect::<Result<Vec<_>>>()?;
        sections.push(exercise_section(traj, &runs, &samples, opts, stem)?);
        on_exercise();
    }
    let labels: Vec<&str> = layouts.iter().map(|m| m.label()).collect();
    Ok(Report {
        title: format!("pkm report: {}", labels.join(" vs ")),
        intro: vec![format!(
            "Robot {}; layouts {}; dense check every 10 ms; {}.",
            first.robot().name,
            labels.join(", "),
            describe_loads(opts, exercises)
        )],
        tables: Vec::new(),
        figures: vec![holes_figure(first.robot())?],
        sections,
    })
}

/// The loads of a page of several exercises: the constant load, and which exercises replace it
/// with the patient's force.
pub fn describe_loads(opts: &CheckOptions, exercises: &[Trajectory]) -> String {
    let own: Vec<&str> = exercises
        .iter()
        .filter(|t| t.force().is_some())
        .map(|t| t.name())
        .collect();
    let base = describe_load(opts, None);
    match (own.len(), exercises.len()) {
        (0, _) => base,
        (n, m) if n == m => {
            // Keep what follows the load (payload, friction).
            let rest = base.strip_prefix(&opts.load.describe()).unwrap_or("");
            format!("the patient's force of each exercise's force file{rest}")
        }
        _ => format!(
            "{base}; {} with the patient's force of its force file instead",
            own.join(", ")
        ),
    }
}

/// The load a page was computed under, for a person: the exercise's force file when it carries
/// one, else the constant load.
pub fn describe_load(
    opts: &CheckOptions,
    force: Option<&pkm_core::trajectory::ForceSeries>,
) -> String {
    let mut s = match force {
        Some(f) => f.info().describe(),
        None => opts.load.describe(),
    };
    if opts.statics.payload {
        s.push_str(", patient boot carried");
    }
    if !opts.statics.friction {
        s.push_str(", no friction");
    }
    s
}

/// The study's report: both tables, the hole configurations, then per exercise the original
/// layout (CF0) against the chosen one (the 4-variable layout, or the 7-variable fallback),
/// whose verdict is the study's own dense check.
pub fn study_report(
    robot: &Robot,
    exercises: &[Trajectory],
    results: &StudyResults,
    on_exercise: &(dyn Fn() + Sync),
) -> Result<Report> {
    let options = &results.settings.options;
    let limits = options
        .problem
        .limits
        .clone()
        .unwrap_or_else(|| Limits::of(robot));
    let opts = CheckOptions {
        load: options.problem.load,
        statics: options.problem.statics,
        limits,
    };
    // The paper compares with its original layout; another robot, with its design start.
    let start_name = &robot.layouts.design_start;
    let cf0 =
        Model::new(robot.clone(), robot.design_start()?)?.with_label(if start_name == "cf0" {
            "cf0 (original)".to_string()
        } else {
            format!("{start_name} (start)")
        });
    let stems = unique_stems(results.exercises.iter().map(|(n, _)| n.as_str()));
    // Each exercise's checks and figures stand alone: drawn side by side, in order.
    let jobs: Vec<_> = results
        .exercises
        .iter()
        .zip(exercises)
        .zip(&stems)
        .collect();
    let sections: Vec<Section> = jobs
        .par_iter()
        .map(|&(((name, e), traj), stem)| -> Result<Section> {
            let samples = dense(traj, DENSE_STEP_S)?;
            let mut layouts = vec![(cf0.clone(), check_run(&cf0, traj, &samples, &opts)?)];
            let chosen: Option<(&OptimizeOutcome, &str)> = e
                .chosen()
                .map(|(o, fallback)| (o, if fallback { "7v fallback" } else { "4v layout" }));
            if let Some((o, label)) = chosen {
                let m = cf0.with_geometry(o.geometry)?.with_label(label);
                let run = verified_run(&m, &samples, &opts, o.check.clone())?;
                layouts.push((m, run));
            }
            let mut section = exercise_section(traj, &layouts, &samples, &opts, stem)?;
            if chosen.is_none() {
                section
                    .verdict
                    .insert(0, format!("{name}: no feasible layout was found"));
            }
            if !e.seven.alternatives.is_empty() {
                section.tables.push(check_tables::alternatives_table(
                    &e.seven.alternatives,
                    results.settings.options.alternatives.within_percent,
                ));
            }
            if let (Some(b), Some(rule)) = (&e.buildable, &results.settings.buildable) {
                let what = format!(
                    "buildable layout ({} profile, builds within ±{} mm / ±{}°)",
                    rule.profile, rule.tolerance.mm, rule.tolerance.deg
                );
                if b.usable() {
                    section.verdict.push(format!(
                        "{what}: Σ F² = {:.4e} N²{}",
                        b.objective_n2,
                        e.robustness_cost_percent()
                            .map(|c| format!(", {c:+.1} % against the 7-variable optimum"))
                            .unwrap_or_default()
                    ));
                    let mut t = check_tables::margins_table(
                        "the buildable layout",
                        b.margins(),
                        rule.profile,
                        rule.profile == pkm_core::feasibility::Profile::Lab,
                    );
                    t.rows.push((
                        "--geometry-values".into(),
                        vec![crate::table::Cell::new(
                            check_tables::geometry_values(&b.geometry),
                            crate::table::CellStatus::Copy,
                        )],
                    ));
                    section.tables.push(t);
                } else {
                    section.verdict.push(format!(
                        "{what}: none: {}",
                        b.binding().unwrap_or_else(|| "no feasible layout".into())
                    ));
                }
            }
            let on_holes = e.catalogue.as_ref().and_then(|c| c.best.as_ref());
            if let (Some(best), Some(catalogue)) = (on_holes, &results.settings.catalogue) {
                section.verdict.push(format!(
                    "on the bored holes (catalogue {catalogue}, {} profile): Σ F² = {:.4e} N²{}",
                    opts.limits.profile,
                    best.objective_n2,
                    match &best.configuration {
                        Some(cf) => format!(", configuration {} itself", cf.to_uppercase()),
                        None => ", the holes of each anchor below".to_string(),
                    }
                ));
                section
                    .tables
                    .push(check_tables::hole_layout_table(best, catalogue));
            }
            on_exercise();
            Ok(section)
        })
        .collect::<Result<_>>()?;
    let m = &results.median_mobile;
    Ok(Report {
        title: "pkm study: reconfiguration of the 3UPS-RPU for the test exercises".into(),
        intro: vec![
            format!(
                "Robot {}; {} exercises; {} via points, {} starts, seed {}; {}; forces {}; minimized: {}{}.",
                robot.name,
                results.exercises.len(),
                options.problem.via,
                options.multistart.starts,
                options.multistart.seed,
                describe_loads(&opts, exercises),
                match options.problem.statics.dynamics {
                    pkm_core::dynamics::Dynamics::QuasiStatic => "quasi-static (inertia left out)",
                    pkm_core::dynamics::Dynamics::Full => "by full inverse dynamics",
                },
                match options.problem.objective {
                    pkm_core::design::Objective::SumSquares => "Σ F² (the paper's)",
                    pkm_core::design::Objective::WorstCase => "the largest actuator force",
                    pkm_core::design::Objective::Headroom =>
                        "the smallest capacity headroom, maximized",
                },
                match &opts.limits.wrench_box {
                    Some(b) => format!("; force limits held over the wrench box {}", b.describe()),
                    None => String::new(),
                }
            ),
            format!(
                "Median mobile platform: Rm = {:.0} mm, βMD = {:.0}°, βMI = {:.0}° (the paper's own: Rm = 230 mm, βMD = 90°, βMI = 100°). Each section compares the original layout CF0 with the chosen one; study time {:.1} s.",
                m.rm_m * 1e3,
                m.beta_md_deg,
                m.beta_mi_deg,
                results.seconds
            ),
        ],
        tables: {
            let mut t = vec![crate::study_tables::table2(results)];
            t.extend(crate::study_tables::table3(results));
            if let Some(last) = t.last_mut() {
                last.notes.clear();
            }
            t
        },
        figures: vec![holes_figure(robot)?],
        sections,
    })
}

/// The knee and hip angles of a generated exercise, as a figure.
pub fn knee_figure(ex: &pkm_core::exercise::Exercise, stem: &str) -> Result<Figure> {
    let step = ex.samples.t.len().div_ceil(DRAWN_SAMPLES * 2).max(1);
    let pick = |v: &[f64]| v.iter().step_by(step).copied().collect::<Vec<f64>>();
    let t = pick(&ex.samples.t);
    let mut series = vec![
        plot::Series {
            label: "knee flexion".into(),
            x: t.clone(),
            y: pick(&ex.samples.knee_deg),
            color: 0,
            dashed: false,
        },
        plot::Series {
            label: "hip flexion".into(),
            x: t.clone(),
            y: pick(&ex.samples.hip_deg),
            color: 1,
            dashed: true,
        },
    ];
    if ex.samples.pose.iter().any(|p| p[3] != 0.0) {
        let psi: Vec<f64> = ex.samples.pose.iter().map(|p| p[3].to_degrees()).collect();
        series.push(plot::Series {
            label: "ψ (platform)".into(),
            x: t,
            y: pick(&psi),
            color: 2,
            dashed: false,
        });
    }
    let p = plot::LinePlot {
        title: format!("{}: the leg's angles", ex.name),
        x_label: "t (s)".into(),
        y_label: "angle (°)".into(),
        series,
        min_span: 1.0,
        ..Default::default()
    };
    let bytes = plot::render_line_plot(&p, Format::Svg, 900, 360)?;
    Ok(Figure {
        file: format!("{stem}_knee.svg"),
        caption: format!(
            "knee and hip flexion along {} as prescribed ({})",
            ex.name,
            ex.prescription.summary()
        ),
        svg: svg(bytes)?,
    })
}

/// The report of a generated exercise on one layout (`pkm exercise --report`): the leg's angles
/// first, then the check's section as for any exercise.
pub fn exercise_report(
    model: &Model,
    ex: &pkm_core::exercise::Exercise,
    traj: &Trajectory,
    opts: &CheckOptions,
) -> Result<Report> {
    let mut report = exercises_report(
        std::slice::from_ref(model),
        std::slice::from_ref(traj),
        opts,
        &|| {},
    )?;
    let stem = file_stem(traj.name());
    if let Some(section) = report.sections.first_mut() {
        section.figures.insert(0, knee_figure(ex, &stem)?);
    }
    let patient = ex.patient().and_then(|p| p.name.clone());
    report.title = format!("pkm exercise: {} on {}", ex.name, model.label());
    report.intro.insert(
        0,
        format!(
            "{} for {}: {} s at {} Hz.",
            ex.prescription.summary(),
            patient.as_deref().unwrap_or("the patient"),
            pkm_core::text::fixed(ex.derived.duration_s, 2),
            pkm_core::text::number(ex.derived.rate_hz)
        ),
    );
    Ok(report)
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn stems_stay_unique() {
        let s = unique_stems(["tr1", "my ex", "tr1", "tr1"].into_iter());
        assert_eq!(s, vec!["tr1", "my_ex", "tr1_2", "tr1_3"]);
    }
}
