//! The inference problem of one observation: the model marginalised to the
//! observed task parts and the map from a data row to the stacked point.
//!
//! A data row x_n holds the observed parts in the data's column order. Its
//! stacked point Y_n has, for every frame p, a copy of each observed position
//! and orientation part (to be projected into frame p), and the observed
//! shared parts (time, extras) once, in frame 0's slot, for a joint model
//! (Alg. 4.1) — for every frame for a classic one. The model over Y_n is the
//! marginal of the stacked mixture to these slots (§4.4.2: positions without
//! time), so a partially observed motion is scored by the marginal density.

use std::ops::Range;

use riepbd_manifold_core::SharedManifold;
use riepbd_stats::{Gaussian, Gmm};

use super::options::InferenceOptions;
use crate::error::{Result, TpGmmError};
use crate::hmm::StateOrder;
use crate::model::{ModelKind, TpGmm};
use crate::task::{Role, euclidean_dim};
use crate::transform::Group;
use riepbd_manifold_core::InputError;

/// One stacked part of the observed problem: where it comes from in a data
/// row and where it goes in the stacked point.
#[derive(Debug, Clone)]
pub(super) struct Entry {
    /// The frame it is projected into.
    pub(super) frame: usize,
    /// What the part is for the frames.
    pub(super) role: Role,
    /// Its coordinates in a data row.
    pub(super) src: Range<usize>,
    /// Its coordinates in the stacked point.
    pub(super) dst: Range<usize>,
    /// Its tangent coordinates at a stacked point.
    pub(super) dst_t: Range<usize>,
    /// Its index among the parts of the stacked (observed) manifold.
    pub(super) part: usize,
}

/// The inference problem for one data set: the observed model and the maps.
pub(crate) struct Problem<'a> {
    /// The stacked mixture marginalised to the observed slots.
    pub(super) gmm: Gmm,
    /// P_k = L_k⁻¹ of every component (lower triangular).
    pub(super) whiten: Vec<Vec<f64>>,
    /// The stacked parts, frame by frame.
    pub(super) entries: Vec<Entry>,
    /// The number of frames P.
    pub(super) frames: usize,
    /// The group every frame's context is searched in.
    pub(super) group: Group,
    /// The dimension n of the positions.
    pub(super) n: usize,
    /// The dimension of the group (local coordinates per frame).
    pub(super) gp: usize,
    /// The linear generators E_j of the group on Rⁿ.
    pub(super) generators: Vec<Vec<f64>>,
    /// The observation, rows of the observed parts.
    pub(super) data: &'a [f64],
    /// The number of rows N.
    pub(super) samples: usize,
    /// The number m of observed position parts.
    pub(super) positions: usize,
    /// Whether an orientation part is observed.
    pub(super) has_orientation: bool,
    /// Every stacked part is Euclidean (residuals are differences).
    pub(super) flat: bool,
    /// Λ_k = Σ_k⁻¹ of every component.
    pub(super) precision: Vec<Vec<f64>>,
    /// The state order, when inference runs as an HMM.
    pub(super) order: Option<StateOrder>,
    /// ln π_k.
    pub(super) ln_priors: Vec<f64>,
}

impl<'a> Problem<'a> {
    /// The problem of all the model's frames.
    pub(crate) fn new(model: &TpGmm, data: &'a [f64], opts: &InferenceOptions) -> Result<Self> {
        let all: Vec<usize> = (0..model.frame_count()).collect();
        Self::for_frames(model, data, opts, &all)
    }

    /// The problem of the model's frames `which` alone: the model
    /// marginalised to their slots (and the shared parts), so that frame
    /// `which[j]` is the problem's frame j. For one frame this is the motion
    /// seen from that frame only, the local mixture of Alg. 4.1, line 15.
    pub(super) fn for_frames(
        model: &TpGmm,
        data: &'a [f64],
        opts: &InferenceOptions,
        which: &[usize],
    ) -> Result<Self> {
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
            return Err(TpGmmError::Input(InputError::Shape {
                what: format!(
                    "observed data (rows of {width} numbers on {})",
                    sub.manifold().label()
                ),
                expected: (data.len() / width + 1) * width,
                got: data.len(),
            }));
        }
        for (i, row) in data.chunks_exact(width).enumerate() {
            sub.manifold()
                .check(row)
                .map_err(|e| TpGmmError::manifold(format!("observed sample {i}"), e))?;
        }
        let layout = model.layout();
        let kind = model.kind();
        let frames = which.len();
        let mut stacked_parts = Vec::new();
        let mut planned = Vec::new();
        for (j, &p) in which.iter().enumerate() {
            let mut src = 0;
            for &i in &observed {
                let amb = product.part(i).expect("selected above").ambient_dim();
                let role = task.roles()[i];
                let keep = role.is_local() || j == 0 || kind == ModelKind::Classic;
                if keep {
                    planned.push((j, role, src..src + amb));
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
            Some(pr) => pr.parts().iter().all(|q| euclidean_dim(&**q).is_some()),
            None => euclidean_dim(&*sp).is_some(),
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

    /// The number of numbers in a data row.
    pub(super) fn width(&self) -> usize {
        self.data.len() / self.samples
    }

    /// The first observed position part (in frame 0), if a position is
    /// observed.
    pub(super) fn position_entry(&self) -> Option<&Entry> {
        self.entries
            .iter()
            .find(|e| e.role == Role::Position && e.frame == 0)
    }

    /// The rows of the observed positions of `e`, one per sample.
    pub(super) fn positions<'s>(&'s self, e: &'s Entry) -> impl Iterator<Item = &'s [f64]> + 's {
        self.data
            .chunks_exact(self.width())
            .map(move |x| &x[e.src.clone()])
    }

    /// The mean of the observed positions of `e`.
    pub(super) fn position_centroid(&self, e: &Entry) -> Vec<f64> {
        let mut c = vec![0.0; e.src.len()];
        for x in self.positions(e) {
            c.iter_mut()
                .zip(x)
                .for_each(|(c, x)| *c += x / self.samples as f64);
        }
        c
    }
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
