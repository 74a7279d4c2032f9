"""Sweeps: one job over a grid of parameters — robot parameters, start/goal configurations,
durations, limits — run on Dask, one row of figures (or of the error) per grid point.

A :class:`SweepJob` names a use (``"inverse_dynamics_along"``, ``"min_time_scaling"``,
``"optimal_motion"``, ``"simulate"``, ``"bounds"``), the model and the parameters that stay
fixed; the grid gives the parameters that vary. :func:`sweep` runs every point and returns a
pandas DataFrame.

How it runs
-----------
* ``client=None`` (default): an embedded ``distributed.LocalCluster`` of worker processes, one
  per core (``workers=``), one thread each; ``client="tcp://HOST:PORT"`` or a
  ``distributed.Client``: the same tasks on that cluster; ``client="serial"``: in this process,
  point after point (the reference the parallel runs are tested against).
* The job travels to the workers by its description: the model (a frozen dataclass of numbers,
  pickle-safe) and the parameters. Kernels never travel: each worker builds the variant robot
  of a point and gets its kernels from ``rd.dynamics`` (compiled once per robot fingerprint
  and loaded from the worker's kernel cache, ``$ROBODYN_CACHE_DIR``, afterwards), and keeps
  them in memory for the next points of the same robot.
* Points go out in chunks of ``chunk`` points per Dask task; the results stream back as tasks
  finish. With ``out=`` every finished chunk is appended at once to a journal beside the output
  file (``<out>.partial.jsonl``); the table is written when the sweep ends and the journal
  removed. Giving the same ``out`` again resumes: the points already in the file or in the
  journal are skipped. A worker that dies takes only its unfinished task with it; Dask runs
  that task again elsewhere.
* A point that fails (an infeasible problem, a parameter the model refuses, a solver that does
  not converge) gives a row with the error as text (``"SolverError: ..."``) and no figures; the
  sweep goes on. A malformed grid or job (unknown parameter, wrong number of joints, a value
  that is not a number) is refused before anything runs.

Parameters of a point
---------------------
Per-joint (per-link) parameters take a vector (expanded into columns ``name.1 … name.n``), one
number for every joint, or one component ``name.i`` (1-based). Robot parameters (any job, on a
:class:`robodyn.Robot`):

``payload``
    kg at the tool (a point mass in the tip frame, :meth:`Robot.with_payload`; 0: none).
``mass`` (per link)
    kg; the link's inertia about its centre of mass is scaled by the same ratio (the same
    shape and mass distribution, another density).
``viscous``, ``coulomb`` (per joint)
    Link-side friction: N·m·s/rad and N·m (R), N·s/m and N (P); symmetric Coulomb levels. The
    robot's other friction coefficients are kept (static friction models only).
``motor_inertia``, ``ratio`` (per joint)
    Rotor inertias I_m (kg·m²) and reduction ratios n_r; the robot's motor model and coupling
    are kept, a robot without motors needs both.

Job parameters, by job (defaults in brackets):

``inverse_dynamics_along``, ``min_time_scaling``
    ``q0`` [0], ``qf`` (rad or m), ``T`` (s), ``profile`` ["cubic"; "quintic"], ``samples``
    [201], ``tau_max`` [the robot's] (N·m or N). Figures: ``peak_tau.i``, ``within_limits``;
    ``min_time_scaling`` adds ``k_min`` (inf when no k fits), ``T_min`` = k_min T (s),
    ``feasible``, ``binding_joint`` (its name) and ``reason``.
``optimal_motion``
    ``q0``, ``qf``, ``objective`` ["time"; "energy"], ``T`` (s, energy only), ``tau_max``,
    ``qd_max`` (rad/s or m/s), ``grid`` [40], ``refine`` [True], ``substeps``, ``smoothing``,
    ``tol``, ``max_iter`` as :func:`robodyn.optimal_motion`. Figures: ``T_opt`` (s),
    ``energy`` (N²·m²·s), ``status``, ``iterations``, ``open_loop_error``, ``peak_tau.i``.
``simulate``
    ``q0`` [0], ``qd0`` [0] (rad/s or m/s), ``t_final`` (s), ``dt`` [1e-3], ``method``
    ["rk4"], ``controller`` ["none": the constant ``torque`` [0]; "pd", "pd_gravity": to the
    set-point ``qf`` with gains ``kp`` (N·m/rad or N/m) and ``kd`` (N·m·s/rad or N·s/m)].
    Figures: ``q_final.i``, ``qd_final.i``, ``peak_tau.i``, ``energy_change`` = E(t_final) −
    E(0) (J; the integration error for free motion without friction), ``max_error`` =
    max_i |q_i(t_final) − qf_i| (controlled runs).
``bounds``
    ``n_samples`` [2000], ``seed`` [0], ``refine`` [4]. Figures ``k0 … k7``.

Every row also has ``point`` (the index in the grid), ``error`` (None or the text),
``wall_time`` (s on the worker, building or loading the kernels included), ``point_id`` (a hash
of the point's parameters, the key of resuming) and ``job_id`` (a hash of the job: a file of
another job is refused, never mixed in).
"""

from __future__ import annotations

import contextlib
import dataclasses
import hashlib
import itertools
import json
import logging
import math
import os
import pickle
import sys
import time
from collections import OrderedDict
from pathlib import Path
from typing import Any, Callable, Iterable, Mapping, Sequence

import numpy as np

from robodyn.errors import ArgumentError, RobodynError, ShapeError, from_interrupt, short_repr

__all__ = ["sweep", "SweepJob", "SweepSpec", "load_sweep_spec", "JOBS", "sweep_parameters"]

log = logging.getLogger(__name__)

JOBS = ("inverse_dynamics_along", "min_time_scaling", "optimal_motion", "simulate", "bounds")

# kinds: "float", "int", "bool", "str", "joint" (one value per joint, or one for all)
_ROBOT = {"payload": "float", "mass": "joint", "viscous": "joint", "coulomb": "joint",
          "motor_inertia": "joint", "ratio": "joint"}
