"""Bad inputs to robokit.dynamics raise robokit's typed errors with a message that names the culprit, and a
failed call leaves nothing in robot.data that changes the result of the next one."""

from __future__ import annotations

import re
from collections.abc import Callable
from typing import Any

import numpy as np
import pinocchio as pin
import pytest
from conftest import cached_robot

import robokit
from robokit import dynamics as dyn
from robokit.errors import (
    DimensionError,
    FrameNotFound,
    InvalidArgument,
    InvalidConfiguration,
    NonFiniteInput,
    RobokitError,
    SingularMassMatrix,
    UnsupportedJoint,
)

ROBOTS = ["panda", "talos", "planar_double_pendulum", "free_cube"]


def _calls(robot: robokit.Robot) -> dict[str, tuple[Callable[..., object], tuple[str, ...]]]:
    """Every public function of the fast path, as f(q, v, x) with the arguments it reads."""
    return {
        "inverse_dynamics": (lambda q, v, x: dyn.inverse_dynamics(robot, q, v, x), ("q", "v", "a")),
        "forward_dynamics": (lambda q, v, x: dyn.forward_dynamics(robot, q, v, x), ("q", "v", "tau")),
        "mass_matrix": (lambda q, v, x: dyn.mass_matrix(robot, q), ("q",)),
        "mass_matrix_inverse": (lambda q, v, x: dyn.mass_matrix_inverse(robot, q), ("q",)),
        "nonlinear_effects": (lambda q, v, x: dyn.nonlinear_effects(robot, q, v), ("q", "v")),
        "gravity": (lambda q, v, x: dyn.gravity(robot, q), ("q",)),
        "coriolis_matrix": (lambda q, v, x: dyn.coriolis_matrix(robot, q, v), ("q", "v")),
        "kinetic_energy": (lambda q, v, x: dyn.kinetic_energy(robot, q, v), ("q", "v")),
        "potential_energy": (lambda q, v, x: dyn.potential_energy(robot, q), ("q",)),
        "mechanical_energy": (lambda q, v, x: dyn.mechanical_energy(robot, q, v), ("q", "v")),
        "center_of_mass": (lambda q, v, x: dyn.center_of_mass(robot, q), ("q",)),
        "inverse_dynamics_derivatives": (
            lambda q, v, x: dyn.inverse_dynamics_derivatives(robot, q, v, x),
            ("q", "v", "a"),
        ),
        "forward_dynamics_derivatives": (
            lambda q, v, x: dyn.forward_dynamics_derivatives(robot, q, v, x),
            ("q", "v", "tau"),
        ),
        "rk4": (lambda q, v, x: dyn.rk4(robot, q, v, x, dt=1e-3), ("q", "v", "tau")),
        "semi_implicit_euler": (
            lambda q, v, x: dyn.semi_implicit_euler(robot, q, v, x, dt=1e-3),
            ("q", "v", "tau"),
        ),
        "simulate": (
            lambda q, v, x: dyn.simulate(robot, q, v, x, dt=1e-3, duration=2e-3),
            ("q0", "v0", "controller (a constant torque)"),
        ),
    }


def _valid(robot: robokit.Robot) -> dict[str, np.ndarray]:
    return {"q": robot.q0.copy(), "v": np.full(robot.nv, 0.1), "x": np.full(robot.nv, 0.2)}


@pytest.mark.parametrize("name", ROBOTS)
def test_wrong_sizes_raise_dimension_error(name: str) -> None:
    robot = cached_robot(name)
    good = _valid(robot)
    for fn_name, (fn, args) in _calls(robot).items():
        for position, label in enumerate(args):
            key = ("q", "v", "x")[position]
            size = robot.nq if key == "q" else robot.nv
            for bad in (np.zeros(size - 1), np.zeros(size + 1), np.zeros((size, 1)), np.zeros(0)):
                inputs = {**good, key: bad}
                with pytest.raises(DimensionError) as err:
                    fn(inputs["q"], inputs["v"], inputs["x"])
                assert err.value.expected == (size,), fn_name
                assert err.value.received == bad.shape, fn_name
                assert str(err.value).startswith(label), (fn_name, str(err.value))
                assert f"expected shape ({size},)" in str(err.value)


