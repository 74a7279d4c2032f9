"""Built-in robots with elastic joints (:class:`robodyn.ElasticJointRobot`).

* :func:`flexible_joint` — one link behind one spring, a lab flexible-joint set-up of the kind
  of Quanser's Rotary Flexible Joint (an arm on springs, driven by the SRV02 servo);
* :func:`planar_2r_elastic` — the textbook planar 2R (:func:`robodyn.models.planar_2r`) with
  an elastic transmission at each joint.
"""

from __future__ import annotations

from typing import Sequence

from robodyn.model.elastic import ElasticJointRobot
from robodyn.models.textbook import pendulum, planar_2r

__all__ = ["flexible_joint", "planar_2r_elastic", "SRV02_ROTOR_INERTIA", "SRV02_TACH_INERTIA",
           "SRV02_HIGH_GEAR_RATIO"]

#: SRV02 motor rotor moment of inertia, kg·m² (SRV02 User Manual v1.0, Table 3.1)
SRV02_ROTOR_INERTIA = 3.90e-7
#: SRV02 tachometer moment of inertia (on the motor shaft), kg·m² (same table)
SRV02_TACH_INERTIA = 7.06e-8
#: SRV02 high-gear total gear ratio K_g (same table)
SRV02_HIGH_GEAR_RATIO = 70.0


def flexible_joint(
    *,
    stiffness: float = 1.5,
    motor_inertia: float = (SRV02_ROTOR_INERTIA + SRV02_TACH_INERTIA) * SRV02_HIGH_GEAR_RATIO ** 2,
    damping: float = 0.0,
    m: float = 0.065,
    l: float = 0.30,
    lc: float = 0.15,
    I: float = 0.065 * 0.30 ** 2 / 12.0,
    gravity: Sequence[float] = (0.0, 0.0, -9.81),
    name: str = "flexible_joint",
) -> ElasticJointRobot:
    """One link on an elastic joint, driven by a geared motor: a lab flexible-joint set-up.

    The link turns in the horizontal x-y plane of the base frame (gravity along −z does no work,
    as on a rotary flexible-joint module on a table), ``q`` the link angle, ``θ`` the motor
    angle after the gears (rad), ``τ`` the motor torque after the gears (N·m):

    .. math:: J_l \\ddot q + K (q − θ) + D (\\dot q − \\dot θ) = 0, \\quad
              B_m \\ddot θ + K (θ − q) + D (\\dot θ − \\dot q) = τ,

    ``J_l = I + m l_c²``.

    Parameters
    ----------
    stiffness : float
        Joint stiffness K, N·m/rad (> 0). Default 1.5: a nominal value of the order of the
        springs of a rotary flexible-joint module — **not** a datasheet number; identify it on
        your unit (e.g. from the free oscillation of the arm with the motor locked,
        ``K = J_l ω²``).
    motor_inertia : float
        Rotor inertia reflected to the link side B_m = (J_rotor + J_tach) K_g², kg·m² (> 0).
        Default 2.257e-3 from the SRV02 User Manual (Quanser, v1.0, Table 3.1): rotor
        3.90e-7 kg·m², tachometer 7.06e-8 kg·m², high-gear ratio K_g = 70 (the gearbox
        efficiency η_g is not applied: it is a loss, not an inertia).
    damping : float
        Transmission damping D, N·m·s/rad (≥ 0). Default 0 (none); the SRV02's viscous
        damping ``B_eq`` acts between the motor and the ground, not across the spring, and is
        not this D.
    m : float
        Arm mass, kg. Default 0.065: nominal (a light aluminium arm), not a datasheet number.
    l : float
        Arm length, m (the tip frame is at its end). Default 0.30, nominal.
    lc : float
        Distance of the arm's centre of mass from the joint, m. Default 0.15 (a uniform arm).
    I : float
        Arm moment of inertia about its centre of mass, around the joint axis, kg·m². Default
        ``m l² / 12`` (a uniform thin bar): J_l = 1.95e-3 kg·m² with the defaults.
    gravity : (3,) sequence of float
        Gravity in the base frame, m/s² (default along −z, perpendicular to the plane of motion).
    name : str
        Model name.

    Returns
    -------
    ElasticJointRobot
        N = 1, n = 2 coordinates ``(q1, theta1)``, one input.

    Raises
    ------
    DescriptionError
        For invalid parameter values (see :class:`robodyn.ElasticJointRobot`).

    Notes
    -----
    With the defaults the locked-motor link frequency is ``sqrt(K / J_l)`` ≈ 27.7 rad/s and the
    free-motor one ``sqrt(K (1/J_l + 1/B_m))`` ≈ 37.9 rad/s.

    References
    ----------
    .. [1] Quanser, *SRV02 User Manual*, v1.0, Table 3.1 "Main SRV02 Specifications"
       (https://www.manualshelf.com/manual/quanser/voltpaq-x1/user-manual-english/page-11.html).
    .. [2] A. De Luca, *Robotics 2: Dynamic model of robots*, Sapienza University of Rome, the
       slide "Dynamic model of robots with elastic joints" (the equations; the Quanser
       Flexible Joint is its 1-dof example).

    Examples
    --------
    >>> from robodyn.models import flexible_joint
    >>> flexible_joint().n, flexible_joint().motor_inertia.round(7).tolist()
    (2, [0.0022569])
    """
    arm = pendulum(m=m, l=l, lc=lc, I=I, gravity=gravity, name=name)
    return ElasticJointRobot(arm, stiffness, motor_inertia, damping=damping, name=name)


def planar_2r_elastic(
    *,
    stiffness: Sequence[float] = (2000.0, 1000.0),
    motor_inertia: Sequence[float] = (0.5, 0.2),
    damping: Sequence[float] | None = None,
    name: str = "planar_2r_elastic",
) -> ElasticJointRobot:
    """The planar 2R of :func:`robodyn.models.planar_2r` (its defaults) with elastic joints.

    Parameters
    ----------
    stiffness : (2,) sequence of float
        Joint stiffness K, N·m/rad (> 0). Default (2000, 1000): illustrative values (not a
        particular robot), chosen so that the elastic modes, ``sqrt(K_i / B_m,i)`` ≈ 63 and
        71 rad/s with the motors alone, lie well above the rigid arm's motion but within reach
        of a simulation step of a millisecond.
    motor_inertia : (2,) sequence of float
        Reflected rotor inertias B_m = I_m n_r², kg·m² (> 0). Default (0.5, 0.2): illustrative,
        e.g. I_m = 5e-5 kg·m² behind n_r = 100 for joint 1 (and 2e-5 kg·m² for joint 2), the
        order of a small servo motor with a harmonic drive.
    damping : (2,) sequence of float, optional
        Transmission damping D, N·m·s/rad (≥ 0). Default none.
    name : str
        Model name.

    Returns
    -------
    ElasticJointRobot
        N = 2, n = 4 coordinates ``(q1, q2, theta1, theta2)``, two inputs.

    Raises
    ------
    DescriptionError
        For invalid parameter values (see :class:`robodyn.ElasticJointRobot`).

    References
    ----------
    .. [1] A. De Luca, *Robotics 2: Dynamic model of robots*, Sapienza University of Rome (the
       planar 2R and the slide "Dynamic model of robots with elastic joints").

    Examples
    --------
    >>> from robodyn.models import planar_2r_elastic
    >>> planar_2r_elastic().coordinates
    ('q1', 'q2', 'theta1', 'theta2')
    """
    return ElasticJointRobot(planar_2r(), stiffness, motor_inertia, damping=damping, name=name)

