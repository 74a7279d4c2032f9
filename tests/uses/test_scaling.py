"""Inverse dynamics along trajectories, uniform time scaling and the minimal scaling factor."""

from __future__ import annotations

import numpy as np
import pytest

import robodyn as rd
from robodyn.uses import trajectories as tr

DOWN, UP = np.array([-np.pi / 2, 0.0]), np.array([0.0, np.pi / 2])


@pytest.fixture(scope="module")
def arm():
    return rd.models.planar_2r()


@pytest.fixture(scope="module")
def dyn(arm):
    return rd.dynamics(arm)


@pytest.fixture(scope="module")
def lecture(dyn):
    """The lecture's example: cubic rest to rest from hanging down to link 1 horizontal, link 2 up, T = 0.5 s."""
    return rd.inverse_dynamics_along(dyn, tr.cubic(DOWN, UP, 0.5, samples=401))


def test_the_profile_keeps_its_parts_apart(dyn, lecture):
    traj = lecture.trajectory
    np.testing.assert_allclose(lecture.tau, dyn.inverse_dynamics(traj.q, traj.qd, traj.qdd))
    np.testing.assert_allclose(lecture.gravity, dyn.gravity(traj.q))
    np.testing.assert_allclose(lecture.inertial, np.einsum("nij,nj->ni", dyn.mass_matrix(traj.q), traj.qdd)
                               + dyn.coriolis(traj.q, traj.qd), atol=1e-10)
    assert not lecture.has_friction and not lecture.friction.any()


@pytest.mark.parametrize("k", [0.5, 2.0, 3.7])
def test_scaled_torque_equals_a_new_inverse_dynamics(dyn, lecture, k):
    scaled = rd.scaled_torque(lecture, k)
    again = rd.inverse_dynamics_along(dyn, rd.time_scale(lecture.trajectory, k))
    np.testing.assert_allclose(scaled.t, again.t, atol=1e-15)
    np.testing.assert_allclose(scaled.tau, again.tau, atol=1e-10)
    # the lecture's law (no friction)
    np.testing.assert_allclose(scaled.tau, (lecture.tau - lecture.gravity) / k**2 + lecture.gravity, atol=1e-12)


def test_the_lecture_example_violates_joint_1_and_the_minimal_scaling_fits(dyn, lecture):
    limits = [40.0, 15.0]
    prof = rd.inverse_dynamics_along(dyn, lecture.trajectory, tau_max=limits)
    bad = prof.violations()
    assert bad and {v.joint for v in bad} >= {0}
    assert "joint 1 (joint1) beyond its limit" in str(bad[0])
    s = rd.min_time_scaling(dyn, prof)
    assert s.feasible and s.law == "1/k²" and 1.0 < s.k < 3.0
    # exact: within the limits at k, beyond them just below k
    assert rd.scaled_torque(prof, s.k).within_limits()
    assert not rd.scaled_torque(prof, s.k * (1 - 1e-7)).within_limits()
    # the lecture's closed form: k² = max over samples and joints of a/(±τ_max − g) where positive
    a, g = prof.inertial, prof.gravity
    L = np.array(limits)
    with np.errstate(divide="ignore", invalid="ignore"):
        k2 = np.where(a > 0, a / (L - g), np.where(a < 0, a / (-L - g), 0.0))
    assert s.k == pytest.approx(np.sqrt(k2.max()), rel=1e-12)
    assert rd.scaled_torque(prof, 2.0).within_limits() == (s.k <= 2.0)


def test_no_scaling_fits_when_gravity_alone_exceeds_a_limit(dyn, lecture):
    s = rd.min_time_scaling(dyn, lecture, tau_max=[20.0, 15.0])  # g1 = 29.43 N·m at the end
    assert not s.feasible and s.k == np.inf
    assert "gravity alone" in s.reason and "joint 1" in s.reason
    with pytest.raises(rd.ArgumentError, match="no joint has a torque limit"):
        rd.min_time_scaling(dyn, lecture)


def _brute_force_k(dyn, prof, limits, ks):
    ok = [rd.scaled_torque(prof, k).within_limits() for k in ks]
    return np.array(ok)


@pytest.mark.parametrize("friction", [
    dict(viscous=[3.0, 1.0], coulomb=[[2.0, 1.5], [0.5, 0.5]]),  # quadratic in 1/k
    dict(viscous=[3.0, 1.0], coulomb=[2.0, 0.5], static=[4.0, 1.0], stribeck_velocity=[0.3, 0.3]),  # numeric
])
def test_with_friction_the_scaling_is_exact_too(arm, friction):
    robot = arm.with_friction(**friction)
    dyn = rd.dynamics(robot)
    traj = tr.cubic(DOWN, UP, 0.5, samples=201)
    prof = rd.inverse_dynamics_along(dyn, traj, tau_max=[45.0, 15.0])
    assert prof.has_friction and prof.friction.any()
    for k in (0.7, 2.5):
        again = rd.inverse_dynamics_along(dyn, rd.time_scale(traj, k), tau_max=[45.0, 15.0])
        np.testing.assert_allclose(rd.scaled_torque(prof, k).tau, again.tau, atol=1e-10)
    s = rd.min_time_scaling(dyn, prof)
    assert s.feasible and s.law == ("numeric roots" if "static" in friction else "quadratic in 1/k")
    assert rd.scaled_torque(prof, s.k).within_limits()
    assert not rd.scaled_torque(prof, s.k * (1 - 1e-7)).within_limits()
    # no smaller k fits anywhere (the feasible set of k may have gaps)
    ks = np.linspace(0.05, s.k * (1 - 1e-6), 400)
    assert not _brute_force_k(dyn, prof, None, ks).any()


