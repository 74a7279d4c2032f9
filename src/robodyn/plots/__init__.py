"""Figures of robodyn's results (matplotlib, imported only here, when a figure is drawn).

Every function takes results that are already computed and returns a ``matplotlib.figure.Figure``
(drawn off screen with the Agg backend); :func:`png` turns one into PNG bytes for a report.
"""

from __future__ import annotations

from robodyn.plots.animation import animation_gif, chain_points, planar_projection
from robodyn.plots.common import png
from robodyn.plots.motion import motion_figure, optimal_figure
from robodyn.plots.structure import eigenvalue_figure, structure_figure
from robodyn.plots.torques import scaling_figure, torque_figure

__all__ = ["png", "torque_figure", "scaling_figure", "motion_figure", "optimal_figure", "structure_figure",
           "eigenvalue_figure", "animation_gif", "chain_points", "planar_projection"]
