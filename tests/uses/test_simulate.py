"""rd.simulate: physics (energy, closed-form error dynamics), the compiled loop against plain
Python loops, batches, methods against each other, controllers, saturation and failures."""

from __future__ import annotations

import dataclasses

import numpy as np
import pytest

import robodyn as rd
from robodyn.errors import ArgumentError, ShapeError, SimulationError


@pytest.fixture(scope="module")
def r2():
    return rd.dynamics(rd.models.planar_2r())


@pytest.fixture(scope="module")
def pend():
    return rd.dynamics(rd.models.pendulum())


def _drift(res):
    E = res.energy
    return np.max(np.abs(E - E[..., :1]), axis=-1) / np.abs(E[..., 0])


def _python_rk4(dyn, x0, tau, dt, n_steps, method="rk4"):
    """A plain Python loop over dyn.forward_dynamics (the reference of the compiled loop)."""
    n = dyn.n
    x = np.array(x0, float)
    xs = [x.copy()]

    def f(x, u):
        return np.concatenate([x[n:], dyn.forward_dynamics(x[:n], x[n:], u)])

    for k in range(n_steps):
        u = tau[k]
        if method == "rk4":
            k1 = f(x, u)
            k2 = f(x + 0.5 * dt * k1, u)
            k3 = f(x + 0.5 * dt * k2, u)
            k4 = f(x + dt * k3, u)
            x = x + dt / 6 * (k1 + 2 * k2 + 2 * k3 + k4)
        else:
            qd = x[n:] + dt * dyn.forward_dynamics(x[:n], x[n:], u)
            x = np.concatenate([x[:n] + dt * qd, qd])
        xs.append(x.copy())
    return np.array(xs)


# ---------------------------------------------------------------------------- physics
def _energy_error(res):
    """``max_t |E(t) − E(0)|``, J."""
    E = res.energy
    return np.max(np.abs(E - E[..., :1]), axis=-1)


def _refinement_ratios(simulate_at, steps):
    """Energy errors at each step of ``steps`` (coarse to fine) and the ratios of neighbours:
    about 2⁴ = 16 per halving when the error is RK4's truncation of a conservative model."""
    errors = np.array([_energy_error(simulate_at(h)) for h in steps])
    return errors, errors[:-1] / errors[1:]


def test_energy_is_conserved_on_the_2r(r2):
    res = rd.simulate(r2, [0.3, 0.2], [0.0, 0.0], 10.0)  # RK4 at 1 kHz, tau = 0, no friction
    assert res.q.shape == (10001, 2) and res.t[-1] == 10.0
    assert res.kinetic_energy.max() > 10.0  # it does move
    assert _drift(res) <= 1e-8  # 9.3e-9 of E(0) = 11.5 J measured; 2.3e-9 of max T = 46.7 J
    assert _energy_error(res) <= 1e-8 * res.kinetic_energy.max()
    # a large (chaotic) swing drifts more at this step: 3e-8 of E(0), measured
    big = rd.simulate(r2, [2.0, 1.0], [0.0, 0.0], 10.0)
    assert 1e-9 < _drift(big) < 1e-7


def test_the_energy_drift_is_rk4_truncation_it_shrinks_as_h4(r2):
    """The drift is the integrator's, not the model's: halving the step divides it by ~16
    (RK4's local error O(h⁵), global O(h⁴)); a model that does not conserve energy — here the
    classic wrong Coriolis term Ṁ q̇ (the −∂T/∂q of Lagrange's equations dropped), applied as
    c_wrong − c = Sᵀ q̇ through a Python controller — keeps its drift whatever the step."""
    steps = (4e-3, 2e-3, 1e-3)
    errors, ratios = _refinement_ratios(lambda h: rd.simulate(r2, [0.3, 0.2], [0.0, 0.0], 10.0, dt=h), steps)
    assert np.all((ratios > 12) & (ratios < 20)), ratios  # 14.9, 15.4 measured
    assert errors[-1] < 2e-7  # 1.1e-7 J at 1 ms over 10 s

    def wrong_coriolis(t, q, qd):  # M q̈ + Ṁ q̇ + g = 0: dE/dt = −½ q̇ᵀ Ṁ q̇ ≠ 0
        return -np.einsum("...ji,...j->...i", r2.coriolis_matrix(q, qd), qd)

    bad_errors, bad_ratios = _refinement_ratios(
        lambda h: rd.simulate(r2, [0.3, 0.2], [0.0, 0.0], 1.0, dt=h, controller=wrong_coriolis, progress=False),
        steps[:2])
    assert bad_errors[-1] > 1.0 and np.all(bad_ratios < 2), (bad_errors, bad_ratios)  # O(1) J, ratio ≈ 1


