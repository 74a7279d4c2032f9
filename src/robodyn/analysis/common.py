"""What every numeric analysis needs: the model's numeric dynamics, its joint box, checked options.

An analysis runs on what ``rd.dynamics(model)`` gives (batch-first ``mass_matrix``,
``coriolis_matrix``, ``gravity``, ...), so it works the same for a :class:`robodyn.Robot`, a
:class:`robodyn.LagrangianSystem`, a :class:`robodyn.SymbolicModel` or an already built
``Dynamics``; nothing here knows how the numbers are computed.
"""

from __future__ import annotations

import math
from dataclasses import dataclass
from typing import Any

import numpy as np

from robodyn.errors import ArgumentError, short_repr

__all__ = ["Evaluator", "evaluator", "joint_box", "check_count", "check_seed", "PRISMATIC_RANGE"]

#: default half range (m) of unbounded prismatic joints: samples reach ‖q_P‖ = R
PRISMATIC_RANGE = 10.0

#: the methods an analysis calls on a dynamics object
METHODS = ("mass_matrix", "coriolis_matrix", "gravity")


@dataclass(frozen=True)
class Evaluator:
    """The numeric dynamics of a model and what the sampling needs to know about the model.

    Attributes
    ----------
    dyn : object
        ``rd.dynamics(model)`` or the user's object: batch-first ``mass_matrix(q)``,
        ``coriolis_matrix(q, qd)``, ``gravity(q)``.
    n : int
        Number of coordinates.
    joint_types : tuple of str
        ``"R"``/``"P"`` per coordinate; a system's coordinate is ``"R"`` (an angle) when M and g
        are 2π-periodic in it, else ``"P"`` (sampled like an unbounded prismatic joint).
    limits : Limits or None
        The robot's joint limits (None for systems).
    name : str
    backend : str
        ``dyn.backend`` (``"compiled"`` or ``"casadi"``), or ``"given"`` for a user object
        without one.
    serial : bool
        Whether the model is a serial :class:`robodyn.Robot` (M does not depend on q1).
    """

    dyn: Any
    n: int
    joint_types: tuple[str, ...]
    limits: Any
    name: str
    backend: str
    serial: bool


def _is_dynamics(obj: Any) -> bool:
    return all(callable(getattr(obj, m, None)) for m in METHODS)


def evaluator(model: Any, *, dynamics: Any = None, backend: str | None = None, who: str) -> Evaluator:
    """The :class:`Evaluator` of ``model`` (see :func:`robodyn.analysis.bounds.bounds`).

    Parameters
    ----------
    model : Robot, LagrangianSystem, SymbolicModel or Dynamics
        A model (its kernels come from ``rd.dynamics(model, backend=backend)``) or the result of
        ``rd.dynamics`` itself.
    dynamics : object, optional
        Anything with batch-first ``mass_matrix``, ``coriolis_matrix``, ``gravity``, used instead
        of ``rd.dynamics(model)``.
    backend : {"auto", "compiled", "casadi"}, optional
        Passed to ``rd.dynamics``.
    who : str
        The calling function, for messages.

    Raises
    ------
    ArgumentError
        ``model`` is not a model, ``dynamics`` lacks a method, ``backend`` is given with a
        ready dynamics object (it would be ignored), or ``backend`` is not allowed.
    """
    from robodyn.model.protocol import ClosedFormSource
    from robodyn.model.robot import Robot

    if dynamics is None and not isinstance(model, Robot) and _is_dynamics(model):
        dynamics, model = model, getattr(model, "model", None)
    if dynamics is not None:
        if not _is_dynamics(dynamics):
            missing = [m for m in METHODS if not callable(getattr(dynamics, m, None))]
            raise ArgumentError(f"{who}: dynamics must have batch-first {', '.join(METHODS)}; "
                                f"{type(dynamics).__name__} has no {', '.join(missing)}")
        if backend is not None:
            raise ArgumentError(f"{who}: backend= applies when robodyn builds the kernels, not to a given "
                                f"dynamics object (its backend is {getattr(dynamics, 'backend', 'its own')!r})")
        dyn = dynamics
    elif isinstance(model, (Robot, ClosedFormSource)):
        from robodyn.kernels.dynamics import dynamics as make

        dyn = make(model, backend=backend)
    else:
        raise ArgumentError(f"{who}: model must be a Robot, LagrangianSystem, SymbolicModel or the result "
                            f"of rd.dynamics, got {type(model).__name__} {short_repr(model)}")
    n = int(getattr(dyn, "n", None) or getattr(model, "n", 0))
    # a symbolic model derived from a robot keeps the robot's joints and limits
    source = model if isinstance(model, Robot) else getattr(model, "source", None)
    robot = source if isinstance(source, Robot) and source.n == n else None
    types = tuple(robot.joint_types) if robot is not None else _coordinate_kinds(dyn, n)
    return Evaluator(dyn, n, types, robot.limits if robot is not None else None,
                     str(getattr(model, "name", None) or "model"), str(getattr(dyn, "backend", "given")),
                     isinstance(model, Robot))


