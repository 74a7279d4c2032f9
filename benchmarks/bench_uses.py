"""Timing of the trajectory uses against their targets and against TOPP-RA, in one process.

Run:  .venv/bin/pip install -e ".[bench]" && .venv/bin/python benchmarks/bench_uses.py [--only topp,along]

Issue 11's targets (medians of interleaved repeats; the machine's CPU count printed beside):

* time-optimal path scaling ≥ 3× faster than TOPP-RA (``toppra``, seidel solver) on the same
  path and grid (100 and 1600 intervals, the planar 2R with torque limits; TOPP-RA gets the
  compiled inverse dynamics as its callable);
* inverse dynamics along a 10⁴-sample trajectory of a 7-joint arm (the Panda) < 3 ms;
* a 2R minimum-time solve < 1 s (all starts included), a 6-joint arm (the PUMA 560) < 30 s.
"""

from __future__ import annotations

import argparse
import os
import platform
import statistics
import sys
import time
from pathlib import Path

import numpy as np

import robodyn as rd

sys.path.insert(0, str(Path(__file__).resolve().parent.parent))
from tests._peers import erd  # noqa: E402

WAYPOINTS = np.array([[-np.pi / 2, 0.0], [-0.7, 0.9], [0.0, np.pi / 2]])


def interleaved(fns, repeats):
    for f in fns:
        f()
    times = [[] for _ in fns]
    for _ in range(repeats):
        for k, f in enumerate(fns):
            t0 = time.perf_counter()
            f()
            times[k].append(time.perf_counter() - t0)
    return [statistics.median(t) for t in times]


def topp_vs_toppra(repeats: int) -> list[str]:
    import toppra as ta
    from toppra import algorithm, constraint

    from robodyn.uses.topp import _path

    ta.setup_logging("WARNING")
    dyn = rd.dynamics(rd.models.planar_2r())
    path = _path(WAYPOINTS, 2)
    L = np.array([40.0, 15.0])

    class Path(ta.interpolator.AbstractGeometricPath):
        def __call__(self, s, order=0):
            return path.evaluate(np.clip(s, 0.0, path.duration), order)

        @property
        def dof(self):
            return 2

        @property
        def path_interval(self):
            return np.array([0.0, path.duration])

    tc = constraint.JointTorqueConstraint(lambda q, v, a: dyn.inverse_dynamics(q, v, a), np.stack([-L, L], 1),
                                          np.zeros(2))
    lines = ["| grid | robodyn | TOPP-RA | TOPP-RA / robodyn | durations (robodyn, TOPP-RA) |", "|---|---|---|---|---|"]
    for N in (100, 1600):
        grid = np.linspace(0.0, path.duration, N + 1)
        ours = lambda: rd.time_optimal_scaling(dyn, path, tau_max=L, grid=N)  # noqa: E731
        theirs = lambda: algorithm.TOPPRA([tc], Path(), gridpoints=grid, solver_wrapper="seidel").compute_trajectory(0, 0)  # noqa: E731
        a, b = interleaved([ours, theirs], repeats)
        lines.append(f"| {N} | {a * 1e3:.2f} ms | {b * 1e3:.2f} ms | {b / a:.2f}× | {ours().duration:.6f}, "
                     f"{theirs().duration:.6f} s |")
    return lines


def along(repeats: int) -> list[str]:
    """The whole call from a fresh trajectory (its samples q, q̇, q̈ evaluated inside, as a user
    meets it), interleaved with the same call on samples evaluated before and with its two
    kernel calls alone (what the rest is overhead on); with the default threads and with one
    (on a loaded machine a threaded batch waits for its slowest thread)."""
    panda = rd.Robot.from_urdf(erd("panda_description/urdf/panda.urdf"), tip="panda_link8")
    q0 = np.zeros(7)
    qf = np.array([0.5, -0.4, 0.3, -2.0, 0.2, 1.6, 0.8])
    traj = rd.trajectories.quintic(q0, qf, 2.0, samples=10_000)
    q, qd, qdd = traj.jet(2)
    out = []
    for threads in (None, 1):
        dyn = rd.dynamics(panda, threads=threads)
        whole = lambda: rd.inverse_dynamics_along(dyn, traj.with_grid(samples=10_000))  # noqa: E731
        prepared = lambda: rd.inverse_dynamics_along(dyn, traj)  # noqa: E731
        kernels = lambda: (dyn.inverse_dynamics(q, qd, qdd), dyn.gravity(q))  # noqa: E731
        a, b, c = interleaved([whole, prepared, kernels], repeats)
        out.append(f"inverse dynamics along a 10⁴-sample Panda trajectory, {dyn.threads or 'default'} thread(s) "
                   f"(target < 3 ms): {a * 1e3:.2f} ms for the whole call (trajectory evaluation included), "
                   f"{b * 1e3:.2f} ms on samples evaluated before; its two kernel calls alone {c * 1e3:.2f} ms")
    return out


