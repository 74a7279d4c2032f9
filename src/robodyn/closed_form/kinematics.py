"""Symbolic kinematics of a serial :class:`robodyn.Robot`, with its dynamic parameters as symbols.

Naming of the symbols (``params="symbolic"``), chosen so that the textbook forms appear:

* ``m{i}``: mass of link *i*; ``g0``: magnitude of gravity (its direction stays numeric).
* DH robots: the geometry and its names come from ``robot.dh`` (the description's table):
  ``l{i}`` for a nonzero DH length ``a`` of row *i* (standard convention; in the modified
  convention row *i* holds ``a_{i-1}``, named ``l{i-1}``), ``d{i}`` for a nonzero constant DH
  offset ``d`` of a revolute joint. Twists, constant angles and joint offsets stay numeric,
  exact (``pi/2``). The inertial parameters are the model's, ``robot.bodies``, expressed in
  the DH frames: they equal the rows' ``mass``, ``com``, ``inertia`` unless the model changed
  them (``with_payload``), and then the names stay the same (``lc2``, ``I2``) with the model's
  numbers.
* centre of mass of link *i*: ``lc{i}`` is the distance of the CoM from joint *i* along the
  link's x axis (standard DH: ``com = (lc_i - l_i, 0, 0)`` in DH frame *i*, which sits at the
  distal end of the link; modified DH: ``com = (lc_i, 0, 0)``); other nonzero components are
  ``c{i}x``, ``c{i}y``, ``c{i}z``.
* inertia about the CoM, in the axes of the link frame: ``I{i}xx``, ``I{i}xy``, ... for the
  nonzero entries; for a planar robot (all revolute joint axes parallel, prismatic joints
  allowed) the ``zz`` moment of each link whose frame z axis is parallel to those axes is
  written ``I{i}``, as in the textbooks.
* motors (``robot.with_motors``, uncoupled): ``Bm{i} = I_m n_r²`` on the diagonal of M (the
  simplified rotor model; the complete one, ``model="complete"``, is refused with a
  ``ModelTypeError`` rather than replaced by the simplified one).
* non-DH robots (URDF, general chains): masses, CoM components ``c{i}x, ...`` and inertia
  entries are symbols; placements and axes are numeric, exact (``sympy.nsimplify``).

With ``params="numeric"`` every value is the robot's number as an exact rational (the
shortest decimal of the float), so that cancellations stay exact.
"""

from __future__ import annotations

import math
import warnings
from dataclasses import dataclass, field
from typing import Any

import numpy as np
import sympy as sp

from robodyn.closed_form._errors import ClosedFormArgumentError, ModelTypeError

__all__ = ["SymBody", "SymChain", "exact", "exact_angle", "chain_from_robot", "joint_symbols",
           "rot_x", "rot_z", "trans", "dh_inertials", "find_parameter"]


def exact(x: float) -> sp.Expr:
    """The float ``x`` as an exact rational (its shortest decimal representation)."""
    x = float(x)
    if x == 0.0:
        return sp.S.Zero
    if x == round(x) and abs(x) < 1e15:
        return sp.Integer(int(round(x)))
    return sp.Rational(repr(x))


def exact_angle(x: float) -> sp.Expr:
    """An angle as an exact multiple of π when it is one (denominator ≤ 24), else :func:`exact`."""
    x = float(x)
    if abs(x) < 1e-15:
        return sp.S.Zero
    r = sp.Rational(x / math.pi).limit_denominator(24)
    if abs(float(r) * math.pi - x) < 1e-12:
        return r * sp.pi
    return exact(x)


def exact_unit(x: float) -> sp.Expr:
    """A direction cosine or rotation entry as an exact number (``sqrt(2)/2`` when it is one)."""
    x = float(x)
    if abs(x) < 1e-14:
        return sp.S.Zero
    for cand in (sp.S.One, sp.sqrt(2) / 2, sp.sqrt(3) / 2, sp.Rational(1, 2)):
        if abs(abs(x) - float(cand)) < 1e-12:
            return cand if x > 0 else -cand
    return exact(x)


def find_parameter(k: Any, params: Any, where: str, error: type = ClosedFormArgumentError) -> sp.Symbol:
    """The symbol of ``params`` that ``k`` (a symbol, or a symbol's name) stands for.

    Raises
    ------
    error
        ``"<where>: unknown parameter 'x' (parameters: m1, ...)"`` when there is none.
    """
    if isinstance(k, sp.Symbol) and k in params:
        return k
    key = k.name if isinstance(k, sp.Symbol) else k
    for s in params:
        if isinstance(key, str) and s.name == key:
            return s
    known = ", ".join(map(str, params)) or "none"
    raise error(f"{where}: unknown parameter {str(key)!r} (parameters: {known})")


