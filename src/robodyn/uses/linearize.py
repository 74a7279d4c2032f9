"""Linearization of the state equations: at an equilibrium (:func:`linearize`, found by
:func:`equilibrium`) and along a motion (:func:`linearize_along`).

The state equations in the velocity form, ``ẋ = F(x, u)`` with ``x = (q, q̇)``, have the
Jacobians ``A = ∂F/∂x = [[0, I], [∂q̈/∂q, ∂q̈/∂q̇]]``, ``B = ∂F/∂u = [[0], [M⁻¹ B_u]]``, exactly
from the forward-dynamics derivatives (the registry's ``state_jacobians`` kernel). At an
equilibrium ``(q_e, 0)`` held by the input ``u_e`` (``B_u u_e = g(q_e)``) the Coriolis terms
drop out (they are quadratic in q̇) and

    A = [[0, I], [−M⁻¹ ∂g/∂q, −M⁻¹ ∂τ_f/∂q̇]],      B = [[0], [M⁻¹ B_u]],

with ``∂τ_f/∂q̇`` the viscous friction (the Coulomb jump at rest has no derivative and counts
as 0; with ``rd.dynamics(model, smoothing=ε)`` its tanh slope enters).
"""

from __future__ import annotations

from dataclasses import dataclass
from typing import Any, NamedTuple

import numpy as np

from robodyn.errors import ArgumentError, ShapeError, SolverError
from robodyn.uses.along import coordinate_names
from robodyn.uses.state_space import check_dynamics, real_array

__all__ = ["LinearSystem", "Linearization", "linearize", "equilibrium", "linearize_along", "input_map"]

#: relative tolerance of :meth:`LinearSystem.controllability_rank` (see there)
CONTROLLABILITY_RTOL = 1e-9
#: |Re λ| ≤ this × max(1, max |λ|) puts an eigenvalue on the imaginary axis
IMAGINARY_AXIS_RTOL = 1e-9


def input_map(dyn: Any) -> np.ndarray:
    """``B_u`` ``(n, n_u)``: generalized forces of the coordinates per unit input (the identity
    for robots, ``(0; I_N)`` for the motor torques of an elastic-joint robot)."""
    from robodyn.graphs.elastic import ElasticTerms

    n, n_u = dyn.terms.dims.n, dyn.terms.dims.n_u
    if isinstance(dyn.terms, ElasticTerms):
        return np.vstack([np.zeros((n - n_u, n_u)), np.eye(n_u)])
    return np.eye(n, n_u)


def _listing(names: tuple[str, ...], values: np.ndarray) -> str:
    return ", ".join(f"{nm}: {v:.3g}" for nm, v in zip(names, values))


