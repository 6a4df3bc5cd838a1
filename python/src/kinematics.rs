//! Robots: a serial chain of a URDF model (or a built-in one) with forward
//! kinematics on R³ × Quat, Jacobians, gravity and task-space torques
//! (thesis eq. 3.10).

use std::path::PathBuf;

use numpy::{PyArray1, PyArray2};
use pyo3::prelude::*;
use riepbd::kinematics::ik::{self, IkOptions, IkTarget};
use riepbd::kinematics::{Chain, Pose, Robot, TangentForce, robots};

use crate::arrays::{Rows, matrix, rows, vector};
use crate::errors::{self, guarded};

/// A tip pose (7,) and a Jacobian (6, dof).
type PoseJacobian<'py> = (Bound<'py, PyArray1<f64>>, Bound<'py, PyArray2<f64>>);

/// A serial kinematic chain from a root link to a tip link.
#[pyclass(name = "Chain", module = "riepbd._riepbd", frozen)]
pub(crate) struct PyChain {
    chain: Chain,
}

impl PyChain {
    /// A configuration of `dof` numbers from a (dof,) or (1, dof) array.
    fn configuration(&self, q: &Rows<'_>) -> PyResult<Vec<f64>> {
        let (data, n) = rows(q, Some(self.chain.dof()), "q")?;
        if n != 1 {
            return Err(errors::shape(format!(
                "q has {n} rows; one configuration is needed"
            )));
        }
        Ok(data.into_owned())
    }
}

#[pymethods]
impl PyChain {
    /// A built-in chain: `wam`, `lwa4p`, `baxter/left` or `baxter/right`.
    #[staticmethod]
    fn builtin(name: &str) -> PyResult<Self> {
        let chain = robots::chain(name).map_err(errors::kinematics)?;
        Ok(PyChain { chain })
    }

    /// The chain from link `root` (the model's root by default) to link
    /// `tip` (by default the one link no joint continues from, when there is
    /// one) of the URDF file `path`.
    #[staticmethod]
    #[pyo3(signature = (path, root=None, tip=None))]
    fn from_urdf(path: PathBuf, root: Option<&str>, tip: Option<&str>) -> PyResult<Self> {
        let robot = Robot::from_urdf_file(&path).map_err(errors::kinematics)?;
        let root = root.unwrap_or(&robot.root().name).to_string();
        let tip = match tip {
            Some(t) => t.to_string(),
            None => {
                let leaves: Vec<&str> = robot
                    .links()
                    .iter()
                    .enumerate()
                    .filter(|(i, _)| !robot.joints().iter().any(|j| j.parent == *i))
                    .map(|(_, l)| l.name.as_str())
                    .collect();
                match leaves.as_slice() {
                    [one] => one.to_string(),
                    _ => {
                        return Err(errors::shape(format!(
                            "{}: the model branches into the tips {leaves:?}; name the tip",
                            path.display()
                        )));
                    }
                }
            }
        };
        let chain = robot.chain(&root, &tip).map_err(errors::kinematics)?;
        Ok(PyChain { chain })
    }

    /// The number of moving joints.
    #[getter]
    fn dof(&self) -> usize {
        self.chain.dof()
    }

    /// The robot's name in its URDF.
    #[getter]
    fn name(&self) -> String {
        self.chain.robot_name().to_string()
    }

    /// The moving joints' names, root to tip.
    #[getter]
    fn joint_names(&self) -> Vec<String> {
        self.chain.joint_names().to_vec()
    }

