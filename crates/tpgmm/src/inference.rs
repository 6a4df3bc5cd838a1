//! Context inference (thesis §4.3.4): the context θ^c = (Q_p, v_p)_{p=1..P}
//! of an observed motion, with the model fixed, by EM.
//!
//! With Y_n(θ) the observation x_n projected into the P frames and stacked as
//! in modeling (Ψ_p⁻¹ of eq. 4.10), the density of x_n is the model density of
//! Y_n times the volume change of the projection, so the log-likelihood is
//!
//! ℓ(θ) = Σ_n ln Σ_k π_k N(Y_n(θ) | μ_k, Σ_k) − N Σ_p m ln |det Q_p|,
//!
//! m the number of position parts. This equals (4.11)–(4.13) with the
//! contextualised Gaussians of (4.5)–(4.6) whenever those are exact (rigid
//! motions, affine maps of R^n) and keeps the between-frame correlations of
//! a joint model.
//!
//! - **E-step** (4.11): responsibilities γ_nk at the current θ, computed with
//!   the inflated covariances Σ_k + λI of (4.15) during the first
//!   `regularized_steps` iterations.
//! - **M-step** (4.13): maximise Σ_nk γ_nk ln N(Y_n(θ) | μ_k, Σ_k) − N Σ_p m ln|det Q_p|
//!   over the context manifold (SE(n) = SO(n) × Rⁿ, Aff(n) = GL(n) × Rⁿ, …) by
//!   Gauss–Newton on the whitened residuals r_nk = L_k⁻¹ Log_{μ_k}(Y_n) in the
//!   local coordinates of [`Transform::retract`], with a backtracking
//!   (Armijo) line search. The Jacobian is analytic for positions
//!   (∂y/∂ω = −E y, ∂y/∂v = −Q⁻¹) and orientations (the derivative of the
//!   polar rotation, then ∂y = −½ R(y)ᵀ ω in body coordinates); the
//!   differential of Log_μ at a curved part is taken by central differences
//!   of the manifold's own exp and log.
//! - **Multi-start**: several initial contexts, advanced in lockstep in
//!   parallel; a start that reaches another's context is merged into it, one
//!   that falls `prune_gap` nats per sample below the best is stopped; the
//!   largest final likelihood wins.
//! - **Partial observation**: the data may hold only some task parts (e.g.
//!   positions without time, §4.4.2); the model is marginalised to them.

use std::ops::Range;

use riepbd_manifold_core::rotation::{self, Quat};
use riepbd_manifold_core::{Batch, BatchMut, Manifold, SharedManifold};
use riepbd_stats::{Gaussian, Gmm, log_sum_exp};

use crate::error::{Result, TpGmmError};
use crate::frame::Frame;
use crate::model::TpGmm;
use crate::task::Role;
use crate::transform::{Group, Transform, embed3, linear_inverse};

/// Where inference starts.
#[derive(Debug, Clone, PartialEq)]
pub enum Starts {
    /// The identity context in every frame (the thesis's single start).
    Identity,
    /// `rotations` rotations about z evenly spaced over a full turn, each with
    /// the translation that maps the model's mean position onto the data's.
    Grid {
        /// Number of rotations (8 covers ±22.5° of any true angle).
        rotations: usize,
    },
    /// Given contexts, one transform per frame each.
    Given(Vec<Vec<Transform>>),
}

/// Options of [`infer`].
#[derive(Debug, Clone, PartialEq)]
pub struct InferenceOptions {
    /// The group every frame's context is searched in.
    pub group: Group,
    /// The task parts present in the data, in the data's column order; by
    /// default all parts.
    pub observed: Option<Vec<usize>>,
    /// λ of the E-step regularisation (4.15).
    pub lambda: f64,
    /// Number of first EM iterations that use λ.
    pub regularized_steps: usize,
    /// Initial contexts.
    pub starts: Starts,
    /// Cap on EM iterations per start.
    pub max_iter: usize,
    /// Stop when the average log-likelihood per sample changes by less.
    pub tol: f64,
    /// Gauss–Newton iterations per M-step.
    pub m_step_iterations: usize,
    /// Use the model's state order as an HMM: forward–backward posteriors
    /// in the E-step and the HMM likelihood for convergence and the result.
    pub hmm: bool,
    /// Starts whose average log-likelihood per sample falls this far below
    /// the best start's, three iterations after the regularised ones, are
    /// stopped (a gap of 10 is a likelihood ratio of e^(10 N)); infinity
    /// runs every start to convergence.
    pub prune_gap: f64,
}

impl InferenceOptions {
    /// Plain maximum likelihood in `group` from 8 rotations, no regularisation.
    #[must_use]
    pub fn new(group: Group) -> Self {
        InferenceOptions {
            group,
            observed: None,
            lambda: 0.0,
            regularized_steps: 0,
            starts: Starts::Grid { rotations: 8 },
            max_iter: 100,
            tol: 1e-8,
            m_step_iterations: 1,
            hmm: false,
            prune_gap: 10.0,
        }
    }

