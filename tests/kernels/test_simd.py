"""SIMD across samples: the vector block equals the scalar path, sin/cos within 1 ulp of libm,
and the CPU level of a cached library is checked before it is loaded.

The batch driver runs whole blocks of ``RD_W`` samples (4 at x86-64-v3, 8 at x86-64-v4) in the
vector code and the remainder on scalar code (robodyn's, from the same instruction list); a
single call is always scalar. So a
batch compared with single calls of the same library compares the two paths sample by sample.
"""

from __future__ import annotations

import json
import math
import shutil
import warnings
import weakref

import casadi as ca
import numpy as np
import pytest

import robodyn as rd
from robodyn.kernels import build, evaluate, simd
from robodyn.kernels.evaluate import Kernel

pytestmark = pytest.mark.skipif(build.compiler() is None, reason="no C compiler")

VECTOR = simd.LANES[simd.cpu_level()] > 1
needs_vector = pytest.mark.skipif(not VECTOR, reason="this CPU (or compiler) has no vector level")
RTOL = 1e-13


def _kernel(fn: ca.Function, tag: str) -> Kernel:
    libs = build.kernel_library(fn.name(), tag, lambda: fn)
    sizes = [fn.nnz_in(k) for k in range(fn.n_in())]
    return Kernel(fn.name(), [f"x{k}" for k in range(fn.n_in())], sizes,
                  [f"y{k}" for k in range(fn.n_out())], [(fn.nnz_out(k),) for k in range(fn.n_out())],
                  backend="compiled", libs=libs, threads=1)


@pytest.fixture(scope="module")
def sincos():
    x = ca.SX.sym("x")
    # sin and cos of one value (one reduction for both), and each alone (of other values)
    fn = ca.Function("rd_test_sincos", [x], [ca.sin(x), ca.cos(x), ca.sin(2 * x), ca.cos(3 * x)])
    return _kernel(fn, "test-simd-sincos-1")


def _ulps(a: np.ndarray, b: np.ndarray) -> np.ndarray:
    """Distance of a from b in units of the last place of b (0 where both are equal)."""
    return np.abs(a - b) / np.spacing(np.abs(b))


@needs_vector
def test_the_library_has_the_vector_lanes_of_the_cpu_level(sincos):
    assert sincos._libs[0].rd_lanes() == simd.LANES[simd.cpu_level()]


def sin_cos_arguments(rng) -> np.ndarray:
    """The arguments the vector sin/cos is checked at (here against the host's libm, in
    test_neon against the aarch64 one): ±1e4 rad, ±4 rad, near multiples of π/2, tiny ones."""
    return np.concatenate([
        rng.uniform(-1e4, 1e4, 40_000),
        rng.uniform(-4.0, 4.0, 20_000),
        # near multiples of π/2 (cancellation in the reduction), and tiny arguments
        (np.arange(-6000, 6000) * (np.pi / 2)) * (1 + rng.uniform(-1e-15, 1e-15, 12_000)),
        rng.uniform(-1e-8, 1e-8, 1000), [0.0, -0.0, 5e-324, np.pi / 4, -np.pi / 4, 1e4, -1e4],
    ])


def test_vector_sin_cos_are_within_one_ulp_of_libm_over_1e4_rad(sincos, rng):
    x = sin_cos_arguments(rng)
    s, c, s2, c3 = sincos(x[:, None])
    ref = [np.array([f(v) for v in arg]) for f, arg in ((math.sin, x), (math.cos, x), (math.sin, 2 * x), (math.cos, 3 * x))]
    for got, want in zip((s, c, s2, c3), ref):
        assert _ulps(got[:, 0], want).max() <= 1.0


