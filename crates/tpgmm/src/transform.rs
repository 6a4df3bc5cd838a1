//! Elements of the context groups of thesis Table 4.2 acting on Rⁿ (n = 2, 3):
//! translations TG(n), uniform scalings US(n), rotations SO(n), rigid motions
//! SE(n) and affine maps Aff(n) (GL(n) with a translation), x ↦ Q x + v; and
//! between SE(n) and Aff(n) the similarities Sim(n), x ↦ s R x + v.
//!
//! A [`Transform`] is what a user writes to place a frame ("this box, rotated
//! by 30°, stretched along x"); [`TaskSpace::frame`](crate::TaskSpace::frame)
//! turns it into the task parameters (A, b) of the whole task manifold
//! (Table 4.3, eqs. 4.7–4.8). Context inference moves a transform inside its
//! group with [`Transform::retract`].

use nalgebra::DMatrix;
use riepbd_manifold_core::linalg;
use riepbd_manifold_core::rotation::{self, Quat};
use serde::{Deserialize, Serialize};

use crate::error::{Result, TpGmmError, finite};
use riepbd_manifold_core::InputError;

/// Tolerance on ‖QQᵀ − I‖_max and |det Q − 1| for a matrix given as a rotation.
pub const ROTATION_TOL: f64 = 1e-9;

/// Smallest reciprocal condition number σ_min/σ_max accepted for a linear part.
pub const MIN_RCOND: f64 = 1e-12;

/// The context groups of Table 4.2, and the similarities Sim(n).
#[derive(Debug, Clone, Copy, PartialEq, Eq, Hash, Serialize, Deserialize)]
#[serde(rename_all = "snake_case")]
pub enum Group {
    /// TG(n): x ↦ x + v.
    Translation,
    /// US(n): x ↦ s x, s > 0.
    UniformScale,
    /// SO(n): x ↦ R x.
    Rotation,
    /// SE(n): x ↦ R x + v.
    Rigid,
    /// Sim(n): x ↦ s R x + v, s > 0: a rigid motion with a uniform scaling
    /// (objects of one shape and different sizes).
    Similarity,
    /// Aff(n): x ↦ Q x + v, Q ∈ GL(n).
    Affine,
}

impl Group {
    /// The group and dimension of a short name: `t2`, `t3` (translations),
    /// `s2`, `s3` (uniform scalings), `se2`, `se3` (rigid motions), `sim2`,
    /// `sim3` (similarities), `aff2`, `aff3` (affine maps), as `tp infer
    /// --group` and the Python package name them.
    #[must_use]
    pub fn named(name: &str) -> Option<(Group, usize)> {
        let (group, n) = name.split_at(name.len().checked_sub(1)?);
        let n = match n {
            "2" => 2,
            "3" => 3,
            _ => return None,
        };
        let group = match group {
            "t" => Group::Translation,
            "s" => Group::UniformScale,
            "se" => Group::Rigid,
            "sim" => Group::Similarity,
            "aff" => Group::Affine,
            _ => return None,
        };
        Some((group, n))
    }

    /// Whether the group has a translation.
    #[must_use]
    pub fn translates(self) -> bool {
        matches!(
            self,
            Group::Translation | Group::Rigid | Group::Similarity | Group::Affine
        )
    }

    /// The number of linear generators in dimension n.
    #[must_use]
    pub fn linear_params(self, n: usize) -> usize {
        match self {
            Group::Translation => 0,
            Group::UniformScale => 1,
            Group::Rotation | Group::Rigid => n * (n - 1) / 2,
            Group::Similarity => n * (n - 1) / 2 + 1,
            Group::Affine => n * n,
        }
    }

    /// The dimension of the group: the number of local coordinates of
    /// [`Transform::retract`].
    #[must_use]
    pub fn params(self, n: usize) -> usize {
        self.linear_params(n) + if self.translates() { n } else { 0 }
    }

