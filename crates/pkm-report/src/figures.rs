//! The figures people judge a layout by, built from check and tracking data: det Φx and OTS
//! angle (the paper's Figures 9, 11, 13), forces and power (10, 12, 14), lengths against strokes,
//! joint angles against their limit, FK tracking (Figure 8), the layout itself, the hole
//! configurations, and a singularity map over the sagittal plane.

use super::plot::{
    Band, Drawing, Format, HLine, HeatMap, Level, LinePlot, Series, Shape, Span, VMark,
};
use pkm_core::check::{CheckReport, TrackReport};
use pkm_core::evaluation::PoseEvaluation;
use pkm_core::feasibility::Limits;
use pkm_core::kinematics::{Pose, PoseKinematics};
use pkm_core::linalg::det4;
use pkm_core::model::Model;
use pkm_core::robot::Geometry;
use pkm_core::singularity::{ots_index, LabCriterion};
use pkm_core::trajectory::Samples;

/// The kinds `pkm plot` draws.
pub const PLOT_KINDS: [&str; 10] = [
    "det", "ots", "forces", "power", "lengths", "angles", "track", "layout", "map", "holes",
];

/// What `pkm plot` draws (named as in [`PLOT_KINDS`]).
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum PlotKind {
    /// det Φx along the exercise.
    Det,
    /// The OTS angle along the exercise.
    Ots,
    /// The actuator forces.
    Forces,
    /// The actuators' power.
    Power,
    /// The actuator lengths against their strokes.
    Lengths,
    /// The joint angles against their limits.
    Angles,
    /// The platform tracked by forward kinematics against the reference.
    Track,
    /// The layout's top view (and side views at poses of the exercise).
    Layout,
    /// A singularity map over (xm, zm) at one orientation.
    Map,
    /// The robot's bored holes and hole configurations.
    Holes,
}

impl PlotKind {
    const ALL: [PlotKind; 10] = [
        PlotKind::Det,
        PlotKind::Ots,
        PlotKind::Forces,
        PlotKind::Power,
        PlotKind::Lengths,
        PlotKind::Angles,
        PlotKind::Track,
        PlotKind::Layout,
        PlotKind::Map,
        PlotKind::Holes,
    ];

    /// Its name (`det`, `ots` …).
    pub fn name(self) -> &'static str {
        PLOT_KINDS[self as usize]
    }
}

impl std::fmt::Display for PlotKind {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        f.write_str(self.name())
    }
}

impl std::str::FromStr for PlotKind {
    type Err = pkm_core::Error;
    fn from_str(s: &str) -> pkm_core::Result<PlotKind> {
        PlotKind::ALL
            .into_iter()
            .find(|k| k.name() == s)
            .ok_or_else(|| {
                pkm_core::Error::input(format!(
                    "unknown plot kind '{s}' (one of {})",
                    PLOT_KINDS.join(", ")
                ))
            })
    }
}

/// One layout's dense check of one exercise: the evaluations at the samples and the verdict.
#[derive(Debug, Clone)]
pub struct Run {
    /// Legend label (e.g. `cf0` or `optimized`).
    pub label: String,
    /// The layout.
    pub geometry: Geometry,
    /// Sample times (s).
    pub times: Vec<f64>,
    /// Evaluations at the samples.
    pub evals: Vec<PoseEvaluation>,
    /// The check's report.
    pub report: CheckReport,
}

impl Run {
    /// Every k-th sample, about `target` of them (the last one kept), for drawing; the verdict
    /// stays that of the full run.
    pub fn thinned(&self, target: usize) -> Run {
        let n = self.times.len();
        let k = n.div_ceil(target.max(2)).max(1);
        let keep = |i: &usize| i.is_multiple_of(k) || *i + 1 == n;
        Run {
            label: self.label.clone(),
            geometry: self.geometry,
            times: (0..n).filter(keep).map(|i| self.times[i]).collect(),
            evals: (0..n).filter(keep).map(|i| self.evals[i]).collect(),
            report: self.report.clone(),
        }
    }
}

