"""``robodyn report MODEL``: one robot's dynamic model, computed and drawn, as a report folder.

The report is one self-contained HTML page (formulas as MathML, figures as ``data:`` URIs,
tables; nothing is fetched) and a Markdown copy with its figures as files beside it. For any
robot — built-in, YAML, URDF, an example-robot-data name — it holds: the robot, the model at a
sample state, the closed form (up to :data:`CLOSED_FORM_JOINTS` joints; larger models get a
numeric structure test instead), the structure of M(q) as a grid, the eigenvalue range of M over
the workspace and the bounds k0 … k7, a rest-to-rest motion and its torques against the limits
(scaled into them when they are finite), a simulation (an animation for a planar robot), a
linearization at an equilibrium, and — for small robots with torque limits — the minimum-time
motion. The section builders are shared with ``robodyn tour``.
"""

from __future__ import annotations

import argparse
import contextlib
import sys
import time
from dataclasses import dataclass, field
from typing import Any, Iterator

import numpy as np

from robodyn.cli._common import add_model_argument, load_model

__all__ = ["register", "run", "model_report", "Steps", "CLOSED_FORM_JOINTS", "OPTIMAL_JOINTS", "numeric_structure"]

#: largest model listed in closed form (and whose structure is decided symbolically)
CLOSED_FORM_JOINTS = 3
#: largest model whose minimum-time motion the report computes
OPTIMAL_JOINTS = 3
#: the steps of :func:`model_report` (its progress bar)
REPORT_STEPS = 7


def register(sub: argparse._SubParsersAction) -> None:
    """Add the ``report`` subcommand to the CLI's subparsers."""
    p = sub.add_parser(
        "report", help="a report of one robot's dynamic model: HTML (offline, MathML) and Markdown with figures",
        description="Compute MODEL's dynamic model and its uses and write a report folder: report.html (one "
                    "self-contained page: formulas as MathML, figures embedded, tables) and report.md with its "
                    "figures in report-figures/. Prints where it is and a short summary.")
    add_model_argument(p)
    p.add_argument("--out", metavar="DIR", default=None, help="the report folder (default ./robodyn-report-MODEL/)")
    p.add_argument("--backend", choices=("auto", "compiled", "casadi"), default="auto",
                   help="kernel backend: compiled C (auto, when a compiler is found) or CasADi's evaluator")
    p.set_defaults(func=run)


# ---------------------------------------------------------------------------- progress and timing
@dataclass
class Steps:
    """The steps of a long computation: a tqdm bar on stderr (shown only on a terminal unless
    ``show`` is given) and the wall time of each step.

    Use ``with steps("deriving the closed form"): ...`` for each step.
    """

    total: int
    desc: str = "robodyn"
    show: bool | None = None
    times: list[tuple[str, float]] = field(default_factory=list)

    def __post_init__(self) -> None:
        from tqdm.auto import tqdm

        self._bar = tqdm(total=self.total, desc=self.desc, unit="step", file=sys.stderr, leave=False,
                         disable=None if self.show is None else not self.show, dynamic_ncols=True,
                         bar_format="{desc} [{n_fmt}/{total_fmt} steps, {elapsed}]")

    @contextlib.contextmanager
    def __call__(self, what: str) -> Iterator[None]:
        self._bar.set_description_str(f"{self.desc}: {what}", refresh=True)
        t0 = time.perf_counter()
        try:
            yield
        finally:
            self.times.append((what, time.perf_counter() - t0))
            self._bar.update()

    def close(self) -> None:
        """Remove the bar from the terminal."""
        self._bar.close()

    @property
    def seconds(self) -> float:
        """Total wall time of the steps so far, s."""
        return sum(s for _, s in self.times)


# ---------------------------------------------------------------------------- helpers
def _fmt(a: Any, digits: int = 4) -> str:
    return "(" + ", ".join(f"{x:.{digits}g}" for x in np.asarray(a, float).ravel()) + ")"


