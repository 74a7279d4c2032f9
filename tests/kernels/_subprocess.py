"""Run robodyn in a child interpreter: a crash there (SIGBUS from a damaged library) shows up
as a negative return code instead of killing pytest."""

from __future__ import annotations

import json
import os
import subprocess
import sys
from pathlib import Path
from typing import Any, Sequence

import robodyn

SRC = Path(robodyn.__file__).resolve().parent.parent  # the robodyn under test, not an installed one

# Evaluates three pendulum kernels at one state and reports the numbers, the backend and every
# warning, as JSON on stdout.
PROBE = """
import json, warnings
import numpy as np
import robodyn as rd
with warnings.catch_warnings(record=True) as caught:
    warnings.simplefilter("always")
    dyn = rd.dynamics(rd.models.pendulum())
    {build}
    q, qd, qdd = np.array([0.3]), np.array([0.5]), np.array([1.0])
    out = {{
        "gravity": dyn.gravity(q).tolist(),
        "mass_matrix": dyn.mass_matrix(q).tolist(),
        "inverse_dynamics": dyn.inverse_dynamics(q, qd, qdd).tolist(),
        "backend": dyn.backend,
    }}
out["warnings"] = [[w.category.__name__, str(w.message)] for w in caught]
print(json.dumps(out))
"""

PROBE_KERNELS = ("gravity", "mass_matrix", "inverse_dynamics")


def child_env(cache_dir: Path | str | None, **extra: str) -> dict[str, str]:
    env = {k: v for k, v in os.environ.items() if not k.startswith("ROBODYN_")}
    env["PYTHONPATH"] = os.pathsep.join([str(SRC), *filter(None, [os.environ.get("PYTHONPATH")])])
    if cache_dir is not None:
        env["ROBODYN_CACHE_DIR"] = str(cache_dir)
    env.update(extra)
    return env


def run_python(
    code: str, cache_dir: Path | str | None, *, prefix: Sequence[str] = (), timeout: float = 300, **extra: str
) -> subprocess.CompletedProcess:
    """``python -c code`` (optionally under a ``prefix`` command such as ``setpriv ...``)."""
    return subprocess.run(
        [*prefix, sys.executable, "-c", code], env=child_env(cache_dir, **extra), capture_output=True,
        text=True, timeout=timeout, check=False,
    )


def probe(cache_dir: Path | str | None, *, build: str = "", prefix: Sequence[str] = (), **extra: str) -> dict[str, Any]:
    """Run :data:`PROBE` in a child; its JSON report (the test fails on a crash or an error)."""
    proc = run_python(PROBE.format(build=build or "pass"), cache_dir, prefix=prefix, **extra)
    assert proc.returncode == 0, f"child exited with {proc.returncode}:\n{proc.stderr[-3000:]}"
    return json.loads(proc.stdout.strip().splitlines()[-1])


def reference() -> dict[str, Any]:
    """The probe's numbers from CasADi's evaluator in this process (no compiler, no cache)."""
    import numpy as np

    dyn = robodyn.dynamics(robodyn.models.pendulum(), backend="casadi")
    q, qd, qdd = np.array([0.3]), np.array([0.5]), np.array([1.0])
    return {
        "gravity": dyn.gravity(q).tolist(),
        "mass_matrix": dyn.mass_matrix(q).tolist(),
        "inverse_dynamics": dyn.inverse_dynamics(q, qd, qdd).tolist(),
    }


def assert_numbers(report: dict[str, Any]) -> None:
    import numpy as np

    ref = reference()
    for name, value in ref.items():
        np.testing.assert_allclose(report[name], value, rtol=1e-12, atol=1e-12, err_msg=name)


def cache_warnings(report: dict[str, Any]) -> list[str]:
    return [msg for cat, msg in report["warnings"] if cat == "KernelCacheWarning"]
