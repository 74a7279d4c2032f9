"""Textbook robots: Cartesian, skew Cartesian, PR, planar 2R and 3R, spatial 3R, pendulum.

These are the small manipulators used in the lecture on the analysis of the dynamic model
(De Luca, *Robotics 2*, "Dynamic model of robots: analysis, properties, extensions, uses") to
show the structure of the inertia matrix ``M(q)`` and of the gravity vector ``g(q)``. Every
function builds a standard-DH :class:`robodyn.Robot`; every number is a keyword parameter.

Default numbers are illustrative, not measurements of a real robot: revolute links are uniform
slender rods (``I = m l² / 12`` about the centre of mass), prismatic links are point masses.

Conventions shared by the planar models (pendulum, ``planar_2r``, ``planar_3r``): the arm moves in
the x-y plane of the base frame, gravity is ``(0, -g0, 0)`` (along -y, in the plane), joint
angles are measured from the base x axis (``q = 0``: link horizontal), so that gravity terms
carry cosines, e.g. ``g1 = (m1 lc1 + m2 l1) g0 cos q1 + m2 lc2 g0 cos(q1 + q2)`` for the 2R.
The centre of mass of link *i* lies on the link axis at ``lc_i`` from joint *i*; in DH frame
*i* (at the distal end of the link) that is ``com_i = (lc_i - l_i, 0, 0)``.
"""

from __future__ import annotations

import math
from typing import Sequence

import numpy as np

from robodyn.description.dh import DHLink
from robodyn.model.robot import Robot

__all__ = [
    "cartesian_2p",
    "skew_cartesian_2p",
    "pr",
    "planar_2r",
    "planar_3r",
    "spatial_3r",
    "pendulum",
]

_HALF_PI = 0.5 * math.pi
_VERTICAL_GRAVITY = (0.0, 0.0, -9.81)
_PLANAR_GRAVITY = (0.0, -9.81, 0.0)
_POINT_MASS = np.zeros((3, 3))


def _rod(I: float) -> np.ndarray:
    """Inertia of a thin rod along the x axis with moment ``I`` about y and z (kg·m²)."""
    return np.diag([0.0, I, I])


def cartesian_2p(
    *,
    m1: float = 10.0,
    m2: float = 5.0,
    q_min: Sequence[float] = (0.0, 0.0),
    q_max: Sequence[float] = (1.0, 1.0),
    gravity: Sequence[float] = _VERTICAL_GRAVITY,
    name: str = "cartesian_2p",
) -> Robot:
    """The Cartesian robot: two orthogonal prismatic joints, vertical then horizontal.

    Joint 1 translates the whole arm along the vertical base axis z (``q1`` is the height),
    joint 2 translates link 2 along the horizontal base axis x (``q2`` is the extension).
    Both links are point masses.

    Parameters
    ----------
    m1, m2 : float
        Link masses, kg. ``m1`` is the vertical carriage, ``m2`` the horizontal slide.
    q_min, q_max : (2,) sequence of float
        Joint limits, m.
    gravity : (3,) sequence of float
        Gravity acceleration in the base frame, m/s².
    name : str
        Robot name.

    Returns
    -------
    Robot
        A 2-joint ``"PP"`` robot with joints ``"joint1"``, ``"joint2"``.

    Notes
    -----
    DH table (standard): ``θ1 = π/2, α1 = π/2`` (prismatic, ``d1 = q1``), then ``α2 = 0``
    (prismatic, ``d2 = q2``). The model is

    .. math::

        M = \\begin{pmatrix} m_1 + m_2 & 0 \\\\ 0 & m_2 \\end{pmatrix}, \\quad
        c = 0, \\quad g = \\begin{pmatrix} (m_1 + m_2) g_0 \\\\ 0 \\end{pmatrix}.

    The default masses are illustrative.

    References
    ----------
    .. [1] A. De Luca, *Robotics 2: Dynamic model of robots — analysis, properties,
       extensions, uses*, lecture notes, Sapienza Università di Roma ("Analysis of inertial
       couplings: Cartesian robot").

    Examples
    --------
    >>> from robodyn.models import cartesian_2p
    >>> cartesian_2p(m1=2.0).joint_types
    ('P', 'P')
    """
    links = [
        DHLink(a=0.0, alpha=_HALF_PI, theta=_HALF_PI, joint="P", mass=m1, com=(0.0, 0.0, 0.0),
               inertia=_POINT_MASS, q_min=q_min[0], q_max=q_max[0], name="joint1"),
        DHLink(a=0.0, alpha=0.0, joint="P", mass=m2, com=(0.0, 0.0, 0.0),
               inertia=_POINT_MASS, q_min=q_min[1], q_max=q_max[1], name="joint2"),
    ]
    return Robot.from_dh(links, gravity=gravity, name=name)


