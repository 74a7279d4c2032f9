"""The C driver and the NumPy boundary are generic: any arity, any sizes, any number of outputs.

A probe kernel outside the registry — five inputs of four size rules (x: 2n, t: 1, u: n_u,
kp, kd: n) and three outputs (2n,), (2n, n_u), () — goes through the same build path as the
registry's kernels (graph → C → cached library → Kernel), compiled once for the module. It is
checked against the registry kernels it is made of, on both backends, single and batched,
broadcast, with ``out=``, and for the non-finite-output status of the driver.
"""

from __future__ import annotations

import re

import casadi as ca
import numpy as np
import pytest

import robodyn as rd
from robodyn.graphs.registry import KernelSpec, Output, build_function
from robodyn.graphs.forward import ldlt_solve
from robodyn.graphs.terms import RigidBodyTerms
from robodyn.kernels import build
from robodyn.kernels.dynamics import make_kernel


def _probe(model, x, t, u, kp, kd):
    n = model.n
    q, qd = x[:n], x[n:]
    xdot = ca.vertcat(t * qd, model.forward_dynamics(q, qd, u - kp * q - kd * qd))
    G = ca.vertcat(ca.SX(n, n), ldlt_solve(model.mass_matrix(q), ca.SX.eye(n)))
    return xdot, G, ca.dot(qd, u)


PROBE = KernelSpec(
    "probe_state", ("x", "t", "u", "kp", "kd"),
    (
        Output("xdot", ("2n",), "", "state derivative under a PD law"),
        Output("G", ("2n", "n_u"), "", "input matrix"),
        Output("power", (), "W", "input power"),
    ),
    _probe, "A probe of the driver.", "test only",
)

ROBOT = rd.models.puma560().with_motors([2e-4] * 6, [50.0] * 6)


@pytest.fixture(scope="module")
def probe(tmp_path_factory):
    """{backend: Kernel} of the probe for the PUMA 560 with motors; and its Dynamics."""
    terms = RigidBodyTerms(ROBOT)
    fn = build_function(terms, PROBE)
    kernels = {"casadi": make_kernel(PROBE, terms.dims, fn=fn)}
    if build.compiler() is not None:
        with pytest.MonkeyPatch.context() as mp:
            mp.setenv("ROBODYN_CACHE_DIR", str(tmp_path_factory.mktemp("probe_cache")))
            libs = build.kernel_library("rd_probe_state", terms.fingerprint, lambda: fn)
        kernels["compiled"] = make_kernel(PROBE, terms.dims, libs=libs, threads=2)
    return kernels, rd.dynamics(ROBOT, backend="casadi")


@pytest.fixture(params=["compiled", "casadi"])
def kernel(request, probe):
    kernels, _ = probe
    if request.param not in kernels:
        pytest.skip("no C compiler")
    return kernels[request.param]


def reference(dyn, x, t, u, kp, kd):
    n = 6
    q, qd = x[..., :n], x[..., n:]
    xdot = np.concatenate([t * qd, dyn.forward_dynamics(q, qd, u - kp * q - kd * qd)], axis=-1)
    M_inv = np.linalg.inv(dyn.mass_matrix(q))
    G = np.concatenate([np.zeros_like(M_inv), M_inv], axis=-2)
    return xdot, G, np.einsum("...i,...i->...", qd, u)


def inputs(rng, batch=()):
    return (
        rng.uniform(-1, 1, size=batch + (12,)), rng.uniform(0.5, 2, size=batch + (1,)),
        rng.uniform(-5, 5, size=batch + (6,)), rng.uniform(0, 20, size=(6,)), rng.uniform(0, 2, size=(6,)),
    )


def check(result, ref):
    assert type(result).__name__ == "ProbeState" and result._fields == ("xdot", "G", "power")
    for a, b in zip(result, ref):
        assert a.shape == np.shape(b)
        np.testing.assert_allclose(a, b, rtol=1e-10, atol=1e-10)


def test_single_sample(kernel, probe, rng):
    args = inputs(rng)
    for _ in range(2):  # fast entry (compiled) on later calls too
        check(kernel(*args), reference(probe[1], *args))


def test_batches_broadcast_across_inputs(kernel, probe, rng):
    x, t, u, kp, kd = inputs(rng, (4, 3))
    t1 = t[0, :1]  # one time for every sample: (1,)
    check(kernel(x, t1, u[0], kp, kd), reference(probe[1], x, t1, u[0], kp, kd))
    res = kernel(x[:, :1], t[0], u, kp, kd)  # (4, 1) against (3,) against (4, 3)
    assert res.G.shape == (4, 3, 12, 6) and res.power.shape == (4, 3)


