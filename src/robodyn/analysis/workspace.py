"""Maps of the dynamic terms over the joint space: the eigenvalues of M(q) on a grid.

:func:`inertia_map` evaluates M(q) on a grid of one or more joints (the others held fixed) and
keeps its eigenvalues, so that the range of the inertia seen by the motors over the workspace,
``λ_min(M)`` … ``λ_max(M)``, and where it is attained, can be read off, tabulated or drawn.
Like the bounds, it runs on ``rd.dynamics(model)`` (or any object with a batch-first
``mass_matrix``).
"""

from __future__ import annotations

from dataclasses import dataclass
from typing import Any, NamedTuple

import numpy as np

from robodyn.analysis.common import check_count, evaluator, joint_box
from robodyn.errors import ArgumentError, short_repr

__all__ = ["InertiaMap", "EigenvalueRange", "inertia_map", "MAX_POINTS"]

#: largest number of grid points of one map
MAX_POINTS = 1_000_000


class EigenvalueRange(NamedTuple):
    """The smallest and largest eigenvalue of M over a map, and where they are attained.

    Attributes
    ----------
    lambda_min, lambda_max : float
        kg·m² (revolute) or kg (prismatic) — mixed for mixed joints.
    q_min, q_max : (n,) arrays
        Configurations of the grid where they are attained.
    """

    lambda_min: float
    lambda_max: float
    q_min: np.ndarray
    q_max: np.ndarray


@dataclass(frozen=True)
class InertiaMap:
    """Eigenvalues of M(q) on a grid of configurations.

    Attributes
    ----------
    name : str
        The model's name.
    joints : tuple of int
        The joints varied on the grid (0-based), one grid axis each.
    axes : tuple of (k_i,) arrays
        The grid values of each varied joint, rad or m.
    q : (k_1, ..., k_m, n) array
        The configurations; the joints not varied keep their ``q0`` values.
    eigenvalues : (k_1, ..., k_m, n) array
        Eigenvalues of M at each configuration, ascending.
    backend : str
        Evaluator of the numbers (as :attr:`robodyn.Bounds.backend`).
    """

    name: str
    joints: tuple[int, ...]
    axes: tuple[np.ndarray, ...]
    q: np.ndarray
    eigenvalues: np.ndarray
    backend: str

    @property
    def lambda_min(self) -> np.ndarray:
        """Smallest eigenvalue at each grid point, ``(k_1, ..., k_m)``."""
        return self.eigenvalues[..., 0]

    @property
    def lambda_max(self) -> np.ndarray:
        """Largest eigenvalue (= ‖M‖₂) at each grid point, ``(k_1, ..., k_m)``."""
        return self.eigenvalues[..., -1]

    @property
    def condition(self) -> np.ndarray:
        """Condition number λ_max / λ_min of M at each grid point, ``(k_1, ..., k_m)``."""
        return self.lambda_max / self.lambda_min

    @property
    def range(self) -> EigenvalueRange:
        """The eigenvalue range over the grid and the configurations attaining it."""
        flat_q = self.q.reshape(-1, self.q.shape[-1])
        i, j = int(np.argmin(self.lambda_min)), int(np.argmax(self.lambda_max))
        return EigenvalueRange(float(self.lambda_min.flat[i]), float(self.lambda_max.flat[j]),
                               flat_q[i].copy(), flat_q[j].copy())

    def __str__(self) -> str:
        r = self.range
        f = lambda a: "(" + ", ".join(f"{x:.3g}" for x in a) + ")"  # noqa: E731
        grid = " x ".join(f"q{j + 1}: {len(a)} points in [{a[0]:.4g}, {a[-1]:.4g}]"
                          for j, a in zip(self.joints, self.axes))
        return "\n".join([
            f"{self.name}: eigenvalues of M(q) on a grid ({grid}; {self.backend})",
            f"  min λ_min(M) = {r.lambda_min:.6g}   at q = {f(r.q_min)}",
            f"  max λ_max(M) = {r.lambda_max:.6g}   at q = {f(r.q_max)}",
            f"  max condition number = {float(np.max(self.condition)):.6g}",
        ])


