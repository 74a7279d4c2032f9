"""Timing of the trajectory uses against their targets and against TOPP-RA, in one process.

Run:  .venv/bin/pip install -e ".[bench]" && .venv/bin/python benchmarks/bench_uses.py [--only topp,along]

Issue 11's targets (medians of interleaved repeats; the machine's CPU count printed beside):

* time-optimal path scaling ≥ 3× faster than TOPP-RA (``toppra``, seidel solver) on the same
  path and grid (100 and 1600 intervals, the planar 2R with torque limits; TOPP-RA gets the
  compiled inverse dynamics as its callable);
* inverse dynamics along a 10⁴-sample trajectory of a 7-joint arm (the Panda) < 3 ms;
* a 2R minimum-time solve < 1 s (all starts included), a 6-joint arm < 30 s with an accurate\n  result (the UR5 with its URDF's limits, the PUMA 560 with |q̇| ≤ 8 rad/s; open-loop error\n  ≤ 1e-3).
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

    # the same discrete problem: limits at both ends of every stage (robodyn's scheme)
    tc = constraint.JointTorqueConstraint(lambda q, v, a: dyn.inverse_dynamics(q, v, a), np.stack([-L, L], 1),
                                          np.zeros(2), discretization_scheme=constraint.DiscretizationType.Interpolation)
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


def _structure(r) -> str:
    """The bang-bang structure in a few words: per joint, the share of intervals with its torque
    at a bound and of nodes with its speed at a bound (|x| >= (1 - 1e-3) bound)."""
    at_tau = np.abs(r.tau) >= (1 - 1e-3) * r.tau_max
    parts = [f"some torque at a bound on {np.mean(at_tau.any(axis=1)):.0%} of the intervals"]
    parts.append("torque at a bound per joint " + "/".join(f"{v:.0%}" for v in at_tau.mean(axis=0)))
    if r.qd_max is not None and np.any(np.isfinite(r.qd_max)):
        at_v = np.abs(r.qd) >= (1 - 1e-3) * r.qd_max
        parts.append("speed at a bound per joint " + "/".join(f"{v:.0%}" for v in at_v.mean(axis=0)))
    return "; ".join(parts)


def optimal(repeats: int, ill_posed: bool = False) -> list[str]:
    """Minimum time of the 2R, the UR5 (its URDF's torque and velocity limits, the defaults) and
    the PUMA 560 with |q̇| <= 8 rad/s (every start and the refinement included).

    Kernels are built first (their compilation is the kernel cache's business, timed apart, as is
    that of the compiled NLP derivatives, cached with the kernels after a first run); the first
    call in the process builds the NLPs (CasADi graphs), later calls reuse them: both are
    reported, wall and CPU time (the CPU time is the steadier figure on a loaded machine), with
    the load average beside them. The 6-joint arms run once per repeat up to 3. ``ill_posed``
    adds the PUMA without a velocity bound, once (its light wrist makes the problem ill-posed:
    the result warns, and takes minutes).
    """
    from robodyn.uses.optimal import OPEN_LOOP_TOL, _segment_functions

    out = [f"load average {os.getloadavg()[0]:.2f} at the start"]
    puma_q0, puma_qf = np.zeros(6), np.array([0.8, -0.5, 0.6, 0.4, 0.3, 0.2])
    puma_tau = np.array([97.6, 186.4, 89.4, 24.2, 20.1, 21.3])
    cases = [("2R", rd.models.planar_2r(), WAYPOINTS[0], WAYPOINTS[-1], np.array([60.0, 25.0]), None, 1.0, repeats),
             ("UR5 (its own limits)", rd.models.example_robot("ur5"), puma_q0, puma_qf, None, None, 30.0, min(repeats, 3)),
             ("PUMA 560, |q̇| <= 8 rad/s", rd.models.puma560(), puma_q0, puma_qf, puma_tau, 8.0, 30.0, min(repeats, 3))]
    if ill_posed:
        cases.append(("PUMA 560 without a velocity bound", rd.models.puma560(), puma_q0, puma_qf, puma_tau, None, 30.0, 0))
    for name, robot, q0, qf, lim, vmax, target, reps in cases:
        dyn = rd.dynamics(robot)
        t0 = time.perf_counter()
        dyn.build(("inverse_dynamics", "forward_dynamics", "gravity", "mass_matrix"))
        t_kernels = time.perf_counter() - t0
        t0 = time.perf_counter()
        _segment_functions(dyn, robot.n, robot.n)
        t_deriv = time.perf_counter() - t0
        walls, cpus = [], []
        for _ in range(1 + reps):
            t0, c0 = time.perf_counter(), time.process_time()
            r = rd.optimal_motion(dyn, q0, qf, objective="time", tau_max=lim, qd_max=vmax)
            walls.append(time.perf_counter() - t0)
            cpus.append(time.process_time() - c0)
        then = (f"then median {statistics.median(walls[1:]):.2f} s wall / {statistics.median(cpus[1:]):.2f} s CPU of {reps}"
                if reps else "no repeat")
        out.append(
            f"{name} minimum time (target < {target:g} s): first call {walls[0]:.2f} s wall / {cpus[0]:.2f} s CPU "
            f"(NLPs built), {then}; kernels ready in {t_kernels:.2f} s, compiled NLP derivatives in {t_deriv:.2f} s; "
            f"T = {r.T:.6f} s (coarse grid {r.coarse:.6f} s), {r.iterations} iterations, "
            f"starts {[(s[0], None if s[1] is None else round(s[1], 6)) for s in r.starts]}, "
            f"open-loop error {r.open_loop_error:.2g} (accurate: {r.open_loop_error <= OPEN_LOOP_TOL}); "
            f"{_structure(r)}; load average {os.getloadavg()[0]:.2f}")
    return out


def main(argv=None) -> int:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--repeats", type=int, default=9)
    ap.add_argument("--only", default="topp,along,optimal", help="comma-separated sections (default: all)")
    ap.add_argument("--ill-posed", action="store_true",
                    help="optimal: also the PUMA 560 without a velocity bound (minutes; warns)")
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
        print("\n".join(optimal(args.repeats, args.ill_posed)))
    return 0


if __name__ == "__main__":
    sys.exit(main())
