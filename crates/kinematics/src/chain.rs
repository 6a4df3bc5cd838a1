//! Serial chains selected from a [`Robot`]: forward kinematics, Jacobians,
//! gravity and task-space torques, in one pass over plain arrays.
//!
//! # How the chain is stored
//!
//! Fixed joints are folded away when the chain is built. Each moving joint i
//! keeps one constant transform E_i from the previous moving frame, and its
//! motion is a rotation about (or translation along) the local z axis:
//! F_i = F_{i−1} E_i Rot_z(q_i). A URDF axis a other than z is absorbed by a
//! constant rotation A with A e_z = a (Rot(a, q) = A Rot_z(q) Aᵀ): E_i ends in
//! A_i and the next constant transform starts with A_iᵀ. With the z axes of
//! the three reference robots every A is the identity, so the stored numbers
//! are the URDF products themselves.
//!
//! Every link that moves rigidly with a body of the chain (the path links and
//! anything attached to them by fixed joints) has a constant offset in its
//! body's frame, which gives its pose, and lumps its mass into the body for
//! the gravity torques. Links beyond a moving joint that is not on the chain
//! are not part of it.

use std::collections::HashMap;

use riepbd_manifold_core::rotation::{Mat3, cross};
use riepbd_manifold_core::{InputError, rand};

use crate::model::{JointKind, Limits, Robot};
use crate::tangent::{BaseTwist, Jacobian, JointTorques, Pose, PoseTangent, TangentForce, Wrench};
use crate::{KinematicsError, Transform};

/// Standard gravity, pointing down the base z axis (m/s²).
pub const STANDARD_GRAVITY: [f64; 3] = [0.0, 0.0, -9.80665];

/// Chains up to this many joints use stack scratch space.
const STACK_DOF: usize = 32;

/// The lumped mass of the links that move with one body.
#[derive(Debug, Clone, Copy, PartialEq, Default)]
struct Body {
    mass: f64,
    /// Σ m_l c_l in the body's (modified) frame.
    first_moment: [f64; 3],
}

/// Where a link sits: the body it moves with (`None`: fixed to the root) and
/// its constant offset in that body's frame.
#[derive(Debug, Clone, Copy, PartialEq)]
struct Attachment {
    body: Option<usize>,
    offset: Transform,
}

/// A serial chain from a root link to a tip link: the immutable data of every
/// kinematic and gravity computation. Built by [`Robot::chain`].
///
/// Configurations are `&[f64]` of [`Chain::dof`] numbers, in path order from
/// root to tip (the order of [`Chain::joint_names`]). All poses are in the
/// root link's frame.
#[derive(Debug, Clone, PartialEq)]
pub struct Chain {
    robot: String,
    root: String,
    tip: String,
    joint_names: Vec<String>,
    prismatic: Vec<bool>,
    limits: Vec<Limits>,
    origins: Vec<Transform>,
    tip_offset: Transform,
    bodies: Vec<Body>,
    links: HashMap<String, Attachment>,
    gravity: [f64; 3],
}

/// The rotation A with A e_z = a, for a unit vector a.
fn rotation_from_z(a: &[f64; 3]) -> Mat3 {
    let flip: Mat3 = [1.0, 0.0, 0.0, 0.0, -1.0, 0.0, 0.0, 0.0, -1.0];
    if *a == [0.0, 0.0, 1.0] {
        return riepbd_manifold_core::rotation::MAT3_IDENTITY;
    }
    if a[2] < 0.0 {
        // A for −a, then a half-turn about x: A' R_x(π) e_z = −A' e_z = a.
        let r = rotation_from_z(&a.map(|c| -c));
        return riepbd_manifold_core::rotation::mat3_mul(&r, &flip);
    }
    // R = I + [v]× + [v]×² / (1 + c), v = e_z × a, c = a_z ≥ 0.
    let v = [-a[1], a[0], 0.0];
    let k = 1.0 / (1.0 + a[2]);
    let h = riepbd_manifold_core::rotation::hat(&v);
    let h2 = riepbd_manifold_core::rotation::mat3_mul(&h, &h);
    std::array::from_fn(|i| riepbd_manifold_core::rotation::MAT3_IDENTITY[i] + h[i] + k * h2[i])
}

