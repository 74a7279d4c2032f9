"""A hostile, physics-checked review of the uses (simulate, state space and linearization,
task-space dynamics, time scaling, TOPP, optimal motion, sweeps).

Every number is checked against physics or an independent computation, never against robodyn
itself: the planar 2R's closed form written out here by hand, central differences, energy
balances, time reversal, SciPy's LP solver, TOPP-RA, a bisection on new inverse dynamics.
The second half holds the defects this review found, each written as a test first.
"""

from __future__ import annotations

import math

import numpy as np
import pytest

import robodyn as rd

# ---------------------------------------------------------------------------- the 2R by hand
# rd.models.planar_2r() defaults (vertical plane, gravity along −y, inertias about the CoM)
L1, LC1, LC2, M1, M2, I1, I2, G0 = 1.0, 0.5, 0.4, 3.0, 1.5, 0.25, 0.08, 9.81


def _M(q, Bm=(0.0, 0.0)):
    c2 = math.cos(q[1])
    a = I1 + M1 * LC1**2 + I2 + M2 * (L1**2 + LC2**2 + 2 * L1 * LC2 * c2)
    b = I2 + M2 * (LC2**2 + L1 * LC2 * c2)
    d = I2 + M2 * LC2**2
    return np.array([[a, b], [b, d]]) + np.diag(Bm)


def _g(q):
    c1, c12 = math.cos(q[0]), math.cos(q[0] + q[1])
    return np.array([(M1 * LC1 + M2 * L1) * G0 * c1 + M2 * LC2 * G0 * c12, M2 * LC2 * G0 * c12])


def _c(q, qd):
    h = M2 * L1 * LC2 * math.sin(q[1])
    return np.array([-h * (2 * qd[0] * qd[1] + qd[1] ** 2), h * qd[0] ** 2])


def _xdot(x, u, Fv=(0.0, 0.0), Bm=(0.0, 0.0)):
    q, qd = x[:2], x[2:]
    qdd = np.linalg.solve(_M(q, Bm), u - _c(q, qd) - _g(q) - np.asarray(Fv) * qd)
    return np.concatenate([qd, qdd])


def _jac(f, x, h=1e-6):
    return np.stack([(f(x + h * e) - f(x - h * e)) / (2 * h) for e in np.eye(len(x))], axis=1)


def _casadi(robot):
    """CasADi's evaluator: the same graphs as the compiled kernels, nothing to compile (the
    tests of a model variant used once stay fast from an empty kernel cache)."""
    return rd.dynamics(robot, backend="casadi")


@pytest.fixture(scope="module")
def dyn2r():
    return rd.dynamics(rd.models.planar_2r())


MOTORS = dict(inertia=[0.01, 0.02], ratio=[10.0, 5.0])  # B_m = I_m n_r² = (1, 0.5) kg·m²
BM = (1.0, 0.5)
FV = (0.7, 0.3)


# ---------------------------------------------------------------------------- simulation
@pytest.mark.parametrize("robot", [
    rd.models.planar_2r(),
    rd.models.planar_2r().with_motors(**MOTORS),
    pytest.param(rd.models.planar_2r().with_motors(**MOTORS, model="complete", rotor_mass=[0.5, 0.3],
                                                   rotor_transverse_inertia=[0.002, 0.001]), marks=pytest.mark.slow),
    pytest.param(rd.models.pr(), marks=pytest.mark.slow),
], ids=["2r", "2r-motors", "2r-complete-rotors", "pr"])
def test_free_motion_keeps_T_plus_U_and_runs_backwards_to_its_start(robot):
    dyn = rd.dynamics(robot)
    q0, qd0 = np.array([0.3, 0.3]), np.array([0.5, 0.5])
    run = rd.simulate(dyn, q0, qd0, 1.0)
    # T recomputed here from M (the kinetic energy of the result is not trusted)
    T = 0.5 * np.einsum("ni,nij,nj->n", run.qd, dyn.mass_matrix(run.q), run.qd)
    np.testing.assert_allclose(T, run.kinetic_energy, rtol=0, atol=1e-12 * T.max())
    E = T + run.potential_energy
    assert np.abs(E - E[0]).max() <= 1e-8 * np.abs(E).max()
    # g = ∂U/∂q: the potential energy of the result is the one of the model's gravity
    i = 400
    h = 1e-6
    q = run.q[i]
    U = lambda x: rd.simulate(dyn, x, np.zeros(2), 1e-3, dt=1e-3).potential_energy[0]  # noqa: E731
    dU = np.array([(U(q + h * e) - U(q - h * e)) / (2 * h) for e in np.eye(2)])
    np.testing.assert_allclose(dU, dyn.gravity(q), atol=1e-6)
    # time reversal: from the end state with the velocities reversed, back to the start
    back = rd.simulate(dyn, run.q[-1], -run.qd[-1], 1.0)
    np.testing.assert_allclose(back.q[-1], q0, atol=1e-7)
    np.testing.assert_allclose(back.qd[-1], -qd0, atol=1e-7)


