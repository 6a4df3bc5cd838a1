//! Heat maps, grouped bars and box plots.

use plotters::coord::Shift;
use plotters::coord::cartesian::Cartesian2d;
use plotters::coord::types::RangedCoordf64;
use plotters::prelude::*;

use super::{BLACK, Rgb, colour, padded_range};

fn err(e: &dyn std::fmt::Display) -> String {
    e.to_string()
}

/// Axes for `n` categories at [i, i + 1) on x and values in `y`, titled when
/// text can be drawn (`y_label_area` pixels for the value labels).
fn category_chart<'a, DB: DrawingBackend>(
    area: &'a DrawingArea<DB, Shift>,
    title: &str,
    text: bool,
    n: usize,
    y: (f64, f64),
    y_label_area: u32,
) -> Result<ChartContext<'a, DB, Cartesian2d<RangedCoordf64, RangedCoordf64>>, String> {
    let mut builder = ChartBuilder::on(area);
    builder.margin(10);
    if text {
        builder
            .caption(title, ("sans-serif", 18))
            .x_label_area_size(30)
            .y_label_area_size(y_label_area);
    }
    builder
        .build_cartesian_2d(0.0..n as f64, y.0..y.1)
        .map_err(|e| err(&e))
}

/// A square matrix drawn as coloured cells: blue for −1, white for 0, red
/// for +1 (values are clamped to [−1, 1], as correlations are).
#[derive(Debug, Clone)]
pub struct Heatmap {
    title: String,
    labels: Vec<String>,
    values: Vec<f64>,
}

impl Heatmap {
    /// A heat map of the n × n row-major `values` with one label per row.
    #[must_use]
    pub fn new(title: &str, labels: Vec<String>, values: Vec<f64>) -> Self {
        Heatmap {
            title: title.to_string(),
            labels,
            values,
        }
    }

    pub(super) fn draw<DB: DrawingBackend>(
        &self,
        area: &DrawingArea<DB, Shift>,
        text: bool,
    ) -> Result<(), String> {
        let n = self.labels.len();
        if n == 0 || self.values.len() != n * n {
            return Err(format!(
                "heat map `{}`: {} values for {n} labels",
                self.title,
                self.values.len()
            ));
        }
        let mut builder = ChartBuilder::on(area);
        builder.margin(10);
        if text {
            builder
                .caption(&self.title, ("sans-serif", 18))
                .x_label_area_size(30)
                .y_label_area_size(40);
        }
        let mut chart = builder
            .build_cartesian_2d(0.0..n as f64, 0.0..n as f64)
            .map_err(|e| err(&e))?;
        let cells = (0..n).flat_map(|i| (0..n).map(move |j| (i, j)));
        chart
            .draw_series(cells.map(|(i, j)| {
                let v = self.values[i * n + j].clamp(-1.0, 1.0);
                let fade = |c: u8| (255.0 - (255.0 - f64::from(c)) * v.abs()).round() as u8;
                let c = if v >= 0.0 {
                    (fade(178), fade(24), fade(43))
                } else {
                    (fade(33), fade(102), fade(172))
                };
                // Row i at the top.
                let y = (n - 1 - i) as f64;
                Rectangle::new(
                    [(j as f64, y), (j as f64 + 1.0, y + 1.0)],
                    colour(c).filled(),
                )
            }))
            .map_err(|e| err(&e))?;
        if text {
            let labels = &self.labels;
            let x_label = |x: &f64| labels.get(x.floor() as usize).cloned().unwrap_or_default();
            let y_label = |y: &f64| {
                let i = n as f64 - 1.0 - y.floor();
                if i >= 0.0 {
                    labels.get(i as usize).cloned().unwrap_or_default()
                } else {
                    String::new()
                }
            };
            let mut mesh = chart.configure_mesh();
            mesh.disable_mesh()
                .x_labels(n)
                .y_labels(n)
                .x_label_formatter(&x_label)
                .y_label_formatter(&y_label);
            mesh.draw().map_err(|e| err(&e))?;
        }
        Ok(())
    }
}

/// Grouped bar charts: one group per category, one bar per series.
#[derive(Debug, Clone)]
pub struct Bars {
    title: String,
    categories: Vec<String>,
    series: Vec<(String, Vec<f64>, Rgb)>,
    log_scale: bool,
}

