"""LuGre dynamic friction: validation, steady state, kernels, derivatives, stick–slip, YAML, show."""

from __future__ import annotations

import casadi as ca
import numpy as np
import pytest
from scipy.integrate import solve_ivp

import robodyn as rd
from robodyn.cli.main import main

# Canudas de Wit, Olsson, Åström, Lischinsky, IEEE TAC 40(3) 1995, Table I
S0, S1, S2, FC, FS, VS = 1e5, np.sqrt(1e5), 0.4, 1.0, 1.5, 1e-3
LUGRE_2R = dict(model="lugre", sigma0=[1e4, 2e3], sigma1=[100.0, 30.0], viscous=[0.1, 0.05], coulomb=[1.0, 0.5],
                static=[1.5, 0.8], stribeck_velocity=[0.05, 0.02])


def block(m=1.0):
    """One prismatic joint, horizontal (no gravity), a 1 kg block: the 1995 paper's system."""
    link = rd.DHLink(a=0.0, alpha=0.0, d=0.0, joint="P", mass=m, com=(0, 0, 0), inertia=np.zeros((3, 3)))
    return rd.Robot.from_dh([link], gravity=(0, 0, 0), name="block").with_friction(
        model="lugre", sigma0=S0, sigma1=S1, viscous=S2, coulomb=FC, static=FS, stribeck_velocity=VS)


def lugre_2r():
    return rd.models.planar_2r().with_friction(**LUGRE_2R)


def reference(qd, z):
    """ż and τ_f of the formulas, in NumPy."""
    p = {k: np.asarray(v, float) for k, v in LUGRE_2R.items() if k != "model"}
    g = p["coulomb"] + (p["static"] - p["coulomb"]) * np.exp(-((qd / p["stribeck_velocity"]) ** 2))
    zd = qd - p["sigma0"] * np.abs(qd) * z / g
    return zd, p["sigma0"] * z + p["sigma1"] * zd + p["viscous"] * qd


# ---------------------------------------------------------------------------- the model and its checks
@pytest.mark.parametrize("changes, message", [
    (dict(sigma0=[0.0, 1e3]), r"joint 'joint1': sigma0, the bristle stiffness σ0, must be positive, got 0"),
    (dict(sigma1=[30.0, 0.0]), r"joint 'joint2': sigma1, the bristle damping σ1, must be positive, got 0"),
    (dict(sigma0=-1.0), r" sigma0: must not be negative, got \[-1.0, -1.0\]"),
    (dict(coulomb=[0.0, 0.5], static=[1.5, 0.8]), r"joint 'joint1': coulomb: F_C must be positive"),
    (dict(coulomb=[[1.0, 0.8], [0.5, 0.5]]), r"joint 'joint1': coulomb: the LuGre model takes one symmetric level"),
    (dict(static=[1.5, 0.4]), r"joint 'joint2': static: F_S 0.4 is below the Coulomb level F_C 0.5"),
    (dict(sigma0=None), r"the LuGre model needs sigma0 \(no default\)"),
    (dict(sigma1=None, coulomb=None), r"the LuGre model needs sigma1, coulomb"),
    (dict(model="dahl"), r"model must be one of 'static', 'lugre', got 'dahl'"),
    (dict(model="static"), r"sigma0 and sigma1 are parameters of the LuGre model; pass model='lugre'"),
    (dict(model="static", sigma1=None), r"sigma0 is a parameter of the LuGre model"),
    (dict(stribeck_velocity=0.0), r"stribeck_velocity: must be positive"),
])
def test_invalid_lugre_parameters_name_robot_joint_and_parameter(changes, message):
    kwargs = {**LUGRE_2R, **changes}
    kwargs = {k: v for k, v in kwargs.items() if v is not None}
    with pytest.raises(rd.DescriptionError, match=r"robot 'planar_2r': friction.*" + message):
        rd.models.planar_2r().with_friction(**kwargs)