def joint_symbols(n: int) -> tuple[tuple[sp.Symbol, ...], tuple[sp.Symbol, ...], tuple[sp.Symbol, ...]]:
    """``q1..qn``, ``qd1..qdn``, ``qdd1..qddn`` (real SymPy symbols)."""
    q = sp.symbols(f"q1:{n + 1}", real=True)
    qd = sp.symbols(f"qd1:{n + 1}", real=True)
    qdd = sp.symbols(f"qdd1:{n + 1}", real=True)
    return tuple(q), tuple(qd), tuple(qdd)


@dataclass
class SymBody:
    """One rigid body in symbols.

    ``com`` (3x1) is the CoM in the base frame as a function of q; ``omega_J`` (3xn) the
    angular-velocity Jacobian in the base frame (ω = omega_J q̇); ``R`` (3x3) the rotation of
    the body axes in the base frame (None: ``inertia`` is already in base axes, e.g. planar);
    ``inertia`` (3x3) about the CoM; ``origin`` (3x1) a point of the body on its joint axis and
    ``axis`` (3x1) the joint axis, both in the base frame (for Newton–Euler).
    """

    mass: sp.Expr
    com: sp.Matrix
    omega_J: sp.Matrix
    inertia: sp.Matrix
    R: sp.Matrix | None = None
    origin: sp.Matrix | None = None
    axis: sp.Matrix | None = None
    joint_type: str | None = None
    name: str = ""
    frame_origin: sp.Matrix | None = None  # origin of the body axes (link frame), base frame


@dataclass
class SymChain:
    """Symbolic bodies plus everything a derivation needs."""

    name: str
    q: tuple[sp.Symbol, ...]
    qd: tuple[sp.Symbol, ...]
    bodies: list[SymBody]
    gravity: sp.Matrix  # 3x1, base frame
    params: dict[sp.Symbol, float] = field(default_factory=dict)  # symbol -> value
    masses: list[sp.Expr] = field(default_factory=list)
    latex_names: dict[sp.Symbol, str] = field(default_factory=dict)
    nonzero: set = field(default_factory=set)  # symbols assumed nonzero (masses, lengths, g0)
    extra_M: sp.Matrix | None = None  # constant additions (motors)
    joint_types: tuple[str, ...] | None = None
    serial: bool = False
    extra_U: sp.Expr = sp.S.Zero  # additional potential energy (springs, ...)


class _Params:
    def __init__(self, symbolic: bool):
        self.symbolic = symbolic
        self.values: dict[sp.Symbol, float] = {}
        self.latex: dict[sp.Symbol, str] = {}
        self.nonzero: set = set()

    def get(self, name: str, value: float, latex: str, *, nonzero: bool = False) -> sp.Expr:
        if not self.symbolic:
            return exact(value)
        s = sp.Symbol(name, real=True)
        self.values[s] = float(value)
        self.latex[s] = latex
        if nonzero:
            self.nonzero.add(s)
        return s


# SymPy equivalents of robodyn.description.dh.rot_x / rot_z / trans (4x4 homogeneous), the
# one symbolic implementation of the DH matrices
def rot_z(t: sp.Expr) -> sp.Matrix:
    """4x4 rotation by ``t`` about z."""
    c, s = sp.cos(t), sp.sin(t)
    return sp.Matrix([[c, -s, 0, 0], [s, c, 0, 0], [0, 0, 1, 0], [0, 0, 0, 1]])


def rot_x(t: sp.Expr) -> sp.Matrix:
    """4x4 rotation by ``t`` about x."""
    c, s = sp.cos(t), sp.sin(t)
    return sp.Matrix([[1, 0, 0, 0], [0, c, -s, 0], [0, s, c, 0], [0, 0, 0, 1]])


def trans(x: sp.Expr = 0, y: sp.Expr = 0, z: sp.Expr = 0) -> sp.Matrix:
    """4x4 translation by ``(x, y, z)``."""
    return sp.Matrix([[1, 0, 0, x], [0, 1, 0, y], [0, 0, 1, z], [0, 0, 0, 1]])