def optimal(repeats: int) -> list[str]:
    """Minimum time of the 2R and the PUMA 560 (every start and the refinement included).

    Kernels are built first (their compilation is the kernel cache's business, timed apart);
    the first call in the process builds the NLPs (CasADi graphs and their derivatives), later
    calls reuse them: both are reported, wall and CPU time (the CPU time is the steadier figure on
    a loaded machine), with the load average beside them. The PUMA runs once per repeat up to 3.
    """
    out = [f"load average {os.getloadavg()[0]:.2f} at the start"]
    cases = [("2R", rd.models.planar_2r(), WAYPOINTS[0], WAYPOINTS[-1], np.array([60.0, 25.0]), 1.0, repeats),
             ("PUMA 560", rd.models.puma560(), np.zeros(6), np.array([0.8, -0.5, 0.6, 0.4, 0.3, 0.2]),
              np.array([97.6, 186.4, 89.4, 24.2, 20.1, 21.3]), 30.0, min(repeats, 3))]
    for name, robot, q0, qf, lim, target, reps in cases:
        dyn = rd.dynamics(robot)
        t0 = time.perf_counter()
        dyn.build(("inverse_dynamics", "forward_dynamics", "gravity", "mass_matrix"))
        t_kernels = time.perf_counter() - t0
        walls, cpus = [], []
        for _ in range(1 + reps):
            t0, c0 = time.perf_counter(), time.process_time()
            r = rd.optimal_motion(dyn, q0, qf, objective="time", tau_max=lim)
            walls.append(time.perf_counter() - t0)
            cpus.append(time.process_time() - c0)
        out.append(
            f"{name} minimum time (target < {target:g} s): first call {walls[0]:.2f} s wall / {cpus[0]:.2f} s CPU "
            f"(NLPs built), then median {statistics.median(walls[1:]):.2f} s wall / {statistics.median(cpus[1:]):.2f} s CPU "
            f"of {reps}; kernels ready in {t_kernels:.2f} s; T = {r.T:.6f} s (coarse grid {r.coarse:.6f} s), "
            f"{r.iterations} iterations, starts {[(s[0], None if s[1] is None else round(s[1], 6)) for s in r.starts]}, "
            f"open-loop error {r.open_loop_error:.2g}; load average {os.getloadavg()[0]:.2f}")
    return out


def main(argv=None) -> int:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--repeats", type=int, default=9)
    ap.add_argument("--only", default="topp,along,optimal", help="comma-separated sections (default: all)")
    args = ap.parse_args(argv)
    only = set(args.only.split(","))
    load = ", load average %.2f %.2f %.2f" % os.getloadavg() if hasattr(os, "getloadavg") else ""
    print(f"# robodyn {rd.__version__} uses — {time.strftime('%Y-%m-%d')} — {platform.processor() or platform.machine()}, "
          f"{os.cpu_count()} CPUs{load}, Python {platform.python_version()}; medians of {args.repeats} interleaved repeats\n")
    if "topp" in only:
        print("## time-optimal path scaling (planar 2R, |τ| ≤ (40, 15) N·m)\n")
        print("\n".join(topp_vs_toppra(args.repeats)) + "\n")
    if "along" in only:
        print("## inverse dynamics along a trajectory\n")
        print("\n".join(along(args.repeats)) + "\n")
    if "optimal" in only:
        print("## optimal motion\n")
        print("\n".join(optimal(args.repeats)))
    return 0


if __name__ == "__main__":
    sys.exit(main())
