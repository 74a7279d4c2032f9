"""Cached kernel libraries carry an integrity record; damaged ones are rebuilt, never loaded.

Each case damages one real cached library (or its record) in a copy of a cache built once for
the module, then runs robodyn in a child interpreter, so that a crash of the dynamic loader
(SIGBUS on a truncated library) would fail the test instead of killing pytest.
"""

from __future__ import annotations

import json
import os
import shutil
import signal
import stat
import sys
from pathlib import Path

import pytest

import robodyn as rd
from robodyn.kernels import build

from tests.kernels._subprocess import PROBE_KERNELS, assert_numbers, cache_warnings, probe, run_python

pytestmark = pytest.mark.skipif(build.compiler() is None, reason="no C compiler")


@pytest.fixture(scope="module")
def template(tmp_path_factory) -> Path:
    """A cache folder holding the probe's three pendulum kernels, built once (in a child)."""
    folder = tmp_path_factory.mktemp("cache_template")
    report = probe(folder, build=f"dyn.build({PROBE_KERNELS!r})")
    assert report["backend"] == "compiled" and not report["warnings"]
    return folder


@pytest.fixture
def cache(template, tmp_path, monkeypatch) -> Path:
    folder = tmp_path / "cache"
    shutil.copytree(template, folder)
    # a fresh record of folders: an earlier test of this process may have fallen back to a
    # private folder that holds intact copies of these libraries (they would be found there)
    monkeypatch.setattr(build, "_folders", build._Folders())
    return folder


def gravity_library(cache: Path) -> Path:
    (lib,) = (cache / "kernels").glob("rd_gravity_*.so")
    return lib


def test_every_library_has_a_matching_record(template):
    libs = sorted((template / "kernels").glob("rd_*.so"))
    assert [p.name.split("_")[1] for p in libs] == ["gravity", "inverse", "mass"]
    for lib in libs:
        rec = json.loads(build.record_path(lib).read_text())
        assert rec["library"] == lib.name and rec["size"] == lib.stat().st_size
        assert build.check_library(lib) is None
    assert not list((template / "kernels").glob(".staged_*"))  # nothing left half-written
    assert not list((template / "kernels").glob("build_*"))


