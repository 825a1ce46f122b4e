//! Line plots: curves against a common x axis, with bands, limit lines, markers and spans.

use super::frame::{
    self, build_chart, clamp, draw_mesh, finite_runs, layout, titled, Axes, Extent, Glyph, Grid,
    Legend, LIMIT,
};
use super::{draw_err, grid_shape, palette, render, Format, Paint, Series};
use pkm_core::error::{Error, Result};
use plotters::coord::Shift;
use plotters::element::DashedPathElement;
use plotters::prelude::*;

/// An admissible range of y (e.g. a limb's stroke), drawn as a light filled horizontal band
/// across the plot with its two edges as lines.
#[derive(Debug, Clone, PartialEq)]
pub struct Band {
    /// Lower edge (the two edges may come in either order).
    pub lo: f64,
    /// Upper edge.
    pub hi: f64,
    /// Legend text; empty keeps the band out of the legend.
    pub label: String,
}

/// A horizontal limit line (e.g. a 45° joint limit or a 2° threshold), dashed, in the legend.
#[derive(Debug, Clone, PartialEq)]
pub struct HLine {
    /// Its ordinate.
    pub y: f64,
    /// Legend text; empty keeps the line out of the legend.
    pub label: String,
}

/// A vertical marker (e.g. a singularity crossing or an assembly-mode change), in the legend.
///
/// Markers that share a label share one colour and one legend entry.
#[derive(Debug, Clone, PartialEq)]
pub struct VMark {
    /// Its abscissa.
    pub x: f64,
    /// Legend text; empty keeps the marker out of the legend.
    pub label: String,
}

/// A highlighted stretch of x (e.g. where the robot is near-singular), lightly filled over the
/// whole height of the plot.
///
/// Spans that share a label share one colour and one legend entry.
#[derive(Debug, Clone, PartialEq)]
pub struct Span {
    /// One end (the two ends may come in either order).
    pub x0: f64,
    /// The other end.
    pub x1: f64,
    /// Legend text; empty keeps the span out of the legend.
    pub label: String,
}

/// A line plot: curves plus optional bands, limit lines, vertical markers and spans.
///
/// The axes cover every finite value of the curves and the positions of the other elements.
/// With `y_clip = Some((lo, hi))` the y view is confined to `[lo, hi]` (an infinite or NaN
/// bound leaves that side open): values beyond are drawn at the bound and each stretch of
/// them is marked by a triangle at its extreme point, with an "off scale" legend entry.
#[derive(Debug, Clone, PartialEq, Default)]
pub struct LinePlot {
    /// Title, drawn above the plot.
    pub title: String,
    /// Description of the x axis, with its unit.
    pub x_label: String,
    /// Description of the y axis, with its unit.
    pub y_label: String,
    /// The curves.
    pub series: Vec<Series>,
    /// Admissible ranges of y.
    pub bands: Vec<Band>,
    /// Horizontal limit lines.
    pub hlines: Vec<HLine>,
    /// Vertical markers.
    pub vmarks: Vec<VMark>,
    /// Highlighted x stretches.
    pub spans: Vec<Span>,
    /// Confine the y view to `(lo, hi)`, marking the values beyond.
    pub y_clip: Option<(f64, f64)>,
    /// Smallest span of the y view (in the plot's units; 0: none), so that round-off noise
    /// on a steady curve is not blown up into visible chatter.
    pub min_span: f64,
}

/// Colours of bands, by band index (wrapping).
const BAND_COLORS: [RGBColor; 4] = [
    RGBColor(0, 158, 115),
    RGBColor(86, 180, 233),
    RGBColor(230, 159, 0),
    RGBColor(204, 121, 167),
];
/// Colours of limit lines, by distinct label (wrapping).
const LIMIT_COLORS: [RGBColor; 4] = [
    RGBColor(200, 0, 0),
    RGBColor(120, 40, 160),
    RGBColor(90, 90, 90),
    RGBColor(0, 110, 60),
];
/// Colours of vertical markers, by distinct label (wrapping).
const MARK_COLORS: [RGBColor; 4] = [
    RGBColor(60, 60, 60),
    RGBColor(160, 0, 160),
    RGBColor(0, 120, 130),
    RGBColor(170, 90, 0),
];
/// Colours of spans, by distinct label (wrapping).
const SPAN_COLORS: [RGBColor; 3] = [
    RGBColor(213, 94, 0),
    RGBColor(110, 110, 110),
    RGBColor(204, 121, 167),
];
/// Opacity of band and span fills.
const FILL_ALPHA: f64 = 0.14;
/// Colour of the off-scale markers.
const CLIP_COLOR: RGBColor = RGBColor(200, 0, 0);
/// Legend text of the off-scale markers.
pub(crate) const CLIP_LABEL: &str = "off scale (clipped)";

