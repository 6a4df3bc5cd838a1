//! The EM loop of context inference over several starts.
//!
//! Every start is an EM chain: E-step (4.11) at the current context, M-step
//! (4.13), until the average log-likelihood per sample changes by less than
//! the tolerance. The chains advance in lockstep, in parallel where
//! [`InferenceOptions::par`] says; after each iteration
//!
//! - a chain that reaches the context of another one (to 10⁻⁵) is merged into
//!   it: from there both follow the same deterministic iterates;
//! - from [`PRUNE_AFTER`] iterations after the regularised ones, a chain whose
//!   likelihood falls `prune_gap` nats per sample below the best, and which
//!   would not close that gap in [`PRUNE_HORIZON`] more iterations at its
//!   last iteration's rate, is stopped.
//!
//! The chain of largest final likelihood gives the context.

use riepbd_stats::Gmm;
use riepbd_stats::par::{for_each_mut, map_indices};

use super::e_step::inflate;
use super::options::{InferenceOptions, Starts};
use super::problem::Problem;
use super::projection::Eval;
use super::uncertainty::FrameUncertainty;
use crate::error::{Result, TpGmmError};
use crate::frame::Frame;
use crate::model::TpGmm;
use crate::transform::Transform;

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
    /// How well the observation determines each frame's context
    /// ([`FrameUncertainty`]): standard errors, and whether it is
    /// identifiable at all.
    pub uncertainty: Vec<FrameUncertainty>,
    /// The frames that were the same in every demonstration
    /// ([`TpGmm::constant_frames`]) while others moved: left out of the
    /// likelihood (the model marginalised to the frames that moved, whose
    /// views carry what it learned) and reported at their value in the
    /// demonstrations, not identifiable. Empty when every frame was
    /// constant: then the placement of the whole motion is inferred.
    pub constant: Vec<usize>,
}

/// Iterations after the regularised ones before a start may be pruned.
const PRUNE_AFTER: usize = 3;

/// A start still climbing fast enough to close its gap to the best within
/// this many iterations is not pruned: one that ends best can trail by more
/// than the gap for its first iterations.
const PRUNE_HORIZON: f64 = 10.0;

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

impl Problem<'_> {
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
                    .joint_log_densities(&c.ev.y, opts.par)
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
}

/// The chain of largest final likelihood of a search, and its start.
struct Won {
    chain: Chain,
    start: usize,
}