@pytest.mark.slow
def test_energy_is_conserved_on_a_urdf_arm():
    from tests._peers import erd

    robot = rd.Robot.from_urdf(erd("panda_description/urdf/panda.urdf"), tip="panda_link8")
    q0 = [0.3, -0.5, 0.2, -1.8, 0.1, 1.2, 0.4]
    # without gravity, moving at up to 0.8 rad/s: 5.7e-12 of E(0) measured
    free = rd.simulate(rd.dynamics(robot.with_gravity((0, 0, 0))), q0, [0.5, -0.3, 0.4, 0.2, -0.5, 0.6, 0.8], 10.0,
                       saturate=False)
    assert free.kinetic_energy.max() > 0.1 and _drift(free) <= 1e-8
    # falling from the ready pose under gravity (T up to 88 J, the wrist whipping at up to ~100
    # rad/s): 7.0e-7 of E(0) measured, RK4's truncation: over the first second (before the
    # chaotic falls of different steps part) the error shrinks as h⁴ (ratios 17.6, 15.5, 16.9)
    dyn = rd.dynamics(robot)
    ready = [0.0, -0.785, 0.0, -2.356, 0.0, 1.571, 0.785]
    fall = rd.simulate(dyn, ready, np.zeros(7), 10.0, saturate=False)
    assert fall.kinetic_energy.max() > 10.0 and _drift(fall) <= 2e-6
    _, ratios = _refinement_ratios(lambda h: rd.simulate(dyn, ready, np.zeros(7), 1.0, dt=h, saturate=False),
                                   (1e-3, 5e-4, 2.5e-4, 1.25e-4))
    assert np.all((ratios > 12) & (ratios < 22)), ratios
    # the UR5 falling from a bent pose (T up to 103 J, not chaotic over 10 s): 7.3e-8 of E(0),
    # 4.2e-8 of max T at 1 kHz; ratios 14.2, 15.3 over the whole 10 s
    ur5 = rd.dynamics(rd.Robot.from_urdf(erd("ur_description/urdf/ur5_robot.urdf")))
    bent = [0.0, -1.2, 1.0, -0.5, 0.8, 0.3]
    errors, ratios = _refinement_ratios(lambda h: rd.simulate(ur5, bent, np.zeros(6), 10.0, dt=h, saturate=False),
                                        (2e-3, 1e-3, 5e-4))
    assert np.all((ratios > 12) & (ratios < 20)), ratios
    assert errors[1] < 1e-7 * 103.0


def test_compiled_loop_equals_a_python_rk4_loop(r2):
    rng = np.random.default_rng(1)
    tau = rng.normal(0, 3, (200, 2))
    x0 = np.array([0.4, -0.3, 0.5, 0.2])
    for method in ("rk4", "euler"):
        res = rd.simulate(r2, x0[:2], x0[2:], 0.2, torque=tau, method=method, saturate=False)
        ref = _python_rk4(r2, x0, tau, 1e-3, 200, method)
        np.testing.assert_allclose(np.concatenate([res.q, res.qd], axis=-1), ref, rtol=0, atol=1e-12)
        np.testing.assert_array_equal(res.tau[:-1], tau)
        np.testing.assert_array_equal(res.tau[-1], tau[-1])  # held to t_final
        np.testing.assert_allclose(res.qdd, r2.forward_dynamics(res.q, res.qd, res.tau), atol=1e-12)


def test_batch_equals_single_runs(r2):
    rng = np.random.default_rng(2)
    q0 = rng.uniform(-1, 1, (3, 2))
    tau = rng.normal(0, 2, (3, 100, 2))
    batch = rd.simulate(r2, q0, [0.1, 0.0], 0.1, torque=tau, threads=2)  # qd0 broadcast
    assert batch.q.shape == (3, 101, 2) and batch.energy.shape == (3, 101)
    for b in range(3):
        one = rd.simulate(r2, q0[b], [0.1, 0.0], 0.1, torque=tau[b])
        for name in ("q", "qd", "qdd", "tau", "kinetic_energy", "potential_energy"):
            # quantities evaluated afterwards in batches (q̈, energies) meet the vector kernels at
            # other block positions than in a single run: equal to the last bits, not bit for bit
            np.testing.assert_allclose(getattr(batch, name)[b], getattr(one, name), rtol=1e-13, atol=1e-13)


