"""Trajectories: closed forms, exact derivatives, limits of the profiles, splines, files."""

from __future__ import annotations

import numpy as np
import pytest
from scipy.interpolate import PPoly

import robodyn as rd
from robodyn.uses import trajectories as tr


def builders():
    rng = np.random.default_rng(3)
    t_via = np.array([0.0, 0.4, 1.1, 1.5, 2.0])
    return {
        "cubic": tr.cubic([0.1, -0.3], [1.0, 0.5], 0.7, qd0=[0.2, 0.0]),
        "quintic": tr.quintic([0.1, -0.3], [1.0, 0.5], 0.7, qdd0=[1.0, -2.0]),
        "trapezoidal": tr.trapezoidal([0.0, 0.0], [1.0, -2.0], qd_max=[1.0, 1.5], qdd_max=[2.0, 3.0]),
        "double_s": tr.double_s([0.0, 0.0], [1.0, -2.0], qd_max=1.0, qdd_max=2.0, qddd_max=8.0),
        "spline_c2": tr.spline(t_via, rng.normal(size=(5, 2)), smooth=2),
        "spline_c4": tr.spline(t_via, rng.normal(size=(5, 2)), smooth=4, rest=False),
    }


@pytest.mark.parametrize("name", list(builders()))
def test_every_derivative_equals_central_differences(name):
    traj = builders()[name]
    T = traj.duration
    # away from breakpoints (where a derivative may jump)
    t = np.linspace(0.013 * T, 0.987 * T, 37)
    t = t[np.min(np.abs(t[:, None] - traj.breakpoints[None, :]), axis=1) > 1e-3 * T]
    h = 1e-5 * T
    for k in range(1, 5):
        fd = (traj.evaluate(t + h, k - 1) - traj.evaluate(t - h, k - 1)) / (2 * h)
        exact = traj.evaluate(t, k)
        scale = max(1.0, np.abs(exact).max())
        assert np.abs(fd - exact).max() <= 1e-6 * scale * max(1.0, 1e-2 / T**k), (name, k)


def test_cubic_and_quintic_closed_forms_and_boundary_conditions():
    T = 0.5
    t = np.linspace(0.0, T, 11)
    tau = t / T
    c = tr.cubic([0.0], [2.0], T, samples=11)
    np.testing.assert_allclose(c.q[:, 0], 2.0 * (3 * tau**2 - 2 * tau**3), atol=1e-14)
    np.testing.assert_allclose(c.qd.max(), 1.5 * 2.0 / T, rtol=1e-12)
    q = tr.quintic([0.0], [2.0], T, samples=11)
    np.testing.assert_allclose(q.q[:, 0], 2.0 * (10 * tau**3 - 15 * tau**4 + 6 * tau**5), atol=1e-14)
    np.testing.assert_allclose(q.qdd[[0, -1]], 0.0, atol=1e-12)
    # non-rest ends are met
    c2 = tr.quintic([0.0, 1.0], [1.0, 0.0], 1.0, qd0=[1.0, -1.0], qdf=[0.5, 0.0], qdd0=[0.0, 3.0], qddf=[-1.0, 0.0])
    np.testing.assert_allclose(c2.evaluate(0.0, 1), [1.0, -1.0], atol=1e-12)
    np.testing.assert_allclose(c2.evaluate(1.0, 1), [0.5, 0.0], atol=1e-12)
    np.testing.assert_allclose(c2.evaluate(0.0, 2), [0.0, 3.0], atol=1e-12)
    np.testing.assert_allclose(c2.evaluate(1.0, 2), [-1.0, 0.0], atol=1e-12)


def test_batches_are_batch_first():
    q0 = np.zeros((4, 3, 2))
    qf = np.arange(24.0).reshape(4, 3, 2)
    traj = tr.cubic(q0, qf, 2.0, samples=21)
    assert traj.batch_shape == (4, 3) and traj.q.shape == (4, 3, 21, 2)
    np.testing.assert_allclose(traj.q[..., -1, :], qf)
    one = tr.cubic(q0[2, 1], qf[2, 1], 2.0, samples=21)
    np.testing.assert_allclose(traj[2, 1].q, one.q, atol=1e-13)
    assert traj.evaluate(1.0).shape == (4, 3, 2)


@pytest.mark.parametrize("limits", [
    dict(qd_max=[1.0, 1.5], qdd_max=[2.0, 3.0]),  # cruise reached
    dict(qd_max=[10.0, 10.0], qdd_max=[2.0, 0.5]),  # triangular
])
def test_trapezoidal_is_the_fastest_straight_line_within_every_joints_limits(limits):
    q0, qf = np.array([0.0, 0.0]), np.array([1.0, -2.0])
    traj = tr.trapezoidal(q0, qf, **limits, samples=4001)
    vmax, amax = np.array(limits["qd_max"]), np.array(limits["qdd_max"])
    v = np.abs(traj.qd).max(axis=0)
    a = np.abs(traj.evaluate(np.linspace(0, traj.duration, 4001)[1:-1], 2)).max(axis=0)
    assert np.all(v <= vmax * (1 + 1e-12)) and np.all(a <= amax * (1 + 1e-12))
    # the tightest joint is at its limit (minimum time), in velocity or in acceleration
    assert np.isclose((v / vmax).max(), 1.0) or np.isclose((a / amax).max(), 1.0)
    assert np.isclose((a / amax).max(), 1.0)
    np.testing.assert_allclose(traj.q[-1], qf, atol=1e-12)
    np.testing.assert_allclose(traj.qd[[0, -1]], 0.0, atol=1e-12)
    # straight line: q(t) − q0 is parallel to qf − q0
    d = (traj.q - q0) / (qf - q0)
    np.testing.assert_allclose(d[:, 0], d[:, 1], atol=1e-12)


