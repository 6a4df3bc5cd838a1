"""Riccati solvers from Python: residuals and scipy on the same systems."""

import numpy as np
import pytest

import riepbd


def system(n=6, m=2, seed=0):
    rng = np.random.default_rng(seed)
    a = rng.normal(size=(n, n))
    b = rng.normal(size=(n, m))
    c = rng.normal(size=(n, n))
    q = c @ c.T + np.eye(n)
    r = np.diag(rng.uniform(0.5, 2.0, size=m))
    return a, b, q, r


def test_care_solves_its_equation_and_matches_scipy():
    a, b, q, r = system()
    x, k, residual, iterations = riepbd.care(a, b, q, r)
    res = a.T @ x + x @ a - x @ b @ np.linalg.solve(r, b.T) @ x + q
    assert np.linalg.norm(res) < 1e-9 * np.linalg.norm(q)
    np.testing.assert_allclose(k, np.linalg.solve(r, b.T @ x), atol=1e-10)
    assert np.linalg.eigvals(a - b @ k).real.max() < 0
    assert residual < 1e-12 and iterations > 0
    scipy = pytest.importorskip("scipy.linalg")
    np.testing.assert_allclose(x, scipy.solve_continuous_are(a, b, q, r), rtol=1e-9, atol=1e-10)


def test_dare_solves_its_equation_and_matches_scipy():
    a, b, q, r = system(seed=1)
    a = a / (1.2 * np.abs(np.linalg.eigvals(a)).max())
    x, k, residual, _ = riepbd.dare(a, b, q, r)
    g = r + b.T @ x @ b
    res = a.T @ x @ a - x - a.T @ x @ b @ np.linalg.solve(g, b.T @ x @ a) + q
    assert np.linalg.norm(res) < 1e-9 * np.linalg.norm(q)
    np.testing.assert_allclose(k, np.linalg.solve(g, b.T @ x @ a), atol=1e-10)
    assert np.abs(np.linalg.eigvals(a - b @ k)).max() < 1
    scipy = pytest.importorskip("scipy.linalg")
    np.testing.assert_allclose(x, scipy.solve_discrete_are(a, b, q, r), rtol=1e-9, atol=1e-10)


def test_bad_matrices_raise_control_errors():
    a, b, q, r = system()
    with pytest.raises(riepbd.ControlError):
        riepbd.care(a, b, q, -r)
    with pytest.raises(riepbd.ControlError):
        riepbd.care(a, b[:4], q, r)
    # An unstabilisable system: an unstable mode B cannot reach.
    with pytest.raises(riepbd.ControlError):
        riepbd.care(np.diag([1.0, -1.0]), np.array([[0.0], [1.0]]), np.eye(2), np.eye(1))
    assert issubclass(riepbd.ControlError, ValueError)
