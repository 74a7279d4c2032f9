"""The command line: main job, one-line errors with exit status 1."""

from __future__ import annotations

import subprocess
import sys

import pytest

from robodyn.cli.main import main


def test_tour_prints_every_builtin_and_the_2r_model(capsys):

    assert main(["tour"]) == 0
    out = capsys.readouterr().out
    for name in ("planar_2r", "puma560", "stanford_arm"):
        assert name in out
    assert "M(q)" in out and "g(q)" in out and "τ = M q̈ + c + g" in out


def test_show_builtin(capsys):
    assert main(["show", "puma560"]) == 0
    out = capsys.readouterr().out
    assert out.startswith("puma560: 6 joints (RRRRRR)")


def test_show_urdf_with_tip(capsys):
    from tests._peers import erd

    path = erd("panda_description/urdf/panda.urdf")
    assert main(["show", str(path), "--tip", "panda_link8"]) == 0
    assert "panda: 7 joints" in capsys.readouterr().out


@pytest.mark.parametrize(
    "argv, message",
    [
        (["show", "no_such_robot"], "DescriptionError: unknown robot 'no_such_robot'"),
        (["show", "missing.urdf"], "DescriptionError: file not found"),
    ],
)
def test_bad_input_is_one_line_and_exit_1(argv, message, capsys):
    assert main(argv) == 1
    err = capsys.readouterr().err
    assert err.startswith(message)
    assert err.count("\n") == 1


def test_bad_yaml_file(tmp_path, capsys):
    bad = tmp_path / "bad.yaml"
    bad.write_text("name: x\ndh: {convention: standard, links: [{a: 1, alpha: 0, mass: -1, com: [0,0,0], inertia: [1,1,1]}]}\n")
    assert main(["show", str(bad)]) == 1
    err = capsys.readouterr().err
    assert err.startswith("DescriptionError: ") and "bad.yaml" in err and "mass" in err
    assert err.count("\n") == 1


def test_console_script_runs():
    proc = subprocess.run([sys.executable, "-m", "robodyn.cli.main", "show", "pendulum"], capture_output=True, text=True)
    assert proc.returncode == 0 and proc.stdout.startswith("pendulum: 1 joint (R)")


def test_base_tip_only_for_urdf(capsys):
    assert main(["show", "planar_2r", "--tip", "x"]) == 1
    assert capsys.readouterr().err == "DescriptionError: --base/--tip apply to URDF files only, not to 'planar_2r'\n"


def test_version_and_verbose_after_the_command(capsys):
    with pytest.raises(SystemExit) as info:
        main(["--version"])
    assert info.value.code == 0
    assert capsys.readouterr().out.startswith("robodyn ")
    assert main(["show", "pendulum", "-v"]) == 0


def test_unexpected_errors_are_one_line_too(monkeypatch, capsys):
    import robodyn.cli.show as show

    def boom(args):
        raise KeyError("something internal")

    monkeypatch.setattr(show, "run", boom)
    assert main(["show", "pendulum"]) == 1
    assert capsys.readouterr().err == "KeyError: 'something internal'\n"


def test_show_does_not_import_sympy():
    code = "import sys; from robodyn.cli.main import main; main(['show', 'pendulum']); print('sympy' in sys.modules)"
    proc = subprocess.run([sys.executable, "-c", code], capture_output=True, text=True)
    assert proc.stdout.strip().endswith("False")
