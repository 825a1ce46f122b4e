//! Heat maps: a scalar over a rectangular grid, with a colour bar.

use super::frame::{
    self, build_chart, clamp, draw_mesh, finite_runs, font, layout, tick_label, titled, Axes,
    Extent, Glyph, Grid, Legend,
};
use super::line::check_series;
use super::{draw_err, palette, render, Format, Paint, Series};
use pkm_core::error::{Error, Result};
use plotters::coord::types::RangedCoordf64;
use plotters::coord::Shift;
use plotters::element::DashedPathElement;
use plotters::prelude::*;
use plotters::style::text_anchor::{HPos, Pos, VPos};

/// A scalar field over a grid, e.g. `det Φ_x` over two pose coordinates.
///
/// `x` and `y` are the cell centres (each strictly increasing or strictly decreasing, all
/// finite); `values[iy][ix]` is the value of the cell at `(x[ix], y[iy])`. Cell edges lie
/// midway between centres. NaN (or infinite) values mark undefined cells, drawn grey.
#[derive(Debug, Clone, PartialEq, Default)]
pub struct HeatMap {
    /// Title, drawn above the map.
    pub title: String,
    /// Description of the x axis, with its unit.
    pub x_label: String,
    /// Description of the y axis, with its unit.
    pub y_label: String,
    /// Cell centres along x.
    pub x: Vec<f64>,
    /// Cell centres along y.
    pub y: Vec<f64>,
    /// `values[iy][ix]`: one row per `y`, one entry per `x`.
    pub values: Vec<Vec<f64>>,
    /// Description of the value (with its unit), written along the colour bar.
    pub value_label: String,
    /// Signed data (like a determinant): blue–white–red, white at 0, symmetric about 0.
    /// Otherwise a sequential dark-blue-to-yellow colour map over the value range.
    pub diverging: bool,
    /// Curves drawn over the map (e.g. the exercise path), in the legend by label.
    pub overlay: Vec<Series>,
    /// Draw a black line on each cell boundary across which the value changes sign.
    pub contour_zero: bool,
    /// Threshold contours: a dashed line on each cell boundary across which the value crosses
    /// `value` (e.g. the lab's |det Φx| = 0.015), in the legend by label.
    pub levels: Vec<Level>,
}

/// A threshold contour of a heat map.
#[derive(Debug, Clone, PartialEq, Default)]
pub struct Level {
    /// The value the contour follows.
    pub value: f64,
    /// Legend text; levels with the same label share a colour and an entry.
    pub label: String,
}

/// A line segment between two points (data coordinates).
type Segment = [(f64, f64); 2];

/// Colours of threshold contours, by distinct label.
const LEVEL_COLORS: [RGBColor; 3] = [
    RGBColor(0, 140, 60),
    RGBColor(160, 0, 160),
    RGBColor(230, 120, 0),
];

/// Colour of undefined cells.
const UNDEFINED: RGBColor = RGBColor(185, 185, 185);
/// Legend text of undefined cells.
pub(crate) const UNDEFINED_LABEL: &str = "undefined (NaN)";
/// Legend text of the sign-change lines.
pub(crate) const ZERO_LABEL: &str = "sign change (zero crossing)";
/// Anchors of the diverging map, from -1 to +1.
const DIVERGING: [(u8, u8, u8); 5] = [
    (40, 90, 170),
    (150, 190, 225),
    (250, 250, 250),
    (240, 160, 130),
    (180, 30, 40),
];
/// Anchors of the sequential map, from low to high.
const SEQUENTIAL: [(u8, u8, u8); 5] = [
    (70, 10, 90),
    (60, 80, 140),
    (35, 145, 140),
    (100, 200, 95),
    (250, 230, 40),
];

/// Piecewise-linear interpolation between colour anchors, `t` in `[0, 1]`.
fn interpolate(anchors: &[(u8, u8, u8)], t: f64) -> RGBColor {
    let t = if t.is_nan() { 0.5 } else { t.clamp(0.0, 1.0) };
    let pos = t * (anchors.len() - 1) as f64;
    let i = (pos.floor() as usize).min(anchors.len() - 2);
    let f = pos - i as f64;
    let mix = |a: u8, b: u8| (f64::from(a) + (f64::from(b) - f64::from(a)) * f).round() as u8;
    let (a, b) = (anchors[i], anchors[i + 1]);
    RGBColor(mix(a.0, b.0), mix(a.1, b.1), mix(a.2, b.2))
}