def skew_cartesian_2p(
    *,
    m1: float = 10.0,
    m2: float = 5.0,
    angle: float = math.pi / 4,
    q_min: Sequence[float] = (0.0, 0.0),
    q_max: Sequence[float] = (1.0, 1.0),
    gravity: Sequence[float] = _VERTICAL_GRAVITY,
    name: str = "skew_cartesian_2p",
) -> Robot:
    """The skew Cartesian robot: two prismatic joints whose axes meet at ``angle``.

    Joint 1 translates along the vertical base axis z; joint 2 translates along an axis in
    the x-z plane at ``angle`` from the axis of joint 1. Both links are point masses.

    Parameters
    ----------
    m1, m2 : float
        Link masses, kg.
    angle : float
        Angle α between the two joint axes, rad (``π/2`` gives :func:`cartesian_2p`).
    q_min, q_max : (2,) sequence of float
        Joint limits, m.
    gravity : (3,) sequence of float
        Gravity acceleration in the base frame, m/s².
    name : str
        Robot name.

    Returns
    -------
    Robot
        A 2-joint ``"PP"`` robot.

    Notes
    -----
    DH table (standard): ``θ1 = π/2, α1 = α`` (prismatic), then ``α2 = 0`` (prismatic). The
    inertial coupling is constant:

    .. math::

        M = \\begin{pmatrix} m_1 + m_2 & m_2 \\cos α \\\\ m_2 \\cos α & m_2 \\end{pmatrix},
        \\quad c = 0, \\quad g = g_0 \\begin{pmatrix} m_1 + m_2 \\\\ m_2 \\cos α \\end{pmatrix}.

    The default masses and angle are illustrative.

    References
    ----------
    .. [1] A. De Luca, *Robotics 2: Dynamic model of robots — analysis, properties,
       extensions, uses*, lecture notes, Sapienza Università di Roma ("Cartesian skew robot").

    Examples
    --------
    >>> from robodyn.models import skew_cartesian_2p
    >>> skew_cartesian_2p(angle=1.0).n
    2
    """
    links = [
        DHLink(a=0.0, alpha=angle, theta=_HALF_PI, joint="P", mass=m1, com=(0.0, 0.0, 0.0),
               inertia=_POINT_MASS, q_min=q_min[0], q_max=q_max[0], name="joint1"),
        DHLink(a=0.0, alpha=0.0, joint="P", mass=m2, com=(0.0, 0.0, 0.0),
               inertia=_POINT_MASS, q_min=q_min[1], q_max=q_max[1], name="joint2"),
    ]
    return Robot.from_dh(links, gravity=gravity, name=name)


