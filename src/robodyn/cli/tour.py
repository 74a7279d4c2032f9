"""``robodyn tour``: the main job — the built-in robots and their dynamics, end to end.

The tour computes everything first and collects it in a :class:`robodyn.report.Report`, then
prints the report's text; with ``--out DIR`` it also writes ``DIR/report.html`` (self-contained,
formulas as MathML) and ``DIR/report.md``.
"""

from __future__ import annotations

import argparse
from typing import Any

import numpy as np


def register(sub: argparse._SubParsersAction) -> None:
    """Add the ``tour`` subcommand to the CLI's subparsers."""
    p = sub.add_parser("tour", help="a tour of the built-in robots and their dynamic models")
    p.add_argument("--backend", choices=("auto", "compiled", "casadi"), default="auto",
                   help="kernel backend: compiled C (auto, when a compiler is found) or CasADi's evaluator")
    p.add_argument("--out", metavar="DIR", default=None,
                   help="also write the report as DIR/report.html and DIR/report.md (DIR is created)")
    p.set_defaults(func=run)


def _fmt(a: np.ndarray) -> str:
    return np.array2string(np.asarray(a), precision=4, suppress_small=True, max_line_width=100)


def _matrix_rows(A: np.ndarray) -> list[tuple[Any, ...]]:
    return [(str(i + 1), *row) for i, row in enumerate(np.asarray(A))]


def tour_report(backend: str | None = None) -> Any:
    """Compute the tour and return its :class:`robodyn.report.Report` (nothing is printed).

    Parameters
    ----------
    backend : {"compiled", "casadi"}, optional
        Kernel backend (default: as ``rd.dynamics``).
    """
    import robodyn as rd
    from robodyn.closed_form.printing import model_listing
    from robodyn.report import Report
    from robodyn.report.results import add_conditions, add_listing, add_structure, conditions_title, structure_title

    report = Report("robodyn tour — the built-in robots")
    zoo = report.section()
    for name in rd.models.available():
        zoo.preformatted(rd.models.get(name).summary())

    robot = rd.models.planar_2r()
    dyn = rd.dynamics(robot, backend=backend)
    q, qd, qdd = np.array([0.3, 0.6]), np.array([0.5, -0.4]), np.array([1.0, 2.0])
    M = dyn.mass_matrix(q)
    c, g = dyn.coriolis(q, qd), dyn.gravity(q)
    tau = dyn.inverse_dynamics(q, qd, qdd)
    qdd_fd = dyn.forward_dynamics(q, qd, tau)
    S = dyn.coriolis_matrix(q, qd)
    two = report.section("Planar 2R dynamic model  M(q) q̈ + c(q, q̇) + g(q) = τ   (Newton–Euler kernels)")
    two.table(("joint", "q", "q̇", "q̈", "c(q, q̇)", "g(q)", "τ", "q̈ from τ"),
              [(str(i + 1), q[i], qd[i], qdd[i], c[i], g[i], tau[i], qdd_fd[i]) for i in range(robot.n)],
              units=("", "rad", "rad/s", "rad/s²", "N·m", "N·m", "N·m", "rad/s²"), decimals=4,
              caption="at a sample state: τ = M q̈ + c + g; forward dynamics q̈(q, q̇, τ) recovers q̈")
    two.table(("", "1", "2"), _matrix_rows(M), caption="M(q) [kg·m²]", decimals=4)
    two.table(("", "1", "2"), _matrix_rows(S), caption="S(q, q̇) (Christoffel, c = S q̇) [kg·m²/s]", decimals=4)
    two.paragraph(f"M symmetric positive definite: eigenvalues {_fmt(np.linalg.eigvalsh(M))}")
    two.paragraph(f"kernels: {dyn.backend}")
    _adding_terms(report.section("Adding dynamic terms to the 2R: motors, friction, elastic joints"),
                  robot, tau, q, qd, qdd, backend)

    sym = rd.symbolic(robot)
    add_listing(report.section("The same model in closed form (SymPy, Euler–Lagrange)"), model_listing(sym))
    st = sym.structure()
    add_structure(report.section(structure_title(st)), st)

    par = rd.models.parallelogram()
    psym = rd.symbolic(par)
    cond = rd.structural_conditions(psym, "M_diagonal")  # solved, and the solution checked
    pdyn = rd.dynamics(par, backend=backend)
    qp, qdp = np.array([0.4, 1.9]), np.array([1.0, -1.0])
    Mp, cp, gp = pdyn.mass_matrix(qp), pdyn.coriolis(qp, qdp), pdyn.gravity(qp)
    arm = report.section("The parallelogram arm (closed chain, minimal coordinates)")
    import sympy as sp

    m12 = sp.Symbol("m12")
    arm.formula(psym.M[0, 1], lhs=m12, names={**psym.latex_names, m12: "m_{12}"})
    arm.paragraph(conditions_title(cond) + ":")
    add_conditions(arm, cond)
    arm.paragraph(f"its default numbers satisfy it: at q = {_fmt(qp)} rad, q̇ = {_fmt(qdp)} rad/s "
                  "(kernels compiled from the closed form)")
    arm.table(("", "1", "2"), _matrix_rows(Mp), caption="M(q) [kg·m²]", decimals=4)
    arm.table(("coordinate", "c(q, q̇)", "g(q)"), [(str(i + 1), cp[i], gp[i]) for i in range(par.n)],
              units=("", "N·m", "N·m"), decimals=4)
    return report