def test_vector_sin_cos_outside_the_fast_range_are_libm(sincos):
    x = np.array([1e5 * 1.0001, -3e5, 1e6, 123456789.0, 1e22, -1e300, np.inf, -np.inf, np.nan, 2.5])
    with np.errstate(invalid="ignore"):
        s, c, _, _ = sincos(x[:, None])  # one block of 8 plus a scalar remainder
    for k, v in enumerate(x):
        want_s, want_c = (math.sin(v), math.cos(v)) if math.isfinite(v) else (math.nan, math.nan)
        if abs(v) <= simd.SIN_COS_RANGE:  # the scalar remainder's 2.5: the same kernels, within 1 ulp
            assert _ulps(np.array([s[k, 0], c[k, 0]]), np.array([want_s, want_c])).max() <= 1.0, v
            continue
        assert (s[k, 0] == want_s or (math.isnan(want_s) and math.isnan(s[k, 0]))), v
        assert (c[k, 0] == want_c or (math.isnan(want_c) and math.isnan(c[k, 0]))), v


# ---------------------------------------------------------------------------- SIMD = scalar
def _models():
    arm = rd.models.planar_2r()
    return {
        # the registry's rigid kernels (shared with the other tests of the suite)
        "planar_2r": (arm, None),
        # sgn, exp and the Stribeck term (lane-wise libm operations), asymmetric Coulomb, motors
        "planar_2r friction + motors": (
            arm.with_friction(viscous=0.1, coulomb=[[0.2, 0.3], [0.1, 0.2]], static=0.5).with_motors([0.1, 0.2], [10.0, 20.0]),
            ("inverse_dynamics", "forward_dynamics", "inverse_dynamics_derivatives")),
        # LuGre friction: |q̇|, the stateful registry
        "planar_2r LuGre": (
            arm.with_friction(model="lugre", sigma0=1e4, sigma1=100.0, viscous=0.1, coulomb=1.0, static=1.5),
            ("inverse_dynamics", "friction_state_derivative")),
        # the elastic registry, smoothed friction (tanh)
        "elastic planar_2r": (rd.ElasticJointRobot(arm.with_friction(viscous=0.1, coulomb=0.2), 100.0, 0.05),
                              ("forward_dynamics", "inverse_dynamics")),
    }


def _inputs(kernel: Kernel, n: int, rng) -> list[np.ndarray]:
    return [rng.uniform(-2.0, 2.0, (n, size)) for size in kernel.in_size]


def _check_batches(kernel: Kernel, rng, n_max: int = 17) -> None:
    X = _inputs(kernel, n_max, rng)
    singles = [kernel(*[x[i] for x in X]) for i in range(n_max)]
    singles = [np.stack([s if kernel.n_out == 1 else s[k] for s in singles]) for k in range(kernel.n_out)]

    def check(got, upto, what):
        got = [got] if kernel.n_out == 1 else list(got)
        for k, (g, s) in enumerate(zip(got, singles)):
            s = s[:upto]
            np.testing.assert_allclose(g, s, rtol=RTOL, atol=RTOL * max(1.0, np.abs(s).max()),
                                       err_msg=f"{kernel.name} output {kernel.out_names[k]}, {what}")

    for n in range(1, n_max + 1):  # every remainder after whole blocks
        check(kernel(*[x[:n] for x in X]), n, f"batch of {n}")
    # misaligned (8 bytes off the vector alignment) and strided inputs, and one broadcast input
    mis = []
    for x in X:
        buf = np.empty(x.size + 1)[1:].reshape(x.shape)
        buf[...] = x
        mis.append(buf)
    check(kernel(*mis), n_max, "misaligned inputs")
    strided = [np.repeat(x, 2, axis=0)[::2] for x in X]
    assert not strided[0].flags.c_contiguous
    check(kernel(*strided), n_max, "strided inputs")
    if kernel.n_in > 1:
        first = X[0][3]
        got = kernel(first, *[x for x in X[1:]])
        ref = [kernel(first, *[x[i] for x in X[1:]]) for i in range(n_max)]
        ref = [np.stack([r if kernel.n_out == 1 else r[k] for r in ref]) for k in range(kernel.n_out)]
        got = [got] if kernel.n_out == 1 else list(got)
        for g, r in zip(got, ref):
            np.testing.assert_allclose(g, r, rtol=RTOL, atol=RTOL * max(1.0, np.abs(r).max()))


