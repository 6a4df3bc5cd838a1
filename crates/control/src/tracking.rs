//! Finite-horizon discrete LQR that tracks a sequence of Gaussians
//! N(μ_t, Σ_t), t = 0 … T − 1 — typically a GMR trajectory P(p | t), the
//! time-dependent synergies suggested at the end of thesis §3.5.
//!
//! Each step has its own chart: the state ξ_t = [Log_{μ_t}(p); Γ_{p→μ_t} v]
//! lives in T_{μ_t}M × R^d and the cost is ξ_tᵀ Q_t ξ_t + u_tᵀ R u_t with
//! Q_t = blockdiag((Σ_t + r I)⁻¹, 0). Over one sample period the mechanical
//! system (3.2) moves ξ by its zero-order-hold discretisation (A_d, B_d); the
//! state is then re-expressed at μ_{t+1}, to first order
//! Log_{μ_{t+1}}(Exp_{μ_t} ε) ≈ Γ_t ε + Log_{μ_{t+1}}(μ_t) with
//! Γ_t = Γ_{μ_t→μ_{t+1}} (exact on R^n). The step dynamics are affine,
//!
//! ξ_{t+1} = Â_t ξ_t + B̂_t u_t + c_t,  Â_t = diag(Γ_t, Γ_t) A_d,
//! B̂_t = diag(Γ_t, Γ_t) B_d,  c_t = [Log_{μ_{t+1}}(μ_t); 0],
//!
//! and the value function ξᵀ P_t ξ + 2 s_tᵀ ξ + const follows the backward
//! recursion from P_{T−1} = Q_{T−1}, s_{T−1} = 0:
//!
//! S = R + B̂ᵀ P B̂,  K_t = S⁻¹ B̂ᵀ P Â,  k_t = S⁻¹ B̂ᵀ (P c + s),
//! P_t = Q_t + Âᵀ P (Â − B̂ K_t),  s_t = (Â − B̂ K_t)ᵀ (P c + s),
//!
//! with P, s those of step t + 1. The control is u_t = −K_t ξ_t − k_t ∈ T_{μ_t}M.

use faer::Mat;
use riepbd_manifold_core::{InputError, Manifold, SharedManifold};
use riepbd_stats::{Gaussian, Gmr};

use crate::dense::{Dense, sym_in_place};
use crate::discretization::discretize;
use crate::error::{ControlError, Result};
use crate::lqr::{
    LqrConfig, SampledPlant, Trajectory, apply_gain, check_rate, dim_err, from_row_major, plant,
    row_major, tangent_state, tracking_cost,
};

/// Time-varying gains that track a sequence of Gaussians.
#[derive(Debug, Clone)]
pub struct TrackingLqr {
    manifold: SharedManifold,
    /// μ_t, row by row.
    means: Vec<f64>,
    /// K_t (d × 2d row-major), one after the other.
    gains: Vec<f64>,
    /// k_t (d), one after the other.
    offsets: Vec<f64>,
    /// P_t (2d × 2d row-major), one after the other.
    values: Vec<f64>,
    config: LqrConfig,
    rate_hz: f64,
    steps: usize,
}

