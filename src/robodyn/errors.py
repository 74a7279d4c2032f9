"""The one error hierarchy of robodyn.

Every error that robodyn raises on purpose derives from :class:`RobodynError`, so a
caller (and the command line) can catch them all in one place.
"""

from __future__ import annotations

import sys
from typing import Any

__all__ = [
    "RobodynError",
    "DescriptionError",
    "ArgumentError",
    "ShapeError",
    "KernelBuildError",
    "SolverError",
    "SimulationError",
    "NumericalError",
    "DescriptionWarning",
    "KernelCacheWarning",
    "AccuracyWarning",
    "short_repr",
    "user_stacklevel",
    "from_interrupt",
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


class SimulationError(RobodynError):
    """A simulation could not go on: its state turned non-finite, or its solver failed.

    The message names the time and the run (of a batch); the samples computed so far are kept
    on the error (its ``result`` attribute, ``None`` when there are none).
    """

    def __init__(self, message: str, *, result: Any = None, time: float | None = None,
                 run: int | None = None) -> None:
        super().__init__(message)
        #: the partial result (samples up to the failure), or ``None``
        self.result = result
        #: the simulated time at which the run failed, s
        self.time = time
        #: the index of the failed run in the batch (``None`` for an unbatched run)
        self.run = run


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


class AccuracyWarning(RuntimeWarning):
    """A computed result failed its own accuracy check: e.g. the torques of an optimal motion,
    simulated open loop, do not reproduce its motion to the stated tolerance. The result is
    returned with the measured error; the message says how to obtain an accurate one."""


def user_stacklevel() -> int:
    """``stacklevel`` for :func:`warnings.warn` that points at the first frame outside robodyn
    (the user's line), however deep inside robodyn the warning is raised."""
    frame, level = sys._getframe(1), 1
    while frame is not None and frame.f_globals.get("__name__", "").startswith("robodyn"):
        frame, level = frame.f_back, level + 1
    return level


#: length of the values echoed in error messages, characters
SHORT = 80


# ---------------------------------------------------------------------------- messages
class _Full(Exception):
    """The text budget of :func:`short_repr` is spent."""


def short_repr(value: Any, limit: int = SHORT) -> str:
    """``repr(value)`` cut to at most ``limit`` characters, without building the whole repr.

    Parameters
    ----------
    value : object
        Any value read from a file: nested lists and mappings (possibly sharing sub-objects, as
        YAML aliases make them, or recursive), strings, numbers of any size.
    limit : int, optional
        Largest length of the result, characters.

    Returns
    -------
    str
        ``repr(value)`` when it has at most ``limit`` characters, else its first ``limit - 1``
        characters followed by ``…``. The work is bounded by ``limit``, not by the size of
        ``value`` (a YAML "billion laughs" value is never expanded), and integers too long to
        convert to decimal are shown by their size.

    Examples
    --------
    >>> short_repr([1, 'a', {'b': None}])
    "[1, 'a', {'b': None}]"
    >>> short_repr(list(range(100)), limit=20)
    '[0, 1, 2, 3, 4, 5, …'
    """
    parts: list[str] = []
    budget = [limit + 1]

    def emit(s: str) -> None:
        parts.append(s)
        budget[0] -= len(s)
        if budget[0] <= 0:
            raise _Full

    def walk(x: Any, path: set[int]) -> None:
        if isinstance(x, (list, tuple, set, frozenset, dict)):
            if id(x) in path:  # a recursive structure, shown as repr shows it
                emit({list: "[...]", dict: "{...}"}.get(type(x), "(...)"))
                return
            path = path | {id(x)}
            if isinstance(x, dict):
                emit("{")
                for i, (k, v) in enumerate(x.items()):
                    if i:
                        emit(", ")
                    walk(k, path)
                    emit(": ")
                    walk(v, path)
                emit("}")
                return
            if isinstance(x, (set, frozenset)) and not x:
                emit(f"{type(x).__name__}()")
                return
            wrap = "frozenset(" if isinstance(x, frozenset) else ""
            opening, closing = {list: "[]", tuple: "()"}.get(type(x), "{}")
            emit(wrap + opening)
            for i, item in enumerate(x):
                if i:
                    emit(", ")
                walk(item, path)
            if isinstance(x, tuple) and len(x) == 1:
                emit(",")
            emit(closing + (")" if wrap else ""))
        elif isinstance(x, str):
            emit(repr(x[: limit + 1]))
        elif isinstance(x, (bytes, bytearray)):
            emit(repr(x[: limit + 1]))
        elif isinstance(x, int) and not isinstance(x, bool) and x.bit_length() > 256:
            emit(f"<{'negative ' if x < 0 else ''}integer of {x.bit_length()} bits>")
        else:
            try:
                emit(repr(x))
            except Exception:  # noqa: BLE001 - a value whose repr fails is still shown
                emit(f"<{type(x).__name__}>")

    try:
        walk(value, set())
    except _Full:
        pass
    s = "".join(parts)
    return s if len(s) <= limit else s[: limit - 1] + "…"


# ---------------------------------------------------------------------------- strings and paths


def from_interrupt(exc: BaseException) -> bool:
    """Whether ``exc`` was raised while a KeyboardInterrupt was pending (its cause or context):
    Ctrl-C inside a C extension (CasADi) can come back as another exception, e.g. SystemError."""
    seen = set()
    e: BaseException | None = exc
    while e is not None and id(e) not in seen:
        if isinstance(e, KeyboardInterrupt):
            return True
        seen.add(id(e))
        e = e.__cause__ or e.__context__
    return False
