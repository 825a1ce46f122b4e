//! `pkm plot` and `pkm report`: figures and the HTML report.

use super::traj_cmds::{LoadArgs, SamplingArgs, TrajArgs};
use super::ModelArgs;
use clap::Args;
use pkm_core::check::{self, CheckOptions, TrackOptions};
use pkm_core::error::{Error, Result};
use pkm_core::kinematics::Pose;
use pkm_core::robot::{Geometry, Robot};
use pkm_core::trajectory::{Samples, Trajectory};
use pkm_report::figures::{self, MapIndex, Run, PLOT_KINDS};
use pkm_report::html::{self, Animation, Figure, Frame, Section};
use pkm_report::plot::{self, Format};
use std::path::PathBuf;

/// A layout given as a preset, a geometry TOML file, or the 11 numbers (m, rad).
pub fn parse_layout(spec: &str) -> Result<(Geometry, String)> {
    if let Ok(g) = Geometry::preset(spec) {
        return Ok((g, spec.to_ascii_lowercase()));
    }
    if spec.split(',').count() == 11 {
        return Ok((Geometry::from_values(spec)?, "custom".into()));
    }
    let p = std::path::Path::new(spec);
    if p.exists() {
        let text = std::fs::read_to_string(p)
            .map_err(|e| Error::Io(format!("{spec}: cannot read: {e}")))?;
        return Ok((Geometry::from_toml_str(&text, spec)?, spec.to_string()));
    }
    Err(Error::input(format!(
        "--compare '{spec}' is neither a geometry preset, 11 numbers, nor an existing geometry file"
    )))
}

/// Arguments of `pkm plot`.
#[derive(Debug, Args)]
pub struct PlotArgs {
    /// What to draw: det, ots, forces, power, lengths, angles, track, layout, map, holes.
    #[arg(value_parser = clap::builder::PossibleValuesParser::new(PLOT_KINDS))]
    pub kind: String,
    #[command(flatten)]
    pub traj: TrajArgs,
    /// A second layout drawn beside the first (preset, geometry file, or the 11 numbers).
    #[arg(long, allow_hyphen_values = true, value_name = "LAYOUT")]
    pub compare: Option<String>,
    /// Output file: .svg or .png.
    #[arg(long, value_name = "FILE")]
    pub out: PathBuf,
    #[command(flatten)]
    pub sampling: SamplingArgs,
    #[command(flatten)]
    pub load: LoadArgs,
    /// For `map`: the index, det or ots.
    #[arg(long, default_value = "det", value_parser = clap::builder::PossibleValuesParser::new(["det", "ots"]))]
    pub index: String,
    /// For `map`: the platform orientation θ,ψ (rad); default the exercise's at mid-time.
    #[arg(long, allow_hyphen_values = true, value_name = "THETA,PSI")]
    pub orientation: Option<String>,
    /// For `map`: grid points per axis.
    #[arg(long, default_value_t = 80)]
    pub grid: usize,
    /// For `layout`: times (s) of the poses in the side view; default start, middle and end.
    #[arg(long, value_name = "T1,T2,...")]
    pub at: Option<String>,
    /// Image width (px).
    #[arg(long, default_value_t = 900)]
    pub width: u32,
    /// Image height (px).
    #[arg(long, default_value_t = 600)]
    pub height: u32,
}

/// Evaluate each layout along the samples.
fn runs(
    robot: &Robot,
    traj: &Trajectory,
    samples: &Samples,
    layouts: &[(String, Geometry)],
    opts: &CheckOptions,
) -> Result<Vec<Run>> {
    layouts
        .iter()
        .map(|(label, g)| {
            let (report, evals) = check::check(robot, g, traj, samples, opts)?;
            Ok(Run {
                label: label.clone(),
                geometry: *g,
                times: samples.times.clone(),
                evals,
                report,
            })
        })
        .collect()
}

/// Keep about `target` samples for drawing (every k-th, the last one kept).
fn thin(samples: &Samples, target: usize) -> Samples {
    let k = samples.len().div_ceil(target.max(2)).max(1);
    let idx: Vec<usize> = (0..samples.len())
        .filter(|i| i % k == 0 || *i == samples.len() - 1)
        .collect();
    Samples {
        times: idx.iter().map(|&i| samples.times[i]).collect(),
        states: idx.iter().map(|&i| samples.states[i]).collect(),
    }
}

fn start_mid_end(traj: &Trajectory) -> Result<Vec<(String, Pose)>> {
    let t = traj.duration();
    poses_at(traj, &[0.0, 0.5 * t, t])
}