def _kinds(model: Any) -> tuple[str, ...]:
    """``"R"``/``"P"`` of every coordinate (a system's coordinates count as angles)."""
    types = getattr(model, "joint_types", None)
    if types is None:
        return ("R",) * model.n
    types = tuple(types)
    return types * (model.n // len(types)) if len(types) != model.n else types


def _unit(kinds: tuple[str, ...], r: str, p: str) -> str:
    s = set(kinds)
    return r if s == {"R"} else p if s == {"P"} else f"{r} or {p}"


def _names(model: Any) -> list[str]:
    return list(getattr(model, "coordinates", None) or [f"q{i + 1}" for i in range(model.n)])


def _is_rigid_robot(model: Any) -> bool:
    import robodyn as rd

    return isinstance(model, rd.Robot)


def sample_motion(model: Any) -> tuple[np.ndarray, np.ndarray]:
    """A start and a goal inside the joint limits: the start at the middle of finite limits (else
    0), the goal 0.6 rad (R) / 0.2 m (P) further, at most 40 % of a finite range."""
    n = model.n
    limits = getattr(model, "limits", None)
    lo = np.full(n, -np.inf) if limits is None else np.asarray(limits.q_min, float)
    hi = np.full(n, np.inf) if limits is None else np.asarray(limits.q_max, float)
    finite = np.isfinite(lo) & np.isfinite(hi)
    q0 = np.where(finite, 0.5 * (np.where(finite, lo, 0) + np.where(finite, hi, 0)), 0.0)
    step = np.array([0.6 if k == "R" else 0.2 for k in _kinds(model)])
    step = np.where(finite, np.minimum(step, 0.4 * (np.where(finite, hi, 1) - np.where(finite, lo, 0))), step)
    return q0, q0 + step


def numeric_structure(dyn: Any, *, samples: int = 4, seed: int = 0, rtol: float = 1e-9) -> tuple[list, list]:
    """The structure of M(q) by a numeric test on the kernels: each entry zero (on every sample),
    constant (unchanged when any single joint moves), or variable, with the joints it depends
    on (a joint counts when moving it by a random 0.3–1.3 rad or m changes the entry at any
    sample by more than ``rtol`` times the largest entry of M).

    Returns
    -------
    kinds, labels : (n, n) nested lists of str
        ``"zero"``/``"constant"``/``"variable"`` and the textbook labels ``m12(q2, q3)``.
    """
    n = dyn.n
    rng = np.random.default_rng(seed)
    Q = rng.uniform(-np.pi, np.pi, (samples, n))
    M0 = dyn.mass_matrix(Q)
    scale = float(np.max(np.abs(M0))) or 1.0
    tol = rtol * scale
    steps = rng.uniform(0.3, 1.3, (samples, n)) * rng.choice([-1.0, 1.0], (samples, n))
    Qs = np.repeat(Q[:, None, :], n, axis=1)
    Qs[:, np.arange(n), np.arange(n)] += steps
    Mk = dyn.mass_matrix(Qs.reshape(-1, n)).reshape(samples, n, n, n)  # (sample, moved joint, i, j)
    moves = np.max(np.abs(Mk - M0[:, None]), axis=0) > tol  # (moved joint, i, j)
    kinds, labels = [], []
    for i in range(n):
        krow, lrow = [], []
        for j in range(n):
            deps = [f"q{k + 1}" for k in range(n) if moves[k, i, j] or moves[k, j, i]]  # M is symmetric
            a, b = min(i, j) + 1, max(i, j) + 1
            name = f"m{a}{b}" if n < 10 else f"m{a},{b}"
            if deps:
                krow.append("variable")
                lrow.append(f"{name}({', '.join(deps)})" if n < 10 else name)
            elif np.max(np.abs(M0[:, i, j])) <= tol:
                krow.append("zero")
                lrow.append("0")
            else:
                krow.append("constant")
                lrow.append(name)
        kinds.append(krow)
        labels.append(lrow)
    return kinds, labels


def exact_structure_grid(st: Any) -> tuple[list, list]:
    """``kinds, labels`` of a :class:`robodyn.closed_form.structure.Structure`'s M."""
    return ([[e.kind for e in row] for row in st.M], st.matrix_labels())


def _figure(section: Any, fig: Any, caption: str) -> None:
    from robodyn.plots import png

    section.figure(png(fig), caption)


# ---------------------------------------------------------------------------- sections
def add_state_section(report: Any, model: Any, dyn: Any, q: np.ndarray, qd: np.ndarray, qdd: np.ndarray,
                      title: str) -> dict[str, Any]:
    """The model at one state: a table of q, q̇, q̈, c, g, τ, q̈ from τ; M (up to 8 coordinates)."""
    kinds = _kinds(model)
    M = dyn.mass_matrix(q)
    c, g = dyn.coriolis(q, qd), dyn.gravity(q)
    tau = dyn.inverse_dynamics(q, qd, qdd)
    n_u = len(getattr(model, "inputs", ())) or model.n
    sec = report.section(title)
    u = lambda r, p: _unit(kinds, r, p)  # noqa: E731
    header = ["coordinate", "q", "q̇", "q̈", "c(q, q̇)", "g(q)", "τ"]
    units = ["", u("rad", "m"), u("rad/s", "m/s"), u("rad/s²", "m/s²"), u("N·m", "N"), u("N·m", "N"), u("N·m", "N")]
    cols = [_names(model), q, qd, qdd, c, g, tau]
    back = None
    if n_u == model.n:
        back = dyn.forward_dynamics(q, qd, tau)
        header.append("q̈ from τ")
        units.append(u("rad/s²", "m/s²"))
        cols.append(back)
        caption = "at a sample state: τ = M q̈ + c + g; forward dynamics q̈(q, q̇, τ) recovers q̈"
    else:
        caption = (f"at a sample state: the {model.n} generalized forces M q̈ + c + g ({n_u} inputs act on the "
                   "motors; the link rows are the transmission's)")
    sec.table(header, list(zip(*cols)), units=units, decimals=4, caption=caption)
    if model.n <= 8:
        sec.table(("", *[str(j + 1) for j in range(model.n)]), [(str(i + 1), *row) for i, row in enumerate(M)],
                  caption=f"M(q) [{u('kg·m²', 'kg')}]", decimals=4)
    eig = np.linalg.eigvalsh(M)
    sec.paragraph(f"M symmetric positive definite: eigenvalues {_fmt(eig)}"
                  + (f"; |q̈ from τ − q̈| = {np.max(np.abs(back - qdd)):.1e}" if back is not None else ""))
    sec.paragraph(f"kernels: {dyn.backend}")
    return {"M": M, "tau": tau, "eigenvalues": eig}


def add_closed_form_section(report: Any, sym: Any, title: str) -> Any:
    """The closed form's listing and its exact structure (table and grid figure)."""
    from robodyn.closed_form.printing import model_listing
    from robodyn.plots import structure_figure
    from robodyn.report.results import add_listing, add_structure, structure_title

    add_listing(report.section(title), model_listing(sym))
    st = sym.structure()
    sec = report.section(structure_title(st))
    add_structure(sec, st)
    kinds, labels = exact_structure_grid(st)
    _figure(sec, structure_figure(kinds, labels, title=f"{st.name}: M(q)"),
            "the structure of M(q): each entry zero, constant or variable, and what it depends on")
    return st


def add_numeric_structure_section(report: Any, model: Any, dyn: Any, *, why: str | None = None) -> tuple[list, list]:
    """The structure of M(q) by the numeric test (:func:`numeric_structure`), as a grid figure
    (``why``: the reason the closed form is not shown, default its length)."""
    from robodyn.plots import structure_figure

    kinds, labels = numeric_structure(dyn)
    flat = [k for r in kinds for k in r]
    sec = report.section(f"{model.name}: structure of M(q) (numeric test)")
    sec.paragraph((why + ". " if why else f"the closed form of a {model.n}-coordinate model is long and slow to derive; "
                   f"it is not listed here (`robodyn derive {model.name}` prints it). ")
                  + "The structure is tested on the kernels: an entry depends on q_k when moving q_k alone changes it.")
    sec.paragraph(f"{flat.count('variable')} variable, {flat.count('constant')} constant, {flat.count('zero')} zero "
                  f"entries of {len(flat)}; M diagonal: {'yes' if all(k == 'zero' for i, r in enumerate(kinds) for j, k in enumerate(r) if i != j) else 'no'}; "
                  f"M depends on q1: {'yes' if any('q1' in lab.split('(')[-1].replace(')', '').split(', ') for r in labels for lab in r) else 'no'}")
    _figure(sec, structure_figure(kinds, labels, title=f"{model.name}: M(q) (numeric test)"),
            "the structure of M(q): each entry zero, constant or variable, and the joints it depends on")
    return kinds, labels


def add_workspace_section(report: Any, model: Any, dyn: Any, *, title: str, points: int | None = None,
                          n_samples: int = 1000) -> tuple[Any, Any]:
    """The eigenvalue range of M over the workspace (figure and table) and the bounds k0 … k7."""
    import robodyn as rd
    from robodyn.analysis import inertia_map
    from robodyn.plots import eigenvalue_figure

    sec = report.section(title)
    imap = inertia_map(model, dynamics=dyn, points=points or (181 if model.n <= 2 else 41))
    r = imap.range
    kinds = _kinds(model)
    fig = eigenvalue_figure(imap, unit=_unit(kinds, "kg·m²", "kg"),
                            joint_units=["rad" if kinds[j] == "R" else "m" for j in imap.joints])
    _figure(sec, fig, "eigenvalues of M(q) over the joints it depends on (the others at 0)")
    sec.paragraph(str(imap))
    b = rd.bounds(model, dynamics=dyn, n_samples=n_samples)
    u = lambda r_, p_: _unit(kinds, r_, p_)  # noqa: E731
    sec.table(("constant", "value", "meaning", "attained at q"),
              [("k0", b.k0, "min λ_min(M) ≤ λ(M)", _fmt(b.q_k0, 3)), ("k1", b.k1, "max λ_max(M) = max ‖M‖₂", _fmt(b.q_k1, 3)),
               ("k4", b.k4, "‖S(q, q̇)‖₂ ≤ k4 ‖q̇‖", _fmt(b.q_k4, 3)), ("k6", b.k6, "‖g(q)‖ ≤ k6", _fmt(b.q_k6, 3))],
              caption=f"bounds on the dynamic terms ({b.n_samples} samples, {b.n_refined} local refinements); "
                      f"k0, k1 in {u('kg·m²', 'kg')}, k4 in {u('kg·m²', 'kg')}, k6 in {u('N·m', 'N')}",
              decimals=None)
    sec.paragraph("k2 = k3 = k5 = k7 = 0 (revolute joints, or prismatic joints within limits)" if not b.growth else
                  f"growth terms: k2 = {b.k2:.4g}, k3 = {b.k3:.4g}, k5 = {b.k5:.4g}, k7 = {b.k7:.4g} "
                  f"(for |q| ≤ {b.r_max:.4g})")
    sec.paragraph("note: " + b.note)
    consistent = b.k0 <= r.lambda_min * (1 + 1e-9) and b.k1 >= r.lambda_max * (1 - 1e-9)
    sec.paragraph(f"check: the grid's range [{r.lambda_min:.6g}, {r.lambda_max:.6g}] lies within [k0, k1]: "
                  f"{'yes' if consistent else 'no'}")
    return imap, b


def add_motion_section(report: Any, model: Any, dyn: Any, q0: np.ndarray, qf: np.ndarray, T: float, *,
                       tau_max: Any = None, title: str, k: float | None = None) -> dict[str, Any]:
    """A cubic rest-to-rest motion: the joint motion, its torques against the limits and, with
    finite limits, the motion scaled uniformly to the smallest k that fits them (exact)."""
    import robodyn as rd
    from robodyn.plots import motion_figure, torque_figure

    sec = report.section(title)
    traj = rd.trajectories.cubic(q0, qf, T, samples=401)
    profile = rd.inverse_dynamics_along(dyn, traj, tau_max=tau_max)
    names = list(profile.joint_names)
    kinds = _kinds(model)
    sec.paragraph(f"cubic rest to rest from q0 = {_fmt(q0)} to qf = {_fmt(qf)} ({_unit(kinds, 'rad', 'm')}) in T = {T:g} s; "
                  f"torque limits {_fmt(profile.tau_max)} {_unit(kinds, 'N·m', 'N')}")
    _figure(sec, motion_figure(traj.t, traj.q, names, qd=traj.qd, title="joint motion"), "the joint motion q(t), q̇(t)")
    out: dict[str, Any] = {"profile": profile}
    has_limits = bool(np.any(np.isfinite(profile.tau_max)))
    profiles, labels = [profile], [f"T = {T:g} s"]
    rows = [("original", T, *profile.peak())]
    if has_limits:
        s = rd.min_time_scaling(dyn, profile)
        out["scaling"] = s
        if k is not None:
            scaled = rd.scaled_torque(profile, k)
            profiles.append(scaled)
            labels.append(f"k = {k:g} (T = {k * T:g} s)")
            rows.append((f"scaled by k = {k:g}", k * T, *scaled.peak()))
        if s.feasible:
            minimal = rd.scaled_torque(profile, s.k)
            profiles.append(minimal)
            labels.append(f"k_min = {s.k:.4g} (T = {s.duration:.4g} s)")
            rows.append((f"k_min = {s.k:.6g}", s.duration, *minimal.peak()))
            sec.paragraph(f"smallest uniform scaling that fits the limits: k = {s.k:.6g}, T = {s.duration:.6g} s "
                          f"(law {s.law}): {s.reason}")
        else:
            sec.paragraph(f"no uniform scaling fits the limits: {s.reason}")
        for v in profile.violations():
            sec.paragraph(f"original: {v}")
        if profile.within_limits():
            sec.paragraph("the original motion is within the limits")
    else:
        sec.paragraph("the model has no torque limits: the torques are shown without scaling")
    sec.table(("motion", "T", *[f"peak |τ{i + 1}|" for i in range(len(names))]), rows,
              units=("", "s", *[("N·m" if kk == "R" else "N") for kk in kinds[:len(names)]]), decimals=4)
    _figure(sec, torque_figure(profiles[:1], labels[:1], title="torques against the limits"),
            "torques of the motion (solid), their gravity part (dotted), the limits (dashed)")
    if len(profiles) > 1:
        _figure(sec, torque_figure(profiles, labels, title="original against scaled"),
                "the original motion against the scaled ones: scaled by k, τ_k(t) = (τ(t/k) − g)/k² + g")
    return out


def add_simulation_section(report: Any, model: Any, dyn: Any, q0: np.ndarray, t_final: float, *, title: str,
                           controller: Any = None, dt: float = 1e-3, caption: str = "") -> Any:
    """A simulation from rest at ``q0``: the energy balance, the joint motion and, for a planar
    serial robot, an animation (GIF)."""
    import robodyn as rd
    from robodyn.plots import animation_gif, chain_points, motion_figure, planar_projection, png

    sec = report.section(title)
    r = rd.simulate(dyn, q0, np.zeros(dyn.n), t_final, controller=controller, dt=dt, progress=False)
    E = r.energy
    # relative to the energy the motion exchanges (E(0) may be 0: at rest where U = 0)
    scale = max(abs(float(E[0])), float(np.max(r.kinetic_energy)), 1e-300)
    drift = float(np.max(np.abs(E - E[0])) / scale)
    what = "free motion (τ = 0)" if controller is None else type(controller).__name__
    sec.paragraph(f"{what} from rest at q0 = {_fmt(q0)} for {t_final:g} s, RK4 with dt = {dt:g} s "
                  f"({r.stats.n_steps} steps in {r.stats.wall_time * 1e3:.1f} ms, "
                  f"{'compiled loop' if r.stats.compiled else 'Python loop'})" + (f"; {caption}" if caption else ""))
    sec.table(("", "kinetic T", "potential U", "T + U"),
              [("start", r.kinetic_energy[0], r.potential_energy[0], E[0]),
               ("end", r.kinetic_energy[-1], r.potential_energy[-1], E[-1])], units=("", "J", "J", "J"), decimals=6,
              caption=f"energy balance: largest change of T + U along the run {drift:.2e} of max(|E(0)|, max T)"
                      + (" (conserved: no input, no friction)" if controller is None else ""))
    names = _names(model)
    sec.figure(png(motion_figure(r.t, r.q, names, qd=r.qd, title="simulated motion")), "the simulated joint motion")
    planar = None
    if _is_rigid_robot(model):
        pts = chain_points(model, r.q[:: max(1, len(r.t) // 400)])
        planar = planar_projection(pts)
        if planar is not None:
            xy, _ = planar
            tt = r.t[:: max(1, len(r.t) // 400)]
            sec.figure(animation_gif(xy, tt, title=f"{model.name}: {what}"),
                       "animation of the simulated motion (GIF, real time; the tool's path in orange)")
    return r, drift, planar is not None


def add_linearization_section(report: Any, model: Any, dyn: Any, equilibria: list[tuple[str, np.ndarray]], *,
                              title: str) -> list[Any]:
    """Linearizations at equilibria held by u = g(q): eigenvalues, stability, controllability."""
    import robodyn as rd

    sec = report.section(title)
    out = []
    for label, q in equilibria:
        lin = rd.linearize(dyn, q)
        eig = lin.eigenvalues
        sec.paragraph(f"{label}: q_e = {_fmt(q)}, held by u_e = g(q_e) = {_fmt(lin.u_e)}; "
                      f"{lin.stability}; {'controllable' if lin.is_controllable else 'not controllable'} "
                      f"(rank {lin.controllability_rank()} of {lin.A.shape[0]})")
        sec.table(("eigenvalue", "Re λ", "Im λ", "|λ|"),
                  [(str(k + 1), e.real, e.imag, abs(e)) for k, e in enumerate(eig)], units=("", "1/s", "1/s", "1/s"),
                  decimals=4, caption=f"Δẋ = A Δx + B Δu at {label}")
        out.append(lin)
    return out


def add_optimal_section(report: Any, model: Any, dyn: Any, q0: np.ndarray, qf: np.ndarray, tau_max: Any, *,
                        title: str, energy_factor: float | None = None) -> list[Any]:
    """The minimum-time motion (and, with ``energy_factor``, the minimum-energy motion in
    ``energy_factor × T_min``) by direct transcription (IPOPT), with their torques against the bounds."""
    import robodyn as rd
    from robodyn.plots import optimal_figure

    sec = report.section(title)
    names = _names(model)
    fast = rd.optimal_motion(dyn, q0, qf, objective="time", tau_max=tau_max)
    motions = [fast]
    if energy_factor is not None:
        motions.append(rd.optimal_motion(dyn, q0, qf, objective="energy", T=energy_factor * fast.T, tau_max=tau_max))
    rows = []
    for m in motions:
        what = "minimum time" if m.objective == "time" else f"minimum energy in {energy_factor:g} T_min"
        rows.append((what, m.T, m.energy, m.open_loop_error, m.grid, m.status))
    sec.paragraph(f"rest to rest from {_fmt(q0)} to {_fmt(qf)} with |u| ≤ {_fmt(fast.tau_max)}: collocation "
                  "of the inverse dynamics (inputs held per interval), IPOPT, refined on a doubled grid; the open-loop check simulates the held torques with "
                  "an adaptive integrator")
    sec.table(("motion", "T", "∫uᵀu dt", "open-loop error", "grid", "IPOPT"), rows,
              units=("", "s", "N²·m²·s", "rad, rad/s", "", ""), decimals=None)
    for i, a, b, sg in fast.saturation():
        sec.paragraph(f"minimum time: input {i + 1} at its {'upper' if sg > 0 else 'lower'} bound for t = {a:.3g}–{b:.3g} s")
    for m in motions:
        what = "minimum-time" if m.objective == "time" else "minimum-energy"
        _figure(sec, optimal_figure(m, names), f"the {what} motion: the held torques against their bounds and q(t)")
    return motions


def add_timing_section(report: Any, steps: Steps, title: str = "Timing") -> None:
    """The wall time of every step (measured on the machine that made the report)."""
    sec = report.section(title)
    sec.table(("step", "wall time"), [(w, s) for w, s in steps.times] + [("total", steps.seconds)],
              units=("", "s"), decimals=2)


# ---------------------------------------------------------------------------- the report
def model_report(model: Any, *, backend: str | None = None, steps: Steps | None = None) -> tuple[Any, list[str]]:
    """Compute the report of ``model`` (any robodyn model) and a short summary for the terminal.

    Parameters
    ----------
    model : Robot, LagrangianSystem or ElasticJointRobot
    backend : {"compiled", "casadi"}, optional
        Kernel backend (default: as ``rd.dynamics``).
    steps : Steps, optional
        Progress and timing of the steps (default: a bar shown on a terminal).

    Returns
    -------
    report : robodyn.report.Report
    summary : list of str
        A few lines for the terminal.
    """
    import robodyn as rd
    from robodyn.report import Report

    small = model.n <= CLOSED_FORM_JOINTS and not isinstance(model, rd.ElasticJointRobot)
    steps = steps or Steps(REPORT_STEPS, desc=f"report {model.name}")
    summary: list[str] = []
    report = Report(f"robodyn report — {model.name}")
    report.section("Robot").preformatted(model.summary())
    elastic = isinstance(model, rd.ElasticJointRobot)
    q0, qf = sample_motion(model.robot if elastic else model)  # an elastic robot's motions are of its links
    with steps("compiling the kernels"):
        dyn = rd.dynamics(model, backend=backend)
        rng = np.random.default_rng(1)
        qd, qdd = rng.uniform(-1, 1, model.n).round(2), rng.uniform(-1, 1, model.n).round(2)
        qs = np.concatenate([qf, qf]) if elastic else qf
        st = add_state_section(report, model, dyn, qs, qd, qdd, "The dynamic model  M(q) q̈ + c(q, q̇) + g(q) = τ")
    summary.append(f"{model.name}: {model.n} coordinates; kernels {dyn.backend}; eigenvalues of M at the sample "
                   f"state {_fmt(st['eigenvalues'])}")
    with steps("closed form and structure"):
        sym, why = None, None
        if small:
            try:
                sym = rd.symbolic(model)
            except rd.RobodynError as exc:  # e.g. the complete rotor model has no closed form yet
                why = f"no closed form: {exc}"
        if sym is not None:
            s = add_closed_form_section(report, sym, "The model in closed form (SymPy, Euler–Lagrange)")
            summary.append("closed form: " + s.summary())
        else:
            kinds, _ = add_numeric_structure_section(report, model, dyn, why=why)
            flat = [k for r in kinds for k in r]
            summary.append(f"structure of M (numeric test): {flat.count('variable')} variable, "
                           f"{flat.count('constant')} constant, {flat.count('zero')} zero entries")
    with steps("eigenvalues of M and bounds"):
        imap, b = add_workspace_section(report, model, dyn, title="Inertia over the workspace and the bounds k0 … k7",
                                        n_samples=1000 if model.n <= 3 else 300)
    summary.append(f"λ(M) over the workspace: [{imap.range.lambda_min:.4g}, {imap.range.lambda_max:.4g}]; "
                   f"k0 = {b.k0:.4g}, k1 = {b.k1:.4g}, k4 = {b.k4:.4g}, k6 = {b.k6:.4g}")
    with steps("a motion and its torques"):
        m = add_motion_section(report, model, dyn, q0, qf, 1.0, title="A rest-to-rest motion and its torques")
    s = m.get("scaling")
    summary.append(f"cubic motion in 1 s: peak |τ| {_fmt(m['profile'].peak())}" +
                   (f"; smallest k = {s.k:.4g}" if s is not None and s.feasible else ""))
    rigid = not elastic
    with steps("simulation"):
        start = q0 if rigid else np.concatenate([q0, q0 + dyn.gravity(np.concatenate([q0, q0]))[: model.n_links]
                                                 / np.asarray(model.stiffness)])  # motors at the static equilibrium
        r, drift, animated = add_simulation_section(report, model, dyn, start, 2.0, title="Simulation")
    summary.append(f"simulation: 2 s of free motion, energy kept to {drift:.1e}" + ("; animated" if animated else ""))
    with steps("linearization"):
        if rigid:
            lins = add_linearization_section(report, model, dyn, [("the sample start", q0)], title="Linearization at an equilibrium")
            summary.append(f"linearization at q0: {lins[0].stability}")
        else:
            report.section("Linearization at an equilibrium").paragraph(
                "not computed for elastic joints here: `robodyn linearize` takes the 2N equilibrium")
    with steps("optimal motion"):
        limits = getattr(model, "limits", None)
        finite = limits is not None and np.all(np.isfinite(limits.tau_max))
        if rigid and model.n <= OPTIMAL_JOINTS and finite:
            (fast,) = add_optimal_section(report, model, dyn, q0, qf, None, title="The minimum-time motion")
            summary.append(f"minimum-time motion: T = {fast.T:.4g} s")
        else:
            why = (f"{model.n} coordinates (computed for at most {OPTIMAL_JOINTS}; `robodyn optimize` runs it)"
                   if model.n > OPTIMAL_JOINTS else "no finite torque limits on every joint" if not finite
                   else "elastic joints (`robodyn optimize` runs it)")
            report.section("The minimum-time motion").paragraph(f"not computed: {why}")
    add_timing_section(report, steps)
    return report, summary


def default_folder(model_arg: str) -> str:
    """``robodyn-report-<name>``: the default folder for MODEL (a path's stem)."""
    from pathlib import Path

    stem = Path(model_arg).stem if any(ch in model_arg for ch in "/\\.") else model_arg
    safe = "".join(ch if ch.isalnum() or ch in "-_" else "_" for ch in stem) or "model"
    return f"robodyn-report-{safe}"


def run(args: argparse.Namespace) -> int:
    """Compute the report of MODEL, write it, print where it is and a short summary; exit status 0."""
    from robodyn.report.document import check_folder

    out = args.out if args.out is not None else default_folder(args.model)
    model = load_model(args)  # a bad MODEL leaves no folder behind
    check_folder(out)  # fail before computing, not after
    steps = Steps(REPORT_STEPS, desc=f"report {model.name}")
    try:
        report, summary = model_report(model, backend=None if args.backend == "auto" else args.backend, steps=steps)
        files = report.write(out)
    finally:
        steps.close()
    for line in summary:
        print(line)
    print(f"report written in {steps.seconds:.1f} s: {files.html} (open it in a browser) and {files.markdown}")
    return 0
