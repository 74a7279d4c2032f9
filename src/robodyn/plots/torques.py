"""Torques along a motion against the limits, and the lecture's time-scaling figure."""

from __future__ import annotations

from typing import Any, Sequence

import numpy as np

from robodyn.plots.common import figure

__all__ = ["torque_figure", "scaling_figure"]


def torque_figure(profiles: Sequence[Any], labels: Sequence[str], *, title: str = "") -> Any:
    """One panel per joint: τ_i(t) of each :class:`robodyn.TorqueProfile`, the limits ±τ_max,i
    dashed, and each profile's gravity part dotted."""
    n = profiles[0].tau.shape[-1]
    fig, axes = figure(n, 1, height=2.4)
    colors = ["C0", "C1", "C2", "C3"]
    for i in range(n):
        ax = axes[i, 0]
        for k, (p, lab) in enumerate(zip(profiles, labels)):
            c = colors[k % len(colors)]
            ax.plot(p.t, p.tau[:, i], color=c, label=lab)
            ax.plot(p.t, p.gravity[:, i], color=c, linestyle=":", linewidth=1.0, label=f"{lab}: gravity part")
        lim = profiles[0].tau_max[i]
        if np.isfinite(lim):
            for s in (1, -1):
                ax.axhline(s * lim, color="k", linestyle="--", linewidth=1.0, label="limit" if s == 1 else None)
        name = profiles[0].joint_names[i]
        ax.set_ylabel(f"τ{i + 1} ({name}) [N·m]")
        ax.grid(alpha=0.3)
        if i == 0:
            ax.legend(fontsize=7, ncol=3, loc="upper right")
            if title:
                ax.set_title(title)
    axes[-1, 0].set_xlabel("t [s]")
    return fig


def scaling_figure(example: Any) -> Any:
    """The lecture's example (:func:`robodyn.uses.lecture.scaling_example`): the original
    motion, scaled by k and by the minimal k, against the limits."""
    profiles = [example.original, example.scaled, example.minimal]
    labels = [
        f"T = {example.original.trajectory.duration:g} s",
        f"k = {example.k:g} (T = {example.scaled.trajectory.duration:g} s)",
        f"k_min = {example.k_min:.4g} (T = {example.minimal.trajectory.duration:.4g} s)",
    ]
    return torque_figure(profiles, labels, title="Uniform time scaling of a cubic rest-to-rest motion (planar 2R)")
