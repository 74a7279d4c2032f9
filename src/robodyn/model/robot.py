"""The immutable :class:`Robot`: a serial chain of rigid bodies joined by 1-DoF joints.

Internal representation (used by every algorithm; descriptions are converted to it once):

* ``F_0`` is the base frame; ``F_i`` is the frame of body *i*, rigidly attached to the
  moving side of joint *i*.
* The pose of ``F_i`` in ``F_{i-1}`` is ``T_i(q_i) = placement_i @ motion(axis_i, q_i)``,
  where ``placement_i`` (4x4) is constant and ``motion`` is a rotation by ``q_i`` about the
  unit ``axis_i`` (revolute, ``"R"``) or a translation by ``q_i`` along it (prismatic, ``"P"``),
  the axis given in ``F_i`` (equivalently in the placed joint frame).
* Body *i* has mass ``m_i``, centre of mass ``com_i`` in ``F_i`` and inertia tensor ``inertia_i``
  about the centre of mass, in the axes of ``F_i``.
* ``link_frames[i]`` is the pose, in ``F_i``, of the frame the user knows as link *i* (the DH
  frame *i* for a standard-DH robot; the identity for modified DH and URDF).
* ``T_tip`` is the pose of the end effector in ``F_n``.

Nothing in a :class:`Robot` changes after construction; ``with_*`` methods return new robots.
"""

from __future__ import annotations

import contextlib
import contextvars
import dataclasses
import math
import warnings
from dataclasses import dataclass
from typing import Any, NamedTuple, Sequence

import numpy as np

from robodyn.description.dh import read_dh
from robodyn.description.records import Body, Joint, LockedJoint, RobotData, RobotRecord, frozen_array
from robodyn.description.urdf import read_urdf
from robodyn.description.validate import quiet_validation
from robodyn.description.yamlfile import read_yaml
from robodyn.model.checks import singular_mass_joints
from robodyn.model.protocol import dynamics_of
from robodyn.model.summary import summary
from robodyn.model.validate import validate_robot
from robodyn.errors import DescriptionError, DescriptionWarning, short_repr, user_stacklevel

__all__ = ["Joint", "Body", "Limits", "Motors", "Friction", "LockedJoint", "Robot", "FRICTION_MODELS"]

#: the friction models of :meth:`Robot.with_friction`
FRICTION_MODELS = ("static", "lugre")

_INF = math.inf

#: inside ``Robot.replace``: the singular-mass message of the source robot (not repeated)
_quiet_singular: contextvars.ContextVar[str | None] = contextvars.ContextVar("robodyn_singular", default=None)


def real_array(value: Any, refusal: str) -> np.ndarray:
    """``value`` as a float64 array, or ``DescriptionError(f"{refusal}, got {value}")`` for
    complex numbers (NumPy would drop their imaginary part), text and what NumPy cannot convert."""
    if np.iscomplexobj(value) or isinstance(value, (str, bytes)):
        raise DescriptionError(f"{refusal}, got {short_repr(value)}")
    try:
        return np.array(value, dtype=np.float64)
    except (TypeError, ValueError):
        raise DescriptionError(f"{refusal}, got {short_repr(value)}") from None


def _per_joint(value: Any, n: int, what: str) -> np.ndarray:
    """One number per joint (a scalar is repeated), float64; the values are checked by
    :func:`robodyn.description.validate.validate_robot` when the robot is built."""
    arr = real_array(value, f"{what}: expected a number or {n} numbers")
    if arr.ndim == 0:
        arr = np.full(n, float(arr))
    if arr.shape != (n,):
        raise DescriptionError(f"{what}: expected a number or {n} numbers (one per joint), got shape {arr.shape}")
    return arr