fn poses_at(traj: &Trajectory, times: &[f64]) -> Result<Vec<(String, Pose)>> {
    times
        .iter()
        .map(|&s| Ok((format!("t = {s:.1} s"), traj.state(s)?.pose)))
        .collect()
}

/// Parse `--at T1,T2,...` (s).
fn parse_times(spec: &str) -> Result<Vec<f64>> {
    spec.split(',')
        .map(|p| {
            p.trim()
                .parse::<f64>()
                .ok()
                .filter(|v| v.is_finite())
                .ok_or_else(|| Error::input(format!("--at: '{p}' is not a time in seconds")))
        })
        .collect()
}

/// The figure of `kind` as image bytes.
#[allow(clippy::too_many_arguments)]
fn render_kind(
    kind: &str,
    robot: &Robot,
    traj: Option<&Trajectory>,
    samples: Option<&Samples>,
    layouts: &[(String, Geometry)],
    opts: &CheckOptions,
    map: (&str, Option<(f64, f64)>, usize),
    at: Option<&[f64]>,
    format: Format,
    size: (u32, u32),
) -> Result<Vec<u8>> {
    let (w, h) = size;
    let need = || -> Result<(&Trajectory, &Samples)> {
        match (traj, samples) {
            (Some(t), Some(s)) => Ok((t, s)),
            _ => Err(Error::input(format!(
                "plot {kind} needs an exercise (TRAJ, --cart or --qinde)"
            ))),
        }
    };
    match kind {
        "holes" => plot::render_sheet(
            "Hole configurations CF0-CF8 (top view)",
            &figures::hole_configurations(),
            3,
            format,
            w.max(900),
            h.max(900),
        ),
        "layout" => {
            let mut drawings = vec![figures::layout_top_view(layouts)];
            if let Some(t) = traj {
                let poses = match at {
                    Some(times) => poses_at(t, times)?,
                    None => start_mid_end(t)?,
                };
                for (label, g) in layouts {
                    drawings.push(figures::side_view(label, g, &poses));
                }
            }
            let cols = drawings.len().min(3);
            plot::render_sheet(
                "Layout",
                &drawings,
                cols,
                format,
                w.max(400 * cols as u32),
                h,
            )
        }
        "map" => {
            let (t, s) = need()?;
            let (index, orientation, grid) = map;
            let orientation = match orientation {
                Some(o) => o,
                None => {
                    let p = t.state(0.5 * t.duration())?.pose;
                    (p[2], p[3])
                }
            };
            let xs: Vec<f64> = s.states.iter().map(|st| st.pose[0]).collect();
            let zs: Vec<f64> = s.states.iter().map(|st| st.pose[1]).collect();
            let range = |v: &[f64]| {
                let lo = v.iter().cloned().fold(f64::INFINITY, f64::min);
                let hi = v.iter().cloned().fold(f64::NEG_INFINITY, f64::max);
                (lo - 0.1, hi + 0.1)
            };
            let idx = if index == "ots" {
                MapIndex::Ots
            } else {
                MapIndex::Det
            };
            let m = figures::singularity_map(
                &layouts[0].1,
                idx,
                orientation,
                range(&xs),
                range(&zs),
                grid,
                Some((t.name(), s)),
            );
            plot::render_heatmap(&m, format, w, h)
        }
        "track" => {
            let (t, s) = need()?;
            let mut panels = Vec::new();
            for (label, g) in layouts {
                let r = check::track(g, s, &TrackOptions::default())?;
                panels.extend(figures::track_panels(t.name(), label, &r));
            }
            plot::render_panels(
                &format!("{}: forward-kinematics tracking", t.name()),
                &panels,
                2,
                format,
                w,
                h.max(300 * panels.len().div_ceil(2) as u32),
            )
        }
        _ => {
            let (t, s) = need()?;
            let rs = runs(robot, t, &thin(s, 1200), layouts, opts)?;
            let name = t.name();
            match kind {
                "det" => plot::render_line_plot(&figures::det_plot(name, &rs), format, w, h),
                "ots" => plot::render_line_plot(&figures::ots_plot(name, &rs), format, w, h),
                "forces" => plot::render_panels(
                    &format!("{name}: actuator forces"),
                    &figures::force_panels(name, &rs),
                    2,
                    format,
                    w,
                    h,
                ),
                "power" => plot::render_panels(
                    &format!("{name}: actuator power"),
                    &figures::power_panels(name, &rs),
                    2,
                    format,
                    w,
                    h,
                ),
                "lengths" => plot::render_panels(
                    &format!("{name}: actuator lengths and strokes"),
                    &figures::length_panels(name, &rs, robot),
                    2,
                    format,
                    w,
                    h,
                ),
                "angles" => plot::render_panels(
                    &format!("{name}: joint angles"),
                    &figures::angle_panels(name, &rs, robot),
                    2,
                    format,
                    w,
                    h,
                ),
                other => Err(Error::input(format!("unknown plot kind '{other}'"))),
            }
        }
    }
}

