"""``load``: dispatch on suffix, content sniffing, built-in names, errors."""

from __future__ import annotations

import re

import pytest

import robodyn
from robodyn import load
from robodyn.description.yamlfile import robot_to_yaml
from robodyn.errors import DescriptionError
from robodyn.model.robot import Robot
from tests.description.test_urdf import two_link

YAML = "name: one\njoints:\n  - {name: q1, type: R, link: {mass: 1}}\n"


@pytest.fixture
def fake_models(monkeypatch):
    """A stand-in ``robodyn.models`` with one model, so these tests do not depend on the zoo."""
    calls = []

    def get(name, **params):
        calls.append((name, params))
        return Robot.from_urdf(two_link()).replace(name=name)

    import robodyn.models._load as loader

    monkeypatch.setattr(loader, "available", lambda: ("planar_2r", "puma560"))
    monkeypatch.setattr(loader, "get", get)
    return calls


@pytest.mark.parametrize("suffix", [".yaml", ".yml", ".YAML"])
def test_yaml_suffixes(tmp_path, suffix):
    p = tmp_path / f"robot{suffix}"
    p.write_text(YAML)
    for src in (p, str(p)):
        r = load(src)
        assert r.name == "one" and r.joint_names == ("q1",) and r.source == "yaml"


def test_urdf_suffix_and_options(tmp_path):
    p = tmp_path / "arm.urdf"
    p.write_text(two_link())
    assert load(p).joint_names == ("j1", "j2")
    r = load(str(p), tip="l1")
    assert r.joint_names == ("j1",) and r.tip_name == "l1" and r.source == "urdf"
    assert load(p, base="l1").joint_names == ("j2",)
    r = load(p, tip="l1", lock={"j2": 0.5}, strict=False)
    assert [lj.name for lj in r.locked] == ["j2"] and not r.strict
    with pytest.raises(DescriptionError, match=r"^" + re.escape(str(p)) + r" \(URDF accepts base=, tip=, lock=, friction=, strict=\): "
                       r"unexpected options colour$"):
        load(p, colour="red")


def test_sniffed_files(tmp_path):
    u = tmp_path / "arm.xml"
    u.write_text("\n  " + two_link())
    assert load(u).source == "urdf"
    y = tmp_path / "arm.txt"
    y.write_text(YAML)
    assert load(y).source == "yaml"


def test_xml_string():
    assert load(two_link(), tip="l1").n == 1


def test_yaml_takes_strict_only(tmp_path):
    p = tmp_path / "robot.yaml"
    p.write_text(YAML)
    with pytest.raises(DescriptionError, match=r"^" + re.escape(str(p)) + r" \(YAML accepts strict= only\): "
                       r"unexpected options tip$"):
        load(p, tip="x")
    assert load(p, strict=False).strict is False


def test_saved_yaml_loads_back(tmp_path):
    r = Robot.from_urdf(two_link())
    p = tmp_path / "saved.yml"
    p.write_text(robot_to_yaml(r))
    assert load(p).joint_names == r.joint_names


@pytest.mark.parametrize("missing", ["nope.yaml", "nope.yml", "nope.urdf", "dir/robot", "./robot"])
def test_missing_file(tmp_path, monkeypatch, missing):
    monkeypatch.chdir(tmp_path)
    with pytest.raises(DescriptionError, match="^file not found: " + re.escape(repr(missing)) + "$"):
        load(missing)


def test_missing_path_object(tmp_path):
    p = tmp_path / "robot"
    with pytest.raises(DescriptionError, match="^file not found: " + re.escape(repr(str(p))) + "$"):
        load(p)


def test_builtin_name(fake_models, tmp_path, monkeypatch):
    monkeypatch.chdir(tmp_path)
    r = load("puma560", payload=2.0)
    assert r.name == "puma560"
    assert fake_models == [("puma560", {"payload": 2.0})]


def test_unknown_name_lists_models(fake_models, tmp_path, monkeypatch):
    monkeypatch.chdir(tmp_path)
    with pytest.raises(DescriptionError, match=r"^unknown robot 'puma': not a file and not a built-in model "
                       r"\(available: planar_2r, puma560; from example-robot-data: panda, ur3, .*\)$"):
        load("puma")


def test_bad_source_type():
    with pytest.raises(DescriptionError, match=r"^load: expected a path or a model name, got int$"):
        load(42)


def test_real_builtin_model(tmp_path, monkeypatch):
    monkeypatch.chdir(tmp_path)
    r = load("planar_2r")
    assert r.n == 2 and r.joint_types == ("R", "R")


def test_binary_file_is_not_sniffed_as_yaml(tmp_path):
    p = tmp_path / "program"
    p.write_bytes(b"\x7fELF\x02\x01\x01\x00" + bytes(range(256)))
    with pytest.raises(DescriptionError, match="^" + re.escape(str(p)) + r": not a text file \(URDF or YAML expected\)$"):
        load(p)
    with pytest.raises(DescriptionError, match="^" + re.escape(str(p)) + r": not a text file \(URDF or YAML expected\)$"):
        load(str(p))
    latin = tmp_path / "robot.txt"
    latin.write_bytes("name: caf\xe9\n".encode("latin-1") + YAML.encode())
    with pytest.raises(DescriptionError, match="^" + re.escape(str(latin)) + r": not a text file \(URDF or YAML expected\)$"):
        load(latin)


def test_bin_ls():
    import os

    if not os.path.isfile("/bin/ls"):
        pytest.skip("no /bin/ls")
    with pytest.raises(DescriptionError, match=r"^/bin/ls: not a text file \(URDF or YAML expected\)$"):
        robodyn.load("/bin/ls")


def test_latin1_xml_with_its_encoding_is_sniffed_as_urdf(tmp_path):
    p = tmp_path / "arm.xml"
    text = two_link().replace('<?xml version="1.0"?>', '<?xml version="1.0" encoding="ISO-8859-1"?>')
    p.write_bytes(text.replace('name="j1"', 'name="j\xe91"').encode("latin-1"))
    assert load(p).joint_names == ("j\xe91", "j2")


def test_directory_and_empty_path(tmp_path):
    for src, what in ((tmp_path, "URDF or YAML"), (str(tmp_path), "URDF or YAML"), (tmp_path / "d.yaml", "YAML"),
                      (str(tmp_path / "d.urdf"), "URDF")):
        if str(src).endswith((".yaml", ".urdf")):
            (tmp_path / str(src).rsplit("/", 1)[-1]).mkdir(exist_ok=True)
        with pytest.raises(DescriptionError, match="^" + re.escape(str(src)) + rf": is a directory \(a {what} file expected\)$"):
            load(src)
    with pytest.raises(DescriptionError, match=r"^load: empty path or model name$"):
        load("")
