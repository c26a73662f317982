"""External forces on links (§5.2's Σ J_kᵀ f_k term, robokit.dynamics.forces) in the three references.

Applying f on a frame is the same as subtracting Jᵀ f from the RNEA torques (adding it to ABA's), J the frame
Jacobian in the same reference (power: fᵀ J q̇). Measured |difference| ≤ 5e-15 relative to 1 + max|τ|.
"""

from __future__ import annotations

from typing import Any

import numpy as np
import pinocchio as pin
import pytest
from conftest import DYNAMICS_ROBOTS, cached_robot, dynamics_robot

import robokit
from robokit import dynamics as dyn
from robokit.kinematics import frame_jacobian
from robokit.textbook import dynamics as td

ROBOTS = DYNAMICS_ROBOTS
REFERENCES = ["local", "world", "local_world_aligned"]
#: Each test below runs the same calls on both layers: robokit.dynamics and robokit.textbook.dynamics.
IMPLS = pytest.mark.parametrize("impl", [dyn, td], ids=["fast", "textbook"])


def _vector(f: Any) -> np.ndarray:
    """A joint force of either layer (``pin.Force`` in the fast one, a (6,) array in the textbook) as (6,)."""
    return np.asarray(getattr(f, "vector", f))


_robot = dynamics_robot


def _state(robot: robokit.Robot, rng: np.random.Generator) -> tuple[np.ndarray, ...]:
    return (robot.random_configuration(rng), *(rng.standard_normal(robot.nv) for _ in range(3)))


def _jt_f(robot: robokit.Robot, q: np.ndarray, forces: dict, reference: str) -> np.ndarray:
    """Σ J_kᵀ f_k with robokit's frame Jacobians (a computation independent of joint_forces)."""
    return sum(
        (frame_jacobian(robot, q, frame, reference).T @ np.asarray(f) for frame, f in forces.items()),
        np.zeros(robot.nv),
    )


@IMPLS
@pytest.mark.parametrize("reference", REFERENCES)
@pytest.mark.parametrize("name", ROBOTS)
def test_forces_act_through_the_transposed_jacobian(impl: Any, name: str, reference: str) -> None:
    """RNEA(q, q̇, q̈, f) = RNEA(q, q̇, q̈) − Σ Jᵀ f and ABA(q, q̇, τ, f) = M⁻¹(τ + Σ Jᵀ f − nle)."""
    robot = _robot(name)
    rng = np.random.default_rng(21)
    for _ in range(1 if robot.nv > 30 else 2):
        q, v, a, tau = _state(robot, rng)
        frames = rng.choice(robot.model.nframes - 1, size=min(3, robot.model.nframes - 1), replace=False) + 1
        forces = {robot.frame_names[int(i)]: 10 * rng.standard_normal(6) for i in frames}
        JTf = _jt_f(robot, q, forces, reference)
        tau_f = impl.inverse_dynamics(robot, q, v, a, forces=forces, reference=reference)
        expected = impl.inverse_dynamics(robot, q, v, a) - JTf
        np.testing.assert_allclose(tau_f, expected, rtol=0, atol=1e-13 * (1 + np.abs(expected).max()))
        ddq_f = impl.forward_dynamics(robot, q, v, tau, forces=forces, reference=reference)
        naive = np.linalg.solve(dyn.mass_matrix(robot, q), tau + JTf - dyn.nonlinear_effects(robot, q, v))
        np.testing.assert_allclose(ddq_f, naive, rtol=0, atol=1e-9 * (1 + np.abs(naive).max()))
        # and the two are inverse of each other with the same forces
        back = impl.inverse_dynamics(robot, q, v, ddq_f, forces=forces, reference=reference)
        np.testing.assert_allclose(back, tau, rtol=0, atol=1e-11 * (1 + np.abs(ddq_f).max()))


