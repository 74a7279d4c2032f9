"""The symbolic 2N model of a robot with elastic joints (:class:`robodyn.ElasticJointRobot`).

Coordinates ``(q1 … qN, theta1 … thetaN)``: the links, then the motors after the reduction.
From the links' symbolic bodies (:func:`robodyn.closed_form.kinematics.chain_from_robot`) and

    T = ½ q̇ᵀ M(q) q̇ + ½ θ̇ᵀ B_m θ̇,     U = U_g(q) + ½ (q − θ)ᵀ K (q − θ)

Euler–Lagrange (:func:`robodyn.closed_form.lagrange.derive`) gives

    M_2N = blockdiag(M(q), B_m),   c_2N = (c(q, q̇), 0),   g_2N = (g(q) + K (q − θ), K (θ − q)),

and the motor torques act on θ only: ``M_2N q̈_2N + c_2N + g_2N = [0; I_N] τ``
(:attr:`robodyn.closed_form.SymbolicModel.input_matrix`). Note that ``g_2N`` here is the whole
``(∂U/∂(q, θ))ᵀ``, spring included, where the numeric kernels split it into ``gravity`` and
``elastic_torque``. Parameters: the links' (``m1``, ``l1``, ...), the stiffness ``K1 … KN``
(N·m/rad, N/m for a prismatic joint) and the reflected rotor inertias ``Bm1 … BmN`` (kg·m²).
Transmission damping is a dissipation, not part of T or U: a model with ``D ≠ 0`` is refused.
"""

from __future__ import annotations

import dataclasses
from typing import Any

import sympy as sp

from robodyn.closed_form._errors import ClosedFormArgumentError
from robodyn.closed_form.kinematics import SymChain, _Params, chain_from_robot, check_params
from robodyn.closed_form.lagrange import AUTO_SIMPLIFY_MAX_DOF, SymbolicModel, derive
from robodyn.model.elastic import ElasticJointRobot

__all__ = ["elastic_symbolic", "elastic_chain"]


def elastic_chain(model: ElasticJointRobot, *, params: str = "symbolic") -> tuple[SymChain, tuple[sp.Symbol, ...]]:
    """The symbolic bodies of the links in the 2N coordinates, with ``B_m`` added to M and the
    spring energy to U; and the motor accelerations ``thetadd1 …`` (the ``q̈`` of the θ rows).

    Raises
    ------
    ClosedFormArgumentError
        The model has transmission damping, or ``params`` is not allowed.
    """
    check_params(params, "symbolic")
    if not isinstance(model, ElasticJointRobot):  # pragma: no cover - callers dispatch on the type
        raise ClosedFormArgumentError(f"elastic_chain: expected an ElasticJointRobot, got {type(model).__name__}")
    if model.has_damping:
        raise ClosedFormArgumentError(
            f"symbolic: {model.name!r} has transmission damping D = {model.damping.tolist()} "
            "(N·m·s/rad or N·s/m), a dissipation that is not part of the Lagrangian closed form "
            "(M, c, g); derive the model without damping (with_damping(None)) and add D (q̇ − θ̇) "
            "to the link rows and D (θ̇ − q̇) to the motor rows yourself"
        )
    links = chain_from_robot(model.robot, params=params)
    N = len(links.q)
    th = sp.symbols(f"theta1:{N + 1}", real=True)
    thd = sp.symbols(f"thetad1:{N + 1}", real=True)
    thdd = sp.symbols(f"thetadd1:{N + 1}", real=True)
    P = _Params(params == "symbolic")
    K = [P.get(f"K{i + 1}", float(k), f"K_{{{i + 1}}}", nonzero=True) for i, k in enumerate(model.stiffness)]
    B = [P.get(f"Bm{i + 1}", float(b), f"B_{{m{i + 1}}}", nonzero=True) for i, b in enumerate(model.motor_inertia)]
    bodies = [dataclasses.replace(b, omega_J=b.omega_J.row_join(sp.zeros(3, N))) for b in links.bodies]
    extra = sp.zeros(2 * N, 2 * N)
    if links.extra_M is not None:  # (the links have no motors: ElasticJointRobot refuses them)
        extra[:N, :N] = links.extra_M
    for i in range(N):
        extra[N + i, N + i] = B[i]
    spring = sp.Add(*[K[i] * (links.q[i] - th[i]) ** 2 for i in range(N)]) / 2
    chain = SymChain(
        name=model.name, q=tuple(links.q) + th, qd=tuple(links.qd) + thd, bodies=bodies,
        gravity=links.gravity, params={**links.params, **P.values}, masses=list(links.masses),
        latex_names={**links.latex_names, **P.latex}, nonzero=set(links.nonzero) | P.nonzero,
        extra_M=extra, joint_types=None, serial=False, extra_U=links.extra_U + spring,
    )
    return chain, tuple(sp.symbols(f"qdd1:{N + 1}", real=True)) + thdd


def elastic_symbolic(model: ElasticJointRobot, *, params: str = "symbolic", simplify: bool | str = "auto") -> SymbolicModel:
    """The symbolic model of the 2N coordinates ``(q, θ)`` of an elastic-joint robot.

    Parameters
    ----------
    model : ElasticJointRobot
        Without transmission damping.
    params : {"symbolic", "numeric"}
        ``"symbolic"``: the links' parameters and ``K1 …``, ``Bm1 …`` as symbols (their numbers
        in ``values``); ``"numeric"``: the numbers folded in, as exact rationals.
    simplify : bool or "auto"
        Canonical trigonometric form (``"auto"``: for at most 4 link joints).

    Returns
    -------
    SymbolicModel
        ``n = 2N``; ``M = blockdiag(M(q), B_m)``, ``c = (c, 0)``,
        ``g = (g(q) + K (q − θ), K (θ − q))``; ``input_matrix = [0; I_N]``; ``qdd`` is
        ``(qdd1 …, thetadd1 …)``.

    Raises
    ------
    ClosedFormArgumentError
        A damped model, or ``params``/``simplify`` not allowed.

    Examples
    --------
    >>> import robodyn as rd
    >>> sym = rd.symbolic(rd.models.flexible_joint())
    >>> sym.g.T
    Matrix([[K1*(q1 - theta1), K1*(-q1 + theta1)]])
    """
    if not (isinstance(simplify, bool) or simplify == "auto"):
        raise ClosedFormArgumentError(f"symbolic: simplify must be True, False or 'auto', got {simplify!r}")
    chain, qdd = elastic_chain(model, params=params)
    if simplify == "auto":
        simplify = model.n_links <= AUTO_SIMPLIFY_MAX_DOF
    sym = derive(chain, simplify=bool(simplify), source=model)
    N = model.n_links
    return SymbolicModel(
        name=sym.name, q=sym.coordinates, qd=sym.velocities, M=sym.M, U=sym.U, values=sym.values,
        masses=sym.masses, latex_names=sym.latex_names, nonzero=sym.nonzero, simplified=sym.simplified,
        chain=chain, source=model, qdd=qdd, input_matrix=sp.zeros(N, N).col_join(sp.eye(N)),
    )
