"""An unusable kernel cache folder: a private temporary folder, or CasADi's evaluator, after one
warning; never a raw OSError.

Cases: ``ROBODYN_CACHE_DIR`` set to a regular file, to ``/dev/null``, to a folder whose
``kernels`` is a file, to a folder that is really read-only for the child process (root
included: the child runs without CAP_DAC_OVERRIDE, see :func:`unwritable_prefix`), a write that
fails after the probe (simulated), and no writable folder at all (simulated by pointing
Python's temporary folder at ``/dev/null`` as well).
"""

from __future__ import annotations

import os
import shutil
import warnings
from pathlib import Path

import numpy as np
import pytest

import robodyn as rd
from robodyn.kernels import build
from robodyn.kernels import dynamics as kd

from tests.kernels._subprocess import (
    PROBE_KERNELS, assert_numbers, cache_warnings, probe, reference, run_python,
)

pytestmark = pytest.mark.skipif(build.compiler() is None, reason="no C compiler")

FALLBACK = (
    r"robodyn: the kernel cache folder {folder} cannot be used \({why}\); compiled kernels go to a "
    r"private temporary folder (?P<private>\S+) for this process \(removed at exit\)\. Set "
    r"ROBODYN_CACHE_DIR to a writable folder to keep them\."
)


@pytest.fixture
def fresh_folders(monkeypatch):
    """This process's cache-folder state, fresh (no private folder yet, nothing warned)."""
    state = build._Folders()
    monkeypatch.setattr(build, "_folders", state)
    monkeypatch.setattr(kd, "_warned_no_folder", set())
    yield state
    if state.private is not None:
        shutil.rmtree(state.private, ignore_errors=True)


def _recorded(fn):
    with warnings.catch_warnings(record=True) as caught:
        warnings.simplefilter("always")
        value = fn()
    return value, [str(w.message) for w in caught if issubclass(w.category, rd.KernelCacheWarning)]


def _pendulum_numbers(dyn, names=PROBE_KERNELS) -> dict:
    q, qd, qdd = np.array([0.3]), np.array([0.5]), np.array([1.0])
    args = {"gravity": (q,), "mass_matrix": (q,), "inverse_dynamics": (q, qd, qdd)}
    return {name: getattr(dyn, name)(*args[name]).tolist() for name in names}


def _regular_file(tmp_path: Path) -> tuple[Path, str]:
    f = tmp_path / "not_a_folder"
    f.write_text("x")
    return f, f"{f} exists and is not a folder"


def _dev_null(tmp_path: Path) -> tuple[Path, str]:
    return Path("/dev/null"), "/dev/null exists and is not a folder"


def _kernels_is_a_file(tmp_path: Path) -> tuple[Path, str]:
    (tmp_path / "kernels").write_text("x")
    return tmp_path, f"{tmp_path / 'kernels'} exists and is not a folder"


UNUSABLE = {"regular file": _regular_file, "/dev/null": _dev_null, "kernels is a file": _kernels_is_a_file}


@pytest.mark.parametrize("case", list(UNUSABLE))
def test_an_unusable_folder_falls_back_to_a_private_one(case, tmp_path, monkeypatch, fresh_folders):
    import re

    folder, why = UNUSABLE[case](tmp_path)
    monkeypatch.setenv("ROBODYN_CACHE_DIR", str(folder))
    dyn = rd.Dynamics(rd.models.pendulum())
    numbers, caught = _recorded(lambda: _pendulum_numbers(dyn, ("gravity", "mass_matrix")))
    assert dyn.backend == "compiled"
    assert len(caught) == 1, caught  # one warning for two kernels
    m = re.fullmatch(FALLBACK.format(folder=re.escape(str(folder / "kernels")), why=re.escape(why)), caught[0])
    assert m, caught[0]
    private = Path(m["private"])
    assert private == fresh_folders.private and private.is_dir()
    assert sorted(p.name.split("_")[1] for p in private.glob("rd_*.so")) == ["gravity", "mass"]
    ref = reference()
    for name in numbers:
        np.testing.assert_allclose(numbers[name], ref[name], rtol=1e-12)
    # a second kernel set reuses the private folder's libraries, silently
    _, again = _recorded(lambda: rd.Dynamics(rd.models.pendulum()).gravity([0.3]))
    assert again == []


