"""State equations ẋ = f(x) + G(x) u in the velocity and the momentum form.

Checked against the kernels they are made of (forward dynamics), against each other through
the change of variables p = M(q) q̇ (ṗ = Ṁ q̇ + M q̈, Ṁ by central differences), against
Hamilton's equations (central differences of H(q, p)), and by integrating both forms to the
same motion. Graphs run on CasADi's evaluator except in the one compiled check (2R).
"""

from __future__ import annotations

import re

import casadi as ca
import numpy as np
import pytest

import robodyn as rd
from robodyn.graphs.registry import REGISTRY, _check_rule, size
from robodyn.graphs.terms import Dims

H = 1e-6


def close(a, b, tol=1e-9):
    b = np.asarray(b)
    np.testing.assert_allclose(a, b, rtol=tol, atol=tol * max(1.0, float(np.abs(b).max())))


def rigid_2r():
    """The 2R with coupled motors and viscous + Coulomb friction (all terms of the model)."""
    G = np.array([[50.0, 0.0], [20.0, 40.0]])
    return rd.models.planar_2r().with_motors([2e-4, 3e-4], [50.0, 40.0], coupling=G).with_friction(
        viscous=[0.4, 0.3], coulomb=[0.2, 0.1])


MODELS = {
    "2r + motors + friction": lambda: rigid_2r(),
    "2r elastic": lambda: rd.models.planar_2r_elastic(),
    "2r elastic + damping + motor friction": lambda: rd.ElasticJointRobot(
        rd.models.planar_2r().with_friction(viscous=[0.3, 0.2], coulomb=[0.2, 0.1]), [2000.0, 1000.0], [0.5, 0.2],
        damping=[1.0, 0.5]),
    "parallelogram (closed form)": lambda: rd.models.parallelogram(),
}


@pytest.fixture(scope="module", params=sorted(MODELS))
def dyn(request):
    return rd.dynamics(MODELS[request.param](), backend="casadi")


def random_states(dyn, rng, k=5):
    n, n_u = dyn.terms.dims.n, dyn.terms.dims.n_u
    q = rng.uniform(-1.5, 1.5, size=(k, n))
    qd = rng.choice([-1.0, 1.0], size=(k, n)) * rng.uniform(0.3, 2.0, size=(k, n))  # away from sgn's jump
    u = rng.uniform(-3, 3, size=(k, n_u))
    return q, qd, u


def input_map(dyn):
    n, n_u = dyn.terms.dims.n, dyn.terms.dims.n_u
    return np.eye(n) if n == n_u else np.vstack([np.zeros((n - n_u, n_u)), np.eye(n_u)])


# ---------------------------------------------------------------------------- size rules
def test_size_rules_with_sums():
    dims = Dims(3, 2, 4)
    assert size("2n+n_z", dims) == 10 and size("n+2n_u+n_z", dims) == 11 and size("2n", dims) == 6
    for good in ("2n+n_z", "n+2n_u"):
        _check_rule(good)
    for bad in ("2n+", "+n", "n+m", "n-n_z", "2 n", "n++n_z", "n+1"):
        with pytest.raises(ValueError, match="not a size rule"):
            _check_rule(bad)
    assert REGISTRY["velocity_state_equations"].input_sizes_for(dims) == (10,)
    assert REGISTRY["state_jacobians"].output_shapes_for(dims) == ((10, 10), (10, 2))


# ---------------------------------------------------------------------------- velocity form
def test_velocity_form_is_the_forward_dynamics(dyn, rng):
    q, qd, u = random_states(dyn, rng)
    se = rd.state_equations(dyn)
    x = se.state(q, qd)
    assert x.shape == (5, 2 * dyn.n) and se.layout == (("q", dyn.n), ("qd", dyn.n))
    f, G = se.evaluate(x)
    assert f.shape == (5, 2 * dyn.n) and G.shape == (5, 2 * dyn.n, dyn.terms.dims.n_u)
    close(f[:, : dyn.n], qd, 0)
    close(G[:, : dyn.n], 0 * G[:, : dyn.n], 0)
    close(se(x, u)[:, dyn.n:], dyn.forward_dynamics(q, qd, u), 1e-10)
    close(f[:, dyn.n:], dyn.forward_dynamics(q, qd, np.zeros_like(u)), 1e-10)
    # G's lower block: M⁻¹ B_u
    M = dyn.mass_matrix(q)
    close(G[:, dyn.n:], np.linalg.solve(M, np.broadcast_to(input_map(dyn), M.shape[:1] + input_map(dyn).shape)), 1e-10)


