"""Robots with elastic joints: 2N coordinates, the links ``q`` and the motors ``θ`` (after reduction).

With the rotor inertias reflected to the link side ``B_m = diag(I_m n_r²)`` (kg·m²), a diagonal
joint stiffness ``K`` (N·m/rad; N/m for prismatic joints) and an optional diagonal damping ``D``
(N·m·s/rad; N·s/m) of the transmissions, the Euler–Lagrange equations in ``(q, θ)`` are

    M(q) q̈ + c(q, q̇) + g(q) + K (q − θ) + D (q̇ − θ̇) = 0
    B_m θ̈ + K (θ − q) + D (θ̇ − q̇) + τ_f(θ̇) = τ

(``τ_f`` the friction of the robot, if it has any, on the motor side) with kinetic energy ``T = ½ q̇ᵀ M(q) q̇ + ½ θ̇ᵀ B_m θ̇`` and potential energy
``U = U_g(q) + ½ (q − θ)ᵀ K (q − θ)``: the motor torques ``τ`` (N inputs, already through the
gears) do work on ``θ`` only, nothing acts on ``q`` directly (the "simplified" model: the
gyroscopic coupling of the spinning rotors with the links is neglected).

References
----------
A. De Luca, *Robotics 2: Dynamic model of robots*, Sapienza University of Rome, the slides
"Including joint elasticity" and "Dynamic model of robots with elastic joints".
M. W. Spong, "Modeling and control of elastic joint robots", *J. Dyn. Syst. Meas. Control* 109
(1987) 310–319.
"""

from __future__ import annotations

import dataclasses
import hashlib
from dataclasses import dataclass
from typing import Any, Sequence

import numpy as np

from robodyn.errors import DescriptionError
from robodyn.model.protocol import dynamics_of
from robodyn.model.robot import Robot, real_array

__all__ = ["ElasticJointRobot"]


def _diagonal(value: Any, n: int, where: str, what: str, unit: str, *, strict: bool) -> np.ndarray:
    """A read-only ``(n,)`` float64 copy of a scalar or per-joint ``value``, checked finite and
    ``> 0`` (``strict``) or ``>= 0``."""
    a = real_array(value, f"{where}: {what} must be real numbers")
    if a.ndim == 0:
        a = np.full(n, float(a))
    if a.shape != (n,):
        raise DescriptionError(
            f"{where}: {what} must be a scalar or have shape ({n},) (one per joint), got shape {a.shape}"
        )
    if not np.all(np.isfinite(a)):
        raise DescriptionError(f"{where}: {what} must be finite, got {a.tolist()}")
    if strict and not np.all(a > 0.0):
        raise DescriptionError(f"{where}: {what} must be > 0 ({unit}), got {a.tolist()}")
    if not strict and not np.all(a >= 0.0):
        raise DescriptionError(f"{where}: {what} must be >= 0 ({unit}), got {a.tolist()}")
    a.setflags(write=False)
    return a


