//! Modeling (thesis §4.3.2, Alg. 4.1): demonstrations projected into their P
//! frames, one mixture over the stacked context-independent data, and the P
//! per-frame mixtures obtained by marginalisation.
//!
//! Two model kinds, selectable by [`ModelKind`]:
//!
//! - [`ModelKind::Joint`] (Alg. 4.1): one GMM over the stacked manifold
//!   shared × local₁ × … × local_P, where the shared parts (time, extras) appear
//!   once and each frame contributes its positions and orientations; the
//!   covariances carry the correlations between frames.
//! - [`ModelKind::Classic`] (Calinon's TP-GMM): P GMMs on the task manifold
//!   with one set of priors, fitted by an EM whose E-step uses the product
//!   Π_p N(Ψ_p⁻¹ x | μ_{k,p}, Σ_{k,p}) and whose M-step fits each frame alone.
//!   It is stored as the same stacked mixture with every frame's full task
//!   point and block-diagonal covariances, so inference treats both alike.

use riepbd_manifold_core::format::{FormatVersion, Versioned};
use riepbd_manifold_core::linalg;
use std::fmt;

use riepbd_manifold_core::{Manifold, Product, SharedManifold};
use riepbd_stats::mle::{self, MleOptions};
use riepbd_stats::{EmOptions, EmProgress, EmReport, Gaussian, Gmm, Init, KMeansOptions, Par, la};
use serde::{Deserialize, Serialize};
use std::sync::Arc;

use crate::error::{Result, TpGmmError};
use crate::frame::Frame;
use crate::hmm::StateOrder;
use crate::task::{Role, TaskSpace};
use riepbd_manifold_core::InputError;

/// Version of the TP-GMM file format written by this build.
pub const FORMAT_VERSION: u32 = 1;

/// Which TP-GMM to fit.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Default, Serialize, Deserialize)]
#[serde(rename_all = "snake_case")]
pub enum ModelKind {
    /// One joint mixture over all frames (thesis Alg. 4.1).
    #[default]
    Joint,
    /// P mixtures with a joint E-step (Calinon's TP-GMM).
    Classic,
}

/// The frames of one demonstration: the same P frames for every sample, or P
/// frames per sample (moving objects).
#[derive(Debug, Clone)]
pub enum DemoFrames {
    /// P frames for the whole demonstration.
    Constant(Vec<Frame>),
    /// P frames for each sample.
    PerSample(Vec<Vec<Frame>>),
}

/// One demonstration: N points of the task manifold (row-major) and its frames.
#[derive(Debug, Clone)]
pub struct Demonstration {
    /// N × ambient_dim coordinates.
    pub points: Vec<f64>,
    /// Its context.
    pub frames: DemoFrames,
}

impl Demonstration {
    /// A demonstration with constant frames.
    #[must_use]
    pub fn new(points: Vec<f64>, frames: Vec<Frame>) -> Self {
        Demonstration {
            points,
            frames: DemoFrames::Constant(frames),
        }
    }

    fn frame_count(&self) -> usize {
        match &self.frames {
            DemoFrames::Constant(f) => f.len(),
            DemoFrames::PerSample(f) => f.first().map_or(0, Vec::len),
        }
    }
}

/// How EM is initialised.
#[derive(Debug, Clone, PartialEq)]
pub enum InitMethod {
    /// K-bins over the first time part (Alg. A.2), the thesis's choice.
    KBins,
    /// Riemannian K-means (Alg. A.1).
    KMeans(KMeansOptions),
}

/// Options of [`TpGmm::fit`].
///
/// ```
/// use riepbd_tpgmm::{FitOptions, ModelKind};
///
/// let opts = FitOptions::new(6).kind(ModelKind::Classic).check()?;
/// assert_eq!(opts.k, 6);
/// assert!(FitOptions::new(0).check().is_err());
/// # Ok::<(), riepbd_tpgmm::TpGmmError>(())
/// ```
#[derive(Debug, Clone, PartialEq)]
#[non_exhaustive]
pub struct FitOptions {
    /// Number of components K.
    pub k: usize,
    /// Joint (Alg. 4.1) or classic TP-GMM.
    pub kind: ModelKind,
    /// Initialisation.
    pub init: InitMethod,
    /// EM stopping rule and covariance floor; its `par` is replaced by
    /// [`par`](Self::par).
    pub em: EmOptions,
    /// Where every parallel pass of the fit runs: EM's, a K-means
    /// initialisation's (replacing the `par` of its options) and the
    /// responsibilities of the state order. The model is the same bit for
    /// bit either way.
    pub par: Par,
}

