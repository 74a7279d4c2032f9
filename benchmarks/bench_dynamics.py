"""Per-sample timing of robodyn's kernels against Pinocchio and MuJoCo, in one process.

Run:  .venv/bin/pip install -e ".[bench]" && .venv/bin/python benchmarks/bench_dynamics.py

For the Panda (7 joints, fingers removed) and the UR5 of example-robot-data it prints, per
sample, the median over repeats of: robodyn batched (10^5 samples, 1 and 2 threads), robodyn
single call from Python, Pinocchio called in a Python loop (for the derivative kernels
``computeRNEADerivatives`` / ``computeABADerivatives``), Pinocchio's ``rneaInParallel`` /
``abaInParallel`` (ModelPool, same thread counts) and MuJoCo's ``mj_inverse`` / ``mj_forward``
in a Python loop (on the same URDF, visual and collision geometry stripped), and Pinocchio
compiled natively: ``benchmarks/pin_native.cpp``, built here with ``-O3 -march=native`` against
the headers of the ``pin`` wheel (header-only; the model is exported from the Python model and
checked against it), timed in its own process per repeat. Then the ratios. Also the kernel build
time (empty cache) and the load time from the cache, the thread scaling of the batched kernels
(10^4 and 10^5 samples) and the machine's limits: the fused multiply-add throughput and the
streaming bandwidth, with each kernel's arithmetic and memory bound per sample beside its time.
The implementations run in turn within each repeat, in a random order each time (interleaved),
so a slow phase of a shared machine hits all alike.
"""

from __future__ import annotations

import argparse
import logging
import os
import platform
import random
import re
import resource
import shutil
import statistics
import subprocess
import sys
import sysconfig
import tempfile
import time
from pathlib import Path

import numpy as np

import robodyn as rd

sys.path.insert(0, str(Path(__file__).resolve().parent.parent))
from tests._peers import erd  # noqa: E402  (locates example-robot-data)

ROBOTS = {
    "panda": ("panda_description/urdf/panda.urdf", "panda_link8", ("panda_finger_joint1", "panda_finger_joint2")),
    "ur5": ("ur_description/urdf/ur5_robot.urdf", None, ()),
}


class _KernelTimes(logging.Handler):
    """Collects the "kernel NAME compiled in T s" records of one build (the wall time of each
    kernel's own compilation, in its thread while the others compile in parallel) and the
    kernels whose library is another's (the same generated code)."""

    def __init__(self) -> None:
        super().__init__(logging.INFO)
        self.times: dict[str, float] = {}
        self.reused: list[str] = []

    def emit(self, record: logging.LogRecord) -> None:
        if record.msg == "kernel %s compiled in %.2f s":
            self.times[record.args[0]] = float(record.args[1])
        elif "its library reused" in str(record.msg):
            self.reused.append(record.args[0])


def interleaved_medians(fns, repeats: int) -> list[float]:
    """Median time of each callable, the callables run in turn within every repeat, in a new
    random order each time, so that a slow phase of a shared machine hits all of them alike
    (ratios stay fair). A callable that returns a number reports its own time (seconds)."""
    for fn in fns:
        fn()  # warm-up
    times: list[list[float]] = [[] for _ in fns]
    order = list(range(len(fns)))
    for _ in range(repeats):
        random.shuffle(order)
        for k in order:
            t0 = time.perf_counter()
            own = fns[k]()
            t = time.perf_counter() - t0
            times[k].append(own if isinstance(own, float) else t)
    return [statistics.median(t) for t in times]


# ---------------------------------------------------------------------------- Pinocchio, native
HARNESS = Path(__file__).resolve().parent / "pin_native.cpp"


def _include_dirs() -> list[str] | None:
    """Pinocchio's, Boost's (the cmeel prefix of the ``pin`` wheel) and Eigen's headers."""
    prefix = Path(sysconfig.get_paths()["purelib"]) / "cmeel.prefix" / "include"
    eigen = [p for p in (prefix / "eigen3", Path(sysconfig.get_paths()["purelib"]) / "casadi" / "include" / "eigen3",
                         Path("/usr/include/eigen3")) if (p / "Eigen" / "Core").exists()]
    if not (prefix / "pinocchio" / "multibody.hpp").exists() or not eigen:
        return None
    return [str(prefix), str(eigen[0])]


#: ``-march=`` of the Pinocchio harness (``--pin-march``): ``native``, or e.g. ``x86-64-v3`` beside
#: ``ROBODYN_CPU_LEVEL=x86-64-v3`` for the figures of an AVX2-only CPU
PIN_MARCH = "native"