/// The value range of the colour scale and the colour of a value.
#[derive(Debug, Clone, Copy, PartialEq)]
struct Scale {
    /// Lowest value of the bar.
    lo: f64,
    /// Highest value of the bar.
    hi: f64,
    /// Diverging (centred on 0) rather than sequential.
    diverging: bool,
}

impl Scale {
    /// The scale for a map's finite values.
    fn of(map: &HeatMap) -> Scale {
        let mut e = Extent::empty();
        for row in &map.values {
            for &v in row {
                e.add(v);
            }
        }
        if map.diverging {
            let m = if e.is_empty() {
                0.0
            } else {
                e.lo.abs().max(e.hi.abs())
            };
            let m = if m > 0.0 { m } else { 1.0 };
            Scale {
                lo: -m,
                hi: m,
                diverging: true,
            }
        } else {
            let (lo, hi) = e.view(0.0);
            Scale {
                lo,
                hi,
                diverging: false,
            }
        }
    }

    /// Colour of value `v` (grey when not finite).
    fn color(&self, v: f64) -> RGBColor {
        if !v.is_finite() {
            return UNDEFINED;
        }
        let t = (v.clamp(self.lo, self.hi) - self.lo) / (self.hi - self.lo);
        if self.diverging {
            interpolate(&DIVERGING, t)
        } else {
            interpolate(&SEQUENTIAL, t)
        }
    }
}

/// Cell edges from cell centres (which must be finite and strictly monotonic).
fn edges(centres: &[f64], axis: &str, what: &str) -> Result<Vec<f64>> {
    if let Some(bad) = centres.iter().find(|v| !v.is_finite()) {
        return Err(Error::input(format!(
            "{what}: {axis} coordinates must be finite, got {bad}"
        )));
    }
    match centres.len() {
        0 => return Ok(vec![]),
        1 => {
            let mut e = Extent::empty();
            e.add(centres[0]);
            let (lo, hi) = e.view(0.0);
            return Ok(vec![lo, hi]);
        }
        _ => {}
    }
    let up = centres[1] > centres[0];
    let monotonic = centres
        .windows(2)
        .all(|w| if up { w[1] > w[0] } else { w[1] < w[0] });
    if !monotonic {
        return Err(Error::input(format!(
            "{what}: {axis} coordinates must be strictly increasing or strictly decreasing"
        )));
    }
    let n = centres.len();
    let mut out = Vec::with_capacity(n + 1);
    out.push(centres[0] - 0.5 * (centres[1] - centres[0]));
    for w in centres.windows(2) {
        out.push(0.5 * (w[0] + w[1]));
    }
    out.push(centres[n - 1] + 0.5 * (centres[n - 1] - centres[n - 2]));
    if out.iter().any(|v| !v.is_finite()) {
        return Err(Error::input(format!(
            "{what}: {axis} coordinates are too large to place the cells"
        )));
    }
    Ok(out)
}

/// Check that `values` has one row per `y` and one entry per `x` in each row.
fn check_shape(map: &HeatMap, what: &str) -> Result<()> {
    if map.values.len() != map.y.len() {
        return Err(Error::input(format!(
            "{what}: values has {} rows but y has {} coordinates",
            map.values.len(),
            map.y.len()
        )));
    }
    if let Some((iy, row)) = map
        .values
        .iter()
        .enumerate()
        .find(|(_, r)| r.len() != map.x.len())
    {
        return Err(Error::input(format!(
            "{what}: values row {iy} has {} entries but x has {} coordinates",
            row.len(),
            map.x.len()
        )));
    }
    Ok(())
}