impl Bars {
    /// Bars over `categories` (e.g. eigenvalue indices).
    #[must_use]
    pub fn new(title: &str, categories: Vec<String>) -> Self {
        Bars {
            title: title.to_string(),
            categories,
            series: Vec::new(),
            log_scale: false,
        }
    }

    /// Adds a series of one value per category.
    #[must_use]
    pub fn series(mut self, label: &str, values: Vec<f64>, colour: Rgb) -> Self {
        self.series.push((label.to_string(), values, colour));
        self
    }

    /// Draws log₁₀ of the values (for spectra spanning decades).
    #[must_use]
    pub fn log_scale(mut self) -> Self {
        self.log_scale = true;
        self
    }

    pub(super) fn draw<DB: DrawingBackend>(
        &self,
        area: &DrawingArea<DB, Shift>,
        text: bool,
    ) -> Result<(), String> {
        let n = self.categories.len();
        let s = self.series.len().max(1);
        let value = |v: f64| {
            if self.log_scale {
                v.max(1e-300).log10()
            } else {
                v
            }
        };
        let all = self
            .series
            .iter()
            .flat_map(|(_, v, _)| v.iter().map(|&x| value(x)));
        let (lo, hi) = padded_range(
            all.chain(std::iter::once(if self.log_scale { f64::NAN } else { 0.0 })),
            0.05,
        );
        let mut chart = category_chart(area, &self.title, text, n, (lo, hi), 50)?;
        let categories = &self.categories;
        let log = self.log_scale;
        let x_label = |x: &f64| {
            categories
                .get(x.floor() as usize)
                .cloned()
                .unwrap_or_default()
        };
        let y_label = |y: &f64| {
            if log {
                format!("1e{y:.1}")
            } else {
                format!("{y:.3}")
            }
        };
        let mut mesh = chart.configure_mesh();
        mesh.disable_x_mesh()
            .light_line_style(RGBColor(235, 235, 235));
        if text {
            mesh.x_labels(n.min(20))
                .x_label_formatter(&x_label)
                .y_label_formatter(&y_label);
        } else {
            mesh.x_labels(0).y_labels(0);
        }
        mesh.draw().map_err(|e| err(&e))?;
        let base = if self.log_scale { lo } else { 0.0 };
        let width = 0.8 / s as f64;
        for (k, (label, values, c)) in self.series.iter().enumerate() {
            let c = colour(*c);
            let series = chart
                .draw_series(values.iter().enumerate().map(|(i, &v)| {
                    let x0 = i as f64 + 0.1 + k as f64 * width;
                    Rectangle::new([(x0, base), (x0 + width, value(v))], c.filled())
                }))
                .map_err(|e| err(&e))?;
            if text {
                series.label(label.as_str()).legend(move |(x, y)| {
                    Rectangle::new([(x, y - 5), (x + 12, y + 5)], c.filled())
                });
            }
        }
        if text && !self.series.is_empty() {
            chart
                .configure_series_labels()
                .background_style(WHITE.mix(0.85))
                .border_style(RGBColor(200, 200, 200))
                .draw()
                .map_err(|e| err(&e))?;
        }
        Ok(())
    }
}

/// Box plots: per box the median, the quartiles, and whiskers to the most
/// extreme values within 1.5 interquartile ranges; points beyond are drawn.
#[derive(Debug, Clone)]
pub struct BoxPlot {
    title: String,
    y_label: String,
    boxes: Vec<(String, Vec<f64>)>,
}

/// The q-quantile of sorted values by linear interpolation between order
/// statistics (the "type 7" rule of most statistics packages).
#[must_use]
pub fn quantile(sorted: &[f64], q: f64) -> f64 {
    if sorted.is_empty() {
        return f64::NAN;
    }
    let h = q.clamp(0.0, 1.0) * (sorted.len() - 1) as f64;
    let (i, frac) = (h.floor() as usize, h - h.floor());
    let next = sorted[(i + 1).min(sorted.len() - 1)];
    sorted[i] + frac * (next - sorted[i])
}

impl BoxPlot {
    /// Empty box plots with a y axis label.
    #[must_use]
    pub fn new(title: &str, y_label: &str) -> Self {
        BoxPlot {
            title: title.to_string(),
            y_label: y_label.to_string(),
            boxes: Vec::new(),
        }
    }