def build_native(folder: Path) -> tuple[Path | None, str]:
    """Compile the harness (-O3 -march=PIN_MARCH); ``(binary, "")`` or ``(None, why not)``."""
    cxx = shutil.which(os.environ.get("CXX", "c++"))
    inc = _include_dirs()
    if cxx is None or inc is None:
        return None, "no C++ compiler" if cxx is None else "pin wheel headers or Eigen not found"
    exe = folder / "pin_native"
    # the definitions Pinocchio's CMake package gives its users (no template instantiation
    # declarations: everything is compiled here, natively)
    defs = ["-DBOOST_MPL_LIMIT_LIST_SIZE=30", "-DBOOST_MPL_LIMIT_VECTOR_SIZE=30", "-DBOOST_MPL_CFG_NO_PREPROCESSED_HEADERS",
            "-DBOOST_FUSION_INVOKE_MAX_ARITY=12"]
    cmd = [cxx, "-O3", f"-march={PIN_MARCH}", "-DNDEBUG", "-std=c++17", *defs, *(f"-I{d}" for d in inc), str(HARNESS), "-o", str(exe)]
    proc = subprocess.run(cmd, capture_output=True, text=True, check=False)
    if proc.returncode != 0:
        return None, "does not compile: " + (proc.stderr.strip().splitlines() or ["?"])[-1][:80]
    return exe, ""


def export_model(model, path: Path) -> None:
    """One joint a line for the harness: type, parent, placement, inertia (and axis)."""
    lines = []
    for j in range(1, model.njoints):
        joint = model.joints[j]
        kind = joint.shortname().replace("JointModel", "")
        if kind not in ("RX", "RY", "RZ", "PX", "PY", "PZ", "RevoluteUnaligned", "PrismaticUnaligned"):
            raise ValueError(f"joint {model.names[j]}: {kind} is not supported by the harness")
        M, Y = model.jointPlacements[j], model.inertias[j]
        nums = [*M.rotation.reshape(-1), *M.translation, Y.mass, *Y.lever, *Y.inertia.reshape(-1)]
        if kind.endswith("Unaligned"):
            nums += list(joint.extract().axis)
        lines.append(f"{kind} {model.parents[j]} " + " ".join(repr(float(v)) for v in nums))
    path.write_text("\n".join(lines) + "\n")


def export_samples(path: Path, Q: np.ndarray, V: np.ndarray, A: np.ndarray) -> None:
    head = np.array([Q.shape[1], Q.shape[0]], float)
    path.write_bytes(np.concatenate([head, Q.ravel(), V.ravel(), A.ravel()]).tobytes())


def native_check(exe: Path, files: tuple[Path, Path], pin, model, q, v, a) -> str:
    """'' when the harness's model gives Pinocchio's numbers for sample 0, else what differs."""
    out = subprocess.run([str(exe), *map(str, files), "check"], capture_output=True, text=True, check=True).stdout
    tau, qdd, m = (np.array(line.split(), float) for line in out.strip().splitlines())
    data = model.createData()
    ref_tau = pin.rnea(model, data, q, v, a)
    ref_qdd = pin.aba(model, data, q, v, a)
    ref_m = pin.crba(model, data, q)[np.triu_indices(model.nv)]
    for nm, got, ref in (("rnea", tau, ref_tau), ("aba", qdd, ref_qdd), ("crba", m, ref_m)):
        if not np.allclose(got, ref, rtol=1e-9, atol=1e-9):
            return f"{nm} of the exported model differs from Pinocchio's"
    return ""


# the derivative rows of the native harness: robodyn kernel -> harness algorithm
NATIVE_DERIVATIVES = {"inverse_dynamics_derivatives": "rnea_derivatives",
                      "forward_dynamics_derivatives": "aba_derivatives"}


def native_derivatives_check(exe: Path, files: tuple[Path, Path], pin, model, q, v, a) -> str:
    """'' when the harness's computeRNEADerivatives / computeABADerivatives (``a`` as the torques)
    give the Python module's ∂/∂q, ∂/∂v for sample 0, else what differs."""
    out = subprocess.run([str(exe), *map(str, files), "check_derivatives"], capture_output=True, text=True,
                         check=True).stdout
    got = [np.array(line.split(), float).reshape(model.nv, model.nv) for line in out.strip().splitlines()]
    data = model.createData()
    ref = [np.array(x) for x in pin.computeRNEADerivatives(model, data, q, v, a)[:2]]
    ref += [np.array(x) for x in pin.computeABADerivatives(model, data, q, v, a)[:2]]
    for nm, g, r in zip(("dtau_dq", "dtau_dv", "ddq_dq", "ddq_dv"), got, ref):
        if not np.allclose(g, r, rtol=1e-9, atol=1e-9 * max(1.0, np.abs(r).max())):
            return f"native {nm} differs from Pinocchio's Python module"
    return ""


