"""The analytic recursive derivatives (graphs/rnea_derivatives.py) against reverse-mode AD of the
Newton–Euler graph (the other path of graphs/derivatives.py), against central differences, and
their size; graphs on CasADi's evaluator only (nothing compiled here; the compiled kernels and
Pinocchio are checked in tests/kernels/test_derivatives.py and tests/consistency)."""

from __future__ import annotations

import casadi as ca
import numpy as np
import pytest

import robodyn as rd
from robodyn.errors import ArgumentError
from robodyn.graphs.derivatives import analytic, forward_dynamics_derivatives, inverse_dynamics_derivatives
from robodyn.graphs.joint_space import JointSpaceModel
from robodyn.graphs.registry import build_function
from robodyn.graphs.rnea_derivatives import rnea_derivatives
from robodyn.graphs.terms import RigidBodyTerms

REL = 1e-12


def _lugre_2r():
    return rd.models.planar_2r().with_friction(model="lugre", sigma0=1e4, sigma1=100.0, viscous=0.1, coulomb=1.0,
                                               static=1.5, stribeck_velocity=0.05)


def _puma_extended():
    """The PUMA 560 with coupled motors (simplified model: a constant B_m) and Stribeck friction."""
    r = np.array([60.0, 100.0, 50.0, 40.0, 40.0, 30.0])
    G = np.diag(r)
    G[5, 4] = 0.4 * r[5]
    return rd.models.puma560().with_motors([2e-4] * 6, r, coupling=G).with_friction(
        viscous=0.3, coulomb=0.4, static=0.6, stribeck_velocity=0.5)


ROBOTS = {
    "planar_2r": rd.models.planar_2r,
    "pr (prismatic)": rd.models.pr,
    "stanford_arm, tilted gravity": lambda: rd.models.stanford_arm().with_gravity([1.5, -2.0, -9.0]),
    "puma560 + coupled motors + friction": _puma_extended,
    "planar_2r + LuGre": _lugre_2r,
}


def _functions(robot, which):
    """The analytic and the AD graph of ``which`` (``inverse``/``forward``) as casadi.Functions
    of (q, q̇, q̈ or τ[, z])."""
    model = JointSpaceModel(RigidBodyTerms(robot))
    n = model.n
    syms = [ca.SX.sym(s, n) for s in ("q", "qd", "x")]
    if model.n_z:
        z = ca.SX.sym("z", model.n_z)
        model, syms = model.with_state(z), syms + [z]
    build = inverse_dynamics_derivatives if which == "inverse" else forward_dynamics_derivatives
    out = []
    for method in ("analytic", "ad"):
        graphs = build(model, *syms[:3], method=method)
        out.append(ca.Function(method, syms, ca.cse([ca.densify(g) for g in graphs])))
    return out, n, model.n_z


def _state(rng, n, n_z):
    q, qd, x = rng.uniform(-2.0, 2.0, size=(3, n))
    qd = np.sign(qd) * (0.3 + np.abs(qd))  # away from q̇ = 0, where the exact sgn has no slope
    return [q, qd, x] + ([rng.uniform(-1e-4, 1e-4, size=n_z)] if n_z else [])


@pytest.mark.parametrize("which", ["inverse", "forward"])
@pytest.mark.parametrize("name", sorted(ROBOTS))
def test_analytic_derivatives_equal_reverse_mode_ad(name, which, rng):
    """Same values as the AD graphs, to 1e-12 of the largest entry, on every output; for the forward
    dynamics to rounding through M⁻¹ (the two paths build M by other sums: relative differences of
    1e-16 in M become cond(M)·1e-16 in M⁻¹; the Stanford arm's cond(M) reaches 1e5)."""
    robot = ROBOTS[name]()
    (fa, fd), n, n_z = _functions(robot, which)
    for _ in range(3):
        args = _state(rng, n, n_z)
        out_a, out_d = [np.array(x) for x in fa(*args)], [np.array(x) for x in fd(*args)]
        rel = REL if which == "inverse" else max(REL, 20 * np.finfo(float).eps * np.linalg.cond(out_d[2]))
        for a, d in zip(out_a, out_d):
            np.testing.assert_allclose(a, d, rtol=0, atol=rel * max(1.0, np.abs(d).max()))


def test_analytic_rnea_derivatives_are_central_differences(rng):
    """∂τ/∂q, ∂τ/∂q̇, M and τ of rnea_derivatives against the Newton–Euler graph itself (an R-P-R-R
    chain of both joint kinds, gravity off the axes)."""
    robot = rd.models.stanford_arm().with_gravity([2.0, 1.0, -9.0])
    n = robot.n
    q, qd, qdd = (ca.SX.sym(s, n) for s in ("q", "qd", "qdd"))
    f = ca.Function("f", [q, qd, qdd], [ca.densify(g) for g in rnea_derivatives(robot, q, qd, qdd)])
    tau = ca.Function("tau", [q, qd, qdd], [RigidBodyTerms(robot).rigid_torque(q, qd, qdd)])
    h = 1e-6
    x = [rng.uniform(-1.5, 1.5, size=n) for _ in range(3)]
    got = [np.array(v) for v in f(*x)]
    np.testing.assert_allclose(got[3].ravel(), np.array(tau(*x)).ravel(), rtol=1e-13, atol=1e-12)
    for k in range(3):
        fd = np.zeros((n, n))
        for j in range(n):
            xp, xm = [list(x) for _ in range(2)]
            xp[k] = x[k] + h * np.eye(n)[j]
            xm[k] = x[k] - h * np.eye(n)[j]
            fd[:, j] = (np.array(tau(*xp)) - np.array(tau(*xm))).ravel() / (2 * h)
        np.testing.assert_allclose(got[k], fd, rtol=0, atol=1e-7 * max(1.0, np.abs(fd).max()))


