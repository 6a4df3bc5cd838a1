//! The derivatives of the projected observation with respect to the local
//! coordinates δ of [`Transform::retract`](crate::Transform::retract) in
//! every frame: Q ↦ Q (I + Σ_j δ_j E_j), v ↦ v + δ_v.
//!
//! - Positions, y = Q⁻¹ (x − v): ∂y/∂δ_j = −E_j y and ∂y/∂δ_v = −Q⁻¹.
//! - Orientations, y = Ψ_S³(Q)⁻¹ ∗ q: when Q₃ = R S (polar decomposition)
//!   moves to Q₃ (I + εE), R turns at the rate ω solving
//!   ((tr S) I − S) ω = vex(S E − Eᵀ S), and in the body coordinates of the
//!   quaternion tangent space (half rotation vectors) ∂y = −½ R(y)ᵀ ω.
//! - Time and extras do not move.
//!
//! At a curved part the residual is Log_μ(y), whose differential in y is
//! taken by central differences of the manifold's own exp and log; at a
//! Euclidean part it is the identity.

use riepbd_manifold_core::rotation;
use riepbd_manifold_core::{Manifold, Product};

use super::problem::Problem;
use super::projection::FrameMaps;
use crate::error::{Result, TpGmmError};
use crate::task::Role;
use crate::transform::embed3;

impl Problem<'_> {
    /// The polar-derivative rotation rates ω_R(E_j), per frame and generator.
    pub(super) fn rotation_rates(&self, maps: &[FrameMaps]) -> Vec<Vec<[f64; 3]>> {
        maps.iter()
            .map(|m| {
                self.generators
                    .iter()
                    .map(|e| polar_rotation_rate(&m.s, &embed3(e, self.n)))
                    .collect()
            })
            .collect()
    }

    /// dY/dδ of one projected sample `yi` into `dy` (D × G, row-major, G the
    /// local coordinates of all frames), with the frame maps of θ and their
    /// rotation rates.
    pub(super) fn projection_jacobian(
        &self,
        maps: &[FrameMaps],
        omegas: &[Vec<[f64; 3]>],
        yi: &[f64],
        dy: &mut [f64],
    ) {
        let g_total = self.gp * self.frames;
        let n = self.n;
        let nl = self.group.linear_params(n);
        dy.iter_mut().for_each(|v| *v = 0.0);
        for e in &self.entries {
            let col0 = e.frame * self.gp;
            let ys = &yi[e.dst.clone()];
            let t0 = e.dst_t.start;
            match e.role {
                Role::Position => {
                    for (j, gen_j) in self.generators.iter().enumerate() {
                        for a in 0..n {
                            let v: f64 = (0..n).map(|b| gen_j[a * n + b] * ys[b]).sum();
                            dy[(t0 + a) * g_total + col0 + j] = -v;
                        }
                    }
                    if self.group.translates() {
                        let qi = &maps[e.frame].q_inv;
                        for a in 0..n {
                            for b in 0..n {
                                dy[(t0 + a) * g_total + col0 + nl + b] = -qi[a * n + b];
                            }
                        }
                    }
                }
                Role::Orientation => {
                    let yq = [ys[0], ys[1], ys[2], ys[3]];
                    let conj = rotation::quat_conj(&yq);
                    for (j, w) in omegas[e.frame].iter().enumerate() {
                        let body = rotation::quat_rotate(&conj, w);
                        for a in 0..3 {
                            dy[(t0 + a) * g_total + col0 + j] = -0.5 * body[a];
                        }
                    }
                }
                Role::Time | Role::Extra => {}
            }
        }
    }

    /// d Log_μ(Y)/dδ = dLog · dY of one sample into `dlog` (D × G): `dy`
    /// itself on the Euclidean parts, the differential of the log map times
    /// it on the orientation parts. `sm` is the stacked manifold, `parts` its
    /// product form.
    pub(super) fn log_jacobian(
        &self,
        sm: &dyn Manifold,
        parts: Option<&Product>,
        mu: &[f64],
        yi: &[f64],
        dy: &[f64],
        dlog: &mut [f64],
    ) -> Result<()> {
        let g_total = self.gp * self.frames;
        dlog.copy_from_slice(dy);
        for e in &self.entries {
            if e.role == Role::Orientation {
                let part: &dyn Manifold = match parts {
                    Some(p) => &*p.parts()[e.part],
                    None => sm,
                };
                let jl = log_differential(part, &mu[e.dst.clone()], &yi[e.dst.clone()])?;
                let t0 = e.dst_t.start;
                for col in 0..g_total {
                    let v: [f64; 3] = std::array::from_fn(|a| dy[(t0 + a) * g_total + col]);
                    for a in 0..3 {
                        dlog[(t0 + a) * g_total + col] = (0..3).map(|b| jl[a * 3 + b] * v[b]).sum();
                    }
                }
            }
        }
        Ok(())
    }
}