    /// The joint limits (lower, upper), shape (dof, 2).
    #[getter]
    fn limits<'py>(&self, py: Python<'py>) -> PyResult<Bound<'py, PyArray2<f64>>> {
        let data = self
            .chain
            .limits()
            .iter()
            .flat_map(|l| [l.lower, l.upper])
            .collect();
        matrix(py, data, 2)
    }

    /// The tip pose as a point of R³ × Quat: (x, y, z, w, qx, qy, qz), w ≥ 0.
    fn pose<'py>(&self, py: Python<'py>, q: Rows<'py>) -> PyResult<Bound<'py, PyArray1<f64>>> {
        let q = self.configuration(&q)?;
        let pose = self.chain.pose(&q).map_err(errors::kinematics)?;
        Ok(vector(py, pose.to_point().to_vec()))
    }

    /// The tip poses of many configurations `q` (m, dof), shape (m, 7), the
    /// quaternions' signs kept continuous along the rows.
    fn poses<'py>(&self, py: Python<'py>, q: Rows<'py>) -> PyResult<Bound<'py, PyArray2<f64>>> {
        let dof = self.chain.dof();
        let (data, _) = rows(&q, Some(dof), "q")?;
        let data: &[f64] = &data;
        let chain = &self.chain;
        let out = py.detach(|| {
            guarded("forward kinematics", || {
                let poses = chain
                    .poses_along(data.chunks_exact(dof))
                    .map_err(errors::kinematics)?;
                Ok(poses
                    .iter()
                    .flat_map(|p| p.to_point())
                    .collect::<Vec<f64>>())
            })
        })?;
        matrix(py, out, 7)
    }

    /// The geometric Jacobian (6, dof): linear velocity of the tip, then
    /// angular velocity, both in the base frame.
    fn jacobian<'py>(&self, py: Python<'py>, q: Rows<'py>) -> PyResult<Bound<'py, PyArray2<f64>>> {
        let q = self.configuration(&q)?;
        let j = self.chain.jacobian(&q).map_err(errors::kinematics)?;
        matrix(py, j.as_row_major().to_vec(), self.chain.dof())
    }

    /// The tip pose (7,) and the Jacobian (6, dof) into the tangent
    /// coordinates of R³ × Quat there (ṗ, and β̇ = ω_body / 2; thesis eq. 2.24):
    /// the Jacobian of q ↦ Log_{x(q₀)} x(q) at q₀.
    fn tangent_jacobian<'py>(&self, py: Python<'py>, q: Rows<'py>) -> PyResult<PoseJacobian<'py>> {
        let q = self.configuration(&q)?;
        let (pose, j) = self
            .chain
            .tangent_jacobian(&q)
            .map_err(errors::kinematics)?;
        Ok((
            vector(py, pose.to_point().to_vec()),
            matrix(py, j.as_row_major().to_vec(), self.chain.dof())?,
        ))
    }

    /// Covariance-weighted inverse kinematics: a configuration (dof,) whose
    /// tip reaches `pose` (7,) from the start `q0`, the task error weighted by
    /// the inverse of `covariance` (6, 6) in the tangent space at the target
    /// (unit weights by default); with `best`, the closest attempt instead of
    /// an error when none converges. Returns (q, weighted error, converged).
    #[pyo3(signature = (pose, q0, covariance=None, best=false))]
    fn ik<'py>(
        &self,
        py: Python<'py>,
        pose: Vec<f64>,
        q0: Rows<'py>,
        covariance: Option<Rows<'py>>,
        best: bool,
    ) -> PyResult<(Bound<'py, PyArray1<f64>>, f64, bool)> {
        let q0 = self.configuration(&q0)?;
        let target_pose = Pose::from_point(&pose).map_err(errors::kinematics)?;
        let target = match &covariance {
            Some(c) => {
                let (c, _) = rows(c, Some(6), "covariance")?;
                IkTarget::with_covariance(target_pose, &c).map_err(errors::kinematics)?
            }
            None => IkTarget::new(target_pose),
        };
        let chain = &self.chain;
        let solution = py.detach(|| {
            guarded("inverse kinematics", || {
                let opts = IkOptions::default();
                let solved = if best {
                    ik::solve_best(chain, &target, &q0, &opts)
                } else {
                    ik::solve(chain, &target, &q0, &opts)
                };
                solved.map_err(errors::kinematics)
            })
        })?;
        Ok((
            vector(py, solution.q),
            solution.weighted_error,
            solution.converged,
        ))
    }

    /// The gravity torques τ_g(q) (dof,) from the URDF inertials.
    fn gravity<'py>(&self, py: Python<'py>, q: Rows<'py>) -> PyResult<Bound<'py, PyArray1<f64>>> {
        let q = self.configuration(&q)?;
        let tau = self.chain.gravity_torques(&q).map_err(errors::kinematics)?;
        Ok(vector(py, tau.0))
    }

    /// τ = τ_g(q) + J_T(q)ᵀ u (thesis eq. 3.10) for a force `u` (6,) in the
    /// tangent coordinates of R³ × Quat at the tip pose.
    fn torques<'py>(
        &self,
        py: Python<'py>,
        q: Rows<'py>,
        u: Rows<'py>,
    ) -> PyResult<Bound<'py, PyArray1<f64>>> {
        let q = self.configuration(&q)?;
        let (u, _) = rows(&u, Some(6), "u")?;
        let u = TangentForce::from_slice(&u).map_err(errors::kinematics)?;
        let tau = self
            .chain
            .task_space_torques(&q, &u)
            .map_err(errors::kinematics)?;
        Ok(vector(py, tau.0))
    }
}
