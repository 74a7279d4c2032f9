"""``robodyn tour``: the main job — the lecture from start to end, computed on the built-in robots.

In about a minute: the built-in robots; the planar 2R's model, its closed form and structure;
the parallelogram arm's closed form and the condition that decouples it; the bounds on M, S, g
and the eigenvalue range of M; the effect of motors, friction and elastic joints; a simulation
(with an animation); a linearization at two equilibria; the lecture's 0.5 s cubic motion scaled
into the torque limits; the minimum-time and minimum-energy motions. Everything is collected in
a :class:`robodyn.report.Report` and written to a folder (default ``./robodyn-tour/``):
``report.html`` (one self-contained page, formulas as MathML, figures embedded) and
``report.md`` with its figures beside it. The terminal shows the progress (on a terminal only),
a short summary and where the report is.
"""

from __future__ import annotations

import argparse
from typing import Any, NamedTuple

import numpy as np

__all__ = ["register", "run", "tour_report", "TourResult", "TOUR_STEPS", "DEFAULT_FOLDER", "OPTIMAL_LIMITS"]

#: where the report goes without ``--out``
DEFAULT_FOLDER = "robodyn-tour"
#: the steps of the tour (its progress bar)
TOUR_STEPS = 10
#: input bounds of the optimal motions on the 2R, N·m (as ``robodyn optimize planar_2r``)
OPTIMAL_LIMITS = (60.0, 25.0)


def register(sub: argparse._SubParsersAction) -> None:
    """Add the ``tour`` subcommand to the CLI's subparsers."""
    p = sub.add_parser(
        "tour", help="the lecture from start to end on the built-in robots, as a report (about a minute)",
        description="The dynamic model of the built-in robots from start to end: closed forms, structure and the "
                    "decoupling condition, bounds, motors, friction and elastic joints, a simulation, a "
                    "linearization, the lecture's time scaling and the optimal motions. Writes the report folder "
                    "(report.html, offline, and report.md with its figures) and prints a short summary.")
    p.add_argument("--backend", choices=("auto", "compiled", "casadi"), default="auto",
                   help="kernel backend: compiled C (auto, when a compiler is found) or CasADi's evaluator")
    p.add_argument("--out", metavar="DIR", default=DEFAULT_FOLDER,
                   help=f"the report folder (default ./{DEFAULT_FOLDER}/; created)")
    p.set_defaults(func=run)


def _fmt(a: np.ndarray) -> str:
    """Numbers to 4 decimals, as NumPy prints them (no ``-0.``)."""
    return np.array2string(np.round(np.asarray(a, float), 4) + 0.0, precision=4, suppress_small=True,
                           max_line_width=100)


def _matrix_rows(A: np.ndarray) -> list[tuple[Any, ...]]:
    return [(str(i + 1), *row) for i, row in enumerate(np.asarray(A))]


class TourResult(NamedTuple):
    """What :func:`tour_report` computed: the report, the summary lines for the terminal, the steps
    (their wall times)."""

    report: Any
    summary: list[str]
    steps: Any