    /// The j-th linear generator E_j (n×n, row-major): the direction of
    /// Q ↦ Q (I + ε E_j) in [`Transform::retract`].
    #[must_use]
    pub fn linear_generator(self, n: usize, j: usize) -> Vec<f64> {
        let mut e = vec![0.0; n * n];
        match self {
            Group::Translation => {}
            Group::UniformScale => {
                for i in 0..n {
                    e[i * n + i] = 1.0;
                }
            }
            // The rotations' skew basis, then (for Sim(n)) the identity.
            Group::Similarity if j == n * (n - 1) / 2 => {
                for i in 0..n {
                    e[i * n + i] = 1.0;
                }
            }
            Group::Rotation | Group::Rigid | Group::Similarity => {
                // The skew basis: about z for n = 2; about x, y, z for n = 3.
                let (a, b) = match (n, j) {
                    (2, _) => (0, 1),
                    (_, 0) => (1, 2),
                    (_, 1) => (2, 0),
                    _ => (0, 1),
                };
                e[b * n + a] = 1.0;
                e[a * n + b] = -1.0;
            }
            Group::Affine => e[j] = 1.0,
        }
        e
    }
}

/// An element x ↦ Q x + v of one of these groups on Rⁿ.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct Transform {
    group: Group,
    n: usize,
    /// Q, n×n row-major.
    linear: Vec<f64>,
    /// v.
    translation: Vec<f64>,
}

impl Transform {
    /// The identity of `group` on Rⁿ.
    ///
    /// # Errors
    /// [`InputError::InvalidParameter`] for n other than 2 or 3.
    pub fn identity(group: Group, n: usize) -> Result<Self> {
        check_n(n)?;
        Ok(Transform {
            group,
            n,
            linear: identity(n),
            translation: vec![0.0; n],
        })
    }

    /// A translation by v (TG(n)).
    ///
    /// # Errors
    /// A wrong length or a non-finite v.
    pub fn translation(v: &[f64]) -> Result<Self> {
        // The dimension first: the identity is n², and n comes from the input.
        check_n(v.len())?;
        Self::checked(Group::Translation, identity(v.len()), v.to_vec())
    }

    /// A uniform scaling by s > 0 (US(n)).
    ///
    /// # Errors
    /// s not finite and positive, or n not 2 or 3.
    pub fn uniform_scale(n: usize, s: f64) -> Result<Self> {
        if !(s.is_finite() && s > 0.0) {
            return Err(TpGmmError::Input(InputError::InvalidParameter {
                name: "uniform scale",
                value: s.to_string(),
                reason: "must be finite and positive",
            }));
        }
        check_n(n)?;
        let mut q = identity(n);
        q.iter_mut().for_each(|x| *x *= s);
        Ok(Transform {
            group: Group::UniformScale,
            n,
            linear: q,
            translation: vec![0.0; n],
        })
    }

    /// A rotation R ∈ SO(n) (row-major).
    ///
    /// # Errors
    /// [`TpGmmError::NotARotation`] when R is not orthogonal with det 1.
    pub fn rotation(r: &[f64]) -> Result<Self> {
        let n = square_dim(r, "rotation matrix")?;
        Self::checked(Group::Rotation, r.to_vec(), vec![0.0; n])
    }

    /// A rigid motion x ↦ R x + v (SE(n)).
    ///
    /// # Errors
    /// As [`rotation`](Self::rotation), and a v of another length.
    pub fn rigid(r: &[f64], v: &[f64]) -> Result<Self> {
        Self::checked(Group::Rigid, r.to_vec(), v.to_vec())
    }

    /// A similarity x ↦ s R x + v with s > 0 and R ∈ SO(n) (Sim(n)).
    ///
    /// # Errors
    /// s not finite and positive, R not a rotation, or a v of another length.
    pub fn similarity(s: f64, r: &[f64], v: &[f64]) -> Result<Self> {
        if !(s.is_finite() && s > 0.0) {
            return Err(TpGmmError::Input(InputError::InvalidParameter {
                name: "similarity scale",
                value: s.to_string(),
                reason: "must be finite and positive",
            }));
        }
        Self::checked(
            Group::Similarity,
            r.iter().map(|x| s * x).collect(),
            v.to_vec(),
        )
    }

