//! The Riemannian Gaussian N_M(μ, Σ) of thesis eq. (2.37): a mean μ on the
//! manifold and a covariance Σ in orthonormal coordinates of T_μM,
//!
//! N_M(x | μ, Σ) = ((2π)^d |Σ|)^{-1/2} exp(−½ Log_μ(x)ᵀ Σ⁻¹ Log_μ(x)).
//!
//! The estimators live in their own modules: the maximum-likelihood fit
//! ([`crate::mle`]), the product of Gaussians ([`crate::product`]) and
//! conditioning ([`crate::condition`]); this module holds the type, its
//! density, sampling, marginals and the task-parameter transformation.

use riepbd_manifold_core::linalg;
use std::fmt;

use rand::{Rng, RngExt};
use rand_distr::StandardNormal;
use riepbd_manifold_core::format::{FormatVersion, Versioned};
use riepbd_manifold_core::transport::BlockTransport;
use riepbd_manifold_core::{
    AsRows, Batch, BatchMut, InputError, Manifold, ManifoldError, ManifoldExt, SharedManifold,
};
use serde::{Deserialize, Serialize};

use crate::error::{Result, StatsError};
use crate::la::{self, Cholesky};

/// ln 2π.
pub(crate) const LN_2PI: f64 = 1.837_877_066_409_345_5;

/// The on-disk format version of [`Gaussian`] and [`crate::Gmm`] files.
pub const FORMAT_VERSION: u32 = 1;

/// A Gaussian on a manifold: mean μ (a point) and covariance Σ (d×d SPD,
/// row-major, in the orthonormal tangent coordinates at μ).
///
/// The Cholesky factor of Σ and the normalising constant are kept with it, so
/// densities cost one log map and one triangular solve.
#[derive(Clone, Serialize, Deserialize)]
#[serde(try_from = "GaussianFile", into = "GaussianFile")]
pub struct Gaussian {
    manifold: SharedManifold,
    mean: Vec<f64>,
    cov: Vec<f64>,
    chol: Cholesky,
    /// L⁻¹, the whitening map of the density.
    whiten: Vec<f64>,
    /// −½ (d ln 2π + ln |Σ|).
    log_norm: f64,
}

impl fmt::Debug for Gaussian {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        f.debug_struct("Gaussian")
            .field("manifold", &self.manifold.label())
            .field("mean", &self.mean)
            .field("cov", &self.cov)
            .finish()
    }
}

impl Gaussian {
    /// A Gaussian with mean `mean` (a point of `manifold`) and covariance `cov`
    /// (d×d, row-major).
    ///
    /// # Errors
    /// The mean is not on the manifold; `cov` has the wrong size, is not finite,
    /// not symmetric, or not positive definite (singular).
    pub fn new(manifold: SharedManifold, mean: Vec<f64>, cov: Vec<f64>) -> Result<Self> {
        manifold
            .check(&mean)
            .map_err(|e| StatsError::at("Gaussian mean", e))?;
        let d = manifold.dim();
        let cov = la::checked_symmetric(&cov, d, &|| "Gaussian covariance".into())?;
        Self::from_parts(manifold, mean, cov, &|| "Gaussian covariance".into())
    }

    /// Builds from a checked mean and an exactly symmetric covariance.
    pub(crate) fn from_parts(
        manifold: SharedManifold,
        mean: Vec<f64>,
        cov: Vec<f64>,
        what: &dyn Fn() -> String,
    ) -> Result<Self> {
        let d = manifold.dim();
        let chol = Cholesky::new(&cov, d, what)?;
        let log_norm = -0.5 * (d as f64 * LN_2PI + chol.log_det());
        let whiten = chol.inverse_lower();
        Ok(Gaussian {
            manifold,
            mean,
            cov,
            chol,
            whiten,
            log_norm,
        })
    }

    /// The manifold.
    #[must_use]
    pub fn manifold(&self) -> &SharedManifold {
        &self.manifold
    }

