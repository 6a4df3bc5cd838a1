"""Riccati equations (the CARE of thesis eq. 3.6 and the DARE)."""

from __future__ import annotations

from typing import NamedTuple

import numpy as np

from . import _riepbd
from ._gmm import _manifold


class Riccati(NamedTuple):
    """The stabilising solution X (n, n), the optimal gain K (m, n) with
    u = -K x, the residual relative to the size of the equation's terms, and
    the iterations of the sign function (CARE) or the doubling (DARE)."""

    X: np.ndarray
    K: np.ndarray
    residual: float
    iterations: int


def care(A, B, Q, R) -> Riccati:
    """Solve A^T X + X A - X B R^-1 B^T X + Q = 0 for its stabilising X
    (scipy's ``solve_continuous_are`` returns X alone)."""
    return Riccati(*_riepbd.solve_riccati("care", A, B, Q, R))


def dare(A, B, Q, R) -> Riccati:
    """Solve A^T X A - X - A^T X B (R + B^T X B)^-1 B^T X A + Q = 0 for its
    stabilising X (scipy's ``solve_discrete_are`` returns X alone)."""
    return Riccati(*_riepbd.solve_riccati("dare", A, B, Q, R))


class LQR:
    """The tangent-space LQR of thesis §3.2: a double integrator
    M v' + C v = u driven towards the set point N(mean, cov) of a manifold,
    state cost Q = blockdiag((cov + r I)^-1, 0) (eq. 3.9), control cost R,
    in the tangent space at the mean; the state of a point p moving with
    velocity v is (Log_mean p, v transported to the mean).

    ``inertia``, ``damping`` and ``control_cost`` are a number (beta I), a
    vector (a diagonal) or a d x d matrix. The target may be a GMR
    prediction: ``LQR(m, means[i], covs[i])``.
    """

    def __init__(self, manifold, mean, cov, *, inertia=1.0, damping=0.0, control_cost=1.0, regularization=1e-3):
        def w(x):
            a = np.asarray(x, dtype=np.float64)
            return float(a) if a.ndim == 0 else a.tolist()


        self.manifold = _manifold(manifold)
        self._lqr = _riepbd.Lqr(
            self.manifold,
            np.asarray(mean, dtype=np.float64).tolist(),
            np.asarray(cov, dtype=np.float64),
            w(inertia),
            w(damping),
            w(control_cost),
            float(regularization),
        )

    @property
    def gain(self) -> np.ndarray:
        """L (d, 2d): u = -L xi."""
        return self._lqr.gain

    @property
    def riccati(self) -> np.ndarray:
        """The CARE solution X (2d, 2d)."""
        return self._lqr.riccati

    def control(self, point, velocity=None) -> np.ndarray:
        """The control u (d,) at ``point`` moving with ``velocity`` (zero by default)."""
        v = np.zeros(self.manifold.dim) if velocity is None else velocity
        return self._lqr.control(np.asarray(point, dtype=np.float64).tolist(), np.asarray(v, dtype=np.float64).tolist())

    def simulate(self, start, velocity=None, rate_hz: float = 100.0, steps: int = 500):
        """The closed loop on the manifold: a dict of ``times`` (n,),
        ``points`` (n, ambient), ``velocities`` (n, d), ``controls`` (n, d),
        ``lyapunov`` (n,), the start included."""
        v = np.zeros(self.manifold.dim) if velocity is None else velocity
        t, p, vel, u, lyap = self._lqr.simulate(
            np.asarray(start, dtype=np.float64).tolist(), np.asarray(v, dtype=np.float64).tolist(), float(rate_hz), int(steps)
        )
        return {"times": t, "points": p, "velocities": vel, "controls": u, "lyapunov": lyap}