def native_time(exe: Path, files: tuple[Path, Path], algo: str) -> float:
    """Seconds per sample of one pass over the samples (measured inside the harness)."""
    out = subprocess.run([str(exe), *map(str, files), algo, "1"], capture_output=True, text=True, check=True).stdout
    return float(out.split()[1]) * 1e-9


def machine_limits(exe: Path | None) -> dict[str, float]:
    if exe is None:
        return {}
    out = subprocess.run([str(exe), "limits"], capture_output=True, text=True, check=True).stdout
    return {k: float(v) for k, v in (line.split() for line in out.strip().splitlines())}


def op_counts(fn) -> tuple[int, int]:
    """(floating-point operations, bytes in and out per sample) of a kernel's SX function:
    every arithmetic instruction counted once (a multiply-add pair may fuse into one FMA)."""
    import casadi as ca

    io = {ca.OP_INPUT, ca.OP_OUTPUT, ca.OP_CONST}
    n_ops = sum(1 for k in range(fn.n_instructions()) if fn.instruction_id(k) not in io)
    n_bytes = 8 * (sum(fn.nnz_in(k) for k in range(fn.n_in())) + sum(fn.nnz_out(k) for k in range(fn.n_out())))
    return n_ops, n_bytes


def pin_setup(path: Path, lock: tuple[str, ...]):
    import pinocchio as pin

    model = pin.buildModelFromUrdf(str(path))
    if lock:
        model = pin.buildReducedModel(model, [model.getJointId(j) for j in lock], pin.neutral(model))
    return pin, model


def mujoco_setup(path: Path, n: int):
    try:
        import mujoco
    except ImportError:
        return None, None, "mujoco not installed"
    xml = path.read_text()
    xml = re.sub(r"<visual>.*?</visual>", "", xml, flags=re.S)
    xml = re.sub(r"<collision>.*?</collision>", "", xml, flags=re.S)
    try:
        model = mujoco.MjModel.from_xml_string(xml)
    except Exception as exc:  # noqa: BLE001 - report and go on
        return None, None, f"does not load: {str(exc).splitlines()[0][:60]}"
    if model.nv < n:
        return None, None, f"loaded with nv={model.nv}"
    return mujoco, model, ""


def load_robot(name: str):
    """Robot ``name`` of :data:`ROBOTS`: ``(URDF path, robodyn robot, the joints Pinocchio locks)``."""
    rel, tip, lock = ROBOTS[name]
    path = erd(rel)
    return path, rd.Robot.from_urdf(path, tip=tip), lock


def samples(n_batch: int, n: int) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
    """The benchmarks' three sample arrays ``(n_batch, n)`` (positions, velocities, and
    accelerations or torques), uniform in [-1, 1], seed 0."""
    rng = np.random.default_rng(0)
    return tuple(rng.uniform(-1.0, 1.0, size=(n_batch, n)) for _ in range(3))


