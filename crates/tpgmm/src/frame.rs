//! Task parameters (A, b) of one frame on the task manifold (thesis §2.5.5,
//! §4.3.1, eqs. 4.5–4.10).
//!
//! A frame maps local (context-independent) points to the global frame by
//!
//! Ψ(x) = Exp_b(A Log_e(x))  (4.9),  Ψ⁻¹(x) = Exp_e(A⁻¹ Log_b(x))  (4.10),
//!
//! with e the origin of the task manifold, and Gaussians by (4.5)–(4.6)
//! ([`Gaussian::transform`]). On R^n this is x ↦ A x + b.

use std::fmt;

use riepbd_manifold_core::{Batch, BatchMut, Manifold, SharedManifold};
use riepbd_stats::{Gaussian, Gmm};

use crate::error::{Result, TpGmmError, finite};
use crate::task::{Role, TaskSpace};
use crate::transform::{Transform, linear_inverse};
use riepbd_manifold_core::InputError;

/// The task parameters of one frame: A, a d×d linear map on T_eM (row-major),
/// and b, a point of the task manifold M.
#[derive(Clone)]
pub struct Frame {
    manifold: SharedManifold,
    a: Vec<f64>,
    a_inv: Vec<f64>,
    b: Vec<f64>,
    log_abs_det: f64,
}

impl fmt::Debug for Frame {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        f.debug_struct("Frame")
            .field("manifold", &self.manifold.label())
            .field("a", &self.a)
            .field("b", &self.b)
            .finish()
    }
}

impl PartialEq for Frame {
    fn eq(&self, other: &Self) -> bool {
        *self.manifold == *other.manifold && self.a == other.a && self.b == other.b
    }
}

impl Frame {
    /// Task parameters from A (d×d, row-major) and b (a point of `manifold`).
    ///
    /// # Errors
    /// Wrong sizes, non-finite A, a singular A ([`TpGmmError::Singular`]), or
    /// a b that is not on the manifold.
    pub fn new(manifold: SharedManifold, a: Vec<f64>, b: Vec<f64>) -> Result<Self> {
        let d = manifold.dim();
        if a.len() != d * d {
            return Err(TpGmmError::Input(InputError::Shape {
                what: format!("task-parameter matrix A on {}", manifold.label()),
                expected: d * d,
                got: a.len(),
            }));
        }
        finite(&a, &|| "task-parameter matrix A".into())?;
        manifold
            .check(&b)
            .map_err(|e| TpGmmError::manifold("task-parameter point b", e))?;
        let (a_inv, log_abs_det) = linear_inverse(&a, d, "task-parameter matrix A")?;
        Ok(Frame {
            manifold,
            a,
            a_inv,
            b,
            log_abs_det,
        })
    }

    /// The identity frame: A = I, b = e.
    #[must_use]
    pub fn identity(manifold: SharedManifold) -> Self {
        let d = manifold.dim();
        let a = crate::transform::identity(d);
        Frame {
            b: manifold.origin(),
            a_inv: a.clone(),
            a,
            manifold,
            log_abs_det: 0.0,
        }
    }

    /// The task manifold.
    #[must_use]
    pub fn manifold(&self) -> &SharedManifold {
        &self.manifold
    }

    /// A (d×d, row-major).
    #[must_use]
    pub fn a(&self) -> &[f64] {
        &self.a
    }

    /// A⁻¹ (d×d, row-major).
    #[must_use]
    pub fn a_inverse(&self) -> &[f64] {
        &self.a_inv
    }

    /// b.
    #[must_use]
    pub fn b(&self) -> &[f64] {
        &self.b
    }

    /// log |det A|.
    #[must_use]
    pub fn log_abs_det(&self) -> f64 {
        self.log_abs_det
    }

    /// Ψ(x) = Exp_b(A Log_e x) (eq. 4.9): a local point in the global frame.
    ///
    /// # Errors
    /// An invalid point, or x on the cut locus of e.
    pub fn apply(&self, x: &[f64]) -> Result<Vec<f64>> {
        let mut out = vec![0.0; x.len()];
        self.apply_batch(x, &mut out)?;
        Ok(out)
    }

