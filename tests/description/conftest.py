"""Fixtures and helpers for the description tests."""

from __future__ import annotations

import importlib.metadata
import site
import sys
from pathlib import Path

import pytest

_ERD = Path("cmeel.prefix") / "share" / "example-robot-data" / "robots"


def _erd_root() -> Path | None:
    """The example-robot-data ``robots`` folder inside site-packages, if installed."""
    candidates: list[Path] = []
    try:
        dist = importlib.metadata.distribution("example-robot-data")
        candidates.append(Path(str(dist.locate_file(""))))
    except importlib.metadata.PackageNotFoundError:
        pass
    dirs = list(sys.path)
    try:
        dirs += site.getsitepackages()
    except AttributeError:  # pragma: no cover - virtualenvs without site.getsitepackages
        pass
    candidates += [Path(d) for d in dirs if d]
    for c in candidates:
        if (c / _ERD).is_dir():
            return c / _ERD
    return None


def erd_path(relative: str) -> Path:
    """Path of an example-robot-data file, e.g. ``"ur_description/urdf/ur5_robot.urdf"``.

    Skips the calling test when example-robot-data (or that file) is not installed.
    """
    root = _erd_root()
    if root is None:
        pytest.skip("example-robot-data is not installed")
    p = root / relative
    if not p.is_file():
        pytest.skip(f"example-robot-data has no {relative}")
    return p
