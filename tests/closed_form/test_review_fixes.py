"""Review fixes: kernel protocol of closed forms, bounds with growth, physical conditions,
LagrangianSystem validation, robodyn errors everywhere."""

from __future__ import annotations

import math
import re

import numpy as np
import pytest
import sympy as sp

import robodyn as rd
from robodyn import models
from robodyn.errors import DescriptionError, RobodynError
from robodyn.models.closed_chains import parallelogram
from tests.closed_form._helpers import rs

# ---------------------------------------------------------------- 10: numeric kernels protocol
# (the protocol test moved with the protocol: tests/graphs/test_closed_form_terms.py)
def test_parallelogram_kernels_agree_with_numeric_model(rng):
    system = parallelogram()
    dyn = rd.dynamics(system)
    num = rs.symbolic(system).numeric()
    q, qd, qdd = (rng.uniform(-2, 2, size=(6, 2)) for _ in range(3))
    M = dyn.mass_matrix(q)
    assert np.allclose(M, num.mass_matrix(q), rtol=0, atol=1e-12)
    # row-major: an off-diagonal test needs M not diagonal -> a system breaking the condition
    c, g, S = dyn.coriolis(q, qd), dyn.gravity(q), dyn.coriolis_matrix(q, qd)
    assert np.allclose(c, num.coriolis(q, qd), rtol=0, atol=1e-12)
    assert np.allclose(g, num.gravity(q), rtol=0, atol=1e-12)
    assert np.allclose(S, num.coriolis_matrix(q, qd), rtol=0, atol=1e-12)
    tau = dyn.inverse_dynamics(q, qd, qdd)
    assert np.allclose(tau, num.inverse_dynamics(q, qd, qdd), rtol=0, atol=1e-12)
    assert np.allclose(tau, np.einsum("bij,bj->bi", M, qdd) + c + g, rtol=0, atol=1e-12)
    assert np.allclose(dyn.forward_dynamics(q, qd, tau), qdd, rtol=0, atol=1e-10)
    assert np.allclose(np.einsum("bij,bj->bi", S, qd), c, rtol=0, atol=1e-12)


def test_coupled_system_kernels_row_major_and_energy_balance():
    """With m3 l2 lc3 != m4 l1 lc4 (M not diagonal, c != 0): d(T + U)/dt = qd . tau."""
    system = parallelogram().with_values(lc3=0.1)
    dyn = rd.dynamics(system)
    num = rs.symbolic(system).numeric()
    q0 = np.array([0.3, -0.7])
    M = dyn.mass_matrix(q0)
    assert abs(M[0, 1]) > 1e-3 and np.allclose(M, num.mass_matrix(q0), rtol=0, atol=1e-12)
    traj = lambda t: np.array([0.5 * math.sin(1.3 * t) + 0.2, math.cos(0.7 * t) - 0.4 * t])  # noqa: E731
    dtraj = lambda t: np.array([0.65 * math.cos(1.3 * t), -0.7 * math.sin(0.7 * t) - 0.4])  # noqa: E731
    ddtraj = lambda t: np.array([-0.845 * math.sin(1.3 * t), -0.49 * math.cos(0.7 * t)])  # noqa: E731
    h = 1e-5
    E = lambda t: float(dyn.kinetic_energy(traj(t), dtraj(t)) + dyn.potential_energy(traj(t)))  # noqa: E731
    for t in (0.0, 0.8, 2.1):
        tau = dyn.inverse_dynamics(traj(t), dtraj(t), ddtraj(t))
        power = float(dtraj(t) @ tau)
        dE = (E(t + h) - E(t - h)) / (2 * h)
        assert dE == pytest.approx(power, rel=1e-7, abs=1e-7)
        assert float(dyn.kinetic_energy(traj(t), dtraj(t))) == pytest.approx(
            0.5 * dtraj(t) @ dyn.mass_matrix(traj(t)) @ dtraj(t), rel=1e-12)


