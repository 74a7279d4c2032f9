"""The Unimation PUMA 560 with the inertial parameters of Armstrong, Khatib & Burdick (1986).

Units are SI throughout: m, rad, kg, kg·m². The numbers are those of the ``Puma560`` standard-DH
model of the Robotics Toolbox for Python (P. Corke), which takes the kinematic and inertial
parameters from Armstrong, Khatib & Burdick (1986) re-expressed in standard DH frames (see Corke &
Armstrong-Hélouvry, 1994) and the joint limits from Wang & Chen (1991). Only the physical constants
are taken from there.
"""

from __future__ import annotations

import math
from typing import Sequence

import numpy as np

from robodyn.description.dh import DHLink
from robodyn.errors import DescriptionError, short_repr
from robodyn.model.robot import Robot

__all__ = ["puma560", "PUMA560_MOTOR_INERTIA", "PUMA560_GEAR_RATIO", "PUMA560_MOTOR_VISCOUS",
           "PUMA560_MOTOR_COULOMB"]

_DEG = math.pi / 180.0
_INCH = 0.0254

#: Rotor (armature) inertias of the six motors, kg·m², motor side.
#: Source: Robotics Toolbox for Python, ``Puma560`` (``Jm``), from Armstrong, Khatib & Burdick
#: (1986) via Corke & Armstrong-Hélouvry (1994).
PUMA560_MOTOR_INERTIA: tuple[float, ...] = (200e-6, 200e-6, 200e-6, 33e-6, 33e-6, 33e-6)

#: Gear (reduction) ratios of the six joints, motor angle / joint angle (dimensionless). The sign
#: is the direction of motor rotation relative to the joint (the reflected inertia ``I_m n_r²`` does
#: not depend on it). Source: Robotics Toolbox for Python, ``Puma560`` (``G``), citing Corke &
#: Armstrong-Hélouvry (1994). The wrist transmission of the real arm is coupled (joints 5 and 6);
#: these are the diagonal ratios only.
PUMA560_GEAR_RATIO: tuple[float, ...] = (-62.6111, 107.815, -53.7063, 76.0364, 71.923, 76.686)

#: Viscous friction of the six motors, motor side, N·m·s/rad (``B``). Source: Robotics Toolbox for
#: Python, ``Puma560``, from Corke & Armstrong-Hélouvry (1994). Joint side: ``n_r² B``.
PUMA560_MOTOR_VISCOUS: tuple[float, ...] = (1.48e-3, 0.817e-3, 1.38e-3, 71.2e-6, 82.6e-6, 36.7e-6)

#: Coulomb friction of the six motors, motor side, N·m: ``(T_c+, T_c−)`` for positive and negative
#: joint velocity (``Tc``; ``T_c−`` is negative: it acts against the motion). Same source. Joint
#: side: ``|n_r| |T_c±|``, by the sign of the joint velocity also for negative ratios.
PUMA560_MOTOR_COULOMB: tuple[tuple[float, float], ...] = (
    (0.395, -0.435), (0.126, -0.071), (0.132, -0.105), (11.2e-3, -16.9e-3), (9.26e-3, -14.5e-3),
    (3.96e-3, -10.5e-3),
)

# Link 1 has no mass in the source table (Armstrong et al. found no value: its centre of mass is on
# the axis of joint 1, so its mass enters neither M, c nor g). robodyn requires a positive mass;
# this placeholder is physically irrelevant for the fixed-base arm (see the puma560 Notes).
_LINK1_PLACEHOLDER_MASS = 1.0