fn rotation_only(r: Mat3) -> Transform {
    Transform {
        rotation: r,
        translation: [0.0; 3],
    }
}

/// Runs `f` on n rows of zeroed scratch space, on the stack for chains up to
/// [`STACK_DOF`] joints (a small buffer for up to 8, so the common arms do not
/// pay for zeroing the large one).
#[inline(always)]
fn with_scratch<const W: usize, R>(n: usize, f: impl FnOnce(&mut [[f64; W]]) -> R) -> R {
    if n <= 8 {
        let mut small = [[0.0; W]; 8];
        f(&mut small[..n])
    } else if n <= STACK_DOF {
        let mut stack = [[0.0; W]; STACK_DOF];
        f(&mut stack[..n])
    } else {
        f(&mut vec![[0.0; W]; n])
    }
}

/// Checks that a joint vector has `dof` finite numbers: the configuration
/// check of a [`Chain`] and of a [`MultiChain`](crate::MultiChain).
pub(crate) fn check_joint_vector(q: &[f64], dof: usize) -> Result<(), KinematicsError> {
    InputError::check_len(|| "joint configuration".into(), dof, q.len())?;
    InputError::check_finite(q, || "joint configuration".into())?;
    Ok(())
}

impl Robot {
    /// The serial chain from link `root` to link `tip`.
    ///
    /// # Errors
    /// [`KinematicsError::LinkNotFound`] or [`KinematicsError::TipNotUnderRoot`].
    pub fn chain(&self, root: &str, tip: &str) -> Result<Chain, KinematicsError> {
        let path = self.path(root, tip)?;
        let joints = self.joints();
        let links = self.links();
        let mut chain = Chain {
            robot: self.name().to_string(),
            root: root.to_string(),
            tip: tip.to_string(),
            joint_names: Vec::new(),
            prismatic: Vec::new(),
            limits: Vec::new(),
            origins: Vec::new(),
            tip_offset: Transform::IDENTITY,
            bodies: Vec::new(),
            links: HashMap::new(),
            gravity: STANDARD_GRAVITY,
        };
        let on_path: Vec<bool> = {
            let mut v = vec![false; joints.len()];
            for &j in &path {
                v[j] = true;
            }
            v
        };
        // acc: the current link's frame in the current body's frame.
        let mut acc = Transform::IDENTITY;
        let mut body: Option<usize> = None;
        let mut link = self.link_index(root)?;
        chain.attach(self, link, body, acc, &on_path);
        for &j in &path {
            let joint = &joints[j];
            if joint.kind.is_moving() {
                let a = rotation_from_z(&joint.axis);
                chain
                    .origins
                    .push(acc.then(&joint.origin).then(&rotation_only(a)));
                chain.joint_names.push(joint.name.clone());
                chain.prismatic.push(joint.kind == JointKind::Prismatic);
                // Moving joints always carry limits (checked when parsing).
                chain.limits.push(joint.limits.unwrap_or(Limits {
                    lower: f64::NEG_INFINITY,
                    upper: f64::INFINITY,
                    effort: 0.0,
                    velocity: 0.0,
                }));
                chain.bodies.push(Body::default());
                body = Some(chain.bodies.len() - 1);
                acc = rotation_only(riepbd_manifold_core::rotation::mat3_transpose(&a));
            } else {
                acc = acc.then(&joint.origin);
            }
            link = joint.child;
            chain.attach(self, link, body, acc, &on_path);
        }
        chain.tip_offset = acc;
        debug_assert_eq!(links[link].name, tip);
        Ok(chain)
    }
}

impl Chain {
    /// Records `link` (at `offset` in `body`) and everything attached to it by
    /// fixed joints off the path; lumps their masses into `body`.
    fn attach(
        &mut self,
        robot: &Robot,
        link: usize,
        body: Option<usize>,
        offset: Transform,
        on_path: &[bool],
    ) {
        let mut stack = vec![(link, offset)];
        while let Some((l, off)) = stack.pop() {
            let data = &robot.links()[l];
            self.links
                .insert(data.name.clone(), Attachment { body, offset: off });
            if let (Some(b), Some(inertial)) = (body, data.inertial) {
                let c = off.apply(&inertial.com);
                let bd = &mut self.bodies[b];
                bd.mass += inertial.mass;
                for k in 0..3 {
                    bd.first_moment[k] += inertial.mass * c[k];
                }
            }
            for &j in &data.child_joints {
                let joint = &robot.joints()[j];
                if !on_path[j] && !joint.kind.is_moving() {
                    stack.push((joint.child, off.then(&joint.origin)));
                }
            }
        }
    }

