"""``robodyn show MODEL``: one robot's summary."""

from __future__ import annotations

import argparse

from robodyn.cli._common import add_model_argument, load_model


def register(sub: argparse._SubParsersAction) -> None:
    p = sub.add_parser("show", help="print a robot's summary (joints, types, limits, masses)")
    add_model_argument(p)
    p.set_defaults(func=run)


def run(args: argparse.Namespace) -> int:
    robot = load_model(args)
    print(robot.summary())
    return 0
