//! Plots of the tool's results, rendered to SVG text or PNG bytes.
//!
//! Four kinds of figure are offered, all built on `plotters`:
//!
//! * [`LinePlot`] ([`render_line_plot`], [`render_panels`]): curves against a common x axis,
//!   with admissible [`Band`]s, limit [`HLine`]s, vertical [`VMark`]s and highlighted [`Span`]s;
//! * [`HeatMap`] ([`render_heatmap`]): a scalar over a rectangular grid, with a colour bar,
//!   an optional overlaid path and optional sign-change marks;
//! * [`Drawing`] ([`render_drawing`], [`render_sheet`]): geometric [`Shape`]s at equal aspect
//!   ratio, for top and side views of the robot.
//!
//! All data are plain `f64`; units live in the labels that the caller writes. Every figure has
//! its title, axis labels, grid lines and, as soon as any element carries a label, a legend.
//! Non-finite values are skipped (lines break there), degenerate ranges get a small non-zero
//! span, and nothing panics on odd input: bad input gives [`Error::Input`], a failure of the
//! drawing library gives [`Error::Io`] naming the plot.
//!
//! Text needs a font even in SVG output (the layout measures it); the embedded DejaVu Sans
//! faces are registered with `plotters` under the family name `"sans-serif"` on first use.
//!
//! [`Error::Input`]: pkm_core::error::Error::Input
//! [`Error::Io`]: pkm_core::error::Error::Io

mod drawing;
mod frame;
mod heatmap;
mod line;

pub use drawing::{render_drawing, render_sheet, sheet_height, Drawing, Shape};
pub use heatmap::{render_heatmap, HeatMap, Level};
pub use line::{render_line_plot, render_panels, Band, HLine, LinePlot, Span, VMark};

use pkm_core::error::{Error, Result};
use plotters::coord::Shift;
use plotters::prelude::*;
use plotters::style::{register_font, RGBColor};
use std::path::{Path, PathBuf};
use std::sync::atomic::{AtomicU64, Ordering};
use std::sync::OnceLock;

/// Output image format.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum Format {
    /// Scalable vector graphics; texts stay real `<text>` elements.
    Svg,
    /// Portable network graphics (RGB, 8 bits per channel).
    Png,
}

impl Format {
    /// The format named by a file's extension: `.svg` or `.png` (any letter case).
    ///
    /// Any other extension, or none, is an [`Error::Input`] that names the file.
    pub fn from_path(path: &Path) -> Result<Format> {
        let ext = path
            .extension()
            .and_then(|e| e.to_str())
            .map(|e| e.to_ascii_lowercase());
        match ext.as_deref() {
            Some("svg") => Ok(Format::Svg),
            Some("png") => Ok(Format::Png),
            _ => Err(Error::input(format!(
                "cannot tell the image format of '{}': the file name must end in .svg or .png",
                path.display()
            ))),
        }
    }
}

/// One curve of a [`LinePlot`] (or a path overlaid on a [`HeatMap`]).
///
/// Points whose `x` or `y` is NaN or infinite are skipped and the line is broken there; a
/// finite point with no finite neighbour is drawn as a dot.
#[derive(Debug, Clone, PartialEq, Default)]
pub struct Series {
    /// Legend text; an empty label keeps the curve out of the legend.
    pub label: String,
    /// Abscissae, one per point (same length as `y`).
    pub x: Vec<f64>,
    /// Ordinates, one per point (same length as `x`).
    pub y: Vec<f64>,
    /// Index into [`PALETTE`]; it wraps around.
    pub color: usize,
    /// Draw the curve dashed rather than solid.
    pub dashed: bool,
}

/// Eight colours that stay distinguishable on white (after Okabe and Ito, with black and an
/// olive in place of the pale yellow). A colour index `i` means `PALETTE[i % 8]`.
pub const PALETTE: [(u8, u8, u8); 8] = [
    (0, 114, 178),   // blue
    (213, 94, 0),    // vermillion
    (0, 158, 115),   // bluish green
    (204, 121, 167), // reddish purple
    (230, 159, 0),   // orange
    (86, 180, 233),  // sky blue
    (0, 0, 0),       // black
    (140, 120, 20),  // olive
];

/// The palette colour for an index, wrapping around.
pub(crate) fn palette(index: usize) -> RGBColor {
    let (r, g, b) = PALETTE[index % PALETTE.len()];
    RGBColor(r, g, b)
}

/// Smallest accepted image side, in pixels.
const MIN_SIDE: u32 = 64;
/// Largest accepted image side, in pixels.
const MAX_SIDE: u32 = 8192;

