"""``robodyn cache info|clear``: the compiled-kernel cache on disk."""

from __future__ import annotations

import argparse

from robodyn.cli._common import print_json


def _days(text: str) -> float:
    try:
        v = float(text)
    except ValueError:
        raise argparse.ArgumentTypeError(f"expected a number of days, got {text!r}") from None
    if not v >= 0:
        raise argparse.ArgumentTypeError(f"must be >= 0, got {text!r}")
    return v


def register(sub: argparse._SubParsersAction) -> None:
    p = sub.add_parser("cache", help="the compiled-kernel cache: what it holds, clear it",
                       description="The kernel cache ($ROBODYN_CACHE_DIR, else ~/.cache/robodyn/kernels): "
                                   "'info' lists it, 'clear' removes the libraries (all, or unused for --older-than days).")
    p.add_argument("action", choices=("info", "clear"))
    p.add_argument("--older-than", type=_days, default=None, metavar="DAYS",
                   help="clear: only libraries not used for DAYS days")
    p.add_argument("--json", action="store_true", help="info: print as JSON")
    p.set_defaults(func=run)


def run(args: argparse.Namespace) -> int:
    from robodyn.kernels import cache

    if args.action == "info":
        i = cache.info()
        if args.json:
            print_json({"folder": str(i.folder), "libraries": i.libraries, "bytes": i.bytes, "by_kernel": i.by_kernel,
                        "oldest": i.oldest, "newest": i.newest})
        else:
            print(i)
        return 0
    n = cache.clear(older_than_days=args.older_than)
    print(f"removed {n} kernel libraries from {cache.info().folder}")
    return 0
