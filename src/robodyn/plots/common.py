"""What every figure shares: an off-screen figure, PNG output, the style."""

from __future__ import annotations

import io
from typing import Any

__all__ = ["figure", "png"]


def figure(rows: int = 1, cols: int = 1, *, width: float = 7.0, height: float = 3.2, **kw: Any) -> tuple[Any, Any]:
    """A new off-screen figure and its axes (no pyplot state: safe in threads and servers)."""
    from matplotlib.figure import Figure

    fig = Figure(figsize=(width, height * rows), layout="constrained")
    axes = fig.subplots(rows, cols, squeeze=False, **kw)
    return fig, axes


def png(fig: Any, *, dpi: int = 110) -> bytes:
    """The figure as PNG bytes."""
    from matplotlib.backends.backend_agg import FigureCanvasAgg

    FigureCanvasAgg(fig)
    buf = io.BytesIO()
    fig.savefig(buf, format="png", dpi=dpi)
    return buf.getvalue()