/// Index of `label` among the distinct labels seen so far (adding it if new).
fn label_slot(seen: &mut Vec<String>, label: &str) -> usize {
    match seen.iter().position(|l| l == label) {
        Some(i) => i,
        None => {
            seen.push(label.to_string());
            seen.len() - 1
        }
    }
}

/// Check that every series has as many x as y values.
pub(crate) fn check_series(series: &[Series], what: &str) -> Result<()> {
    for (i, s) in series.iter().enumerate() {
        if s.x.len() != s.y.len() {
            return Err(Error::input(format!(
                "{what}: series {} ('{}') has {} x values but {} y values",
                i + 1,
                s.label,
                s.x.len(),
                s.y.len()
            )));
        }
    }
    Ok(())
}

/// The clip window from `y_clip`: bounds clamped to ±[`LIMIT`], NaN or infinite bounds open,
/// the two bounds in order.
fn clip_window(y_clip: Option<(f64, f64)>) -> Option<(f64, f64)> {
    let (a, b) = y_clip?;
    let bound = |v: f64, open: f64| {
        if v.is_nan() {
            open
        } else {
            v.clamp(-LIMIT, LIMIT)
        }
    };
    let (a, b) = (bound(a, -LIMIT), bound(b, LIMIT));
    Some(if a <= b { (a, b) } else { (b, a) })
}

/// View ranges of a line plot, and its clip window (the whole finite line when not clipped).
fn ranges(plot: &LinePlot) -> ((f64, f64), (f64, f64), (f64, f64)) {
    let mut xe = Extent::empty();
    let mut ye = Extent::empty();
    for s in &plot.series {
        for run in finite_runs(&s.x, &s.y) {
            for (x, y) in run {
                xe.add(x);
                ye.add(y);
            }
        }
    }
    for v in &plot.vmarks {
        xe.add(v.x);
    }
    for s in &plot.spans {
        if s.x0.is_finite() && s.x1.is_finite() {
            xe.add(s.x0);
            xe.add(s.x1);
        }
    }
    for b in &plot.bands {
        if b.lo.is_finite() && b.hi.is_finite() {
            ye.add(b.lo);
            ye.add(b.hi);
        }
    }
    for h in &plot.hlines {
        ye.add(h.y);
    }
    let window = clip_window(plot.y_clip);
    if let Some((lo, hi)) = window {
        ye = ye.clamped(lo, hi);
    }
    let x = xe.view(0.01);
    let mut y = ye.view(0.05);
    if plot.min_span.is_finite() && y.1 - y.0 < plot.min_span {
        let c = 0.5 * (y.0 + y.1);
        y = (c - 0.5 * plot.min_span, c + 0.5 * plot.min_span);
    }
    (x, y, window.unwrap_or((-LIMIT, LIMIT)))
}

/// The legend of a line plot, in drawing order; elements that are not drawn (non-finite
/// positions, limit lines outside the clip window) are left out.
fn legend(plot: &LinePlot, window: (f64, f64), has_clipped: bool) -> Legend {
    let mut legend = Legend::default();
    let mut seen = Vec::new();
    for s in &plot.spans {
        let c = SPAN_COLORS[label_slot(&mut seen, &s.label) % SPAN_COLORS.len()];
        if !(s.x0.is_finite() && s.x1.is_finite()) {
            continue;
        }
        legend.push(
            &s.label,
            Glyph::Fill {
                color: c.mix(FILL_ALPHA * 1.5),
                edge: None,
            },
        );
    }
    for (i, b) in plot.bands.iter().enumerate() {
        let c = BAND_COLORS[i % BAND_COLORS.len()];
        if !(b.lo.is_finite() && b.hi.is_finite()) {
            continue;
        }
        legend.push(
            &b.label,
            Glyph::Fill {
                color: c.mix(FILL_ALPHA * 1.5),
                edge: Some(c),
            },
        );
    }
    let mut seen = Vec::new();
    for h in &plot.hlines {
        let c = LIMIT_COLORS[label_slot(&mut seen, &h.label) % LIMIT_COLORS.len()];
        if !h.y.is_finite() || clamp(h.y, window) != h.y {
            continue;
        }
        legend.push(
            &h.label,
            Glyph::Line {
                color: c,
                dashed: true,
                width: 2,
            },
        );
    }
    let mut seen = Vec::new();
    for v in &plot.vmarks {
        let c = MARK_COLORS[label_slot(&mut seen, &v.label) % MARK_COLORS.len()];
        if !v.x.is_finite() {
            continue;
        }
        legend.push(
            &v.label,
            Glyph::Line {
                color: c,
                dashed: true,
                width: 1,
            },
        );
    }
    for s in &plot.series {
        legend.push(
            &s.label,
            Glyph::Line {
                color: palette(s.color),
                dashed: s.dashed,
                width: 2,
            },
        );
    }
    if has_clipped {
        legend.push(CLIP_LABEL, Glyph::Clip { color: CLIP_COLOR });
    }
    legend
}

