"""Sweeps on Dask: the speed-up of 2 worker processes over 1, and the engine's per-point overhead.

Run:  .venv/bin/pip install -e ".[sweep]" && .venv/bin/python benchmarks/bench_sweep.py
      (--points 200 --repeat 3 by default; --points 40 for a quick look)

1. Speed-up: ``--points`` minimum-time rest-to-rest problems of the planar 2R
   (``rd.optimal_motion``, grid 12, no refinement, IPOPT), a grid over the torque limit of
   joint 1 (40 … 80 N·m) and the goal of joint 2 (0 … π/2 rad), on a ``distributed.LocalCluster``
   of 1 and then 2 worker processes (one thread each). The clusters are started and warmed up
   (kernels loaded on every worker) outside the timing; the target on 2 cores is ≥ 1.7×.
2. Overhead: ``--points`` cheap points (``rd.min_time_scaling`` of a cubic, 101 samples, a few
   ms each) as a plain Python loop over the uses, as ``rd.sweep(client="serial")`` and as
   ``rd.sweep`` on a 1-worker cluster; the overhead per point is the difference to the loop.

The machine is shared: medians of ``--repeat`` interleaved runs. Never a timed test.
"""

from __future__ import annotations

import argparse
import os
import platform
import statistics
import time

import numpy as np

import robodyn as rd

Q0 = [-np.pi / 2, 0.0]


def optimal_grid(points: int) -> list[dict]:
    rows = max(1, int(round(np.sqrt(points / 2))))
    cols = int(np.ceil(points / rows))
    combos = [(t, g) for t in np.linspace(40.0, 80.0, cols) for g in np.linspace(0.0, np.pi / 2, rows)]
    return [{"tau_max.1": float(t), "qf.2": float(g)} for t, g in combos[:points]]


def cheap_grid(points: int) -> list[dict]:
    return [{"qf.2": float(g)} for g in np.linspace(0.0, np.pi / 2, points)]


def loop(dyn, grid: list[dict]) -> list:
    """The plain serial loop over the uses that the cheap sweep runs."""
    out = []
    for p in grid:
        traj = rd.trajectories.cubic(Q0, [0.0, p["qf.2"]], 0.5, samples=101)
        out.append(rd.min_time_scaling(dyn, rd.inverse_dynamics_along(dyn, traj, tau_max=[50.0, 50.0])).k)
    return out


def main() -> None:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--points", type=int, default=200)
    ap.add_argument("--repeat", type=int, default=3)
    args = ap.parse_args()
    import logging

    import distributed

    for name in ("distributed", *(k for k in logging.root.manager.loggerDict if k.startswith("distributed."))):
        logging.getLogger(name).setLevel(logging.ERROR)
    robot = rd.models.planar_2r()
    hard = rd.SweepJob("optimal_motion", robot, backend="casadi", q0=Q0, grid=12, refine=False,
                       **{"qf.1": 0.0, "tau_max.2": 50.0})
    cheap = rd.SweepJob("min_time_scaling", robot, backend="casadi", q0=Q0, T=0.5, samples=101,
                        tau_max=[50.0, 50.0], **{"qf.1": 0.0})
    hard_grid, easy_grid = optimal_grid(args.points), cheap_grid(args.points)
    print(f"robodyn sweep benchmark — {platform.processor() or platform.machine()}, {os.cpu_count()} cores, "
          f"{args.points} points, medians of {args.repeat}")
    clusters = {}
    for w in (1, 2):
        c = distributed.LocalCluster(n_workers=w, threads_per_worker=1, processes=True, dashboard_address=":0",
                                     silence_logs=40)
        clusters[w] = (c, distributed.Client(c))
        for job in (hard, cheap):  # warm-up: every worker builds its kernels (and IPOPT loads) once
            rd.sweep(job, [{"qf.2": 0.1 * i, **({"tau_max.1": 60.0} if job is hard else {})} for i in range(2 * w)],
                     client=clusters[w][1], chunk=1)
    dyn = rd.dynamics(robot, backend="casadi")
    loop(dyn, easy_grid[:2])  # warm-up of this process (the serial sweep and the plain loop)
    rd.sweep(cheap, easy_grid[:2], client="serial")
    times: dict[str, list[float]] = {k: [] for k in ("hard1", "hard2", "loop", "serial", "dask1")}
    checks = []
    for r in range(args.repeat):
        for w in (1, 2):
            t0 = time.perf_counter()
            table = rd.sweep(hard, hard_grid, client=clusters[w][1])
            times[f"hard{w}"].append(time.perf_counter() - t0)
            checks.append((w, table))
        t0 = time.perf_counter()
        loop(dyn, easy_grid)
        times["loop"].append(time.perf_counter() - t0)
        t0 = time.perf_counter()
        rd.sweep(cheap, easy_grid, client="serial")
        times["serial"].append(time.perf_counter() - t0)
        t0 = time.perf_counter()
        rd.sweep(cheap, easy_grid, client=clusters[1][1])
        times["dask1"].append(time.perf_counter() - t0)
        print(f"  repeat {r + 1}: " + ", ".join(f"{k} {v[-1]:.3g} s" for k, v in times.items()), flush=True)
    for c, client in clusters.values():
        client.close()
        c.close()
    med = {k: statistics.median(v) for k, v in times.items()}
    ref = checks[0][1].drop(columns=["wall_time"])
    same = all(t.drop(columns=["wall_time"]).equals(ref) for _, t in checks)
    failed = int(ref.error.notna().sum())
    n = args.points
    print(f"minimum-time 2R problems ({n}, {failed} failed): 1 worker {med['hard1']:.3g} s, 2 workers "
          f"{med['hard2']:.3g} s -> speed-up {med['hard1'] / med['hard2']:.2f}x (target >= 1.7x); "
          f"{med['hard1'] / n * 1e3:.0f} ms per problem; tables identical: {same}")
    print(f"overhead per point (min_time_scaling, {n} points): plain loop {med['loop'] / n * 1e3:.2f} ms/point; "
          f"rd.sweep serial +{(med['serial'] - med['loop']) / n * 1e3:.2f} ms; rd.sweep on 1 Dask worker "
          f"+{(med['dask1'] - med['loop']) / n * 1e3:.2f} ms")


if __name__ == "__main__":
    main()
