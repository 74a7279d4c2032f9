"""Minimum-time and minimum-energy motion by direct transcription and IPOPT."""

from __future__ import annotations

import numpy as np
import pytest
from scipy.integrate import solve_ivp

import robodyn as rd
from robodyn.uses.optimal import optimal_motion

pytestmark = pytest.mark.ipopt

Q0, QF = np.array([-np.pi / 2, 0.0]), np.array([0.0, np.pi / 2])
LIM = np.array([60.0, 25.0])


@pytest.fixture(scope="module")
def dyn():
    return rd.dynamics(rd.models.planar_2r())


@pytest.fixture(scope="module")
def fastest(dyn):
    return optimal_motion(dyn, Q0, QF, objective="time", tau_max=LIM, grid=20)


def _open_loop(dyn, r, n):
    """Simulate the held torques with an adaptive integrator (independent of the transcription)."""
    h = r.T / (r.t.size - 1)

    def rhs(t, x):
        k = min(int(t / h), r.tau.shape[0] - 1)
        return np.concatenate([x[n:], dyn.forward_dynamics(x[:n], x[n:], r.tau[k])])

    x0 = np.concatenate([r.q[0], r.qd[0]])
    sol = solve_ivp(rhs, (0.0, r.T), x0, rtol=1e-10, atol=1e-12, t_eval=r.t, max_step=h / 4)
    return sol.y.T


def test_minimum_time_reaches_the_goal_at_rest_within_the_bounds(dyn, fastest):
    r = fastest
    assert r.status == "Solve_Succeeded" and r.grid == 40
    np.testing.assert_allclose(r.q[0], Q0, atol=1e-9)
    np.testing.assert_allclose(r.q[-1], QF, atol=1e-9)
    np.testing.assert_allclose(r.qd[[0, -1]], 0.0, atol=1e-9)
    assert np.all(np.abs(r.tau) <= LIM)  # bounds on the held inputs: exact on what is returned
    # the transcription is the motion: simulating its torques open loop lands on the goal
    x = _open_loop(dyn, r, 2)
    np.testing.assert_allclose(x[:, :2], r.q, atol=1e-4)
    # bang-bang: on most intervals some input is at its bound
    at_bound = np.max(np.abs(r.tau) / LIM, axis=1) > 1 - 1e-4
    assert at_bound.mean() > 0.8
    # faster than the cubic uniformly scaled into the bounds (the warm start), and the refinement moved it little
    k = rd.min_time_scaling(dyn, rd.trajectories.cubic(Q0, QF, 1.0), tau_max=LIM).k
    assert r.T < k
    assert abs(r.coarse - r.T) < 0.02 * r.T


def test_minimum_energy_in_a_given_time_beats_the_cubic(dyn, fastest):
    T = 1.5 * fastest.T
    r = optimal_motion(dyn, Q0, QF, objective="energy", T=T, tau_max=LIM, grid=20)
    assert r.T == T and r.status == "Solve_Succeeded"
    np.testing.assert_allclose(r.q[-1], QF, atol=1e-9)
    x = _open_loop(dyn, r, 2)
    np.testing.assert_allclose(x[-1, :2], QF, atol=1e-4)
    cub = rd.inverse_dynamics_along(dyn, rd.trajectories.cubic(Q0, QF, T, samples=2001))
    e_cubic = np.trapezoid(np.sum(cub.tau**2, axis=1), cub.t)
    assert r.energy < e_cubic
    # more time, less energy; the minimum time's energy is larger still
    slower = optimal_motion(dyn, Q0, QF, objective="energy", T=2 * T, tau_max=LIM, grid=20)
    assert slower.energy < r.energy < fastest.energy


@pytest.mark.slow
def test_an_elastic_joint_robot_moves_from_rest_to_rest():
    model = rd.models.planar_2r_elastic()
    edyn = rd.dynamics(model)
    r = optimal_motion(edyn, Q0, QF, objective="energy", T=2.0, tau_max=LIM, grid=10)
    N = 2
    np.testing.assert_allclose(r.q[-1, :N], QF, atol=1e-9)
    # the motors end at the static equilibrium θ = q + K⁻¹ g(q)
    g = edyn.gravity(np.concatenate([QF, QF]))[:N]
    np.testing.assert_allclose(r.q[-1, N:], QF + g / model.stiffness, atol=1e-9)
    assert r.tau.shape == (20, N)


