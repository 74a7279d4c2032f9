"""Every command works on a URDF file (issue 12's "done when"), in one process."""

from __future__ import annotations

import json

import numpy as np
import pytest

from robodyn.cli.main import main

URDF = """<robot name="two">
 <link name="base"/>
 <link name="l1"><inertial><origin xyz="0.25 0 0"/><mass value="2"/>
  <inertia ixx="0.01" iyy="0.05" izz="0.05" ixy="0" ixz="0" iyz="0"/></inertial></link>
 <link name="l2"><inertial><origin xyz="0.2 0 0"/><mass value="1"/>
  <inertia ixx="0.01" iyy="0.02" izz="0.02" ixy="0" ixz="0" iyz="0"/></inertial></link>
 <joint name="j1" type="revolute"><parent link="base"/><child link="l1"/><axis xyz="0 1 0"/>
  <limit effort="60" velocity="5" lower="-3" upper="3"/></joint>
 <joint name="j2" type="revolute"><parent link="l1"/><child link="l2"/><origin xyz="0.5 0 0"/>
  <axis xyz="0 1 0"/><limit effort="30" velocity="5" lower="-3" upper="3"/></joint>
</robot>
"""


@pytest.fixture(scope="module")
def urdf(tmp_path_factory):
    path = tmp_path_factory.mktemp("urdf_commands") / "two.urdf"
    path.write_text(URDF)
    return str(path)


@pytest.mark.parametrize("argv, fragment", [
    (["show"], "two: 2 joints"),
    (["derive"], "g[2] = -c12*c2x*g0*m2"),
    (["analyze"], "k6 ="),
    (["linearize", "--q", "0.3,0.2"], "controllable"),
    (["scale", "--to", "1,0.5", "--no-topp"], "smallest k ="),
])
def test_text_commands(urdf, argv, fragment, capsys):
    assert main([argv[0], urdf, *argv[1:]]) == 0
    assert fragment in capsys.readouterr().out


def test_simulate_json_keeps_the_energy(urdf, capsys):
    assert main(["simulate", urdf, "--t-final", "0.5", "--json"]) == 0
    data = json.loads(capsys.readouterr().out)
    assert data["model"] == "two" and data["method"] == "rk4"
    assert data["energy_drift_relative"] < 1e-8  # free fall from horizontal, RK4 at 1 kHz
    assert data["q_final"][0] > 1.0  # link 1 swung down through its hanging pose


@pytest.mark.slow  # 3 s of IPOPT; the built-ins cover optimize in the default run
def test_optimize_reaches_the_goal(urdf, capsys):
    assert main(["optimize", urdf, "--to", "1,0.5", "--json"]) == 0
    data = json.loads(capsys.readouterr().out)
    assert data["objective"] == "time" and 0.05 < data["T"] < 1.0
    assert data["open_loop_error"] < 1e-3