fn layouts(model: &ModelArgs, compare: &Option<String>) -> Result<Vec<(String, Geometry)>> {
    let mut v = vec![{
        let (g, l) = model.geometry()?;
        (l, g)
    }];
    if let Some(c) = compare {
        let (g, l) = parse_layout(c)?;
        v.push((l, g));
    }
    Ok(v)
}

pub(super) fn plot_cmd(model: &ModelArgs, a: &PlotArgs) -> Result<i32> {
    let robot = model.robot()?;
    let format = Format::from_path(&a.out)?;
    let ls = layouts(model, &a.compare)?;
    let has_traj = a.traj.traj.is_some() || a.traj.cart.is_some() || a.traj.qinde.is_some();
    let traj = if has_traj {
        Some(a.traj.load(&ls[0].1)?)
    } else {
        None
    };
    let samples = match &traj {
        Some(t) => Some(a.sampling.sample(t)?),
        None => None,
    };
    let orientation = match &a.orientation {
        Some(s) => {
            let v = pkm_core::robot::parse_list::<2>(s, "--orientation")?;
            Some((v[0], v[1]))
        }
        None => None,
    };
    let opts = CheckOptions {
        load: a.load.load()?,
        statics: a.load.statics(),
    };
    let at = a.at.as_deref().map(parse_times).transpose()?;
    let bytes = render_kind(
        &a.kind,
        &robot,
        traj.as_ref(),
        samples.as_ref(),
        &ls,
        &opts,
        (&a.index, orientation, a.grid),
        at.as_deref(),
        format,
        (a.width, a.height),
    )?;
    std::fs::write(&a.out, bytes)
        .map_err(|e| Error::Io(format!("{}: cannot write: {e}", a.out.display())))?;
    println!("wrote {}", a.out.display());
    Ok(0)
}

/// Arguments of `pkm report`.
#[derive(Debug, Args)]
pub struct ReportArgs {
    /// Exercises (built-in names or trajectory files); default tr1..tr8.
    #[arg(value_name = "TRAJ")]
    pub exercises: Vec<String>,
    /// A second layout compared with --geometry (preset, geometry file, or the 11 numbers).
    #[arg(long, allow_hyphen_values = true, value_name = "LAYOUT")]
    pub compare: Option<String>,
    /// Directory for report.html and its SVG files.
    #[arg(long, value_name = "DIR")]
    pub out: PathBuf,
    #[command(flatten)]
    pub load: LoadArgs,
}

