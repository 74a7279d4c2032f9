"""``robodyn models``: the built-in models, and the example-robot-data arms, one line each."""

from __future__ import annotations

import argparse

from robodyn.cli._common import print_json


def register(sub: argparse._SubParsersAction) -> None:
    p = sub.add_parser("models", help="list the built-in models (and the example-robot-data arms), one line each")
    p.add_argument("--json", action="store_true", help="print as JSON")
    p.set_defaults(func=run)


def _first_line(fn: object) -> str:
    """The docstring's first sentence (it may run over several lines), without reST markup."""
    import re

    doc = (getattr(fn, "__doc__", None) or "").strip().split("\n\n")[0]
    text = " ".join(doc.split())
    text = re.sub(r":[a-z]+:`~?(?:[\w.]+\.)?([\w]+)`", r"\1", text).replace("``", "")
    end = re.search(r"\.(\s|$)", text)
    return text[: end.start()] if end else text


def run(args: argparse.Namespace) -> int:
    from robodyn import models
    from robodyn.errors import DescriptionError

    rows = [{"name": nm, "kind": "built-in", "about": _first_line(getattr(models, nm))} for nm in models.available()]
    try:
        models.example_robot_data_folder()
        have_erd = True
    except DescriptionError:
        have_erd = False
    for nm, (_, _, _, note) in models.EXAMPLE_ROBOTS.items():
        rows.append({"name": nm, "kind": "example-robot-data" if have_erd else "example-robot-data (not installed)",
                     "about": note})
    if args.json:
        print_json(rows)
        return 0
    width = max(len(r["name"]) for r in rows)
    for r in rows:
        tag = "" if r["kind"] == "built-in" else f"[{r['kind']}] "
        print(f"{r['name']:<{width}}  {tag}{r['about']}")
    if not have_erd:
        print("(the example-robot-data arms need: pip install 'robodyn[robots]')")
    return 0
