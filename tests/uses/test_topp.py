"""Time-optimal path parameterization against the TOPP-RA library and the limits."""

from __future__ import annotations

import numpy as np
import pytest

import robodyn as rd
from robodyn.uses.topp import time_optimal_scaling

toppra = pytest.importorskip("toppra")
from toppra import algorithm as ta_algo  # noqa: E402
from toppra import constraint as ta_con  # noqa: E402
from toppra.constraint import DiscretizationType  # noqa: E402

#: robodyn imposes torque and acceleration limits at both ends of every stage: TOPP-RA's scheme
SCHEME = DiscretizationType.Interpolation

WAYPOINTS = np.array([[-np.pi / 2, 0.0], [-0.7, 0.9], [0.0, np.pi / 2]])


@pytest.fixture(scope="module")
def dyn():
    return rd.dynamics(rd.models.planar_2r())


class _Path(toppra.interpolator.AbstractGeometricPath):
    """Our path (a robodyn Trajectory in s) as a TOPP-RA geometric path: the same geometry for both."""

    def __init__(self, traj):
        self.traj = traj

    def __call__(self, s, order=0):
        return self.traj.evaluate(np.clip(s, 0.0, self.traj.duration), order)

    @property
    def dof(self):
        return self.traj.n

    @property
    def path_interval(self):
        return np.array([0.0, self.traj.duration])


def _toppra_time(dyn, path, grid, tau_max=None, qd_max=None, qdd_max=None):
    toppra.setup_logging("WARNING")
    cons = []
    if tau_max is not None:
        L = np.asarray(tau_max, float)
        cons.append(ta_con.JointTorqueConstraint(lambda q, v, a: dyn.inverse_dynamics(q, v, a),
                                                 np.stack([-L, L], 1), np.zeros(dyn.n), discretization_scheme=SCHEME))
    if qd_max is not None:
        V = np.asarray(qd_max, float)
        cons.append(ta_con.JointVelocityConstraint(np.stack([-V, V], 1)))
    if qdd_max is not None:
        A = np.asarray(qdd_max, float)
        cons.append(ta_con.JointAccelerationConstraint(np.stack([-A, A], 1), discretization_scheme=SCHEME))
    inst = ta_algo.TOPPRA(cons, _Path(path), gridpoints=grid, solver_wrapper="seidel")
    return inst.compute_trajectory(0, 0).duration


@pytest.mark.parametrize("limits", [
    dict(tau_max=[40.0, 15.0]),
    dict(tau_max=[40.0, 15.0], qd_max=[3.0, 2.0]),
    dict(tau_max=[60.0, 20.0], qd_max=[4.0, 4.0], qdd_max=[20.0, 15.0]),
    dict(qd_max=[1.0, 1.5], qdd_max=[3.0, 2.0]),
])
def test_same_minimum_time_as_toppra(dyn, limits):
    path = rd.uses.topp._path(WAYPOINTS, 2)
    res = time_optimal_scaling(dyn, WAYPOINTS, grid=200, **limits)
    ref = _toppra_time(dyn, path, res.s, **limits)
    assert res.duration == pytest.approx(ref, rel=5e-3)  # the issue: same time to 0.5 %
    assert res.duration == pytest.approx(ref, rel=1e-6)  # measured: the same algorithm, same grid