def test_every_anchor_frame_gives_the_same_derivatives(rng):
    """The passes are coordinate-free: written in the frame of any body, the same values."""
    robot = rd.models.stanford_arm().with_gravity([1.0, 2.0, -9.0])
    n = robot.n
    syms = [ca.SX.sym(s, n) for s in ("q", "qd", "qdd")]
    fs = [ca.Function("f", syms, [ca.densify(g) for g in rnea_derivatives(robot, *syms, anchor=k)])
          for k in (0, 2, n - 1)]
    x = [rng.uniform(-1.5, 1.5, size=n) for _ in range(3)]
    ref = [np.array(v) for v in fs[0](*x)]
    for f in fs[1:]:
        for a, d in zip(f(*x), ref):
            np.testing.assert_allclose(np.array(a), d, rtol=0, atol=REL * max(1.0, np.abs(d).max()))
    with pytest.raises(ArgumentError, match=r"stanford.*anchor must be a body index in 0\.\.5, got 6"):
        rnea_derivatives(robot, *syms, anchor=6)


def test_paths_and_method_argument():
    """auto takes the analytic path for rigid chains (motors of the simplified model and friction
    included) and AD for the complete rotor model and closed forms; method='analytic' refuses those."""
    rigid = JointSpaceModel(RigidBodyTerms(rd.models.puma560().with_motors([2e-4] * 6, [50.0] * 6)))
    assert analytic(rigid)
    rotors = JointSpaceModel(RigidBodyTerms(rd.models.planar_2r().with_motors([1e-3] * 2, [10.0] * 2,
                                                                              model="complete")))
    assert not analytic(rotors)
    q, qd, x = (ca.SX.sym(s, 2) for s in ("q", "qd", "x"))
    with pytest.raises(ArgumentError, match="planar_2r.*method='analytic'.*complete rotor model"):
        inverse_dynamics_derivatives(rotors, q, qd, x, method="analytic")
    with pytest.raises(ArgumentError, match="method must be one of 'auto', 'analytic', 'ad', got 'fast'"):
        forward_dynamics_derivatives(rotors, q, qd, x, method="fast")
    # the complete rotor model's auto path is AD, and equal to the explicit AD graph
    auto = ca.Function("a", [q, qd, x], [ca.densify(g) for g in inverse_dynamics_derivatives(rotors, q, qd, x)])
    ad = ca.Function("d", [q, qd, x], [ca.densify(g) for g in inverse_dynamics_derivatives(rotors, q, qd, x,
                                                                                            method="ad")])
    args = [np.array([0.3, -0.7]), np.array([0.5, 1.1]), np.array([-0.2, 0.4])]
    for a, d in zip(auto(*args), ad(*args)):
        np.testing.assert_array_equal(np.array(a), np.array(d))


def _ops(fn: ca.Function) -> int:
    io = {ca.OP_INPUT, ca.OP_OUTPUT, ca.OP_CONST}
    return sum(1 for k in range(fn.n_instructions()) if fn.instruction_id(k) not in io)


def test_analytic_graphs_are_smaller():
    """The reason for the analytic path: fewer operations after CSE than reverse-mode AD (the PUMA
    560's inverse-dynamics derivatives: 3 220 instead of 4 259, measured 2026-12-16); the kernel
    (build_function) is the analytic graph."""
    robot = rd.models.puma560()
    (fa, fd), _, _ = _functions(robot, "inverse")
    assert _ops(fa) < 0.8 * _ops(fd)
    assert _ops(build_function(RigidBodyTerms(robot), "inverse_dynamics_derivatives")) == _ops(fa)


@pytest.mark.parametrize("damped", [False, True])
def test_elastic_analytic_derivatives_equal_ad(damped, rng):
    """The elastic-joint kernels: analytic link rows + AD of the transmission and friction equal
    forward-mode AD of the whole graph (to 1e-12 of the largest entry); the analytic graphs are smaller."""
    from robodyn.graphs.elastic import ElasticTerms
    from robodyn.graphs.state import elastic_forward_dynamics_derivatives, elastic_inverse_dynamics_derivatives

    arm = rd.models.planar_2r_elastic()
    arm = arm.with_damping([0.4, 0.7]) if damped else arm
    model = JointSpaceModel(ElasticTerms(arm))
    n, N = model.n, model.terms.N
    q, qd, x = (ca.SX.sym(s, n) for s in ("q", "qd", "x"))
    tau = ca.SX.sym("tau", N)
    for build, last in ((elastic_inverse_dynamics_derivatives, x), (elastic_forward_dynamics_derivatives, tau)):
        fa, fd = (ca.Function(m, [q, qd, last], ca.cse([ca.densify(g) for g in build(model, q, qd, last, method=m)]))
                  for m in ("analytic", "ad"))
        for _ in range(3):
            args = [rng.uniform(-1.5, 1.5, n), rng.uniform(-2, 2, n), rng.uniform(-3, 3, last.shape[0])]
            for a, d in zip(fa(*args), fd(*args)):
                a, d = np.array(a), np.array(d)
                np.testing.assert_allclose(a, d, rtol=0, atol=REL * max(1.0, np.abs(d).max()))
        assert _ops(fa) < _ops(fd)