impl TrackingLqr {
    /// The gains for the targets `targets` (one per sample at `rate_hz`).
    ///
    /// # Errors
    /// Fewer than two targets, targets on different manifolds, consecutive
    /// means at each other's cut locus, a bad configuration or rate, or a
    /// singular R + B̂ᵀ P B̂.
    pub fn new(targets: &[Gaussian], config: &LqrConfig, rate_hz: f64) -> Result<Self> {
        if targets.len() < 2 {
            return Err(InputError::invalid(
                "targets",
                targets.len(),
                "a tracking horizon needs at least two targets",
            )
            .into());
        }
        check_rate(rate_hz)?;
        let manifold = targets[0].manifold().clone();
        let m: &dyn Manifold = &*manifold;
        let d = m.dim();
        for (t, g) in targets.iter().enumerate() {
            let gm = g.manifold();
            if **gm != *manifold {
                return Err(InputError::invalid(
                    "targets",
                    format_args!(
                        "target {t} on {} (the first is on {})",
                        gm.label(),
                        m.label()
                    ),
                    "all targets must live on one manifold",
                )
                .into());
            }
        }
        let par = config.riccati.par;
        let dense = Dense::new(par);
        let (a, b, r) = plant(d, config)?;
        let (ad, bd) = discretize(a.as_ref(), b.as_ref(), 1.0 / rate_hz, par)?;
        let n = 2 * d;
        let steps = targets.len();
        let mut gains = vec![0.0; steps * d * n];
        let mut offsets = vec![0.0; steps * d];
        let mut values = vec![0.0; steps * n * n];
        let mut p = tracking_cost(targets[steps - 1].cov(), d, config.regularization, par)?;
        let mut s = Mat::<f64>::zeros(n, 1);
        values[(steps - 1) * n * n..].copy_from_slice(&row_major(&p));
        let mut gamma = vec![0.0; d * d];
        let mut back = vec![0.0; d];
        for t in (0..steps - 1).rev() {
            let (mu, mu_next) = (targets[t].mean(), targets[t + 1].mean());
            m.transport_matrix_into(mu, mu_next, &mut gamma)
                .map_err(|e| {
                    ControlError::at(format!("transport from target {t} to {}", t + 1), e)
                })?;
            m.log_into(mu_next, mu, &mut back).map_err(|e| {
                ControlError::at(format!("Log between targets {} and {t}", t + 1), e)
            })?;
            // diag(Γ, Γ) A_d and diag(Γ, Γ) B_d
            let g2 = Mat::from_fn(n, n, |i, j| {
                if (i < d) == (j < d) {
                    gamma[(i % d) * d + j % d]
                } else {
                    0.0
                }
            });
            let ah = dense.mul(&g2, &ad);
            let bh = dense.mul(&g2, &bd);
            let c = Mat::from_fn(n, 1, |i, _| if i < d { back[i] } else { 0.0 });
            let pb = dense.mul(&p, &bh);
            let sm = &r + dense.mul(bh.transpose(), &pb);
            let llt = dense
                .llt(&sm)
                .ok_or_else(|| ControlError::NotPositiveDefinite {
                    what: format!("R + B̂ᵀ P B̂ at step {t}"),
                    min_eigenvalue: 0.0,
                })?;
            let k = llt.solve(dense.mul(pb.transpose(), &ah));
            let w = dense.mul(&p, &c) + &s;
            let kk = llt.solve(dense.mul(bh.transpose(), &w));
            let closed = &ah - dense.mul(&bh, &k);
            let q = tracking_cost(targets[t].cov(), d, config.regularization, par)?;
            let mut p_next = &q + dense.mul3(ah.transpose(), &p, &closed);
            sym_in_place(&mut p_next);
            s = dense.mul(closed.transpose(), &w);
            p = p_next;
            gains[t * d * n..(t + 1) * d * n].copy_from_slice(&row_major(&k));
            for i in 0..d {
                offsets[t * d + i] = kk[(i, 0)];
            }
            values[t * n * n..(t + 1) * n * n].copy_from_slice(&row_major(&p));
        }
        // the last step has no future: u = 0 there
        let means = targets
            .iter()
            .flat_map(|g| g.mean().iter().copied())
            .collect();
        let out = TrackingLqr {
            manifold,
            means,
            gains,
            offsets,
            values,
            config: config.clone(),
            rate_hz,
            steps,
        };
        if let Some(k) = out
            .gains
            .iter()
            .chain(&out.offsets)
            .position(|v| !v.is_finite())
        {
            return Err(ControlError::NonFinite {
                what: "tracking gains".into(),
                row: k,
                col: 0,
                value: f64::INFINITY,
            });
        }
        Ok(out)
    }

    /// The gains for a GMR trajectory: `inputs` holds the query points of the
    /// GMR input (e.g. times), row by row, one per control sample.
    ///
    /// # Errors
    /// A failing GMR query, or as [`new`](Self::new).
    pub fn from_gmr(gmr: &Gmr, inputs: &[f64], config: &LqrConfig, rate_hz: f64) -> Result<Self> {
        let targets = gmr
            .predict_batch(inputs)
            .map_err(|e| ControlError::stats("GMR trajectory for tracking", e))?;
        Self::new(&targets, config, rate_hz)
    }

    /// Number of samples T.
    #[must_use]
    pub fn len(&self) -> usize {
        self.steps
    }

    /// Whether the horizon is empty (never, for a constructed value).
    #[must_use]
    pub fn is_empty(&self) -> bool {
        self.steps == 0
    }

    /// The tangent dimension d.
    #[must_use]
    pub fn dim(&self) -> usize {
        self.manifold.dim()
    }

    /// μ_t.
    #[must_use]
    pub fn mean(&self, t: usize) -> &[f64] {
        let a = self.manifold.ambient_dim();
        &self.means[t * a..(t + 1) * a]
    }