    /// The same chain with gravity `g` (base frame, m/s²) instead of
    /// [`STANDARD_GRAVITY`].
    ///
    /// # Errors
    /// [`KinematicsError::Input`] for NaN or infinite entries.
    pub fn with_gravity(mut self, g: [f64; 3]) -> Result<Self, KinematicsError> {
        InputError::check_finite(&g, || "gravity".into())?;
        self.gravity = g;
        Ok(self)
    }

    /// The gravity vector in the base frame.
    #[must_use]
    pub fn gravity(&self) -> [f64; 3] {
        self.gravity
    }

    /// Number of moving joints.
    #[must_use]
    pub fn dof(&self) -> usize {
        self.origins.len()
    }

    /// The robot's name.
    #[must_use]
    pub fn robot_name(&self) -> &str {
        &self.robot
    }

    /// The root link.
    #[must_use]
    pub fn root(&self) -> &str {
        &self.root
    }

    /// The tip link.
    #[must_use]
    pub fn tip(&self) -> &str {
        &self.tip
    }

    /// The moving joints, root to tip.
    #[must_use]
    pub fn joint_names(&self) -> &[String] {
        &self.joint_names
    }

    /// The limits of the moving joints (±∞ position limits for continuous ones).
    #[must_use]
    pub fn limits(&self) -> &[Limits] {
        &self.limits
    }

    /// The links moving rigidly with a body of the chain (or with the root).
    pub fn link_names(&self) -> impl Iterator<Item = &str> {
        self.links.keys().map(String::as_str)
    }

    /// The total mass moving with the chain's bodies (kg).
    #[must_use]
    pub fn moving_mass(&self) -> f64 {
        self.bodies.iter().map(|b| b.mass).sum()
    }

    /// Checks that `q` has [`Chain::dof`] finite numbers.
    ///
    /// # Errors
    /// [`KinematicsError::Input`].
    pub fn check_configuration(&self, q: &[f64]) -> Result<(), KinematicsError> {
        check_joint_vector(q, self.dof())
    }

    /// `q` clamped into the joint limits.
    #[must_use]
    pub fn clamp_to_limits(&self, q: &[f64]) -> Vec<f64> {
        q.iter()
            .zip(&self.limits)
            .map(|(&x, l)| x.clamp(l.lower, l.upper))
            .collect()
    }

    /// A configuration drawn uniformly within the joint limits (within
    /// [−π, π] for joints without position limits).
    pub fn random_configuration(&self, rng: &mut dyn rand::Rng) -> Vec<f64> {
        use rand::RngExt;
        self.limits
            .iter()
            .map(|l| {
                let (lo, hi) = l.sampling_range();
                lo + (hi - lo) * rng.random::<f64>()
            })
            .collect()
    }

    /// The frame F_i of moving joint `i` given F_{i−1}.
    #[inline(always)]
    fn step(&self, prev: &Transform, i: usize, q: f64) -> Transform {
        let b = prev.then(&self.origins[i]);
        if self.prismatic[i] {
            let r = &b.rotation;
            return Transform {
                rotation: b.rotation,
                translation: [
                    b.translation[0] + q * r[2],
                    b.translation[1] + q * r[5],
                    b.translation[2] + q * r[8],
                ],
            };
        }
        let (s, c) = q.sin_cos();
        let r = &b.rotation;
        // B Rot_z(q): columns (c b₀ + s b₁, −s b₀ + c b₁, b₂).
        Transform {
            rotation: [
                c * r[0] + s * r[1],
                c * r[1] - s * r[0],
                r[2],
                c * r[3] + s * r[4],
                c * r[4] - s * r[3],
                r[5],
                c * r[6] + s * r[7],
                c * r[7] - s * r[6],
                r[8],
            ],
            translation: b.translation,
        }
    }