impl FitOptions {
    /// K components, joint model, K-bins initialisation, default EM.
    #[must_use]
    pub fn new(k: usize) -> Self {
        FitOptions {
            k,
            kind: ModelKind::Joint,
            init: InitMethod::KBins,
            em: EmOptions::default(),
            par: Par::default(),
        }
    }

    /// Checks K and the EM options (the initialisation is checked against
    /// the task space when fitting).
    ///
    /// # Errors
    /// [`InputError::InvalidParameter`] for K = 0, or the EM options' error.
    pub fn validate(&self) -> Result<()> {
        if self.k == 0 {
            return Err(InputError::invalid(
                "FitOptions::k",
                0,
                "at least one component is needed",
            )
            .into());
        }
        self.em
            .validate()
            .map_err(|e| TpGmmError::stats("fit options", e))
    }

    /// The checked form: `self` if [`validate`](Self::validate) accepts it.
    ///
    /// # Errors
    /// As [`validate`](Self::validate).
    pub fn check(self) -> Result<Self> {
        self.validate()?;
        Ok(self)
    }
}

riepbd_manifold_core::option_setters!(setters FitOptions {
    k: usize,
    kind: ModelKind,
    init: InitMethod,
    em: EmOptions,
    par: Par,
});

/// Where each part of each frame sits in the stacked manifold.
#[derive(Debug, Clone)]
pub(crate) struct Layout {
    pub(crate) manifold: SharedManifold,
    /// slot[p][i]: index in the stacked product of part i of the task seen in frame p.
    pub(crate) slot: Vec<Vec<usize>>,
}

impl Layout {
    pub(crate) fn new(task: &TaskSpace, frames: usize, kind: ModelKind) -> Result<Self> {
        let parts = task.product().parts();
        let mut stacked: Vec<SharedManifold> = Vec::new();
        let mut slot = vec![vec![0; parts.len()]; frames];
        for p in 0..frames {
            for (i, part) in parts.iter().enumerate() {
                let shared = !task.roles()[i].is_local();
                if kind == ModelKind::Joint && shared && p > 0 {
                    slot[p][i] = slot[0][i];
                } else {
                    slot[p][i] = stacked.len();
                    stacked.push(part.clone());
                }
            }
        }
        let manifold: SharedManifold = Arc::new(
            Product::new(stacked).map_err(|e| TpGmmError::manifold("stacked manifold", e))?,
        );
        Ok(Layout { manifold, slot })
    }

    fn product(&self) -> &Product {
        self.manifold.as_product().expect("built as a product")
    }

    /// Copies the P frame views `views[p]` (task points) of one sample into
    /// its stacked point.
    pub(crate) fn stack(&self, task: &Product, views: &[&[f64]], out: &mut [f64]) {
        let stacked = self.product();
        for (p, view) in views.iter().enumerate() {
            for (i, &s) in self.slot[p].iter().enumerate() {
                out[stacked.point_range(s)].copy_from_slice(&view[task.point_range(i)]);
            }
        }
    }
}

/// A Riemannian task-parameterized GMM.
#[derive(Clone, Serialize, Deserialize)]
#[serde(try_from = "TpGmmFile", into = "TpGmmFile")]
pub struct TpGmm {
    task: TaskSpace,
    kind: ModelKind,
    frames: usize,
    layout: Layout,
    stacked: Gmm,
    local: Vec<Gmm>,
    time_range: Vec<[f64; 2]>,
    order: StateOrder,
    /// The frames that were the same in every demonstration, with their
    /// task parameters there.
    constant: Vec<(usize, Frame)>,
}

impl fmt::Debug for TpGmm {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        f.debug_struct("TpGmm")
            .field("task", &self.task)
            .field("kind", &self.kind)
            .field("frames", &self.frames)
            .field("components", &self.stacked.len())
            .finish()
    }
}

/// What [`TpGmm::fit`] did.
#[derive(Debug, Clone, PartialEq)]
pub struct FitReport {
    /// The EM report (for the classic model: iterations of its joint-E-step EM).
    pub em: EmReport,
    /// Number of stacked samples.
    pub samples: usize,
    /// Frames whose task parameters are the same in every demonstration
    /// ([`constant_frames`]): the model cannot learn how the skill depends
    /// on them, and their context cannot be inferred.
    pub constant_frames: Vec<usize>,
}

