//! A start computed from the data when time is observed: every frame's
//! context aligned, by weighted Procrustes, with what that frame's view of
//! the model expects at the observed times.
//!
//! For frame p, regression from time to the positions in the frame's view
//! (GMR of the model marginalised to that frame, eqs. 2.50–2.57) gives at
//! the time t_n of sample n the components' weights h_k(t_n), conditional
//! means ŷ_nk and covariances Σ_nk, in frame p's coordinates. The context
//! x ↦ s R y + v that best maps the expected positions onto the observed
//! ones,
//!
//! min Σ_n Σ_k w_nk ‖x_n − (s R ŷ_nk + v)‖², w_nk = h_k(t_n) / tr Σ_nk,
//!
//! has a closed form (Umeyama): with x̄, ȳ the weighted means and
//! C = Σ w (x − x̄)(ŷ − ȳ)ᵀ = U D Vᵀ, R = U diag(1, …, det U Vᵀ) Vᵀ,
//! s = tr(D diag(1, …, det U Vᵀ)) / Σ w ‖ŷ − ȳ‖², v = x̄ − s R ȳ. The weights
//! make the frame count where its view is consistent across the
//! demonstrations (Σ_nk small): where the skill is anchored to that frame.
//! Unlike one start shared by all frames, this lands near every frame's
//! context at once, however far apart the frames are. The sums run over at
//! most [`ALIGNED_SAMPLES`] samples evenly spread over the observation.

use nalgebra::DMatrix;
use riepbd_stats::{Gmr, GmrOptions};

use super::problem::Problem;
use crate::error::{Result, TpGmmError};
use crate::model::marginal;
use crate::task::Role;
use crate::transform::{Group, Transform, linear_inverse};

/// At most this many samples, evenly spread over the observation, enter the
/// Procrustes sums: the start only has to land in the right basin.
const ALIGNED_SAMPLES: usize = 64;

/// The weighted sums of the Procrustes problem of one frame.
struct Pairs {
    /// Σ w.
    weight: f64,
    /// Σ w x, Σ w ŷ.
    sum_x: Vec<f64>,
    sum_y: Vec<f64>,
    /// Σ w x ŷᵀ and Σ w ŷ ŷᵀ (n×n, row-major).
    xy: Vec<f64>,
    yy: Vec<f64>,
}

impl Pairs {
    fn new(n: usize) -> Self {
        Pairs {
            weight: 0.0,
            sum_x: vec![0.0; n],
            sum_y: vec![0.0; n],
            xy: vec![0.0; n * n],
            yy: vec![0.0; n * n],
        }
    }

    fn add(&mut self, w: f64, x: &[f64], y: &[f64]) {
        let n = x.len();
        self.weight += w;
        for a in 0..n {
            self.sum_x[a] += w * x[a];
            self.sum_y[a] += w * y[a];
            for b in 0..n {
                self.xy[a * n + b] += w * x[a] * y[b];
                self.yy[a * n + b] += w * y[a] * y[b];
            }
        }
    }