    /// Runs over the moving frames, calling `visit(i, F_i)`, and returns the
    /// last one (the root frame for a chain without moving joints).
    #[inline(always)]
    fn sweep(&self, q: &[f64], mut visit: impl FnMut(usize, &Transform)) -> Transform {
        let mut f = Transform::IDENTITY;
        for (i, &qi) in q.iter().enumerate() {
            f = self.step(&f, i, qi);
            visit(i, &f);
        }
        f
    }

    /// Forward kinematics: the tip link's frame in the root frame.
    ///
    /// # Errors
    /// [`KinematicsError::Input`] for a
    /// bad configuration.
    pub fn fk(&self, q: &[f64]) -> Result<Transform, KinematicsError> {
        self.check_configuration(q)?;
        Ok(self.sweep(q, |_, _| {}).then(&self.tip_offset))
    }

    /// The tip pose as a point of R³ × Quat (w ≥ 0).
    ///
    /// # Errors
    /// As [`Chain::fk`].
    pub fn pose(&self, q: &[f64]) -> Result<Pose, KinematicsError> {
        self.fk(q).map(|t| Pose::from_transform(&t))
    }

    /// The frame of any link moving with the chain, in the root frame.
    ///
    /// # Errors
    /// As [`Chain::fk`], and [`KinematicsError::LinkNotOnChain`] for a link
    /// that does not move rigidly with a body of the chain.
    pub fn link_fk(&self, q: &[f64], link: &str) -> Result<Transform, KinematicsError> {
        self.check_configuration(q)?;
        let a = self
            .links
            .get(link)
            .ok_or_else(|| KinematicsError::LinkNotOnChain {
                link: link.to_string(),
                root: self.root.clone(),
                tip: self.tip.clone(),
            })?;
        let n = a.body.map_or(0, |b| b + 1);
        Ok(self.sweep(&q[..n], |_, _| {}).then(&a.offset))
    }

    /// The pose of any link moving with the chain, as a point of R³ × Quat.
    ///
    /// # Errors
    /// As [`Chain::link_fk`].
    pub fn link_pose(&self, q: &[f64], link: &str) -> Result<Pose, KinematicsError> {
        self.link_fk(q, link).map(|t| Pose::from_transform(&t))
    }

    /// Tip poses along a trajectory of configurations, with the quaternion sign
    /// chosen once: w ≥ 0 at the first sample, then each sample on the
    /// hemisphere of its predecessor (⟨q_k, q_{k−1}⟩ ≥ 0), so the quaternion
    /// path is continuous even where w changes sign.
    ///
    /// # Errors
    /// As [`Chain::fk`], for the first bad configuration.
    pub fn poses_along<I>(&self, trajectory: I) -> Result<Vec<Pose>, KinematicsError>
    where
        I: IntoIterator,
        I::Item: AsRef<[f64]>,
    {
        let mut out: Vec<Pose> = Vec::new();
        for q in trajectory {
            let p = self.pose(q.as_ref())?;
            out.push(match out.last() {
                Some(prev) => p.aligned_with(&prev.orientation),
                None => p,
            });
        }
        Ok(out)
    }

    /// The geometric Jacobian (6 × n, base frame, linear rows first) of the
    /// tip: column i is (z_i × (p_tip − p_i), z_i) for a revolute joint and
    /// (z_i, 0) for a prismatic one, z_i the joint axis in the base frame.
    ///
    /// # Errors
    /// As [`Chain::fk`].
    pub fn jacobian(&self, q: &[f64]) -> Result<Jacobian<BaseTwist>, KinematicsError> {
        let mut j = Jacobian::zeros(6, self.dof());
        self.fk_jacobian_into(q, &mut j)?;
        Ok(j)
    }

