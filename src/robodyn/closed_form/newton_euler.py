"""Symbolic recursive Newton–Euler (RNEA) for serial robots: an independent derivation.

The same symbolic kinematics as the Lagrange derivation (:mod:`robodyn.closed_form.kinematics`),
but the dynamics come from the balance of forces and moments of each link instead of the
energies. ``M = ∂τ/∂q̈``, ``g = τ(q, 0, 0)``, ``c = τ(q, q̇, 0) − g``; for the built-in models
both derivations give identical canonical forms (tested).

Notes
-----
Vectors in the base frame. Forward: with ``o_i`` a point of the axis of joint *i* fixed in
body *i*, ``r_i = o_i − o_{i−1}``, ``a_{o,i} = a_{o,i−1} + ω̇_{i−1} × r_i + ω_{i−1} × (ω_{i−1} ×
r_i)`` (+ ``2 ω_{i−1} × z_i q̇_i + z_i q̈_i`` for a prismatic joint), ``ω_i = ω_{i−1} + z_i q̇_i``,
``ω̇_i = ω̇_{i−1} + z_i q̈_i + ω_{i−1} × z_i q̇_i`` (revolute), base acceleration ``−γ``
(gravity). Each body, about its frame origin ``p_i``, with first moment ``h = m (p_c − p_i)``
and inertia ``J`` about ``p_i``: ``F = m a_p + ω̇ × h + ω × (ω × h)``, ``N = J ω̇ + ω × J ω + h ×
a_p``. Backward: ``f_i = F_i + f_{i+1}``, ``n_i = N_i + (p_i − o_i) × F_i + n_{i+1} + (o_{i+1} −
o_i) × f_{i+1}``, ``τ_i = z_iᵀ n_i`` (revolute) or ``z_iᵀ f_i`` (prismatic). The equations are
linear in ``(m, h, J)``, which gives the regressor (:mod:`robodyn.closed_form.regressor`).
"""

from __future__ import annotations

import logging
import time
from dataclasses import dataclass
from typing import Any

import sympy as sp

from robodyn.closed_form import trig
from robodyn.closed_form._errors import ModelTypeError, check_flag
from robodyn.closed_form.kinematics import SymChain, chain_from_robot, joint_symbols

__all__ = ["NewtonEulerModel", "newton_euler", "rnea", "barycentric_inertials", "standard_inertials"]

log = logging.getLogger(__name__)


@dataclass(frozen=True)
class NewtonEulerModel:
    """Result of the symbolic Newton–Euler derivation: ``tau`` (n, 1) and M, c, g."""

    name: str
    q: sp.Matrix
    qd: sp.Matrix
    qdd: sp.Matrix
    tau: sp.Matrix
    M: sp.Matrix
    c: sp.Matrix
    g: sp.Matrix
    simplified: bool


def _cross(a: sp.Matrix, b: sp.Matrix) -> sp.Matrix:
    return sp.Matrix([a[1] * b[2] - a[2] * b[1], a[2] * b[0] - a[0] * b[2], a[0] * b[1] - a[1] * b[0]])


def standard_inertials(chain: SymChain) -> list[tuple[sp.Expr, sp.Matrix, sp.Matrix]]:
    """``(m, h, J)`` of each body in the base frame from its mass, CoM and CoM inertia."""
    out = []
    for b in chain.bodies:
        r = b.com - b.frame_origin
        Ic = b.R * b.inertia * b.R.T
        J = Ic + b.mass * ((r.T * r)[0, 0] * sp.eye(3) - r * r.T)
        out.append((b.mass, b.mass * r, J))
    return out


def barycentric_inertials(chain: SymChain) -> tuple[list[tuple[sp.Expr, sp.Matrix, sp.Matrix]], list[sp.Symbol]]:
    """``(m, h, J)`` from the symbols of the standard parametrization π_i = (m_i, m_i c_i (3),
    J_i (6, about the link frame origin, link axes)), and the list π."""
    out, pi = [], []
    for i, b in enumerate(chain.bodies):
        k = i + 1
        m = sp.Symbol(f"m{k}", real=True)
        h = sp.Matrix(sp.symbols(f"mx{k} my{k} mz{k}", real=True))
        Jxx, Jxy, Jxz, Jyy, Jyz, Jzz = sp.symbols(f"J{k}xx J{k}xy J{k}xz J{k}yy J{k}yz J{k}zz", real=True)
        Jb = sp.Matrix([[Jxx, Jxy, Jxz], [Jxy, Jyy, Jyz], [Jxz, Jyz, Jzz]])
        out.append((m, b.R * h, b.R * Jb * b.R.T))
        pi += [m, *h, Jxx, Jxy, Jxz, Jyy, Jyz, Jzz]
    return out, pi


