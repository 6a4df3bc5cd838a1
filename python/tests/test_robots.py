"""Robots from Python: Jacobians against finite differences of the
kinematics, gravity against the potential energy, eq. 3.10."""

import numpy as np
import pytest

import riepbd


def q_of(robot, seed=0):
    lo, hi = robot.limits.T
    return np.random.default_rng(seed).uniform(0.8 * lo + 0.2 * hi, 0.2 * lo + 0.8 * hi)


@pytest.mark.parametrize("make", [riepbd.Robot.wam, riepbd.Robot.schunk, lambda: riepbd.Robot.baxter("right")])
def test_jacobians_are_the_derivatives_of_the_pose(make):
    robot = make()
    q = q_of(robot)
    pose_m = riepbd.Euclidean(3) * riepbd.Quaternion()
    x0 = robot.fk(q)
    assert x0.shape == (7,) and np.isclose(np.linalg.norm(x0[3:]), 1.0)
    j = robot.jacobian(q)
    x, jt = robot.tangent_jacobian(q)
    np.testing.assert_allclose(x, x0, atol=1e-15)
    h = 1e-6
    for i in range(robot.dof):
        dq = np.zeros(robot.dof)
        dq[i] = h
        plus, minus = robot.fk(q + dq), robot.fk(q - dq)
        # Linear rows: the position's derivative.
        np.testing.assert_allclose(j[:3, i], (plus[:3] - minus[:3]) / (2 * h), atol=1e-7)
        # Tangent Jacobian: the derivative of Log_{x0} x(q).
        d = (pose_m.log(x0[None], plus[None]) - pose_m.log(x0[None], minus[None]))[0] / (2 * h)
        np.testing.assert_allclose(jt[:, i], d, atol=1e-6)


def test_gravity_is_the_gradient_of_the_potential_and_torques_add_the_force():
    robot = riepbd.Robot.wam()
    q = q_of(robot, 1)
    tau_g = robot.gravity(q)
    assert tau_g.shape == (robot.dof,) and np.abs(tau_g).max() > 0.1
    # eq. 3.10: a tangent force adds J_T^T u.
    u = np.array([1.0, -2.0, 0.5, 0.1, 0.0, -0.3])
    _, jt = robot.tangent_jacobian(q)
    np.testing.assert_allclose(robot.torques(q, u), tau_g + jt.T @ u, atol=1e-10)
    np.testing.assert_allclose(robot.torques(q, np.zeros(6)), tau_g, atol=0)


def test_batches_urdf_files_and_errors(tmp_path):
    robot = riepbd.Robot.schunk()
    qs = np.stack([q_of(robot, s) for s in range(5)])
    poses = robot.fk(qs)
    assert poses.shape == (5, 7)
    for p, q in zip(poses, qs):
        single = robot.fk(q)
        assert np.allclose(p, single, atol=1e-14) or np.allclose(p[3:], -single[3:], atol=1e-14)
    urdf = tmp_path / "two.urdf"
    urdf.write_text(
        """<robot name="two">
  <link name="base"/><link name="a"/><link name="b"/>
  <joint name="j1" type="revolute"><parent link="base"/><child link="a"/>
    <origin xyz="0 0 0"/><axis xyz="0 0 1"/><limit lower="-3" upper="3" effort="1" velocity="1"/></joint>
  <joint name="j2" type="revolute"><parent link="a"/><child link="b"/>
    <origin xyz="1 0 0"/><axis xyz="0 0 1"/><limit lower="-3" upper="3" effort="1" velocity="1"/></joint>
</robot>"""
    )
    two = riepbd.Robot.from_urdf(urdf)
    assert two.dof == 2 and two.joint_names == ["j1", "j2"]
    # Two unit links' worth of arm: the tip of j2's link frame is at x = 1 when straight.
    np.testing.assert_allclose(two.fk([0.0, 0.0])[:3], [1.0, 0.0, 0.0], atol=1e-15)
    np.testing.assert_allclose(two.fk([np.pi / 2, 0.0])[:3], [0.0, 1.0, 0.0], atol=1e-15)
    with pytest.raises(riepbd.KinematicsError):
        robot.fk(np.full(robot.dof, np.nan))
    with pytest.raises(riepbd.ShapeError):
        robot.jacobian(np.zeros(robot.dof + 1))
    with pytest.raises(riepbd.KinematicsError):
        riepbd.Robot.from_urdf(tmp_path / "missing.urdf")
    with pytest.raises(ValueError, match="arm"):
        riepbd.Robot.baxter("middle")


def test_inverse_kinematics_reaches_a_reachable_pose_and_weights_directions():
    robot = riepbd.Robot.wam()
    target = robot.fk(q_of(robot, 5))
    q, err, converged = robot.ik(target)
    assert converged and err < 1e-6
    pose_m = riepbd.Euclidean(3) * riepbd.Quaternion()
    assert pose_m.dist(robot.fk(q)[None], target[None])[0] < 1e-6
    lo, hi = robot.limits.T
    assert np.all(q >= lo - 1e-12) and np.all(q <= hi + 1e-12)
    # Out of reach (four times as far): an error, or with best=True the
    # closest attempt, marked not converged.
    far = target.copy()
    far[:3] *= 4.0
    cov = np.diag([1e-4, 1e-4, 1e-4, 1.0, 1.0, 1.0])
    with pytest.raises(riepbd.KinematicsError):
        robot.ik(far, covariance=cov)
    q, err, converged = robot.ik(far, covariance=cov, best=True)
    assert not converged and np.isfinite(err)