# ---------------------------------------------------------------------------- momentum form
def test_momentum_form_is_the_velocity_form_in_other_variables(dyn, rng):
    """q̇ = M⁻¹ p and ṗ = d(M q̇)/dt = Ṁ q̇ + M q̈ (Ṁ by central differences along q̇)."""
    q, qd, u = random_states(dyn, rng)
    vel, mom = rd.state_equations(dyn), rd.state_equations(dyn, form="momentum")
    assert mom.layout == (("q", dyn.n), ("p", dyn.n))
    xt = mom.state(q, qd)
    M = dyn.mass_matrix(q)
    close(xt[:, dyn.n:], np.einsum("kij,kj->ki", M, qd), 0)
    q_back, qd_back = mom.velocities(xt)
    close(q_back, q, 0)
    close(qd_back, qd, 1e-12)
    rates = mom(xt, u)
    close(rates[:, : dyn.n], qd, 1e-10)
    Mdot = (dyn.mass_matrix(q + H * qd) - dyn.mass_matrix(q - H * qd)) / (2 * H)
    qdd = vel(vel.state(q, qd), u)[:, dyn.n:]
    pdot = np.einsum("kij,kj->ki", Mdot, qd) + np.einsum("kij,kj->ki", M, qdd)
    close(rates[:, dyn.n:], pdot, 1e-7)
    # G̃ = (0; B_u), constant
    G = mom.G(xt)
    close(G, np.broadcast_to(np.vstack([np.zeros_like(input_map(dyn)), input_map(dyn)]), G.shape), 0)


def test_momentum_rate_is_S_transpose_qd_minus_gravity(rng):
    """ṗ = Sᵀ q̇ − g − τ_f + u (Ṁ = S + Sᵀ), with the coriolis_matrix and friction kernels."""
    dyn = rd.dynamics(rigid_2r(), backend="casadi")
    q, qd, u = random_states(dyn, rng)
    mom = rd.state_equations(dyn, form="momentum")
    pdot = mom(mom.state(q, qd), u)[:, 2:]
    S = dyn.coriolis_matrix(q, qd)
    expected = np.einsum("kji,kj->ki", S, qd) - dyn.gravity(q) - dyn.friction_torque(qd) + u
    close(pdot, expected, 1e-10)


def test_momentum_form_follows_hamiltons_equations(rng):
    """Without friction and input: q̇ = ∂H/∂p, ṗ = −∂H/∂q with H(q, p) = ½ pᵀ M⁻¹ p + U(q)
    (central differences of H)."""
    dyn = rd.dynamics(rd.models.planar_2r(), backend="casadi")
    mom = rd.state_equations(dyn, form="momentum")
    q, qd, _ = random_states(dyn, rng, k=1)
    x = mom.state(q[0], qd[0])

    def hamiltonian(xs):
        qs, ps = xs[..., :2], xs[..., 2:]
        return 0.5 * np.einsum("ki,ki->k", ps, np.linalg.solve(dyn.mass_matrix(qs), ps[..., None])[..., 0]) \
            + dyn.potential_energy(qs)

    E = np.eye(4) * H
    grad = (hamiltonian(x + E) - hamiltonian(x - E)) / (2 * H)
    close(mom.f(x), np.concatenate([grad[2:], -grad[:2]]), 1e-7)


def rk4(rates, x0, dt, steps):
    x = x0.copy()
    out = [x]
    for _ in range(steps):
        k1 = rates(x)
        k2 = rates(x + dt / 2 * k1)
        k3 = rates(x + dt / 2 * k2)
        k4 = rates(x + dt * k3)
        x = x + dt / 6 * (k1 + 2 * k2 + 2 * k3 + k4)
        out.append(x)
    return np.array(out)