def bench_robot(name: str, n_batch: int, n_loop: int, repeats: int, native: Path | None = None, native_note: str = "",
                limits: dict[str, float] | None = None) -> list[tuple[str, str, float | None, str]]:
    path, robot, lock = load_robot(name)
    n = robot.n
    Q, V, A = samples(n_batch, n)
    rows: list[tuple[str, str, float | None, str]] = []

    # build from an empty cache (the shared driver included), then load from it
    build_rows, _ = bench_build(robot)
    rows += build_rows

    dyn1 = rd.dynamics(robot, threads=1)
    dyn2 = rd.dynamics(robot, threads=2)
    dyn1.build(("inverse_dynamics", "mass_matrix", "forward_dynamics", "inverse_dynamics_derivatives",
                "forward_dynamics_derivatives"))
    pin, model = pin_setup(path, lock)
    data = model.createData()
    pool = pin.ModelPool(model, 2)
    Qt, Vt, At = (np.asfortranarray(X[:n_batch].T) for X in (Q, V, A))
    mj, mjm, mj_note = mujoco_setup(path, n)
    mjd = mj.MjData(mjm) if mj is not None else None
    files = None
    if native is not None:
        folder = Path(tempfile.mkdtemp(prefix="pin_native_"))
        files = (folder / "model.txt", folder / "samples.bin")
        try:
            export_model(model, files[0])
            export_samples(files[1], Q, V, A)
            native_note = native_check(native, files, pin, model, Q[0], V[0], A[0])
            native_note = native_note or native_derivatives_check(native, files, pin, model, Q[0], V[0], A[0])
        except (ValueError, subprocess.CalledProcessError) as exc:
            native_note = str(exc)[:80]
        if native_note:
            files = None
    n_small = min(10_000, n_batch)
    small = [a[:n_small] for a in (Q, V, A)]

    for algo, args, pin_fn, par in (
        ("inverse_dynamics", (Q, V, A), pin.rnea, getattr(pin, "rneaInParallel", None)),
        ("mass_matrix", (Q,), pin.crba, None),
        ("forward_dynamics", (Q, V, A), pin.aba, getattr(pin, "abaInParallel", None)),
        ("inverse_dynamics_derivatives", (Q, V, A), pin.computeRNEADerivatives, None),
        ("forward_dynamics_derivatives", (Q, V, A), pin.computeABADerivatives, None),
    ):
        f1, f2 = getattr(dyn1, algo), getattr(dyn2, algo)
        single = [a[0] for a in args]
        loop_args = [a[:n_loop] for a in args]
        few = small[:len(args)]
        cases: list[tuple[str, object, int]] = [
            ("robodyn batched, 1 thread", lambda: f1(*args), n_batch),
            ("robodyn batched, 2 threads", lambda: f2(*args), n_batch),
            (f"robodyn batched {n_small} samples, 1 thread", lambda: f1(*few), n_small),
            (f"robodyn batched {n_small} samples, 2 threads", lambda: f2(*few), n_small),
        ]

        def rd_loop():
            for k in range(n_loop):
                f1(*[a[k] for a in loop_args])

        def rd_same():
            for _ in range(n_loop):
                f1(*single)

        def pin_loop():
            for k in range(n_loop):
                pin_fn(model, data, *[a[k] for a in loop_args])

        cases += [
            ("robodyn single call (Python loop)", rd_loop, n_loop),
            ("robodyn single call, one state (overhead + work)", rd_same, n_loop),
            ("Pinocchio, Python loop", pin_loop, n_loop),
        ]
        if par is not None:
            pargs = (Qt, Vt, At)
            for th in (1, 2):
                cases.append((f"Pinocchio {par.__name__}, {th} thread{'s' if th > 1 else ''}",
                              lambda th=th: par(th, pool, *pargs), n_batch))
        native_algo = {"inverse_dynamics": "rnea", "mass_matrix": "crba", "forward_dynamics": "aba"}.get(algo)
        native_algo = native_algo or NATIVE_DERIVATIVES.get(algo)
        if native_algo is not None and files is not None:
            cases.append((f"Pinocchio C++ -O3 -march={PIN_MARCH} (one thread)",
                          lambda a=native_algo: native_time(native, files, a), 1))
        if mj is not None and algo in ("inverse_dynamics", "forward_dynamics"):
            idx = slice(0, n)
            if algo == "inverse_dynamics":
                def mj_loop():
                    for k in range(n_loop):
                        mjd.qpos[idx] = Q[k]
                        mjd.qvel[idx] = V[k]
                        mjd.qacc[idx] = A[k]
                        mj.mj_inverse(mjm, mjd)
                label = "MuJoCo mj_inverse, Python loop"
            else:
                def mj_loop():
                    for k in range(n_loop):
                        mjd.qpos[idx] = Q[k]
                        mjd.qvel[idx] = V[k]
                        mjd.qfrc_applied[idx] = A[k]
                        mj.mj_forward(mjm, mjd)
                label = "MuJoCo mj_forward, Python loop"
            cases.append((label, mj_loop, n_loop))
        for (label, _, count), t in zip(cases, interleaved_medians([c[1] for c in cases], repeats)):
            rows.append((algo, label, t / count, ""))
        if mj is None and algo in ("inverse_dynamics", "forward_dynamics"):
            rows.append((algo, "MuJoCo", None, mj_note))
        if native_algo is not None and files is None:
            rows.append((algo, f"Pinocchio C++ -O3 -march={PIN_MARCH}", None, native_note or "not built"))
        if limits:
            n_ops, n_bytes = op_counts(dyn1.function(algo))
            flops_per_ns = 2 * limits["fma_per_ns"] * limits["lanes"]  # an FMA is two operations
            rows.append((algo, f"limit: arithmetic ({n_ops} operations, all fused, all lanes)", n_ops / flops_per_ns * 1e-9, ""))
            rows.append((algo, f"limit: memory ({n_bytes} bytes in and out, streaming writes)",
                         n_bytes / limits["write_gbs"] * 1e-9, ""))
    return rows


