"""Bad arguments raise robodyn errors that name what is wrong: rd.ShapeError for arrays that are
ragged, complex or objects; rd.ArgumentError for bad options, non-models and kernel names."""

from __future__ import annotations

import re

import numpy as np
import pytest

import robodyn as rd


@pytest.fixture(scope="module", autouse=True)
def module_cache(tmp_path_factory):
    with pytest.MonkeyPatch.context() as mp:
        mp.setenv("ROBODYN_CACHE_DIR", str(tmp_path_factory.mktemp("arguments_cache")))
        yield


ROBOT = rd.models.planar_2r()
SHAPE = r"must have shape \(2,\) or \(\.\.\., 2\) and hold real numbers, got "


# ------------------------------------------------------------------ arrays -> ShapeError


@pytest.mark.parametrize(
    "q, got",
    [
        ([[0, 0], [0]], r"a ragged or non-numeric list \(rows of different lengths\?\)"),
        ([[0.0, 0.0], [0.0, 0.0, 0.0]], r"a ragged or non-numeric list"),
        (([0.0, 0.0], [1.0]), r"a ragged or non-numeric tuple"),
        ([1 + 2j, 0], r"dtype complex128 \(not real numbers\) of shape \(2,\)"),
        (np.array([0.1, 0.2], dtype=complex), r"dtype complex128 \(not real numbers\) of shape \(2,\)"),
        (np.array([0.1, 0.2], dtype=object), r"dtype object \(a ragged or non-numeric sequence\) of shape \(2,\)"),
        ([None, 1.0], r"dtype object"),
        (np.array([True, False]), r"dtype bool \(not real numbers\)"),
        ("ab", r"dtype <U2 \(not real numbers\)"),
    ],
)
def test_non_numeric_or_ragged_input_is_a_shape_error(q, got, backend):
    dyn = rd.dynamics(ROBOT, backend=backend)
    dyn.mass_matrix([0.0, 0.0])  # the fast path is in place
    with pytest.raises(rd.ShapeError, match=rf"^mass_matrix: argument 'q' {SHAPE}{got}"):
        dyn.mass_matrix(q)


def test_the_argument_in_error_is_named(backend):
    dyn = rd.dynamics(ROBOT, backend=backend)
    with pytest.raises(rd.ShapeError, match=rf"^inverse_dynamics: argument 'qd' {SHAPE}a ragged"):
        dyn.inverse_dynamics([0.0, 0.0], [[1.0, 2.0], [3.0]], [0.0, 0.0])
    with pytest.raises(rd.ShapeError, match=rf"^inverse_dynamics: argument 'qdd' {SHAPE}dtype complex128"):
        dyn.inverse_dynamics(np.zeros((3, 2)), np.zeros(2), np.zeros((3, 2)) + 1j)


def test_integer_and_float32_input_is_still_accepted(backend):
    dyn = rd.dynamics(ROBOT, backend=backend)
    ref = dyn.gravity(np.array([1.0, 0.0]))
    np.testing.assert_array_equal(dyn.gravity([1, 0]), ref)
    np.testing.assert_array_equal(dyn.gravity(np.array([[1, 0]], dtype=np.float32)), ref[None])


# ------------------------------------------------------------------ options -> ArgumentError


@pytest.mark.parametrize("value", ["fast", "", 3, ["casadi"]])
def test_bad_backend(value):
    message = f"backend must be 'auto', 'compiled' or 'casadi' (or None), got {value!r}"
    with pytest.raises(rd.ArgumentError, match=f"^{re.escape(message)}$"):
        rd.dynamics(ROBOT, backend=value)


def test_bad_backend_from_the_environment(monkeypatch):
    monkeypatch.setenv("ROBODYN_BACKEND", "gpu")
    with pytest.raises(rd.ArgumentError, match=r"^\$ROBODYN_BACKEND must be 'auto', 'compiled' or 'casadi', got 'gpu'$"):
        rd.dynamics(ROBOT)
    with pytest.raises(rd.ArgumentError, match=r"ROBODYN_BACKEND"):
        rd.kinematics(ROBOT)


