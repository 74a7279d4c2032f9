"""Per-sample timing of robodyn's kernels against Pinocchio and MuJoCo, in one process.

Run:  .venv/bin/pip install -e ".[bench]" && .venv/bin/python benchmarks/bench_dynamics.py

For the Panda (7 joints, fingers removed) and the UR5 of example-robot-data it prints, per
sample, the median over repeats of: robodyn batched (10^5 samples, 1 and 2 threads), robodyn
single call from Python, Pinocchio called in a Python loop (for the derivative kernels
``computeRNEADerivatives`` / ``computeABADerivatives``), Pinocchio's ``rneaInParallel`` /
``abaInParallel`` (ModelPool, same thread counts) and MuJoCo's ``mj_inverse`` / ``mj_forward``
in a Python loop (on the same URDF, visual and collision geometry stripped). Then the ratios.
Also the kernel build time (empty cache) and the load time from the cache. The implementations
run in turn within each repeat (interleaved), so a slow phase of a shared machine hits all alike.
"""

from __future__ import annotations

import argparse
import os
import platform
import re
import statistics
import sys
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


def interleaved_medians(fns, repeats: int) -> list[float]:
    """Median time of each callable, the callables run in turn within every repeat, so that a
    slow phase of a shared machine hits all of them alike (ratios stay fair)."""
    for fn in fns:
        fn()  # warm-up
    times: list[list[float]] = [[] for _ in fns]
    for _ in range(repeats):
        for k, fn in enumerate(fns):
            t0 = time.perf_counter()
            fn()
            times[k].append(time.perf_counter() - t0)
    return [statistics.median(t) for t in times]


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


def bench_robot(name: str, n_batch: int, n_loop: int, repeats: int) -> list[tuple[str, str, float | None, str]]:
    rel, tip, lock = ROBOTS[name]
    path = erd(rel)
    robot = rd.Robot.from_urdf(path, tip=tip)
    n = robot.n
    rng = np.random.default_rng(0)
    Q, V, A = (rng.uniform(-1.0, 1.0, size=(n_batch, n)) for _ in range(3))
    rows: list[tuple[str, str, float | None, str]] = []

    # build from an empty cache, then load from it
    with tempfile.TemporaryDirectory() as tmp:
        old = os.environ.get("ROBODYN_CACHE_DIR")
        os.environ["ROBODYN_CACHE_DIR"] = tmp
        t0 = time.perf_counter()
        rd.Dynamics(robot).build()
        t_build = time.perf_counter() - t0
        t0 = time.perf_counter()
        rd.Dynamics(robot).build()
        t_load = time.perf_counter() - t0
        if old is None:
            del os.environ["ROBODYN_CACHE_DIR"]
        else:
            os.environ["ROBODYN_CACHE_DIR"] = old
    rows.append(("build", "robodyn, all kernels, empty cache (s)", t_build, ""))
    rows.append(("build", "robodyn, all kernels, from cache (s)", t_load, ""))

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
        cases: list[tuple[str, object, int]] = [
            ("robodyn batched, 1 thread", lambda: f1(*args), n_batch),
            ("robodyn batched, 2 threads", lambda: f2(*args), n_batch),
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
    return rows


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
    args = ap.parse_args(argv)
    print(f"# robodyn {rd.__version__} benchmark — {time.strftime('%Y-%m-%d')} — {platform.processor() or platform.machine()}, "
          f"{os.cpu_count()} CPUs, Python {platform.python_version()}; medians of {args.repeats} repeats")
    for name in args.robots:
        rows = bench_robot(name, args.batch, args.loop, args.repeats)
        print(f"\n## {name}\n")
        print("| kernel | implementation | per sample | ratio (peer / robodyn 1 thread) |")
        print("|---|---|---|---|")
        base = {r[0]: r[2] for r in rows if r[1] == "robodyn batched, 1 thread"}
        for algo, impl, t, note in rows:
            ratio = ""
            if algo in base and t is not None and not impl.startswith("robodyn batched, 1"):
                ratio = f"{t / base[algo]:.2f}×"
            print(f"| {algo} | {impl} | {fmt_time(t) if t is not None else note} | {ratio} |")
    return 0


if __name__ == "__main__":
    sys.exit(main())
