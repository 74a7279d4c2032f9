"""Non-finite results from finite inputs raise rd.NumericalError, on every evaluation path.

Paths: the compiled single call (the Python-object fast entry and the ctypes entry taken with
``out=``), the compiled batch (one thread and two), and CasADi's evaluator (single, batch).
Non-finite inputs are the caller's choice: they propagate to the result without an error.
"""

from __future__ import annotations

import re

import numpy as np
import pytest

import robodyn as rd

NAN = np.nan


@pytest.fixture(scope="module", autouse=True)
def module_cache(tmp_path_factory):
    """The module's kernels compile once, into one folder shared by its tests."""
    with pytest.MonkeyPatch.context() as mp:
        mp.setenv("ROBODYN_CACHE_DIR", str(tmp_path_factory.mktemp("numerical_cache")))
        yield


def massless_tip() -> rd.Robot:
    """Planar 2R whose second body has no mass and no inertia: joint 2 moves nothing, M22 = 0."""
    T2 = np.eye(4)
    T2[0, 3] = 0.5
    return rd.Robot(
        name="massless_tip",
        joints=(rd.Joint("j1", "R", [0, 0, 1], np.eye(4)), rd.Joint("j2", "R", [0, 0, 1], T2)),
        bodies=(rd.Body(1.0, [0.25, 0, 0], np.eye(3) * 0.01), rd.Body(0.0, np.zeros(3), np.zeros((3, 3)))),
        gravity=(0.0, -9.81, 0.0),
    )


def point_mass_on_axis() -> rd.Robot:
    """DH planar 2R whose last link is a point mass on its own joint axis: again M22 = 0."""
    return rd.Robot.from_dh(
        [
            rd.DHLink(a=0.5, alpha=0.0, mass=1.0, com=[-0.25, 0, 0], inertia=np.eye(3) * 0.01),
            rd.DHLink(a=0.0, alpha=0.0, mass=1.0, com=[0, 0, 0], inertia=np.zeros((3, 3))),
        ],
        name="point_mass_on_axis",
    )


SINGULAR = {"massless tip (Robot)": massless_tip(), "point mass on the axis (DH)": point_mass_on_axis()}
PLANAR_2R = rd.models.planar_2r()

SINGULAR_CAUSE = r"the mass matrix M\(q\) is singular at this q \(e\.g\. a joint that moves no mass\)"
NONFINITE = r"-?inf|nan"


@pytest.fixture(params=list(SINGULAR))
def singular(request):
    return SINGULAR[request.param]


def test_the_robots_are_singular_but_their_mass_matrix_is_finite(singular, backend):
    """The premise, and a kernel that must not raise: M is finite, with M22 = 0."""
    M = rd.dynamics(singular, backend=backend).mass_matrix([0.1, 0.2])
    assert np.isfinite(M).all() and M[1, 1] == 0.0 and M[0, 0] > 0.0


def test_forward_dynamics_single_call_names_the_singular_mass_matrix(singular, backend):
    dyn = rd.dynamics(singular, backend=backend)
    message = (
        rf"^forward_dynamics: non-finite result \(inf/NaN\) from finite inputs, at q = \[0\.1, 0\.2\], "
        rf"qd = \[0\.0, 0\.0\], tau = \[1\.0, 1\.0\]; output entries \[1\] = ({NONFINITE}).*: {SINGULAR_CAUSE}"
    )
    for _ in range(2):  # first call (through Kernel) and later calls (the bound fast path)
        with pytest.raises(rd.NumericalError, match=message):
            dyn.forward_dynamics(np.array([0.1, 0.2]), np.zeros(2), np.ones(2))
    with pytest.raises(rd.NumericalError, match=message):  # lists, and the out= (ctypes) path
        dyn.forward_dynamics([0.1, 0.2], [0, 0], [1, 1], out=np.empty(2))


def test_forward_dynamics_batch_names_the_first_offending_sample(singular, backend):
    dyn = rd.dynamics(singular, backend=backend)
    Q = np.full((5, 2), NAN)  # NaN inputs propagate: samples 0-2 are not errors
    Q[3:] = [[0.7, -0.2], [0.1, 0.1]]
    with pytest.raises(
        rd.NumericalError,
        match=rf"^forward_dynamics: non-finite result \(inf/NaN\) from finite inputs in sample 3 of a batch of "
        rf"shape \(5,\), at q = \[0\.7, -0\.2\], qd = \[0\.0, 0\.0\], tau = \[1\.0, 1\.0\].*{SINGULAR_CAUSE}",
    ):
        dyn.forward_dynamics(Q, np.zeros(2), np.ones(2))
    Q2 = np.full((2, 3, 2), NAN)
    Q2[1, 2] = [0.5, 0.5]
    with pytest.raises(rd.NumericalError, match=r"in sample \(1, 2\) of a batch of shape \(2, 3\), at q = \[0\.5, 0\.5\]"):
        dyn.forward_dynamics(Q2, np.zeros(2), np.ones(2))