@pytest.mark.parametrize("value", [0, -1, 2.5, 2.0, "2", True, [2]])
def test_bad_threads(value):
    message = f"threads must be a positive integer (an int >= 1), got {value!r}"
    with pytest.raises(rd.ArgumentError, match=f"^{re.escape(message)}$"):
        rd.dynamics(ROBOT, threads=value)


def test_good_threads_are_accepted():
    assert rd.dynamics(ROBOT, threads=np.int64(2)).threads == 2
    assert rd.dynamics(ROBOT, threads=1).threads == 1


@pytest.mark.parametrize("value", ["many", "0", "-2", "1.5"])
def test_bad_threads_from_the_environment(value, monkeypatch):
    monkeypatch.setenv("ROBODYN_THREADS", value)
    with pytest.raises(rd.ArgumentError, match=rf"^\$ROBODYN_THREADS must be a positive integer \(e\.g\. 2\), got '{value}'$"):
        rd.Dynamics(ROBOT)


@pytest.mark.parametrize("thing", ["planar_2r", 42, None, np.zeros(2)])
def test_not_a_model(thing):
    with pytest.raises(
        rd.ArgumentError,
        match=r"^dynamics\(robot\): robot must be a robodyn\.Robot, LagrangianSystem or SymbolicModel, got "
        + type(thing).__name__,
    ):
        rd.dynamics(thing)
    with pytest.raises(rd.ArgumentError, match=r"^kinematics\(robot\): robot must be a robodyn\.Robot, got "):
        rd.kinematics(thing)


def test_a_name_gets_a_hint():
    with pytest.raises(rd.ArgumentError, match=r"got str 'planar_2r' \(load one first, e\.g\. rd\.load\(\.\.\.\)"):
        rd.dynamics("planar_2r")


def test_argument_errors_are_robodyn_errors_and_value_errors():
    with pytest.raises(ValueError):
        rd.dynamics(ROBOT, backend="fast")
    with pytest.raises(rd.RobodynError):
        rd.dynamics(ROBOT, threads=0)


def test_unknown_kernel_names():
    """The message lists every kernel of the registry, dynamics first, in registry order."""
    from robodyn.graphs.registry import REGISTRY

    dyn = rd.dynamics(ROBOT, backend="casadi")
    names = list(REGISTRY)
    assert names[:3] == ["inverse_dynamics", "rigid_inverse_dynamics", "friction_torque"]
    assert names[-4:] == ["fk", "link_poses", "jacobian", "jacobian_derivative"]
    listing = rf"the kernels are {', '.join(names)}$"
    for call in (dyn.kernel, dyn.function, lambda nm: dyn.build((nm,))):
        with pytest.raises(rd.ArgumentError, match=rf"^no kernel 'no_such' for Robot 'planar_2r': {listing}"):
            call("no_such")
    with pytest.raises(rd.ArgumentError, match=r"^no kernel 3 for Robot"):
        dyn.kernel(3)


def test_a_system_has_no_kinematic_kernels():
    from robodyn.graphs.registry import REGISTRY

    dyn = rd.dynamics(rd.models.parallelogram(), backend="casadi")
    listing = ", ".join(nm for nm, spec in REGISTRY.items() if spec.group == "dynamics")
    assert "fk" not in listing and "forward_dynamics_derivatives" in listing
    with pytest.raises(rd.ArgumentError, match=rf"^no kernel 'fk' for LagrangianSystem 'parallelogram': the kernels are {listing}$"):
        dyn.kernel("fk")
    assert not hasattr(dyn, "fk")


@pytest.mark.parametrize("value", [0, -1e-3, float("nan"), float("inf"), "1e-3", True, [1e-3]])
def test_bad_smoothing(value):
    message = f"smoothing must be None (exact sgn) or a positive finite velocity ε in rad/s or m/s, got {value!r}"
    with pytest.raises(rd.ArgumentError, match=f"^{re.escape(message)}$"):
        rd.dynamics(ROBOT, smoothing=value)