def test_viscous_friction_dissipates_exactly_the_power_qd_Fv_qd():
    Fv = np.array(FV)  # with the motors too: E = ½ q̇ᵀ (M + B_m) q̇ + U
    dyn = rd.dynamics(rd.models.planar_2r().with_friction(viscous=Fv).with_motors(**MOTORS))
    run = rd.simulate(dyn, [0.3, 0.2], [0.5, -0.5], 2.0)
    from scipy.integrate import cumulative_trapezoid

    lost = cumulative_trapezoid(np.einsum("ni,i,ni->n", run.qd, Fv, run.qd), run.t, initial=0.0)
    assert lost[-1] > 5.0  # a real loss (8.8 J of 13 J)
    np.testing.assert_allclose(run.energy - run.energy[0], -lost, atol=1e-4)  # trapezoid's O(dt²)


@pytest.mark.parametrize("robot,name", [
    (rd.models.planar_2r(), "plain"),
    (rd.models.planar_2r().with_friction(viscous=FV).with_motors(**MOTORS), "viscous+motors"),
])
def test_computed_torques_played_open_loop_reproduce_the_trajectory(robot, name):
    """τ(t) of the inverse dynamics at the steps' midpoints, held over each step (zero-order
    hold), simulated: the trajectory comes back with an error of second order in dt."""
    dyn = rd.dynamics(robot)
    traj = rd.trajectories.quintic([0.1, 0.2], [1.0, -0.5], 1.0)
    errors = []
    for dt in (2e-3, 1e-3):
        tm = (np.arange(round(1.0 / dt)) + 0.5) * dt
        tau = dyn.inverse_dynamics(traj.evaluate(tm), traj.evaluate(tm, 1), traj.evaluate(tm, 2))
        run = rd.simulate(dyn, traj.evaluate(0.0), traj.evaluate(0.0, 1), 1.0, dt=dt, torque=tau, saturate=False)
        np.testing.assert_array_equal(run.tau[:-1], tau)  # the torques are applied as given
        errors.append(np.abs(run.q - traj.evaluate(run.t)).max())
    assert errors[1] < 1e-4
    assert 3.5 < errors[0] / errors[1] < 4.5  # O(dt²)


# ---------------------------------------------------------------------------- linearization
@pytest.mark.parametrize("friction,motors", [(False, False), pytest.param(True, False, marks=pytest.mark.slow),
                                             (True, True)], ids=["rigid", "viscous", "viscous+motors"])
def test_linearization_is_the_central_difference_of_the_hand_written_state_equations(friction, motors):
    robot = rd.models.planar_2r()
    Fv, Bm = (FV if friction else (0.0, 0.0)), (BM if motors else (0.0, 0.0))
    if friction:
        robot = robot.with_friction(viscous=FV)
    if motors:
        robot = robot.with_motors(**MOTORS)
    dyn = _casadi(robot)
    for q_e in ([-math.pi / 2, 0.0], [math.pi / 2, 0.0], [0.3, 0.7]):
        q_e = np.array(q_e)
        u_e = _g(q_e)
        lin = rd.linearize(dyn, q_e)
        np.testing.assert_allclose(lin.u_e, u_e, atol=1e-12)
        x_e = np.concatenate([q_e, [0.0, 0.0]])
        np.testing.assert_allclose(lin.A, _jac(lambda x: _xdot(x, u_e, Fv, Bm), x_e), atol=1e-7)
        np.testing.assert_allclose(lin.B, _jac(lambda u: _xdot(x_e, u, Fv, Bm), u_e), atol=1e-7)
    # along a motion: the Coriolis terms enter A(t)
    traj = rd.trajectories.quintic([0.1, 0.2], [1.0, -0.5], 1.0)
    along = rd.linearize_along(dyn, traj)
    for k in (13, 37, 80):
        x, u = np.concatenate([traj.q[k], traj.qd[k]]), along.u[k]
        np.testing.assert_allclose(u, _M(traj.q[k], Bm) @ traj.qdd[k] + _c(traj.q[k], traj.qd[k])
                                   + _g(traj.q[k]) + np.asarray(Fv) * traj.qd[k], atol=1e-12)
        np.testing.assert_allclose(along.A[k], _jac(lambda y: _xdot(y, u, Fv, Bm), x), atol=1e-7)
        np.testing.assert_allclose(along.B[k], _jac(lambda v: _xdot(x, v, Fv, Bm), u), atol=1e-7)