@dataclass(frozen=True)
class LinearSystem:
    """``Δẋ = A Δx + B Δu`` around an equilibrium ``(x_e, u_e)`` (see :func:`linearize`).

    Attributes
    ----------
    A : ndarray, shape (2n, 2n)
        ``∂ẋ/∂x`` (state ``x = (q, q̇)``; blocks 1/s², 1/s).
    B : ndarray, shape (2n, n_u)
        ``∂ẋ/∂u``.
    x_e : ndarray, shape (2n,)
        The equilibrium state ``(q_e, 0)``.
    u_e : ndarray, shape (n_u,)
        The input that holds it (N·m for revolute, N for prismatic joints).
    """

    A: np.ndarray
    B: np.ndarray
    x_e: np.ndarray
    u_e: np.ndarray

    @property
    def eigenvalues(self) -> np.ndarray:
        """Eigenvalues of A ``(2n,)``, complex, 1/s (sorted by real part, then imaginary)."""
        lam = np.linalg.eigvals(self.A)
        return lam[np.lexsort((lam.imag, lam.real))]

    @property
    def natural_frequencies(self) -> np.ndarray:
        """``|λ|`` of the eigenvalues ``(2n,)``, rad/s, in the order of :attr:`eigenvalues`
        (for an undamped oscillation ``λ = ±iω``: the frequency ω; for an unstable real pair
        ``±a``: the growth rate a)."""
        return np.abs(self.eigenvalues)

    @property
    def damping_ratios(self) -> np.ndarray:
        """``ζ = −Re λ / |λ|`` ``(2n,)`` in the order of :attr:`eigenvalues` (NaN for λ = 0)."""
        lam = self.eigenvalues
        with np.errstate(invalid="ignore", divide="ignore"):
            return np.where(np.abs(lam) > 0, -lam.real / np.abs(lam), np.nan)

    def controllability_matrix(self) -> np.ndarray:
        """``[B, AB, …, A^{2n−1} B]`` ``(2n, 2n·n_u)``."""
        blocks = [self.B]
        for _ in range(self.A.shape[0] - 1):
            blocks.append(self.A @ blocks[-1])
        return np.hstack(blocks)

    def controllability_rank(self, *, rtol: float = CONTROLLABILITY_RTOL) -> int:
        """Rank of the controllability matrix: the dimension of the controllable subspace.

        Computed by the orthogonal staircase (block Krylov with re-orthogonalization), not from
        the powers ``A^k B``, whose growth as ``‖A‖^k`` would bury the first blocks (an elastic
        joint's spread of frequencies already does): an orthonormal basis of ``range B``, then
        repeatedly the part of ``A V`` (V the newest directions) orthogonal to the basis so far.
        A direction counts when its singular value exceeds ``rtol · ‖B‖₂`` (first step) or
        ``rtol · ‖A‖₂`` (later steps); default :data:`CONTROLLABILITY_RTOL` = 1e-9.
        """
        if not (isinstance(rtol, (int, float)) and 0 < rtol < 1):
            raise ArgumentError(f"controllability_rank: rtol must be in (0, 1), got {rtol!r}")
        A, B = self.A, self.B
        n = A.shape[0]
        if B.size == 0 or not np.any(B):
            return 0
        U, s, _ = np.linalg.svd(B, full_matrices=False)
        Q = U[:, s > rtol * s[0]]
        V = Q
        scale = np.linalg.norm(A, 2)
        while V.shape[1] and Q.shape[1] < n and scale > 0:
            W = A @ V
            for _ in range(2):  # twice is enough (Kahan)
                W = W - Q @ (Q.T @ W)
            U, s, _ = np.linalg.svd(W, full_matrices=False)
            V = U[:, s > rtol * scale]
            Q = np.hstack([Q, V])
        return int(Q.shape[1])

    @property
    def is_controllable(self) -> bool:
        """Whether the controllability matrix has full rank 2n (:meth:`controllability_rank`)."""
        return self.controllability_rank() == self.A.shape[0]

    @property
    def stability(self) -> str:
        """``"asymptotically stable"`` (every Re λ < 0), ``"marginally stable"`` (none > 0, those
        on the imaginary axis semisimple: e.g. the undamped pendulum hanging down) or
        ``"unstable"`` (some Re λ > 0, or a repeated eigenvalue on the axis with too few
        eigenvectors, e.g. the double 0 of a joint that nothing holds). On the axis means
        ``|Re λ| ≤`` :data:`IMAGINARY_AXIS_RTOL` ``· max(1, max |λ|)``. Of the linearization:
        a marginal case says nothing sure about the nonlinear motion."""
        lam = np.linalg.eigvals(self.A)
        tol = IMAGINARY_AXIS_RTOL * max(1.0, float(np.abs(lam).max(initial=0.0)))
        if (lam.real > tol).any():
            return "unstable"
        on_axis = lam[np.abs(lam.real) <= tol]
        if on_axis.size == 0:
            return "asymptotically stable"
        m = self.A.shape[0]
        seen: list[complex] = []
        for value in on_axis:
            if any(abs(value - s) <= 1e3 * tol for s in seen):
                continue
            seen.append(complex(value))
            multiplicity = int((np.abs(on_axis - value) <= 1e3 * tol).sum())
            geometric = m - np.linalg.matrix_rank(self.A - value * np.eye(m), tol=1e3 * tol)
            if geometric < multiplicity:
                return "unstable"
        return "marginally stable"


def _single(name: str, value: Any, size: int, where: str) -> np.ndarray:
    arr = real_array(name, value, size, where=where)
    if arr.ndim != 1:
        raise ShapeError(f"{where}: {name} must have shape ({size},), got {arr.shape}")
    if not np.isfinite(arr).all():
        raise ArgumentError(f"{where}: {name} must be finite, got {arr.tolist()}")
    return arr


def _rest_forces(dyn: Any, q: np.ndarray) -> np.ndarray:
    """Generalized forces needed at rest, ``ID(q, 0, 0)`` (g(q); with elastic joints g + (e, −e))."""
    zero = np.zeros_like(q)
    return dyn.inverse_dynamics(q, zero, zero)


