"""The structure grid, the eigenvalue figure and the planar animation (GIF)."""

from __future__ import annotations

import io

import numpy as np
import pytest

import robodyn as rd
from robodyn.plots import (animation_gif, chain_points, eigenvalue_figure, planar_projection, png,
                           structure_figure)


def test_chain_points_of_the_2r_are_its_closed_form_kinematics(rng):
    robot = rd.models.planar_2r()  # l1 = 1, l2 = 0.8 m, moving in the base's x-y plane
    q = rng.uniform(-np.pi, np.pi, (7, 2))
    P = chain_points(robot, q)
    assert P.shape == (7, 4, 3)
    elbow = np.column_stack([np.cos(q[:, 0]), np.sin(q[:, 0]), np.zeros(7)])
    hand = elbow + 0.8 * np.column_stack([np.cos(q.sum(1)), np.sin(q.sum(1)), np.zeros(7)])
    np.testing.assert_allclose(P[:, 0], 0.0, atol=1e-15)
    np.testing.assert_allclose(P[:, 1], elbow, atol=1e-12)
    np.testing.assert_allclose(P[:, 2], hand, atol=1e-12)
    np.testing.assert_allclose(P[:, 3], hand, atol=1e-12)  # the tool sits at the last frame
    xy, axes = planar_projection(P)
    np.testing.assert_array_equal(axes, [[1, 0, 0], [0, 1, 0]])
    np.testing.assert_allclose(xy, P[..., :2], atol=1e-15)


@pytest.mark.parametrize("name, planar", [("planar_3r", True), ("pr", True), ("spatial_3r", False),
                                          ("puma560", False)])
def test_planar_projection_tells_planar_robots(name, planar, rng):
    m = rd.models.get(name)
    P = chain_points(m, rng.uniform(-1, 1, (20, m.n)))
    assert (planar_projection(P) is not None) == planar


def test_chain_points_errors():
    with pytest.raises(rd.ArgumentError, match=r"chain_points: q must be \(N, 2\), got \(3, 3\)"):
        chain_points(rd.models.planar_2r(), np.zeros((3, 3)))
    with pytest.raises(rd.ArgumentError, match="chain_points: needs a serial robot"):
        chain_points(rd.models.parallelogram(), np.zeros((1, 2)))


def test_animation_is_a_gif_of_the_motion():
    from PIL import Image

    t = np.linspace(0.0, 1.0, 101)
    q = np.column_stack([np.sin(2 * t), t])
    xy = planar_projection(chain_points(rd.models.planar_2r(), q))[0]
    gif = animation_gif(xy, t, frames=12, title="test")
    assert gif[:6] == b"GIF89a"
    im = Image.open(io.BytesIO(gif))
    assert im.n_frames == 12 and im.info["loop"] == 0
    assert abs(im.info["duration"] - 1000 / 11) <= 1  # real time: 1 s over 11 intervals
    im.seek(0)
    first = np.asarray(im.convert("RGB")).astype(int)
    im.seek(11)
    last = np.asarray(im.convert("RGB")).astype(int)
    assert np.abs(first - last).sum() > 0  # the arm moved
    with pytest.raises(rd.ArgumentError, match=r"animation_gif: xy must be \(N, k, 2\)"):
        animation_gif(xy[..., :1], t)
    with pytest.raises(rd.ArgumentError, match="frames must be an integer >= 2"):
        animation_gif(xy, t, frames=1)


def test_structure_figure_colours_the_kinds():
    from matplotlib.colors import to_rgb

    from robodyn.plots.structure import KIND_COLORS

    fig = structure_figure([["variable", "zero"], ["zero", "constant"]], [["m11(q2)", "0"], ["0", "m22"]])
    img = fig.axes[0].images[0].get_array()
    np.testing.assert_allclose(img[0, 0], to_rgb(KIND_COLORS["variable"]))
    np.testing.assert_allclose(img[1, 1], to_rgb(KIND_COLORS["constant"]))
    np.testing.assert_allclose(img[0, 1], to_rgb(KIND_COLORS["zero"]))
    assert [t.get_text() for t in fig.axes[0].texts] == ["m11(q2)", "0", "0", "m22"]
    assert png(fig).startswith(b"\x89PNG")
    with pytest.raises(rd.ArgumentError, match="square"):
        structure_figure([["zero", "zero"]])
    with pytest.raises(rd.ArgumentError, match=r"unknown kinds \['diagonal'\]"):
        structure_figure([["diagonal"]])


def test_eigenvalue_figure_one_and_two_joints():
    from robodyn.analysis import inertia_map

    one = inertia_map(rd.models.planar_2r(), points=21, backend="casadi")
    fig = eigenvalue_figure(one, unit="kg·m²", joint_units=["rad"])
    lines = fig.axes[0].get_lines()
    np.testing.assert_allclose(lines[1].get_ydata(), one.eigenvalues[:, 1])
    assert fig.axes[0].get_xlabel() == "q2 [rad]" and "4.236" in fig.axes[0].get_title()
    two = inertia_map(rd.models.planar_3r(), points=5, backend="casadi")
    fig2 = eigenvalue_figure(two)
    assert len(fig2.axes) == 4  # two maps and their colour bars
    np.testing.assert_allclose(fig2.axes[0].collections[0].get_array().reshape(5, 5), two.lambda_min.T)