/// Reject image sizes the backends cannot handle (zero, tiny or enormous).
fn check_size(width: u32, height: u32, what: &str) -> Result<()> {
    if !(MIN_SIDE..=MAX_SIDE).contains(&width) || !(MIN_SIDE..=MAX_SIDE).contains(&height) {
        return Err(Error::input(format!(
            "{what}: image size {width}x{height} px is out of range: each side must be \
             {MIN_SIDE} to {MAX_SIDE} px"
        )));
    }
    Ok(())
}

/// Register the embedded DejaVu Sans faces under `"sans-serif"`, once per process.
///
/// `plotters` (with its `ab_glyph` font feature) looks fonts up in a process-wide table; every
/// text style created before the registration would carry a "font unavailable" error, so this
/// runs before anything is drawn. The outcome is remembered, so later calls cost nothing.
pub(crate) fn ensure_fonts() -> Result<()> {
    static REGISTERED: OnceLock<bool> = OnceLock::new();
    let ok = *REGISTERED.get_or_init(|| {
        let faces: [(FontStyle, &'static [u8]); 4] = [
            (FontStyle::Normal, dejavu::sans::regular()),
            (FontStyle::Bold, dejavu::sans::bold()),
            (FontStyle::Italic, dejavu::sans::oblique()),
            (FontStyle::Oblique, dejavu::sans::oblique()),
        ];
        faces
            .into_iter()
            .all(|(style, bytes)| register_font("sans-serif", style, bytes).is_ok())
    });
    if ok {
        Ok(())
    } else {
        Err(Error::Output(
            "cannot register the embedded DejaVu Sans font for plot text".to_string(),
        ))
    }
}

/// Turn a `plotters` error into the crate's error, naming the plot that failed.
pub(crate) fn draw_err<E: std::fmt::Display>(what: &str) -> impl Fn(E) -> Error + '_ {
    move |e| Error::Output(format!("cannot draw {what}: {e}"))
}

/// Something that paints itself on a drawing area of any backend.
pub(crate) trait Paint {
    /// Paint on `root`, which is already filled white.
    fn paint<DB: DrawingBackend>(&self, root: &DrawingArea<DB, Shift>) -> Result<()>;
}

/// A temporary file that is removed when dropped.
struct TempFile(PathBuf);

impl TempFile {
    /// A fresh, unique path in the system temporary directory, ending in `.png`.
    fn new_png() -> TempFile {
        static COUNTER: AtomicU64 = AtomicU64::new(0);
        let n = COUNTER.fetch_add(1, Ordering::Relaxed);
        let nanos = std::time::SystemTime::now()
            .duration_since(std::time::UNIX_EPOCH)
            .map(|d| d.subsec_nanos())
            .unwrap_or(0);
        let name = format!("pkm-plot-{}-{n}-{nanos}.png", std::process::id());
        TempFile(std::env::temp_dir().join(name))
    }
}

impl Drop for TempFile {
    fn drop(&mut self) {
        let _ = std::fs::remove_file(&self.0);
    }
}

/// Render `painter` in `format` at `width`×`height` pixels; `what` names the plot in errors.
///
/// SVG is rendered into a string. PNG is rendered by the bitmap backend and encoded by its
/// own PNG encoder, which writes files only: the image goes through a uniquely named
/// temporary file that is read back and removed.
pub(crate) fn render(
    format: Format,
    width: u32,
    height: u32,
    what: &str,
    painter: &impl Paint,
) -> Result<Vec<u8>> {
    check_size(width, height, what)?;
    ensure_fonts()?;
    match format {
        Format::Svg => {
            let mut text = String::new();
            {
                let root = SVGBackend::with_string(&mut text, (width, height)).into_drawing_area();
                root.fill(&WHITE).map_err(draw_err(what))?;
                painter.paint(&root)?;
                root.present().map_err(draw_err(what))?;
            }
            Ok(text.into_bytes())
        }
        Format::Png => {
            let file = TempFile::new_png();
            {
                let root = BitMapBackend::new(&file.0, (width, height)).into_drawing_area();
                root.fill(&WHITE).map_err(draw_err(what))?;
                painter.paint(&root)?;
                root.present().map_err(draw_err(what))?;
            }
            std::fs::read(&file.0)
                .map_err(|e| Error::io(file.0.display(), "read back", e).context(what))
        }
    }
}

/// Number of rows and the clamped number of columns for `n` cells in `columns` columns.
pub(crate) fn grid_shape(n: usize, columns: usize) -> (usize, usize) {
    let cols = columns.clamp(1, n.max(1));
    let rows = n.div_ceil(cols).max(1);
    (rows, cols)
}

#[cfg(test)]
pub(crate) mod test_util {
    //! Helpers shared by the plot tests.

    /// The 8-byte PNG signature.
    pub const PNG_SIGNATURE: [u8; 8] = [0x89, b'P', b'N', b'G', 0x0D, 0x0A, 0x1A, 0x0A];

