"""The Python examples in the README run as written."""

from __future__ import annotations

import re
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