_TRAJ = {"q0": "joint", "qf": "joint", "T": "float", "profile": "str", "samples": "int", "tau_max": "joint"}
_JOB_PARAMETERS: dict[str, dict[str, str]] = {
    "inverse_dynamics_along": _TRAJ,
    "min_time_scaling": _TRAJ,
    "optimal_motion": {"q0": "joint", "qf": "joint", "objective": "str", "T": "float", "tau_max": "joint",
                       "qd_max": "joint", "grid": "int", "refine": "bool", "substeps": "int",
                       "smoothing": "float", "tol": "float", "max_iter": "int"},
    "simulate": {"q0": "joint", "qd0": "joint", "t_final": "float", "dt": "float", "method": "str",
                 "controller": "str", "qf": "joint", "kp": "joint", "kd": "joint", "torque": "joint"},
    "bounds": {"n_samples": "int", "seed": "int", "refine": "int"},
}
_REQUIRED = {"inverse_dynamics_along": ("qf", "T"), "min_time_scaling": ("qf", "T"),
             "optimal_motion": ("qf",), "simulate": ("t_final",), "bounds": ()}
_CONTROLLERS = ("none", "pd", "pd_gravity")

_JOURNAL_SUFFIX = ".partial.jsonl"


def sweep_parameters(job: str) -> dict[str, str]:
    """The parameters a job takes (robot parameters included), with their kinds: ``"float"``,
    ``"int"``, ``"bool"``, ``"str"`` or ``"joint"`` (one value per joint or link)."""
    if job not in _JOB_PARAMETERS:
        raise ArgumentError(f"sweep: unknown job {short_repr(job)}; expected one of {', '.join(JOBS)}")
    return {**_ROBOT, **_JOB_PARAMETERS[job]}


# ----------------------------------------------------------------------------------------- job
@dataclasses.dataclass(frozen=True, eq=False, init=False)
class SweepJob:
    """One use to run at every point of a sweep: its name, the model, the fixed parameters.

    Parameters
    ----------
    kind : {"inverse_dynamics_along", "min_time_scaling", "optimal_motion", "simulate", "bounds"}
    model : Robot or another robodyn model
        Robot parameters (payload, masses, friction, motors) need a :class:`robodyn.Robot`.
    backend : {"auto", "compiled", "casadi"}, optional
        Backend of the kernels built on the workers (default: that of ``rd.dynamics``).
        ``"casadi"`` avoids one C compilation per distinct robot, worth it when every point
        has other robot parameters and each job is short.
    **parameters
        Fixed parameters (see the module docstring); the grid may not repeat one.

    Raises
    ------
    ArgumentError
        Unknown job or parameter, a value that is not of its kind, a model that does not pickle.
    ShapeError
        A per-joint vector with the wrong number of entries.
    """

    kind: str
    model: Any
    backend: str | None
    parameters: dict[str, Any]

    def __init__(self, kind: str, model: Any, *, backend: str | None = None, **parameters: Any) -> None:
        allowed = sweep_parameters(kind)
        from robodyn.model.robot import Robot

        if not isinstance(model, Robot):
            raise ArgumentError(f"SweepJob: model must be a robodyn.Robot (rd.load(...), rd.models.planar_2r()), "
                                f"got {type(model).__name__}; sweeps of other models are not supported yet")
        if backend is not None and backend not in ("auto", "compiled", "casadi"):
            raise ArgumentError(f"SweepJob: backend must be 'auto', 'compiled' or 'casadi', got {short_repr(backend)}")
        try:
            pickle.dumps(model)
        except Exception as exc:  # noqa: BLE001 - any pickling failure means: cannot travel
            raise ArgumentError(f"SweepJob: the model {type(model).__name__} cannot travel to workers "
                                f"(pickle failed: {exc})") from None
        object.__setattr__(self, "kind", kind)
        object.__setattr__(self, "model", model)
        object.__setattr__(self, "backend", backend)
        flat = _normalize(parameters, allowed, _n(model), "job")
        object.__setattr__(self, "parameters", flat)

    def fingerprint(self) -> str:
        """A hash of the job (kind, model, backend, fixed parameters): rows of a table belong to
        one job."""
        text = json.dumps([self.kind, self.model.fingerprint(), self.backend, _canonical(self.parameters)])
        return hashlib.sha256(text.encode()).hexdigest()[:16]

    def __repr__(self) -> str:
        name = getattr(self.model, "name", type(self.model).__name__)
        return f"SweepJob({self.kind!r}, {name!r}, {self.parameters})"


def _n(model: Any) -> int:
    """Entries of a per-joint vector."""
    return int(model.n)


def _coerce(value: Any, kind: str, where: str) -> Any:
    """One scalar value of a parameter in its kind (refused when it is not)."""
    if kind == "str":
        if not isinstance(value, str):
            raise ArgumentError(f"{where}: expected a string, got {short_repr(value)}")
        return value
    if kind == "bool":
        if not isinstance(value, (bool, np.bool_)):
            raise ArgumentError(f"{where}: expected true or false, got {short_repr(value)}")
        return bool(value)
    if isinstance(value, (bool, np.bool_, str, bytes)) or value is None:
        raise ArgumentError(f"{where}: expected a number, got {short_repr(value)}")
    if kind == "int":
        if isinstance(value, (int, np.integer)) or (isinstance(value, (float, np.floating)) and float(value).is_integer()):
            return int(value)
        raise ArgumentError(f"{where}: expected an integer, got {short_repr(value)}")
    try:
        x = float(value)
    except (TypeError, ValueError):
        raise ArgumentError(f"{where}: expected a number, got {short_repr(value)}") from None
    if math.isnan(x):
        raise ArgumentError(f"{where}: expected a number, got NaN")
    return x


