"""Linearization at equilibria and along motions; equilibria by Newton.

A and B are checked against central differences of the nonlinear state equations (step 1e-6,
tolerance 1e-6 relative to the largest entry), against the forward-dynamics derivative kernel,
and, for the pendulum, against its closed form at the hanging and the upright equilibrium.
"""

from __future__ import annotations

import math
import re
from types import SimpleNamespace

import numpy as np
import pytest

import robodyn as rd

H = 1e-6
G0 = 9.81


def close(a, b, tol=1e-6):
    b = np.asarray(b)
    np.testing.assert_allclose(a, b, rtol=tol, atol=tol * max(1.0, float(np.abs(b).max())))


def fd_AB(se, x, u):
    """∂(f + G u)/∂x and ∂/∂u by central differences, every perturbed state in one batch."""
    nx, nu = x.size, u.size
    Ex, Eu = np.eye(nx) * H, np.eye(nu) * H
    xs = np.concatenate([x + Ex, x - Ex, np.broadcast_to(x, (2 * nu, nx))])
    us = np.concatenate([np.broadcast_to(u, (2 * nx, nu)), u + Eu, u - Eu])
    r = se(xs, us)
    A = (r[:nx] - r[nx:2 * nx]).T / (2 * H)
    B = (r[2 * nx:2 * nx + nu] - r[2 * nx + nu:]).T / (2 * H)
    return A, B


def pendulum(viscous=None):
    robot = rd.models.pendulum(m=2.0, l=0.8, lc=0.5, I=0.03)
    return robot if viscous is None else robot.with_friction(viscous=[viscous])


# ---------------------------------------------------------------------------- the pendulum
@pytest.mark.parametrize("q_e, expected", [(-math.pi / 2, "marginally stable"), (math.pi / 2, "unstable")])
def test_pendulum_closed_form(q_e, expected):
    """τ = I_O q̈ + m g0 l_c cos q: A = [[0, 1], [m g0 l_c sin(q_e) / I_O, 0]], B = [[0], [1/I_O]]."""
    m, lc, I = 2.0, 0.5, 0.03
    I_O = I + m * lc**2
    lin = rd.linearize(rd.dynamics(pendulum(), backend="casadi"), [q_e])
    a = m * G0 * lc * math.sin(q_e) / I_O
    close(lin.A, [[0.0, 1.0], [a, 0.0]], 1e-12)
    close(lin.B, [[0.0], [1.0 / I_O]], 1e-12)
    close(lin.u_e, [m * G0 * lc * math.cos(q_e)], 1e-12)
    assert lin.stability == expected and lin.is_controllable
    w = math.sqrt(m * G0 * lc / I_O)
    close(lin.natural_frequencies, [w, w], 1e-12)
    if expected == "unstable":
        close(lin.eigenvalues, [-w, w], 1e-12)
    else:
        close(lin.eigenvalues.imag, [-w, w], 1e-12)


def test_pendulum_with_viscous_friction_is_asymptotically_stable():
    """A₂₂ = −F_v / I_O; ζ = F_v / (2 sqrt(m g0 l_c I_O))."""
    m, lc, I, Fv = 2.0, 0.5, 0.03, 0.4
    I_O = I + m * lc**2
    lin = rd.linearize(rd.dynamics(pendulum(Fv), backend="casadi"), [-math.pi / 2])
    close(lin.A, [[0.0, 1.0], [-m * G0 * lc / I_O, -Fv / I_O]], 1e-12)
    assert lin.stability == "asymptotically stable"
    close(lin.damping_ratios, [Fv / (2 * math.sqrt(m * G0 * lc * I_O))] * 2, 1e-10)


# ---------------------------------------------------------------------------- against finite differences
def rigid_2r():
    G = np.array([[50.0, 0.0], [20.0, 40.0]])
    return rd.models.planar_2r().with_motors([2e-4, 3e-4], [50.0, 40.0], coupling=G).with_friction(viscous=[0.4, 0.3])