def test_a_flexible_joint_moves_from_rest_to_rest():
    model = rd.models.flexible_joint()
    edyn = rd.dynamics(model)
    r = optimal_motion(edyn, [0.0], [1.0], objective="energy", T=1.0, grid=8, refine=False)
    np.testing.assert_allclose(r.q[-1], [1.0, 1.0 + edyn.gravity([1.0, 1.0])[0] / model.stiffness[0]], atol=1e-9)
    x = _open_loop(edyn, r, 2)
    np.testing.assert_allclose(x[-1, :2], r.q[-1], atol=1e-4)


def test_bad_problems_are_explained(dyn):
    with pytest.raises(rd.ArgumentError, match="minimum time needs a finite torque bound"):
        optimal_motion(dyn, Q0, QF)
    with pytest.raises(rd.ArgumentError, match="needs the duration T"):
        optimal_motion(dyn, Q0, QF, objective="energy", tau_max=LIM)
    with pytest.raises(rd.ArgumentError, match="T is the result"):
        optimal_motion(dyn, Q0, QF, T=1.0, tau_max=LIM)
    with pytest.raises(rd.ArgumentError, match="objective must be"):
        optimal_motion(dyn, Q0, QF, objective="fast", tau_max=LIM)
    with pytest.raises(rd.ShapeError, match=r"q0 must have shape \(2,\)"):
        optimal_motion(dyn, [0.0], QF, tau_max=LIM)
    # gravity at the goal beyond the bound: the goal cannot be a rest
    with pytest.raises(rd.SolverError, match="cannot rest at the goal: .* 29.43 at input 1, beyond its bound 20"):
        optimal_motion(dyn, Q0, QF, objective="energy", T=1.0, tau_max=[20.0, 25.0])
    # too short a time for the bounds: IPOPT cannot converge, and says so
    with pytest.raises(rd.SolverError, match="IPOPT did not converge"):
        optimal_motion(dyn, Q0, QF, objective="energy", T=0.2, tau_max=LIM, grid=8, max_iter=100)


def test_the_result_checks_itself_and_shows_its_structure(fastest):
    assert fastest.open_loop_error < 1e-4
    names = [s[0] for s in fastest.starts]
    assert names[0] == "cubic" and len(names) == 3
    best = min(s[1] for s in fastest.starts if s[1] is not None)
    assert fastest.coarse == pytest.approx(best)
    sat = fastest.saturation()
    assert sat and {i for i, *_ in sat} <= {0, 1}
    for i, a, b, sign in sat:
        assert 0.0 <= a < b <= fastest.T + 1e-12 and sign in (1, -1)


def test_a_grid_too_coarse_for_the_motion_warns_with_the_measured_error(dyn):
    import warnings

    with warnings.catch_warnings():
        warnings.simplefilter("error", rd.AccuracyWarning)  # the default grid passes its check
        optimal_motion(dyn, Q0, QF, objective="time", tau_max=LIM, grid=20)
    with pytest.warns(rd.AccuracyWarning, match=r"leave the returned motion by .*substeps=2 or more") as rec:
        r = optimal_motion(dyn, Q0, QF, objective="time", tau_max=LIM, grid=4, substeps=1, refine=False)
    assert r.open_loop_error > 1e-3
    assert f"{r.open_loop_error:.3g}" in str(rec[0].message)


@pytest.mark.slow
def test_the_time_energy_front_falls_with_time(dyn):
    front = rd.time_energy_front(dyn, Q0, QF, tau_max=LIM, count=3, grid=12, refine=False, substeps=2)
    T = [m.T for m in front]
    E = [m.energy for m in front]
    assert T == sorted(T) and front[0].objective == "time"
    assert all(e1 > e2 for e1, e2 in zip(E[1:], E[2:]))