def pr(
    *,
    m1: float = 10.0,
    m2: float = 3.0,
    l2: float = 1.0,
    lc2: float = 0.5,
    I2: float = 0.25,
    q_min: Sequence[float] = (0.0, -math.inf),
    q_max: Sequence[float] = (1.0, math.inf),
    gravity: Sequence[float] = _VERTICAL_GRAVITY,
    name: str = "pr",
) -> Robot:
    """The PR robot: a vertical prismatic joint carrying a revolute link in a vertical plane.

    Joint 1 translates along the vertical base axis z; joint 2 rotates link 2 about a
    horizontal axis (base -y), so link 2 swings in the x-z plane; ``q2 = 0`` is horizontal
    along +x and ``q2 > 0`` raises the link.

    Parameters
    ----------
    m1, m2 : float
        Link masses, kg (link 1 is a point mass).
    l2 : float
        Length of link 2, m (DH ``a2``).
    lc2 : float
        Distance of the centre of mass of link 2 from joint 2, m.
    I2 : float
        Moment of inertia of link 2 about its centre of mass, around an axis parallel to
        joint 2, kg·m² (a thin rod: the moment about the link axis is zero).
    q_min, q_max : (2,) sequence of float
        Joint limits, m and rad.
    gravity : (3,) sequence of float
        Gravity acceleration in the base frame, m/s².
    name : str
        Robot name.

    Returns
    -------
    Robot
        A 2-joint ``"PR"`` robot.

    Notes
    -----
    DH table (standard): ``α1 = π/2`` (prismatic), then ``a2 = l2, α2 = 0`` (revolute).

    .. math::

        M(q) = \\begin{pmatrix} m_1 + m_2 & m_2 l_{c2} \\cos q_2 \\\\
        m_2 l_{c2} \\cos q_2 & I_2 + m_2 l_{c2}^2 \\end{pmatrix}, \\quad
        g(q) = g_0 \\begin{pmatrix} m_1 + m_2 \\\\ m_2 l_{c2} \\cos q_2 \\end{pmatrix}.

    Defaults: link 2 is a uniform rod, ``I2 = m2 l2² / 12``.

    References
    ----------
    .. [1] A. De Luca, *Robotics 2: Dynamic model of robots — analysis, properties,
       extensions, uses*, lecture notes, Sapienza Università di Roma ("PR robot").

    Examples
    --------
    >>> from robodyn.models import pr
    >>> pr().joint_types
    ('P', 'R')
    """
    links = [
        DHLink(a=0.0, alpha=_HALF_PI, joint="P", mass=m1, com=(0.0, 0.0, 0.0),
               inertia=_POINT_MASS, q_min=q_min[0], q_max=q_max[0], name="joint1"),
        DHLink(a=l2, alpha=0.0, joint="R", mass=m2, com=(lc2 - l2, 0.0, 0.0),
               inertia=_rod(I2), q_min=q_min[1], q_max=q_max[1], name="joint2"),
    ]
    return Robot.from_dh(links, gravity=gravity, name=name)