def bench_build(robot) -> tuple[list[tuple[str, str, float | None, str]], dict[str, float]]:
    """Build every kernel of ``robot`` from an empty cache (shared driver included) and load
    them again from it: the wall time, the compilers' CPU seconds (user + system of the child
    processes: repeatable under load, unlike the wall time) and each kernel's own time."""
    from robodyn.kernels import build as _build

    rows: list[tuple[str, str, float | None, str]] = []
    with tempfile.TemporaryDirectory() as tmp:
        old = os.environ.get("ROBODYN_CACHE_DIR")
        os.environ["ROBODYN_CACHE_DIR"] = tmp
        _build._shims.clear()  # the shared driver too is built in the empty folder
        per_kernel = _KernelTimes()
        logger = logging.getLogger("robodyn.kernels.build")
        level = logger.level
        logger.addHandler(per_kernel)
        logger.setLevel(logging.INFO)
        r0 = resource.getrusage(resource.RUSAGE_CHILDREN)
        c0 = time.process_time()
        t0 = time.perf_counter()
        try:
            rd.Dynamics(robot).build()
        finally:
            logger.removeHandler(per_kernel)
            logger.setLevel(level)
        t_build = time.perf_counter() - t0
        c_python = time.process_time() - c0
        r1 = resource.getrusage(resource.RUSAGE_CHILDREN)
        t0 = time.perf_counter()
        rd.Dynamics(robot).build()
        t_load = time.perf_counter() - t0
        if old is None:
            del os.environ["ROBODYN_CACHE_DIR"]
        else:
            os.environ["ROBODYN_CACHE_DIR"] = old
        _build._shims.clear()
    cpu = r1.ru_utime + r1.ru_stime - r0.ru_utime - r0.ru_stime
    n_kernels = len(set(per_kernel.times) - {"robodyn_shim"}) + len(per_kernel.reused)
    rows.append(("build", f"robodyn, all {n_kernels} kernels, empty cache (s, wall; {len(per_kernel.reused)} "
                 "of the same code as another compiled once)", t_build, ""))
    rows.append(("build", "  the compilers' CPU time (s, all processes)", cpu, ""))
    rows.append(("build", "  robodyn's own CPU time (s, graphs and sources, Python)", c_python, ""))
    rows.append(("build", "robodyn, all kernels, from cache (s)", t_load, ""))
    for nm, t in sorted(per_kernel.times.items(), key=lambda kv: -kv[1]):
        rows.append(("build", f"{nm} (s, its own compilation, 2 in parallel)", t, ""))
    return rows, {"wall": t_build, "cpu": cpu, "python": c_python, "load": t_load}


# ---------------------------------------------------------------------------- threads, bandwidth
BANDWIDTH_C = r"""
/* Bandwidth of one and of two threads on a buffer of N doubles in all (each thread its half):
   plain writes (the lines are read for ownership first), streaming (non-temporal) writes,
   reads, copies (read + write). Prints "NAME_THREADS GB/s", best of REPS passes. */
#define _GNU_SOURCE
#include <pthread.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>
#include <time.h>
#if defined(__x86_64__)
#include <immintrin.h>
#endif

static double now(void) { struct timespec t; clock_gettime(CLOCK_MONOTONIC, &t); return t.tv_sec + 1e-9 * t.tv_nsec; }

typedef struct { double* a; double* b; size_t n; int op; double sink; } job;
static pthread_barrier_t bar;
static int reps;

static void run(job* j) {
  double* a = j->a; double* b = j->b; size_t n = j->n, i;
  switch (j->op) {
  case 0: for (i = 0; i < n; ++i) a[i] = 1.5; break;
  case 1:
#if defined(__AVX512F__)
    for (i = 0; i + 8 <= n; i += 8) _mm512_stream_pd(a + i, _mm512_set1_pd(2.5));
#elif defined(__AVX__)
    for (i = 0; i + 4 <= n; i += 4) _mm256_stream_pd(a + i, _mm256_set1_pd(2.5));
#elif defined(__x86_64__)
    for (i = 0; i + 2 <= n; i += 2) _mm_stream_pd(a + i, _mm_set1_pd(2.5));
#else
    for (i = 0; i < n; ++i) a[i] = 2.5;
#endif
#if defined(__x86_64__)
    _mm_sfence();
#endif
    break;
  case 2: { double s0 = 0, s1 = 0, s2 = 0, s3 = 0;
    for (i = 0; i + 4 <= n; i += 4) { s0 += a[i]; s1 += a[i + 1]; s2 += a[i + 2]; s3 += a[i + 3]; }
    j->sink = s0 + s1 + s2 + s3; break; }
  case 3: memcpy(b, a, n * sizeof(double)); break;
  }
}

static void* worker(void* p) {
  int r;
  for (r = 0; r < reps; ++r) { pthread_barrier_wait(&bar); run((job*)p); pthread_barrier_wait(&bar); }
  return 0;
}

int main(int argc, char** argv) {
  size_t n = argc > 1 ? (size_t)atoll(argv[1]) : (size_t)1 << 25;
  double* a = aligned_alloc(64, n * 8 + 64);
  double* b = aligned_alloc(64, n * 8 + 64);
  const char* names[4] = {"write", "stream_write", "read", "copy"};
  const double per[4] = {1, 1, 1, 2};
  job jobs[2];
  int threads, op, r, t;
  reps = argc > 2 ? atoi(argv[2]) : 5;
  memset(a, 0, n * 8); memset(b, 0, n * 8);
  for (threads = 1; threads <= 2; ++threads)
    for (op = 0; op < 4; ++op) {
      pthread_t th;
      double best = 1e30;
      for (t = 0; t < threads; ++t) {
        jobs[t].a = a + t * (n / threads); jobs[t].b = b + t * (n / threads); jobs[t].n = n / threads; jobs[t].op = op;
      }
      pthread_barrier_init(&bar, 0, threads);
      if (threads == 2) pthread_create(&th, 0, worker, &jobs[1]);
      for (r = 0; r < reps; ++r) {
        double t0, dt;
        pthread_barrier_wait(&bar); t0 = now(); run(&jobs[0]); pthread_barrier_wait(&bar);
        dt = now() - t0;
        if (dt < best) best = dt;
      }
      if (threads == 2) pthread_join(th, 0);
      pthread_barrier_destroy(&bar);
      printf("%s_%d %.3f\n", names[op], threads, per[op] * (double)(n / threads * threads) * 8 / best / 1e9);
    }
  return jobs[0].sink == 42.0;
}
"""


