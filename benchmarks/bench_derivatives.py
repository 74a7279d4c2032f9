"""The derivative kernels against Pinocchio, and the analytic graphs against the AD ones, in one process.

Run:  .venv/bin/pip install -e ".[bench]" && .venv/bin/python benchmarks/bench_derivatives.py

For the Panda (7 joints, fingers removed) and the UR5 of example-robot-data it prints, per sample,
the median over interleaved repeats (random order in every repeat) of:

* robodyn's ``inverse_dynamics_derivatives`` / ``forward_dynamics_derivatives`` batched (10^5
  samples, one thread): the kernels as built (analytic recursive derivatives,
  ``robodyn.graphs.rnea_derivatives``) and, for the comparison, the same kernels built from the
  reverse-mode AD graphs (``method="ad"``, the graphs before the analytic path; compiled into
  their own cache entry);
* Pinocchio's ``computeRNEADerivatives`` / ``computeABADerivatives`` called in a Python loop;
* the same two functions of Pinocchio's C++ compiled natively (``benchmarks/pin_native.cpp``,
  ``-O3 -march=native`` against the ``pin`` wheel's headers, checked against the Python module on
  sample 0), timed in its own process per repeat;

the ratios against robodyn (targets of issue #10: ≥ 5× the Python loop, ≥ 2× the native C++),
the operation counts of both graphs and the load average. The forward-dynamics derivatives take
the third sample array as the torques (as ``bench_dynamics.py``).

``--instructions`` adds the machine instructions per sample of both compiled kernels, counted by
valgrind's callgrind inside the kernels' batch loop (``rd_batch``): repeatable under load, unlike
the times. Valgrind has no AVX-512, so those kernels are built at CPU level x86-64-v3 (AVX2, 4
lanes) in a cache folder of their own.
"""

from __future__ import annotations

import argparse
import copy
import dataclasses
import hashlib
import os
import platform
import sys
import tempfile
import time
from pathlib import Path

import numpy as np

import robodyn as rd

sys.path.insert(0, str(Path(__file__).resolve().parent))
from bench_dynamics import (  # noqa: E402
    ROBOTS, build_native, export_model, export_samples, fmt_time, interleaved_medians, load_robot, native_check,
    native_derivatives_check, native_time, op_counts, pin_setup, samples,
)

KERNELS = {
    "inverse_dynamics_derivatives": ("computeRNEADerivatives", "rnea_derivatives"),
    "forward_dynamics_derivatives": ("computeABADerivatives", "aba_derivatives"),
}


def ad_dynamics(robot) -> rd.Dynamics:
    """The robot's kernels with the two derivative kernels built from the reverse-mode AD graphs
    (their own fingerprint, so their libraries do not replace the analytic ones in the cache)."""
    from robodyn.graphs import derivatives
    from robodyn.graphs.registry import REGISTRY
    from robodyn.graphs.terms import RigidBodyTerms

    terms = copy.copy(RigidBodyTerms(robot))
    terms.fingerprint = hashlib.sha256(f"{terms.fingerprint}\0derivatives=ad".encode()).hexdigest()
    dyn = rd.Dynamics(robot, terms=terms, threads=1)
    builds = {"inverse_dynamics_derivatives": derivatives.inverse_dynamics_derivatives,
              "forward_dynamics_derivatives": derivatives.forward_dynamics_derivatives}
    dyn._registry = dict(REGISTRY)  # the benchmark's own kernel set (an instance attribute)
    for name, build in builds.items():
        dyn._registry[name] = dataclasses.replace(
            REGISTRY[name], build=lambda m, *args, build=build: build(m, *args, method="ad"))
    return dyn


def _robot(name: str):
    return load_robot(name)[1]


def _one_call(name: str, kernel: str, method: str, n: int) -> None:
    """The process callgrind runs: build (or load) the kernel, then two batch calls of n samples."""
    robot = _robot(name)
    dyn = rd.dynamics(robot, threads=1) if method == "analytic" else ad_dynamics(robot)
    dyn.build((kernel,))
    X = np.random.default_rng(0).uniform(-1.0, 1.0, size=(3, n, robot.n))
    f = getattr(dyn, kernel)
    f(*X)
    f(*X)


def instructions(name: str, kernel: str, method: str, n: int = 2000) -> float | None:
    """Machine instructions per sample in ``rd_batch`` (callgrind), or None without valgrind."""
    import re
    import shutil
    import subprocess

    if shutil.which("valgrind") is None:
        return None
    env = dict(os.environ, ROBODYN_CPU_LEVEL="x86-64-v3",
               ROBODYN_CACHE_DIR=os.path.join(tempfile.gettempdir(), "robodyn-bench-derivatives-v3"))
    # build outside valgrind first (the compiler under valgrind would take minutes)
    subprocess.run([sys.executable, __file__, "--one", name, kernel, method, "10"], env=env, check=True)
    with tempfile.TemporaryDirectory() as tmp:
        proc = subprocess.run(
            ["valgrind", "--tool=callgrind", "--collect-atstart=no", "--toggle-collect=rd_batch",
             f"--callgrind-out-file={tmp}/cg.out", sys.executable, __file__, "--one", name, kernel, method, str(n)],
            env=env, capture_output=True, text=True, check=True)
    m = re.search(r"Collected : (\d+)", proc.stderr)
    return int(m.group(1)) / (2 * n) if m else None