/// A stretch of off-scale values: where to put its marker and which way it points.
struct ClipMark {
    /// Marker position (on the clip bound).
    at: (f64, f64),
    /// Above the window (pointing up) rather than below.
    above: bool,
}

/// Off-scale stretches of a run, given the clip window.
fn clip_marks(run: &[(f64, f64)], (lo, hi): (f64, f64)) -> Vec<ClipMark> {
    let mut marks = Vec::new();
    let mut i = 0;
    while i < run.len() {
        let (_, y) = run[i];
        let above = y > hi;
        if !(above || y < lo) {
            i += 1;
            continue;
        }
        let mut extreme = run[i];
        let mut j = i;
        while j < run.len() && (if above { run[j].1 > hi } else { run[j].1 < lo }) {
            if (above && run[j].1 > extreme.1) || (!above && run[j].1 < extreme.1) {
                extreme = run[j];
            }
            j += 1;
        }
        marks.push(ClipMark {
            at: (extreme.0, if above { hi } else { lo }),
            above,
        });
        i = j;
    }
    marks
}

/// A run cut where it crosses the clip window's bounds (at the crossing point): pieces inside
/// the window, and pieces beyond it (`false`).
fn split_at_window(run: &[(f64, f64)], (lo, hi): (f64, f64)) -> Vec<(Vec<(f64, f64)>, bool)> {
    let inside = |y: f64| (lo..=hi).contains(&y);
    let mut out: Vec<(Vec<(f64, f64)>, bool)> = Vec::new();
    for (k, &p) in run.iter().enumerate() {
        if k > 0 {
            let q = run[k - 1];
            if inside(q.1) != inside(p.1) {
                // Where the segment q → p crosses the bound it leaves or enters by.
                let bound = if q.1 > hi || p.1 > hi { hi } else { lo };
                let f = if p.1 != q.1 {
                    (bound - q.1) / (p.1 - q.1)
                } else {
                    0.0
                };
                let c = (q.0 + f.clamp(0.0, 1.0) * (p.0 - q.0), bound);
                if let Some(last) = out.last_mut() {
                    last.0.push(c);
                }
                out.push((vec![c], inside(p.1)));
            }
        }
        match out.last_mut() {
            Some(last) if last.1 == inside(p.1) => last.0.push(p),
            _ => out.push((vec![p], inside(p.1))),
        }
    }
    out
}

/// Whether any finite value of the plot's curves lies outside the clip window.
fn has_clipped(plot: &LinePlot, window: (f64, f64)) -> bool {
    plot.y_clip.is_some()
        && plot.series.iter().any(|s| {
            s.x.iter()
                .zip(&s.y)
                .any(|(x, y)| x.is_finite() && y.is_finite() && (*y < window.0 || *y > window.1))
        })
}