    /// The thesis's procedure (§4.4.1): identity start, λ for the first
    /// `steps` iterations.
    #[must_use]
    pub fn thesis(group: Group, lambda: f64, steps: usize) -> Self {
        InferenceOptions {
            lambda,
            regularized_steps: steps,
            starts: Starts::Identity,
            ..InferenceOptions::new(group)
        }
    }
}

/// The inferred context.
#[derive(Debug, Clone)]
pub struct Inferred {
    /// The transform of every frame.
    pub transforms: Vec<Transform>,
    /// The same as task parameters (A, b).
    pub frames: Vec<Frame>,
    /// Average log-likelihood per sample at the inferred context.
    pub log_likelihood: f64,
    /// EM iterations of the winning start.
    pub iterations: usize,
    /// Whether the winning start converged before the cap.
    pub converged: bool,
    /// Index of the winning start.
    pub start: usize,
    /// Final average log-likelihood of every start.
    pub start_log_likelihoods: Vec<f64>,
}

/// One stacked part of the observed problem: where it comes from in a data
/// row and where it goes in the stacked point.
#[derive(Debug, Clone)]
struct Entry {
    frame: usize,
    role: Role,
    src: Range<usize>,
    dst: Range<usize>,
    dst_t: Range<usize>,
    part: usize,
}

/// The inference problem for one data set: the observed model and the maps.
pub(crate) struct Problem<'a> {
    gmm: Gmm,
    whiten: Vec<Vec<f64>>,
    entries: Vec<Entry>,
    frames: usize,
    group: Group,
    n: usize,
    gp: usize,
    generators: Vec<Vec<f64>>,
    data: &'a [f64],
    samples: usize,
    positions: usize,
    has_orientation: bool,
    /// Every stacked part is Euclidean (residuals are differences).
    flat: bool,
    /// Λ_k = Σ_k⁻¹ of every component.
    precision: Vec<Vec<f64>>,
    /// The state order, when inference runs as an HMM.
    order: Option<crate::hmm::StateOrder>,
    ln_priors: Vec<f64>,
}

/// The per-frame quantities of a context used by the projection.
struct FrameMaps {
    q_inv: Vec<f64>,
    b: Quat,
    log_det: f64,
    /// S = Rᵀ Q₃ of the polar decomposition (orientations only).
    s: [f64; 9],
}

impl<'a> Problem<'a> {
    pub(crate) fn new(model: &TpGmm, data: &'a [f64], opts: &InferenceOptions) -> Result<Self> {
        let task = model.task();
        let product = task.product();
        let observed: Vec<usize> = opts
            .observed
            .clone()
            .unwrap_or_else(|| (0..product.len()).collect());
        let sub = product
            .select(&observed)
            .map_err(|e| TpGmmError::manifold("observed parts", e))?;
        let width = sub.manifold().ambient_dim();
        if data.is_empty() || !data.len().is_multiple_of(width) {
            return Err(TpGmmError::Shape {
                what: format!(
                    "observed data (rows of {width} numbers on {})",
                    sub.manifold().label()
                ),
                expected: (data.len() / width + 1) * width,
                got: data.len(),
            });
        }
        for (i, row) in data.chunks_exact(width).enumerate() {
            sub.manifold()
                .check(row)
                .map_err(|e| TpGmmError::manifold(format!("observed sample {i}"), e))?;
        }
        let layout = model.layout();
        let kind = model.kind();
        let frames = model.frame_count();
        let mut stacked_parts = Vec::new();
        let mut planned = Vec::new();
        for p in 0..frames {
            let mut src = 0;
            for &i in &observed {
                let amb = product.part(i).expect("selected above").ambient_dim();
                let role = task.roles()[i];
                let keep = role.is_local() || p == 0 || kind == crate::ModelKind::Classic;
                if keep {
                    planned.push((p, role, src..src + amb));
                    stacked_parts.push(layout.slot[p][i]);
                }
                src += amb;
            }
        }
        let gmm = marginal_gmm(model.stacked(), &stacked_parts)?;
        let sp: SharedManifold = gmm.manifold().clone();
        let entries = planned
            .into_iter()
            .enumerate()
            .map(|(j, (frame, role, src))| {
                let (dst, dst_t) = match sp.as_product() {
                    Some(pr) if stacked_parts.len() > 1 => (pr.point_range(j), pr.tangent_range(j)),
                    _ => (0..sp.ambient_dim(), 0..sp.dim()),
                };
                Entry {
                    frame,
                    role,
                    src,
                    dst,
                    dst_t,
                    part: j,
                }
            })
            .collect::<Vec<_>>();
        let n = task.spatial_dim();
        let group = opts.group;
        let gp = group.params(n);
        let generators = (0..group.linear_params(n))
            .map(|j| group.linear_generator(n, j))
            .collect();
        let whiten = gmm
            .components()
            .iter()
            .map(|g| g.cholesky().inverse_lower())
            .collect();
        let positions = observed
            .iter()
            .filter(|&&i| task.roles()[i] == Role::Position)
            .count();
        let has_orientation = observed
            .iter()
            .any(|&i| task.roles()[i] == Role::Orientation);
        let flat = match sp.as_product() {
            Some(pr) => pr
                .parts()
                .iter()
                .all(|q| crate::task::euclidean_dim(&**q).is_some()),
            None => crate::task::euclidean_dim(&*sp).is_some(),
        };
        let ln_priors = gmm.priors().iter().map(|p| p.ln()).collect();
        let precision = gmm.components().iter().map(Gaussian::precision).collect();
        let order = opts.hmm.then(|| model.state_order().clone());
        Ok(Problem {
            order,
            flat,
            precision,
            ln_priors,
            gmm,
            whiten,
            entries,
            frames,
            group,
            n,
            gp,
            generators,
            data,
            samples: data.len() / width,
            positions,
            has_orientation,
        })
    }