/// The rotation rate ω of the polar factor R of Q₃ = R S when Q₃ moves to
/// Q₃(I + εE): from Rᵀ dQ = S E = Ω S + dS with Ω = [ω]× skew and dS
/// symmetric, the skew part gives Ω S + S Ω = S E − Eᵀ S, i.e.
/// ((tr S) I − S) ω = vex(S E − Eᵀ S).
fn polar_rotation_rate(s: &[f64; 9], e: &[f64; 9]) -> [f64; 3] {
    let se = rotation::mat3_mul(s, e);
    // W = S E − Eᵀ S = S E − (S E)ᵀ since S is symmetric.
    let w = [se[7] - se[5], se[2] - se[6], se[3] - se[1]];
    let tr = s[0] + s[4] + s[8];
    let mut m = [0.0; 9];
    for i in 0..3 {
        for j in 0..3 {
            m[3 * i + j] = -s[3 * i + j] + if i == j { tr } else { 0.0 };
        }
    }
    match inverse3(&m) {
        Some(mi) => std::array::from_fn(|i| (0..3).map(|j| mi[3 * i + j] * w[j]).sum()),
        None => [0.0; 3],
    }
}

/// The inverse of a 3×3 row-major matrix by cofactors, M⁻¹ = adj(M) / det M
/// (det by expansion along the first row, as `linalg::determinant`), or
/// `None` when det M is exactly 0. Each cofactor is one difference of two
/// products divided by det M.
fn inverse3(m: &[f64; 9]) -> Option<[f64; 9]> {
    let [m11, m12, m13, m21, m22, m23, m31, m32, m33] = *m;
    let minor_12_23 = m22 * m33 - m32 * m23;
    let minor_11_23 = m21 * m33 - m31 * m23;
    let minor_11_22 = m21 * m32 - m31 * m22;
    let det = m11 * minor_12_23 - m12 * minor_11_23 + m13 * minor_11_22;
    if det == 0.0 {
        return None;
    }
    Some([
        minor_12_23 / det,
        (m13 * m32 - m33 * m12) / det,
        (m12 * m23 - m22 * m13) / det,
        -minor_11_23 / det,
        (m11 * m33 - m31 * m13) / det,
        (m13 * m21 - m23 * m11) / det,
        minor_11_22 / det,
        (m12 * m31 - m32 * m11) / det,
        (m11 * m22 - m21 * m12) / det,
    ])
}

/// The 3×3 differential of y ↦ Log_μ(y) at y, in the manifold's tangent
/// coordinates at y and μ, by central differences of Exp_y and Log_μ
/// (step 1e-6: truncation and round-off both near 1e-10).
fn log_differential(m: &dyn Manifold, mu: &[f64], y: &[f64]) -> Result<[f64; 9]> {
    const H: f64 = 1e-6;
    let d = m.dim();
    debug_assert_eq!(d, 3);
    let err = |e| TpGmmError::manifold("differential of the log map", e);
    let mut out = [0.0; 9];
    let mut p = vec![0.0; m.ambient_dim()];
    let mut lp = vec![0.0; d];
    let mut lm = vec![0.0; d];
    for j in 0..3 {
        let mut v = [0.0; 3];
        v[j] = H;
        m.exp_into(y, &v, &mut p).map_err(err)?;
        m.log_into(mu, &p, &mut lp).map_err(err)?;
        v[j] = -H;
        m.exp_into(y, &v, &mut p).map_err(err)?;
        m.log_into(mu, &p, &mut lm).map_err(err)?;
        for a in 0..3 {
            out[a * 3 + j] = (lp[a] - lm[a]) / (2.0 * H);
        }
    }
    Ok(out)
}

#[cfg(test)]
mod tests {
    use super::inverse3;

    #[test]
    fn inverse3_inverts_and_refuses_a_singular_matrix() {
        let m = [2.0, -1.0, 0.5, 0.3, 1.5, -0.2, 0.1, 0.4, 3.0];
        let inv = inverse3(&m).expect("invertible");
        for i in 0..3 {
            for j in 0..3 {
                let p: f64 = (0..3).map(|k| m[3 * i + k] * inv[3 * k + j]).sum();
                let e = if i == j { 1.0 } else { 0.0 };
                assert!((p - e).abs() < 1e-14, "({i}, {j}): {p}");
            }
        }
        let singular = [1.0, 2.0, 3.0, 2.0, 4.0, 6.0, 0.0, 1.0, 1.0];
        assert!(inverse3(&singular).is_none());
    }
}
