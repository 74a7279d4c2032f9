"""Joint motion and the optimal motion's torques against their bounds."""

from __future__ import annotations

from typing import Any, Sequence

import numpy as np

from robodyn.plots.common import figure

__all__ = ["motion_figure", "optimal_figure"]


def motion_figure(t: np.ndarray, q: np.ndarray, names: Sequence[str], *, qd: np.ndarray | None = None,
                  title: str = "") -> Any:
    """Joint positions (and velocities, when given) against time, one curve per joint."""
    rows = 1 if qd is None else 2
    fig, axes = figure(rows, 1, height=2.6)
    for i, nm in enumerate(names):
        axes[0, 0].plot(t, q[:, i], label=nm)
        if qd is not None:
            axes[1, 0].plot(t, qd[:, i], label=nm)
    axes[0, 0].set_ylabel("q [rad or m]")
    axes[0, 0].legend(fontsize=7, ncol=min(len(names), 4))
    if qd is not None:
        axes[1, 0].set_ylabel("q̇ [rad/s or m/s]")
    for ax in axes[:, 0]:
        ax.grid(alpha=0.3)
    axes[-1, 0].set_xlabel("t [s]")
    if title:
        axes[0, 0].set_title(title)
    return fig


def optimal_figure(motion: Any, names: Sequence[str]) -> Any:
    """An :class:`robodyn.OptimalMotion`: the held inputs against their bounds (one panel per
    input, steps as applied) and the joint motion."""
    nu = motion.tau.shape[1]
    fig, axes = figure(nu + 1, 1, height=2.2)
    for i in range(nu):
        ax = axes[i, 0]
        ax.step(motion.t, np.append(motion.tau[:, i], motion.tau[-1, i]), where="post", color="C0",
                label=f"u{i + 1}")
        lim = motion.tau_max[i]
        if np.isfinite(lim):
            for s in (1, -1):
                ax.axhline(s * lim, color="k", linestyle="--", linewidth=1.0, label="bound" if s == 1 else None)
        ax.set_ylabel(f"u{i + 1} [N·m]")
        ax.grid(alpha=0.3)
        if i == 0:
            what = "minimum time" if motion.objective == "time" else "minimum energy"
            ax.set_title(f"{what}: T = {motion.T:.4g} s, ∫uᵀu dt = {motion.energy:.4g}")
            ax.legend(fontsize=7, loc="upper right")
    ax = axes[nu, 0]
    for i, nm in enumerate(names):
        ax.plot(motion.t, motion.q[:, i], label=nm)
    ax.set_ylabel("q [rad or m]")
    ax.set_xlabel("t [s]")
    ax.grid(alpha=0.3)
    ax.legend(fontsize=7, ncol=min(len(names), 4))
    return fig