_MASSES = (_LINK1_PLACEHOLDER_MASS, 17.4, 4.8, 0.82, 0.34, 0.09)
_COMS = (
    (0.0, 0.0, 0.0),
    (-0.3638, 0.006, 0.2275),
    (-0.0203, -0.0141, 0.070),
    (0.0, 0.019, 0.0),
    (0.0, 0.0, 0.0),
    (0.0, 0.0, 0.032),
)
# Principal moments (I_xx, I_yy, I_zz) about the CoM in DH frame i. Link 1: the source gives only
# I_yy = 0.35 (the axis of joint 1 is y of DH frame 1); I_xx = I_zz = I_yy / 2 (a thin disc,
# the smallest values the triangle inequality allows) do not enter the dynamics, see Notes.
# Link 3: the source has I_zz = 0.0125, which violates the triangle inequality
# (0.066 + 0.0125 < 0.086); it is raised to 0.020 = I_yy - I_xx, see Notes.
_LINK3_IZZ = 0.086 - 0.066
_INERTIAS = (
    (0.175, 0.35, 0.175),
    (0.13, 0.524, 0.539),
    (0.066, 0.086, _LINK3_IZZ),
    (1.8e-3, 1.3e-3, 1.8e-3),
    (0.3e-3, 0.4e-3, 0.3e-3),
    (0.15e-3, 0.15e-3, 0.04e-3),
)
_ALPHAS = (math.pi / 2, 0.0, -math.pi / 2, math.pi / 2, -math.pi / 2, 0.0)
_Q_MIN = tuple(v * _DEG for v in (-160.0, -45.0, -225.0, -110.0, -100.0, -266.0))
_Q_MAX = tuple(v * _DEG for v in (160.0, 225.0, 45.0, 170.0, 100.0, 266.0))