def _rot_axis(axis: sp.Matrix, t: sp.Expr) -> sp.Matrix:
    """4x4 rotation by ``t`` about the unit ``axis`` (Rodrigues; the plain ``Rz`` for z)."""
    if list(axis) == [0, 0, 1]:
        return rot_z(t)
    K = sp.Matrix([[0, -axis[2], axis[1]], [axis[2], 0, -axis[0]], [-axis[1], axis[0], 0]])
    R = sp.eye(3) + sp.sin(t) * K + (1 - sp.cos(t)) * K * K
    T = sp.eye(4)
    T[:3, :3] = R
    return T


def _has_friction(robot: Any) -> bool:
    fr = getattr(robot, "friction", None)
    if fr is None:
        return False
    for f in ("viscous", "coulomb", "static"):
        v = getattr(fr, f, None)
        if v is not None and np.any(np.asarray(v, dtype=float) != 0.0):
            return True
    return False


def _planar_links(robot: Any) -> list[bool]:
    """Per link: whether its inertia is named the planar way (``I{i}`` for the ``zz`` moment).

    That is so when all revolute joint axes are parallel (a planar robot, prismatic joints
    allowed, e.g. the PR) and the link frame's z axis is parallel to them, so that only the
    moment about z enters M. Without revolute joints, when all DH twists are zero. Decided
    numerically on the DH table at two configurations (rotations about the common axis keep it).
    """
    if robot.dh is None:
        return [False] * robot.n
    rows = list(robot.dh)
    if all(L.joint != "R" for L in rows):
        flat = all(abs(math.sin(L.alpha)) <= 1e-12 for L in rows)
        return [flat] * len(rows)
    from robodyn.description.dh import rot_x as rx4, rot_z as rz4

    modified = robot.dh_convention == "modified"

    def rz(t: float) -> np.ndarray:
        return rz4(t)[:3, :3]

    def rx(t: float) -> np.ndarray:
        return rx4(t)[:3, :3]

    out = [True] * len(rows)
    for qv in (np.zeros(len(rows)), np.linspace(0.3, 1.1, len(rows))):
        R = np.eye(3)
        axes, zs = [], []
        for i, L in enumerate(rows):
            theta = (qv[i] + L.offset) if L.joint == "R" else L.theta
            if modified:
                R = R @ rx(L.alpha)
                axis = R[:, 2].copy()
                R = R @ rz(theta)
            else:
                axis = R[:, 2].copy()
                R = R @ rz(theta) @ rx(L.alpha)
            if L.joint == "R":
                axes.append(axis)
            zs.append(R[:, 2].copy())
        a0 = axes[0]
        if any(np.linalg.norm(np.cross(a0, a)) > 1e-9 for a in axes):
            return [False] * len(rows)
        for i, z in enumerate(zs):
            if np.linalg.norm(np.cross(a0, z)) > 1e-9:
                out[i] = False
    return out


def _inertia_symbols(P: _Params, i: int, I: np.ndarray, planar: bool) -> sp.Matrix:
    out = sp.zeros(3, 3)
    names = "xyz"
    for a in range(3):
        for b in range(a, 3):
            v = float(I[a, b])
            if abs(v) < 1e-15:
                continue
            if planar and a == b == 2:
                s = P.get(f"I{i}", v, f"I_{{{i}}}")
            else:
                key = names[a] + names[b]
                s = P.get(f"I{i}{key}", v, f"I_{{{i},{key}}}")
            out[a, b] = s
            out[b, a] = s
    return out


def _com_symbols(P: _Params, i: int, com: np.ndarray, lx: sp.Expr, lx_value: float) -> sp.Matrix:
    """CoM in the link frame; x is ``lc_i + lx`` (``lx = -l_i`` for standard DH)."""
    out = sp.zeros(3, 1)
    cx = float(com[0])
    lc = cx - lx_value
    if abs(cx) > 1e-15 or lx != 0:
        if abs(lc) > 1e-15:
            out[0] = P.get(f"lc{i}", lc, f"l_{{c{i}}}") + lx
        else:
            out[0] = lx
    for a, name in ((1, "y"), (2, "z")):
        v = float(com[a])
        if abs(v) > 1e-15:
            out[a] = P.get(f"c{i}{name}", v, f"c_{{{i},{name}}}")
    return out


def _gravity(P: _Params, robot: Any) -> sp.Matrix:
    gvec = np.asarray(robot.gravity, dtype=float)
    g0 = float(np.linalg.norm(gvec))
    if g0 == 0.0:
        return sp.zeros(3, 1)
    if not P.symbolic:
        return sp.Matrix([exact(v) for v in gvec])
    u = gvec / g0
    g = P.get("g0", g0, "g_{0}", nonzero=True)
    return sp.Matrix([exact_unit(v) for v in u]) * g


