"""The Stanford (Scheinman) arm, RRPRRR, with the parameters tabulated in the Robotics Toolbox.

Units are SI throughout: m, rad, kg, kg·m². Kinematics from Stanford AIM-177 (Fig. 2.3), dynamics
from Paul (1981), joint limits from Dobrotin & Scheinman (1973), all as tabulated in P. Corke's
Robotics Toolbox (``mdl_stanford`` for MATLAB, ``roboticstoolbox.models.DH.Stanford`` for Python).
Where the two toolbox versions differ, the choice made here is stated in :func:`stanford_arm`.
"""

from __future__ import annotations

import math
from typing import Sequence

from robodyn.description.dh import DHLink
from robodyn.model.robot import Robot

__all__ = ["stanford_arm", "STANFORD_MOTOR_INERTIA", "STANFORD_GEAR_RATIO"]

_DEG = math.pi / 180.0
_INCH = 0.0254

#: Armature inertias reflected to the joints, kg·m² (kg for the prismatic joint 3).
#: Source: Robotics Toolbox ``Stanford`` / ``mdl_stanford`` (``Jm``), from Paul (1981).
STANFORD_MOTOR_INERTIA: tuple[float, ...] = (0.953, 2.193, 0.782, 0.106, 0.097, 0.020)

#: Gear ratios: unknown in the source, which gives reflected inertias instead, hence 1.
STANFORD_GEAR_RATIO: tuple[float, ...] = (1.0, 1.0, 1.0, 1.0, 1.0, 1.0)

_MASSES = (9.29, 5.01, 4.25, 1.08, 0.63, 0.51)
_COMS = (
    (0.0, 0.0175, -0.1105),
    (0.0, -1.054, 0.0),
    (0.0, 0.0, -6.447),
    (0.0, 0.092, -0.054),
    (0.0, 0.0, 0.566),
    (0.0, 0.0, 1.554),
)
_INERTIAS = (
    (0.276, 0.255, 0.071),
    (0.108, 0.018, 0.100),
    (2.51, 2.51, 0.006),
    (0.002, 0.001, 0.001),
    (0.003, 0.003, 0.0004),
    (0.013, 0.013, 0.0003),
)
_ALPHAS = (-math.pi / 2, math.pi / 2, 0.0, -math.pi / 2, math.pi / 2, 0.0)
_Q_MIN = (-170 * _DEG, -170 * _DEG, 12 * _INCH, -170 * _DEG, -90 * _DEG, -170 * _DEG)
_Q_MAX = (170 * _DEG, 170 * _DEG, (12 + 38) * _INCH, 170 * _DEG, 90 * _DEG, 170 * _DEG)


