"""Dynamics in task (operational) space: ``M_p ẍ + c_p + g_p = F`` with ``τ = Jᵀ F``.

For a task ``ẋ = J q̇`` of m rows on n joints (``ẍ = J q̈ + J̇ q̇``) and the joint-space model
``M q̈ + c + g = τ``:

* **square task** (m = n, J invertible): ``M_p = J⁻ᵀ M J⁻¹``, ``c_p = J⁻ᵀ c − M_p J̇ q̇``,
  ``g_p = J⁻ᵀ g``, and with ``S_p = J⁻ᵀ S J⁻¹ − M_p J̇ J⁻¹`` (``c_p = S_p ẋ``) the matrix
  ``Ṁ_p − 2 S_p = J⁻ᵀ (Ṁ − 2S) J⁻¹ + M_p J̇ J⁻¹ − (M_p J̇ J⁻¹)ᵀ`` is skew-symmetric;
* **redundant robot** (m < n): the operational-space inertia ``Λ = (J M⁻¹ Jᵀ)⁻¹``, the
  dynamically consistent inverse ``J̄ = M⁻¹ Jᵀ Λ``, ``μ = J̄ᵀ c − Λ J̇ q̇``, ``p̄ = J̄ᵀ g`` and the
  null-space projector ``N = I − J̄ J`` (joint velocities ``N q̇₀`` move no task coordinate;
  torques ``Nᵀ τ₀`` cause no task acceleration). For m = n these are ``M_p``, ``J⁻¹``, ``c_p``,
  ``g_p`` and ``N = 0``.

J̇ comes from AD of the Jacobian graph (:mod:`robodyn.graphs.operational`).
"""

from __future__ import annotations

from dataclasses import dataclass
from typing import Any, NamedTuple

import casadi as ca
import numpy as np

from robodyn.errors import ArgumentError, NumericalError
from robodyn.uses.state_space import check_dynamics, real_array

__all__ = ["CartesianModel", "cartesian_dynamics", "SINGULAR_RCOND"]

#: a task Jacobian whose smallest singular value is at most this times its largest is singular
SINGULAR_RCOND = 1e-8

_TASKS = {"position": slice(0, 3), "pose": slice(0, 6)}


class TaskMapTerms(NamedTuple):
    """A task map's coordinates, Jacobian and its time derivative at samples of (q, q̇)."""

    x: np.ndarray
    J: np.ndarray
    Jdot: np.ndarray


@dataclass(frozen=True)
class CartesianModel:
    """The task-space dynamics ``M_p ẍ + c_p + g_p = F`` at ``(q, q̇)`` (see
    :func:`cartesian_dynamics`); arrays batch-first, ``m`` task rows, ``n`` joints.

    Attributes
    ----------
    M_p : ndarray, shape (..., m, m)
        Task inertia; for a redundant robot the operational-space inertia Λ (kg for position
        rows, kg·m² for orientation rows).
    c_p : ndarray, shape (..., m)
        Velocity-product forces ``J̄ᵀ c − M_p J̇ q̇`` (μ for a redundant robot), N or N·m.
    g_p : ndarray, shape (..., m)
        Gravity forces ``J̄ᵀ g`` (p̄), N or N·m.
    J, Jdot : ndarray, shape (..., m, n)
        Task Jacobian and its time derivative.
    xd : ndarray, shape (..., m)
        Task velocity ``J q̇``.
    J_bar : ndarray, shape (..., n, m)
        Dynamically consistent inverse ``M⁻¹ Jᵀ Λ`` (``J⁻¹`` for a square task).
    N : ndarray, shape (..., n, n)
        Null-space projector ``I − J̄ J`` (zero for a square task).
    S_p : ndarray, shape (..., m, m) or None
        ``J⁻ᵀ S J⁻¹ − M_p J̇ J⁻¹`` for a square task (``c_p = S_p ẋ``), else ``None``.
    sigma_min : ndarray, shape (...)
        Smallest singular value of J.
    redundant : bool
        ``m < n``.
    """

    M_p: np.ndarray
    c_p: np.ndarray
    g_p: np.ndarray
    J: np.ndarray
    Jdot: np.ndarray
    xd: np.ndarray
    J_bar: np.ndarray
    N: np.ndarray
    S_p: np.ndarray | None
    sigma_min: np.ndarray
    redundant: bool

    @property
    def Lambda(self) -> np.ndarray:
        """The operational-space inertia Λ (= :attr:`M_p`)."""
        return self.M_p

    def force(self, xdd: Any) -> np.ndarray:
        """Task forces ``F = M_p ẍ + c_p + g_p`` ``(..., m)`` for task accelerations ``xdd``
        ``(..., m)``; ``Jᵀ F`` are the joint torques that produce them (for a redundant robot
        the ones of least ``τᵀ M⁻¹ τ`` among ``Jᵀ F + Nᵀ τ₀``: their q̈ deviates from the free
        motion's least in the kinetic-energy metric, Gauss's principle; it is not the q̈ of
        least ``q̈ᵀ M q̈``)."""
        xdd = real_array("xdd", xdd, self.M_p.shape[-1], where="CartesianModel.force")
        return np.einsum("...ij,...j->...i", self.M_p, xdd) + self.c_p + self.g_p