def _snap(a: np.ndarray) -> np.ndarray:
    """Round-off of a frame change (|x| below 1e-14 of the largest entry) set to exact zeros."""
    a = np.array(a, dtype=float)
    a[np.abs(a) <= 1e-14 * max(1.0, float(np.max(np.abs(a), initial=0.0)))] = 0.0
    return a


def dh_inertials(robot: Any) -> list[tuple[np.ndarray, np.ndarray]]:
    """``(com (3,), inertia (3, 3))`` of every body in its DH frame, from the model's bodies.

    Where a body is exactly the one its DH row describes, the row's own numbers are returned
    (no round-off from changing frames twice); where the model changed it (a payload merged
    into the last link), the body is expressed in the DH frame: ``robot.link_frames[i]`` is
    the pose of DH frame *i* in body frame *i*, so ``com_dh = Rᵀ (com − p)``,
    ``I_dh = Rᵀ I R``.
    """
    from robodyn.model.robot import Body

    out = []
    for L, body, T in zip(robot.dh, robot.bodies, robot.link_frames):
        T = np.asarray(T, dtype=float)
        described = Body(L.mass, L.com, L.inertia).transformed(T)
        if (described.mass == body.mass and np.array_equal(described.com, body.com)
                and np.array_equal(described.inertia, body.inertia)):
            out.append((np.asarray(L.com, dtype=float), np.asarray(L.inertia, dtype=float)))
            continue
        R, p = T[:3, :3], T[:3, 3]
        inertia = R.T @ np.asarray(body.inertia) @ R
        out.append((_snap(R.T @ (np.asarray(body.com) - p)), _snap(0.5 * (inertia + inertia.T))))
    return out


def check_params(params: Any, who: str) -> str:
    """``params`` if it is ``"symbolic"`` or ``"numeric"``, else :class:`ClosedFormArgumentError`."""
    if not isinstance(params, str) or params not in ("symbolic", "numeric"):
        raise ClosedFormArgumentError(f"{who}: params must be 'symbolic' or 'numeric', got {params!r}")
    return params


def check_serial_robot(robot: Any, who: str) -> None:
    """:class:`ModelTypeError` unless ``robot`` is a serial :class:`robodyn.Robot`."""
    from robodyn.model.robot import Robot

    if isinstance(robot, Robot):
        return
    kind = type(robot).__name__
    from robodyn.closed_form.system import LagrangianSystem

    if isinstance(robot, LagrangianSystem):
        raise ModelTypeError(
            f"{who}: needs a serial Robot (a chain of joints), got the LagrangianSystem {robot.name!r}; "
            "its closed form comes from rd.symbolic(system)")
    raise ModelTypeError(f"{who}: expected a serial Robot, got {kind}")


