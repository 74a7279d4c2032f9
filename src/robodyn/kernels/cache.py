"""The kernel cache on disk: what it holds, and clearing it (``robodyn cache info|clear``).

The cache folder (:func:`robodyn.kernels.build.cache_dir`: ``$ROBODYN_CACHE_DIR``, else
``$XDG_CACHE_HOME/robodyn/kernels`` or ``~/.cache/robodyn/kernels``) holds one library
``rd_<kernel>_<hash>.so`` per kernel, model and build configuration, each with its integrity
record ``.json``, and the shared driver that runs them, ``robodyn_shim_<hash>.so`` (one per
compiler, Python and machine; rebuilt on first use after a clear). Nothing removes old ones by itself: a library is small (tens to hundreds of
kB) but a sweep over many robots makes many. :func:`clear` removes them — all, or those not
used for some days (by access time, or modification time where the file system does not keep
access times) — and leaves every other file alone.
"""

from __future__ import annotations

import os
import re
import time
from pathlib import Path
from typing import NamedTuple

from robodyn.errors import ArgumentError
from robodyn.kernels.build import RECORD_SUFFIX, cache_dir

__all__ = ["CacheInfo", "info", "clear"]

_LIBRARY = re.compile(r"(?:rd_[a-z0-9_]+|robodyn_shim)_[0-9a-f]{32}\.so")


class CacheInfo(NamedTuple):
    """What the cache folder holds."""

    folder: Path
    libraries: int
    bytes: int
    by_kernel: dict[str, int]
    oldest: float | None  #: last use of the least recently used library (POSIX time), or None
    newest: float | None

    def __str__(self) -> str:
        if not self.libraries:
            return f"kernel cache {self.folder}: empty"
        lines = [
            f"kernel cache {self.folder}: {self.libraries} libraries, {self.bytes / 1e6:.1f} MB",
            f"  last used from {time.strftime('%Y-%m-%d %H:%M', time.localtime(self.oldest))} "
            f"to {time.strftime('%Y-%m-%d %H:%M', time.localtime(self.newest))}",
        ]
        for k, c in sorted(self.by_kernel.items(), key=lambda kv: -kv[1]):
            lines.append(f"  {c:6d}  {k}")
        return "\n".join(lines)


def _libraries(folder: Path) -> list[Path]:
    try:
        return [p for p in folder.iterdir() if _LIBRARY.fullmatch(p.name) and p.is_file()]
    except FileNotFoundError:
        return []
    except OSError as exc:
        raise ArgumentError(f"kernel cache {folder}: cannot be read ({exc.strerror or exc})") from None


def _last_use(p: Path) -> float:
    st = p.stat()
    return max(st.st_atime, st.st_mtime)


def info(folder: str | os.PathLike[str] | None = None) -> CacheInfo:
    """What the cache folder (default: the configured one) holds."""
    root = Path(folder) if folder is not None else cache_dir()
    libs = _libraries(root)
    size = 0
    kinds: dict[str, int] = {}
    times = []
    for p in libs:
        rec = p.with_suffix(RECORD_SUFFIX)
        size += p.stat().st_size + (rec.stat().st_size if rec.exists() else 0)
        kind = p.name[: -len("_" + "0" * 32 + ".so")]
        kinds[kind] = kinds.get(kind, 0) + 1
        times.append(_last_use(p))
    return CacheInfo(root, len(libs), size, kinds, min(times) if times else None, max(times) if times else None)


def clear(folder: str | os.PathLike[str] | None = None, *, older_than_days: float | None = None) -> int:
    """Remove cached kernel libraries and their records; returns how many libraries went.

    Parameters
    ----------
    folder : path, optional
        Default: the configured cache folder.
    older_than_days : float, optional
        Only those not used for this many days (≥ 0); default: all.
    """
    if older_than_days is not None:
        if isinstance(older_than_days, bool) or not isinstance(older_than_days, (int, float)) or not older_than_days >= 0:
            raise ArgumentError(f"older_than_days must be a number >= 0, got {older_than_days!r}")
    root = Path(folder) if folder is not None else cache_dir()
    cutoff = None if older_than_days is None else time.time() - 86400.0 * float(older_than_days)
    removed = 0
    for p in _libraries(root):
        if cutoff is not None and _last_use(p) >= cutoff:
            continue
        for f in (p.with_suffix(RECORD_SUFFIX), p):  # the record first: a reader then rebuilds
            try:
                f.unlink()
            except FileNotFoundError:
                pass
            except OSError as exc:
                raise ArgumentError(f"kernel cache: cannot remove {f} ({exc.strerror or exc})") from None
        removed += 1
    return removed
