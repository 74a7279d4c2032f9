"""``robodyn tour``: the main job — the built-in robots and their dynamics, end to end."""

from __future__ import annotations

import argparse

import numpy as np


def register(sub: argparse._SubParsersAction) -> None:
    p = sub.add_parser("tour", help="a tour of the built-in robots and their dynamic models")
    p.add_argument("--backend", choices=("auto", "compiled", "casadi"), default="auto",
                   help="kernel backend: compiled C (auto, when a compiler is found) or CasADi's evaluator")
    p.set_defaults(func=run)


def _fmt(a: np.ndarray) -> str:
    return np.array2string(np.asarray(a), precision=4, suppress_small=True, max_line_width=100)


def run(args: argparse.Namespace) -> int:
    import robodyn as rd

    print("robodyn tour — the built-in robots\n")
    for name in rd.models.available():
        print(rd.models.get(name).summary())
        print()

    robot = rd.models.planar_2r()
    dyn = rd.dynamics(robot, backend=None if args.backend == "auto" else args.backend)
    q = np.array([0.3, 0.6])
    qd = np.array([0.5, -0.4])
    qdd = np.array([1.0, 2.0])
    print("Planar 2R dynamic model  M(q) q̈ + c(q, q̇) + g(q) = τ   (Newton–Euler kernels)")
    print(f"  q = {_fmt(q)} rad, q̇ = {_fmt(qd)} rad/s, q̈ = {_fmt(qdd)} rad/s²")
    M = dyn.mass_matrix(q)
    print("  M(q) [kg·m²] =\n    " + _fmt(M).replace("\n", "\n    "))
    print(f"  c(q, q̇) [N·m] = {_fmt(dyn.coriolis(q, qd))}")
    print(f"  g(q) [N·m] = {_fmt(dyn.gravity(q))}")
    tau = dyn.inverse_dynamics(q, qd, qdd)
    print(f"  τ = M q̈ + c + g [N·m] = {_fmt(tau)}")
    print(f"  forward dynamics q̈(q, q̇, τ) = {_fmt(dyn.forward_dynamics(q, qd, tau))} (recovers q̈)")
    S = dyn.coriolis_matrix(q, qd)
    print("  S(q, q̇) (Christoffel, c = S q̇) =\n    " + _fmt(S).replace("\n", "\n    "))
    print(f"  M symmetric positive definite: eigenvalues {_fmt(np.linalg.eigvalsh(M))}")
    print(f"  kernels: {dyn.backend}")

    print("\nThe same model in closed form (SymPy, Euler–Lagrange):")
    sym = rd.symbolic(robot)
    print("  " + sym.text().replace("\n", "\n  "))
    print("\n" + str(sym.structure()))

    print("\nThe parallelogram arm (closed chain, minimal coordinates):")
    par = rd.models.parallelogram()
    psym = rd.symbolic(par)
    print("  m12 = " + str(psym.M[0, 1]))
    print(rd.structural_conditions(psym, "M_diagonal"))
    pdyn = rd.dynamics(par, backend=None if args.backend == "auto" else args.backend)
    qp = np.array([0.4, 1.9])
    print(f"  its default numbers satisfy it: M(q) at q = {_fmt(qp)} (compiled from the closed form) =")
    print("    " + _fmt(pdyn.mass_matrix(qp)).replace("\n", "\n    "))
    print(f"  c(q, q̇) at q̇ = (1, -1): {_fmt(pdyn.coriolis(qp, np.array([1.0, -1.0])))}, g(q) = {_fmt(pdyn.gravity(qp))}")
    return 0
