"""A hostile review of rd.simulate and its controllers: a Python controller whose torque is not
finite must end every method with a SimulationError (not a stall, not SciPy's raw ValueError)."""

from __future__ import annotations

import numpy as np
import pytest

import robodyn as rd
from robodyn.errors import SimulationError


@pytest.fixture(scope="module")
def pend():
    return rd.dynamics(rd.models.pendulum())


@pytest.mark.parametrize("method", ["rk4", "euler", "rk45", "dop853", "radau", "bdf"])
def test_a_controller_that_gives_nan_at_the_start_raises(pend, method):
    """rk45/dop853 looped forever (SciPy's first step from a NaN derivative is NaN) and
    radau/bdf ended in SciPy's 'array must not contain infs or NaNs'."""
    with pytest.raises(SimulationError, match=r"the run got a non-finite torque from the controller at t = 0\.001 s") as info:
        rd.simulate(pend, [0.1], [0.0], 0.01, method=method, controller=lambda t, q, qd: np.full_like(q, np.nan))
    assert info.value.result.q.shape == (1, 1) and info.value.result.q[0, 0] == 0.1


@pytest.mark.parametrize("method", ["rk4", "euler", "rk45", "dop853", "radau", "bdf"])
def test_a_controller_that_turns_nan_mid_run_raises(pend, method):
    """bdf ended in SciPy's raw ValueError."""
    ctrl = lambda t, q, qd: np.full_like(q, np.nan) if t > 0.0055 else -q  # noqa: E731
    with pytest.raises(SimulationError, match="non-finite torque from the controller") as info:
        rd.simulate(pend, [0.1], [0.0], 0.01, method=method, controller=ctrl)
    res = info.value.result
    assert np.isfinite(res.q).all() and res.t[-1] <= 0.006 + 1e-12
    good = rd.simulate(pend, [0.1], [0.0], 0.006, method=method, controller=lambda t, q, qd: -q)
    np.testing.assert_allclose(res.q[:, 0], good.q[:len(res.t), 0], rtol=0, atol=1e-9)


def test_a_long_compiled_run_can_be_interrupted_without_a_progress_bar(pend, monkeypatch):
    """Ctrl-C reaches Python only between calls of the compiled loop: with ``progress=False`` a
    run was one call over all its steps (a 10⁸-step run could not be stopped for minutes). It is
    now split into bounded chunks whatever the bar, and the result is the same bit for bit."""
    from robodyn.uses import simulate as sim

    ref = rd.simulate(pend, [0.3], [0.0], 2.0, progress=True)  # chunked by the bar
    sk = sim._step_kernels(pend, "input")
    calls = []
    real = type(sk).rollout

    def counting(self, *args, **kwargs):
        calls.append(args[7] - args[6])  # k_stop − k_start
        return real(self, *args, **kwargs)

    monkeypatch.setattr(type(sk), "rollout", counting)
    res = rd.simulate(pend, [0.3], [0.0], 2.0, progress=False)
    assert len(calls) >= sim._CHUNKS and sum(calls) == 2000 and max(calls) <= -(-2000 // sim._CHUNKS)
    np.testing.assert_array_equal(res.q, ref.q)
    np.testing.assert_array_equal(res.tau, ref.tau)
    # a KeyboardInterrupt raised between two chunks ends the run (it is not swallowed)
    def interrupting(self, *args, **kwargs):
        if args[6] > 0:
            raise KeyboardInterrupt
        return real(self, *args, **kwargs)

    monkeypatch.setattr(type(sk), "rollout", interrupting)
    with pytest.raises(KeyboardInterrupt):
        rd.simulate(pend, [0.3], [0.0], 2.0, progress=False)


def test_gains_too_stiff_for_an_explicit_step_are_refused():
    """A saturated PD with K_d = 1e4 N·m·s/rad on a 1 kg·m² pendulum at dt = 1 ms (h λ = 10, past
    RK4's 2.78) stayed finite and was wrong: q(1 s) = −0.0048 rad with RK4 and −0.0082 with
    Euler (500 torque sign changes) against −0.00048 with Radau."""
    import dataclasses

    robot = rd.models.pendulum()
    robot = robot.replace(joints=tuple(dataclasses.replace(j, tau_max=20.0) for j in robot.joints))
    dyn = rd.dynamics(robot)
    stiff = rd.controllers.PD(10.0, 1e4, q_ref=[0.5])
    for method in ("rk4", "euler"):
        with pytest.raises(rd.ArgumentError, match=r"too long for the closed loop.*method='radau'"):
            rd.simulate(dyn, [0.0], [0.0], 0.1, method=method, controller=stiff)
    ok = rd.simulate(dyn, [0.0], [0.0], 0.1, method="rk4", dt=1e-4, controller=stiff)
    ref = rd.simulate(dyn, [0.0], [0.0], 0.1, method="radau", dt=1e-4, controller=stiff)
    np.testing.assert_allclose(ok.q, ref.q, atol=1e-7)
