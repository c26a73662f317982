"""The planning scenes (robokit.planning.scenes): they load, their pairs are pyroboplan's rule, their geometry does
what the docstrings say, and problems() draws free, reproducible start/goal pairs that need more than one edge.

Offline and seeded; pyroboplan's own scene is checked where pyroboplan is installed (its missing case everywhere).
"""

from __future__ import annotations

import importlib.util
import math

import numpy as np
import pinocchio as pin
import pytest

from robokit import collision
from robokit.bench.peers import PeerUnavailable
from robokit.errors import InvalidArgument
from robokit.planning import scenes
from robokit.planning.space import ConfigurationSpace

HAS_PYROBOPLAN = importlib.util.find_spec("pyroboplan") is not None


@pytest.fixture(scope="module")
def panda() -> scenes.Scene:
    return scenes.panda_scene()


@pytest.fixture(scope="module")
def talos() -> scenes.Scene:
    return scenes.talos_arm_shelves()


@pytest.fixture(scope="module")
def wall() -> scenes.Scene:
    return scenes.free_flyer_wall()


def _free(scene: scenes.Scene, q: np.ndarray) -> bool:
    r = scene.robot
    return not pin.computeCollisions(r.model, r.data, r.collision_model, r.collision_data, q, True)


def _pair_names(scene: scenes.Scene) -> set[frozenset[str]]:
    return {frozenset(p) for p in collision.pair_names(scene.robot)}


def _check_pyroboplan_rule(scene: scenes.Scene, self_pairs: int) -> None:
    """SRDF self pairs + every robot geometry × every obstacle − base link × ground."""
    cmodel = scene.robot.collision_model
    robot_geoms = [g.name for g in cmodel.geometryObjects if g.name not in scene.obstacles]
    names = _pair_names(scene)
    env = {p for p in names if p & set(scene.obstacles)}
    expected = {frozenset((g, o)) for g in robot_geoms for o in scene.obstacles} - {
        frozenset(("panda_link0_0", "ground_plane"))
    }
    assert env == expected
    assert len(names - env) == self_pairs
    assert len(names) == self_pairs + len(robot_geoms) * len(scene.obstacles) - 1


# -- the Panda scenes ----------------------------------------------------------------------------------------


def test_panda_scene_has_pyroboplan_obstacles_and_pairs(panda: scenes.Scene) -> None:
    r = panda.robot
    assert panda.name == "panda" and r.nq == 7 and panda.bounds is None
    assert panda.obstacles == tuple(o.name for o in scenes.PANDA_OBSTACLES)
    assert collision.obstacle_names(r) == list(panda.obstacles)
    _check_pyroboplan_rule(panda, 44)
    assert len(r.collision_model.collisionPairs) == 128
    assert _free(panda, r.q0)
    # the ground box's top is at z = −0.001: the base link stands on it, and that pair is left out
    ground = r.collision_model.geometryObjects[r.collision_model.getGeometryId("ground_plane")]
    assert ground.placement.translation[2] + 0.15 == pytest.approx(-0.001)


def test_panda_fingers_can_be_kept() -> None:
    s = scenes.panda_scene(fingers=True)
    assert s.robot.nq == 9 and len(s.robot.collision_model.collisionPairs) == 128
    with pytest.raises(InvalidArgument):
        scenes.panda_scene(fingers=1)  # type: ignore[arg-type]


def test_the_obstacles_are_where_pyroboplan_puts_them(panda: scenes.Scene) -> None:
    """Sizes and centres of pyroboplan.models.panda.add_object_collisions (no inflation)."""
    cm = panda.robot.collision_model
    expected = {
        "ground_plane": ("Box", (2.0, 2.0, 0.3), (0.0, 0.0, -0.151)),
        "obstacle_sphere_1": ("Sphere", (0.2,), (0.0, 0.1, 1.1)),
        "obstacle_sphere_2": ("Sphere", (0.25,), (0.5, 0.5, 0.5)),
        "obstacle_box_1": ("Box", (0.25, 0.55, 0.55), (-0.5, 0.5, 0.7)),
        "obstacle_box_2": ("Box", (0.33, 0.33, 0.33), (-0.5, -0.5, 0.75)),
    }
    for name, (kind, size, centre) in expected.items():
        go = cm.geometryObjects[cm.getGeometryId(name)]
        assert type(go.geometry).__name__ == kind and go.parentJoint == 0
        measured = 2 * go.geometry.halfSide if kind == "Box" else [go.geometry.radius]
        np.testing.assert_allclose(measured, size)
        np.testing.assert_allclose(go.placement.translation, centre)
        np.testing.assert_allclose(go.placement.rotation, np.eye(3))


