"""Manifolds from Python against closed forms (the Rust test oracles)."""

import pickle

import numpy as np
import pytest

import riepbd


def test_specs_constructors_and_products():
    m = riepbd.Euclidean(1) * riepbd.Euclidean(3) * riepbd.Quaternion()
    assert m.spec == "R1*R3*Quat"
    assert (m.dim, m.ambient_dim) == (7, 8)
    assert m == riepbd.Manifold("R1*R3*Quat")
    flat = riepbd.product(riepbd.Euclidean(1), riepbd.Euclidean(3) * riepbd.Quaternion())
    assert flat == m and flat.parts == ["R^1", "R^3", "Quat"]
    assert riepbd.SPD(3).dim == 6 and riepbd.SPD(3).ambient_dim == 9
    assert riepbd.SO3().dim == 3 and riepbd.Sphere(2).ambient_dim == 3
    tokens = {t for t, _, _ in riepbd.spec_tokens()}
    assert {"R", "S", "Quat", "SO3", "SPD"} <= tokens
    assert pickle.loads(pickle.dumps(m)) == m


def test_euclidean_maps_are_the_closed_forms():
    rng = np.random.default_rng(0)
    m = riepbd.Euclidean(3)
    x, y, v = rng.normal(size=(3, 50, 3))
    np.testing.assert_allclose(m.exp(x, v), x + v, rtol=0, atol=1e-15)
    np.testing.assert_allclose(m.log(x, y), y - x, rtol=0, atol=1e-15)
    np.testing.assert_allclose(m.dist(x, y), np.linalg.norm(y - x, axis=1), rtol=1e-15)
    np.testing.assert_allclose(m.transport(x, y, v), v, rtol=0, atol=0)
    # One row broadcasts against many.
    np.testing.assert_allclose(m.log(x[:1], y), y - x[:1], atol=1e-15)


def test_sphere_distance_is_the_angle_and_exp_inverts_log():
    rng = np.random.default_rng(1)
    m = riepbd.Sphere(2)
    x = rng.normal(size=(40, 3))
    x /= np.linalg.norm(x, axis=1, keepdims=True)
    y = rng.normal(size=(40, 3))
    y /= np.linalg.norm(y, axis=1, keepdims=True)
    angle = np.arccos(np.clip(np.sum(x * y, axis=1), -1, 1))
    np.testing.assert_allclose(m.dist(x, y), angle, atol=1e-12)
    u = m.log(x, y)
    np.testing.assert_allclose(np.linalg.norm(u, axis=1), angle, atol=1e-12)
    np.testing.assert_allclose(m.exp(x, u), y, atol=1e-12)


def test_quaternion_distance_is_half_the_rotation_angle_metric():
    # q and a rotation by theta about z applied to it: Log has norm theta / 2
    # in the tangent coordinates of the unit sphere, or theta in the rotation
    # metric; riepbd measures unit-quaternion geodesics (theta / 2 on S^3,
    # q and -q identified).
    m = riepbd.Quaternion()
    theta = np.linspace(0.1, 3.0, 12)
    q = np.tile([1.0, 0.0, 0.0, 0.0], (12, 1))
    r = np.stack([np.cos(theta / 2), 0 * theta, 0 * theta, np.sin(theta / 2)], axis=1)
    d = m.dist(q, r)
    log = m.log(q, r)
    np.testing.assert_allclose(np.linalg.norm(log, axis=1), d, atol=1e-12)
    np.testing.assert_allclose(m.exp(q, log), r, atol=1e-12)
    # -r is the same orientation.
    np.testing.assert_allclose(m.dist(q, -r), d, atol=1e-12)
    ratio = d / theta
    np.testing.assert_allclose(ratio, ratio[0], atol=1e-12)
    assert ratio[0] in (pytest.approx(0.5), pytest.approx(1.0))


def test_bad_points_and_shapes_raise_riepbd_errors():
    m = riepbd.Quaternion()
    with pytest.raises(riepbd.ManifoldError, match="row 1|1"):
        m.check(np.array([[1.0, 0, 0, 0], [2.0, 0, 0, 0]]))
    with pytest.raises(riepbd.ShapeError, match="columns"):
        m.log(np.ones((2, 3)), np.ones((2, 3)))
    with pytest.raises(riepbd.ShapeError, match="row counts"):
        riepbd.Euclidean(2).log(np.ones((2, 2)), np.ones((3, 2)))
    with pytest.raises(riepbd.ManifoldError):
        riepbd.Manifold("R3*Nope")
    for cls in (riepbd.ManifoldError, riepbd.ShapeError, riepbd.StatsError, riepbd.FileError):
        assert issubclass(cls, riepbd.RiepbdError) and issubclass(cls, ValueError)


def test_lists_other_dtypes_and_strided_views_are_converted():
    m = riepbd.Euclidean(2)
    x = np.arange(12, dtype=np.float64).reshape(6, 2)
    y = x[::-1] * 2.0
    want = m.log(x, y)
    np.testing.assert_array_equal(m.log(x.tolist(), y.tolist()), want)
    np.testing.assert_array_equal(m.log(x.astype(np.float32), y), want)
    wide = np.zeros((6, 4))
    wide[:, ::2] = x
    assert not wide[:, ::2].flags.c_contiguous
    np.testing.assert_array_equal(m.log(wide[:, ::2], y), want)
    np.testing.assert_array_equal(m.log(np.asfortranarray(x), y), want)