/// The frames (indices) whose task parameters (A, b) agree to 1e-12,
/// relative to their size, in every sample of every demonstration, when
/// there are at least two demonstrations; a frames file that places one
/// frame at the same pose for every demonstration gives one.
#[must_use]
pub fn constant_frames(demos: &[Demonstration]) -> Vec<usize> {
    constant_frame_values(demos)
        .into_iter()
        .map(|(p, _)| p)
        .collect()
}

/// [`constant_frames`] with the task parameters each constant frame has.
fn constant_frame_values(demos: &[Demonstration]) -> Vec<(usize, Frame)> {
    if demos.len() < 2 {
        return Vec::new();
    }
    fn all(d: &Demonstration, p: usize) -> Vec<&Frame> {
        match &d.frames {
            DemoFrames::Constant(fs) => fs.get(p).into_iter().collect(),
            DemoFrames::PerSample(per) => per.iter().filter_map(|fs| fs.get(p)).collect(),
        }
    }
    let same = |x: &Frame, y: &Frame| {
        let close = |u: &[f64], v: &[f64]| {
            let scale = u.iter().chain(v).fold(1.0_f64, |m, a| m.max(a.abs()));
            u.len() == v.len() && u.iter().zip(v).all(|(a, b)| (a - b).abs() <= 1e-12 * scale)
        };
        close(x.a(), y.a()) && close(x.b(), y.b())
    };
    let frames = demos[0].frame_count();
    (0..frames)
        .filter_map(|p| {
            let f0 = *all(&demos[0], p).first()?;
            demos
                .iter()
                .all(|d| all(d, p).iter().all(|f| same(f0, f)))
                .then(|| (p, f0.clone()))
        })
        .collect()
}

impl TpGmm {
    /// Fits a TP-GMM to demonstrations (Alg. 4.1).
    ///
    /// # Errors
    /// No demonstrations, demonstrations whose frame counts differ or whose
    /// points are not on the task manifold, frames on another manifold, frames
    /// that move the shared parts (time, extras), and the EM errors.
    pub fn fit(
        task: &TaskSpace,
        demos: &[Demonstration],
        opts: &FitOptions,
    ) -> Result<(Self, FitReport)> {
        Self::fit_with_progress(task, demos, opts, &mut |_| {})
    }

    /// [`fit`](Self::fit) calling `progress` after every E-step of EM (from
    /// the calling thread), e.g. to drive a progress bar.
    ///
    /// # Errors
    /// As [`fit`](Self::fit).
    pub fn fit_with_progress(
        task: &TaskSpace,
        demos: &[Demonstration],
        opts: &FitOptions,
        progress: &mut dyn FnMut(&EmProgress),
    ) -> Result<(Self, FitReport)> {
        opts.validate()?;
        let (frames, data, lengths) = project_demos(task, demos, opts.kind)?;
        let layout = Layout::new(task, frames, opts.kind)?;
        let amb = layout.manifold.ambient_dim();
        let samples = data.len() / amb;
        let time_parts = task.parts_with(Role::Time);
        let time_range = time_ranges(&layout, &data, &time_parts);
        let labels: Vec<f64> = match time_parts.first() {
            Some(&tp) => {
                let o = layout.product().point_range(layout.slot[0][tp]).start;
                data.chunks_exact(amb).map(|r| r[o]).collect()
            }
            None => Vec::new(),
        };
        let em = opts.em.par(opts.par);
        let init = match (&opts.init, labels.is_empty()) {
            (InitMethod::KBins, false) => Init::KBins(&labels),
            (InitMethod::KBins, true) => {
                return Err(TpGmmError::Input(InputError::InvalidParameter {
                    name: "initialisation",
                    value: "K-bins".into(),
                    reason: "K-bins needs a time part in the task space; use K-means",
                }));
            }
            (InitMethod::KMeans(o), _) => Init::KMeans(o.par(opts.par)),
        };
        let (stacked, em) = match opts.kind {
            ModelKind::Joint => riepbd_stats::fit_with_progress(
                layout.manifold.clone(),
                &data,
                opts.k,
                init,
                &em,
                progress,
            )
            .map_err(|e| TpGmmError::stats("EM on the stacked frame data", e)),
            // Random starts are repeated as in the joint model's fit.
            ModelKind::Classic => match init {
                Init::KMeans(o) => riepbd_stats::best_of_runs(em.n_init, progress, |run, p| {
                    let o = o.seed(riepbd_stats::run_seed(o.seed, run));
                    classic_em(
                        task,
                        &layout,
                        frames,
                        &data,
                        opts.k,
                        Init::KMeans(o),
                        &em,
                        p,
                    )
                }),
                init => classic_em(task, &layout, frames, &data, opts.k, init, &em, progress),
            },
        }
        .map_err(|e| e.at_sample(&lengths))?;
        let resp = stacked
            .responsibilities(&data, opts.par)
            .map_err(|e| TpGmmError::stats("responsibilities for the state order", e))?;
        let order = StateOrder::estimate(&resp, stacked.len(), &lengths)?;
        let constant = constant_frame_values(demos);
        let constant_frames = constant.iter().map(|(p, _)| *p).collect();
        let model = TpGmm::from_stacked(
            task.clone(),
            opts.kind,
            frames,
            stacked,
            time_range,
            order,
            constant,
        )?;
        Ok((
            model,
            FitReport {
                em,
                samples,
                constant_frames,
            },
        ))
    }

