//! Drawing S^2 on a flat chart: an orthographic view, great-circle arcs and
//! the σ-contours of tangent-space Gaussians mapped onto the sphere.

use riepbd_manifold_core::{Manifold, ManifoldExt, rotation};

use crate::Result;
use crate::plot::{Chart, GREY, Rgb};

/// An orthographic view of S^2 ⊂ R^3 looking at the point `centre`: a point p
/// is drawn at (⟨p, u⟩, ⟨p, v⟩) with (u, v, centre) a right-handed
/// orthonormal frame. Only the hemisphere facing the viewer is meaningful.
#[derive(Debug, Clone, Copy)]
pub(crate) struct View {
    u: [f64; 3],
    v: [f64; 3],
}

impl View {
    /// The view centred on the unit vector `centre`.
    pub(crate) fn looking_at(centre: &[f64]) -> Self {
        let c = [centre[0], centre[1], centre[2]];
        // Any vector not parallel to c seeds the frame.
        let seed = if c[2].abs() < 0.9 {
            [0.0, 0.0, 1.0]
        } else {
            [1.0, 0.0, 0.0]
        };
        let r = normalised(&reject(&seed, &c));
        let v = [r[0], r[1], r[2]];
        let u = rotation::cross(&v, &c);
        View { u, v }
    }

    /// The chart coordinates of the point `p` ∈ S^2.
    pub(crate) fn project(&self, p: &[f64]) -> (f64, f64) {
        (dot(&self.u, p), dot(&self.v, p))
    }

    /// An equal-aspect chart showing the outline of the sphere.
    pub(crate) fn chart(title: &str) -> Chart {
        let mut chart = Chart::new(title)
            .labels("view axis u", "view axis v")
            .equal_aspect()
            .ranges((-1.1, 1.1), (-1.1, 1.1));
        chart.thin_line(unit_circle(120), GREY);
        chart
    }

    /// Draws the points of `curve` (each on S^2) as a polyline.
    pub(crate) fn line(
        &self,
        chart: &mut Chart,
        curve: &[Vec<f64>],
        colour: Rgb,
        label: Option<&str>,
    ) {
        chart.line(
            curve.iter().map(|p| self.project(p)).collect(),
            colour,
            label,
        );
    }

    /// Draws the σ-contour of N(`mean`, `cov`) (tangent coordinates at
    /// `mean`) mapped onto the sphere.
    pub(crate) fn contour(
        &self,
        chart: &mut Chart,
        s2: &dyn Manifold,
        mean: &[f64],
        cov: &[f64],
        sigma: f64,
        colour: Rgb,
        label: Option<&str>,
    ) -> Result<()> {
        let curve = contour_on_sphere(s2, mean, cov, sigma, 72)?;
        self.line(chart, &curve, colour, label);
        Ok(())
    }
}

/// `count` + 1 points of the unit circle, the first repeated at the end.
pub(crate) fn unit_circle(count: u32) -> Vec<(f64, f64)> {
    (0..=count)
        .map(|i| {
            let a = std::f64::consts::TAU * f64::from(i) / f64::from(count);
            (a.cos(), a.sin())
        })
        .collect()
}

/// `count` + 1 points of the geodesic from `a` to `b` (inclusive).
pub(crate) fn geodesic(
    m: &dyn Manifold,
    a: &[f64],
    b: &[f64],
    count: usize,
) -> Result<Vec<Vec<f64>>> {
    let v = m.log(a, b)?;
    (0..=count)
        .map(|i| {
            let s = i as f64 / count as f64;
            let step: Vec<f64> = v.iter().map(|x| s * x).collect();
            Ok(m.exp(a, &step)?)
        })
        .collect()
}

/// The σ-contour {Exp_μ(σ L (cos φ, sin φ))} of a Gaussian on S^2 with
/// Σ = L Lᵀ (Cholesky of the 2 × 2 tangent covariance).
pub(crate) fn contour_on_sphere(
    s2: &dyn Manifold,
    mean: &[f64],
    cov: &[f64],
    sigma: f64,
    count: usize,
) -> Result<Vec<Vec<f64>>> {
    let l11 = cov[0].max(0.0).sqrt();
    let l21 = if l11 > 0.0 { cov[2] / l11 } else { 0.0 };
    let l22 = (cov[3] - l21 * l21).max(0.0).sqrt();
    (0..=count)
        .map(|i| {
            let phi = std::f64::consts::TAU * i as f64 / count as f64;
            let (s, c) = phi.sin_cos();
            let v = [sigma * l11 * c, sigma * (l21 * c + l22 * s)];
            Ok(s2.exp(mean, &v)?)
        })
        .collect()
}

pub(crate) fn dot(a: &[f64], b: &[f64]) -> f64 {
    a.iter().zip(b).map(|(x, y)| x * y).sum()
}

pub(crate) fn normalised(a: &[f64]) -> Vec<f64> {
    let n = dot(a, a).sqrt();
    a.iter().map(|x| x / n).collect()
}

fn reject(a: &[f64; 3], unit: &[f64; 3]) -> [f64; 3] {
    let d = dot(a, unit);
    [a[0] - d * unit[0], a[1] - d * unit[1], a[2] - d * unit[2]]
}