@IMPLS
@pytest.mark.parametrize("reference", REFERENCES)
def test_forces_on_frames_of_one_joint_add_up(impl: Any, reference: str) -> None:
    """panda_link7, panda_hand and panda_hand_tcp all hang on joint 7: their forces add up into one fext."""
    robot = _robot("panda")
    rng = np.random.default_rng(22)
    q, v, a, _ = _state(robot, rng)
    frames = ["panda_link7", "panda_hand", "panda_hand_tcp"]
    assert {robot.model.frames[robot.frame_id(f)].parentJoint for f in frames} == {7}
    forces = {f: 5 * rng.standard_normal(6) for f in frames}
    tau0 = impl.inverse_dynamics(robot, q, v, a)
    together = impl.inverse_dynamics(robot, q, v, a, forces=forces, reference=reference)
    one_by_one = tau0 + sum(
        impl.inverse_dynamics(robot, q, v, a, forces={f: x}, reference=reference) - tau0
        for f, x in forces.items()
    )
    np.testing.assert_allclose(together, one_by_one, rtol=0, atol=1e-12)
    fext = impl.joint_forces(robot, q, forces, reference)
    assert len(fext) == robot.model.njoints
    assert all(np.all(_vector(f) == 0.0) for j, f in enumerate(fext) if j != 7)
    summed = sum(
        (_vector(impl.joint_forces(robot, q, {f: x}, reference)[7]) for f, x in forces.items()), np.zeros(6)
    )
    np.testing.assert_allclose(_vector(fext[7]), summed, rtol=0, atol=1e-12)
    # and both layers agree on the conversion itself
    other = (td if impl is dyn else dyn).joint_forces(robot, q, forces, reference)
    for mine, theirs in zip(fext, other, strict=True):
        np.testing.assert_allclose(_vector(mine), _vector(theirs), rtol=0, atol=1e-12)


@IMPLS
def test_a_force_on_a_joint_name_is_pinocchios_fext_of_that_joint(impl: Any) -> None:
    """URDF joints are also frames (type JOINT, at the joint): a local force there is fext[joint] itself, and
    a world one is that joint's oMi⁻¹ · f."""
    robot = _robot("talos")
    model, data = robot.model, robot.model.createData()
    rng = np.random.default_rng(23)
    q, v, a, _ = _state(robot, rng)
    name = "arm_left_4_joint"
    jid = robot.joint_id(name)
    f = 20 * rng.standard_normal(6)
    fext = [pin.Force.Zero() for _ in range(model.njoints)]
    fext[jid] = pin.Force(f)
    np.testing.assert_allclose(
        impl.inverse_dynamics(robot, q, v, a, forces={name: f}),
        pin.rnea(model, data, q, v, a, fext),
        atol=1e-12,
    )
    pin.forwardKinematics(model, data, q)
    fext[jid] = data.oMi[jid].actInv(pin.Force(f))
    np.testing.assert_allclose(
        impl.inverse_dynamics(robot, q, v, a, forces={name: f}, reference="world"),
        pin.rnea(model, data, q, v, a, fext),
        atol=1e-12,
    )


@IMPLS
@pytest.mark.parametrize("reference", [*REFERENCES, pin.ReferenceFrame.LOCAL_WORLD_ALIGNED])
def test_force_types_and_frame_keys_are_interchangeable(impl: Any, reference: object) -> None:
    """pin.Force, a numpy (6,) array, a list or tuple of six numbers; a frame name or its index: same torques."""
    robot = _robot("ur5")
    rng = np.random.default_rng(24)
    q, v, a, tau = _state(robot, rng)
    f = 10 * rng.standard_normal(6)
    frame = "tool0"
    fid = robot.frame_id(frame)
    variants = [
        {frame: f},
        {frame: pin.Force(f)},
        {frame: pin.Force(f[:3], f[3:])},
        {frame: f.tolist()},
        {frame: tuple(f)},
        {fid: f},
        {np.int64(fid): pin.Force(f)},
    ]
    results = [impl.inverse_dynamics(robot, q, v, a, forces=x, reference=reference) for x in variants]
    for r in results[1:]:
        np.testing.assert_array_equal(r, results[0])
    accelerations = [impl.forward_dynamics(robot, q, v, tau, forces=x, reference=reference) for x in variants]
    for r in accelerations[1:]:
        np.testing.assert_array_equal(r, accelerations[0])
    assert not np.allclose(results[0], impl.inverse_dynamics(robot, q, v, a))  # the force does act


@IMPLS
def test_no_forces_zero_forces_and_an_empty_mapping_agree(impl: Any) -> None:
    robot = _robot("solo12")
    q, v, a, tau = _state(robot, np.random.default_rng(25))
    base = impl.inverse_dynamics(robot, q, v, a)
    for forces in ({}, {"FL_FOOT": np.zeros(6), "HR_FOOT": pin.Force.Zero()}):
        for reference in REFERENCES:
            np.testing.assert_allclose(
                impl.inverse_dynamics(robot, q, v, a, forces=forces, reference=reference), base, atol=1e-12
            )
            np.testing.assert_allclose(
                impl.forward_dynamics(robot, q, v, tau, forces=forces, reference=reference),
                impl.forward_dynamics(robot, q, v, tau),
                atol=1e-9,
            )


