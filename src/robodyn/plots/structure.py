"""The structure of M(q) as a grid, and the eigenvalue range of M over the workspace."""

from __future__ import annotations

from typing import Any, Sequence

import numpy as np

from robodyn.errors import ArgumentError
from robodyn.plots.common import figure

__all__ = ["structure_figure", "eigenvalue_figure", "KIND_COLORS"]

#: cell colour of each kind of entry
KIND_COLORS = {"zero": "#ffffff", "constant": "#9ecae1", "variable": "#fdae6b"}


def structure_figure(kinds: Sequence[Sequence[str]], labels: Sequence[Sequence[str]] | None = None, *,
                     title: str = "structure of M(q)") -> Any:
    """M(q) as an n×n grid: each cell coloured by its kind (white zero, blue constant, orange
    variable) and, for n ≤ 8, labelled (e.g. ``m12(q2)``, what the entry depends on).

    Parameters
    ----------
    kinds : (n, n) nested sequence of str
        ``"zero"``, ``"constant"`` or ``"variable"`` per entry.
    labels : (n, n) nested sequence of str, optional
        Text of each cell (default: none).
    title : str
    """
    kinds = [list(r) for r in kinds]
    n = len(kinds)
    if n == 0 or any(len(r) != n for r in kinds):
        raise ArgumentError("structure_figure: kinds must be a square n×n grid")
    bad = {k for r in kinds for k in r} - set(KIND_COLORS)
    if bad:
        raise ArgumentError(f"structure_figure: unknown kinds {sorted(bad)} (zero, constant, variable)")
    from matplotlib.colors import to_rgb
    from matplotlib.patches import Patch

    side = min(1.0 + 0.9 * n, 7.0)
    fig, axes = figure(width=side + 1.6, height=side)
    ax = axes[0, 0]
    img = np.array([[to_rgb(KIND_COLORS[k]) for k in row] for row in kinds])
    ax.imshow(img, interpolation="nearest")
    ax.set_xticks(range(n), [str(j + 1) for j in range(n)])
    ax.set_yticks(range(n), [str(i + 1) for i in range(n)])
    ax.set_xticks(np.arange(-0.5, n), minor=True)
    ax.set_yticks(np.arange(-0.5, n), minor=True)
    ax.grid(which="minor", color="#555", linewidth=0.8)
    ax.tick_params(which="minor", length=0)
    ax.xaxis.tick_top()
    if labels is not None and n <= 8:
        size = 9 if n <= 3 else 7
        for i in range(n):
            for j in range(n):
                if labels[i][j]:
                    ax.text(j, i, labels[i][j], ha="center", va="center", fontsize=size)
    ax.set_title(title, fontsize=10)
    used = [k for k in KIND_COLORS if any(k in r for r in kinds)]
    ax.legend(handles=[Patch(facecolor=KIND_COLORS[k], edgecolor="#555", label=k) for k in used],
              loc="upper left", bbox_to_anchor=(1.02, 1.0), fontsize=8, frameon=False)
    return fig


def eigenvalue_figure(imap: Any, *, title: str = "", unit: str = "kg·m² or kg",
                      joint_units: Any = None) -> Any:
    """An :class:`robodyn.analysis.InertiaMap`: over one varied joint, every eigenvalue of M
    against it and the band [λ_min, λ_max] shaded; over two, λ_min and λ_max as colour maps
    with the extremes marked. ``unit``: of the eigenvalues; ``joint_units``: of each varied joint
    (default "rad or m")."""
    names = [f"q{j + 1}" for j in imap.joints]
    ju = list(joint_units) if joint_units is not None else ["rad or m"] * len(names)
    r = imap.range
    head = title or f"{imap.name}: eigenvalues of M(q), range [{r.lambda_min:.4g}, {r.lambda_max:.4g}]"
    if len(imap.joints) == 1:
        fig, axes = figure(height=3.0)
        ax = axes[0, 0]
        x = imap.axes[0]
        ax.fill_between(x, imap.lambda_min, imap.lambda_max, color="C0", alpha=0.15, label="[λ_min, λ_max]")
        for k in range(imap.eigenvalues.shape[-1]):
            ax.plot(x, imap.eigenvalues[:, k], color=f"C{k % 10}", label=f"λ{k + 1}")
        ax.set_xlabel(f"{names[0]} [{ju[0]}]")
        ax.set_ylabel(f"λ(M) [{unit}]")
        ax.grid(alpha=0.3)
        ax.legend(fontsize=7, ncol=min(imap.eigenvalues.shape[-1] + 1, 5))
        ax.set_title(head, fontsize=10)
        return fig
    if len(imap.joints) != 2:
        raise ArgumentError(f"eigenvalue_figure: a map over 1 or 2 joints, got {len(imap.joints)}")
    fig, axes = figure(1, 2, width=8.0, height=3.4)
    x, y = imap.axes
    for ax, data, what, at in ((axes[0, 0], imap.lambda_min, "λ_min", r.q_min), (axes[0, 1], imap.lambda_max, "λ_max", r.q_max)):
        mesh = ax.pcolormesh(x, y, np.asarray(data).T, shading="nearest", cmap="viridis")
        fig.colorbar(mesh, ax=ax, label=f"{what} [{unit}]")
        ax.plot(at[imap.joints[0]], at[imap.joints[1]], marker="x", color="r", markersize=8)
        ax.set_xlabel(f"{names[0]} [{ju[0]}]")
        ax.set_ylabel(f"{names[1]} [{ju[1]}]")
        ax.set_title(what, fontsize=9)
    fig.suptitle(head, fontsize=10)
    return fig