def puma560(
    *,
    d1: float = 26.45 * _INCH,
    a2: float = 0.4318,
    d3: float = 0.15005,
    a3: float = 0.0203,
    d4: float = 0.4318,
    masses: Sequence[float] = _MASSES,
    coms: Sequence[Sequence[float]] = _COMS,
    inertias: Sequence[Sequence[float]] = _INERTIAS,
    q_min: Sequence[float] = _Q_MIN,
    q_max: Sequence[float] = _Q_MAX,
    gravity: Sequence[float] = (0.0, 0.0, -9.81),
    name: str = "puma560",
    drives: bool = False,
) -> Robot:
    """The Unimation PUMA 560 six-axis arm (standard DH), rigid or with its drives.

    Parameters
    ----------
    d1 : float
        Height of the shoulder axis above the mounting surface (pedestal included), m.
        Default 26.45 in = 0.67183 m.
    a2 : float
        Upper-arm length, m (0.4318 m = 17 in).
    d3 : float
        Shoulder offset, m (0.15005 m).
    a3 : float
        Elbow offset, m (0.0203 m).
    d4 : float
        Forearm length to the wrist centre, m (0.4318 m).
    masses : (6,) sequence of float
        Link masses, kg: ``(1.0, 17.4, 4.8, 0.82, 0.34, 0.09)``; the first is a placeholder
        (see Notes).
    coms : (6, 3) sequence of float
        Centres of mass in DH frames 1…6, m.
    inertias : (6, 3) or (6, 3, 3) sequence of float
        Inertias about the centres of mass in the axes of DH frames 1…6, kg·m²: principal
        moments ``(I_xx, I_yy, I_zz)`` or full tensors.
    q_min, q_max : (6,) sequence of float
        Joint limits, rad: ``[-160, 160]``, ``[-45, 225]``, ``[-225, 45]``, ``[-110, 170]``,
        ``[-100, 100]``, ``[-266, 266]`` degrees.
    gravity : (3,) sequence of float
        Gravity acceleration in the base frame, m/s².
    name : str
        Robot name.
    drives : bool
        ``True``: the published drives too — rotor inertias :data:`PUMA560_MOTOR_INERTIA` and
        gear ratios :data:`PUMA560_GEAR_RATIO` (``B_m = I_m n_r²``), viscous friction
        ``n_r² B`` and asymmetric Coulomb friction ``|n_r| |T_c±|`` at the joints
        (:data:`PUMA560_MOTOR_VISCOUS`, :data:`PUMA560_MOTOR_COULOMB`), as the Robotics
        Toolbox's ``Puma560`` carries them: its ``rne`` is reproduced. ``False`` (default): the
        rigid-body arm.

    Returns
    -------
    Robot
        A 6-joint ``"RRRRRR"`` robot, joints ``"joint1"`` … ``"joint6"``.

    Notes
    -----
    DH table (standard, ``A_i = Rz(θ_i) Tz(d_i) Tx(a_i) Rx(α_i)``), zero offsets:

    ====  =======  =======  =======
    i     d_i (m)  a_i (m)  α_i
    ====  =======  =======  =======
    1     d1       0        π/2
    2     0        a2       0
    3     d3       a3       -π/2
    4     d4       0        π/2
    5     0        0        -π/2
    6     0        0        0
    ====  =======  =======  =======

    The twist signs follow Paul's convention (as the toolbox): ``q = 0`` is the "L" pose,
    a right-handed arm. The model includes the pedestal (``d1``).

    **Link 1.** The source table gives link 1 zero mass and only its moment about the axis of
    joint 1, ``I_yy = 0.35 kg·m²`` (in DH frame 1 that axis is y). Since the base is fixed, link 1
    only rotates about that axis and its centre of mass lies on it, so its mass and its other two
    moments enter neither ``M(q)``, ``c(q, q̇)`` nor ``g(q)``. robodyn requires a positive mass and a
    physically valid tensor, so link 1 has a placeholder mass of 1 kg and ``I_xx = I_zz = 0.175``
    (a thin disc); neither changes the joint-space dynamics. They would matter only for base
    reaction wrenches.

    **Link 3.** The tabulated moments ``(0.066, 0.086, 0.0125) kg·m²`` violate the triangle
    inequality (``0.066 + 0.0125 < 0.086``): no rigid body has them, and robodyn rejects them.
    The smallest one, ``I_zz``, is raised to ``0.086 - 0.066 = 0.020 kg·m²``, the smallest value
    that makes the tensor physically realizable (the bound is reached by a mass distribution
    flat in the x-z plane of DH frame 3). The entries of ``M(q)`` change by at most
    ``0.0075 kg·m²``.

    The drive data (rotor inertias, gear ratios, motor friction) are in the module's constants;
    ``drives=True`` adds them. The real wrist transmission is coupled; these are the diagonal
    ratios, as in the toolbox.

    References
    ----------
    .. [1] B. Armstrong, O. Khatib, J. Burdick, "The explicit dynamic model and inertial
       parameters of the PUMA 560 arm", Proc. IEEE Int. Conf. Robotics and Automation (ICRA),
       San Francisco, 1986, pp. 510-518 (masses, centres of mass, inertias, motor data).
    .. [2] P. Corke, B. Armstrong-Hélouvry, "A search for consensus among model parameters
       reported for the PUMA 560 robot", Proc. IEEE ICRA, San Diego, 1994, pp. 1608-1613
       (kinematic and dynamic parameters in standard DH frames).
    .. [3] L.-C. T. Wang, C. C. Chen, "A combined optimization method for solving the inverse
       kinematics problem of mechanical manipulators", IEEE Trans. Robotics and Automation 7(4),
       1991, pp. 489-499 (joint limits).
    .. [4] P. Corke, Robotics Toolbox for Python, ``roboticstoolbox.models.DH.Puma560`` (the
       table all the numbers here are read from, SI units).

    Examples
    --------
    >>> from robodyn.models import puma560
    >>> robot = puma560()
    >>> robot.n, robot.joint_names[0]
    (6, 'joint1')
    """
    ds = (d1, 0.0, d3, d4, 0.0, 0.0)
    as_ = (0.0, a2, a3, 0.0, 0.0, 0.0)
    links = [
        DHLink(a=as_[i], alpha=_ALPHAS[i], d=ds[i], joint="R", mass=masses[i], com=coms[i],
               inertia=inertias[i], q_min=q_min[i], q_max=q_max[i], name=f"joint{i + 1}")
        for i in range(6)
    ]
    if not isinstance(drives, bool):
        raise DescriptionError(f"model 'puma560': drives must be True or False, got {short_repr(drives)}")
    robot = Robot.from_dh(links, gravity=gravity, name=name)
    if not drives:
        return robot
    ratio = np.array(PUMA560_GEAR_RATIO)
    return robot.with_motors(PUMA560_MOTOR_INERTIA, ratio).with_friction(
        viscous=ratio**2 * np.array(PUMA560_MOTOR_VISCOUS),
        coulomb=np.abs(ratio)[:, None] * np.abs(np.array(PUMA560_MOTOR_COULOMB)),
    )
