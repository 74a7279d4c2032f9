"""Helpers shared by the sub-commands."""

from __future__ import annotations

import argparse
from typing import Any


def add_model_argument(parser: argparse.ArgumentParser) -> None:
    """MODEL positional plus --base/--tip for URDF chains."""
    from robodyn.models import available

    parser.add_argument(
        "model", metavar="MODEL",
        help=f"a built-in model ({', '.join(available())}), or a .yaml/.urdf file",
    )
    parser.add_argument("--base", default=None, help="URDF: base link of the chain")
    parser.add_argument("--tip", default=None, help="URDF: tip link of the chain")


def load_model(args: argparse.Namespace) -> Any:
    """The robot named by MODEL (and --base/--tip)."""
    from robodyn.description.load import load

    from robodyn.errors import DescriptionError

    kwargs = {}
    if (args.base is not None or args.tip is not None) and not _looks_like_urdf(args.model):
        raise DescriptionError(f"--base/--tip apply to URDF files only, not to {args.model!r}")
    if getattr(args, "base", None) is not None:
        kwargs["base"] = args.base
    if getattr(args, "tip", None) is not None:
        kwargs["tip"] = args.tip
    return load(args.model, **kwargs)


def _looks_like_urdf(model: str) -> bool:
    from pathlib import Path

    path = Path(model)
    if path.suffix.lower() == ".urdf":
        return True
    try:
        with open(path, "rb") as fh:
            return fh.read(256).lstrip().startswith(b"<")
    except OSError:
        return False
