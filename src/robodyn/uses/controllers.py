"""Built-in controllers for :func:`robodyn.simulate`, compiled into the simulation loop.

Each controller only stores its gains (checked against the model when a simulation starts);
its law is a graph of :mod:`robodyn.graphs.integrators`, evaluated in every stage of every
step from that stage's state (a continuous-time feedback law, as MuJoCo's actuators are
evaluated in each RK4 stage), then clipped at the robot's torque limits when saturation is on.

* :class:`PD` — ``τ = K_p (q_r − q) + K_d (q̇_r − q̇)``;
* :class:`PDGravity` — ``τ = K_p (q_r − q) + K_d (q̇_r − q̇) + g(q)``;
* :class:`ComputedTorque` — ``τ = (M(q) + B_m)(q̈_r + K_d ė + K_p e) + c(q, q̇) + g(q) + τ_f(q̇)``,
  ``e = q_r − q``, along a sampled reference ``(t, q_r, q̇_r, q̈_r)`` (the model's own inverse
  dynamics at the commanded acceleration: exact feedback linearization, ``ë + K_d ė + K_p e = 0``).

Gains are per joint, ``(n,)``, or one number for all joints: ``K_p`` in N·m/rad (N/m for a
prismatic joint), ``K_d`` in N·m·s/rad (N·s/m).
"""

from __future__ import annotations

from dataclasses import dataclass
from typing import Any

import numpy as np

from robodyn.errors import ArgumentError, ShapeError

__all__ = ["Controller", "PD", "PDGravity", "ComputedTorque"]


def _real_array(value: Any, what: str) -> np.ndarray:
    try:
        arr = np.asarray(value)
    except (TypeError, ValueError):
        raise ShapeError(f"{what} must be an array of real numbers, got a ragged or non-numeric "
                         f"{type(value).__name__}") from None
    if arr.dtype.kind not in "fiub" or arr.dtype.kind == "b":
        raise ShapeError(f"{what} must hold real numbers, got dtype {arr.dtype}")
    return arr.astype(np.float64)


def per_joint(value: Any, n: int, what: str, *, nonnegative: bool = False) -> np.ndarray:
    """``value`` as ``(n,)`` floats (a scalar is repeated), finite (and ≥ 0 when asked)."""
    arr = _real_array(value, what)
    if arr.ndim == 0:
        arr = np.full(n, float(arr))
    if arr.shape != (n,):
        raise ShapeError(f"{what} must be one number or have shape ({n},) (one per joint), got {arr.shape}")
    bad = np.flatnonzero(~np.isfinite(arr) | ((arr < 0) if nonnegative else False))
    if len(bad):
        i = int(bad[0])
        need = "finite and >= 0" if nonnegative else "finite"
        raise ArgumentError(f"{what}: entry {i} (joint {i + 1}) is {arr[i]!r}; every entry must be {need}")
    return arr


class Controller:
    """Base of the built-in controllers (``law``: the graph compiled into the step)."""

    law: str = ""

    def resolve(self, n: int) -> dict[str, np.ndarray]:  # pragma: no cover - overridden
        """The checked numbers of this controller for a model of ``n`` coordinates."""
        raise NotImplementedError


@dataclass(frozen=True, eq=False)
class PD(Controller):
    """Proportional-derivative control to a set-point, ``τ = K_p (q_r − q) + K_d (q̇_r − q̇)``.

    Parameters
    ----------
    kp : float or array_like, shape (n,)
        Proportional gains, N·m/rad (R) or N/m (P), ≥ 0.
    kd : float or array_like, shape (n,)
        Derivative gains, N·m·s/rad (R) or N·s/m (P), ≥ 0.
    q_ref : array_like, shape (n,)
        Set-point, rad (R) or m (P).
    qd_ref : float or array_like, shape (n,), optional
        Reference velocity, rad/s or m/s (default 0).
    """

    kp: Any
    kd: Any
    q_ref: Any
    qd_ref: Any = 0.0
    law = "pd"

    def __init__(self, kp: Any, kd: Any, *, q_ref: Any, qd_ref: Any = 0.0) -> None:
        object.__setattr__(self, "kp", kp)
        object.__setattr__(self, "kd", kd)
        object.__setattr__(self, "q_ref", q_ref)
        object.__setattr__(self, "qd_ref", qd_ref)

    def resolve(self, n: int) -> dict[str, np.ndarray]:
        name = type(self).__name__
        return {
            "kp": per_joint(self.kp, n, f"{name}: kp", nonnegative=True),
            "kd": per_joint(self.kd, n, f"{name}: kd", nonnegative=True),
            "q_ref": per_joint(self.q_ref, n, f"{name}: q_ref"),
            "qd_ref": per_joint(self.qd_ref, n, f"{name}: qd_ref"),
        }


