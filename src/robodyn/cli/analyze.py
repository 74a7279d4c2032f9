"""``robodyn analyze MODEL``: structure of M, c, g, the model's properties, and the bounds."""

from __future__ import annotations

import argparse
import time

from robodyn.cli._common import add_model_argument, integer_at_least, load_model



def register(sub: argparse._SubParsersAction) -> None:
    """Add the ``analyze`` subcommand to the CLI's subparsers."""
    p = sub.add_parser("analyze", help="structure table, properties check and bounds k0..k7")
    add_model_argument(p)
    p.add_argument("--samples", type=integer_at_least(1), default=2000, help="global samples for the bounds (default 2000)")
    p.add_argument("--seed", type=int, default=0, help="random seed (default 0)")
    p.add_argument("--no-bounds", action="store_true", help="skip the bounds")
    p.add_argument("--no-properties", action="store_true", help="skip the properties check")
    p.add_argument("--json", action="store_true",
                   help="print the structure (entries' labels and flags) and the bounds as JSON")
    p.add_argument("--conditions", action="store_true",
                   help="also print the structural conditions (M diagonal/constant, g = 0, g decoupled)")
    p.set_defaults(func=run)


def run(args: argparse.Namespace) -> int:
    """Print the structure table, optionally the structural conditions, the properties check
    and the bounds k0..k7 of MODEL; return the exit status (0)."""
    from robodyn.analysis import bounds
    from robodyn.closed_form import structural_conditions, symbolic

    from robodyn.cli.derive import _status

    source = load_model(args)  # a Robot, or a LagrangianSystem (parallelogram)
    if args.json:
        return _json(args, source, symbolic, bounds)
    t0 = time.perf_counter()
    _status(f"deriving the closed form of {getattr(source, 'name', args.model)} ({source.n} coordinates) …")
    sym = symbolic(source)
    print(sym.structure())
    print(f"(structure in {time.perf_counter() - t0:.2f} s)")
    if args.conditions:
        if not sym.simplified:
            print("\nstructural conditions: skipped (model too large to simplify)")
        else:
            for goal in ("M_diagonal", "M_constant", "gravity_free", "gravity_decoupled"):
                print()
                print(structural_conditions(sym, goal))
    if not args.no_properties:
        print()
        t1 = time.perf_counter()
        _status("checking the properties (M SPD, Ṁ − 2S skew, linearity in the parameters) …")
        small = sym.simplified
        print(sym.check_properties(regressor=small, base=small))
        print(f"(properties in {time.perf_counter() - t1:.2f} s)")
    if not args.no_bounds:
        print()
        _status(f"bounds k0 … k7 from {args.samples} samples (compiling the kernels on first use) …")
        print(bounds(source, n_samples=args.samples, seed=args.seed))
    return 0


def _json(args: argparse.Namespace, source: object, symbolic: object, bounds: object) -> int:
    """The structure and the bounds as JSON (the properties and conditions stay text-only)."""
    import dataclasses

    import numpy as np

    from robodyn.cli._common import print_json
    from robodyn.cli.derive import _status

    _status("deriving the closed form …")
    st = symbolic(source).structure()
    data: dict = {
        "model": st.name, "n": st.n, "exact": st.exact,
        "M": st.matrix_labels(), "c": [e.label for e in st.c], "g": [e.label for e in st.g],
        "M_diagonal": st.M_diagonal, "M_constant": st.M_constant, "c_zero": st.c_zero, "g_zero": st.g_zero,
        "g_decoupled": st.g_decoupled,
    }
    if not args.no_bounds:
        _status(f"bounds k0 … k7 from {args.samples} samples …")
        b = bounds(source, n_samples=args.samples, seed=args.seed)
        data["bounds"] = {f.name: getattr(b, f.name) for f in dataclasses.fields(b)
                          if isinstance(getattr(b, f.name), (float, int, np.ndarray, np.floating))}
    print_json(data)
    return 0
