"""``robodyn optimize MODEL``: the minimum-time or minimum-energy rest-to-rest motion (IPOPT)."""

from __future__ import annotations

import argparse
from typing import Any

import numpy as np

from robodyn.cli._common import (fmt_vector as _vec, motion_endpoints, add_model_argument, add_output_options, integer_at_least, load_model, output_folder, per_joint,
                                 positive_number, print_json, vector)



def register(sub: argparse._SubParsersAction) -> None:
    p = sub.add_parser(
        "optimize", help="minimum-time or minimum-energy rest-to-rest motion (direct transcription, IPOPT)",
        description="The optimal rest-to-rest motion from --from to --to under torque (and velocity) bounds: "
                    "minimum time, or minimum energy ∫uᵀu dt in --T seconds. Without --from/--to on planar_2r: "
                    "the lecture's motion (hanging down to link 1 horizontal, link 2 up) with |τ| ≤ (60, 25) N·m.")
    add_model_argument(p)
    p.add_argument("--objective", choices=("time", "energy"), default="time", help="default: time")
    p.add_argument("--from", dest="q0", type=vector, default=None, metavar="Q0",
                   help="start, comma-separated per joint (rad or m; pi allowed); default 0")
    p.add_argument("--to", dest="qf", type=vector, default=None, metavar="QF", help="goal, as --from")
    p.add_argument("--T", type=positive_number, default=None, help="duration for --objective energy, s")
    p.add_argument("--tau-max", type=vector, default=None, metavar="TAU",
                   help="input bounds (N·m or N; one value for all); default: the model's")
    p.add_argument("--qd-max", type=vector, default=None, metavar="QD", help="velocity bounds (rad/s or m/s)")
    p.add_argument("--grid", type=integer_at_least(4), default=40, help="intervals of the first grid (default 40; refined to 2x)")
    p.add_argument("--no-refine", action="store_true", help="skip the refinement on the doubled grid")
    add_output_options(p)
    p.set_defaults(func=run)


def run(args: argparse.Namespace) -> int:
    import robodyn as rd
    from robodyn.errors import ArgumentError

    model = load_model(args)
    dyn = rd.dynamics(model)
    nu = len(model.inputs)
    q0, qf, tau_max, _ = motion_endpoints(args, nu, "optimize", (60.0, 25.0))  # nu: the links of elastic joints
    qd_max = per_joint(args.qd_max, dyn.n, "--qd-max")
    if args.objective == "energy" and args.T is None:
        raise ArgumentError("optimize: --objective energy needs the duration --T")
    if args.objective == "time" and args.T is not None:
        raise ArgumentError("optimize: --T is the result of --objective time; give it only with --objective energy")
    m = rd.optimal_motion(dyn, q0, qf, objective=args.objective, T=args.T, tau_max=tau_max, qd_max=qd_max,
                          grid=args.grid, refine=not args.no_refine)
    names = list(getattr(model, "coordinates", None) or [f"q{i + 1}" for i in range(dyn.n)])
    sat = m.saturation()
    data: dict[str, Any] = {
        "model": getattr(model, "name", args.model), "objective": m.objective, "T": m.T, "energy": m.energy,
        "status": m.status, "iterations": m.iterations, "grid": m.grid, "coarse": m.coarse,
        "open_loop_error": m.open_loop_error, "solve_time": m.solve_time, "q0": q0, "qf": qf, "tau_max": m.tau_max,
        "starts": [{"start": s, "T": t, "status": st} for s, t, st in m.starts],
        "saturation": [{"input": i + 1, "from": a, "to": b, "sign": sg} for i, a, b, sg in sat],
    }
    folder = output_folder(args)
    if folder is not None:
        data["files"] = _write(folder, m, names)
    if args.json:
        print_json(data)
        return 0
    what = "minimum time" if m.objective == "time" else f"minimum energy in T = {m.T:g} s"
    speeds = f", |q̇| ≤ {_vec(m.qd_max)}" if m.qd_max is not None and np.any(np.isfinite(m.qd_max)) else ""
    print(f"{data['model']}: {what}, from {_vec(q0)} to {_vec(qf)}, |u| ≤ {_vec(m.tau_max)}{speeds}")
    print(f"  T = {m.T:.6g} s, ∫uᵀu dt = {m.energy:.6g} N²·m²·s  (IPOPT {m.status}, {m.iterations} iterations, "
          f"{m.solve_time:.2f} s)")
    first = "T" if m.objective == "time" else "energy"
    print(f"  grid {m.grid} intervals; on the first grid {first} = {m.coarse:.6g}")
    print(f"  open-loop check: the torques simulated reach the nodes within {m.open_loop_error:.2e}")
    if len(m.starts) > 1:
        print("  starts: " + "; ".join(f"{s}: " + (f"T = {t:.6g} s" if t is not None else st) for s, t, st in m.starts))
    for i, a, b, sg in sat:
        print(f"  input {i + 1} at its {'upper' if sg > 0 else 'lower'} bound for t = {a:.4g}–{b:.4g} s")
    for f in data.get("files", []):
        print(f"wrote {f}")
    return 0



def _write(folder: Any, m: Any, names: list[str]) -> list[str]:
    from robodyn.plots import optimal_figure, png

    path = folder / f"optimal_{m.objective}.png"
    path.write_bytes(png(optimal_figure(m, names)))
    data = folder / f"optimal_{m.objective}.npz"
    np.savez(data, t=m.t, q=m.q, qd=m.qd, tau=m.tau)
    return [str(path), str(data)]
