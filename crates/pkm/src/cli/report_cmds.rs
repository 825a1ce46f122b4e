//! `pkm plot` and `pkm report`: figures and the HTML report.

use super::args::{check_options, LimitsArgs, LoadArgs, SamplingArgs, TrajArgs};
use super::args::{outln, ModelArgs};
use clap::Args;
use pkm_core::check::{CheckOptions, TrackOptions};
use pkm_core::error::{Error, Result};
use pkm_core::feasibility::Profile;
use pkm_core::model::Model;
use pkm_core::robot::Geometry;
use pkm_core::trajectory::{Samples, Trajectory};
use pkm_report::figures::{self, MapIndex, PlotKind, Run, MAP_INDEXES, PLOT_KINDS};
use pkm_report::html;
use pkm_report::plot::{self, Format};
use pkm_report::sections::{check_run, exercises_report, start_mid_end};
use std::path::PathBuf;

/// A layout given as a preset, a geometry TOML file, or the 11 numbers (m, rad).
pub fn parse_layout(robot: &pkm_core::robot::Robot, spec: &str) -> Result<(Geometry, String)> {
    if let Ok(g) = robot.layout(spec) {
        return Ok((g, spec.to_ascii_lowercase()));
    }
    if spec.split(',').count() == 11 {
        return Ok((Geometry::from_values(spec)?, "custom".into()));
    }
    let p = std::path::Path::new(spec);
    if p.is_file() {
        let text = pkm_core::files::read_text(p)?;
        return Ok((
            Geometry::from_toml_str_with(&text, spec, &|n| robot.layout(n))?,
            spec.to_string(),
        ));
    }
    Err(Error::input(format!(
        "--compare '{spec}' is neither a geometry preset, 11 numbers, nor an existing geometry file"
    )))
}

/// Arguments of `pkm plot`.
#[derive(Debug, Args)]
pub struct PlotArgs {
    #[command(flatten)]
    pub layout: super::args::LayoutArgs,
    /// What to draw: det, ots, forces, power, lengths, angles, track, layout, map, holes.
    #[arg(value_parser = super::args::typed::<PlotKind>(&PLOT_KINDS))]
    pub kind: PlotKind,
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
    #[command(flatten)]
    pub limits: LimitsArgs,
    /// For `map`: the index, det (default) or ots.
    #[arg(long, value_parser = super::args::typed::<MapIndex>(&MAP_INDEXES))]
    pub index: Option<MapIndex>,
    /// For `map`: the platform orientation θ,ψ (rad); default the exercise's at mid-time.
    #[arg(long, allow_hyphen_values = true, value_name = "THETA,PSI")]
    pub orientation: Option<String>,
    /// For `map`: grid points per axis (default 80).
    #[arg(long)]
    pub grid: Option<usize>,
    /// For `layout`: times (s) of the poses in the side view; default start, middle and end.
    #[arg(long, value_name = "T1,T2,...")]
    pub at: Option<String>,
    /// Image width (px).
    #[arg(long, default_value_t = 900)]
    pub width: u32,
    /// Image height (px); default 600, and for `layout` the height its drawings need.
    #[arg(long)]
    pub height: Option<u32>,
}

/// Check each layout along the samples (thinned for drawing).
fn runs(
    traj: &Trajectory,
    samples: &Samples,
    layouts: &[Model],
    opts: &CheckOptions,
) -> Result<Vec<Run>> {
    layouts
        .iter()
        .map(|m| Ok(check_run(m, traj, samples, opts)?.thinned(1200)))
        .collect()
}