def test_the_record_refuses_sigmas_with_the_static_model():
    r = rd.models.planar_2r().with_friction(coulomb=1.0)
    fr = rd.Friction(*(getattr(r.friction, f) for f in ("viscous", "coulomb", "static", "stribeck_velocity")),
                     [5.0, 5.0], [0.0, 0.0])
    with pytest.raises(rd.DescriptionError, match=r"friction sigma0: is a parameter of the LuGre model, but the "
                                                  r"friction model is 'static'"):
        r.replace(friction=fr)


def test_state_layout_fingerprint_and_defaults():
    base = rd.models.planar_2r()
    static = base.with_friction(viscous=0.1, coulomb=1.0, static=1.5, stribeck_velocity=0.05)
    lugre = base.with_friction(model="lugre", sigma0=1e4, sigma1=100, viscous=0.1, coulomb=1.0, static=1.5,
                               stribeck_velocity=0.05)
    assert static.state_layout == base.state_layout == (("q", 2), ("qd", 2))
    assert lugre.state_layout == (("q", 2), ("qd", 2), ("z", 2))
    assert static.friction.model == "static" and lugre.friction.model == "lugre" and lugre.friction.n_z == 2
    assert len({base.fingerprint(), static.fingerprint(), lugre.fingerprint()}) == 3
    # F_S defaults to F_C for LuGre: g(q̇) = F_C, no Stribeck peak
    flat = base.with_friction(model="lugre", sigma0=1e4, sigma1=100, coulomb=[1.0, 0.5])
    np.testing.assert_array_equal(flat.friction.static, [1.0, 0.5])
    np.testing.assert_allclose(rd.lugre_steady_state(flat, [[0.3, -1e-4]]).tau_f, [[1.0, -0.5]], rtol=1e-15)


def test_static_robots_keep_their_kernels():
    static = rd.models.planar_2r().with_friction(coulomb=1.0)
    dyn = rd.dynamics(static, backend="casadi")
    assert type(dyn) is rd.Dynamics and "friction_state_derivative" not in dyn.kernel_names
    assert dyn.function("friction_torque").name_in() == ["qd"]
    assert dyn.function("forward_dynamics").name_in() == ["q", "qd", "tau"]


# ---------------------------------------------------------------------------- steady state
def test_steady_state_is_the_stribeck_curve_both_signs():
    lugre = lugre_2r()
    static = rd.models.planar_2r().with_friction(**{k: v for k, v in LUGRE_2R.items()
                                                    if k not in ("model", "sigma0", "sigma1")})
    v = np.concatenate([-np.logspace(-4, 1, 40)[::-1], [0.0], np.logspace(-4, 1, 40)])
    qd = np.stack([v, 0.7 * v], axis=1)
    ss = rd.lugre_steady_state(lugre, qd)
    # the Stribeck curve of the static model's kernel (StaticFriction's graph, another code path)
    curve = rd.dynamics(static, backend="casadi").friction_torque(qd)
    np.testing.assert_allclose(ss.tau_f, curve, rtol=1e-13, atol=1e-15)
    np.testing.assert_array_equal(ss.z[40], [0.0, 0.0])
    assert np.all(np.sign(ss.z) == np.sign(qd))
    # and the LuGre kernels at z_ss: ż = 0, τ_f = the curve
    dyn = rd.dynamics(lugre, backend="casadi")
    zd = dyn.friction_state_derivative(qd, ss.z)
    np.testing.assert_allclose(zd, 0.0, atol=1e-12 * np.abs(qd).max())
    np.testing.assert_allclose(dyn.friction_torque(qd, ss.z), curve, rtol=1e-12, atol=1e-13)
    with pytest.raises(rd.ArgumentError, match="has no LuGre friction"):
        rd.lugre_steady_state(static, qd)
    with pytest.raises(rd.ArgumentError, match=r"shape \(\.\.\., 2\)"):
        rd.lugre_steady_state(lugre, [0.1, 0.2, 0.3])


