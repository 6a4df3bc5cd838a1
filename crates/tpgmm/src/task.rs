//! The task manifold and what each of its parts is for the frames
//! (thesis §4.3.1, Table 4.3).
//!
//! A task manifold is a product whose parts play one of four roles:
//!
//! | role | manifold | a frame with linear part Q, translation v acts as |
//! |---|---|---|
//! | [`Role::Time`] | R¹ | t ↦ s t + t₀ (an optional time factor) |
//! | [`Role::Position`] | Rⁿ (n = 2 or 3, the same for all) | x ↦ Q x + v |
//! | [`Role::Orientation`] | unit quaternions | q ↦ Ψ_S³(Q) ∗ q (A = I₃, b = Ψ_S³(Q)) |
//! | [`Role::Extra`] | anything | left alone (A = I, b = e), e.g. a gripper |
//!
//! The algorithm crates never name a concrete manifold: a part is recognised
//! as Euclidean or quaternion by the typed [`Kind`] its plugin claims
//! ([`Kind::Euclidean`], [`Kind::UnitQuaternion`]); labels only appear in
//! messages.

use std::fmt;

use riepbd_manifold_core::{Kind, Manifold, Product, SharedManifold};
use serde::{Deserialize, Serialize};

use crate::error::{Result, TpGmmError};
use riepbd_manifold_core::InputError;

/// What a part of the task manifold is.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Hash, Serialize, Deserialize)]
#[serde(rename_all = "snake_case")]
pub enum Role {
    /// Time or phase (R¹): the usual GMR input; scaled by a frame's time factor.
    Time,
    /// A position in Rⁿ, moved by the frame's linear part and translation.
    Position,
    /// A unit quaternion, rotated by the closest rotation of the linear part.
    Orientation,
    /// A signal no frame moves (gripper state, force, …).
    Extra,
}

impl Role {
    /// The role's name as written in messages and files.
    #[must_use]
    pub fn name(self) -> &'static str {
        match self {
            Role::Time => "time",
            Role::Position => "position",
            Role::Orientation => "orientation",
            Role::Extra => "extra",
        }
    }

    /// Whether the frames move this part (positions and orientations); the
    /// others are shared by all frames and appear once in a joint model.
    #[must_use]
    pub fn is_local(self) -> bool {
        matches!(self, Role::Position | Role::Orientation)
    }
}

impl fmt::Display for Role {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        f.write_str(self.name())
    }
}

/// A task manifold with the role of each part: the space demonstrations live
/// in and that the frames act on.
#[derive(Clone, Serialize, Deserialize)]
#[serde(try_from = "TaskSpaceFile", into = "TaskSpaceFile")]
pub struct TaskSpace {
    manifold: SharedManifold,
    product: Product,
    roles: Vec<Role>,
    spatial_dim: usize,
}

impl fmt::Debug for TaskSpace {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        f.debug_struct("TaskSpace")
            .field("manifold", &self.manifold.label())
            .field("roles", &self.roles)
            .finish()
    }
}

impl TaskSpace {
    /// The roles a part usually has: time for an R¹ first part, positions for
    /// R² and R³, orientations for quaternions, extras otherwise (what `riepbd
    /// tp fit` and the Python package assume without explicit roles).
    #[must_use]
    pub fn default_roles(manifold: &dyn Manifold) -> Vec<Role> {
        let one = [manifold];
        let parts: Vec<&dyn Manifold> = match manifold.as_product() {
            Some(p) => p.parts().iter().map(|q| &**q).collect(),
            None => one.to_vec(),
        };
        parts
            .iter()
            .enumerate()
            .map(|(i, part)| match part.kind() {
                Some(Kind::Euclidean(1)) if i == 0 => Role::Time,
                Some(Kind::Euclidean(2 | 3)) => Role::Position,
                Some(Kind::UnitQuaternion) => Role::Orientation,
                _ => Role::Extra,
            })
            .collect()
    }