/// An empty line plot with its title and axis labels.
pub(crate) fn line_plot(title: String, x_label: &str, y_label: &str) -> LinePlot {
    LinePlot {
        title,
        x_label: x_label.to_string(),
        y_label: y_label.to_string(),
        series: Vec::new(),
        bands: Vec::new(),
        hlines: Vec::new(),
        vmarks: Vec::new(),
        spans: Vec::new(),
        y_clip: None,
        min_span: 0.0,
    }
}

fn series(label: String, x: &[f64], y: Vec<f64>, color: usize, dashed: bool) -> Series {
    Series {
        label,
        x: x.to_vec(),
        y,
        color,
        dashed,
    }
}

fn crossings_and_spans(plot: &mut LinePlot, run: &Run) {
    for c in &run.report.crossings {
        plot.vmarks.push(VMark {
            x: c.t,
            label: format!("{}: det = 0 at {:.2} s", run.label, c.t),
        });
    }
    let criterion = &run.report.limits.lab_criterion;
    for s in &run.report.near_singular {
        let (ots, det) = criterion.flags(s.min_ots_deg, s.min_abs_det);
        let why = ascii_labels(criterion, ots, det);
        plot.spans.push(Span {
            x0: s.t_start,
            x1: s.t_end,
            label: format!("{}: near singular ({why})", run.label),
        });
    }
}

/// det Φx against time, every run on one plot.
pub fn det_plot(exercise: &str, runs: &[Run]) -> LinePlot {
    let mut p = line_plot(
        format!("{exercise}: det Phi_x vs time"),
        "time (s)",
        "det Phi_x (m^2)",
    );
    for (i, r) in runs.iter().enumerate() {
        p.series.push(series(
            r.label.clone(),
            &r.times,
            r.evals.iter().map(|e| e.det).collect(),
            i,
            i > 0,
        ));
        crossings_and_spans(&mut p, r);
    }
    let c = criterion_of(runs);
    for y in [c.min_abs_det, -c.min_abs_det] {
        p.hlines.push(HLine {
            y,
            label: format!("det = {y:+} (lab near-singular)"),
        });
    }
    p
}

/// Minimum OTS angle against time.
pub fn ots_plot(exercise: &str, runs: &[Run]) -> LinePlot {
    let mut p = line_plot(
        format!("{exercise}: min OTS angle vs time"),
        "time (s)",
        "min OTS angle (deg)",
    );
    for (i, r) in runs.iter().enumerate() {
        p.series.push(series(
            r.label.clone(),
            &r.times,
            r.evals.iter().map(|e| e.ots.min_deg).collect(),
            i,
            i > 0,
        ));
        crossings_and_spans(&mut p, r);
    }
    let c = criterion_of(runs);
    if let Some(y) = c.ots_threshold_deg() {
        p.hlines.push(HLine {
            y,
            label: format!("{y} deg (lab near-singular)"),
        });
    }
    p
}

/// The tests of a near-singular criterion that fire, in the plots' plain text.
fn ascii_labels(c: &LabCriterion, ots: bool, det: bool) -> String {
    let mut why = Vec::new();
    if let Some(t) = c.ots_threshold_deg().filter(|_| ots) {
        why.push(format!("OTS < {t} deg"));
    }
    if det {
        why.push(format!("|det| < {}", c.min_abs_det));
    }
    why.join(" and ")
}

/// The robot's near-singular criterion the runs were checked against.
fn criterion_of(runs: &[Run]) -> LabCriterion {
    runs.first()
        .map_or_else(LabCriterion::default, |r| r.report.limits.lab_criterion)
}