@pytest.mark.slow
def test_without_gravity_too():
    flat = rd.dynamics(rd.models.planar_2r(gravity=(0.0, 0.0, 0.0)))
    r = optimal_motion(flat, Q0, QF, objective="time", tau_max=LIM, grid=16)
    assert r.open_loop_error < 1e-4
    np.testing.assert_allclose(r.q[-1], QF, atol=1e-9)
    # bang-bang: some input at a bound on most intervals, and each input's bound switches sign
    at_bound = np.max(np.abs(r.tau) / LIM, axis=1) > 1 - 1e-4
    assert at_bound.mean() > 0.8
    assert {sign for _, _, _, sign in r.saturation()} == {1, -1}


def test_the_collocation_converges_to_the_model(dyn):
    """More collocation segments per held input: the held torques simulated open loop follow the
    transcribed motion ever closer (cubic pieces, inverse dynamics at two Gauss points)."""
    errs = [optimal_motion(dyn, Q0, QF, objective="energy", T=1.0, tau_max=LIM, grid=8, substeps=s,
                           refine=False).open_loop_error for s in (1, 2, 4)]
    assert errs[0] > errs[1] > errs[2] and errs[2] < 1e-2 * errs[0], errs


def test_the_problems_are_built_once(dyn, fastest):
    from robodyn.uses import optimal as mod

    built = dict(mod._solvers[dyn])
    again = optimal_motion(dyn, Q0, QF, objective="time", tau_max=LIM, grid=20)
    assert dict(mod._solvers[dyn]) == built  # the starts and the refinement reused them
    assert again.T == pytest.approx(fastest.T, rel=1e-9)


def test_the_robots_own_velocity_limits_are_the_default_bound(dyn, fastest):
    """A robot whose description carries velocity limits (as the UR5's URDF does) moves within
    them when qd_max is not given; the bound is active and costs time."""
    import dataclasses

    base = rd.models.planar_2r()
    V = np.array([4.0, 6.0])
    rows = [dataclasses.replace(row, qd_max=v, tau_max=t) for row, v, t in zip(base.dh, V, LIM)]
    limited = rd.dynamics(rd.Robot.from_dh(rows, gravity=base.gravity, name="planar_2r_limited"))
    r = optimal_motion(limited, Q0, QF, objective="time", grid=20)  # the robot's tau_max and qd_max
    assert np.all(np.abs(r.qd) <= V * (1 + 1e-7))
    assert np.max(np.abs(r.qd) / V) > 0.999  # a velocity bound is active
    assert np.max(np.abs(fastest.qd) / V) > 1.2  # ... where the unbounded motion exceeds it
    assert r.T > fastest.T * 1.01
    assert r.open_loop_error < 1e-4
    same = optimal_motion(limited, Q0, QF, objective="time", tau_max=LIM, qd_max=V, grid=20)
    assert same.T == pytest.approx(r.T, rel=1e-9)


