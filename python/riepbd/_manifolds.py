"""Manifold constructors: each returns a :class:`riepbd.Manifold` built from
its spec, so ``Euclidean(3) * Quaternion()`` is ``Manifold("R3*Quat")``."""

from __future__ import annotations

from typing import List, Tuple

from ._riepbd import Manifold
from ._riepbd import spec_tokens as _spec_tokens


def _positive(n: int, what: str) -> int:
    if not isinstance(n, int) or isinstance(n, bool) or n < 1:
        raise ValueError(f"{what}: the dimension must be a positive integer, got {n!r}")
    return n


def Euclidean(n: int) -> Manifold:
    """R^n (points and tangent vectors of n numbers)."""
    return Manifold(f"R{_positive(n, 'Euclidean')}")


def Sphere(n: int) -> Manifold:
    """The unit sphere S^n in R^(n+1) (points of n + 1 numbers, tangent vectors of n)."""
    return Manifold(f"S{_positive(n, 'Sphere')}")


def Quaternion() -> Manifold:
    """Unit quaternions (w, x, y, z) as orientations, q and -q one orientation.

    scipy's ``Rotation.as_quat()`` is (x, y, z, w): reorder with
    ``q[:, [3, 0, 1, 2]]``.
    """
    return Manifold("Quat")


def SO3() -> Manifold:
    """Rotation matrices (9 numbers, row-major; tangent vectors of 3)."""
    return Manifold("SO3")


def SPD(n: int) -> Manifold:
    """n x n symmetric positive definite matrices with the affine-invariant
    metric (n*n numbers, row-major; tangent vectors of n(n+1)/2)."""
    return Manifold(f"SPD{_positive(n, 'SPD')}")


def product(*parts: Manifold) -> Manifold:
    """The product of ``parts`` (``a * b * c`` as a function). Products are
    flat: a product part contributes its own parts, so ``product(Euclidean(1),
    Euclidean(3) * Quaternion())`` is ``R1*R3*Quat``, three parts."""
    if not parts:
        raise ValueError("product: at least one part")
    out = parts[0]
    for p in parts[1:]:
        out = out * p
    return out


def spec_tokens() -> List[Tuple[str, bool, str]]:
    """The spec tokens of the linked manifolds: (token, sized, description);
    a sized token takes a dimension (``R3``), a fixed one does not (``Quat``).
    Manifolds added as Rust plugins appear here and parse by their token."""
    return _spec_tokens()