def test_fingerprints_change_with_values_and_expressions():
    a, b = parallelogram(), parallelogram().with_values(m1=2.5)
    fa, fb = rd.dynamics(a).fingerprint, rd.dynamics(b).fingerprint
    assert fa != fb
    assert rd.dynamics(parallelogram()).fingerprint == fa  # same numbers, same key
    c = parallelogram(m1=2.0)  # m1 folded in as a number: same values but other expressions
    assert rd.dynamics(c).fingerprint != fa
    assert not np.allclose(rd.dynamics(a).gravity(np.zeros(2)), rd.dynamics(b).gravity(np.zeros(2)))


def test_symbolic_model_kernels_and_missing_value():
    sym = rs.symbolic(models.planar_2r())
    dyn = rd.dynamics(sym)
    q = np.array([0.2, 0.9])
    assert np.allclose(dyn.mass_matrix(q), rd.dynamics(models.planar_2r()).mass_matrix(q), atol=1e-12)
    m9 = sp.Symbol("m9", real=True)
    bad = sym.substitute({sym.params[0]: m9})
    with pytest.raises(RobodynError, match="no values for parameters m9"):
        bad.numeric_kernels()


def test_lagrangian_system_caches_its_closed_form():
    system = parallelogram()
    assert system.symbolic() is system.symbolic()


# ---------------------------------------------------------------- 1, 11: bounds with growth
def _rp_arm():
    from robodyn.description.dh import DHLink
    from robodyn.model.robot import Robot

    links = [DHLink(a=0.0, alpha=math.pi / 2, joint="R", mass=1.0, com=(0, 0, 0), inertia=np.diag([0.1, 0.1, 0.1])),
             DHLink(a=0.0, alpha=math.pi / 2, joint="P", mass=2.0, com=(0, 0, 0.3), inertia=np.zeros((3, 3)))]
    return Robot.from_dh(links, gravity=(0, -9.81, 0), name="rp")


def test_bounds_growth_terms_hold_on_fresh_samples():
    robot = _rp_arm()
    b = rs.bounds(robot, n_samples=2000, seed=0)
    assert b.growth and b.k3 == pytest.approx(2.0, rel=0.05)  # ~ m2 q2^2
    assert b.k7 > 0 and b.k5 > 0
    assert np.allclose(b.q_box[1], (-10.0, 10.0)) and b.r_max == pytest.approx(math.hypot(math.pi, 10.0))
    assert "|q| = 10.48" in b.note and "fitted for |q| <= 10.48" in str(b)
    assert 0 < b.n_refined and b.n_refined != 4
    dyn = rd.dynamics(robot)
    rng = np.random.default_rng(12345)
    for R in (1.0, 3.0, 10.0):  # fresh samples, small and large radii, within the documented box
        Q = rng.uniform([-math.pi, -R], [math.pi, R], size=(20000, 2))
        V = rng.normal(size=Q.shape)
        V /= np.linalg.norm(V, axis=1, keepdims=True)
        r = np.linalg.norm(Q, axis=1)
        nM = np.linalg.norm(dyn.mass_matrix(Q), 2, axis=(1, 2))
        nS = np.linalg.norm(dyn.coriolis_matrix(Q, V), 2, axis=(1, 2))
        nG = np.linalg.norm(dyn.gravity(Q), axis=1)
        assert np.all(nM <= b.k1 + b.k2 * r + b.k3 * r**2 + 1e-9)
        assert np.all(nS <= b.k4 + b.k5 * r + 1e-9)
        assert np.all(nG <= b.k6 + b.k7 * r + 1e-9)
    # the attaining configuration of k1 is where the envelope touches the data
    qk1 = b.q_k1
    env = b.k1 + b.k2 * np.linalg.norm(qk1) + b.k3 * np.linalg.norm(qk1) ** 2
    assert np.linalg.norm(dyn.mass_matrix(qk1), 2) == pytest.approx(env, rel=1e-6)


