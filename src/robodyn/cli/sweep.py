"""``robodyn sweep SPEC.yaml``: one job over a grid of parameters (a YAML spec: robot, job,
grid), on Dask — local worker processes by default, a cluster with ``--scheduler``."""

from __future__ import annotations

import argparse

from robodyn.cli._common import integer_at_least, print_json



def register(sub: argparse._SubParsersAction) -> None:
    p = sub.add_parser(
        "sweep", help="one job (scaling, optimal motion, simulation, bounds) over a grid of parameters, on Dask",
        description="Run the sweep of SPEC.yaml (robot, job, parameters, grid; see docs/sweep.md): one row per grid "
                    "point with its parameters, the job's figures and any error. Local worker processes (one per "
                    "core) by default, with a progress bar on a terminal; --scheduler runs it on a Dask cluster. "
                    "With --out the finished rows are kept as they come: running again with the same --out skips "
                    "the points already done.")
    p.add_argument("spec", metavar="SPEC.yaml", help="the sweep spec (YAML)")
    p.add_argument("--scheduler", default=None, metavar="ADDRESS",
                   help="a Dask scheduler, e.g. tcp://HOST:8786 ('serial': in this process, no Dask); default: the "
                        "spec's 'scheduler', else local worker processes")
    p.add_argument("--out", default=None, metavar="FILE",
                   help="write the table to FILE (.parquet or .csv; default: the spec's 'out'); given again, resume")
    p.add_argument("--workers", type=integer_at_least(1), default=None, help="local worker processes (default: one per core)")
    p.add_argument("--chunk", type=integer_at_least(1), default=None, help="grid points per Dask task (default: the spec's, "
                                                               "else about 16 tasks per worker)")
    p.add_argument("--no-progress", action="store_true", help="no progress bar")
    p.add_argument("--json", action="store_true", help="print the rows as JSON")
    p.set_defaults(func=run)


def run(args: argparse.Namespace) -> int:
    import math

    from robodyn.errors import ArgumentError
    from robodyn.uses.sweep import load_sweep_spec, sweep

    import logging

    # Dask logs every worker's start and stop at INFO (its import sets its loggers up): -v only
    try:
        import distributed  # noqa: F401
    except ImportError:
        pass
    else:
        for name in ("distributed", *(n for n in logging.root.manager.loggerDict if n.startswith("distributed."))):
            logging.getLogger(name).setLevel(logging.INFO if args.verbose else logging.ERROR)
    spec = load_sweep_spec(args.spec)
    client = args.scheduler if args.scheduler is not None else spec.scheduler
    if args.workers is not None and client is not None:
        raise ArgumentError("--workers sets the size of the local cluster; not with a scheduler")
    out = args.out if args.out is not None else spec.out
    table = sweep(spec.job, spec.grid, client=client, chunk=args.chunk or spec.chunk, out=out,
                  workers=args.workers, progress=False if args.no_progress else None)
    failed = int(table["error"].notna().sum())
    if args.json:
        rows = table.drop(columns=["point_id", "job_id"]).to_dict(orient="records")
        clean = [{k: (None if v is None or (not isinstance(v, (str, bool)) and _missing(v)) else v)
                  for k, v in r.items()} for r in rows]
        print_json({"job": spec.job.kind, "model": spec.job.model.name, "points": len(table), "failed": failed,
                    "out": out, "rows": clean})
        return 0
    import pandas as pd

    shown = table.drop(columns=["point_id", "job_id"]).set_index("point")
    with pd.option_context("display.max_rows", 40, "display.max_columns", 40, "display.width", 160,
                           "display.max_colwidth", 48):
        print(shown.to_string(max_rows=40, float_format=lambda x: f"{x:.6g}" if math.isfinite(x) else str(x)))
    print(f"{spec.job.kind} on {spec.job.model.name}: {len(table)} points, {failed} with an error, "
          f"{table['wall_time'].sum():.3g} s of work")
    if out is not None:
        print(f"wrote {out}")
    return 0


def _missing(v: object) -> bool:
    import pandas as pd

    try:
        return bool(pd.isna(v))
    except (TypeError, ValueError):
        return False
