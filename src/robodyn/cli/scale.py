"""``robodyn scale MODEL``: a rest-to-rest motion, its torques against the limits, the uniform
time scaling that fits them (exact), and the time-optimal scaling along the same path."""

from __future__ import annotations

import argparse
from typing import Any

import numpy as np

from robodyn.cli._common import (fmt_vector as _vec, motion_endpoints, add_model_argument, add_output_options, integer_at_least, load_model, output_folder,
                                 positive_number, print_json, vector)


def register(sub: argparse._SubParsersAction) -> None:
    p = sub.add_parser(
        "scale", help="torques of a rest-to-rest motion against the limits; uniform and time-optimal scaling",
        description="A cubic (or quintic) rest-to-rest motion from --from to --to in --T seconds: its torques "
                    "against the limits, the torques scaled by --k, the smallest k that fits the limits "
                    "(exact) and the time-optimal motion along the same path (TOPP). Without --from/--to on "
                    "planar_2r: the lecture's example (hanging down to link 1 horizontal, link 2 up, 0.5 s, "
                    "limits 50 N·m).")
    add_model_argument(p)
    p.add_argument("--from", dest="q0", type=vector, default=None, metavar="Q0",
                   help="start, comma-separated per joint (rad or m; pi allowed, e.g. -pi/2,0); default 0")
    p.add_argument("--to", dest="qf", type=vector, default=None, metavar="QF", help="goal, as --from")
    p.add_argument("--T", type=positive_number, default=None, help="duration of the motion, s (default 0.5 on the "
                   "lecture's example, else 1)")
    p.add_argument("--k", type=positive_number, default=2.0, help="a scaling factor to show (default 2)")
    p.add_argument("--tau-max", type=vector, default=None, metavar="TAU",
                   help="torque limits per joint (N·m or N; one value for all); default: the model's")
    p.add_argument("--profile", choices=("cubic", "quintic"), default="cubic", help="the motion (default cubic)")
    p.add_argument("--samples", type=integer_at_least(2), default=501, help="samples of the motion (default 501)")
    p.add_argument("--no-topp", action="store_true", help="skip the time-optimal scaling")
    add_output_options(p)
    p.set_defaults(func=run)


def run(args: argparse.Namespace) -> int:
    import robodyn as rd
    from robodyn.uses.lecture import LECTURE_LIMITS

    model = load_model(args)
    dyn = rd.dynamics(model)
    n = dyn.n
    q0, qf, tau_max, lecture = motion_endpoints(args, n, "scale", LECTURE_LIMITS)
    T = args.T if args.T is not None else (0.5 if lecture else 1.0)
    build = rd.trajectories.cubic if args.profile == "cubic" else rd.trajectories.quintic
    traj = build(q0, qf, T, samples=args.samples)
    profile = rd.inverse_dynamics_along(dyn, traj, tau_max=tau_max)
    limits = profile.tau_max
    scaled = rd.scaled_torque(profile, args.k)
    has_limits = bool(np.any(np.isfinite(limits)))
    minimal = rd.min_time_scaling(dyn, profile) if has_limits else None
    topp = None
    topp_error = None
    if has_limits and not args.no_topp:
        try:
            topp = rd.time_optimal_scaling(dyn, traj, tau_max=limits)
        except (rd.SolverError, rd.ArgumentError) as exc:
            topp_error = str(exc)
    names = profile.joint_names
    data: dict[str, Any] = {
        "model": getattr(model, "name", args.model), "joints": list(names), "profile": args.profile,
        "q0": q0, "qf": qf, "T": T, "tau_max": limits, "peak": profile.peak(), "peak_gravity": np.abs(profile.gravity).max(0),
        "within_limits": profile.within_limits(), "violations": [str(v) for v in profile.violations()],
        "k": args.k, "scaled_peak": scaled.peak(), "scaled_within_limits": scaled.within_limits(),
    }
    if minimal is not None:
        data.update(k_min=minimal.k, feasible=minimal.feasible, T_min_uniform=minimal.duration,
                    binding=minimal.reason, law=minimal.law)
    if topp is not None:
        data["T_time_optimal"] = topp.duration
    if topp_error is not None:
        data["time_optimal_error"] = topp_error
    folder = output_folder(args)
    if folder is not None:
        data["files"] = _write(folder, profile, scaled, minimal, topp)
    if args.json:
        print_json(data)
        return 0
    print(f"{data['model']}: {args.profile} rest-to-rest motion in T = {T:g} s")
    print(f"  from {_vec(q0)} to {_vec(qf)}")
    print(f"  torque limits {_vec(limits)}")
    print(f"  peak |τ| {_vec(profile.peak())} (gravity part {_vec(data['peak_gravity'])})")
    if profile.within_limits():
        print("  within the limits")
    for v in profile.violations():
        print(f"  {v}")
    print(f"scaled by k = {args.k:g} (T = {args.k * T:g} s): peak |τ| {_vec(scaled.peak())}, "
          f"{'within' if scaled.within_limits() else 'beyond'} the limits")
    if minimal is not None:
        if minimal.feasible:
            print(f"smallest k = {minimal.k:.6g} (T = {minimal.duration:.6g} s; law {minimal.law}): {minimal.reason}")
        else:
            print(f"no uniform scaling fits: {minimal.reason}")
    else:
        print("no torque limits: give --tau-max for the smallest k")
    if topp is not None:
        print(f"time-optimal motion along the same path (TOPP): T = {topp.duration:.6g} s")
    if topp_error is not None:
        print(f"time-optimal motion: {topp_error}")
    for f in data.get("files", []):
        print(f"wrote {f}")
    return 0



def _write(folder: Any, profile: Any, scaled: Any, minimal: Any, topp: Any) -> list[str]:
    from robodyn.plots import png, torque_figure

    profiles, labels = [profile, scaled], [f"T = {profile.trajectory.duration:g} s",
                                           f"scaled (T = {scaled.trajectory.duration:g} s)"]
    if minimal is not None and minimal.feasible:
        import robodyn as rd

        profiles.append(rd.scaled_torque(profile, minimal.k))
        labels.append(f"k_min = {minimal.k:.4g}")
    files = []
    path = folder / "scale_torques.png"
    path.write_bytes(png(torque_figure(profiles, labels, title="Torques against the limits")))
    files.append(str(path))
    path = folder / "scale.npz"
    extra = {}
    if topp is not None:
        extra = {"topp_t": topp.trajectory.t, "topp_q": topp.trajectory.q, "topp_qd": topp.trajectory.qd}
    np.savez(path, t=profile.t, q=profile.trajectory.q, tau=profile.tau, gravity=profile.gravity,
             tau_scaled=scaled.tau, t_scaled=scaled.t, **extra)
    files.append(str(path))
    return files