    fn from_stacked(
        task: TaskSpace,
        kind: ModelKind,
        frames: usize,
        stacked: Gmm,
        time_range: Vec<[f64; 2]>,
        order: StateOrder,
        constant: Vec<(usize, Frame)>,
    ) -> Result<Self> {
        order.validate(stacked.len())?;
        if let Some((p, f)) = constant
            .iter()
            .find(|(p, f)| *p >= frames || **f.manifold() != **task.manifold())
        {
            return Err(TpGmmError::Mismatch {
                what: format!("constant frame {p}"),
                reason: format!(
                    "the model has {frames} frames on {}; the frame is {} on {}",
                    task.manifold().label(),
                    p,
                    f.manifold().label()
                ),
            });
        }
        let time_parts = task.parts_with(Role::Time).len();
        if time_range.len() != time_parts {
            return Err(TpGmmError::Mismatch {
                what: "time range".into(),
                reason: format!(
                    "{} ranges for {time_parts} time part(s) of the task space",
                    time_range.len()
                ),
            });
        }
        if let Some((t, [lo, hi])) = time_range
            .iter()
            .enumerate()
            .find(|(_, [lo, hi])| !(lo.is_finite() && hi.is_finite() && lo <= hi))
        {
            return Err(TpGmmError::Mismatch {
                what: "time range".into(),
                reason: format!("range {t} is [{lo}, {hi}], not finite bounds lo ≤ hi"),
            });
        }
        let layout = Layout::new(&task, frames, kind)?;
        if **stacked.manifold() != *layout.manifold {
            return Err(TpGmmError::Mismatch {
                what: "stacked mixture".into(),
                reason: format!(
                    "it is on {} but {} frames of {} stack to {}",
                    stacked.manifold().label(),
                    frames,
                    task.manifold().label(),
                    layout.manifold.label()
                ),
            });
        }
        let local = (0..frames)
            .map(|p| marginal(&stacked, &layout.slot[p], &format!("frame {p}")))
            .collect::<Result<Vec<_>>>()?;
        Ok(TpGmm {
            task,
            kind,
            frames,
            layout,
            stacked,
            local,
            time_range,
            order,
            constant,
        })
    }

    /// The task space.
    #[must_use]
    pub fn task(&self) -> &TaskSpace {
        &self.task
    }

    /// Joint or classic.
    #[must_use]
    pub fn kind(&self) -> ModelKind {
        self.kind
    }

    /// The number of frames P.
    #[must_use]
    pub fn frame_count(&self) -> usize {
        self.frames
    }

    /// The number of components K.
    #[must_use]
    pub fn len(&self) -> usize {
        self.stacked.len()
    }

    /// Whether the model has no component (never true for a fitted model).
    #[must_use]
    pub fn is_empty(&self) -> bool {
        self.stacked.is_empty()
    }

    /// The mixture over the stacked frame data.
    #[must_use]
    pub fn stacked(&self) -> &Gmm {
        &self.stacked
    }

    /// The mixture seen in frame p, on the task manifold (Alg. 4.1, line 15).
    ///
    /// # Panics
    /// If p ≥ P.
    #[must_use]
    pub fn frame_model(&self, p: usize) -> &Gmm {
        &self.local[p]
    }

    /// All P frame mixtures.
    #[must_use]
    pub fn frame_models(&self) -> &[Gmm] {
        &self.local
    }

