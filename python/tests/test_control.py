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


def test_lqr_gain_is_the_care_of_the_double_integrator_and_it_converges_on_the_sphere():
    scipy = pytest.importorskip("scipy.linalg")
    d = 3
    cov = np.diag([0.04, 0.09, 0.01])
    m_, c_, r_ = np.diag([2.0, 1.0, 0.5]), 0.3 * np.eye(d), np.diag([1.0, 2.0, 0.5])
    lqr = riepbd.LQR("R3", [1.0, -1.0, 0.5], cov, inertia=np.diag(m_), damping=0.3, control_cost=r_, regularization=1e-3)
    minv = np.linalg.inv(m_)
    a = np.block([[np.zeros((d, d)), np.eye(d)], [np.zeros((d, d)), -minv @ c_]])
    b = np.vstack([np.zeros((d, d)), minv])
    q = np.zeros((2 * d, 2 * d))
    q[:d, :d] = np.linalg.inv(cov + 1e-3 * np.eye(d))
    x = scipy.solve_continuous_are(a, b, q, r_)
    np.testing.assert_allclose(lqr.riccati, x, rtol=1e-9, atol=1e-9)
    np.testing.assert_allclose(lqr.gain, np.linalg.solve(r_, b.T @ x), rtol=1e-9, atol=1e-9)
    # u = -L xi with xi = (p - mean, v) on R^3.
    p, v = np.array([0.0, 0.0, 0.0]), np.array([0.1, 0.0, -0.2])
    xi = np.concatenate([p - [1.0, -1.0, 0.5], v])
    np.testing.assert_allclose(lqr.control(p, v), -lqr.gain @ xi, atol=1e-12)
    # On S^2 the closed loop reaches the set point and V decreases.
    s2 = riepbd.LQR(riepbd.Sphere(2), [0.0, 0.0, 1.0], 0.01 * np.eye(2), damping=2.0)
    run = s2.simulate([1.0, 0.0, 0.0], rate_hz=100.0, steps=2000)
    end = run["points"][-1]
    assert riepbd.Sphere(2).dist(end[None], np.array([[0.0, 0.0, 1.0]]))[0] < 1e-3
    np.testing.assert_allclose(np.linalg.norm(run["points"], axis=1), 1.0, atol=1e-12)
    assert run["lyapunov"][-1] < 1e-3 * run["lyapunov"][0]
    with pytest.raises(riepbd.ControlError):
        riepbd.LQR("R3", [0.0, 0.0, 0.0], cov, inertia=-1.0)
