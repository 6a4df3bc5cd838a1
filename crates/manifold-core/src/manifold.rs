//! The [`Manifold`] trait: the geometry every algorithm of riepbd stands on.

use std::fmt;

use rand::{Rng, RngExt};
use rand_distr::StandardNormal;

use crate::{Arg, Batch, BatchMut, ManifoldError, Product, for_each_row, for_each_row3, validate};

/// A Riemannian manifold with its exponential and logarithmic maps and its
/// parallel transport, behind one object-safe, `f64`-only interface.
///
/// # Data conventions
///
/// - A **point** is a slice of [`ambient_dim`](Self::ambient_dim) numbers: R^n → n;
///   S^n → n + 1; unit quaternion → 4 as (w, x, y, z); SO(3) → 9, row-major;
///   SPD(n) → n·n, row-major.
/// - A **tangent vector** at a point `x` is a slice of [`dim`](Self::dim) numbers in
///   an *orthonormal* basis E(x) of T_xM that each manifold documents. The plain
///   dot product of coordinates is the Riemannian metric, so covariances are
///   ordinary d×d SPD matrices. Never compare tangent coordinates taken at
///   different base points without [`transport_into`](Self::transport_into).
/// - The base point comes first, as in Exp_x(v) and Log_x(y) (geomstats puts it last).
///
/// # Errors, not panics
///
/// Every operation validates its inputs: slice lengths, finiteness and
/// membership within [`tol::POINT`](crate::tol::POINT). It returns a
/// [`ManifoldError`] naming the argument and the offending value; it never
/// panics and never returns NaN. [`log_into`](Self::log_into) and
/// [`transport_into`](Self::transport_into) fail with
/// [`ManifoldError::CutLocus`] when the target is on the cut locus of the base.
/// Snapping nearly valid data onto the manifold is never done silently: it is
/// the caller's explicit call to [`project`](Self::project).
///
/// # Batches
///
/// The `*_batch` methods take [`Batch`] views of N rows. Their provided bodies
/// loop over the per-point methods; because a provided method is compiled for
/// each implementing type, the loop calls the per-point method statically, so a
/// batch costs one virtual call however many points it holds. Implementations
/// override them where a batch can share work (e.g. one eigendecomposition of a
/// broadcast SPD base point). Algorithms must call the batched forms in their
/// inner loops.
///
/// # Serialisation
///
/// Implementations are registered with `#[typetag::serde(name = "…")]` under a
/// stable snake_case wire name, so `Box<dyn Manifold>`, `Arc<dyn Manifold>` and
/// every model holding one round-trip through JSON as
/// `{"manifold": "<wire name>", …fields}`. A plugin crate must be linked into
/// the final binary for its name to be known: see `docs/adding-a-manifold.md`.
#[typetag::serde(tag = "manifold")]
pub trait Manifold: Send + Sync + fmt::Debug {
    /// Intrinsic dimension d: the length of a tangent vector.
    fn dim(&self) -> usize;

    /// Number of coordinates of a point.
    fn ambient_dim(&self) -> usize;

    /// A short human-readable name such as `S^2`, `SPD(3)` or `R^3 x Quat`,
    /// used in error messages.
    fn label(&self) -> String;

    /// The reference point e of the thesis (the identity of a group, the pole of
    /// a sphere, the identity matrix of SPD).
    fn origin(&self) -> Vec<f64>;

    /// Distance from any point to its cut locus: `log` is defined and smooth
    /// for targets closer than this (`f64::INFINITY` if it is defined everywhere).
    fn injectivity_radius(&self) -> f64;

    /// Checks that `x` is a point of this manifold.
    ///
    /// # Errors
    /// [`ManifoldError::WrongLength`], [`ManifoldError::NonFinite`],
    /// [`ManifoldError::NotOnManifold`] (naming the constraint and its residual) or
    /// [`ManifoldError::NotPositiveDefinite`].
    fn check(&self, x: &[f64]) -> Result<(), ManifoldError>;

    /// Writes into `out` the point of the manifold nearest to `x` (normalising a
    /// unit vector, the closest rotation of a 3×3 matrix, the symmetric part with
    /// eigenvalues floored for SPD). This is the explicit way to accept data that
    /// is only nearly on the manifold; no other operation repairs its input.
    ///
    /// # Errors
    /// Wrong lengths, non-finite entries, or an `x` too degenerate to project
    /// (the zero vector, a singular matrix).
    fn project(&self, x: &[f64], out: &mut [f64]) -> Result<(), ManifoldError>;

