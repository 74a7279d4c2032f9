"""Hostile use of the batch driver and the kernel calls (review of the shared driver's
streaming, its worker steering and the reused result buffers).

Each test is a defect found by the review (written first, failing) or a probe of an edge that
held: every result is compared with single-sample calls (to 1e-13 of the largest entry: the
vector blocks and the scalar path differ by FMA contraction) or with a reference batch bit for
bit (the same samples go through the same path whatever the threads, ``out=`` or its offset).
"""

from __future__ import annotations

import json
import os
import re
import subprocess
import sys
import textwrap
import threading

import numpy as np
import pytest

import robodyn as rd
from robodyn.kernels import build, evaluate
from tests.kernels._subprocess import SRC

pytestmark = pytest.mark.skipif(build.compiler() is None, reason="no C compiler")

ROBOT = rd.models.planar_2r()


@pytest.fixture
def rng():
    return np.random.default_rng(11)


def _rows(dyn, name, args):
    """The single-sample results of kernel ``name`` for every row of ``args`` (as arrays)."""
    k = dyn.kernel(name)
    rows = [k(*[a[i] for a in args]) for i in range(len(args[0]))]
    if k.n_out == 1:
        return [np.stack(rows)]
    return [np.stack([r[j] for r in rows]) for j in range(k.n_out)]


def _close(got, want):
    np.testing.assert_allclose(got, want, rtol=1e-13, atol=1e-13 * max(1.0, np.abs(want).max()))


# ------------------------------------------------------------------ batch sizes (held)
@pytest.mark.parametrize("threads", [1, 2])
def test_batch_sizes_around_blocks_and_chunks_equal_single_calls(threads, rng):
    """Sizes 1..17 (blocks of 4 or 8 and their remainders), 255..259 (the 256-sample chunk),
    2047..2050 (the threaded minimum): the batch equals its rows called one by one, and the
    same bits for one and two threads."""
    dyn = rd.dynamics(ROBOT, threads=threads)
    one = rd.dynamics(ROBOT, threads=1)
    for n in [*range(1, 18), 255, 256, 257, 258, 259, 2047, 2048, 2049, 2050]:
        args = [rng.uniform(-2, 2, (n, 2)) for _ in range(3)]
        for name in ("inverse_dynamics", "inverse_dynamics_derivatives"):
            got = dyn.kernel(name)(*args)
            got = got if isinstance(got, tuple) else (got,)
            ref = one.kernel(name)(*args)
            ref = ref if isinstance(ref, tuple) else (ref,)
            rows = _rows(one, name, args) if n < 300 or n == 2050 else None
            for j, g in enumerate(got):
                np.testing.assert_array_equal(g, ref[j])
                if rows is not None:
                    _close(g, rows[j])


# ------------------------------------------------------------------ out= aliasing an input (defect)
def test_out_overlapping_an_input_gives_the_numbers_of_separate_arrays(rng):
    """``out=`` that shares memory with an input (here: a view one sample further on in the
    same buffer, so each sample's result lands on the next sample's input before it is read)
    must give the results of separate arrays, as NumPy's ufuncs do. Before the fix the
    inverse dynamics of a 5000-sample batch were off by up to ~70 N·m."""
    dyn = rd.dynamics(ROBOT, threads=2)
    n = 5000
    Q, V, A = (rng.uniform(-2, 2, (n, 2)) for _ in range(3))
    want = dyn.inverse_dynamics(Q, V, A).copy()
    for shift in (1, -1):
        buf = np.zeros(2 * n + 2)
        base = 2 if shift < 0 else 0
        buf[base:base + 2 * n] = Q.ravel()
        q = buf[base:base + 2 * n].reshape(n, 2)
        out = buf[base + 2 * shift:base + 2 * shift + 2 * n].reshape(n, 2)
        got = dyn.inverse_dynamics(q, V, A, out=out)
        assert got is out
        np.testing.assert_array_equal(got, want)
    # the same array as input and output, and one sample (the scalar path)
    for k in range(3):
        args = [Q.copy(), V.copy(), A.copy()]
        np.testing.assert_array_equal(dyn.inverse_dynamics(*args, out=args[k]), want)
    buf = np.concatenate([Q[0], [0.0]])
    got = dyn.inverse_dynamics(buf[:2], V[0], A[0], out=buf[1:])
    _close(got, _rows(dyn, "inverse_dynamics", [Q[:1], V[:1], A[:1]])[0][0])
    slow = rd.dynamics(ROBOT, backend="casadi")
    q = Q.copy()
    _close(slow.inverse_dynamics(q, V, A, out=q), want)
    # the inputs are not changed through an out= that does not overlap them
    Q0 = Q.copy()
    dyn.inverse_dynamics(Q, V, A, out=np.empty((n, 2)))
    np.testing.assert_array_equal(Q, Q0)