    /// K_t (d × 2d, row-major).
    #[must_use]
    pub fn gain(&self, t: usize) -> &[f64] {
        let dn = self.dim() * 2 * self.dim();
        &self.gains[t * dn..(t + 1) * dn]
    }

    /// k_t (d).
    #[must_use]
    pub fn offset(&self, t: usize) -> &[f64] {
        let d = self.dim();
        &self.offsets[t * d..(t + 1) * d]
    }

    /// P_t (2d × 2d, row-major), the quadratic part of the cost-to-go.
    #[must_use]
    pub fn value_matrix(&self, t: usize) -> &[f64] {
        let nn = 4 * self.dim() * self.dim();
        &self.values[t * nn..(t + 1) * nn]
    }

    /// The tangent state ξ_t = [Log_{μ_t}(p); Γ_{p→μ_t} v] into `xi` (2d).
    ///
    /// # Errors
    /// An out-of-range t, invalid state, wrong sizes or the cut locus of μ_t.
    pub fn state_into(
        &self,
        t: usize,
        point: &[f64],
        velocity: &[f64],
        xi: &mut [f64],
    ) -> Result<()> {
        self.check_step(t)?;
        tangent_state(&*self.manifold, self.mean(t), point, velocity, xi, &|| {
            format!(" at step {t}")
        })
    }

    /// u_t = −K_t ξ_t − k_t ∈ T_{μ_t}M for the state (p, v), into `u` (d).
    ///
    /// # Errors
    /// As [`state_into`](Self::state_into).
    pub fn control_into(
        &self,
        t: usize,
        point: &[f64],
        velocity: &[f64],
        u: &mut [f64],
    ) -> Result<()> {
        let d = self.dim();
        if u.len() != d {
            return Err(dim_err("control output u", d, u.len()));
        }
        let mut xi = vec![0.0; 2 * d];
        self.state_into(t, point, velocity, &mut xi)?;
        apply_gain(self.gain(t), &xi, u);
        for (ui, ki) in u.iter_mut().zip(self.offset(t)) {
            *ui -= ki;
        }
        Ok(())
    }

    fn check_step(&self, t: usize) -> Result<()> {
        if t >= self.steps {
            return Err(InputError::invalid("t", t, "beyond the tracking horizon").into());
        }
        Ok(())
    }

    /// Simulates the tracking closed loop over the horizon, as
    /// [`crate::lqr::simulate`] does for a fixed set point (ZOH in T_pM,
    /// geodesic step, velocity transport); the states are those of each
    /// step's chart and the Lyapunov column holds the cost-to-go ξᵀ P_t ξ.
    ///
    /// # Errors
    /// An invalid start, or a state reaching a cut locus.
    pub fn simulate(&self, start: &[f64], velocity: &[f64]) -> Result<Trajectory> {
        let m: &dyn Manifold = &*self.manifold;
        let d = m.dim();
        m.check(start)
            .map_err(|e| ControlError::at("start point", e))?;
        if velocity.len() != d {
            return Err(dim_err("start velocity", d, velocity.len()));
        }
        let plant = SampledPlant::new(d, &self.config, self.rate_hz)?;
        let dense = Dense::new(self.config.riccati.par);
        let amb = m.ambient_dim();
        let mut traj = Trajectory::with_capacity(self.steps, amb, d);
        let (mut p, mut v) = (start.to_vec(), velocity.to_vec());
        let (mut xi, mut u, mut f) = (vec![0.0; 2 * d], vec![0.0; d], vec![0.0; d]);
        let mut p_next = vec![0.0; amb];
        for t in 0..self.steps {
            self.state_into(t, &p, &v, &mut xi)?;
            self.control_into(t, &p, &v, &mut u)?;
            let pm = from_row_major(self.value_matrix(t), 2 * d, 2 * d);
            let x = Mat::from_fn(2 * d, 1, |i, _| xi[i]);
            let cost_to_go = dense.mul3(x.transpose(), &pm, &x)[(0, 0)];
            traj.push(t as f64 * plant.dt, &p, &v, &xi, &u, cost_to_go);
            if t + 1 == self.steps {
                break;
            }
            m.transport_into(self.mean(t), &p, &u, &mut f)
                .map_err(|e| ControlError::at(format!("force transport at step {t}"), e))?;
            plant.step(m, &mut p, &mut v, &f, &mut p_next)?;
        }
        Ok(traj)
    }
}