@pytest.mark.parametrize("name, dt, steps", [("2r + motors + friction", 1e-3, 500), ("2r elastic", 1e-4, 1000)])
def test_both_forms_give_the_same_motion(name, dt, steps):
    """RK4 with a constant input (0.5 s at 1 ms; the stiffer elastic 2R 0.1 s at 0.1 ms): the
    positions of both forms agree to 1e-9 (the two discretizations differ by O(dt⁴)) and the
    momentum run's p maps to its q̇."""
    dyn = rd.dynamics(MODELS[name](), backend="casadi")
    n, n_u = dyn.terms.dims.n, dyn.terms.dims.n_u
    vel, mom = rd.state_equations(dyn), rd.state_equations(dyn, form="momentum")
    q0 = np.linspace(-0.6, 0.4, n)
    qd0 = np.linspace(0.5, -0.8, n)
    u = np.linspace(1.0, -0.5, n_u)
    a = rk4(lambda x: vel(x, u), vel.state(q0, qd0), dt, steps)
    b = rk4(lambda x: mom(x, u), mom.state(q0, qd0), dt, steps)
    assert np.abs(a[-1, :n] - a[0, :n]).max() > 0.05  # it moved
    close(b[:, :n], a[:, :n], 1e-9)
    close(mom.velocities(b[-1])[1], a[-1, n:], 1e-8)


# ---------------------------------------------------------------------------- CasADi functions
def test_casadi_functions_equal_the_kernels(rng):
    dyn = rd.dynamics(rigid_2r(), backend="casadi")
    q, qd, u = random_states(dyn, rng, k=1)
    for form in ("velocity", "momentum"):
        se = rd.state_equations(dyn, form=form)
        x = se.state(q[0], qd[0])
        xdot = se.function("xdot")
        assert xdot.name_in() == ["x", "u"] and xdot.size_out(0) == (4, 1)
        close(np.asarray(xdot(x, u[0])).ravel(), se(x, u[0]), 1e-12)
        close(np.asarray(se.function("f")(x)).ravel(), se.f(x), 1e-12)
        G = se.function("G")
        assert G.size_out(0) == (4, 2)
        close(np.asarray(G(x)), se.G(x), 1e-12)
        assert se.function("xdot") is xdot  # cached
        # usable in AD: the Jacobian of the CasADi function equals that of the kernel
        xs = ca.SX.sym("x", 4)
        us = ca.SX.sym("u", 2)
        jac = ca.Function("j", [xs, us], [ca.jacobian(xdot(xs, us), us)])
        close(np.asarray(jac(x, u[0])), se.G(x), 1e-10)


ALL = ("velocity_state_equations", "momentum_state_equations", "state_jacobians",
       "inverse_dynamics_derivatives", "forward_dynamics_derivatives")


@pytest.mark.parametrize("model, names", [
    (rd.models.planar_2r, ALL[:3]),
    (rd.models.planar_2r_elastic, ("velocity_state_equations", "forward_dynamics_derivatives")),
    pytest.param(rd.models.planar_2r_elastic, ALL, marks=pytest.mark.slow),
], ids=["2r", "2r elastic", "2r elastic all"])
def test_compiled_kernels_equal_casadi(model, names, backend, rng):
    """The state-space kernels of a rigid and an elastic model (the elastic derivative kernels
    included; by default two of the elastic ones, to keep the compile time down), batched and
    single samples."""
    dyn = rd.dynamics(model(), backend=backend)
    ref = rd.dynamics(model(), backend="casadi")
    q, qd, u = random_states(ref, rng)
    qdd = rng.uniform(-3, 3, size=q.shape)
    x = np.hstack([q, qd])
    args = {"velocity_state_equations": (x,), "momentum_state_equations": (x,), "state_jacobians": (x, u),
            "inverse_dynamics_derivatives": (q, qd, qdd), "forward_dynamics_derivatives": (q, qd, u)}
    for name in names:
        a = args[name]
        for r, s in zip(getattr(dyn, name)(*a), getattr(ref, name)(*a)):
            close(r, s, 1e-12)
        for r, s in zip(getattr(dyn, name)(*(v[0] for v in a)), getattr(ref, name)(*a)):
            close(r, s[0], 1e-12)  # unbatched in, unbatched out