def planar_2r(
    *,
    l1: float = 1.0,
    l2: float = 0.8,
    lc1: float = 0.5,
    lc2: float = 0.4,
    m1: float = 3.0,
    m2: float = 1.5,
    I1: float = 0.25,
    I2: float = 0.08,
    q_min: Sequence[float] = (-math.inf, -math.inf),
    q_max: Sequence[float] = (math.inf, math.inf),
    gravity: Sequence[float] = _PLANAR_GRAVITY,
    name: str = "planar_2r",
) -> Robot:
    """The planar 2R arm in a vertical plane (the classic two-link manipulator).

    The arm moves in the x-y plane of the base frame with gravity along -y; ``q = 0`` is
    the arm stretched horizontally along +x (see the module docstring).

    Parameters
    ----------
    l1, l2 : float
        Link lengths, m (DH ``a1``, ``a2``).
    lc1, lc2 : float
        Distances of the centres of mass from joints 1 and 2 along the link axes, m.
    m1, m2 : float
        Link masses, kg.
    I1, I2 : float
        Moments of inertia about the centres of mass, around axes parallel to the joint
        axes (``I_zz``), kg·m². The links are modelled as thin rods: ``I_yy = I_zz = I_i``,
        ``I_xx = 0`` (a valid tensor; only ``I_zz`` enters the planar dynamics).
    q_min, q_max : (2,) sequence of float
        Joint limits, rad.
    gravity : (3,) sequence of float
        Gravity acceleration in the base frame, m/s² (in the plane of motion by default).
    name : str
        Robot name.

    Returns
    -------
    Robot
        A 2-joint ``"RR"`` robot.

    Notes
    -----
    With ``c_2 = \\cos q_2``, ``c_{12} = \\cos(q_1 + q_2)``:

    .. math::

        m_{11} &= I_1 + I_2 + m_1 l_{c1}^2 + m_2 (l_1^2 + l_{c2}^2 + 2 l_1 l_{c2} c_2) \\\\
        m_{12} &= I_2 + m_2 (l_{c2}^2 + l_1 l_{c2} c_2), \\quad m_{22} = I_2 + m_2 l_{c2}^2 \\\\
        g_1 &= (m_1 l_{c1} + m_2 l_1) g_0 \\cos q_1 + m_2 l_{c2} g_0 c_{12}, \\quad
        g_2 = m_2 l_{c2} g_0 c_{12}.

    The default numbers are those of uniform rods of the default lengths (``lc_i = l_i / 2``,
    ``I_i = m_i l_i² / 12``); overriding a length does not move ``lc_i`` or change ``I_i``.

    References
    ----------
    .. [1] A. De Luca, *Robotics 2: Dynamic model of robots — analysis, properties,
       extensions, uses*, lecture notes, Sapienza Università di Roma ("2R robot").
    .. [2] B. Siciliano, L. Sciavicco, L. Villani, G. Oriolo, *Robotics: Modelling, Planning
       and Control*, Springer, 2009, Sec. 7.3.2 (two-link planar arm).

    Examples
    --------
    >>> from robodyn.models import planar_2r
    >>> planar_2r(l1=0.5).joint_names
    ('joint1', 'joint2')
    """
    links = [
        DHLink(a=l1, alpha=0.0, joint="R", mass=m1, com=(lc1 - l1, 0.0, 0.0),
               inertia=_rod(I1), q_min=q_min[0], q_max=q_max[0], name="joint1"),
        DHLink(a=l2, alpha=0.0, joint="R", mass=m2, com=(lc2 - l2, 0.0, 0.0),
               inertia=_rod(I2), q_min=q_min[1], q_max=q_max[1], name="joint2"),
    ]
    return Robot.from_dh(links, gravity=gravity, name=name)


def planar_3r(
    *,
    l1: float = 1.0,
    l2: float = 0.8,
    l3: float = 0.5,
    lc1: float = 0.5,
    lc2: float = 0.4,
    lc3: float = 0.25,
    m1: float = 3.0,
    m2: float = 1.5,
    m3: float = 0.6,
    I1: float = 0.25,
    I2: float = 0.08,
    I3: float = 0.0125,
    q_min: Sequence[float] = (-math.inf, -math.inf, -math.inf),
    q_max: Sequence[float] = (math.inf, math.inf, math.inf),
    gravity: Sequence[float] = _PLANAR_GRAVITY,
    name: str = "planar_3r",
) -> Robot:
    """The planar 3R arm in a vertical plane (three parallel revolute axes).

    Same conventions as :func:`planar_2r` with a third link added.

    Parameters
    ----------
    l1, l2, l3 : float
        Link lengths, m (DH ``a1``, ``a2``, ``a3``).
    lc1, lc2, lc3 : float
        Distances of the centres of mass from joints 1, 2, 3 along the link axes, m.
    m1, m2, m3 : float
        Link masses, kg.
    I1, I2, I3 : float
        Moments of inertia about the centres of mass around axes parallel to the joint axes,
        kg·m² (thin rods: ``I_yy = I_zz = I_i``, ``I_xx = 0``).
    q_min, q_max : (3,) sequence of float
        Joint limits, rad.
    gravity : (3,) sequence of float
        Gravity acceleration in the base frame, m/s².
    name : str
        Robot name.

    Returns
    -------
    Robot
        A 3-joint ``"RRR"`` robot.

    Notes
    -----
    The gravity vector is ``g_k = g0 Σ_{i ≥ k} m_i ∂y_ci/∂q_k`` with
    ``y_c3 = l1 sin q1 + l2 sin(q1+q2) + lc3 sin(q1+q2+q3)`` and similarly for links 1, 2.
    The default numbers are those of uniform rods of the default lengths (``lc_i = l_i / 2``,
    ``I_i = m_i l_i² / 12``); overriding a length does not move ``lc_i`` or change ``I_i``.

    References
    ----------
    .. [1] A. De Luca, *Robotics 2: Dynamic model of robots — analysis, properties,
       extensions, uses*, lecture notes, Sapienza Università di Roma.

    Examples
    --------
    >>> from robodyn.models import planar_3r
    >>> planar_3r().n
    3
    """
    ls, lcs, ms, Is = (l1, l2, l3), (lc1, lc2, lc3), (m1, m2, m3), (I1, I2, I3)
    links = [
        DHLink(a=ls[i], alpha=0.0, joint="R", mass=ms[i], com=(lcs[i] - ls[i], 0.0, 0.0),
               inertia=_rod(Is[i]), q_min=q_min[i], q_max=q_max[i], name=f"joint{i + 1}")
        for i in range(3)
    ]
    return Robot.from_dh(links, gravity=gravity, name=name)


