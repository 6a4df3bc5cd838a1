//! The initial contexts of the multi-start search.
//!
//! Besides the identity (the thesis's single start) and given contexts, a
//! grid of R rotations about z, θ_r = 2π r / R, each completed by the
//! translation that maps the prior-weighted mean position of the model in
//! frame 0 onto the mean observed position: EM from the identity finds the
//! context only within about a quarter turn of it, and eight evenly spaced
//! rotations put one start within ±22.5° of any angle. The grid shares one
//! start among all frames; the `alignment` module adds one that places each
//! frame on its own.

use super::options::Starts;
use super::problem::Problem;
use crate::error::{Result, TpGmmError};
use crate::transform::{Group, Transform};

impl Problem<'_> {
    /// The starting contexts of `starts`.
    pub(super) fn starts(&self, starts: &Starts) -> Result<Vec<Vec<Transform>>> {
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
        let Some(e) = self.position_entry() else {
            return (None, None);
        };
        let dc = self.position_centroid(e);
        let mut mc = vec![0.0; self.n];
        for (pi, g) in self.gmm.priors().iter().zip(self.gmm.components()) {
            for a in 0..self.n {
                mc[a] += pi * g.mean()[e.dst.start + a];
            }
        }
        (Some(dc), Some(mc))
    }
}