def _coulomb_levels(value: Any, n: int, what: str) -> np.ndarray:
    """Coulomb levels ``(n, 2)`` (q̇ > 0, q̇ < 0) from one number, ``(n,)`` or ``(n, 2)``."""
    arr = real_array(value, f"{what}: expected a number, {n} numbers or {n} pairs")
    if arr.ndim == 0:
        arr = np.full(n, float(arr))
    if arr.shape == (n,):
        arr = np.stack([arr, arr], axis=1)
    if arr.shape != (n, 2):
        raise DescriptionError(
            f"{what}: expected a number, {n} numbers or {n} pairs (F_C+, F_C-), got shape {arr.shape}")
    return arr


def _freeze_fields(obj: Any, names: tuple[str, ...], what: str) -> None:
    """Replace array fields of a frozen dataclass by read-only float64 copies."""
    for f in names:
        v = getattr(obj, f)
        arr = real_array(v, f"{what} {f}: expected real numbers")
        arr.setflags(write=False)
        object.__setattr__(obj, f, arr)


class Limits(NamedTuple):
    """Joint limits, each ``(n,)``; ``inf`` (or ``-inf``) where unbounded."""

    q_min: np.ndarray
    q_max: np.ndarray
    qd_max: np.ndarray
    tau_max: np.ndarray


@dataclass(frozen=True, eq=False)
class Motors:
    """Motors on the joints: rotor inertias ``I_m`` (kg·m²), reduction ratios ``n_r`` and the
    transmission coupling matrix ``Γ`` (``θ_m = Γ q``; diagonal ``diag(n_r)`` when uncoupled).

    ``model`` is ``"simplified"`` (the lecture's assumption: only the rotors' spin about their
    own axes counts, a constant ``B_m = Γᵀ diag(I_m) Γ`` added to ``M``) or ``"complete"``:
    rotor *i* is a rigid body carried by link *i − 1* (the base for *i = 1*) with mass
    ``rotor_mass[i]`` (kg), axial inertia ``inertia[i]`` and transverse inertia
    ``rotor_transverse_inertia[i]`` (kg·m², about its centre of mass), its centre of mass at the
    origin of ``rotor_frames[i]`` (4×4 pose in the frame ``F_{i-1}`` of the carrying body) and
    spinning about that frame's z axis at the carrier's angular velocity plus ``θ̇_m,i``. The
    three rotor fields are ``None`` for the simplified model.
    """

    inertia: np.ndarray
    ratio: np.ndarray
    coupling: np.ndarray
    model: str = "simplified"
    rotor_mass: np.ndarray | None = None
    rotor_transverse_inertia: np.ndarray | None = None
    rotor_frames: np.ndarray | None = None

    def __post_init__(self) -> None:
        _freeze_fields(self, ("inertia", "ratio", "coupling"), "motors:")
        if not isinstance(self.model, str):
            raise DescriptionError(f"motors: model: expected 'simplified' or 'complete', got {short_repr(self.model)}")
        present = tuple(f for f in ("rotor_mass", "rotor_transverse_inertia", "rotor_frames")
                        if getattr(self, f) is not None)
        _freeze_fields(self, present, "motors:")

    @property
    def reflected_inertia(self) -> np.ndarray:
        """``B_m = Γᵀ diag(I_m) Γ`` (n, n), the motor inertia seen at the joints (the whole rotor
        contribution in the simplified model, its spin part in the complete one)."""
        return self.coupling.T @ np.diag(self.inertia) @ self.coupling


def _default_rotor_frame(placement: np.ndarray, axis: np.ndarray) -> np.ndarray:
    """The pose, in the carrying body's frame, of a rotor at the joint's origin spinning about
    the joint's axis: the joint placement, turned so that its z axis is the joint axis (the
    placement itself when the axis is z, as for every DH joint)."""
    a = np.asarray(axis, dtype=float)
    if np.array_equal(a, (0.0, 0.0, 1.0)):
        R = np.eye(3)
    elif np.array_equal(a, (0.0, 0.0, -1.0)):
        R = np.diag([1.0, -1.0, -1.0])
    else:  # the smallest rotation taking z onto a (Rodrigues)
        v = np.cross((0.0, 0.0, 1.0), a)
        K = np.array([[0.0, -v[2], v[1]], [v[2], 0.0, -v[0]], [-v[1], v[0], 0.0]])
        R = np.eye(3) + K + K @ K / (1.0 + a[2])
    T = np.eye(4)
    T[:3, :3] = R
    return np.asarray(placement, dtype=float) @ T


