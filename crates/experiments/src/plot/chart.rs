//! 2-D charts: lines, points, segments and Gaussian ellipses.

use plotters::coord::Shift;
use plotters::prelude::*;

use super::{Rgb, colour, padded_range};

/// What a [`Chart`] draws.
#[derive(Debug, Clone)]
pub enum Item {
    /// A polyline.
    Line {
        /// Its vertices.
        points: Vec<(f64, f64)>,
        /// Colour.
        colour: Rgb,
        /// Stroke width in pixels.
        width: u32,
        /// Legend entry.
        label: Option<String>,
    },
    /// Markers.
    Points {
        /// Their positions.
        points: Vec<(f64, f64)>,
        /// Colour.
        colour: Rgb,
        /// Legend entry.
        label: Option<String>,
    },
    /// A straight segment (e.g. an orientation axis).
    Segment {
        /// Start.
        from: (f64, f64),
        /// End.
        to: (f64, f64),
        /// Colour.
        colour: Rgb,
    },
    /// The σ-contour of a 2-D Gaussian, {x : (x − μ)ᵀ Σ⁻¹ (x − μ) = σ²}.
    Ellipse {
        /// Its mean μ.
        centre: (f64, f64),
        /// Its covariance Σ, row-major 2 × 2.
        covariance: [f64; 4],
        /// The contour level σ.
        sigma: f64,
        /// Colour (filled translucent, outlined opaque).
        colour: Rgb,
    },
}

/// A 2-D chart built item by item.
#[derive(Debug, Clone)]
pub struct Chart {
    title: String,
    x_label: String,
    y_label: String,
    equal_aspect: bool,
    x_range: Option<(f64, f64)>,
    y_range: Option<(f64, f64)>,
    items: Vec<Item>,
}

/// Vertices of the σ-contour of N(μ, Σ): μ + σ L (cos φ, sin φ) with
/// Σ = L Lᵀ (Cholesky), or `None` when Σ is not positive semi-definite.
#[must_use]
pub fn ellipse_points(
    centre: (f64, f64),
    cov: [f64; 4],
    sigma: f64,
    count: usize,
) -> Option<Vec<(f64, f64)>> {
    let a = cov[0];
    let b = 0.5 * (cov[1] + cov[2]);
    let d = cov[3];
    if !(a >= 0.0 && d >= 0.0 && a * d - b * b >= -1e-12 * (a * d).abs()) {
        return None;
    }
    let l11 = a.sqrt();
    let l21 = if l11 > 0.0 { b / l11 } else { 0.0 };
    let l22 = (d - l21 * l21).max(0.0).sqrt();
    Some(
        (0..=count)
            .map(|i| {
                let phi = std::f64::consts::TAU * i as f64 / count as f64;
                let (s, c) = phi.sin_cos();
                (
                    centre.0 + sigma * l11 * c,
                    centre.1 + sigma * (l21 * c + l22 * s),
                )
            })
            .collect(),
    )
}

impl Chart {
    /// An empty chart titled `title`.
    #[must_use]
    pub fn new(title: &str) -> Self {
        Chart {
            title: title.to_string(),
            x_label: String::new(),
            y_label: String::new(),
            equal_aspect: false,
            x_range: None,
            y_range: None,
            items: Vec::new(),
        }
    }

    /// Axis labels.
    #[must_use]
    pub fn labels(mut self, x: &str, y: &str) -> Self {
        self.x_label = x.to_string();
        self.y_label = y.to_string();
        self
    }

    /// One unit is as long on both axes (for trajectories in space).
    #[must_use]
    pub fn equal_aspect(mut self) -> Self {
        self.equal_aspect = true;
        self
    }

    /// Fixes the axis ranges instead of fitting them to the items.
    #[must_use]
    pub fn ranges(mut self, x: (f64, f64), y: (f64, f64)) -> Self {
        self.x_range = Some(x);
        self.y_range = Some(y);
        self
    }

    /// Adds a polyline.
    pub fn line(&mut self, points: Vec<(f64, f64)>, colour: Rgb, label: Option<&str>) -> &mut Self {
        self.items.push(Item::Line {
            points,
            colour,
            width: 2,
            label: label.map(str::to_string),
        });
        self
    }

    /// Adds a thin polyline (for the many demonstrations behind a result).
    pub fn thin_line(&mut self, points: Vec<(f64, f64)>, colour: Rgb) -> &mut Self {
        self.items.push(Item::Line {
            points,
            colour,
            width: 1,
            label: None,
        });
        self
    }

    /// Adds markers.
    pub fn points(
        &mut self,
        points: Vec<(f64, f64)>,
        colour: Rgb,
        label: Option<&str>,
    ) -> &mut Self {
        self.items.push(Item::Points {
            points,
            colour,
            label: label.map(str::to_string),
        });
        self
    }

    /// Adds a segment.
    pub fn segment(&mut self, from: (f64, f64), to: (f64, f64), colour: Rgb) -> &mut Self {
        self.items.push(Item::Segment { from, to, colour });
        self
    }

    /// Adds the σ-contour of N(`centre`, `covariance`).
    pub fn ellipse(
        &mut self,
        centre: (f64, f64),
        covariance: [f64; 4],
        sigma: f64,
        colour: Rgb,
    ) -> &mut Self {
        self.items.push(Item::Ellipse {
            centre,
            covariance,
            sigma,
            colour,
        });
        self
    }

    /// The items added so far.
    #[must_use]
    pub fn items(&self) -> &[Item] {
        &self.items
    }