/// Four panels, one per limb, each with every run's `value` against time (NaN where undefined).
fn limb_panels(
    what: &str,
    y_label: &str,
    runs: &[Run],
    value: &dyn Fn(&PoseEvaluation, usize) -> Option<f64>,
) -> Vec<LinePlot> {
    (0..4)
        .map(|limb| {
            // Panels sit two abreast: the exercise is in the figure's title.
            let mut p = line_plot(format!("{what}, limb {}", limb + 1), "time (s)", y_label);
            for (i, r) in runs.iter().enumerate() {
                let y = r
                    .evals
                    .iter()
                    .map(|e| value(e, limb).unwrap_or(f64::NAN))
                    .collect();
                p.series
                    .push(series(r.label.clone(), &r.times, y, i, i > 0));
            }
            p
        })
        .collect()
}

/// A per-limb quantity, clipped so one singular spike does not flatten the rest: the view ends at
/// 3× the 90th percentile of |value| of the best-behaved run (at least `floor`); crossings marked.
fn clipped_limb_panels(
    what: &str,
    unit: &str,
    runs: &[Run],
    value: &dyn Fn(&PoseEvaluation, usize) -> Option<f64>,
    floor: f64,
) -> Vec<LinePlot> {
    // The 90th percentile of |value| of the best-behaved run: a singular spike (a few samples)
    // does not set the scale even when every run has one.
    let peak = runs
        .iter()
        .map(|r| {
            let mut v: Vec<f64> = r
                .evals
                .iter()
                .flat_map(|e| (0..4).filter_map(|i| value(e, i)))
                .map(f64::abs)
                .filter(|v| v.is_finite())
                .collect();
            v.sort_by(f64::total_cmp);
            v.get(v.len() * 9 / 10).copied().unwrap_or(0.0)
        })
        .fold(f64::INFINITY, f64::min);
    let clip = (3.0 * peak).max(floor);
    let mut panels = limb_panels(what, &format!("{what} ({unit})"), runs, value);
    for p in &mut panels {
        for r in runs {
            for c in &r.report.crossings {
                p.vmarks.push(VMark {
                    x: c.t,
                    label: format!("{}: det = 0", r.label),
                });
            }
        }
        p.y_clip = clip.is_finite().then_some((-clip, clip));
    }
    panels
}

/// Actuator forces, one panel per limb (the figure's title states the exercise and the load),
/// with each actuator's capacity ± dashed when the robot states one: `capacity` and whether it
/// is a limit under the profile checked (the lab's) or shown only (the paper's). A capacity
/// beyond the panel's scale (limb 4's 1233 N on the lab's robots) is named in its title.
pub fn force_panels(runs: &[Run], capacity: Option<([f64; 4], bool)>) -> Vec<LinePlot> {
    let mut panels = clipped_limb_panels("force", "N", runs, &|e, i| e.forces.map(|f| f[i]), 50.0);
    if let Some((cap, limit)) = capacity {
        for (i, p) in panels.iter_mut().enumerate() {
            let label = if limit {
                format!("capacity {:.0} N", cap[i])
            } else {
                format!("capacity {:.0} N (not a limit under this profile)", cap[i])
            };
            let within = p
                .y_clip
                .is_none_or(|(lo, hi)| -cap[i] >= lo && cap[i] <= hi);
            if within {
                for y in [cap[i], -cap[i]] {
                    p.hlines.push(HLine {
                        y,
                        label: label.clone(),
                    });
                }
            } else {
                p.title.push_str(&format!(" ({label}, off the scale)"));
            }
        }
    }
    panels
}

/// Actuator power, one panel per limb (the figure's title states the exercise and the load).
pub fn power_panels(runs: &[Run]) -> Vec<LinePlot> {
    clipped_limb_panels("power", "W", runs, &|e, i| e.powers.map(|p| p[i]), 1.0)
}

/// The title of a figure of per-limb panels: the exercise, the quantity and, when given, the
/// load.
pub fn panels_title(exercise: &str, what: &str, load: &str) -> String {
    if load.is_empty() {
        format!("{exercise}: {what}")
    } else {
        format!("{exercise}: {what} ({load})")
    }
}