@pytest.mark.parametrize("name", ROBOTS)
def test_non_finite_inputs_raise(name: str) -> None:
    robot = cached_robot(name)
    good = _valid(robot)
    for fn_name, (fn, args) in _calls(robot).items():
        for position, label in enumerate(args):
            key = ("q", "v", "x")[position]
            for index, value in ((0, np.nan), (-1, np.inf), (1, -np.inf)):
                bad = good[key].copy()
                bad[index] = value
                inputs = {**good, key: bad}
                with pytest.raises(
                    NonFiniteInput,
                    match=rf"^{re.escape(label)}: non-finite values at indices \[{index % bad.size}\]",
                ):
                    fn(inputs["q"], inputs["v"], inputs["x"])
            assert fn_name  # every function was exercised


@pytest.mark.parametrize(
    ("name", "block"),
    [("talos", slice(3, 7)), ("free_cube", slice(3, 7)), ("planar_double_pendulum", slice(0, 2))],
)
def test_unnormalised_quaternion_or_unit_complex_raises(name: str, block: slice) -> None:
    robot = cached_robot(name)
    good = _valid(robot)
    q = robot.q0.copy()
    q[block] *= 1.01
    for fn_name, (fn, args) in _calls(robot).items():
        with pytest.raises(InvalidConfiguration, match=rf"^{args[0]}: .*not normalised") as err:
            fn(q, good["v"], good["x"])
        assert not isinstance(err.value, NonFiniteInput), fn_name
    # within the tolerance (1e-8) is accepted
    q = robot.q0.copy()
    q[block] *= 1 + 1e-10
    assert np.isfinite(dyn.gravity(robot, q)).all()


def _force_calls(robot: robokit.Robot) -> dict[str, Callable[[Any, Any], object]]:
    q, v, x = robot.q0, np.zeros(robot.nv), np.zeros(robot.nv)
    return {
        "inverse_dynamics": lambda f, r: dyn.inverse_dynamics(robot, q, v, x, forces=f, reference=r),
        "forward_dynamics": lambda f, r: dyn.forward_dynamics(robot, q, v, x, forces=f, reference=r),
        "joint_forces": lambda f, r: dyn.joint_forces(robot, q, f, r),
        "rk4": lambda f, r: dyn.rk4(robot, q, v, x, dt=1e-3, forces=f, reference=r),
        "semi_implicit_euler": lambda f, r: dyn.semi_implicit_euler(
            robot, q, v, x, dt=1e-3, forces=f, reference=r
        ),
        "simulate": lambda f, r: dyn.simulate(
            robot, q, v, None, dt=1e-3, duration=2e-3, forces=f, reference=r
        ),
        "simulate_callable": lambda f, r: dyn.simulate(
            robot, q, v, None, dt=1e-3, duration=2e-3, forces=lambda t, q, v: f, reference=r
        ),
        "inverse_dynamics_derivatives": lambda f, r: dyn.inverse_dynamics_derivatives(
            robot, q, v, x, forces=f, reference=r
        ),
        "forward_dynamics_derivatives": lambda f, r: dyn.forward_dynamics_derivatives(
            robot, q, v, x, forces=f, reference=r
        ),
    }


@pytest.mark.parametrize("reference", ["local", "world", "local_world_aligned"])
def test_force_on_an_unknown_frame_raises_frame_not_found(reference: str) -> None:
    robot = cached_robot("panda")
    for fn_name, fn in _force_calls(robot).items():
        if "derivatives" in fn_name and reference != "local":
            continue  # refused earlier, for the reference (see test_dynamics_derivatives)
        with pytest.raises(FrameNotFound, match=r"unknown frame 'panda_hnad'.*panda_hand") as err:
            fn({"panda_hand": np.zeros(6), "panda_hnad": np.zeros(6)}, reference)
        assert isinstance(err.value, KeyError) and "panda_hand" in err.value.closest, fn_name
        with pytest.raises(FrameNotFound, match="unknown frame '999'"):
            fn({999: np.zeros(6)}, reference)
        with pytest.raises(FrameNotFound):
            fn({-1: np.zeros(6)}, reference)


@pytest.mark.parametrize(
    ("force", "error", "message"),
    [
        (
            np.zeros(5),
            DimensionError,
            r"forces\['panda_hand'\]: expected shape \(6,\), received shape \(5,\)",
        ),
        (np.zeros(7), DimensionError, r"received shape \(7,\)"),
        (np.zeros((6, 1)), DimensionError, r"received shape \(6, 1\)"),
        (np.zeros((2, 3)), DimensionError, r"received shape \(2, 3\)"),
        (3.0, DimensionError, r"received shape \(\)"),
        (
            np.r_[np.zeros(5), np.nan],
            NonFiniteInput,
            r"forces\['panda_hand'\]: non-finite values at indices \[5\]",
        ),
        (np.r_[np.inf, np.zeros(5)], NonFiniteInput, r"indices \[0\]"),
        ("push", InvalidArgument, r"forces\['panda_hand'\]: expected real numbers"),
        (np.ones(6, dtype=bool), InvalidArgument, r"expected real numbers"),
    ],
)
def test_bad_force_values_raise(force: Any, error: type[Exception], message: str) -> None:
    robot = cached_robot("panda")
    for fn in _force_calls(robot).values():
        with pytest.raises(error, match=message):
            fn({"panda_hand": force}, "local")


