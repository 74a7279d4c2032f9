"""The NumPy boundary: shapes, broadcasting, conversions, errors, threads, backends."""

from __future__ import annotations

import numpy as np
import pytest

import robodyn as rd


@pytest.fixture(scope="module")
def robot():
    return rd.models.puma560()


def test_unbatched_in_unbatched_out(robot, backend):
    dyn = rd.dynamics(robot, backend=backend)
    q = np.zeros(6)
    assert dyn.inverse_dynamics(q, q, q).shape == (6,)
    assert dyn.mass_matrix(q).shape == (6, 6)
    assert dyn.kinetic_energy(q, q).shape == ()
    assert dyn.jacobian(q).shape == (6, 6)
    assert dyn.link_poses(q).shape == (6, 4, 4)


def test_any_batch_axes_and_broadcasting(robot, rng, backend):
    dyn = rd.dynamics(robot, backend=backend)
    q = rng.normal(size=(6,))
    qd = rng.normal(size=(4, 3, 6))
    qdd = rng.normal(size=(3, 6))
    tau = dyn.inverse_dynamics(q, qd, qdd)
    assert tau.shape == (4, 3, 6)
    for i in range(4):
        for j in range(3):
            np.testing.assert_allclose(tau[i, j], dyn.inverse_dynamics(q, qd[i, j], qdd[j]), rtol=1e-14, atol=1e-13)
    assert dyn.mass_matrix(np.zeros((2, 0, 6))).shape == (2, 0, 6, 6)


def test_batch_equals_loop_of_single_calls(robot, rng):
    dyn = rd.dynamics(robot)
    Q = rng.normal(size=(5000, 6))  # large enough for the threaded path
    M = dyn.mass_matrix(Q)
    for k in (0, 1, 2499, 4999):
        # batches run blocks of samples in vector code, single calls the scalar code: the
        # same operations, fused multiply-adds and sin/cos may differ in the last bits
        np.testing.assert_allclose(M[k], dyn.mass_matrix(Q[k]), rtol=1e-13, atol=1e-13 * np.abs(M[k]).max())


def test_threads_do_not_change_results(robot, rng):
    Q = rng.normal(size=(6000, 6))
    one = rd.dynamics(robot, threads=1).gravity(Q)
    two = rd.dynamics(robot, threads=2).gravity(Q)
    np.testing.assert_array_equal(one, two)


def test_integer_lists_and_non_contiguous_inputs(robot, rng, backend):
    dyn = rd.dynamics(robot, backend=backend)
    ref = dyn.gravity(np.array([0.0, 1.0, 2.0, 0.0, 1.0, 0.0]))
    np.testing.assert_array_equal(dyn.gravity([0, 1, 2, 0, 1, 0]), ref)
    big = np.zeros((3, 12))
    big[:, ::2] = [0.0, 1.0, 2.0, 0.0, 1.0, 0.0]
    np.testing.assert_array_equal(dyn.gravity(big[:, ::2]), np.broadcast_to(ref, (3, 6)))
    np.testing.assert_array_equal(dyn.gravity(big[1, ::2]), ref)


def test_wrong_shapes_raise_shape_error(robot, backend):
    dyn = rd.dynamics(robot, backend=backend)
    with pytest.raises(rd.ShapeError, match=r"inverse_dynamics: argument 'qd' must have shape \(6,\) or \(\.\.\., 6\), got \(5,\)"):
        dyn.inverse_dynamics(np.zeros(6), np.zeros(5), np.zeros(6))
    with pytest.raises(rd.ShapeError, match=r"mass_matrix: argument 'q' must have shape \(6,\) or \(\.\.\., 6\), got \(\)"):
        dyn.mass_matrix(1.0)
    with pytest.raises(rd.ShapeError, match="batch axes do not broadcast"):
        dyn.gravity(np.zeros((2, 6))) if False else dyn.inverse_dynamics(np.zeros((2, 6)), np.zeros((3, 6)), np.zeros(6))
    with pytest.raises(ValueError):  # ShapeError is also a ValueError
        dyn.gravity(np.zeros(7))