/// Actuator lengths inside the stroke band, one panel per limb.
pub fn length_panels(runs: &[Run], limits: &Limits) -> Vec<LinePlot> {
    let mut panels = limb_panels("length", "length (m)", runs, &|e, i| Some(e.lengths[i]));
    for (limb, p) in panels.iter_mut().enumerate() {
        p.bands.push(Band {
            lo: limits.min_length_m[limb],
            hi: limits.max_length_m[limb],
            label: "stroke".into(),
        });
    }
    panels
}

/// Joint angles against their limit, one panel per limb.
pub fn angle_panels(runs: &[Run], limits: &Limits) -> Vec<LinePlot> {
    let mut panels = limb_panels(
        "joint angle",
        "angle to platform normal (deg)",
        runs,
        &|e, i| Some(e.joint_angles_deg[i]),
    );
    for (limb, p) in panels.iter_mut().enumerate() {
        let limit = limits.max_joint_angle_deg[limb];
        p.hlines.push(HLine {
            y: limit,
            label: format!("limit {limit:.0} deg"),
        });
    }
    panels
}

/// FK-tracked pose against the reference, one panel per coordinate.
pub fn track_panels(label: &str, t: &TrackReport) -> Vec<LinePlot> {
    let names = ["xm (m)", "zm (m)", "theta (deg)", "psi (deg)"];
    (0..4)
        .map(|c| {
            let scale = if c >= 2 {
                180.0 / std::f64::consts::PI
            } else {
                1.0
            };
            let mut p = line_plot(
                format!("{label}: FK tracking, {}", names[c]),
                "time (s)",
                names[c],
            );
            // A steady coordinate tracked to 1e-13 is steady: at least 1 mm or 1° of view.
            p.min_span = if c >= 2 { 1.0 } else { 1e-3 };
            p.series.push(series(
                "reference".into(),
                &t.times,
                t.reference.iter().map(|r| r[c] * scale).collect(),
                0,
                false,
            ));
            let n = t.tracked.len();
            p.series.push(series(
                "forward kinematics".into(),
                &t.times[..n],
                t.tracked.iter().map(|r| r[c] * scale).collect(),
                1,
                true,
            ));
            if let Some(d) = &t.departure {
                p.vmarks.push(VMark {
                    x: d.t,
                    label: format!("assembly-mode change at {:.2} s", d.t),
                });
            }
            if let Some(l) = t.lost_at {
                p.vmarks.push(VMark {
                    x: l,
                    label: format!("FK lost at {l:.2} s"),
                });
            }
            p
        })
        .collect()
}

fn circle_points(r: f64) -> Vec<(f64, f64)> {
    (0..=72)
        .map(|k| {
            let a = k as f64 * std::f64::consts::TAU / 72.0;
            (r * a.cos(), r * a.sin())
        })
        .collect()
}

/// Top view (X right, Y up) of both platforms' anchors for each layout: base anchors A_i joined
/// as the base triangle, platform anchors P_i (platform frame, level pose) as the platform's.
pub fn layout_top_view(layouts: &[(String, Geometry)]) -> Drawing {
    // One layout needs no name in its legend (the title has it), and then a sheet of such
    // drawings shares one legend beside the grid instead of one inside every cell.
    let named = |label: &str, what: &str| {
        if layouts.len() == 1 {
            what.to_string()
        } else {
            format!("{label}: {what}")
        }
    };
    let mut shapes = Vec::new();
    for (i, (label, g)) in layouts.iter().enumerate() {
        let a = g.base_anchors();
        let p = g.platform_anchors();
        let dashed = i > 0;
        shapes.push(Shape::Polyline {
            points: vec![
                (a[0].x, a[0].y),
                (a[1].x, a[1].y),
                (a[2].x, a[2].y),
                (a[0].x, a[0].y),
            ],
            color: i,
            width: 2,
            dashed,
            label: Some(named(label, "base anchors A1-A3")),
        });
        shapes.push(Shape::Polyline {
            points: vec![
                (p[0].x, p[0].y),
                (p[1].x, p[1].y),
                (p[2].x, p[2].y),
                (p[0].x, p[0].y),
            ],
            color: i,
            width: 1,
            dashed: true,
            label: Some(named(label, "platform anchors P1-P3")),
        });
        for (k, v) in a.iter().enumerate() {
            shapes.push(Shape::Circle {
                center: (v.x, v.y),
                radius_px: 5,
                color: i,
                filled: true,
                label: None,
            });
            shapes.push(Shape::Text {
                at: (v.x + 0.01, v.y + 0.01),
                text: format!("A{}", k + 1),
            });
        }
        for (k, v) in p.iter().take(3).enumerate() {
            shapes.push(Shape::Circle {
                center: (v.x, v.y),
                radius_px: 4,
                color: i,
                filled: false,
                label: None,
            });
            shapes.push(Shape::Text {
                at: (v.x + 0.01, v.y - 0.02),
                text: format!("P{}", k + 1),
            });
        }
    }
    shapes.push(Shape::Polyline {
        points: circle_points(0.5),
        color: 7,
        width: 1,
        dashed: true,
        label: None,
    });
    Drawing {
        title: "Layout, top view: base and platform anchors".into(),
        x_label: "X (m)".into(),
        y_label: "Y (m)".into(),
        shapes,
    }
}