/// Runs EM from every start in lockstep (merging and pruning as the module
/// says); returns the winning chain and every start's final likelihood.
///
/// # Errors
/// The first start's error when every start fails.
fn search(
    problem: &Problem<'_>,
    starts: &[Vec<Transform>],
    opts: &InferenceOptions,
) -> Result<(Won, Vec<f64>)> {
    let inflated = if opts.lambda > 0.0 && opts.regularized_steps > 0 {
        Some(inflate(&problem.gmm, opts.lambda)?)
    } else {
        None
    };
    // All starts advance in lockstep, in parallel; a start that reaches the
    // context of another is stopped there (the iterates are deterministic).
    let mut chains: Vec<Chain> = map_indices(opts.par, starts.len(), |s| {
        let theta = &starts[s];
        let (ev, failed) = match problem.evaluate(theta) {
            Ok(ev) => (ev, None),
            Err(e) => (Eval::empty(), Some(e)),
        };
        Chain {
            theta: theta.clone(),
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
        for_each_mut(opts.par, &mut chains, |c| {
            if c.active()
                && let Err(e) = problem.step(c, it, opts, &inflated)
            {
                c.failed = Some(e);
            }
        });
        if it >= opts.regularized_steps.saturating_add(PRUNE_AFTER) {
            let mut best = f64::NEG_INFINITY;
            for c in chains.iter_mut().filter(|c| c.failed.is_none()) {
                best = best.max(problem.log_likelihood(&mut c.ev));
            }
            for c in chains.iter_mut().filter(|c| c.active()) {
                let ll = problem.log_likelihood(&mut c.ev);
                let behind = best - ll;
                if behind > opts.prune_gap && behind > PRUNE_HORIZON * (ll - c.last) {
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
                final_log_likelihood(r)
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
    let chain = chains.swap_remove(best);
    Ok((Won { chain, start: best }, start_log_likelihoods))
}

/// The average log-likelihood per sample at a chain's last evaluation.
fn final_log_likelihood(c: &Chain) -> f64 {
    c.ev.posterior.as_ref().map_or(f64::NEG_INFINITY, |p| p.1)
}

/// Infers the context of the observation `data` (rows of the observed task
/// parts) under `model` by EM (§4.3.4), from every start, in parallel where
/// [`InferenceOptions::par`] says (the result is the same either way).
///
/// Frames that were the same in every demonstration while others moved are
/// not searched: see [`Inferred::constant`].
///
/// With [`Starts::Grid`] and time observed, one start more is computed from
/// the data: every frame aligned with its own view of the model at the
/// observed times (the `alignment` module), which lands near each frame's
/// context however far apart the frames are, where the grid's start shared
/// by all frames cannot.
///
/// # Errors
/// Data that do not match the observed parts, a group whose dimension does not
/// match the positions, invalid options or starts; a start that fails is
/// skipped unless all fail.
pub fn infer(model: &TpGmm, data: &[f64], opts: &InferenceOptions) -> Result<Inferred> {
    opts.validate()?;
    let frames = model.frame_count();
    // When every frame was constant (a skill shown in one place), what is
    // inferred is where the whole motion is placed: all frames are searched.
    let constant = match model.constant_frames() {
        c if c.len() == frames => &[],
        c => c,
    };
    let searched: Vec<usize> = (0..frames)
        .filter(|p| !constant.iter().any(|(c, _)| c == p))
        .collect();
    let problem = Problem::for_frames(model, data, opts, &searched)?;
    let mut starts = match &opts.starts {
        // Given starts hold every frame; the searched ones are kept.
        Starts::Given(list) if searched.len() < frames => {
            let kept = list
                .iter()
                .map(|ctx| {
                    if ctx.len() == frames {
                        searched.iter().map(|&p| ctx[p].clone()).collect()
                    } else {
                        ctx.clone()
                    }
                })
                .collect();
            problem.starts(&Starts::Given(kept))?
        }
        starts => problem.starts(starts)?,
    };
    if matches!(opts.starts, Starts::Grid { .. })
        && let Some(aligned) = problem.time_aligned_start()?
    {
        starts.push(aligned);
    }
    let (won, start_log_likelihoods) = search(&problem, &starts, opts)?;
    let run = won.chain;
    let log_likelihood = final_log_likelihood(&run);
    let found = problem.uncertainty(&run.ev)?;
    let (mut transforms, mut frames_out, mut uncertainty) = (Vec::new(), Vec::new(), Vec::new());
    let mut inferred = run.theta.into_iter().zip(found);
    for p in 0..frames {
        if let Some((_, f)) = constant.iter().find(|(c, _)| *c == p) {
            let t = model.task().position_transform(f)?;
            transforms.push(t.in_group(opts.group).unwrap_or(t));
            frames_out.push(f.clone());
            let unknown = vec![f64::INFINITY; opts.group.params(model.task().spatial_dim())];
            uncertainty.push(FrameUncertainty {
                standard_errors: unknown.clone(),
                robust_standard_errors: unknown,
                identifiable: false,
            });
        } else {
            let (t, u) = inferred.next().expect("one per searched frame");
            frames_out.push(model.task().frame(&t)?);
            transforms.push(t);
            uncertainty.push(u);
        }
    }
    Ok(Inferred {
        transforms,
        frames: frames_out,
        log_likelihood,
        iterations: run.iterations,
        converged: run.converged,
        start: won.start,
        start_log_likelihoods,
        uncertainty,
        constant: constant.iter().map(|(p, _)| *p).collect(),
    })
}