    /// The tangent dimension d.
    #[must_use]
    pub fn dim(&self) -> usize {
        self.manifold.dim()
    }

    /// The mean μ.
    #[must_use]
    pub fn mean(&self) -> &[f64] {
        &self.mean
    }

    /// The covariance Σ (d×d, row-major, in T_μM).
    #[must_use]
    pub fn cov(&self) -> &[f64] {
        &self.cov
    }

    /// The Cholesky factor L of Σ = L Lᵀ.
    #[must_use]
    pub fn cholesky(&self) -> &Cholesky {
        &self.chol
    }

    /// The precision Λ = Σ⁻¹.
    #[must_use]
    pub fn precision(&self) -> Vec<f64> {
        linalg::inverse_from_whitening(&self.whiten, self.dim())
    }

    /// [`precision`](Self::precision) into `out` (d × d).
    pub(crate) fn precision_into(&self, out: &mut [f64]) {
        linalg::inverse_from_whitening_into(&self.whiten, self.dim(), out);
    }

    /// ln of the normalising constant, −½ (d ln 2π + ln |Σ|).
    #[must_use]
    pub fn log_normalizer(&self) -> f64 {
        self.log_norm
    }

    /// The log-density of a tangent vector u = Log_μ(x) (eq. 2.37 in log
    /// space): ln k − ½ ‖L⁻¹u‖².
    #[inline]
    pub(crate) fn log_pdf_tangent(&self, u: &[f64]) -> f64 {
        self.log_norm - 0.5 * la::whitened_sq_norm(&self.whiten, u)
    }

    /// `out(r, ln N)` for the tangent vectors u_r = Log_μ(x_r) stored row by
    /// row in `logs` (d numbers each).
    #[inline]
    pub(crate) fn log_pdf_tangents(&self, logs: &[f64], mut out: impl FnMut(usize, f64)) {
        let ln_k = self.log_norm;
        la::whitened_sq_norms(&self.whiten, logs, self.dim(), |r, q| {
            out(r, ln_k - 0.5 * q)
        });
    }

    /// Squared Mahalanobis distance Log_μ(x)ᵀ Σ⁻¹ Log_μ(x).
    ///
    /// # Errors
    /// Invalid `x`, or `x` on the cut locus of μ.
    pub fn mahalanobis_sq(&self, x: &[f64]) -> Result<f64> {
        let mut u = vec![0.0; self.dim()];
        self.manifold
            .log_into(&self.mean, x, &mut u)
            .map_err(|e| StatsError::at("point given to the Gaussian", e))?;
        let mut s = vec![0.0; self.dim()];
        Ok(self.chol.mahalanobis_sq(&u, &mut s))
    }

    /// ln N_M(x | μ, Σ), eq. (2.37).
    ///
    /// # Errors
    /// Invalid `x`, or `x` on the cut locus of μ.
    pub fn log_pdf(&self, x: &[f64]) -> Result<f64> {
        Ok(self.log_norm - 0.5 * self.mahalanobis_sq(x)?)
    }

    /// N_M(x | μ, Σ), eq. (2.37).
    ///
    /// # Errors
    /// As [`log_pdf`](Self::log_pdf).
    pub fn pdf(&self, x: &[f64]) -> Result<f64> {
        Ok(self.log_pdf(x)?.exp())
    }

    /// ln N_M for N points stored row by row in `points` (N × ambient_dim),
    /// written into `out` (N numbers). One batched log map.
    ///
    /// # Errors
    /// Wrong sizes, or the first invalid point (named by its index).
    pub fn log_pdf_batch(&self, points: &(impl AsRows + ?Sized), out: &mut [f64]) -> Result<()> {
        let (d, n) = (self.dim(), out.len());
        let pts = data_batch(&*self.manifold, points, "points")?;
        if pts.len() != n {
            return Err(StatsError::Input(InputError::Shape {
                what: "log-density output".into(),
                expected: pts.len(),
                got: n,
            }));
        }
        let mut u = vec![0.0; n * d];
        let base = Batch::broadcast(&self.mean, n).map_err(|e| StatsError::at("mean", e))?;
        self.manifold
            .log_batch(base, pts, BatchMut::new(&mut u, d).expect("sized above"))
            .map_err(|e| StatsError::at("points", e))?;
        self.log_pdf_tangents(&u, |r, v| out[r] = v);
        Ok(())
    }