def stanford_arm(
    *,
    d1: float = 0.412,
    d2: float = 0.154,
    d6: float = 0.263,
    masses: Sequence[float] = _MASSES,
    coms: Sequence[Sequence[float]] = _COMS,
    inertias: Sequence[Sequence[float]] = _INERTIAS,
    q_min: Sequence[float] = _Q_MIN,
    q_max: Sequence[float] = _Q_MAX,
    gravity: Sequence[float] = (0.0, 0.0, -9.81),
    name: str = "stanford_arm",
) -> Robot:
    """The Stanford arm: two revolute joints, a prismatic boom, a spherical wrist (standard DH).

    Parameters
    ----------
    d1 : float
        Height of joint 2 above the base, m (0.412 m).
    d2 : float
        Shoulder offset, m (0.154 m).
    d6 : float
        Distance from the wrist centre to the flange, m (0.263 m).
    masses : (6,) sequence of float
        Link masses, kg: ``(9.29, 5.01, 4.25, 1.08, 0.63, 0.51)``.
    coms : (6, 3) sequence of float
        Centres of mass in DH frames 1…6, m (see the warning in Notes).
    inertias : (6, 3) or (6, 3, 3) sequence of float
        Inertias about the centres of mass in the axes of DH frames 1…6, kg·m²: principal
        moments ``(I_xx, I_yy, I_zz)`` or full tensors.
    q_min, q_max : (6,) sequence of float
        Joint limits, rad and m: ±170° for joints 1, 2, 4, 6, ±90° for joint 5, and
        12 in … 50 in (0.3048 … 1.27 m) for the boom (joint 3).
    gravity : (3,) sequence of float
        Gravity acceleration in the base frame, m/s².
    name : str
        Robot name.

    Returns
    -------
    Robot
        A 6-joint ``"RRPRRR"`` robot, joints ``"joint1"`` … ``"joint6"``.

    Notes
    -----
    DH table (standard), joint 3 prismatic with ``d3 = q3`` and constant ``θ3 = -π/2``:

    ====  =======  =======  =======  =======
    i     θ_i      d_i (m)  a_i (m)  α_i
    ====  =======  =======  =======  =======
    1     q1       d1       0        -π/2
    2     q2       d2       0        π/2
    3     -π/2     q3       0        0
    4     q4       0        0        -π/2
    5     q5       0        0        π/2
    6     q6       d6       0        0
    ====  =======  =======  =======  =======

    Choices where the toolbox versions differ (the MATLAB ``mdl_stanford`` is followed):

    * ``a3 = 0`` and ``d6 = 0.263 m`` as in ``mdl_stanford``; the Python ``Stanford`` class has
      ``a3 = 0.0203`` m (the PUMA 560 value) and ``d6 = 0``. Pass ``d6=0`` for the Python
      kinematics without the flange offset.
    * Link 5: centre of mass ``(0, 0, 0.566)`` and moments ``(0.003, 0.003, 0.0004)`` as in the
      2002 release of the toolbox (``stanford.m``). Later releases list ``(0, 0.566, 0.003)``
      and ``(0.003, 0.0004, 0)``, the same row shifted by one entry, and that tensor violates the
      triangle inequality (``0.0004 + 0 < 0.003``), so no rigid body has it.

    **Warning.** Several centres of mass are as large as the arm itself or larger (link 2:
    1.054 m, link 3: 6.447 m, link 5: 0.566 m, link 6: 1.554 m, for a 0.97 m boom) and are
    probably a unit slip (a factor of 10) in the toolbox transcription of Paul's table. They are
    kept as tabulated because the original table could not be checked; override ``coms`` for
    other values. The model is a valid rigid-body model either way.

    Motor data: :data:`STANFORD_MOTOR_INERTIA` (already reflected to the joints) with
    :data:`STANFORD_GEAR_RATIO` (ones).

    References
    ----------
    .. [1] Stanford Artificial Intelligence Laboratory, "Modelling, trajectory calculation and
       servoing of a computer controlled arm", Memo AIM-177, 1972, Fig. 2.3 (kinematics).
    .. [2] R. P. Paul, *Robot Manipulators: Mathematics, Programming, and Control*, MIT Press,
       1981, Tables 6.5 and 6.6 (masses, centres of mass, inertias, armature inertias).
    .. [3] B. Dobrotin, V. Scheinman, "Design of a computer controlled manipulator for robot
       research", Proc. IJCAI, 1973 (joint ranges; boom stroke 38 in).
    .. [4] P. Corke, Robotics Toolbox for MATLAB, ``mdl_stanford.m`` (and ``stanford.m``, 2002);
       Robotics Toolbox for Python, ``roboticstoolbox.models.DH.Stanford`` (the tabulated
       numbers, SI units).

    Examples
    --------
    >>> from robodyn.models import stanford_arm
    >>> stanford_arm().joint_types
    ('R', 'R', 'P', 'R', 'R', 'R')
    """
    ds = (d1, d2, 0.0, 0.0, 0.0, d6)
    links = []
    for i in range(6):
        common = dict(a=0.0, alpha=_ALPHAS[i], mass=masses[i], com=coms[i], inertia=inertias[i],
                      q_min=q_min[i], q_max=q_max[i], name=f"joint{i + 1}")
        if i == 2:
            links.append(DHLink(theta=-math.pi / 2, joint="P", **common))
        else:
            links.append(DHLink(d=ds[i], joint="R", **common))
    return Robot.from_dh(links, gravity=gravity, name=name)