    /// The range [min, max] of each time part in the training data.
    #[must_use]
    pub fn time_range(&self) -> &[[f64; 2]] {
        &self.time_range
    }

    /// The state activation order (initial distribution and transitions)
    /// estimated from the demonstrations, used by HMM inference.
    #[must_use]
    pub fn state_order(&self) -> &StateOrder {
        &self.order
    }

    /// The frames that were the same in every demonstration
    /// ([`constant_frames`]), with their task parameters: the model has not
    /// seen the skill change with them, so inference leaves them out and
    /// reports them at these values.
    #[must_use]
    pub fn constant_frames(&self) -> &[(usize, Frame)] {
        &self.constant
    }

    pub(crate) fn layout(&self) -> &Layout {
        &self.layout
    }

    /// Which frame is invariant where: for component k and frame p, the
    /// generalised variance det(Σ_local)^(1/d) of the positions and
    /// orientations of component k seen in frame p. A small value means the
    /// motion is consistent in that frame during that component: the frame's
    /// object matters there (thesis §4.3, Fig. 4.10).
    #[must_use]
    pub fn invariance(&self) -> Invariance {
        let product = self.task.product();
        let idx: Vec<usize> = self
            .task
            .local_parts()
            .iter()
            .flat_map(|&i| product.tangent_range(i))
            .collect();
        let d = self.task.manifold().dim();
        let variance = self
            .local
            .iter()
            .map(|gmm| {
                gmm.components()
                    .iter()
                    .map(|g| {
                        if idx.is_empty() {
                            return 0.0;
                        }
                        let sub = linalg::sub_matrix(g.cov(), d, &idx, &idx);
                        let chol = la::Cholesky::new(&sub, idx.len(), || "local covariance".into());
                        chol.map_or(0.0, |c| (c.log_det() / idx.len() as f64).exp())
                    })
                    .collect::<Vec<_>>()
            })
            .collect::<Vec<_>>();
        let k = self.len();
        Invariance {
            variance: (0..k)
                .map(|c| variance.iter().map(|v| v[c]).collect())
                .collect(),
        }
    }
}

/// Per component, per frame: the generalised variance of the frame-moved parts.
#[derive(Debug, Clone, PartialEq)]
pub struct Invariance {
    /// `variance[k][p]`: component k, frame p.
    pub variance: Vec<Vec<f64>>,
}

impl Invariance {
    /// For each component, the frame in which it is most invariant.
    #[must_use]
    pub fn most_invariant_frame(&self) -> Vec<usize> {
        self.variance
            .iter()
            .map(|v| {
                (0..v.len())
                    .min_by(|&a, &b| v[a].total_cmp(&v[b]))
                    .unwrap_or(0)
            })
            .collect()
    }
}

/// The marginal mixture over the stacked parts `parts` (in the given order).
pub(crate) fn marginal(stacked: &Gmm, parts: &[usize], what: &str) -> Result<Gmm> {
    let comps = stacked
        .components()
        .iter()
        .enumerate()
        .map(|(k, g)| {
            g.marginal(parts)
                .map_err(|e| TpGmmError::stats(format!("{what}, component {k}"), e))
        })
        .collect::<Result<Vec<_>>>()?;
    Gmm::new(stacked.priors().to_vec(), comps)
        .map_err(|e| TpGmmError::stats(format!("{what} mixture"), e))
}