def test_methods_agree(pend):
    q0, qd0 = [1.0], [0.5]
    rk4 = rd.simulate(pend, q0, qd0, 1.0, dt=1e-3)
    for method, tol in (("rk45", 1e-6), ("dop853", 1e-6), ("radau", 1e-6), ("bdf", 1e-4), ("euler", 1e-2)):
        other = rd.simulate(pend, q0, qd0, 1.0, dt=1e-3, method=method)
        assert other.q.shape == rk4.q.shape
        err = np.max(np.abs(other.q - rk4.q))
        assert err < tol, (method, err)
        if method in ("radau", "bdf"):
            assert other.stats.njev[0] >= 1 and other.stats.nlu[0] >= 1
        if method != "euler":
            assert other.stats.nfev[0] > 0
    # on the pendulum (constant M) the semi-implicit Euler is symplectic: energy bounded (no secular drift)
    eu = rd.simulate(pend, q0, qd0, 20.0, dt=1e-3, method="euler")
    assert np.max(np.abs(eu.energy - eu.energy[0])) < 1e-2 * abs(eu.energy[0])


# ---------------------------------------------------------------------------- controllers
def test_pd_gravity_reaches_the_set_point(r2):
    q_ref = np.array([0.8, -0.4])
    ctrl = rd.controllers.PDGravity(60.0, [15.0, 10.0], q_ref=q_ref)
    res = rd.simulate(r2, [0.0, 0.0], [0.0, 0.0], 8.0, controller=ctrl)
    np.testing.assert_allclose(res.q[0], 0.0)
    np.testing.assert_allclose(res.q[-1], q_ref, atol=1e-5)  # 1.7e-6 left after 8 s (the slow mode)
    np.testing.assert_allclose(res.qd[-1], 0.0, atol=1e-5)
    err = np.linalg.norm(res.q - q_ref, axis=-1)
    assert err[4000] < 1e-2 * err[0] and err[-1] < 1e-2 * err[4000]
    # recorded torques are the law at the samples
    e = q_ref - res.q
    np.testing.assert_allclose(res.tau, 60.0 * e - [15.0, 10.0] * res.qd + r2.gravity(res.q), atol=1e-9)
    # PD without gravity compensation stops short of the set-point (steady error g/kp)
    pd = rd.simulate(r2, [0.0, 0.0], [0.0, 0.0], 8.0, controller=rd.controllers.PD(60.0, [15.0, 10.0], q_ref=q_ref))
    np.testing.assert_allclose(60.0 * (q_ref - pd.q[-1]), r2.gravity(pd.q[-1]), atol=1e-6)


def test_python_controller_equals_the_compiled_one(r2):
    kp, kd, q_ref = np.array([40.0, 30.0]), np.array([8.0, 6.0]), np.array([0.5, 0.3])
    seen = []

    def law(t, q, qd):
        seen.append(q.shape)
        return kp * (q_ref - q) - kd * qd + r2.gravity(q)

    q0 = np.array([[0.0, 0.0], [0.2, -0.1]])
    for method in ("rk4", "euler"):
        mine = rd.simulate(r2, q0, [0.0, 0.0], 0.3, controller=law, method=method)
        built = rd.simulate(r2, q0, [0.0, 0.0], 0.3, method=method,
                            controller=rd.controllers.PDGravity(kp, kd, q_ref=q_ref))
        np.testing.assert_allclose(mine.q, built.q, atol=1e-12)
        np.testing.assert_allclose(mine.tau, built.tau, atol=1e-9)
        assert not mine.stats.compiled and built.stats.compiled
    assert set(seen) == {(2, 2)}  # the whole batch per call


def test_computed_torque_error_follows_its_closed_form(r2):
    # reference q_r = a sin(w t); error dynamics e'' + kd e' + kp e = 0, critically damped
    w, a = 2.0, np.array([0.5, -0.3])
    tr = np.linspace(0.0, 3.0, 3001)
    ref = (tr, a * np.sin(w * tr)[:, None], a * w * np.cos(w * tr)[:, None], -a * w**2 * np.sin(w * tr)[:, None])
    lam = 5.0
    ctrl = rd.controllers.ComputedTorque(lam**2, 2 * lam, reference=ref)
    e0 = np.array([0.1, -0.05])
    res = rd.simulate(r2, -e0, a * w, 3.0, controller=ctrl)  # e(0) = e0, e'(0) = 0
    e = a * np.sin(w * res.t)[:, None] - res.q
    exact = e0 * ((1 + lam * res.t) * np.exp(-lam * res.t))[:, None]
    np.testing.assert_allclose(e, exact, atol=1e-7)
    assert np.max(np.abs(e[-1])) < 1e-5