    fn maps(&self, t: &Transform) -> Result<FrameMaps> {
        let n = self.n;
        let (q_inv, log_det) = match t.group() {
            // Q⁻¹ = Qᵀ and det Q = 1 on SO(n).
            Group::Rotation | Group::Rigid => {
                let q = t.linear();
                ((0..n * n).map(|i| q[(i % n) * n + i / n]).collect(), 0.0)
            }
            _ => linear_inverse(t.linear(), n, "linear part of a context")?,
        };
        let (b, s) = if self.has_orientation {
            let q3 = embed3(t.linear(), n);
            let r = rotation::closest_rotation(&q3)
                .map_err(|e| TpGmmError::manifold("closest rotation of a context", e))?;
            (
                rotation::quat_from_matrix(&r),
                rotation::mat3_transpose_mul(&r, &q3),
            )
        } else {
            (
                [1.0, 0.0, 0.0, 0.0],
                [1.0, 0.0, 0.0, 0.0, 1.0, 0.0, 0.0, 0.0, 1.0],
            )
        };
        Ok(FrameMaps {
            q_inv,
            b,
            log_det,
            s,
        })
    }

    /// Y_n(θ) for every sample, and the log-volume term Σ_p m ln|det Q_p|.
    fn project(&self, theta: &[Transform], maps: &[FrameMaps]) -> (Vec<f64>, f64) {
        let amb = self.gmm.manifold().ambient_dim();
        let width = self.data.len() / self.samples;
        let n = self.n;
        let mut y = vec![0.0; self.samples * amb];
        for (x, out) in self.data.chunks_exact(width).zip(y.chunks_exact_mut(amb)) {
            for e in &self.entries {
                let src = &x[e.src.clone()];
                let dst = &mut out[e.dst.clone()];
                match e.role {
                    Role::Position => {
                        let (qi, v) = (&maps[e.frame].q_inv, theta[e.frame].translation_part());
                        for r in 0..n {
                            dst[r] = (0..n).map(|c| qi[r * n + c] * (src[c] - v[c])).sum();
                        }
                    }
                    Role::Orientation => {
                        let q = [src[0], src[1], src[2], src[3]];
                        dst.copy_from_slice(&rotation::quat_conj_mul(&maps[e.frame].b, &q));
                    }
                    Role::Time | Role::Extra => dst.copy_from_slice(src),
                }
            }
        }
        let vol = maps.iter().map(|m| m.log_det).sum::<f64>() * self.positions as f64;
        (y, vol)
    }

    /// Everything the E-step, the objective and the gradient need at θ.
    fn evaluate(&self, theta: &[Transform]) -> Result<Eval> {
        let maps = theta
            .iter()
            .map(|t| self.maps(t))
            .collect::<Result<Vec<_>>>()?;
        let (y, vol) = self.project(theta, &maps);
        let m: &dyn Manifold = &**self.gmm.manifold();
        let (amb, d, ns, k) = (m.ambient_dim(), m.dim(), self.samples, self.gmm.len());
        let mut res = vec![0.0; k * ns * d];
        if self.flat {
            for (g, block) in self
                .gmm
                .components()
                .iter()
                .zip(res.chunks_exact_mut(ns * d))
            {
                let mu = g.mean();
                for (yi, ri) in y.chunks_exact(amb).zip(block.chunks_exact_mut(d)) {
                    for a in 0..d {
                        ri[a] = yi[a] - mu[a];
                    }
                }
            }
        } else {
            let err = |e| TpGmmError::manifold("residual of the projected observation", e);
            for (g, block) in self
                .gmm
                .components()
                .iter()
                .zip(res.chunks_exact_mut(ns * d))
            {
                m.log_batch(
                    Batch::broadcast(g.mean(), ns).map_err(err)?,
                    Batch::new(&y, amb).map_err(err)?,
                    BatchMut::new(block, d).map_err(err)?,
                )
                .map_err(err)?;
            }
        }
        // Whitened residuals r = L⁻¹ u and ln π_k + ln N_k(Y_n).
        let mut white = vec![0.0; k * ns * d];
        let mut lp = vec![0.0; ns * k];
        for c in 0..k {
            let p = &self.whiten[c];
            let base = self.ln_priors[c] + self.gmm.components()[c].log_normalizer();
            for i in 0..ns {
                let o = (c * ns + i) * d;
                whiten(p, &res[o..o + d], &mut white[o..o + d]);
                let q: f64 = white[o..o + d].iter().map(|x| x * x).sum();
                lp[i * k + c] = base - 0.5 * q;
            }
        }
        Ok(Eval {
            y,
            vol,
            white,
            lp,
            posterior: None,
            maps,
        })
    }

