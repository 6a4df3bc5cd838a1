//! Conditioning a Gaussian on a product manifold on some of its parts (thesis
//! §2.5.4, eqs. 2.50–2.52).
//!
//! Split x = (x_I, x_O) into input and output parts. The conditional maximises
//! L = c − ½ Log_μ(x)ᵀ Λ Log_μ(x) over x_O with x_I fixed (2.50–2.51). At the
//! running estimate x the precision is parallel-transported from μ to x,
//! Λ_∥ = Γ_{μ→x} Λ Γᵀ (2.52), and the Gauss–Newton step (Table 2.3) is
//!
//! Δ = Log_{x_O}(μ_O) + Λ_∥OO⁻¹ Λ_∥OI Log_{x_I}(μ_I),  x_O ← Exp_{x_O}(Δ),
//!
//! with conditional covariance Λ_∥OO⁻¹ (Table 2.4).
//!
//! Because the transport of a product acts part by part and is orthogonal,
//! Λ_∥OO⁻¹ Λ_∥OI = −Γ_O Σ_OI Σ_II⁻¹ Γ_Iᵀ, and the fixed point of the
//! iteration has a closed form:
//!
//! x_O = Exp_{μ_O}(Σ_OI Σ_II⁻¹ Log_{μ_I}(x_I)),  Σ_{O|I} = Γ_{μ_O→x_O} (Σ_OO − Σ_OI Σ_II⁻¹ Σ_IO) Γᵀ.
//!
//! [`Conditioner`] precomputes the gain Σ_OI Σ_II⁻¹ and the Schur complement
//! once per Gaussian, which is what GMR evaluates for every query;
//! [`Gaussian::condition`] starts the thesis iteration at the closed form and
//! confirms it. The iteration without transport (Λ in place of Λ_∥) exists to
//! show what the transport buys: its conditional means for inputs on a line do
//! not lie on one geodesic (thesis Fig. 2.17).

use riepbd_manifold_core::linalg;
use riepbd_manifold_core::transport::BlockTransport;
use riepbd_manifold_core::{InputError, Manifold, ManifoldExt, Selection};
use serde::{Deserialize, Serialize};

use crate::error::{Result, StatsError};
use crate::gauss_newton::{self, GaussNewton, GnReport};
use crate::gaussian::Gaussian;
use crate::la::Cholesky;

/// Options of [`Gaussian::condition`] and
/// [`Gaussian::condition_without_transport`].
#[derive(Debug, Clone, Copy, Default, PartialEq, Serialize, Deserialize)]
#[non_exhaustive]
pub struct ConditionOptions {
    /// Stopping rule of the output mean.
    pub gauss_newton: GaussNewton,
}

riepbd_manifold_core::option_setters!(ConditionOptions {
    gauss_newton: GaussNewton
});

impl ConditionOptions {
    /// The checked form of these options.
    ///
    /// # Errors
    /// An invalid Gauss–Newton stopping rule.
    pub fn check(self) -> Result<Self> {
        self.gauss_newton.validate()?;
        Ok(self)
    }
}

/// Whether the precision is parallel-transported to the estimate (eq. 2.52)
/// or read at the estimate as it is (thesis Fig. 2.17).
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
enum Precision {
    Transported,
    Untransported,
}

/// The split of a product manifold into input and output parts.
pub(crate) fn split(
    g: &Gaussian,
    input_parts: &[usize],
    what: &'static str,
) -> Result<(Selection, Selection)> {
    let product = g.manifold().as_product().ok_or(StatsError::NotAProduct {
        what,
        manifold: g.manifold().label(),
    })?;
    let output_parts = product.complement(input_parts);
    if output_parts.is_empty() {
        return Err(StatsError::Input(InputError::InvalidParameter {
            name: "input parts",
            value: format!("{input_parts:?}"),
            reason: "every part is an input: nothing is left to predict",
        }));
    }
    product
        .split(input_parts, &output_parts)
        .map_err(|e| StatsError::at("input parts", e))
}

/// Conditioning of one Gaussian on fixed input parts, precomputed: the input
/// marginal, the gain K = Σ_OI Σ_II⁻¹ and the Schur complement
/// Σ_OO − K Σ_IO.
#[derive(Debug, Clone)]
pub struct Conditioner {
    input: Selection,
    output: Selection,
    /// N(μ_I, Σ_II): the responsibilities of GMR (eq. 2.57).
    input_marginal: Gaussian,
    mean_out: Vec<f64>,
    /// K (d_O × d_I, row-major).
    gain: Vec<f64>,
    /// Σ_OO − K Σ_IO (d_O × d_O).
    schur: Vec<f64>,
}