def spatial_3r(
    *,
    d1: float = 0.5,
    l2: float = 0.6,
    l3: float = 0.6,
    lc1: float = 0.25,
    lc2: float = 0.3,
    lc3: float = 0.3,
    m1: float = 5.0,
    m2: float = 5.0,
    m3: float = 2.5,
    I1: Sequence[float] = (0.12, 0.025, 0.12),
    I2: Sequence[float] = (0.01, 0.15, 0.15),
    I3: Sequence[float] = (0.005, 0.075, 0.075),
    q_min: Sequence[float] = (-math.inf, -math.inf, -math.inf),
    q_max: Sequence[float] = (math.inf, math.inf, math.inf),
    gravity: Sequence[float] = _VERTICAL_GRAVITY,
    name: str = "spatial_3r",
) -> Robot:
    """The anthropomorphic (articulated) 3R arm: a vertical base axis, then two parallel
    horizontal axes (shoulder and elbow).

    The centres of mass satisfy the usual simplifying assumptions under which joint 1 is
    inertially decoupled from joints 2 and 3 (``m12 = m13 = 0``): the CoM of link 1 is on
    the axis of joint 1, the CoMs of links 2 and 3 are on their link axes (the x axes of DH
    frames 2 and 3) and each inertia tensor is diagonal in its DH frame.

    Parameters
    ----------
    d1 : float
        Height of the shoulder axis above the base, m (DH ``d1``).
    l2, l3 : float
        Lengths of the upper arm and forearm, m (DH ``a2``, ``a3``).
    lc1 : float
        Height of the CoM of link 1 above the base, on the axis of joint 1, m.
    lc2, lc3 : float
        Distances of the CoMs of links 2 and 3 from joints 2 and 3 along the link axes, m.
    m1, m2, m3 : float
        Link masses, kg.
    I1, I2, I3 : (3,) sequence of float
        Principal moments ``(I_xx, I_yy, I_zz)`` about each CoM in the axes of DH frame *i*,
        kg·m². For link 1 the axis of joint 1 is the y axis of DH frame 1 (``α1 = π/2``), so
        ``I1[1]`` is its moment about the vertical axis; for links 2 and 3, ``I_zz`` is about
        an axis parallel to the joint axis.
    q_min, q_max : (3,) sequence of float
        Joint limits, rad.
    gravity : (3,) sequence of float
        Gravity acceleration in the base frame, m/s².
    name : str
        Robot name.

    Returns
    -------
    Robot
        A 3-joint ``"RRR"`` robot.

    Notes
    -----
    DH table (standard): ``(d1, a=0, α=π/2)``, ``(a2 = l2, α = 0)``, ``(a3 = l3, α = 0)``.
    The inertia matrix has the block structure

    .. math::

        M(q) = \\begin{pmatrix} m_{11}(q_2, q_3) & 0 & 0 \\\\ 0 & m_{22}(q_3) & m_{23}(q_3)
        \\\\ 0 & m_{23}(q_3) & m_{33} \\end{pmatrix}.

    Defaults: link 1 is a column (moments illustrative), links 2 and 3 uniform rods
    (``I_yy = I_zz = m l² / 12``) with a small moment about the link axis.

    References
    ----------
    .. [1] A. De Luca, *Robotics 2: Dynamic model of robots — analysis, properties,
       extensions, uses*, lecture notes, Sapienza Università di Roma ("3R articulated robot
       under simplifying assumptions on the CoMs").
    .. [2] B. Siciliano, L. Sciavicco, L. Villani, G. Oriolo, *Robotics: Modelling, Planning
       and Control*, Springer, 2009, Sec. 2.9.3 (anthropomorphic arm).

    Examples
    --------
    >>> from robodyn.models import spatial_3r
    >>> spatial_3r(m3=1.0).n
    3
    """
    links = [
        DHLink(a=0.0, alpha=_HALF_PI, d=d1, joint="R", mass=m1, com=(0.0, lc1 - d1, 0.0),
               inertia=np.diag(np.asarray(I1, dtype=float)), q_min=q_min[0], q_max=q_max[0],
               name="joint1"),
        DHLink(a=l2, alpha=0.0, joint="R", mass=m2, com=(lc2 - l2, 0.0, 0.0),
               inertia=np.diag(np.asarray(I2, dtype=float)), q_min=q_min[1], q_max=q_max[1],
               name="joint2"),
        DHLink(a=l3, alpha=0.0, joint="R", mass=m3, com=(lc3 - l3, 0.0, 0.0),
               inertia=np.diag(np.asarray(I3, dtype=float)), q_min=q_min[2], q_max=q_max[2],
               name="joint3"),
    ]
    return Robot.from_dh(links, gravity=gravity, name=name)