@dataclass(frozen=True, eq=False)
class ElasticJointRobot:
    """An immutable robot with elastic joints: ``n = 2N`` coordinates ``(q, θ)``, N motor torques.

    Parameters
    ----------
    robot : Robot
        The rigid links (N joints), without motors (see Raises). Its friction
        (:meth:`robodyn.Robot.with_friction`), if any, acts on the motor side: ``τ_f(θ̇)`` on the
        θ rows (bearing and gear friction before the spring), so that :meth:`rigid_limit` is
        the robot with the same friction.
    stiffness : float or array_like, shape (N,)
        Joint stiffness ``K = diag(k_i)``, N·m/rad (revolute) or N/m (prismatic), > 0.
    motor_inertia : float or array_like, shape (N,)
        Rotor inertias reflected to the link side ``B_m = diag(I_m,i n_r,i²)``, kg·m² (kg for a
        prismatic joint's actuator expressed along the joint), > 0.
    damping : float or array_like, shape (N,), optional
        Transmission damping ``D = diag(d_i)``, N·m·s/rad or N·s/m, ≥ 0; ``None``: no damping
        (stored as zeros).
    name : str, optional
        Default ``"<robot name>_elastic"``.

    Attributes
    ----------
    n : int
        ``2N`` coordinates, named :attr:`coordinates` ``q1 … qN, theta1 … thetaN``.
    inputs : tuple of str
        The N motor torques ``tau1 … tauN`` (N·m or N), acting on the θ rows.
    state_layout : tuple
        ``(("q", 2N), ("qd", 2N))``: ``x = (q, θ, q̇, θ̇)``.

    Raises
    ------
    DescriptionError
        ``robot`` is not a :class:`robodyn.Robot`; it has motors (their rotor inertia would be
        counted twice: give it as ``motor_inertia``, ``I_m n_r²``); it has LuGre friction (its
        states on elastic joints are not implemented: refused rather than ignored); ``stiffness``, ``motor_inertia`` or ``damping`` has the wrong shape, is not
        finite, or is not > 0 (≥ 0 for the damping).

    Notes
    -----
    The model's equations, energies and kernels: see the module docstring and
    :func:`robodyn.dynamics` (an :class:`robodyn.kernels.dynamics.ElasticDynamics`).

    Examples
    --------
    >>> import robodyn as rd
    >>> e = rd.ElasticJointRobot(rd.models.planar_2r(), [100.0, 80.0], [0.05, 0.05])
    >>> e.n, e.inputs
    (4, ('tau1', 'tau2'))
    """

    robot: Robot
    stiffness: Any
    motor_inertia: Any
    damping: Any = None
    name: str | None = None

    def __post_init__(self) -> None:
        robot = self.robot
        if not isinstance(robot, Robot):
            raise DescriptionError(
                f"ElasticJointRobot: robot must be a robodyn.Robot, got {type(robot).__name__}"
            )
        where = f"elastic robot {robot.name!r}"
        if robot.motors is not None:
            raise DescriptionError(
                f"{where}: the robot already has motors; give their inertia as motor_inertia "
                "(B_m = I_m n_r², kg·m²) on the robot without motors"
            )
        if robot.friction is not None and robot.friction.model != "static":
            raise DescriptionError(
                f"{where}: {robot.friction.model} friction (internal bristle states) on elastic joints "
                "is not implemented; use static friction (viscous, coulomb, static, stribeck_velocity)"
            )
        n = robot.n
        object.__setattr__(self, "stiffness", _diagonal(
            self.stiffness, n, where, "stiffness", "N·m/rad or N/m", strict=True))
        object.__setattr__(self, "motor_inertia", _diagonal(
            self.motor_inertia, n, where, "motor_inertia", "kg·m²", strict=True))
        object.__setattr__(self, "damping", _diagonal(
            0.0 if self.damping is None else self.damping, n, where, "damping", "N·m·s/rad or N·s/m",
            strict=False))
        name = f"{robot.name}_elastic" if self.name is None else self.name
        if not isinstance(name, str):
            raise DescriptionError(f"{where}: name must be a string, got {type(name).__name__}")
        object.__setattr__(self, "name", name)

    # ------------------------------------------------------------------ model protocol
    @property
    def n_links(self) -> int:
        """N, the number of elastic joints (links, motors and inputs each)."""
        return self.robot.n

    @property
    def n(self) -> int:
        """2N generalized coordinates (model protocol)."""
        return 2 * self.robot.n

    @property
    def coordinates(self) -> tuple[str, ...]:
        """``q1 … qN`` (links), then ``theta1 … thetaN`` (motors after the reduction)."""
        N = self.robot.n
        return tuple(f"q{i + 1}" for i in range(N)) + tuple(f"theta{i + 1}" for i in range(N))

    @property
    def inputs(self) -> tuple[str, ...]:
        """``tau1 … tauN``, the motor torques after the reduction, doing work on θ."""
        return tuple(f"tau{i + 1}" for i in range(self.robot.n))

    @property
    def state_layout(self) -> tuple[tuple[str, int], ...]:
        """``x = (q, θ, q̇, θ̇)``: ``(("q", 2N), ("qd", 2N))`` (model protocol)."""
        return (("q", self.n), ("qd", self.n))

    @property
    def has_damping(self) -> bool:
        """Whether any ``d_i > 0``."""
        return bool(np.any(self.damping > 0.0))

    def fingerprint(self) -> str:
        """SHA-256 of the robot's fingerprint, K, B_m and D: the kernel cache key."""
        h = hashlib.sha256(b"elastic\0" + self.robot.fingerprint().encode())
        for a in (self.stiffness, self.motor_inertia, self.damping):
            h.update(np.ascontiguousarray(a, dtype=np.float64).tobytes())
        return h.hexdigest()

    # ------------------------------------------------------------------ derived models
    def _replace(self, **changes: Any) -> "ElasticJointRobot":
        return dataclasses.replace(self, **changes)

    def with_stiffness(self, stiffness: Sequence[float] | float) -> "ElasticJointRobot":
        """A new model with another stiffness K (N·m/rad or N/m, > 0)."""
        return self._replace(stiffness=stiffness)

    def with_motor_inertia(self, motor_inertia: Sequence[float] | float) -> "ElasticJointRobot":
        """A new model with another reflected rotor inertia B_m (kg·m², > 0)."""
        return self._replace(motor_inertia=motor_inertia)

    def with_damping(self, damping: Sequence[float] | float | None) -> "ElasticJointRobot":
        """A new model with another transmission damping D (N·m·s/rad or N·s/m, ≥ 0; None: none)."""
        return self._replace(damping=damping)

    def with_payload(self, mass: float, com: Sequence[float] = (0.0, 0.0, 0.0),
                     inertia: np.ndarray | None = None) -> "ElasticJointRobot":
        """A new model whose links carry a payload (see :meth:`robodyn.Robot.with_payload`)."""
        return self._replace(robot=self.robot.with_payload(mass, com, inertia))

    def with_gravity(self, gravity: Sequence[float]) -> "ElasticJointRobot":
        """A new model with another gravity vector (m/s², base frame)."""
        return self._replace(robot=self.robot.with_gravity(gravity))

    def rigid_limit(self) -> Robot:
        """The rigid robot that this model tends to as K → ∞: the links with the motor inertia
        added, ``robot.with_motors(B_m, 1)`` (so ``M(q) + B_m``; N coordinates, N inputs), and
        the robot's friction if it has any."""
        return self.robot.with_motors(self.motor_inertia, np.ones(self.robot.n))

    # ------------------------------------------------------------------ uses
    def dynamics(self, **options: Any) -> Any:
        """The numeric dynamics of the 2N model (same as :func:`robodyn.dynamics`)."""
        return dynamics_of(self, **options)

    def summary(self) -> str:
        """A multi-line summary: the links' robot, then K, B_m and D per joint."""
        from robodyn.model.summary import _shown  # names come from files: shown escaped

        r = self.robot
        lines = [
            f"{_shown(self.name)}: elastic-joint robot, N = {r.n} joints, n = {self.n} coordinates "
            f"(q links, θ motors), {r.n} motor torque inputs",
            f"{'joint':<12} {'type':<4} {'K':>12} {'B_m':>12} {'D':>12}",
        ]
        for j, k, b, d in zip(r.joints, self.stiffness, self.motor_inertia, self.damping):
            lines.append(f"{_shown(j.name):<12} {j.type:<4} {k:>12.6g} {b:>12.6g} {d:>12.6g}")
        lines.append("units: K N·m/rad (N/m prismatic), B_m kg·m², D N·m·s/rad (N·s/m prismatic)")
        if r.friction is not None:
            lines.append("friction: the links' friction below acts on the motor side, τ_f(θ̇)")
        lines.append("links:")
        lines += ["  " + line for line in r.summary().splitlines()]
        return "\n".join(lines)

    def _repr_html_(self) -> str:
        """A notebook shows the summary (names escaped)."""
        import html

        return f"<pre>{html.escape(self.summary())}</pre>"

    def __repr__(self) -> str:
        return f"ElasticJointRobot(name={self.name!r}, N={self.robot.n}, n={self.n})"
