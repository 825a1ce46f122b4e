//! Geometric drawings at equal aspect ratio (robot top and side views), alone or on a sheet.

use super::frame::{
    self, build_chart, draw_mesh, finite_point_runs, font, layout, titled, Axes, Extent, Glyph,
    Grid, Layout, Legend, LIMIT,
};
use super::{draw_err, grid_shape, palette, render, Format, Paint};
use pkm_core::error::Result;
use plotters::coord::Shift;
use plotters::element::DashedPathElement;
use plotters::prelude::*;
use plotters::style::text_anchor::{HPos, Pos, VPos};

/// One element of a [`Drawing`], in data coordinates (e.g. metres).
#[derive(Debug, Clone, PartialEq)]
pub enum Shape {
    /// Connected line segments (a limb, a platform outline). Non-finite points break the line.
    Polyline {
        /// The vertices, in order.
        points: Vec<(f64, f64)>,
        /// Index into [`PALETTE`](super::PALETTE); it wraps.
        color: usize,
        /// Stroke width in pixels (clamped to 1..=20).
        width: u32,
        /// Dashed rather than solid.
        dashed: bool,
        /// Legend text, if any.
        label: Option<String>,
    },
    /// A circle of fixed pixel radius (a joint, a hole).
    Circle {
        /// Centre.
        center: (f64, f64),
        /// Radius in pixels (clamped to 1..=500), so it stays visible at any scale.
        radius_px: u32,
        /// Index into [`PALETTE`](super::PALETTE); it wraps.
        color: usize,
        /// Filled disc rather than a ring.
        filled: bool,
        /// Legend text, if any.
        label: Option<String>,
    },
    /// A text annotation whose left end is centred vertically on `at`.
    Text {
        /// Anchor point.
        at: (f64, f64),
        /// The text.
        text: String,
    },
}

/// A drawing: shapes in a plane at equal aspect ratio (1 m along x is as long as 1 m along y).
#[derive(Debug, Clone, PartialEq, Default)]
pub struct Drawing {
    /// Title, drawn above the drawing.
    pub title: String,
    /// Description of the x axis, with its unit.
    pub x_label: String,
    /// Description of the y axis, with its unit.
    pub y_label: String,
    /// The shapes, drawn in order.
    pub shapes: Vec<Shape>,
}

/// Largest accepted stroke width in pixels.
const MAX_WIDTH: u32 = 20;
/// Largest accepted circle radius in pixels.
const MAX_RADIUS: u32 = 500;
/// Fraction of the larger extent added around the shapes.
const PAD: f64 = 0.06;

/// The legend entries of a drawing.
fn legend(d: &Drawing) -> Legend {
    let mut legend = Legend::default();
    for s in &d.shapes {
        match s {
            Shape::Polyline {
                color,
                width,
                dashed,
                label: Some(label),
                ..
            } => legend.push(
                label,
                Glyph::Line {
                    color: palette(*color),
                    dashed: *dashed,
                    width: (*width).clamp(1, 4),
                },
            ),
            Shape::Circle {
                color,
                filled,
                label: Some(label),
                ..
            } => legend.push(
                label,
                Glyph::Dot {
                    color: palette(*color),
                    filled: *filled,
                },
            ),
            _ => {}
        }
    }
    legend
}

/// Extents of the shapes' coordinates; with `px_size` (data units per pixel) and text widths
/// also the room that circles and texts take around their anchors.
fn extents<DB: DrawingBackend>(
    d: &Drawing,
    area: &DrawingArea<DB, Shift>,
    px_size: Option<f64>,
) -> (Extent, Extent) {
    let mut xe = Extent::empty();
    let mut ye = Extent::empty();
    let mut add = |x: f64, y: f64| {
        if x.is_finite() && y.is_finite() {
            xe.add(x);
            ye.add(y);
        }
    };
    for s in &d.shapes {
        match s {
            Shape::Polyline { points, .. } => {
                for &(x, y) in points {
                    add(x, y);
                }
            }
            Shape::Circle {
                center, radius_px, ..
            } => {
                add(center.0, center.1);
                if let Some(k) = px_size {
                    let r = f64::from((*radius_px).clamp(1, MAX_RADIUS) + 2) * k;
                    add(center.0 - r, center.1 - r);
                    add(center.0 + r, center.1 + r);
                }
            }
            Shape::Text { at, text } => {
                add(at.0, at.1);
                if let Some(k) = px_size {
                    let (w, h) = area
                        .estimate_text_size(text, &font(frame::LEGEND_SIZE).into())
                        .unwrap_or((0, 0));
                    add(at.0 + f64::from(w + 4) * k, at.1 + f64::from(h) * 0.6 * k);
                    add(at.0, at.1 - f64::from(h) * 0.6 * k);
                }
            }
        }
    }
    (xe, ye)
}