def rnea(chain: SymChain, inertials: list, qd: Any = None, qdd: Any = None) -> sp.Matrix:
    """Symbolic τ(q, q̇, q̈) by the recursive Newton–Euler algorithm (see the module Notes)."""
    n = len(chain.q)
    _, qd_s, qdd_s = joint_symbols(n)
    qd = sp.Matrix(qd_s if qd is None else qd)
    qdd = sp.Matrix(qdd_s if qdd is None else qdd)
    if not chain.serial:
        raise ModelTypeError(f"rnea: {chain.name!r} is not a serial chain (a LagrangianSystem has no joint "
                             "structure); Newton–Euler needs a serial Robot")
    w = sp.zeros(3, 1)
    wd = sp.zeros(3, 1)
    a = -chain.gravity
    o_prev = sp.zeros(3, 1)
    F, N, O, P = [], [], [], []
    for i, b in enumerate(chain.bodies):
        z = b.axis
        r = b.origin - o_prev
        a = a + _cross(wd, r) + _cross(w, _cross(w, r))
        if b.joint_type == "R":
            wd = wd + z * qdd[i] + _cross(w, z * qd[i])
            w = w + z * qd[i]
        else:
            a = a + 2 * _cross(w, z * qd[i]) + z * qdd[i]
        rp = b.frame_origin - b.origin
        ap = a + _cross(wd, rp) + _cross(w, _cross(w, rp))
        m, h, J = inertials[i]
        F.append(m * ap + _cross(wd, h) + _cross(w, _cross(w, h)))
        N.append(J * wd + _cross(w, J * w) + _cross(h, ap))
        O.append(b.origin)
        P.append(b.frame_origin)
        o_prev = b.origin
    tau = [sp.S.Zero] * n
    f = sp.zeros(3, 1)
    nn = sp.zeros(3, 1)
    for i in reversed(range(n)):
        b = chain.bodies[i]
        if i + 1 < n:
            nn = N[i] + _cross(P[i] - O[i], F[i]) + nn + _cross(O[i + 1] - O[i], f)
        else:
            nn = N[i] + _cross(P[i] - O[i], F[i])
        f = F[i] + f
        tau[i] = (b.axis.T * (nn if b.joint_type == "R" else f))[0, 0]
    if chain.extra_M is not None:
        extra = chain.extra_M * qdd
        tau = [t + extra[i] for i, t in enumerate(tau)]
    return sp.Matrix(tau)


def newton_euler(robot: Any, *, params: str = "symbolic", simplify: bool = True) -> NewtonEulerModel:
    """The symbolic dynamic model of a serial robot by recursive Newton–Euler.

    Parameters
    ----------
    robot : Robot
        A serial robot (a LagrangianSystem has no joints to recurse over: use
        :func:`robodyn.symbolic`).
    params : {"symbolic", "numeric"}
        As for :func:`robodyn.symbolic` (same symbol names).
    simplify : bool
        Canonical trigonometric form of every entry.

    Returns
    -------
    NewtonEulerModel

    Raises
    ------
    ModelTypeError
        ``robot`` is not a :class:`robodyn.Robot` (e.g. the parallelogram, a LagrangianSystem);
        an :class:`robodyn.ArgumentError`.
    ClosedFormArgumentError
        ``params`` or ``simplify`` has a value that is not allowed.

    Examples
    --------
    >>> import robodyn as rd
    >>> rd.newton_euler(rd.models.planar_2r()).M[1, 1]
    I2 + lc2**2*m2
    """
    t0 = time.perf_counter()
    chain = chain_from_robot(robot, params=params, who="newton_euler")
    check_flag(simplify, "simplify", "newton_euler")
    n = len(chain.q)
    q, qd, qdd = (sp.Matrix(v) for v in joint_symbols(n))
    tau = rnea(chain, standard_inertials(chain), qd, qdd)
    zero_a = {s: 0 for s in qdd}
    zero_v = {s: 0 for s in qd}
    M = tau.jacobian(qdd)
    g = tau.xreplace(zero_a).xreplace(zero_v)
    c = tau.xreplace(zero_a) - g
    if simplify:
        simp = lambda e: trig.canonical(e, tuple(q), tuple(chain.masses))  # noqa: E731
        M, c, g = M.applyfunc(simp), c.applyfunc(simp), g.applyfunc(simp)
        tau = M * qdd + c + g
    log.info("%s: symbolic Newton–Euler (%.2f s)", chain.name, time.perf_counter() - t0)
    return NewtonEulerModel(chain.name, q, qd, qdd, tau, M, c, g, simplify)