@pytest.mark.parametrize("forces", [[np.zeros(6)], np.zeros(6), pin.Force.Zero(), "panda_hand", 3.0])
def test_forces_that_are_not_a_mapping_raise(forces: Any) -> None:
    robot = cached_robot("panda")
    for fn_name, fn in _force_calls(robot).items():
        with pytest.raises(InvalidArgument, match="forces: expected a mapping"):
            fn(forces, "local")
        assert fn_name


@pytest.mark.parametrize("reference", ["global", "LOCAL", "", 3, None, pin.ReferenceFrame])
def test_bad_reference_raises(reference: Any) -> None:
    robot = cached_robot("panda")
    for fn_name, fn in _force_calls(robot).items():
        with pytest.raises(
            InvalidArgument, match="reference: expected one of 'local', 'world', 'local_world_aligned'"
        ):
            fn({"panda_hand": np.ones(6)}, reference)
        if fn_name != "joint_forces":  # a bad reference is an error without forces too
            with pytest.raises(InvalidArgument, match="reference: expected one of"):
                fn(None, reference)


@pytest.mark.parametrize(
    ("dt", "error", "message"),
    [
        (0.0, InvalidArgument, "dt: expected a positive number"),
        (-1e-3, InvalidArgument, "dt: expected a positive number"),
        (np.nan, NonFiniteInput, "dt: expected a finite number"),
        (np.inf, NonFiniteInput, "dt: expected a finite number"),
        ("1e-3", InvalidArgument, "dt: expected a real number, received str"),
        (True, InvalidArgument, "dt: expected a real number, received bool"),
        (None, InvalidArgument, "dt: expected a real number"),
    ],
)
def test_bad_time_step_raises(dt: Any, error: type[Exception], message: str) -> None:
    robot = cached_robot("free_cube")
    q, v = robot.q0, np.zeros(robot.nv)
    for fn in (
        lambda: dyn.simulate(robot, q, v, None, dt=dt, duration=0.01),
        lambda: dyn.rk4(robot, q, v, v, dt=dt),
        lambda: dyn.semi_implicit_euler(robot, q, v, v, dt=dt),
    ):
        with pytest.raises(error, match=message):
            fn()


@pytest.mark.parametrize(
    ("duration", "error"),
    [(0.0, InvalidArgument), (-1.0, InvalidArgument), (np.nan, NonFiniteInput), ("1", InvalidArgument)],
)
def test_bad_duration_raises(duration: Any, error: type[Exception]) -> None:
    robot = cached_robot("free_cube")
    with pytest.raises(error, match="duration: expected"):
        dyn.simulate(robot, robot.q0, np.zeros(6), None, dt=1e-3, duration=duration)


@pytest.mark.parametrize("integrator", ["euler", "RK4", "", None, 4, np.array(["rk4"])])
def test_bad_integrator_raises_and_lists_the_choices(integrator: Any) -> None:
    robot = cached_robot("free_cube")
    with pytest.raises(InvalidArgument, match=r"integrator: expected one of 'rk4', 'semi_implicit_euler'"):
        dyn.simulate(robot, robot.q0, np.zeros(6), None, dt=1e-3, duration=0.01, integrator=integrator)


def test_bad_controller_output_raises() -> None:
    robot = cached_robot("panda")
    q, v = robot.q0, np.zeros(robot.nv)
    with pytest.raises(
        DimensionError, match=r"controller output at t = 0 s: expected shape \(9,\), received shape \(7,\)"
    ):
        dyn.simulate(robot, q, v, lambda t, q, v: np.zeros(7), dt=1e-3, duration=0.01)
    # wrong only later: the message gives the time
    late = lambda t, q, v: np.zeros(9) if t < 4.5e-3 else np.zeros(3)  # noqa: E731
    with pytest.raises(DimensionError, match=r"controller output at t = 0.005 s"):
        dyn.simulate(robot, q, v, late, dt=1e-3, duration=0.01)
    with pytest.raises(
        NonFiniteInput, match=r"controller output at t = 0 s: non-finite values at indices \[2\]"
    ):
        dyn.simulate(
            robot, q, v, lambda t, q, v: np.r_[0.0, 0.0, np.nan, np.zeros(6)], dt=1e-3, duration=0.01
        )
    with pytest.raises(InvalidArgument, match="controller output at t = 0 s: expected real numbers"):
        dyn.simulate(robot, q, v, lambda t, q, v: "torque", dt=1e-3, duration=0.01)
    with pytest.raises(DimensionError, match=r"controller \(a constant torque\): expected shape \(9,\)"):
        dyn.simulate(robot, q, v, np.zeros(8), dt=1e-3, duration=0.01)


