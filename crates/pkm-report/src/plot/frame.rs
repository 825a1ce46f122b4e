//! Shared plumbing: axis ranges, tick labels, the chart frame (title, axes, grid) and the legend.

use super::draw_err;
use pkm_core::error::{Error, Result};
use plotters::coord::types::RangedCoordf64;
use plotters::coord::Shift;
use plotters::prelude::*;
use plotters::style::text_anchor::{HPos, Pos, VPos};

/// Magnitude beyond which values are clamped, so that spans and pixel maths stay finite.
pub(crate) const LIMIT: f64 = 1e300;

/// Font size (pixels) of a figure's title.
pub(crate) const TITLE_SIZE: f64 = 20.0;
/// Font size of a panel's own title on a multi-panel figure.
pub(crate) const PANEL_TITLE_SIZE: f64 = 16.0;
/// Font size of axis descriptions.
pub(crate) const DESC_SIZE: f64 = 14.0;
/// Font size of tick labels.
pub(crate) const TICK_SIZE: f64 = 12.0;
/// Font size of legend entries.
pub(crate) const LEGEND_SIZE: f64 = 12.0;

/// Smallest plotting area (pixels) that a chart accepts.
const MIN_PLOT_W: i64 = 40;
/// Smallest plotting area height (pixels) that a chart accepts.
const MIN_PLOT_H: i64 = 30;

/// The cartesian chart type used by every plot.
pub(crate) type Chart<'a, DB> = ChartContext<'a, DB, Cartesian2d<RangedCoordf64, RangedCoordf64>>;

/// Running minimum and maximum of the finite values seen.
#[derive(Debug, Clone, Copy, PartialEq)]
pub(crate) struct Extent {
    /// Smallest finite value seen (`+inf` while empty).
    pub lo: f64,
    /// Largest finite value seen (`-inf` while empty).
    pub hi: f64,
}

impl Extent {
    /// No value yet.
    pub fn empty() -> Extent {
        Extent {
            lo: f64::INFINITY,
            hi: f64::NEG_INFINITY,
        }
    }

    /// Take `v` into account if it is finite (clamped to ±[`LIMIT`]).
    pub fn add(&mut self, v: f64) {
        if v.is_finite() {
            let v = v.clamp(-LIMIT, LIMIT);
            self.lo = self.lo.min(v);
            self.hi = self.hi.max(v);
        }
    }

    /// Whether no finite value was seen.
    pub fn is_empty(&self) -> bool {
        self.lo > self.hi
    }

    /// The same extent with both ends clamped into `[lo, hi]` (empty stays empty).
    pub fn clamped(&self, lo: f64, hi: f64) -> Extent {
        if self.is_empty() {
            return *self;
        }
        Extent {
            lo: self.lo.clamp(lo, hi),
            hi: self.hi.clamp(lo, hi),
        }
    }

    /// A view range: the extent widened by `pad` of its span on each side; `(0, 1)` when empty;
    /// a small non-zero span around the value when (nearly) constant.
    pub fn view(&self, pad: f64) -> (f64, f64) {
        if self.is_empty() {
            return (0.0, 1.0);
        }
        let (lo, hi) = (self.lo, self.hi);
        let mag = lo.abs().max(hi.abs());
        let span = hi - lo;
        if span <= mag * 1e-9 {
            let c = 0.5 * (lo + hi);
            let half = if c.abs() < 1e-280 {
                0.05
            } else {
                c.abs() * 0.05
            };
            return (c - half, c + half);
        }
        let d = span * pad;
        (lo - d, hi + d)
    }
}

/// Clamp a value into `[lo, hi]`.
pub(crate) fn clamp(v: f64, (lo, hi): (f64, f64)) -> f64 {
    v.clamp(lo, hi)
}

/// Split parallel coordinate lists into runs of consecutive finite points.
pub(crate) fn finite_runs(x: &[f64], y: &[f64]) -> Vec<Vec<(f64, f64)>> {
    let mut runs = Vec::new();
    let mut current = Vec::new();
    for (&xi, &yi) in x.iter().zip(y) {
        if xi.is_finite() && yi.is_finite() {
            current.push((xi, yi));
        } else if !current.is_empty() {
            runs.push(std::mem::take(&mut current));
        }
    }
    if !current.is_empty() {
        runs.push(current);
    }
    runs
}