def test_2r_eigenvalues_are_the_closed_form_modes(dyn2r):
    down = np.array([-math.pi / 2, 0.0])
    K = _jac(_g, down)  # the stiffness of gravity at the hanging pose
    w2 = np.sort(np.linalg.eigvals(np.linalg.solve(_M(down), K)).real)  # det(K − ω² M) = 0
    assert np.all(w2 > 0)
    lin = rd.linearize(dyn2r, down)
    np.testing.assert_allclose(np.sort(lin.natural_frequencies), np.repeat(np.sqrt(w2), 2), rtol=1e-9)
    np.testing.assert_allclose(lin.eigenvalues.real, 0.0, atol=1e-9)
    assert lin.stability == "marginally stable" and lin.is_controllable
    up = rd.linearize(dyn2r, [math.pi / 2, 0.0])  # upright: the same modes, now real pairs ±√(−ω²)
    w2u = np.linalg.eigvals(np.linalg.solve(_M([math.pi / 2, 0]), _jac(_g, np.array([math.pi / 2, 0.0])))).real
    np.testing.assert_allclose(np.sort(np.abs(up.eigenvalues.real)), np.repeat(np.sort(np.sqrt(-w2u)), 2), rtol=1e-9)
    assert up.stability == "unstable"


def test_pendulum_eigenvalues_with_viscous_damping_are_the_closed_form_roots():
    m, lc, I, b = 2.0, 0.5, 0.03, 0.4
    dyn = _casadi(rd.models.pendulum(m=m, l=0.8, lc=lc, I=I).with_friction(viscous=[b]))
    J = I + m * lc**2
    lam = np.sort_complex(np.roots([J, b, m * 9.81 * lc]))  # J s² + b s + m g lc = 0
    lin = rd.linearize(dyn, [-math.pi / 2])
    np.testing.assert_allclose(np.sort_complex(lin.eigenvalues), lam, rtol=1e-10)
    np.testing.assert_allclose(lin.damping_ratios, b / (2 * math.sqrt(J * m * 9.81 * lc)), rtol=1e-10)
    assert lin.stability == "asymptotically stable"


def test_momentum_form_is_hamiltons_equations_by_central_differences(dyn2r):
    mom = rd.state_equations(dyn2r, form="momentum")
    q, qd, u = np.array([0.3, -0.4]), np.array([0.5, 1.0]), np.array([1.0, -2.0])
    x = mom.state(q, qd)
    p = _M(q) @ qd
    np.testing.assert_allclose(x[2:], p, atol=1e-13)

    def H_kin(qq):  # the kinetic part of H = ½ pᵀ M⁻¹ p + U at fixed p
        return 0.5 * p @ np.linalg.solve(_M(qq), p)

    h = 1e-6
    dH = np.array([(H_kin(q + h * e) - H_kin(q - h * e)) / (2 * h) for e in np.eye(2)])
    np.testing.assert_allclose(mom(x, u), np.concatenate([qd, -dH - _g(q) + u]), atol=1e-8)


# ---------------------------------------------------------------------------- task space
@pytest.mark.parametrize("robot,rows", [
    (rd.models.planar_2r(), (1,)),                       # redundant: 1 row, 2 joints
    pytest.param(rd.models.planar_3r(), (0, 1), marks=pytest.mark.slow),  # redundant: 2 rows, 3 joints
    (rd.models.planar_2r().with_motors(**MOTORS), (0, 1)),  # square, rotor inertia in M
], ids=["2r-height", "3r-xy", "2r-xy-motors"])
def test_operational_space_inertia_is_its_definition_and_maps_forces_to_accelerations(robot, rows):
    rng = np.random.default_rng(0)
    dyn = _casadi(robot)
    q, qd = rng.uniform(-1, 1, robot.n), rng.uniform(-1, 1, robot.n)
    cm = rd.cartesian_dynamics(dyn, q, qd, "position", rows=rows)
    J, M = cm.J, dyn.mass_matrix(q)
    np.testing.assert_allclose(cm.M_p, np.linalg.inv(J @ np.linalg.solve(M, J.T)), rtol=1e-12)
    # J̇ by central differences of J along q̇
    h = 1e-6
    Jd = ((dyn.jacobian(q + h * qd) - dyn.jacobian(q - h * qd)) / (2 * h))[list(rows)]
    np.testing.assert_allclose(cm.Jdot, Jd, atol=1e-8)
    # a task force F applied as τ = Jᵀ F gives the task acceleration ẍ with Λ ẍ + μ + p̄ = F
    F = rng.normal(size=len(rows))
    qdd = dyn.forward_dynamics(q, qd, J.T @ F)
    np.testing.assert_allclose(cm.force(J @ qdd + cm.Jdot @ qd), F, atol=1e-12)
    if cm.redundant:  # null-space torques Nᵀ τ0 do not change the task acceleration
        qdd0 = dyn.forward_dynamics(q, qd, J.T @ F + cm.N.T @ rng.normal(size=robot.n))
        np.testing.assert_allclose(J @ qdd0, J @ qdd, atol=1e-12)


