"""Analytical derivatives of RNEA and ABA (robokit.dynamics.derivatives) against central finite differences
on the manifold, ∂f/∂q · δ ≈ (f(q ⊕ εδ) − f(q ⊖ εδ)) / 2ε, with and without forces fixed in their frames.

Measured error (worst over the states below), relative to 1 + max|f| + max|∂f|: ≤ 5e-10 for every model and
every block (the largest on serial_chain_7 and solo12, whose M is ill-conditioned: ‖∂q̈/∂q‖ ≈ 5e4 there).
The tolerance is 5e-9 on that scale.
"""

from __future__ import annotations

import functools
from collections.abc import Callable

import numpy as np
import pinocchio as pin
import pytest
from conftest import DYNAMICS_ROBOTS, dynamics_robot

import robokit
from robokit import dynamics as dyn
from robokit.errors import InvalidArgument

ROBOTS = DYNAMICS_ROBOTS
EPS = 1e-6
RTOL = 5e-9


_robot = dynamics_robot


def _state(robot: robokit.Robot, rng: np.random.Generator) -> tuple[np.ndarray, ...]:
    return (robot.random_configuration(rng), *(rng.standard_normal(robot.nv) for _ in range(3)))


def _local_forces(robot: robokit.Robot, rng: np.random.Generator) -> dict[str | int, np.ndarray]:
    """Two forces fixed in their frames: on the last frame (by name) and on a random one (by index)."""
    other = int(rng.integers(1, robot.model.nframes))
    return {robot.frame_names[-1]: 10 * rng.standard_normal(6), other: 10 * rng.standard_normal(6)}


def _fd(
    f: Callable[[np.ndarray], np.ndarray], x: np.ndarray, plus: Callable[..., np.ndarray], n: int
) -> np.ndarray:
    """Central differences of f at x along the n unit tangent directions, x ⊕ δ = plus(x, δ)."""
    return np.column_stack([(f(plus(x, EPS * e)) - f(plus(x, -EPS * e))) / (2 * EPS) for e in np.eye(n)])


def _check(analytic: np.ndarray, numeric: np.ndarray, value: np.ndarray, label: str) -> None:
    assert analytic.shape == numeric.shape
    scale = 1.0 + np.abs(value).max() + np.abs(numeric).max()
    err = np.abs(analytic - numeric).max()
    assert err <= RTOL * scale, f"{label}: |analytic − finite differences| = {err:.2e}, scale {scale:.2e}"


def _n_samples(robot: robokit.Robot) -> int:
    return 1 if robot.nv > 30 else 2


def _fd_blocks(
    robot: robokit.Robot, f: Callable[..., np.ndarray], q: np.ndarray, v: np.ndarray, x: np.ndarray
) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
    """Central differences of f(q, v, x) along q (on the manifold), v and x."""
    model = robot.model
    return (
        _fd(lambda y: f(y, v, x), q, lambda y, d: pin.integrate(model, y, d), robot.nv),
        _fd(lambda y: f(q, y, x), v, np.add, robot.nv),
        _fd(lambda y: f(q, v, y), x, np.add, robot.nv),
    )


@pytest.mark.parametrize("with_forces", [False, True], ids=["no_forces", "local_forces"])
@pytest.mark.parametrize("name", ROBOTS)
def test_inverse_dynamics_derivatives_match_finite_differences(name: str, with_forces: bool) -> None:
    robot = _robot(name)
    rng = np.random.default_rng(11)
    for _ in range(_n_samples(robot)):
        q, v, a, _tau = _state(robot, rng)
        forces = _local_forces(robot, rng) if with_forces else None
        rnea = functools.partial(dyn.inverse_dynamics, robot, forces=forces)
        analytic = dyn.inverse_dynamics_derivatives(robot, q, v, a, forces=forces)
        tau = rnea(q, v, a)
        for label, x, y in zip(
            ("dτ/dq", "dτ/dv", "dτ/da"), analytic, _fd_blocks(robot, rnea, q, v, a), strict=True
        ):
            _check(x, y, tau, label)
        M = dyn.mass_matrix(robot, q)
        np.testing.assert_allclose(analytic[2], M, rtol=0, atol=1e-14 * (1 + np.abs(M).max()))  # ∂τ/∂q̈ = M