def test_saturation_clips_the_torque():
    robot = rd.models.pendulum()
    robot = robot.replace(joints=tuple(dataclasses.replace(j, tau_max=2.0) for j in robot.joints))
    dyn = rd.dynamics(robot)
    res = rd.simulate(dyn, [0.0], [0.0], 0.5, torque=[5.0])
    np.testing.assert_array_equal(res.tau, 2.0)
    free = rd.simulate(dyn, [0.0], [0.0], 0.5, torque=[2.0], saturate=False)
    np.testing.assert_array_equal(res.q, free.q)
    unclipped = rd.simulate(dyn, [0.0], [0.0], 0.5, torque=[5.0], saturate=False)
    np.testing.assert_array_equal(unclipped.tau, 5.0)
    # a controller's torque is clipped in every stage, in the adaptive path too
    ctrl = rd.controllers.PD(100.0, 1.0, q_ref=[1.0])
    for method in ("rk4", "rk45"):
        c = rd.simulate(dyn, [0.0], [0.0], 0.2, controller=ctrl, method=method)
        assert np.max(np.abs(c.tau)) == 2.0


# ---------------------------------------------------------------------------- failures
def test_a_state_that_turns_non_finite_raises(pend, r2):
    tau = np.zeros((2, 100, 2))
    tau[1, 40:] = 1e300  # the velocities overflow the centrifugal terms (q̇² > 1e308)
    with pytest.raises(SimulationError, match=r"run 1 of a batch of shape \(2,\) turned non-finite") as info:
        rd.simulate(r2, [0.1, 0.0], [0.0, 0.0], 0.1, torque=tau)
    err = info.value
    assert err.run == 1 and 0.041 <= err.time < 0.05
    k = len(err.result.t)
    assert err.result.q.shape == (2, k, 2) and np.isfinite(err.result.q).all()
    assert err.result.t[-1] == pytest.approx(err.time - 1e-3) and f"at t = {err.time:g} s" in str(err)
    np.testing.assert_array_equal(err.result.q[0], rd.simulate(r2, [0.1, 0.0], [0.0, 0.0], 0.1).q[:k])
    # a singular model (a joint that moves no mass): the first step fails
    with pytest.warns(rd.DescriptionWarning, match="moves no mass"):
        singular = rd.models.planar_2r(m2=0.0, I2=0.0)
    with pytest.raises(SimulationError, match=r"the run .*non-finite.* at t = 0\.001") as info:
        rd.simulate(rd.dynamics(singular), [0.1, 0.0], [0.0, 0.0], 0.1)
    assert info.value.run is None and info.value.result.q.shape == (1, 2)
    assert np.isnan(info.value.result.qdd).all()  # no finite accelerations at a singular M
    with pytest.raises(SimulationError, match=r"the run could not go on: the solver failed .* at t = 0\.05") as info:
        rd.simulate(r2, [0.1, 0.0], [0.0, 0.0], 0.1, torque=lambda t: [1e300 if t > 0.05 else 0.0, 0.0], method="rk45")
    assert 0.05 < info.value.time < 0.06 and np.isfinite(info.value.result.q).all()