def _normalize(point: Mapping[str, Any], allowed: Mapping[str, str], n: int | None, where: str) -> dict[str, Any]:
    """A point as flat scalars: vectors expanded into ``name.i`` (1-based), ``name.i`` checked."""
    if not isinstance(point, Mapping):
        raise ArgumentError(f"sweep: {where} must be a mapping of parameter names to values, got {short_repr(point)}")
    out: dict[str, Any] = {}
    for key, value in point.items():
        if not isinstance(key, str):
            raise ArgumentError(f"sweep: {where}: parameter names are strings, got {short_repr(key)}")
        base, dot, index = key.partition(".")
        kind = allowed.get(base)
        if kind is None:
            raise ArgumentError(f"sweep: {where}: unknown parameter {key!r}; this job takes {', '.join(sorted(allowed))}")
        if dot:
            if kind != "joint":
                raise ArgumentError(f"sweep: {where}: {base!r} is one value, it has no component {key!r}")
            if not index.isdigit() or int(index) < 1 or (n is not None and int(index) > n):
                top = "" if n is None else f" 1 … {n}"
                raise ArgumentError(f"sweep: {where}: {key!r}: the joint index must be an integer{top} (1-based)")
            key = f"{base}.{int(index)}"
            out[key] = _coerce(value, "float", f"sweep: {where}: {key}")
        elif kind == "joint" and isinstance(value, (list, tuple, np.ndarray)):
            values = np.asarray(value, dtype=object).ravel() if not isinstance(value, np.ndarray) else value.ravel()
            if np.ndim(value) != 1 or (n is not None and len(values) != n):
                want = f"({n},)" if n is not None else "one value per joint"
                raise ShapeError(f"sweep: {where}: {key!r} must have shape {want}, got {np.shape(value)}")
            for i, v in enumerate(values, 1):
                out[f"{key}.{i}"] = _coerce(v, "float", f"sweep: {where}: {key}.{i}")
        else:
            out[key] = _coerce(value, "float" if kind == "joint" else kind, f"sweep: {where}: {key}")
    return out


def _canonical(point: Mapping[str, Any]) -> list:
    return sorted([k, repr(v) if isinstance(v, float) else v] for k, v in point.items())


def _point_id(point: Mapping[str, Any]) -> str:
    return hashlib.sha256(json.dumps(_canonical(point)).encode()).hexdigest()[:16]


# ---------------------------------------------------------------------------------------- grid
def _points(grid: Any) -> list[dict[str, Any]]:
    """The grid as a list of points: a mapping is the Cartesian product of its value lists (the
    last name varies fastest), a sequence of mappings lists the points, a DataFrame its rows."""
    if hasattr(grid, "to_dict") and hasattr(grid, "columns"):  # a pandas DataFrame
        return [dict(r) for r in grid.to_dict(orient="records")]
    if isinstance(grid, Mapping):
        names = list(grid)
        axes = []
        for name in names:
            values = grid[name]
            if isinstance(values, (str, bytes)) or not isinstance(values, (Sequence, np.ndarray)):
                raise ArgumentError(f"sweep: grid: {name!r} must list its values, got {short_repr(values)}")
            if len(values) == 0:
                raise ArgumentError(f"sweep: grid: {name!r} lists no values")
            axes.append(list(values))
        return [dict(zip(names, combo)) for combo in itertools.product(*axes)]
    if isinstance(grid, Sequence) and not isinstance(grid, (str, bytes)):
        return [p if isinstance(p, Mapping) else _bad_point(i, p) for i, p in enumerate(grid)]
    raise ArgumentError(f"sweep: grid must be a mapping of names to value lists, a list of points or a "
                        f"DataFrame, got {type(grid).__name__}")


def _bad_point(i: int, p: Any) -> dict:
    raise ArgumentError(f"sweep: grid point {i} must be a mapping of parameter names to values, got {short_repr(p)}")


def _prepare(job: SweepJob, grid: Any) -> list[tuple[int, str, dict[str, Any]]]:
    """``(index, point_id, flat parameters)`` of every point, checked."""
    allowed = sweep_parameters(job.kind)
    n = _n(job.model)
    out, seen = [], {}
    for i, raw in enumerate(_points(grid)):
        flat = _normalize(raw, allowed, n, f"grid point {i}")
        both = sorted(set(flat) & set(job.parameters))
        if both:
            raise ArgumentError(f"sweep: grid point {i}: {', '.join(both)} also fixed in the job; give it in one place")
        names = {k.partition(".")[0] for k in (*flat, *job.parameters)}
        missing = [r for r in _REQUIRED[job.kind] if r not in names]
        if missing:
            raise ArgumentError(f"sweep: grid point {i}: job {job.kind!r} needs {', '.join(missing)} "
                                "(in the job or the grid)")
        pid = _point_id(flat)
        if pid in seen:
            raise ArgumentError(f"sweep: grid point {i} repeats point {seen[pid]}: {flat}")
        seen[pid] = i
        out.append((i, pid, flat))
    if not out:
        raise ArgumentError("sweep: the grid has no points")
    return out


# ------------------------------------------------------------------------------- on the worker
_DYNAMICS: "OrderedDict[tuple, Any]" = OrderedDict()
_DYNAMICS_KEPT = 32  #: robots whose kernels a worker keeps in memory


def _dynamics(model: Any, backend: str | None) -> Any:
    """The kernels of ``model``, once per worker and robot fingerprint (compiled or loaded from
    the worker's kernel cache by ``rd.dynamics``)."""
    from robodyn.kernels.dynamics import dynamics

    key = (model.fingerprint(), backend)
    dyn = _DYNAMICS.get(key)
    if dyn is None:
        dyn = dynamics(model, backend=backend, threads=1)
        _DYNAMICS[key] = dyn
        while len(_DYNAMICS) > _DYNAMICS_KEPT:
            _DYNAMICS.popitem(last=False)
    else:
        _DYNAMICS.move_to_end(key)
    return dyn