def test_outputs_that_share_memory_are_refused(rng):
    """Two outputs of a kernel given the same array (or overlapping views) would leave only
    the last output's numbers in both: a clear ShapeError naming the outputs instead."""
    dyn = rd.dynamics(ROBOT)
    k = dyn.kernel("inverse_dynamics_derivatives")
    n = 300
    Q, V, A = (rng.uniform(-2, 2, (n, 2)) for _ in range(3))
    same = np.empty((n, 2, 2))
    with pytest.raises(rd.ShapeError, match=r"out\[0\] \(dtau_dq\) and out\[2\] \(M\) share memory"):
        k(Q, V, A, out=(same, np.empty((n, 2, 2)), same))
    buf = np.empty(3 * 4 * n + 1)
    views = [buf[j * 4 * n:(j + 1) * 4 * n].reshape(n, 2, 2) for j in range(3)]
    views[1] = buf[4 * n + 1:8 * n + 1].reshape(n, 2, 2)  # overlaps the last entry of views[2]'s start
    with pytest.raises(rd.ShapeError, match=r"out\[1\] \(dtau_dqd\) and out\[2\] \(M\) share memory"):
        k(Q, V, A, out=views)
    with pytest.raises(rd.ShapeError, match="share memory"):
        k(Q[0], V[0], A[0], out=(same[0], same[0], np.empty((2, 2))))
    slow = rd.dynamics(ROBOT, backend="casadi").kernel("inverse_dynamics_derivatives")
    with pytest.raises(rd.ShapeError, match=r"out\[0\] \(dtau_dq\) and out\[2\] \(M\) share memory"):
        slow(Q, V, A, out=(same, np.empty((n, 2, 2)), same))
    # adjacent views of one buffer (no byte shared) are fine: the same numbers as fresh arrays
    buf = np.empty(3 * 4 * n)
    views = [buf[j * 4 * n:(j + 1) * 4 * n].reshape(n, 2, 2) for j in range(3)]
    got = k(Q, V, A, out=views)
    for g, w in zip(got, k(Q, V, A)):
        np.testing.assert_array_equal(g, w)


# ------------------------------------------------------------------ reused result buffers (defect)
def test_a_reused_result_buffer_changed_by_its_last_holder_is_not_handed_out():
    """A large result (>= 1 MiB, reused once nothing holds it) that its last holder reshaped in
    place, gave another dtype or made read-only must not come back from the next call as it is:
    before the fix the next call returned an int64 array holding the bits of the doubles (or a
    (n, 4) array, or a read-only one written behind its flag)."""
    n = 50_000  # (n, 2, 2) doubles: 1.6 MB
    Q = np.random.default_rng(0).uniform(-2, 2, (n, 2))
    for change in ("shape", "dtype", "readonly"):
        dyn = rd.Dynamics(ROBOT)  # kernels of their own: an empty shelf
        want = dyn.mass_matrix(Q).copy()
        M = dyn.mass_matrix(Q)
        if change == "shape":
            M.shape = (n, 4)
        elif change == "dtype":
            M.dtype = np.int64
        else:
            M.flags.writeable = False
        del M
        got = dyn.mass_matrix(Q)
        assert got.shape == (n, 2, 2) and got.dtype == np.float64 and got.flags.writeable, change
        np.testing.assert_array_equal(got, want)
        # the memory of an unchanged result is still reused (the shelf works after the swap)
        ptr = got.ctypes.data
        del got
        assert dyn.mass_matrix(Q).ctypes.data == ptr