@pytest.mark.slow
def test_operational_space_inertia_of_ur5_and_panda_is_its_definition():
    from tests._peers import erd

    rng = np.random.default_rng(1)
    for path, tip, task in (("ur_description/urdf/ur5_robot.urdf", None, "pose"),
                            ("panda_description/urdf/panda.urdf", "panda_link8", "pose"),
                            ("panda_description/urdf/panda.urdf", "panda_link8", "position")):
        robot = rd.Robot.from_urdf(erd(path), tip=tip)
        dyn = rd.dynamics(robot)
        q, qd = rng.uniform(-1, 1, robot.n), rng.uniform(-1, 1, robot.n)
        cm = rd.cartesian_dynamics(dyn, q, qd, task)
        J, M = cm.J, dyn.mass_matrix(q)
        Lam = np.linalg.inv(J @ np.linalg.solve(M, J.T))
        np.testing.assert_allclose(cm.M_p, Lam, rtol=1e-10, atol=1e-12 * np.abs(Lam).max())
        F = rng.normal(size=J.shape[0])
        qdd = dyn.forward_dynamics(q, qd, J.T @ F)
        np.testing.assert_allclose(cm.force(J @ qdd + cm.Jdot @ qd), F, atol=1e-10)


# ---------------------------------------------------------------------------- TOPP
WP3 = np.array([[0.0, 0.0, 0.0], [0.5, -0.4, 0.8], [1.0, 0.3, -0.2], [0.2, 0.9, 0.4]])


def _own_reachability(s, qs, qss, rows_at):
    """TOPP by reachability with every two-variable program solved by SciPy's HiGHS (not
    robodyn's Fourier–Motzkin): the controllable sets backwards, then the greedy forward pass."""
    from scipy.optimize import linprog

    N = len(s) - 1
    K = np.zeros((N + 1, 2))
    for i in range(N - 1, -1, -1):
        d = s[i + 1] - s[i]
        G, h = rows_at(i)
        G2 = np.vstack([G, [2 * d, 1], [-2 * d, -1]])
        h2 = np.concatenate([h, [K[i + 1, 1], -K[i + 1, 0]]])
        lo = linprog([0, 1], A_ub=G2, b_ub=h2, bounds=[(None, None), (0, None)], method="highs")
        hi = linprog([0, -1], A_ub=G2, b_ub=h2, bounds=[(None, None), (0, None)], method="highs")
        K[i] = [lo.fun, -hi.fun]
    x = np.zeros(N + 1)
    for i in range(N):
        d = s[i + 1] - s[i]
        G, h = rows_at(i)
        A = np.concatenate([G[:, 0], [2 * d, -2 * d]])
        b = np.concatenate([h - G[:, 1] * x[i], [K[i + 1, 1] - x[i], x[i] - K[i + 1, 0]]])
        x[i + 1] = x[i] + 2 * d * linprog([-1], A_ub=A[:, None], b_ub=b, bounds=[(None, None)], method="highs").x[0]
    sd = np.sqrt(np.maximum(x, 0.0))
    return float(np.sum(2 * np.diff(s) / (sd[:-1] + sd[1:]))), K, sd


@pytest.mark.parametrize("limits", [
    dict(qdd_max=[10.0, 12.0, 15.0]),
    dict(qd_max=[2.0, 2.5, 3.0], qdd_max=[10.0, 12.0, 15.0]),
    dict(tau_max=[80.0, 40.0, 15.0], qd_max=[2.0, 2.5, 3.0], qdd_max=[10.0, 12.0, 15.0]),
], ids=["acc", "vel+acc", "tau+vel+acc"])
def test_topp_equals_reachability_solved_by_an_lp_solver(limits):
    """The same discrete problem (torque and acceleration limits at both ends of each stage,
    velocity limits at the grid points, u constant per stage) solved with SciPy's HiGHS:
    robodyn's controllable sets, speeds and duration agree."""
    dyn = _casadi(rd.models.planar_3r())
    res = rd.time_optimal_scaling(dyn, WP3, grid=40, **limits)
    path = rd.uses.topp._path(WP3, 3)
    s = res.s
    q, qs, qss = path.evaluate(s), path.evaluate(s, 1), path.evaluate(s, 2)
    L = np.asarray(limits.get("tau_max", [np.inf] * 3))
    V = np.asarray(limits.get("qd_max", [np.inf] * 3))
    A = np.asarray(limits["qdd_max"])
    Mq = dyn.mass_matrix(q)
    a = np.einsum("kij,kj->ki", Mq, qs)
    b = np.einsum("kij,kj->ki", Mq, qss) + dyn.coriolis(q, qs)
    c = dyn.gravity(q)

    def rows_at(i):  # rows [u, x] · ≤ h of stage i: its limits at s_i, and at s_{i+1} with x_{i+1} = x + 2Δu
        G, h = [], []
        d = s[i + 1] - s[i]
        for j in range(3):
            for sg in (1, -1):
                for k, e in ((i, 0.0), (i + 1, 2 * d)):
                    G.append([sg * (qs[k, j] + e * qss[k, j]), sg * qss[k, j]])
                    h.append(A[j])
                    if np.isfinite(L[j]):
                        G.append([sg * (a[k, j] + e * b[k, j]), sg * b[k, j]])
                        h.append(L[j] - sg * c[k, j])
            if np.isfinite(V[j]) and qs[i, j] != 0:
                G.append([0.0, qs[i, j] ** 2])
                h.append(V[j] ** 2)
        return np.array(G), np.array(h)

    T, K, sd = _own_reachability(s, qs, qss, rows_at)
    np.testing.assert_allclose(res.controllable, K, atol=1e-8 * max(1.0, K.max()))
    np.testing.assert_allclose(res.sd, sd, atol=1e-8)
    assert res.duration == pytest.approx(T, rel=1e-10)


