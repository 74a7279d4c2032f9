"""The scalar code (single calls, a batch's remainder, the simulation loops): no library calls
in its straight-line code — fmin/fmax and sin/cos inline, sin/cos the vector code's kernels on
one double — and its statements reordered by latency (``simd._schedule``) without changing a
value.
"""

from __future__ import annotations

import hashlib
import math

import casadi as ca
import numpy as np
import pytest

from robodyn.kernels import build, simd
from robodyn.kernels.evaluate import Kernel

pytestmark = pytest.mark.skipif(build.compiler() is None, reason="no C compiler")

VECTOR = simd.LANES[simd.cpu_level()] > 1


def _kernel(fn: ca.Function, tag: str) -> Kernel:
    tag += "-" + hashlib.sha256(fn.serialize().encode()).hexdigest()[:16]  # the cache key holds the function
    libs = build.kernel_library(fn.name(), tag, lambda: fn)
    return Kernel(fn.name(), [f"x{k}" for k in range(fn.n_in())], [fn.nnz_in(k) for k in range(fn.n_in())],
                  [f"y{k}" for k in range(fn.n_out())], [(fn.nnz_out(k),) for k in range(fn.n_out())],
                  backend="compiled", libs=libs, threads=1)


def _ulps(a: np.ndarray, b: np.ndarray) -> np.ndarray:
    return np.abs(a - b) / np.spacing(np.abs(b))


@pytest.fixture(scope="module")
def sincos():
    x = ca.SX.sym("x")
    fn = ca.Function("rd_test_scalar_sincos", [x], [ca.sin(x), ca.cos(x), ca.sin(2 * x), ca.cos(3 * x)])
    return _kernel(fn, "test-scalar-sincos-1")


def test_the_scalar_code_calls_no_sin_cos_fmin_or_fmax():
    x, y = ca.SX.sym("x"), ca.SX.sym("y")
    fn = ca.Function("f", [x, y], [ca.sin(x) * ca.cos(x) + ca.fmin(x, y) - ca.fmax(ca.sin(y), x)])
    code = simd.scalar_source(fn)
    assert "rd_ssin(" in code and "rd_scos(" in code and "casadi_fmin(" in code
    assert "return fmin(" not in simd.SCALAR_MATH and "return fmax(" not in simd.SCALAR_MATH
    body = code.split("*/", 1)[1]
    for name in ("sin(", "cos(", "fmin(", "fmax("):
        assert f" {name}" not in body and f"={name}" not in body.replace(" ", "")


def test_single_calls_compute_sin_cos_like_the_vector_blocks_and_within_one_ulp_of_libm(sincos, rng):
    x = np.concatenate([rng.uniform(-1e4, 1e4, 600), rng.uniform(-4.0, 4.0, 300),
                        np.arange(-200, 200) * (np.pi / 2), [0.0, -0.0, 5e-324, 1e-9, np.pi / 4, 1e5, -1e5]])
    single = np.array([[o[0] for o in sincos(np.array([v]))] for v in x])  # the scalar code, one by one
    ref = np.array([[math.sin(v), math.cos(v), math.sin(2 * v), math.cos(3 * v)] for v in x])
    assert _ulps(single, ref).max() <= 1.0
    if VECTOR:  # whole blocks of the batch run the vector code: the same arithmetic
        lanes = simd.LANES[simd.cpu_level()]
        m = len(x) // lanes * lanes
        batch = np.stack([o[:, 0] for o in sincos(x[:m, None])], axis=1)
        # sin and cos of an input: the same bits; of an expression (2x, 3x), the compiler may fuse
        # the argument's product into the reduction's first step in one code and not the other
        np.testing.assert_array_equal(batch[:, :2], single[:m, :2])
        assert _ulps(batch[:, 2:], single[:m, 2:]).max() <= 1.0


def test_single_call_sin_cos_are_within_one_ulp_of_the_exact_values(sincos, rng):
    """Against sin and cos to 120 bits (mpmath), not against libm (itself within 0.5 ulp): the
    scalar reduction carries each step's rounding error as the vector one does; among the
    arguments, those where dropping the second step's error gave 1.3-1.44 ulp."""
    import mpmath

    x = np.concatenate([[380.64041056153656, 8310.030237719118, 1.0641747292470773, 4154.504286611338,
                         -1.0687036923647035, -2.0885589035102052],
                        rng.uniform(-1e4, 1e4, 300), rng.uniform(-4.0, 4.0, 200)])
    got = np.array([[o[0] for o in sincos(np.array([v]))[:2]] for v in x])
    mpmath.mp.prec = 120
    for k, f in enumerate((mpmath.sin, mpmath.cos)):
        exact = np.array([float(f(mpmath.mpf(float(v)))) for v in x])
        err = np.array([float(abs(mpmath.mpf(float(g)) - f(mpmath.mpf(float(v))))) for g, v in zip(got[:, k], x)])
        ulps = err / np.spacing(np.abs(exact))
        assert ulps.max() < 1.0, f"{f.__name__}: {ulps.max():.3f} ulp at x = {x[ulps.argmax()]!r}"