    /// Ψ⁻¹(x) = Exp_e(A⁻¹ Log_b x) (eq. 4.10): a global point in the frame.
    ///
    /// # Errors
    /// An invalid point, or x on the cut locus of b.
    pub fn inverse_apply(&self, x: &[f64]) -> Result<Vec<f64>> {
        let mut out = vec![0.0; x.len()];
        self.inverse_batch(x, &mut out)?;
        Ok(out)
    }

    /// Ψ on every row of `data` (N × ambient), written to `out`.
    ///
    /// # Errors
    /// As [`apply`](Self::apply), naming the row.
    pub fn apply_batch(&self, data: &[f64], out: &mut [f64]) -> Result<()> {
        let e = self.manifold.origin();
        self.map_batch(data, out, &e, &self.a, &self.b, "Ψ (eq. 4.9)")
    }

    /// Ψ⁻¹ on every row of `data` (N × ambient): the projection of data into
    /// the frame (Alg. 4.1, line 7).
    ///
    /// # Errors
    /// As [`inverse_apply`](Self::inverse_apply), naming the row.
    pub fn inverse_batch(&self, data: &[f64], out: &mut [f64]) -> Result<()> {
        let e = self.manifold.origin();
        self.map_batch(data, out, &self.b, &self.a_inv, &e, "Ψ⁻¹ (eq. 4.10)")
    }

    /// Exp_to(M Log_from x) over rows.
    fn map_batch(
        &self,
        data: &[f64],
        out: &mut [f64],
        from: &[f64],
        m: &[f64],
        to: &[f64],
        what: &str,
    ) -> Result<()> {
        let man: &dyn Manifold = &*self.manifold;
        let (amb, d) = (man.ambient_dim(), man.dim());
        let err = |e| TpGmmError::manifold(format!("frame map {what}"), e);
        let points = Batch::new(data, amb).map_err(err)?;
        let n = points.len();
        if out.len() != data.len() {
            return Err(TpGmmError::Input(InputError::Shape {
                what: format!("output of the frame map {what}"),
                expected: data.len(),
                got: out.len(),
            }));
        }
        let mut logs = vec![0.0; n * d];
        man.log_batch(
            Batch::broadcast(from, n).map_err(err)?,
            points,
            BatchMut::new(&mut logs, d).map_err(err)?,
        )
        .map_err(err)?;
        let mut mapped = vec![0.0; n * d];
        for (u, v) in logs.chunks_exact(d).zip(mapped.chunks_exact_mut(d)) {
            for i in 0..d {
                v[i] = (0..d).map(|j| m[i * d + j] * u[j]).sum();
            }
        }
        man.exp_batch(
            Batch::broadcast(to, n).map_err(err)?,
            Batch::new(&mapped, d).map_err(err)?,
            BatchMut::new(out, amb).map_err(err)?,
        )
        .map_err(err)
    }

    /// A Gaussian of the frame in the global frame, eqs. (4.5)–(4.6).
    ///
    /// # Errors
    /// A Gaussian on another manifold, or the stats layer's errors.
    pub fn gaussian(&self, g: &Gaussian) -> Result<Gaussian> {
        self.same_manifold(g.manifold())?;
        g.transform(&self.a, &self.b)
            .map_err(|e| TpGmmError::stats("contextualising a Gaussian", e))
    }

    /// Every component of a mixture in the global frame (Alg. 4.2, lines 2–5).
    ///
    /// # Errors
    /// As [`gaussian`](Self::gaussian), naming the component.
    pub fn gmm(&self, gmm: &Gmm) -> Result<Gmm> {
        self.same_manifold(gmm.manifold())?;
        let comps = gmm
            .components()
            .iter()
            .enumerate()
            .map(|(k, g)| {
                g.transform(&self.a, &self.b)
                    .map_err(|e| TpGmmError::stats(format!("contextualising component {k}"), e))
            })
            .collect::<Result<Vec<_>>>()?;
        Gmm::new(gmm.priors().to_vec(), comps)
            .map_err(|e| TpGmmError::stats("contextualised mixture", e))
    }

    fn same_manifold(&self, m: &SharedManifold) -> Result<()> {
        if **m != *self.manifold {
            return Err(TpGmmError::Mismatch {
                what: "frame and model".into(),
                reason: format!(
                    "the frame is on {} but the model on {}",
                    self.manifold.label(),
                    m.label()
                ),
            });
        }
        Ok(())
    }
}