def test_trapezoidal_with_a_duration_and_too_short_a_duration():
    fast = tr.trapezoidal([0.0], [1.0], qd_max=1.0, qdd_max=2.0)
    assert fast.duration == pytest.approx(1.5)  # 1/v + v/a
    slow = tr.trapezoidal([0.0], [1.0], qd_max=1.0, qdd_max=2.0, T=3.0)
    assert slow.duration == pytest.approx(3.0)
    assert np.abs(slow.qdd).max() == pytest.approx(2.0)
    np.testing.assert_allclose(slow.q[-1], [1.0], atol=1e-12)
    with pytest.raises(rd.ArgumentError, match="shorter than the minimum time 1.5 s"):
        tr.trapezoidal([0.0], [1.0], qd_max=1.0, qdd_max=2.0, T=1.0)


@pytest.mark.parametrize("h, expected", [
    (10.0, 10 / 5 + 10 / 30 + 5 / 10),  # v, a reached: T = h/v + Ta, Ta = a/j + v/a
    (0.01, 4 * (0.01 / (2 * 30)) ** (1 / 3)),  # neither: T = 4 Tj, Tj = (h/(2j))^(1/3)
])
def test_double_s_minimum_time_in_closed_form_and_limits(h, expected):
    traj = tr.double_s([0.0], [h], qd_max=5.0, qdd_max=10.0, qddd_max=30.0, samples=20001)
    assert traj.duration == pytest.approx(expected, rel=1e-12)
    t = traj.t[1:-1]
    assert np.abs(traj.qd).max() <= 5.0 * (1 + 1e-12)
    assert np.abs(traj.evaluate(t, 2)).max() <= 10.0 * (1 + 1e-12)
    assert np.abs(traj.evaluate(t, 3)).max() <= 30.0 * (1 + 1e-12)
    np.testing.assert_allclose(traj.q[-1], [h], atol=1e-12)
    np.testing.assert_allclose(traj.qdd[[0, -1]], 0.0, atol=1e-9)
    # acceleration is continuous at every breakpoint
    for x in traj.breakpoints[1:-1]:
        e = 1e-9
        assert abs(traj.evaluate(x - e, 2)[0] - traj.evaluate(x + e, 2)[0]) < 1e-6


def test_double_s_acceleration_plateau_without_cruise():
    # a reached but not v: T = 2 Ta, a Ta² − a Tj Ta − h = 0
    h, v, a, j = 1.0, 5.0, 2.0, 10.0
    traj = tr.double_s([0.0], [h], qd_max=v, qdd_max=a, qddd_max=j)
    Tj = a / j
    Ta = (a * Tj + np.sqrt((a * Tj) ** 2 + 4 * a * h)) / (2 * a)
    assert traj.duration == pytest.approx(2 * Ta, rel=1e-12)
    assert np.abs(traj.qd).max() < v


@pytest.mark.parametrize("smooth", [1, 2, 3, 4, 6])
def test_splines_interpolate_and_are_as_smooth_as_asked(smooth):
    rng = np.random.default_rng(smooth)
    t = np.array([0.0, 0.3, 0.9, 1.2, 2.0, 2.2])
    q = rng.normal(size=(6, 3))
    traj = tr.spline(t, q, smooth=smooth)
    np.testing.assert_allclose(traj.evaluate(t), q, atol=1e-10)
    np.testing.assert_allclose(traj.evaluate(np.array([0.0, 2.2]), 1), 0.0, atol=1e-9)  # rest
    e = 1e-7
    for x in t[1:-1]:
        for k in range(smooth + 1):
            left, right = traj.evaluate(x - e, k), traj.evaluate(x + e, k)
            scale = max(1.0, np.abs(traj.evaluate(x, k + 1)).max())
            assert np.abs(left - right).max() < 1e-4 * scale, (x, k)


def test_time_scaling_scales_every_derivative_exactly():
    traj = tr.quintic([0.0, 1.0], [2.0, -1.0], 0.5, samples=51)
    k = 2.0
    slow = rd.time_scale(traj, k)
    assert slow.duration == 1.0 and slow.t.size == 51
    for m in range(5):
        np.testing.assert_allclose(slow.derivative_on_grid(m), traj.derivative_on_grid(m) / k**m, atol=1e-12)