    /// The exponential map: writes Exp_x(v) into `out`.
    ///
    /// # Errors
    /// Invalid `x` or `v`, a wrongly sized `out`, or an overflowing result.
    fn exp_into(&self, x: &[f64], v: &[f64], out: &mut [f64]) -> Result<(), ManifoldError>;

    /// The logarithmic map: writes Log_x(y) into `out`, the tangent vector at `x`
    /// of the minimising geodesic to `y`, with ‖Log_x(y)‖ = dist(x, y).
    ///
    /// # Errors
    /// Invalid points, a wrongly sized `out`, or [`ManifoldError::CutLocus`].
    fn log_into(&self, x: &[f64], y: &[f64], out: &mut [f64]) -> Result<(), ManifoldError>;

    /// Parallel transport of `v ∈ T_xM` to T_yM along the minimising geodesic
    /// from `x` to `y` (the Levi-Civita connection), written into `out`.
    ///
    /// # Errors
    /// Invalid inputs or [`ManifoldError::CutLocus`].
    fn transport_into(
        &self,
        x: &[f64],
        y: &[f64],
        v: &[f64],
        out: &mut [f64],
    ) -> Result<(), ManifoldError>;

    /// The d×d matrix Γ (row-major) of [`transport_into`](Self::transport_into)
    /// from `x` to `y`: transport(x, y, v) = Γ v. It is orthogonal. Covariances
    /// move between tangent spaces as Σ' = Γ Σ Γᵀ (thesis eqs. 2.49, 2.52, 2.61).
    ///
    /// The provided body transports the d basis vectors.
    ///
    /// # Errors
    /// As [`transport_into`](Self::transport_into).
    fn transport_matrix_into(
        &self,
        x: &[f64],
        y: &[f64],
        out: &mut [f64],
    ) -> Result<(), ManifoldError> {
        let d = self.dim();
        validate::length(self, Arg::Output, d * d, out.len())?;
        let mut e = vec![0.0; d];
        let mut col = vec![0.0; d];
        for j in 0..d {
            e[j] = 1.0;
            self.transport_into(x, y, &e, &mut col)?;
            e[j] = 0.0;
            for i in 0..d {
                out[i * d + j] = col[i];
            }
        }
        Ok(())
    }

    /// Whether parallel transport is the identity between any two points, as
    /// on R^n: the space is flat and its tangent coordinates are the same at
    /// every point. [`BlockTransport`](crate::transport::BlockTransport) then
    /// skips this part's transport matrices and only checks its points. The
    /// `flat_transport` law holds a `true` here to an identity
    /// [`transport_matrix_into`](Self::transport_matrix_into).
    fn is_flat(&self) -> bool {
        false
    }

    /// Geodesic distance, equal to ‖Log_x(y)‖.
    ///
    /// # Errors
    /// Invalid points (a target on the cut locus has a distance: implementations
    /// return it where they can).
    fn dist(&self, x: &[f64], y: &[f64]) -> Result<f64, ManifoldError> {
        let mut v = vec![0.0; self.dim()];
        self.log_into(x, y, &mut v)?;
        Ok(crate::numeric::norm(&v))
    }

    /// Writes a random point into `out`, for tests and initialisations. Each
    /// manifold documents its distribution (uniform on compact manifolds).
    ///
    /// # Errors
    /// A wrongly sized `out`.
    fn random_point(&self, rng: &mut dyn Rng, out: &mut [f64]) -> Result<(), ManifoldError>;

    /// Writes a random tangent vector at `x` into `out`: independent standard
    /// normal coordinates, i.e. isotropic in the metric.
    ///
    /// # Errors
    /// An invalid `x` or a wrongly sized `out`.
    fn random_tangent(
        &self,
        x: &[f64],
        rng: &mut dyn Rng,
        out: &mut [f64],
    ) -> Result<(), ManifoldError> {
        self.check(x)?;
        validate::length(self, Arg::Output, self.dim(), out.len())?;
        for o in out.iter_mut() {
            *o = rng.sample(StandardNormal);
        }
        Ok(())
    }

    /// Exp over a batch: row i of `out` is Exp_{x_i}(v_i). A broadcast `x`
    /// ([`Batch::broadcast`]) maps many tangents from one base point.
    ///
    /// On error the rows before the failing one are written and the error is
    /// wrapped in [`ManifoldError::InBatch`] with the row index.
    ///
    /// # Errors
    /// Mismatched batch shapes, or the first failing row.
    fn exp_batch(
        &self,
        x: Batch<'_>,
        v: Batch<'_>,
        mut out: BatchMut<'_>,
    ) -> Result<(), ManifoldError> {
        validate::batch_shapes(self, &x, Some(&v), None, &out, self.ambient_dim())?;
        for_each_row(&x, &v, &mut out, |xi, vi, oi| self.exp_into(xi, vi, oi))
    }