/// Data size of the padded extents: centre and (width, height); `None` when empty.
fn padded((xe, ye): (Extent, Extent)) -> Option<((f64, f64), (f64, f64))> {
    if xe.is_empty() || ye.is_empty() {
        return None;
    }
    let c = (0.5 * (xe.lo + xe.hi), 0.5 * (ye.lo + ye.hi));
    let (w, h) = (xe.hi - xe.lo, ye.hi - ye.lo);
    let big = w.max(h);
    if big <= c.0.abs().max(c.1.abs()) * 1e-9 {
        // A single point: give it a small square around it.
        let (x0, x1) = xe.view(0.0);
        let (y0, y1) = ye.view(0.0);
        let side = (x1 - x0).max(y1 - y0);
        return Some((c, (side, side)));
    }
    Some((c, (w + 2.0 * PAD * big, h + 2.0 * PAD * big)))
}

/// Data units per pixel so that `size` fits a `pw`×`ph` pixel plot.
fn px_size((w, h): (f64, f64), (pw, ph): (f64, f64)) -> f64 {
    (w / pw).max(h / ph)
}

/// View ranges centred on `c` that fill `pw`×`ph` pixels at `k` data units per pixel.
fn equal_ranges(c: (f64, f64), k: f64, (pw, ph): (f64, f64)) -> ((f64, f64), (f64, f64)) {
    let hx = (0.5 * k * pw).min(LIMIT);
    let hy = (0.5 * k * ph).min(LIMIT);
    ((c.0 - hx, c.0 + hx), (c.1 - hy, c.1 + hy))
}

/// Pixel span of the mapped plotting area (plotters maps onto `plot - 1` pixels).
fn mapped_px(lay: &Layout) -> (f64, f64) {
    (
        (lay.plot_w - 1).max(1) as f64,
        (lay.plot_h - 1).max(1) as f64,
    )
}

/// One drawing prepared for painting on its area: layout and view ranges.
struct Prepared<'d, DB: DrawingBackend> {
    drawing: &'d Drawing,
    area: DrawingArea<DB, Shift>,
    legend: Legend,
    outside: Option<u32>,
    layout: Layout,
}

impl<'d, DB: DrawingBackend> Prepared<'d, DB> {
    /// Draw the title and decide the layout of `d` on `cell`, given preliminary view ranges;
    /// with `own_legend` false the drawing's legend is left to the caller.
    fn new(cell: &Cell<'d, DB>, title_size: f64) -> Result<Self> {
        let (d, what) = (cell.drawing, cell.what.as_str());
        let legend = if cell.own_legend {
            legend(d)
        } else {
            Legend::default()
        };
        let cell = &cell.area;
        let area = titled(cell, &d.title, title_size, what)?;
        let outside = legend.outside_room(&area);
        let (xe, ye) = extents(d, &area, None);
        let axes = Axes {
            x_label: &d.x_label,
            y_label: &d.y_label,
            x: xe.view(PAD),
            y: ye.view(PAD),
        };
        let layout = layout(&area, &axes, outside.unwrap_or(14), 0, what)?;
        Ok(Prepared {
            drawing: d,
            area,
            legend,
            outside,
            layout,
        })
    }

    /// Redo the layout for the final ranges (tick labels may be wider), never narrowing the
    /// y label area.
    fn relayout(&mut self, x: (f64, f64), y: (f64, f64), what: &str) -> Result<()> {
        let axes = Axes {
            x_label: &self.drawing.x_label,
            y_label: &self.drawing.y_label,
            x,
            y,
        };
        self.layout = layout(
            &self.area,
            &axes,
            self.outside.unwrap_or(14),
            self.layout.y_area,
            what,
        )?;
        Ok(())
    }

