"""The one error hierarchy of robodyn.

Every error that robodyn raises on purpose derives from :class:`RobodynError`, so a
caller (and the command line) can catch them all in one place.
"""

from __future__ import annotations

__all__ = [
    "RobodynError",
    "DescriptionError",
    "ShapeError",
    "KernelBuildError",
    "SolverError",
]


class RobodynError(Exception):
    """Base class of every error raised by robodyn."""


class DescriptionError(RobodynError):
    """Invalid robot data: a file, link, joint or field that cannot describe a robot.

    The message names where the problem is (file, link or joint, field) and what is wrong.
    """


class ShapeError(RobodynError, ValueError):
    """An array argument has the wrong shape; the message states the expected shape."""


class KernelBuildError(RobodynError):
    """Generating, compiling or loading a compiled kernel failed."""


class SolverError(RobodynError):
    """A numerical solver could not produce a result."""