    /// Log over a batch: row i of `out` is Log_{x_i}(y_i).
    ///
    /// # Errors
    /// Mismatched batch shapes, or the first failing row.
    fn log_batch(
        &self,
        x: Batch<'_>,
        y: Batch<'_>,
        mut out: BatchMut<'_>,
    ) -> Result<(), ManifoldError> {
        validate::batch_shapes(self, &x, None, Some(&y), &out, self.dim())?;
        for_each_row(&x, &y, &mut out, |xi, yi, oi| self.log_into(xi, yi, oi))
    }

    /// Transport over a batch: row i of `out` is v_i transported from x_i to y_i.
    ///
    /// # Errors
    /// Mismatched batch shapes, or the first failing row.
    fn transport_batch(
        &self,
        x: Batch<'_>,
        y: Batch<'_>,
        v: Batch<'_>,
        mut out: BatchMut<'_>,
    ) -> Result<(), ManifoldError> {
        validate::batch_shapes(self, &x, Some(&v), Some(&y), &out, self.dim())?;
        for_each_row3(&x, &y, &v, &mut out, |xi, yi, vi, oi| {
            self.transport_into(xi, yi, vi, oi)
        })
    }

    /// This manifold as a [`Product`], if it is one. Products use it to flatten
    /// nested products; algorithms use it to split a joint space into parts.
    fn as_product(&self) -> Option<&Product> {
        None
    }

    /// The standard space this manifold is, in the standard coordinates of
    /// [`Kind`], or `None` (the default) for any other manifold. Algorithms
    /// that act on coordinates directly ask this instead of a label: a
    /// task-parameterized model moves [`Kind::Euclidean`] parts by x ↦ Q x + v
    /// and rotates [`Kind::UnitQuaternion`] parts by left multiplication. A
    /// plugin claims a kind only if its points, tangent basis and transport
    /// are exactly those documented there; the `kind` law checks the
    /// dimensions and origin that follow from the claim.
    fn kind(&self) -> Option<Kind> {
        None
    }
}

/// The standard spaces that algorithms recognise by type (see
/// [`Manifold::kind`]), each with the coordinates they rely on.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Hash)]
#[non_exhaustive]
pub enum Kind {
    /// Rⁿ: a point and a tangent vector are the same n Cartesian coordinates,
    /// Exp_x(v) = x + v, transport is the identity, the origin is 0.
    Euclidean(usize),
    /// Sⁿ ⊂ Rⁿ⁺¹ as unit vectors, origin (0, …, 0, 1) (thesis Table 2.1).
    Sphere(usize),
    /// Unit quaternions (w, x, y, z) with the Hamilton product, q ≡ −q,
    /// origin (1, 0, 0, 0); tangent vectors are half body-frame rotation
    /// vectors, Exp_g(u) = g ∗ Exp_e(u) (thesis Table 2.1, eq. 2.24).
    UnitQuaternion,
    /// Rotation matrices SO(3), row-major, origin I; tangent vectors are
    /// body-frame rotation vectors, Exp_R(ω) = R Exp(ω̃) (eqs. 2.15–2.16).
    RotationMatrix,
    /// n×n symmetric positive definite matrices, row-major, origin I, with
    /// the affine-invariant metric.
    Spd(usize),
}

impl Kind {
    /// (intrinsic dimension, ambient dimension) of the space.
    #[must_use]
    pub fn dims(self) -> (usize, usize) {
        match self {
            Kind::Euclidean(n) => (n, n),
            Kind::Sphere(n) => (n, n + 1),
            Kind::UnitQuaternion => (3, 4),
            Kind::RotationMatrix => (3, 9),
            Kind::Spd(n) => (n * (n + 1) / 2, n * n),
        }
    }

    /// The origin e of the space in its standard coordinates.
    #[must_use]
    pub fn origin(self) -> Vec<f64> {
        match self {
            Kind::Euclidean(n) => vec![0.0; n],
            Kind::Sphere(n) => {
                let mut e = vec![0.0; n + 1];
                e[n] = 1.0;
                e
            }
            Kind::UnitQuaternion => vec![1.0, 0.0, 0.0, 0.0],
            Kind::RotationMatrix | Kind::Spd(_) => {
                let n = if let Kind::Spd(n) = self { n } else { 3 };
                (0..n * n)
                    .map(|i| if i % (n + 1) == 0 { 1.0 } else { 0.0 })
                    .collect()
            }
        }
    }
}