@pytest.mark.parametrize("case", ["3r-torque", "2r-motors", "2r-coulomb", "2r-coulomb-reversal"])
def test_topp_matches_toppra_on_more_paths_and_models(case):
    toppra = pytest.importorskip("toppra")
    from toppra import algorithm as ta_algo
    from toppra import constraint as ta_con

    from tests.uses.test_topp import SCHEME, _Path

    wp2 = np.array([[-math.pi / 2, 0.0], [-0.7, 0.9], [0.0, math.pi / 2]])
    fs = None
    if case == "3r-torque":
        robot, wp, L = rd.models.planar_3r(), WP3, np.array([80.0, 40.0, 15.0])
    elif case == "2r-motors":
        robot, wp, L = rd.models.planar_2r().with_motors(**MOTORS), wp2, np.array([40.0, 15.0])
    else:
        fs = np.array([2.0, 1.0])
        robot, L = rd.models.planar_2r().with_friction(coulomb=fs), np.array([40.0, 15.0])
        wp = wp2 if case == "2r-coulomb" else np.array([[-math.pi / 2, 0.0], [-0.7, 0.9], [-1.2, 0.3], [0.0, math.pi / 2]])
    dyn = _casadi(robot)
    peer = dyn if fs is None else rd.dynamics(rd.models.planar_2r())  # TOPP-RA adds the Coulomb term itself
    res = rd.time_optimal_scaling(dyn, wp, grid=100, tau_max=L)
    toppra.setup_logging("WARNING")
    con = ta_con.JointTorqueConstraint(lambda q, v, a: peer.inverse_dynamics(q, v, a), np.stack([-L, L], 1),
                                       np.zeros(dyn.n) if fs is None else fs, discretization_scheme=SCHEME)
    ref = ta_algo.TOPPRA([con], _Path(rd.uses.topp._path(wp, dyn.n)), gridpoints=res.s,
                         solver_wrapper="seidel").compute_trajectory(0, 0).duration
    # 1e-7 on smooth paths; where a joint reverses, TOPP-RA's sign at the turning point differs
    assert res.duration == pytest.approx(ref, rel=1e-7 if case != "2r-coulomb-reversal" else 1e-5)


# ---------------------------------------------------------------------------- uniform time scaling
def _fits(dyn, traj, k, L):
    tr = rd.time_scale(traj, k)  # a new inverse dynamics of the scaled motion
    return bool(np.all(np.abs(dyn.inverse_dynamics(tr.q, tr.qd, tr.qdd)) <= L * (1 + 1e-12)))


def _bisection(dyn, traj, L):
    ks = np.geomspace(0.1, 30.0, 120)
    ok = [_fits(dyn, traj, k, L) for k in ks]
    j = ok.index(True)
    assert all(ok[j:])  # no gap on this scan: the first feasible k is the answer
    a, b = ks[j - 1], ks[j]
    for _ in range(50):
        m = 0.5 * (a + b)
        a, b = (a, m) if _fits(dyn, traj, m, L) else (m, b)
    return b


@pytest.mark.parametrize("case", ["rigid", "viscous+asymmetric-coulomb", "stribeck", "motors", "one-limit"])
def test_k_min_equals_a_bisection_on_new_inverse_dynamics(case):
    r2 = rd.models.planar_2r()
    traj = rd.trajectories.cubic([-math.pi / 2, 0.0], [0.0, math.pi / 2], 0.5)
    L = np.array([50.0, 50.0])
    if case == "viscous+asymmetric-coulomb":
        r2 = r2.with_friction(viscous=[3.0, 2.0], coulomb=[(4.0, 2.0), (1.0, 3.0)])
    elif case == "stribeck":
        r2 = r2.with_friction(viscous=[1.0, 0.5], coulomb=[2.0, 1.0], static=[4.0, 2.5], stribeck_velocity=[0.3, 0.2])
    elif case == "motors":
        r2 = r2.with_motors(**MOTORS)
        traj = rd.trajectories.quintic([0.3, -0.2], [1.5, 1.0], 0.4)
        L = np.array([60.0, 25.0])
    elif case == "one-limit":
        L = np.array([np.inf, 10.0])
    dyn = _casadi(r2) if case in ("viscous+asymmetric-coulomb", "motors") else rd.dynamics(r2)
    ts = rd.min_time_scaling(dyn, traj, tau_max=L)
    k = _bisection(dyn, traj, L)
    assert ts.k == pytest.approx(k, rel=1e-11)
    assert _fits(dyn, traj, ts.k, L)  # never a k that violates a limit