impl TaskSpace {
    /// The task parameters of a frame placed by `t` (Table 4.3, eqs. 4.7–4.8):
    /// A = blockdiag over the parts of (1 for time, Q for positions, I₃ for
    /// orientations, I for extras), b = (0, v, Ψ_S³(Q), e).
    ///
    /// # Errors
    /// A transform of another dimension than the positions, or a Q whose
    /// closest rotation is not unique while there are orientation parts.
    pub fn frame(&self, t: &Transform) -> Result<Frame> {
        self.frame_with_time(t, 1.0, 0.0)
    }

    /// As [`frame`](Self::frame), with the time parts mapped by
    /// t ↦ `time_scale` t + `time_shift` (the t of eq. B.2).
    ///
    /// # Errors
    /// As [`frame`](Self::frame); a time scale that is not finite and
    /// non-zero.
    pub fn frame_with_time(
        &self,
        t: &Transform,
        time_scale: f64,
        time_shift: f64,
    ) -> Result<Frame> {
        if !(time_scale.is_finite() && time_scale != 0.0 && time_shift.is_finite()) {
            return Err(TpGmmError::Input(InputError::InvalidParameter {
                name: "time scale",
                value: format!("{time_scale} (shift {time_shift})"),
                reason: "must be finite and non-zero, with a finite shift",
            }));
        }
        let n = self.spatial_dim();
        let has_positions = !self.parts_with(Role::Position).is_empty();
        if has_positions && t.dim() != n {
            return Err(TpGmmError::Mismatch {
                what: "transform and task space".into(),
                reason: format!(
                    "the transform acts on R^{} but the positions are {n}-D",
                    t.dim()
                ),
            });
        }
        let m: &dyn Manifold = &**self.manifold();
        let d = m.dim();
        let mut a = vec![0.0; d * d];
        let mut b = m.origin();
        let q = t.linear();
        let orientation = if self.parts_with(Role::Orientation).is_empty() {
            None
        } else {
            Some(t.orientation()?)
        };
        let product = self.product();
        for (i, role) in self.roles().iter().enumerate() {
            let tr = product.tangent_range(i);
            let pr = product.point_range(i);
            let o = tr.start;
            match role {
                Role::Time => {
                    a[o * d + o] = time_scale;
                    b[pr.start] = time_shift;
                }
                Role::Position => {
                    let k = t.dim();
                    for r in 0..k {
                        for c in 0..k {
                            a[(o + r) * d + o + c] = q[r * k + c];
                        }
                    }
                    b[pr].copy_from_slice(t.translation_part());
                }
                Role::Orientation => {
                    for r in 0..3 {
                        a[(o + r) * d + o + r] = 1.0;
                    }
                    b[pr].copy_from_slice(
                        &orientation.expect("computed when there are orientations"),
                    );
                }
                Role::Extra => {
                    for r in tr {
                        a[r * d + r] = 1.0;
                    }
                }
            }
        }
        Frame::new(self.manifold().clone(), a, b)
    }

    /// How the frame `f` places positions, as an affine transform x ↦ Q x + v:
    /// Q the block of A on the first position part, v the part of b there
    /// (what [`frame`](Self::frame) puts in); the identity on Rⁿ when the
    /// task has no position part.
    ///
    /// # Errors
    /// A frame on another manifold, or a singular Q.
    pub fn position_transform(&self, f: &Frame) -> Result<Transform> {
        if **f.manifold() != **self.manifold() {
            return Err(TpGmmError::Mismatch {
                what: "frame and task space".into(),
                reason: format!(
                    "the frame is on {}, the task on {}",
                    f.manifold().label(),
                    self.manifold().label()
                ),
            });
        }
        let n = self.spatial_dim();
        let Some(&i) = self.parts_with(Role::Position).first() else {
            return Transform::affine(&crate::transform::identity(n), &vec![0.0; n]);
        };
        let product = self.product();
        let (o, d) = (product.tangent_range(i).start, self.manifold().dim());
        let q: Vec<f64> = (0..n)
            .flat_map(|r| (0..n).map(move |c| (r, c)))
            .map(|(r, c)| f.a()[(o + r) * d + o + c])
            .collect();
        Transform::affine(&q, &f.b()[product.point_range(i)])
    }
}