def tour_report(backend: str | None = None, *, steps: Any = None) -> TourResult:
    """Compute the tour (nothing is printed; a progress bar on stderr when it is a terminal).

    Parameters
    ----------
    backend : {"compiled", "casadi"}, optional
        Kernel backend (default: as ``rd.dynamics``).
    steps : robodyn.cli.report.Steps, optional
        Progress and timing (default: a bar of :data:`TOUR_STEPS` steps, shown on a terminal).

    Returns
    -------
    TourResult
    """
    import sympy as sp

    import robodyn as rd
    from robodyn.cli.report import (Steps, _figure, add_closed_form_section, add_linearization_section,
                                    add_optimal_section, add_simulation_section, add_timing_section,
                                    add_workspace_section, exact_structure_grid)
    from robodyn.plots import motion_figure, scaling_figure, structure_figure
    from robodyn.report import Report
    from robodyn.report.results import add_conditions, conditions_title
    from robodyn.uses.lecture import LECTURE_GOAL, LECTURE_START, scaling_example

    steps = steps if steps is not None else Steps(TOUR_STEPS, desc="robodyn tour")
    summary: list[str] = []
    report = Report("robodyn tour — the dynamic model of robot manipulators, computed")
    zoo = report.section("The built-in robots")
    builtins = {name: rd.models.get(name) for name in rd.models.available()}
    zoo.table(("robot", "what it is"), [(name, m.summary().split("\n", 1)[0].split(": ", 1)[-1])
                                         for name, m in builtins.items()],
              caption="rd.models.get(name) or robodyn show NAME; their summaries are in the appendix")
    summary.append(f"built-in robots: {', '.join(rd.models.available())}")

    robot = rd.models.planar_2r()
    with steps("the 2R's kernels"):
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
    summary.append(f"planar 2R at q = {_fmt(q)} rad: τ = {_fmt(tau)} N·m, forward dynamics recovers q̈ to "
                   f"{np.max(np.abs(qdd_fd - qdd)):.0e} (kernels: {dyn.backend})")

    with steps("the 2R in closed form"):
        st = add_closed_form_section(report, rd.symbolic(robot), "The same model in closed form (SymPy, Euler–Lagrange)")
    summary.append("2R closed form: " + st.summary())

    with steps("the parallelogram"):
        par = rd.models.parallelogram()
        psym = rd.symbolic(par)
        cond = rd.structural_conditions(psym, "M_diagonal")  # solved, and the solution checked
        pdyn = rd.dynamics(par, backend=backend)
        qp, qdp = np.array([0.4, 1.9]), np.array([1.0, -1.0])
        Mp, cp, gp = pdyn.mass_matrix(qp), pdyn.coriolis(qp, qdp), pdyn.gravity(qp)
        pst = psym.structure()
    arm = report.section("The parallelogram arm (closed chain, minimal coordinates)")
    m12 = sp.Symbol("m12")
    arm.formula(psym.M[0, 1], lhs=m12, names={**psym.latex_names, m12: "m_{12}"})
    arm.paragraph(conditions_title(cond) + ":")
    add_conditions(arm, cond)
    arm.paragraph(f"its default numbers satisfy it: at q = {_fmt(qp)} rad, q̇ = {_fmt(qdp)} rad/s "
                  "(kernels compiled from the closed form)")
    arm.table(("", "1", "2"), _matrix_rows(Mp), caption="M(q) [kg·m²]", decimals=4)
    arm.table(("coordinate", "c(q, q̇)", "g(q)"), [(str(i + 1), cp[i], gp[i]) for i in range(par.n)],
              units=("", "N·m", "N·m"), decimals=4)
    kinds, labels = exact_structure_grid(pst)
    _figure(arm, structure_figure(kinds, labels, title="parallelogram: M(q)"),
            "the parallelogram's M(q) with its default numbers: diagonal and constant (the decoupling condition holds)")
    summary.append(f"parallelogram: M diagonal when {'; '.join(sp.sstr(r.lhs) + ' = ' + sp.sstr(r.rhs) for r in cond.relations)}"
                   f"; with its numbers M = diag{_fmt(np.diag(Mp))} kg·m², c = {_fmt(cp)} N·m")

    with steps("bounds and the eigenvalues of M"):
        imap, b = add_workspace_section(report, robot, dyn, title="Bounds on M, S, g and the eigenvalues of M (planar 2R)")
    summary.append(f"2R bounds: λ(M) in [{imap.range.lambda_min:.4g}, {imap.range.lambda_max:.4g}] kg·m², "
                   f"k4 = {b.k4:.4g} kg·m², k6 = {b.k6:.4g} N·m")

    with steps("motors, friction, elastic joints"):
        _adding_terms(report.section("Adding dynamic terms to the 2R: motors, friction, elastic joints"),
                      robot, tau, q, qd, qdd, backend)
    Bm = np.asarray(_TOUR_ROTOR_INERTIA) * np.asarray(_TOUR_RATIO) ** 2
    summary.append(f"motors add B_m = I_m n_r² = {_fmt(Bm)} kg·m² to the diagonal of M; friction F_V q̇ + F_C±; "
                   f"elastic joints: 2N = 4 coordinates")

    with steps("a simulation"):
        sim, drift, _ = add_simulation_section(report, robot, dyn, np.array([0.0, 0.0]), 3.0,
                                               title="Simulation: the 2R released from rest, horizontal")
    summary.append(f"simulation: 3 s of free motion (RK4, 1 ms), T + U kept to {drift:.1e}; animated")

    with steps("linearization"):
        down, up = np.array(LECTURE_START), np.array([np.pi / 2, 0.0])
        lins = add_linearization_section(report, robot, dyn, [("hanging down", down), ("upright", up)],
                                         title="Linearization at an equilibrium (planar 2R)")
        eq = rd.equilibrium(dyn, np.zeros(2), np.array([-1.4, 0.2]))
    report.sections[-1].paragraph(f"rd.equilibrium finds the rest position of u = 0 from the guess (−1.4, 0.2): "
                                  f"q = {_fmt(eq)} rad (hanging down)")
    w = lins[0].natural_frequencies
    summary.append(f"linearization: hanging down {lins[0].stability} (ω = {_fmt(np.unique(np.round(w, 4)))} rad/s), "
                   f"upright {lins[1].stability}")

    with steps("time scaling"):
        ex = scaling_example(dyn)
        sc = report.section("Time scaling: the lecture's 0.5 s cubic motion scaled into the torque limits")
        sc.paragraph(f"the 2R from hanging down q = {_fmt(np.array(LECTURE_START))} rad to link 1 horizontal, link 2 up "
                     f"q = {_fmt(np.array(LECTURE_GOAL))} rad on cubic polynomials in T = 0.5 s; "
                     f"limits |τ| ≤ {_fmt(ex.original.tau_max)} N·m")
        for v in ex.violations:
            sc.paragraph(f"T = 0.5 s: {v}")
        sc.table(("motion", "T", "peak |τ1|", "peak |τ2|", "within the limits"),
                 [(label, p.trajectory.duration, *p.peak(), "yes" if p.within_limits() else "no")
                  for label, p in (("original", ex.original), (f"k = {ex.k:g}", ex.scaled),
                                   (f"k_min = {ex.k_min:.6g}", ex.minimal))],
                 units=("", "s", "N·m", "N·m", ""), decimals=4,
                 caption="uniform scaling t → k t: τ_k(t) = (τ(t/k) − g)/k² + g, the gravity part unchanged")
        sc.paragraph(f"smallest k: {ex.k_min:.6g} ({ex.scaling.reason})")
        tr = ex.original.trajectory
        _figure(sc, motion_figure(tr.t, tr.q, list(ex.original.joint_names), qd=tr.qd,
                                  title="the 0.5 s cubic motion"), "joint motion of the lecture's cubic motion")
        _figure(sc, scaling_figure(ex), "torques of the original motion against the limits, scaled by k = 2 "
                "and by the smallest k (solid), their gravity parts (dotted), the limits (dashed)")
    over = sorted({v.joint for v in ex.violations})
    summary.append(f"time scaling: in T = 0.5 s joint {', '.join(str(j + 1) for j in over)} exceeds its limit, k = {ex.k:g} fits, "
                   f"smallest k = {ex.k_min:.4g} (T = {0.5 * ex.k_min:.4g} s)")

    with steps("optimal motions (IPOPT)"):
        fast, econ = add_optimal_section(report, robot, dyn, np.array(LECTURE_START), np.array(LECTURE_GOAL),
                                         np.array(OPTIMAL_LIMITS), energy_factor=1.5,
                                         title="Minimum-time and minimum-energy motions (planar 2R)")
    summary.append(f"optimal motions with |τ| ≤ {_fmt(np.array(OPTIMAL_LIMITS))} N·m: minimum time T = {fast.T:.4g} s; "
                   f"minimum energy in {econ.T:.4g} s: ∫uᵀu dt = {econ.energy:.4g} N²·m²·s")
    appendix = report.section("Appendix: the built-in robots' summaries")
    for m in builtins.values():
        appendix.preformatted(m.summary())
    add_timing_section(report, steps)
    return TourResult(report, summary, steps)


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
    """Compute the tour, write the report folder, print a short summary and where the report is;
    exit status 0."""
    from robodyn.cli.report import Steps
    from robodyn.report.document import check_folder

    check_folder(args.out)  # fail before computing, not after
    steps = Steps(TOUR_STEPS, desc="robodyn tour")
    try:
        result = tour_report(None if args.backend == "auto" else args.backend, steps=steps)
        files = result.report.write(args.out)
    finally:
        steps.close()
    print("robodyn tour — the dynamic model of robot manipulators, computed")
    for line in result.summary:
        print("  " + line)
    print(f"done in {steps.seconds:.0f} s; the report (every step with its formulas, tables and figures):")
    print(f"  {files.html}   (open it in a browser; works offline)")
    print(f"  {files.markdown}   (Markdown, figures in {files.markdown.parent / 'report-figures'})")
    return 0