def test_bad_simulate_options_raise() -> None:
    robot = cached_robot("free_cube")
    q, v = robot.q0, np.zeros(6)
    with pytest.raises(InvalidArgument, match="forces: expected a mapping or a callable, received list"):
        dyn.simulate(robot, q, v, None, dt=1e-3, duration=0.01, forces=[np.zeros(6)])
    with pytest.raises(InvalidArgument, match="acceleration: expected f"):
        dyn.simulate(robot, q, v, None, dt=1e-3, duration=0.01, acceleration=np.zeros(6))
    with pytest.raises(InvalidArgument, match="not both"):
        dyn.simulate(
            robot,
            q,
            v,
            None,
            dt=1e-3,
            duration=0.01,
            forces={},
            acceleration=lambda t, q, v, tau: np.zeros(6),
        )
    with pytest.raises(InvalidConfiguration, match=r"^q0: .*not normalised"):
        dyn.simulate(robot, np.r_[q[:6], 2.0], v, None, dt=1e-3, duration=0.01)
    for integrator in ("rk4", "semi_implicit_euler"):  # an acceleration hook of the wrong size
        with pytest.raises(DimensionError, match="acceleration output at t = 0 s"):
            dyn.simulate(
                robot,
                q,
                v,
                None,
                dt=1e-3,
                duration=0.01,
                integrator=integrator,
                acceleration=lambda *_: np.zeros(1),
            )


def test_every_error_is_a_robokit_error_and_a_builtin_one() -> None:
    robot = cached_robot("panda")
    q = robot.q0
    cases: list[tuple[Callable[[], object], type[Exception]]] = [
        (lambda: dyn.mass_matrix(robot, q[:3]), ValueError),
        (lambda: dyn.gravity(robot, np.full(9, np.nan)), ValueError),
        (lambda: dyn.inverse_dynamics(robot, q, q, q, forces={"nope": np.zeros(6)}), KeyError),
        (lambda: dyn.simulate(robot, q, np.zeros(9), None, dt=0.0, duration=1.0), ValueError),
    ]
    for fn, builtin in cases:
        with pytest.raises(RobokitError) as err:
            fn()
        assert isinstance(err.value, builtin)


def test_failed_calls_do_not_corrupt_robot_data() -> None:
    """Between two identical valid calls, a series of calls that fail (some after Pinocchio has already run
    forward kinematics on robot.data) and of valid calls at other states: the results stay bit-identical, and
    equal to raw Pinocchio on a fresh Data."""
    robot = cached_robot("talos")
    model = robot.model
    rng = np.random.default_rng(51)
    q, v, a = robot.random_configuration(rng), rng.standard_normal(robot.nv), rng.standard_normal(robot.nv)
    forces = {
        "gripper_left_base_link": 10 * rng.standard_normal(6),
        "leg_right_6_link": 10 * rng.standard_normal(6),
    }

    def everything() -> list[np.ndarray]:
        out = [
            dyn.inverse_dynamics(robot, q, v, a),
            dyn.inverse_dynamics(robot, q, v, a, forces=forces, reference="world"),
            dyn.forward_dynamics(robot, q, v, a, forces=forces, reference="local_world_aligned"),
            dyn.mass_matrix(robot, q),
            dyn.mass_matrix_inverse(robot, q),
            dyn.coriolis_matrix(robot, q, v),
            dyn.center_of_mass(robot, q),
            np.array([dyn.mechanical_energy(robot, q, v)]),
            *dyn.forward_dynamics_derivatives(robot, q, v, a, forces=forces),
        ]
        return out

    before = everything()
    bad_q = q.copy()
    bad_q[5] = np.nan
    failing: list[Callable[[], object]] = [
        lambda: dyn.inverse_dynamics(
            robot, q, v, a, forces={**forces, "nope": np.zeros(6)}, reference="world"
        ),
        lambda: dyn.forward_dynamics(
            robot, q, v, a, forces={**forces, "leg_left_6_link": np.zeros(5)}, reference="world"
        ),
        lambda: dyn.mass_matrix(robot, bad_q),
        lambda: dyn.inverse_dynamics_derivatives(robot, q, v, a, forces=forces, reference="world"),
        lambda: dyn.simulate(robot, q, v, lambda t, q, v: np.zeros(3), dt=1e-3, duration=0.01),
        lambda: dyn.simulate(robot, q, v, None, dt=1e-3, duration=0.01, integrator="euler"),
    ]
    for fn in failing:
        with pytest.raises(RobokitError):
            fn()
        other = robot.random_configuration(rng)  # and valid calls at other states in between
        dyn.forward_dynamics(robot, other, v, a, forces=forces, reference="world")
        dyn.inverse_dynamics_derivatives(robot, other, v, a)
    dyn.simulate(robot, q, v, None, dt=1e-3, duration=3e-3, forces=forces, reference="world")
    after = everything()
    for x, y in zip(before, after, strict=True):
        np.testing.assert_array_equal(x, y)
    fresh = model.createData()
    np.testing.assert_array_equal(after[0], pin.rnea(model, fresh, q, v, a))
    np.testing.assert_array_equal(after[3], pin.crba(model, fresh, q))
    np.testing.assert_array_equal(after[6], pin.centerOfMass(model, fresh, q))


