"""Named ``casadi.Function`` graphs of a robot: the single source of every numeric kernel.

Each kernel has fixed input names from the signal vocabulary (``q``, ``qd``, ``qdd``, ``tau``)
and one dense output, flattened row-major, so that the C batch loop and the NumPy boundary
treat all kernels alike. Function names are fixed identifiers chosen here: no user string
(robot, link or joint names) ever enters a graph or generated code.
"""

from __future__ import annotations

from dataclasses import dataclass
from typing import Any, Callable

import casadi as ca
import numpy as np

from robodyn.graphs.crba import crba
from robodyn.graphs.forward import aba, ldlt_solve
from robodyn.graphs.kinematics import body_poses, link_poses, pose_matrix, tip_jacobian, tip_pose
from robodyn.graphs.newton_euler import body_velocities, rnea
from robodyn.graphs.spatial import SX, SpatialInertia, const

__all__ = ["KernelSpec", "KERNELS", "build_function", "symbols", "motor_inertia", "friction_torque",
           "mass_matrix_expr", "inverse_dynamics_expr", "forward_dynamics_expr", "coriolis_matrix_expr"]


def symbols(n: int) -> dict[str, SX]:
    """Fresh SX column symbols for every signal of an ``n``-joint robot."""
    return {name: SX.sym(name, n) for name in ("q", "qd", "qdd", "tau")}


def motor_inertia(robot: Any) -> np.ndarray | None:
    """``B_m = Γᵀ diag(I_m) Γ`` (n, n) or ``None`` without motors."""
    return None if robot.motors is None else np.asarray(robot.motors.reflected_inertia)


def friction_torque(robot: Any, qd: SX) -> SX | None:
    """Static joint friction ``F_V q̇ + (F_C + (F_S − F_C) e^{−(q̇/v_s)²}) sgn(q̇)``, or ``None``.

    The Stribeck term is present only where a static level ``F_S`` is given (``F_S > 0``).
    """
    fr = robot.friction
    if fr is None:
        return None
    terms = []
    for i in range(robot.n):
        t = SX(1, 1)
        if fr.viscous[i] != 0.0:
            t = t + float(fr.viscous[i]) * qd[i]
        level = SX(1, 1) + float(fr.coulomb[i])
        if fr.static[i] > 0.0:
            vs = float(fr.stribeck_velocity[i])
            level = level + float(fr.static[i] - fr.coulomb[i]) * ca.exp(-((qd[i] / vs) ** 2))
        if fr.coulomb[i] != 0.0 or fr.static[i] > 0.0:
            t = t + level * ca.sign(qd[i])
        terms.append(t)
    return ca.vertcat(*terms)


def mass_matrix_expr(robot: Any, q: SX) -> SX:
    """``M(q) + B_m``."""
    M = crba(robot, q)
    Bm = motor_inertia(robot)
    return M if Bm is None else M + const(Bm)


def inverse_dynamics_expr(robot: Any, q: SX, qd: SX, qdd: SX) -> SX:
    """``τ = (M + B_m) q̈ + c + g + friction``."""
    tau = rnea(robot, q, qd, qdd)
    Bm = motor_inertia(robot)
    if Bm is not None:
        tau = tau + const(Bm) @ qdd
    fr = friction_torque(robot, qd)
    return tau if fr is None else tau + fr


def forward_dynamics_expr(robot: Any, q: SX, qd: SX, tau: SX, *, algorithm: str = "ldlt") -> SX:
    """``q̈ = (M + B_m)⁻¹ (τ − τ_friction − c − g)``.

    ``algorithm="ldlt"`` (default): CRBA mass matrix, Newton–Euler bias and an unrolled LDLᵀ
    solve; measured 15–20 % faster than the ABA on the Panda (benchmarks/, 2026-12-14), and it
    handles coupled motors (non-diagonal ``B_m``). ``"aba"``: the articulated-body algorithm
    (diagonal motor inertia only), kept as an independent check.
    """
    fr = friction_torque(robot, qd)
    tau_eff = tau if fr is None else tau - fr
    Bm = motor_inertia(robot)
    if algorithm == "aba":
        if Bm is not None and np.count_nonzero(Bm - np.diag(np.diag(Bm))):
            raise ValueError("the ABA takes only uncoupled (diagonal) motor inertia")
        return aba(robot, q, qd, tau_eff, armature=None if Bm is None else np.diag(Bm))
    if algorithm != "ldlt":
        raise ValueError(f"unknown forward-dynamics algorithm {algorithm!r}")
    return ldlt_solve(mass_matrix_expr(robot, q), tau_eff - rnea(robot, q, qd, None))