    /// The transform of `group` that best maps ŷ onto x; `None` when the
    /// expected positions do not determine it (too few, or all on a line
    /// for a rotation of space).
    fn solve(&self, group: Group) -> Option<Transform> {
        let n = self.sum_x.len();
        if self.weight <= 0.0 || !self.weight.is_finite() {
            return None;
        }
        let xm: Vec<f64> = self.sum_x.iter().map(|s| s / self.weight).collect();
        let ym: Vec<f64> = self.sum_y.iter().map(|s| s / self.weight).collect();
        // Centred cross- and auto-covariances.
        let c = DMatrix::from_fn(n, n, |a, b| {
            self.xy[a * n + b] / self.weight - xm[a] * ym[b]
        });
        let cyy = DMatrix::from_fn(n, n, |a, b| {
            self.yy[a * n + b] / self.weight - ym[a] * ym[b]
        });
        let translate = |q: &DMatrix<f64>| -> Vec<f64> {
            (0..n)
                .map(|a| xm[a] - (0..n).map(|b| q[(a, b)] * ym[b]).sum::<f64>())
                .collect()
        };
        let flat = |m: &DMatrix<f64>| -> Vec<f64> {
            (0..n)
                .flat_map(|a| (0..n).map(move |b| m[(a, b)]))
                .collect()
        };
        if group == Group::Translation {
            return Transform::translation(&translate(&DMatrix::identity(n, n))).ok();
        }
        let svd = c.clone().svd(true, true);
        let (u, vt) = (svd.u?, svd.v_t?);
        let mut d = DMatrix::identity(n, n);
        d[(n - 1, n - 1)] = (&u * &vt).determinant().signum();
        let r = &u * &d * &vt;
        let spread = cyy.trace();
        // A rotation is determined when the expected positions span at
        // least n − 1 directions (nalgebra sorts the singular values).
        let sv = &svd.singular_values;
        if spread <= 0.0 || sv[n - 2] <= 1e-9 * sv[0] {
            return None;
        }
        let scale = (0..n)
            .map(|i| svd.singular_values[i] * d[(i, i)])
            .sum::<f64>()
            / spread;
        let similar = |s: f64| {
            let q = &r * s;
            (flat(&r), translate(&q))
        };
        match group {
            Group::Rigid => {
                let (r, v) = similar(1.0);
                Transform::rigid(&r, &v).ok()
            }
            Group::Similarity if scale > 0.0 => {
                let (r, v) = similar(scale);
                Transform::similarity(scale, &r, &v).ok()
            }
            Group::Affine => {
                // Least squares Q = C C_yy⁻¹, the similarity when that is
                // singular or reverses orientation.
                let (inv, _) =
                    linear_inverse(&flat(&cyy), n, "spread of the expected positions").ok()?;
                let q = &c * DMatrix::from_row_slice(n, n, &inv);
                if q.determinant() > 0.0 {
                    return Transform::affine(&flat(&q), &translate(&q)).ok();
                }
                let q = &r * scale.max(f64::MIN_POSITIVE);
                Transform::affine(&flat(&q), &translate(&q)).ok()
            }
            _ => None,
        }
    }
}