/// Same as [`finite_runs`] for a list of points.
pub(crate) fn finite_point_runs(points: &[(f64, f64)]) -> Vec<Vec<(f64, f64)>> {
    let (x, y): (Vec<f64>, Vec<f64>) = points.iter().copied().unzip();
    finite_runs(&x, &y)
}

/// Remove trailing zeros (and a trailing point) from a decimal number's text.
fn trim_decimal(s: &str) -> String {
    if !s.contains('.') {
        return s.to_string();
    }
    let t = s.trim_end_matches('0').trim_end_matches('.');
    t.to_string()
}

/// The text of tick value `v` on an axis spanning `lo..hi` with at most `n` ticks.
///
/// Decimals follow the tick step (so 0.30000000000000004 reads "0.3"); very large or very
/// small magnitudes use scientific notation ("1.5e9").
pub(crate) fn tick_label(v: f64, lo: f64, hi: f64, n: usize) -> String {
    if !v.is_finite() {
        return format!("{v}");
    }
    let span = (hi - lo).abs();
    let mag = lo.abs().max(hi.abs());
    // At most n ticks over the span means a step above span / (n + 1).
    let step = span / (n + 1) as f64;
    if step.is_nan() || step <= 0.0 || step.is_infinite() {
        return trim_decimal(&format!("{v:.3}"));
    }
    let step_exp = step.log10().floor();
    if v.abs() < step * 1e-6 {
        return "0".to_string();
    }
    if !(1e-3..1e5).contains(&mag) {
        let decimals = (mag.log10().floor() - step_exp).clamp(0.0, 8.0) as usize;
        let s = format!("{v:.decimals$e}");
        match s.split_once('e') {
            Some((mant, exp)) => format!("{}e{exp}", trim_decimal(mant)),
            None => s,
        }
    } else {
        let decimals = (-step_exp).clamp(0.0, 12.0) as usize;
        let s = trim_decimal(&format!("{v:.decimals$}"));
        if s == "-0" {
            "0".to_string()
        } else {
            s
        }
    }
}

/// A font of the registered family.
pub(crate) fn font(size: f64) -> FontDesc<'static> {
    FontDesc::new(FontFamily::SansSerif, size, FontStyle::Normal)
}

/// A bold font of the registered family.
pub(crate) fn bold_font(size: f64) -> FontDesc<'static> {
    FontDesc::new(FontFamily::SansSerif, size, FontStyle::Bold)
}

/// Text extent in pixels, 0×0 when it cannot be measured.
fn text_size<DB: DrawingBackend>(
    area: &DrawingArea<DB, Shift>,
    text: &str,
    size: f64,
) -> (u32, u32) {
    if text.is_empty() {
        return (0, 0);
    }
    area.estimate_text_size(text, &font(size).into())
        .unwrap_or((0, 0))
}

/// Draw `title` centred at the top of `area` and return the area below it.
///
/// An empty title leaves the area unchanged. An area too small for the title (plus a chart
/// below it) is an input error naming `what`.
pub(crate) fn titled<DB: DrawingBackend>(
    area: &DrawingArea<DB, Shift>,
    title: &str,
    size: f64,
    what: &str,
) -> Result<DrawingArea<DB, Shift>> {
    if title.trim().is_empty() {
        return Ok(area.clone());
    }
    let style = bold_font(size).color(&BLACK);
    let (_, text_h) = area
        .estimate_text_size(title, &style)
        .map_err(draw_err(what))?;
    let (_, h) = area.dim_in_pixel();
    if i64::from(text_h) + 10 + MIN_PLOT_H + 20 > i64::from(h) {
        return Err(too_small(what, area));
    }
    area.titled(title, style).map_err(draw_err(what))
}

/// The error for an area without room for a chart.
pub(crate) fn too_small<DB: DrawingBackend>(what: &str, area: &DrawingArea<DB, Shift>) -> Error {
    let (w, h) = area.dim_in_pixel();
    Error::input(format!(
        "{what}: a {w}x{h} px area leaves no room for the chart; make the image larger"
    ))
}

/// What the frame of a chart shows: axis descriptions and view ranges.
#[derive(Debug, Clone)]
pub(crate) struct Axes<'s> {
    /// Description of the x axis (with its unit).
    pub x_label: &'s str,
    /// Description of the y axis (with its unit).
    pub y_label: &'s str,
    /// View range of x.
    pub x: (f64, f64),
    /// View range of y.
    pub y: (f64, f64),
}

