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
    p.add_argument("--full", action="store_true",
                   help=f"print the whole listing also when it is long (more than {LONG} lines: a summary by default)")
    p.add_argument("--out", default=None, metavar="FILE", help="write the whole listing to FILE")
    p.set_defaults(func=run)


#: listings longer than this many lines print a summary unless --full
LONG = 200


def _status(text: str) -> None:
    """A progress line on the terminal (stderr), nothing when it is not a terminal."""
    import sys

    if sys.stderr.isatty():
        print(text, file=sys.stderr, flush=True)


def run(args: argparse.Namespace) -> int:
    """Derive MODEL's closed form and print the chosen terms (text or LaTeX); exit status 0."""
    from robodyn.closed_form import symbolic
    from robodyn.closed_form._errors import check_terms

    terms = check_terms(tuple(t.strip() for t in args.terms.split(",") if t.strip()), TERMS, "derive --terms")
    source = load_model(args)  # a Robot, or a LagrangianSystem (parallelogram)
    t0 = time.perf_counter()
    _status(f"deriving the closed form of {getattr(source, 'name', args.model)} ({source.n} coordinates) …")
    sym = symbolic(source, params="numeric" if args.numeric else "symbolic",
                   simplify=False if args.no_simplify else "auto")
    out = sym.latex(terms=terms, numeric=args.numeric) if args.latex else sym.text(terms=terms, numeric=args.numeric)
    elapsed = time.perf_counter() - t0
    _status(f"derived in {elapsed:.1f} s")
    lines = out.splitlines()
    if args.out is not None:
        from pathlib import Path

        from robodyn.errors import ArgumentError

        try:
            Path(args.out).write_text(out + "\n")
        except OSError as exc:
            raise ArgumentError(f"derive --out: cannot write {args.out!r}: {exc.strerror or exc}") from None
    if len(lines) > LONG and not args.full:
        print(_summary(sym, terms, lines))
        where = f"written to {args.out}" if args.out is not None else "--full prints it, --out FILE writes it"
        print(f"(the listing has {len(lines)} lines: {where}; derived in {elapsed:.2f} s)")
        return 0
    print(out)
    if not args.latex:
        print(f"(derived in {elapsed:.2f} s)")
    return 0


def _summary(sym: object, terms: tuple[str, ...], lines: list[str]) -> str:
    """For a long listing: each term's size, non-zero entries and operation count, and the head."""
    import sympy as sp

    rows = [f"{getattr(sym, 'name', 'model')}: closed form of {', '.join(terms)} "
            f"({'simplified' if getattr(sym, 'simplified', False) else 'common-subexpression form'})"]
    for t in terms:
        value = getattr(sym, t, None)
        if isinstance(value, sp.MatrixBase):
            nz = sum(1 for e in value if e != 0)
            ops = sum(sp.count_ops(e) for e in value)
            rows.append(f"  {t}: {value.shape[0]}×{value.shape[1]}, {nz} non-zero entries, {ops} operations")
        elif isinstance(value, sp.Expr):
            rows.append(f"  {t}: scalar, {sp.count_ops(value)} operations")
    rows.append("first lines:")
    rows += ["  " + ln[:160] + ("…" if len(ln) > 160 else "") for ln in lines[:12]]
    return "\n".join(rows)
