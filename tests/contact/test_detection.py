"""Contacts from collision detection (robokit.contact.detection) and the friction registry (friction)."""

from __future__ import annotations

import numpy as np
import pinocchio as pin
import pytest

from robokit._conventions import contact_rotation
from robokit.contact.detection import _detect_raw, detect
from robokit.contact.friction import friction, set_friction
from robokit.errors import GeometryNotFound, InvalidArgument, NonFiniteInput
from robokit.simulation import scenes

A = 0.1  # the scenes' box side [m]


def _cube(z: float) -> tuple:
    robot, q, _ = scenes.cube_drop(0.5)
    q = q.copy()
    q[2] = z
    return robot, q


def _world_point(robot, q, contact) -> np.ndarray:
    model, data = robot.model, robot.model.createData()
    pin.framesForwardKinematics(model, data, q)
    return (data.oMf[robot.frame_id(contact.frame)] * contact.placement).translation


def test_cube_on_floor_four_corners():
    robot, q = _cube(A / 2 - 1e-3)
    contacts = detect(robot, q)
    assert len(contacts) == 4
    corners = set()
    for c in contacts:
        assert c.penetration == pytest.approx(1e-3, abs=1e-9)
        np.testing.assert_allclose(c.normal, [0, 0, 1], atol=1e-12)
        assert c.other is None and c.mu == 0.5 and c.kind == "point"
        assert c.name.startswith("box_0|floor#")
        p = _world_point(robot, q, c)
        assert p[2] == pytest.approx(-5e-4, abs=1e-9)  # midway between the cube's corner and the floor
        corners.add((round(p[0] / (A / 2)), round(p[1] / (A / 2))))
        # the contact frame's z axis is the normal
        np.testing.assert_allclose(c.placement.rotation[:, 2], [0, 0, 1], atol=1e-12)
    assert corners == {(-1, -1), (-1, 1), (1, -1), (1, 1)}
    assert len(detect(robot, q, patches=False)) == 1


def test_cube_in_the_air_and_the_margin():
    robot, q = _cube(A / 2 + 0.01)
    assert detect(robot, q) == []
    near = detect(robot, q, margin=0.02)
    assert len(near) == 4
    assert all(c.penetration == pytest.approx(-0.01, abs=1e-9) for c in near)
    assert detect(robot, q, margin=0.005) == []


def test_tilted_cube_touches_with_an_edge():
    robot, q = _cube(0.05)
    q[3:7] = pin.Quaternion(pin.AngleAxis(0.3, np.array([1.0, 0, 0]))).coeffs()
    contacts = detect(robot, q)
    assert len(contacts) == 2  # the lowest edge
    depth = A / 2 * (np.cos(0.3) + np.sin(0.3)) - 0.05
    for c in contacts:
        assert c.penetration == pytest.approx(depth, abs=1e-6)


def test_stacked_cubes_body_body_normal():
    robot, q, _ = scenes.boxes(2)  # a column: box_0 under box_1
    q = q.copy()
    q[2] = A / 2  # box_0 on the floor
    q[7 + 2] = 1.5 * A - 2e-3  # box_1 sunk 2 mm into box_0
    contacts = detect(robot, q)
    between = [c for c in contacts if c.other is not None]
    floor = [c for c in contacts if c.other is None]
    assert len(between) == 4 and len(floor) == 4
    for c in between:
        assert c.name.startswith("box_0|box_1#")
        assert robot.model.frames[robot.frame_id(c.frame)].name == "box_0_link"
        assert robot.model.frames[robot.frame_id(c.other)].name == "box_1_link"
        np.testing.assert_allclose(c.normal, [0, 0, -1], atol=1e-9)  # from box_1 (the other side) into box_0
        assert c.penetration == pytest.approx(2e-3, abs=1e-8)
        assert _world_point(robot, q, c)[2] == pytest.approx(A - 1e-3, abs=1e-8)
    for c in floor:
        assert c.penetration == pytest.approx(0.0, abs=1e-9)