/// Pixel layout of a chart inside its area, decided before building it.
#[derive(Debug, Clone, Copy, PartialEq)]
pub(crate) struct Layout {
    /// Margin on the top, bottom and left.
    pub margin: u32,
    /// Margin on the right (room for an outside legend, or a colour bar).
    pub right: u32,
    /// Height of the x label area (tick labels and description).
    pub x_area: u32,
    /// Width of the y label area (tick labels and description).
    pub y_area: u32,
    /// Plotting area width in pixels.
    pub plot_w: i64,
    /// Plotting area height in pixels.
    pub plot_h: i64,
    /// Maximum number of x tick labels.
    pub n_x: usize,
    /// Maximum number of y tick labels.
    pub n_y: usize,
}

/// Tick values that the mesh will label on `range` with at most `n` ticks.
fn key_points(range: (f64, f64), n: usize) -> Vec<f64> {
    RangedCoordf64::from(range.0..range.1).key_points(n)
}

/// Decide the layout of a chart with `axes` on `area`, keeping `right` pixels free on the
/// right. `min_y_area` is a lower bound for the y label area (used to keep two passes stable).
pub(crate) fn layout<DB: DrawingBackend>(
    area: &DrawingArea<DB, Shift>,
    axes: &Axes,
    right: u32,
    min_y_area: u32,
    what: &str,
) -> Result<Layout> {
    let (w, h) = area.dim_in_pixel();
    let (w, h) = (i64::from(w), i64::from(h));
    let margin = 10u32;
    let tick_h = i64::from(text_size(area, "0.5", TICK_SIZE).1.max(12));
    let desc_h = i64::from(text_size(area, "Xy", DESC_SIZE).1.max(14));
    let x_desc = if axes.x_label.is_empty() {
        0
    } else {
        desc_h + 2
    };
    let y_desc = if axes.y_label.is_empty() {
        0
    } else {
        desc_h + 8
    };
    // Tick marks and the gap to their labels take 10 px.
    let x_area = 10 + tick_h + 4 + x_desc;
    let plot_h = h - 2 * i64::from(margin) - x_area;
    if plot_h < MIN_PLOT_H {
        return Err(too_small(what, area));
    }
    let n_y = (plot_h / 30).clamp(3, 12) as usize;
    let label_w = key_points(axes.y, n_y)
        .iter()
        .map(|v| i64::from(text_size(area, &tick_label(*v, axes.y.0, axes.y.1, n_y), TICK_SIZE).0))
        .max()
        .unwrap_or(0);
    let y_area = (10 + label_w + 6 + y_desc).max(i64::from(min_y_area));
    let plot_w = w - i64::from(margin) - i64::from(right) - y_area;
    if plot_w < MIN_PLOT_W {
        return Err(too_small(what, area));
    }
    // Estimate the widest x label to keep x ticks from overlapping.
    let probe = key_points(axes.x, 10)
        .iter()
        .map(|v| i64::from(text_size(area, &tick_label(*v, axes.x.0, axes.x.1, 10), TICK_SIZE).0))
        .max()
        .unwrap_or(30)
        .max(20);
    let n_x = (plot_w / (probe + 24)).clamp(2, 10) as usize;
    Ok(Layout {
        margin,
        right,
        x_area: x_area as u32,
        y_area: y_area as u32,
        plot_w,
        plot_h,
        n_x,
        n_y,
    })
}

/// Which grid lines to draw.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub(crate) enum Grid {
    /// Major and minor grid lines.
    Full,
    /// Major grid lines only (over filled cells, where minor lines would be noise).
    Major,
}

/// Build the chart with `layout` on `area` and draw its axes, tick labels, descriptions and
/// grid.
pub(crate) fn build_chart<'a, DB: DrawingBackend>(
    area: &DrawingArea<DB, Shift>,
    layout: &Layout,
    axes: &Axes,
    what: &str,
) -> Result<Chart<'a, DB>> {
    let chart = ChartBuilder::on(area)
        .margin_top(layout.margin)
        .margin_bottom(layout.margin)
        .margin_left(layout.margin)
        .margin_right(layout.right)
        .x_label_area_size(layout.x_area)
        .y_label_area_size(layout.y_area)
        .build_cartesian_2d(axes.x.0..axes.x.1, axes.y.0..axes.y.1)
        .map_err(draw_err(what))?;
    Ok(chart)
}