@pytest.mark.skipif(
    not HAS_PYROBOPLAN, reason="pyroboplan not installed (pip install --no-deps pyroboplan==1.3.1)"
)
def test_pyroboplan_scene_has_74_pairs() -> None:
    s = scenes.pyroboplan_panda_scene()
    assert s.name == "pyroboplan_panda" and s.robot.nq == 7
    assert "pyroboplan" in str(s.robot.urdf_path) and len(s.robot.collision_model.geometryObjects) == 16
    _check_pyroboplan_rule(s, 20)
    assert len(s.robot.collision_model.collisionPairs) == 74
    assert scenes.pyroboplan_panda_scene(fingers=True).robot.nq == 9


def test_pyroboplan_scene_without_pyroboplan_says_how_to_install(monkeypatch: pytest.MonkeyPatch) -> None:
    monkeypatch.setattr(importlib.util, "find_spec", lambda name, *a: None)
    with pytest.raises(PeerUnavailable) as info:
        scenes.pyroboplan_panda_scene()
    assert scenes.PYROBOPLAN_INSTALL in str(info.value) and isinstance(info.value, ImportError)


# -- Talos, the free-flyer, the plane ---------------------------------------------------------------------------


def test_talos_arm_is_the_left_arm_before_shelves(talos: scenes.Scene) -> None:
    r = talos.robot
    assert r.nq == 7 and tuple(r.joint_names[1:]) == scenes.TALOS_ARM
    assert {o for o in talos.obstacles} == {f"shelf_board_{k}" for k in range(3)} | {
        "shelf_side_left",
        "shelf_side_right",
    }
    assert _free(talos, r.q0)
    # no pair between two geometries of the locked body (one rigid piece: their distance never changes)
    cm = r.collision_model
    for p in cm.collisionPairs:
        a, b = cm.geometryObjects[p.first], cm.geometryObjects[p.second]
        assert a.parentJoint != b.parentJoint
    # the shelves are within the arm's reach: seeded configurations hit them
    rng = np.random.default_rng(3)
    space = ConfigurationSpace(r)
    shelf_hits = 0
    for _ in range(300):
        hits = collision.collisions(r, space.sample(rng))
        shelf_hits += any(set(h.geometries) & set(talos.obstacles) for h in hits)
    assert shelf_hits >= 5


def test_free_flyer_passes_the_hole_only_bar_first(wall: scenes.Scene) -> None:
    r = wall.robot
    assert r.nq == 7 and r.nv == 6 and wall.bounds is not None
    lo, hi = wall.bounds
    np.testing.assert_array_equal(lo[:3], scenes.FREE_FLYER_BOUNDS[0])
    assert np.isnan(lo[3:]).all() and np.isnan(hi[3:]).all()
    space = wall.space()
    np.testing.assert_array_equal(space.lower[:3], scenes.FREE_FLYER_BOUNDS[0])
    assert _free(wall, r.q0)
    through = np.array([0.0, 0.0, 0.0, 0.0, 0.0, 0.0, 1.0])  # the bar along x, across the hole
    assert _free(wall, through)
    for axis in ("y", "z"):  # the bar in the wall's plane: 0.5 m > the hole's side 0.3 m
        turned = np.concatenate([np.zeros(3), pin.Quaternion(pin.utils.rotate(axis, math.pi / 2)).coeffs()])
        assert not _free(wall, turned), axis
    # the diagonal of the hole is 0.42 m < 0.5 m too: the bar lying along it collides
    diagonal = pin.utils.rotate("x", math.pi / 4) @ pin.utils.rotate("z", math.pi / 2)
    assert not _free(wall, np.concatenate([np.zeros(3), pin.Quaternion(diagonal).coeffs()]))
    # tilted by 45° the bar crosses the 4 cm wall on a short piece: free at the hole's centre
    # straight through, bar first: the foot (0.12 m off the bar's axis) fits the 0.15 m half-hole
    a, b = through.copy(), through.copy()
    a[0], b[0] = -0.6, 0.6
    assert not collision.check_segment(r, a, b, 0.005).in_collision
    tilt = np.concatenate([np.zeros(3), pin.Quaternion(pin.utils.rotate("y", math.pi / 4)).coeffs()])
    assert _free(wall, tilt)
    b[1] = 0.2  # 5 cm off the hole's side: the bar hits the wall
    assert collision.check_segment(r, a, b, 0.005).in_collision
    # the wall reaches beyond the body from anywhere within the bounds: going round is impossible
    assert max(abs(v) for v in hi[1:3]) + scenes.FREE_FLYER_RADIUS + 0.05 < scenes.WALL_HALF_EXTENT
    signs = [(sx, sy, sz) for sx in (-1, 1) for sy in (-1, 1) for sz in (-1, 1)]
    bar = [[0.25 * sx, 0.03 * sy, 0.03 * sz] for sx, sy, sz in signs]
    foot = [[0.22 + 0.03 * sx, 0.045 + 0.075 * sy, 0.03 * sz] for sx, sy, sz in signs]
    assert np.linalg.norm(bar + foot, axis=1).max() == pytest.approx(scenes.FREE_FLYER_RADIUS)
    assert wall.space().weights[3:] == pytest.approx(3 * [scenes.FREE_FLYER_RADIUS])