@pytest.mark.parametrize("with_forces", [False, True], ids=["no_forces", "local_forces"])
@pytest.mark.parametrize("name", ROBOTS)
def test_forward_dynamics_derivatives_match_finite_differences(name: str, with_forces: bool) -> None:
    robot = _robot(name)
    rng = np.random.default_rng(12)
    for _ in range(_n_samples(robot)):
        q, v, _a, tau = _state(robot, rng)
        forces = _local_forces(robot, rng) if with_forces else None
        aba = functools.partial(dyn.forward_dynamics, robot, forces=forces)
        analytic = dyn.forward_dynamics_derivatives(robot, q, v, tau, forces=forces)
        ddq = aba(q, v, tau)
        for label, x, y in zip(
            ("dq̈/dq", "dq̈/dv", "dq̈/dτ"), analytic, _fd_blocks(robot, aba, q, v, tau), strict=True
        ):
            _check(x, y, ddq, label)
        Minv = dyn.mass_matrix_inverse(robot, q)
        np.testing.assert_allclose(
            analytic[2], Minv, rtol=0, atol=1e-12 * (1 + np.abs(Minv).max())
        )  # ∂q̈/∂τ = M⁻¹


@pytest.mark.parametrize("name", ["panda", "solo12", "planar_double_pendulum", "free_cube"])
def test_forward_derivatives_are_minus_m_inverse_times_inverse_derivatives(name: str) -> None:
    """Differentiating RNEA(q, q̇, ABA(q, q̇, τ)) = τ: ∂q̈/∂(q, q̇) = −M⁻¹ ∂τ/∂(q, q̇) at q̈ = ABA(q, q̇, τ)."""
    robot = _robot(name)
    rng = np.random.default_rng(13)
    q, v, _a, tau = _state(robot, rng)
    forces = _local_forces(robot, rng)
    ddq = dyn.forward_dynamics(robot, q, v, tau, forces=forces)
    dtau_dq, dtau_dv, M = dyn.inverse_dynamics_derivatives(robot, q, v, ddq, forces=forces)
    ddq_dq, ddq_dv, Minv = dyn.forward_dynamics_derivatives(robot, q, v, tau, forces=forces)
    for fwd, inv in ((ddq_dq, dtau_dq), (ddq_dv, dtau_dv)):
        expected = -np.linalg.solve(M, inv)
        np.testing.assert_allclose(fwd, expected, rtol=0, atol=1e-9 * (1 + np.abs(expected).max()))
    np.testing.assert_allclose(Minv @ M, np.eye(robot.nv), atol=1e-10)


@pytest.mark.parametrize("reference", ["world", "local_world_aligned", pin.ReferenceFrame.WORLD])
def test_world_referenced_forces_are_refused(reference: object) -> None:
    """The local expression of a world-fixed force depends on q, which the analytical derivatives ignore."""
    robot = _robot("panda")
    q, v, a, tau = _state(robot, np.random.default_rng(14))
    forces = {"panda_hand": np.ones(6)}
    with pytest.raises(InvalidArgument, match="reference='local'"):
        dyn.inverse_dynamics_derivatives(robot, q, v, a, forces=forces, reference=reference)
    with pytest.raises(InvalidArgument, match="reference='local'"):
        dyn.forward_dynamics_derivatives(robot, q, v, tau, forces=forces, reference=reference)
    # "local" is accepted, by name or as a pin.ReferenceFrame, and gives the same result
    by_name = dyn.inverse_dynamics_derivatives(robot, q, v, a, forces=forces, reference="local")
    by_enum = dyn.inverse_dynamics_derivatives(
        robot, q, v, a, forces=forces, reference=pin.ReferenceFrame.LOCAL
    )
    for x, y in zip(by_name, by_enum, strict=True):
        np.testing.assert_array_equal(x, y)


@pytest.mark.parametrize("which", ["inverse", "forward"])
def test_returned_arrays_are_independent_copies(which: str) -> None:
    """Pinocchio returns views on data.dtau_dq, data.M, data.ddq_dq, data.Minv...; robokit copies them, so a
    second call (or any algorithm writing into robot.data) leaves a first result unchanged."""
    robot = _robot("panda")
    rng = np.random.default_rng(15)
    fn = dyn.inverse_dynamics_derivatives if which == "inverse" else dyn.forward_dynamics_derivatives
    q1, v1, x1, _ = _state(robot, rng)
    q2, v2, x2, _ = _state(robot, rng)
    first = fn(robot, q1, v1, x1)
    saved = [x.copy() for x in first]
    second = fn(robot, q2, v2, x2)
    dyn.mass_matrix(robot, q2)  # writes data.M
    dyn.mass_matrix_inverse(robot, q2)  # writes data.Minv
    for before, after, other in zip(saved, first, second, strict=True):
        np.testing.assert_array_equal(after, before)
        assert not np.shares_memory(after, other)
        assert not np.allclose(after, other)  # the two states do differ
    first[0][:] = 0.0  # writing into a result does not change what the next call returns
    again = fn(robot, q1, v1, x1)
    np.testing.assert_array_equal(again[0], saved[0])
