"""An animation (GIF) of a planar robot's motion: the links as a polyline, drawn from the joint
positions computed by the robot's forward kinematics."""

from __future__ import annotations

import io
from typing import Any

import numpy as np

from robodyn.errors import ArgumentError

__all__ = ["chain_points", "planar_projection", "animation_gif"]


def chain_points(robot: Any, q: Any) -> np.ndarray:
    """Positions of the base, every joint frame and the tool of a serial ``robot`` along ``q``.

    Parameters
    ----------
    robot : Robot
    q : (N, n) array
        Joint positions, rad or m.

    Returns
    -------
    (N, n + 2, 3) array
        Base origin, link frames 1..n (DH frame i / URDF child link), tool point; m.
    """
    import casadi as ca

    from robodyn.graphs.kinematics import link_poses, tip_pose

    if not hasattr(robot, "joints") or not hasattr(robot, "link_frames"):
        raise ArgumentError(f"chain_points: needs a serial robot (rd.Robot), got {type(robot).__name__}")
    q = np.atleast_2d(np.asarray(q, float))
    if q.ndim != 2 or q.shape[1] != robot.n:
        raise ArgumentError(f"chain_points: q must be (N, {robot.n}), got {q.shape}")
    s = ca.SX.sym("q", robot.n)
    pts = [ca.SX.zeros(3, 1)] + [P.p for P in link_poses(robot, s)] + [tip_pose(robot, s).p]
    f = ca.Function("chain_points", [s], [ca.horzcat(*pts)]).map(q.shape[0])
    out = np.asarray(f(q.T))  # (3, N * (n + 2))
    return out.reshape(3, q.shape[0], robot.n + 2, order="C").transpose(1, 2, 0)


def planar_projection(points: np.ndarray, *, tol: float = 1e-9) -> tuple[np.ndarray, np.ndarray] | None:
    """The 2-D coordinates of ``points`` ``(N, k, 3)`` in their plane, or None when they do not lie
    in one plane (relative tolerance ``tol`` of the largest extent).

    Returns ``(xy, axes)``: ``xy`` ``(N, k, 2)`` and the plane's two unit axes ``(2, 3)`` in the
    base frame (for a robot moving in its base's x–y plane, x and y).
    """
    P = np.asarray(points, float).reshape(-1, 3)
    centre = P.mean(axis=0)
    _, s, vt = np.linalg.svd(P - centre, full_matrices=False)
    if s[0] == 0.0 or s[2] > tol * s[0]:
        return None
    normal = vt[2]
    k = int(np.argmax(np.abs(normal)))
    if abs(abs(normal[k]) - 1.0) < 1e-9:  # a coordinate plane of the base: keep the base's axes
        axes = np.eye(3)[[j for j in range(3) if j != k]]
    else:
        axes = vt[:2].copy()
    xy = np.asarray(points, float) @ axes.T
    return xy, axes


def animation_gif(xy: np.ndarray, t: np.ndarray, *, title: str = "", fps: int = 15, frames: int = 45,
                  size: float = 3.6, dpi: int = 64, trace: bool = True) -> bytes:
    """A GIF of a planar chain moving: ``xy`` ``(N, k, 2)`` (base, joints, tool; m) at times
    ``t`` ``(N,)`` (s), resampled to at most ``frames`` evenly spaced frames played in real time
    (``fps`` only when all times are equal). Drawn with matplotlib (the axes once, the links per
    frame by blitting) and written by Pillow, as matplotlib's PillowWriter does, about 10 times
    faster than redrawing each frame.

    Returns
    -------
    bytes
        The GIF file.
    """
    from robodyn.plots.common import figure

    xy = np.asarray(xy, float)
    t = np.asarray(t, float)
    if xy.ndim != 3 or xy.shape[2] != 2 or t.shape != (xy.shape[0],):
        raise ArgumentError(f"animation_gif: xy must be (N, k, 2) with t (N,), got {xy.shape} and {t.shape}")
    if not (isinstance(frames, int) and frames >= 2 and isinstance(fps, int) and fps >= 1):
        raise ArgumentError(f"animation_gif: frames must be an integer >= 2 and fps >= 1, got {frames!r}, {fps!r}")
    idx = np.unique(np.round(np.linspace(0, len(t) - 1, min(frames, len(t)))).astype(int))
    fig, axes = figure(width=size, height=size)
    ax = axes[0, 0]
    reach = float(np.max(np.abs(xy))) * 1.1 or 1.0
    ax.set_xlim(-reach, reach)
    ax.set_ylim(-reach, reach)
    ax.set_aspect("equal")
    ax.grid(alpha=0.3)
    ax.set_xlabel("x [m]", fontsize=8)
    ax.set_ylabel("y [m]", fontsize=8)
    ax.tick_params(labelsize=7)
    if title:
        ax.set_title(title, fontsize=9)
    (links,) = ax.plot([], [], "-o", color="C0", linewidth=3, markersize=5, markerfacecolor="k")
    (path,) = ax.plot([], [], "-", color="C1", linewidth=1, alpha=0.7)
    label = ax.text(0.02, 0.95, "", transform=ax.transAxes, fontsize=8, va="top")
    from matplotlib.backends.backend_agg import FigureCanvasAgg
    from PIL import Image

    canvas = FigureCanvasAgg(fig)
    fig.set_dpi(dpi)
    for art in (links, path, label):
        art.set_animated(True)  # drawn per frame over the saved background (blitting)
    canvas.draw()
    fig.set_layout_engine("none")  # keep the first layout for every frame
    background = canvas.copy_from_bbox(fig.bbox)
    images = []
    for k in idx:
        canvas.restore_region(background)
        links.set_data(xy[k, :, 0], xy[k, :, 1])
        if trace:
            path.set_data(xy[: k + 1, -1, 0], xy[: k + 1, -1, 1])
        label.set_text(f"t = {t[k]:.2f} s")
        for art in (path, links, label):
            fig.draw_artist(art)
        rgba = np.asarray(canvas.buffer_rgba())
        images.append(Image.fromarray(rgba[..., :3].copy()).quantize(colors=64, method=Image.Quantize.MEDIANCUT))
    buf = io.BytesIO()
    duration = int(round(1000.0 * (t[-1] - t[0]) / max(len(idx) - 1, 1))) if t[-1] > t[0] else int(1000 / fps)
    images[0].save(buf, format="GIF", save_all=True, append_images=images[1:], duration=max(duration, 20),
                   loop=0, optimize=False)
    return buf.getvalue()