    /// A task space from a manifold (a product, or one part) and one role per
    /// part in the product's flat order.
    ///
    /// # Errors
    /// [`TpGmmError::Role`] when a part does not fit its role (time must be
    /// R¹, positions Rⁿ with one n ∈ {2, 3} for all, orientations `Quat`, and
    /// orientations need 3-D positions or a planar (n = 2) task where they turn
    /// about z), [`InputError::Shape`] for a wrong number of roles.
    pub fn new(manifold: SharedManifold, roles: Vec<Role>) -> Result<Self> {
        let product = match manifold.as_product() {
            Some(p) => p.clone(),
            None => Product::wrap(manifold.clone()),
        };
        if roles.len() != product.len() {
            return Err(TpGmmError::Input(InputError::Shape {
                what: format!("the roles of the parts of {}", manifold.label()),
                expected: product.len(),
                got: roles.len(),
            }));
        }
        let mut spatial_dim = None;
        for (i, (part, &role)) in product.parts().iter().zip(&roles).enumerate() {
            let label = part.label();
            let bad = |reason: String| TpGmmError::Role {
                part: i,
                manifold: label.clone(),
                role: role.name(),
                reason,
            };
            match role {
                Role::Time => {
                    if euclidean_dim(&**part) != Some(1) {
                        return Err(bad("time must be R^1".into()));
                    }
                }
                Role::Position => {
                    let n = euclidean_dim(&**part)
                        .ok_or_else(|| bad("a position must be a Euclidean space R^n".into()))?;
                    if !(n == 2 || n == 3) {
                        return Err(bad(format!("positions are 2-D or 3-D, not {n}-D")));
                    }
                    match spatial_dim {
                        Some(m) if m != n => {
                            return Err(bad(format!(
                                "all positions must have one dimension, and an earlier one is {m}-D"
                            )));
                        }
                        _ => spatial_dim = Some(n),
                    }
                }
                Role::Orientation => {
                    if !is_quaternion(&**part) {
                        return Err(bad(
                            "an orientation must be the unit quaternions (Quat)".into()
                        ));
                    }
                }
                Role::Extra => {}
            }
        }
        let spatial_dim = spatial_dim.unwrap_or(3);
        Ok(TaskSpace {
            manifold,
            product,
            roles,
            spatial_dim,
        })
    }

    /// The task manifold.
    #[must_use]
    pub fn manifold(&self) -> &SharedManifold {
        &self.manifold
    }

    /// The task manifold as a product (one part when it is not one).
    #[must_use]
    pub fn product(&self) -> &Product {
        &self.product
    }

    /// The role of every part.
    #[must_use]
    pub fn roles(&self) -> &[Role] {
        &self.roles
    }

    /// The dimension n of the positions (3 when there are none).
    #[must_use]
    pub fn spatial_dim(&self) -> usize {
        self.spatial_dim
    }

    /// The indices of the parts with `role`.
    #[must_use]
    pub fn parts_with(&self, role: Role) -> Vec<usize> {
        (0..self.roles.len())
            .filter(|&i| self.roles[i] == role)
            .collect()
    }

    /// The indices of the parts the frames move (positions and orientations).
    #[must_use]
    pub fn local_parts(&self) -> Vec<usize> {
        (0..self.roles.len())
            .filter(|&i| self.roles[i].is_local())
            .collect()
    }
}

/// n when `m` claims to be the Euclidean space Rⁿ ([`Kind::Euclidean`]).
pub(crate) fn euclidean_dim(m: &dyn Manifold) -> Option<usize> {
    match m.kind() {
        Some(Kind::Euclidean(n)) => Some(n),
        _ => None,
    }
}

/// Whether `m` claims to be the unit quaternions ([`Kind::UnitQuaternion`]).
pub(crate) fn is_quaternion(m: &dyn Manifold) -> bool {
    m.kind() == Some(Kind::UnitQuaternion)
}

#[derive(Serialize, Deserialize)]
struct TaskSpaceFile {
    manifold: SharedManifold,
    roles: Vec<Role>,
}

impl From<TaskSpace> for TaskSpaceFile {
    fn from(t: TaskSpace) -> Self {
        TaskSpaceFile {
            manifold: t.manifold,
            roles: t.roles,
        }
    }
}

impl TryFrom<TaskSpaceFile> for TaskSpace {
    type Error = TpGmmError;
    fn try_from(f: TaskSpaceFile) -> Result<Self> {
        TaskSpace::new(f.manifold, f.roles)
    }
}
