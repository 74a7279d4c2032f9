"""The shared driver (robodyn_shim): one library runs every kernel library through its table.

Kernel libraries are plain C (no ``Python.h``, no batch driver); the driver is built once per
cache folder, found by ``robodyn cache`` and rebuilt after a clear. Its batches split the
samples into one home range per thread, the others' left-overs taken by whoever is free: the
results and the first failing sample named must not depend on the number of threads.
"""

from __future__ import annotations

import collections
import ctypes
import math
import os
import threading
import time

import numpy as np
import pytest

import robodyn as rd
from robodyn.kernels import build, cache

pytestmark = pytest.mark.skipif(build.compiler() is None, reason="no C compiler")


@pytest.fixture
def fresh_cache(tmp_path, monkeypatch):
    monkeypatch.setenv("ROBODYN_CACHE_DIR", str(tmp_path))
    monkeypatch.setattr(build, "_folders", build._Folders())
    monkeypatch.setattr(build, "_shims", {})
    monkeypatch.setattr(build, "_by_content", collections.OrderedDict())  # nothing compiled before
    return tmp_path / "kernels"


def test_kernel_libraries_are_plain_c_run_by_one_shared_driver(fresh_cache):
    robot = rd.models.planar_2r()
    dyn = rd.Dynamics(robot)
    dyn.gravity([0.1, 0.2])
    dyn.mass_matrix([0.1, 0.2])
    shims = sorted(fresh_cache.glob("robodyn_shim_*.so"))
    kernels = sorted(fresh_cache.glob("rd_*.so"))
    assert len(shims) == 1 and [p.name.split("_")[1] for p in kernels] == ["gravity", "mass"]
    assert shims[0].name == build.shim_name() and build.check_library(shims[0]) is None
    for lib in kernels:
        blob = lib.read_bytes()
        assert b"rd_kernel_table" in blob
        assert b"PyCFunction_New" not in blob and b"pthread_create" not in blob  # no Python, no threads
    src = build.c_source(dyn.function("gravity"))
    assert "Python.h" not in src and "rd_batch" not in src
    assert "PyCFunction_New" in build.shim_source() and "pthread_create" in build.shim_source()
    info = cache.info(fresh_cache)
    assert info.libraries == 3 and info.by_kernel == {"robodyn_shim": 1, "rd_gravity": 1, "rd_mass_matrix": 1}


def test_the_driver_is_rebuilt_after_a_clear(fresh_cache):
    robot = rd.models.pendulum()
    g = rd.Dynamics(robot).gravity([0.3])
    assert cache.clear(fresh_cache) == 2 and not list(fresh_cache.glob("*.so"))
    build._shims.clear()  # a new process: nothing loaded
    again = rd.Dynamics(robot).gravity([0.3])
    assert again == pytest.approx(g, rel=0, abs=0)
    assert len(list(fresh_cache.glob("robodyn_shim_*.so"))) == 1


def test_a_table_of_another_layout_is_refused(fresh_cache):
    """The driver checks a table before it runs it: another layout (a stale library of another
    robodyn) is refused at load time, and rd_t_batch returns its 'unsupported' status."""
    robot = rd.models.pendulum()
    lib, _ = build.kernel_library("rd_gravity", rd.Dynamics(robot).fingerprint,
                                  lambda: rd.Dynamics(robot)._flat_function("gravity"))
    driver = build.shim()[0]
    lib.rd_kernel_table.restype = ctypes.c_void_p
    table = lib.rd_kernel_table()
    assert driver.rd_t_accepts(table) == 1
    size = 160  # bytes: the layout is smaller than this
    copy = (ctypes.c_char * size).from_buffer_copy(ctypes.string_at(table, size))
    ctypes.c_int.from_buffer(copy, 0).value = 999  # abi
    assert driver.rd_t_accepts(ctypes.addressof(copy)) == 0
    driver.rd_t_batch.restype = ctypes.c_int
    status = driver.rd_t_batch(ctypes.c_void_p(ctypes.addressof(copy)), ctypes.c_longlong(4), None, None, None, 1, None)
    assert status == -2


@pytest.mark.parametrize("threads", [2, 3])
def test_every_sample_is_evaluated_once_whatever_the_threads(threads, rng):
    dyn1 = rd.dynamics(rd.models.planar_2r(), threads=1)
    dynt = rd.dynamics(rd.models.planar_2r(), threads=threads)
    for n in (2048, 2049, 5003, 40_000):
        Q, V, A = (rng.uniform(-2, 2, (n, 2)) for _ in range(3))
        want = dyn1.inverse_dynamics(Q, V, A)
        got = dynt.inverse_dynamics(Q, V, A)
        assert np.array_equal(got, want)  # the same path for every sample: bit for bit
        shares = build.last_batch()
        assert sum(s[2] for s in shares) == n and len(shares) == min(threads, math.ceil(n / 256))
        for started, finished, done in shares:
            assert done == 0 or 0 <= started <= finished


