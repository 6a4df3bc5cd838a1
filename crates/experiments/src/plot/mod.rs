//! Figures of the experiments, drawn with plotters.
//!
//! A [`Figure`] is a grid of panels: 2-D charts of trajectories with Gaussian
//! ellipses ([`Chart`]), correlation heat maps ([`Heatmap`]), grouped bar
//! charts for eigen-spectra ([`Bars`]) and box plots ([`BoxPlot`]). 3-D data
//! are shown as projections onto coordinate planes (a Gaussian's projection
//! is its marginal, [`Chart::ellipse`] of the 2 × 2 sub-covariance), and
//! orientations as projected body axes with their ±2σ spread
//! ([`orientation_axes`]).
//!
//! SVG is always written. Text needs a TrueType font: one is looked for at
//! `RIEPBD_FONT`, then among common system fonts (DejaVu, Liberation,
//! Noto). Without one, figures are drawn without text (a warning says so)
//! and PNG output is skipped.

mod chart;
mod orientation;
mod panels;

use std::path::Path;
use std::sync::OnceLock;

use plotters::coord::Shift;
use plotters::prelude::*;

pub use chart::{Chart, Item, ellipse_points};
pub use orientation::orientation_axes;
pub use panels::{Bars, BoxPlot, Heatmap, quantile};

use crate::error::{ExperimentError, Result};

/// An RGB colour.
pub type Rgb = (u8, u8, u8);

/// The colour of series `i`: a palette that stays distinguishable for
/// colour-blind readers (Okabe–Ito order).
#[must_use]
pub fn palette(i: usize) -> Rgb {
    const COLOURS: [Rgb; 8] = [
        (0, 114, 178),
        (213, 94, 0),
        (0, 158, 115),
        (204, 121, 167),
        (230, 159, 0),
        (86, 180, 233),
        (120, 120, 120),
        (240, 228, 66),
    ];
    COLOURS[i % COLOURS.len()]
}

/// Grey for demonstrations and other context.
pub const GREY: Rgb = (170, 170, 170);
/// Black.
pub const BLACK: Rgb = (0, 0, 0);

/// Candidate fonts when `RIEPBD_FONT` is not set.
const FONT_PATHS: [&str; 6] = [
    "/usr/share/fonts/truetype/dejavu/DejaVuSans.ttf",
    "/usr/share/fonts/TTF/DejaVuSans.ttf",
    "/usr/share/fonts/dejavu/DejaVuSans.ttf",
    "/usr/share/fonts/truetype/liberation/LiberationSans-Regular.ttf",
    "/usr/share/fonts/liberation/LiberationSans-Regular.ttf",
    "/usr/share/fonts/truetype/noto/NotoSans-Regular.ttf",
];

/// Whether a font was found (looked for once, on the first call).
pub fn fonts_available() -> bool {
    static FOUND: OnceLock<bool> = OnceLock::new();
    *FOUND.get_or_init(|| {
        let candidates = std::env::var("RIEPBD_FONT")
            .ok()
            .into_iter()
            .chain(FONT_PATHS.iter().map(|s| (*s).to_string()));
        for path in candidates {
            if let Ok(bytes) = std::fs::read(&path) {
                let bytes: &'static [u8] = Box::leak(bytes.into_boxed_slice());
                if plotters::style::register_font("sans-serif", FontStyle::Normal, bytes).is_ok() {
                    return true;
                }
            }
        }
        eprintln!(
            "warning: no TrueType font found (set RIEPBD_FONT to a .ttf file); \
             figures are drawn without text and PNG output is skipped"
        );
        false
    })
}

/// One panel of a figure.
#[derive(Debug, Clone)]
pub enum Panel {
    /// A 2-D chart.
    Chart(Chart),
    /// A heat map.
    Heatmap(Heatmap),
    /// Grouped bars.
    Bars(Bars),
    /// Box plots.
    BoxPlot(BoxPlot),
}

impl From<Chart> for Panel {
    fn from(c: Chart) -> Self {
        Panel::Chart(c)
    }
}
impl From<Heatmap> for Panel {
    fn from(h: Heatmap) -> Self {
        Panel::Heatmap(h)
    }
}
impl From<Bars> for Panel {
    fn from(b: Bars) -> Self {
        Panel::Bars(b)
    }
}
impl From<BoxPlot> for Panel {
    fn from(b: BoxPlot) -> Self {
        Panel::BoxPlot(b)
    }
}

/// A grid of panels, filled row by row.
#[derive(Debug, Clone)]
pub struct Figure {
    panels: Vec<Panel>,
    columns: usize,
    panel_size: (u32, u32),
}

impl Figure {
    /// A figure of one panel.
    pub fn single(panel: impl Into<Panel>) -> Self {
        Self::grid(vec![panel.into()], 1)
    }

    /// Panels in a grid of `columns` columns.
    #[must_use]
    pub fn grid(panels: Vec<Panel>, columns: usize) -> Self {
        Figure {
            panels,
            columns: columns.max(1),
            panel_size: (480, 400),
        }
    }

    /// Sets the size of each panel in pixels (480 × 400 by default).
    #[must_use]
    pub fn panel_size(mut self, width: u32, height: u32) -> Self {
        self.panel_size = (width, height);
        self
    }

    fn size(&self) -> (u32, u32) {
        let rows = self.panels.len().div_ceil(self.columns).max(1);
        let cols = self.columns.min(self.panels.len().max(1));
        (
            self.panel_size.0 * cols as u32,
            self.panel_size.1 * rows as u32,
        )
    }

