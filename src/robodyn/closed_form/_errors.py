"""Error classes of :mod:`robodyn.closed_form` (all :class:`robodyn.RobodynError` subclasses).

They also derive from the matching built-in exception, so ``except ValueError`` /
``except TypeError`` written against earlier versions keeps working.
"""

from __future__ import annotations

from typing import Any

from robodyn.errors import ArgumentError, DescriptionError

__all__ = ["ClosedFormArgumentError", "ModelTypeError", "check_terms", "check_flag", "check_count"]


class ClosedFormArgumentError(ArgumentError):
    """An invalid argument of a closed-form function (goal, entry, component, params, terms,
    simplify, n_samples, an unknown parameter name); a :class:`robodyn.ArgumentError`, so also a
    ``ValueError``."""


class ModelTypeError(ArgumentError, DescriptionError, TypeError):
    """The object given as a model is not one the function can use (e.g. not a Robot,
    LagrangianSystem or SymbolicModel, or a LagrangianSystem where a serial robot is needed).

    A :class:`robodyn.ArgumentError` like the other wrong arguments; also a
    :class:`robodyn.DescriptionError` and a ``TypeError``, as in earlier versions.
    """


def check_terms(terms: Any, allowed: tuple[str, ...], who: str) -> tuple[str, ...]:
    """``terms`` (a name or a sequence of names) as a non-empty tuple of names from ``allowed``.

    Raises
    ------
    ClosedFormArgumentError
        An unknown name, or no name at all (the message lists the allowed ones).
    """
    if isinstance(terms, str):
        terms = (terms,)
    try:
        terms = tuple(terms)
    except TypeError:
        raise ClosedFormArgumentError(
            f"{who}: terms must be a sequence of names from {', '.join(allowed)}, got {terms!r}") from None
    bad = [t for t in terms if not isinstance(t, str) or t not in allowed]
    if bad or not terms:
        what = f"unknown term(s) {', '.join(map(repr, bad))}" if bad else "no terms"
        raise ClosedFormArgumentError(f"{who}: {what} (expected some of {', '.join(allowed)})")
    return terms


def check_flag(value: Any, name: str, who: str) -> bool:
    """``value`` if it is a bool, else :class:`ClosedFormArgumentError`."""
    if not isinstance(value, bool):
        raise ClosedFormArgumentError(f"{who}: {name} must be True or False, got {value!r}")
    return value


def check_count(value: Any, minimum: int, name: str, who: str) -> int:
    """``value`` as an int ``>= minimum`` (a sample count, a seed); bools and floats refused."""
    if isinstance(value, bool) or not hasattr(value, "__index__") or value < minimum:
        kind = {0: "a non-negative integer", 1: "a positive integer"}.get(minimum, f"an integer >= {minimum}")
        raise ClosedFormArgumentError(f"{who}: {name} must be {kind}, got {value!r}")
    return int(value)