def _massless_tip() -> robokit.Robot:
    """Two joints about y; the second carries no body: its degree of freedom moves no mass, M(q) is singular."""
    model = pin.Model()
    j1 = model.addJoint(0, pin.JointModelRY(), pin.SE3.Identity(), "shoulder")
    model.appendBodyToJoint(
        j1, pin.Inertia.FromSphere(1.0, 0.1), pin.SE3(np.eye(3), np.array([0.0, 0.0, -0.5]))
    )
    model.addJoint(j1, pin.JointModelRY(), pin.SE3(np.eye(3), np.array([0.0, 0.0, -1.0])), "empty_elbow")
    return robokit.Robot(model, name="massless_tip")


def test_a_singular_mass_matrix_raises_naming_the_joint() -> None:
    robot = _massless_tip()
    q, zero = np.array([0.3, 0.2]), np.zeros(2)
    for call in (
        lambda: dyn.forward_dynamics(robot, q, zero, zero),
        lambda: dyn.mass_matrix_inverse(robot, q),
        lambda: dyn.forward_dynamics_derivatives(robot, q, zero, zero),
    ):
        with pytest.raises(SingularMassMatrix, match=r"joints \['empty_elbow'\] move no mass") as info:
            call()
        assert info.value.joints == ["empty_elbow"] and isinstance(info.value, ValueError)
    traj = dyn.simulate(robot, q, zero, None, dt=1e-3, duration=0.01)
    assert not traj.success and "singular" in traj.reason and np.isfinite(traj.q).all()
    robot.model.armature[1] = 0.01  # a rotor inertia makes M regular again
    assert np.isfinite(dyn.forward_dynamics(robot, q, zero, zero)).all()


def test_joint_forces_checks_its_configuration() -> None:
    robot = cached_robot("panda")
    forces = {"panda_hand": np.ones(6)}
    with pytest.raises(DimensionError):
        dyn.joint_forces(robot, np.zeros(3), forces, "world")
    with pytest.raises(NonFiniteInput):
        dyn.joint_forces(robot, np.full(robot.nq, np.nan), forces, "world")
    with pytest.raises(InvalidArgument):
        dyn.joint_forces(robot, ["a"] * robot.nq, forces, "world")


def test_mimic_joints_raise_unsupported_joint_where_pinocchio_lacks_them() -> None:
    panda = cached_robot("panda")
    model = pin.buildModelFromUrdf(str(panda.urdf_path), mimic=True)
    robot = robokit.Robot(model, name="panda_mimic")
    q, v = pin.neutral(model), np.ones(model.nv)
    assert dyn.inverse_dynamics(robot, q, v, v).shape == (model.nv,)  # RNEA supports them
    for call in (
        lambda: dyn.forward_dynamics(robot, q, v, v),
        lambda: dyn.mass_matrix_inverse(robot, q),
        lambda: dyn.kinetic_energy(robot, q, v),
        lambda: dyn.potential_energy(robot, q),
        lambda: dyn.forward_dynamics_derivatives(robot, q, v, v),
        lambda: dyn.rk4(robot, q, v, v, dt=1e-3),
        lambda: dyn.simulate(robot, q, v, None, dt=1e-3, duration=0.01),
    ):
        with pytest.raises(UnsupportedJoint, match="Mimic"):
            call()