@pytest.mark.parametrize("model", list(_models()))
def test_simd_batches_equal_scalar_single_calls(model, rng):
    robot, names = _models()[model]
    dyn = rd.dynamics(robot, threads=1)
    for name in names or dyn.kernel_names:
        _check_batches(dyn.kernel(name), rng)


@pytest.mark.slow
@pytest.mark.parametrize("model", list(_models()))
def test_simd_batches_equal_scalar_on_every_kernel(model, rng):
    robot, _ = _models()[model]
    dyn = rd.dynamics(robot, threads=1)
    for name in dyn.kernel_names:
        _check_batches(dyn.kernel(name), rng)


@pytest.mark.slow
def test_simd_equals_scalar_on_every_kernel_of_the_panda_and_a_dh_chain_with_prismatic_joints(rng):
    from tests._peers import erd

    panda = rd.Robot.from_urdf(erd("panda_description/urdf/panda.urdf"), tip="panda_link8")
    for robot in (panda, rd.models.puma560()):
        dyn = rd.dynamics(robot, threads=1)
        for name in dyn.kernel_names:
            _check_batches(dyn.kernel(name), rng, n_max=19)


@needs_vector
def test_a_non_finite_result_inside_a_block_names_its_sample():
    dyn = rd.dynamics(rd.models.planar_2r(), threads=1)
    Q = np.zeros((20, 2))
    V = np.zeros((20, 2))
    V[5] = 1e200  # overflows to inf (finite inputs): an error naming sample 5
    V[2] = np.nan  # a non-finite input propagates silently (sample 2 of the same block)
    with pytest.raises(rd.NumericalError, match=r"in sample 5 of a batch of shape \(20,\)"):
        dyn.inverse_dynamics(Q, V, np.zeros(2))
    V[5] = 0.0
    tau = dyn.inverse_dynamics(Q, V, np.zeros(2))
    assert np.isnan(tau[2]).all() and np.isfinite(np.delete(tau, 2, axis=0)).all()


# ---------------------------------------------------------------------------- CPU levels
def test_the_cpu_level_override_is_checked(monkeypatch):
    monkeypatch.setenv("ROBODYN_CPU_LEVEL", "pentium")
    with pytest.raises(rd.ArgumentError, match=r"ROBODYN_CPU_LEVEL must be one of baseline.*'pentium'"):
        simd.cpu_level()
    levels = simd.levels()
    monkeypatch.setenv("ROBODYN_CPU_LEVEL", levels[-1])
    monkeypatch.setattr(simd, "detected_level", lambda: "baseline")
    if len(levels) > 1:
        with pytest.raises(rd.ArgumentError, match=r"above what this CPU and compiler support \('baseline'\)"):
            simd.cpu_level()
    monkeypatch.setenv("ROBODYN_CPU_LEVEL", "Baseline")
    assert simd.cpu_level() == "baseline"


def test_each_cpu_level_has_its_own_library_name(monkeypatch):
    names = set()
    for level in simd.levels()[: simd.level_rank(simd.detected_level()) + 1]:
        monkeypatch.setenv("ROBODYN_CPU_LEVEL", level)
        names.add(build.library_name("rd_gravity", "f" * 64))
    assert len(names) == simd.level_rank(simd.detected_level()) + 1