# ---------------------------------------------------------------------------- optimal motion
def test_minimum_time_motion_respects_its_bounds_and_its_torques_replay_it(dyn2r):
    hang, goal = np.array([-math.pi / 2, 0.0]), np.array([0.0, math.pi / 2])
    L, V = np.array([60.0, 25.0]), np.array([4.0, 5.0])
    om = rd.optimal_motion(dyn2r, hang, goal, objective="time", tau_max=L, qd_max=V, grid=12, refine=False)
    assert np.all(np.abs(om.tau) <= L * (1 + 1e-9))  # exactly on the held inputs
    assert np.all(np.abs(om.qd) <= V * (1 + 1e-6))   # at the nodes, to IPOPT's tolerance
    assert om.energy == pytest.approx(np.sum(om.tau**2) * om.T / om.grid, rel=1e-12)
    # the held torques played open loop by robodyn's own RK4 (not the DOP853 self-check)
    m = 40
    run = rd.simulate(dyn2r, hang, np.zeros(2), om.T, dt=om.T / (om.grid * m), torque=np.repeat(om.tau, m, axis=0),
                      saturate=False)
    np.testing.assert_allclose(run.q[::m], om.q, atol=1e-4)
    np.testing.assert_allclose(run.qd[-1], 0.0, atol=1e-3)
    np.testing.assert_allclose(run.q[-1], goal, atol=1e-4)
    # between the nodes the speed limit holds within the discretization (measured 0.3 % on 12 intervals)
    assert np.abs(run.qd).max(axis=0).max() <= 1.01 * V.max()
    assert np.all(np.abs(run.qd).max(axis=0) <= V * 1.01)
    # not slower than the time-optimal motion along the straight line (a feasible motion of the problem)
    line = rd.time_optimal_scaling(dyn2r, np.array([hang, goal]), tau_max=L, qd_max=V, grid=200)
    assert om.T < line.duration


# ============================================================================ defects found
def test_sweep_ratio_on_a_robot_with_motors_changes_the_rotor_inertia():
    """Defect: a sweep over ``ratio`` on a robot that already had motors replaced the ratios
    but kept the old coupling Γ = diag(old n_r), so B_m = Γᵀ diag(I_m) Γ — and every number of
    every point — stayed those of the old ratios, silently."""
    base = rd.models.planar_2r().with_motors([0.01, 0.02], [10.0, 5.0])
    job = rd.SweepJob("inverse_dynamics_along", base, qf=[1.0, 0.5], T=0.5)
    table = rd.sweep(job, {"ratio": [5.0, 20.0]}, client="serial", progress=False)
    traj = rd.trajectories.cubic([0.0, 0.0], [1.0, 0.5], 0.5, samples=201)
    assert table["error"].isna().all()
    for i, ratio in enumerate((5.0, 20.0)):
        ref = rd.inverse_dynamics_along(rd.dynamics(rd.models.planar_2r().with_motors([0.01, 0.02], [ratio, ratio])), traj)
        np.testing.assert_allclose(table.loc[i, ["peak_tau.1", "peak_tau.2"]].to_numpy(float), ref.peak(), rtol=1e-12)


def test_sweep_ratio_on_coupled_motors_is_refused():
    """A coupled transmission's Γ is not a function of the ratios: varying them is ambiguous."""
    from robodyn.uses.sweep import _robot_for

    coupled = rd.models.planar_2r().with_motors([0.01, 0.02], [10.0, 5.0], coupling=np.array([[10.0, 0.0], [3.0, 5.0]]))
    with pytest.raises(rd.ArgumentError, match="ratio"):
        _robot_for(coupled, {"ratio": 20.0})
    # motor_inertia alone keeps the coupling and is fine
    r = _robot_for(coupled, {"motor_inertia": 0.03})
    np.testing.assert_allclose(r.motors.reflected_inertia, coupled.motors.coupling.T @ np.diag([0.03, 0.03])
                               @ coupled.motors.coupling)


@pytest.mark.parametrize("q,qd,what", [([np.nan, 0.5], [0.0, 0.0], "q"), ([np.inf, 0.5], [0.0, 0.0], "q"),
                                       ([0.3, 0.5], [np.nan, 0.0], "qd")])
def test_cartesian_dynamics_refuses_non_finite_states(dyn2r, q, qd, what):
    """Defect: NaN or inf in q gave NumPy's 'SVD did not converge' (LinAlgError) from deep
    inside; NaN in q̇ gave a model full of NaN without a word."""
    with pytest.raises(rd.ArgumentError, match=f"cartesian_dynamics: {what} "):
        rd.cartesian_dynamics(dyn2r, q, qd, "position", rows=(0, 1))


