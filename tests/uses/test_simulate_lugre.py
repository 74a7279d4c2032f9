"""Simulation carries the LuGre bristle states: the paper's block stick-slips stably for 10 s."""

from __future__ import annotations

import numpy as np

import robodyn as rd

S0, S1, S2, FC, FS, VS = 1e5, np.sqrt(1e5), 0.4, 1.0, 1.5, 0.001  # Canudas de Wit et al. 1995, Table I


def test_the_block_pulled_through_a_spring_stick_slips_stably_for_10_s():
    link = rd.DHLink(a=0.0, alpha=0.0, d=0.0, joint="P", mass=1.0, com=(0, 0, 0), inertia=np.zeros((3, 3)))
    robot = rd.Robot.from_dh([link], gravity=(0, 0, 0), name="block").with_friction(
        model="lugre", sigma0=S0, sigma1=S1, viscous=S2, coulomb=FC, static=FS, stribeck_velocity=VS)
    dyn = rd.dynamics(robot)
    k, v = 2.0, 0.1
    r = rd.simulate(dyn, [0.0], [0.0], 10.0, controller=lambda t, q, qd: k * (v * t - q), method="radau",
                    progress=False)
    assert r.z.shape == r.q.shape and np.all(np.isfinite(r.z))
    spring = k * (v * r.t - r.q[:, 0])
    assert np.abs(r.z).max() < 1.1 * FS / S0  # bristles stay within the static level
    # stick (at rest while the spring loads) then slip: the first breakaway near F_S (≈ 7.5 s)
    slip = np.flatnonzero(r.qd[:, 0] > 1e-3)[0]
    assert 6.5 < r.t[slip] < 8.0
    assert abs(spring[:slip].max() - FS) < 0.05 * FS
    assert np.abs(r.qd[:slip, 0]).max() < 1e-3