    /// Φ(θ) = ½ Σ γ ‖L⁻¹ Log_μk(Y_n)‖² + N vol(θ), the M-step objective (to minimise).
    fn objective(&self, ev: &Eval, gamma: &[f64]) -> f64 {
        let (ns, k) = (self.samples, self.gmm.len());
        let d = ev.white.len() / (ns * k);
        let mut phi = 0.0;
        for c in 0..k {
            for i in 0..ns {
                let g = gamma[i * k + c];
                if g != 0.0 {
                    let o = (c * ns + i) * d;
                    phi += 0.5 * g * ev.white[o..o + d].iter().map(|x| x * x).sum::<f64>();
                }
            }
        }
        phi + ns as f64 * ev.vol
    }

    /// Gradient and Gauss–Newton matrix of Φ at θ.
    fn gradient(&self, ev: &Eval, gamma: &[f64]) -> Result<(Vec<f64>, Vec<f64>)> {
        let (maps, y) = (&ev.maps, &ev.y);
        let sm: &dyn Manifold = &**self.gmm.manifold();
        let (amb, d, ns, k) = (sm.ambient_dim(), sm.dim(), self.samples, self.gmm.len());
        let g_total = self.gp * self.frames;
        let n = self.n;
        let nl = self.group.linear_params(n);
        let mut grad = vec![0.0; g_total];
        let mut hess = vec![0.0; g_total * g_total];
        // Polar-derivative rotation vectors ω_R(E_j) per frame and generator.
        let omegas: Vec<Vec<[f64; 3]>> = maps
            .iter()
            .map(|m| {
                self.generators
                    .iter()
                    .map(|e| polar_rotation_rate(&m.s, &embed3(e, n)))
                    .collect()
            })
            .collect();
        let mut dy = vec![0.0; d * g_total];
        let mut dlog = vec![0.0; d * g_total];
        let mut jac = vec![0.0; d * g_total];
        let mut r = vec![0.0; d];
        let (mut gv, mut hm, mut hd) = (vec![0.0; d], vec![0.0; d * d], vec![0.0; d * g_total]);
        let parts = sm.as_product();
        for i in 0..ns {
            let yi = &y[i * amb..(i + 1) * amb];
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
            if self.flat {
                // dLog = I: Σ_k γ J_kᵀ r_k = dYᵀ Σ_k γ Λ_k u_k with Λ_k u_k = P_kᵀ r_k,
                // and Σ_k γ J_kᵀ J_k = dYᵀ (Σ_k γ Λ_k) dY.
                gv.iter_mut().for_each(|v| *v = 0.0);
                hm.iter_mut().for_each(|v| *v = 0.0);
                for c in 0..k {
                    let gam = gamma[i * k + c];
                    if gam < 1e-300 {
                        continue;
                    }
                    let p = &self.whiten[c];
                    let w = &ev.white[(c * ns + i) * d..(c * ns + i + 1) * d];
                    for b in 0..d {
                        let s: f64 = (b..d).map(|a| p[a * d + b] * w[a]).sum();
                        gv[b] += gam * s;
                    }
                    for (h, l) in hm.iter_mut().zip(&self.precision[c]) {
                        *h += gam * l;
                    }
                }
                for col in 0..g_total {
                    grad[col] += (0..d).map(|a| dy[a * g_total + col] * gv[a]).sum::<f64>();
                }
                for a in 0..d {
                    for col in 0..g_total {
                        hd[a * g_total + col] =
                            (0..d).map(|b| hm[a * d + b] * dy[b * g_total + col]).sum();
                    }
                }
                for ca in 0..g_total {
                    for cb in ca..g_total {
                        hess[ca * g_total + cb] += (0..d)
                            .map(|a| dy[a * g_total + ca] * hd[a * g_total + cb])
                            .sum::<f64>();
                    }
                }
                continue;
            }
            for c in 0..k {
                let gam = gamma[i * k + c];
                if gam < 1e-300 {
                    continue;
                }
                let mu = self.gmm.components()[c].mean();
                dlog.copy_from_slice(&dy);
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
                                dlog[(t0 + a) * g_total + col] =
                                    (0..3).map(|b| jl[a * 3 + b] * v[b]).sum();
                            }
                        }
                    }
                }
                let p = &self.whiten[c];
                r.copy_from_slice(&ev.white[(c * ns + i) * d..(c * ns + i + 1) * d]);
                // J = L⁻¹ dLog (lower-triangular L⁻¹).
                for a in 0..d {
                    for col in 0..g_total {
                        jac[a * g_total + col] = (0..=a)
                            .map(|b| p[a * d + b] * dlog[b * g_total + col])
                            .sum();
                    }
                }
                for a in 0..g_total {
                    let mut s = 0.0;
                    for row in 0..d {
                        s += jac[row * g_total + a] * r[row];
                    }
                    grad[a] += gam * s;
                    for b in a..g_total {
                        let mut h = 0.0;
                        for row in 0..d {
                            h += jac[row * g_total + a] * jac[row * g_total + b];
                        }
                        hess[a * g_total + b] += gam * h;
                    }
                }
            }
        }
        for a in 0..g_total {
            for b in 0..a {
                hess[a * g_total + b] = hess[b * g_total + a];
            }
        }
        // d/dε ln|det Q(I + εE)| = tr E, times N m for every frame.
        let vol_weight = ns as f64 * self.positions as f64;
        if vol_weight > 0.0 {
            for p in 0..self.frames {
                for (j, gen_j) in self.generators.iter().enumerate() {
                    let tr: f64 = (0..n).map(|a| gen_j[a * n + a]).sum();
                    grad[p * self.gp + j] += vol_weight * tr;
                }
            }
        }
        Ok((grad, hess))
    }

    /// Turns ln π_k + ln N_k (N × K) into the E-step posteriors: independent
    /// responsibilities (4.11), or forward–backward ones with the HMM.
    /// Returns Σ_n ln p(x_n) (the HMM likelihood with the HMM).
    fn posteriors(&self, lp: &mut [f64]) -> f64 {
        let k = self.gmm.len();
        match &self.order {
            Some(order) => {
                for row in lp.chunks_exact_mut(k) {
                    for (v, lnp) in row.iter_mut().zip(&self.ln_priors) {
                        *v -= lnp;
                    }
                }
                order.posteriors(lp)
            }
            None => lp
                .chunks_exact_mut(k)
                .map(|row| {
                    let s = log_sum_exp(row);
                    row.iter_mut().for_each(|v| *v = (*v - s).exp());
                    s
                })
                .sum(),
        }
    }

    /// The average log-likelihood per sample of an evaluated context, with
    /// its E-step posteriors computed once and kept in the evaluation (the
    /// line search's candidates never need them).
    fn log_likelihood(&self, ev: &mut Eval) -> f64 {
        if let Some((_, ll)) = &ev.posterior {
            return *ll;
        }
        let mut gamma = ev.lp.clone();
        let ll = self.posteriors(&mut gamma) / self.samples as f64 - ev.vol;
        ev.posterior = Some((gamma, ll));
        ll
    }

    /// θ moved by the stacked local step δ.
    fn retract(&self, theta: &[Transform], delta: &[f64]) -> Result<Vec<Transform>> {
        theta
            .iter()
            .enumerate()
            .map(|(p, t)| t.retract(&delta[p * self.gp..(p + 1) * self.gp]))
            .collect()
    }

    /// Gauss–Newton iterations of the M-step with an Armijo line search,
    /// from θ with its evaluation; returns the new θ and its evaluation.
    fn m_step(
        &self,
        mut theta: Vec<Transform>,
        mut ev: Eval,
        gamma: &[f64],
        iterations: usize,
    ) -> Result<(Vec<Transform>, Eval)> {
        let g_total = self.gp * self.frames;
        for _ in 0..iterations {
            let phi = self.objective(&ev, gamma);
            let (grad, mut h) = self.gradient(&ev, gamma)?;
            let trace: f64 = (0..g_total).map(|a| h[a * g_total + a]).sum();
            let damping = 1e-10 * trace.max(1e-300) / g_total as f64;
            for a in 0..g_total {
                h[a * g_total + a] += damping;
            }
            let Some(step) = solve_spd(&h, &grad, g_total) else {
                break;
            };
            let slope: f64 = -grad.iter().zip(&step).map(|(g, s)| g * s).sum::<f64>();
            if slope.is_nan() || slope >= 0.0 {
                break;
            }
            let mut alpha = 1.0;
            let mut accepted = None;
            for _ in 0..30 {
                let delta: Vec<f64> = step.iter().map(|s| -alpha * s).collect();
                if let Ok(cand) = self.retract(&theta, &delta)
                    && let Ok(e) = self.evaluate(&cand)
                    && self.objective(&e, gamma) <= phi + 1e-4 * alpha * slope
                {
                    accepted = Some((cand, e, alpha));
                    break;
                }
                alpha *= 0.5;
            }
            let Some((cand, e, alpha)) = accepted else {
                break;
            };
            theta = cand;
            ev = e;
            let size = alpha * step.iter().map(|s| s * s).sum::<f64>().sqrt();
            if size < 1e-13 {
                break;
            }
        }
        Ok((theta, ev))
    }

    /// One EM iteration of a chain (iteration `it`), or its convergence.
    fn step(
        &self,
        c: &mut Chain,
        it: usize,
        opts: &InferenceOptions,
        inflated: &Option<Gmm>,
    ) -> Result<()> {
        c.iterations = it + 1;
        let regularised = it < opts.regularized_steps && inflated.is_some();
        let ll = self.log_likelihood(&mut c.ev);
        if !regularised && it > opts.regularized_steps && (ll - c.last).abs() < opts.tol {
            c.converged = true;
            return Ok(());
        }
        c.last = ll;
        let gamma = match (regularised, inflated) {
            (true, Some(g)) => {
                let mut gamma = g
                    .joint_log_densities(&c.ev.y, riepbd_stats::Par::default())
                    .map_err(|e| TpGmmError::stats("regularised E-step", e))?;
                self.posteriors(&mut gamma);
                gamma
            }
            _ => c.ev.posterior.take().expect("computed above").0,
        };
        let ev = std::mem::replace(&mut c.ev, Eval::empty());
        let theta = std::mem::take(&mut c.theta);
        (c.theta, c.ev) = self.m_step(theta, ev, &gamma, opts.m_step_iterations)?;
        Ok(())
    }

    /// The starting contexts of `starts`.
    fn starts(&self, starts: &Starts) -> Result<Vec<Vec<Transform>>> {
        let n = self.n;
        match starts {
            Starts::Identity => Ok(vec![vec![Transform::identity(self.group, n)?; self.frames]]),
            Starts::Given(list) => {
                for (s, ctx) in list.iter().enumerate() {
                    if ctx.len() != self.frames {
                        return Err(TpGmmError::Mismatch {
                            what: format!("start {s}"),
                            reason: format!("{} transforms for {} frames", ctx.len(), self.frames),
                        });
                    }
                    if let Some(t) = ctx.iter().find(|t| t.group() != self.group || t.dim() != n) {
                        return Err(TpGmmError::Mismatch {
                            what: format!("start {s}"),
                            reason: format!(
                                "a {:?} transform on R^{} where {:?} on R^{n} is searched",
                                t.group(),
                                t.dim(),
                                self.group
                            ),
                        });
                    }
                }
                Ok(list.clone())
            }
            Starts::Grid { rotations } => {
                let count = (*rotations).max(1);
                let (data_c, model_c) = self.centroids();
                let rotates = !matches!(self.group, Group::Translation | Group::UniformScale);
                let count = if rotates { count } else { 1 };
                (0..count)
                    .map(|r| {
                        let angle = std::f64::consts::TAU * r as f64 / count as f64;
                        let id = Transform::identity(self.group, n)?;
                        let mut delta = vec![0.0; self.gp];
                        if rotates {
                            // The planar generator, or the third (about z) in 3-D.
                            let j = if n == 2 || self.group == Group::Affine {
                                0
                            } else {
                                2
                            };
                            if self.group == Group::Affine {
                                let (s, c) = angle.sin_cos();
                                let rot = if n == 2 {
                                    vec![c, -s, s, c]
                                } else {
                                    vec![c, -s, 0.0, s, c, 0.0, 0.0, 0.0, 1.0]
                                };
                                let mut t = Transform::affine(&rot, &vec![0.0; n])?;
                                if let (Some(dc), Some(mc)) = (&data_c, &model_c) {
                                    let qm = t.apply(mc);
                                    let v: Vec<f64> = (0..n).map(|a| dc[a] - qm[a]).collect();
                                    t = Transform::affine(&rot, &v)?;
                                }
                                return Ok(vec![t; self.frames]);
                            }
                            delta[j] = angle;
                        }
                        let mut t = id.retract(&delta)?;
                        if self.group.translates()
                            && let (Some(dc), Some(mc)) = (&data_c, &model_c)
                        {
                            let qm = t.apply(mc);
                            let mut step = vec![0.0; self.gp];
                            let nl = self.group.linear_params(n);
                            for a in 0..n {
                                step[nl + a] = dc[a] - qm[a];
                            }
                            t = t.retract(&step)?;
                        }
                        Ok(vec![t; self.frames])
                    })
                    .collect()
            }
        }
    }

    /// The mean of the first observed position part in the data, and the
    /// prior-weighted mean of that part in frame 0 of the model.
    fn centroids(&self) -> (Option<Vec<f64>>, Option<Vec<f64>>) {
        let Some(e) = self
            .entries
            .iter()
            .find(|e| e.role == Role::Position && e.frame == 0)
        else {
            return (None, None);
        };
        let width = self.data.len() / self.samples;
        let mut dc = vec![0.0; self.n];
        for x in self.data.chunks_exact(width) {
            for a in 0..self.n {
                dc[a] += x[e.src.start + a] / self.samples as f64;
            }
        }
        let mut mc = vec![0.0; self.n];
        for (pi, g) in self.gmm.priors().iter().zip(self.gmm.components()) {
            for a in 0..self.n {
                mc[a] += pi * g.mean()[e.dst.start + a];
            }
        }
        (Some(dc), Some(mc))
    }
}