/// Structural equality: two manifolds are equal when their registered wire
/// forms (the JSON of [`Manifold`]'s serialisation, which names the plugin and
/// every parameter) are equal. Products compare part by part, and a product
/// of one part equals that part, as [`Product::wrap`] is transparent
/// everywhere else. Labels play no part: they are for messages.
///
/// The same instance, and products whose parts are the same instances (the
/// selections of one product), compare without serialising anything.
impl<'a, 'b> PartialEq<dyn Manifold + 'b> for dyn Manifold + 'a {
    fn eq(&self, other: &(dyn Manifold + 'b)) -> bool {
        if std::ptr::addr_eq(self, other) {
            return true;
        }
        if self.dim() != other.dim() || self.ambient_dim() != other.ambient_dim() {
            return false;
        }
        match (self.as_product(), other.as_product()) {
            (Some(p), Some(q)) => {
                p.len() == q.len() && p.parts().iter().zip(q.parts()).all(|(a, b)| **a == **b)
            }
            (Some(p), None) if p.len() == 1 => *p.parts()[0] == *other,
            (None, Some(q)) if q.len() == 1 => *self == *q.parts()[0],
            _ => match (serde_json::to_value(self), serde_json::to_value(other)) {
                (Ok(a), Ok(b)) => a == b,
                _ => false,
            },
        }
    }
}

/// Allocating forms of the [`Manifold`] operations, for code outside hot loops.
///
/// Implemented for every manifold, sized or `dyn`.
pub trait ManifoldExt: Manifold {
    /// Exp_x(v) as a new vector.
    ///
    /// # Errors
    /// As [`Manifold::exp_into`].
    fn exp(&self, x: &[f64], v: &[f64]) -> Result<Vec<f64>, ManifoldError> {
        let mut out = vec![0.0; self.ambient_dim()];
        self.exp_into(x, v, &mut out)?;
        Ok(out)
    }

    /// Log_x(y) as a new vector.
    ///
    /// # Errors
    /// As [`Manifold::log_into`].
    fn log(&self, x: &[f64], y: &[f64]) -> Result<Vec<f64>, ManifoldError> {
        let mut out = vec![0.0; self.dim()];
        self.log_into(x, y, &mut out)?;
        Ok(out)
    }

    /// `v` transported from T_xM to T_yM, as a new vector.
    ///
    /// # Errors
    /// As [`Manifold::transport_into`].
    fn transport(&self, x: &[f64], y: &[f64], v: &[f64]) -> Result<Vec<f64>, ManifoldError> {
        let mut out = vec![0.0; self.dim()];
        self.transport_into(x, y, v, &mut out)?;
        Ok(out)
    }

    /// The d×d transport matrix (row-major) as a new vector.
    ///
    /// # Errors
    /// As [`Manifold::transport_matrix_into`].
    fn transport_matrix(&self, x: &[f64], y: &[f64]) -> Result<Vec<f64>, ManifoldError> {
        let d = self.dim();
        let mut out = vec![0.0; d * d];
        self.transport_matrix_into(x, y, &mut out)?;
        Ok(out)
    }

    /// The nearest point of the manifold, as a new vector.
    ///
    /// # Errors
    /// As [`Manifold::project`].
    fn projected(&self, x: &[f64]) -> Result<Vec<f64>, ManifoldError> {
        let mut out = vec![0.0; self.ambient_dim()];
        self.project(x, &mut out)?;
        Ok(out)
    }

    /// A random point (see [`Manifold::random_point`]) as a new vector.
    ///
    /// # Errors
    /// Only if the implementation rejects a buffer of `ambient_dim` numbers.
    fn sample_point(&self, rng: &mut dyn Rng) -> Result<Vec<f64>, ManifoldError> {
        let mut out = vec![0.0; self.ambient_dim()];
        self.random_point(rng, &mut out)?;
        Ok(out)
    }

    /// This manifold behind an [`Arc`](std::sync::Arc), the form products and
    /// models hold: `Product::new(vec![Euclidean::new(3)?.shared(), Quaternion.shared()])`.
    fn shared(self) -> crate::SharedManifold
    where
        Self: Sized + 'static,
    {
        std::sync::Arc::new(self)
    }

    /// A random tangent vector at `x` (see [`Manifold::random_tangent`]).
    ///
    /// # Errors
    /// An invalid `x`.
    fn sample_tangent(&self, x: &[f64], rng: &mut dyn Rng) -> Result<Vec<f64>, ManifoldError> {
        let mut out = vec![0.0; self.dim()];
        self.random_tangent(x, rng, &mut out)?;
        Ok(out)
    }
}

impl<M: Manifold + ?Sized> ManifoldExt for M {}