    /// Paint the drawing with view ranges `x`, `y`; returns the pixels per data unit that the
    /// chart maps along x and along y.
    fn paint(&self, x: (f64, f64), y: (f64, f64), what: &str) -> Result<(f64, f64)> {
        let d = self.drawing;
        let axes = Axes {
            x_label: &d.x_label,
            y_label: &d.y_label,
            x,
            y,
        };
        let mut chart = build_chart(&self.area, &self.layout, &axes, what)?;
        draw_mesh(&mut chart, &self.layout, &axes, Grid::Full, what)?;
        let pa = chart.plotting_area().clone();
        let span = |r: std::ops::Range<i32>| f64::from((r.end - r.start).abs());
        let scales = (
            span(pa.get_x_axis_pixel_range()) / (x.1 - x.0),
            span(pa.get_y_axis_pixel_range()) / (y.1 - y.0),
        );
        let err = draw_err(what);
        let p = |(a, b): (f64, f64)| (a.clamp(x.0, x.1), b.clamp(y.0, y.1));
        let text_style = font(frame::LEGEND_SIZE)
            .color(&BLACK)
            .pos(Pos::new(HPos::Left, VPos::Center));
        for s in &d.shapes {
            match s {
                Shape::Polyline {
                    points,
                    color,
                    width,
                    dashed,
                    ..
                } => {
                    let style = palette(*color).stroke_width((*width).clamp(1, MAX_WIDTH));
                    for run in finite_point_runs(points) {
                        let pts: Vec<(f64, f64)> = run.into_iter().map(p).collect();
                        if pts.len() == 1 {
                            let r = (*width).clamp(1, MAX_WIDTH).max(2);
                            pa.draw(&Circle::new(pts[0], r, style.filled()))
                                .map_err(&err)?;
                        } else if *dashed {
                            let dash = 6 + 2 * style.stroke_width;
                            pa.draw(&DashedPathElement::new(pts, dash, dash * 2 / 3, style))
                                .map_err(&err)?;
                        } else {
                            pa.draw(&PathElement::new(pts, style)).map_err(&err)?;
                        }
                    }
                }
                Shape::Circle {
                    center,
                    radius_px,
                    color,
                    filled,
                    ..
                } => {
                    if !(center.0.is_finite() && center.1.is_finite()) {
                        continue;
                    }
                    let style = if *filled {
                        palette(*color).filled()
                    } else {
                        palette(*color).stroke_width(2)
                    };
                    pa.draw(&Circle::new(
                        p(*center),
                        (*radius_px).clamp(1, MAX_RADIUS),
                        style,
                    ))
                    .map_err(&err)?;
                }
                Shape::Text { at, text } => {
                    if !(at.0.is_finite() && at.1.is_finite()) || text.is_empty() {
                        continue;
                    }
                    pa.draw(&Text::new(text.as_str(), p(*at), text_style.clone()))
                        .map_err(&err)?;
                }
            }
        }
        if extents(d, &self.area, None).0.is_empty() {
            frame::draw_note(&self.area, &chart, "no shapes", what)?;
        }
        // The legend goes in the corner that hides the least: an anchor or a label weighs as
        // much as a long stretch of outline (polylines sampled along their segments).
        let mut data: Vec<(f64, f64)> = Vec::new();
        for shape in &d.shapes {
            match shape {
                Shape::Polyline { points, .. } => {
                    for w in points.windows(2) {
                        let (a, b) = (w[0], w[1]);
                        if a.0.is_finite() && a.1.is_finite() && b.0.is_finite() && b.1.is_finite()
                        {
                            data.extend((0..=8).map(|k| {
                                let f = k as f64 / 8.0;
                                (a.0 + f * (b.0 - a.0), a.1 + f * (b.1 - a.1))
                            }));
                        }
                    }
                }
                Shape::Circle { center, .. } => data.extend(std::iter::repeat_n(*center, 1000)),
                Shape::Text { at, .. } => data.extend(std::iter::repeat_n(*at, 1000)),
            }
        }
        self.legend
            .draw_avoiding(&self.area, &chart, self.outside.is_some(), &data, what)?;
        Ok(scales)
    }
}

/// A drawing to paint on an area.
struct Cell<'d, DB: DrawingBackend> {
    /// Where to paint.
    area: DrawingArea<DB, Shift>,
    /// What to paint.
    drawing: &'d Drawing,
    /// The drawing's name in error messages.
    what: String,
    /// Whether the drawing shows its own legend.
    own_legend: bool,
}