# ---------------------------------------------------------------------------- kernels
def test_kernels_against_numpy(rng):
    robot = lugre_2r()
    dyn = rd.dynamics(robot)  # compiled: the three kernels below
    assert isinstance(dyn, rd.StatefulDynamics)
    N = 50
    qd = rng.uniform(-0.3, 0.3, (N, 2))
    qd[0] = 0.0
    z = rng.uniform(-2e-4, 2e-4, (N, 2))
    zd_ref, tau_ref = reference(qd, z)
    np.testing.assert_allclose(dyn.friction_state_derivative(qd, z), zd_ref, rtol=1e-12, atol=1e-15)
    np.testing.assert_allclose(dyn.friction_torque(qd, z), tau_ref, rtol=1e-12, atol=1e-13)
    q, tau = rng.uniform(-np.pi, np.pi, (N, 2)), rng.normal(size=(N, 2))
    qdd = dyn.forward_dynamics(q, qd, tau, z)
    # forward ∘ inverse = identity, inverse = rigid + friction (the casadi evaluator of the same graphs)
    ev = rd.dynamics(robot, backend="casadi")
    np.testing.assert_allclose(ev.inverse_dynamics(q, qd, qdd, z), tau, rtol=1e-10, atol=1e-10)
    np.testing.assert_allclose(ev.inverse_dynamics(q, qd, qdd, z),
                               ev.rigid_inverse_dynamics(q, qd, qdd) + tau_ref, rtol=1e-12, atol=1e-12)
    np.testing.assert_allclose(ev.motor_inverse_dynamics(q, qd, qdd, z), tau, rtol=1e-10, atol=1e-10)
    with pytest.raises(rd.ShapeError):
        dyn.friction_torque(qd, z[:, :1])
    with pytest.raises(TypeError):
        dyn.forward_dynamics(q, qd, tau)  # z is required


def test_derivatives_by_central_differences(rng):
    dyn = rd.dynamics(lugre_2r(), backend="casadi")
    q, qdd, tau = rng.uniform(-1, 1, 2), rng.normal(size=2), rng.normal(size=2)
    qd = np.array([0.04, -0.03])  # near v_s: the Stribeck term matters
    z = np.array([6e-5, -1e-4])
    h = 1e-6
    I = np.eye(2)

    def fd(f, x):
        return np.stack([(f(x + h * e) - f(x - h * e)) / (2 * h) for e in I], axis=-1)

    d = dyn.inverse_dynamics_derivatives(q, qd, qdd, z)
    np.testing.assert_allclose(d.dtau_dqd, fd(lambda v: dyn.inverse_dynamics(q, v, qdd, z), qd), rtol=1e-7, atol=1e-6)
    np.testing.assert_allclose(d.dtau_dq, fd(lambda p: dyn.inverse_dynamics(p, qd, qdd, z), q), rtol=1e-7, atol=1e-6)
    f = dyn.forward_dynamics_derivatives(q, qd, tau, z)
    np.testing.assert_allclose(f.dqdd_dqd, fd(lambda v: dyn.forward_dynamics(q, v, tau, z), qd), rtol=1e-6, atol=1e-5)
    np.testing.assert_allclose(f.dqdd_dq, fd(lambda p: dyn.forward_dynamics(p, qd, tau, z), q), rtol=1e-6, atol=1e-5)
    # ∂ż/∂(q̇, z) and ∂τ_f/∂z by AD of the kernel graphs (what the implicit integrators use)
    v, zs = ca.SX.sym("qd", 2), ca.SX.sym("z", 2)
    zd_fn, tf_fn = dyn.function("friction_state_derivative"), dyn.function("friction_torque")
    J = ca.Function("J", [v, zs], [ca.jacobian(zd_fn(v, zs), ca.vertcat(v, zs)), ca.jacobian(tf_fn(v, zs), zs)])
    Jzd, Jtz = (np.asarray(a) for a in J(qd, z))
    hz = 1e-10
    np.testing.assert_allclose(Jzd[:, :2], fd(lambda x: dyn.friction_state_derivative(x, z), qd), rtol=1e-7, atol=1e-7)
    num_z = np.stack([(dyn.friction_state_derivative(qd, z + hz * e) - dyn.friction_state_derivative(qd, z - hz * e))
                      / (2 * hz) for e in I], axis=-1)
    np.testing.assert_allclose(Jzd[:, 2:], num_z, rtol=1e-6)
    num_tz = np.stack([(dyn.friction_torque(qd, z + hz * e) - dyn.friction_torque(qd, z - hz * e)) / (2 * hz)
                       for e in I], axis=-1)
    np.testing.assert_allclose(Jtz, num_tz, rtol=1e-6)