@pytest.mark.parametrize("compiled", [True, False], ids=["compiled", "no compiler"])
@pytest.mark.parametrize("objective", ["time", "energy"])
def test_the_assembled_derivatives_are_the_nlps_own(dyn, objective, compiled, monkeypatch):
    """The constraints' Jacobian and the Lagrangian's Hessian that IPOPT gets (compiled segment
    derivatives summed into place; on CasADi's evaluator without a C compiler) equal CasADi's AD
    of the NLP's own residuals and central differences of them."""
    import casadi as ca

    from robodyn.kernels import build
    from robodyn.uses import optimal as mod

    if not compiled:
        monkeypatch.setattr(build, "compiler", lambda: None)
        dyn = rd.dynamics(rd.models.planar_2r(), backend="casadi")  # its own NLPs, built without the compiler
    elif build.compiler() is None:
        pytest.skip("no C compiler")
    solver = mod._nlp(dyn, 2, 2, 3, 2, objective, 1e-8, 100)
    kinds = [fn.class_name() for fn in mod._segment_functions(dyn, 2, 2)[1:3]]
    assert kinds == (["External"] * 2 if compiled else ["SXFunction"] * 2)
    jac_g, hess = solver.get_function("nlp_jac_g"), solver.get_function("nlp_hess_l")
    nlp = solver.oracle()  # (x, p) -> (f, g) on the residuals' SX graph
    x, p = ca.MX.sym("x", nlp.size1_in(0)), ca.MX.sym("p", nlp.size1_in(1))
    f, g = nlp(x, p)
    lf, lg = ca.MX.sym("lf"), ca.MX.sym("lg", g.numel())
    grad = ca.Function("grad", [x, p, lf, lg], [ca.gradient(lf * f + ca.dot(lg, g), x)])
    ad = ca.Function("ad", [x, p, lf, lg], [ca.jacobian(g, x), ca.hessian(lf * f + ca.dot(lg, g), x)[0]])
    rng = np.random.default_rng(3)
    xv = rng.uniform(0.3, 1.0, x.numel())
    pv = rng.uniform(0.5, 2.0, p.numel())
    lgv = rng.normal(size=g.numel())
    J = np.array(ca.densify(jac_g(xv, pv)[1]))
    H = np.array(ca.densify(hess(xv, pv, 0.7, lgv)))
    assert np.allclose(H, np.triu(H))  # IPOPT's upper triangle
    H = H + np.triu(H, 1).T
    Jad, Had = (np.array(ca.densify(a)) for a in ad(xv, pv, 0.7, lgv))
    np.testing.assert_allclose(J, Jad, rtol=0, atol=1e-10 * np.abs(Jad).max())
    np.testing.assert_allclose(H, Had, rtol=0, atol=1e-10 * np.abs(Had).max())
    eps = 1e-6
    gfun = ca.Function("g", [x, p], [g])
    Jfd = np.empty_like(J)
    Hfd = np.empty_like(H)
    for k in range(xv.size):
        e = np.zeros(xv.size)
        e[k] = eps
        Jfd[:, k] = (np.array(gfun(xv + e, pv)) - np.array(gfun(xv - e, pv))).ravel() / (2 * eps)
        Hfd[:, k] = (np.array(grad(xv + e, pv, 0.7, lgv)) - np.array(grad(xv - e, pv, 0.7, lgv))).ravel() / (2 * eps)
    np.testing.assert_allclose(J, Jfd, rtol=0, atol=1e-6 * np.abs(J).max())
    np.testing.assert_allclose(H, Hfd, rtol=0, atol=1e-6 * np.abs(H).max())


def test_the_warm_started_refinement_lands_on_the_fine_grids_own_optimum(dyn, fastest):
    """The refinement starts from the coarse solution and its multipliers carried to the finer
    grid; solving on that grid from the plain starts finds the same minimum time."""
    # the fixture: 20 intervals of 4 segments (15 ms at most each), refined to 40
    direct = optimal_motion(dyn, Q0, QF, objective="time", tau_max=LIM, grid=40, substeps=4, refine=False)
    assert direct.grid == fastest.grid == 40
    assert fastest.T == pytest.approx(direct.T, rel=1e-6)
    np.testing.assert_allclose(fastest.tau, direct.tau, atol=1e-3 * LIM.max())


def test_a_first_grid_beyond_rescue_is_not_refined_and_says_so(dyn, monkeypatch):
    """When the first grid's open-loop error is beyond what one refinement can correct (above
    1 rad or rad/s; here the threshold is lowered to reach that branch on the 2R), the result is
    the first grid's, with the warning saying the refinement was skipped."""
    from robodyn.uses import optimal as mod

    monkeypatch.setattr(mod, "_HOPELESS", 1e-12)
    monkeypatch.setattr(mod, "OPEN_LOOP_TOL", 1e-12)
    with pytest.warns(rd.AccuracyWarning, match="refinement was skipped: on the first grid of 12 intervals"):
        r = optimal_motion(dyn, Q0, QF, objective="time", tau_max=LIM, grid=12)
    assert r.grid == 12 and r.coarse == r.T