def _coordinate_kinds(dyn: Any, n: int, *, points: int = 3, seed: int = 0) -> tuple[str, ...]:
    """``"R"`` for each coordinate in which M and g are 2π-periodic (an angle: [-π, π] covers
    it), ``"P"`` for the others (a length or another unbounded coordinate, sampled and bounded
    like an unbounded prismatic joint). Sampling every coordinate of a system as an angle had
    the bounds claim constants for M = diag(m, m r²) of polar coordinates."""
    rng = np.random.default_rng(seed)
    Q0 = rng.uniform(-math.pi, math.pi, (points, n))
    Q = np.concatenate([Q0] + [Q0 + 2 * math.pi * np.eye(n)[i] for i in range(n)])
    M = np.asarray(dyn.mass_matrix(Q), dtype=float).reshape(n + 1, points, n * n)
    G = np.asarray(dyn.gravity(Q), dtype=float).reshape(n + 1, points, n)
    kinds = []
    for i in range(n):
        same = True
        for V in (M, G):
            scale = float(np.max(np.abs(V[[0, i + 1]])))
            same &= bool(np.all(np.abs(V[i + 1] - V[0]) <= 1e-9 * scale))
        kinds.append("R" if same else "P")
    return tuple(kinds)


def joint_box(ev: Evaluator, q_range: Any, *, who: str) -> tuple[np.ndarray, np.ndarray]:
    """The sampled joint box ``(n, 2)`` and the mask of unbounded prismatic joints ``(n,)``.

    Revolute joints span their limits or ``[-π, π]``; prismatic joints their limits, or
    ``±PRISMATIC_RANGE`` when unbounded (cut at a finite limit on one side: ``q ≥ 0`` gives
    ``[0, R]``; a limit beyond ``R`` gives ``[lo, lo + 2R]`` or ``[hi − 2R, hi]``). ``q_range`` = ``(lo, hi)`` replaces the range of the
    unbounded prismatic joints, an ``(n, 2)`` array the whole box.

    Raises
    ------
    ArgumentError
        A malformed ``q_range`` (wrong shape, not finite, ``lo > hi``), or ``(lo, hi)`` for a
        model without unbounded prismatic joints (it would be ignored).
    """
    n = ev.n
    box = np.zeros((n, 2))
    unbounded_p = np.zeros(n, dtype=bool)
    for i in range(n):
        lo = float(ev.limits.q_min[i]) if ev.limits is not None else -math.inf
        hi = float(ev.limits.q_max[i]) if ev.limits is not None else math.inf
        if math.isfinite(lo) and math.isfinite(hi):
            box[i] = (lo, hi)
        elif ev.joint_types[i] == "R":
            box[i] = (-math.pi, math.pi)
        else:
            # unbounded: ±PRISMATIC_RANGE, but never past a finite limit on one side (the box
            # held configurations outside the joint range, and reported attaining ones there)
            unbounded_p[i] = True
            a = lo if math.isfinite(lo) else -PRISMATIC_RANGE
            b = hi if math.isfinite(hi) else PRISMATIC_RANGE
            if a >= b:
                a, b = (lo, lo + 2 * PRISMATIC_RANGE) if math.isfinite(lo) else (hi - 2 * PRISMATIC_RANGE, hi)
            box[i] = (a, b)
    if q_range is None:
        return box, unbounded_p
    expect = f"(lo, hi) or shape ({n}, 2)"
    try:
        qr = np.asarray(q_range, dtype=float)
    except (TypeError, ValueError):
        raise ArgumentError(f"{who}: q_range must be {expect}, got {short_repr(q_range)}") from None
    if qr.shape == (2,):
        if not unbounded_p.any():
            raise ArgumentError(f"{who}: q_range=(lo, hi) sets the range of unbounded prismatic joints, and {ev.name} "
                                f"has none; give an (n, 2) array (here ({n}, 2)) to set every joint's range")
        box[unbounded_p] = qr
    elif qr.shape == (n, 2):
        box = qr.copy()
    else:
        raise ArgumentError(f"{who}: q_range must be {expect}, got shape {qr.shape}")
    if not np.all(np.isfinite(box)) or np.any(box[:, 0] > box[:, 1]):
        raise ArgumentError(f"{who}: q_range must be finite with lo <= hi, got {qr.tolist()}")
    return box, unbounded_p


def check_count(value: Any, minimum: int, what: str, *, who: str) -> int:
    """``value`` as an int ``>= minimum`` (bools and floats refused)."""
    if isinstance(value, bool) or not isinstance(value, (int, np.integer)) or value < minimum:
        kind = {0: "a non-negative integer", 1: "a positive integer"}.get(minimum, f"an integer >= {minimum}")
        raise ArgumentError(f"{who}: {what} must be {kind}, got {value!r}")
    return int(value)


def check_seed(seed: Any, *, who: str) -> int:
    """A seed for ``numpy.random.default_rng``: a non-negative integer."""
    return check_count(seed, 0, "seed", who=who)
