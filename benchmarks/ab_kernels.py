"""A/B timing of two robodyn versions in one process: single calls and batches, interleaved.

Run:  python benchmarks/ab_kernels.py --old main [--robot panda] [--repeats 15]

The old version is ``git archive``'d from the given ref into a temporary folder and renamed
``robodyn_old`` (its imports rewritten), so that both versions, their kernel libraries and
their Python-side fast paths load side by side. Each case runs old and new in turn within every
repeat; the table gives medians per sample and the ratio new / old (below 1: new is faster).
Both versions compile into one private temporary cache (their library names differ).
"""

from __future__ import annotations

import argparse
import importlib
import io
import os
import re
import subprocess
import sys
import tarfile
import tempfile
from pathlib import Path

import numpy as np

ROOT = Path(__file__).resolve().parent.parent
sys.path.insert(0, str(ROOT))
sys.path.insert(0, str(ROOT / "src"))
sys.path.insert(0, str(ROOT / "benchmarks"))
from bench_dynamics import interleaved_medians  # noqa: E402
from tests._peers import erd  # noqa: E402  (locates example-robot-data)

ROBOTS = {
    "panda": ("panda_description/urdf/panda.urdf", "panda_link8"),
    "ur5": ("ur_description/urdf/ur5_robot.urdf", None),
}


def old_package(ref: str, folder: Path) -> object:
    """``robodyn`` at git ``ref``, imported as ``robodyn_old``."""
    blob = subprocess.run(["git", "archive", ref, "src/robodyn"], cwd=ROOT, capture_output=True, check=True).stdout
    with tarfile.open(fileobj=io.BytesIO(blob)) as tar:
        tar.extractall(folder, filter="data")
    pkg = folder / "robodyn_old"
    (folder / "src" / "robodyn").rename(pkg)
    word = re.compile(r"\brobodyn(?=[.\s])")
    for path in pkg.rglob("*.py"):
        text = path.read_text()
        path.write_text(word.sub("robodyn_old", text.replace("import robodyn\n", "import robodyn_old\n")))
    sys.path.insert(0, str(folder))
    return importlib.import_module("robodyn_old")


def main(argv: list[str] | None = None) -> int:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--old", default="main", help="git ref of the old version (default: main)")
    ap.add_argument("--robot", default="panda", choices=list(ROBOTS))
    ap.add_argument("--batch", type=int, default=20_000)
    ap.add_argument("--loop", type=int, default=5_000)
    ap.add_argument("--repeats", type=int, default=15)
    args = ap.parse_args(argv)
    with tempfile.TemporaryDirectory() as tmp:
        os.environ["ROBODYN_CACHE_DIR"] = str(Path(tmp) / "cache")
        old = old_package(args.old, Path(tmp))
        import robodyn as new

        rel, tip = ROBOTS[args.robot]
        dyns = {}
        for tag, rd in (("old", old), ("new", new)):
            robot = rd.Robot.from_urdf(erd(rel), tip=tip)
            dyns[tag] = rd.dynamics(robot, threads=1)
            dyns[tag].build(("inverse_dynamics", "mass_matrix", "forward_dynamics"))
        n = dyns["new"].n
        rng = np.random.default_rng(0)
        Q, V, A = (rng.uniform(-1.0, 1.0, size=(args.batch, n)) for _ in range(3))
        print(f"# A/B {args.old} (old) vs working tree (new), {args.robot}, medians of {args.repeats} interleaved repeats")
        print("| kernel | case | old | new | new / old |")
        print("|---|---|---|---|---|")
        for name, batch in (("inverse_dynamics", (Q, V, A)), ("mass_matrix", (Q,)), ("forward_dynamics", (Q, V, A))):
            single = [a[0] for a in batch]
            cases = []
            for tag in ("old", "new"):
                f = getattr(dyns[tag], name)
                f(*single)  # installs the fast path

                def one(f=f):
                    for _ in range(args.loop):
                        f(*single)

                cases.append((tag, "single call, one state", one, args.loop))
                cases.append((tag, "batched, 1 thread", lambda f=f: f(*batch), args.batch))
            np.testing.assert_allclose(getattr(dyns["old"], name)(*batch), getattr(dyns["new"], name)(*batch),
                                       rtol=1e-12, atol=1e-12)
            times = interleaved_medians([c[2] for c in cases], args.repeats)
            per = {(c[0], c[1]): t / c[3] for c, t in zip(cases, times)}
            for label in ("single call, one state", "batched, 1 thread"):
                o, w = per[("old", label)], per[("new", label)]
                print(f"| {name} | {label} | {o * 1e9:.0f} ns | {w * 1e9:.0f} ns | {w / o:.3f} |")
    return 0


if __name__ == "__main__":
    sys.exit(main())
