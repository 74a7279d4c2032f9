"""``robodyn derive MODEL``: the symbolic dynamic model M(q), c(q, q̇), g(q) in closed form."""

from __future__ import annotations

import argparse
import time
from typing import Any

from robodyn.cli._common import add_model_argument, load_model

_TERMS = ("M", "c", "g", "S", "christoffel", "T", "U")


def load_symbolic_source(args: argparse.Namespace) -> Any:
    """The Robot or LagrangianSystem named by MODEL (``parallelogram`` is a LagrangianSystem)."""
    if args.model == "parallelogram":
        from robodyn.models.closed_chains import parallelogram

        return parallelogram()
    return load_model(args)


def register(sub: argparse._SubParsersAction) -> None:
    """Add the ``derive`` subcommand to the CLI's subparsers."""
    p = sub.add_parser("derive", help="print the symbolic model M, c, g (compact closed form)")
    add_model_argument(p)
    p.add_argument("--numeric", action="store_true", help="fold the model's numbers into the expressions")
    p.add_argument("--latex", action="store_true", help="print LaTeX instead of plain text")
    p.add_argument("--terms", default="M,c,g",
                   help=f"comma-separated terms to print, from {','.join(_TERMS)} (default M,c,g)")
    p.add_argument("--no-simplify", action="store_true", help="keep raw expressions (common-subexpression form)")
    p.set_defaults(func=run)


def run(args: argparse.Namespace) -> int:
    """Derive MODEL's closed form and print the chosen terms (text or LaTeX); exit status 0."""
    from robodyn.closed_form import symbolic

    terms = tuple(t.strip() for t in args.terms.split(",") if t.strip())
    bad = [t for t in terms if t not in _TERMS]
    if bad:
        from robodyn.closed_form._errors import ClosedFormArgumentError

        raise ClosedFormArgumentError(f"derive: unknown term(s) {', '.join(bad)} (expected some of {', '.join(_TERMS)})")
    source = load_symbolic_source(args)
    t0 = time.perf_counter()
    sym = symbolic(source, params="numeric" if args.numeric else "symbolic",
                   simplify=False if args.no_simplify else "auto")
    out = sym.latex(terms=terms, numeric=args.numeric) if args.latex else sym.text(terms=terms, numeric=args.numeric)
    print(out)
    if not args.latex:
        print(f"(derived in {time.perf_counter() - t0:.2f} s)")
    return 0
