"""Published DH data as the Robotics Toolbox ships it, against the toolbox's own dynamics.

The toolbox's PUMA 560 (Armstrong, Khatib & Burdick 1986 via Corke) holds a massless link 1
with a lone I_yy = 0.35 kg·m² and a link 3 whose principal moments violate the triangle
inequality: robodyn refuses it with ``strict=True`` (naming the row and the inequality) and
loads it with ``strict=False`` (one warning per row); its rigid-body ``rne`` (motors and
friction set to zero) is then reproduced to 1e-9.
"""

from __future__ import annotations

import re
import warnings

import numpy as np
import pytest

import robodyn as rd
from tests.consistency.test_pinocchio import close

rtb = pytest.importorskip("roboticstoolbox")


def rigid_rtb_puma():
    p = rtb.models.DH.Puma560()
    p = p.nofriction(coulomb=True, viscous=True)
    for L in p.links:
        L.Jm = 0.0  # no rotor inertia: the rigid-body model
    return p


def dh_rows(p):
    return [
        rd.DHLink(a=L.a, alpha=L.alpha, d=L.d, offset=L.offset, mass=L.m, com=L.r, inertia=L.I,
                  q_min=L.qlim[0], q_max=L.qlim[1], name=f"j{k + 1}")
        for k, L in enumerate(p.links)
    ]


def test_toolbox_puma560_is_refused_strictly_and_named():
    with pytest.raises(rd.DescriptionError, match=r"^robot 'puma': link 1 \('j1'\): zero mass with a non-zero "
                       r"inertia tensor$"):
        rd.Robot.from_dh(dh_rows(rigid_rtb_puma()), name="puma")


def test_toolbox_puma560_loads_leniently_and_matches_rne():
    p = rigid_rtb_puma()
    with warnings.catch_warnings(record=True) as record:
        warnings.simplefilter("always")
        robot = rd.Robot.from_dh(dh_rows(p), name="puma", strict=False)
    messages = [str(w.message) for w in record if issubclass(w.category, rd.DescriptionWarning)]
    assert len(messages) == 2
    assert messages[0] == ("robot 'puma': link 1 ('j1'): zero mass with a non-zero inertia tensor "
                           "(accepted: strict=False)")
    assert re.fullmatch(r"robot 'puma': link 3 \('j3'\): principal moments 0\.0125, 0\.066, 0\.086 violate the "
                        r"triangle inequality \(accepted: strict=False\)", messages[1])
    assert not robot.strict
    # the lone I_yy of link 1 enters M: it is not dropped
    np.testing.assert_allclose(robot.bodies[0].inertia[1, 1] + robot.bodies[0].inertia[2, 2], 0.35)
    dyn = rd.dynamics(robot, backend="casadi")
    rng = np.random.default_rng(7)
    for _ in range(4):
        q, qd, qdd = (rng.uniform(-1.5, 1.5, 6) for _ in range(3))
        close(dyn.inverse_dynamics(q, qd, qdd), p.rne(q, qd, qdd))
        close(dyn.mass_matrix(q), p.inertia(q))
        close(dyn.gravity(q), p.gravload(q))
    # derived robots keep the leniency without repeating the warnings
    with warnings.catch_warnings():
        warnings.simplefilter("error")
        heavier = robot.with_payload(1.0)
    assert not heavier.strict