/// The observation projected at one context, with its residuals.
struct Eval {
    y: Vec<f64>,
    vol: f64,
    /// L_k⁻¹ Log_{μ_k}(Y_n), K × N × D.
    white: Vec<f64>,
    /// ln π_k + ln N_k(Y_n), N × K.
    lp: Vec<f64>,
    /// The E-step posteriors (N × K) and the average log-likelihood per
    /// sample, computed on demand by `Problem::log_likelihood`.
    posterior: Option<(Vec<f64>, f64)>,
    maps: Vec<FrameMaps>,
}

impl Eval {
    fn empty() -> Self {
        Eval {
            y: Vec::new(),
            vol: 0.0,
            white: Vec::new(),
            lp: Vec::new(),
            posterior: None,
            maps: Vec::new(),
        }
    }
}

/// The EM iterates of one start.
struct Chain {
    theta: Vec<Transform>,
    ev: Eval,
    last: f64,
    iterations: usize,
    converged: bool,
    /// Set when the chain reached the context of another one (they follow
    /// the same deterministic iterates from there) and was stopped.
    merged_into: Option<usize>,
    /// Stopped far below the best start.
    pruned: bool,
    failed: Option<TpGmmError>,
}

impl Chain {
    fn active(&self) -> bool {
        !self.converged && !self.pruned && self.merged_into.is_none() && self.failed.is_none()
    }
}