/// Projects every demonstration into its frames and stacks the views
/// (Alg. 4.1, lines 2–8). Returns P, the stacked data and the length of
/// every demonstration.
fn project_demos(
    task: &TaskSpace,
    demos: &[Demonstration],
    kind: ModelKind,
) -> Result<(usize, Vec<f64>, Vec<usize>)> {
    let Some(first) = demos.first() else {
        return Err(TpGmmError::Input(InputError::InvalidParameter {
            name: "demonstrations",
            value: "0".into(),
            reason: "at least one demonstration is needed",
        }));
    };
    let frames = first.frame_count();
    if frames == 0 {
        return Err(TpGmmError::Input(InputError::InvalidParameter {
            name: "frames of demonstration 0",
            value: "0".into(),
            reason: "each demonstration needs at least one frame",
        }));
    }
    let layout = Layout::new(task, frames, kind)?;
    let m: &dyn Manifold = &**task.manifold();
    let amb = m.ambient_dim();
    let samb = layout.manifold.ambient_dim();
    let mut data = Vec::new();
    let mut lengths = Vec::with_capacity(demos.len());
    for (di, demo) in demos.iter().enumerate() {
        if demo.frame_count() != frames {
            return Err(TpGmmError::Mismatch {
                what: format!("frames of demonstration {di}"),
                reason: format!(
                    "it has {} frames but demonstration 0 has {frames}",
                    demo.frame_count()
                ),
            });
        }
        if demo.points.is_empty() || !demo.points.len().is_multiple_of(amb) {
            return Err(TpGmmError::Input(InputError::Shape {
                what: format!(
                    "points of demonstration {di} (rows of {amb} numbers on {})",
                    m.label()
                ),
                expected: (demo.points.len() / amb + 1) * amb,
                got: demo.points.len(),
            }));
        }
        let n = demo.points.len() / amb;
        lengths.push(n);
        for (i, row) in demo.points.chunks_exact(amb).enumerate() {
            m.check(row).map_err(|e| TpGmmError::Sample {
                demo: di,
                sample: i,
                source: Box::new(TpGmmError::manifold("the task manifold", e)),
            })?;
        }
        let views: Vec<Vec<f64>> = match &demo.frames {
            DemoFrames::Constant(fs) => fs
                .iter()
                .enumerate()
                .map(|(p, f)| {
                    check_frame(task, f, di, p)?;
                    let mut y = vec![0.0; demo.points.len()];
                    f.inverse_batch(&demo.points, &mut y)
                        .map_err(|e| e.in_demo(di, &format!("projection into frame {p}")))?;
                    Ok(y)
                })
                .collect::<Result<_>>()?,
            DemoFrames::PerSample(per) => {
                if per.len() != n {
                    return Err(TpGmmError::Input(InputError::Shape {
                        what: format!("per-sample frames of demonstration {di}"),
                        expected: n,
                        got: per.len(),
                    }));
                }
                let mut views = vec![vec![0.0; demo.points.len()]; frames];
                for (i, (fs, row)) in per.iter().zip(demo.points.chunks_exact(amb)).enumerate() {
                    if fs.len() != frames {
                        return Err(TpGmmError::Mismatch {
                            what: format!("frames of sample {i} of demonstration {di}"),
                            reason: format!("{} frames instead of {frames}", fs.len()),
                        });
                    }
                    for (p, f) in fs.iter().enumerate() {
                        check_frame(task, f, di, p)?;
                        let y = f.inverse_apply(row)?;
                        views[p][i * amb..(i + 1) * amb].copy_from_slice(&y);
                    }
                }
                views
            }
        };
        check_shared_unmoved(task, &demo.points, &views, di)?;
        let start = data.len();
        data.resize(start + n * samb, 0.0);
        for i in 0..n {
            let rows: Vec<&[f64]> = views.iter().map(|v| &v[i * amb..(i + 1) * amb]).collect();
            layout.stack(
                task.product(),
                &rows,
                &mut data[start + i * samb..start + (i + 1) * samb],
            );
        }
    }
    Ok((frames, data, lengths))
}

fn check_frame(task: &TaskSpace, f: &Frame, demo: usize, p: usize) -> Result<()> {
    if **f.manifold() != **task.manifold() {
        return Err(TpGmmError::Mismatch {
            what: format!("frame {p} of demonstration {demo}"),
            reason: format!(
                "it is on {} but the task space is {}",
                f.manifold().label(),
                task.manifold().label()
            ),
        });
    }
    Ok(())
}

/// Modeling needs the shared parts (time, extras) identical in every frame:
/// they appear once in the joint model.
fn check_shared_unmoved(
    task: &TaskSpace,
    x: &[f64],
    views: &[Vec<f64>],
    demo: usize,
) -> Result<()> {
    let product = task.product();
    let amb = product.ambient_dim();
    for (i, role) in task.roles().iter().enumerate() {
        if role.is_local() {
            continue;
        }
        let r = product.point_range(i);
        for (p, v) in views.iter().enumerate() {
            for (row, (a, b)) in x.chunks_exact(amb).zip(v.chunks_exact(amb)).enumerate() {
                let worst = a[r.clone()]
                    .iter()
                    .zip(&b[r.clone()])
                    .map(|(u, w)| (u - w).abs() / (1.0 + u.abs()))
                    .fold(0.0, f64::max);
                if worst > 1e-9 {
                    return Err(TpGmmError::Mismatch {
                        what: format!("frame {p} of demonstration {demo}"),
                        reason: format!(
                            "it moves the {role} part {i} (sample {row} changes by {worst:e}); \
                             frames used for modeling must leave time and extra parts alone \
                             (time factors are a synthesis option)"
                        ),
                    });
                }
            }
        }
    }
    Ok(())
}