/// Paint one line plot on `area`, with its title at `title_size`.
pub(crate) fn paint_line_plot<DB: DrawingBackend>(
    area: &DrawingArea<DB, Shift>,
    plot: &LinePlot,
    title_size: f64,
    what: &str,
) -> Result<()> {
    check_series(&plot.series, what)?;
    let (xv, yv, window) = ranges(plot);
    let clipped = has_clipped(plot, window);
    let legend = legend(plot, window, clipped);

    let area = titled(area, &plot.title, title_size, what)?;
    let outside = legend.outside_room(&area);
    let axes = Axes {
        x_label: &plot.x_label,
        y_label: &plot.y_label,
        x: xv,
        y: yv,
    };
    let lay = layout(&area, &axes, outside.unwrap_or(14), 0, what)?;
    let mut chart = build_chart(&area, &lay, &axes, what)?;
    draw_mesh(&mut chart, &lay, &axes, Grid::Full, what)?;
    let err = draw_err(what);
    let pa = chart.plotting_area().clone();
    let px = |x: f64| clamp(x, xv);
    let py = |y: f64| clamp(clamp(y, window), yv);

    // Spans and bands first, under everything else.
    let mut seen = Vec::new();
    for s in &plot.spans {
        let c = SPAN_COLORS[label_slot(&mut seen, &s.label) % SPAN_COLORS.len()];
        if !(s.x0.is_finite() && s.x1.is_finite()) {
            continue;
        }
        pa.draw(&Rectangle::new(
            [(px(s.x0), yv.0), (px(s.x1), yv.1)],
            c.mix(FILL_ALPHA).filled(),
        ))
        .map_err(&err)?;
    }
    for (i, b) in plot.bands.iter().enumerate() {
        let c = BAND_COLORS[i % BAND_COLORS.len()];
        if !(b.lo.is_finite() && b.hi.is_finite()) {
            continue;
        }
        let (lo, hi) = (py(b.lo.min(b.hi)), py(b.lo.max(b.hi)));
        pa.draw(&Rectangle::new(
            [(xv.0, lo), (xv.1, hi)],
            c.mix(FILL_ALPHA).filled(),
        ))
        .map_err(&err)?;
        for (edge, y) in [(b.lo.min(b.hi), lo), (b.lo.max(b.hi), hi)] {
            if clamp(edge, window) == edge {
                pa.draw(&PathElement::new(
                    vec![(xv.0, y), (xv.1, y)],
                    c.mix(0.9).stroke_width(1),
                ))
                .map_err(&err)?;
            }
        }
    }

    // Limit lines and vertical markers.
    let mut seen = Vec::new();
    for h in &plot.hlines {
        let c = LIMIT_COLORS[label_slot(&mut seen, &h.label) % LIMIT_COLORS.len()];
        if !h.y.is_finite() || clamp(h.y, window) != h.y {
            continue;
        }
        let y = py(h.y);
        pa.draw(&DashedPathElement::new(
            [(xv.0, y), (xv.1, y)],
            9,
            5,
            c.stroke_width(2),
        ))
        .map_err(&err)?;
    }
    let mut seen = Vec::new();
    for v in &plot.vmarks {
        let c = MARK_COLORS[label_slot(&mut seen, &v.label) % MARK_COLORS.len()];
        if !v.x.is_finite() {
            continue;
        }
        let x = px(v.x);
        pa.draw(&DashedPathElement::new(
            [(x, yv.0), (x, yv.1)],
            5,
            4,
            c.stroke_width(1),
        ))
        .map_err(&err)?;
    }

    // The curves.
    let mut marks = Vec::new();
    for s in &plot.series {
        let color = palette(s.color);
        let style = color.stroke_width(2);
        for run in finite_runs(&s.x, &s.y) {
            if plot.y_clip.is_some() {
                marks.extend(clip_marks(&run, window));
            }
            // Off-scale stretches are drawn thin and dotted along the bound, in the clip
            // colour, so that a clipped spike cannot pass for a plateau.
            for (piece, inside) in split_at_window(&run, window) {
                let pts: Vec<(f64, f64)> = piece.iter().map(|&(x, y)| (px(x), py(y))).collect();
                if !inside {
                    if pts.len() > 1 {
                        pa.draw(&DashedPathElement::new(
                            pts,
                            2,
                            4,
                            CLIP_COLOR.stroke_width(1),
                        ))
                        .map_err(&err)?;
                    }
                } else if pts.len() == 1 {
                    pa.draw(&Circle::new(pts[0], 3, color.filled()))
                        .map_err(&err)?;
                } else if s.dashed {
                    pa.draw(&DashedPathElement::new(pts, 8, 5, style))
                        .map_err(&err)?;
                } else {
                    pa.draw(&PathElement::new(pts, style)).map_err(&err)?;
                }
            }
        }
    }
    for m in &marks {
        let tri = if m.above {
            vec![(0, -2), (-6, 8), (6, 8)]
        } else {
            vec![(0, 2), (-6, -8), (6, -8)]
        };
        let at = (px(m.at.0), py(m.at.1));
        pa.draw(&(EmptyElement::at(at) + Polygon::new(tri, CLIP_COLOR.filled())))
            .map_err(&err)?;
    }

    if plot
        .series
        .iter()
        .all(|s| finite_runs(&s.x, &s.y).is_empty())
    {
        frame::draw_note(&area, &chart, "no data", what)?;
    }
    // The legend goes where it hides the least of the curves.
    let data: Vec<(f64, f64)> = plot
        .series
        .iter()
        .flat_map(|s| finite_runs(&s.x, &s.y).into_iter().flatten())
        .map(|(x, y)| (px(x), py(y)))
        .collect();
    legend.draw_avoiding(&area, &chart, outside.is_some(), &data, what)
}

/// Paints one line plot on a whole image.
struct LinePainter<'a> {
    plot: &'a LinePlot,
    what: &'a str,
}