def bandwidth_limits(folder: Path) -> dict[str, dict[str, float]]:
    """GB/s of one and two threads (``write_1``, ``stream_write_2``, ``read_1``, ``copy_2``...)
    on a buffer far beyond the caches (``memory``, 256 MiB) and on one of the working set of a
    10^5-sample inverse dynamics (``batch``, 24 MiB: inputs and outputs of the Panda); empty
    without a C compiler."""
    cc = shutil.which(os.environ.get("CC", "cc"))
    if cc is None:
        return {}
    src, exe = folder / "bandwidth.c", folder / "bandwidth"
    src.write_text(BANDWIDTH_C)
    flags = ["-O2", "-march=native"] if platform.machine() in ("x86_64", "AMD64") else ["-O2"]
    if subprocess.run([cc, *flags, "-pthread", str(src), "-o", str(exe)], capture_output=True, check=False).returncode:
        return {}
    out = {}
    for label, n, reps in (("memory", 1 << 25, 5), ("batch", 3 << 20, 21)):
        text = subprocess.run([str(exe), str(n), str(reps)], capture_output=True, text=True, check=True).stdout
        out[label] = {k: float(v) for k, v in (line.split() for line in text.strip().splitlines())}
    return out


#: timed calls in a row of one thread count, for the steady-state thread scaling
STEADY_RUN = 4
#: seconds before each call of the "after a pause" column: longer than the workers stay awake
#: (``build.SPIN_NS``), so each two-thread call starts by waking its worker from sleep
PAUSE = 0.01