def _vec(p: Mapping[str, Any], name: str, default: Any, n: int) -> np.ndarray | None:
    """The per-joint vector ``(n,)`` of ``name``: the one-for-all value ``name`` or else the
    default (None: absent), then the components ``name.i`` over it."""
    parts = {int(k.partition(".")[2]): v for k, v in p.items() if "." in k and k.partition(".")[0] == name}
    if name in p:
        v = np.full(n, float(p[name]))
    elif default is not None:
        v = np.array(np.broadcast_to(np.asarray(default, float), (n,)), dtype=float)
    elif parts:
        missing = [i for i in range(1, n + 1) if i not in parts]
        if missing:
            raise ArgumentError(f"{name}: {', '.join(f'{name}.{i}' for i in missing)} missing (give {name} for "
                                "every joint, or every component)")
        v = np.zeros(n)
    else:
        return None
    for i, x in parts.items():
        v[i - 1] = x
    return v


def _robot_for(model: Any, p: Mapping[str, Any]) -> Any:
    """The variant of the job's robot at a point (robot parameters applied)."""
    names = {k.partition(".")[0] for k in p}
    if not names & set(_ROBOT):
        return model
    robot = model
    n = robot.n
    if names & {"mass"}:
        masses = _vec(p, "mass", [b.mass for b in robot.bodies], n)
        bodies = []
        for j, (b, m) in enumerate(zip(robot.bodies, masses)):
            if m == b.mass:
                bodies.append(b)
                continue
            if b.mass == 0.0:
                raise ArgumentError(f"mass.{j + 1}: link {j + 1} ({robot.link_names[j]!r}) is massless; its "
                                    "inertia cannot be scaled to a mass")
            bodies.append(dataclasses.replace(b, mass=float(m), inertia=np.asarray(b.inertia) * (float(m) / b.mass)))
        robot = robot.replace(bodies=tuple(bodies))
    if names & {"viscous", "coulomb"}:
        fr = robot.friction
        if fr is not None and fr.model != "static":
            raise ArgumentError(f"viscous/coulomb: robot {robot.name!r} has {fr.model} friction; a sweep varies "
                                "static friction only")
        if fr is None:
            robot = robot.with_friction(viscous=_vec(p, "viscous", 0.0, n), coulomb=_vec(p, "coulomb", 0.0, n))
        else:
            changes: dict[str, Any] = {}
            if "viscous" in names:
                changes["viscous"] = _vec(p, "viscous", fr.viscous, n)
            if "coulomb" in names:
                c = _vec(p, "coulomb", fr.coulomb[:, 0] if np.array_equal(fr.coulomb[:, 0], fr.coulomb[:, 1])
                         else None, n)
                if c is None:
                    raise ArgumentError(f"coulomb: robot {robot.name!r} has asymmetric Coulomb levels; give "
                                        "coulomb for every joint")
                changes["coulomb"] = np.stack([c, c], axis=1)
            robot = robot.replace(friction=dataclasses.replace(fr, **changes))
    if names & {"motor_inertia", "ratio"}:
        mo = robot.motors
        inertia = _vec(p, "motor_inertia", None if mo is None else mo.inertia, n)
        ratio = _vec(p, "ratio", None if mo is None else mo.ratio, n)
        if mo is None:
            if inertia is None or ratio is None:
                raise ArgumentError(f"motor_inertia/ratio: robot {robot.name!r} has no motors; give both "
                                    "motor_inertia and ratio")
            robot = robot.with_motors(inertia, ratio)
        else:
            changes = {"inertia": inertia, "ratio": ratio}
            if "ratio" in names and not np.array_equal(ratio, mo.ratio):
                # B_m = Γᵀ diag(I_m) Γ: the ratios act through Γ, which is diag(n_r) when uncoupled
                if not np.array_equal(mo.coupling, np.diag(mo.ratio)):
                    raise ArgumentError(f"ratio: robot {robot.name!r} has a coupled transmission Γ, which the "
                                        "reduction ratios do not determine; vary motor_inertia, or build the "
                                        "robots with with_motors(..., coupling=Γ) yourself")
                changes["coupling"] = np.diag(ratio)
            robot = robot.replace(motors=dataclasses.replace(mo, **changes))
    if "payload" in names and p["payload"] != 0.0:
        robot = robot.with_payload(p["payload"])
    return robot


def _peaks(tau: np.ndarray) -> dict[str, float]:
    return {f"peak_tau.{i + 1}": float(x) for i, x in enumerate(np.abs(tau).max(axis=0))}


def _trajectory_job(dyn: Any, p: Mapping[str, Any], kind: str, n: int) -> dict[str, Any]:
    from robodyn.uses import trajectories
    from robodyn.uses.along import inverse_dynamics_along
    from robodyn.uses.scaling import min_time_scaling

    qf = _vec(p, "qf", None, n)
    q0 = _vec(p, "q0", 0.0, n)
    profile = p.get("profile", "cubic")
    if profile not in ("cubic", "quintic"):
        raise ArgumentError(f"profile must be 'cubic' or 'quintic', got {profile!r}")
    build = trajectories.cubic if profile == "cubic" else trajectories.quintic
    traj = build(q0, qf, p["T"], samples=p.get("samples", 201))
    prof = inverse_dynamics_along(dyn, traj, tau_max=_vec(p, "tau_max", None, n))
    out: dict[str, Any] = {**_peaks(prof.tau), "within_limits": bool(prof.within_limits())}
    if kind == "min_time_scaling":
        s = min_time_scaling(dyn, prof)
        out.update(k_min=float(s.k), T_min=float(s.duration), feasible=bool(s.feasible),
                   binding_joint=None if s.joint is None else prof.joint_names[s.joint], reason=s.reason)
    return out


def _optimal_job(dyn: Any, p: Mapping[str, Any], n: int) -> dict[str, Any]:
    from robodyn.uses.optimal import optimal_motion

    qf = _vec(p, "qf", None, n)
    options = {k: p[k] for k in ("objective", "T", "grid", "refine", "substeps", "smoothing", "tol", "max_iter") if k in p}
    om = optimal_motion(dyn, _vec(p, "q0", 0.0, n), qf, tau_max=_vec(p, "tau_max", None, n),
                        qd_max=_vec(p, "qd_max", None, n), **options)
    return {"T_opt": float(om.T), "energy": float(om.energy), "status": om.status, "iterations": int(om.iterations),
            "open_loop_error": float(om.open_loop_error), **_peaks(om.tau)}


