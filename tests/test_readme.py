"""The Python examples in the README run as written."""

from __future__ import annotations

import re
import shlex
from pathlib import Path

import pytest

README = Path(__file__).resolve().parent.parent / "README.md"
BLOCKS = re.findall(r"```python\n(.*?)```", README.read_text(), flags=re.S)


@pytest.mark.parametrize("code", BLOCKS, ids=[f"block{i}" for i in range(len(BLOCKS))])
def test_readme_block_runs(code, capsys):
    namespace: dict = {}
    if "import robodyn as rd" not in code:
        exec("import numpy as np\nimport robodyn as rd", namespace)
    exec(compile(code, "README.md", "exec"), namespace)


# the walkthrough's command lines run as written (the long ones with -m slow)
WALKTHROUGH = README.read_text().split("## Walkthrough", 1)[1].split("\n## ", 1)[0]
COMMANDS = [line.split("  #", 1)[0].strip() for block in re.findall(r"```bash\n(.*?)```", WALKTHROUGH, flags=re.S)
            for line in block.splitlines() if line.startswith("robodyn ")]
SLOW_COMMANDS = {"tour", "report", "simulate", "scale", "optimize"}


def test_walkthrough_has_the_commands():
    assert COMMANDS[0] == "robodyn tour" and len(COMMANDS) >= 8


@pytest.mark.parametrize("line", [pytest.param(c, marks=[pytest.mark.slow] if c.split()[1] in SLOW_COMMANDS else [])
                                  for c in COMMANDS])
def test_walkthrough_command_runs(line, tmp_path, monkeypatch, capsys):
    from robodyn.cli.main import main

    if " panda" in line:
        import robodyn as rd

        try:
            rd.models.example_robot_data_folder()
        except rd.DescriptionError:  # the optional extra robodyn[robots] is not installed
            pytest.skip("example-robot-data is not installed")
    monkeypatch.chdir(tmp_path)
    assert main(shlex.split(line)[1:]) == 0
    assert capsys.readouterr().out.strip()


def test_walkthrough_figures_are_committed():
    images = re.findall(r'<img src="([^"]+)"', WALKTHROUGH)
    assert len(images) >= 4
    for rel in images:
        assert (README.parent / rel).read_bytes().startswith(b"\x89PNG"), rel