def pendulum(
    *,
    m: float = 1.0,
    l: float = 1.0,
    lc: float | None = None,
    I: float = 0.0,
    q_min: float = -math.inf,
    q_max: float = math.inf,
    gravity: Sequence[float] = _PLANAR_GRAVITY,
    name: str = "pendulum",
) -> Robot:
    """A single revolute link swinging in a vertical plane.

    The link moves in the x-y plane of the base frame with gravity along -y. **Zero angle
    convention**: ``q = 0`` is the link horizontal along +x (as for :func:`planar_2r`), so the
    hanging rest position is ``q = -π/2`` and

    .. math:: τ = (I + m l_c^2) \\ddot q + m g_0 l_c \\cos q.

    Parameters
    ----------
    m : float
        Mass, kg.
    l : float
        Link length, m (DH ``a1``; the end-effector frame is at the link tip).
    lc : float, optional
        Distance of the centre of mass from the joint, m (default ``l``: the mass at the tip).
    I : float
        Moment of inertia about the centre of mass around an axis parallel to the joint axis,
        kg·m² (default 0: a point mass; the tensor is that of a thin rod, ``diag(0, I, I)``).
    q_min, q_max : float
        Joint limits, rad.
    gravity : (3,) sequence of float
        Gravity acceleration in the base frame, m/s².
    name : str
        Robot name.

    Returns
    -------
    Robot
        A 1-joint ``"R"`` robot.

    Notes
    -----
    Defaults: the ideal (point-mass) pendulum of 1 kg on a 1 m massless rod.

    References
    ----------
    .. [1] A. De Luca, *Robotics 2: Dynamic model of robots — analysis, properties,
       extensions, uses*, lecture notes, Sapienza Università di Roma.

    Examples
    --------
    >>> from robodyn.models import pendulum
    >>> pendulum(m=2.0).masses.tolist()
    [2.0]
    """
    lc = l if lc is None else lc
    links = [
        DHLink(a=l, alpha=0.0, joint="R", mass=m, com=(lc - l, 0.0, 0.0), inertia=_rod(I),
               q_min=q_min, q_max=q_max, name="joint1"),
    ]
    return Robot.from_dh(links, gravity=gravity, name=name)