def _simulate_job(dyn: Any, p: Mapping[str, Any], n: int) -> dict[str, Any]:
    from robodyn.uses import controllers
    from robodyn.uses.simulate import simulate

    size = n
    q0 = _vec(p, "q0", 0.0, n)
    qd0 = _vec(p, "qd0", np.zeros(size), size)
    law = p.get("controller", "none")
    if law not in _CONTROLLERS:
        raise ArgumentError(f"controller must be one of {', '.join(map(repr, _CONTROLLERS))}, got {law!r}")
    qf = _vec(p, "qf", None, size)
    kp, kd, torque = _vec(p, "kp", None, size), _vec(p, "kd", None, size), _vec(p, "torque", None, size)
    ctrl = None
    if law == "none":
        extra = [k for k, v in (("qf", qf), ("kp", kp), ("kd", kd)) if v is not None]
        if extra:
            raise ArgumentError(f"simulate: {', '.join(extra)} need a controller ('pd' or 'pd_gravity')")
    else:
        if torque is not None:
            raise ArgumentError("simulate: torque is the input of controller 'none', not with a controller")
        missing = [k for k, v in (("qf", qf), ("kp", kp), ("kd", kd)) if v is None]
        if missing:
            raise ArgumentError(f"simulate: controller {law!r} needs {', '.join(missing)}")
        cls = controllers.PD if law == "pd" else controllers.PDGravity
        ctrl = cls(kp, kd, q_ref=qf)
    res = simulate(dyn, q0, qd0, p["t_final"], torque=torque, controller=ctrl, dt=p.get("dt", 1e-3),
                   method=p.get("method", "rk4"), progress=False, threads=1)
    out: dict[str, Any] = {f"q_final.{i + 1}": float(x) for i, x in enumerate(res.q[-1])}
    out.update({f"qd_final.{i + 1}": float(x) for i, x in enumerate(res.qd[-1])})
    out.update(_peaks(res.tau))
    E = res.energy
    out["energy_change"] = float(E[-1] - E[0])
    out["max_error"] = float(np.abs(res.q[-1] - qf).max()) if qf is not None else math.nan
    return out


def _bounds_job(dyn: Any, model: Any, p: Mapping[str, Any]) -> dict[str, Any]:
    from robodyn.analysis.bounds import bounds

    b = bounds(model, dynamics=dyn, n_samples=p.get("n_samples", 2000), seed=p.get("seed", 0),
               refine=p.get("refine", 4))
    return {k: float(v) for k, v in b.as_dict().items()}


def run_point(job: SweepJob, point: Mapping[str, Any]) -> dict[str, Any]:
    """The figures of one point (raises what the use raises)."""
    p = {**job.parameters, **point}
    model = _robot_for(job.model, p)
    dyn = _dynamics(model, job.backend)
    n = _n(model)
    if job.kind in ("inverse_dynamics_along", "min_time_scaling"):
        return _trajectory_job(dyn, p, job.kind, n)
    if job.kind == "optimal_motion":
        return _optimal_job(dyn, p, n)
    if job.kind == "simulate":
        return _simulate_job(dyn, p, n)
    return _bounds_job(dyn, model, p)


def run_chunk(job: SweepJob, chunk: Sequence[tuple[int, str, dict[str, Any]]]) -> list[dict[str, Any]]:
    """The rows of some points (a Dask task): figures, or the error as text; never raises for a
    point."""
    import warnings

    rows = []
    job_id = job.fingerprint()
    for index, pid, point in chunk:
        t0 = time.perf_counter()
        row: dict[str, Any] = {"point": index, **point}
        try:
            with warnings.catch_warnings():
                warnings.simplefilter("ignore")  # one warning per point would flood the workers' logs
                row.update(run_point(job, point))
            row["error"] = None
        except Exception as exc:  # noqa: BLE001 - a failed point is a row, never the end of the sweep
            if from_interrupt(exc):  # Ctrl-C inside a C extension (CasADi: SystemError): no error row
                raise KeyboardInterrupt from exc
            row["error"] = f"{type(exc).__name__}: {' '.join(str(exc).split())}"
        row["wall_time"] = time.perf_counter() - t0
        row["point_id"] = pid
        row["job_id"] = job_id
        rows.append(row)
    return rows


# ------------------------------------------------------------------------------------- the table
_FIGURES: dict[str, list[tuple[str, str]]] = {
    "inverse_dynamics_along": [("peak_tau", "joint"), ("within_limits", "bool")],
    "min_time_scaling": [("peak_tau", "joint"), ("within_limits", "bool"), ("k_min", "float"), ("T_min", "float"),
                         ("feasible", "bool"), ("binding_joint", "str"), ("reason", "str")],
    "optimal_motion": [("T_opt", "float"), ("energy", "float"), ("status", "str"), ("iterations", "int"),
                       ("open_loop_error", "float"), ("peak_tau", "joint")],
    "simulate": [("q_final", "joint"), ("qd_final", "joint"), ("peak_tau", "joint"), ("energy_change", "float"),
                 ("max_error", "float")],
    "bounds": [(f"k{i}", "float") for i in range(8)],
}


def _columns(job: SweepJob, rows: list[dict[str, Any]], params: list[str]) -> list[tuple[str, str]]:
    """``(column, kind)`` in table order: point, parameters, figures, error, wall time, keys."""
    allowed = sweep_parameters(job.kind)
    cols = [("point", "int")] + [(k, "float" if allowed[k.partition(".")[0]] == "joint" else allowed[k]) for k in params]
    keys = set().union(*rows) if rows else set()
    for name, kind in _FIGURES[job.kind]:
        if kind == "joint":
            comps = sorted((k for k in keys if k.partition(".")[0] == name and "." in k),
                           key=lambda k: int(k.partition(".")[2]))
            if not comps:
                comps = [f"{name}.{i + 1}" for i in range(_n(job.model))]
            cols += [(c, "float") for c in comps]
        else:
            cols.append((name, kind))
    return cols + [("error", "str"), ("wall_time", "float"), ("point_id", "str"), ("job_id", "str")]