def test_threaded_batch_equals_single_calls(kernel, rng):
    args = inputs(rng, (5000,))
    res = kernel(*args)
    for i in (0, 2499, 2500, 4999):
        single = kernel(*[a[i] if a.ndim == 2 else a for a in args])
        for a, b in zip(res, single):  # vector blocks vs scalar code: equal to the last bits
            np.testing.assert_allclose(a[i], b, rtol=1e-13, atol=1e-13 * max(1.0, np.abs(b).max()))


def test_out_takes_one_array_per_output(kernel, rng):
    args = inputs(rng, (7,))
    first = kernel(*args)
    out = tuple(np.full_like(a, np.nan) for a in first)
    again = kernel(*args, out=out)
    assert all(a is b for a, b in zip(again, out))
    for a, b in zip(again, first):
        np.testing.assert_array_equal(a, b)
    single = kernel(*[a[0] if a.ndim == 2 else a for a in args], out=[np.empty(12), np.empty((12, 6)), np.empty(())])
    np.testing.assert_array_equal(single.G, first.G[0])


def test_bad_out_for_several_outputs(kernel, rng):
    args = inputs(rng)
    with pytest.raises(rd.ShapeError, match=re.escape(
        "probe_state: out must be a sequence of 3 arrays (xdot, G, power) of shapes (12,), (12, 6), (), got ndarray"
    )):
        kernel(*args, out=np.empty(12))
    with pytest.raises(rd.ShapeError, match=r"^probe_state: out must be a sequence of 3 arrays .* got list$"):
        kernel(*args, out=[np.empty(12)])
    with pytest.raises(rd.ShapeError, match=re.escape(
        "probe_state: out[1] (G) must be a writeable C-contiguous float64 array of shape (12, 6)"
    )):
        kernel(*args, out=(np.empty(12), np.empty((6, 12)), np.empty(())))


def test_input_sizes_follow_the_size_rules(kernel, rng):
    x, t, u, kp, kd = inputs(rng)
    with pytest.raises(rd.ShapeError, match=r"^probe_state: argument 'x' must have shape \(12,\) or \(\.\.\., 12\), got \(6,\)$"):
        kernel(x[:6], t, u, kp, kd)
    with pytest.raises(rd.ShapeError, match=r"^probe_state: argument 't' must have shape \(1,\) or \(\.\.\., 1\), got \(\)$"):
        kernel(x, 1.0, u, kp, kd)
    with pytest.raises(TypeError, match=r"^probe_state\(\) takes 5 arrays \(x, t, u, kp, kd\)$"):
        kernel(x, t, u, kp)


def test_non_finite_outputs_are_named(kernel, rng):
    x, t, u, kp, kd = inputs(rng)
    x[6:] = 1e200
    u[:] = 1e200  # the power overflows; xdot overflows too
    with pytest.raises(rd.NumericalError, match=(
        r"^probe_state: non-finite result \(inf/NaN\) from finite inputs, at x = \[.*\], t = \[.*\], u = \[.*\]; "
        r"output xdot entries .*; output power entries \[0\] = inf: the computation overflows"
    )):
        kernel(x, t, u, kp, kd)
    X = np.stack([inputs(rng)[0], x])
    with pytest.raises(rd.NumericalError, match=r"^probe_state: .* in sample 1 of a batch of shape \(2,\), at x = "):
        kernel(X, t, u, kp, kd)


def test_the_generated_source_sizes_every_input_and_output():
    src = build.c_source(build_function(RigidBodyTerms(ROBOT), PROBE))
    assert "#define RD_NIN 5" in src and "#define RD_NOUT 3" in src
    assert "rd_in_size[RD_NIN] = {12, 1, 6, 6, 6}" in src and "rd_out_size[RD_NOUT] = {12, 72, 1}" in src


def test_a_function_without_outputs_is_refused():
    x = ca.SX.sym("x", 2)
    with pytest.raises(rd.KernelBuildError, match="kernel rd_nothing: needs at least one input and one output"):
        build.c_source(ca.Function("rd_nothing", [x], []))


def test_ctypes_entries_without_the_python_object_entries(probe, rng):
    """Where Python.h is missing the shared driver has only rd_t_single/rd_t_batch: the ctypes path."""
    kernels, dyn = probe
    if "compiled" not in kernels:
        pytest.skip("no C compiler")
    k = make_kernel(PROBE, RigidBodyTerms(ROBOT).dims, libs=kernels["compiled"]._libs, threads=2)
    k._fast = k._fast_batch = None
    args = inputs(rng)
    check(k(*args), reference(dyn, *args))
    batch = inputs(rng, (3000,))
    check(k(*batch), reference(dyn, *batch))
    batch[2][2000] = 1e200
    batch[0][2000, 6:] = 1e200
    with pytest.raises(rd.NumericalError, match=r"in sample 2000 of a batch of shape \(3000,\)"):
        k(*batch)