fn time_ranges(layout: &Layout, data: &[f64], time_parts: &[usize]) -> Vec<[f64; 2]> {
    let amb = layout.manifold.ambient_dim();
    time_parts
        .iter()
        .map(|&tp| {
            let o = layout.product().point_range(layout.slot[0][tp]).start;
            data.chunks_exact(amb)
                .fold([f64::INFINITY, f64::NEG_INFINITY], |[lo, hi], r| {
                    [lo.min(r[o]), hi.max(r[o])]
                })
        })
        .collect()
}

/// Calinon's TP-GMM EM: joint E-step over the frames, per-frame M-step
/// (thesis §4.3.2, the formulation Alg. 4.1 is compared with).
fn classic_em(
    task: &TaskSpace,
    layout: &Layout,
    frames: usize,
    data: &[f64],
    k: usize,
    init: Init<'_>,
    opts: &EmOptions,
    progress: &mut dyn FnMut(&EmProgress),
) -> Result<(Gmm, EmReport)> {
    opts.validate()
        .map_err(|e| TpGmmError::stats("EM options", e))?;
    let start = match init {
        Init::KBins(labels) => riepbd_stats::kbins(
            layout.manifold.clone(),
            data,
            labels,
            k,
            &opts.mean,
            &opts.regularization,
        ),
        Init::KMeans(o) => {
            riepbd_stats::kmeans(layout.manifold.clone(), data, k, &o).map(|r| r.gmm)
        }
        Init::Given(g) => Ok(g),
    }
    .map_err(|e| TpGmmError::stats("initialisation of the classic TP-GMM", e))?;
    let stacked_product = layout.manifold.as_product().expect("stacked is a product");
    let task_m = task.manifold();
    let amb = layout.manifold.ambient_dim();
    let tamb = task_m.ambient_dim();
    let n = data.len() / amb;
    // The frame views of the data, N × task ambient each.
    let views: Vec<Vec<f64>> = (0..frames)
        .map(|p| {
            let sel = stacked_product
                .select(&layout.slot[p])
                .expect("frame slots are distinct parts");
            let mut out = vec![0.0; n * tamb];
            for (row, o) in data.chunks_exact(amb).zip(out.chunks_exact_mut(tamb)) {
                sel.gather_point(row, o).expect("sizes match the layout");
            }
            out
        })
        .collect();
    let mut frame_models: Vec<Gmm> = (0..frames)
        .map(|p| marginal(&start, &layout.slot[p], &format!("initial frame {p}")))
        .collect::<Result<_>>()?;
    let mut gmm = block_diagonal(layout, &frame_models)?;
    let mut report = EmReport::default();
    let mut last = f64::NEG_INFINITY;
    for it in 0..opts.max_iter {
        let resp = gmm
            .responsibilities(data, opts.par)
            .map_err(|e| TpGmmError::stats("E-step of the classic TP-GMM", e))?;
        let ll = gmm
            .log_likelihood(data, opts.par)
            .map_err(|e| TpGmmError::stats("log-likelihood of the classic TP-GMM", e))?
            / n as f64;
        report.log_likelihood.push(ll);
        report.iterations = it + 1;
        report.final_change = ll - last;
        progress(&EmProgress {
            iteration: it + 1,
            max_iter: opts.max_iter,
            log_likelihood: ll,
            change: ll - last,
            run: 0,
            runs: 1,
        });
        if (ll - last).abs() < opts.tol {
            report.converged = true;
            break;
        }
        last = ll;
        let mut priors = vec![0.0; k];
        let mut weights = vec![vec![0.0; n]; k];
        for (i, r) in resp.chunks_exact(k).enumerate() {
            for c in 0..k {
                weights[c][i] = r[c];
                priors[c] += r[c];
            }
        }
        for (c, &w) in priors.iter().enumerate() {
            if w.is_nan() || w <= 0.0 {
                return Err(TpGmmError::stats(
                    "M-step of the classic TP-GMM",
                    riepbd_stats::StatsError::EmptyComponent {
                        component: c,
                        weight: w,
                    },
                ));
            }
        }
        let total: f64 = priors.iter().sum();
        priors.iter_mut().for_each(|w| *w /= total);
        frame_models = (0..frames)
            .map(|p| {
                let comps = (0..k)
                    .map(|c| {
                        let mo = MleOptions::new()
                            .gauss_newton(opts.mean)
                            .regularization(opts.regularization)
                            .init(Some(frame_models[p].components()[c].mean().to_vec()));
                        mle::fit(task_m.clone(), &views[p], Some(&weights[c]), &mo)
                            .map(|(g, _)| g)
                            .map_err(|e| {
                                TpGmmError::stats(format!("M-step, frame {p}, component {c}"), e)
                            })
                    })
                    .collect::<Result<Vec<_>>>()?;
                Gmm::new(priors.clone(), comps)
                    .map_err(|e| TpGmmError::stats(format!("frame {p} mixture"), e))
            })
            .collect::<Result<_>>()?;
        gmm = block_diagonal(layout, &frame_models)?;
    }
    Ok((gmm, report))
}

