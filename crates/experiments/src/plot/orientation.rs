//! Orientations drawn as frames with their uncertainty.

use riepbd_manifold_core::rotation::{Quat, quat_to_matrix};

use super::{Chart, Rgb, palette};

/// Draws the body axes of the orientation `q` (w, x, y, z) at `origin`,
/// projected on the world plane of coordinates `plane` = (i, j), each of
/// length `len` (x, y, z in the first three palette colours), with the ±2σ
/// spread of the rotation about the plane's normal n as two thin copies of
/// each axis.
///
/// `beta_cov` is the 3 × 3 covariance (row-major) of the quaternion's
/// tangent β, half the body rotation vector (eq. 2.24). The world rotation
/// vector is ω = 2 R β, so the rotation about n has the variance
/// 4 nᵀ R Σ_β Rᵀ n.
pub fn orientation_axes(
    chart: &mut Chart,
    origin: [f64; 3],
    q: &Quat,
    beta_cov: &[f64; 9],
    plane: (usize, usize),
    len: f64,
) {
    let r = quat_to_matrix(q);
    let (i, j) = plane;
    let n = 3 - i - j;
    // nᵀ R is row n of R.
    let rn = [r[3 * n], r[3 * n + 1], r[3 * n + 2]];
    let mut var = 0.0;
    for a in 0..3 {
        for b in 0..3 {
            var += rn[a] * beta_cov[3 * a + b] * rn[b];
        }
    }
    let sigma = 2.0 * (4.0 * var.max(0.0)).sqrt();
    let o = (origin[i], origin[j]);
    for k in 0..3 {
        // Column k of R is body axis k in the world.
        let axis = (len * r[3 * i + k], len * r[3 * j + k]);
        let colour: Rgb = palette(k);
        chart.segment(o, (o.0 + axis.0, o.1 + axis.1), colour);
        for angle in [-sigma, sigma] {
            let (s, c) = angle.sin_cos();
            let turned = (c * axis.0 - s * axis.1, s * axis.0 + c * axis.1);
            chart.thin_line(vec![o, (o.0 + turned.0, o.1 + turned.1)], colour);
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::plot::Item;

    #[test]
    fn the_spread_is_twice_the_rotation_sigma_about_the_normal() {
        // Identity orientation, β_z variance 0.01: the rotation about z has
        // σ = 2·0.1 = 0.2 rad, drawn at ±2σ = ±0.4 rad in the x–y plane.
        let mut chart = Chart::new("t");
        let cov = [0.0, 0.0, 0.0, 0.0, 0.0, 0.0, 0.0, 0.0, 0.01];
        orientation_axes(
            &mut chart,
            [1.0, 2.0, 3.0],
            &[1.0, 0.0, 0.0, 0.0],
            &cov,
            (0, 1),
            1.0,
        );
        let lines: Vec<&Vec<(f64, f64)>> = chart
            .items()
            .iter()
            .filter_map(|it| match it {
                Item::Line { points, .. } => Some(points),
                _ => None,
            })
            .collect();
        assert_eq!(lines.len(), 6, "two spread lines per axis");
        // The x axis turned by +0.4 rad about z.
        let end = lines[1][1];
        assert!((end.0 - (1.0 + 0.4_f64.cos())).abs() < 1e-12, "{end:?}");
        assert!((end.1 - (2.0 + 0.4_f64.sin())).abs() < 1e-12, "{end:?}");
    }
}