    /// Every vertex the chart draws (for fitting the ranges).
    fn extent(&self) -> Vec<(f64, f64)> {
        let mut all = Vec::new();
        for item in &self.items {
            match item {
                Item::Line { points, .. } | Item::Points { points, .. } => all.extend(points),
                Item::Segment { from, to, .. } => all.extend([*from, *to]),
                Item::Ellipse {
                    centre,
                    covariance,
                    sigma,
                    ..
                } => {
                    all.extend(ellipse_points(*centre, *covariance, *sigma, 16).unwrap_or_default())
                }
            }
        }
        all
    }

    fn fitted_ranges(&self, pixels: (u32, u32)) -> ((f64, f64), (f64, f64)) {
        let extent = self.extent();
        let mut x = self
            .x_range
            .unwrap_or_else(|| padded_range(extent.iter().map(|p| p.0), 0.05));
        let mut y = self
            .y_range
            .unwrap_or_else(|| padded_range(extent.iter().map(|p| p.1), 0.05));
        if self.equal_aspect && pixels.0 > 0 && pixels.1 > 0 {
            let per_px = ((x.1 - x.0) / f64::from(pixels.0)).max((y.1 - y.0) / f64::from(pixels.1));
            let grow = |r: (f64, f64), px: u32| {
                let mid = 0.5 * (r.0 + r.1);
                let half = 0.5 * per_px * f64::from(px);
                (mid - half, mid + half)
            };
            x = grow(x, pixels.0);
            y = grow(y, pixels.1);
        }
        (x, y)
    }

    pub(super) fn draw<DB: DrawingBackend>(
        &self,
        area: &DrawingArea<DB, Shift>,
        text: bool,
    ) -> Result<(), String> {
        let err = |e: &dyn std::fmt::Display| e.to_string();
        let (w, h) = area.dim_in_pixel();
        let (label_x, label_y, caption) = if text { (35, 50, 30) } else { (8, 8, 8) };
        let plot_px = (
            w.saturating_sub(label_y + 20),
            h.saturating_sub(label_x + caption + 20),
        );
        let (x, y) = self.fitted_ranges(plot_px);
        let mut builder = ChartBuilder::on(area);
        builder
            .margin(10)
            .x_label_area_size(label_x)
            .y_label_area_size(label_y);
        if text {
            builder.caption(&self.title, ("sans-serif", 18));
        }
        let mut chart = builder
            .build_cartesian_2d(x.0..x.1, y.0..y.1)
            .map_err(|e| err(&e))?;
        let mut mesh = chart.configure_mesh();
        mesh.light_line_style(RGBColor(235, 235, 235));
        if text {
            mesh.x_desc(self.x_label.as_str())
                .y_desc(self.y_label.as_str())
                .x_labels(6)
                .y_labels(6);
        } else {
            mesh.x_labels(0).y_labels(0);
        }
        mesh.draw().map_err(|e| err(&e))?;
        let mut legend = false;
        for item in &self.items {
            match item {
                Item::Ellipse {
                    centre,
                    covariance,
                    sigma,
                    colour: c,
                } => {
                    if let Some(pts) = ellipse_points(*centre, *covariance, *sigma, 64) {
                        let c = colour(*c);
                        chart
                            .draw_series(std::iter::once(Polygon::new(
                                pts.clone(),
                                c.mix(0.18).filled(),
                            )))
                            .map_err(|e| err(&e))?;
                        chart
                            .draw_series(std::iter::once(PathElement::new(pts, c.stroke_width(1))))
                            .map_err(|e| err(&e))?;
                    }
                }
                Item::Line {
                    points,
                    colour: c,
                    width,
                    label,
                } => {
                    let c = colour(*c);
                    let style = c.stroke_width(*width);
                    let series = chart
                        .draw_series(LineSeries::new(points.iter().copied(), style))
                        .map_err(|e| err(&e))?;
                    if let (Some(label), true) = (label, text) {
                        legend = true;
                        series.label(label.as_str()).legend(move |(x, y)| {
                            PathElement::new(vec![(x, y), (x + 18, y)], style)
                        });
                    }
                }
                Item::Points {
                    points,
                    colour: c,
                    label,
                } => {
                    let c = colour(*c);
                    let series = chart
                        .draw_series(points.iter().map(|&p| Circle::new(p, 3, c.filled())))
                        .map_err(|e| err(&e))?;
                    if let (Some(label), true) = (label, text) {
                        legend = true;
                        series
                            .label(label.as_str())
                            .legend(move |(x, y)| Circle::new((x + 9, y), 3, c.filled()));
                    }
                }
                Item::Segment {
                    from,
                    to,
                    colour: c,
                } => {
                    chart
                        .draw_series(std::iter::once(PathElement::new(
                            vec![*from, *to],
                            colour(*c).stroke_width(2),
                        )))
                        .map_err(|e| err(&e))?;
                }
            }
        }
        if legend {
            chart
                .configure_series_labels()
                .background_style(WHITE.mix(0.85))
                .border_style(RGBColor(200, 200, 200))
                .label_font(("sans-serif", 13))
                .draw()
                .map_err(|e| err(&e))?;
        }
        Ok(())
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn ellipse_vertices_lie_on_the_sigma_contour() {
        let cov = [4.0, 1.2, 1.2, 1.0];
        let det = cov[0] * cov[3] - cov[1] * cov[2];
        let inv = [cov[3] / det, -cov[1] / det, -cov[2] / det, cov[0] / det];
        for (x, y) in ellipse_points((1.0, -2.0), cov, 2.0, 32).unwrap() {
            let (dx, dy) = (x - 1.0, y + 2.0);
            let m = dx * (inv[0] * dx + inv[1] * dy) + dy * (inv[2] * dx + inv[3] * dy);
            assert!((m - 4.0).abs() < 1e-12, "Mahalanobis² {m}");
        }
        assert!(ellipse_points((0.0, 0.0), [1.0, 2.0, 2.0, 1.0], 1.0, 8).is_none());
    }
}