def _joints(joints: Any, ev: Any, who: str) -> tuple[int, ...]:
    n = ev.n
    if joints is None:
        # M of a serial chain does not depend on q1 (the whole arm moves rigidly with it)
        first = 1 if ev.serial and n > 1 else 0
        return tuple(range(first, min(first + 2, n)))
    if isinstance(joints, (int, np.integer)) and not isinstance(joints, bool):
        joints = (joints,)
    if isinstance(joints, (str, bytes)) or not hasattr(joints, "__iter__"):
        raise ArgumentError(f"{who}: joints must be a sequence of 0-based joint indices, got {short_repr(joints)}")
    out = []
    for j in joints:
        if isinstance(j, bool) or not isinstance(j, (int, np.integer)) or not 0 <= j < n:
            raise ArgumentError(f"{who}: joints must be 0-based indices in 0..{n - 1}, got {short_repr(j)}")
        if int(j) in out:
            raise ArgumentError(f"{who}: joint {int(j)} is named twice in joints")
        out.append(int(j))
    if not out:
        raise ArgumentError(f"{who}: joints must name at least one joint")
    return tuple(out)


def inertia_map(
    model: Any,
    *,
    joints: Any = None,
    points: int = 61,
    q0: Any = None,
    q_range: Any = None,
    dynamics: Any = None,
    backend: str | None = None,
) -> InertiaMap:
    """Eigenvalues of M(q) on a grid of the ``joints``, the other joints at ``q0``.

    Parameters
    ----------
    model : Robot, LagrangianSystem, SymbolicModel or Dynamics
        As for :func:`robodyn.bounds`.
    joints : int or sequence of int, optional
        The joints varied (0-based), one grid axis each. Default: joints 2 and 3 of a serial
        robot (M never depends on q1; fewer for fewer joints), coordinates 1 and 2 of a system.
    points : int
        Grid points per varied joint, at least 2 (the grid spans the joint's box, both ends
        included).
    q0 : (n,) array, optional
        Values of the joints that are not varied, rad or m (default: 0, clipped into the box).
    q_range : (lo, hi) or (n, 2) array, optional
        The joint box, as for :func:`robodyn.bounds` (revolute joints: limits or [-π, π];
        prismatic joints: limits or ±10 m).
    dynamics : object, optional
        Anything with a batch-first ``mass_matrix``, used instead of ``rd.dynamics(model)``.
    backend : {"auto", "compiled", "casadi"}, optional
        Backend of ``rd.dynamics(model)``; not with ``dynamics=``.

    Returns
    -------
    InertiaMap

    Raises
    ------
    ArgumentError
        Joints out of range or repeated, ``points`` < 2, a grid of more than
        :data:`MAX_POINTS` points, ``q0`` not ``(n,)`` finite numbers, and the errors of
        :func:`robodyn.bounds` for ``model``, ``q_range``, ``dynamics``, ``backend``.

    Examples
    --------
    >>> import robodyn as rd
    >>> from robodyn.analysis import inertia_map
    >>> m = inertia_map(rd.models.planar_2r(), points=181, backend="casadi")
    >>> m.joints, m.eigenvalues.shape
    ((1,), (181, 2))
    >>> round(m.range.lambda_max, 4)   # at q2 = 0, kg·m²
    4.2361
    """
    who = "inertia_map"
    points = check_count(points, 2, "points", who=who)
    ev = evaluator(model, dynamics=dynamics, backend=backend, who=who)
    n = ev.n
    js = _joints(joints, ev, who)
    if points ** len(js) > MAX_POINTS:
        raise ArgumentError(f"{who}: {points}^{len(js)} grid points is more than {MAX_POINTS:,}; use fewer points or joints")
    box, _ = joint_box(ev, q_range, who=who)
    if q0 is None:
        base = np.clip(np.zeros(n), box[:, 0], box[:, 1])
    else:
        try:
            base = np.array(q0, dtype=float)
        except (TypeError, ValueError):
            raise ArgumentError(f"{who}: q0 must be {n} numbers, got {short_repr(q0)}") from None
        if base.shape != (n,) or not np.all(np.isfinite(base)):
            raise ArgumentError(f"{who}: q0 must be {n} finite numbers, got {short_repr(q0)}")
    axes = tuple(np.linspace(box[j, 0], box[j, 1], points) for j in js)
    shape = (points,) * len(js)
    Q = np.broadcast_to(base, shape + (n,)).copy()
    for k, (j, a) in enumerate(zip(js, axes)):
        Q[..., j] = a.reshape([points if i == k else 1 for i in range(len(js))])
    M = np.asarray(ev.dyn.mass_matrix(Q.reshape(-1, n))).reshape(-1, n, n)
    eig = np.linalg.eigvalsh(M).reshape(shape + (n,))
    for a in axes:
        a.setflags(write=False)
    return InertiaMap(ev.name, js, axes, Q, eig, ev.backend)