def test_preallocated_output(robot, rng):
    dyn = rd.dynamics(robot)
    Q = rng.normal(size=(10, 6))
    out = np.empty((10, 6, 6))
    res = dyn.kernel("mass_matrix")(Q, out=out)
    assert res is out
    np.testing.assert_array_equal(out, dyn.mass_matrix(Q))


def test_dynamics_is_cached_per_robot(robot):
    assert rd.dynamics(robot) is rd.dynamics(robot)
    assert robot.dynamics() is rd.dynamics(robot)


def test_without_compiler_falls_back_with_one_warning(monkeypatch, rng):
    """The compiler hidden: the in-process evaluator runs, after one RuntimeWarning."""
    from robodyn.kernels import build, dynamics as kd

    monkeypatch.setenv("CC", "robodyn-no-such-compiler")
    build.compiler.cache_clear()
    monkeypatch.setattr(kd, "_warned_no_compiler", False)
    try:
        robot = rd.models.planar_2r()
        with pytest.warns(RuntimeWarning, match="no C compiler found.*slower.*set CC") as caught:
            dyn = rd.dynamics(robot)
        assert dyn.backend == "casadi"
        assert caught[0].filename == __file__  # it points at the user's line, not inside robodyn
        q = rng.normal(size=(3, 2))
        np.testing.assert_allclose(dyn.mass_matrix(q), rd.dynamics(robot, backend="casadi").mass_matrix(q))
        with pytest.raises(rd.KernelBuildError, match="no C compiler was found"):
            rd.dynamics(rd.models.planar_2r(), backend="compiled")
    finally:
        build.compiler.cache_clear()


def test_cache_folder_is_used_and_reloaded(tmp_path, monkeypatch):
    from robodyn.kernels import build

    if build.compiler() is None:
        pytest.skip("no C compiler")
    tmp_path = tmp_path / "odd name; $(touch pwned) 'q'"  # a path never reaches a shell or the compiler
    monkeypatch.setenv("ROBODYN_CACHE_DIR", str(tmp_path))
    robot = rd.models.pendulum()
    rd.Dynamics(robot).gravity([0.1])
    libs = list((tmp_path / "kernels").glob("rd_gravity_*.so"))
    assert len(libs) == 1
    mtime = libs[0].stat().st_mtime_ns
    rd.Dynamics(robot).gravity([0.1])  # a new kernel set loads the cached library
    assert libs[0].stat().st_mtime_ns == mtime
    assert not list((tmp_path / "kernels").glob(".staged_*"))
    assert not list(tmp_path.parent.rglob("pwned"))


def test_user_names_never_enter_generated_code():
    from robodyn.kernels.build import c_source
    from robodyn.model.robot import Body, Joint, Robot

    evil = 'x"; system("rm -rf /"); //'
    robot = Robot(
        name=evil,
        joints=(Joint(evil, "R", [0, 0, 1], np.eye(4)),),
        bodies=(Body(1.0, [0.1, 0, 0], np.eye(3) * 0.01),),
        link_names=(evil + "L",),
    )
    dyn = rd.dynamics(robot)
    src = c_source(dyn.function("inverse_dynamics"))
    assert "system" not in src and "rm -rf" not in src
    assert dyn.inverse_dynamics([0.0], [0.0], [0.0]).shape == (1,)


def test_methods_keep_their_signature_after_the_first_call(robot):
    """Keywords and out= work the same on the first call and on later (fast-path) calls."""
    dyn = rd.Dynamics(robot)
    q = np.zeros(6)
    for _ in range(2):
        a = dyn.inverse_dynamics(q=q, qd=q, qdd=q)
        o = np.empty((6, 6))
        assert dyn.mass_matrix(q, out=o) is o
        b = dyn.forward_dynamics(q, qd=q, tau=a)
        np.testing.assert_allclose(b, 0.0, atol=1e-9)
    assert "Newton–Euler" in dyn.inverse_dynamics.__doc__
