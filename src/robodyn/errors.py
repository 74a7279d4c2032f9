"""The one error hierarchy of robodyn.

Every error that robodyn raises on purpose derives from :class:`RobodynError`, so a
caller (and the command line) can catch them all in one place.
"""

from __future__ import annotations

import reprlib
import sys

__all__ = [
    "RobodynError",
    "DescriptionError",
    "ArgumentError",
    "ShapeError",
    "KernelBuildError",
    "SolverError",
    "NumericalError",
    "DescriptionWarning",
    "KernelCacheWarning",
    "short_repr",
    "user_stacklevel",
]


class RobodynError(Exception):
    """Base class of every error raised by robodyn."""


class DescriptionError(RobodynError):
    """Invalid robot data: a file, link, joint or field that cannot describe a robot.

    The message names where the problem is (file, link or joint, field) and what is wrong.
    """


class ArgumentError(RobodynError, ValueError):
    """An option has a value robodyn cannot use (e.g. ``backend=``, ``threads=``, a kernel name,
    or an object that is not a model); the message names the parameter, the value and what is
    allowed."""


class ShapeError(RobodynError, ValueError):
    """An array argument has the wrong shape; the message states the expected shape."""


class KernelBuildError(RobodynError):
    """Generating, compiling or loading a compiled kernel failed."""


class SolverError(RobodynError):
    """A numerical solver could not produce a result."""


class NumericalError(RobodynError, ArithmeticError):
    """A kernel produced NaN or infinite numbers from finite inputs.

    Raised, for example, by forward dynamics when the mass matrix is singular (a joint that
    moves no mass); the message names the kernel, the sample and the likely cause.
    """


class DescriptionWarning(UserWarning):
    """Robot data accepted with a caveat (e.g. published inertias that describe no real rigid
    body, loaded with ``strict=False``, or bad data on a link that does not enter the model)."""


class KernelCacheWarning(RuntimeWarning):
    """The kernel cache could not be used as it is: a damaged cached library was rebuilt, or
    an unusable cache folder was replaced by a private temporary one (or by CasADi's
    evaluator); results are unaffected, only build time is."""


def user_stacklevel() -> int:
    """``stacklevel`` for :func:`warnings.warn` that points at the first frame outside robodyn
    (the user's line), however deep inside robodyn the warning is raised."""
    frame, level = sys._getframe(1), 1
    while frame is not None and frame.f_globals.get("__name__", "").startswith("robodyn"):
        frame, level = frame.f_back, level + 1
    return level


def short_repr(value: object, limit: int = 80) -> str:
    """A ``repr`` of ``value`` at most ``limit`` characters long, for error messages.

    Built with :mod:`reprlib` (bounded depth and items), so a huge or deeply nested value
    echoed from user input costs little time and never makes a message huge.
    """
    r = reprlib.Repr()
    r.maxlevel, r.maxlist, r.maxtuple, r.maxdict, r.maxset = 3, 8, 8, 6, 6
    r.maxstring, r.maxother, r.maxlong = limit, limit, 40
    try:
        text = r.repr(value)
    except Exception:  # noqa: BLE001 - a hostile __repr__
        text = f"<{type(value).__name__}>"
    return text if len(text) <= limit else text[: limit - 1] + "…"
