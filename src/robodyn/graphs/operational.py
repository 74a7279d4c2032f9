"""Task-space (operational-space) kinematics as SX graphs: task Jacobians and their time
derivatives by AD.

For a task ``x = φ(q)`` with Jacobian ``J(q) = ∂φ/∂q`` (or the geometric Jacobian, whose
angular rows are no derivative of any coordinates), ``ẋ = J q̇`` and
``ẍ = J q̈ + J̇ q̇`` with ``J̇ = Σ_k ∂J/∂q_k q̇_k`` — one forward-mode AD sweep of the
Jacobian graph in the direction ``q̇`` (``ca.jtimes``).
"""

from __future__ import annotations

import casadi as ca

from robodyn.graphs.joint_space import JointSpaceModel
from robodyn.graphs.spatial import SX

__all__ = ["jacobian_derivative", "task_map_derivatives"]


def jacobian_derivative(model: JointSpaceModel, q: SX, qd: SX) -> SX:
    """``J̇(q, q̇)`` ``(6, n)`` of the geometric Jacobian of the end effector (linear rows first,
    base frame): ``J̇ q̇`` is the velocity-product part of the tool's linear and angular
    acceleration."""
    return ca.jtimes(model.terms.jacobian(q), q, qd)


def task_map_derivatives(task_map: ca.Function, n: int) -> ca.Function:
    """``(q, q̇) -> (x, J, J̇)`` (dense columns, matrices flattened row by row) of a user's task map ``x = φ(q)`` (a ``casadi.Function`` of one
    ``(n, 1)`` input and one ``(m, 1)`` output), by AD.

    Raises
    ------
    ValueError
        ``task_map`` does not have that form (the message says what it has).
    """
    if not isinstance(task_map, ca.Function):
        raise ValueError(f"a task map must be a casadi.Function, got {type(task_map).__name__}")
    if task_map.n_in() != 1 or task_map.n_out() != 1:
        raise ValueError(
            f"a task map takes one input (q) and gives one output (the task coordinates); "
            f"{task_map.name()!r} has {task_map.n_in()} inputs and {task_map.n_out()} outputs"
        )
    if task_map.size_in(0) not in ((n, 1), (1, n)):
        raise ValueError(f"the task map's input must be q of size {n}, got shape {task_map.size_in(0)}")
    m_rows, m_cols = task_map.size_out(0)
    if m_cols != 1 and m_rows != 1:
        raise ValueError(f"the task map's output must be a vector, got shape {task_map.size_out(0)}")
    if m_rows * m_cols == 0:
        raise ValueError(f"the task map {task_map.name()!r} has no output rows (shape {task_map.size_out(0)})")
    q = SX.sym("q", n)
    qd = SX.sym("qd", n)
    try:
        x = task_map(q if task_map.size_in(0) == (n, 1) else q.T)
    except RuntimeError as exc:  # e.g. an MX function with nodes that have no SX form
        raise ValueError(f"the task map cannot be evaluated on CasADi SX symbols: {exc}") from None
    x = ca.reshape(x, x.numel(), 1)
    J = ca.jacobian(x, q)
    Jdot = ca.jtimes(J, q, qd)
    flat = [ca.densify(ca.reshape(e.T, e.numel(), 1)) for e in (x, J, Jdot)]  # row-major, as the registry's
    return ca.Function("rd_task_map", [q, qd], flat, ["q", "qd"], ["x", "J", "Jdot"])