    /// An affine map x ↦ Q x + v with Q invertible (Aff(n)).
    ///
    /// # Errors
    /// [`TpGmmError::Singular`] for a (numerically) singular Q.
    pub fn affine(q: &[f64], v: &[f64]) -> Result<Self> {
        Self::checked(Group::Affine, q.to_vec(), v.to_vec())
    }

    /// The planar rigid motion by the angle θ (counter-clockwise) and v.
    ///
    /// # Errors
    /// Non-finite θ or v.
    pub fn se2(theta: f64, v: [f64; 2]) -> Result<Self> {
        let (s, c) = theta.sin_cos();
        Self::rigid(&[c, -s, s, c], &v)
    }

    /// The spatial rigid motion by the unit quaternion q = (w, x, y, z) and v.
    ///
    /// # Errors
    /// A quaternion that is not of unit norm, or non-finite entries.
    pub fn se3(q: &Quat, v: [f64; 3]) -> Result<Self> {
        let norm = q.iter().map(|x| x * x).sum::<f64>().sqrt();
        if (norm - 1.0).abs().is_nan() || (norm - 1.0).abs() > 1e-9 {
            return Err(TpGmmError::Input(InputError::InvalidParameter {
                name: "rotation quaternion norm",
                value: norm.to_string(),
                reason: "must be 1",
            }));
        }
        Self::rigid(&rotation::quat_to_matrix(q), &v)
    }

    fn checked(group: Group, linear: Vec<f64>, translation: Vec<f64>) -> Result<Self> {
        let n = square_dim(&linear, "linear part")?;
        check_n(n)?;
        if translation.len() != n {
            return Err(TpGmmError::Input(InputError::Shape {
                what: "translation".into(),
                expected: n,
                got: translation.len(),
            }));
        }
        finite(&linear, &|| "linear part of a transform".into())?;
        finite(&translation, &|| "translation of a transform".into())?;
        match group {
            Group::Rotation | Group::Rigid => check_rotation(&linear, n)?,
            Group::Similarity => {
                let det = linalg::determinant(&linear, n);
                if !(det > 0.0 && det.is_finite()) {
                    return Err(TpGmmError::Input(InputError::InvalidParameter {
                        name: "linear part of a similarity",
                        value: format!("{linear:?}"),
                        reason: "must be a positive multiple of a rotation",
                    }));
                }
                let s = det.powf(1.0 / n as f64);
                let r: Vec<f64> = linear.iter().map(|x| x / s).collect();
                check_rotation(&r, n)?;
            }
            Group::Translation => {
                if linear != identity(n) {
                    return Err(TpGmmError::Input(InputError::InvalidParameter {
                        name: "linear part of a translation",
                        value: format!("{linear:?}"),
                        reason: "must be the identity",
                    }));
                }
            }
            Group::UniformScale | Group::Affine => {
                linear_inverse(&linear, n, "linear part of a transform")?;
            }
        }
        Ok(Transform {
            group,
            n,
            linear,
            translation,
        })
    }

