"""Helpers shared by the sub-commands."""

from __future__ import annotations

import argparse
from typing import Any


def add_model_argument(parser: argparse.ArgumentParser) -> None:
    """MODEL positional plus --base/--tip for URDF chains."""
    parser.add_argument("model", metavar="MODEL", help="built-in name, or a .yaml/.urdf file")
    parser.add_argument("--base", default=None, help="URDF: base link of the chain")
    parser.add_argument("--tip", default=None, help="URDF: tip link of the chain")


def load_model(args: argparse.Namespace) -> Any:
    """The robot named by MODEL (and --base/--tip)."""
    from robodyn.description.load import load

    kwargs = {}
    if getattr(args, "base", None) is not None:
        kwargs["base"] = args.base
    if getattr(args, "tip", None) is not None:
        kwargs["tip"] = args.tip
    return load(args.model, **kwargs)