def chain_from_robot(robot: Any, *, params: str = "symbolic", who: str = "symbolic") -> SymChain:
    """Symbolic bodies of a serial robot (see the module docstring for the symbol names).

    Raises
    ------
    ModelTypeError
        ``robot`` is not a :class:`robodyn.Robot` (``who`` names the caller in the message).
    ClosedFormArgumentError
        ``params`` is not ``"symbolic"`` or ``"numeric"``.
    """
    check_serial_robot(robot, who)
    check_params(params, who)
    if _has_friction(robot):
        warnings.warn(
            f"robot {robot.name!r} has joint friction: the closed-form (symbolic) model leaves it out "
            "(tau = M qdd + c + g only), unlike the numeric kernels of rd.dynamics",
            RuntimeWarning, stacklevel=3,
        )
    P = _Params(params == "symbolic")
    n = robot.n
    q, qd, _ = joint_symbols(n)
    planar = _planar_links(robot)
    masses = [P.get(f"m{i + 1}", b.mass, f"m_{{{i + 1}}}", nonzero=True) for i, b in enumerate(robot.bodies)]
    bodies: list[SymBody] = []
    T = sp.eye(4)
    axes: list[sp.Matrix] = []
    types = tuple(robot.joint_types)
    if robot.dh is not None and len(robot.dh) == n and robot.dh_convention in ("standard", "modified"):
        modified = robot.dh_convention == "modified"
        inertials = dh_inertials(robot)
        for i, L in enumerate(robot.dh):
            k = i + 1
            a_name = k - 1 if modified else k
            a = P.get(f"l{a_name}", L.a, f"l_{{{a_name}}}", nonzero=True) if abs(L.a) > 1e-15 else sp.S.Zero
            alpha = exact_angle(L.alpha)
            off = exact_angle(L.offset) if L.joint == "R" else exact(L.offset)
            if L.joint == "R":
                theta = q[i] + off
                d = P.get(f"d{k}", L.d, f"d_{{{k}}}", nonzero=True) if abs(L.d) > 1e-15 else sp.S.Zero
            else:
                theta = exact_angle(L.theta)
                d = q[i] + off
            if modified:
                pre = rot_x(alpha) * trans(x=a)
                T_joint = T * pre
                T_new = T_joint * rot_z(theta) * trans(z=d)
                axis = T_joint[:3, 2]
                origin = T_new[:3, 3]
                lx, lx_value = sp.S.Zero, 0.0
            else:
                axis = T[:3, 2]
                T_mid = T * rot_z(theta) * trans(z=d)
                origin = T[:3, 3] if L.joint == "R" else T_mid[:3, 3]
                T_new = T_mid * trans(x=a) * rot_x(alpha)
                lx, lx_value = -a, -float(L.a)
            com_dh, inertia_dh = inertials[i]
            com_local = _com_symbols(P, k, com_dh, lx, lx_value)
            inertia = _inertia_symbols(P, k, inertia_dh, planar[i])
            axes.append(axis)
            R = T_new[:3, :3]
            com = T_new[:3, :3] * com_local + T_new[:3, 3]
            bodies.append(SymBody(masses[i], com, sp.zeros(3, n), inertia, R, origin, axis, L.joint, f"link{k}",
                                  T_new[:3, 3]))
            T = T_new
    else:
        for i, (jt, body) in enumerate(zip(robot.joints, robot.bodies)):
            k = i + 1
            Pl = sp.Matrix(4, 4, [exact_unit(v) if r < 3 and c < 3 else exact(v)
                                  for r, row in enumerate(np.asarray(jt.placement)) for c, v in enumerate(row)])
            ax = sp.Matrix([exact_unit(v) for v in jt.axis])
            T_joint = T * Pl
            motion = _rot_axis(ax, q[i]) if jt.type == "R" else trans(*(ax * q[i]))
            T_new = T_joint * motion
            axis = T_joint[:3, :3] * ax
            origin = T_new[:3, 3]
            com_local = sp.zeros(3, 1)
            for a, name in enumerate("xyz"):
                v = float(body.com[a])
                if abs(v) > 1e-15:
                    com_local[a] = P.get(f"c{k}{name}", v, f"c_{{{k},{name}}}")
            inertia = _inertia_symbols(P, k, np.asarray(body.inertia), False)
            axes.append(axis)
            R = T_new[:3, :3]
            com = R * com_local + T_new[:3, 3]
            bodies.append(SymBody(masses[i], com, sp.zeros(3, n), inertia, R, origin, axis, jt.type, f"link{k}",
                                  T_new[:3, 3]))
            T = T_new
    # angular-velocity Jacobians
    for i, b in enumerate(bodies):
        J = sp.zeros(3, n)
        for j in range(i + 1):
            if types[j] == "R":
                J[:, j] = axes[j]
        b.omega_J = J
    extra = None
    if robot.motors is not None and getattr(robot.motors, "model", "simplified") == "complete":
        # never silently the simplified model: the complete one has rotor bodies on the links
        raise ModelTypeError(
            f"{who}: robot {robot.name!r} has motors of the complete rotor model "
            "(with_motors(model='complete')), which the closed form does not derive yet; use the "
            "numeric kernels (rd.dynamics), motors of the simplified model, or a rd.LagrangianSystem "
            "with the rotors as bodies")
    if robot.motors is not None:
        Gam = np.asarray(robot.motors.coupling)
        if np.allclose(Gam, np.diag(np.diag(Gam))):
            B = sp.zeros(n, n)
            for i in range(n):
                v = float(robot.motors.inertia[i] * Gam[i, i] ** 2)
                if v != 0.0:
                    B[i, i] = P.get(f"Bm{i + 1}", v, f"B_{{m{i + 1}}}")
        else:
            Bn = np.asarray(robot.motors.reflected_inertia)
            B = sp.Matrix(n, n, [exact(v) for v in Bn.ravel()])
        extra = B
    return SymChain(
        name=robot.name, q=q, qd=qd, bodies=bodies, gravity=_gravity(P, robot), params=P.values,
        masses=[m for m in masses if isinstance(m, sp.Symbol)], latex_names=P.latex,
        nonzero=P.nonzero, extra_M=extra, joint_types=types, serial=True,
    )