    /// Adds a box of `values` named `label`.
    #[must_use]
    pub fn add(mut self, label: &str, values: Vec<f64>) -> Self {
        let mut v: Vec<f64> = values.into_iter().filter(|x| x.is_finite()).collect();
        v.sort_by(f64::total_cmp);
        self.boxes.push((label.to_string(), v));
        self
    }

    pub(super) fn draw<DB: DrawingBackend>(
        &self,
        area: &DrawingArea<DB, Shift>,
        text: bool,
    ) -> Result<(), String> {
        let n = self.boxes.len().max(1);
        let (lo, hi) = padded_range(self.boxes.iter().flat_map(|(_, v)| v.iter().copied()), 0.05);
        let mut chart = category_chart(area, &self.title, text, n, (lo, hi), 55)?;
        let labels: Vec<&str> = self.boxes.iter().map(|(l, _)| l.as_str()).collect();
        // Ticks every half unit; only the box centres (i + 0.5) get a name.
        let x_label = |x: &f64| {
            if (x - x.floor() - 0.5).abs() > 1e-6 {
                return String::new();
            }
            labels
                .get(x.floor() as usize)
                .map(|s| (*s).to_string())
                .unwrap_or_default()
        };
        let mut mesh = chart.configure_mesh();
        mesh.disable_x_mesh()
            .light_line_style(RGBColor(235, 235, 235));
        if text {
            mesh.x_labels(2 * n + 1)
                .y_desc(self.y_label.as_str())
                .x_label_formatter(&x_label);
        } else {
            mesh.x_labels(0).y_labels(0);
        }
        mesh.draw().map_err(|e| err(&e))?;
        let line = colour(BLACK).stroke_width(1);
        for (i, (_, v)) in self.boxes.iter().enumerate() {
            if v.is_empty() {
                continue;
            }
            let (q1, med, q3) = (quantile(v, 0.25), quantile(v, 0.5), quantile(v, 0.75));
            let iqr = q3 - q1;
            let low = v
                .iter()
                .copied()
                .find(|&x| x >= q1 - 1.5 * iqr)
                .unwrap_or(q1);
            let high = v
                .iter()
                .rev()
                .copied()
                .find(|&x| x <= q3 + 1.5 * iqr)
                .unwrap_or(q3);
            let (x0, xm, x1) = (i as f64 + 0.25, i as f64 + 0.5, i as f64 + 0.75);
            let c = colour(super::palette(i));
            let elements: Vec<PathElement<(f64, f64)>> = vec![
                PathElement::new(vec![(xm, low), (xm, q1)], line),
                PathElement::new(vec![(xm, q3), (xm, high)], line),
                PathElement::new(vec![(x0 + 0.1, low), (x1 - 0.1, low)], line),
                PathElement::new(vec![(x0 + 0.1, high), (x1 - 0.1, high)], line),
            ];
            chart
                .draw_series(std::iter::once(Rectangle::new(
                    [(x0, q1), (x1, q3)],
                    c.mix(0.35).filled(),
                )))
                .map_err(|e| err(&e))?;
            chart
                .draw_series(std::iter::once(Rectangle::new([(x0, q1), (x1, q3)], line)))
                .map_err(|e| err(&e))?;
            chart.draw_series(elements).map_err(|e| err(&e))?;
            chart
                .draw_series(std::iter::once(PathElement::new(
                    vec![(x0, med), (x1, med)],
                    colour(BLACK).stroke_width(2),
                )))
                .map_err(|e| err(&e))?;
            chart
                .draw_series(
                    v.iter()
                        .filter(|&&x| x < low || x > high)
                        .map(|&x| Circle::new((xm, x), 2, c.filled())),
                )
                .map_err(|e| err(&e))?;
        }
        Ok(())
    }
}

#[cfg(test)]
mod tests {
    use super::quantile;

    #[test]
    fn quantiles_interpolate_between_order_statistics() {
        let v = [1.0, 2.0, 3.0, 4.0];
        assert_eq!(quantile(&v, 0.5), 2.5);
        assert_eq!(quantile(&v, 0.25), 1.75);
        assert_eq!(quantile(&v, 0.0), 1.0);
        assert_eq!(quantile(&v, 1.0), 4.0);
        assert!(quantile(&[], 0.5).is_nan());
    }
}