/// Boundary segments between horizontally or vertically adjacent cells of opposite sign.
fn sign_changes(values: &[Vec<f64>], ex: &[f64], ey: &[f64]) -> Vec<[(f64, f64); 2]> {
    let opposite = |a: f64, b: f64| a.is_finite() && b.is_finite() && a * b < 0.0;
    let mut segs = Vec::new();
    for (iy, row) in values.iter().enumerate() {
        for (ix, &v) in row.iter().enumerate() {
            if ix + 1 < row.len() && opposite(v, row[ix + 1]) {
                segs.push([(ex[ix + 1], ey[iy]), (ex[ix + 1], ey[iy + 1])]);
            }
            if let Some(up) = values.get(iy + 1) {
                if opposite(v, up[ix]) {
                    segs.push([(ex[ix], ey[iy + 1]), (ex[ix + 1], ey[iy + 1])]);
                }
            }
        }
    }
    segs
}

/// Paints a heat map on a whole image.
struct HeatPainter<'a> {
    map: &'a HeatMap,
    what: &'a str,
}

impl Paint for HeatPainter<'_> {
    fn paint<DB: DrawingBackend>(&self, root: &DrawingArea<DB, Shift>) -> Result<()> {
        let (map, what) = (self.map, self.what);
        check_shape(map, what)?;
        check_series(&map.overlay, what)?;
        let ex = edges(&map.x, "x", what)?;
        let ey = edges(&map.y, "y", what)?;
        let scale = Scale::of(map);
        let has_nan = map.values.iter().flatten().any(|v| !v.is_finite());
        let zero = if map.contour_zero && !ex.is_empty() && !ey.is_empty() {
            sign_changes(&map.values, &ex, &ey)
        } else {
            vec![]
        };

        let mut level_labels: Vec<String> = Vec::new();
        let level_lines: Vec<(usize, Vec<Segment>)> = if ex.is_empty() || ey.is_empty() {
            vec![]
        } else {
            map.levels
                .iter()
                .filter(|l| l.value.is_finite())
                .map(|l| {
                    let shifted: Vec<Vec<f64>> = map
                        .values
                        .iter()
                        .map(|r| r.iter().map(|v| v - l.value).collect())
                        .collect();
                    let slot = match level_labels.iter().position(|x| *x == l.label) {
                        Some(i) => i,
                        None => {
                            level_labels.push(l.label.clone());
                            level_labels.len() - 1
                        }
                    };
                    (slot, sign_changes(&shifted, &ex, &ey))
                })
                .collect()
        };

        // View: the cells plus the overlay.
        let mut xe = Extent::empty();
        let mut ye = Extent::empty();
        if !ex.is_empty() && !ey.is_empty() {
            for &v in &ex {
                xe.add(v);
            }
            for &v in &ey {
                ye.add(v);
            }
        }
        for s in &map.overlay {
            for run in finite_runs(&s.x, &s.y) {
                for (x, y) in run {
                    xe.add(x);
                    ye.add(y);
                }
            }
        }
        let xv = xe.view(0.0);
        let yv = ye.view(0.0);

        let mut legend = Legend::default();
        if has_nan {
            legend.push(
                UNDEFINED_LABEL,
                Glyph::Fill {
                    color: UNDEFINED.to_rgba(),
                    edge: None,
                },
            );
        }
        if !zero.is_empty() {
            legend.push(
                ZERO_LABEL,
                Glyph::Line {
                    color: BLACK,
                    dashed: false,
                    width: 2,
                },
            );
        }
        for (slot, label) in level_labels.iter().enumerate() {
            if level_lines
                .iter()
                .any(|(k, segs)| *k == slot && !segs.is_empty())
            {
                legend.push(
                    label,
                    Glyph::Line {
                        color: LEVEL_COLORS[slot % LEVEL_COLORS.len()],
                        dashed: true,
                        width: 2,
                    },
                );
            }
        }
        for s in &map.overlay {
            legend.push(
                &s.label,
                Glyph::Line {
                    color: palette(s.color),
                    dashed: s.dashed,
                    width: 2,
                },
            );
        }

        let area = titled(root, &map.title, frame::TITLE_SIZE, what)?;
        let bar_w = colour_bar_width(&area, &scale, &map.value_label);
        let (w, _) = area.dim_in_pixel();
        if i64::from(w) < i64::from(bar_w) + 120 {
            return Err(frame::too_small(what, &area));
        }
        let (main, bar) = area.split_horizontally(w - bar_w);
        let outside = legend.outside_room(&main);
        let axes = Axes {
            x_label: &map.x_label,
            y_label: &map.y_label,
            x: xv,
            y: yv,
        };
        let lay = layout(&main, &axes, outside.unwrap_or(6), 0, what)?;
        let mut chart = build_chart(&main, &lay, &axes, what)?;
        let pa = chart.plotting_area().clone();
        let err = draw_err(what);
        let px = |x: f64| clamp(x, xv);
        let py = |y: f64| clamp(y, yv);

        if !ex.is_empty() && !ey.is_empty() {
            for (iy, row) in map.values.iter().enumerate() {
                for (ix, &v) in row.iter().enumerate() {
                    pa.draw(&Rectangle::new(
                        [(px(ex[ix]), py(ey[iy])), (px(ex[ix + 1]), py(ey[iy + 1]))],
                        scale.color(v).filled(),
                    ))
                    .map_err(&err)?;
                }
            }
        }
        draw_mesh(&mut chart, &lay, &axes, Grid::Major, what)?;
        for [a, b] in &zero {
            pa.draw(&PathElement::new(
                vec![(px(a.0), py(a.1)), (px(b.0), py(b.1))],
                BLACK.stroke_width(2),
            ))
            .map_err(&err)?;
        }
        for (slot, segs) in &level_lines {
            let c = LEVEL_COLORS[slot % LEVEL_COLORS.len()];
            for [a, b] in segs {
                pa.draw(&DashedPathElement::new(
                    vec![(px(a.0), py(a.1)), (px(b.0), py(b.1))],
                    3,
                    2,
                    c.stroke_width(2),
                ))
                .map_err(&err)?;
            }
        }
        for s in &map.overlay {
            let color = palette(s.color);
            for run in finite_runs(&s.x, &s.y) {
                let pts: Vec<(f64, f64)> = run.iter().map(|&(x, y)| (px(x), py(y))).collect();
                if pts.len() == 1 {
                    pa.draw(&Circle::new(pts[0], 3, color.filled()))
                        .map_err(&err)?;
                } else if s.dashed {
                    pa.draw(&DashedPathElement::new(pts, 8, 5, color.stroke_width(2)))
                        .map_err(&err)?;
                } else {
                    pa.draw(&PathElement::new(pts, color.stroke_width(2)))
                        .map_err(&err)?;
                }
            }
        }
        if ex.is_empty() || ey.is_empty() {
            frame::draw_note(&main, &chart, "no data", what)?;
        } else if map.values.iter().flatten().all(|v| !v.is_finite()) {
            frame::draw_note(&main, &chart, "no finite values", what)?;
        }
        legend.draw(&main, &chart, outside.is_some(), what)?;
        draw_colour_bar(&bar, &lay, &scale, &map.value_label, what)
    }
}

