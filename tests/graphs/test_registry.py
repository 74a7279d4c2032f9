"""The kernel registry: its vocabulary, size rules, spec checks, and that every entry builds
a function of its declared inputs and outputs (graphs only: nothing is compiled here)."""

from __future__ import annotations

import re

import numpy as np
import pytest

import robodyn as rd
from robodyn.graphs.registry import REGISTRY, SIGNALS, KernelSpec, Output, build_function, kernel_names, shape, size
from robodyn.graphs.terms import Dims, RigidBodyTerms


def test_signal_vocabulary():
    assert list(SIGNALS)[:6] == ["q", "qd", "qdd", "qddd", "qdddd", "tau"]
    assert {"u", "tau_m", "theta", "z", "x", "t", "dt", "kp", "kd"} <= set(SIGNALS)
    assert SIGNALS["x"].size == "2n" and SIGNALS["z"].size == "n_z" and SIGNALS["t"].size == "1"
    assert all(s.unit and s.doc for s in SIGNALS.values())


def test_size_rules():
    dims = Dims(n=7, n_u=3, n_z=2)
    assert [size(r, dims) for r in ("n", "2n", "n_u", "3n_u", "n_z", "1", 4)] == [7, 14, 3, 9, 2, 1, 4]
    assert shape(("2n", "n_u"), dims) == (14, 3) and shape((), dims) == ()


def _spec(**changes):
    fields = dict(name="probe", inputs=("q",), outputs=(Output("y", ("n",), "", ""),), build=lambda m, q: q,
                  summary="", algorithm="")
    fields.update(changes)
    return KernelSpec(**fields)


@pytest.mark.parametrize("changes, message", [
    (dict(name="Probe"), "kernel name 'Probe' is not a lower-case identifier"),
    (dict(name="probe; rm"), "kernel name 'probe; rm' is not a lower-case identifier"),
    (dict(name="lambda"), "kernel name 'lambda' is not a lower-case identifier"),
    (dict(inputs=()), "kernel probe: inputs must be distinct signal names, got ()"),
    (dict(inputs=("q", "q")), "kernel probe: inputs must be distinct signal names"),
    (dict(inputs=("q", "out")), "kernel probe: inputs must be distinct signal names"),
    (dict(inputs=("q", "speed")), "kernel probe: ['speed'] not in the signal vocabulary"),
    (dict(outputs=()), "kernel probe: outputs must have distinct names"),
    (dict(outputs=(Output("y", (), "", ""), Output("y", (), "", ""))), "kernel probe: outputs must have distinct names"),
    (dict(outputs=(Output("y-1", (), "", ""),)), "kernel probe: output name 'y-1' is not an identifier"),
    (dict(outputs=(Output("_y", (), "", ""),)), "kernel probe: output name '_y' is not an identifier"),
    (dict(outputs=(Output("y", ("m",), "", ""),)), "not a size rule: 'm'"),
    (dict(outputs=(Output("y", (-1,), "", ""),)), "not a size rule: -1"),
    (dict(input_sizes={"q": "n+1"}), "not a size rule: 'n+1'"),
    (dict(group="uses"), "kernel probe: unknown group 'uses'"),
])
def test_specs_are_checked(changes, message):
    with pytest.raises(ValueError, match=re.escape(message)):
        _spec(**changes)


def test_registry_names_and_groups():
    assert kernel_names(("kinematics",)) == ("fk", "link_poses", "jacobian", "jacobian_derivative")
    dyn = kernel_names(("dynamics",))
    assert dyn[:3] == ("inverse_dynamics", "rigid_inverse_dynamics", "friction_torque")
    assert {"inverse_dynamics_derivatives", "forward_dynamics_derivatives"} <= set(dyn)
    assert kernel_names() == tuple(REGISTRY)
    multi = {nm: spec.result_type._fields for nm, spec in REGISTRY.items() if spec.result_type is not None}
    assert multi == {"inverse_dynamics_derivatives": ("dtau_dq", "dtau_dqd", "M"),
                     "forward_dynamics_derivatives": ("dqdd_dq", "dqdd_dqd", "M_inv"),
                     "velocity_state_equations": ("f", "G"), "momentum_state_equations": ("f", "G"),
                     "state_jacobians": ("A", "B")}


@pytest.fixture(scope="module")
def terms():
    robot = rd.models.stanford_arm().with_motors([1e-4] * 6, [40.0] * 6).with_friction(viscous=0.5, coulomb=0.2)
    return RigidBodyTerms(robot)


@pytest.mark.parametrize("name", list(REGISTRY))
def test_every_kernel_builds_with_its_declared_signature(terms, name, rng):
    spec = REGISTRY[name]
    f = build_function(terms, name)
    assert f.name() == f"rd_{name}" and f.name_in() == list(spec.inputs)
    assert f.name_out() == [o.name for o in spec.outputs]
    for k, n in enumerate(spec.input_sizes_for(terms.dims)):
        assert f.size_in(k) == (n, 1)
    for k, shp in enumerate(spec.output_shapes_for(terms.dims)):
        assert f.size_out(k) == (int(np.prod(shp)), 1) and f.sparsity_out(k).is_dense()
    values = f(*[rng.uniform(-1, 1, size=n) for n in spec.input_sizes_for(terms.dims)])
    for v in values if isinstance(values, tuple) else (values,):
        assert np.isfinite(np.asarray(v)).all()