_TRACED_IMPORT_CHILD = textwrap.dedent("""
    import json, sys
    import numpy as np
    def tracer(frame, event, arg):  # a debugger that shows the variables of robodyn's frames
        if frame.f_code.co_filename.endswith("evaluate.py"):
            frame.f_locals
            return tracer
        return None
    sys.settrace(tracer)
    import robodyn as rd
    sys.settrace(None)
    dyn = rd.dynamics(rd.models.planar_2r())
    rng = np.random.default_rng(0)
    Q1, Q2 = rng.uniform(-2, 2, (50_000, 2)), rng.uniform(-2, 2, (50_000, 2))
    want = dyn.mass_matrix(Q1).copy()
    M1 = dyn.mass_matrix(Q1)
    M2 = dyn.mass_matrix(Q2)    # M1 is held: its memory must not be taken
    sys.settrace(tracer)        # and the other way round: traced calls, a result dropped
    del M2
    M3 = dyn.mass_matrix(Q2)
    sys.settrace(None)
    print(json.dumps([bool(np.array_equal(M1, want)), M1.ctypes.data != M3.ctypes.data]))
""")


def test_a_held_result_is_not_reused_after_robodyn_was_imported_under_a_debugger():
    """The reference count of a result that only the shelf holds used to be measured once, at
    import: imported under a tracer that reads the frames' variables (a debugger stepping
    through the import, a conditional breakpoint), that count was one too high, and every later
    call handed out the memory of a result still held (M1 above became M2's numbers). Now it is
    measured in each call, beside the buffers, and the smaller count is used."""
    env = dict(os.environ, PYTHONPATH=str(SRC))
    res = subprocess.run([sys.executable, "-c", _TRACED_IMPORT_CHILD], capture_output=True, text=True, timeout=120,
                         env=env, check=False)
    assert res.returncode == 0, res.stderr
    assert json.loads(res.stdout.strip().splitlines()[-1]) == [True, True]


def test_two_python_threads_never_share_a_live_result(rng):
    """Two Python threads call the same kernel at once with large results (reused buffers) and
    with ``out=``: every result is right and stays right while it is held."""
    dyn = rd.dynamics(ROBOT, threads=2)
    n = 70_000
    Qs = [rng.uniform(-2, 2, (n, 2)) for _ in range(2)]
    wants = [dyn.mass_matrix(Q).copy() for Q in Qs]
    errors: list[str] = []

    def work(seed: int) -> None:
        held = []
        out = np.empty((n, 2, 2))
        for it in range(12):
            j = (it + seed) % 2
            held.append((dyn.mass_matrix(Qs[j]), j))
            if len(held) > 3:
                held.pop(0)
            if dyn.mass_matrix(Qs[1 - j], out=out) is not out or not np.array_equal(out, wants[1 - j]):
                errors.append(f"thread {seed}: out= wrong at call {it}")
            for arr, jj in held:
                if not np.array_equal(arr, wants[jj]):
                    errors.append(f"thread {seed}: a held result changed at call {it}")
                    return

    threads = [threading.Thread(target=work, args=(s,)) for s in range(2)]
    for t in threads:
        t.start()
    for t in threads:
        t.join()
    assert not errors, errors