@IMPLS
def test_the_three_references_describe_the_same_physical_force(impl: Any) -> None:
    """One push, described three ways: in the frame's axes (local: Rᵀf, Rᵀτ), with world axes at the frame's
    origin (local_world_aligned: f, τ), with world axes about the world origin (world: f, τ + p × f)."""
    robot = _robot("panda")
    rng = np.random.default_rng(26)
    q, v, a, _ = _state(robot, rng)
    frame = "panda_hand_tcp"
    data = robot.model.createData()
    pin.framesForwardKinematics(robot.model, data, q)
    oMf = data.oMf[robot.frame_id(frame)]
    R, p = oMf.rotation, oMf.translation
    f, m = 10 * rng.standard_normal(3), rng.standard_normal(3)
    described = {
        "local_world_aligned": np.r_[f, m],
        "local": np.r_[R.T @ f, R.T @ m],
        "world": np.r_[f, m + np.cross(p, f)],
    }
    taus = [
        impl.inverse_dynamics(robot, q, v, a, forces={frame: x}, reference=r) for r, x in described.items()
    ]
    for t in taus[1:]:
        np.testing.assert_allclose(t, taus[0], rtol=0, atol=1e-12)


@IMPLS
def test_the_weight_applied_at_the_centre_of_mass_cancels_gravity(impl: Any) -> None:
    """A free body held by an upward force m g at its centre of mass (world axes) does not accelerate, whatever
    its orientation and spin (the cube's frame is at its centre of mass, and its inertia is isotropic)."""
    robot = _robot("free_cube")
    rng = np.random.default_rng(27)
    weight = dyn.total_mass(robot) * 9.81
    for _ in range(3):
        q = robot.random_configuration(rng)
        v = np.r_[np.zeros(3), rng.standard_normal(3)]  # spinning in place
        lift = {"cube": np.r_[0.0, 0.0, weight, 0.0, 0.0, 0.0]}
        ddq = impl.forward_dynamics(robot, q, v, np.zeros(6), forces=lift, reference="local_world_aligned")
        np.testing.assert_allclose(ddq, 0.0, atol=1e-12)
        free = impl.forward_dynamics(robot, q, v, np.zeros(6))
        R = pin.Quaternion(q[3:]).matrix()
        np.testing.assert_allclose(
            R @ free[:3], [0.0, 0.0, -9.81], atol=1e-12
        )  # free fall, seen in the world


def test_simulate_reads_a_force_mapping_once() -> None:
    """The mapping is a snapshot taken at the start: changing it during the run changes nothing, in every
    reference (a callable is the way to vary forces in time)."""
    robot = cached_robot("free_cube")
    q0, v0 = robot.q0, np.array([0.1, 0.0, 0.0, 0.0, 0.3, 0.2])
    for reference in ("local", "world", "local_world_aligned"):
        forces = {"root_joint": np.array([0.0, 0.0, 5.0, 0.1, 0.0, 0.0])}
        before = dyn.simulate(
            robot, q0, v0, None, dt=1e-3, duration=0.05, forces=dict(forces), reference=reference
        )

        def mutate(
            t: float, q: np.ndarray, v: np.ndarray, forces: dict[str, np.ndarray] = forces
        ) -> np.ndarray:
            forces["root_joint"] *= 2.0  # in place: the snapshot must not share the array
            return np.zeros(6)

        during = dyn.simulate(
            robot, q0, v0, mutate, dt=1e-3, duration=0.05, forces=forces, reference=reference
        )
        np.testing.assert_array_equal(during.q, before.q)


def test_step_functions_pass_their_time_to_time_varying_forces() -> None:
    robot = cached_robot("free_cube")
    seen: list[float] = []

    def push(t: float, q: np.ndarray, v: np.ndarray) -> dict[str, np.ndarray]:
        seen.append(t)
        return {"root_joint": np.array([0.0, 0.0, t, 0.0, 0.0, 0.0])}

    zero = np.zeros(6)
    dyn.rk4(robot, robot.q0, zero, zero, dt=0.1, forces=push, t=2.0)
    assert seen == pytest.approx([2.0, 2.05, 2.05, 2.1])
    seen.clear()
    dyn.semi_implicit_euler(robot, robot.q0, zero, zero, dt=0.1, forces=push, t=3.0)
    assert seen == [3.0]
