"""Error classes of :mod:`robodyn.closed_form` (all :class:`robodyn.RobodynError` subclasses).

They also derive from the matching built-in exception, so ``except ValueError`` /
``except TypeError`` written against earlier versions keeps working.
"""

from __future__ import annotations

from robodyn.errors import DescriptionError, RobodynError

__all__ = ["ClosedFormArgumentError", "ModelTypeError"]


class ClosedFormArgumentError(RobodynError, ValueError):
    """An invalid argument of a closed-form function (goal, entry, component, params, n_samples)."""


class ModelTypeError(DescriptionError, TypeError):
    """The object given as a model is neither a Robot, a LagrangianSystem nor a SymbolicModel."""