def test_a_write_that_fails_after_the_probe_falls_back_too(tmp_path, monkeypatch, fresh_folders):
    """Simulated: the probe succeeds, staging the library fails (as on a disk that fills up or
    turns read-only meanwhile); the library is compiled into the private folder instead."""
    import errno
    import tempfile

    monkeypatch.setenv("ROBODYN_CACHE_DIR", str(tmp_path))
    real = tempfile.mkstemp

    def mkstemp(*args, **kwargs):
        if kwargs.get("prefix") == ".staged_" and Path(kwargs["dir"]) == tmp_path / "kernels":
            raise OSError(errno.EROFS, "Read-only file system")
        return real(*args, **kwargs)

    monkeypatch.setattr(tempfile, "mkstemp", mkstemp)
    dyn = rd.Dynamics(rd.models.pendulum())
    g, caught = _recorded(lambda: dyn.gravity([0.3]))
    assert len(caught) == 1
    assert f"the kernel cache folder {tmp_path / 'kernels'} cannot be used (Read-only file system)" in caught[0]
    assert g.tolist() == pytest.approx(reference()["gravity"], rel=1e-12)
    assert list(fresh_folders.private.glob("rd_gravity_*.so"))
    assert not list((tmp_path / "kernels").glob("*.so")) and not list((tmp_path / "kernels").glob(".staged_*"))


def test_no_writable_folder_at_all_falls_back_to_casadi(monkeypatch, fresh_folders):
    """Simulated for the temporary folder (``tempfile.tempdir`` = /dev/null): CasADi's
    evaluator after one warning; ``backend="compiled"`` raises instead."""
    import tempfile

    monkeypatch.setenv("ROBODYN_CACHE_DIR", "/dev/null")
    monkeypatch.setattr(tempfile, "tempdir", "/dev/null")
    dyn = rd.dynamics(rd.models.pendulum())
    assert dyn.backend == "compiled"
    numbers, caught = _recorded(lambda: (_pendulum_numbers(dyn), dyn.build()))
    assert dyn.backend == "casadi"
    assert len(caught) == 1, caught
    assert caught[0].startswith(
        "robodyn: no folder can hold compiled kernels: the cache folder /dev/null/kernels (/dev/null exists "
        "and is not a folder) and a private temporary folder (/dev/null exists and is not a folder). "
        "CasADi's in-process evaluator is used instead"
    )
    ref = reference()
    for name in ref:
        np.testing.assert_allclose(numbers[0][name], ref[name], rtol=1e-12)
    _, again = _recorded(lambda: rd.Dynamics(rd.models.pendulum()).gravity([0.3]))
    assert again == []  # one warning per process
    with pytest.raises(rd.KernelBuildError, match=r"backend='compiled' was asked for, but no folder can hold compiled kernels"):
        rd.dynamics(rd.models.pendulum(), backend="compiled").gravity([0.3])


def test_build_all_kernels_with_an_unusable_folder(tmp_path, monkeypatch, fresh_folders):
    """``robodyn tour``-like: ``rd.dynamics(robot).build()`` (threads) then the methods."""
    bad, _ = _regular_file(tmp_path)
    monkeypatch.setenv("ROBODYN_CACHE_DIR", str(bad))
    robot = rd.models.pendulum()
    (dyn, caught) = _recorded(lambda: rd.dynamics(robot).build())
    assert len(caught) == 1 and f"{bad / 'kernels'} cannot be used" in caught[0]
    for name in dyn.kernel_names:
        assert build.find_library(f"rd_{name}", dyn.fingerprint)[0].parent == fresh_folders.private
    q, qd = np.array([0.3]), np.array([0.5])
    ref = rd.dynamics(robot, backend="casadi")
    np.testing.assert_allclose(dyn.coriolis_matrix(q, qd), ref.coriolis_matrix(q, qd), rtol=1e-12, atol=1e-15)
    np.testing.assert_allclose(dyn.forward_dynamics(q, qd, [1.0]), ref.forward_dynamics(q, qd, [1.0]), rtol=1e-12)
    np.testing.assert_allclose(dyn.jacobian(q), ref.jacobian(q), rtol=1e-12, atol=1e-15)


# ------------------------------------------------------------------ a folder that is really read-only


def unwritable_prefix() -> list[str]:
    """A command prefix under which a mode-0555 folder cannot be written, root included.

    Root ignores permission bits through CAP_DAC_OVERRIDE (and CAP_FOWNER for chmod); the child
    runs with both removed from its capability bounding set (util-linux ``setpriv``), so the
    kernel refuses its writes like anybody else's. Not root: no prefix is needed.
    """
    if os.geteuid() != 0:
        return []
    setpriv = shutil.which("setpriv")
    if setpriv is None:
        pytest.skip("running as root without setpriv: cannot make a folder unwritable for the child")
    caps = "-dac_override,-fowner"
    return [setpriv, f"--inh-caps={caps}", f"--bounding-set={caps}", "--"]


def _read_only(folder: Path) -> None:
    for p in (folder, *folder.rglob("*")):
        if p.is_dir():
            p.chmod(0o555)