@dataclass(frozen=True, eq=False)
class Friction:
    """Joint friction coefficients, each ``(n,)`` (zero where absent).

    ``viscous`` F_V (N·m·s/rad), ``coulomb`` ``(n, 2)``: the levels F_C+ (q̇ > 0) and F_C−
    (q̇ < 0) (N·m, magnitudes; equal for symmetric friction), Stribeck: ``static`` F_S (N·m) and
    ``stribeck_velocity`` v_s (rad/s). ``model`` is ``"static"`` (the torque is a function of
    q̇; ``sigma0`` and ``sigma1`` are zero) or ``"lugre"`` (the dynamic LuGre model with one
    bristle state per joint: ``sigma0`` σ0 > 0, the bristle stiffness, N·m/rad or N/m, and
    ``sigma1`` σ1 > 0, the bristle damping, N·m·s/rad or N·s/m; ``viscous`` is its σ2).
    """

    viscous: np.ndarray
    coulomb: np.ndarray
    static: np.ndarray
    stribeck_velocity: np.ndarray
    sigma0: np.ndarray
    sigma1: np.ndarray
    model: str = "static"

    def __post_init__(self) -> None:
        _freeze_fields(self, ("viscous", "coulomb", "static", "stribeck_velocity", "sigma0", "sigma1"), "friction:")
        if not isinstance(self.model, str) or self.model not in FRICTION_MODELS:
            raise DescriptionError(
                f"friction: model must be one of {', '.join(map(repr, FRICTION_MODELS))}, got {short_repr(self.model)}")

    @property
    def n_z(self) -> int:
        """Internal friction states: one bristle deflection per joint for LuGre, else 0."""
        return len(self.viscous) if self.model == "lugre" else 0