struct Run {
    theta: Vec<Transform>,
    log_likelihood: f64,
    iterations: usize,
    converged: bool,
}

/// Whether two contexts agree to 1e-5 (relative for translations): from
/// there two EM chains are numerically the same.
fn same_context(a: &[Transform], b: &[Transform]) -> bool {
    a.iter().zip(b).all(|(s, t)| {
        let lin = s
            .linear()
            .iter()
            .zip(t.linear())
            .all(|(x, y)| (x - y).abs() <= 1e-5);
        let tr = s
            .translation_part()
            .iter()
            .zip(t.translation_part())
            .all(|(x, y)| (x - y).abs() <= 1e-5 * (1.0 + x.abs()));
        lin && tr
    })
}

/// Infers the context of the observation `data` (rows of the observed task
/// parts) under `model` by EM (§4.3.4), from every start, in parallel with
/// the `parallel` feature.
///
/// # Errors
/// Data that do not match the observed parts, a group whose dimension does not
/// match the positions, invalid options or starts; a start that fails is
/// skipped unless all fail.
pub fn infer(model: &TpGmm, data: &[f64], opts: &InferenceOptions) -> Result<Inferred> {
    if opts.prune_gap.is_nan() || opts.prune_gap <= 0.0 {
        return Err(TpGmmError::InvalidParameter {
            name: "prune_gap",
            value: opts.prune_gap.to_string(),
            reason: "must be positive (infinity disables pruning)",
        });
    }
    if !(opts.lambda >= 0.0 && opts.lambda.is_finite()) {
        return Err(TpGmmError::InvalidParameter {
            name: "lambda",
            value: opts.lambda.to_string(),
            reason: "must be finite and non-negative",
        });
    }
    let problem = Problem::new(model, data, opts)?;
    let inflated = if opts.lambda > 0.0 && opts.regularized_steps > 0 {
        Some(inflate(&problem.gmm, opts.lambda)?)
    } else {
        None
    };
    let starts = problem.starts(&opts.starts)?;
    // All starts advance in lockstep, in parallel; a start that reaches the
    // context of another is stopped there (the iterates are deterministic).
    let mut chains: Vec<Chain> = map_starts(&starts, |s| {
        let (ev, failed) = match problem.evaluate(s) {
            Ok(ev) => (ev, None),
            Err(e) => (Eval::empty(), Some(e)),
        };
        Chain {
            theta: s.clone(),
            ev,
            last: f64::NEG_INFINITY,
            iterations: 0,
            converged: false,
            merged_into: None,
            pruned: false,
            failed,
        }
    });
    for it in 0..opts.max_iter {
        if !chains.iter().any(Chain::active) {
            break;
        }
        for_each_active(&mut chains, |c| {
            if let Err(e) = problem.step(c, it, opts, &inflated) {
                c.failed = Some(e);
            }
        });
        if it >= opts.regularized_steps + 3 {
            let mut best = f64::NEG_INFINITY;
            for c in chains.iter_mut().filter(|c| c.failed.is_none()) {
                best = best.max(problem.log_likelihood(&mut c.ev));
            }
            for c in chains.iter_mut().filter(|c| c.active()) {
                if problem.log_likelihood(&mut c.ev) < best - opts.prune_gap {
                    c.pruned = true;
                }
            }
        }
        for i in 0..chains.len() {
            if !chains[i].active() {
                continue;
            }
            if let Some(j) = (0..chains.len()).find(|&j| {
                j != i
                    && chains[j].failed.is_none()
                    && chains[j].merged_into.is_none()
                    && (j < i || !chains[j].active())
                    && same_context(&chains[i].theta, &chains[j].theta)
            }) {
                chains[i].merged_into = Some(j);
            }
        }
    }
    for c in chains.iter_mut().filter(|c| c.failed.is_none()) {
        problem.log_likelihood(&mut c.ev);
    }
    let ll_of = |c: &Chain| c.ev.posterior.as_ref().map_or(f64::NEG_INFINITY, |p| p.1);
    let root = |mut i: usize| {
        while let Some(j) = chains[i].merged_into {
            i = j;
        }
        i
    };
    let start_log_likelihoods: Vec<f64> = (0..chains.len())
        .map(|i| {
            let r = &chains[root(i)];
            if r.failed.is_some() {
                f64::NEG_INFINITY
            } else {
                ll_of(r)
            }
        })
        .collect();
    let best = (0..chains.len())
        .filter(|&i| chains[i].failed.is_none() && chains[i].merged_into.is_none())
        .max_by(|&a, &b| start_log_likelihoods[a].total_cmp(&start_log_likelihoods[b]));
    let Some(best) = best else {
        return Err(chains
            .into_iter()
            .find_map(|c| c.failed)
            .expect("no start succeeded, so one failed"));
    };
    let run = chains.swap_remove(best);
    let run = Run {
        log_likelihood: ll_of(&run),
        theta: run.theta,
        iterations: run.iterations,
        converged: run.converged,
    };
    let frames = run
        .theta
        .iter()
        .map(|t| model.task().frame(t))
        .collect::<Result<Vec<_>>>()?;
    Ok(Inferred {
        transforms: run.theta,
        frames,
        log_likelihood: run.log_likelihood,
        iterations: run.iterations,
        converged: run.converged,
        start: best,
        start_log_likelihoods,
    })
}

