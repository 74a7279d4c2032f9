"""``rd.dynamics`` gives the same object for the same model and options, and frees models nobody holds."""

import gc
import weakref

import robodyn as rd


def test_same_object_while_held_and_after_other_models():
    robot = rd.models.planar_2r()
    dyn = rd.dynamics(robot, backend="casadi")
    assert rd.dynamics(robot, backend="casadi") is dyn
    for _ in range(40):  # more than the recently-used set holds
        rd.dynamics(rd.models.planar_2r(), backend="casadi")
    assert rd.dynamics(robot, backend="casadi") is dyn  # held by the caller: still the same


def test_a_model_nobody_holds_is_freed():
    robot = rd.models.planar_2r()
    alive = weakref.ref(robot)
    rd.dynamics(robot, backend="casadi").mass_matrix([0.1, 0.2])
    del robot
    for _ in range(40):  # pushes it out of the recently-used set
        rd.dynamics(rd.models.planar_2r(), backend="casadi")
    gc.collect()
    assert alive() is None
