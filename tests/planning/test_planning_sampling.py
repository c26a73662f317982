"""robokit.planning.sampling (§6.4.2): uniform, Halton/Sobol, and the samplers near C_obs on a 2-D scene."""

from __future__ import annotations

import math

import coal
import numpy as np
import pinocchio as pin
import pytest
from scipy.stats import qmc

import robokit
from robokit import collision
from robokit.errors import InvalidArgument
from robokit.planning import sampling
from robokit.planning.space import ConfigurationSpace

RADIUS = 0.2


def disc_space() -> ConfigurationSpace:
    """A disc of radius 0.2 m translating in the plane (PX, PY in [0, 10] m) among four boxes and a post."""
    model = pin.Model()
    model.name = "disc"
    kw = {"max_effort": np.ones(1), "max_velocity": np.ones(1), "min_config": np.zeros(1)}
    jx = model.addJoint(0, pin.JointModelPX(), pin.SE3.Identity(), "x", max_config=np.full(1, 10.0), **kw)
    jy = model.addJoint(jx, pin.JointModelPY(), pin.SE3.Identity(), "y", max_config=np.full(1, 10.0), **kw)
    model.appendBodyToJoint(jy, pin.Inertia.FromSphere(1.0, RADIUS), pin.SE3.Identity())
    frame = model.addBodyFrame("disc_link", jy, pin.SE3.Identity(), model.addJointFrame(jy))
    cmodel = pin.GeometryModel()
    cmodel.addGeometryObject(pin.GeometryObject("disc", jy, frame, pin.SE3.Identity(), coal.Sphere(RADIUS)))
    robot = robokit.Robot(model, cmodel, cmodel.copy())
    # a block, a wall at x ∈ [6, 6.6] with a 0.6 m door at y ∈ [4.6, 5.2] (C_free's passage: 0.2 m wide), a shelf
    boxes = [
        ((3.0, 3.0), (1.0, 2.0)),
        ((6.3, 2.3), (0.3, 2.3)),
        ((6.3, 7.6), (0.3, 2.4)),
        ((3.0, 8.5), (1.5, 0.4)),
    ]
    for k, (c, h) in enumerate(boxes):
        M = pin.SE3(np.eye(3), np.array([c[0], c[1], 0.0]))
        collision.add_obstacle(robot, f"box{k}", coal.Box(2 * h[0], 2 * h[1], 1.0), M)
    collision.add_obstacle(
        robot, "post", coal.Cylinder(0.4, 1.0), pin.SE3(np.eye(3), np.array([8.5, 2.0, 0.0]))
    )
    return ConfigurationSpace(robot)


def mixed_space() -> ConfigurationSpace:
    model = pin.Model()
    for k, joint in enumerate([pin.JointModelFreeFlyer(), pin.JointModelRUBZ(), pin.JointModelSpherical()]):
        model.addJoint(model.njoints - 1, joint, pin.SE3.Identity(), f"j{k}")
    robot = robokit.Robot(model)
    return ConfigurationSpace(robot, bounds=(-np.ones(robot.nq), np.ones(robot.nq)))


def box_space(n: int = 4) -> ConfigurationSpace:
    return ConfigurationSpace(robokit.serial_chain(n))


@pytest.fixture(scope="module")
def disc() -> ConfigurationSpace:
    return disc_space()


def clearance(space: ConfigurationSpace, Q: np.ndarray) -> np.ndarray:
    return np.array([collision.distance_to_collision(space.robot, q).distance for q in Q])


# -- the unfiltered samplers --------------------------------------------------------------------------------------------
@pytest.mark.parametrize("name", ["uniform", "halton", "sobol"])
def test_unfiltered_samplers_are_reproducible_bounded_and_unit(name: str) -> None:
    f = getattr(sampling, name)
    space = mixed_space()
    Q = f(space, 300, 7)
    assert Q.shape == (300, space.nq)
    np.testing.assert_array_equal(Q, f(space, 300, np.random.default_rng(7)))
    assert not np.array_equal(Q, f(space, 300, 8))
    assert np.all(space.lower <= Q) and np.all(space.upper >= Q)
    assert all(pin.isNormalized(space.model, q, 1e-12) for q in Q)
    assert f(space, 0, 0).shape == (0, space.nq)


@pytest.mark.parametrize("name", ["halton", "sobol"])
def test_low_discrepancy_beats_uniform_on_a_box(name: str) -> None:
    space = box_space(4)
    lo, span = space.lower, space.upper - space.lower

    def disc_of(Q: np.ndarray) -> float:
        return float(qmc.discrepancy((Q - lo) / span))

    f = getattr(sampling, name)
    low = np.mean([disc_of(f(space, 256, s)) for s in range(4)])
    uni = np.mean([disc_of(sampling.uniform(space, 256, s)) for s in range(4)])
    assert low < 0.5 * uni