def coriolis_matrix_expr(robot: Any, q: SX, qd: SX) -> SX:
    """Christoffel factorization ``S(q, q̇)`` with ``c = S q̇`` and ``Ṁ − 2S`` skew.

    ``S_ij = Σ_k Γ_ijk q̇_k``, ``Γ_ijk = ½(∂M_ij/∂q_k + ∂M_ik/∂q_j − ∂M_jk/∂q_i)``, assembled as
    ``S = ½ (Ṁ + ∂(M q̇)/∂q − (∂(M q̇)/∂q)ᵀ)`` by forward- and reverse-mode AD of the CRBA graph.
    """
    M = crba(robot, q)  # motor inertia is constant: no contribution
    Mdot = ca.jtimes(M, q, qd)
    J = ca.jacobian(M @ qd, q)
    return 0.5 * (Mdot + J - J.T)


def kinetic_energy_expr(robot: Any, q: SX, qd: SX) -> SX:
    """``T = ½ Σ v_iᵀ I_i v_i (+ ½ q̇ᵀ B_m q̇)``."""
    T = SX(1, 1)
    for (w, v), b in zip(body_velocities(robot, q, qd), robot.bodies):
        n_, f_ = SpatialInertia(b.mass, b.com, b.inertia).apply(w, v)
        T = T + 0.5 * (ca.dot(w, n_) + ca.dot(v, f_))
    Bm = motor_inertia(robot)
    if Bm is not None:
        T = T + 0.5 * ca.dot(qd, const(Bm) @ qd)
    return T


def potential_energy_expr(robot: Any, q: SX) -> SX:
    """``U = −Σ m_i gᵀ p_ci`` (zero at the base origin)."""
    g = const(np.asarray(robot.gravity, float))
    U = SX(1, 1)
    for P, b in zip(body_poses(robot, q), robot.bodies):
        if b.mass != 0.0:
            U = U - b.mass * ca.dot(g, P.p + P.R @ const(b.com))
    return U


def _rowmajor(X: SX) -> SX:
    """Flatten a matrix row by row (CasADi stores column-major)."""
    return ca.reshape(X.T, X.numel(), 1)


@dataclass(frozen=True)
class KernelSpec:
    """How to build one kernel: its inputs and per-sample output shape for ``n`` joints."""

    inputs: tuple[str, ...]
    shape: Callable[[int], tuple[int, ...]]
    build: Callable[[Any, dict[str, SX]], SX]


KERNELS: dict[str, KernelSpec] = {
    "inverse_dynamics": KernelSpec(
        ("q", "qd", "qdd"), lambda n: (n,), lambda r, s: inverse_dynamics_expr(r, s["q"], s["qd"], s["qdd"])
    ),
    "mass_matrix": KernelSpec(("q",), lambda n: (n, n), lambda r, s: _rowmajor(mass_matrix_expr(r, s["q"]))),
    "coriolis": KernelSpec(
        ("q", "qd"), lambda n: (n,), lambda r, s: rnea(r, s["q"], s["qd"], None, gravity=np.zeros(3))
    ),
    "gravity": KernelSpec(("q",), lambda n: (n,), lambda r, s: rnea(r, s["q"], None, None)),
    "coriolis_matrix": KernelSpec(
        ("q", "qd"), lambda n: (n, n), lambda r, s: _rowmajor(coriolis_matrix_expr(r, s["q"], s["qd"]))
    ),
    "forward_dynamics": KernelSpec(
        ("q", "qd", "tau"), lambda n: (n,), lambda r, s: forward_dynamics_expr(r, s["q"], s["qd"], s["tau"])
    ),
    "kinetic_energy": KernelSpec(("q", "qd"), lambda n: (), lambda r, s: kinetic_energy_expr(r, s["q"], s["qd"])),
    "potential_energy": KernelSpec(("q",), lambda n: (), lambda r, s: potential_energy_expr(r, s["q"])),
    "fk": KernelSpec(("q",), lambda n: (4, 4), lambda r, s: _rowmajor(pose_matrix(tip_pose(r, s["q"])))),
    "link_poses": KernelSpec(
        ("q",), lambda n: (n, 4, 4),
        lambda r, s: ca.vertcat(*[_rowmajor(pose_matrix(P)) for P in link_poses(r, s["q"])]),
    ),
    "jacobian": KernelSpec(("q",), lambda n: (6, n), lambda r, s: _rowmajor(tip_jacobian(r, s["q"]))),
}


def build_function(robot: Any, kernel: str) -> ca.Function:
    """The ``casadi.Function`` of one kernel, named ``rd_<kernel>``, output dense."""
    spec = KERNELS[kernel]
    s = symbols(robot.n)
    out = ca.densify(ca.reshape(spec.build(robot, s), -1, 1))
    if hasattr(ca, "cse"):
        out = ca.cse(out)
    return ca.Function(f"rd_{kernel}", [s[k] for k in spec.inputs], [out], list(spec.inputs), ["out"])