impl Conditioner {
    /// Precomputes the conditioning of `g` on the parts `input_parts` of its
    /// product manifold; the output is every other part, in order.
    ///
    /// # Errors
    /// [`StatsError::NotAProduct`], invalid parts, or no output part left.
    pub fn new(g: &Gaussian, input_parts: &[usize]) -> Result<Self> {
        let (input, output) = split(g, input_parts, "conditioning")?;
        let d = g.dim();
        let (ii, oo) = (input.tangent_indices(), output.tangent_indices());
        let s_ii = linalg::sub_matrix(g.cov(), d, ii, ii);
        let s_oi = linalg::sub_matrix(g.cov(), d, oo, ii);
        let s_oo = linalg::sub_matrix(g.cov(), d, oo, oo);
        let (di, dout) = (ii.len(), oo.len());
        let chol_ii = Cholesky::new(&s_ii, di, || "input block of the covariance".into())?;
        // K = Σ_OI Σ_II⁻¹: row k of K solves Σ_II kᵀ = (row k of Σ_OI)ᵀ.
        let mut gain = s_oi.clone();
        for row in gain.chunks_exact_mut(di) {
            chol_ii.solve_in_place(row);
        }
        let mut schur = s_oo;
        for a in 0..dout {
            for b in 0..dout {
                let kb: f64 = (0..di).map(|j| gain[a * di + j] * s_oi[b * di + j]).sum();
                schur[a * dout + b] -= kb;
            }
        }
        linalg::symmetrize(&mut schur, dout);
        let mut mean_in = vec![0.0; input.manifold().ambient_dim()];
        let mut mean_out = vec![0.0; output.manifold().ambient_dim()];
        input
            .gather_point(g.mean(), &mut mean_in)
            .map_err(|e| StatsError::at("input mean", e))?;
        output
            .gather_point(g.mean(), &mut mean_out)
            .map_err(|e| StatsError::at("output mean", e))?;
        let input_marginal =
            Gaussian::from_parts(input.manifold().clone(), mean_in, s_ii, &|| {
                "input block of the covariance".into()
            })?;
        Ok(Conditioner {
            input,
            output,
            input_marginal,
            mean_out,
            gain,
            schur,
        })
    }

    /// The input selection.
    #[must_use]
    pub fn input(&self) -> &Selection {
        &self.input
    }

    /// The output selection.
    #[must_use]
    pub fn output(&self) -> &Selection {
        &self.output
    }

    /// The input marginal N(μ_I, Σ_II).
    #[must_use]
    pub fn input_marginal(&self) -> &Gaussian {
        &self.input_marginal
    }

    /// The output mean μ_O.
    #[must_use]
    pub fn mean_out(&self) -> &[f64] {
        &self.mean_out
    }

    /// The tangent vector v = K u_I at μ_O whose exponential is the
    /// conditional mean, from u_I = Log_{μ_I}(x_I).
    pub(crate) fn shift_from_input_log(&self, u_in: &[f64], v: &mut [f64]) {
        let di = u_in.len();
        for (a, va) in v.iter_mut().enumerate() {
            *va = self.gain[a * di..(a + 1) * di]
                .iter()
                .zip(u_in)
                .map(|(k, u)| k * u)
                .sum();
        }
    }

    /// The conditional mean Exp_{μ_O}(K u_I) from u_I = Log_{μ_I}(x_I), using
    /// `v` (d_O numbers) as scratch.
    ///
    /// # Errors
    /// Only from the exponential map.
    pub(crate) fn mean_from_input_log(
        &self,
        u_in: &[f64],
        v: &mut [f64],
        out: &mut [f64],
    ) -> Result<()> {
        self.shift_from_input_log(u_in, v);
        self.output
            .manifold()
            .exp_into(&self.mean_out, v, out)
            .map_err(|e| StatsError::at("conditional mean", e))
    }

    /// The Schur complement Σ_OO − Σ_OI Σ_II⁻¹ Σ_IO, in T_{μ_O}.
    #[must_use]
    pub fn schur(&self) -> &[f64] {
        &self.schur
    }

    /// The conditional Gaussian at input `x_in` from the closed form.
    ///
    /// # Errors
    /// An invalid input point or one on the cut locus of μ_I.
    pub fn condition(&self, x_in: &[f64]) -> Result<Gaussian> {
        let u = self
            .input_marginal
            .manifold()
            .log(self.input_marginal.mean(), x_in)
            .map_err(|e| StatsError::at("conditioning input", e))?;
        self.condition_from_input_log(&u)
    }

    /// [`condition`](Self::condition) from u_I = Log_{μ_I}(x_I), for callers
    /// that have computed it already (GMR's responsibilities).
    pub(crate) fn condition_from_input_log(&self, u_in: &[f64]) -> Result<Gaussian> {
        let om = self.output.manifold();
        let mut v = vec![0.0; om.dim()];
        let mut mean = vec![0.0; om.ambient_dim()];
        self.mean_from_input_log(u_in, &mut v, &mut mean)?;
        let cov = self.cov_at(&mean)?;
        Gaussian::from_parts(om.clone(), mean, cov, &|| "conditional covariance".into())
    }