# ------------------------------------------------------------------ threads= (defect: huge counts)
_THREADS_CHILD = textwrap.dedent("""
    import json
    import numpy as np
    import robodyn as rd
    from robodyn.kernels import build
    robot = rd.models.planar_2r()
    Q = np.random.default_rng(0).uniform(-2, 2, (2048, 2))  # 8 chunks of 256 samples
    want = rd.dynamics(robot, threads=1).gravity(Q)
    out = []
    for threads in (2**31, 2**32 + 2, 10**30):
        got = rd.Dynamics(robot, threads=threads).gravity(Q)
        out.append([bool(np.array_equal(got, want)), len(build.last_batch())])
    print(json.dumps(out))
""")


def test_huge_thread_counts_are_not_wrapped_by_the_c_int():
    """A thread count beyond the driver's maximum (64) runs on as many threads as the batch has
    chunks (8 here), never on a count wrapped by the C int: 2**32 + 2 used to run on 2 threads,
    2**31 on one. (In a child: the pool's eight threads stay out of this process.)"""
    env = dict(os.environ, PYTHONPATH=str(SRC))
    res = subprocess.run([sys.executable, "-c", _THREADS_CHILD], capture_output=True, text=True, timeout=120,
                         env=env, check=False)
    assert res.returncode == 0, res.stderr
    assert json.loads(res.stdout.strip().splitlines()[-1]) == [[True, 8]] * 3
    for bad in (0, -1, True, 1.5, "2", 2.0):
        with pytest.raises(rd.ArgumentError, match="threads must be a positive integer"):
            rd.dynamics(ROBOT, threads=bad)


def test_the_default_thread_count_is_the_cpus_this_process_may_use(monkeypatch):
    """Under ``taskset``/a container's cpuset the default is the CPUs of the affinity mask, not
    all of the machine's (two threads on one CPU only add the cost of the second)."""
    monkeypatch.delenv("ROBODYN_THREADS", raising=False)
    if hasattr(os, "sched_getaffinity"):
        assert evaluate.default_threads() == len(os.sched_getaffinity(0))
        monkeypatch.setattr(os, "sched_getaffinity", lambda pid: {0})
        assert evaluate.default_threads() == 1
    monkeypatch.setenv("ROBODYN_THREADS", "3")
    assert evaluate.default_threads() == 3


# ------------------------------------------------------------------ non-finite samples (held)
@pytest.mark.parametrize("n", [2050, 10_001])
def test_the_first_failing_sample_at_chunk_boundaries_is_named_for_any_threads(n):
    """Overflowing samples on both sides of chunk boundaries (NaN inputs elsewhere propagate,
    unchecked): the smallest failing index is named with 1 and 2 threads."""
    q = np.zeros((n, 2))
    qd = np.zeros((n, 2))
    qdd = np.zeros((n, 2))
    chunk = 256
    bad = [chunk - 1, chunk, 5 * chunk + 1, n - 1]
    q[chunk - 2, 0] = np.nan  # a non-finite input: its result is NaN, no error
    for threads in (1, 2):
        dyn = rd.dynamics(ROBOT, threads=threads)
        for first in bad:
            qd[:] = 0.0
            for i in bad:
                if i >= first:
                    qd[i, 1] = 1e300
            with pytest.raises(rd.NumericalError, match=rf"in sample {first} of a batch of shape \({n},\)"):
                dyn.inverse_dynamics(q, qd, qdd)