/// Lay out and paint drawings on their cells at one common scale.
///
/// All drawings share the data-per-pixel scale and the centre of the union of their extents,
/// so that equal lengths look equal across the cells and the same point sits at the same
/// place in each cell. Returns, per cell, the view ranges and the pixels per data unit that
/// its chart maps along x and y.
#[allow(clippy::type_complexity)]
fn paint_common_scale<DB: DrawingBackend>(
    cells: &[Cell<'_, DB>],
    title_size: f64,
) -> Result<Vec<(((f64, f64), (f64, f64)), (f64, f64))>> {
    let mut prepared = Vec::with_capacity(cells.len());
    for cell in cells {
        prepared.push(Prepared::new(cell, title_size)?);
    }
    // Drawings of the same plane (the same axis labels) share a centre; all share one scale.
    // Union of each plane's extents; a first scale; then room for circles and texts at it.
    let plane = |p: &Prepared<'_, DB>| (p.drawing.x_label.clone(), p.drawing.y_label.clone());
    let union = |k: Option<f64>, which: &(String, String)| {
        let mut xe = Extent::empty();
        let mut ye = Extent::empty();
        for p in prepared.iter().filter(|p| plane(p) == *which) {
            let (x, y) = extents(p.drawing, &p.area, k);
            for v in [x.lo, x.hi] {
                xe.add(v);
            }
            for v in [y.lo, y.hi] {
                ye.add(v);
            }
        }
        (xe, ye)
    };
    let fits = |k: Option<f64>, prepared: &[Prepared<'_, DB>]| -> Vec<((f64, f64), (f64, f64))> {
        prepared
            .iter()
            .map(|p| padded(union(k, &plane(p))).unwrap_or(((0.5, 0.5), (1.0, 1.0))))
            .collect()
    };
    let scale = |fit: &[((f64, f64), (f64, f64))], prepared: &[Prepared<'_, DB>]| {
        prepared
            .iter()
            .zip(fit)
            .map(|(p, (_, size))| px_size(*size, mapped_px(&p.layout)))
            .fold(0.0_f64, f64::max)
    };
    let fit = fits(None, &prepared);
    let k = scale(&fit, &prepared);
    let fit = fits(Some(k), &prepared);
    let mut k = scale(&fit, &prepared);
    for ((p, cell), (c, _)) in prepared.iter_mut().zip(cells).zip(&fit) {
        let (x, y) = equal_ranges(*c, k, mapped_px(&p.layout));
        p.relayout(x, y, &cell.what)?;
    }
    k = k.max(scale(&fit, &prepared));
    if !(k.is_finite() && k > 0.0) {
        k = 1.0;
    }
    let mut out = Vec::with_capacity(prepared.len());
    for ((p, cell), (c, _)) in prepared.iter().zip(cells).zip(&fit) {
        let (x, y) = equal_ranges(*c, k, mapped_px(&p.layout));
        out.push(((x, y), p.paint(x, y, &cell.what)?));
    }
    Ok(out)
}

/// Paints one drawing on a whole image.
struct DrawingPainter<'a> {
    drawing: &'a Drawing,
    what: &'a str,
}

impl Paint for DrawingPainter<'_> {
    fn paint<DB: DrawingBackend>(&self, root: &DrawingArea<DB, Shift>) -> Result<()> {
        let cell = Cell {
            area: root.clone(),
            drawing: self.drawing,
            what: self.what.to_string(),
            own_legend: true,
        };
        paint_common_scale(&[cell], frame::TITLE_SIZE).map(|_| ())
    }
}

/// Render a drawing at equal aspect ratio (one data unit is as many pixels along x as along
/// y) as SVG text bytes or PNG bytes of `width`×`height` pixels.
///
/// The view fits all shapes (circles and texts included) with a small margin; the axis with
/// spare room is widened around the centre. Errors: [`Error::Input`] for a bad image size;
/// [`Error::Io`] if drawing or encoding fails.
///
/// [`Error::Input`]: pkm_core::error::Error::Input
/// [`Error::Io`]: pkm_core::error::Error::Io
pub fn render_drawing(d: &Drawing, format: Format, width: u32, height: u32) -> Result<Vec<u8>> {
    let what = format!("drawing '{}'", d.title);
    render(
        format,
        width,
        height,
        &what,
        &DrawingPainter {
            drawing: d,
            what: &what,
        },
    )
}

/// Paints several drawings on a sheet.
struct SheetPainter<'a> {
    title: &'a str,
    drawings: &'a [Drawing],
    columns: usize,
}