/// Draw the axes, tick labels, descriptions and grid of `chart`.
pub(crate) fn draw_mesh<DB: DrawingBackend>(
    chart: &mut Chart<'_, DB>,
    layout: &Layout,
    axes: &Axes,
    grid: Grid,
    what: &str,
) -> Result<()> {
    let (x0, x1, nx) = (axes.x.0, axes.x.1, layout.n_x);
    let (y0, y1, ny) = (axes.y.0, axes.y.1, layout.n_y);
    let fx = move |v: &f64| tick_label(*v, x0, x1, nx);
    let fy = move |v: &f64| tick_label(*v, y0, y1, ny);
    let mut mesh = chart.configure_mesh();
    mesh.max_light_lines(match grid {
        Grid::Full => 2,
        Grid::Major => 0,
    });
    mesh.set_all_tick_mark_size(5)
        .x_labels(nx)
        .y_labels(ny)
        .x_label_formatter(&fx)
        .y_label_formatter(&fy)
        .label_style(font(TICK_SIZE))
        .axis_desc_style(font(DESC_SIZE))
        .bold_line_style(BLACK.mix(0.18))
        .light_line_style(BLACK.mix(0.06));
    if !axes.x_label.is_empty() {
        mesh.x_desc(axes.x_label);
    }
    if !axes.y_label.is_empty() {
        mesh.y_desc(axes.y_label);
    }
    mesh.draw().map_err(draw_err(what))
}

/// How a legend entry is drawn.
#[derive(Debug, Clone, Copy, PartialEq)]
pub(crate) enum Glyph {
    /// A short line.
    Line {
        /// Line colour.
        color: RGBColor,
        /// Dashed rather than solid.
        dashed: bool,
        /// Stroke width in pixels.
        width: u32,
    },
    /// A filled box with an optional edge colour.
    Fill {
        /// Fill colour (usually translucent).
        color: RGBAColor,
        /// Edge colour, if the element has drawn edges.
        edge: Option<RGBColor>,
    },
    /// A triangle pointing up or down (a clipped value).
    Clip {
        /// Marker colour.
        color: RGBColor,
    },
    /// A circle.
    Dot {
        /// Circle colour.
        color: RGBColor,
        /// Filled rather than outlined.
        filled: bool,
    },
}

/// Legend entries, one per distinct non-empty label, in order of first appearance.
#[derive(Debug, Clone, Default, PartialEq)]
pub(crate) struct Legend {
    items: Vec<(String, Glyph)>,
}

/// Height of one legend row, in pixels.
const ROW_H: i32 = 18;
/// Width of the glyph column of the legend, in pixels.
const GLYPH_W: i32 = 26;

impl Legend {
    /// Add an entry unless the label is blank or already present.
    pub fn push(&mut self, label: &str, glyph: Glyph) {
        if label.trim().is_empty() || self.items.iter().any(|(l, _)| l == label) {
            return;
        }
        self.items.push((label.to_string(), glyph));
    }

    /// Whether there is nothing to show.
    pub fn is_empty(&self) -> bool {
        self.items.is_empty()
    }

    /// The labels, in order.
    #[cfg(test)]
    pub fn labels(&self) -> Vec<&str> {
        self.items.iter().map(|(l, _)| l.as_str()).collect()
    }

    /// Pixel size of the legend box.
    pub fn size<DB: DrawingBackend>(&self, area: &DrawingArea<DB, Shift>) -> (u32, u32) {
        if self.is_empty() {
            return (0, 0);
        }
        let text_w = self
            .items
            .iter()
            .map(|(l, _)| text_size(area, l, LEGEND_SIZE).0)
            .max()
            .unwrap_or(0);
        let w = 8 + GLYPH_W as u32 + 6 + text_w + 8;
        let h = 6 + ROW_H as u32 * self.items.len() as u32 + 4;
        (w, h)
    }

    /// Room to reserve on the right of a chart of `area` for an outside legend, or `None`
    /// when the legend is too wide and goes inside the plotting area instead.
    pub fn outside_room<DB: DrawingBackend>(&self, area: &DrawingArea<DB, Shift>) -> Option<u32> {
        if self.is_empty() {
            return None;
        }
        let (w, _) = self.size(area);
        let (area_w, _) = area.dim_in_pixel();
        if f64::from(w + 16) <= 0.34 * f64::from(area_w) {
            Some(w + 16)
        } else {
            None
        }
    }

    /// Draw the legend next to the plotting area of `chart`: just right of it when `outside`,
    /// else in its upper-right corner.
    pub fn draw<DB: DrawingBackend>(
        &self,
        area: &DrawingArea<DB, Shift>,
        chart: &Chart<'_, DB>,
        outside: bool,
        what: &str,
    ) -> Result<()> {
        self.draw_avoiding(area, chart, outside, &[], what)
    }