/// Animation frames of one layout along an exercise (at most ~400 frames).
pub fn animation(robot: &Robot, run: &Run, samples: &Samples) -> Animation {
    let base_k = pkm_core::kinematics::PoseKinematics::new(&run.geometry, &samples.states[0].pose);
    let base = base_k.base_anchors.map(|a| [a.x, a.y, a.z]);
    let step = samples.len().div_ceil(400).max(1);
    let frames = (0..samples.len())
        .step_by(step)
        .map(|k| {
            let e = &run.evals[k];
            let kin =
                pkm_core::kinematics::PoseKinematics::new(&run.geometry, &samples.states[k].pose);
            let margin = std::array::from_fn(|i| {
                let q = e.lengths[i];
                let lo = robot.strokes.min_length_m[i];
                let hi = robot.strokes.max_length(i);
                let stroke = ((q - lo).min(hi - q) / (0.5 * (hi - lo))).clamp(0.0, 1.0);
                let lim = robot.joint_limits.max_angle_deg[i];
                let angle = ((lim - e.joint_angles_deg[i]) / lim).clamp(0.0, 1.0);
                stroke.min(angle)
            });
            Frame {
                t: samples.times[k],
                p: kin.platform_points.map(|p| [p.x, p.y, p.z]),
                margin,
                near: e.near_singular(),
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

/// A report section for one exercise on the given layouts.
pub fn exercise_section(
    robot: &Robot,
    traj: &Trajectory,
    layouts: &[(String, Geometry)],
    opts: &CheckOptions,
) -> Result<Section> {
    let dense = pkm_core::trajectory::dense(traj, pkm_core::trajectory::DENSE_STEP_S)?;
    let shown = thin(&dense, 1200);
    let full = runs(robot, traj, &dense, layouts, opts)?;
    let drawn = runs(robot, traj, &shown, layouts, opts)?;
    let name = traj.name();
    let stem = pkm_report::export::file_stem(name);
    let mut verdict = Vec::new();
    for r in &full {
        verdict.push(format!("── {} ──", r.label));
        verdict.extend(r.report.to_text().lines().map(str::to_string));
    }
    let svg = |bytes: Vec<u8>| {
        String::from_utf8(bytes).map_err(|_| Error::Io("a figure is not UTF-8".into()))
    };
    let (w, h) = (900, 560);
    let mut figs = vec![
        (
            format!("{stem}_det.svg"),
            "det Φx along the exercise (zero crossings marked, near-singular stretches shaded)",
            plot::render_line_plot(&figures::det_plot(name, &drawn), Format::Svg, w, h)?,
        ),
        (
            format!("{stem}_ots.svg"),
            "minimum OTS angle; the lab's near-singular threshold is 2°",
            plot::render_line_plot(&figures::ots_plot(name, &drawn), Format::Svg, w, h)?,
        ),
        (
            format!("{stem}_forces.svg"),
            "quasi-static actuator forces",
            plot::render_panels(
                &format!("{name}: actuator forces"),
                &figures::force_panels(name, &drawn),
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
                &format!("{name}: actuator power"),
                &figures::power_panels(name, &drawn),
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
                &figures::length_panels(name, &drawn, robot),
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
                &figures::angle_panels(name, &drawn, robot),
                2,
                Format::Svg,
                w,
                h,
            )?,
        ),
    ];
    let poses = start_mid_end(traj)?;
    let mut drawings = vec![figures::layout_top_view(layouts)];
    for (label, g) in layouts {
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
            420,
        )?,
    ));
    let mut panels = Vec::new();
    for (label, g) in layouts {
        let tr = check::track(g, &shown, &TrackOptions::default())?;
        panels.extend(figures::track_panels(name, label, &tr));
    }
    figs.push((format!("{stem}_track.svg"), "forward-kinematics tracking of the exercise's actuator lengths (assembly-mode changes marked)", plot::render_panels(&format!("{name}: forward-kinematics tracking"), &panels, 2, Format::Svg, w, 280 * panels.len().div_ceil(2) as u32)?));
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
    let animations = full
        .iter()
        .map(|r| (format!("{} on {}: limbs green far from their limits, red at a limit; red background when near singular", name, r.label), animation(robot, r, &dense)))
        .collect();
    Ok(Section {
        title: format!("{name}: {}", traj.description()),
        verdict,
        figures,
        animations,
    })
}

/// The hole-configurations sheet as a figure.
pub fn holes_figure() -> Result<Figure> {
    let bytes = plot::render_sheet(
        "Hole configurations CF0-CF8 (top view)",
        &figures::hole_configurations(),
        3,
        Format::Svg,
        900,
        900,
    )?;
    Ok(Figure {
        file: "holes.svg".into(),
        caption: "the lab's hole configurations CF0-CF8".into(),
        svg: String::from_utf8(bytes).map_err(|_| Error::Io("a figure is not UTF-8".into()))?,
    })
}

pub(super) fn report_cmd(model: &ModelArgs, a: &ReportArgs) -> Result<i32> {
    let robot = model.robot()?;
    let ls = layouts(model, &a.compare)?;
    let names: Vec<String> = if a.exercises.is_empty() {
        (1..=8).map(|i| format!("tr{i}")).collect()
    } else {
        a.exercises.clone()
    };
    let opts = CheckOptions {
        load: a.load.load()?,
        statics: a.load.statics(),
    };
    let bar = super::progress::Progress::new(names.len() as u64, "report", false);
    let mut sections = Vec::new();
    for n in &names {
        let t = Trajectory::resolve(n)?;
        sections.push(exercise_section(&robot, &t, &ls, &opts)?);
        bar.inc();
    }
    bar.finish();
    let labels: Vec<&str> = ls.iter().map(|(l, _)| l.as_str()).collect();
    let report = html::Report {
        title: format!("pkm report: {}", labels.join(" vs ")),
        intro: vec![format!(
            "Robot {}; layouts {}; dense check every 10 ms.",
            robot.name,
            labels.join(", ")
        )],
        tables_markdown: Vec::new(),
        figures: vec![holes_figure()?],
        sections,
    };
    let page = html::write(&a.out, &report)?;
    println!("wrote {}", page.display());
    Ok(0)
}