def _frame(job: SweepJob, rows: list[dict[str, Any]], params: list[str]) -> Any:
    import pandas as pd

    rows = sorted(rows, key=lambda r: int(r["point"]))
    data = {}
    for name, kind in _columns(job, rows, params):
        values = [r.get(name) for r in rows]
        values = [None if (v is None or (isinstance(v, float) and math.isnan(v) and kind != "float")) else v
                  for v in values]
        if kind == "float":
            data[name] = pd.array([math.nan if v is None else float(v) for v in values], dtype="float64")
        elif kind == "int":
            data[name] = pd.array([None if v is None else int(v) for v in values], dtype="Int64")
        elif kind == "bool":
            data[name] = pd.array([None if v is None else bool(v) for v in values], dtype="boolean")
        else:
            data[name] = pd.array([None if v is None else str(v) for v in values], dtype=object)
    return pd.DataFrame(data)


def _plain(value: Any) -> Any:
    if isinstance(value, (np.floating, float)):
        return float(value)
    if isinstance(value, (np.integer,)):
        return int(value)
    if isinstance(value, np.bool_):
        return bool(value)
    return value


class _Store:
    """The output file and its journal: what is done, what streams in, the final table."""

    def __init__(self, out: Any, job_id: str) -> None:
        self.path = Path(out)
        suffix = self.path.suffix.lower()
        if suffix not in (".parquet", ".csv"):
            raise ArgumentError(f"sweep: out must end in .parquet or .csv, got {str(out)!r}")
        self.format = suffix[1:]
        try:
            self.path.parent.mkdir(parents=True, exist_ok=True)
        except OSError as exc:
            raise ArgumentError(f"sweep: cannot create the folder of {str(out)!r}: {exc.strerror or exc}") from None
        self.journal = self.path.with_name(self.path.name + _JOURNAL_SUFFIX)
        self.job_id = job_id
        self.rows: list[dict[str, Any]] = []
        if self.path.exists():
            self.rows += self._read_table()
        if self.journal.exists():
            self.rows += self._read_journal()
        other = sorted({str(r.get("job_id")) for r in self.rows} - {job_id})
        if other:
            raise ArgumentError(f"sweep: {str(self.path)!r} holds results of another job (job_id {other[0]}, this "
                                f"job is {job_id}); give another output file or remove it")
        try:  # before any point runs: a journal that cannot be written is an error now, not after work
            self._file: Any = open(self.journal, "a", encoding="utf-8")
        except OSError as exc:
            raise ArgumentError(f"sweep: cannot write the journal {str(self.journal)!r} of {str(out)!r}: "
                                f"{exc.strerror or exc}") from None

    def _read_table(self) -> list[dict[str, Any]]:
        import pandas as pd

        try:
            if self.format == "parquet":
                df = pd.read_parquet(self.path)
            else:
                df = pd.read_csv(self.path, dtype={"point_id": str, "job_id": str, "error": str, "status": str,
                                                   "reason": str, "binding_joint": str})
        except Exception as exc:  # noqa: BLE001 - any unreadable file: say which
            raise ArgumentError(f"sweep: cannot resume from {str(self.path)!r}: {exc}") from None
        if "point_id" not in df.columns or "job_id" not in df.columns:
            raise ArgumentError(f"sweep: {str(self.path)!r} is not a table of rd.sweep (no point_id/job_id); "
                                "give another output file")
        rows = []
        for r in df.to_dict(orient="records"):
            rows.append({k: (None if v is pd.NA or (isinstance(v, float) and math.isnan(v) and k in
                                                    ("error", "status", "reason", "binding_joint")) else _plain(v))
                         for k, v in r.items()})
        return rows

    def _read_journal(self) -> list[dict[str, Any]]:
        rows = []
        try:
            with open(self.journal, encoding="utf-8") as f:
                for line in f:
                    try:
                        rows.append(json.loads(line))
                    except json.JSONDecodeError:  # a line cut short by a crash: that point runs again
                        break
        except (OSError, UnicodeDecodeError) as exc:
            raise ArgumentError(f"sweep: cannot resume from the journal {str(self.journal)!r} of "
                                f"{str(self.path)!r}: {getattr(exc, 'strerror', None) or exc}") from None
        return rows

    def done(self) -> set[str]:
        return {str(r["point_id"]) for r in self.rows}

    def add(self, rows: list[dict[str, Any]]) -> None:
        if self._file is None:
            self._file = open(self.journal, "a", encoding="utf-8")
        for r in rows:
            self._file.write(json.dumps({k: _plain(v) for k, v in r.items()}) + "\n")
        self._file.flush()
        os.fsync(self._file.fileno())
        self.rows += rows

    def close(self) -> None:
        if self._file is not None:
            self._file.close()
            self._file = None
            with contextlib.suppress(OSError):  # opened early, nothing written: leave no file behind
                if self.journal.stat().st_size == 0:
                    self.journal.unlink()

    def finish(self, table: Any) -> None:
        self.close()
        tmp = self.path.with_name(self.path.name + ".tmp")
        if self.format == "parquet":
            table.to_parquet(tmp, index=False)
        else:
            table.to_csv(tmp, index=False)
        os.replace(tmp, self.path)
        if self.journal.exists():
            self.journal.unlink()


