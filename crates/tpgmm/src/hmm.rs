//! The state activation order of a TP-GMM as a hidden Markov model (the
//! thesis's own proposal, §4.6 and §6.2.1, to fix context-inference failures
//! caused by states activated in the wrong order).
//!
//! The states are the K components. The initial distribution and the
//! transition matrix are estimated once, at fit time, from the responsibilities
//! of consecutive samples of every demonstration:
//!
//! π⁰_k ∝ Σ_demos γ_{0,k},  A_ij ∝ Σ_demos Σ_n γ_{n,i} γ_{n+1,j},
//!
//! each with a small floor so that no sequence is impossible. In context
//! inference the E-step then uses the forward–backward posteriors instead of
//! the independent responsibilities (4.11), which also makes inference from a
//! partially observed or untimed motion meaningful.

use serde::{Deserialize, Serialize};

use crate::error::{Result, TpGmmError};
use riepbd_manifold_core::InputError;

/// Added to every count before normalisation.
pub const FLOOR: f64 = 1e-6;

/// Initial distribution and transitions over the K states.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct StateOrder {
    /// π⁰_k.
    pub initial: Vec<f64>,
    /// A_ij = P(state j at n + 1 | state i at n), K × K row-major.
    pub transitions: Vec<f64>,
}

impl StateOrder {
    /// Estimates the order from the responsibilities (N × K, row-major) of
    /// demonstrations stored one after the other with the given lengths.
    ///
    /// # Errors
    /// Lengths that do not add up to the rows of `resp`.
    pub fn estimate(resp: &[f64], k: usize, lengths: &[usize]) -> Result<Self> {
        let total: usize = lengths.iter().sum();
        if total * k != resp.len() {
            return Err(TpGmmError::Input(InputError::Shape {
                what: "responsibilities for the state order".into(),
                expected: total * k,
                got: resp.len(),
            }));
        }
        let mut initial = vec![FLOOR; k];
        let mut counts = vec![FLOOR; k * k];
        let mut start = 0;
        for &len in lengths {
            let rows = &resp[start * k..(start + len) * k];
            if len > 0 {
                for (a, g) in initial.iter_mut().zip(&rows[..k]) {
                    *a += g;
                }
            }
            for pair in rows.chunks_exact(k).collect::<Vec<_>>().windows(2) {
                for i in 0..k {
                    for j in 0..k {
                        counts[i * k + j] += pair[0][i] * pair[1][j];
                    }
                }
            }
            start += len;
        }
        let s: f64 = initial.iter().sum();
        initial.iter_mut().for_each(|v| *v /= s);
        for row in counts.chunks_exact_mut(k) {
            let s: f64 = row.iter().sum();
            row.iter_mut().for_each(|v| *v /= s);
        }
        Ok(StateOrder {
            initial,
            transitions: counts,
        })
    }

    /// Checks the order against `k` states: an initial distribution of K
    /// entries and a K × K transition matrix, each a probability vector
    /// (finite, non-negative, summing to 1 within 1e-6) row by row.
    ///
    /// # Errors
    /// [`TpGmmError::Mismatch`] naming the entry or row that is wrong.
    pub fn validate(&self, k: usize) -> Result<()> {
        let wrong = |reason: String| {
            Err(TpGmmError::Mismatch {
                what: "state order".into(),
                reason,
            })
        };
        if self.initial.len() != k || self.transitions.len() != k * k {
            return wrong(format!(
                "{} initial probabilities and {} transitions for {k} components \
                 (K and K × K are needed)",
                self.initial.len(),
                self.transitions.len()
            ));
        }
        let rows = std::iter::once(("the initial distribution".to_string(), &self.initial[..]))
            .chain(
                self.transitions
                    .chunks_exact(k)
                    .enumerate()
                    .map(|(i, row)| (format!("row {i} of the transitions"), row)),
            );
        for (what, row) in rows {
            if let Some((j, p)) = row
                .iter()
                .enumerate()
                .find(|(_, p)| !(p.is_finite() && **p >= 0.0))
            {
                return wrong(format!("entry {j} of {what} is {p}, not a probability"));
            }
            let sum: f64 = row.iter().sum();
            if (sum - 1.0).abs() > 1e-6 {
                return wrong(format!("{what} sums to {sum}, not 1"));
            }
        }
        Ok(())
    }

    /// The number of states.
    #[must_use]
    pub fn len(&self) -> usize {
        self.initial.len()
    }

    /// Whether there are no states.
    #[must_use]
    pub fn is_empty(&self) -> bool {
        self.initial.is_empty()
    }

    /// Forward–backward posteriors from log emissions ln b_nk (N × K): writes
    /// the posteriors γ_nk over `log_emission` and returns ln P(x_1..N).
    ///
    /// Scaled recursions in the linear domain (each row's emissions divided
    /// by their maximum, the scale kept in log form), so long sequences
    /// neither underflow nor need a log-sum-exp per transition.
    pub fn posteriors(&self, log_emission: &mut [f64]) -> f64 {
        let k = self.len();
        let n = log_emission.len() / k;
        if n == 0 {
            return 0.0;
        }
        let mut log_scale = 0.0;
        let mut b = vec![0.0; n * k];
        for (row, out) in log_emission.chunks_exact(k).zip(b.chunks_exact_mut(k)) {
            let m = row.iter().copied().fold(f64::NEG_INFINITY, f64::max);
            log_scale += m;
            for (o, e) in out.iter_mut().zip(row) {
                *o = (e - m).exp();
            }
        }
        let a = &self.transitions;
        let mut alpha = vec![0.0; n * k];
        let mut c = vec![0.0; n];
        for t in 0..n {
            for j in 0..k {
                let prior = if t == 0 {
                    self.initial[j]
                } else {
                    (0..k).map(|i| alpha[(t - 1) * k + i] * a[i * k + j]).sum()
                };
                alpha[t * k + j] = prior * b[t * k + j];
            }
            let s: f64 = alpha[t * k..(t + 1) * k].iter().sum();
            c[t] = if s > 0.0 { s } else { f64::MIN_POSITIVE };
            alpha[t * k..(t + 1) * k]
                .iter_mut()
                .for_each(|v| *v /= c[t]);
        }
        let mut beta = vec![1.0; k];
        let mut next = vec![0.0; k];
        for t in (0..n).rev() {
            let post = &mut log_emission[t * k..(t + 1) * k];
            let mut s = 0.0;
            for j in 0..k {
                post[j] = alpha[t * k + j] * beta[j];
                s += post[j];
            }
            post.iter_mut().for_each(|v| *v /= s);
            if t > 0 {
                for i in 0..k {
                    next[i] = (0..k)
                        .map(|j| a[i * k + j] * b[t * k + j] * beta[j])
                        .sum::<f64>()
                        / c[t];
                }
                std::mem::swap(&mut beta, &mut next);
            }
        }
        log_scale + c.iter().map(|v| v.ln()).sum::<f64>()
    }
}