def test_jacobian_moves_the_contact_point_consistently():
    """J_c q̇ is the contact velocity R_cᵀ(v_C − v_O) (the SPEC's convention): a finite difference of the points,
    and the lead's contact.jacobian of the detected contacts equals the simulator's array Jacobian."""
    from robokit.contact import jacobian
    from robokit.contact.kinematics import point_jacobian, support_masks

    robot, q, _ = scenes.boxes(2)
    q = q.copy()
    q[2], q[9] = A / 2 - 1e-3, 1.5 * A - 3e-3
    contacts = detect(robot, q)
    rng = np.random.default_rng(3)
    v = rng.normal(size=robot.nv)
    J = jacobian(robot, q, contacts)
    eps = 1e-7
    q_eps = pin.integrate(robot.model, q, eps * v)
    model, data = robot.model, robot.model.createData()
    for k, c in enumerate(contacts):
        Rc = contact_rotation(c.normal)
        pin.framesForwardKinematics(model, data, q)
        p0 = (data.oMf[robot.frame_id(c.frame)] * c.placement).translation
        o_now = None if c.other is None else data.oMf[robot.frame_id(c.other)].actInv(p0)
        pin.framesForwardKinematics(model, data, q_eps)
        p1 = (data.oMf[robot.frame_id(c.frame)] * c.placement).translation
        rel = p1 - p0
        if o_now is not None:  # minus the motion of the other body's point coincident with C
            rel -= data.oMf[robot.frame_id(c.other)].act(o_now) - p0
        np.testing.assert_allclose(J[3 * k : 3 * k + 3] @ v, Rc.T @ rel / eps, atol=1e-5)
    pin.computeJointJacobians(robot.model, robot.data, q)
    raw = _detect_raw(robot, q, 0.0, True)
    sim_rows = point_jacobian(
        robot.data.J, support_masks(robot.model), raw.point, raw.normal, raw.joint, raw.other_joint
    )
    np.testing.assert_allclose(sim_rows, J, atol=1e-12)


def test_friction_registry():
    robot, q = _cube(A / 2 - 1e-3)
    assert friction(robot) == 0.5 and friction(robot, "box_0", "floor") == 0.5
    set_friction(robot, 0.2, between=("floor", "box_0"))
    assert friction(robot, "box_0", "floor") == 0.2 and friction(robot) == 0.5
    assert {c.mu for c in detect(robot, q)} == {0.2}
    assert {c.mu for c in detect(robot, q, mu=0.9)} == {0.9}
    set_friction(robot, None, between=("box_0", "floor"))
    assert {c.mu for c in detect(robot, q)} == {0.5}
    set_friction(robot, None)
    assert friction(robot) is None and {c.mu for c in detect(robot, q)} == {None}
    with pytest.raises(InvalidArgument):
        set_friction(robot, -0.1)
    with pytest.raises(NonFiniteInput):
        set_friction(robot, float("nan"))
    with pytest.raises(GeometryNotFound):
        set_friction(robot, 0.3, between=("box_0", "table"))
    with pytest.raises(InvalidArgument):
        set_friction(robot, 0.3, between="box_0")
    with pytest.raises(InvalidArgument):
        set_friction(robot, 0.3, between=("box_0", "box_0"))
    with pytest.raises(InvalidArgument):
        friction(robot, "box_0")
    with pytest.raises(GeometryNotFound):
        friction(robot, "box_0", "nothing")


def test_detect_bad_inputs():
    robot, q = _cube(A / 2)
    with pytest.raises(InvalidArgument):
        detect(robot, q, margin=-1e-3)
    with pytest.raises(InvalidArgument):
        detect(robot, q, mu=-0.5)
    with pytest.raises(InvalidArgument):
        detect(robot, q, patches=1)
    bad = q.copy()
    bad[0] = np.nan
    with pytest.raises(NonFiniteInput):
        detect(robot, bad)


def test_detection_follows_added_obstacles():
    from robokit.collision import add_obstacle, box

    robot, q = _cube(0.5)
    assert detect(robot, q) == []
    add_obstacle(robot, "shelf", box(1.0, 1.0, 0.1), pin.SE3(np.eye(3), np.array([0.0, 0.0, 0.5])))
    hits = detect(robot, q)
    assert hits and all(c.name.startswith("box_0|shelf#") for c in hits)