impl Problem<'_> {
    /// The time-aligned start: every frame's context from its own view (the
    /// module's Procrustes problem). `None` when no time or no position is
    /// observed, the group fixes the origin (rotations, scalings), or some
    /// frame's view does not determine its context.
    pub(super) fn time_aligned_start(&self) -> Result<Option<Vec<Transform>>> {
        if !self.group.translates() {
            return Ok(None);
        }
        let mut start = Vec::with_capacity(self.frames);
        for p in 0..self.frames {
            // Time is in frame 0's slot of a joint model, in every frame's of
            // a classic one.
            let of = |role: Role, frame: usize| {
                self.entries
                    .iter()
                    .filter(move |e| e.role == role && e.frame == frame)
            };
            let times: Vec<_> = if of(Role::Time, p).next().is_some() {
                of(Role::Time, p).collect()
            } else {
                of(Role::Time, 0).collect()
            };
            let positions: Vec<_> = of(Role::Position, p).collect();
            if times.is_empty() || positions.is_empty() {
                return Ok(None);
            }
            let parts: Vec<usize> = times.iter().chain(&positions).map(|e| e.part).collect();
            let view = marginal(&self.gmm, &parts, "frame view for the time-aligned start")?;
            let inputs: Vec<usize> = (0..times.len()).collect();
            let gmr = Gmr::new(&view, &inputs, GmrOptions::default())
                .map_err(|e| TpGmmError::stats(format!("regression in frame {p}'s view"), e))?;
            let n = self.n;
            let mut pairs = Pairs::new(n);
            let mut t = Vec::new();
            let stride = self.samples.div_ceil(ALIGNED_SAMPLES);
            for x in self.data.chunks_exact(self.width()).step_by(stride) {
                t.clear();
                for e in &times {
                    t.extend_from_slice(&x[e.src.clone()]);
                }
                let Ok(expected) = gmr.predict_mixture(&t) else {
                    continue;
                };
                for (h, g) in expected.priors().iter().zip(expected.components()) {
                    let d = g.manifold().dim();
                    for (m, e) in positions.iter().enumerate() {
                        let y = &g.mean()[m * n..(m + 1) * n];
                        let trace: f64 = (m * n..(m + 1) * n).map(|a| g.cov()[a * d + a]).sum();
                        if trace > 0.0 {
                            pairs.add(h / trace, &x[e.src.clone()], y);
                        }
                    }
                }
            }
            match pairs.solve(self.group) {
                Some(t) => start.push(t),
                None => return Ok(None),
            }
        }
        Ok(Some(start))
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    /// Pairs (ŷ, x = t(ŷ)) of a transform at scattered points, with weights.
    fn pairs_of(t: &Transform) -> Pairs {
        let n = t.dim();
        let mut pairs = Pairs::new(n);
        for i in 0..12 {
            let y: Vec<f64> = (0..n)
                .map(|a| ((i * (a + 2) * 7919) % 23) as f64 / 3.0 - 3.5)
                .collect();
            pairs.add(0.5 + (i % 3) as f64, &t.apply(&y), &y);
        }
        pairs
    }

    fn assert_same(a: &Transform, b: &Transform) {
        for (x, y) in a.linear().iter().zip(b.linear()) {
            assert!((x - y).abs() < 1e-12, "{a:?} vs {b:?}");
        }
        for (x, y) in a.translation_part().iter().zip(b.translation_part()) {
            assert!((x - y).abs() < 1e-11, "{a:?} vs {b:?}");
        }
    }

    #[test]
    fn exact_pairs_give_the_transform_back_in_every_group_with_a_translation() {
        let rot3 = riepbd_manifold_core::rotation::rotation_matrix_exp(&[0.3, -0.5, 1.1]);
        let cases = [
            Transform::translation(&[2.0, -1.0]).unwrap(),
            Transform::se2(2.5, [4.0, -3.0]).unwrap(),
            Transform::rigid(&rot3, &[1.0, 2.0, -0.5]).unwrap(),
            Transform::similarity(1.7, &[0.6, -0.8, 0.8, 0.6], &[-2.0, 5.0]).unwrap(),
            Transform::affine(&[1.2, 0.4, -0.3, 0.8], &[0.5, 0.25]).unwrap(),
        ];
        for t in &cases {
            let got = pairs_of(t).solve(t.group()).expect("determined");
            assert_eq!(got.group(), t.group());
            assert_same(&got, t);
        }
        // A reflection is not a rotation: the closest rotation is returned.
        let mirror = Transform::affine(&[1.0, 0.0, 0.0, -1.0], &[0.0, 0.0]).unwrap();
        let got = pairs_of(&mirror).solve(Group::Rigid).unwrap();
        let det = got.linear()[0] * got.linear()[3] - got.linear()[1] * got.linear()[2];
        assert!((det - 1.0).abs() < 1e-12);
    }

    #[test]
    fn positions_on_one_point_or_a_line_in_space_do_not_determine_a_rotation() {
        let mut point = Pairs::new(2);
        for _ in 0..5 {
            point.add(1.0, &[1.0, 2.0], &[0.0, 0.0]);
        }
        assert!(point.solve(Group::Rigid).is_none());
        // A translation is still determined by one point.
        let t = point.solve(Group::Translation).unwrap();
        assert_eq!(t.translation_part(), [1.0, 2.0]);
        let mut line = Pairs::new(3);
        for i in 0..5 {
            let y = [i as f64, 0.0, 0.0];
            line.add(1.0, &y, &y);
        }
        assert!(line.solve(Group::Rigid).is_none());
        assert!(Pairs::new(2).solve(Group::Rigid).is_none());
    }
}