/// Side view (X right, Z up) of the robot at the given poses: limbs and platform.
pub fn side_view(label: &str, g: &Geometry, poses: &[(String, Pose)]) -> Drawing {
    let mut shapes = Vec::new();
    for (i, (name, x)) in poses.iter().enumerate() {
        let k = PoseKinematics::new(g, x);
        for limb in 0..4 {
            let a = k.base_anchors[limb];
            let p = k.platform_points[limb];
            shapes.push(Shape::Polyline {
                points: vec![(a.x, a.z), (p.x, p.z)],
                color: i,
                width: if limb == 3 { 3 } else { 2 },
                dashed: false,
                label: (limb == 0).then(|| name.to_string()),
            });
        }
        let pts = &k.platform_points;
        shapes.push(Shape::Polyline {
            points: vec![
                (pts[0].x, pts[0].z),
                (pts[1].x, pts[1].z),
                (pts[2].x, pts[2].z),
                (pts[0].x, pts[0].z),
            ],
            color: i,
            width: 1,
            dashed: true,
            label: None,
        });
    }
    shapes.push(Shape::Polyline {
        points: vec![(-0.55, 0.0), (0.55, 0.0)],
        color: 7,
        width: 2,
        dashed: false,
        label: Some("base plane".into()),
    });
    Drawing {
        title: format!("Side view on {label}"),
        x_label: "X (m)".into(),
        y_label: "Z (m)".into(),
        shapes,
    }
}

/// The lab's hole configurations CF0-CF8 of the 3UPS-RPU, one top view each.
pub fn hole_configurations() -> Vec<Drawing> {
    hole_configurations_of(&pkm_core::robot::Robot::upv_3ups_rpu())
}

/// A robot's hole configurations, one top view each.
pub fn hole_configurations_of(robot: &pkm_core::robot::Robot) -> Vec<Drawing> {
    pkm_core::robot::PresetList::of(robot)
        .0
        .into_iter()
        .map(|(name, g)| {
            let mut d = layout_top_view(&[(name.clone(), g)]);
            d.title = name.to_uppercase();
            d
        })
        .collect()
}

/// The title of a robot's hole-configuration sheet: `Hole configurations CF0-CF8 (top view)`.
pub fn hole_sheet_title(robot: &pkm_core::robot::Robot) -> String {
    let names = robot.layouts.names();
    match (names.first(), names.last()) {
        (Some(a), Some(b)) if a != b => format!(
            "Hole configurations {}-{} of {} (top view)",
            a.to_uppercase(),
            b.to_uppercase(),
            robot.name
        ),
        _ => format!("Hole configurations of {} (top view)", robot.name),
    }
}

/// The names of [`MapIndex`]'s values.
pub const MAP_INDEXES: [&str; 2] = ["det", "ots"];