    /// Forward kinematics and the geometric Jacobian in one pass, the Jacobian
    /// written into `out` (resized to 6 × n if needed; no allocation otherwise).
    ///
    /// # Errors
    /// As [`Chain::fk`].
    pub fn fk_jacobian_into(
        &self,
        q: &[f64],
        out: &mut Jacobian<BaseTwist>,
    ) -> Result<Transform, KinematicsError> {
        self.check_configuration(q)?;
        let n = self.dof();
        out.resize(6, n);
        let d = out.data_mut();
        // First pass: axes into the angular rows, joint positions into the linear rows.
        let last = self.sweep(q, |i, f| {
            let r = &f.rotation;
            d[3 * n + i] = r[2];
            d[4 * n + i] = r[5];
            d[5 * n + i] = r[8];
            d[i] = f.translation[0];
            d[n + i] = f.translation[1];
            d[2 * n + i] = f.translation[2];
        });
        let tip = last.then(&self.tip_offset);
        let p = tip.translation;
        for i in 0..n {
            let z = [d[3 * n + i], d[4 * n + i], d[5 * n + i]];
            let v = if self.prismatic[i] {
                d[3 * n + i] = 0.0;
                d[4 * n + i] = 0.0;
                d[5 * n + i] = 0.0;
                z
            } else {
                cross(&z, &[p[0] - d[i], p[1] - d[n + i], p[2] - d[2 * n + i]])
            };
            d[i] = v[0];
            d[n + i] = v[1];
            d[2 * n + i] = v[2];
        }
        Ok(tip)
    }

    /// The tip pose and the Jacobian into the tangent coordinates of R³ × Quat
    /// at it: ṗ = J_v q̇ (base frame) and β̇ = ½ Rᵀ J_ω q̇ (body frame,
    /// β = ω_body / 2, thesis eq. 2.24), so J_T = diag(I, ½ Rᵀ) J.
    ///
    /// This is the Jacobian of the map q ↦ Log_{x(q₀)} x(q) at q₀, the one
    /// τ = J_Tᵀ u needs for a tangent-space force u.
    ///
    /// # Errors
    /// As [`Chain::fk`].
    pub fn tangent_jacobian(
        &self,
        q: &[f64],
    ) -> Result<(Pose, Jacobian<PoseTangent>), KinematicsError> {
        let mut j = Jacobian::zeros(6, self.dof());
        let pose = self.tangent_jacobian_into(q, &mut j)?;
        Ok((pose, j))
    }

    /// [`Chain::tangent_jacobian`] into a buffer.
    ///
    /// # Errors
    /// As [`Chain::fk`].
    pub fn tangent_jacobian_into(
        &self,
        q: &[f64],
        out: &mut Jacobian<PoseTangent>,
    ) -> Result<Pose, KinematicsError> {
        let n = self.dof();
        out.resize(6, n);
        self.tangent_block(q, out.data_mut(), n, 0)
    }

    /// Writes the tangent Jacobian into rows [0, 6) and columns
    /// [col, col + dof) of a row-major buffer with `stride` columns.
    pub(crate) fn tangent_block(
        &self,
        q: &[f64],
        d: &mut [f64],
        stride: usize,
        col: usize,
    ) -> Result<Pose, KinematicsError> {
        self.check_configuration(q)?;
        Ok(with_scratch(self.dof(), |buf: &mut [[f64; 9]]| {
            let tip = self.frames_into(q, buf);
            self.tangent_columns(buf, &tip, d, stride, col);
            Pose::from_transform(&tip)
        }))
    }

    /// The tip pose, the tangent Jacobian and the gravity torques from one
    /// pass over the chain: everything a tangent-space controller needs per
    /// cycle besides its own gains.
    ///
    /// # Errors
    /// As [`Chain::fk`], and [`KinematicsError::Input`] for a wrong torque buffer.
    pub fn pose_jacobian_gravity_into(
        &self,
        q: &[f64],
        jacobian: &mut Jacobian<PoseTangent>,
        tau_g: &mut [f64],
    ) -> Result<Pose, KinematicsError> {
        self.check_configuration(q)?;
        self.check_torque_buffer(tau_g)?;
        let n = self.dof();
        jacobian.resize(6, n);
        Ok(with_scratch(n, |buf: &mut [[f64; 9]]| {
            let tip = self.frames_into(q, buf);
            self.tangent_columns(buf, &tip, jacobian.data_mut(), n, 0);
            self.torques_from(buf, &tip, None, tau_g);
            Pose::from_transform(&tip)
        }))
    }