def test_planar_scenes() -> None:
    disc = scenes.planar_scene()
    assert disc.robot.nq == 2 and disc.bounds is None and len(disc.obstacles) == 4
    np.testing.assert_array_equal(disc.space().lower, [0.0, 0.0])
    assert _free(disc, np.array([0.5, 0.55]))  # the gap
    assert not _free(disc, np.array([0.5, 0.3]))  # the lower wall
    assert not _free(disc, np.array([0.5 + 0.05 + 0.02, 0.3]))  # within the disc's radius of it
    bar = scenes.planar_scene(rotation=True)
    assert bar.robot.nq == 4 and bar.robot.nv == 3 and bar.bounds is not None
    assert _free(bar, np.array([0.5, 0.55, 1.0, 0.0]))  # lying along x in the gap
    assert not _free(bar, np.array([0.5, 0.55, 0.0, 1.0]))  # standing across it: 0.16 m > 0.1 m


def test_scene_by_name() -> None:
    assert scenes.scene("planar").name == "planar"
    with pytest.raises(InvalidArgument):
        scenes.scene("nope")
    assert set(scenes.SCENES) >= {
        "panda",
        "pyroboplan_panda",
        "talos_arm_shelves",
        "free_flyer_wall",
        "planar",
    }


# -- problems -------------------------------------------------------------------------------------------------


@pytest.mark.parametrize("name", ["panda", "free_flyer_wall", "planar", "planar_rotation"])
def test_problems_are_free_within_bounds_reproducible_and_not_trivial(
    name: str, panda: scenes.Scene, wall: scenes.Scene
) -> None:
    scene = {"panda": panda, "free_flyer_wall": wall}.get(name) or scenes.planar_scene(
        rotation=name == "planar_rotation"
    )
    n = 12
    p = scenes.problems(scene, n, 7)
    assert len(p) == n and p.starts.shape == p.goals.shape == (n, scene.nq) and len(p.seeds) == n
    assert not p.starts.flags.writeable and p.scene == scene.name and p.attempts >= 2 * n
    space = scene.space()
    for a, b in p:
        assert space.within_limits(a) and space.within_limits(b)
        assert _free(scene, a) and _free(scene, b)
        # the straight segment collides at the stated resolution (robokit's own sampled check agrees)
        assert collision.check_segment(scene.robot, a, b, p.resolution).in_collision
    again = scenes.problems(scene, n, np.random.default_rng(7))
    np.testing.assert_array_equal(p.starts, again.starts)
    np.testing.assert_array_equal(p.goals, again.goals)
    assert p.seeds == again.seeds
    other = scenes.problems(scene, n, 8)
    assert not np.array_equal(p.starts, other.starts)


def test_trivial_problems_may_be_kept() -> None:
    s = scenes.planar_scene()
    p = scenes.problems(s, 40, 1, trivial=True)
    free_segments = sum(not collision.check_segment(s.robot, a, b, p.resolution).in_collision for a, b in p)
    assert free_segments > 0
    hard = scenes.problems(s, 40, 1)  # the pairs joined by a free segment are drawn again
    assert hard.attempts > p.attempts


def test_problems_bad_inputs(panda: scenes.Scene) -> None:
    with pytest.raises(InvalidArgument):
        scenes.problems(panda, 0, 0)
    with pytest.raises(InvalidArgument):
        scenes.problems(panda, 2, 0, resolution=0.0)
    with pytest.raises(InvalidArgument):
        scenes.problems(panda, 2, 0, bounds=(np.zeros(7), np.ones(7)))  # a Scene brings its own
    with pytest.raises(InvalidArgument):
        scenes.problems("panda", 2, 0)  # type: ignore[arg-type]
    with pytest.raises(InvalidArgument, match="max_attempts"):
        scenes.problems(panda, 50, 0, max_attempts=10)
    # a Robot with bounds works like its Scene
    wall = scenes.free_flyer_wall()
    a = scenes.problems(wall, 3, 5)
    b = scenes.problems(wall.robot, 3, 5, bounds=wall.bounds)
    np.testing.assert_array_equal(a.starts, b.starts)