# ---------------------------------------------------------------------------- errors
def test_errors():
    dyn = rd.dynamics(rd.models.planar_2r(), backend="casadi")
    with pytest.raises(rd.ArgumentError, match=r"^state_equations: form must be 'velocity' or 'momentum', got 'hamilton'$"):
        rd.state_equations(dyn, form="hamilton")
    with pytest.raises(rd.ArgumentError, match=r"form must be"):
        rd.state_equations(dyn, form=["velocity"])
    with pytest.raises(rd.ArgumentError, match=re.escape("dyn must be the numeric dynamics of a model, "
                                                         "rd.dynamics(model), got Robot (call rd.dynamics(model) first)")):
        rd.state_equations(rd.models.planar_2r())
    se = rd.state_equations(dyn)
    with pytest.raises(rd.ShapeError, match=r"argument 'x' must have shape \(4,\) or \(\.\.\., 4\), got \(3,\)"):
        se.f([0.0, 0.0, 0.0])
    with pytest.raises(rd.ShapeError, match=r"^StateEquations: u must have shape \(2,\) or \(\.\.\., 2\), got \(3,\)$"):
        se(np.zeros(4), np.zeros(3))
    with pytest.raises(rd.ArgumentError, match="the model has no extension states, z must be None"):
        se.state([0, 0], [0, 0], z=[0.0])
    with pytest.raises(rd.ArgumentError, match=r"name must be 'xdot', 'f' or 'G', got 'g'"):
        se.function("g")


def test_models_whose_inputs_are_not_the_generalized_forces_are_refused():
    """n_u ≠ n outside the elastic-joint robot: no silent identity input map (graph and call)."""
    from robodyn.graphs.registry import build_function
    from robodyn.graphs.terms import RigidBodyTerms

    terms = RigidBodyTerms(rd.models.planar_2r())
    terms.dims = Dims(2, 1)
    with pytest.raises(ValueError, match=r"planar_2r: state equations need the inputs to be the n = 2 "
                                         r"generalized forces, but the model has n_u = 1 inputs"):
        build_function(terms, "velocity_state_equations")
    dyn = rd.Dynamics(rd.models.planar_2r(), backend="casadi")  # a private kernel set, not the cached one
    dyn.terms.dims = Dims(2, 1)
    with pytest.raises(rd.ArgumentError, match=r"^state_equations: 'planar_2r' has n_u = 1 inputs for n = 2 coordinates"):
        rd.state_equations(dyn)


def test_lugre_bristle_states_are_part_of_the_state(rng):
    """x = (q, q̇, z) and x̃ = (q, p, z): the ż rows are friction_state_derivative, q̈ the
    forward dynamics at z, ṗ = Ṁ q̇ + M q̈; the state Jacobians equal central differences."""
    robot = rd.models.planar_2r().with_friction(model="lugre", sigma0=1e3, sigma1=30.0, viscous=0.1,
                                                coulomb=[1.0, 0.5], static=[1.5, 0.8], stribeck_velocity=0.2)
    dyn = rd.dynamics(robot, backend="casadi")
    vel, mom = rd.state_equations(dyn), rd.state_equations(dyn, form="momentum")
    assert vel.n_x == 6 and vel.layout == (("q", 2), ("qd", 2), ("z", 2))
    assert mom.layout == (("q", 2), ("p", 2), ("z", 2))
    q, qd, u = random_states(dyn, rng)
    z = rng.uniform(-1e-3, 1e-3, size=(5, 2))
    x = vel.state(q, qd, z)
    rates = vel(x, u)
    close(rates[:, :2], qd, 0)
    close(rates[:, 2:4], dyn.forward_dynamics(q, qd, u, z), 1e-10)
    close(rates[:, 4:], dyn.friction_state_derivative(qd, z), 1e-12)
    xt = mom.state(q, qd, z)
    M = dyn.mass_matrix(q)
    Mdot = (dyn.mass_matrix(q + H * qd) - dyn.mass_matrix(q - H * qd)) / (2 * H)
    pdot = np.einsum("kij,kj->ki", Mdot, qd) + np.einsum("kij,kj->ki", M, rates[:, 2:4])
    mrates = mom(xt, u)
    close(mrates[:, 2:4], pdot, 1e-7)
    close(mrates[:, 4:], rates[:, 4:], 1e-12)
    A, B = dyn.state_jacobians(x[0], u[0])
    E = np.eye(6) * H
    fd = (vel(x[0] + E, u[0]) - vel(x[0] - E, u[0])).T / (2 * H)
    close(A, fd, 1e-6)
    close(B, vel.G(x[0]), 1e-12)
    with pytest.raises(rd.ArgumentError, match="the model has 2 extension states: give z"):
        vel.state(q, qd)
    with pytest.raises(rd.ArgumentError, match=r"linearize: models with extension states \(n_z = 2\)"):
        rd.linearize(dyn, [0.0, 0.0])