    /// One sweep storing, per moving joint, its axis z_i and origin p_i (base
    /// frame) and the world first moment m_i c_i of its body; returns the tip
    /// frame.
    #[inline(always)]
    fn frames_into(&self, q: &[f64], buf: &mut [[f64; 9]]) -> Transform {
        let last = self.sweep(q, |i, f| {
            let r = &f.rotation;
            let b = &self.bodies[i];
            let h = riepbd_manifold_core::rotation::mat3_vec(r, &b.first_moment);
            let p = &f.translation;
            buf[i] = [
                r[2],
                r[5],
                r[8],
                p[0],
                p[1],
                p[2],
                h[0] + b.mass * p[0],
                h[1] + b.mass * p[1],
                h[2] + b.mass * p[2],
            ];
        });
        last.then(&self.tip_offset)
    }

    /// The tangent Jacobian's columns from the stored axes and origins.
    #[inline(always)]
    fn tangent_columns(
        &self,
        buf: &[[f64; 9]],
        tip: &Transform,
        d: &mut [f64],
        stride: usize,
        col: usize,
    ) {
        let p = tip.translation;
        let r = &tip.rotation;
        for (i, a) in buf.iter().enumerate() {
            let z = [a[0], a[1], a[2]];
            let (v, w) = if self.prismatic[i] {
                (z, [0.0; 3])
            } else {
                (cross(&z, &[p[0] - a[3], p[1] - a[4], p[2] - a[5]]), z)
            };
            // ½ Rᵀ ω: the body-frame half angular velocity.
            let b = [
                0.5 * (r[0] * w[0] + r[3] * w[1] + r[6] * w[2]),
                0.5 * (r[1] * w[0] + r[4] * w[1] + r[7] * w[2]),
                0.5 * (r[2] * w[0] + r[5] * w[1] + r[8] * w[2]),
            ];
            let c = col + i;
            d[c] = v[0];
            d[stride + c] = v[1];
            d[2 * stride + c] = v[2];
            d[3 * stride + c] = b[0];
            d[4 * stride + c] = b[1];
            d[5 * stride + c] = b[2];
        }
    }

    fn check_torque_buffer(&self, tau: &[f64]) -> Result<(), KinematicsError> {
        InputError::check_len(|| "joint torques".into(), self.dof(), tau.len())?;
        Ok(())
    }

    /// The gravitational potential energy V(q) = −Σ m_l gᵀ c_l(q) of the
    /// links moving with the chain (J), up to a constant.
    ///
    /// # Errors
    /// As [`Chain::fk`].
    pub fn potential_energy(&self, q: &[f64]) -> Result<f64, KinematicsError> {
        self.check_configuration(q)?;
        let g = self.gravity;
        let mut v = 0.0;
        self.sweep(q, |i, f| {
            let h =
                riepbd_manifold_core::rotation::mat3_vec(&f.rotation, &self.bodies[i].first_moment);
            let m = self.bodies[i].mass;
            for k in 0..3 {
                v -= g[k] * (h[k] + m * f.translation[k]);
            }
        });
        Ok(v)
    }

    /// The gravity torques τ_g(q) = ∂V/∂q, the joint torques that hold the
    /// chain still against gravity (the τ_g of thesis eq. 3.10), from the URDF
    /// inertials: τ_g,i = −z_iᵀ ((H_i − M_i p_i) × g) for a revolute joint and
    /// −M_i gᵀ z_i for a prismatic one, with M_i and H_i the mass and first
    /// moment (world frame) of everything beyond joint i. One forward and one
    /// backward pass, O(n).
    ///
    /// # Errors
    /// As [`Chain::fk`].
    pub fn gravity_torques(&self, q: &[f64]) -> Result<JointTorques, KinematicsError> {
        let mut tau = vec![0.0; self.dof()];
        self.gravity_torques_into(q, &mut tau)?;
        Ok(JointTorques(tau))
    }

    /// [`Chain::gravity_torques`] into a buffer of [`Chain::dof`] numbers.
    ///
    /// # Errors
    /// As [`Chain::fk`], and [`KinematicsError::Input`] for a wrong buffer.
    pub fn gravity_torques_into(&self, q: &[f64], tau: &mut [f64]) -> Result<(), KinematicsError> {
        self.torques_into(q, |_| None, tau).map(|_| ())
    }

