"""``robodyn derive MODEL``: the symbolic dynamic model M(q), c(q, q̇), g(q) in closed form."""

from __future__ import annotations

import argparse
import time

from robodyn.cli._common import add_model_argument, load_model

#: the terms ``--terms`` takes (as robodyn.closed_form.printing.TERMS, without importing SymPy)
TERMS = ("M", "c", "g", "S", "christoffel", "T", "U")


def register(sub: argparse._SubParsersAction) -> None:
    """Add the ``derive`` subcommand to the CLI's subparsers."""
    p = sub.add_parser("derive", help="print the symbolic model M, c, g (compact closed form)")
    add_model_argument(p)
    p.add_argument("--numeric", action="store_true", help="fold the model's numbers into the expressions")
    p.add_argument("--latex", action="store_true", help="print LaTeX instead of plain text")
    p.add_argument("--terms", default="M,c,g",
                   help=f"comma-separated terms to print, from {','.join(TERMS)} (default M,c,g)")
    p.add_argument("--no-simplify", action="store_true", help="keep raw expressions (common-subexpression form)")
    p.set_defaults(func=run)


def run(args: argparse.Namespace) -> int:
    """Derive MODEL's closed form and print the chosen terms (text or LaTeX); exit status 0."""
    from robodyn.closed_form import symbolic
    from robodyn.closed_form._errors import check_terms

    terms = check_terms(tuple(t.strip() for t in args.terms.split(",") if t.strip()), TERMS, "derive --terms")
    source = load_model(args)  # a Robot, or a LagrangianSystem (parallelogram)
    t0 = time.perf_counter()
    sym = symbolic(source, params="numeric" if args.numeric else "symbolic",
                   simplify=False if args.no_simplify else "auto")
    out = sym.latex(terms=terms, numeric=args.numeric) if args.latex else sym.text(terms=terms, numeric=args.numeric)
    print(out)
    if not args.latex:
        print(f"(derived in {time.perf_counter() - t0:.2f} s)")
    return 0
