"""Kinematics kernels: closed forms (2R, 3R), property tests over random DH chains."""

from __future__ import annotations

import numpy as np
import pytest
from hypothesis import given, settings
from hypothesis import strategies as st

import robodyn as rd


def dh_standard(a, alpha, d, theta):
    ca, sa, ct, st_ = np.cos(alpha), np.sin(alpha), np.cos(theta), np.sin(theta)
    return np.array([[ct, -st_ * ca, st_ * sa, a * ct], [st_, ct * ca, -ct * sa, a * st_], [0, sa, ca, d], [0, 0, 0, 1]])


def dh_modified(a, alpha, d, theta):
    ca, sa, ct, st_ = np.cos(alpha), np.sin(alpha), np.cos(theta), np.sin(theta)
    return np.array([[ct, -st_, 0, a], [st_ * ca, ct * ca, -sa, -sa * d], [st_ * sa, ct * sa, ca, ca * d], [0, 0, 0, 1]])


def test_planar_2r_fk_and_jacobian(rng):
    robot = rd.models.planar_2r(l1=0.9, l2=0.6)
    kin = rd.kinematics(robot)
    for _ in range(5):
        q = rng.uniform(-3, 3, size=2)
        c1, s1, c12, s12 = np.cos(q[0]), np.sin(q[0]), np.cos(q.sum()), np.sin(q.sum())
        T = kin.fk(q)
        np.testing.assert_allclose(T[:2, 3], [0.9 * c1 + 0.6 * c12, 0.9 * s1 + 0.6 * s12], atol=1e-12)
        J = kin.jacobian(q)
        np.testing.assert_allclose(J[:2], [[-0.9 * s1 - 0.6 * s12, -0.6 * s12], [0.9 * c1 + 0.6 * c12, 0.6 * c12]], atol=1e-12)
        np.testing.assert_allclose(J[5], [1, 1])


def test_planar_3r_fk(rng):
    robot = rd.models.planar_3r()
    ls = [L.a for L in robot.dh]
    kin = rd.kinematics(robot)
    q = rng.uniform(-3, 3, size=(4, 3))
    cum = np.cumsum(q, axis=-1)
    x = (np.cos(cum) * ls).sum(-1)
    y = (np.sin(cum) * ls).sum(-1)
    T = kin.fk(q)
    np.testing.assert_allclose(T[:, 0, 3], x, atol=1e-12)
    np.testing.assert_allclose(T[:, 1, 3], y, atol=1e-12)
    np.testing.assert_allclose(np.arctan2(T[:, 1, 0], T[:, 0, 0]), np.angle(np.exp(1j * cum[:, -1])), atol=1e-12)


@pytest.mark.parametrize("name", ["puma560", "stanford_arm", "skew_cartesian_2p"])
def test_jacobian_matches_finite_differences_of_fk(name, rng):
    """Linear rows: central differences of the tip position; angular rows: of the rotation,
    ω = vee(Ṙ Rᵀ) (h = 1e-6, tolerance 1e-8)."""
    robot = rd.models.get(name)
    kin = rd.kinematics(robot)
    n = robot.n
    q = rng.uniform(-1, 1, size=n)
    h = 1e-6
    T0 = kin.fk(q)
    lin, ang = [], []
    for e in np.eye(n):
        Tp, Tm = kin.fk(q + h * e), kin.fk(q - h * e)
        lin.append((Tp[:3, 3] - Tm[:3, 3]) / (2 * h))
        W = (Tp[:3, :3] - Tm[:3, :3]) / (2 * h) @ T0[:3, :3].T
        ang.append([W[2, 1], W[0, 2], W[1, 0]])
    J = kin.jacobian(q)
    np.testing.assert_allclose(J[:3], np.array(lin).T, atol=1e-8)
    np.testing.assert_allclose(J[3:], np.array(ang).T, atol=1e-8)


link = st.fixed_dictionaries(
    {
        "a": st.floats(-1, 1), "alpha": st.floats(-np.pi, np.pi), "d": st.floats(-1, 1),
        "theta": st.floats(-np.pi, np.pi), "offset": st.floats(-1, 1), "joint": st.sampled_from("RP"),
    }
)


@settings(max_examples=25, deadline=None)
@given(rows=st.lists(link, min_size=1, max_size=5), convention=st.sampled_from(["standard", "modified"]),
       seed=st.integers(0, 2**31))
def test_random_dh_chain_fk_is_the_product_of_dh_matrices(rows, convention, seed):
    rng = np.random.default_rng(seed)
    links = []
    for r in rows:
        links.append(rd.DHLink(
            a=r["a"], alpha=r["alpha"], d=0.0 if r["joint"] == "P" else r["d"],
            theta=0.0 if r["joint"] == "R" else r["theta"], offset=r["offset"], joint=r["joint"],
            mass=1.0, com=[0.0, 0.0, 0.0], inertia=np.eye(3) * 0.01,
        ))
    robot = rd.Robot.from_dh(links, convention=convention)
    q = rng.uniform(-2, 2, size=(3, robot.n))
    poses = rd.kinematics(robot, backend="casadi").link_poses(q)
    f = dh_standard if convention == "standard" else dh_modified
    for k in range(3):
        T = np.eye(4)
        for i, L in enumerate(links):
            if L.joint == "R":
                T = T @ f(L.a, L.alpha, L.d, q[k, i] + L.offset)
            else:
                T = T @ f(L.a, L.alpha, q[k, i] + L.offset, L.theta)
            np.testing.assert_allclose(poses[k, i], T, atol=1e-12)