/// Width of the colour bar strip: bar, tick labels and description.
fn colour_bar_width<DB: DrawingBackend>(
    area: &DrawingArea<DB, Shift>,
    scale: &Scale,
    label: &str,
) -> u32 {
    let label_w = bar_ticks(scale)
        .iter()
        .map(|v| {
            area.estimate_text_size(
                &tick_label(*v, scale.lo, scale.hi, BAR_TICKS),
                &font(frame::TICK_SIZE).into(),
            )
            .map(|s| s.0)
            .unwrap_or(40)
        })
        .max()
        .unwrap_or(40);
    let desc = if label.is_empty() { 0 } else { BAR_DESC };
    BAR_LEFT + BAR_W + 10 + label_w + 8 + desc
}

/// Maximum number of colour bar ticks.
const BAR_TICKS: usize = 8;
/// Gap left of the bar.
const BAR_LEFT: u32 = 8;
/// Width of the bar itself.
const BAR_W: u32 = 22;

/// Width of the strip for the bar's description (rotated text).
const BAR_DESC: u32 = 24;

/// The tick values of the colour bar.
fn bar_ticks(scale: &Scale) -> Vec<f64> {
    RangedCoordf64::from(scale.lo..scale.hi).key_points(BAR_TICKS)
}

/// Draw the colour bar in `bar`, aligned vertically with the main plot of layout `lay`.
fn draw_colour_bar<DB: DrawingBackend>(
    bar: &DrawingArea<DB, Shift>,
    lay: &frame::Layout,
    scale: &Scale,
    label: &str,
    what: &str,
) -> Result<()> {
    let err = draw_err(what);
    let (w, _) = bar.dim_in_pixel();
    let right = w.saturating_sub(BAR_LEFT + BAR_W);
    let mut chart = ChartBuilder::on(bar)
        .margin_top(lay.margin)
        .margin_bottom(lay.margin + lay.x_area)
        .margin_left(BAR_LEFT)
        .right_y_label_area_size(right)
        .build_cartesian_2d(0.0..1.0, scale.lo..scale.hi)
        .map_err(&err)?;
    let steps = 128;
    let pa = chart.plotting_area().clone();
    for k in 0..steps {
        let a = scale.lo + (scale.hi - scale.lo) * k as f64 / steps as f64;
        let b = scale.lo + (scale.hi - scale.lo) * (k + 1) as f64 / steps as f64;
        let mid = 0.5 * (a + b);
        pa.draw(&Rectangle::new(
            [(0.0, a), (1.0, b)],
            scale.color(mid).filled(),
        ))
        .map_err(&err)?;
    }
    pa.draw(&Rectangle::new(
        [(0.0, scale.lo), (1.0, scale.hi)],
        BLACK.mix(0.6),
    ))
    .map_err(&err)?;
    let (lo, hi) = (scale.lo, scale.hi);
    let fy = move |v: &f64| tick_label(*v, lo, hi, BAR_TICKS);
    chart
        .configure_mesh()
        .disable_x_mesh()
        .disable_y_mesh()
        .disable_x_axis()
        .set_all_tick_mark_size(5)
        .y_labels(BAR_TICKS)
        .y_label_formatter(&fy)
        .label_style(font(frame::TICK_SIZE))
        .draw()
        .map_err(&err)?;
    if label.is_empty() {
        return Ok(());
    }
    // The description reads upwards along the right edge, like the main y axis description
    // (plotters' own right-hand description is drawn outside the area by the bitmap backend).
    let (xr, _) = bar.get_pixel_range();
    let (_, yr) = pa.get_pixel_range();
    let style = font(frame::DESC_SIZE)
        .color(&BLACK)
        .transform(FontTransform::Rotate270)
        .pos(Pos::new(HPos::Center, VPos::Top));
    bar.use_screen_coord()
        .draw(&Text::new(
            label,
            (xr.end - BAR_DESC as i32, (yr.start + yr.end) / 2),
            style,
        ))
        .map_err(&err)
}