    /// Width and height from the IHDR chunk (bytes 16..24), after checking the signature and
    /// that the first chunk is IHDR.
    pub fn png_size(bytes: &[u8]) -> (u32, u32) {
        assert!(bytes.len() > 33, "PNG too short: {} bytes", bytes.len());
        assert_eq!(bytes[..8], PNG_SIGNATURE, "not a PNG signature");
        assert_eq!(&bytes[12..16], b"IHDR", "first chunk is not IHDR");
        let w = u32::from_be_bytes([bytes[16], bytes[17], bytes[18], bytes[19]]);
        let h = u32::from_be_bytes([bytes[20], bytes[21], bytes[22], bytes[23]]);
        (w, h)
    }

    /// The SVG text, after checking it is a non-empty SVG document.
    pub fn svg_text(bytes: Vec<u8>) -> String {
        let text = String::from_utf8(bytes).expect("SVG is UTF-8");
        assert!(text.starts_with("<svg"), "does not start with <svg");
        assert!(text.trim_end().ends_with("</svg>"), "SVG not closed");
        text
    }

    /// Assert that `svg` has a `<text>` element whose content is exactly `s`.
    pub fn assert_has_text(svg: &str, s: &str) {
        let found = svg.split("<text").skip(1).any(|chunk| {
            chunk
                .split_once('>')
                .and_then(|(_, rest)| rest.split_once("</text>"))
                .map(|(content, _)| content.trim() == s)
                .unwrap_or(false)
        });
        assert!(found, "no <text> element with content {s:?}");
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn format_from_path() {
        assert_eq!(
            Format::from_path(Path::new("a/b.svg")).unwrap(),
            Format::Svg
        );
        assert_eq!(Format::from_path(Path::new("b.PNG")).unwrap(), Format::Png);
        let err = Format::from_path(Path::new("out/x.txt")).unwrap_err();
        match err {
            Error::Input(m) => assert!(m.contains("x.txt"), "{m}"),
            other => panic!("unexpected error {other:?}"),
        }
        let err = Format::from_path(Path::new("noext")).unwrap_err();
        assert!(err.to_string().contains("noext"));
    }

    #[test]
    fn palette_wraps() {
        assert_eq!(palette(0), palette(8));
        assert_eq!(palette(3), palette(11));
        let mut seen = PALETTE.to_vec();
        seen.sort();
        seen.dedup();
        assert_eq!(seen.len(), 8, "palette colours must differ");
    }

    #[test]
    fn fonts_register_once() {
        ensure_fonts().unwrap();
        ensure_fonts().unwrap();
        let size = ("sans-serif", 20).into_font().box_size("det").unwrap();
        assert!(size.0 > 10 && size.1 > 5, "{size:?}");
    }

    #[test]
    fn bad_sizes_are_input_errors() {
        assert!(matches!(check_size(0, 100, "x"), Err(Error::Input(_))));
        assert!(matches!(check_size(100, 10, "x"), Err(Error::Input(_))));
        assert!(matches!(
            check_size(100_000, 100, "x"),
            Err(Error::Input(_))
        ));
        assert!(check_size(640, 480, "x").is_ok());
    }

    /// A small deterministic generator of awkward inputs.
    struct Nasty(u64);

    impl Nasty {
        fn next(&mut self) -> u64 {
            self.0 = self
                .0
                .wrapping_mul(6364136223846793005)
                .wrapping_add(1442695040888963407);
            self.0 >> 33
        }
        fn below(&mut self, n: u64) -> usize {
            (self.next() % n) as usize
        }
        fn value(&mut self) -> f64 {
            const POOL: [f64; 14] = [
                f64::NAN,
                f64::INFINITY,
                f64::NEG_INFINITY,
                0.0,
                -0.0,
                1e-310,
                1e300,
                -1e300,
                f64::MAX,
                f64::MIN,
                1.0,
                -1.0,
                1e12,
                1e9,
            ];
            if self.below(3) == 0 {
                POOL[self.below(POOL.len() as u64)]
            } else {
                self.next() as f64 / 1e9 - 2.0
            }
        }
        fn values(&mut self, n: usize) -> Vec<f64> {
            (0..n).map(|_| self.value()).collect()
        }
        fn label(&mut self) -> String {
            [
                "",
                " ",
                "a",
                "θ [°]",
                "<&>",
                "a very long label for the legend box",
            ][self.below(6)]
            .to_string()
        }
        fn series(&mut self) -> Series {
            let n = self.below(7);
            Series {
                label: self.label(),
                x: self.values(n),
                y: self.values(n),
                color: self.below(100),
                dashed: self.below(2) == 0,
            }
        }
    }

    fn nasty_line(g: &mut Nasty) -> LinePlot {
        LinePlot {
            title: g.label(),
            x_label: g.label(),
            y_label: g.label(),
            series: (0..g.below(4)).map(|_| g.series()).collect(),
            bands: (0..g.below(3))
                .map(|_| Band {
                    lo: g.value(),
                    hi: g.value(),
                    label: g.label(),
                })
                .collect(),
            hlines: (0..g.below(3))
                .map(|_| HLine {
                    y: g.value(),
                    label: g.label(),
                })
                .collect(),
            vmarks: (0..g.below(3))
                .map(|_| VMark {
                    x: g.value(),
                    label: g.label(),
                })
                .collect(),
            spans: (0..g.below(3))
                .map(|_| Span {
                    x0: g.value(),
                    x1: g.value(),
                    label: g.label(),
                })
                .collect(),
            y_clip: if g.below(2) == 0 {
                Some((g.value(), g.value()))
            } else {
                None
            },
            min_span: if g.below(3) == 0 { g.value() } else { 0.0 },
        }
    }

    fn nasty_map(g: &mut Nasty) -> HeatMap {
        let (nx, ny) = (g.below(4), g.below(4));
        let start = g.value();
        let step = [1.0, -0.5, 1e-300, 1e290][g.below(4)];
        let axis = |n: usize, start: f64| -> Vec<f64> {
            (0..n).map(|i| start + step * i as f64).collect()
        };
        HeatMap {
            title: g.label(),
            x_label: g.label(),
            y_label: g.label(),
            x: axis(nx, start),
            y: axis(ny, 1.0),
            values: (0..ny).map(|_| g.values(nx)).collect(),
            value_label: g.label(),
            diverging: g.below(2) == 0,
            overlay: (0..g.below(3)).map(|_| g.series()).collect(),
            contour_zero: g.below(2) == 0,
            levels: (0..g.below(3))
                .map(|_| Level {
                    value: g.value(),
                    label: g.label(),
                })
                .collect(),
        }
    }

    fn nasty_drawing(g: &mut Nasty) -> Drawing {
        let shapes = (0..g.below(5))
            .map(|_| match g.below(3) {
                0 => Shape::Polyline {
                    points: (0..g.below(5)).map(|_| (g.value(), g.value())).collect(),
                    color: g.below(20),
                    width: [0, 1, 3, u32::MAX][g.below(4)],
                    dashed: g.below(2) == 0,
                    label: Some(g.label()),
                },
                1 => Shape::Circle {
                    center: (g.value(), g.value()),
                    radius_px: [0, 4, 1000, u32::MAX][g.below(4)],
                    color: g.below(20),
                    filled: g.below(2) == 0,
                    label: if g.below(2) == 0 {
                        None
                    } else {
                        Some(g.label())
                    },
                },
                _ => Shape::Text {
                    at: (g.value(), g.value()),
                    text: g.label(),
                },
            })
            .collect();
        Drawing {
            title: g.label(),
            x_label: g.label(),
            y_label: g.label(),
            shapes,
        }
    }

    /// Awkward inputs of every kind give `Ok` or a clear error, never a panic.
    #[test]
    fn fuzz_never_panics() {
        ensure_fonts().unwrap();
        let mut g = Nasty(7);
        for round in 0..60 {
            let format = if round % 10 == 0 {
                Format::Png
            } else {
                Format::Svg
            };
            let (w, h) = [(64, 64), (200, 150), (640, 480)][g.below(3)];
            let check = |r: Result<Vec<u8>>, kind: &str| match r {
                Ok(bytes) => assert!(!bytes.is_empty(), "{kind} round {round}: empty output"),
                Err(Error::Input(m)) => assert!(!m.is_empty()),
                Err(e) => panic!("{kind} round {round}: unexpected {e:?}"),
            };
            let line = nasty_line(&mut g);
            check(render_line_plot(&line, format, w, h), "line");
            let panels: Vec<LinePlot> = (0..g.below(4)).map(|_| nasty_line(&mut g)).collect();
            check(
                render_panels("p", &panels, g.below(4), format, w * 2, h * 2),
                "panels",
            );
            let map = nasty_map(&mut g);
            check(render_heatmap(&map, format, w, h), "heatmap");
            let d = nasty_drawing(&mut g);
            check(render_drawing(&d, format, w, h), "drawing");
            let ds: Vec<Drawing> = (0..g.below(4)).map(|_| nasty_drawing(&mut g)).collect();
            check(
                render_sheet("s", &ds, g.below(4), format, w * 2, h * 2),
                "sheet",
            );
        }
    }

    #[test]
    fn grid_shapes() {
        assert_eq!(grid_shape(9, 3), (3, 3));
        assert_eq!(grid_shape(4, 3), (2, 3));
        assert_eq!(grid_shape(2, 5), (1, 2));
        assert_eq!(grid_shape(3, 0), (3, 1));
        assert_eq!(grid_shape(0, 0), (1, 1));
    }
}
