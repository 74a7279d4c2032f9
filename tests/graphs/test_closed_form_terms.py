"""A closed form gives terms to the same registry builders as a robot: same kernels, same numbers.

(The protocol test moved here from tests/closed_form/test_review_fixes.py with the protocol:
``numeric_kernels()`` now returns the closed form's terms, not a second set of factories.)
Graphs are checked on CasADi's evaluator: nothing is compiled here.
"""

from __future__ import annotations

import re

import casadi as ca
import numpy as np
import pytest

import robodyn as rd
from robodyn.graphs.registry import REGISTRY, build_function
from robodyn.graphs.terms import Dims

DYNAMICS = [nm for nm, spec in REGISTRY.items() if spec.group == "dynamics"]


@pytest.fixture(scope="module")
def parallelogram_terms():
    return rd.symbolic(rd.models.parallelogram()).numeric_kernels()


def test_numeric_kernels_gives_the_terms_protocol(parallelogram_terms):
    terms = parallelogram_terms
    assert terms.dims == Dims(2, 2, 0) and re.fullmatch(r"[0-9a-f]{64}", terms.fingerprint)
    assert terms.kinematics is False and terms.extensions == ()
    q, qd, qdd = (ca.SX.sym(s, 2) for s in ("q", "qd", "qdd"))
    assert terms.mass_matrix(q).shape == (2, 2) and terms.coriolis_matrix(q, qd).shape == (2, 2)
    assert terms.rigid_torque(q, qd, qdd).shape == (2, 1)
    assert terms.kinetic_energy(q, qd).shape == (1, 1) and terms.potential_energy(q).shape == (1, 1)


@pytest.mark.parametrize("name", DYNAMICS)
def test_every_dynamics_kernel_builds_from_a_closed_form(parallelogram_terms, name):
    spec = REGISTRY[name]
    f = build_function(parallelogram_terms, spec)
    assert f.name() == f"rd_{name}"
    assert f.name_in() == list(spec.inputs) and f.name_out() == [o.name for o in spec.outputs]
    sizes = spec.input_sizes_for(parallelogram_terms.dims)
    assert all(f.size_in(i) == (k, 1) for i, k in enumerate(sizes))
    for k, shape in enumerate(spec.output_shapes_for(parallelogram_terms.dims)):
        assert f.size_out(k) == (int(np.prod(shape)), 1) and f.sparsity_out(k).is_dense()


def test_kinematic_kernels_need_kinematics(parallelogram_terms):
    with pytest.raises(ValueError, match="kernel fk needs a model with kinematics"):
        build_function(parallelogram_terms, "fk")


@pytest.fixture(scope="module")
def twin():
    """The planar 2R as a robot (spatial algorithms) and as its closed form (SymPy → SX)."""
    robot = rd.models.planar_2r()
    return rd.dynamics(robot, backend="casadi"), rd.dynamics(rd.symbolic(robot), backend="casadi")


@pytest.mark.parametrize("name", DYNAMICS)
def test_closed_form_kernels_equal_the_robot_kernels(twin, name, rng):
    """Every dynamics kernel, derivatives included, to 1e-10 (two derivations, one set of builders)."""
    robot_dyn, sym_dyn = twin
    args = [rng.uniform(-2, 2, size=(4, k)) for k in REGISTRY[name].input_sizes_for(robot_dyn.terms.dims)]
    a, b = getattr(robot_dyn, name)(*args), getattr(sym_dyn, name)(*args)
    for x, y in zip(a if isinstance(a, tuple) else [a], b if isinstance(b, tuple) else [b]):
        np.testing.assert_allclose(y, x, rtol=1e-10, atol=1e-10 * max(1.0, np.abs(x).max()))


def test_numeric_model_is_the_registry_kernels_on_casadi(rng):
    sym = rd.symbolic(rd.models.planar_2r())
    from robodyn.closed_form.numeric import NumericModel
    from robodyn.kernels.dynamics import SystemDynamics

    num = sym.numeric()
    assert type(num) is NumericModel and isinstance(num, SystemDynamics) and num.backend == "casadi"
    assert repr(num) == "NumericModel(name='planar_2r', n=2)"
    dyn = rd.dynamics(sym, backend="casadi")
    q, qd, tau = (rng.uniform(-1, 1, size=(3, 2)) for _ in range(3))
    np.testing.assert_array_equal(num.forward_dynamics(q, qd, tau), dyn.forward_dynamics(q, qd, tau))
    # the named functions keep their old form: matrices as matrices, names of old
    f = num.functions
    assert sorted(f) == ["M", "S", "c", "g", "qdd", "tau"]
    assert f["M"].name_in() == ["q"] and f["M"].size_out(0) == (2, 2) and f["qdd"].name_in() == ["q", "qd", "tau"]
    M = np.asarray(f["M"](q[0]))
    np.testing.assert_allclose(M, num.mass_matrix(q[0]), rtol=1e-15)
    np.testing.assert_allclose(np.asarray(f["S"](q[0], qd[0])), num.coriolis_matrix(q[0], qd[0]), rtol=1e-15)
    np.testing.assert_allclose(np.asarray(f["qdd"](q[0], qd[0], tau[0])).ravel(), num.forward_dynamics(q[0], qd[0], tau[0]))


def test_numeric_model_values_override(rng):
    sym = rd.symbolic(rd.models.planar_2r())
    m2 = next(p for p in sym.params if str(p) == "m2")
    q = rng.uniform(-1, 1, size=2)
    heavy = rd.numeric_model(sym, {m2: 10.0}).mass_matrix(q)
    ref = rd.dynamics(rd.models.planar_2r(m2=10.0), backend="casadi").mass_matrix(q)
    np.testing.assert_allclose(heavy, ref, rtol=1e-12)
    with pytest.raises(rd.ShapeError, match=r"^mass_matrix: argument 'q' must have shape \(2,\) or \(\.\.\., 2\), got \(3,\)"):
        rd.numeric_model(sym).mass_matrix(np.zeros(3))


def test_closed_form_fingerprint_holds_the_term_sources(monkeypatch):
    """A change of the code deriving c, g, S (lagrange.py) or converting to SX changes the key."""
    from robodyn.closed_form import numeric

    sym = rd.symbolic(rd.models.planar_2r())
    assert set(numeric.TERM_SOURCES) == {"lagrange.py", "numeric.py"}
    before = numeric.numeric_kernels(sym).fingerprint
    monkeypatch.setattr(numeric, "source_hash", lambda: "0" * 64)
    assert numeric.numeric_kernels(sym).fingerprint != before