impl Paint for LinePainter<'_> {
    fn paint<DB: DrawingBackend>(&self, root: &DrawingArea<DB, Shift>) -> Result<()> {
        paint_line_plot(root, self.plot, frame::TITLE_SIZE, self.what)
    }
}

/// Render a line plot as SVG text bytes or PNG bytes of `width`×`height` pixels.
///
/// Errors: [`Error::Input`] for a series whose `x` and `y` lengths differ or an image size
/// outside 64..=8192 px per side (or too small for the chart); [`Error::Io`] if drawing or
/// encoding fails.
pub fn render_line_plot(
    plot: &LinePlot,
    format: Format,
    width: u32,
    height: u32,
) -> Result<Vec<u8>> {
    let what = format!("line plot '{}'", plot.title);
    render(
        format,
        width,
        height,
        &what,
        &LinePainter { plot, what: &what },
    )
}

/// Paints several line plots in a grid under one title.
struct PanelsPainter<'a> {
    title: &'a str,
    panels: &'a [LinePlot],
    columns: usize,
}

impl Paint for PanelsPainter<'_> {
    fn paint<DB: DrawingBackend>(&self, root: &DrawingArea<DB, Shift>) -> Result<()> {
        let what = format!("panels '{}'", self.title);
        for (i, p) in self.panels.iter().enumerate() {
            check_series(
                &p.series,
                &format!("{what}, panel {} ('{}')", i + 1, p.title),
            )?;
        }
        let area = titled(root, self.title, frame::TITLE_SIZE + 2.0, &what)?;
        if self.panels.is_empty() {
            let style = frame::font(frame::DESC_SIZE).color(&BLACK.mix(0.55));
            let (w, h) = area.dim_in_pixel();
            return area
                .draw(&Text::new(
                    "no panels",
                    (w as i32 / 2 - 30, h as i32 / 2),
                    style,
                ))
                .map_err(draw_err(&what));
        }
        let (rows, cols) = grid_shape(self.panels.len(), self.columns);
        let (w, h) = area.dim_in_pixel();
        if (w as usize) < cols * 120 || (h as usize) < rows * 100 {
            return Err(Error::input(format!(
                "{what}: {} panels in {cols} columns need at least {}x{} px below the title, \
                 the image leaves {w}x{h} px",
                self.panels.len(),
                cols * 120,
                rows * 100
            )));
        }
        for (i, (cell, p)) in area
            .split_evenly((rows, cols))
            .iter()
            .zip(self.panels)
            .enumerate()
        {
            let cell_what = format!("{what}, panel {} ('{}')", i + 1, p.title);
            paint_line_plot(cell, p, frame::PANEL_TITLE_SIZE, &cell_what)?;
        }
        Ok(())
    }
}