def equilibrium(dyn: Any, u_e: Any, q_guess: Any, *, tol: float = 1e-10, max_iter: int = 50) -> np.ndarray:
    """The configuration ``q_e`` held at rest by the constant input ``u_e``: ``g(q_e) = u_e``.

    Newton's method on ``r(q) = ID(q, 0, 0) − B_u u_e`` (``ID(q, 0, 0) = g(q)`` for a robot;
    for an elastic-joint robot ``(g + e, −e)`` of the 2N coordinates) with the exact Jacobian
    ``∂ID/∂q`` (AD, ``inverse_dynamics_derivatives``), halving a step until the residual
    decreases.

    Parameters
    ----------
    dyn : Dynamics, SystemDynamics or ElasticDynamics
    u_e : array_like, shape (n_u,)
        The constant input (N·m for revolute, N for prismatic joints).
    q_guess : array_like, shape (n,)
        Start of the iteration (rad, m); of several equilibria, the one Newton reaches from it.
    tol : float, optional
        Converged when ``max |r| ≤ tol · max(1, max |u_e|, max |g(q_guess)|)`` (N·m or N).
    max_iter : int, optional
        Newton steps at most.

    Returns
    -------
    ndarray, shape (n,)
        q_e.

    Raises
    ------
    SolverError
        The Jacobian ``∂g/∂q`` is singular at an iterate (e.g. a joint that gravity does not
        act on, or the horizontal pendulum), or no convergence within ``max_iter`` steps (e.g.
        ``u_e`` larger than gravity can balance): the message gives the iterate and residual.
    ShapeError, ArgumentError
        Bad shapes or non-finite values.
    """
    where = "equilibrium"
    check_dynamics(dyn, where)
    n, n_u = dyn.terms.dims.n, dyn.terms.dims.n_u
    u_e = _single("u_e", u_e, n_u, where)
    q = _single("q_guess", q_guess, n, where).copy()
    if not (isinstance(tol, (int, float)) and tol > 0) or not (isinstance(max_iter, int) and max_iter >= 1):
        raise ArgumentError(f"{where}: tol must be > 0 and max_iter an int >= 1, got {tol!r}, {max_iter!r}")
    names = coordinate_names(dyn)
    target = input_map(dyn) @ u_e
    r = _rest_forces(dyn, q) - target
    scale = max(1.0, float(np.abs(u_e).max(initial=0.0)), float(np.abs(r + target).max(initial=0.0)))
    zero = np.zeros(n)
    for _ in range(max_iter):
        if np.abs(r).max() <= tol * scale:
            return q
        J = dyn.inverse_dynamics_derivatives(q, zero, zero)[0]
        s = np.linalg.svd(J, compute_uv=False)
        if s[-1] <= 1e-12 * max(1.0, s[0]):
            raise SolverError(
                f"{where}: the gravity Jacobian ∂g/∂q is singular at q = {q.tolist()} (smallest singular "
                f"value {s[-1]:.3g}, largest {s[0]:.3g}): a coordinate that gravity does not act on, or a "
                "turning point of g; start from another q_guess"
            )
        step = np.linalg.solve(J, -r)
        norm = np.abs(r).max()
        for _halving in range(30):
            q_new = q + step
            r_new = _rest_forces(dyn, q_new) - target
            if np.abs(r_new).max() < norm:
                break
            step = step / 2
        q, r = q_new, r_new
    if np.abs(r).max() <= tol * scale:
        return q
    raise SolverError(
        f"{where}: Newton did not converge in {max_iter} steps from q_guess; last q = {q.tolist()}, "
        f"residual g(q) − u_e = {_listing(names, r)} (is u_e more than gravity can balance?)"
    )