def test_bad_arguments_are_named(pend, r2):
    cases = [
        (dict(method="leapfrog"), ArgumentError, "method must be one of"),
        (dict(rtol=1e-6), ArgumentError, "rtol and atol apply to the adaptive methods"),
        (dict(dt=0.3), ArgumentError, "whole multiple"),
        (dict(dt=-1.0), ArgumentError, "dt must be finite and > 0"),
        (dict(torque=np.zeros((7, 1))), ShapeError, r"torque samples must have 100 rows"),
        (dict(torque=np.zeros(2)), ShapeError, r"an array of shape \(1,\)"),
        (dict(torque=[np.inf]), ArgumentError, "torque holds inf"),
        (dict(torque=[1.0], controller=lambda t, q, qd: q), ArgumentError, "not both"),
        (dict(controller=lambda t, q, qd: np.zeros(3)), ShapeError, r"controller\(t, q, qd\) must return"),
        (dict(controller=rd.controllers.PD([1.0, 2.0], 1.0, q_ref=[0.0])), ShapeError, r"PD: kp must be one number or have shape \(1,\)"),
        (dict(controller=rd.controllers.PD(-1.0, 1.0, q_ref=[0.0])), ArgumentError, r"PD: kp: entry 0 \(joint 1\)"),
        (dict(z0=[0.0]), ArgumentError, "z0 is only for models with extension states"),
        (dict(saturate="yes"), ArgumentError, "saturate must be True or False"),
    ]
    for kwargs, exc, pattern in cases:
        with pytest.raises(exc, match=pattern):
            rd.simulate(pend, [0.1], [0.0], 0.1, dt=kwargs.pop("dt", 1e-3), **kwargs)
    with pytest.raises(ShapeError, match=r"q0 must have shape \(2,\) or \(B, 2\), got \(3,\)"):
        rd.simulate(r2, [0.0, 0.0, 0.0], [0.0, 0.0], 0.1)
    with pytest.raises(ShapeError, match="do not broadcast"):
        rd.simulate(r2, np.zeros((3, 2)), np.zeros((2, 2)), 0.1)
    with pytest.raises(ArgumentError, match="q0 holds nan"):
        rd.simulate(r2, [np.nan, 0.0], [0.0, 0.0], 0.1)
    with pytest.raises(ArgumentError, match="dyn must be the numeric dynamics"):
        rd.simulate(rd.models.pendulum(), [0.0], [0.0], 0.1)
    tr = np.linspace(0, 0.05, 10)
    z = np.zeros((10, 1))
    with pytest.raises(ArgumentError, match=r"reference spans \[0, 0.05\] s; it must cover"):
        rd.simulate(pend, [0.0], [0.0], 0.1, controller=rd.controllers.ComputedTorque(1.0, 1.0, reference=(tr, z, z, z)))


def test_torque_forms_and_progress(pend, capsys):
    n = 50
    const = rd.simulate(pend, [0.2], [0.0], 0.05, torque=[0.7])
    rows = rd.simulate(pend, [0.2], [0.0], 0.05, torque=np.full((n, 1), 0.7))
    fn = rd.simulate(pend, [0.2], [0.0], 0.05, torque=lambda t: [0.7])
    for other in (rows, fn):
        np.testing.assert_array_equal(other.q, const.q)
    rd.simulate(pend, [0.2], [0.0], 0.05, progress=True)
    assert "simulate" in capsys.readouterr().err
    rd.simulate(pend, [0.2], [0.0], 0.05, progress=False)
    assert capsys.readouterr().err == ""


# ---------------------------------------------------------------------------- elastic joints
@pytest.mark.parametrize("name, method", [("planar_2r_elastic", "rk4"), ("flexible_joint", "rk4"),
                                          ("flexible_joint", "radau")])
def test_elastic_models_simulate_stably(name, method):
    model = getattr(rd.models, name)()
    dyn = rd.dynamics(model)
    N = model.n_links
    q0 = np.concatenate([np.full(N, 0.3), np.full(N, 0.25)])  # spring wound up
    options = {"rtol": 1e-6, "atol": 1e-10} if method == "radau" else {}  # 2e-6 drift, measured
    res = rd.simulate(dyn, q0, np.zeros(2 * N), 10.0, method=method, **options)
    assert res.q.shape == (10001, 2 * N) and res.tau.shape == (10001, N)
    assert np.isfinite(res.q).all()
    # measured: RK4 at 1 kHz 8.7e-6 (2R, spring modes near 100 rad/s) and 4.1e-7 of E(0)
    drift = np.max(np.abs(res.energy - res.energy[0])) / abs(res.energy[0])
    assert drift < (2e-5 if method == "rk4" else 1e-5), drift
    # the links and motors did exchange energy (the spring moved)
    assert np.ptp(res.q[:, 0] - res.q[:, N]) > 0.02


def test_adaptive_methods_record_the_applied_torques(pend, r2):
    """The torques on the grid of an adaptive run (one batched evaluation after the solve):
    the held samples, and the controller's law at the recorded states."""
    tau = np.linspace(-1.0, 1.0, 100)[:, None]
    res = rd.simulate(pend, [0.2], [0.0], 0.1, torque=tau, method="rk45")
    np.testing.assert_array_equal(res.tau[:-1], tau)
    np.testing.assert_array_equal(res.tau[-1], tau[-1])
    ctrl = rd.controllers.PDGravity([30.0, 20.0], [5.0, 4.0], q_ref=[0.5, -0.2])
    run = rd.simulate(r2, [0.1, 0.3], [0.0, 0.0], 0.2, controller=ctrl, method="dop853", saturate=False)
    law = [30.0, 20.0] * (np.array([0.5, -0.2]) - run.q) - [5.0, 4.0] * run.qd + r2.gravity(run.q)
    np.testing.assert_allclose(run.tau, law, rtol=1e-12, atol=1e-12)
