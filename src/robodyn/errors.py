"""The one error hierarchy of robodyn.

Every error that robodyn raises on purpose derives from :class:`RobodynError`, so a
caller (and the command line) can catch them all in one place.
"""

from __future__ import annotations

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
