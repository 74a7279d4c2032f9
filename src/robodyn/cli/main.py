"""Entry point of the ``robodyn`` command.

Each sub-command lives in its own module of this package and exposes
``register(subparsers)``, which adds its parser and sets ``func`` to a callable
``func(args) -> int``. Errors from robodyn are reported as one line
``ErrorType: message`` on stderr with exit status 1.
"""

from __future__ import annotations

import argparse
import importlib
import logging
import sys
import warnings
from typing import Any, Sequence

from robodyn.errors import RobodynError, from_interrupt

# sub-command modules, in the order shown by --help
COMMANDS = ("tour", "models", "show", "derive", "analyze", "simulate", "linearize", "scale", "optimize", "report",
            "bench", "cache", "sweep")


def build_parser() -> argparse.ArgumentParser:
    parser = argparse.ArgumentParser(
        prog="robodyn",
        description="The dynamic model of robot manipulators: derive it, analyse it, use it.",
    )
    from robodyn import __version__

    parser.add_argument("-v", "--verbose", action="store_true", help="log progress (also after COMMAND)")
    parser.add_argument("--version", action="version", version=f"robodyn {__version__}")
    sub = parser.add_subparsers(dest="command", metavar="COMMAND")
    common = argparse.ArgumentParser(add_help=False)
    common.add_argument("-v", "--verbose", action="store_true", default=argparse.SUPPRESS,
                        help="log progress; show tracebacks of unexpected errors")
    sub = _WithCommon(sub, common)
    for name in COMMANDS:
        try:
            module = importlib.import_module(f"robodyn.cli.{name}")
        except ModuleNotFoundError as exc:
            if exc.name == f"robodyn.cli.{name}":
                continue  # command not available in this build
            raise
        module.register(sub)
    return parser


class _WithCommon:
    """Sub-parser factory that gives every sub-command the common options (``-v``)."""

    def __init__(self, sub: argparse._SubParsersAction, common: argparse.ArgumentParser) -> None:
        self._sub = sub
        self._common = common

    def add_parser(self, name: str, **kwargs: object) -> argparse.ArgumentParser:
        kwargs.setdefault("parents", [self._common])
        return self._sub.add_parser(name, **kwargs)


def main(argv: Sequence[str] | None = None) -> int:
    parser = build_parser()
    args = parser.parse_args(argv)
    logging.basicConfig(
        level=logging.INFO if args.verbose else logging.WARNING,
        format="%(levelname)s %(name)s: %(message)s",
    )
    if not getattr(args, "func", None):
        parser.print_help()
        return 2
    warnings.showwarning = _show_warning
    try:
        return int(args.func(args) or 0)
    except KeyboardInterrupt:
        return 130
    except BrokenPipeError:  # e.g. `robodyn tour | head`: stop quietly
        import os

        os.dup2(os.open(os.devnull, os.O_WRONLY), sys.stdout.fileno())
        return 141
    except Exception as exc:  # noqa: BLE001 - the one top-level handler: one line, exit 1
        if from_interrupt(exc):  # Ctrl-C inside a C extension comes back as e.g. SystemError
            return 130
        if args.verbose and not isinstance(exc, RobodynError):
            raise  # -v shows the traceback of unexpected errors
        message = _printable(" ".join(str(exc).split()) or repr(exc))
        print(f"{type(exc).__name__}: {message}", file=sys.stderr)
        return 1


def _show_warning(message: Warning | str, category: type[Warning], filename: str, lineno: int,
                  file: Any = None, line: str | None = None) -> None:
    """Warnings on the terminal as one line, ``WarningType: message`` (no source location)."""
    text = _printable(" ".join(str(message).split()))
    print(f"{category.__name__}: {text}", file=sys.stderr if file is None else file)


def _printable(text: str) -> str:
    """Messages echo paths and values from the user: non-printable characters are escaped so
    that nothing reaches the terminal as a control sequence."""
    return text if text.isprintable() else "".join(c if c.isprintable() else repr(c)[1:-1] for c in text)


if __name__ == "__main__":  # pragma: no cover
    sys.exit(main())