@needs_vector
def test_a_library_of_a_higher_cpu_level_is_refused_and_rebuilt_on_a_lower_one(tmp_path, monkeypatch):
    monkeypatch.setenv("ROBODYN_CACHE_DIR", str(tmp_path))
    monkeypatch.setattr(build, "_folders", build._Folders())
    x = ca.SX.sym("x", 2)
    fn = ca.Function("rd_test_level", [x], [ca.sin(x) * x[1]])
    high = simd.cpu_level()
    libs = build.kernel_library("rd_test_level", "test-level-1", lambda: fn)
    assert libs[0].rd_lanes() > 1
    high_path = build.library_path("rd_test_level", "test-level-1")
    assert json.loads(build.record_path(high_path).read_text())["cpu_level"] == high
    # a lower CPU (simulated): the entry it looks up holds the higher level's library (a cache
    # shared between hosts, a copied file), with a record that matches its bytes
    monkeypatch.setenv("ROBODYN_CPU_LEVEL", "baseline")
    low_path = build.library_path("rd_test_level", "test-level-1")
    assert low_path != high_path
    shutil.copyfile(high_path, low_path)
    rec = json.loads(build.record_path(high_path).read_text())
    rec["library"] = low_path.name
    build.record_path(low_path).write_text(json.dumps(rec))
    assert "built for the CPU level" in build.check_library(low_path)
    with pytest.warns(rd.KernelCacheWarning, match=rf"built for the CPU level '{high}'.*rebuilding"):
        low = build.kernel_library("rd_test_level", "test-level-1", lambda: fn)
    assert low[0].rd_lanes() == 1
    assert json.loads(build.record_path(low_path).read_text())["cpu_level"] == "baseline"
    assert build.check_library(low_path) is None
    # a record that lies about the level of the bytes is refused too
    rec = json.loads(build.record_path(low_path).read_text())
    rec.update(cpu_level=high)
    build.record_path(low_path).write_text(json.dumps(rec))
    monkeypatch.setenv("ROBODYN_CPU_LEVEL", high)
    assert "not built for the CPU level" in build.check_library(low_path)
    with warnings.catch_warnings():
        warnings.simplefilter("error")
        again = build.kernel_library("rd_test_level", "test-level-1", lambda: fn)  # its own entry: silent
    assert again[0].rd_lanes() > 1


# ---------------------------------------------------------------------------- reused result memory
def test_large_results_reuse_memory_that_nothing_references_and_never_overwrite_live_results(rng):
    from robodyn.kernels.evaluate import REUSE_BYTES

    dyn = rd.dynamics(rd.models.planar_2r(), threads=1)
    n = REUSE_BYTES // (4 * 8) + 1  # a (n, 2, 2) result just above the threshold
    Q1, Q2, Q3 = (rng.uniform(-2, 2, (n, 2)) for _ in range(3))
    addr = dyn.mass_matrix(Q1).ctypes.data  # dropped at once
    again = dyn.mass_matrix(Q2)
    assert again.ctypes.data == addr  # the same pages, no fresh mapping
    np.testing.assert_allclose(again[:3], np.stack([dyn.mass_matrix(q) for q in Q2[:3]]), rtol=RTOL, atol=RTOL)
    kept = again.copy()
    view = again[-1]  # a view keeps its base alive: never handed out again
    del again
    third = dyn.mass_matrix(Q3)
    assert third.ctypes.data != addr
    np.testing.assert_array_equal(view, kept[-1])
    fourth = dyn.mass_matrix(Q1)
    assert fourth.ctypes.data not in (addr, third.ctypes.data)  # two live results: a new array
    np.testing.assert_array_equal(view, kept[-1])
    np.testing.assert_allclose(third[:2], np.stack([dyn.mass_matrix(q) for q in Q3[:2]]), rtol=RTOL, atol=RTOL)
    # out= is untouched by the reuse: zero-copy into the caller's array
    out = np.empty((n, 2, 2))
    assert dyn.mass_matrix(Q2, out=out) is out
    np.testing.assert_array_equal(out, kept)