def test_bounds_n_refined_counts_local_optimizations():
    robot = models.planar_2r()
    assert rs.bounds(robot, n_samples=50, refine=0).n_refined == 0
    assert rs.bounds(robot, n_samples=50, refine=2).n_refined == 8  # 2 per constant, 4 constants


@pytest.mark.parametrize("bad", [0, -5, 2.5, True])
def test_bounds_refuses_bad_n_samples(bad):
    with pytest.raises(RobodynError, match=re.escape(f"bounds: n_samples must be a positive integer, got {bad!r}")):
        rs.bounds(models.planar_2r(), n_samples=bad)


def test_cli_refuses_bad_samples(capsys):
    from robodyn.cli.main import main

    for v in ("0", "-5"):
        with pytest.raises(SystemExit) as exc:
            main(["analyze", "planar_2r", "--samples", v])
        assert exc.value.code == 2
        assert f"argument --samples: must be at least 1, got {v}" in capsys.readouterr().err


# ---------------------------------------------------------------- 5: physical conditions
@pytest.mark.parametrize("name, goal, kw, reason", [
    ("cartesian_2p", "gravity_free", {}, "m1 + m2 is always positive, so it cannot vanish"),
    ("planar_2r", "M_entry_zero", {"entry": (0, 0)},
     "I1 + I2 + l1**2*m2 + lc1**2*m1 + lc2**2*m2 is always positive, so it cannot vanish"),
    ("planar_3r", "M_diagonal", {}, "I2 + I3 + l2**2*m3 + lc2**2*m2 + lc3**2*m3 is always positive"),
    ("planar_2r", "M_diagonal", {}, "every solution is unphysical: makes M singular (m22 = 0)"),
])
def test_unphysical_conditions_are_impossible(name, goal, kw, reason):
    res = rd.structural_conditions(rs.symbolic(models.get(name)), goal, **kw)
    assert res.possible is False and reason in res.reason
    assert res.solutions == [] and res.check() is False
    assert "impossible (" in str(res)


def test_negative_moment_solution_is_rejected():
    """A solution forcing I2 < 0 is kept aside with its reason."""
    from robodyn.closed_form.conditions import _Physical

    sym = rs.symbolic(models.planar_3r())
    s = {str(p): p for p in sym.params}
    why = _Physical(sym).solution({s["I2"]: -s["l2"] ** 2 * s["m3"] * (s["m2"] + s["m3"]) / s["m2"]})
    assert why == "forces the moment of inertia I2 = -l2**2*m3*(m2 + m3)/m2 < 0"
    assert _Physical(sym).solution({s["m1"]: -s["m2"]}) == "forces m1 = -m2 <= 0"
    assert _Physical(sym).solution({s["lc2"]: -s["l2"] * s["m3"] / s["m2"]}) == ""  # lc of any sign


def test_parallelogram_conditions_kept():
    sym = rs.symbolic(parallelogram())
    d = rd.structural_conditions(sym, "M_diagonal")
    assert d.possible and d.check() and not d.rejected
    lhs = d.relations[0].lhs - d.relations[0].rhs
    s = {str(p): p for p in sym.params}
    assert sp.expand(lhs - (s["l1"] * s["lc4"] * s["m4"] - s["l2"] * s["lc3"] * s["m3"])) == 0
    g = rd.structural_conditions(sym, "gravity_free")
    assert g.possible and g.check() and len(g.relations) == 2 and not g.rejected
    assert rd.structural_conditions(sym, "gravity_decoupled").always
    assert rd.structural_conditions(rs.symbolic(models.planar_2r()), "gravity_free").possible  # counterweight


