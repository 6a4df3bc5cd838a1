//! Several serial chains driven together, such as the two arms of Baxter: the
//! joint vector is the concatenation of the chains' joints, and the task space
//! the product of their tip poses, (R³ × Quat)^k.

use riepbd_manifold_core::InputError;

use crate::tangent::{BaseTwist, Jacobian, JointTorques, Pose, PoseTangent, TangentForce};
use crate::{Chain, KinematicsError};

/// k serial chains with disjoint moving joints, in one joint vector q =
/// (q₁, …, q_k). The Jacobians are block-diagonal: 6k × Σ nᵢ, block i mapping
/// qᵢ into the coordinates of tip i.
#[derive(Debug, Clone, PartialEq)]
pub struct MultiChain {
    chains: Vec<Chain>,
    offsets: Vec<usize>,
}

impl MultiChain {
    /// Combines chains.
    ///
    /// # Errors
    /// [`KinematicsError::SharedJoint`] when two chains share a moving joint
    /// (their Jacobians would not be independent blocks).
    pub fn new(chains: Vec<Chain>) -> Result<Self, KinematicsError> {
        for (a, ca) in chains.iter().enumerate() {
            for (b, cb) in chains.iter().enumerate().skip(a + 1) {
                if ca.robot_name() != cb.robot_name() {
                    continue;
                }
                if let Some(joint) = ca
                    .joint_names()
                    .iter()
                    .find(|j| cb.joint_names().contains(j))
                {
                    return Err(KinematicsError::SharedJoint {
                        first: a,
                        second: b,
                        joint: joint.clone(),
                    });
                }
            }
        }
        let mut offsets = Vec::with_capacity(chains.len() + 1);
        let mut total = 0;
        for c in &chains {
            offsets.push(total);
            total += c.dof();
        }
        offsets.push(total);
        Ok(Self { chains, offsets })
    }

    /// The chains, in joint-vector order.
    #[must_use]
    pub fn chains(&self) -> &[Chain] {
        &self.chains
    }

    /// Total number of joints.
    #[must_use]
    pub fn dof(&self) -> usize {
        self.offsets[self.chains.len()]
    }

    /// The part of `q` that drives chain `i`.
    fn part<'a>(&self, q: &'a [f64], i: usize) -> &'a [f64] {
        &q[self.offsets[i]..self.offsets[i + 1]]
    }

    /// Checks that `q` has [`MultiChain::dof`] finite numbers.
    pub(crate) fn check(&self, q: &[f64]) -> Result<(), KinematicsError> {
        crate::chain::check_joint_vector(q, self.dof())
    }

    /// The tip poses, one per chain.
    ///
    /// # Errors
    /// [`KinematicsError::Input`] for a bad configuration.
    pub fn poses(&self, q: &[f64]) -> Result<Vec<Pose>, KinematicsError> {
        self.check(q)?;
        (0..self.chains.len())
            .map(|i| self.chains[i].pose(self.part(q, i)))
            .collect()
    }

    /// The block geometric Jacobian, 6k × n (base frames of each chain).
    ///
    /// # Errors
    /// As [`MultiChain::poses`].
    pub fn jacobian(&self, q: &[f64]) -> Result<Jacobian<BaseTwist>, KinematicsError> {
        self.check(q)?;
        let n = self.dof();
        let mut out = Jacobian::zeros(6 * self.chains.len(), n);
        for (i, c) in self.chains.iter().enumerate() {
            let j = c.jacobian(self.part(q, i))?;
            let d = out.data_mut();
            for r in 0..6 {
                for k in 0..c.dof() {
                    d[(6 * i + r) * n + self.offsets[i] + k] = j.get(r, k);
                }
            }
        }
        Ok(out)
    }

    /// The tip poses and the block Jacobian into the tangent coordinates of
    /// (R³ × Quat)^k at them (6k × n; for Baxter's two arms 12 × 14).
    ///
    /// # Errors
    /// As [`MultiChain::poses`].
    pub fn tangent_jacobian(
        &self,
        q: &[f64],
    ) -> Result<(Vec<Pose>, Jacobian<PoseTangent>), KinematicsError> {
        let mut j = Jacobian::zeros(6 * self.chains.len(), self.dof());
        let mut poses = Vec::with_capacity(self.chains.len());
        self.tangent_jacobian_into(q, &mut j, &mut poses)?;
        Ok((poses, j))
    }

    /// [`MultiChain::tangent_jacobian`] into buffers (`poses` is cleared).
    ///
    /// # Errors
    /// As [`MultiChain::poses`].
    pub fn tangent_jacobian_into(
        &self,
        q: &[f64],
        out: &mut Jacobian<PoseTangent>,
        poses: &mut Vec<Pose>,
    ) -> Result<(), KinematicsError> {
        self.check(q)?;
        let n = self.dof();
        let rows = 6 * self.chains.len();
        if out.rows() != rows || out.cols() != n {
            *out = Jacobian::zeros(rows, n);
        }
        poses.clear();
        let d = out.data_mut();
        for (i, c) in self.chains.iter().enumerate() {
            // Only this chain's columns of its rows are non-zero.
            let block = &mut d[6 * i * n..6 * (i + 1) * n];
            poses.push(c.tangent_block(self.part(q, i), block, n, self.offsets[i])?);
        }
        Ok(())
    }

    /// The gravity torques of every chain, concatenated.
    ///
    /// # Errors
    /// As [`MultiChain::poses`].
    pub fn gravity_torques(&self, q: &[f64]) -> Result<JointTorques, KinematicsError> {
        self.check(q)?;
        let mut tau = vec![0.0; self.dof()];
        for (i, c) in self.chains.iter().enumerate() {
            c.gravity_torques_into(
                self.part(q, i),
                &mut tau[self.offsets[i]..self.offsets[i + 1]],
            )?;
        }
        Ok(JointTorques(tau))
    }

    /// Thesis eq. (3.10) for all chains: τ = τ_g(q) + J_T(q)ᵀ u with u =
    /// (u₁, …, u_k), one tangent-space force per tip (for Baxter u ∈ R¹²).
    ///
    /// # Errors
    /// As [`MultiChain::poses`], and [`KinematicsError::Input`] unless there is
    /// one force per chain.
    pub fn task_space_torques(
        &self,
        q: &[f64],
        u: &[TangentForce],
    ) -> Result<JointTorques, KinematicsError> {
        self.check(q)?;
        InputError::check_len(
            || "tangent forces (one per chain)".into(),
            self.chains.len(),
            u.len(),
        )?;
        let mut tau = vec![0.0; self.dof()];
        for (i, c) in self.chains.iter().enumerate() {
            let part = &mut tau[self.offsets[i]..self.offsets[i + 1]];
            c.task_space_torques_into(self.part(q, i), &u[i], part)?;
        }
        Ok(JointTorques(tau))
    }
}