@pytest.mark.parametrize("first", [3000, 10])
def test_threaded_batch_reports_the_first_offending_sample(first):
    """Two threads (5000 samples): the offending sample lies in the second thread's half, or in
    both halves (the first one is reported)."""
    dyn = rd.dynamics(SINGULAR["massless tip (Robot)"], threads=2)
    Q = np.full((5000, 2), NAN)
    Q[first:] = 0.25
    with pytest.raises(rd.NumericalError, match=rf"in sample {first} of a batch of shape \(5000,\), at q = \[0\.25, 0\.25\]"):
        dyn.forward_dynamics(Q, np.zeros(2), np.ones(2))


def test_non_finite_inputs_propagate_without_an_error(singular, backend):
    dyn = rd.dynamics(singular, backend=backend)
    qdd = dyn.forward_dynamics([NAN, 0.2], [0.0, 0.0], [1.0, 1.0])  # would raise with a finite q
    assert not np.isfinite(qdd).all()
    Q = np.full((4, 2), NAN)
    assert not np.isfinite(dyn.forward_dynamics(Q, np.zeros(2), np.ones(2))).all()
    tau = rd.dynamics(PLANAR_2R, backend=backend).inverse_dynamics([0.0, 0.0], [np.inf, 0.0], [0.0, 0.0])
    assert not np.isfinite(tau).all()


OVERFLOW = {
    "inverse_dynamics": lambda dyn, qd: dyn.inverse_dynamics(np.zeros(2), qd, np.zeros(2)),
    "coriolis": lambda dyn, qd: dyn.coriolis(np.zeros(2), qd),
    "kinetic_energy": lambda dyn, qd: dyn.kinetic_energy(np.zeros(2), qd),
}


@pytest.mark.parametrize("kernel", list(OVERFLOW))
def test_overflow_from_finite_huge_velocities_raises(kernel, backend):
    dyn = rd.dynamics(PLANAR_2R, backend=backend)
    call = OVERFLOW[kernel]
    huge = np.array([1e200, 1e200])
    fragment = (
        rf"^{kernel}: non-finite result \(inf/NaN\) from finite inputs{{where}}, at q = \[0\.0, 0\.0\], "
        rf"qd = \[1e\+200, 1e\+200\].*output entries \[0\] = ({NONFINITE}).*: the computation overflows"
    )
    with pytest.raises(rd.NumericalError, match=fragment.format(where="")):
        call(dyn, huge)
    batch = np.array([[1.0, 2.0], [1e200, 1e200]])
    with pytest.raises(rd.NumericalError, match=fragment.format(where=re.escape(" in sample 1 of a batch of shape (2,)"))):
        call(dyn, batch)
    assert np.isfinite(call(dyn, np.array([1e3, -1e3]))).all()  # large, not overflowing: no error


def test_matrix_entries_are_named_by_row_and_column(backend):
    dyn = rd.dynamics(PLANAR_2R, backend=backend)
    with pytest.raises(rd.NumericalError, match=rf"^coriolis_matrix: .*; output entries \[0, 0\] = ({NONFINITE})"):
        dyn.coriolis_matrix([0.3, 0.4], [1.7e308, 1.7e308])


def test_several_outputs_name_the_output_and_the_cause(singular, backend):
    """A kernel with several outputs names the output whose entries are not finite."""
    dyn = rd.dynamics(singular, backend=backend)
    message = (
        r"^forward_dynamics_derivatives: non-finite result \(inf/NaN\) from finite inputs, at q = \[0\.1, 0\.2\], "
        rf"qd = \[0\.0, 0\.0\], tau = \[1\.0, 1\.0\]; (.*; )?output M_inv entries \[1, 1\] = ({NONFINITE}).*: {SINGULAR_CAUSE}"
    )
    for _ in range(2):
        with pytest.raises(rd.NumericalError, match=message):
            dyn.forward_dynamics_derivatives([0.1, 0.2], [0.0, 0.0], [1.0, 1.0])
    with pytest.raises(rd.NumericalError, match=r"in sample 1 of a batch of shape \(2,\)"):
        dyn.forward_dynamics_derivatives([[NAN, 0.0], [0.1, 0.2]], [0.0, 0.0], [1.0, 1.0])
