"""Robots: serial chains of URDF models on R^3 x Quat (thesis ch. 3)."""

from __future__ import annotations

import os
from typing import Optional, Union

import numpy as np

from ._riepbd import Chain


class Robot:
    """A serial chain of a robot, from a root link to a tip link.

    Poses are points of R^3 x Quat, (x, y, z, w, qx, qy, qz) with w >= 0;
    Jacobians are (6, dof); torques are (dof,). Built-in models (the URDF
    files embedded in the library): :meth:`wam`, :meth:`schunk`,
    :meth:`baxter`.
    """

    def __init__(self, chain: Chain):
        self._chain = chain

    @classmethod
    def from_urdf(cls, path: Union[str, os.PathLike], root: Optional[str] = None, tip: Optional[str] = None) -> "Robot":
        """The chain of a URDF file from ``root`` (the model's root) to ``tip``
        (the only link no joint continues from, unless named)."""
        return cls(Chain.from_urdf(os.fspath(path), root, tip))

    @classmethod
    def wam(cls) -> "Robot":
        """The 7-DOF Barrett WAM."""
        return cls(Chain.builtin("wam"))

    @classmethod
    def schunk(cls) -> "Robot":
        """The 6-DOF Schunk LWA4P."""
        return cls(Chain.builtin("lwa4p"))

    @classmethod
    def baxter(cls, arm: str = "left") -> "Robot":
        """One 7-DOF arm of Rethink's Baxter, ``"left"`` or ``"right"``."""
        if arm not in ("left", "right"):
            raise ValueError(f'arm is {arm!r}; it must be "left" or "right"')
        return cls(Chain.builtin(f"baxter/{arm}"))

    @property
    def dof(self) -> int:
        return self._chain.dof

    @property
    def name(self) -> str:
        return self._chain.name

    @property
    def joint_names(self):
        return self._chain.joint_names

    @property
    def limits(self):
        """(dof, 2): lower and upper joint limits."""
        return self._chain.limits

    def fk(self, q):
        """The tip pose (7,) at ``q`` (dof,); with ``q`` (m, dof), the poses
        (m, 7), quaternion signs continuous along the rows."""
        q = np.asarray(q, dtype=np.float64)
        if q.ndim == 2:
            return self._chain.poses(q)
        return self._chain.pose(q[None, :])

    def jacobian(self, q):
        """The geometric Jacobian (6, dof): tip linear then angular velocity, base frame."""
        return self._chain.jacobian(_one(q))

    def tangent_jacobian(self, q):
        """The tip pose (7,) and the Jacobian (6, dof) into the tangent space
        of R^3 x Quat there (thesis eq. 2.24)."""
        return self._chain.tangent_jacobian(_one(q))

    def gravity(self, q):
        """The gravity torques (dof,)."""
        return self._chain.gravity(_one(q))

    def torques(self, q, u):
        """tau = tau_g(q) + J_T(q)^T u (thesis eq. 3.10) for a tangent-space
        force ``u`` (6,) at the tip."""
        return self._chain.torques(_one(q), np.asarray(u, dtype=np.float64)[None, :])

    def ik(self, pose, q0=None, covariance=None, best: bool = False):
        """A configuration (dof,) whose tip reaches ``pose`` (7,), from
        ``q0`` (the middle of the joint limits by default), the error
        weighted by the inverse of ``covariance`` (6, 6) in the tangent space
        at the target (e.g. a GMR output covariance; unit weights by
        default). Raises ``KinematicsError`` when no attempt converges,
        unless ``best``. Returns (q, weighted error, converged)."""
        if q0 is None:
            q0 = self.limits.mean(axis=1)
        cov = None if covariance is None else np.asarray(covariance, dtype=np.float64)
        return self._chain.ik(np.asarray(pose, dtype=np.float64).tolist(), _one(q0), cov, bool(best))

    def __repr__(self) -> str:
        return f"Robot({self.name!r}, dof={self.dof})"


def _one(q):
    q = np.asarray(q, dtype=np.float64)
    return q[None, :] if q.ndim == 1 else q