/// Render several line plots as panels of one image, `columns` per row (clamped to
/// `1..=panels.len()`), under one overall `title` — e.g. the four limbs' lengths, each with
/// its own stroke band.
///
/// Each panel keeps its own title, axes, clip window and legend. No panels gives an image
/// with the title only. Errors as for [`render_line_plot`], plus [`Error::Input`] when the
/// image leaves a panel less than about 120×100 px.
pub fn render_panels(
    title: &str,
    panels: &[LinePlot],
    columns: usize,
    format: Format,
    width: u32,
    height: u32,
) -> Result<Vec<u8>> {
    let what = format!("panels '{title}'");
    render(
        format,
        width,
        height,
        &what,
        &PanelsPainter {
            title,
            panels,
            columns,
        },
    )
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::plot::test_util::{assert_has_text, png_size, svg_text};

    fn series(label: &str, x: Vec<f64>, y: Vec<f64>, color: usize) -> Series {
        Series {
            label: label.to_string(),
            x,
            y,
            color,
            dashed: false,
        }
    }

    fn det_plot() -> LinePlot {
        let t: Vec<f64> = (0..200).map(|i| i as f64 * 0.05).collect();
        let det: Vec<f64> = t.iter().map(|t| (t * 0.7).sin() * 0.02).collect();
        let det2: Vec<f64> = t.iter().map(|t| (t * 0.7).cos() * 0.015).collect();
        LinePlot {
            title: "det Phi_x vs time".into(),
            x_label: "time t [s]".into(),
            y_label: "det Phi_x [m^3]".into(),
            series: vec![
                series("det Phi_x", t.clone(), det, 0),
                Series {
                    dashed: true,
                    ..series("det Phi_q", t, det2, 1)
                },
            ],
            bands: vec![Band {
                lo: -0.01,
                hi: 0.01,
                label: "admissible band".into(),
            }],
            hlines: vec![HLine {
                y: 0.018,
                label: "warning level".into(),
            }],
            vmarks: vec![
                VMark {
                    x: 4.49,
                    label: "singularity crossing".into(),
                },
                VMark {
                    x: 8.98,
                    label: "singularity crossing".into(),
                },
            ],
            spans: vec![Span {
                x0: 4.0,
                x1: 5.0,
                label: "near-singular".into(),
            }],
            y_clip: None,
            min_span: 0.0,
        }
    }

    #[test]
    fn svg_line_plot_has_title_axes_legend_and_decorations() {
        let svg = svg_text(render_line_plot(&det_plot(), Format::Svg, 900, 500).unwrap());
        for s in [
            "det Phi_x vs time",
            "time t [s]",
            "det Phi_x [m^3]",
            "det Phi_x",
            "det Phi_q",
            "admissible band",
            "warning level",
            "singularity crossing",
            "near-singular",
        ] {
            assert_has_text(&svg, s);
        }
        // One legend entry for the two markers that share a label.
        assert_eq!(svg.matches(">\nsingularity crossing\n<").count(), 1);
        assert!(svg.contains("<polyline"), "curves are drawn");
        assert!(svg.contains("<rect"), "band and span are drawn");
    }

    #[test]
    fn svg_keeps_unicode_text() {
        let plot = LinePlot {
            title: "Knee angle θ and Φ limit 45°".into(),
            x_label: "time [s]".into(),
            y_label: "angle [°]".into(),
            series: vec![series("θ", vec![0.0, 1.0, 2.0], vec![10.0, 40.0, 30.0], 2)],
            hlines: vec![HLine {
                y: 45.0,
                label: "joint limit 45°".into(),
            }],
            ..Default::default()
        };
        let svg = svg_text(render_line_plot(&plot, Format::Svg, 640, 400).unwrap());
        assert_has_text(&svg, "Knee angle θ and Φ limit 45°");
        assert_has_text(&svg, "angle [°]");
        assert_has_text(&svg, "joint limit 45°");
    }

    #[test]
    fn svg_escapes_markup_in_labels() {
        let plot = LinePlot {
            title: "a < b & c".into(),
            x_label: "x".into(),
            y_label: "y".into(),
            ..Default::default()
        };
        let svg = svg_text(render_line_plot(&plot, Format::Svg, 400, 300).unwrap());
        assert_has_text(&svg, "a &lt; b &amp; c");
    }

    #[test]
    fn no_legend_without_labels() {
        let plot = LinePlot {
            title: "T".into(),
            x_label: "x [m]".into(),
            y_label: "y [m]".into(),
            series: vec![series("", vec![0.0, 1.0], vec![0.0, 1.0], 0)],
            ..Default::default()
        };
        let svg = svg_text(render_line_plot(&plot, Format::Svg, 400, 300).unwrap());
        // The legend box is the only element with this translucent white fill.
        assert!(!svg.contains("opacity=\"0.88\""), "unexpected legend");
        let with = svg_text(render_line_plot(&det_plot(), Format::Svg, 900, 500).unwrap());
        assert!(with.contains("opacity=\"0.88\""), "legend box missing");
    }

    #[test]
    fn png_line_plot_has_requested_size() {
        let png = render_line_plot(&det_plot(), Format::Png, 640, 360).unwrap();
        assert_eq!(png_size(&png), (640, 360));
    }

    #[test]
    fn robust_inputs_render() {
        let cases = vec![
            ("empty", vec![series("empty", vec![], vec![], 0)]),
            (
                "all NaN",
                vec![series("nan", vec![0.0, 1.0], vec![f64::NAN, f64::NAN], 0)],
            ),
            (
                "constant",
                vec![series("c", vec![0.0, 1.0, 2.0], vec![3.0; 3], 0)],
            ),
            ("one point", vec![series("p", vec![1.0], vec![2.0], 0)]),
            ("zero", vec![series("z", vec![5.0, 5.0], vec![0.0, 0.0], 0)]),
            (
                "inf",
                vec![series(
                    "i",
                    vec![0.0, 1.0, 2.0, f64::INFINITY],
                    vec![1.0, f64::INFINITY, f64::NEG_INFINITY, 3.0],
                    9,
                )],
            ),
            (
                "huge",
                vec![series(
                    "h",
                    vec![0.0, 1.0, 2.0],
                    vec![-f64::MAX, 1e305, f64::MAX],
                    0,
                )],
            ),
            (
                "tiny",
                vec![series("t", vec![0.0, 1e-300], vec![1e-310, 2e-310], 0)],
            ),
            (
                "near-constant",
                vec![series("n", vec![0.0, 1.0], vec![1e9, 1e9 + 1e-6], 0)],
            ),
            ("no series", vec![]),
        ];
        for (name, s) in cases {
            let plot = LinePlot {
                title: name.into(),
                x_label: "x".into(),
                y_label: "y".into(),
                series: s,
                ..Default::default()
            };
            for f in [Format::Svg, Format::Png] {
                let out = render_line_plot(&plot, f, 320, 240);
                assert!(out.is_ok(), "{name} {f:?}: {out:?}");
            }
            let svg = svg_text(render_line_plot(&plot, Format::Svg, 320, 240).unwrap());
            assert_has_text(&svg, name);
        }
    }

    #[test]
    fn y_clip_marks_spike() {
        let t: Vec<f64> = (0..100).map(|i| i as f64 * 0.01).collect();
        let mut f: Vec<f64> = t.iter().map(|t| 100.0 + 50.0 * t).collect();
        f[50] = 1e12;
        f[51] = -1e12;
        f[70] = f64::NAN;
        let plot = LinePlot {
            title: "limb force near singularity".into(),
            x_label: "time [s]".into(),
            y_label: "force [N]".into(),
            series: vec![series("F1", t, f, 0)],
            y_clip: Some((-500.0, 500.0)),
            ..Default::default()
        };
        let svg = svg_text(render_line_plot(&plot, Format::Svg, 800, 450).unwrap());
        assert_has_text(&svg, CLIP_LABEL);
        assert_has_text(&svg, "force [N]");
        assert!(svg.contains("<polygon"), "clip markers drawn");
        // No tick label reaches the spike's magnitude.
        assert!(!svg.contains("e12"), "view was not clipped");
        let png = render_line_plot(&plot, Format::Png, 800, 450).unwrap();
        assert_eq!(png_size(&png), (800, 450));
    }

    #[test]
    fn runs_split_where_they_leave_the_window() {
        let run = [(0.0, 0.0), (1.0, 10.0), (2.0, 10.0), (3.0, 0.0)];
        let pieces = split_at_window(&run, (-5.0, 5.0));
        assert_eq!(pieces.len(), 3);
        assert_eq!(pieces[0], (vec![(0.0, 0.0), (0.5, 5.0)], true));
        assert_eq!(
            pieces[1],
            (
                vec![(0.5, 5.0), (1.0, 10.0), (2.0, 10.0), (2.5, 5.0)],
                false
            )
        );
        assert_eq!(pieces[2], (vec![(2.5, 5.0), (3.0, 0.0)], true));
        // A plot whose noise is far below its minimum span keeps that span.
        let plot = LinePlot {
            series: vec![series(
                "s",
                vec![0.0, 1.0, 2.0],
                vec![0.0, 1e-13, -1e-13],
                0,
            )],
            min_span: 2.0,
            ..Default::default()
        };
        let (_, y, _) = ranges(&plot);
        assert!((y.1 - y.0 - 2.0).abs() < 1e-12, "{y:?}");
    }

    #[test]
    fn clip_windows() {
        assert_eq!(clip_window(None), None);
        assert_eq!(clip_window(Some((5.0, -5.0))), Some((-5.0, 5.0)));
        assert_eq!(
            clip_window(Some((f64::NAN, f64::INFINITY))),
            Some((-LIMIT, LIMIT))
        );
        // A zero-width window renders (everything is clamped onto it).
        let plot = LinePlot {
            title: "zero clip".into(),
            series: vec![series("s", vec![0.0, 1.0, 2.0], vec![1.0, 5.0, 9.0], 0)],
            y_clip: Some((5.0, 5.0)),
            ..Default::default()
        };
        assert!(render_line_plot(&plot, Format::Svg, 400, 300).is_ok());
    }

    #[test]
    fn clip_marks_one_per_stretch() {
        let run = [
            (0.0, 1.0),
            (1.0, 10.0),
            (2.0, 30.0),
            (3.0, 2.0),
            (4.0, -20.0),
        ];
        let m = clip_marks(&run, (-5.0, 5.0));
        assert_eq!(m.len(), 2);
        assert_eq!(m[0].at, (2.0, 5.0));
        assert!(m[0].above);
        assert_eq!(m[1].at, (4.0, -5.0));
        assert!(!m[1].above);
    }

    #[test]
    fn degenerate_decorations_render() {
        let plot = LinePlot {
            title: "decor".into(),
            series: vec![],
            bands: vec![
                Band {
                    lo: 2.0,
                    hi: 2.0,
                    label: "flat band".into(),
                },
                Band {
                    lo: 3.0,
                    hi: 1.0,
                    label: "reversed band".into(),
                },
                Band {
                    lo: f64::NAN,
                    hi: 1.0,
                    label: "".into(),
                },
            ],
            hlines: vec![HLine {
                y: f64::INFINITY,
                label: "bad".into(),
            }],
            vmarks: vec![VMark {
                x: f64::NAN,
                label: "".into(),
            }],
            spans: vec![Span {
                x0: 1.0,
                x1: 1.0,
                label: "zero span".into(),
            }],
            ..Default::default()
        };
        for f in [Format::Svg, Format::Png] {
            assert!(render_line_plot(&plot, f, 300, 200).is_ok());
        }
    }

    #[test]
    fn legend_lists_only_drawn_elements() {
        let plot = LinePlot {
            series: vec![series("s", vec![0.0, 1.0], vec![0.0, 10.0], 0)],
            hlines: vec![
                HLine {
                    y: 5.0,
                    label: "shown".into(),
                },
                HLine {
                    y: 50.0,
                    label: "outside clip".into(),
                },
                HLine {
                    y: f64::NAN,
                    label: "nan line".into(),
                },
            ],
            vmarks: vec![VMark {
                x: f64::INFINITY,
                label: "inf mark".into(),
            }],
            y_clip: Some((-20.0, 20.0)),
            ..Default::default()
        };
        let window = clip_window(plot.y_clip).unwrap();
        let l = legend(&plot, window, has_clipped(&plot, window));
        assert_eq!(l.labels(), vec!["shown", "s"]);
    }

    #[test]
    fn mismatched_series_is_input_error() {
        let plot = LinePlot {
            title: "bad".into(),
            series: vec![series("s", vec![0.0, 1.0], vec![0.0], 0)],
            ..Default::default()
        };
        match render_line_plot(&plot, Format::Svg, 400, 300) {
            Err(Error::Input(m)) => assert!(m.contains("'s'") && m.contains("bad"), "{m}"),
            other => panic!("unexpected {other:?}"),
        }
    }

    #[test]
    fn tiny_or_huge_images_are_input_errors() {
        for (w, h) in [(0, 0), (10, 10), (64, 64), (9000, 100)] {
            match render_line_plot(&det_plot(), Format::Png, w, h) {
                Err(Error::Input(_)) => {}
                other => panic!("{w}x{h}: unexpected {other:?}"),
            }
        }
    }

    fn limb(i: usize) -> LinePlot {
        let t: Vec<f64> = (0..50).map(|k| k as f64 * 0.1).collect();
        let l: Vec<f64> = t
            .iter()
            .map(|t| 0.40 + 0.05 * (t + i as f64).sin())
            .collect();
        LinePlot {
            title: format!("limb {}", i + 1),
            x_label: "time [s]".into(),
            y_label: format!("length l{} [m]", i + 1),
            series: vec![series(&format!("l{}", i + 1), t, l, i)],
            bands: vec![Band {
                lo: 0.36,
                hi: 0.46,
                label: format!("stroke of limb {}", i + 1),
            }],
            ..Default::default()
        }
    }

    #[test]
    fn panels_svg_and_png() {
        let panels: Vec<LinePlot> = (0..4).map(limb).collect();
        let svg = svg_text(
            render_panels("Limb lengths CF3", &panels, 2, Format::Svg, 1000, 700).unwrap(),
        );
        assert_has_text(&svg, "Limb lengths CF3");
        for i in 1..=4 {
            assert_has_text(&svg, &format!("limb {i}"));
            assert_has_text(&svg, &format!("length l{i} [m]"));
            assert_has_text(&svg, &format!("stroke of limb {i}"));
            assert_has_text(&svg, &format!("l{i}"));
        }
        assert_has_text(&svg, "time [s]");
        let png = render_panels("Limb lengths", &panels, 4, Format::Png, 1200, 400).unwrap();
        assert_eq!(png_size(&png), (1200, 400));
    }

    #[test]
    fn panels_edge_cases() {
        let panels: Vec<LinePlot> = (0..3).map(limb).collect();
        // Zero columns, more columns than panels, no panels.
        assert!(render_panels("z", &panels, 0, Format::Svg, 400, 900).is_ok());
        assert!(render_panels("m", &panels, 10, Format::Svg, 1200, 400).is_ok());
        let svg = svg_text(render_panels("none", &[], 2, Format::Svg, 400, 300).unwrap());
        assert_has_text(&svg, "none");
        // Too many panels for the image.
        match render_panels("many", &vec![limb(0); 40], 8, Format::Svg, 400, 300) {
            Err(Error::Input(m)) => assert!(m.contains("many"), "{m}"),
            other => panic!("unexpected {other:?}"),
        }
    }
}