class PDGravity(PD):
    """PD control plus gravity compensation, ``τ = K_p (q_r − q) + K_d (q̇_r − q̇) + g(q)``.

    With ``q̇_r = 0`` and positive gains the set-point is asymptotically stable for any
    robot without friction limits on it (Takegaki and Arimoto, 1981). Parameters as :class:`PD`.
    """

    law = "pd_gravity"


@dataclass(frozen=True, eq=False)
class ComputedTorque(Controller):
    """Computed-torque (feedback-linearizing) control along a sampled reference.

    ``τ = (M(q) + B_m)(q̈_r + K_d (q̇_r − q̇) + K_p (q_r − q)) + c(q, q̇) + g(q) + τ_f(q̇)``: the
    model's inverse dynamics at the commanded acceleration, so the error ``e = q_r − q`` obeys
    ``ë + K_d ė + K_p e = 0`` (while no torque saturates).

    Parameters
    ----------
    kp, kd : float or array_like, shape (n,)
        Gains of the error dynamics, 1/s² and 1/s, ≥ 0.
    reference : tuple (t, q, qd, qdd)
        Samples of the reference: ``t`` ``(K,)`` increasing, s, covering the simulated span;
        ``q`` ``(K, n)`` rad or m; ``qd`` ``(K, n)`` rad/s or m/s; ``qdd`` ``(K, n)`` rad/s² or
        m/s². Between samples ``q_r`` and ``q̇_r`` are cubic Hermite interpolants (of ``q`` with
        slopes ``qd``, of ``qd`` with slopes ``qdd``), ``q̈_r`` is linear.
    """

    kp: Any
    kd: Any
    reference: Any
    law = "computed_torque"

    def __init__(self, kp: Any, kd: Any, *, reference: Any) -> None:
        object.__setattr__(self, "kp", kp)
        object.__setattr__(self, "kd", kd)
        object.__setattr__(self, "reference", reference)

    def resolve(self, n: int) -> dict[str, Any]:
        ref = self.reference
        if not isinstance(ref, (tuple, list)) or len(ref) != 4:
            raise ArgumentError(
                "ComputedTorque: reference must be a tuple (t, q, qd, qdd) of samples, got "
                f"{type(ref).__name__}"
            )
        t = _real_array(ref[0], "ComputedTorque: reference t")
        if t.ndim != 1 or len(t) < 2:
            raise ShapeError(f"ComputedTorque: reference t must have shape (K,) with K >= 2, got {t.shape}")
        if not np.isfinite(t).all() or np.any(np.diff(t) <= 0):
            raise ArgumentError("ComputedTorque: reference t must be finite and strictly increasing")
        out: dict[str, Any] = {"t": t}
        for nm, a in zip(("q", "qd", "qdd"), ref[1:]):
            arr = _real_array(a, f"ComputedTorque: reference {nm}")
            if arr.shape != (len(t), n):
                raise ShapeError(
                    f"ComputedTorque: reference {nm} must have shape ({len(t)}, {n}) (one row per time "
                    f"sample, one column per joint), got {arr.shape}"
                )
            if not np.isfinite(arr).all():
                raise ArgumentError(f"ComputedTorque: reference {nm} holds inf or NaN")
            out[nm] = arr
        out["kp"] = per_joint(self.kp, n, "ComputedTorque: kp", nonnegative=True)
        out["kd"] = per_joint(self.kd, n, "ComputedTorque: kd", nonnegative=True)
        return out

    @staticmethod
    def sampler(resolved: dict[str, Any]) -> Any:
        """``f(t) -> (q_r, q̇_r, q̈_r)`` stacked ``(len(t), 3n)`` from resolved reference samples."""
        from scipy.interpolate import CubicHermiteSpline

        t = resolved["t"]
        sq = CubicHermiteSpline(t, resolved["q"], resolved["qd"], axis=0)
        sqd = CubicHermiteSpline(t, resolved["qd"], resolved["qdd"], axis=0)
        qdd = resolved["qdd"]

        def sample(ts: np.ndarray) -> np.ndarray:
            ts = np.atleast_1d(np.asarray(ts, float))
            a = np.stack([np.interp(ts, t, qdd[:, j]) for j in range(qdd.shape[1])], axis=-1)
            return np.concatenate([sq(ts), sqd(ts), a], axis=-1)

        return sample