def test_quasi_random_rotations_and_angles_are_spread() -> None:
    space = mixed_space()
    Q = sampling.sobol(space, 1024, 0)
    for i in space._quats:  # the Shoemake map of a low-discrepancy set: E[R] ≈ 0, both quaternion signs
        R = np.array([pin.Quaternion(x).matrix() for x in Q[:, i : i + 4]])
        assert np.abs(R.mean(axis=0)).max() < 0.05
    i = space._circles[0]
    assert abs(Q[:, i].mean()) < 0.02 and abs(Q[:, i + 1].mean()) < 0.02


# -- the samplers near C_obs ---------------------------------------------------------------------------------------------
def test_samplers_near_obstacles_return_free_points_closer_to_c_obs(disc: ConfigurationSpace) -> None:
    U = sampling.uniform(disc, 600, 1)
    free_uniform = U[[disc.is_valid(q) for q in U]]
    base = clearance(disc, free_uniform).mean()
    runs = {
        "gaussian": sampling.gaussian(disc, 150, 2, sigma=0.3),
        "bridge_test": sampling.bridge_test(disc, 40, 3, sigma=1.0),
        "obstacle_based": sampling.obstacle_based(disc, 150, 4, step=0.5),
    }
    for name, Q in runs.items():
        assert Q.shape[1] == 2 and Q.shape[0] > 0, name
        assert all(disc.is_valid(q) for q in Q), name
        c = clearance(disc, Q)
        ratio = {"gaussian": 0.3, "bridge_test": 0.6, "obstacle_based": 0.1}[name]
        assert c.min() > 0.0 and c.mean() < ratio * base, (name, c.mean(), base)
    assert runs["gaussian"].shape[0] == 150 and runs["obstacle_based"].shape[0] == 150
    # OBPRM's points are within its tolerance (step / 16) of C_obs along the walk (a disc: 1-Lipschitz)
    assert clearance(disc, runs["obstacle_based"]).max() <= 0.5 / 16 + 1e-9


def test_collision_aware_samplers_are_reproducible_and_stop_at_their_budget(disc: ConfigurationSpace) -> None:
    a = sampling.gaussian(disc, 20, 5, sigma=0.3)
    np.testing.assert_array_equal(a, sampling.gaussian(disc, 20, 5, sigma=0.3))
    before = disc.checks
    few = sampling.gaussian(disc, 100, 5, sigma=0.3, max_attempts=10)
    assert few.shape[0] <= 10 and disc.checks - before <= 20  # two checks per attempt at most
    assert sampling.bridge_test(disc, 10, 0, sigma=0.5, max_attempts=0).shape == (0, 2)
    assert sampling.obstacle_based(disc, 100, 0, step=0.5, max_attempts=5).shape[0] <= 5


def test_partner_offsets_have_the_drawn_metric_length() -> None:
    robot = robokit.serial_chain(3)
    space = ConfigurationSpace(robot, weights=np.array([0.5, 1.0, 3.0]))
    rng = np.random.default_rng(0)
    d = [np.linalg.norm(space.weights * sampling._offset(space, rng, 0.7)) for _ in range(100)]
    np.testing.assert_allclose(d, 0.7, rtol=1e-12)


def test_bad_arguments(disc: ConfigurationSpace) -> None:
    with pytest.raises(InvalidArgument):
        sampling.uniform(disc.robot, 5, 0)  # type: ignore[arg-type]
    with pytest.raises(InvalidArgument):
        sampling.halton(disc, -1, 0)
    with pytest.raises(InvalidArgument):
        sampling.sobol(disc, 4, "seed")  # type: ignore[arg-type]
    with pytest.raises(InvalidArgument):
        sampling.uniform(disc, 4, True)  # type: ignore[arg-type]
    with pytest.raises(InvalidArgument):
        sampling.gaussian(disc, 4, 0, sigma=0.0)
    with pytest.raises(InvalidArgument):
        sampling.bridge_test(disc, 4, 0, sigma=1.0, max_attempts=-1)
    with pytest.raises(InvalidArgument):
        sampling.obstacle_based(disc, 4, 0, step=-0.1)
    with pytest.raises(InvalidArgument):
        sampling.obstacle_based(disc, 4, 0, step=0.1, max_steps=0)


def test_sampler_figure_draws_every_sampler(disc: ConfigurationSpace, tmp_path) -> None:  # type: ignore[no-untyped-def]
    samples = {
        "uniform": sampling.uniform(disc, 100, 0),
        "gaussian": sampling.gaussian(disc, 50, 0, sigma=0.3),
    }
    path = tmp_path / "samplers.png"
    fig = sampling.sampler_figure(disc, samples, path=str(path))
    assert path.stat().st_size > 1000
    axes = fig.axes
    assert len(axes) == 2 and axes[1].get_title() == f"gaussian ({samples['gaussian'].shape[0]})"
    assert len(axes[0].patches) == 5  # four boxes and the post
    with pytest.raises(InvalidArgument):
        sampling.sampler_figure(disc, {})
    assert math.isfinite(disc.lower[0])