impl std::str::FromStr for MapIndex {
    type Err = pkm_core::Error;
    fn from_str(s: &str) -> pkm_core::Result<MapIndex> {
        match s {
            "det" => Ok(MapIndex::Det),
            "ots" => Ok(MapIndex::Ots),
            _ => Err(pkm_core::Error::input(format!(
                "unknown map index '{s}' (det or ots)"
            ))),
        }
    }
}

/// Which index a singularity map shows.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum MapIndex {
    /// det Φx (signed; its zero level is the singularity).
    Det,
    /// Minimum OTS angle (deg).
    Ots,
}

/// det Φx or the OTS angle over an (xm, zm) grid at a fixed orientation, with the exercise's path.
pub fn singularity_map(
    model: &Model,
    index: MapIndex,
    orientation: (f64, f64),
    x_range: (f64, f64),
    z_range: (f64, f64),
    n: usize,
    path: Option<(&str, &Samples)>,
) -> HeatMap {
    let criterion = model.robot().near_singular_for(model.geometry());
    let n = n.clamp(2, 400);
    let xs: Vec<f64> = (0..n)
        .map(|i| x_range.0 + (x_range.1 - x_range.0) * i as f64 / (n - 1) as f64)
        .collect();
    let zs: Vec<f64> = (0..n)
        .map(|i| z_range.0 + (z_range.1 - z_range.0) * i as f64 / (n - 1) as f64)
        .collect();
    let values = zs
        .iter()
        .map(|z| {
            xs.iter()
                .map(|x| {
                    match model.checked_kinematics(&Pose::new(*x, *z, orientation.0, orientation.1))
                    {
                        Ok(k) => match index {
                            MapIndex::Det => det4(&k.jacobian),
                            MapIndex::Ots => ots_index(&k.jacobian).min_deg,
                        },
                        Err(_) => f64::NAN,
                    }
                })
                .collect()
        })
        .collect();
    let overlay = path
        .map(|(name, s)| {
            vec![Series {
                label: name.to_string(),
                x: s.states.iter().map(|st| st.pose[0]).collect(),
                y: s.states.iter().map(|st| st.pose[1]).collect(),
                color: 0,
                dashed: false,
            }]
        })
        .unwrap_or_default();
    let (what, diverging) = match index {
        MapIndex::Det => ("det Phi_x (m^2)", true),
        MapIndex::Ots => ("min OTS angle (deg)", false),
    };
    HeatMap {
        title: format!(
            "Singularity map: {what} at theta = {:.1} deg, psi = {:.1} deg",
            orientation.0.to_degrees(),
            orientation.1.to_degrees()
        ),
        x_label: "xm (m)".into(),
        y_label: "zm (m)".into(),
        x: xs,
        y: zs,
        values,
        value_label: what.into(),
        diverging,
        overlay,
        contour_zero: index == MapIndex::Det,
        // The robot's lab near-singular thresholds.
        levels: match index {
            MapIndex::Det => [-criterion.min_abs_det, criterion.min_abs_det]
                .map(|v| Level {
                    value: v,
                    label: format!(
                        "|det Phi_x| = {} (lab near-singular)",
                        criterion.min_abs_det
                    ),
                })
                .to_vec(),
            MapIndex::Ots => criterion
                .ots_threshold_deg()
                .map(|value| Level {
                    value,
                    label: format!("OTS = {value} deg (lab near-singular)"),
                })
                .into_iter()
                .collect(),
        },
    }
}

/// The default format for figures in reports.
pub const REPORT_FORMAT: Format = Format::Svg;