# ---------------------------------------------------------------------------- along a motion
def test_friction_states_along_constant_velocity_has_the_exact_exponential():
    robot = lugre_2r()
    dyn = rd.dynamics(robot, backend="casadi")
    t = np.linspace(0.0, 0.01, 21)
    v = np.array([0.2, -0.1])
    res = rd.friction_states_along(dyn, t, np.tile(v, (21, 1)), z0=np.zeros(2))
    ss = rd.lugre_steady_state(robot, v)
    a = np.asarray(LUGRE_2R["sigma0"]) * np.abs(v) / np.abs(ss.tau_f - np.asarray(LUGRE_2R["viscous"]) * v)
    exact = ss.z * (1.0 - np.exp(-a * t[:, None]))  # ż = v − a z from z = 0
    np.testing.assert_allclose(res.z, exact, rtol=1e-5, atol=1e-10)
    np.testing.assert_allclose(res.tau_f, reference(np.tile(v, (21, 1)), res.z)[1], rtol=1e-12)
    # from the steady state (default z0) it stays there
    res = rd.friction_states_along(dyn, t, np.tile(v, (21, 1)))
    np.testing.assert_allclose(res.z, np.tile(ss.z, (21, 1)), rtol=1e-8)
    np.testing.assert_allclose(res.tau_f, np.tile(ss.tau_f, (21, 1)), rtol=1e-8)
    with pytest.raises(rd.ArgumentError, match="strictly increasing"):
        rd.friction_states_along(dyn, t[::-1], np.tile(v, (21, 1)))
    with pytest.raises(rd.ShapeError, match=r"qd must have shape \(21, 2\)"):
        rd.friction_states_along(dyn, t, np.zeros((21, 3)))
    with pytest.raises(rd.ArgumentError, match="LuGre friction"):
        rd.friction_states_along(rd.dynamics(rd.models.planar_2r(), backend="casadi"), t, np.zeros((21, 2)))


# ---------------------------------------------------------------------------- the 1995 stick–slip system
def classic_stick_slip_period(k, v_p, m):
    """Period of the classic stick–slip cycle: stick until the spring reaches F_S, slip under the
    kinetic friction F_C + σ2 v until the block stops again (integrated separately, RK45)."""
    def slip(t, u):
        return [u[1], (FS + k * (v_p * t - u[0]) - FC - S2 * u[1]) / m]

    def stops(t, u):
        return u[1]
    stops.terminal, stops.direction = True, -1
    sol = solve_ivp(slip, (0.0, 50.0), [0.0, 1e-12], events=stops, rtol=1e-10, atol=1e-12)
    t_slip, x_slip = sol.t_events[0][0], sol.y_events[0][0][0]
    f_end = FS + k * (v_p * t_slip - x_slip)
    return t_slip + (FS - f_end) / (k * v_p), f_end