def test_the_first_failing_sample_is_named_whatever_the_threads():
    """Failures in both halves (the caller's and the worker's home range): the smallest index
    is the one named, with 1, 2 and 3 threads."""
    robot = rd.models.planar_2r()
    n = 20_000
    tau = np.zeros((n, 2))
    q = np.zeros((n, 2))
    qd = np.zeros((n, 2))
    bad = [13_000, 4_321, 17_777]
    for i in bad:
        qd[i, 0] = 1e300  # overflows in the velocity products: a non-finite result from finite inputs
    for threads in (1, 2, 3):
        dyn = rd.dynamics(robot, threads=threads)
        for _ in range(10):  # whichever thread comes first (or alone: a worker may be kept off its core)
            with pytest.raises(rd.NumericalError, match=rf"in sample {min(bad)} of a batch of shape \({n},\)"):
                dyn.inverse_dynamics(q, qd, tau)
    qd[4_321, 0] = 0.0
    for threads in (1, 2, 3):
        with pytest.raises(rd.NumericalError, match=r"in sample 13000 of a batch"):
            rd.dynamics(robot, threads=threads).inverse_dynamics(q, qd, tau)


@pytest.fixture
def rng():
    return np.random.default_rng(7)


def test_kernels_of_the_same_code_are_compiled_once(fresh_cache, caplog):
    """A robot without motors or friction: inverse dynamics, its rigid-body part and the motor
    variant are the same code (so are the two mass matrices); build() compiles each once and
    stores the library under every name, with its record."""
    robot = rd.models.planar_2r()
    names = ("inverse_dynamics", "rigid_inverse_dynamics", "motor_inverse_dynamics", "mass_matrix",
             "motor_mass_matrix", "gravity")
    with caplog.at_level("INFO", logger="robodyn.kernels.build"):
        dyn = rd.Dynamics(robot).build(names)
    compiled = sorted(r.args[0] for r in caplog.records if r.msg == "compiling kernel %s")
    reused = sorted(r.args[0] for r in caplog.records if "its library reused" in r.msg)
    assert compiled == ["rd_gravity", "rd_inverse_dynamics", "rd_mass_matrix", "robodyn_shim"]
    assert reused == ["rd_motor_inverse_dynamics", "rd_motor_mass_matrix", "rd_rigid_inverse_dynamics"]
    for nm in names:
        (lib,) = fresh_cache.glob(f"rd_{nm}_*.so")
        assert build.check_library(lib) is None
    q, qd, qdd = [0.3, -0.2], [0.5, 1.0], [0.1, 0.2]
    ref = rd.dynamics(robot, backend="casadi")
    for nm in names[:3]:
        args = (q, qd, qdd)
        assert np.allclose(getattr(dyn, nm)(*args), getattr(ref, nm)(*args), rtol=1e-12, atol=1e-12)
    assert np.allclose(dyn.motor_mass_matrix(q), ref.motor_mass_matrix(q), rtol=1e-12, atol=1e-12)


def test_build_workers_must_be_a_positive_integer():
    with pytest.raises(rd.ArgumentError, match="workers must be a positive integer"):
        rd.dynamics(rd.models.pendulum()).build(workers=0)


def test_an_empty_batch_through_the_ctypes_entry():
    dyn = rd.dynamics(rd.models.planar_2r(), threads=2)
    k = dyn.kernel("gravity")
    assert k._batch(0, None, None, None, 2, None) == 0
    assert dyn.gravity(np.empty((0, 2))).shape == (0, 2)


def _allowed(task: str) -> set[int]:
    """The CPUs a thread of this process may run on (``/proc/self/task/<tid>/status``)."""
    cpus: set[int] = set()
    with open(f"/proc/self/task/{task}/status") as fh:
        text = next(line for line in fh if line.startswith("Cpus_allowed_list:")).split(":")[1].strip()
    for part in text.split(","):
        lo, _, hi = part.partition("-")
        cpus.update(range(int(lo), int(hi or lo) + 1))
    return cpus


@pytest.mark.skipif(not os.path.isdir("/proc/self/task") or len(os.sched_getaffinity(0)) < 2,
                    reason="needs Linux and two CPUs")
def test_sleeping_workers_are_woken_off_the_callers_cpu_then_get_its_cpus_back(rng):
    """A worker woken from sleep is first kept off the CPU the caller runs on (Linux may queue a
    woken thread on its waker's CPU, where it waits until the batch is over), and once awake it
    has the caller's CPUs again (so that it is not stuck on one CPU that the caller moves to).
    Whether the scheduler honours that is its own; this is the driver's part."""
    lib = build.shim()[0]
    lib.rd_t_pool_steers.restype = ctypes.c_longlong
    dyn = rd.dynamics(rd.models.planar_2r(), threads=2)
    Q = rng.uniform(-2, 2, (4 * rd.kernels.evaluate._PARALLEL_MIN, 2))
    dyn.mass_matrix(Q)  # the pool's worker exists from here on (maybe started before this test)
    mine = _allowed(str(threading.get_native_id()))
    before = lib.rd_t_pool_steers()
    for pause in (0.02, 0.05, 0.2, 0.5):  # long enough for the worker to stop spinning and sleep
        time.sleep(pause)
        dyn.mass_matrix(Q)
        if lib.rd_t_pool_steers() > before:
            break
    assert lib.rd_t_pool_steers() > before, "no wake-up of a sleeping worker was steered"
    deadline = time.monotonic() + 2.0
    while time.monotonic() < deadline:  # the woken worker restores its CPUs at once
        narrowed = [t for t in os.listdir("/proc/self/task") if _allowed(t) < mine]
        if not narrowed:
            break
        time.sleep(0.01)
    assert not narrowed, "a worker kept the narrowed CPUs after it woke"