def test_linearize_along_refuses_non_finite_samples_and_bad_time_grids(dyn2r):
    """Defect: NaN states returned A(t), B(t) full of NaN, a time grid going backwards or an
    empty motion were accepted silently."""
    z = np.zeros((4, 2))
    t = np.arange(4.0) * 0.1
    for name, arrays in (("q", (z + np.nan, z, z)), ("qd", (z, z + np.inf, z)), ("qdd", (z, z, z - np.inf))):
        with pytest.raises(rd.ArgumentError, match=f"linearize_along: {name} "):
            rd.linearize_along(dyn2r, t, *arrays)
    for bad in (np.array([0.0, 0.2, 0.1, 0.3]), np.array([0.0, 0.1, 0.1, 0.3]), np.array([0.0, np.nan, 0.2, 0.3])):
        with pytest.raises(rd.ArgumentError, match="linearize_along: t "):
            rd.linearize_along(dyn2r, bad, z, z, z)
    with pytest.raises(rd.ArgumentError, match="linearize_along: .*at least one sample"):
        rd.linearize_along(dyn2r, np.zeros(0), np.zeros((0, 2)), np.zeros((0, 2)), np.zeros((0, 2)))


def test_trajectories_with_no_joints_are_refused():
    """Defect: ``quintic([], [], 1)`` returned a trajectory of zero joints."""
    for build in (rd.trajectories.cubic, rd.trajectories.quintic):
        with pytest.raises(rd.ShapeError, match="q0 and qf"):
            build([], [], 1.0)


@pytest.mark.parametrize("option,value", [("tol", -1.0), ("tol", math.nan), ("tol", 0.0), ("smoothing", math.nan),
                                          ("smoothing", -1e-3), ("smoothing", 0.0)])
def test_optimal_motion_refuses_bad_solver_options(dyn2r, option, value):
    """Defect: ``tol=-1`` reached IPOPT and came back as CasADi's RuntimeError; a NaN or
    negative ``smoothing`` was accepted (and used as tanh(q̇/ε) on a robot with Coulomb friction)."""
    with pytest.raises(rd.ArgumentError, match=option):
        rd.optimal_motion(dyn2r, [0.0, 0.0], [0.5, 0.5], tau_max=[60.0, 25.0], grid=4, refine=False, **{option: value})


@pytest.mark.parametrize("path,limits", [
    ("cubic", dict(tau_max=[50.0, 50.0])),                       # `robodyn scale planar_2r`'s TOPP
    ("cubic", dict(qdd_max=[20.0, 20.0])),
    ("two waypoints", dict(tau_max=[50.0, 50.0])),
])
def test_topp_motion_keeps_its_limits_between_the_grid_points(dyn2r, path, limits):
    """Defect: the limits were imposed at each stage's first grid point only (collocation), with
    the stage's s̈ held up to the next point. Where the path starts with q' = 0 (the cubic that
    `robodyn scale` parameterizes) the torque row at s = 0 does not bound s̈ at all: the first
    stage got s̈ = 109 (∝ 1/Δs) and the returned motion needed 3.0× the torque limit, at 200 stages
    and still 2.85× at 3200 — no convergence. On the two-waypoint path the excess was 47 % at 200
    stages. Now the limits hold at both ends of every stage (TOPP-RA's "interpolation" scheme)."""
    if path == "cubic":
        path = rd.trajectories.cubic([-math.pi / 2, 0.0], [0.0, math.pi / 2], 0.5)
    else:
        path = np.array([[-math.pi / 2, 0.0], [0.0, math.pi / 2]])
    res = rd.time_optimal_scaling(dyn2r, path, grid=200, **limits)
    tr = res.trajectory
    t = np.linspace(0.0, res.duration, 20001)
    q, qd, qdd = tr.evaluate(t), tr.evaluate(t, 1), tr.evaluate(t, 2)
    if "tau_max" in limits:
        ratio = np.abs(dyn2r.inverse_dynamics(q, qd, qdd)) / np.asarray(limits["tau_max"])
    else:
        ratio = np.abs(qdd) / np.asarray(limits["qdd_max"])
    assert ratio.max() <= 1.001
    assert ratio.max() >= 1.0 - 1e-6  # and still time-optimal: some limit is reached