# --------------------------------------------------------------------------------------- sweep
def sweep(
    job: SweepJob, grid: Any, *, client: Any = None, chunk: int | None = None, out: Any = None,
    workers: int | None = None, progress: bool | None = None,
) -> Any:
    """Run ``job`` at every point of ``grid``; one row per point (see the module docstring).

    Parameters
    ----------
    job : SweepJob
        The use, the model, the fixed parameters.
    grid : mapping, sequence of mappings or pandas.DataFrame
        A mapping ``{name: [values]}`` is the Cartesian product (the last name varies fastest);
        a list of ``{name: value}`` or a DataFrame lists the points. Names as in the module
        docstring (``payload``, ``mass.2``, ``q0``, ``T``, ``tau_max`` ...).
    client : None, "serial", str or distributed.Client, optional
        ``None``: a local cluster of worker processes (started and closed here); ``"serial"``:
        this process; ``"tcp://HOST:PORT"``: a Dask scheduler (connected and closed here); a
        ``distributed.Client``: used as it is (left open).
    chunk : int, optional
        Points per Dask task (≥ 1). Default: about 16 tasks per worker, at most 100 points.
    out : str or path, optional
        ``.parquet`` or ``.csv``: the table is written there; finished rows are journaled as
        they come, and a second run with the same ``out`` skips the points already done.
    workers : int, optional
        Worker processes of the local cluster (default: one per core); only with ``client=None``.
    progress : bool, optional
        A progress bar on stderr (tqdm): ``None`` (default) when stderr is a terminal.

    Returns
    -------
    pandas.DataFrame
        One row per grid point in grid order (the rows of ``out`` from earlier runs included):
        ``point``, the parameters, the job's figures, ``error``, ``wall_time``, ``point_id``,
        ``job_id``.

    Raises
    ------
    ArgumentError
        A malformed job, grid or option, or an ``out`` file of another job.
    ShapeError
        A per-joint vector with the wrong number of entries.

    Examples
    --------
    >>> import robodyn as rd
    >>> job = rd.SweepJob("min_time_scaling", rd.models.planar_2r(), qf=[1.0, 0.5], T=0.5, tau_max=[60.0, 30.0],
    ...                   backend="casadi")
    >>> table = rd.sweep(job, {"payload": [0.0, 1.0]}, client="serial")
    >>> table[["payload", "feasible"]].values.tolist()
    [[0.0, True], [1.0, True]]
    >>> bool(table.k_min[1] > table.k_min[0])
    True
    """
    if not isinstance(job, SweepJob):
        raise ArgumentError(f"sweep: job must be a rd.SweepJob, got {type(job).__name__}")
    if chunk is not None and (isinstance(chunk, bool) or not isinstance(chunk, (int, np.integer)) or chunk < 1):
        raise ArgumentError(f"sweep: chunk must be an integer >= 1, got {short_repr(chunk)}")
    if workers is not None:
        if client is not None:
            raise ArgumentError("sweep: workers sets the size of the local cluster; not with client=")
        if isinstance(workers, bool) or not isinstance(workers, (int, np.integer)) or workers < 1:
            raise ArgumentError(f"sweep: workers must be an integer >= 1, got {short_repr(workers)}")
    if client is not None and not isinstance(client, str) and not hasattr(client, "submit"):
        raise ArgumentError(f"sweep: client must be None, 'serial', a scheduler address or a distributed.Client, "
                            f"got {type(client).__name__}")
    points = _prepare(job, grid)
    params: list[str] = list(dict.fromkeys(k for _, _, p in points for k in p))
    job_id = job.fingerprint()
    store = _Store(out, job_id) if out is not None else None
    done = store.done() if store is not None else set()
    todo = [pt for pt in points if pt[1] not in done]
    wanted = {pid for _, pid, _ in points}
    rows: list[dict[str, Any]] = [] if store is None else [r for r in store.rows if r["point_id"] in wanted]
    # the index of a point is its place in this grid (the grid may have grown since)
    index = {pid: i for i, pid, _ in points}
    for r in rows:
        r["point"] = index[r["point_id"]]
    if len(todo) < len(points):
        log.info("sweep: %d of %d points done already (%s), %d to run", len(points) - len(todo), len(points),
                 out, len(todo))
    new: list[dict[str, Any]] = []

    def collect(batch: list[dict[str, Any]]) -> None:
        if store is not None:
            store.add(batch)
        new.extend(batch)

    try:
        if todo:
            _run(job, todo, client=client, chunk=chunk, workers=workers, progress=progress, collect=collect)
    finally:
        if store is not None:
            store.close()
    table = _frame(job, rows + new, params)
    if store is not None:
        store.finish(table)
    return table


def _chunks(todo: list, size: int) -> list[list]:
    return [todo[i:i + size] for i in range(0, len(todo), size)]


def _bar(show: bool | None, total: int) -> Any:
    from tqdm.auto import tqdm

    if show is None:
        show = sys.stderr.isatty()
    return tqdm(total=total, desc="sweep", unit="point", disable=not show, file=sys.stderr)


def _run(job: SweepJob, todo: list, *, client: Any, chunk: int | None, workers: int | None, progress: bool | None,
         collect: Callable[[list[dict[str, Any]]], None]) -> None:
    if isinstance(client, str) and client == "serial":
        with _bar(progress, len(todo)) as bar:
            for part in _chunks(todo, chunk or 1):
                batch = run_chunk(job, part)
                collect(batch)
                bar.update(len(batch))
        return
    try:
        import distributed
    except ImportError:  # pragma: no cover - the extra is missing
        raise ArgumentError("sweep: Dask is not installed; pip install 'robodyn[sweep]' (or client='serial')") from None
    own_cluster = own_client = None
    try:
        if client is None:
            own_cluster = distributed.LocalCluster(n_workers=workers or os.cpu_count() or 1, threads_per_worker=1,
                                                   processes=True, dashboard_address=":0",
                                                   silence_logs=logging.ERROR)
            client = own_client = distributed.Client(own_cluster)
        elif isinstance(client, str):
            try:
                client = own_client = distributed.Client(client, timeout="10s")
            except OSError as exc:
                raise ArgumentError(f"sweep: cannot reach the Dask scheduler at {client!r}: {exc}") from None
        _run_dask(client, job, todo, chunk=chunk, progress=progress, collect=collect)
    finally:
        if own_client is not None:
            own_client.close()
        if own_cluster is not None:
            own_cluster.close()