    /// The same map x ↦ Q x + v as an element of `group`: a rigid motion
    /// read from a file as the start of an affine search, say.
    ///
    /// # Errors
    /// A map that is not in `group`: a translation where the group has none,
    /// a linear part that is not a rotation (SO(n), SE(n)), the identity
    /// (TG(n)), a positive multiple of it (US(n)) or invertible (Aff(n)).
    pub fn in_group(&self, group: Group) -> Result<Transform> {
        let not_in = |reason: &'static str| {
            Err(TpGmmError::Input(InputError::InvalidParameter {
                name: "transform",
                value: format!(
                    "{:?} (Q = {:?}, v = {:?})",
                    self.group, self.linear, self.translation
                ),
                reason,
            }))
        };
        if !group.translates() && self.translation.iter().any(|v| *v != 0.0) {
            return not_in("the group has no translation, but the map translates");
        }
        if group == Group::UniformScale {
            let s = self.linear[0];
            let scaled = identity(self.n).iter().map(|x| x * s).collect::<Vec<_>>();
            if self.linear != scaled {
                return not_in("the linear part is not a uniform scaling");
            }
            return Self::uniform_scale(self.n, s);
        }
        Self::checked(group, self.linear.clone(), self.translation.clone())
    }

    /// The group this transform belongs to.
    #[must_use]
    pub fn group(&self) -> Group {
        self.group
    }

    /// The dimension n of the space it acts on.
    #[must_use]
    pub fn dim(&self) -> usize {
        self.n
    }

    /// Q (n×n, row-major).
    #[must_use]
    pub fn linear(&self) -> &[f64] {
        &self.linear
    }

    /// v.
    #[must_use]
    pub fn translation_part(&self) -> &[f64] {
        &self.translation
    }

    /// Q x + v.
    #[must_use]
    pub fn apply(&self, x: &[f64]) -> Vec<f64> {
        let n = self.n;
        (0..n)
            .map(|i| {
                self.translation[i] + (0..n).map(|j| self.linear[i * n + j] * x[j]).sum::<f64>()
            })
            .collect()
    }

    /// log |det Q|: the log-volume change of the positions.
    #[must_use]
    pub fn log_abs_det(&self) -> f64 {
        linalg::determinant(&self.linear, self.n).abs().ln()
    }

    /// Q embedded in 3×3 (a planar Q turns about z).
    #[must_use]
    pub fn linear3(&self) -> [f64; 9] {
        embed3(&self.linear, self.n)
    }

    /// Ψ_S³(Q) (eq. 4.4): the quaternion of the rotation closest to Q, which
    /// rotates the orientation parts.
    ///
    /// # Errors
    /// A Q whose closest rotation is not unique (see
    /// [`closest_rotation`](rotation::closest_rotation)).
    pub fn orientation(&self) -> Result<Quat> {
        rotation::closest_quaternion(&self.linear3())
            .map_err(|e| TpGmmError::manifold("closest rotation of the linear part", e))
    }

    /// The planar rotation angle atan2(Q₁₀, Q₀₀) (for n = 2; of the x-y block for n = 3).
    #[must_use]
    pub fn angle(&self) -> f64 {
        let n = self.n;
        self.linear[n].atan2(self.linear[0])
    }

    /// The transform moved by the local coordinates δ = (linear, translation)
    /// of its group (`Group::params` numbers):
    ///
    /// - rotations: Q ↦ Q Exp(Σ ω_j E_j) (exact, stays in SO(n));
    /// - uniform scale: Q ↦ Q e^σ;
    /// - affine: Q ↦ Q (I + Σ ε_j E_j);
    /// - translation: v ↦ v + δ_v.
    ///
    /// # Errors
    /// A wrong length, non-finite δ, or an affine step that makes Q singular
    /// or reverses its orientation.
    pub fn retract(&self, delta: &[f64]) -> Result<Transform> {
        let n = self.n;
        let nl = self.group.linear_params(n);
        if delta.len() != self.group.params(n) {
            return Err(TpGmmError::Input(InputError::Shape {
                what: format!("local coordinates of a {:?} transform", self.group),
                expected: self.group.params(n),
                got: delta.len(),
            }));
        }
        finite(delta, &|| "step of a transform".into())?;
        let step = match self.group {
            Group::Translation => identity(n),
            Group::UniformScale => {
                let mut s = identity(n);
                s.iter_mut().for_each(|x| *x *= delta[0].exp());
                s
            }
            Group::Rotation | Group::Rigid | Group::Similarity => {
                let mut r = if n == 2 {
                    let (s, c) = delta[0].sin_cos();
                    vec![c, -s, s, c]
                } else {
                    rotation::rotation_matrix_exp(&[delta[0], delta[1], delta[2]]).to_vec()
                };
                if self.group == Group::Similarity {
                    let scale = delta[nl - 1].exp();
                    r.iter_mut().for_each(|x| *x *= scale);
                }
                r
            }
            Group::Affine => {
                let mut s = identity(n);
                for (x, d) in s.iter_mut().zip(&delta[..nl]) {
                    *x += d;
                }
                s
            }
        };
        let mut linear = vec![0.0; n * n];
        linalg::square_mul(&self.linear, &step, n, &mut linear);
        let mut translation = self.translation.clone();
        if self.group.translates() {
            for (t, d) in translation.iter_mut().zip(&delta[nl..]) {
                *t += d;
            }
        }
        if self.group == Group::Affine {
            let det = linalg::determinant(&linear, n);
            if det.signum() != linalg::determinant(&self.linear, n).signum() {
                return Err(TpGmmError::Singular {
                    what: "affine step (it crosses det Q = 0)".into(),
                    det,
                    rcond: 0.0,
                });
            }
            linear_inverse(&linear, n, "linear part after an affine step")?;
        }
        Ok(Transform {
            group: self.group,
            n,
            linear,
            translation,
        })
    }
}