#[cfg(feature = "parallel")]
fn map_starts<T: Send>(
    starts: &[Vec<Transform>],
    f: impl Fn(&Vec<Transform>) -> T + Sync + Send,
) -> Vec<T> {
    use rayon::prelude::*;
    starts.par_iter().map(f).collect()
}

#[cfg(feature = "parallel")]
fn for_each_active(chains: &mut [Chain], f: impl Fn(&mut Chain) + Sync + Send) {
    use rayon::prelude::*;
    chains.par_iter_mut().filter(|c| c.active()).for_each(f);
}

#[cfg(not(feature = "parallel"))]
fn for_each_active(chains: &mut [Chain], f: impl Fn(&mut Chain) + Sync + Send) {
    chains.iter_mut().filter(|c| c.active()).for_each(f);
}

#[cfg(not(feature = "parallel"))]
fn map_starts<T: Send>(
    starts: &[Vec<Transform>],
    f: impl Fn(&Vec<Transform>) -> T + Sync,
) -> Vec<T> {
    starts.iter().map(f).collect()
}

/// The marginal of a mixture over stacked parts (the mixture itself when all).
fn marginal_gmm(stacked: &Gmm, parts: &[usize]) -> Result<Gmm> {
    let all = stacked
        .manifold()
        .as_product()
        .is_some_and(|p| p.len() == parts.len() && parts.iter().enumerate().all(|(i, &q)| i == q));
    if all {
        Ok(stacked.clone())
    } else {
        crate::model::marginal(stacked, parts, "observed marginal")
    }
}