impl Paint for SheetPainter<'_> {
    fn paint<DB: DrawingBackend>(&self, root: &DrawingArea<DB, Shift>) -> Result<()> {
        let what = format!("sheet '{}'", self.title);
        let area = titled(root, self.title, frame::TITLE_SIZE + 2.0, &what)?;
        if self.drawings.is_empty() {
            let style = font(frame::DESC_SIZE).color(&BLACK.mix(0.55));
            let (w, h) = area.dim_in_pixel();
            return area
                .draw(&Text::new(
                    "no drawings",
                    (w as i32 / 2 - 35, h as i32 / 2),
                    style,
                ))
                .map_err(draw_err(&what));
        }
        // One legend for the sheet when every drawing would show the same one.
        let first = legend(&self.drawings[0]);
        let shared = self.drawings.len() > 1
            && !first.is_empty()
            && self.drawings.iter().all(|d| legend(d) == first);
        let (w, _) = area.dim_in_pixel();
        let legend_w = first.size(&area).0 + 12;
        let (area, strip) = if shared && legend_w * 4 < w {
            let (grid, strip) = area.split_horizontally(w - legend_w);
            (grid, Some(strip))
        } else {
            (area, None)
        };
        let (rows, cols) = grid_shape(self.drawings.len(), self.columns);
        let (w, h) = area.dim_in_pixel();
        if (w as usize) < cols * 120 || (h as usize) < rows * 100 {
            return Err(pkm_core::error::Error::input(format!(
                "{what}: {} drawings in {cols} columns need at least {}x{} px below the title \
                 (and legend), the image leaves {w}x{h} px",
                self.drawings.len(),
                cols * 120,
                rows * 100
            )));
        }
        let cells: Vec<_> = area
            .split_evenly((rows, cols))
            .into_iter()
            .zip(self.drawings)
            .enumerate()
            .map(|(i, (cell, d))| Cell {
                area: cell,
                drawing: d,
                what: format!("{what}, drawing {} ('{}')", i + 1, d.title),
                own_legend: strip.is_none(),
            })
            .collect();
        paint_common_scale(&cells, frame::PANEL_TITLE_SIZE)?;
        match strip {
            Some(strip) => first.draw_in(&strip, &what),
            None => Ok(()),
        }
    }
}

/// Render several drawings on one sheet, `columns` per row (clamped to `1..=drawings.len()`),
/// under one overall `title` — e.g. the hole configurations CF0–CF8 on a 3×3 sheet.
///
/// Every drawing is at equal aspect ratio and all share one scale (drawings of one plane, one
/// centre), so they compare
/// at a glance. When all drawings have the same legend it is drawn once, right of the grid.
/// No drawings gives an image with the title only. Errors as for
/// [`render_drawing`], plus [`Error::Input`] when the image leaves a drawing less than about
/// 120×100 px.
///
/// [`Error::Input`]: pkm_core::error::Error::Input
/// A height (px) for a sheet of `drawings` in `columns` at `width` px that fits their content
/// at equal aspect without a mostly empty band: the tallest drawing's height-to-width ratio,
/// plus room for titles, axes and tick labels, per row (between 250 and 2,000 px).
pub fn sheet_height(drawings: &[Drawing], columns: usize, width: u32) -> u32 {
    let columns = columns.max(1);
    let rows = drawings.len().div_ceil(columns).max(1) as f64;
    let aspect = drawings
        .iter()
        .map(|d| {
            let (mut xe, mut ye) = (Extent::empty(), Extent::empty());
            for s in &d.shapes {
                let mut add = |(x, y): (f64, f64)| {
                    if x.is_finite() && y.is_finite() {
                        xe.add(x);
                        ye.add(y);
                    }
                };
                match s {
                    Shape::Polyline { points, .. } => points.iter().copied().for_each(&mut add),
                    Shape::Circle { center, .. } => add(*center),
                    Shape::Text { at, .. } => add(*at),
                }
            }
            let (x, y) = (xe.view(PAD), ye.view(PAD));
            ((y.1 - y.0) / (x.1 - x.0)).clamp(0.2, 3.0)
        })
        .fold(0.2f64, f64::max);
    // About 130 px of a cell's width go to the y axis and an outside legend, 110 px of its
    // height to its title and the x axis.
    let plot_w = (f64::from(width) / columns as f64 - 130.0).max(100.0);
    (40.0 + rows * (plot_w * aspect + 110.0)).clamp(250.0, 2000.0) as u32
}