def linearize(dyn: Any, q_e: Any, u_e: Any = None, *, tol: float = 1e-8) -> LinearSystem:
    """The linearization ``Δẋ = A Δx + B Δu`` of the state equations at the equilibrium
    ``(q_e, q̇ = 0)``.

    ``A = [[0, I], [−M⁻¹ ∂g/∂q, −M⁻¹ ∂τ_f/∂q̇]]``, ``B = [[0], [M⁻¹ B_u]]`` (M with the rotor
    inertia; ∂τ_f/∂q̇ the viscous friction), exact, from the forward-dynamics derivatives
    (kernel ``state_jacobians`` at ``(x_e, u_e)``).

    Parameters
    ----------
    dyn : Dynamics, SystemDynamics or ElasticDynamics
        An elastic-joint robot linearizes in its 2N coordinates ``(q, θ)``: state
        ``(q, θ, q̇, θ̇)``, inputs the N motor torques.
    q_e : array_like, shape (n,)
        The equilibrium configuration (rad for revolute, m for prismatic joints).
    u_e : array_like, shape (n_u,), optional
        The input that holds it (N·m or N). Default: ``g(q_e)`` (for an elastic-joint robot the
        motor torques ``−e`` that hold it, provided its links are at rest there).
    tol : float, optional
        ``u_e`` (given or not) must hold ``q_e`` to ``max |ID(q_e, 0, 0) − B_u u_e| ≤ tol ·
        max(1, max |g(q_e)|, max |u_e|)``.

    Returns
    -------
    LinearSystem
        A, B, x_e, u_e; eigenvalues, natural frequencies, damping ratios, controllability,
        stability.

    Raises
    ------
    ArgumentError
        ``u_e`` does not hold ``q_e`` at rest (the message lists the residual per coordinate),
        or no input can (the links of an elastic-joint robot out of balance).
    ShapeError
        Wrong shapes.
    NumericalError
        Singular mass matrix at q_e.

    Examples
    --------
    >>> import robodyn as rd
    >>> lin = rd.linearize(rd.dynamics(rd.models.planar_2r()), [0.0, 0.0])
    >>> lin.A.shape, lin.B.shape
    ((4, 4), (4, 2))
    """
    where = "linearize"
    check_dynamics(dyn, where)
    n, n_u = dyn.terms.dims.n, dyn.terms.dims.n_u
    if dyn.terms.dims.n_z:
        raise ArgumentError(f"{where}: models with extension states (n_z = {dyn.terms.dims.n_z}) have no "
                            "equilibrium of the form (q_e, 0) alone: linearize them with linearize_along")
    q_e = _single("q_e", q_e, n, where)
    if not (isinstance(tol, (int, float)) and tol > 0):
        raise ArgumentError(f"{where}: tol must be > 0, got {tol!r}")
    Bu = input_map(dyn)
    r0 = _rest_forces(dyn, q_e)
    given = u_e is not None
    u_e = _single("u_e", u_e, n_u, where) if given else Bu.T @ r0
    residual = r0 - Bu @ u_e
    scale = max(1.0, float(np.abs(r0).max()), float(np.abs(u_e).max(initial=0.0)))
    if np.abs(residual).max() > tol * scale:
        names = coordinate_names(dyn)
        if given:
            raise ArgumentError(
                f"{where}: u_e does not hold q_e at rest: the residual ID(q_e, 0, 0) − u_e (N·m or N) is "
                f"{_listing(names, residual)}; the input that holds it is g(q_e) (leave u_e=None)"
            )
        raise ArgumentError(
            f"{where}: no input holds q_e at rest: the generalized forces at rest on the unactuated "
            f"coordinates are {_listing(names, residual)} (they must be 0)"
        )
    x_e = np.concatenate([q_e, np.zeros(n)])
    A, B = dyn.state_jacobians(x_e, u_e)
    return LinearSystem(A, B, x_e, u_e)


class Linearization(NamedTuple):
    """The linearization along a motion (:func:`linearize_along`): ``Δẋ = A(t) Δx + B(t) Δu``."""

    t: np.ndarray  #: (N,) s
    A: np.ndarray  #: (N, 2n, 2n)
    B: np.ndarray  #: (N, 2n, n_u)
    x: np.ndarray  #: (N, 2n) nominal states (q, q̇)
    u: np.ndarray  #: (N, n_u) nominal inputs (inverse dynamics), N·m or N