    /// One pass for τ = τ_g(q) + J(q)ᵀ w, with the tip wrench w (base frame)
    /// chosen from the tip frame by `wrench` (`None`: gravity alone). Jᵀ w is
    /// accumulated without forming J: column i contributes
    /// z_iᵀ ((p_tip − p_i) × f + m) for a revolute joint and z_iᵀ f for a
    /// prismatic one. Returns the tip frame.
    fn torques_into(
        &self,
        q: &[f64],
        wrench: impl FnOnce(&Transform) -> Option<Wrench>,
        tau: &mut [f64],
    ) -> Result<Transform, KinematicsError> {
        self.check_configuration(q)?;
        self.check_torque_buffer(tau)?;
        Ok(with_scratch(self.dof(), |buf: &mut [[f64; 9]]| {
            let tip = self.frames_into(q, buf);
            let w = wrench(&tip);
            self.torques_from(buf, &tip, w.as_ref(), tau);
            tip
        }))
    }

    /// The backward pass: τ_i = z_iᵀ (g × (H_i − M_i p_i)) (revolute) or
    /// −M_i gᵀ z_i (prismatic), plus the wrench's Jᵀ w.
    #[inline(always)]
    fn torques_from(&self, buf: &[[f64; 9]], tip: &Transform, w: Option<&Wrench>, tau: &mut [f64]) {
        let g = &self.gravity;
        let (mut m, mut h) = (0.0, [0.0; 3]);
        for i in (0..self.dof()).rev() {
            let a = &buf[i];
            m += self.bodies[i].mass;
            for k in 0..3 {
                h[k] += a[6 + k];
            }
            let z = [a[0], a[1], a[2]];
            // The gravity part ∂V/∂q_i and the wrench's, as one vector
            // dotted with the axis.
            let mut t = if self.prismatic[i] {
                g.map(|gk| -m * gk)
            } else {
                let r = [h[0] - m * a[3], h[1] - m * a[4], h[2] - m * a[5]];
                cross(g, &r)
            };
            if let Some(w) = w {
                let (f, mo) = (w.force(), w.moment());
                if self.prismatic[i] {
                    t = [t[0] + f[0], t[1] + f[1], t[2] + f[2]];
                } else {
                    let p = &tip.translation;
                    let rf = cross(&[p[0] - a[3], p[1] - a[4], p[2] - a[5]], &f);
                    t = [
                        t[0] + rf[0] + mo[0],
                        t[1] + rf[1] + mo[1],
                        t[2] + rf[2] + mo[2],
                    ];
                }
            }
            tau[i] = z[0] * t[0] + z[1] * t[1] + z[2] * t[2];
        }
    }

    /// The task-space torque of thesis eq. (3.10), τ = τ_g(q) + J_T(q)ᵀ u,
    /// for a force u in the tangent coordinates of R³ × Quat at the current
    /// tip pose (the output of a tangent-space controller; β = ω_body / 2).
    /// Computed in one pass as τ_g + Jᵀ w with the equivalent wrench
    /// w = (u_p, ½ R u_β) (see [`TangentForce::to_wrench`]).
    ///
    /// # Errors
    /// As [`Chain::fk`].
    pub fn task_space_torques(
        &self,
        q: &[f64],
        u: &TangentForce,
    ) -> Result<JointTorques, KinematicsError> {
        let mut tau = vec![0.0; self.dof()];
        self.task_space_torques_into(q, u, &mut tau)?;
        Ok(JointTorques(tau))
    }

    /// [`Chain::task_space_torques`] into a buffer; returns the tip pose at
    /// which u was applied.
    ///
    /// # Errors
    /// As [`Chain::gravity_torques_into`].
    pub fn task_space_torques_into(
        &self,
        q: &[f64],
        u: &TangentForce,
        tau: &mut [f64],
    ) -> Result<Pose, KinematicsError> {
        let mut pose = Pose::from_transform(&Transform::IDENTITY);
        self.torques_into(
            q,
            |tip| {
                pose = Pose::from_transform(tip);
                Some(u.to_wrench(&pose))
            },
            tau,
        )?;
        Ok(pose)
    }

    /// τ = τ_g(q) + J(q)ᵀ w for a wrench w at the tip in the base frame.
    ///
    /// # Errors
    /// As [`Chain::fk`].
    pub fn wrench_torques(&self, q: &[f64], w: &Wrench) -> Result<JointTorques, KinematicsError> {
        let mut tau = vec![0.0; self.dof()];
        self.torques_into(q, |_| Some(*w), &mut tau)?;
        Ok(JointTorques(tau))
    }
}
