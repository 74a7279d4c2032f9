"""``robodyn linearize MODEL``: the linearization at an equilibrium, its eigenvalues, stability and
controllability."""

from __future__ import annotations

import argparse
from typing import Any

import numpy as np

from robodyn.cli._common import add_model_argument, add_output_options, load_model, output_folder, per_joint, print_json, vector


def register(sub: argparse._SubParsersAction) -> None:
    p = sub.add_parser(
        "linearize", help="linearize at an equilibrium: A, B, eigenvalues, stability, controllability",
        description="The linearization Δẋ = A Δx + B Δu of MODEL at the equilibrium (q_e, 0) held by "
                    "u_e = g(q_e) (or --u), or at the equilibrium of --u found from --q (Newton). Prints "
                    "A, B, the eigenvalues, stability and controllability; --out writes A and B (NPZ, CSV).")
    add_model_argument(p)
    p.add_argument("--q", type=vector, default=None, help="the equilibrium configuration (default 0; pi allowed)")
    p.add_argument("--u", type=vector, default=None,
                   help="the input that holds it (default g(q)); with --find, the input whose equilibrium is sought")
    p.add_argument("--find", action="store_true", help="find the equilibrium of --u from the guess --q (Newton)")
    add_output_options(p)
    p.set_defaults(func=run)


def run(args: argparse.Namespace) -> int:
    import robodyn as rd
    from robodyn.errors import ArgumentError

    model = load_model(args)
    dyn = rd.dynamics(model)
    n = dyn.n
    nu = len(model.inputs)
    q = np.zeros(n) if args.q is None else per_joint(args.q, n, "--q")
    u = None if args.u is None else per_joint(args.u, nu, "--u")
    if args.find:
        if u is None:
            raise ArgumentError("linearize: --find needs the input --u whose equilibrium is sought")
        q = rd.equilibrium(dyn, u, q)
    sys_ = rd.linearize(dyn, q, u)
    eig = sys_.eigenvalues
    names = list(getattr(model, "coordinates", None) or [f"q{i + 1}" for i in range(n)])
    data: dict[str, Any] = {
        "model": getattr(model, "name", args.model), "q_e": q, "u_e": sys_.u_e, "A": sys_.A, "B": sys_.B,
        "eigenvalues_real": eig.real, "eigenvalues_imag": eig.imag, "stability": sys_.stability,
        "controllable": sys_.is_controllable, "controllability_rank": sys_.controllability_rank(),
        "natural_frequencies": sys_.natural_frequencies, "damping_ratios": sys_.damping_ratios,
    }
    folder = output_folder(args)
    if folder is not None:
        path = folder / "linearization.npz"
        np.savez(path, A=sys_.A, B=sys_.B, q_e=q, u_e=sys_.u_e)
        np.savetxt(folder / "A.csv", sys_.A, delimiter=",")
        np.savetxt(folder / "B.csv", sys_.B, delimiter=",")
        data["files"] = [str(path), str(folder / "A.csv"), str(folder / "B.csv")]
    if args.json:
        print_json(data)
        return 0
    print(f"{data['model']}: linearization at q_e = ({', '.join(f'{x:.4g}' for x in q)}), "
          f"u_e = ({', '.join(f'{x:.4g}' for x in sys_.u_e)})")
    print(f"  state (q, q̇) with q = ({', '.join(names)})")
    with np.printoptions(precision=4, suppress=True, linewidth=120):
        print("A =")
        print(sys_.A)
        print("B =")
        print(sys_.B)
        print("eigenvalues:", np.array2string(eig, precision=4))
    print(f"  {sys_.stability}; {'controllable' if sys_.is_controllable else 'not controllable'} "
          f"(rank {sys_.controllability_rank()} of {sys_.A.shape[0]})")
    for f in data.get("files", []):
        print(f"wrote {f}")
    return 0