def test_a_truncated_library_would_crash_a_plain_load(cache):
    """The hazard the records guard against: ctypes on a truncated library dies of SIGBUS."""
    lib = gravity_library(cache)
    os.truncate(lib, lib.stat().st_size // 2)
    proc = run_python(f"import ctypes; ctypes.CDLL({str(lib)!r})", None)
    assert proc.returncode == -signal.SIGBUS


def _damage_truncate(lib: Path) -> None:
    os.truncate(lib, lib.stat().st_size // 2)


def _damage_empty(lib: Path) -> None:
    lib.write_bytes(b"")


def _damage_garbage_same_size(lib: Path) -> None:
    lib.write_bytes(os.urandom(lib.stat().st_size))


def _damage_garbage_other_size(lib: Path) -> None:
    lib.write_bytes(b"\x7fELF" + os.urandom(5000))


def _damage_delete_record(lib: Path) -> None:
    build.record_path(lib).unlink()


def _damage_garble_record(lib: Path) -> None:
    build.record_path(lib).write_bytes(b"{not json")


def _damage_record_of_another_library(lib: Path) -> None:
    other = next(p for p in lib.parent.glob("rd_mass_matrix_*.so"))
    shutil.copyfile(build.record_path(other), build.record_path(lib))


DAMAGES = {
    "truncated": (_damage_truncate, r"it has \d+ bytes, its record says \d+: truncated or overwritten"),
    "empty": (_damage_empty, r"it is empty"),
    "garbage, same size": (_damage_garbage_same_size, r"its SHA-256 differs from its record"),
    "garbage, other size": (_damage_garbage_other_size, r"it has 5004 bytes, its record says"),
    "record deleted": (_damage_delete_record, r"its integrity record is missing"),
    "record garbled": (_damage_garble_record, r"its integrity record is garbled"),
    "record of another library": (_damage_record_of_another_library, r"its integrity record is garbled"),
}


@pytest.mark.parametrize("damage", list(DAMAGES))
def test_a_damaged_library_is_rebuilt_with_one_warning(cache, damage):
    import re

    lib = gravity_library(cache)
    make_damage, reason = DAMAGES[damage]
    make_damage(lib)
    assert build.check_library(lib) is not None
    report = probe(cache)  # a crash would fail here (non-zero return code)
    assert report["backend"] == "compiled"
    assert_numbers(report)
    (warning,) = cache_warnings(report)
    assert len(report["warnings"]) == 1
    assert warning.startswith(f"robodyn: the cached kernel library {lib} is damaged (")
    assert re.search(reason, warning), warning
    assert warning.endswith("; rebuilding it")
    assert build.check_library(lib) is None  # repaired on disk


def test_a_repaired_library_loads_silently_in_the_next_process(cache):
    lib = gravity_library(cache)
    _damage_truncate(lib)
    assert len(cache_warnings(probe(cache))) == 1
    again = probe(cache)
    assert again["warnings"] == []
    assert_numbers(again)


def test_garbage_with_a_forged_record_is_refused_by_the_loader_and_rebuilt(cache):
    """A record that matches garbage (written by hand) passes the check; the loader's refusal
    is then the signal: the library is rebuilt after one warning."""
    lib = gravity_library(cache)
    level = json.loads(build.record_path(lib).read_text())["cpu_level"]
    blob = b"\x7fELF" + b"\0" * 4000 + (build._LEVEL_MARK + level + "\0").encode()  # claims the level too
    lib.write_bytes(blob)
    build.record_path(lib).write_bytes(build._record_bytes(lib.name, blob, level))
    assert build.check_library(lib) is None
    report = probe(cache)
    assert_numbers(report)
    (warning,) = cache_warnings(report)
    assert f"the cached kernel library {lib} is damaged (the loader refuses it:" in warning
    assert build.check_library(lib) is None and lib.read_bytes() != blob


def test_a_library_that_still_cannot_be_loaded_after_a_fresh_build_raises(tmp_path):
    """A 'compiler' that writes garbage: the fresh library cannot be loaded -> KernelBuildError."""
    fake = tmp_path / "fakecc"
    fake.write_text(
        f"#!{sys.executable}\n"
        "import sys\n"
        "args = sys.argv[1:]\n"
        "if '--version' in args:\n"
        "    print('fakecc 1.0'); sys.exit(0)\n"
        "open(args[args.index('-o') + 1], 'wb').write(b'not a shared library')\n"
    )
    fake.chmod(fake.stat().st_mode | stat.S_IXUSR)
    code = (
        "import robodyn as rd\n"
        "try:\n"
        "    rd.dynamics(rd.models.pendulum()).gravity([0.3])\n"
        "except rd.KernelBuildError as exc:\n"
        "    print('KernelBuildError:', exc)\n"
    )
    proc = run_python(code, tmp_path / "cache", CC=str(fake))
    assert proc.returncode == 0, proc.stderr
    out = proc.stdout
    # the shared driver is the first library built (every kernel library runs through it)
    assert "KernelBuildError: kernel robodyn_shim (the shared driver): the freshly compiled library " in out
    assert "cannot be loaded (" in out and "mounted noexec" in out
    assert "KernelCacheWarning" not in proc.stderr  # a plain cache miss: nothing was damaged


def test_a_damaged_library_is_never_handed_to_the_loader_in_process(cache, monkeypatch):
    """In process: the damaged library is not loaded (the loader is where SIGBUS strikes); the
    rebuilt one is. (The library was built by a child: this process never mapped the original.)"""
    monkeypatch.setenv("ROBODYN_CACHE_DIR", str(cache))
    lib = gravity_library(cache)
    os.truncate(lib, lib.stat().st_size // 2)
    damaged = lib.read_bytes()
    loaded = []
    real = build._dlopen

    def spy(path, *args):
        loaded.append(path.read_bytes() == damaged)
        return real(path, *args)

    monkeypatch.setattr(build, "_dlopen", spy)
    robot = rd.models.pendulum()
    with pytest.warns(rd.KernelCacheWarning, match=r"is damaged \(it has \d+ bytes.*truncated or overwritten\); rebuilding it"):
        g = rd.Dynamics(robot).gravity([0.1])
    assert loaded == [False]  # one load, of the rebuilt library
    assert build.check_library(lib) is None
    assert g == pytest.approx(rd.dynamics(robot, backend="casadi").gravity([0.1]), rel=1e-12)
