"""The command line: main job, one-line errors with exit status 1."""

from __future__ import annotations

import subprocess
import sys

import pytest

from robodyn.cli.main import main


@pytest.mark.slow  # the whole lecture; tests/cli/test_tour.py checks it in detail
def test_tour_prints_every_builtin_and_the_2r_model(capsys, tmp_path, monkeypatch):
    monkeypatch.chdir(tmp_path)
    assert main(["tour"]) == 0
    out = capsys.readouterr().out
    for name in ("planar_2r", "puma560", "stanford_arm"):
        assert name in out
    assert "planar 2R at q = [0.3 0.6] rad: τ = [37.2965  5.1987] N·m" in out
    assert (tmp_path / "robodyn-tour" / "report.html").is_file()  # the default folder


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
    assert capsys.readouterr().err == "DescriptionError: --tip applies to URDF files only, not to 'planar_2r'\n"
    assert main(["show", "planar_2r", "--base", "b", "--lock", "j=1"]) == 1
    assert capsys.readouterr().err == "DescriptionError: --base/--lock apply to URDF files only, not to 'planar_2r'\n"
    assert main(["show", "planar_2r", "--lenient"]) == 1
    assert capsys.readouterr().err == ("DescriptionError: --lenient applies to YAML and URDF files only, "
                                       "not to 'planar_2r'\n")


URDF_TEXT = """<robot name="arm">
<link name="base"/><link name="l1"><inertial><mass value="1"/><inertia ixx="0.1" iyy="0.1" izz="0.1" ixy="0" ixz="0" iyz="0"/></inertial></link>
<link name="f"><inertial><mass value="0.5"/><inertia ixx="1" iyy="1" izz="3" ixy="0" ixz="0" iyz="0"/></inertial></link>
<joint name="j1" type="revolute"><parent link="base"/><child link="l1"/><axis xyz="0 0 1"/><dynamics damping="0.2"/></joint>
<joint name="jf" type="prismatic"><parent link="l1"/><child link="f"/><axis xyz="1 0 0"/><limit lower="0" upper="0.1"/></joint>
</robot>"""


def test_lock_friction_lenient_on_urdf(tmp_path, capsys):
    p = tmp_path / "arm.urdf"
    p.write_text(URDF_TEXT)
    # the finger link violates the triangle inequality: refused, then accepted with --lenient
    assert main(["show", str(p), "--tip", "l1"]) == 1
    assert "link 'f': principal moments 1, 1, 3 violate the triangle inequality" in capsys.readouterr().err
    assert main(["show", str(p), "--tip", "l1", "--lenient", "--lock", "jf=0.05", "--friction"]) == 0
    out, err = capsys.readouterr()
    assert err == ("DescriptionWarning: " + str(p) + ": link 'f': principal moments 1, 1, 3 violate the "
                   "triangle inequality (accepted: strict=False)\n")
    assert "jf                       at 0.05 m            0.5 kg beyond it, merged into l1" in out
    assert "URDF <dynamics> per joint (applied as friction): damping [0.2], friction [0]" in out
    assert "friction: viscous [0.2], coulomb [0]" in out
    with pytest.raises(SystemExit) as info:
        main(["show", str(p), "--lock", "jf"])
    assert info.value.code == 2
    assert "argument --lock: expected JOINT=VALUE, got 'jf'" in capsys.readouterr().err
    # the value as every CLI number: decimal digits, pi, + - * /; not Python's 1_0 (10), nor nan
    for bad in ("jf=1_0", "jf=0x1", "jf=nan", "jf=inf"):
        with pytest.raises(SystemExit) as info:
            main(["show", str(p), "--lock", bad])
        assert info.value.code == 2
        assert f"is not a number (numbers, pi, + - * / allowed) (in {bad!r})" in capsys.readouterr().err
    assert main(["show", str(p), "--tip", "l1", "--lenient", "--lock", "jf=0.1/2"]) == 0
    assert "at 0.05 m" in capsys.readouterr().out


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


def test_out_folder_errors_name_the_command(tmp_path, capsys):
    blocker = tmp_path / "file"
    blocker.write_text("x")
    for cmd in (["simulate", "planar_2r", "--t-final", "0.01"], ["linearize", "planar_2r"]):
        assert main([*cmd, "--out", str(blocker / "sub")]) == 1
        err = capsys.readouterr().err
        assert err.startswith(f"ArgumentError: {cmd[0]} --out: cannot create the folder '{blocker / 'sub'}'"), err