def test_grids_and_evaluation_errors():
    traj = tr.cubic([0.0], [1.0], 1.0)
    g = traj.with_grid(dt=0.3)
    np.testing.assert_allclose(g.t, [0.0, 0.3, 0.6, 0.9, 1.0])
    assert traj.with_grid(samples=3).t.tolist() == [0.0, 0.5, 1.0]
    with pytest.raises(rd.ArgumentError, match=r"t must lie in \[0, 1\] s"):
        traj.evaluate(1.5)
    with pytest.raises(rd.ArgumentError, match="strictly increasing"):
        traj.with_grid([0.0, 0.5, 0.5])
    with pytest.raises(rd.ArgumentError, match="T must be a positive number"):
        tr.cubic([0.0], [1.0], -1.0)
    with pytest.raises(rd.ArgumentError, match="finite"):
        tr.cubic([np.nan], [1.0], 1.0)
    with pytest.raises(rd.ShapeError, match="q0 and qf"):
        tr.cubic([0.0, 1.0], [1.0, 2.0, 3.0], 1.0)
    with pytest.raises(rd.ArgumentError, match="qdd_max must be > 0"):
        tr.trapezoidal([0.0], [1.0], qd_max=1.0, qdd_max=0.0)
    with pytest.raises(rd.ArgumentError, match="no motion"):
        tr.double_s([1.0], [1.0], qd_max=1.0, qdd_max=1.0, qddd_max=1.0)
    with pytest.raises(rd.ArgumentError, match="smooth must be an integer"):
        tr.spline([0.0, 1.0], [[0.0], [1.0]], smooth=0)
    with pytest.raises(rd.ShapeError, match=r"q must have shape \(\.\.\., 2, n\)"):
        tr.spline([0.0, 1.0], [[0.0], [1.0], [2.0]])


@pytest.mark.parametrize("suffix", [".npz", ".csv"])
def test_files_round_trip(tmp_path, suffix):
    traj = tr.quintic([0.0, 0.2], [1.0, -0.4], 1.0, samples=201)
    path = traj.save(tmp_path / f"motion{suffix}")
    back = tr.load(path)
    np.testing.assert_allclose(back.t, traj.t, atol=1e-12)
    np.testing.assert_allclose(back.q, traj.q, atol=1e-9)
    # the interpolant's derivatives are close to the motion's (sampled at 5 ms)
    np.testing.assert_allclose(back.qd[5:-5], traj.qd[5:-5], atol=1e-4)


def test_bad_trajectory_files_name_the_file(tmp_path):
    p = tmp_path / "bad.csv"
    p.write_text("time,a\n0,1\n1,2\n")
    with pytest.raises(rd.DescriptionError, match="bad.csv.*header 't, q1"):
        tr.load(p)
    p = tmp_path / "x.txt"
    p.write_text("")
    with pytest.raises(rd.DescriptionError, match="must end in .npz or .csv"):
        tr.load(p)


def _scipy(traj, t, d):
    """SciPy's own evaluation of the trajectory's PPoly, ``(..., N, n)``."""
    return np.moveaxis(traj.pp(np.asarray(t, float), nu=d), 0, -2)


@pytest.mark.parametrize("name", list(builders()) + ["batch", "one_piece_7_joints", "many_pieces", "negative_zeros"])
def test_the_fast_evaluation_is_scipys_to_the_last_bit(name):
    rng = np.random.default_rng(11)
    if name == "batch":
        traj = tr.cubic(rng.normal(size=(3, 2, 4)), rng.normal(size=(3, 2, 4)), 1.3, samples=57)
    elif name == "one_piece_7_joints":
        traj = tr.quintic(np.zeros(7), rng.normal(size=7), 2.0, samples=10_000)
    elif name == "negative_zeros":  # −0.0 coefficients: SciPy's sums give +0.0
        c = np.array([[[-0.0, 1.0]], [[-0.0, -0.0]], [[-0.0, 2.0]]])
        traj = rd.Trajectory(PPoly(c, [0.0, 1.0]), samples=11)
    elif name == "many_pieces":  # more pieces than the per-piece path takes: SciPy's search
        traj = tr.from_samples(np.linspace(0.0, 1.0, 300), rng.normal(size=(300, 2)))
    else:
        traj = builders()[name].with_grid(samples=777)
    for d in range(7):  # beyond the degree too (exact zeros)
        got = traj.evaluate(traj.t, d)
        assert got.flags.c_contiguous and got.shape == traj.batch_shape + (traj.t.size, traj.n)
        ref = _scipy(traj, traj.t, d)
        assert np.array_equal(got, ref) and np.array_equal(np.signbit(got), np.signbit(ref)), (name, d)
    assert all(np.array_equal(a, _scipy(traj, traj.t, d)) for d, a in enumerate(traj.jet(4)))
    # unsorted times (SciPy's search) and a scalar time
    t = traj.t[::-1][::7]
    assert np.array_equal(traj.evaluate(t, 1), _scipy(traj, t, 1))
    assert np.array_equal(traj.evaluate(0.3 * traj.duration, 2), _scipy(traj, [0.3 * traj.duration], 2)[..., 0, :])