    /// The Schur complement transported from μ_O to `x_out`.
    pub(crate) fn cov_at(&self, x_out: &[f64]) -> Result<Vec<f64>> {
        let om = &**self.output.manifold();
        crate::gaussian::transport_covariance(om, &self.mean_out, x_out, &self.schur)
    }
}

impl Gaussian {
    /// The conditional N(x_O | x_I) for the input point `x_in` on the parts
    /// `input_parts` of this Gaussian's product manifold (eqs. 2.50–2.52); the
    /// output manifold is the product of the other parts. Returns the
    /// Gauss–Newton report with it.
    ///
    /// # Errors
    /// [`StatsError::NotAProduct`], invalid parts or input, a cut locus, or no
    /// convergence.
    pub fn condition(
        &self,
        input_parts: &[usize],
        x_in: &[f64],
        opts: &ConditionOptions,
    ) -> Result<(Gaussian, GnReport)> {
        self.condition_by(input_parts, x_in, opts, Precision::Transported)
    }

    /// The conditioning of thesis Fig. 2.17, which leaves the precision
    /// where it is instead of parallel-transporting it to the estimate: the
    /// conditional mean then leaves the geodesic the conditioning should
    /// follow. For demonstration and comparison only; use
    /// [`condition`](Self::condition).
    ///
    /// # Errors
    /// As [`condition`](Self::condition).
    pub fn condition_without_transport(
        &self,
        input_parts: &[usize],
        x_in: &[f64],
        opts: &ConditionOptions,
    ) -> Result<(Gaussian, GnReport)> {
        self.condition_by(input_parts, x_in, opts, Precision::Untransported)
    }

    fn condition_by(
        &self,
        input_parts: &[usize],
        x_in: &[f64],
        opts: &ConditionOptions,
        precision: Precision,
    ) -> Result<(Gaussian, GnReport)> {
        let c = Conditioner::new(self, input_parts)?;
        let (input, output) = (&c.input, &c.output);
        input
            .manifold()
            .check(x_in)
            .map_err(|e| StatsError::at("conditioning input", e))?;
        let m: &dyn Manifold = &**self.manifold();
        let om = output.manifold().clone();
        let (d, d_o) = (m.dim(), om.dim());
        let (ii, oo) = (input.tangent_indices(), output.tangent_indices());
        let lambda = self.precision();

        let mut x_out = if precision == Precision::Transported {
            c.condition(x_in)?.mean().to_vec()
        } else {
            c.mean_out.clone()
        };
        let mut joint = self.mean().to_vec();
        input
            .scatter_point(x_in, &mut joint)
            .map_err(|e| StatsError::at("conditioning input", e))?;
        let mut eps = vec![0.0; d];
        let mut gamma = BlockTransport::new(m);
        let mut lam_t = lambda.clone();
        let mut last: Option<Cholesky> = None;
        let what = || "conditional mean".to_string();
        let report =
            gauss_newton::iterate(&*om, &opts.gauss_newton, &what, &mut x_out, |xo, delta| {
                output
                    .scatter_point(xo, &mut joint)
                    .map_err(|e| StatsError::at("conditional mean", e))?;
                m.log_into(&joint, self.mean(), &mut eps).map_err(|e| {
                    StatsError::at("Log of the mean at the conditional estimate", e)
                })?;
                if precision == Precision::Transported {
                    gamma
                        .set(m, self.mean(), &joint)
                        .map_err(|e| StatsError::at("transport of the precision", e))?;
                    gamma
                        .congruence(&lambda, &mut lam_t)
                        .map_err(|e| StatsError::at("transport of the precision", e))?;
                }
                let l_oo = linalg::sub_matrix(&lam_t, d, oo, oo);
                let l_oi = linalg::sub_matrix(&lam_t, d, oo, ii);
                let chol = Cholesky::new(&l_oo, d_o, || "output block of the precision".into())?;
                for (a, da) in delta.iter_mut().enumerate() {
                    *da = (0..ii.len())
                        .map(|j| l_oi[a * ii.len() + j] * eps[ii[j]])
                        .sum();
                }
                chol.solve_in_place(delta);
                for (da, &o) in delta.iter_mut().zip(oo) {
                    *da += eps[o];
                }
                last = Some(chol);
                Ok(riepbd_manifold_core::numeric::norm(&eps))
            })?;
        let cov = last.expect("at least one iteration ran").inverse();
        let g = Gaussian::from_parts(om, x_out, cov, &|| "conditional covariance".into())?;
        Ok((g, report))
    }
}