fn check_n(n: usize) -> Result<()> {
    if n == 2 || n == 3 {
        Ok(())
    } else {
        Err(TpGmmError::Input(InputError::InvalidParameter {
            name: "transform dimension",
            value: n.to_string(),
            reason: "transforms act on R^2 or R^3",
        }))
    }
}

fn square_dim(m: &[f64], what: &str) -> Result<usize> {
    let n = (m.len() as f64).sqrt().round() as usize;
    if n * n != m.len() || n == 0 {
        return Err(TpGmmError::Input(InputError::Shape {
            what: format!("{what} (a square matrix)"),
            expected: n.max(1) * n.max(1),
            got: m.len(),
        }));
    }
    Ok(n)
}

fn check_rotation(r: &[f64], n: usize) -> Result<()> {
    let mut worst = 0.0f64;
    for i in 0..n {
        for j in 0..n {
            let dot: f64 = (0..n).map(|k| r[i * n + k] * r[j * n + k]).sum();
            worst = worst.max((dot - f64::from(u8::from(i == j))).abs());
        }
    }
    if worst.is_nan() || worst > ROTATION_TOL {
        return Err(TpGmmError::NotARotation {
            what: "rotation matrix".into(),
            reason: "Q Qᵀ is not the identity",
            residual: worst,
        });
    }
    let det = linalg::determinant(r, n);
    if det.is_nan() || (det - 1.0).abs() > ROTATION_TOL {
        return Err(TpGmmError::NotARotation {
            what: "rotation matrix".into(),
            reason: "its determinant is not 1 (a reflection)",
            residual: (det - 1.0).abs(),
        });
    }
    Ok(())
}

/// The n×n identity, row-major.
pub(crate) fn identity(n: usize) -> Vec<f64> {
    let mut m = vec![0.0; n * n];
    for i in 0..n {
        m[i * n + i] = 1.0;
    }
    m
}

/// A planar (n = 2) matrix as the 3×3 matrix turning about z; 3×3 unchanged.
pub(crate) fn embed3(m: &[f64], n: usize) -> [f64; 9] {
    let mut out = [0.0; 9];
    out[8] = 1.0;
    for i in 0..n {
        for j in 0..n {
            out[3 * i + j] = m[i * n + j];
        }
    }
    out
}

/// The inverse of an n×n matrix with its log |det|, or an error naming it
/// when it is (numerically) singular.
pub(crate) fn linear_inverse(m: &[f64], n: usize, what: &str) -> Result<(Vec<f64>, f64)> {
    let a = DMatrix::from_row_slice(n, n, m);
    let sv = a.clone().singular_values();
    let (smax, smin) = sv.iter().fold((0.0f64, f64::INFINITY), |(hi, lo), &s| {
        (hi.max(s), lo.min(s))
    });
    let rcond = if smax > 0.0 { smin / smax } else { 0.0 };
    let det = a.determinant();
    if rcond.is_nan() || rcond <= MIN_RCOND {
        return Err(TpGmmError::Singular {
            what: what.to_string(),
            det,
            rcond,
        });
    }
    let inv = a.try_inverse().ok_or_else(|| TpGmmError::Singular {
        what: what.to_string(),
        det,
        rcond,
    })?;
    let mut out = vec![0.0; n * n];
    for i in 0..n {
        for j in 0..n {
            out[i * n + j] = inv[(i, j)];
        }
    }
    Ok((out, det.abs().ln()))
}
