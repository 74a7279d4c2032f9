"""``robodyn bench MODEL``: how fast this machine evaluates the model's kernels (robodyn alone;
the comparisons with Pinocchio, MuJoCo and TOPP-RA are the scripts in benchmarks/)."""

from __future__ import annotations

import argparse
import os
import platform
import statistics
import time
from typing import Any

import numpy as np

from robodyn.cli._common import add_model_argument, integer_at_least, print_json

KERNELS = ("inverse_dynamics", "mass_matrix", "forward_dynamics", "gravity", "inverse_dynamics_derivatives")



def register(sub: argparse._SubParsersAction) -> None:
    p = sub.add_parser("bench", help="time the model's kernels on this machine (build, batched, single call)",
                       description="Build (or load) MODEL's kernels and time them per sample: batched with one "
                                   "thread and with all cores, and single calls from Python; medians of "
                                   "interleaved repeats. The comparisons with peers are in benchmarks/.")
    add_model_argument(p)
    p.add_argument("--batch", type=integer_at_least(1), default=10_000, help="samples per batched call (default 10000)")
    p.add_argument("--repeats", type=integer_at_least(1), default=7, help="repeats (default 7)")
    p.add_argument("--json", action="store_true", help="print the figures as JSON")
    p.set_defaults(func=run)


def _median_time(fns: list[Any], repeats: int) -> list[float]:
    for f in fns:
        f()
    times: list[list[float]] = [[] for _ in fns]
    for _ in range(repeats):
        for k, f in enumerate(fns):
            t0 = time.perf_counter()
            f()
            times[k].append(time.perf_counter() - t0)
    return [statistics.median(t) for t in times]


def run(args: argparse.Namespace) -> int:
    import robodyn as rd

    from robodyn.cli._common import load_model

    model = load_model(args)
    dyn1 = rd.dynamics(model, threads=1)
    cores = os.cpu_count() or 1
    dynN = rd.dynamics(model, threads=cores)
    names = [k for k in KERNELS if k in dyn1.kernel_names]
    t0 = time.perf_counter()
    dyn1.build(tuple(names))
    t_build = time.perf_counter() - t0
    rng = np.random.default_rng(0)
    spec_inputs = {"inverse_dynamics": 3, "mass_matrix": 1, "forward_dynamics": 3, "gravity": 1,
                   "inverse_dynamics_derivatives": 3}
    sizes = [dyn1._registry[k].input_sizes_for(dyn1.terms.dims) for k in names]
    # the batch's arrays (inputs, one result per thread count) must fit in memory: beyond it
    # NumPy's MemoryError, or worse, swapping
    per_sample = max(8 * (sum(insz[: spec_inputs[k]]) + 2 * sum(dyn1.kernel(k).out_sizes)) for k, insz in zip(names, sizes))
    try:
        memory = os.sysconf("SC_PAGE_SIZE") * os.sysconf("SC_PHYS_PAGES")
    except (ValueError, OSError, AttributeError):
        memory = None
    if memory and args.batch * per_sample > memory // 2:
        from robodyn.errors import ArgumentError

        raise ArgumentError(f"bench: --batch {args.batch}: the samples and results take {args.batch * per_sample / 2**30:.3g} GiB, "
                            f"more than half of this machine's memory ({memory / 2**30:.3g} GiB); use at most "
                            f"{memory // 2 // per_sample} samples")
    rows = []
    for name, insz in zip(names, sizes):
        big = [rng.uniform(-1.0, 1.0, size=(args.batch, s)) for s in insz[: spec_inputs[name]]]
        one = [a[0].copy() for a in big]
        f1, fN = getattr(dyn1, name), getattr(dynN, name)
        loops = 2000

        def single(f1=f1, one=one):
            for _ in range(loops):
                f1(*one)

        tb1, tbN, ts = _median_time([lambda: f1(*big), lambda: fN(*big), single], args.repeats)
        rows.append({"kernel": name, "batched_1_thread_s": tb1 / args.batch, f"batched_{cores}_threads_s": tbN / args.batch,
                     "single_call_s": ts / loops})
    data = {"model": getattr(model, "name", args.model), "n": dyn1.n, "backend": dyn1.backend,
            "machine": f"{platform.processor() or platform.machine()}, {cores} CPUs", "date": time.strftime("%Y-%m-%d"),
            "build_or_load_s": t_build, "batch": args.batch, "rows": rows}
    if args.json:
        print_json(data)
        return 0
    print(f"{data['model']} (n = {dyn1.n}, {dyn1.backend} kernels) on {data['machine']}, {data['date']}; "
          f"kernels built or loaded in {t_build:.2f} s; medians of {args.repeats} repeats")
    print(f"{'kernel':<30} {'batched, 1 thread':>18} {f'batched, {cores} threads':>20} {'single call':>13}")
    for r in rows:
        print(f"{r['kernel']:<30} {_t(r['batched_1_thread_s']):>18} {_t(r[f'batched_{cores}_threads_s']):>20} "
              f"{_t(r['single_call_s']):>13}")
    print("per sample; peers side by side: benchmarks/bench_dynamics.py, bench_simulate.py, bench_uses.py")
    return 0


def _t(s: float) -> str:
    return f"{s * 1e9:.0f} ns" if s < 1e-6 else f"{s * 1e6:.2f} µs"
