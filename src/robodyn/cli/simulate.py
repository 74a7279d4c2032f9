"""``robodyn simulate MODEL``: a simulation from an initial state, free or under a built-in controller."""

from __future__ import annotations

import argparse
from typing import Any

import numpy as np

from robodyn.cli._common import (fmt_vector as _vec, add_model_argument, add_output_options, load_model, output_folder, per_joint,
                                 positive_number, print_json, vector)


def register(sub: argparse._SubParsersAction) -> None:
    p = sub.add_parser(
        "simulate", help="simulate the model from an initial state (free motion, PD, PD + gravity)",
        description="Simulate MODEL from --q0 (default 0) and --qd0 (default 0) for --t-final seconds: free "
                    "(zero torque) or under a PD / PD-plus-gravity controller to the set-point --to. Prints the "
                    "final state, the energy balance and the solver's statistics; --out writes the samples "
                    "(NPZ, CSV) and a figure. Elastic-joint models take N link values for --q0 (the motors "
                    "start at the static equilibrium) or all 2N.")
    add_model_argument(p)
    p.add_argument("--q0", type=vector, default=None, help="initial coordinates, comma-separated (rad or m; pi allowed)")
    p.add_argument("--qd0", type=vector, default=None, help="initial velocities (rad/s or m/s)")
    p.add_argument("--t-final", type=positive_number, default=5.0, help="duration, s (default 5)")
    p.add_argument("--dt", type=positive_number, default=1e-3, help="step (and output grid), s (default 1e-3)")
    p.add_argument("--method", choices=("rk4", "euler", "rk45", "dop853", "radau", "bdf"), default="rk4")
    p.add_argument("--controller", choices=("none", "pd", "pd-gravity"), default="none",
                   help="none (zero torque, default), pd or pd-gravity to the set-point --to")
    p.add_argument("--to", type=vector, default=None, help="the controller's set-point (default: --q0)")
    p.add_argument("--kp", type=vector, default=[100.0], help="proportional gains (default 100)")
    p.add_argument("--kd", type=vector, default=[20.0], help="derivative gains (default 20)")
    p.add_argument("--no-saturate", action="store_true", help="do not clip the torques to the model's limits")
    add_output_options(p)
    p.set_defaults(func=run)


def run(args: argparse.Namespace) -> int:
    import robodyn as rd
    from robodyn.errors import ArgumentError

    model = load_model(args)
    dyn = rd.dynamics(model)
    n = dyn.n
    elastic = isinstance(model, rd.ElasticJointRobot)
    given = [0.0] if args.q0 is None else args.q0
    if elastic and len(given) != n:  # link positions: the motors at the static equilibrium θ = q + K⁻¹ g(q)
        ql = per_joint(given, model.n_links, "--q0")
        g = dyn.gravity(np.concatenate([ql, ql]))[: model.n_links]
        q0 = np.concatenate([ql, ql + g / model.stiffness])
    else:
        q0 = per_joint(given, n, "--q0")
    qd0 = np.zeros(n) if args.qd0 is None else per_joint(args.qd0, n, "--qd0")
    controller = None
    if args.controller != "none":
        if elastic:
            raise ArgumentError("simulate: the built-in controllers need one input per coordinate; an elastic-joint "
                                "model has N inputs for 2N coordinates (use the Python API with a controller function)")
        target = q0 if args.to is None else per_joint(args.to, n, "--to")
        kp, kd = per_joint(args.kp, n, "--kp"), per_joint(args.kd, n, "--kd")
        cls = rd.controllers.PD if args.controller == "pd" else rd.controllers.PDGravity
        controller = cls(kp, kd, q_ref=target)
    steps = args.t_final / args.dt
    if not np.isfinite(steps):
        raise ArgumentError(f"simulate: --t-final / --dt = {args.t_final:g} s / {args.dt:g} s is too many steps "
                            "(t_final / dt overflows)")
    if abs(steps - round(steps)) > 1e-9 * steps:
        raise ArgumentError(f"simulate: --t-final ({args.t_final:g} s) must be a whole multiple of --dt ({args.dt:g} s)")
    r = rd.simulate(dyn, q0, qd0, args.t_final, controller=controller, dt=args.dt, method=args.method,
                    saturate=not args.no_saturate)
    E = r.energy
    data: dict[str, Any] = {
        "model": getattr(model, "name", args.model), "method": args.method, "dt": args.dt, "t_final": args.t_final,
        "controller": args.controller, "q0": q0, "qd0": qd0, "q_final": r.q[-1], "qd_final": r.qd[-1],
        "energy_initial": float(E[0]), "energy_final": float(E[-1]),
        # relative to the energy's own scale: |E(0)|, or the kinetic energy when E(0) is 0
        "energy_drift_relative": float(np.max(np.abs(E - E[0])) / _energy_scale(E, r.kinetic_energy)),
        "peak_torque": np.abs(r.tau).max(axis=0), "wall_time": r.stats.wall_time, "compiled": r.stats.compiled,
    }
    folder = output_folder(args)
    if folder is not None:
        data["files"] = _write(folder, r, list(getattr(model, "coordinates", [f"q{i + 1}" for i in range(n)])))
    if args.json:
        print_json(data)
        return 0
    print(f"{data['model']}: {args.t_final:g} s, {args.method}, dt = {args.dt:g} s, controller {args.controller}")
    print(f"  q(0) = {_vec(q0)}  ->  q(T) = {_vec(r.q[-1])}")
    print(f"  q̇(T) = {_vec(r.qd[-1])}")
    print(f"  energy {E[0]:.6g} J -> {E[-1]:.6g} J (largest relative change {data['energy_drift_relative']:.2e})")
    if args.controller != "none":
        print(f"  peak |τ| {_vec(data['peak_torque'])}")
    print(f"  {r.stats.n_steps} steps in {r.stats.wall_time * 1e3:.1f} ms ({'compiled loop' if r.stats.compiled else 'Python loop'})")
    for f in data.get("files", []):
        print(f"wrote {f}")
    return 0


def _energy_scale(E: np.ndarray, T: np.ndarray) -> float:
    """The scale the energy drift is measured against: max(|E(0)|, max T), or 1 J when both are 0."""
    scale = max(abs(float(E[0])), float(np.max(np.abs(T))))
    return scale if scale > 0.0 else 1.0



def _write(folder: Any, r: Any, names: list[str]) -> list[str]:
    from robodyn.plots import motion_figure, png

    fig = motion_figure(r.t, r.q, names, qd=r.qd, title="Simulated motion")
    path = folder / "simulation.png"
    path.write_bytes(png(fig))
    npz = folder / "simulation.npz"
    np.savez(npz, t=r.t, q=r.q, qd=r.qd, qdd=r.qdd, tau=r.tau, z=r.z, kinetic_energy=r.kinetic_energy,
             potential_energy=r.potential_energy)
    csv = folder / "simulation.csv"
    header = ",".join(["t"] + [f"q_{nm}" for nm in names] + [f"qd_{nm}" for nm in names])
    np.savetxt(csv, np.column_stack([r.t, r.q, r.qd]), delimiter=",", header=header, comments="")
    return [str(path), str(npz), str(csv)]
