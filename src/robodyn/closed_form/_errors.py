"""Error classes of :mod:`robodyn.closed_form` (all :class:`robodyn.RobodynError` subclasses).

They also derive from the matching built-in exception, so ``except ValueError`` /
``except TypeError`` written against earlier versions keeps working.
"""

from __future__ import annotations

from robodyn.errors import ArgumentError, DescriptionError

__all__ = ["ClosedFormArgumentError", "ModelTypeError"]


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