# ---------------------------------------------------------------- 6: errors
@pytest.mark.parametrize("kw, msg", [
    (dict(goal="diag"), "unknown goal 'diag' (expected one of M_diagonal, M_constant"),
    (dict(goal="M_entry_zero", entry=(2, 2)), "structural_conditions: entry[0] must be in 0..1 (0-based), got 2"),
    (dict(goal="M_entry_zero", entry=(-1, 0)), "structural_conditions: entry[0] must be in 0..1 (0-based), got -1"),
    (dict(goal="M_entry_zero", entry=(0,)), "structural_conditions: entry must be a pair (i, j) of 0-based indices, got (0,)"),
    (dict(goal="M_entry_zero"), "goal 'M_entry_zero' needs entry=(i, j) (0-based)"),
    (dict(goal="gravity_component_zero", component=5), "structural_conditions: component must be in 0..1 (0-based), got 5"),
    (dict(goal="gravity_component_zero", component="x"),
     "structural_conditions: component must be an integer in 0..1, got 'x'"),
    (dict(goal="M_diagonal", entry=(0, 1)), "structural_conditions: entry= applies to goal 'M_entry_zero' only, not 'M_diagonal'"),
    (dict(goal="gravity_free", component=0),
     "structural_conditions: component= applies to goal 'gravity_component_zero' only, not 'gravity_free'"),
])
def test_condition_argument_errors(kw, msg):
    sym = rs.symbolic(models.planar_2r())
    goal = kw.pop("goal")
    with pytest.raises(RobodynError) as exc:
        rd.structural_conditions(sym, goal, **kw)
    assert isinstance(exc.value, ValueError) and msg in str(exc.value)


def test_symbolic_argument_errors():
    with pytest.raises(DescriptionError) as exc:
        rs.symbolic(3)
    assert str(exc.value) == "symbolic: expected a Robot, LagrangianSystem or SymbolicModel, got int"
    assert isinstance(exc.value, TypeError)
    for model in (models.planar_2r(), parallelogram()):
        with pytest.raises(RobodynError, match=re.escape("params must be 'symbolic' or 'numeric', got 'num'")):
            rs.symbolic(model, params="num")


# ---------------------------------------------------------------- 2-4: LagrangianSystem
def test_string_coordinates_give_the_pendulum():
    q1 = sp.Symbol("q1")  # no assumptions, unlike the coordinate made from "q1"
    system = rs.LagrangianSystem(["q1"], [dict(mass=1, com=(sp.cos(q1), sp.sin(q1)))], gravity=(0, -9.81))
    sym = rs.symbolic(system)
    qq = sym.q[0]
    assert qq.is_real and sym.params == ()
    assert sp.simplify(sym.M[0, 0] - 1) == 0
    assert sp.simplify(sym.g[0] - 9.81 * sp.cos(qq)) == 0
    assert np.allclose(rd.dynamics(system).gravity(np.array([0.3])), [9.81 * math.cos(0.3)], atol=1e-12)


def test_values_by_name():
    x = sp.Symbol("x", positive=True)
    q1 = sp.Symbol("q1", real=True)
    system = rs.LagrangianSystem([q1], [dict(mass=x, com=(sp.cos(q1), sp.sin(q1)))], values={"x": 2.0})
    assert system.values == {x: 2.0}
    with pytest.raises(DescriptionError) as exc:
        rs.LagrangianSystem([q1], [dict(mass=x, com=(sp.cos(q1), sp.sin(q1)))], values={"y": 2.0})
    assert "unknown parameter 'y'" in str(exc.value)
    with pytest.raises(DescriptionError, match="unknown parameter 'x'"):
        parallelogram().with_values(x=1.0)


q1_, q2_ = sp.symbols("q1 q2", real=True)
qd1_ = sp.Symbol("qd1", real=True)
_ok = dict(mass=1, com=(sp.cos(q1_), sp.sin(q1_)))