    /// [`Legend::draw`], but inside the plotting area in the corner that covers the fewest of
    /// `data` (data coordinates), the upper right on a tie.
    pub fn draw_avoiding<DB: DrawingBackend>(
        &self,
        area: &DrawingArea<DB, Shift>,
        chart: &Chart<'_, DB>,
        outside: bool,
        data: &[(f64, f64)],
        what: &str,
    ) -> Result<()> {
        if self.is_empty() {
            return Ok(());
        }
        let (w, h) = self.size(area);
        let (w, h) = (w as i32, h as i32);
        let (xr, yr) = chart.plotting_area().get_pixel_range();
        if outside {
            return self.draw_at(area, (xr.end + 8, yr.start), (w, h), what);
        }
        let corners = [
            (xr.end - w - 6, yr.start + 6),
            (xr.start + 6, yr.start + 6),
            (xr.end - w - 6, yr.end - h - 6),
            (xr.start + 6, yr.end - h - 6),
        ];
        let pixels: Vec<(i32, i32)> = data.iter().map(|p| chart.backend_coord(p)).collect();
        let covered = |(x, y): (i32, i32)| {
            pixels
                .iter()
                .filter(|(px, py)| *px >= x && *px <= x + w && *py >= y && *py <= y + h)
                .count()
        };
        let best = corners
            .iter()
            .copied()
            .min_by_key(|c| covered(*c))
            .unwrap_or(corners[0]);
        self.draw_at(area, best, (w, h), what)
    }

    /// Draw the legend at the upper-left corner of `area` (inset by a few pixels).
    pub fn draw_in<DB: DrawingBackend>(
        &self,
        area: &DrawingArea<DB, Shift>,
        what: &str,
    ) -> Result<()> {
        if self.is_empty() {
            return Ok(());
        }
        let (w, h) = self.size(area);
        let (xr, yr) = area.get_pixel_range();
        self.draw_at(
            area,
            (xr.start + 4, yr.start + 8),
            (w as i32, h as i32),
            what,
        )
    }

    /// Draw the legend box with its upper-left corner at absolute pixel `(x, y)`.
    fn draw_at<DB: DrawingBackend>(
        &self,
        area: &DrawingArea<DB, Shift>,
        (x, y): (i32, i32),
        (w, h): (i32, i32),
        what: &str,
    ) -> Result<()> {
        let screen = area.use_screen_coord();
        let err = draw_err(what);
        screen
            .draw(&Rectangle::new(
                [(x, y), (x + w, y + h)],
                WHITE.mix(0.88).filled(),
            ))
            .map_err(&err)?;
        screen
            .draw(&Rectangle::new([(x, y), (x + w, y + h)], BLACK.mix(0.5)))
            .map_err(&err)?;
        let style = font(LEGEND_SIZE)
            .color(&BLACK)
            .pos(Pos::new(HPos::Left, VPos::Center));
        for (i, (label, glyph)) in self.items.iter().enumerate() {
            let cy = y + 6 + ROW_H * i as i32 + ROW_H / 2;
            let gx = x + 8;
            match *glyph {
                Glyph::Line {
                    color,
                    dashed,
                    width,
                } => {
                    let st = color.stroke_width(width.clamp(1, 4));
                    if dashed {
                        for k in 0..3 {
                            let a = gx + k * 10;
                            screen
                                .draw(&PathElement::new(vec![(a, cy), (a + 6, cy)], st))
                                .map_err(&err)?;
                        }
                    } else {
                        screen
                            .draw(&PathElement::new(vec![(gx, cy), (gx + GLYPH_W, cy)], st))
                            .map_err(&err)?;
                    }
                }
                Glyph::Fill { color, edge } => {
                    screen
                        .draw(&Rectangle::new(
                            [(gx, cy - 6), (gx + GLYPH_W, cy + 6)],
                            color.filled(),
                        ))
                        .map_err(&err)?;
                    if let Some(edge) = edge {
                        screen
                            .draw(&Rectangle::new(
                                [(gx, cy - 6), (gx + GLYPH_W, cy + 6)],
                                edge,
                            ))
                            .map_err(&err)?;
                    }
                }
                Glyph::Clip { color } => {
                    let c = gx + GLYPH_W / 2;
                    screen
                        .draw(&Polygon::new(
                            vec![(c - 5, cy + 4), (c + 5, cy + 4), (c, cy - 5)],
                            color.filled(),
                        ))
                        .map_err(&err)?;
                }
                Glyph::Dot { color, filled } => {
                    let st = if filled {
                        color.filled()
                    } else {
                        color.stroke_width(2)
                    };
                    screen
                        .draw(&Circle::new((gx + GLYPH_W / 2, cy), 5, st))
                        .map_err(&err)?;
                }
            }
            screen
                .draw(&Text::new(
                    label.as_str(),
                    (gx + GLYPH_W + 6, cy),
                    style.clone(),
                ))
                .map_err(&err)?;
        }
        Ok(())
    }
}

