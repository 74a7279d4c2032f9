"""``robodyn show MODEL``: one robot's summary (``--json``: its data)."""

from __future__ import annotations

import argparse
from typing import Any

from robodyn.cli._common import add_model_argument, load_model, print_json


def register(sub: argparse._SubParsersAction) -> None:
    p = sub.add_parser("show", help="print a robot's summary (joints, types, limits, masses)")
    add_model_argument(p)
    p.add_argument("--json", action="store_true", help="print the model's data as JSON")
    p.set_defaults(func=run)


def _data(model: Any) -> dict[str, Any]:
    """The data a summary shows, as plain values (robots, elastic robots; others: name and size)."""
    import numpy as np

    from robodyn.model.elastic import ElasticJointRobot
    from robodyn.model.robot import Robot

    if isinstance(model, ElasticJointRobot):
        out = _data(model.robot)
        out.update(kind="elastic", name=model.name, n=model.n, coordinates=list(model.coordinates),
                   stiffness=model.stiffness, motor_inertia=model.motor_inertia, damping=model.damping)
        return out
    if not isinstance(model, Robot):
        return {"kind": type(model).__name__, "name": getattr(model, "name", ""), "n": model.n,
                "coordinates": list(model.coordinates)}
    joints = []
    for j, b, link in zip(model.joints, model.bodies, model.link_names):
        joints.append({"name": j.name, "type": j.type, "q_min": j.q_min, "q_max": j.q_max, "qd_max": j.qd_max,
                       "tau_max": j.tau_max, "link": link, "mass": b.mass, "com": b.com, "inertia": b.inertia})
    out: dict[str, Any] = {"kind": "robot", "name": model.name, "n": model.n, "source": model.source,
                           "gravity": np.asarray(model.gravity), "joints": joints,
                           "locked": [{"name": lj.name, "value": lj.value, "mass": lj.mass} for lj in model.locked]}
    if model.motors is not None:
        m = model.motors
        out["motors"] = {"model": getattr(m, "model", "simplified"), "inertia": m.inertia, "ratio": m.ratio,
                         "coupling": m.coupling}
    if model.friction is not None:
        f = model.friction
        out["friction"] = {"model": getattr(f, "model", "static"), "viscous": f.viscous, "coulomb": f.coulomb,
                           "static": f.static, "stribeck_velocity": f.stribeck_velocity, "sigma0": f.sigma0,
                           "sigma1": f.sigma1}
    return out


def run(args: argparse.Namespace) -> int:
    robot = load_model(args)
    if args.json:
        print_json(_data(robot))
        return 0
    print(robot.summary())
    return 0

