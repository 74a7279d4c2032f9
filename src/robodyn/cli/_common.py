"""Helpers shared by the sub-commands."""

from __future__ import annotations

import argparse
import os
import re
from typing import Any


def add_model_argument(parser: argparse.ArgumentParser) -> None:
    """MODEL positional plus --base/--tip for URDF chains."""
    from robodyn.models import available

    parser.add_argument(
        "model", metavar="MODEL",
        help=f"a built-in model ({', '.join(available())}), an arm of example-robot-data (e.g. panda, ur5; "
             "`robodyn models` lists them), or a .yaml/.urdf file",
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
        return name, _number(value)
    except argparse.ArgumentTypeError as exc:
        raise argparse.ArgumentTypeError(f"{exc} (in {text!r})") from None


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


# ---------------------------------------------------------------------------- numbers and outputs
_DECIMAL = re.compile(r"(?:[0-9]+\.?[0-9]*|\.[0-9]+)(?:[eE][+-]?[0-9]+)?\Z")


def _number(text: str) -> float:
    """A number written as a user would: ``0.5``, ``-pi/2``, ``3*pi/4``, ``1e-3`` — parsed from
    its syntax tree (numbers, ``pi``, + − × / and parentheses only; nothing is evaluated as code)."""
    import ast
    import math
    import operator

    ops = {ast.Add: operator.add, ast.Sub: operator.sub, ast.Mult: operator.mul, ast.Div: operator.truediv}

    def ev(node: ast.AST) -> float:
        if isinstance(node, ast.Constant) and isinstance(node.value, (int, float)) and not isinstance(node.value, bool):
            # decimal digits only: Python would also read 1_0 (10), 0x10 (16), 0o7, 0b1
            if not _DECIMAL.match(ast.get_source_segment(text, node) or ""):
                raise ValueError
            return float(node.value)
        if isinstance(node, ast.Name) and node.id == "pi":
            return math.pi
        if isinstance(node, ast.UnaryOp) and isinstance(node.op, (ast.USub, ast.UAdd)):
            v = ev(node.operand)
            return -v if isinstance(node.op, ast.USub) else v
        if isinstance(node, ast.BinOp) and type(node.op) in ops:
            return ops[type(node.op)](ev(node.left), ev(node.right))
        raise ValueError

    text = text.strip()
    if not text or len(text) > 100:
        raise argparse.ArgumentTypeError(f"{text[:100]!r} is not a number")
    try:
        value = ev(ast.parse(text, mode="eval").body)
    except (ValueError, SyntaxError, ZeroDivisionError, RecursionError):
        raise argparse.ArgumentTypeError(f"{text!r} is not a number (numbers, pi, + - * / allowed)") from None
    import math as _m

    if not _m.isfinite(value):
        raise argparse.ArgumentTypeError(f"{text!r} is not a finite number")
    return value


def number(text: str) -> float:
    """argparse type: one number (``pi`` allowed, e.g. ``-pi/2``)."""
    return _number(text)


def positive_number(text: str) -> float:
    """argparse type: a number > 0."""
    v = _number(text)
    if not v > 0.0:
        raise argparse.ArgumentTypeError(f"must be > 0, got {text!r}")
    return v


def integer_at_least(low: int) -> Any:
    """An argparse type: a whole number ``>= low`` (``--samples``, ``--workers``, ``--grid``, ...)."""

    def parse(text: str) -> int:
        try:
            v = int(text)
        except ValueError:
            raise argparse.ArgumentTypeError(f"expected an integer, got {text!r}") from None
        if v < low:
            raise argparse.ArgumentTypeError(f"must be at least {low}, got {v}")
        return v

    parse.__name__ = f"integer >= {low}"  # argparse names the type in its messages
    return parse


def vector(text: str) -> list[float]:
    """argparse type: comma-separated numbers, e.g. ``-pi/2,0`` (one per joint, or one for all)."""
    parts = text.split(",")
    if not parts or len(parts) > 1000:
        raise argparse.ArgumentTypeError(f"expected comma-separated numbers, got {text[:80]!r}")
    return [_number(p) for p in parts]


def per_joint(values: list[float] | None, n: int, flag: str) -> Any:
    """``values`` as an ``(n,)`` array (one value broadcasts), ``None`` stays ``None``."""
    import numpy as np

    from robodyn.errors import ArgumentError

    if values is None:
        return None
    if len(values) == 1:
        return np.full(n, values[0])
    if len(values) != n:
        raise ArgumentError(f"{flag}: expected {n} values (one per joint) or one for all, got {len(values)}")
    return np.asarray(values, float)


def add_output_options(parser: argparse.ArgumentParser, *, figures: bool = True) -> None:
    """``--json`` (the numbers on stdout as JSON) and ``--out DIR`` (data files and figures)."""
    parser.add_argument("--json", action="store_true", help="print the results as JSON")
    if figures:
        parser.add_argument("--out", default=None, metavar="DIR",
                            help="write the data (NPZ, CSV) and the figures (PNG) into DIR")


def print_json(data: Any) -> None:
    """``data`` (dicts, lists, numbers, NumPy arrays) as JSON on stdout; non-finite numbers as strings."""
    import json
    import math

    import numpy as np

    def clean(x: Any) -> Any:
        if isinstance(x, dict):
            return {str(k): clean(v) for k, v in x.items()}
        if isinstance(x, (list, tuple)):
            return [clean(v) for v in x]
        if isinstance(x, np.ndarray):
            return clean(x.tolist())
        if isinstance(x, (np.floating, float)):
            x = float(x)
            return x if math.isfinite(x) else ("inf" if x > 0 else "-inf" if x < 0 else "nan")
        if isinstance(x, (np.integer,)):
            return int(x)
        if isinstance(x, np.bool_):
            return bool(x)
        return x

    print(json.dumps(clean(data), indent=2, ensure_ascii=False))


def output_folder(args: argparse.Namespace) -> Any:
    """The ``--out`` folder, created (a clear error when it cannot be), or ``None``."""
    if getattr(args, "out", None) is None:
        return None
    from robodyn.errors import ArgumentError
    from robodyn.report.document import check_folder

    if not str(args.out).strip():  # '' would silently be the current folder
        raise ArgumentError("--out: empty folder name (give a folder, e.g. --out results)")

    return check_folder(args.out, what=f"{getattr(args, 'command', None) or 'robodyn'} --out")


def fmt_vector(a: Any) -> str:
    """``(1.5, -0.25, ...)``: a vector for a terminal line, 4 significant digits."""
    import numpy as np

    return "(" + ", ".join(f"{x:.4g}" for x in np.asarray(a, float)) + ")"


def motion_endpoints(args: argparse.Namespace, n: int, command: str, lecture_limits: Any) -> tuple[Any, Any, Any, bool]:
    """``(q0, qf, tau_max, lecture)`` of ``--from/--to/--tau-max`` (n values each, ``--from``
    default 0); without ``--from/--to`` on ``planar_2r``, the lecture's motion (hanging down to
    link 1 horizontal, link 2 up) with ``lecture_limits`` unless ``--tau-max`` is given."""
    import numpy as np

    from robodyn.errors import ArgumentError
    from robodyn.uses.lecture import LECTURE_GOAL, LECTURE_START

    tau_max = per_joint(args.tau_max, n, "--tau-max")
    if args.model == "planar_2r" and args.q0 is None and args.qf is None:
        limits = np.asarray(lecture_limits, float) if tau_max is None else tau_max
        return np.array(LECTURE_START), np.array(LECTURE_GOAL), limits, True
    if args.qf is None:
        raise ArgumentError(f"{command}: give the goal --to (comma-separated, one value per joint)")
    q0 = per_joint(args.q0, n, "--from") if args.q0 is not None else np.zeros(n)
    return q0, per_joint(args.qf, n, "--to"), tau_max, False
