"""Helpers shared by the sub-commands."""

from __future__ import annotations

import argparse
import os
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
    parser.add_argument(
        "--lock", action="append", type=_lock_item, default=[], metavar="JOINT=VALUE",
        help="URDF: hold this joint at VALUE (rad or m); joints off the chain are locked anyway, "
             "at 0 clipped into their limits (repeat for several joints)",
    )
    parser.add_argument("--friction", action="store_true",
                        help="URDF: apply the joints' <dynamics damping friction> as viscous and Coulomb friction")
    parser.add_argument("--lenient", action="store_true",
                        help="YAML/URDF: accept published inertias that describe no real rigid body, with a "
                             "warning per link (strict=False)")


def _lock_item(text: str) -> tuple[str, float]:
    name, sep, value = text.partition("=")
    if not sep or not name:
        raise argparse.ArgumentTypeError(f"expected JOINT=VALUE, got {text!r}")
    try:
        return name, float(value)
    except ValueError:
        raise argparse.ArgumentTypeError(f"{value!r} is not a number (in {text!r})") from None


def load_model(args: argparse.Namespace) -> Any:
    """The robot named by MODEL (and --base/--tip/--lock/--friction/--lenient)."""
    from robodyn.errors import DescriptionError, short_repr
    from robodyn.models._load import load

    urdf_only = [flag for flag, given in (("--base", args.base is not None), ("--tip", args.tip is not None),
                                          ("--lock", bool(args.lock)), ("--friction", args.friction)) if given]
    is_urdf = _looks_like_urdf(args.model)
    # an existing path that is not a URDF gets the reader's own error (a YAML file, a FIFO ...)
    if urdf_only and not is_urdf and not os.path.lexists(args.model):
        verb = "applies" if len(urdf_only) == 1 else "apply"
        raise DescriptionError(f"{'/'.join(urdf_only)} {verb} to URDF files only, not to {short_repr(args.model)}")
    kwargs: dict[str, Any] = {}
    if args.base is not None:
        kwargs["base"] = args.base
    if args.tip is not None:
        kwargs["tip"] = args.tip
    if args.lock:
        lock = dict(args.lock)
        if len(lock) != len(args.lock):
            raise DescriptionError("--lock: a joint is named twice")
        kwargs["lock"] = lock
    if args.friction:
        kwargs["friction"] = True
    if args.lenient:
        if not (is_urdf or _looks_like_file(args.model)):
            raise DescriptionError(f"--lenient applies to YAML and URDF files only, not to {short_repr(args.model)}")
        kwargs["strict"] = False
    return load(args.model, **kwargs)


def _looks_like_file(model: str) -> bool:
    from pathlib import Path

    return Path(model).suffix.lower() in (".yaml", ".yml", ".urdf") or Path(model).is_file()


def _looks_like_urdf(model: str) -> bool:
    """Whether MODEL names a URDF: a ``.urdf`` path, or a file whose first bytes are XML (read
    without blocking: a FIFO or device is not opened for reading)."""
    from pathlib import Path

    from robodyn.description.load import read_file
    from robodyn.errors import DescriptionError

    if Path(model).suffix.lower() == ".urdf":
        return True
    try:
        head = read_file(model, "URDF or YAML", limit=256)
    except DescriptionError:
        return False
    return head.lstrip().lstrip(b"\xef\xbb\xbf").lstrip().startswith(b"<")