/// Render `drawings` on one sheet, `columns` per row, under `title`, at `width` × `height` px.
pub fn render_sheet(
    title: &str,
    drawings: &[Drawing],
    columns: usize,
    format: Format,
    width: u32,
    height: u32,
) -> Result<Vec<u8>> {
    let what = format!("sheet '{title}'");
    render(
        format,
        width,
        height,
        &what,
        &SheetPainter {
            title,
            drawings,
            columns,
        },
    )
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::plot::test_util::{assert_has_text, png_size, svg_text};
    use pkm_core::error::Error;

    #[test]
    fn sheet_height_follows_the_drawings_aspect() {
        let line = |points: Vec<(f64, f64)>| Drawing {
            title: "d".into(),
            shapes: vec![Shape::Polyline {
                points,
                color: 0,
                width: 1,
                dashed: false,
                label: None,
            }],
            ..Default::default()
        };
        let flat = line(vec![(-1.0, 0.0), (1.0, 0.2)]);
        let tall = line(vec![(0.0, -1.0), (0.5, 1.0)]);
        let (h_flat, h_tall) = (
            sheet_height(&[flat.clone(), flat.clone()], 2, 1200),
            sheet_height(&[flat, tall], 2, 1200),
        );
        assert!(h_flat < 400 && h_tall > 2 * h_flat, "{h_flat} {h_tall}");
    }

    fn top_view(k: usize) -> Drawing {
        let r = 0.25 + 0.01 * k as f64;
        let base: Vec<(f64, f64)> = (0..=3)
            .map(|i| {
                let a = std::f64::consts::TAU * (i % 3) as f64 / 3.0;
                (r * a.cos(), r * a.sin())
            })
            .collect();
        let mut shapes = vec![Shape::Polyline {
            points: base.clone(),
            color: 0,
            width: 2,
            dashed: false,
            label: Some("base".into()),
        }];
        for (i, &(x, y)) in base.iter().take(3).enumerate() {
            shapes.push(Shape::Circle {
                center: (x, y),
                radius_px: 5,
                color: 1,
                filled: true,
                label: Some("U joint".into()),
            });
            shapes.push(Shape::Text {
                at: (x, y),
                text: format!("A{}", i + 1),
            });
        }
        shapes.push(Shape::Polyline {
            points: vec![(0.0, 0.0), (0.1, 0.05)],
            color: 2,
            width: 1,
            dashed: true,
            label: Some("RPU limb".into()),
        });
        Drawing {
            title: format!("CF{k}"),
            x_label: "x [m]".into(),
            y_label: "y [m]".into(),
            shapes,
        }
    }

    #[test]
    fn svg_drawing_has_labels_and_legend() {
        let svg = svg_text(render_drawing(&top_view(0), Format::Svg, 700, 500).unwrap());
        for s in [
            "CF0", "x [m]", "y [m]", "base", "U joint", "RPU limb", "A1", "A3",
        ] {
            assert_has_text(&svg, s);
        }
        assert_eq!(
            svg.matches(">\nU joint\n<").count(),
            1,
            "legend deduplicated"
        );
        assert!(svg.contains("<circle"));
    }

    #[test]
    fn png_drawing_has_requested_size() {
        let png = render_drawing(&top_view(1), Format::Png, 500, 500).unwrap();
        assert_eq!(png_size(&png), (500, 500));
    }

    /// The chart really maps as many pixels per metre along x as along y, and the shapes fit.
    #[test]
    fn equal_aspect_ratio() {
        crate::plot::ensure_fonts().unwrap();
        for (w, h) in [(900u32, 400u32), (400, 900), (600, 600), (1000, 300)] {
            let d = top_view(2);
            let mut text = String::new();
            let root = SVGBackend::with_string(&mut text, (w, h)).into_drawing_area();
            let cells = [Cell {
                area: root.clone(),
                drawing: &d,
                what: "t".to_string(),
                own_legend: true,
            }];
            let out = paint_common_scale(&cells, frame::TITLE_SIZE).unwrap();
            let ((x, y), (sx, sy)) = out[0];
            assert!((sx - sy).abs() / sx < 1e-9, "{w}x{h}: {sx} vs {sy} px/m");
            // Triangle of circumradius 0.27 m: x in [-0.135, 0.27], y in [-0.234, 0.234].
            assert!(x.0 < -0.135 && x.1 > 0.27 && y.0 < -0.234 && y.1 > 0.234);
        }
    }

    /// Cells of a sheet share one scale.
    #[test]
    fn sheet_common_scale() {
        crate::plot::ensure_fonts().unwrap();
        let ds: Vec<Drawing> = (0..4).map(top_view).collect();
        let mut text = String::new();
        let root = SVGBackend::with_string(&mut text, (900, 700)).into_drawing_area();
        let cells: Vec<_> = root
            .split_evenly((2, 2))
            .into_iter()
            .zip(&ds)
            .map(|(area, drawing)| Cell {
                area,
                drawing,
                what: "s".to_string(),
                own_legend: true,
            })
            .collect();
        let out = paint_common_scale(&cells, frame::PANEL_TITLE_SIZE).unwrap();
        let s0 = out[0].1 .0;
        for (_, (sx, sy)) in &out {
            assert!((sx - s0).abs() / s0 < 0.02, "{sx} vs {s0}");
            assert!((sx - sy).abs() / sx < 1e-9);
        }
    }

    #[test]
    fn equal_ranges_scale() {
        let (x, y) = equal_ranges((0.0, 0.0), 0.01, (200.0, 100.0));
        assert_eq!(x, (-1.0, 1.0));
        assert_eq!(y, (-0.5, 0.5));
        assert_eq!(px_size((2.0, 1.0), (100.0, 100.0)), 0.02);
    }

    #[test]
    fn sheet_of_nine() {
        let ds: Vec<Drawing> = (0..9).map(top_view).collect();
        let svg =
            svg_text(render_sheet("Hole configurations", &ds, 3, Format::Svg, 1200, 1200).unwrap());
        assert_has_text(&svg, "Hole configurations");
        for k in 0..9 {
            assert_has_text(&svg, &format!("CF{k}"));
        }
        assert_has_text(&svg, "x [m]");
        assert_has_text(&svg, "y [m]");
        assert_has_text(&svg, "U joint");
        assert_eq!(svg.matches(">\nU joint\n<").count(), 1, "one shared legend");
        let png = render_sheet("Hole configurations", &ds, 3, Format::Png, 900, 900).unwrap();
        assert_eq!(png_size(&png), (900, 900));
    }

    #[test]
    fn degenerate_drawings_render() {
        let cases = vec![
            Drawing::default(),
            Drawing {
                title: "one point".into(),
                shapes: vec![Shape::Circle {
                    center: (1.0, 2.0),
                    radius_px: u32::MAX,
                    color: 99,
                    filled: false,
                    label: None,
                }],
                ..Default::default()
            },
            Drawing {
                title: "vertical line".into(),
                shapes: vec![Shape::Polyline {
                    points: vec![(0.0, 0.0), (0.0, 1.0), (f64::NAN, 2.0), (0.0, 3.0)],
                    color: 0,
                    width: u32::MAX,
                    dashed: true,
                    label: Some(String::new()),
                }],
                ..Default::default()
            },
            Drawing {
                title: "non-finite".into(),
                shapes: vec![
                    Shape::Polyline {
                        points: vec![(f64::NAN, 0.0), (f64::INFINITY, 1.0)],
                        color: 0,
                        width: 0,
                        dashed: false,
                        label: Some("nothing".into()),
                    },
                    Shape::Text {
                        at: (f64::NAN, 0.0),
                        text: "lost".into(),
                    },
                ],
                ..Default::default()
            },
            Drawing {
                title: "huge".into(),
                shapes: vec![Shape::Polyline {
                    points: vec![(-f64::MAX, -1.0), (f64::MAX, 1e-300)],
                    color: 0,
                    width: 1,
                    dashed: true,
                    label: None,
                }],
                ..Default::default()
            },
        ];
        for d in &cases {
            for f in [Format::Svg, Format::Png] {
                let out = render_drawing(d, f, 300, 250);
                assert!(out.is_ok(), "{:?} {f:?}: {out:?}", d.title);
            }
        }
        assert!(render_sheet("mixed", &cases, 2, Format::Svg, 900, 900).is_ok());
        assert!(render_sheet("none", &[], 2, Format::Png, 300, 200).is_ok());
        match render_sheet("crowded", &cases, 5, Format::Svg, 300, 200) {
            Err(Error::Input(m)) => assert!(m.contains("crowded"), "{m}"),
            other => panic!("unexpected {other:?}"),
        }
    }
}