def linearize_along(dyn: Any, traj: Any, q: Any = None, qd: Any = None, qdd: Any = None, *,
                    tol: float = 1e-8) -> Linearization:
    """The linearization of the state equations along a motion ``(q(t), q̇(t), q̈(t))``, around
    the nominal input ``u(t)`` from the inverse dynamics.

    ``A(t) = [[0, I], [∂q̈/∂q, ∂q̈/∂q̇]]`` (the lecture's ``−M⁻¹ C₂``, ``−M⁻¹ C₁`` blocks: with q̇ ≠ 0
    the Coriolis terms contribute), ``B(t) = [[0], [M⁻¹ B_u]]``, exact from AD, in one batched
    kernel call.

    Parameters
    ----------
    dyn : Dynamics, SystemDynamics or ElasticDynamics
    traj : object with ``t``, ``q``, ``qd``, ``qdd``, or array_like
        A trajectory (any object with those attributes: ``t`` ``(N,)`` s, the others ``(N, n)``),
        or the times ``t`` ``(N,)`` with ``q``, ``qd``, ``qdd`` given as the next arguments.
    q, qd, qdd : array_like, shape (N, n), optional
        Positions (rad, m), velocities (rad/s, m/s), accelerations (rad/s², m/s²); only with
        ``traj`` the times.
    tol : float, optional
        For an elastic-joint robot the motion must be one of the model: the link rows of the
        2N inverse dynamics within ``tol · max(1, max |τ|)`` of 0.

    Returns
    -------
    Linearization
        ``(t, A, B, x, u)``: ``A`` ``(N, 2n, 2n)``, ``B`` ``(N, 2n, n_u)``, the nominal states and
        inputs.

    Raises
    ------
    ArgumentError
        Both a trajectory object and arrays, or neither; a motion no input produces; NaN or
        infinite samples; times that are not finite and strictly increasing; no sample.
    ShapeError
        Arrays of inconsistent shapes.
    """
    where = "linearize_along"
    check_dynamics(dyn, where)
    n = dyn.terms.dims.n
    if dyn.terms.dims.n_z:
        raise ArgumentError(f"{where}: models with extension states (n_z = {dyn.terms.dims.n_z}) need z(t) "
                            "along the motion, which a trajectory of (q, q̇, q̈) does not give")
    arrays = (q, qd, qdd)
    if all(a is None for a in arrays):
        missing = [a for a in ("t", "q", "qd", "qdd") if not hasattr(traj, a)]
        if missing:
            raise ArgumentError(f"{where}: traj must have attributes t, q, qd, qdd (or pass t, q, qd, qdd "
                                f"as arrays); {type(traj).__name__} lacks {', '.join(missing)}")
        t, q, qd, qdd = traj.t, traj.q, traj.qd, traj.qdd
    elif any(a is None for a in arrays) or hasattr(traj, "q"):
        raise ArgumentError(f"{where}: give either a trajectory object or the arrays t, q, qd, qdd, all four")
    else:
        t = traj
    t = real_array("t", t, None, where=where)
    if t.ndim != 1:
        raise ShapeError(f"{where}: t must have shape (N,), got {t.shape}")
    N = t.shape[0]
    if N == 0:
        raise ArgumentError(f"{where}: the motion must have at least one sample, got t of shape (0,)")
    if not np.all(np.isfinite(t)) or np.any(np.diff(t) <= 0.0):
        raise ArgumentError(f"{where}: t must be finite and strictly increasing (s), got {t[:8].tolist()}"
                            + (" ..." if N > 8 else ""))
    q, qd, qdd = (real_array(nm, a, n, where=where) for nm, a in zip(("q", "qd", "qdd"), (q, qd, qdd)))
    for nm, a in zip(("q", "qd", "qdd"), (q, qd, qdd)):
        if a.shape != (N, n):
            raise ShapeError(f"{where}: {nm} must have shape (N, n) = ({N}, {n}) like t, got {a.shape}")
        if not np.all(np.isfinite(a)):
            k, j = np.unravel_index(int(np.argmax(~np.isfinite(a))), a.shape)
            raise ArgumentError(f"{where}: {nm} holds {a[k, j]} at sample {k} (t = {t[k]:g} s), joint {j + 1}; "
                                "the motion must be finite")
    tau = dyn.inverse_dynamics(q, qd, qdd)
    Bu = input_map(dyn)
    u = tau @ Bu
    residual = tau - u @ Bu.T
    bad = np.abs(residual).max(axis=1) > tol * np.maximum(1.0, np.abs(tau).max(axis=1))
    if bad.any():
        k = int(np.argmax(bad))
        raise ArgumentError(
            f"{where}: the motion is not one of the model at t = {t[k]:g} s (sample {k}): the generalized "
            f"forces on the unactuated coordinates are {_listing(coordinate_names(dyn), residual[k])} (must be 0)"
        )
    x = np.concatenate([q, qd], axis=1)
    A, B = dyn.state_jacobians(x, u)
    return Linearization(t, A, B, x, u)