    /// `n` samples Exp_μ(L z), z ~ N(0, I), row by row (n × ambient_dim).
    ///
    /// # Errors
    /// Only if the exponential map fails (it does not for a valid Gaussian).
    pub fn sample(&self, rng: &mut dyn Rng, n: usize) -> Result<Vec<f64>> {
        let d = self.dim();
        let l = self.chol.lower();
        let mut u = vec![0.0; n * d];
        let mut z = vec![0.0; d];
        for row in u.chunks_exact_mut(d) {
            for zi in z.iter_mut() {
                *zi = rng.sample(StandardNormal);
            }
            for i in 0..d {
                row[i] = (0..=i).map(|k| l[i * d + k] * z[k]).sum();
            }
        }
        let amb = self.manifold.ambient_dim();
        let mut out = vec![0.0; n * amb];
        let base = Batch::broadcast(&self.mean, n).map_err(|e| StatsError::at("mean", e))?;
        self.manifold
            .exp_batch(
                base,
                Batch::new(&u, d).expect("sized above"),
                BatchMut::new(&mut out, amb).expect("sized above"),
            )
            .map_err(|e| StatsError::at("sample", e))?;
        Ok(out)
    }

    /// The marginal over some parts of a product manifold: mean and covariance
    /// restricted to the selected parts' coordinates.
    ///
    /// # Errors
    /// [`StatsError::NotAProduct`], or an invalid part list.
    pub fn marginal(&self, parts: &[usize]) -> Result<Gaussian> {
        let product = self.manifold.as_product().ok_or(StatsError::NotAProduct {
            what: "a marginal",
            manifold: self.manifold.label(),
        })?;
        let sel = product
            .select(parts)
            .map_err(|e| StatsError::at("marginal parts", e))?;
        let mut mean = vec![0.0; sel.manifold().ambient_dim()];
        sel.gather_point(&self.mean, &mut mean)
            .map_err(|e| StatsError::at("marginal mean", e))?;
        let idx = sel.tangent_indices();
        let cov = linalg::sub_matrix(&self.cov, self.dim(), idx, idx);
        Gaussian::from_parts(sel.manifold().clone(), mean, cov, &|| {
            "marginal covariance".into()
        })
    }

    /// The Gaussian moved by task parameters A (a d×d linear map on T_eM,
    /// row-major) and b (a point), thesis eqs. (2.53)–(2.54):
    ///
    /// μ_{A,b} = Exp_b(A Log_e(μ)),  Σ_{A,b} = Γ_{b→μ_{A,b}} A Σ_e Aᵀ Γᵀ,
    ///
    /// where e is the manifold's origin and the tangent coordinates A Log_e(μ)
    /// are read at b. The thesis writes (2.54) for a covariance expressed at e;
    /// a covariance at μ ≠ e is first carried to e by parallel transport,
    /// Σ_e = Γ_{μ→e} Σ Γᵀ, which makes the transformation of a fitted Gaussian
    /// equal the fit of transformed data (e.g. left translations of
    /// orientations, rigid motions of poses). On R^n it is A μ + b, A Σ Aᵀ.
    ///
    /// # Errors
    /// Wrong sizes, non-finite A, an invalid b, or μ on the cut locus of e.
    pub fn transform(&self, a: &[f64], b: &[f64]) -> Result<Gaussian> {
        let m = &*self.manifold;
        let d = m.dim();
        if a.len() != d * d {
            return Err(StatsError::Input(InputError::Shape {
                what: "task-parameter matrix A".into(),
                expected: d * d,
                got: a.len(),
            }));
        }
        la::finite(a, &|| "task-parameter matrix A".into())?;
        m.check(b)
            .map_err(|e| StatsError::at("task-parameter point b", e))?;
        let e = m.origin();
        let u = m
            .log(&e, &self.mean)
            .map_err(|err| StatsError::at("Log_e of the Gaussian mean", err))?;
        let mut au = vec![0.0; d];
        linalg::mat_mul(a, &u, d, d, 1, &mut au);
        let mean = m
            .exp(b, &au)
            .map_err(|err| StatsError::at("Exp_b of the transformed mean", err))?;
        let cov_e = transport_covariance(m, &self.mean, &e, &self.cov)?;
        let mut scratch = vec![0.0; d * d];
        let mut cov_a = vec![0.0; d * d];
        linalg::congruence(a, &cov_e, d, &mut scratch, &mut cov_a);
        let cov = transport_covariance(m, b, &mean, &cov_a)?;
        Gaussian::from_parts(self.manifold.clone(), mean, cov, &|| {
            "transformed covariance A Σ Aᵀ (is A singular?)".into()
        })
    }
}

