"""§5.5.2: the relaxed contact problem, and its physical inconsistency measured against the NCP of §5.5.1.

The free cube (0.2 m, 1 kg) on its four bottom corners (μ = 0.5), pushed along x.
"""

from __future__ import annotations

import itertools

import numpy as np
import pinocchio as pin
import pytest

import robokit
from robokit._conventions import Contact
from robokit.contact.relaxed import relaxation_gap, relaxed
from robokit.contact.unilateral import RELAXED_QP_REGULARIZATION, unilateral
from robokit.errors import DimensionError, InvalidArgument, NonFiniteInput

MU, MASS, G0 = 0.5, 1.0, 9.81
CORNERS = [np.array([sx * 0.1, sy * 0.1, -0.1]) for sx in (-1, 1) for sy in (-1, 1)]
RS = (0.0, 1e-6, 1e-4, 1e-2)


@pytest.fixture(scope="module")
def cube():
    robot = robokit.load("free_cube")
    q = pin.neutral(robot.model)
    q[2] = 0.1
    contacts = [Contact("cube", pin.SE3(np.eye(3), p), mu=MU) for p in CORNERS]
    return robot, q, contacts


def push(fx: float) -> np.ndarray:
    tau = np.zeros(6)
    tau[0] = fx
    return tau


@pytest.mark.parametrize("cone", ["pyramid", "exact"])
@pytest.mark.parametrize("fx", [0.0, 3.0])
def test_relaxed_tends_to_the_ncp_and_the_gap_grows_with_R(cube, fx, cone):
    robot, q, contacts = cube
    gaps = relaxation_gap(robot, q, np.zeros(6), push(fx), contacts, RS, cone=cone)
    motion = [gp.motion_gap for gp in gaps]
    assert motion[0] < 1e-8  # R = 0: a resting or sticking box is the NCP's solution
    assert all(b > a for a, b in itertools.pairwise(motion))  # grows with R
    # the resting box sinks at σ_n = −R λ_n (front corners: λ_n = (m g + fx·h/0.2 × 2)/4, h = 0.1 m)
    for gp in gaps[1:]:
        assert gp.sinking == pytest.approx(gp.regularization * (MASS * G0 + fx) / 4, rel=2e-2)
        assert gp.reference_slip < 1e-9
    if fx:  # "sliding at rest": the NCP sticks, the relaxed box slips at ‖σ_T‖ = R ‖λ_T‖ = R fx / 4
        for gp in gaps[1:]:
            assert gp.slip == pytest.approx(gp.regularization * fx / 4, rel=2e-2)


def test_sliding_box_lifts_off_under_the_relaxation(cube):
    """Without De Saxcé's correction the optimality of the convex problem gives σ_n ≥ μ‖σ_T‖: a sliding contact
    separates even at R = 0 (the gap does not vanish): the relaxed box accelerates upwards while it slides."""
    robot, q, contacts = cube
    for cone in ("pyramid", "exact"):
        (gp,) = relaxation_gap(robot, q, np.zeros(6), push(8.0), contacts, [0.0], cone=cone)
        assert gp.lift > 1.0 and gp.motion_gap > 1.0 and gp.complementarity > 1.0
    sol = relaxed(robot, q, np.zeros(6), push(8.0), contacts, regularization=0.0)
    assert sol.acceleration is not None and sol.acceleration[2] > 1.0  # q̈_z > 0: off the ground
    assert sol.forces.reshape(4, 3).sum(0)[2] > MASS * G0  # pushes harder than the weight
    ncp = unilateral(robot, q, np.zeros(6), push(8.0), contacts)
    assert ncp.acceleration is not None and abs(ncp.acceleration[2]) < 1e-9


@pytest.mark.parametrize("dt", [None, 1e-3])
def test_pyramid_and_exact_cone_agree_when_sticking_and_relaxed_qp_is_the_default(cube, dt):
    robot, q, contacts = cube
    a = relaxed(robot, q, np.zeros(6), push(3.0), contacts, regularization=1e-4, cone="pyramid", dt=dt)
    b = relaxed(robot, q, np.zeros(6), push(3.0), contacts, regularization=1e-4, cone="exact", dt=dt)
    assert a.converged and b.converged and a.method == "relaxed_qp" and b.method == "relaxed_exact"
    assert np.allclose(a.forces, b.forces, atol=1e-6)  # R > 0: the relaxed forces are unique
    assert a.regularization == 1e-4 and a.residuals.cone < 1e-9 and b.residuals.cone < 1e-9
    c = unilateral(robot, q, np.zeros(6), push(3.0), contacts, solver="relaxed_qp", dt=dt)
    d = relaxed(robot, q, np.zeros(6), push(3.0), contacts, regularization=RELAXED_QP_REGULARIZATION, dt=dt)
    assert c.method == "relaxed_qp" and np.allclose(c.forces, d.forces, atol=1e-8)
    per_row = relaxed(robot, q, np.zeros(6), push(3.0), contacts, regularization=np.full(12, 1e-4), dt=dt)
    assert np.allclose(per_row.forces, a.forces, atol=1e-8)


def test_finer_pyramids_approach_the_cone(cube):
    robot, q, contacts = cube
    tau = push(0.0)
    tau[0] = tau[1] = 3.0  # diagonal push |F| = 4.24 N < μ m g = 4.905 N: the box sticks in the exact cone,
    # but the 4-facet pyramid allows only μ m g cos(π/4) = 3.47 N along the diagonal (slides), the 8-facet one
    # μ m g cos(π/8) = 4.53 N (sticks)
    exact = relaxed(robot, q, np.zeros(6), tau, contacts, regularization=1e-6, cone="exact")
    errors = []
    for k in (4, 8, 32):
        sol = relaxed(robot, q, np.zeros(6), tau, contacts, regularization=1e-6, facets=k)
        assert sol.acceleration is not None and exact.acceleration is not None
        errors.append(float(np.abs(sol.acceleration - exact.acceleration).max()))
    assert errors[0] > 0.1 and errors[1] < 1e-8 and errors[2] < 1e-8


def test_bad_inputs(cube):
    robot, q, contacts = cube
    v, tau = np.zeros(6), np.zeros(6)
    with pytest.raises(InvalidArgument, match="cone"):
        relaxed(robot, q, v, tau, contacts, regularization=1e-3, cone="box")
    with pytest.raises(InvalidArgument):
        relaxed(robot, q, v, tau, contacts, regularization=-1e-3)
    with pytest.raises(InvalidArgument):
        relaxed(robot, q, v, tau, contacts, regularization=np.full(12, -1.0))
    with pytest.raises(DimensionError):
        relaxed(robot, q, v, tau, contacts, regularization=np.ones(3))
    with pytest.raises(NonFiniteInput):
        relaxed(robot, q, v, tau, contacts, regularization=float("nan"))
    with pytest.raises(InvalidArgument):
        relaxed(robot, q, v, tau, contacts, regularization=1e-3, facets=2)
    with pytest.raises(InvalidArgument, match="dt"):
        relaxed(robot, q, v, tau, contacts, regularization=1e-3, dt=0.0)
    with pytest.raises(InvalidArgument):
        relaxed(robot, q, v, tau, [], regularization=1e-3)
    with pytest.raises(InvalidArgument, match="μ"):
        relaxed(robot, q, v, tau, [Contact("cube")], regularization=1e-3)
    with pytest.raises(InvalidArgument):
        relaxation_gap(robot, q, v, tau, contacts, [])
