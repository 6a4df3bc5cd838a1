"""Riccati equations (the CARE of thesis eq. 3.6 and the DARE)."""

from __future__ import annotations

from typing import NamedTuple

import numpy as np

from . import _riepbd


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