def test_arguments_are_checked(dyn, lecture):
    with pytest.raises(rd.ArgumentError, match="k .* positive"):
        rd.scaled_torque(lecture, 0.0)
    with pytest.raises(rd.ArgumentError, match="must be a robodyn.Trajectory"):
        rd.inverse_dynamics_along(dyn, np.zeros((10, 2)))
    with pytest.raises(rd.ShapeError, match="3 joints, the model 2"):
        rd.inverse_dynamics_along(dyn, tr.cubic([0.0] * 3, [1.0] * 3, 1.0))
    with pytest.raises(rd.ShapeError, match=r"tau_max must be a scalar or have shape \(2,\)"):
        rd.inverse_dynamics_along(dyn, lecture.trajectory, tau_max=[1.0, 2.0, 3.0])
    with pytest.raises(rd.ArgumentError, match="tau_max must be > 0"):
        rd.inverse_dynamics_along(dyn, lecture.trajectory, tau_max=[-1.0, 2.0])


def test_lugre_friction_along_a_trajectory_and_scaled(arm):
    robot = arm.with_friction(model="lugre", sigma0=[1e4, 1e4], sigma1=[100.0, 100.0], viscous=[0.5, 0.2],
                              coulomb=[2.0, 1.0], static=[3.0, 1.5], stribeck_velocity=[0.05, 0.05])
    dyn = rd.dynamics(robot)
    traj = tr.cubic(DOWN, UP, 1.0, samples=201)
    prof = rd.inverse_dynamics_along(dyn, traj)
    assert prof.z is not None and prof.z.shape == (201, 2)
    np.testing.assert_allclose(prof.tau, dyn.inverse_dynamics(traj.q, traj.qd, traj.qdd, prof.z))
    # in steady sliding the LuGre torque is near the Stribeck curve of the same parameters
    static = rd.dynamics(arm.with_friction(viscous=[0.5, 0.2], coulomb=[2.0, 1.0], static=[3.0, 1.5],
                                           stribeck_velocity=[0.05, 0.05]))
    mid = slice(60, 140)
    np.testing.assert_allclose(prof.friction[mid], static.friction_torque(traj.qd[mid]), atol=0.05)
    # scaling integrates the states anew along the slower motion: equal to a new inverse dynamics
    k = 2.0
    again = rd.inverse_dynamics_along(dyn, rd.time_scale(traj, k))
    np.testing.assert_allclose(rd.scaled_torque(prof, k).tau, again.tau, atol=1e-6)
    with pytest.raises(rd.ArgumentError, match="LuGre friction depends on the history"):
        rd.min_time_scaling(dyn, prof, tau_max=100.0)


def test_elastic_joints_along_a_trajectory():
    model = rd.models.planar_2r_elastic()
    edyn = rd.dynamics(model)
    traj = tr.quintic(DOWN, UP, 1.0, samples=101)
    prof = rd.inverse_dynamics_along(edyn, traj, tau_max=[200.0, 100.0])
    ref = edyn.link_inverse_dynamics(*traj.jet(4))
    np.testing.assert_allclose(prof.tau, ref.tau)
    np.testing.assert_allclose(prof.theta, ref.theta)
    # the 2N inverse dynamics along (q, θ) is (0, τ): a motion of the model
    q2 = np.concatenate([traj.q, ref.theta], axis=1)
    qd2 = np.concatenate([traj.qd, ref.thetad], axis=1)
    qdd2 = np.concatenate([traj.qdd, ref.thetadd], axis=1)
    gen = edyn.inverse_dynamics(q2, qd2, qdd2)
    np.testing.assert_allclose(gen[:, :2], 0.0, atol=1e-8)
    np.testing.assert_allclose(gen[:, 2:], prof.tau, atol=1e-8)
    # links at rest at the ends: the springs hold gravity, K (θ − q) = g(q) (the motors need not be
    # at rest: the quintic's jerk is not zero there, and θ̈ holds it)
    np.testing.assert_allclose((model.stiffness * (prof.theta - traj.q))[[0, -1]], prof.gravity[[0, -1]], atol=1e-8)
    slow = rd.scaled_torque(prof, 2.0)
    np.testing.assert_allclose(slow.tau, rd.inverse_dynamics_along(edyn, rd.time_scale(traj, 2.0)).tau)
    with pytest.raises(rd.ArgumentError, match="elastic joints depend on q⁗"):
        rd.min_time_scaling(edyn, prof)
    with pytest.raises(rd.ArgumentError, match="elastic joints depend on q⁗"):
        rd.min_time_scaling(edyn, prof, tau_max=[300.0, 300.0])