/// Draw `text` (grey, centred) in the middle of the plotting area, e.g. "no data".
pub(crate) fn draw_note<DB: DrawingBackend>(
    area: &DrawingArea<DB, Shift>,
    chart: &Chart<'_, DB>,
    text: &str,
    what: &str,
) -> Result<()> {
    let (xr, yr) = chart.plotting_area().get_pixel_range();
    let style = font(DESC_SIZE)
        .color(&BLACK.mix(0.55))
        .pos(Pos::new(HPos::Center, VPos::Center));
    area.use_screen_coord()
        .draw(&Text::new(
            text,
            ((xr.start + xr.end) / 2, (yr.start + yr.end) / 2),
            style,
        ))
        .map_err(draw_err(what))
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn extent_views() {
        let mut e = Extent::empty();
        assert!(e.is_empty());
        assert_eq!(e.view(0.05), (0.0, 1.0));
        e.add(f64::NAN);
        e.add(f64::INFINITY);
        assert!(e.is_empty());
        e.add(2.0);
        let (lo, hi) = e.view(0.05);
        assert!(lo < 2.0 && hi > 2.0 && hi - lo > 0.0);
        e.add(4.0);
        let (lo, hi) = e.view(0.05);
        assert!((lo - 1.9).abs() < 1e-12 && (hi - 4.1).abs() < 1e-12);
        let mut z = Extent::empty();
        z.add(0.0);
        assert_eq!(z.view(0.05), (-0.05, 0.05));
        let mut huge = Extent::empty();
        huge.add(-f64::MAX);
        huge.add(f64::MAX);
        let (lo, hi) = huge.view(0.05);
        assert!((hi - lo).is_finite() && hi > lo);
    }

    #[test]
    fn runs_break_at_non_finite() {
        let x = [0.0, 1.0, 2.0, 3.0, 4.0, 5.0];
        let y = [1.0, f64::NAN, 2.0, 3.0, f64::INFINITY, 4.0];
        let r = finite_runs(&x, &y);
        assert_eq!(
            r,
            vec![
                vec![(0.0, 1.0)],
                vec![(2.0, 2.0), (3.0, 3.0)],
                vec![(5.0, 4.0)]
            ]
        );
        assert!(finite_runs(&[], &[]).is_empty());
        assert!(finite_runs(&[f64::NAN], &[1.0]).is_empty());
    }

    #[test]
    fn tick_labels_are_short() {
        assert_eq!(tick_label(0.30000000000000004, 0.0, 1.0, 10), "0.3");
        assert_eq!(tick_label(2.0, 0.0, 10.0, 10), "2");
        assert_eq!(tick_label(-0.0, -1.0, 1.0, 10), "0");
        assert_eq!(tick_label(1e-17, -1.0, 1.0, 10), "0");
        assert_eq!(tick_label(1.5e9, 0.0, 2e9, 10), "1.5e9");
        assert_eq!(tick_label(1e12, 0.0, 1e12, 10), "1e12");
        assert_eq!(tick_label(0.00025, 0.0, 0.0005, 5), "2.5e-4");
        assert_eq!(tick_label(45.0, 0.0, 90.0, 10), "45");
        assert_eq!(tick_label(0.125, 0.1, 0.15, 5), "0.125");
        assert_eq!(tick_label(1.0, 1.0, 1.0, 5), "1");
    }

    #[test]
    fn legend_dedups_and_skips_blank() {
        let mut l = Legend::default();
        let g = Glyph::Dot {
            color: RGBColor(0, 0, 0),
            filled: true,
        };
        l.push("a", g);
        l.push("", g);
        l.push("  ", g);
        l.push("a", g);
        l.push("b", g);
        assert_eq!(l.labels(), vec!["a", "b"]);
    }
}
