"""The methods of Dynamics, Kinematics and SystemDynamics are the registry's kernels: one each,
with the kernel's inputs as parameters, ``out=`` and a docstring of its shapes, before and after
the fast path is installed (first call)."""

from __future__ import annotations

import inspect

import numpy as np
import pytest

import robodyn as rd
from robodyn.graphs.registry import REGISTRY, SIGNALS, shape_text
from robodyn.kernels.dynamics import Dynamics, Kinematics, SystemDynamics

CLASSES = {"dynamics": (Dynamics, SystemDynamics), "kinematics": (Dynamics, Kinematics)}


def expected_parameters(spec, *, bound):
    params = [] if bound else [inspect.Parameter("self", inspect.Parameter.POSITIONAL_OR_KEYWORD)]
    params += [inspect.Parameter(s, inspect.Parameter.POSITIONAL_OR_KEYWORD) for s in spec.inputs]
    params.append(inspect.Parameter("out", inspect.Parameter.KEYWORD_ONLY, default=None))
    return params


def check_docstring(doc, spec):
    assert doc.startswith(spec.summary.split(" ")[0])
    for s in spec.inputs:
        assert f"{s} : array_like, shape {shape_text([spec.input_rule(s)])}" in doc
        assert SIGNALS[s].unit in doc
    for o in spec.outputs:
        assert f"{o.name} : ndarray, shape {shape_text(o.shape)}" in doc
    if spec.result_type is not None:
        assert spec.result_type.__name__ in doc and "out : sequence of ndarray" in doc
    for section in ("Parameters", "Returns", "Raises", "Notes"):
        assert f"\n{section}\n{'-' * len(section)}\n" in doc
    assert "ShapeError" in doc and "NumericalError" in doc and spec.nonfinite_cause in " ".join(doc.split())


@pytest.mark.parametrize("name", list(REGISTRY))
def test_every_kernel_is_a_method_with_its_signature_and_docstring(name):
    spec = REGISTRY[name]
    for cls in CLASSES[spec.group]:
        method = getattr(cls, name)
        assert list(inspect.signature(method).parameters.values()) == expected_parameters(spec, bound=False)
        check_docstring(method.__doc__, spec)
    for cls in (Kinematics, SystemDynamics):
        if cls not in CLASSES[spec.group]:
            assert not hasattr(cls, name)


def test_shape_texts():
    assert shape_text(("n", "n")) == "(..., n, n)" and shape_text(()) == "(...)"
    assert REGISTRY["link_poses"].outputs[0].shape == ("n", 4, 4)
    assert shape_text(["2n"], batch=False) == "(2n,)"


@pytest.fixture(scope="module")
def fresh():
    """A Dynamics of its own, not the cached one of rd.dynamics: its fast paths are installed by
    the tests (its libraries come from the kernel cache like every other test's)."""
    return rd.Dynamics(rd.models.planar_2r())


@pytest.mark.parametrize("name", list(REGISTRY))
def test_fast_path_keeps_signature_docstring_and_keywords(fresh, name, rng):
    spec = REGISTRY[name]
    dyn = fresh
    args = {s: rng.uniform(-1, 1, size=k) for s, k in zip(spec.inputs, spec.input_sizes_for(dyn.terms.dims))}
    first = getattr(dyn, name)(**args)
    method = getattr(dyn, name)
    if dyn.backend == "compiled":
        assert name in vars(dyn)  # the fast closure, set on the instance
    assert list(inspect.signature(method).parameters.values()) == expected_parameters(spec, bound=True)
    assert method.__doc__ == getattr(Dynamics, name).__doc__ and method.__name__ == name
    again = method(*args.values())
    keywords = method(**args)
    for a, b, c in zip(*(r if isinstance(r, tuple) else (r,) for r in (first, again, keywords))):
        np.testing.assert_array_equal(a, b)
        np.testing.assert_array_equal(a, c)
    if spec.result_type is not None:
        assert type(first) is spec.result_type and first._fields == tuple(o.name for o in spec.outputs)
        out = tuple(np.empty_like(a) for a in first)
        assert all(x is y for x, y in zip(method(*args.values(), out=out), out))
    else:
        out = np.empty_like(first)
        assert method(*args.values(), out=out) is out
