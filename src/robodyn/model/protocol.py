"""The one protocol every robodyn model implements, and the hook to its numeric dynamics.

A model — a serial :class:`robodyn.Robot`, a :class:`robodyn.LagrangianSystem` in chosen
coordinates, and the coming elastic-joint robot — is immutable and says:

* ``name``; ``n``, the number of generalized coordinates, and ``coordinates``, their names;
* ``inputs``, the names of the generalized forces that do work on them (``n_u = len(inputs)``);
* ``state_layout``, the signals of its state ``x`` in order with their sizes (``(("q", n),
  ("qd", n))`` for a rigid robot; extension states such as the LuGre ``z`` come after);
* ``fingerprint()``, a hash of everything that enters its dynamics (the kernel cache key).

Functions of higher layers take any :class:`Model` (``isinstance`` works: the protocol is
runtime-checkable), so no ``hasattr`` test stands in for a model type.

:func:`dynamics_of` lets ``robot.dynamics()`` reach the kernels without the model layer
importing them: :mod:`robodyn.kernels.dynamics` registers its factory when it is imported
(``import robodyn`` does).
"""

from __future__ import annotations

from typing import Any, Callable, Protocol, runtime_checkable

from robodyn.errors import RobodynError

__all__ = ["Model", "ClosedFormSource", "register_dynamics", "dynamics_of"]


@runtime_checkable
class Model(Protocol):
    """What every robodyn model provides (see the module docstring)."""

    name: str

    @property
    def n(self) -> int: ...

    @property
    def coordinates(self) -> tuple[str, ...]: ...

    @property
    def inputs(self) -> tuple[str, ...]: ...

    @property
    def state_layout(self) -> tuple[tuple[str, int], ...]: ...

    def fingerprint(self) -> str: ...


@runtime_checkable
class ClosedFormSource(Protocol):
    """A model given by its closed form (a :class:`robodyn.LagrangianSystem` or a
    :class:`robodyn.SymbolicModel`): ``numeric_kernels()`` returns the SX terms (M, c, g, S,
    T, U and the fingerprint) that the kernel registry builds every kernel from."""

    name: str

    def numeric_kernels(self) -> Any: ...


_factory: list[Callable[..., Any]] = []


def register_dynamics(factory: Callable[..., Any]) -> None:
    """Install the function that builds a model's numeric dynamics (called by the kernels layer)."""
    _factory[:] = [factory]


def dynamics_of(model: Any, **options: Any) -> Any:
    """``robodyn.dynamics(model, **options)`` through the registered factory."""
    if not _factory:
        raise RobodynError("the numeric kernels are not loaded: import robodyn first")
    return _factory[0](model, **options)