def test_single_calls_outside_the_fast_range_are_libm(sincos):
    for v in (1e5 * 1.0001, -3e5, 123456789.0, 1e22, -1e300):
        s, c, _, _ = sincos(np.array([v]))
        assert (s[0], c[0]) == (math.sin(v), math.cos(v)), v
    with np.errstate(invalid="ignore"):
        for v in (math.inf, -math.inf, math.nan):
            s, c, _, _ = sincos(np.array([v]))
            assert math.isnan(s[0]) and math.isnan(c[0]), v


def test_inline_fmin_fmax_keep_c99_values():
    x, y = ca.SX.sym("x"), ca.SX.sym("y")
    k = _kernel(ca.Function("rd_test_scalar_fminmax", [x, y], [ca.fmin(x, y), ca.fmax(x, y)]), "test-scalar-fminmax-1")
    nan = math.nan
    pairs = [(1.0, 2.0), (2.0, 1.0), (-3.0, -3.0), (nan, 1.5), (1.5, nan), (-math.inf, 0.0), (math.inf, -1.0),
             (0.0, -0.0), (-0.0, 0.0)]
    with np.errstate(invalid="ignore"):
        for a, b in pairs:
            lo, hi = k(np.array([a]), np.array([b]))
            assert lo[0] == np.fmin(a, b) and hi[0] == np.fmax(a, b), (a, b)
        lo, hi = k(np.array([nan]), np.array([nan]))
        assert math.isnan(lo[0]) and math.isnan(hi[0])


def _chain_function() -> ca.Function:
    """A chain of divisions (a continued fraction) that CasADi lists last, and independent work."""
    x = ca.SX.sym("x", 4)
    work = x[2]
    for k in range(40):  # contracting: last-bit differences stay in the last bits
        work = 0.5 * work * x[3] + 0.3 * ca.sin(work + k)
    d = x[0]
    for _ in range(12):
        d = 1 + x[1] / d
    return ca.Function("rd_test_scalar_chain", [x], [ca.vertcat(work, d, work * d)])


def test_the_schedule_starts_the_long_chain_early_and_keeps_every_operation():
    fn = _chain_function()
    ids = [simd._OPS.get(fn.instruction_id(k), "?") for k in range(fn.n_instructions())]
    ins = [list(fn.instruction_input(k)) for k in range(fn.n_instructions())]
    outs = [list(fn.instruction_output(k)) for k in range(fn.n_instructions())]
    order, new_ins, _ = simd._schedule(ids, ins, outs)
    assert sorted(order) == list(range(len(ids)))  # a permutation
    pos = {k: j for j, k in enumerate(order)}
    for j, k in enumerate(order):  # every operand is computed before it is read
        if ids[k] not in ("OP_INPUT", "OP_CONST"):
            arity = 2 if ids[k] in simd._BINARY else 1
            assert all(pos[a] < j for a in new_ins[j][:arity])
    divs = [k for k in range(len(ids)) if ids[k] == "OP_DIV"]
    assert min(pos[k] for k in divs) < min(divs)  # the chain moved up


def test_scheduled_scalar_code_gives_the_numbers_of_casadis_order(monkeypatch, rng):
    fn = _chain_function()
    X = rng.uniform(0.5, 1.5, (50, 4))
    # both orders on this machine, whatever its level (the level only chooses the window)
    monkeypatch.setattr(simd, "schedule_window", lambda level=None: simd.SCHEDULE_WINDOW)
    code = simd.scalar_source(fn)
    scheduled = _kernel(fn, "test-scalar-chain-scheduled")
    monkeypatch.setattr(simd, "schedule_window", lambda level=None: 0)
    assert simd.scalar_source(fn) != code
    plain = _kernel(fn, "test-scalar-chain-casadi-order")
    ref = np.array(fn(X.T)).T  # CasADi's evaluator
    for x, r in zip(X, ref):
        a, b = np.asarray(scheduled(x)), np.asarray(plain(x))  # one output: its array
        # the same operations; a multiply and an add may fuse differently (last bits)
        np.testing.assert_allclose(a, b, rtol=1e-13)
        np.testing.assert_allclose(a, r, rtol=1e-13)


def test_the_schedule_is_for_levels_with_32_registers(monkeypatch):
    assert simd.schedule_window("x86-64-v3") == 0 and simd.schedule_window("baseline") in (0, simd.SCHEDULE_WINDOW)
    assert simd.schedule_window("x86-64-v4") == simd.SCHEDULE_WINDOW > 0
    fn = _chain_function()
    assert simd.scalar_source(fn, level="x86-64-v4") != simd.scalar_source(fn, level="x86-64-v3")
    monkeypatch.setattr(simd, "SCHEDULE", False)
    assert simd.schedule_window("x86-64-v4") == 0