fn poses_at(traj: &Trajectory, times: &[f64]) -> Result<Vec<(String, pkm_core::kinematics::Pose)>> {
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
    kind: PlotKind,
    traj: Option<&Trajectory>,
    samples: Option<&Samples>,
    layouts: &[Model],
    opts: &CheckOptions,
    map: (MapIndex, Option<(f64, f64)>, usize),
    at: Option<&[f64]>,
    format: Format,
    size: (u32, Option<u32>),
) -> Result<Vec<u8>> {
    let (w, size_given) = (size.0, size.1.is_some());
    let h = size.1.unwrap_or(600);
    let need = || -> Result<(&Trajectory, &Samples)> {
        match (traj, samples) {
            (Some(t), Some(s)) => Ok((t, s)),
            _ => Err(Error::input(format!(
                "plot {kind} needs an exercise (TRAJ, --cart, --qinde or --lab-dir)"
            ))),
        }
    };
    match kind {
        PlotKind::Holes => plot::render_sheet(
            &figures::hole_sheet_title(layouts[0].robot()),
            &figures::hole_configurations_of(layouts[0].robot()),
            3,
            format,
            w.max(900),
            h.max(900),
        ),
        PlotKind::Layout => {
            let geometries: Vec<(String, Geometry)> = layouts
                .iter()
                .map(|m| (m.label().to_string(), *m.geometry()))
                .collect();
            let mut drawings = vec![figures::layout_top_view(&geometries)];
            if let Some(t) = traj {
                let poses = match at {
                    Some(times) => poses_at(t, times)?,
                    None => start_mid_end(t)?,
                };
                for (label, g) in &geometries {
                    drawings.push(figures::side_view(label, g, &poses));
                }
            }
            let cols = drawings.len().min(3);
            let width = w.max(400 * cols as u32);
            plot::render_sheet(
                "Layout",
                &drawings,
                cols,
                format,
                width,
                if size_given {
                    h
                } else {
                    plot::sheet_height(&drawings, cols, width)
                },
            )
        }
        PlotKind::Map => {
            if layouts.len() > 1 {
                return Err(Error::input(
                    "--compare: `plot map` draws one layout's map; run it once per layout",
                ));
            }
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
            let idx = index;
            let m = figures::singularity_map(
                &layouts[0],
                idx,
                orientation,
                range(&xs),
                range(&zs),
                grid,
                Some((t.name(), s)),
            );
            plot::render_heatmap(&m, format, w, h)
        }
        PlotKind::Track => {
            let (t, s) = need()?;
            let mut panels = Vec::new();
            for m in layouts {
                let r = pkm_core::check::track(m, s, &TrackOptions::default())?;
                panels.extend(figures::track_panels(m.label(), &r));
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
            let rs = runs(t, s, layouts, opts)?;
            let name = t.name();
            match kind {
                PlotKind::Det => {
                    plot::render_line_plot(&figures::det_plot(name, &rs), format, w, h)
                }
                PlotKind::Ots => {
                    plot::render_line_plot(&figures::ots_plot(name, &rs), format, w, h)
                }
                PlotKind::Forces => plot::render_panels(
                    &figures::panels_title(
                        name,
                        "actuator forces",
                        &pkm_report::sections::describe_load(opts, traj.and_then(|t| t.force())),
                    ),
                    &figures::force_panels(
                        &rs,
                        layouts
                            .first()
                            .and_then(|m| m.robot().actuators.as_ref())
                            .map(|a| (a.capacity_n, opts.limits.capacity_n.is_some())),
                    ),
                    2,
                    format,
                    w,
                    h,
                ),
                PlotKind::Power => plot::render_panels(
                    &figures::panels_title(
                        name,
                        "actuator power",
                        &pkm_report::sections::describe_load(opts, traj.and_then(|t| t.force())),
                    ),
                    &figures::power_panels(&rs),
                    2,
                    format,
                    w,
                    h,
                ),
                PlotKind::Lengths => plot::render_panels(
                    &format!("{name}: actuator lengths and strokes"),
                    &figures::length_panels(&rs, &opts.limits),
                    2,
                    format,
                    w,
                    h,
                ),
                PlotKind::Angles => plot::render_panels(
                    &format!("{name}: joint angles"),
                    &figures::angle_panels(&rs, &opts.limits),
                    2,
                    format,
                    w,
                    h,
                ),
                // Drawn above, without the runs.
                PlotKind::Holes | PlotKind::Layout | PlotKind::Map | PlotKind::Track => {
                    Err(Error::input(format!("plot {kind}: drawn without runs")))
                }
            }
        }
    }
}

fn layouts(model: &ModelArgs, compare: &Option<String>) -> Result<Vec<Model>> {
    let first = model.model()?;
    let mut v = vec![first.clone()];
    if let Some(c) = compare {
        let (g, l) = parse_layout(first.robot(), c)?;
        v.push(first.with_geometry(g)?.with_label(l));
    }
    Ok(v)
}

/// Refuse the options a plot kind does not draw from (they would be silently ignored).
fn refuse_unread(model: &ModelArgs, a: &PlotArgs) -> Result<()> {
    let only = [
        ("--index", a.index.is_some(), PlotKind::Map),
        ("--orientation", a.orientation.is_some(), PlotKind::Map),
        ("--grid", a.grid.is_some(), PlotKind::Map),
        ("--at", a.at.is_some(), PlotKind::Layout),
    ];
    if let Some((flag, _, kind)) = only.iter().find(|(_, given, k)| *given && *k != a.kind) {
        return Err(Error::input(format!(
            "{flag} is used by `pkm plot {kind}` only, not by `pkm plot {}`",
            a.kind
        )));
    }
    // A figure draws the nominal build: the builds within a tolerance are `pkm check`'s.
    if a.limits.tolerance.is_some() {
        return Err(Error::input(
            "--tolerance is not used by `pkm plot`: a figure draws the nominal build (check the \
             builds with `pkm check --tolerance`)",
        ));
    }
    // A figure draws the exercise's values, not the margins a check holds them to.
    let l = &a.limits;
    let margins = [
        ("--stroke-margin-mm", l.stroke_margin_mm.is_some()),
        ("--angle-margin-deg", l.angle_margin_deg.is_some()),
        ("--min-ots-deg", l.min_ots_deg.is_some()),
        ("--min-abs-det", l.min_abs_det.is_some()),
        ("--max-force-n", l.max_force_n.is_some()),
    ];
    if let Some((flag, _)) = margins.iter().find(|(_, given)| *given) {
        return Err(Error::input(format!(
            "{flag} is not used by `pkm plot`: a figure draws the exercise's values, not the \
             margins a check holds them to (`pkm check {flag} …`)"
        )));
    }
    // The limits a kind draws: the capacity on the forces, the joint limits on the angles.
    let drawn = [
        ("--capacity", l.capacity, &[PlotKind::Forces][..]),
        (
            "--profile",
            l.profile.is_some(),
            &[PlotKind::Forces, PlotKind::Angles][..],
        ),
        (
            "--joint-limits",
            model.joint_limits.is_some(),
            &[PlotKind::Angles][..],
        ),
    ];
    if let Some((flag, _, kinds)) = drawn
        .iter()
        .find(|(_, given, kinds)| *given && !kinds.contains(&a.kind))
    {
        let names: Vec<String> = kinds.iter().map(|k| format!("`pkm plot {k}`")).collect();
        return Err(Error::input(format!(
            "{flag} is used by {} only, not by `pkm plot {}`",
            names.join(" and "),
            a.kind
        )));
    }
    // The layout sheet draws the robot at --at's instants, the holes sheet no exercise.
    let sampled = [
        ("--dt", a.sampling.grid.dt.is_some()),
        ("--samples", a.sampling.grid.samples.is_some()),
        ("--from", a.sampling.from.is_some()),
        ("--to", a.sampling.to.is_some()),
    ];
    if matches!(a.kind, PlotKind::Layout | PlotKind::Holes) {
        if let Some((flag, _)) = sampled.iter().find(|(_, given)| *given) {
            return Err(Error::input(format!(
                "{flag} is not used by `pkm plot {}`: it samples no exercise",
                a.kind
            )));
        }
    }
    if a.at.is_some() && !a.traj.given() {
        return Err(Error::input(
            "--at gives instants of an exercise: give the exercise (TRAJ, --cart, --lab-dir)",
        ));
    }
    // Only the forces (and the power they make) follow the load.
    if !matches!(a.kind, PlotKind::Forces | PlotKind::Power) {
        if let Some(flag) = a.load.first_given() {
            return Err(Error::input(format!(
                "{flag} is used by `pkm plot forces` and `pkm plot power` only, not by `pkm plot \
                 {}`",
                a.kind
            )));
        }
    }
    if a.kind == PlotKind::Holes {
        // The sheet draws the robot's bored holes and its configurations, nothing else.
        super::args::refuse_layout_options(model, "plot holes")?;
        if a.traj.given() || a.compare.is_some() || model.joint_limits.is_some() {
            return Err(Error::input(
                "`pkm plot holes` draws the robot's bored holes and hole configurations: an \
                 exercise, --compare and --joint-limits are not used",
            ));
        }
    }
    Ok(())
}

pub(super) fn plot_cmd(model: &ModelArgs, a: &PlotArgs) -> Result<i32> {
    refuse_unread(model, a)?;
    let grid = a.grid.unwrap_or(80);
    if !(2..=400).contains(&grid) {
        return Err(Error::input(format!(
            "--grid: between 2 and 400 points per axis, got {grid}"
        )));
    }
    let format = Format::from_path(&a.out)?;
    let ls = layouts(model, &a.compare)?;
    let has_traj = a.traj.given();
    if !has_traj && a.traj.force_file.is_some() {
        return Err(Error::input(
            "--force-file goes with an exercise (TRAJ, --cart, --lab-dir)",
        ));
    }
    let traj = if has_traj {
        Some(a.traj.load(&ls[0])?)
    } else {
        None
    };
    a.load.refuse_beside_force(traj.iter())?;
    let samples = match &traj {
        Some(t) => Some(a.sampling.sample(t)?),
        None => None,
    };
    let orientation = match &a.orientation {
        Some(s) => {
            let v = pkm_core::robot::parse_list::<2>(s, "--orientation")?;
            if let Some(x) = v.iter().find(|x| x.abs() > std::f64::consts::TAU) {
                return Err(Error::input(format!(
                    "--orientation: {} rad is outside ±2π: θ,ψ are in radians (degrees typed as \
                     radians?)",
                    pkm_core::text::number(*x)
                )));
            }
            Some((v[0], v[1]))
        }
        None => None,
    };
    let opts = check_options(model, &ls[0], &a.load, &a.limits, Profile::Paper)?;
    let at = a.at.as_deref().map(parse_times).transpose()?;
    let bytes = render_kind(
        a.kind,
        traj.as_ref(),
        samples.as_ref(),
        &ls,
        &opts,
        (a.index.unwrap_or(MapIndex::Det), orientation, grid),
        at.as_deref(),
        format,
        (a.width, a.height),
    )?;
    pkm_report::fs::write_atomic(&a.out, &bytes)?;
    outln!("wrote {}", a.out.display());
    Ok(0)
}

/// Arguments of `pkm report`.
#[derive(Debug, Args)]
pub struct ReportArgs {
    #[command(flatten)]
    pub layout: super::args::LayoutArgs,
    /// Exercises (built-in names, trajectory files or lab exercise folders with the patient's
    /// force); default tr1..tr8.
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
    #[command(flatten)]
    pub limits: LimitsArgs,
}

pub(super) fn report_cmd(model: &ModelArgs, a: &ReportArgs) -> Result<i32> {
    let names: Vec<String> = if a.exercises.is_empty() {
        (1..=8).map(|i| format!("tr{i}")).collect()
    } else {
        a.exercises.clone()
    };
    let compare = match &a.compare {
        Some(c) => Some(parse_layout(&model.robot()?, c)?),
        None => None,
    };
    let request = pkm_core::request::ReportRequest {
        model: model.spec()?,
        compare: compare.as_ref().map(|(g, _)| *g),
        compare_label: compare.map(|(_, l)| l),
        exercises: names
            .iter()
            .map(pkm_core::request::ExerciseSpec::named)
            .collect(),
        load: a.load.spec()?,
        limits: a.limits.spec()?,
    };
    if super::args::print_checked(&request, || request.validate())? {
        return Ok(0);
    }
    let (first, exercises, opts) = request.prepare()?;
    let ls = request.layouts(&first)?;
    let bar = super::progress::Progress::new(names.len() as u64, "report", false);
    let report = exercises_report(&ls, &exercises, &opts, &|| bar.inc())?;
    bar.finish();
    let page = html::write(&a.out, &report)?;
    outln!("wrote {}", page.display());
    Ok(0)
}