def test_topp_equals_toppra_with_the_same_discretization():
    toppra = pytest.importorskip("toppra")
    from toppra import algorithm as ta_algo
    from toppra import constraint as ta_con
    from toppra.constraint import DiscretizationType

    from tests.uses.test_topp import _Path

    dyn = rd.dynamics(rd.models.planar_2r())
    path = rd.trajectories.cubic([-math.pi / 2, 0.0], [0.0, math.pi / 2], 0.5)
    L, A = np.array([50.0, 50.0]), np.array([40.0, 60.0])
    res = rd.time_optimal_scaling(dyn, path, grid=100, tau_max=L, qdd_max=A)
    toppra.setup_logging("WARNING")
    scheme = DiscretizationType.Interpolation
    cons = [ta_con.JointTorqueConstraint(lambda q, v, a: dyn.inverse_dynamics(q, v, a), np.stack([-L, L], 1),
                                         np.zeros(2), discretization_scheme=scheme),
            ta_con.JointAccelerationConstraint(np.stack([-A, A], 1), discretization_scheme=scheme)]
    ref = ta_algo.TOPPRA(cons, _Path(path), gridpoints=res.s, solver_wrapper="seidel").compute_trajectory(0, 0)
    assert res.duration == pytest.approx(ref.duration, rel=1e-6)  # measured 1.0e-7


@pytest.mark.parametrize("smooth,m", [(4, 2), (6, 2), (6, 3), (8, 4)])
def test_natural_spline_through_few_points_is_their_polynomial(smooth, m):
    """Defect: with natural ends (``rest=False``, the default of ``from_samples``/``load`` and the
    path through waypoints of ``time_optimal_scaling``) and m ≤ (k − 1)/2 points the spline's
    conditions are dependent (rank 5 of 6 for the quintic through 2 points): SciPy returned one
    of infinitely many interpolants (through 2 points a parabola, q̈ = (−1.27, 1.14) on the 2R's
    lecture move) or raised its LinAlgError. The natural spline, the interpolant of least
    ∫ (q^{((k+1)/2)})² dt, is then the polynomial of degree m − 1 through the points."""
    t = np.linspace(0.0, 1.3, m)
    q = np.stack([np.cos(3 * t), 1.0 + t - 2 * t**2], axis=1)
    sp = rd.trajectories.spline(t, q, smooth=smooth, rest=False)
    tt = np.linspace(0.0, 1.3, 41)
    ref = np.stack([np.polyval(np.polyfit(t, q[:, j], m - 1), tt) for j in range(2)], axis=1)
    np.testing.assert_allclose(sp.evaluate(tt), ref, atol=1e-12)
    np.testing.assert_allclose(sp.evaluate(t), q, atol=1e-13)
    traj = rd.trajectories.from_samples(t, q, smooth=smooth)
    np.testing.assert_allclose(traj.evaluate(tt), ref, atol=1e-12)


def test_topp_through_two_waypoints_follows_the_straight_segment(dyn2r):
    a, b = np.array([-math.pi / 2, 0.0]), np.array([0.0, math.pi / 2])
    res = rd.time_optimal_scaling(dyn2r, np.array([a, b]), tau_max=[50.0, 50.0], grid=50)
    q = res.trajectory.evaluate(np.linspace(0.0, res.duration, 101))
    lam = (q - a) @ (b - a) / ((b - a) @ (b - a))
    np.testing.assert_allclose(q, a + lam[:, None] * (b - a), atol=1e-12)  # on the chord
    assert np.all(np.diff(lam) >= -1e-12)


@pytest.mark.slow
def test_topp_on_the_ur5_with_its_urdf_limits_matches_toppra_and_keeps_them():
    toppra = pytest.importorskip("toppra")
    from toppra import algorithm as ta_algo
    from toppra import constraint as ta_con

    from tests._peers import erd
    from tests.uses.test_topp import SCHEME, _Path

    ur5 = rd.Robot.from_urdf(erd("ur_description/urdf/ur5_robot.urdf"))
    dyn = rd.dynamics(ur5)
    L, V = ur5.limits.tau_max, ur5.limits.qd_max  # the defaults: 150/28 N·m, 3.15-3.2 rad/s
    wp = np.array([np.zeros(6), [0.8, -0.5, 0.6, 0.4, 0.3, 0.2], [0.2, -1.0, 1.2, -0.3, 0.6, 0.0]])
    res = rd.time_optimal_scaling(dyn, wp, grid=100)
    toppra.setup_logging("WARNING")
    cons = [ta_con.JointTorqueConstraint(lambda q, v, a: dyn.inverse_dynamics(q, v, a), np.stack([-L, L], 1),
                                         np.zeros(6), discretization_scheme=SCHEME),
            ta_con.JointVelocityConstraint(np.stack([-V, V], 1))]
    ref = ta_algo.TOPPRA(cons, _Path(rd.uses.topp._path(wp, 6)), gridpoints=res.s,
                         solver_wrapper="seidel").compute_trajectory(0, 0).duration
    assert res.duration == pytest.approx(ref, rel=1e-7)  # measured 3.5e-9
    t = np.linspace(0.0, res.duration, 20001)
    tr = res.trajectory
    tau = dyn.inverse_dynamics(tr.evaluate(t), tr.evaluate(t, 1), tr.evaluate(t, 2))
    assert (np.abs(tau) / L).max() <= 1.0 + 1e-4       # measured 2.1e-5
    assert (np.abs(tr.evaluate(t, 1)) / V).max() <= 1.002  # at the grid points only: measured 0.07 % between