def bench_robot(name: str, n_batch: int, n_loop: int, repeats: int, native: Path | None, native_note: str):
    path, robot, lock = load_robot(name)
    n = robot.n
    Q, V, A = samples(n_batch, n)
    dyn = rd.dynamics(robot, threads=1)
    dyn_ad = ad_dynamics(robot)
    dyn.build(tuple(KERNELS))
    dyn_ad.build(tuple(KERNELS))
    pin, model = pin_setup(path, lock)
    data = model.createData()
    files = None
    if native is not None:
        folder = Path(tempfile.mkdtemp(prefix="pin_native_"))
        files = (folder / "model.txt", folder / "samples.bin")
        export_model(model, files[0])
        export_samples(files[1], Q, V, A)
        native_note = (native_check(native, files, pin, model, Q[0], V[0], A[0])
                       or native_derivatives_check(native, files, pin, model, Q[0], V[0], A[0]))
        if native_note:
            files = None
    rows = []
    for kernel, (pin_name, native_algo) in KERNELS.items():
        f, f_ad, pin_fn = getattr(dyn, kernel), getattr(dyn_ad, kernel), getattr(pin, pin_name)
        d, d_ad = f(Q[:50], V[:50], A[:50]), f_ad(Q[:50], V[:50], A[:50])
        err = max(float(np.abs(x - y).max() / max(1.0, np.abs(y).max())) for x, y in zip(d, d_ad))

        def pin_loop():
            for k in range(n_loop):
                pin_fn(model, data, Q[k], V[k], A[k])

        cases = [("robodyn batched, 1 thread (analytic)", lambda: f(Q, V, A), n_batch),
                 ("robodyn batched, 1 thread (reverse-mode AD graphs)", lambda: f_ad(Q, V, A), n_batch),
                 (f"Pinocchio {pin_name}, Python loop", pin_loop, n_loop)]
        if files is not None:
            cases.append((f"Pinocchio C++ {pin_name} -O3 -march=native (one thread)",
                          lambda a=native_algo: native_time(native, files, a), 1))
        times = interleaved_medians([c[1] for c in cases], repeats)
        for (label, _, count), t in zip(cases, times):
            rows.append((kernel, label, t / count))
        if files is None:
            rows.append((kernel, "Pinocchio C++", None, native_note or "not built"))
        rows.append((kernel, f"operations: analytic {op_counts(dyn.function(kernel))[0]}, "
                             f"AD {op_counts(dyn_ad.function(kernel))[0]}; largest difference {err:.1e} (relative)",
                     None, ""))
    return rows


def main(argv: list[str] | None = None) -> int:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--robots", nargs="+", default=list(ROBOTS), choices=list(ROBOTS))
    ap.add_argument("--batch", type=int, default=100_000)
    ap.add_argument("--loop", type=int, default=5_000)
    ap.add_argument("--repeats", type=int, default=7)
    ap.add_argument("--instructions", action="store_true",
                    help="also count the instructions per sample of both kernels with valgrind (slow)")
    ap.add_argument("--one", nargs=4, metavar=("ROBOT", "KERNEL", "METHOD", "N"), help=argparse.SUPPRESS)
    ap.add_argument("--native", type=Path, default=None,
                    help="a pin_native binary built before (by bench_dynamics.build_native); default: build it "
                         "here (minutes on a busy machine)")
    args = ap.parse_args(argv)
    if args.one:
        _one_call(*args.one[:3], int(args.one[3]))
        return 0
    from robodyn.kernels.simd import cpu_level

    with tempfile.TemporaryDirectory() as tmp:
        native, native_note = (args.native, "") if args.native else build_native(Path(tmp))
        print(f"# robodyn {rd.__version__} derivative benchmark — {time.strftime('%Y-%m-%d %H:%M')} — "
              f"{platform.processor() or platform.machine()}, {os.cpu_count()} CPUs, kernels at CPU level "
              f"{cpu_level()}; medians of {args.repeats} interleaved repeats; load average "
              f"{os.getloadavg()[0]:.1f} at the start")
        for name in args.robots:
            rows = bench_robot(name, args.batch, args.loop, args.repeats, native, native_note)
            print(f"\n## {name} (load average {os.getloadavg()[0]:.1f})\n")
            print("| kernel | implementation | per sample | ratio (peer / robodyn analytic) |")
            print("|---|---|---|---|")
            base = {r[0]: r[2] for r in rows if r[1].endswith("(analytic)")}
            for kernel, label, t, *note in rows:
                ratio = f"{t / base[kernel]:.2f}×" if t is not None and not label.endswith("(analytic)") else ""
                shown = fmt_time(t) if t is not None else (note[0] if note else "")
                print(f"| {kernel} | {label} | {shown} | {ratio} |")
            if args.instructions:
                for kernel in KERNELS:
                    counts = {m: instructions(name, kernel, m) for m in ("analytic", "ad")}
                    if None in counts.values():
                        print(f"\n{kernel}: no instruction counts (valgrind missing or no summary)")
                        continue
                    print(f"\n{kernel}: {counts['analytic']:.0f} instructions per sample (analytic), "
                          f"{counts['ad']:.0f} (AD graphs): {counts['ad'] / counts['analytic']:.2f}× "
                          "(callgrind, x86-64-v3)")
    return 0


if __name__ == "__main__":
    sys.exit(main())