def _run_dask(client: Any, job: SweepJob, todo: list, *, chunk: int | None, progress: bool | None,
              collect: Callable[[list[dict[str, Any]]], None]) -> None:
    from distributed import as_completed

    n_workers = max(1, len(client.scheduler_info().get("workers", {})))
    size = chunk or max(1, min(100, math.ceil(len(todo) / (16 * n_workers))))
    parts = _chunks(todo, size)
    log.info("sweep: %d points in %d tasks of up to %d on %d workers", len(todo), len(parts), size, n_workers)
    futures = [client.submit(run_chunk, job, part, pure=False, retries=2) for part in parts]
    with _bar(progress, len(todo)) as bar:
        try:
            for future in as_completed(futures):
                batch = future.result()
                collect(batch)
                bar.update(len(batch))
                future.release()
        except BaseException:
            client.cancel(futures)
            raise


# ---------------------------------------------------------------------------------------- specs
@dataclasses.dataclass(frozen=True)
class SweepSpec:
    """A sweep read from YAML by :func:`load_sweep_spec`: the job, the grid and the options."""

    job: SweepJob
    grid: Any
    chunk: int | None = None
    out: str | None = None
    scheduler: str | None = None


_SPEC_KEYS = ("robot", "job", "parameters", "grid", "points", "backend", "chunk", "out", "scheduler")


def load_sweep_spec(path: Any) -> SweepSpec:
    """Read a sweep spec (YAML; see docs/sweep.md).

    ``robot`` (a built-in name or a YAML/URDF path, relative to the spec's folder, or a mapping
    ``{source: ..., options: {...}}`` for ``rd.load``), ``job`` (a job name), ``parameters``
    (fixed), ``grid`` (a mapping: the Cartesian product; a value ``{start, stop, num}`` is
    ``numpy.linspace``) or ``points`` (a list of points), and optionally ``backend``, ``chunk``,
    ``out`` (relative to the spec's folder) and ``scheduler``.

    Raises
    ------
    ArgumentError
        Malformed spec (it names the key).
    """
    import yaml

    from robodyn.models._load import load

    from robodyn.description.load import read_file
    from robodyn.errors import DescriptionError

    path = Path(path)
    try:  # a regular file of bounded size, never a device or FIFO read without end
        raw = read_file(path, "sweep spec (YAML)")
    except DescriptionError as exc:
        raise ArgumentError(f"sweep spec {str(path)!r}: cannot read it: {exc}") from None
    try:
        text = raw.decode("utf-8")
    except UnicodeDecodeError as exc:
        raise ArgumentError(f"sweep spec {str(path)!r}: not a UTF-8 text file (byte {exc.start})") from None
    try:
        spec = yaml.safe_load(text)
    except yaml.YAMLError as exc:
        raise ArgumentError(f"sweep spec {str(path)!r}: malformed YAML: {' '.join(str(exc).split())}") from None
    where = f"sweep spec {str(path)!r}"
    if not isinstance(spec, dict):
        raise ArgumentError(f"{where}: expected a mapping with robot, job and grid")
    unknown = sorted(set(spec) - set(_SPEC_KEYS))
    if unknown:
        raise ArgumentError(f"{where}: unknown key {unknown[0]!r}; expected {', '.join(_SPEC_KEYS)}")
    for key in ("robot", "job"):
        if key not in spec:
            raise ArgumentError(f"{where}: missing {key!r}")
    if ("grid" in spec) == ("points" in spec):
        raise ArgumentError(f"{where}: give either 'grid' (every combination) or 'points' (a list)")
    robot = spec["robot"]
    options: dict[str, Any] = {}
    if isinstance(robot, dict):
        if set(robot) - {"source", "options"} or "source" not in robot:
            raise ArgumentError(f"{where}: robot: expected a name or path, or {{source: ..., options: {{...}}}}")
        options = robot.get("options") or {}
        robot = robot["source"]
    if not isinstance(robot, str):
        raise ArgumentError(f"{where}: robot: expected a name or path, got {short_repr(robot)}")
    if robot.lower().endswith((".yaml", ".yml", ".urdf")) and not os.path.isabs(robot):
        robot = str(path.parent / robot)
    model = load(robot, **options)
    parameters = spec.get("parameters") or {}
    if not isinstance(parameters, dict):
        raise ArgumentError(f"{where}: parameters: expected a mapping of names to values")
    job = SweepJob(spec["job"], model, backend=spec.get("backend"), **parameters)
    if "grid" in spec:
        grid = spec["grid"]
        if not isinstance(grid, dict):
            raise ArgumentError(f"{where}: grid: expected a mapping of names to value lists")
        grid = {k: _spaced(v, f"{where}: grid: {k}") for k, v in grid.items()}
    else:
        grid = spec["points"]
        if not isinstance(grid, list):
            raise ArgumentError(f"{where}: points: expected a list of mappings")
    out = spec.get("out")
    if out is not None and not os.path.isabs(str(out)):
        out = str(path.parent / str(out))
    scheduler = spec.get("scheduler")
    if scheduler is not None and not isinstance(scheduler, str):
        raise ArgumentError(f"{where}: scheduler: expected an address such as tcp://host:8786")
    return SweepSpec(job, grid, spec.get("chunk"), out, scheduler)


def _spaced(values: Any, where: str) -> Any:
    if isinstance(values, dict):
        if set(values) != {"start", "stop", "num"}:
            raise ArgumentError(f"{where}: expected a list of values or {{start, stop, num}}")
        num = values["num"]
        if isinstance(num, float) and num.is_integer():
            num = int(num)
        if isinstance(num, bool) or not isinstance(num, int):  # 2.7 or true are no count of points
            raise ArgumentError(f"{where}: num must be a whole number of points, got {short_repr(num)}")
        try:
            return np.linspace(float(values["start"]), float(values["stop"]), num).tolist()
        except (TypeError, ValueError):
            raise ArgumentError(f"{where}: start, stop must be numbers and num an integer >= 0") from None
    return values