def test_the_motion_follows_the_path_from_rest_to_rest_within_the_limits(dyn):
    L = np.array([40.0, 15.0])
    res = time_optimal_scaling(dyn, WAYPOINTS, tau_max=L, grid=200)
    traj = res.trajectory
    path = rd.uses.topp._path(WAYPOINTS, 2)
    np.testing.assert_allclose(traj.evaluate(res.t), path.evaluate(res.s), atol=1e-12)
    np.testing.assert_allclose(traj.evaluate(np.array([0.0, res.duration]), 1), 0.0, atol=1e-9)
    # q̈ is exactly q' s̈ + q'' ṡ² on each stage
    qdd = traj.evaluate(res.t[:-1], 2)
    np.testing.assert_allclose(qdd, path.evaluate(res.s[:-1], 1) * res.sdd[:, None]
                               + path.evaluate(res.s[:-1], 2) * res.sd[:-1, None] ** 2, atol=1e-9)
    # the limits hold at the grid points, and between them within the discretization
    tau = dyn.inverse_dynamics(traj.evaluate(res.t[:-1]), traj.evaluate(res.t[:-1], 1), qdd)
    assert np.all(np.abs(tau) <= L * (1 + 1e-9))
    fine = rd.inverse_dynamics_along(dyn, traj.with_grid(samples=4001), tau_max=L)
    assert np.all(fine.peak() <= L * 1.02)
    # some joint is at its limit at every stage, at its start or its end (time-optimal: bang-bang)
    ends = path.evaluate(res.s[1:], 1) * res.sdd[:, None] + path.evaluate(res.s[1:], 2) * res.sd[1:, None] ** 2
    tau_end = dyn.inverse_dynamics(path.evaluate(res.s[1:]), path.evaluate(res.s[1:], 1) * res.sd[1:, None], ends)
    assert np.all(np.abs(tau_end) <= L * (1 + 1e-9))
    slack = np.minimum(np.min(1 - np.abs(tau) / L, axis=1), np.min(1 - np.abs(tau_end) / L, axis=1))
    assert np.median(slack) < 1e-6
    # faster than the best uniform scaling of any parameterization is not a claim; but of the
    # straight-time parameterization of the same path, the time-optimal one is not slower
    uni = rd.min_time_scaling(dyn, rd.trajectories.spline(np.linspace(0, 1, 3), WAYPOINTS, smooth=4), tau_max=L)
    assert res.duration <= uni.duration


def test_infeasible_and_unbounded_problems_say_why(dyn):
    with pytest.raises(rd.SolverError, match="static torque of joint 1 .* beyond its limit"):
        time_optimal_scaling(dyn, WAYPOINTS, tau_max=[20.0, 15.0])
    with pytest.raises(rd.ArgumentError, match="no limit bounds the speed"):
        time_optimal_scaling(dyn, WAYPOINTS)
    with pytest.raises(rd.ArgumentError, match="viscous or Stribeck"):
        time_optimal_scaling(rd.dynamics(rd.models.planar_2r().with_friction(viscous=1.0)), WAYPOINTS, tau_max=50.0)
    with pytest.raises(rd.ShapeError, match="waypoints have 3 joints"):
        time_optimal_scaling(dyn, np.zeros((3, 3)), tau_max=50.0)
    with pytest.raises(rd.ArgumentError, match="consecutive waypoints must differ"):
        time_optimal_scaling(dyn, np.zeros((3, 2)), tau_max=50.0)


def test_coulomb_friction_is_a_constant_torque_along_the_path():
    arm = rd.models.planar_2r()
    plain = time_optimal_scaling(rd.dynamics(arm), WAYPOINTS, tau_max=[40.0, 15.0])
    rough = time_optimal_scaling(rd.dynamics(arm.with_friction(coulomb=[2.0, 1.0])), WAYPOINTS, tau_max=[40.0, 15.0])
    assert rough.duration > plain.duration
    fine = rd.inverse_dynamics_along(rd.dynamics(arm.with_friction(coulomb=[2.0, 1.0])), rough.trajectory,
                                     tau_max=[40.0, 15.0])
    assert np.all(fine.peak() <= np.array([40.0, 15.0]) * 1.03)