    /// Writes the figure as SVG to `path` (whole or not at all).
    ///
    /// # Errors
    /// [`ExperimentError::Plot`] when drawing fails; file errors.
    pub fn save_svg(&self, path: &Path) -> Result<()> {
        let mut text = String::new();
        {
            let root = SVGBackend::with_string(&mut text, self.size()).into_drawing_area();
            self.draw(root).map_err(|reason| plot_error(path, reason))?;
        }
        riepbd_io::write_atomic(path, |w| {
            w.write_all(text.as_bytes())
                .map_err(|source| riepbd_io::IoError::File {
                    path: path.to_path_buf(),
                    source,
                })
        })?;
        Ok(())
    }

    /// Writes the figure as PNG to `path` (needs a font; whole or not at all).
    ///
    /// # Errors
    /// [`ExperimentError::Plot`] without a font or when drawing fails.
    pub fn save_png(&self, path: &Path) -> Result<()> {
        if !fonts_available() {
            return Err(plot_error(
                path,
                "PNG output needs a font (set RIEPBD_FONT)".into(),
            ));
        }
        let tmp = path.with_extension(format!("{}.tmp.png", std::process::id()));
        let drawn = {
            let root = BitMapBackend::new(&tmp, self.size()).into_drawing_area();
            self.draw(root)
        };
        let result = drawn
            .map_err(|reason| plot_error(path, reason))
            .and_then(|()| {
                std::fs::rename(&tmp, path).map_err(|source| {
                    ExperimentError::Io(riepbd_io::IoError::File {
                        path: path.to_path_buf(),
                        source,
                    })
                })
            });
        if result.is_err() {
            let _ = std::fs::remove_file(&tmp);
        }
        result
    }

    fn draw<DB: DrawingBackend>(&self, root: DrawingArea<DB, Shift>) -> Result<(), String> {
        let text = fonts_available();
        root.fill(&WHITE).map_err(|e| e.to_string())?;
        let rows = self.panels.len().div_ceil(self.columns).max(1);
        let cols = self.columns.min(self.panels.len().max(1));
        let areas = root.split_evenly((rows, cols));
        for (panel, area) in self.panels.iter().zip(areas) {
            match panel {
                Panel::Chart(c) => c.draw(&area, text),
                Panel::Heatmap(h) => h.draw(&area, text),
                Panel::Bars(b) => b.draw(&area, text),
                Panel::BoxPlot(b) => b.draw(&area, text),
            }?;
        }
        root.present().map_err(|e| e.to_string())
    }
}

fn plot_error(path: &Path, reason: String) -> ExperimentError {
    ExperimentError::Plot {
        figure: path.display().to_string(),
        reason,
    }
}

/// Converts an [`Rgb`] to a plotters colour.
fn colour(c: Rgb) -> RGBColor {
    RGBColor(c.0, c.1, c.2)
}

/// A (min, max) range of `values` widened by `margin` of its span on each
/// side (and to a unit span when all values are equal).
fn padded_range(values: impl Iterator<Item = f64>, margin: f64) -> (f64, f64) {
    let (mut lo, mut hi) = (f64::INFINITY, f64::NEG_INFINITY);
    for v in values.filter(|v| v.is_finite()) {
        lo = lo.min(v);
        hi = hi.max(v);
    }
    if !lo.is_finite() {
        return (0.0, 1.0);
    }
    let span = hi - lo;
    if span <= 1e-12 * (1.0 + lo.abs()) {
        return (lo - 0.5, hi + 0.5);
    }
    (lo - margin * span, hi + margin * span)
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn padded_ranges_widen_and_survive_constant_data() {
        assert_eq!(padded_range([0.0, 10.0].into_iter(), 0.1), (-1.0, 11.0));
        assert_eq!(padded_range([2.0, 2.0].into_iter(), 0.1), (1.5, 2.5));
        assert_eq!(padded_range([f64::NAN].into_iter(), 0.1), (0.0, 1.0));
    }

    #[test]
    fn every_panel_kind_renders_to_svg() {
        let dir = std::env::temp_dir().join(format!("riepbd-plot-{}", std::process::id()));
        std::fs::create_dir_all(&dir).unwrap();
        let mut chart = Chart::new("trajectory").labels("x", "y").equal_aspect();
        chart
            .line(
                (0..20).map(|i| (f64::from(i), f64::from(i * i))).collect(),
                palette(0),
                Some("demo"),
            )
            .ellipse((5.0, 25.0), [4.0, 1.0, 1.0, 2.0], 2.0, palette(1))
            .points(vec![(1.0, 1.0)], palette(2), None)
            .segment((0.0, 0.0), (1.0, 2.0), BLACK);
        let heat = Heatmap::new(
            "correlation",
            vec!["a".into(), "b".into()],
            vec![1.0, -0.5, -0.5, 1.0],
        );
        let bars = Bars::new("spectrum", vec!["1".into(), "2".into()])
            .series("Riemannian", vec![3.0, 1.0], palette(0))
            .series("Euclidean", vec![2.0, 1.5], palette(1));
        let boxes = BoxPlot::new("errors", "rad").add("x", vec![0.1, 0.2, 0.3, 0.9]);
        let fig = Figure::grid(
            vec![chart.into(), heat.into(), bars.into(), boxes.into()],
            2,
        );
        let path = dir.join("all.svg");
        fig.save_svg(&path).unwrap();
        let svg = std::fs::read_to_string(&path).unwrap();
        assert!(svg.starts_with("<svg"), "{}", &svg[..60.min(svg.len())]);
        assert!(
            svg.contains("<polyline") || svg.contains("<path"),
            "lines are drawn"
        );
        assert!(svg.contains("<rect"), "bars and cells are drawn");
        std::fs::remove_dir_all(&dir).unwrap();
    }
}