@pytest.mark.parametrize("q, bodies, kw, msg", [
    ([q1_], [dict(mass=1, com=q1_)], {}, "system 's' body 1 field 'com': expected a sequence of 2 or 3 expressions, got q1"),
    ([q1_, q2_], [dict(_ok, omega=(0, qd1_))], {},
     "system 's' body 1 field 'omega': a planar body takes a scalar angular velocity, got (0, qd1)"),
    ([q1_], [_ok], dict(gravity=(0, 0, -9.81, 0)), "system 's' field 'gravity': expected 2 or 3 entries, got 4"),
    ([q1_], [dict(_ok, inertia=sp.eye(3))], {},
     "system 's' body 1 field 'inertia': a planar body takes a scalar moment of inertia (about the plane normal)"),
    ([q1_], [dict(mass=1, com=(sp.cos(q1_), sp.sin(q1_), 0), inertia=0.5)], {},
     "system 's' body 1 field 'inertia': a spatial body takes a 3x3 inertia tensor, got the scalar 0.5"),
    ([q1_], [dict(mass=1, com=(sp.cos(q1_), sp.sin(q1_), 0), inertia=sp.eye(2))], {},
     "system 's' body 1 field 'inertia': expected a 3x3 matrix, got shape 2x2"),
    ([q1_], [dict(_ok, masss=2)], {}, "system 's' body 1: unknown field 'masss' (fields: mass, com, angle,"),
    ([q1_], [dict(mass=1, com=(qd1_, 0))], {},
     "system 's' body 1 field 'com': the CoM position must depend on q only, not on the velocities qd"),
    ([q1_], [dict(_ok, mass=1 + q1_**2)], {},
     "system 's' body 1 field 'mass': the mass must not depend on q or qd, got q1**2 + 1"),
    ([q1_, "q1"], [_ok], {}, "system 's' field 'q': duplicate coordinate q1"),
    ([q1_], [dict(mass=1, com=(0, 0, 0), rotation=sp.Matrix([[2, 0, 0], [0, 1, 0], [0, 0, 1]]))], {},
     "system 's' body 1 field 'rotation': not a rotation matrix (R^T R = I, det R = 1 must hold for all q)"),
    ([q1_], [dict(mass=1, com=(0, 0, 0), rotation=sp.Matrix([[sp.cos(q1_), -sp.sin(q1_), 0],
                                                            [sp.sin(q1_), sp.sin(q1_), 0], [0, 0, 1]]))], {},
     "system 's' body 1 field 'rotation': not a rotation matrix"),
    ([q1_], [dict(_ok, name="arm", mass=0)], {}, "system 's' body arm field 'mass': the mass must be positive, got 0"),
])
def test_lagrangian_system_description_errors(q, bodies, kw, msg):
    with pytest.raises(DescriptionError) as exc:
        rs.LagrangianSystem(q, bodies, name="s", **kw)
    assert msg in str(exc.value)


def test_valid_rotation_accepted():
    R = sp.Matrix([[sp.cos(q1_), -sp.sin(q1_), 0], [sp.sin(q1_), sp.cos(q1_), 0], [0, 0, 1]])
    system = rs.LagrangianSystem([q1_], [dict(mass=1, com=(sp.cos(q1_), sp.sin(q1_), 0), rotation=R,
                                             inertia=sp.diag(0, 0, sp.Rational(1, 2)))])
    assert rs.symbolic(system).M[0, 0] == sp.Rational(3, 2)


# ---------------------------------------------------------------- 8, 9: printing, dropped terms
def test_difference_abbreviation_is_parenthesised():
    from robodyn.closed_form.trig import abbreviation

    assert abbreviation((-1, 1), ["1", "2"], "c") == "c(2-1)"
    assert abbreviation((-1, 1), ["1", "2"], "s", latex=True) == "s_{2-1}"
    assert abbreviation((1, 1), ["1", "2"], "c") == "c12"


def test_friction_warns():
    robot = models.planar_2r().with_friction(viscous=[0.1, 0.2])
    with pytest.warns(RuntimeWarning, match="has joint friction: the closed-form"):
        rs.symbolic(robot)


def test_pr_planar_inertia_name():
    sym = rs.symbolic(models.pr())
    assert "I2" in {str(p) for p in sym.params} and "I2zz" not in {str(p) for p in sym.params}