def test_linearize_equals_finite_differences_and_the_derivative_kernel(rng):
    dyn = rd.dynamics(rigid_2r(), backend="casadi")
    se = rd.state_equations(dyn)
    q_e = np.array([-1.1, 0.7])
    lin = rd.linearize(dyn, q_e)
    close(lin.u_e, dyn.gravity(q_e), 1e-12)
    A, B = fd_AB(se, lin.x_e, lin.u_e)
    close(lin.A, A)
    close(lin.B, B)
    d = dyn.forward_dynamics_derivatives(q_e, np.zeros(2), lin.u_e)
    close(lin.A[2:], np.hstack([d.dqdd_dq, d.dqdd_dqd]), 1e-12)
    close(lin.B[2:], d.M_inv, 1e-12)
    # the equilibrium form: −M⁻¹ ∂g/∂q and −M⁻¹ F_v
    M = dyn.mass_matrix(q_e)
    dg = dyn.inverse_dynamics_derivatives(q_e, np.zeros(2), np.zeros(2)).dtau_dq
    close(lin.A[2:, :2], -np.linalg.solve(M, dg), 1e-10)
    close(lin.A[2:, 2:], -np.linalg.solve(M, np.diag([0.4, 0.3])), 1e-10)
    assert lin.is_controllable and lin.controllability_rank() == 4


def test_linearize_along_a_motion(rng):
    """Away from rest (the Coriolis terms count): A(t), B(t) equal central differences at every
    sample; a trajectory object and the four arrays give the same; a rest sample is linearize."""
    dyn = rd.dynamics(rigid_2r(), backend="casadi")
    se = rd.state_equations(dyn)
    t = np.linspace(0.0, 1.0, 4)
    q = np.stack([0.3 * np.sin(2 * t) - 1.0, 0.5 * t**2], axis=1)
    qd = np.stack([0.6 * np.cos(2 * t), t], axis=1)
    qdd = np.stack([-1.2 * np.sin(2 * t), np.ones_like(t)], axis=1)
    qd[0] = qdd[0] = 0.0  # the first sample at rest
    traj = SimpleNamespace(t=t, q=q, qd=qd, qdd=qdd)
    lin = rd.linearize_along(dyn, traj)
    assert lin.A.shape == (4, 4, 4) and lin.B.shape == (4, 4, 2) and lin.x.shape == (4, 4)
    close(lin.u, dyn.inverse_dynamics(q, qd, qdd), 1e-12)
    for k in range(4):
        A, B = fd_AB(se, lin.x[k], lin.u[k])
        close(lin.A[k], A)
        close(lin.B[k], B)
    again = rd.linearize_along(dyn, t, q, qd, qdd)
    close(again.A, lin.A, 0)
    close(rd.linearize(dyn, q[0]).A, lin.A[0], 1e-12)
    with pytest.raises(rd.ArgumentError, match="lacks qdd"):
        rd.linearize_along(dyn, SimpleNamespace(t=t, q=q, qd=qd))
    with pytest.raises(rd.ArgumentError, match="all four"):
        rd.linearize_along(dyn, t, q, qd)
    with pytest.raises(rd.ShapeError, match=r"qd must have shape \(N, n\) = \(4, 2\) like t, got \(3, 2\)"):
        rd.linearize_along(dyn, t, q, qd[:3], qdd)


# ---------------------------------------------------------------------------- elastic joints
def test_elastic_model_linearizes_in_2n_coordinates():
    """planar_2r_elastic: the equilibrium of constant motor torques (Newton on the 2N rest
    forces), A and B against central differences, B acting on θ̈ only, controllable."""
    dyn = rd.dynamics(rd.models.planar_2r_elastic(), backend="casadi")
    se = rd.state_equations(dyn)
    u_e = np.array([3.0, 1.0])
    q_e = rd.equilibrium(dyn, u_e, np.array([-1.2, -0.3, -1.2, -0.3]))
    close(dyn.inverse_dynamics(q_e, np.zeros(4), np.zeros(4)), [0.0, 0.0, *u_e], 1e-9)
    lin = rd.linearize(dyn, q_e)
    close(lin.u_e, u_e, 1e-8)
    A, B = fd_AB(se, lin.x_e, lin.u_e)
    assert lin.A.shape == (8, 8) and lin.B.shape == (8, 2)
    close(lin.A, A)
    close(lin.B, B)
    close(lin.B[:6], np.zeros((6, 2)), 0)
    assert lin.is_controllable
    # links out of balance: no motor torque holds them
    with pytest.raises(rd.ArgumentError, match=r"no input holds q_e at rest: the generalized forces at rest "
                                                r"on the unactuated coordinates are"):
        rd.linearize(dyn, np.zeros(4) + [0.3, 0.0, 0.0, 0.0])


