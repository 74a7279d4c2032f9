"""What the joint-space extensions cost: the Panda's inverse dynamics with and without them.

Run:  .venv/bin/pip install -e ".[bench]" && .venv/bin/python benchmarks/bench_extensions.py

Issue 9's targets: a robot without extensions pays nothing (its ``inverse_dynamics`` is the same
graph as its ``rigid_inverse_dynamics``: the generated C code is compared byte for byte, then
both are timed), and the extensions add at most 15 % to inverse dynamics on the Panda. The
variants, each a separate compiled kernel of the same 7-joint Panda (fingers locked):

* rigid — no extensions;
* motors — rotor inertias and gear ratios (the constant ``B_m q̈``);
* viscous and asymmetric Coulomb friction (exact ``sgn``), alone and with motors;
* the same plus the Stribeck term (one ``exp`` per joint), alone, with motors, and smoothed
  (``smoothing=1e-3``: ``tanh`` instead of ``sgn``);
* the complete rotor model (rotors as bodies: gyroscopic terms in M and c) — an option whose
  cost is reported, not part of the 15 % target (which is about the lecture's extensions).

Per sample, medians of interleaved repeats (the variants run in turn within each repeat, so a
slow phase of the shared machine hits all alike), batched (10^4 samples into a preallocated
``out=``, 1 thread) and single calls from Python. The last row times the rigid robot's
``rigid_inverse_dynamics`` kernel, the same code as its ``inverse_dynamics``: its difference
from the first row is the noise of the measurement.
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
from tests._peers import erd  # noqa: E402  (locates example-robot-data)

TARGET = 0.15  # the issue's bound on the extensions' overhead


def interleaved_medians(fns, repeats: int) -> list[float]:
    """Median time of each callable, run in turn within every repeat, in a new random order each
    time (measured: the first of a fixed order was up to 20 % slower than the same code later)."""
    for fn in fns:
        fn()
    times: list[list[float]] = [[] for _ in fns]
    order = np.random.default_rng(1)
    for _ in range(repeats):
        for k in order.permutation(len(fns)):
            t0 = time.perf_counter()
            fns[k]()
            times[k].append(time.perf_counter() - t0)
    return [statistics.median(t) for t in times]


def variants(panda: rd.Robot) -> dict[str, tuple[rd.Robot, float | None]]:
    n = panda.n
    motors = dict(inertia=np.full(n, 2e-5), ratio=np.full(n, 100.0))
    friction = dict(viscous=np.full(n, 0.5), coulomb=np.stack([np.full(n, 1.2), np.full(n, 0.9)], axis=1),
                    static=np.full(n, 1.5), stribeck_velocity=np.full(n, 0.05))
    both = panda.with_motors(**motors).with_friction(**friction)
    plain = dict(viscous=friction["viscous"], coulomb=friction["coulomb"])
    return {
        "rigid": (panda, None),
        "motors": (panda.with_motors(**motors), None),
        "viscous + Coulomb friction": (panda.with_friction(**plain), None),
        "motors + viscous + Coulomb": (panda.with_motors(**motors).with_friction(**plain), None),
        "friction with Stribeck": (panda.with_friction(**friction), None),
        "motors + friction with Stribeck": (both, None),
        "motors + friction with Stribeck, smoothed": (both, 1e-3),
        "complete rotors (gyroscopic terms)": (panda.with_motors(**motors, model="complete"), None),
    }


def same_code(robot: rd.Robot) -> bool:
    """Whether the rigid robot's inverse_dynamics and rigid_inverse_dynamics generate the same C."""
    from robodyn.kernels.build import c_source

    dyn = rd.dynamics(robot)
    a = c_source(dyn.function("inverse_dynamics")).replace("rd_inverse_dynamics", "K")
    b = c_source(dyn.function("rigid_inverse_dynamics")).replace("rd_rigid_inverse_dynamics", "K")
    return a == b


def main(argv: list[str] | None = None) -> int:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--batch", type=int, default=10_000)
    ap.add_argument("--loop", type=int, default=5_000)
    ap.add_argument("--repeats", type=int, default=9)
    args = ap.parse_args(argv)
    panda = rd.Robot.from_urdf(erd("panda_description/urdf/panda.urdf"), tip="panda_link8")
    n = panda.n
    rng = np.random.default_rng(0)
    Q, V, A = (rng.uniform(-1.0, 1.0, size=(args.batch, n)) for _ in range(3))
    print(f"# robodyn {rd.__version__} extension overhead — {time.strftime('%Y-%m-%d')} — "
          f"{platform.processor() or platform.machine()}, {os.cpu_count()} CPUs, Python "
          f"{platform.python_version()}; Panda (n = {n}); medians of {args.repeats} interleaved repeats")
    print(f"\nrigid robot: inverse_dynamics generates the same C code as rigid_inverse_dynamics: {same_code(panda)}")

    cases = variants(panda)
    dyns = {k: rd.dynamics(r, threads=1, smoothing=s) for k, (r, s) in cases.items()}
    rigid_only = rd.dynamics(panda, threads=1)
    for d in (*dyns.values(),):
        d.build(("inverse_dynamics",))
    rigid_only.build(("rigid_inverse_dynamics",))

    out = np.empty_like(Q)  # preallocated: no page faults of a fresh output in the timing
    batch_fns = [lambda d=d: d.inverse_dynamics(Q, V, A, out=out) for d in dyns.values()]
    batch_fns.append(lambda: rigid_only.rigid_inverse_dynamics(Q, V, A, out=out))
    q, v, a = Q[: args.loop], V[: args.loop], A[: args.loop]

    def looped(f):
        def run():
            for k in range(args.loop):
                f(q[k], v[k], a[k])
        return run

    single_fns = [looped(d.inverse_dynamics) for d in dyns.values()]
    single_fns.append(looped(rigid_only.rigid_inverse_dynamics))
    tb = interleaved_medians(batch_fns, args.repeats)
    ts = interleaved_medians(single_fns, args.repeats)
    names = [*dyns, "rigid (rigid_inverse_dynamics kernel)"]
    print("\n| variant | batched, per sample | vs rigid | single call | vs rigid |")
    print("|---|---|---|---|---|")
    worst = 0.0
    for k, name in enumerate(names):
        rb, rs = tb[k] / tb[0] - 1.0, ts[k] / ts[0] - 1.0
        if name not in ("rigid", names[-1]) and "complete" not in name:
            worst = max(worst, rb)
        print(f"| {name} | {tb[k] / args.batch * 1e9:.0f} ns | {rb:+.1%} | {ts[k] / args.loop * 1e6:.2f} µs | {rs:+.1%} |")
    verdict = "meets" if worst <= TARGET else "MISSES"
    print(f"\nworst batched overhead of the extensions: {worst:+.1%} ({verdict} the {TARGET:.0%} target)")
    return 0


if __name__ == "__main__":
    sys.exit(main())