def test_reused_results_are_kept_per_batch_shape_for_the_last_few_shapes(rng):
    """Alternating batch sizes (a benchmark's cases, a grid and its refinement) reuse memory for
    each size; the least recently used shape beyond REUSE_SHAPES gives its buffers up."""
    from robodyn.kernels.evaluate import REUSE_BYTES, REUSE_SHAPES

    dyn = rd.dynamics(rd.models.planar_2r(), threads=1)
    sizes = [REUSE_BYTES // (4 * 8) + 1 + k for k in range(REUSE_SHAPES + 1)]
    Q = rng.uniform(-2, 2, (sizes[-1], 2))
    first = {n: dyn.mass_matrix(Q[:n]).ctypes.data for n in sizes[:-1]}  # each dropped at once
    oldest = weakref.ref(dyn.mass_matrix(Q[:sizes[0]]))  # the pool's buffer for sizes[0]
    for n in sizes[:-1]:  # every shape kept: the same memory again
        got = dyn.mass_matrix(Q[:n])
        assert got.ctypes.data == first[n], n
        np.testing.assert_allclose(got[-1], dyn.mass_matrix(Q[n - 1]), rtol=RTOL, atol=RTOL)
        del got
    assert oldest() is not None
    dyn.mass_matrix(Q[:sizes[-1]])  # one shape more: the least recently used (sizes[0]) goes
    assert oldest() is None  # its memory given back
    held = [dyn.mass_matrix(Q[:n]) for n in sizes[1:-1]]  # the others stay
    assert [h.ctypes.data for h in held] == [first[n] for n in sizes[1:-1]]


# ---------------------------------------------------------------------------- SIMD across runs
def _rollout(sk, x0, W, P, n_steps, threads=1):
    B = x0.shape[0]
    X = np.full((B, n_steps + 1, sk.n_x), np.nan)
    X[:, 0] = x0
    TAU = np.full((B, n_steps + 1, sk.n_u), np.nan)
    done = np.full(B, -1, np.int64)
    sk.rollout("rk4", X, TAU, W, P, done, 0, n_steps, final=True, threads=threads)
    return X, TAU, done


def test_rk4_rollout_blocks_of_runs_equal_the_scalar_loop_run_by_run(rng):
    from robodyn.kernels.rollout import StepKernels

    arm = rd.models.planar_2r().with_friction(viscous=0.1, coulomb=0.2, static=0.3)
    sk = StepKernels(rd.dynamics(arm, threads=1), "pd_gravity")
    B, N = 11, 200  # one block (4 or 8 runs) and a remainder run on the scalar path
    x0 = rng.uniform(-1, 1, (B, sk.n_x))
    W = rng.uniform(-1, 1, (B, 1, sk.n_w1))  # a set-point per run, held
    P = np.concatenate([[1e-3], -50 * np.ones(sk.n_u), 50 * np.ones(sk.n_u), 40 * np.ones(2), 4 * np.ones(2)])
    assert P.size == sk.n_p
    sk.rhs()
    assert sk._rhs_libs[0].rd_lanes() == simd.LANES[simd.cpu_level()]  # the vector right-hand side
    x0[3, 2:] = [1e200, -1e200]  # run 3 overflows at once (stops at step 0); its block goes on
    with np.errstate(all="ignore"):
        X, TAU, done = _rollout(sk, x0, W, P, N)
        two = _rollout(sk, x0, W, P, N, threads=2)
    assert done[3] == 0 and (np.delete(done, 3) == -1).all()
    for r in range(B):  # each run alone: the scalar loop
        with np.errstate(all="ignore"):
            Xr, TAUr, doner = _rollout(sk, x0[r:r + 1], W[r:r + 1], P, N)
        assert doner[0] == done[r]
        stop = N + 1 if done[r] < 0 else done[r] + 2
        np.testing.assert_allclose(X[r, :stop], Xr[0, :stop], rtol=1e-12, atol=1e-12, err_msg=f"run {r}")
        np.testing.assert_allclose(TAU[r, :stop - 1], TAUr[0, :stop - 1], rtol=1e-12, atol=1e-12)
        np.testing.assert_array_equal(np.isnan(X[r]), np.isnan(Xr[0]))  # nothing written after the stop
    np.testing.assert_array_equal(two[0], X)  # threads split at whole blocks: identical


def test_kernels_in_pieces_equal_one_piece_and_casadis_own_code(monkeypatch, rng):
    """Large kernels are cut into pieces (values across a boundary go through memory); robodyn's
    scalar code replaces CasADi's C code. Both keep the numbers: here every kernel counts as
    large (pieces of 7 instructions), against one piece with CasADi's scalar code."""
    fn = rd.dynamics(rd.models.planar_2r().with_friction(viscous=0.1, coulomb=[[0.2, 0.3], [0.1, 0.2]], static=0.5),
                     backend="casadi").function("inverse_dynamics")
    monkeypatch.setattr(simd, "SPLIT_ABOVE", 0)
    monkeypatch.setattr(simd, "CHUNK", 7)
    (code, _), vector = build._source_parts(fn, "", simd.cpu_level())
    n_pieces = -(-fn.n_instructions() // 7)
    assert f"rd_scalar_{n_pieces - 1}(W, op, ip);" in code and f"rd_scalar_{n_pieces}(" not in code
    assert "casadi_f0" not in code  # not CasADi's code
    if VECTOR:
        assert f"rd_block_{n_pieces - 1}(W, vout, ip);" in vector
    pieces = _kernel(fn, "test-simd-pieces-1")
    _check_batches(pieces, rng)  # vector pieces = scalar pieces (batch sizes 1-17, strides)
    monkeypatch.setattr(simd, "SPLIT_ABOVE", 10**9)
    monkeypatch.setattr(build, "_OWN_SCALAR", False)
    assert "casadi_f0" in build._source_parts(fn, "", simd.cpu_level())[0][0]
    whole = _kernel(fn, "test-simd-casadi-code-1")
    X = _inputs(pieces, 17, rng)
    X[1][3] = 0.0  # sgn(0) = 0 (Coulomb, Stribeck) on both
    for a, b in ((pieces(*X), whole(*X)), (pieces(*[x[5] for x in X]), whole(*[x[5] for x in X]))):
        np.testing.assert_allclose(a, b, rtol=RTOL, atol=RTOL * np.abs(b).max())
    assert np.ptp(pieces(*X)) > 0  # not a constant


# ---------------------------------------------------------------------------- persistent workers
def test_the_worker_pool_serves_repeated_concurrent_and_forked_batches(rng):
    """Batches of more than one thread run on workers that persist between calls: the same bits
    for 1, 2 and 3 threads on every call, a second Python thread's batch meanwhile (the pool is
    busy: it starts its own threads), and a forked child (no workers there: it starts afresh)."""
    import multiprocessing
    import threading

    dyn = {t: rd.dynamics(rd.models.planar_2r(), threads=t) for t in (1, 2, 3)}
    Q, V, A = (rng.uniform(-2, 2, (4099, 2)) for _ in range(3))  # above the threaded minimum, a remainder
    ref = dyn[1].inverse_dynamics(Q, V, A)
    for _ in range(20):
        for t in (2, 3):
            np.testing.assert_array_equal(dyn[t].inverse_dynamics(Q, V, A), ref)
    errors = []

    def other():
        try:
            for _ in range(30):
                np.testing.assert_array_equal(dyn[2].inverse_dynamics(Q, V, A), ref)
        except Exception as exc:  # noqa: BLE001 - reported below
            errors.append(exc)

    threads = [threading.Thread(target=other) for _ in range(2)]
    for th in threads:
        th.start()
    for th in threads:
        th.join(timeout=60)
    assert not errors and not any(th.is_alive() for th in threads)
    _FORKED[:] = [dyn[2]]
    ctx = multiprocessing.get_context("fork")
    with ctx.Pool(1) as pool:  # the child inherits the loaded libraries, not their workers
        got = pool.apply_async(_batch_in_child, (Q, V, A)).get(timeout=60)
    np.testing.assert_array_equal(got, ref)


_FORKED: list = []  # the kernel set a forked child uses


def _batch_in_child(Q, V, A):
    return _FORKED[0].inverse_dynamics(Q, V, A)


@needs_vector
def test_streamed_results_equal_the_scalar_path(monkeypatch, rng):
    """Large results of wide rows are streamed to memory (non-temporal stores of whole lines,
    staged per block, a line's part at a block's end carried into the next): here every batch
    streams, for batch sizes 1-17, misaligned and strided inputs, and into an ``out=`` that is
    off the vector boundary by one double."""
    monkeypatch.setattr(build, "STREAM_BYTES", 0)
    monkeypatch.setattr(build, "STREAM_ROW", 1)
    fn = rd.dynamics(rd.models.planar_3r(), backend="casadi").function("inverse_dynamics_derivatives")
    (_, driver), vector = build._source_parts(fn, "", simd.cpu_level())
    assert "#define RD_STREAM_BYTES 0LL" in driver and "#define RD_STREAM_ROW 1" in driver
    kernel = _kernel(fn, "test-simd-stream-1")
    _check_batches(kernel, rng)
    X = _inputs(kernel, 21, rng)
    ref = [kernel(*[x[i] for x in X]) for i in range(21)]
    outs = []
    for size in kernel.out_sizes:
        buf = np.empty(21 * size + 1)[1:].reshape(21, size)  # 8 bytes off a 16-byte boundary at least
        outs.append(buf)
    got = kernel(*X, out=outs)
    for k in range(kernel.n_out):
        want = np.stack([r[k] for r in ref])
        np.testing.assert_allclose(got[k], want, rtol=RTOL, atol=RTOL * np.abs(want).max())


@needs_vector
@pytest.mark.parametrize("threads", [1, 2])
def test_streamed_rows_carry_partial_lines_and_touch_nothing_else(monkeypatch, rng, threads):
    """Streamed results equal the plain stores' bit for bit over many blocks and chunks (a
    line's part at the end of one block is completed by the next; the first and last lines of
    a chunk are shared with other rows), whatever the offset of ``out=`` within a cache line;
    a non-finite sample inside a chunk sends its block to the scalar path in the middle of the
    stream; not one byte before or after the output arrays is written."""
    fn = rd.dynamics(rd.models.planar_3r(), backend="casadi").function("inverse_dynamics_derivatives")
    plain = _kernel(fn, "test-simd-stream-plain")
    monkeypatch.setattr(build, "STREAM_BYTES", 0)
    monkeypatch.setattr(build, "STREAM_ROW", 1)
    streamed = _kernel(fn, "test-simd-stream-carry")
    n = 2563  # 10 chunks of 256 samples (two threads share them), then a remainder of 3
    assert n >= evaluate._PARALLEL_MIN
    X = _inputs(plain, n, rng)
    X[0][700] = np.nan  # inside the third chunk
    plain.threads = streamed.threads = threads
    want = plain(*X)
    for offset in range(8):  # doubles from a 64-byte line boundary
        bigs, outs = [], []
        for size in plain.out_sizes:
            raw = np.empty(n * size + 16)
            shift = (-raw.ctypes.data // 8) % 8  # raw[shift] is on a line boundary
            big = raw[shift:shift + n * size + 8]
            big[:] = -7.25
            bigs.append(big)
            outs.append(big[offset:offset + n * size].reshape(n, size))
        got = streamed(*X, out=outs)
        for k in range(plain.n_out):
            np.testing.assert_array_equal(got[k], want[k], err_msg=f"output {k}, offset {offset}")
            assert not np.isfinite(got[k][700]).all()
            rest = np.concatenate([bigs[k][:offset], bigs[k][offset + n * plain.out_sizes[k]:]])
            assert np.all(rest == -7.25), f"bytes outside output {k} written (offset {offset})"