# ---------------------------------------------------------------------------- equilibria
def test_equilibrium_of_the_2r(rng):
    dyn = rd.dynamics(rd.models.planar_2r(), backend="casadi")
    u_e = np.array([4.0, 1.5])
    q_e = rd.equilibrium(dyn, u_e, [-1.0, 0.3])
    close(dyn.gravity(q_e), u_e, 1e-10)
    lin = rd.linearize(dyn, q_e, u_e)
    close(lin.u_e, u_e, 0)


def test_equilibrium_failures():
    dyn = rd.dynamics(pendulum(), backend="casadi")
    # g(q) = m g0 l_c cos q: ∂g/∂q = 0 at q = 0
    with pytest.raises(rd.SolverError, match=r"the gravity Jacobian ∂g/∂q is singular at q = \[0\.0\]"):
        rd.equilibrium(dyn, [1.0], [0.0])
    # more than gravity can balance (m g0 l_c = 9.81 N·m)
    with pytest.raises(rd.SolverError, match=r"Newton did not converge in 50 steps .* residual g\(q\) − u_e = "
                                             r"(\w+): [-\d.e]+ \(is u_e more than gravity can balance\?\)"):
        rd.equilibrium(dyn, [12.0], [-1.0])
    with pytest.raises(rd.ShapeError, match=r"^equilibrium: u_e must have shape \(1,\) or \(\.\.\., 1\), got \(2,\)$"):
        rd.equilibrium(dyn, [1.0, 2.0], [0.0])


def test_u_e_that_does_not_hold_q_e():
    dyn = rd.dynamics(pendulum(), backend="casadi")
    g = 2.0 * G0 * 0.5 * math.cos(-1.0)
    message = (f"linearize: u_e does not hold q_e at rest: the residual ID(q_e, 0, 0) − u_e (N·m or N) is "
               f"joint1: {g - 1.0:.3g}; the input that holds it is g(q_e) (leave u_e=None)")
    name = dyn.model.joint_names[0]
    message = message.replace("joint1", name)
    with pytest.raises(rd.ArgumentError, match=f"^{re.escape(message)}$"):
        rd.linearize(dyn, [-1.0], [1.0])
    close(rd.linearize(dyn, [-1.0], [g]).u_e, [g], 0)


# ---------------------------------------------------------------------------- LinearSystem
def test_controllability_and_stability_of_hand_made_systems():
    z = np.zeros(2)
    double_integrator = rd.LinearSystem(np.array([[0.0, 1.0], [0.0, 0.0]]), np.array([[0.0], [1.0]]), z, z[:1])
    assert double_integrator.controllability_rank() == 2 and double_integrator.is_controllable
    assert double_integrator.stability == "unstable"  # the Jordan block of λ = 0
    uncontrolled = rd.LinearSystem(double_integrator.A, np.zeros((2, 1)), z, z[:1])
    assert uncontrolled.controllability_rank() == 0 and not uncontrolled.is_controllable
    # two identical decoupled oscillators, one input driving both the same way: rank 2 of 4
    A = np.kron(np.eye(2), np.array([[0.0, 1.0], [-4.0, 0.0]]))
    B = np.array([[0.0], [1.0], [0.0], [1.0]])
    twins = rd.LinearSystem(A, B, np.zeros(4), np.zeros(1))
    assert twins.controllability_rank() == 2 and twins.stability == "marginally stable"
    # large frequencies do not hide the first blocks (‖A‖^k growth is scaled away)
    stiff = rd.LinearSystem(np.array([[0.0, 1.0], [-1e8, 0.0]]), np.array([[0.0], [1.0]]), z, z[:1])
    assert stiff.controllability_rank() == 2
    with pytest.raises(rd.ArgumentError, match=r"rtol must be in \(0, 1\)"):
        stiff.controllability_rank(rtol=0)
