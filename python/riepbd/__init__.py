"""riepbd: programming by demonstration on Riemannian manifolds.

Positions in R^n, orientations as unit quaternions (w, x, y, z) or rotation
matrices, directions on spheres, stiffness as SPD matrices and products of
these, with statistics that respect each space's curvature: Gaussian mixture
models fitted by Riemannian EM, Gaussian mixture regression, and the model
files of the ``riepbd`` command line; task-parameterized models (TP-GMM)
with synthesis, context inference and recognition; Riccati solvers; robot
chains with kinematics, Jacobians and torques.

>>> import numpy as np, riepbd
>>> m = riepbd.Euclidean(1) * riepbd.Quaternion()
>>> m.spec, m.dim, m.ambient_dim
('R1*Quat', 4, 5)
"""

from ._riepbd import (
    ControlError,
    EmShard,
    FileError,
    InternalError,
    KinematicsError,
    Manifold,
    ManifoldError,
    RiepbdError,
    ShapeError,
    StatsError,
    TpGmmError,
    __version__,
)
from ._control import LQR, Riccati, care, dare
from ._gmm import GMM, GMR, load
from ._robots import Robot
from ._tpgmm import TPGMM, classify
from ._manifolds import SO3, SPD, Euclidean, Quaternion, Sphere, product, spec_tokens

__all__ = [
    "GMM",
    "GMR",
    "LQR",
    "SO3",
    "TPGMM",
    "SPD",
    "ControlError",
    "EmShard",
    "Euclidean",
    "FileError",
    "InternalError",
    "KinematicsError",
    "Manifold",
    "ManifoldError",
    "Quaternion",
    "Riccati",
    "Robot",
    "RiepbdError",
    "ShapeError",
    "Sphere",
    "StatsError",
    "TpGmmError",
    "__version__",
    "care",
    "classify",
    "dare",
    "load",
    "product",
    "spec_tokens",
]