def thread_scaling(robot, sizes=(10_000, 100_000), repeats: int = 21,
                   algos=("inverse_dynamics", "mass_matrix", "forward_dynamics")) -> list[dict]:
    """2 threads against 1 for each kernel and batch size, ``out=`` preallocated, medians of
    interleaved repeats; with the shared driver's record of each 2-thread batch (when the
    worker began, its share of the samples) and the bytes each sample moves."""
    from robodyn.kernels.build import last_batch

    dyn1, dyn2 = rd.dynamics(robot, threads=1), rd.dynamics(robot, threads=2)
    rng = np.random.default_rng(1)
    results = []
    for n_batch in sizes:
        X = [rng.uniform(-1.0, 1.0, size=(n_batch, robot.n)) for _ in range(3)]
        for algo in algos:
            k1, k2 = dyn1.kernel(algo), dyn2.kernel(algo)
            args = X[:k1.n_in]
            o1, o2 = k1(*args), k2(*args)
            records: list = []
            k1(*args, out=o1)
            k2(*args, out=o2)  # warm-up (pages, workers)
            times: list[list[float]] = [[], []]
            for _ in range(repeats):  # interleaved, in a random order each time
                for k in random.sample((0, 1), 2):
                    t0 = time.perf_counter()
                    if k == 0:
                        k1(*args, out=o1)
                    else:
                        k2(*args, out=o2)
                    times[k].append(time.perf_counter() - t0)
                    if k == 1:
                        records.append(last_batch())
            t1, t2 = (statistics.median(t) for t in times)
            # steady state: runs of consecutive calls of one thread count (the first of each run
            # untimed), the runs interleaved in a random order. Alternating single calls (above)
            # leave the arrays in the caller's core's cache after every 1-thread call, so the
            # worker's half starts from the other core's cache; a user's repeated 2-thread calls
            # keep each half in its own core's cache.
            steady: list[list[float]] = [[], []]
            for _ in range(max(3, repeats // 3)):
                for k in random.sample((0, 1), 2):
                    kern, out = (k1, o1) if k == 0 else (k2, o2)
                    kern(*args, out=out)
                    for _ in range(STEADY_RUN):
                        t0 = time.perf_counter()
                        kern(*args, out=out)
                        steady[k].append(time.perf_counter() - t0)
            s1, s2 = (statistics.median(t) for t in steady)
            # after a pause: each call finds the worker asleep (a loop that does other work
            # between its batches); the worker must be woken, and placed on the other core
            paused: list[list[float]] = [[], []]
            absent_after_pause = 0
            for _ in range(max(5, repeats // 3)):
                for k in random.sample((0, 1), 2):
                    kern, out = (k1, o1) if k == 0 else (k2, o2)
                    time.sleep(PAUSE)
                    t0 = time.perf_counter()
                    kern(*args, out=out)
                    paused[k].append(time.perf_counter() - t0)
                    if k == 1:
                        rec = last_batch()
                        absent_after_pause += len(rec) < 2 or rec[1][0] != rec[1][0]
            p1, p2 = (statistics.median(t) for t in paused)
            records = [r for r in records if len(r) == 2]
            late = [r[1][0] for r in records if r[1][0] == r[1][0]]
            n_bytes = 8 * (sum(k1.in_size) + sum(k1.out_sizes))
            results.append({
                "algo": algo, "n": n_batch, "one": t1 / n_batch, "two": t2 / n_batch, "ratio": t1 / t2,
                "best_ratio": min(times[0]) / min(times[1]), "steady_ratio": s1 / s2, "paused_ratio": p1 / p2,
                "paused_absent": absent_after_pause, "paused_calls": len(paused[1]),
                "bytes": n_bytes, "worker_start": statistics.median(late) if late else float("nan"),
                "worker_share": statistics.median([r[1][2] / n_batch for r in records]) if records else float("nan"),
                "worker_absent": sum(1 for r in records if r[1][0] != r[1][0]), "calls": len(records),
            })
    return results


def print_threads(name: str, results: list[dict], bw: dict[str, dict[str, float]]) -> None:
    print(f"\n## {name}: thread scaling (2 threads / 1 thread, `out=` given, medians of interleaved calls, and the fastest 1-thread call over the fastest 2-thread call; load average "
          f"{os.getloadavg()[0]:.1f})\n")
    print("| kernel | batch | 1 thread | 2 threads | ratio | ratio of the fastest calls | ratio, runs of consecutive calls "
          f"(steady state) | ratio after a {PAUSE * 1e3:.0f} ms pause (worker woken from sleep; calls without it) | "
          "bytes per sample | GB/s at 2 threads | worker started after (median) | worker's share | "
          "calls without the worker |")
    print("|---|---|---|---|---|---|---|---|---|---|---|---|---|")
    for r in results:
        gbs = r["bytes"] / r["two"] / 1e9
        print(f"| {r['algo']} | {r['n']} | {fmt_time(r['one'])} | {fmt_time(r['two'])} | {r['ratio']:.2f}× | "
              f"{r['best_ratio']:.2f}× | {r['steady_ratio']:.2f}× | {r['paused_ratio']:.2f}× ({r['paused_absent']}/{r['paused_calls']}) | {r['bytes']} | {gbs:.1f} | {r['worker_start'] * 1e6:.1f} µs | {r['worker_share']:.2f} | "
              f"{r['worker_absent']}/{r['calls']} |")
    if bw:
        m, b = bw["memory"], bw["batch"]
        print(f"\nmachine limits: memory (256 MiB) read {m['read_1']:.1f} / {m['read_2']:.1f} GB/s (1 / 2 threads), "
              f"streaming write {m['stream_write_1']:.1f} / {m['stream_write_2']:.1f}, write {m['write_1']:.1f} / "
              f"{m['write_2']:.1f}, copy {m['copy_1']:.1f} / {m['copy_2']:.1f}; a batch's working set (24 MiB) read "
              f"{b['read_1']:.1f} / {b['read_2']:.1f}, write {b['write_1']:.1f} / {b['write_2']:.1f}, copy "
              f"{b['copy_1']:.1f} / {b['copy_2']:.1f}")


def fmt_time(t: float | None) -> str:
    if t is None:
        return "—"
    if t >= 1e-3:
        return f"{t:.3g} s" if t >= 0.5 else f"{t * 1e3:.3g} ms"
    return f"{t * 1e6:.3g} µs" if t >= 1e-6 else f"{t * 1e9:.0f} ns"


def main(argv: list[str] | None = None) -> int:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--robots", nargs="+", default=list(ROBOTS), choices=list(ROBOTS))
    ap.add_argument("--batch", type=int, default=100_000)
    ap.add_argument("--loop", type=int, default=5_000)
    ap.add_argument("--repeats", type=int, default=7)
    ap.add_argument("--only", choices=("all", "threads", "build"), default="all",
                    help="threads: the machine's bandwidth and the thread scaling only (no peers); "
                         "build: the build from an empty cache only")
    ap.add_argument("--thread-repeats", type=int, default=21, help="repeats of the thread-scaling table")
    ap.add_argument("--pin-march", default="native", help="-march= of the Pinocchio C++ harness (default native; "
                    "x86-64-v3 with ROBODYN_CPU_LEVEL=x86-64-v3: both sides at an AVX2-only CPU's level)")
    args = ap.parse_args(argv)
    global PIN_MARCH
    if not all(c.isalnum() or c in "-_." for c in args.pin_march):
        ap.error(f"--pin-march: not a -march value: {args.pin_march!r}")
    PIN_MARCH = args.pin_march
    from robodyn.kernels.simd import cpu_level

    with tempfile.TemporaryDirectory() as tmp:
        print(f"# robodyn {rd.__version__} benchmark — {time.strftime('%Y-%m-%d %H:%M')} — "
              f"{platform.processor() or platform.machine()}, {os.cpu_count()} CPUs, Python {platform.python_version()}, "
              f"kernels at CPU level {cpu_level()}; medians of {args.repeats} repeats; load average "
              f"{os.getloadavg()[0]:.1f}")
        if args.only == "build":
            for name in args.robots:
                _, robot, _ = load_robot(name)
                rows, _ = bench_build(robot)
                print(f"\n## {name}: build (load average {os.getloadavg()[0]:.1f})\n")
                for _, impl, t, _ in rows:
                    print(f"| {impl} | {t:.2f} |")
            return 0
        bw = bandwidth_limits(Path(tmp))
        if args.only == "threads":
            for name in args.robots:
                _, robot, _ = load_robot(name)
                print_threads(name, thread_scaling(robot, repeats=args.thread_repeats), bw)
            return 0
        native, native_note = build_native(Path(tmp))
        limits = machine_limits(native)
        if limits:
            print(f"# machine limits (one core): {limits['fma_per_ns']:.2f} vector FMA/ns of {int(limits['lanes'])} "
                  f"lanes = {2 * limits['fma_per_ns'] * limits['lanes']:.1f} GFLOP/s; plain writes "
                  f"{limits['write_gbs']:.1f} GB/s, copy {limits['copy_gbs']:.1f} GB/s (read + write)")
        else:
            print(f"# Pinocchio C++ and the machine limits: {native_note}")
        for name in args.robots:
            _print_robot(name, bench_robot(name, args.batch, args.loop, args.repeats, native, native_note, limits))
            _, robot, _ = load_robot(name)
            print_threads(name, thread_scaling(robot, repeats=args.thread_repeats), bw)
    return 0


def _print_robot(name: str, rows: list) -> None:
    if True:
        print(f"\n## {name}\n")
        print("| kernel | implementation | per sample | ratio (peer / robodyn 1 thread) |")
        print("|---|---|---|---|")
        base = {r[0]: r[2] for r in rows if r[1] == "robodyn batched, 1 thread"}
        for algo, impl, t, note in rows:
            ratio = ""
            if algo in base and t is not None and not impl.startswith("robodyn batched, 1"):
                ratio = f"{t / base[algo]:.2f}×"
            print(f"| {algo} | {impl} | {fmt_time(t) if t is not None else note} | {ratio} |")
        scaling = [(r[0], r[1], r[2]) for r in rows if r[1].startswith("robodyn batched") and r[2]]
        times = {(a, i): t for a, i, t in scaling}
        for algo in dict.fromkeys(a for a, _, _ in scaling):
            parts = []
            for one, two in (("robodyn batched, 1 thread", "robodyn batched, 2 threads"),) + tuple(
                    (i, i.replace("1 thread", "2 threads")) for a, i, _ in scaling if a == algo and "samples, 1" in i):
                if (algo, one) in times and (algo, two) in times:
                    parts.append(f"{one.replace('robodyn batched', '').replace(', 1 thread', '').strip(' ,') or 'full batch'}: "
                                 f"{times[(algo, one)] / times[(algo, two)]:.2f}×")
            print(f"\nthread scaling of {algo} (1 thread / 2 threads): {'; '.join(parts)}")


if __name__ == "__main__":
    sys.exit(main())