def test_stick_slip_limit_cycle_of_canudas_de_wit_1995():
    k, v_p, m = 2.0, 0.1, 1.0
    robot = block(m)
    dyn = rd.dynamics(robot)
    x, t_ = ca.SX.sym("x", 3), ca.SX.sym("t")
    fd, fz = dyn.function("forward_dynamics"), dyn.function("friction_state_derivative")
    f = ca.vertcat(x[1], fd(x[0], x[1], k * (v_p * t_ - x[0]), x[2]), fz(x[1], x[2]))
    jac = ca.Function("stick_slip_jac", [t_, x], [ca.jacobian(f, x)])

    def rhs(t, y):
        tau = np.array([k * (v_p * t - y[0])])
        return [y[1], dyn.forward_dynamics(y[:1], y[1:2], tau, y[2:])[0], dyn.friction_state_derivative(y[1:2], y[2:])[0]]

    T = 21.0
    sol = solve_ivp(rhs, (0.0, T), [0.0, 0.0, 0.0], method="Radau", jac=lambda t, y: np.asarray(jac(t, y)),
                    rtol=1e-7, atol=[1e-9, 1e-9, 1e-11], dense_output=True, max_step=0.01)
    assert sol.success
    t = np.linspace(0.0, T, 210001)
    q, v, z = sol.sol(t)
    spring = k * (v_p * t - q)
    # stable: finite, bristles within F_S/σ0 (a little overshoot), speeds bounded
    assert np.all(np.isfinite(sol.y)) and np.abs(z).max() < 1.1 * FS / S0 and np.abs(v).max() < 1.0
    starts = t[1:][(v[:-1] <= 1e-3) & (v[1:] > 1e-3)]  # slips begin
    assert len(starts) == 3
    periods = np.diff(starts)
    # reference: the classic stick–slip model (static level F_S, kinetic F_C + σ2 v), 6.454 s;
    # LuGre's Stribeck decay and presliding make it 1.4 % shorter (6.363 s): 3 % tolerance
    T_ref, f_end = classic_stick_slip_period(k, v_p, m)
    np.testing.assert_allclose(periods, T_ref, rtol=0.03)
    assert abs(periods[1] - periods[0]) < 1e-3 * periods[0]  # a limit cycle
    for a, b in zip(starts[:-1], starts[1:]):
        cycle = (t > a) & (t < b)
        # breakaway near F_S, sticking again near the classic model's level
        assert spring[cycle].max() == pytest.approx(FS, rel=0.03)
        assert spring[cycle].min() == pytest.approx(f_end, rel=0.06)
        # stick: the block rests (|v| < 1 mm/s) while the spring force rises at k v_p
        stuck = cycle & (np.abs(v) < 1e-4)
        assert stuck.sum() * (t[1] - t[0]) > 2.0
        rate = np.gradient(spring, t)[stuck]
        np.testing.assert_allclose(np.median(rate), k * v_p, rtol=1e-3)


# ---------------------------------------------------------------------------- YAML and show
def test_yaml_round_trip_and_show(tmp_path, capsys):
    robot = lugre_2r()
    text = rd.robot_to_yaml(robot)
    assert "model: lugre" in text
    back = rd.robot_from_yaml(text)
    assert back.friction.model == "lugre" and back.fingerprint() == robot.fingerprint()
    for f in ("sigma0", "sigma1", "viscous", "coulomb", "static", "stribeck_velocity"):
        np.testing.assert_array_equal(getattr(back.friction, f), getattr(robot.friction, f))
    static = rd.models.planar_2r().with_friction(coulomb=1.0)
    assert "model" not in rd.robot_to_yaml(static) and "sigma0" not in rd.robot_to_yaml(static)
    path = tmp_path / "arm.yaml"
    rd.save_yaml(robot, path)
    assert main(["show", str(path)]) == 0
    out = capsys.readouterr().out
    assert ("friction: LuGre (state z, one bristle deflection per joint, rad or m): sigma0 [1e+04, 2000], "
            "sigma1 [100, 30], viscous (sigma2) [0.1, 0.05], coulomb [1, 0.5], static [1.5, 0.8], "
            "Stribeck velocity [0.05, 0.02]") in out
    bad = text.replace("model: lugre", "model: 7")
    with pytest.raises(rd.DescriptionError, match="field 'model' must be a string"):
        rd.robot_from_yaml(bad)