/// The mixture with Σ_k + λI (eq. 4.15).
fn inflate(gmm: &Gmm, lambda: f64) -> Result<Gmm> {
    let comps = gmm
        .components()
        .iter()
        .map(|g| {
            let d = g.dim();
            let mut cov = g.cov().to_vec();
            for i in 0..d {
                cov[i * d + i] += lambda;
            }
            Gaussian::new(g.manifold().clone(), g.mean().to_vec(), cov)
                .map_err(|e| TpGmmError::stats("regularised E-step covariance", e))
        })
        .collect::<Result<Vec<_>>>()?;
    Gmm::new(gmm.priors().to_vec(), comps).map_err(|e| TpGmmError::stats("regularised mixture", e))
}

/// out = P u for the lower-triangular whitening P = L⁻¹.
fn whiten(p: &[f64], u: &[f64], out: &mut [f64]) {
    let d = u.len();
    for a in 0..d {
        out[a] = (0..=a).map(|b| p[a * d + b] * u[b]).sum();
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
    let inv = nalgebra::Matrix3::from_row_slice(&m).try_inverse();
    match inv {
        Some(mi) => std::array::from_fn(|i| (0..3).map(|j| mi[(i, j)] * w[j]).sum()),
        None => [0.0; 3],
    }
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

/// Solves H x = g for symmetric positive definite H (Cholesky), or None.
fn solve_spd(h: &[f64], g: &[f64], n: usize) -> Option<Vec<f64>> {
    let chol = riepbd_stats::la::Cholesky::new(h, n, || "Gauss-Newton matrix".into()).ok()?;
    let mut x = g.to_vec();
    chol.solve_in_place(&mut x);
    x.iter().all(|v| v.is_finite()).then_some(x)
}

/// Internal access for tests of the M-step gradient.
#[doc(hidden)]
pub mod testing {
    use super::{InferenceOptions, Problem, Result, TpGmm, Transform};

    /// Φ(θ) and its gradient for given responsibilities (N × K).
    ///
    /// # Errors
    /// As [`infer`](super::infer).
    pub fn objective_and_gradient(
        model: &TpGmm,
        data: &[f64],
        opts: &InferenceOptions,
        theta: &[Transform],
        gamma: &[f64],
    ) -> Result<(f64, Vec<f64>)> {
        let p = Problem::new(model, data, opts)?;
        let ev = p.evaluate(theta)?;
        Ok((p.objective(&ev, gamma), p.gradient(&ev, gamma)?.0))
    }
}