def _jacobians(dyn: Any, task: Any, q: np.ndarray, qd: np.ndarray, rows: Any) -> tuple[np.ndarray, np.ndarray]:
    n = dyn.terms.dims.n
    if isinstance(task, str):
        if task not in _TASKS:
            raise ArgumentError(f"cartesian_dynamics: task must be 'position', 'pose' or a casadi.Function, got {task!r}")
        if not getattr(dyn.terms, "kinematics", False):
            raise ArgumentError(
                f"cartesian_dynamics: task={task!r} needs a robot with kinematics; "
                f"{type(dyn.model).__name__} {getattr(dyn.model, 'name', '')!r} has none (give a casadi task map)"
            )
        sl = _TASKS[task]
        J = dyn.jacobian(q)[..., sl, :]
        Jdot = dyn.jacobian_derivative(q, qd)[..., sl, :]
    elif isinstance(task, ca.Function):
        from robodyn.graphs.operational import task_map_derivatives
        from robodyn.kernels.evaluate import Kernel

        try:
            fn = task_map_derivatives(task, n)
        except ValueError as exc:
            raise ArgumentError(f"cartesian_dynamics: {exc}") from None
        m = fn.size_out(0)[0]
        k = Kernel("task_map", ("q", "qd"), (n, n), ("x", "J", "Jdot"), ((m,), (m, n), (m, n)),
                   backend="casadi", fn=fn, result_type=TaskMapTerms)
        _, J, Jdot = k(q, qd)
    else:
        raise ArgumentError(
            f"cartesian_dynamics: task must be 'position', 'pose' or a casadi.Function, got {type(task).__name__}"
        )
    if rows is not None:
        m_all = J.shape[-2]
        try:
            idx = list(rows)
        except TypeError:
            idx = None
        if (not idx or any(isinstance(r, (bool, np.bool_)) or not isinstance(r, (int, np.integer)) for r in idx)
                or len(set(idx)) != len(idx) or any(not 0 <= r < m_all for r in idx)):
            raise ArgumentError(f"cartesian_dynamics: rows must be distinct int indices in 0..{m_all - 1}, got {rows!r}")
        J, Jdot = J[..., idx, :], Jdot[..., idx, :]
    return J, Jdot


