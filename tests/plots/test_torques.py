"""Figures draw off screen and give PNG bytes with one panel per joint."""

from __future__ import annotations

from robodyn.plots import png, scaling_figure
from robodyn.uses.lecture import scaling_example


def test_the_scaling_figure_has_a_panel_per_joint_and_the_limits():
    fig = scaling_figure(scaling_example(samples=101))
    axes = fig.get_axes()
    assert len(axes) == 2
    labels = [line.get_label() for line in axes[0].get_lines()]
    assert "limit" in labels and any("k_min" in lab for lab in labels)
    data = png(fig)
    assert data[:8] == b"\x89PNG\r\n\x1a\n" and len(data) > 10_000