/// Render a heat map with its colour bar (labelled `value_label`) as SVG text bytes or PNG
/// bytes of `width`×`height` pixels.
///
/// An empty map (no x or no y) renders as empty axes marked "no data". Errors:
/// [`Error::Input`] when `values` does not have one row per `y` and one entry per `x`, when
/// `x` or `y` is not finite and strictly monotonic, for an overlay series whose lengths
/// differ, or for a bad image size; [`Error::Io`] if drawing or encoding fails.
pub fn render_heatmap(map: &HeatMap, format: Format, width: u32, height: u32) -> Result<Vec<u8>> {
    let what = format!("heat map '{}'", map.title);
    render(
        format,
        width,
        height,
        &what,
        &HeatPainter { map, what: &what },
    )
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::plot::test_util::{assert_has_text, png_size, svg_text};

    fn det_map() -> HeatMap {
        let x: Vec<f64> = (0..30).map(|i| -0.3 + i as f64 * 0.02).collect();
        let y: Vec<f64> = (0..20).map(|i| 0.2 + i as f64 * 0.01).collect();
        let values = y
            .iter()
            .map(|&yy| {
                x.iter()
                    .map(|&xx| {
                        if xx > 0.25 && yy > 0.37 {
                            f64::NAN
                        } else {
                            xx * xx - (yy - 0.3)
                        }
                    })
                    .collect()
            })
            .collect();
        HeatMap {
            title: "det Phi_x over the workspace".into(),
            x_label: "x [m]".into(),
            y_label: "z [m]".into(),
            x,
            y,
            values,
            value_label: "det Phi_x [m^3]".into(),
            diverging: true,
            overlay: vec![Series {
                label: "exercise path".into(),
                x: vec![-0.2, 0.0, 0.2],
                y: vec![0.25, 0.3, 0.35],
                color: 6,
                dashed: false,
            }],
            contour_zero: true,
            levels: vec![],
        }
    }

    #[test]
    fn threshold_levels_are_drawn_where_crossed_and_listed_once() {
        let mut map = det_map();
        map.levels = [-0.05, 0.05]
            .map(|v| Level {
                value: v,
                label: "|det| = 0.05".into(),
            })
            .to_vec();
        map.levels.push(Level {
            value: 99.0,
            label: "never reached".into(),
        });
        let svg = svg_text(render_heatmap(&map, Format::Svg, 900, 600).unwrap());
        assert_eq!(
            svg.matches(">\n|det| = 0.05\n<").count() + svg.matches(">|det| = 0.05<").count(),
            1,
            "one legend entry"
        );
        assert!(
            !svg.contains("never reached"),
            "a level the data never crosses is not listed"
        );
        let plain = svg_text(render_heatmap(&det_map(), Format::Svg, 900, 600).unwrap());
        assert!(svg.len() > plain.len(), "the contour segments are drawn");
    }

    #[test]
    fn svg_heatmap_has_labels_colour_bar_and_legend() {
        let svg = svg_text(render_heatmap(&det_map(), Format::Svg, 900, 600).unwrap());
        for s in [
            "det Phi_x over the workspace",
            "x [m]",
            "z [m]",
            "det Phi_x [m^3]",
            "exercise path",
            UNDEFINED_LABEL,
            ZERO_LABEL,
        ] {
            assert_has_text(&svg, s);
        }
        assert!(svg.contains("fill=\"#B9B9B9\""), "grey NaN cells");
    }

    #[test]
    fn png_heatmap_has_requested_size() {
        let png = render_heatmap(&det_map(), Format::Png, 700, 500).unwrap();
        assert_eq!(png_size(&png), (700, 500));
    }

    #[test]
    fn sequential_map_and_unicode() {
        let map = HeatMap {
            title: "Condition number κ over θ, φ".into(),
            x_label: "θ [°]".into(),
            y_label: "φ [°]".into(),
            x: vec![0.0, 10.0, 20.0],
            y: vec![5.0, 15.0],
            values: vec![vec![1.0, 2.0, 3.0], vec![4.0, 5.0, 60.0]],
            value_label: "κ [-]".into(),
            diverging: false,
            ..Default::default()
        };
        let svg = svg_text(render_heatmap(&map, Format::Svg, 600, 400).unwrap());
        assert_has_text(&svg, "Condition number κ over θ, φ");
        assert_has_text(&svg, "θ [°]");
        assert_has_text(&svg, "κ [-]");
    }

    #[test]
    fn degenerate_maps_render() {
        let base = HeatMap {
            title: "t".into(),
            x_label: "x".into(),
            y_label: "y".into(),
            value_label: "v".into(),
            ..Default::default()
        };
        let cases = vec![
            ("empty", base.clone()),
            (
                "one cell",
                HeatMap {
                    x: vec![1.0],
                    y: vec![2.0],
                    values: vec![vec![3.0]],
                    ..base.clone()
                },
            ),
            (
                "all NaN",
                HeatMap {
                    x: vec![0.0, 1.0],
                    y: vec![0.0, 1.0],
                    values: vec![vec![f64::NAN; 2]; 2],
                    contour_zero: true,
                    ..base.clone()
                },
            ),
            (
                "constant diverging zero",
                HeatMap {
                    x: vec![0.0, 1.0],
                    y: vec![0.0],
                    values: vec![vec![0.0, 0.0]],
                    diverging: true,
                    ..base.clone()
                },
            ),
            (
                "decreasing axes, infinities",
                HeatMap {
                    x: vec![3.0, 2.0, 1.0],
                    y: vec![1.0, 0.0],
                    values: vec![vec![f64::INFINITY, 1.0, -1.0], vec![1e300, -1e300, 0.0]],
                    contour_zero: true,
                    diverging: true,
                    ..base.clone()
                },
            ),
            (
                "empty x with rows",
                HeatMap {
                    y: vec![0.0, 1.0],
                    values: vec![vec![], vec![]],
                    overlay: vec![Series {
                        label: "path".into(),
                        x: vec![0.0, f64::NAN, 1.0],
                        y: vec![0.0, 1.0, 2.0],
                        color: 0,
                        dashed: true,
                    }],
                    ..base.clone()
                },
            ),
        ];
        for (name, map) in cases {
            for f in [Format::Svg, Format::Png] {
                let out = render_heatmap(&map, f, 400, 300);
                assert!(out.is_ok(), "{name} {f:?}: {out:?}");
            }
        }
    }

    #[test]
    fn bad_maps_are_input_errors() {
        let base = HeatMap {
            title: "bad map".into(),
            x: vec![0.0, 1.0],
            y: vec![0.0, 1.0],
            values: vec![vec![1.0, 2.0], vec![3.0, 4.0]],
            ..Default::default()
        };
        let cases = vec![
            HeatMap {
                values: vec![vec![1.0, 2.0]],
                ..base.clone()
            },
            HeatMap {
                values: vec![vec![1.0, 2.0], vec![3.0]],
                ..base.clone()
            },
            HeatMap {
                x: vec![0.0, 0.0],
                ..base.clone()
            },
            HeatMap {
                x: vec![0.0, 2.0, 1.0],
                values: vec![vec![1.0; 3]; 2],
                ..base.clone()
            },
            HeatMap {
                y: vec![0.0, f64::NAN],
                ..base.clone()
            },
            HeatMap {
                x: vec![-f64::MAX, f64::MAX],
                ..base.clone()
            },
        ];
        for (i, map) in cases.into_iter().enumerate() {
            match render_heatmap(&map, Format::Svg, 400, 300) {
                Err(Error::Input(m)) => assert!(m.contains("bad map"), "{m}"),
                other => panic!("case {i}: unexpected {other:?}"),
            }
        }
    }

    #[test]
    fn colour_maps() {
        let d = Scale {
            lo: -2.0,
            hi: 2.0,
            diverging: true,
        };
        assert_eq!(d.color(0.0), RGBColor(250, 250, 250));
        assert_eq!(d.color(-2.0), RGBColor(40, 90, 170));
        assert_eq!(d.color(5.0), RGBColor(180, 30, 40));
        assert_eq!(d.color(f64::NAN), UNDEFINED);
        let s = Scale {
            lo: 0.0,
            hi: 1.0,
            diverging: false,
        };
        assert_eq!(s.color(0.0), RGBColor(70, 10, 90));
        assert_eq!(s.color(1.0), RGBColor(250, 230, 40));
    }

    #[test]
    fn edges_and_sign_changes() {
        assert_eq!(
            edges(&[0.0, 1.0, 3.0], "x", "m").unwrap(),
            vec![-0.5, 0.5, 2.0, 4.0]
        );
        assert_eq!(edges(&[2.0, 1.0], "x", "m").unwrap(), vec![2.5, 1.5, 0.5]);
        assert!(edges(&[], "x", "m").unwrap().is_empty());
        let e = edges(&[0.0], "x", "m").unwrap();
        assert!(e[0] < 0.0 && e[1] > 0.0);
        let v = vec![vec![1.0, -1.0], vec![1.0, f64::NAN]];
        let segs = sign_changes(&v, &[0.0, 1.0, 2.0], &[0.0, 1.0, 2.0]);
        assert_eq!(segs, vec![[(1.0, 0.0), (1.0, 1.0)]]);
    }
}