@dataclass(frozen=True, eq=False)
class Robot(RobotData):
    """An immutable serial manipulator (see the module docstring for the frame conventions).

    Build one with :meth:`from_dh`, :meth:`from_urdf`, :func:`robodyn.load` or a built-in model;
    the constructor only stores and checks. Its fields are those of
    :class:`robodyn.description.records.RobotData` (the chain, frames, provenance: ``dh``,
    ``locked``, ``declared_friction``, ``strict``), plus ``motors`` and ``friction``.
    """

    motors: Motors | None = None
    friction: Friction | None = None

    def __post_init__(self) -> None:

        object.__setattr__(self, "joints", tuple(self.joints))
        object.__setattr__(self, "bodies", tuple(self.bodies))
        n = len(self.joints)
        if self.link_names is None:
            object.__setattr__(self, "link_names", tuple(f"link{i + 1}" for i in range(n)))
        else:
            object.__setattr__(self, "link_names", tuple(str(s) for s in self.link_names))
        if self.link_frames is None:
            object.__setattr__(self, "link_frames", tuple(np.eye(4) for _ in range(n)))
        object.__setattr__(
            self,
            "link_frames",
            tuple(frozen_array(T, (4, 4), f"link frame {i + 1}") for i, T in enumerate(self.link_frames)),
        )
        object.__setattr__(self, "gravity", frozen_array(self.gravity, (3,), f"robot {self.name!r} gravity"))
        object.__setattr__(self, "T_tip", frozen_array(self.T_tip, (4, 4), f"robot {self.name!r} tip frame"))
        if self.dh is not None:
            object.__setattr__(self, "dh", tuple(self.dh))
        object.__setattr__(self, "strict", bool(self.strict))
        object.__setattr__(self, "locked", tuple(self.locked))
        if self.declared_friction is not None:
            object.__setattr__(self, "declared_friction", tuple(
                (float(a), float(b)) for a, b in self.declared_friction))
            if len(self.declared_friction) != n:
                raise DescriptionError(f"robot {self.name!r}: declared_friction needs one pair per joint")
        validate_robot(self)
        singular = singular_mass_joints(self)
        object.__setattr__(self, "_singular_mass", singular)
        if singular is not None and _quiet_singular.get() != singular:
            warnings.warn(
                f"robot {self.name!r}: {singular}; M(q) is singular and forward dynamics will raise "
                "rd.NumericalError (add mass or rotor inertia, or lock the joint)",
                DescriptionWarning, stacklevel=user_stacklevel(),
            )

    # ------------------------------------------------------------------ construction
    @classmethod
    def from_dh(
        cls,
        links: Sequence[Any],
        *,
        convention: str = "standard",
        gravity: Sequence[float] = (0.0, 0.0, -9.81),
        name: str = "dh_robot",
        T_tip: np.ndarray | None = None,
        strict: bool = True,
    ) -> "Robot":
        """A robot from a Denavit–Hartenberg table of :class:`robodyn.DHLink` rows.

        Parameters
        ----------
        links : sequence of DHLink
            One row per joint, base to tip.
        convention : {"standard", "modified"}
            ``standard``: ``A_i = Rz(θ) Tz(d) Tx(a) Rx(α)``; ``modified`` (Craig):
            ``A_i = Rx(α) Tx(a) Rz(θ) Tz(d)``, row *i* holding ``a_{i-1}``, ``α_{i-1}``.
        gravity : (3,) array
            Gravity acceleration in the base frame, m/s² (any direction, zero allowed).
        name : str
            Robot name.
        T_tip : (4, 4) array, optional
            Tool frame in the last DH frame (identity by default).
        strict : bool
            ``True`` (default): refuse inertias that describe no real rigid body (not positive
            semi-definite, triangle inequality violated, zero mass with a non-zero inertia).
            ``False``: accept them (published tables often hold such rows) with one
            :class:`robodyn.DescriptionWarning` per row. NaN, infinities and negative masses
            are always errors. A massless row with zero inertia is always fine.

        Raises
        ------
        DescriptionError
            Naming the row (``"robot 'arm': link 3: field 'a' is NaN"``) and what is wrong.
        """
        return cls.from_record(read_dh(links, convention=convention, gravity=gravity, name=name, T_tip=T_tip,
                                       strict=strict))

    @classmethod
    def from_urdf(cls, path_or_xml: Any, *, base: str | None = None, tip: str | None = None,
                  lock: dict[str, float] | None = None, friction: bool = False,
                  strict: bool = True) -> "Robot":
        """A robot from a URDF file path or XML string: the chain ``base`` → ``tip``; fixed joints
        merged, other movable joints locked (parameters, errors and warnings: see
        :func:`robodyn.description.urdf.read_urdf`)."""
        return cls.from_record(read_urdf(path_or_xml, base=base, tip=tip, lock=lock, friction=friction,
                                         strict=strict))

    @classmethod
    def from_yaml(cls, path_or_text: Any, *, strict: bool = True) -> "Robot":
        """A robot from a robodyn YAML file or text (see :func:`robodyn.description.yamlfile.read_yaml`)."""
        return cls.from_record(read_yaml(path_or_text, strict=strict))

    @classmethod
    def from_record(cls, record: RobotRecord) -> "Robot":
        """The robot of a description record (what the DH, URDF and YAML readers return).

        A record the reader has checked (``record.checked``) is validated again without
        repeating the reader's warnings; its motors and friction are applied (and checked) by
        :meth:`with_motors` and :meth:`with_friction`.
        """
        fields = {f.name: getattr(record, f.name) for f in dataclasses.fields(RobotData)}
        if record.elastic is not None:  # never drop the elastic joints of a description silently
            raise DescriptionError(
                f"{record.origin or record.name}: the description has elastic joints ('elastic:'): "
                "it is an ElasticJointRobot, read it with rd.load or rd.robot_from_yaml"
            )
        try:
            with quiet_validation() if record.checked else contextlib.nullcontext():
                robot = cls(**fields)
            if record.motors is not None:
                robot = robot.with_motors(**record.motors)
            if record.friction is not None:
                robot = robot.with_friction(**record.friction)
        except DescriptionError as exc:
            origin = record.origin
            if origin is None or str(exc).startswith(f"{origin}: "):
                raise
            raise DescriptionError(f"{origin}: {exc}") from None
        return robot

    # ------------------------------------------------------------------ properties
    @property
    def n(self) -> int:
        """Number of joints."""
        return len(self.joints)

    @property
    def coordinates(self) -> tuple[str, ...]:
        """Names of the generalized coordinates: the joint names (model protocol)."""
        return self.joint_names

    @property
    def inputs(self) -> tuple[str, ...]:
        """Names of the inputs: one torque (or force) per joint (model protocol)."""
        return self.joint_names

    @property
    def state_layout(self) -> tuple[tuple[str, int], ...]:
        """The state ``x = (q, q̇)``, and ``z`` (the LuGre bristle deflections, rad or m, one per
        joint) after them for a robot with LuGre friction (model protocol)."""
        layout = (("q", self.n), ("qd", self.n))
        if self.friction is not None and self.friction.n_z:
            layout += (("z", self.friction.n_z),)
        return layout

    @property
    def joint_names(self) -> tuple[str, ...]:
        return tuple(j.name for j in self.joints)

    @property
    def joint_types(self) -> tuple[str, ...]:
        return tuple(j.type for j in self.joints)

    @property
    def masses(self) -> np.ndarray:
        """Masses of the bodies, kg, ``(n,)``."""
        return np.array([b.mass for b in self.bodies])

    @property
    def limits(self) -> Limits:
        def col(f: str) -> np.ndarray:
            a = np.array([getattr(j, f) for j in self.joints], dtype=float)
            a.setflags(write=False)
            return a

        return Limits(col("q_min"), col("q_max"), col("qd_max"), col("tau_max"))

    # ------------------------------------------------------------------ derived robots
    def replace(self, **changes: Any) -> "Robot":
        """A copy with some fields changed (validated again; warnings already given for this
        robot are not repeated)."""
        token = _quiet_singular.set(getattr(self, "_singular_mass", None))
        try:
            with quiet_validation():
                return dataclasses.replace(self, **changes)
        finally:
            _quiet_singular.reset(token)

    def with_payload(
        self,
        mass: float,
        com: Sequence[float] = (0.0, 0.0, 0.0),
        inertia: np.ndarray | None = None,
    ) -> "Robot":
        """A new robot with a payload rigidly added to the last link.

        Parameters
        ----------
        mass : float
            Payload mass, kg (> 0).
        com : (3,) array
            Payload centre of mass in the end-effector (tip) frame, m.
        inertia : (3, 3) array, optional
            Payload inertia about its centre of mass, tip-frame axes, kg·m² (zero: a point mass).
        """
        try:
            mass = float(mass)
        except (TypeError, ValueError):
            raise DescriptionError(f"payload mass: must be a positive finite number, got {mass!r}") from None
        if not (math.isfinite(mass) and mass > 0.0):
            raise DescriptionError(f"payload mass: must be a positive finite number, got {mass!r}")
        inertia = np.zeros((3, 3)) if inertia is None else inertia
        payload = Body(mass, com, inertia).transformed(np.asarray(self.T_tip))
        bodies = list(self.bodies)
        bodies[-1] = bodies[-1].combined(payload)
        return self.replace(bodies=tuple(bodies))  # robot.dh stays: the geometry's provenance

    def with_gravity(self, gravity: Sequence[float]) -> "Robot":
        """A new robot with another gravity vector (m/s², base frame)."""
        return self.replace(gravity=np.asarray(gravity, dtype=float))

    def with_motors(
        self,
        inertia: Sequence[float],
        ratio: Sequence[float],
        *,
        coupling: np.ndarray | None = None,
        model: str = "simplified",
        rotor_mass: Sequence[float] | float | None = None,
        rotor_transverse_inertia: Sequence[float] | float | None = None,
        rotor_frames: Sequence[np.ndarray] | np.ndarray | None = None,
    ) -> "Robot":
        """A new robot with motors (rotor *i* drives joint *i* through the transmission).

        Parameters
        ----------
        inertia : float or (n,) array
            Rotor inertias ``I_m`` about their spin axes, kg·m² (≥ 0).
        ratio : float or (n,) array
            Reduction ratios ``n_r`` (non-zero; a negative ratio reverses the motor):
            rad/rad for R joints, rad/m for P joints (a screw).
        coupling : (n, n) array, optional
            Transmission matrix ``Γ``, ``θ_m = Γ q`` (non-singular; default ``diag(n_r)``).
        model : {"simplified", "complete"}
            ``"simplified"`` (default, the lecture's assumption): only the rotors' spin counts,
            ``M(q) + Γᵀ diag(I_m) Γ``, nothing in ``c`` or ``g``. ``"complete"``: each rotor is
            a rigid body carried by link *i − 1* (the base for *i = 1*), its angular velocity
            the carrier's plus ``θ̇_m,i`` about its axis, so that the gyroscopic couplings
            appear in ``M(q)`` and ``c(q, q̇)`` and the rotor masses in ``M`` and ``g(q)``. The
            link masses are then those of the links without their rotors.
        rotor_mass : float or (n,) array, optional
            Rotor masses, kg (≥ 0; default 0). Complete model only.
        rotor_transverse_inertia : float or (n,) array, optional
            Rotor inertias about any axis through the rotor's centre of mass normal to its spin
            axis, kg·m² (≥ 0; default 0; a real rotor has ``I_m ≤ 2 I_t``, equal for a thin
            disc). Complete model only.
        rotor_frames : (n, 4, 4) array, optional
            Pose of each rotor in the frame of its carrying body: the base frame for rotor 1,
            the body frame ``F_{i-1}`` of the module docstring for the others (the link frame
            for URDF and modified-DH robots; ``link_frames[i-2]`` is the link frame in it for
            standard DH); origin at the rotor's centre of mass, z axis the spin axis,
            translation in m. Default: at joint *i*'s origin spinning about joint *i*'s axis
            (the joint placement). Complete model only.

        Raises
        ------
        DescriptionError
            Negative inertias or masses, zero ratios, a singular ``Γ``, a rotor frame that is
            not a proper transform, an unknown ``model``, or a rotor option given with the
            simplified model (which could not use it).
        """
        n = self.n
        where = f"robot {self.name!r}"
        I_m = _per_joint(inertia, n, f"{where}: motor inertia")
        n_r = _per_joint(ratio, n, f"{where}: motor ratio")
        G = np.diag(n_r) if coupling is None else coupling
        G = frozen_array(G, (n, n), f"{where}: motor coupling")
        if model == "simplified":
            given = [nm for nm, v in (("rotor_mass", rotor_mass), ("rotor_transverse_inertia", rotor_transverse_inertia),
                                      ("rotor_frames", rotor_frames)) if v is not None]
            if given:
                raise DescriptionError(
                    f"{where}: motors: {', '.join(given)} only enter the complete rotor model; pass "
                    "model='complete' (the simplified model keeps only the rotors' spin inertia)")
            return self.replace(motors=Motors(I_m, n_r, G))
        if model != "complete":
            raise DescriptionError(
                f"{where}: motors: model must be 'simplified' or 'complete', got {short_repr(model)}")
        m_r = _per_joint(0.0 if rotor_mass is None else rotor_mass, n, f"{where}: motors rotor_mass")
        I_t = _per_joint(0.0 if rotor_transverse_inertia is None else rotor_transverse_inertia, n,
                         f"{where}: motors rotor_transverse_inertia")
        if rotor_frames is None:
            frames = np.array([_default_rotor_frame(j.placement, j.axis) for j in self.joints])
        else:
            if isinstance(rotor_frames, (str, bytes)) or np.iscomplexobj(rotor_frames):
                raise DescriptionError(f"{where}: motors rotor_frames: expected {n} 4x4 transforms, "
                                       f"got {short_repr(rotor_frames)}")
            try:
                frames = np.array(rotor_frames, dtype=np.float64)
            except (TypeError, ValueError):
                raise DescriptionError(f"{where}: motors rotor_frames: expected {n} 4x4 transforms, "
                                       f"got {short_repr(rotor_frames)}") from None
            if frames.shape != (n, 4, 4):
                raise DescriptionError(
                    f"{where}: motors rotor_frames: expected {n} 4x4 transforms (one per joint), got shape {frames.shape}")
        return self.replace(motors=Motors(I_m, n_r, G, "complete", m_r, I_t, frames))

    def with_friction(
        self,
        *,
        viscous: Sequence[float] | float | None = None,
        coulomb: Sequence[float] | float | None = None,
        static: Sequence[float] | float | None = None,
        stribeck_velocity: Sequence[float] | float | None = None,
        model: str = "static",
        sigma0: Sequence[float] | float | None = None,
        sigma1: Sequence[float] | float | None = None,
    ) -> "Robot":
        """A new robot with joint friction (coefficients per joint or one for all), link side.

        Parameters
        ----------
        viscous : float or (n,) array
            F_V ≥ 0, N·m·s/rad (R) or N·s/m (P); σ2 of the LuGre model.
        coulomb : float, (n,) or (n, 2) array
            Coulomb levels ≥ 0, N·m or N: one per joint, or ``(F_C+, F_C−)`` per joint, the
            magnitudes for q̇ > 0 and q̇ < 0 (asymmetric friction, as the Robotics Toolbox's
            ``Tc``). The friction torque is ``+F_C+`` for q̇ > 0 and ``−F_C−`` for q̇ < 0, by the
            sign of the *joint* velocity. Motor-side data convert as ``F_V = n_r² B`` and
            ``F_C± = |n_r| |T_c±|``: the absolute value of the gear ratio, also for negative
            ratios (the PUMA 560's joints 1 and 3), as the toolbox does. LuGre: one level
            F_C > 0 per joint (symmetric).
        static : float or (n,) array
            F_S, the Stribeck level at rest, N·m or N (0: no Stribeck part; else ≥ both Coulomb
            levels). LuGre: F_S ≥ F_C, default F_C (no Stribeck peak).
        stribeck_velocity : float or (n,) array
            v_s > 0, rad/s or m/s (default 1).
        model : {"static", "lugre"}
            ``"static"`` (default): the torque is a function of q̇,
            ``F_V q̇ + (F_C + (F_S − F_C) e^{−(q̇/v_s)²}) sgn(q̇)``. ``"lugre"``: the LuGre model
            of Canudas de Wit et al. (1995), one bristle deflection ``z_i`` (rad or m) per
            joint, ``ż = q̇ − σ0 |q̇| z / g(q̇)``, ``g(q̇) = F_C + (F_S − F_C) e^{−(q̇/v_s)²}``,
            torque ``σ0 z + σ1 ż + σ2 q̇`` with σ2 = ``viscous``; ``z`` joins the state.
        sigma0 : float or (n,) array
            LuGre only (required): bristle stiffness σ0 > 0, N·m/rad or N/m.
        sigma1 : float or (n,) array
            LuGre only (required): bristle damping σ1 > 0, N·m·s/rad or N·s/m (σ1 = 0, undamped
            bristles, is refused as in the 1995 paper, whose model has σ1 > 0).

        Raises
        ------
        DescriptionError
            For negative or non-finite coefficients, a static level below a Coulomb level, an
            unknown ``model``, ``sigma0``/``sigma1`` with ``model="static"`` (refused rather
            than ignored), and for LuGre: ``sigma0``/``sigma1`` missing or not positive, a
            Coulomb level that is not positive or not symmetric (g(q̇) must be > 0).
        """
        n = self.n
        where = f"robot {self.name!r}: friction"
        if not isinstance(model, str) or model not in FRICTION_MODELS:
            raise DescriptionError(
                f"{where}: model must be one of {', '.join(map(repr, FRICTION_MODELS))}, got {short_repr(model)}")
        if model == "static":
            given = [nm for nm, v in (("sigma0", sigma0), ("sigma1", sigma1)) if v is not None]
            if given:
                raise DescriptionError(
                    f"{where}: {' and '.join(given)} {'is a parameter' if len(given) == 1 else 'are parameters'} "
                    "of the LuGre model; pass model='lugre' (the static model would ignore "
                    f"{'it' if len(given) == 1 else 'them'})")
        else:
            missing = [nm for nm, v in (("sigma0", sigma0), ("sigma1", sigma1), ("coulomb", coulomb)) if v is None]
            if missing:
                raise DescriptionError(f"{where}: the LuGre model needs {', '.join(missing)} (no default)")

        def vec(v: Any, what: str, default: float = 0.0) -> np.ndarray:
            return _per_joint(default if v is None else v, n, f"{where} {what}")

        levels = _coulomb_levels(0.0 if coulomb is None else coulomb, n, f"{where} coulomb")
        if model == "lugre" and static is None:
            static = levels[:, 0]  # g(q̇) = F_C: no Stribeck peak
        fr = Friction(
            vec(viscous, "viscous"),
            levels,
            vec(static, "static"),
            vec(stribeck_velocity, "stribeck_velocity", 1.0),
            vec(sigma0, "sigma0"),
            vec(sigma1, "sigma1"),
            model,
        )
        return self.replace(friction=fr)

    def fingerprint(self) -> str:
        """SHA-256 of everything that enters the dynamics (not names): the kernel cache key."""
        import hashlib

        h = hashlib.sha256()

        def add(*arrays: Any) -> None:
            for a in arrays:
                h.update(np.ascontiguousarray(np.asarray(a, dtype=np.float64)).tobytes())

        for j, b in zip(self.joints, self.bodies):
            h.update(j.type.encode())
            add(j.axis, j.placement, [b.mass], b.com, b.inertia)
        add(self.gravity, self.T_tip, *self.link_frames)
        if self.motors is not None:
            h.update(b"motors")
            add(self.motors.inertia, self.motors.ratio, self.motors.coupling)
            if self.motors.model == "complete":  # the simplified model's key stays as it was
                h.update(b"rotors:complete")
                add(self.motors.rotor_mass, self.motors.rotor_transverse_inertia, self.motors.rotor_frames)
        if self.friction is not None:
            h.update(b"friction")
            fr = self.friction
            add(fr.viscous, fr.coulomb, fr.static, fr.stribeck_velocity, fr.sigma0, fr.sigma1)
            if fr.model != "static":  # static friction keeps the cache keys it always had
                h.update(b"model=" + fr.model.encode())
        return h.hexdigest()

    # ------------------------------------------------------------------ uses
    def dynamics(self, **options: Any) -> Any:
        """The compiled dynamics of this robot (same as :func:`robodyn.dynamics`)."""
        return dynamics_of(self, **options)

    def summary(self) -> str:
        """A human-readable multi-line summary: joints, types, limits, masses."""
        return summary(self)

    def _repr_html_(self) -> str:
        """A notebook shows the summary (names escaped)."""
        import html

        return f"<pre>{html.escape(self.summary())}</pre>"

    def __repr__(self) -> str:
        return f"Robot(name={self.name!r}, n={self.n}, joint_types={''.join(self.joint_types)!r})"