def _writable_again(folder: Path) -> None:
    for p in (folder, *folder.rglob("*")):
        if p.is_dir():
            p.chmod(0o755)


@pytest.fixture
def read_only_cache(tmp_path):
    folder = tmp_path / "ro"
    (folder / "kernels").mkdir(parents=True)
    yield folder
    _writable_again(folder)


def test_the_read_only_folder_is_really_unwritable_for_the_child(read_only_cache):
    """The premise of the next tests, checked: the child cannot create a file there."""
    prefix = unwritable_prefix()
    _read_only(read_only_cache)
    proc = run_python(f"open({str(read_only_cache / 'kernels' / 'x')!r}, 'w')", None, prefix=prefix)
    assert proc.returncode == 1 and "PermissionError" in proc.stderr


def test_a_read_only_folder_falls_back_to_a_private_one(read_only_cache):
    prefix = unwritable_prefix()
    _read_only(read_only_cache)
    report = probe(read_only_cache, prefix=prefix)
    assert report["backend"] == "compiled"
    assert_numbers(report)
    (warning,) = cache_warnings(report)
    assert len(report["warnings"]) == 1
    assert f"the kernel cache folder {read_only_cache / 'kernels'} cannot be used (Permission denied)" in warning
    assert not list((read_only_cache / "kernels").iterdir())


def test_a_read_only_folder_with_intact_libraries_is_used_silently(read_only_cache):
    """A shared read-only cache: libraries that match their records load without any write."""
    built = probe(read_only_cache, build=f"dyn.build({PROBE_KERNELS!r})")
    assert built["warnings"] == []
    prefix = unwritable_prefix()
    _read_only(read_only_cache)
    report = probe(read_only_cache, prefix=prefix)
    assert report["warnings"] == [] and report["backend"] == "compiled"
    assert_numbers(report)


# ------------------------------------------------------------------ the command line


@pytest.mark.slow  # the tour is the whole lecture (about 30 s from an empty cache)
def test_cli_tour_with_an_unusable_cache_folder(tmp_path):
    bad, _ = _regular_file(tmp_path)
    proc = run_python(f"from robodyn.cli.main import main; raise SystemExit(main(['tour', '--out', {str(tmp_path / 'tour')!r}]))", bad)
    assert proc.returncode == 0, proc.stderr
    assert "kernels: compiled" in proc.stdout
    assert proc.stderr.count("KernelCacheWarning") == 1
    assert f"the kernel cache folder {bad / 'kernels'} cannot be used ({bad} exists and is not a folder)" in proc.stderr
    assert "Traceback" not in proc.stderr


@pytest.mark.slow  # the tour is the whole lecture
def test_cli_tour_without_any_writable_folder_uses_casadi(tmp_path):
    code = (
        "import tempfile; tempfile.tempdir = '/dev/null'\n"
        f"from robodyn.cli.main import main; raise SystemExit(main(['tour', '--out', {str(tmp_path / 'tour')!r}]))\n"
    )
    proc = run_python(code, "/dev/null")
    assert proc.returncode == 0, proc.stderr
    assert "kernels: casadi" in proc.stdout
    assert proc.stderr.count("KernelCacheWarning") == 1
    assert "no folder can hold compiled kernels" in proc.stderr


def test_cli_show_with_an_unusable_cache_folder(tmp_path):
    """``robodyn show`` needs no kernels: the folder is not even looked at."""
    proc = run_python("from robodyn.cli.main import main; raise SystemExit(main(['show', 'planar_2r']))", "/dev/null")
    assert proc.returncode == 0, proc.stderr
    assert "planar_2r" in proc.stdout and proc.stderr == ""


def test_simulation_without_any_writable_folder_runs_on_casadi(monkeypatch, fresh_folders):
    """The compiled rollout cannot be built anywhere: the same motion on CasADi's evaluator, with a warning."""
    import tempfile
    import warnings

    monkeypatch.setenv("ROBODYN_CACHE_DIR", "/dev/null")
    monkeypatch.setattr(tempfile, "tempdir", "/dev/null")
    dyn = rd.dynamics(rd.models.pendulum())
    with warnings.catch_warnings(record=True) as caught:
        warnings.simplefilter("always")
        r = rd.simulate(dyn, [0.3], [0.0], 0.05, progress=False)
    assert any("no folder can hold compiled kernels" in str(w.message) for w in caught)
    ref = rd.simulate(rd.dynamics(rd.models.pendulum(), backend="casadi"), [0.3], [0.0], 0.05, progress=False)
    np.testing.assert_allclose(r.q, ref.q, rtol=1e-12, atol=1e-14)