/// The stacked mixture of P frame mixtures with block-diagonal covariances.
fn block_diagonal(layout: &Layout, frame_models: &[Gmm]) -> Result<Gmm> {
    let sp = layout.manifold.as_product().expect("stacked is a product");
    let d = sp.dim();
    let k = frame_models[0].len();
    let comps = (0..k)
        .map(|c| {
            let mut mean = vec![0.0; sp.ambient_dim()];
            let mut cov = vec![0.0; d * d];
            for (p, fm) in frame_models.iter().enumerate() {
                let sel = sp.select(&layout.slot[p]).expect("distinct parts");
                let g = &fm.components()[c];
                sel.scatter_point(g.mean(), &mut mean)
                    .expect("sizes match the layout");
                let idx = sel.tangent_indices();
                let fd = idx.len();
                for (a, &ia) in idx.iter().enumerate() {
                    for (b, &ib) in idx.iter().enumerate() {
                        cov[ia * d + ib] = g.cov()[a * fd + b];
                    }
                }
            }
            Gaussian::new(layout.manifold.clone(), mean, cov)
                .map_err(|e| TpGmmError::stats(format!("stacked component {c}"), e))
        })
        .collect::<Result<Vec<_>>>()?;
    Gmm::new(frame_models[0].priors().to_vec(), comps)
        .map_err(|e| TpGmmError::stats("stacked classic mixture", e))
}

/// A TP-GMM file carries [`FORMAT_VERSION`]; any other version is refused
/// when read, naming the version found.
impl Versioned for TpGmm {
    const FORMAT_VERSION: u32 = FORMAT_VERSION;
    const FORMAT_NAME: &'static str = "TP-GMM file";
}

#[derive(Serialize, Deserialize)]
struct TpGmmFile {
    format_version: FormatVersion<TpGmm>,
    task: TaskSpace,
    kind: ModelKind,
    frames: usize,
    time_range: Vec<[f64; 2]>,
    /// The mixture over the stacked frame data; the frame mixtures are its marginals.
    stacked: Gmm,
    /// The state activation order.
    state_order: StateOrder,
    /// The frames that were the same in every demonstration (none in files
    /// written before they were recorded).
    #[serde(default, skip_serializing_if = "Vec::is_empty")]
    constant_frames: Vec<ConstantFrameFile>,
}

/// A frame that was the same in every demonstration, and its A and b.
#[derive(Serialize, Deserialize)]
struct ConstantFrameFile {
    frame: usize,
    a: Vec<f64>,
    b: Vec<f64>,
}

impl From<TpGmm> for TpGmmFile {
    fn from(m: TpGmm) -> Self {
        TpGmmFile {
            format_version: FormatVersion::new(),
            task: m.task,
            kind: m.kind,
            frames: m.frames,
            time_range: m.time_range,
            stacked: m.stacked,
            state_order: m.order,
            constant_frames: m
                .constant
                .into_iter()
                .map(|(frame, f)| ConstantFrameFile {
                    frame,
                    a: f.a().to_vec(),
                    b: f.b().to_vec(),
                })
                .collect(),
        }
    }
}

impl TryFrom<TpGmmFile> for TpGmm {
    type Error = TpGmmError;
    fn try_from(f: TpGmmFile) -> Result<Self> {
        let constant = f
            .constant_frames
            .into_iter()
            .map(|c| Ok((c.frame, Frame::new(f.task.manifold().clone(), c.a, c.b)?)))
            .collect::<Result<Vec<_>>>()?;
        TpGmm::from_stacked(
            f.task,
            f.kind,
            f.frames,
            f.stacked,
            f.time_range,
            f.state_order,
            constant,
        )
    }
}