def test_bad_limits_are_robodyn_errors(dyn):
    with pytest.raises(rd.ShapeError, match=r"qd_max must be a scalar or have shape \(2,\)"):
        time_optimal_scaling(dyn, WAYPOINTS, tau_max=50.0, qd_max=[1.0, 2.0, 3.0])
    with pytest.raises(rd.ArgumentError, match=r"qdd_max must be positive numbers \(rad/s² or m/s²\)"):
        time_optimal_scaling(dyn, WAYPOINTS, tau_max=50.0, qdd_max=["a", "b"])
    with pytest.raises(rd.ShapeError, match=r"qd_max must be a scalar or have shape \(2,\)"):
        rd.optimal_motion(dyn, WAYPOINTS[0], WAYPOINTS[-1], tau_max=50.0, qd_max=[1.0, 2.0, 3.0])


@pytest.mark.parametrize("limits", [
    dict(L=[40.0, 15.0], V=[np.inf, np.inf], A=[np.inf, np.inf]),
    dict(L=[60.0, 20.0], V=[4.0, 4.0], A=[20.0, 15.0]),
    dict(L=[np.inf, 25.0], V=[1.0, np.inf], A=[3.0, np.inf]),
])
def test_the_compiled_passes_and_composition_are_the_python_ones_to_the_last_bit(dyn, limits):
    from robodyn.uses import topp

    helper = topp._helper(dyn)
    if helper is None:
        pytest.skip("no compiled kernels")
    path = topp._path(WAYPOINTS, 2)
    s = np.union1d(np.linspace(0.0, path.duration, 151), path.breakpoints)
    q, qs, qss = path._values(s, (0, 1, 2))
    a, b, c = helper.coefficients(q, qs, qss)
    # the one kernel's coefficients are those of the three registry kernels
    M = dyn.mass_matrix(q)
    np.testing.assert_allclose(a, np.einsum("kij,kj->ki", M, qs), rtol=1e-13, atol=1e-13)
    np.testing.assert_allclose(b, np.einsum("kij,kj->ki", M, qss) + dyn.coriolis(q, qs), rtol=1e-13, atol=1e-12)
    np.testing.assert_allclose(c, dyn.gravity(q), rtol=1e-13, atol=1e-13)
    A, B, C = topp._rows(a[:-1], b[:-1], c[:-1], qs[:-1], qss[:-1], *(np.array(limits[k]) for k in "LVA"))
    delta = np.diff(s)
    ours, ref = helper.passes(A, B, C, delta, s), topp._passes_python(A, B, C, delta, s)
    assert all(np.array_equal(x, y) for x, y in zip(ours, ref))
    x, u = ref[2], ref[3]
    assert x[0] == 0.0 and x[-1] == 0.0 and np.all(x[1:-1] > 0.0)
    pp = path.pp
    piece = np.clip(np.searchsorted(pp.x, s[:-1], side="right") - 1, 0, pp.x.size - 2)
    w = (s[:-1] - pp.x[piece], np.sqrt(x[:-1]), 0.5 * u)
    assert np.array_equal(helper.compose(np.ascontiguousarray(pp.c), piece.astype(np.int64), *w),
                          topp._compose_python(pp.c, piece, *w))


def test_casadis_evaluator_gives_the_same_motion(dyn):
    """Without compiled kernels the coefficients come from three kernel calls and the passes run
    in Python: the same minimum time (to rounding) and the same errors."""
    slow = rd.dynamics(rd.models.planar_2r(), backend="casadi")
    for limits in (dict(tau_max=[40.0, 15.0]), dict(tau_max=[60.0, 20.0], qd_max=[4.0, 4.0], qdd_max=[20.0, 15.0])):
        a = time_optimal_scaling(dyn, WAYPOINTS, grid=120, **limits)
        b = time_optimal_scaling(slow, WAYPOINTS, grid=120, **limits)
        assert a.duration == pytest.approx(b.duration, rel=1e-12)
        np.testing.assert_allclose(a.sd, b.sd, rtol=1e-10, atol=1e-12)
        np.testing.assert_allclose(a.trajectory.pp.c, b.trajectory.pp.c, rtol=1e-9, atol=1e-10)
    with pytest.raises(rd.ArgumentError, match="no limit bounds the speed"):
        time_optimal_scaling(slow, WAYPOINTS, grid=20)