# ------------------------------------------------------------------ CPU affinity (defect: steering)
_AFFINITY_CHILD = textwrap.dedent("""
    import json, os, threading, time
    import numpy as np
    import robodyn as rd
    robot = rd.models.planar_2r()
    dyn = rd.dynamics(robot, threads=2)
    Q = np.random.default_rng(0).uniform(-2, 2, (10_001, 2))
    want = rd.dynamics(robot, threads=1).mass_matrix(Q)
    before = set(os.listdir("/proc/self/task"))
    ok = bool(np.array_equal(dyn.mass_matrix(Q), want))   # the pool's worker starts
    workers = set(os.listdir("/proc/self/task")) - before
    os.sched_setaffinity(0, {0})   # this thread only (Linux): the worker keeps its own mask
    def allowed(t):
        with open(f"/proc/self/task/{t}/status") as fh:
            line = next(l for l in fh if l.startswith("Cpus_allowed_list:"))
        return line.split(":")[1].strip()
    masks = []
    for pause in (0.02, 0.05, 0.2):   # the worker stops spinning and sleeps
        time.sleep(pause)
        ok &= bool(np.array_equal(dyn.mass_matrix(Q), want))
        masks = sorted(allowed(t) for t in workers if os.path.exists(f"/proc/self/task/{t}"))
        if masks and all(m == "0" for m in masks):
            break
    t0 = time.perf_counter()
    for _ in range(20):
        ok &= bool(np.array_equal(dyn.mass_matrix(Q), want))
    print(json.dumps({"ok": ok, "masks": masks, "workers": len(workers), "s": time.perf_counter() - t0}))
""")


@pytest.mark.skipif(not os.path.isdir("/proc/self/task") or not hasattr(os, "sched_setaffinity")
                    or len(os.sched_getaffinity(0)) < 2 or 0 not in os.sched_getaffinity(0),
                    reason="needs Linux and two CPUs, CPU 0 among them")
def test_workers_follow_a_caller_restricted_to_one_cpu():
    """A caller restricted to CPU 0 after the pool started (e.g. to leave CPU 1 to a control
    loop) with threads=2: right results, no stall, and the sleeping worker, when woken, is put
    on the caller's CPU instead of staying where an earlier steering put it (before the fix it
    kept the CPUs it had: the caller's CPU was the only one, so nothing was set)."""
    env = dict(os.environ, PYTHONPATH=str(SRC))
    res = subprocess.run([sys.executable, "-c", _AFFINITY_CHILD], capture_output=True, text=True, timeout=120,
                         env=env, check=False)
    assert res.returncode == 0, res.stderr
    got = json.loads(res.stdout.strip().splitlines()[-1])
    assert got["ok"]
    assert got["workers"] >= 1 and got["masks"] and all(m == "0" for m in got["masks"]), got
    assert got["s"] < 20, got  # 20 calls of 10^4 samples: milliseconds each, never a stall


# ------------------------------------------------------------------ small thread stacks (defect: a crash)
_SMALL_STACK_CHILD = textwrap.dedent("""
    import json, threading
    import numpy as np
    import robodyn as rd
    k = rd.dynamics(rd.models.planar_2r(), threads=2).kernel("inverse_dynamics_derivatives")
    X = [np.random.default_rng(0).uniform(-2, 2, (5000, 2)) for _ in range(3)]
    want = [w.copy() for w in k(*X)]
    threading.stack_size(32 * 1024)   # Python's smallest thread stack
    got = []
    t = threading.Thread(target=lambda: got.append(k(*X)))
    t.start(); t.join()
    print(json.dumps(all(np.array_equal(a, b) for a, b in zip(got[0], want))))
""")


def test_a_batch_runs_on_the_smallest_thread_stack_python_allows():
    """A batch called from a thread started with ``threading.stack_size(32 KiB)`` used to crash
    the process (SIGSEGV): the driver's block loop kept 20 KiB of pointer arrays on the stack,
    sized for the largest kernel it accepts (32 signals x 16 lanes), beside the vector code's
    own frame. They are sized for the kernel now."""
    env = dict(os.environ, PYTHONPATH=str(SRC))
    res = subprocess.run([sys.executable, "-c", _SMALL_STACK_CHILD], capture_output=True, text=True, timeout=120,
                         env=env, check=False)
    assert res.returncode == 0, f"return code {res.returncode}: {res.stderr[-2000:]}"
    assert json.loads(res.stdout.strip().splitlines()[-1]) is True