def cartesian_dynamics(dyn: Any, q: Any, qd: Any, task: Any = "position", *, rows: Any = None,
                       rcond: float = SINGULAR_RCOND) -> CartesianModel:
    """The dynamics in task space at ``(q, q̇)``: ``M_p ẍ + c_p + g_p = F``, ``τ = Jᵀ F``.

    Parameters
    ----------
    dyn : Dynamics or SystemDynamics
        ``rd.dynamics(model)``; named tasks need a robot (kinematics).
    q, qd : array_like, shape (n,) or (..., n)
        Joint positions (rad, m) and velocities (rad/s, m/s); batch axes broadcast.
    task : {"position", "pose"} or casadi.Function
        ``"position"``: the tool origin, the 3 linear rows of the geometric Jacobian (m);
        ``"pose"``: all 6 rows (linear, then angular velocity, base frame); a
        ``casadi.Function`` ``x = φ(q)`` of one ``(n, 1)`` input and one vector output: its
        coordinates, J and J̇ by AD (evaluated on CasADi's evaluator).
    rows : sequence of int, optional
        Keep these task rows only (e.g. ``(0, 1)``: x and y of the position of a planar arm,
        whose z row is zero). Default: all.
    rcond : float, optional
        J is singular when its smallest singular value ``σ_min ≤ rcond · σ_max`` (default
        :data:`SINGULAR_RCOND` = 1e-8; M_p grows as 1/σ_min² towards a singularity).

    Returns
    -------
    CartesianModel
        ``M_p, c_p, g_p, J, Jdot, xd, J_bar, N, S_p, sigma_min, redundant``.

    Notes
    -----
    M includes the rotor inertia B_m; c, g and S are the rigid-body terms; friction is not
    mapped (its task-space share is ``J̄ᵀ τ_f``). For m = n: ``M_p = J⁻ᵀ M J⁻¹`` (which equals
    Λ), ``c_p = J⁻ᵀ c − M_p J̇ q̇``, ``g_p = J⁻ᵀ g``; for m < n: Λ, μ, p̄ (module docstring).

    Raises
    ------
    ArgumentError
        More task rows than joints (choose ``rows``), an unknown task, a named task without
        kinematics, a malformed task map or ``rows``, NaN or infinite ``q`` or ``qd``.
    NumericalError
        J is singular at a sample: the message gives σ_min and the threshold.
    ShapeError
        Wrong shapes.

    Examples
    --------
    >>> import robodyn as rd
    >>> dyn = rd.dynamics(rd.models.planar_2r())
    >>> cm = rd.cartesian_dynamics(dyn, [0.3, 1.2], [0.1, -0.2], "position", rows=(0, 1))
    >>> cm.M_p.shape
    (2, 2)
    """
    where = "cartesian_dynamics"
    check_dynamics(dyn, where)
    from robodyn.graphs.elastic import ElasticTerms

    if isinstance(dyn.terms, ElasticTerms):
        raise ArgumentError(f"{where}: an elastic-joint robot has no task-space model here; take "
                            "rd.dynamics(elastic.robot) for its links")
    if not (isinstance(rcond, (int, float)) and 0 < rcond < 1):
        raise ArgumentError(f"{where}: rcond must be in (0, 1), got {rcond!r}")
    n = dyn.terms.dims.n
    q = real_array("q", q, n, where=where)
    qd = real_array("qd", qd, n, where=where)
    for name, arr in (("q", q), ("qd", qd)):
        if not np.all(np.isfinite(arr)):
            bad = np.unravel_index(int(np.argmax(~np.isfinite(arr))), arr.shape)
            raise ArgumentError(f"{where}: {name} holds {arr[bad]} at index {bad}; joint positions and "
                                "velocities must be finite")
    q, qd = np.broadcast_arrays(q, qd)
    J, Jdot = _jacobians(dyn, task, q, qd, rows)
    m = J.shape[-2]
    if m > n:
        raise ArgumentError(
            f"{where}: the task has {m} rows but the robot {n} joints: no task inertia exists; choose "
            f"{n} or fewer rows with rows=... (e.g. rows={tuple(range(n))})"
        )
    s = np.linalg.svd(J, compute_uv=False)
    sigma_min, sigma_max = s[..., -1], s[..., 0]
    singular = sigma_min <= rcond * sigma_max
    if np.any(singular):
        k = np.unravel_index(int(np.argmax(singular)), singular.shape) if singular.ndim else ()
        raise NumericalError(
            f"{where}: the task Jacobian is singular at q = {q[k].tolist()}: smallest singular value "
            f"{float(sigma_min[k]):.3g} ≤ rcond · largest = {rcond:g} · {float(sigma_max[k]):.3g}"
        )
    M = dyn.mass_matrix(q)
    c = dyn.coriolis(q, qd)
    g = dyn.gravity(q)
    Jdqd = np.einsum("...ij,...j->...i", Jdot, qd)
    xd = np.einsum("...ij,...j->...i", J, qd)
    JT = np.swapaxes(J, -1, -2)
    if m == n:
        J_inv = np.linalg.inv(J)
        J_inv_T = np.swapaxes(J_inv, -1, -2)
        M_p = J_inv_T @ M @ J_inv
        M_p = 0.5 * (M_p + np.swapaxes(M_p, -1, -2))
        mv = lambda A, v: np.einsum("...ij,...j->...i", A, v)  # noqa: E731
        c_p = mv(J_inv_T, c) - mv(M_p, Jdqd)
        g_p = mv(J_inv_T, g)
        S_p = J_inv_T @ dyn.coriolis_matrix(q, qd) @ J_inv - M_p @ Jdot @ J_inv
        return CartesianModel(M_p, c_p, g_p, J, Jdot, xd, J_inv, np.zeros(q.shape + (n,)), S_p, sigma_min, False)
    M_inv_JT = np.linalg.solve(M, JT)
    Lam = np.linalg.inv(J @ M_inv_JT)
    Lam = 0.5 * (Lam + np.swapaxes(Lam, -1, -2))
    J_bar = M_inv_JT @ Lam
    J_bar_T = np.swapaxes(J_bar, -1, -2)
    mu = np.einsum("...ij,...j->...i", J_bar_T, c) - np.einsum("...ij,...j->...i", Lam, Jdqd)
    p_bar = np.einsum("...ij,...j->...i", J_bar_T, g)
    N = np.eye(n) - J_bar @ J
    return CartesianModel(Lam, mu, p_bar, J, Jdot, xd, J_bar, N, None, sigma_min, True)