/// The holes of a catalogue on the base and on the mobile platform (top views): every bored hole
/// as a ring, the holes `layout` uses as filled discs labelled with their anchor, new holes (not
/// bored yet) in a second colour and larger.
pub fn catalogue_holes(
    catalogue: &pkm_core::holes::Catalogue,
    layout: &pkm_core::holes::HoleLayout,
) -> Vec<Drawing> {
    use pkm_core::holes::{Platform, SLOTS};
    [Platform::Base, Platform::Mobile]
        .iter()
        .map(|side| {
            let mut shapes = Vec::new();
            let mut bored_labelled = false;
            for (s, slot) in SLOTS.iter().enumerate() {
                if slot.platform() != *side {
                    continue;
                }
                for h in &catalogue.holes[s] {
                    let [x, y] = h.position(*slot);
                    shapes.push(Shape::Circle {
                        center: (x, y),
                        radius_px: 4,
                        color: 7,
                        filled: false,
                        label: (!bored_labelled).then(|| "bored hole".to_string()),
                    });
                    bored_labelled = true;
                }
            }
            let (mut used_labelled, mut new_labelled) = (false, false);
            for used in layout.holes.values().filter(|u| u.platform == *side) {
                let (x, y) = (used.x_mm * 1e-3, used.y_mm * 1e-3);
                let label = if used.new {
                    (!new_labelled).then(|| "new hole to bore".to_string())
                } else {
                    (!used_labelled).then(|| "hole used".to_string())
                };
                if used.new {
                    new_labelled = true;
                } else {
                    used_labelled = true;
                }
                shapes.push(Shape::Circle {
                    center: (x, y),
                    radius_px: if used.new { 8 } else { 6 },
                    color: if used.new { 1 } else { 0 },
                    filled: true,
                    label,
                });
                let name = match side {
                    Platform::Base => format!("A{}", used.limb),
                    Platform::Mobile => format!("P{}", used.limb),
                };
                shapes.push(Shape::Text {
                    at: (x + 0.012, y + 0.012),
                    text: if used.new {
                        format!("{name} (new)")
                    } else {
                        name
                    },
                });
            }
            let (title, r) = match side {
                Platform::Base => ("Base: holes (top view)", catalogue.extent.base_radius_max_m),
                Platform::Mobile => (
                    "Mobile platform: holes (platform frame, top view)",
                    catalogue.extent.mobile_radius_max_m,
                ),
            };
            shapes.push(Shape::Polyline {
                points: circle_points(r),
                color: 7,
                width: 1,
                dashed: true,
                label: None,
            });
            Drawing {
                title: title.into(),
                x_label: "X (m)".into(),
                y_label: "Y (m)".into(),
                shapes,
            }
        })
        .collect()
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::plot::Shape;

    #[test]
    fn plot_kinds_and_map_indexes_parse_by_their_names() {
        for name in PLOT_KINDS {
            let k: PlotKind = name.parse().unwrap();
            assert_eq!(k.name(), name);
            assert_eq!(k.to_string(), name);
        }
        let e = "bogus".parse::<PlotKind>().unwrap_err().to_string();
        assert!(
            e.contains("unknown plot kind 'bogus'") && e.contains("holes"),
            "{e}"
        );
        assert_eq!("ots".parse::<MapIndex>().unwrap(), MapIndex::Ots);
        assert_eq!(
            MAP_INDEXES.map(|n| n.parse::<MapIndex>().unwrap()),
            [MapIndex::Det, MapIndex::Ots]
        );
        assert!("det2".parse::<MapIndex>().is_err());
    }

    fn labels(d: &Drawing) -> Vec<String> {
        d.shapes
            .iter()
            .filter_map(|s| match s {
                Shape::Polyline { label, .. } | Shape::Circle { label, .. } => label.clone(),
                _ => None,
            })
            .collect()
    }

    #[test]
    fn single_layout_legends_are_unnamed_so_a_sheet_shares_one() {
        let sheet = hole_configurations();
        let first = labels(&sheet[0]);
        assert!(first.iter().all(|l| !l.contains("cf0")), "{first:?}");
        assert!(sheet.iter().all(|d| labels(d) == first));
        // Two layouts in one drawing keep their names.
        let two = layout_top_view(&[
            ("cf0".into(), Geometry::preset("cf0").unwrap()),
            ("cf1".into(), Geometry::preset("cf1").unwrap()),
        ]);
        assert!(labels(&two).iter().any(|l| l.starts_with("cf1: ")));
    }
}