/// Γ S Γᵀ for the transport Γ from `x` to `y` (a covariance moved between
/// tangent spaces), with an error naming the transport.
pub(crate) fn transport_covariance(
    m: &dyn Manifold,
    x: &[f64],
    y: &[f64],
    s: &[f64],
) -> Result<Vec<f64>> {
    let d = m.dim();
    let mut t = BlockTransport::new(m);
    let mut out = vec![0.0; d * d];
    t.set(m, x, y)
        .and_then(|()| t.congruence(s, &mut out))
        .map_err(|e| StatsError::at("parallel transport of a covariance", e))?;
    Ok(out)
}

/// Views `data` as N points of `m` (N × ambient_dim rows: a row-major slice,
/// a batch, an ndarray array).
pub(crate) fn data_batch<'a, D: AsRows + ?Sized>(
    m: &dyn Manifold,
    data: &'a D,
    what: &str,
) -> Result<Batch<'a>> {
    let amb = m.ambient_dim();
    match data.as_rows(amb) {
        Ok(b) => Ok(b),
        Err(ManifoldError::BatchShape { buffer, .. }) => {
            Err(StatsError::Input(InputError::Shape {
                what: format!(
                    "{what} ({buffer} numbers, not a whole number of {amb}-number points of {})",
                    m.label()
                ),
                expected: (buffer / amb.max(1) + 1) * amb,
                got: buffer,
            }))
        }
        Err(ManifoldError::RowWidth { got, .. }) => Err(StatsError::Input(InputError::Shape {
            what: format!("the rows of {what} (points of {})", m.label()),
            expected: amb,
            got,
        })),
        Err(e) => Err(StatsError::at(what.to_string(), e)),
    }
}

/// The serialised form of a [`Gaussian`].
#[derive(Serialize, Deserialize)]
struct GaussianFile {
    format_version: FormatVersion<Gaussian>,
    manifold: SharedManifold,
    mean: Vec<f64>,
    /// Rows of Σ.
    covariance: Vec<Vec<f64>>,
}

impl From<Gaussian> for GaussianFile {
    fn from(g: Gaussian) -> Self {
        let d = g.dim();
        GaussianFile {
            format_version: FormatVersion::new(),
            covariance: g.cov.chunks(d.max(1)).map(<[f64]>::to_vec).collect(),
            manifold: g.manifold,
            mean: g.mean,
        }
    }
}

impl TryFrom<GaussianFile> for Gaussian {
    type Error = StatsError;
    fn try_from(f: GaussianFile) -> Result<Self> {
        let cov: Vec<f64> = f.covariance.into_iter().flatten().collect();
        Gaussian::new(f.manifold, f.mean, cov)
    }
}

impl Versioned for Gaussian {
    const FORMAT_VERSION: u32 = FORMAT_VERSION;
    const FORMAT_NAME: &'static str = "Gaussian";
}