# illustrative drive data for the tour's 2R (not a real robot): rotor inertias, gear ratios,
# link-side viscous and asymmetric Coulomb friction, joint stiffness
_TOUR_ROTOR_INERTIA = (1.0e-4, 0.5e-4)  # kg·m²
_TOUR_RATIO = (100.0, 80.0)
_TOUR_VISCOUS = (0.5, 0.3)  # N·m·s/rad
_TOUR_COULOMB = ((1.0, 1.2), (0.6, 0.5))  # N·m, (q̇ > 0, q̇ < 0)
_TOUR_STIFFNESS = (2000.0, 1000.0)  # N·m/rad


def _adding_terms(sec: Any, robot: Any, tau: np.ndarray, q: np.ndarray, qd: np.ndarray, qdd: np.ndarray,
                  backend: str | None) -> None:
    """The lecture's "adding dynamic terms" on the 2R at the tour's sample state."""
    import robodyn as rd

    motors = robot.with_motors(_TOUR_ROTOR_INERTIA, _TOUR_RATIO)
    both = motors.with_friction(viscous=_TOUR_VISCOUS, coulomb=_TOUR_COULOMB)
    rows = []
    for label, model in (("rigid", robot), ("+ motors (B_m = I_m n_r²)", motors), ("+ friction", both)):
        d = rd.dynamics(model, backend=backend)
        t = d.inverse_dynamics(q, qd, qdd)
        rows.append((label, d.mass_matrix(q)[0, 0], d.mass_matrix(q)[1, 1], t[0], t[1]))
    sec.table(("model", "M11", "M22", "τ1", "τ2"), rows, units=("", "kg·m²", "kg·m²", "N·m", "N·m"),
              decimals=4, caption="the same motion: rotor inertia adds I_m n_r² to the diagonal of M "
              "(and nothing to c); friction F_V q̇ + F_C± adds a velocity-only torque")
    Bm = np.asarray(_TOUR_ROTOR_INERTIA) * np.asarray(_TOUR_RATIO) ** 2
    elastic = rd.ElasticJointRobot(robot, _TOUR_STIFFNESS, Bm)
    K = np.asarray(_TOUR_STIFFNESS)
    g = rd.dynamics(robot, backend=backend).gravity(q)
    sec.paragraph(
        f"elastic joints (K = {_fmt(K)} N·m/rad, B_m = {_fmt(Bm)} kg·m², 2N = {elastic.n} coordinates): "
        f"held at rest at q, the motors stand at θ = q + K⁻¹ g(q) = {_fmt(q + g / K)} rad, a deflection of "
        f"{_fmt(g / K)} rad, with τ = g(q) = {_fmt(g)} N·m")
    ed = rd.dynamics(elastic, backend=backend)
    x_q = np.concatenate([q, q + g / K])
    residual = ed.inverse_dynamics(x_q, np.zeros(4), np.zeros(4))
    sec.paragraph(f"check: the 2N inverse dynamics at that rest state gives (link rows, motor rows) = "
                  f"{_fmt(residual)} N·m (zero on the links, g(q) on the motors)")


def run(args: argparse.Namespace) -> int:
    """Compute the tour, print its report; write HTML and Markdown with ``--out``; exit status 0."""
    from robodyn.report.document import check_folder

    if args.out is not None:
        check_folder(args.out)  # fail before computing, not after
    report = tour_report(None if args.backend == "auto" else args.backend)
    print(report.text())
    if args.out is not None:
        files = report.write(args.out)
        print(f"\nreport written: {files.html}, {files.markdown}")
    return 0
