"""Planning scenes of §6.4 and their seeded problems: a robot whose collision model holds the obstacles.

Each scene is one function returning a :class:`Scene` (frozen: the :class:`~robokit.Robot` with its obstacles
and collision pairs, the position bounds a free-flyer or planar joint needs, a name and a sentence), so that
tests, examples, the tour and ``robokit bench planning`` plan on the same worlds without a network:

- :func:`panda_scene`            the Panda (example-robot-data) among the five obstacles of pyroboplan's example
  scene — a ground box 2 × 2 × 0.3 m under the base, two spheres and two boxes around the arm —, its fingers
  locked (7 DoF, the arm's joint space), the collision pairs set as pyroboplan sets them (below);
- :func:`pyroboplan_panda_scene` the same obstacles on pyroboplan's own Panda model (its URDF and SRDF, read from
  the installed ``pyroboplan`` package): the scene of the benchmark, 74 collision pairs;
- :func:`talos_arm_shelves`      the left arm of Talos (every other joint locked at its reference posture) in
  front of a shelf unit of three boards;
- :func:`free_flyer_wall`        an L-shaped body on a free-flyer (SE(3): 6 DoF, a quaternion) and a wall with a
  square hole narrower than the L is long: it passes only with its long bar through the hole;
- :func:`planar_scene`           a 2-D scene for samplers, pictures and fast tests: a disc on two prismatic
  joints (C = [0, 1]², the workspace of the disc's centre) or a bar on a planar joint (SE(2), with bounds),
  among four boxes, one pair of them leaving a narrow gap (the notes' Figure 6.7).

Collision pairs (§6.2). C_obs is a union over the pairs of ``collision_model.collisionPairs``. The Panda
scenes pair like pyroboplan's ``add_object_collisions``: the SRDF's self-collision pairs and every robot
geometry with every obstacle, except the base link with the ground it stands on. That includes the pairs of
the base link (on the universe, like the obstacles) with the four other obstacles, which never change and are
free: :func:`robokit.collision.add_obstacle` would leave them out (both on joint 0), so they are set here with
:func:`robokit.collision.set_collision_pairs` to keep pyroboplan's count (20 self pairs + 54 = 74 on its model).
Talos keeps the SRDF's self pairs between geometries on different joints of the reduced model (the locked body
is one rigid piece: its internal pairs never change) and its arm with the shelves.

:func:`problems` draws seeded start/goal pairs on a scene: both within the bounds and collision-free, and not
joined by a free straight segment (a sample of the geodesic between them collides, checked with raw Pinocchio
at :data:`PROBLEM_RESOLUTION`), so that no problem is solved by its first edge.
"""

from __future__ import annotations

import importlib.util
import math
import os
from collections.abc import Sequence
from dataclasses import dataclass, field
from typing import TYPE_CHECKING, Any, NamedTuple

import coal
import numpy as np
import pinocchio as pin

from robokit import _validate
from robokit.collision.obstacles import add_obstacle, obstacle_names
from robokit.collision.pairs import self_collision_pairs, set_collision_pairs
from robokit.collision.shapes import box, cylinder, sphere
from robokit.errors import InvalidArgument
from robokit.robot import PANDA_FINGERS, Robot, load

if TYPE_CHECKING:
    from robokit.planning.space import ConfigurationSpace

__all__ = [
    "PANDA_FINGERS",
    "PANDA_OBSTACLES",
    "PROBLEM_RESOLUTION",
    "PYROBOPLAN_INSTALL",
    "SCENES",
    "TALOS_ARM",
    "Obstacle",
    "Problem",
    "Scene",
    "free_flyer_wall",
    "panda_scene",
    "planar_scene",
    "problems",
    "pyroboplan_panda_scene",
    "scene",
    "talos_arm_shelves",
]

#: How to install the peer whose model :func:`pyroboplan_panda_scene` reads (its metadata pins Pinocchio 4.0;
#: its code runs on 4.1, hence ``--no-deps``).
PYROBOPLAN_INSTALL = "pip install --no-deps pyroboplan==1.3.1"
#: The Panda's finger joints, locked by the Panda scenes (at the SRDF's reference posture).
#: The joints of Talos's left arm: the only ones :func:`talos_arm_shelves` keeps.
TALOS_ARM = tuple(f"arm_left_{i}_joint" for i in range(1, 8))
#: Resolution of the straight-segment test of :func:`problems` [rad, or m and rad mixed for a free-flyer:
#: the norm of pin.difference].
PROBLEM_RESOLUTION = 0.01


class Obstacle(NamedTuple):
    """An obstacle fixed to the world: a Coal shape at a world placement, with its viewer colour."""

    name: str
    shape: coal.CollisionGeometry
    placement: pin.SE3
    color: tuple[float, float, float, float]


def _at(x: float, y: float, z: float) -> pin.SE3:
    return pin.SE3(np.eye(3), np.array([x, y, z], dtype=float))


#: pyroboplan's example obstacles (``pyroboplan.models.panda.add_object_collisions``, no inflation): sizes [m]
#: and centres in the world [m].
PANDA_OBSTACLES: tuple[Obstacle, ...] = (
    Obstacle("ground_plane", box(2.0, 2.0, 0.3), _at(0.0, 0.0, -0.151), (0.5, 0.5, 0.5, 0.5)),
    Obstacle("obstacle_sphere_1", sphere(0.2), _at(0.0, 0.1, 1.1), (0.0, 1.0, 0.0, 0.5)),
    Obstacle("obstacle_sphere_2", sphere(0.25), _at(0.5, 0.5, 0.5), (1.0, 1.0, 0.0, 0.5)),
    Obstacle("obstacle_box_1", box(0.25, 0.55, 0.55), _at(-0.5, 0.5, 0.7), (1.0, 0.0, 0.0, 0.5)),
    Obstacle("obstacle_box_2", box(0.33, 0.33, 0.33), _at(-0.5, -0.5, 0.75), (0.0, 0.0, 1.0, 0.5)),
)


@dataclass(frozen=True, eq=False)
class Scene:
    """A planning scene: a robot whose collision model holds the obstacles and the pairs to test.

    Attributes:
        name: the scene's name (``"panda"``, ``"talos_arm_shelves"``, ...).
        robot: the robot (its ``collision_model`` holds the obstacles, :func:`robokit.collision.obstacle_names`
            lists them); shared, not copied: planners read it, adding obstacles changes the scene.
        description: one sentence on what the scene is.
        bounds: ``None`` (the model's joint limits are the C-space box), or (lower, upper) arrays (nq,) for
            :class:`~robokit.planning.space.ConfigurationSpace` (``bounds=``): the position bounds of a
            free-flyer or planar joint; NaN entries keep the model's limit (the quaternion and (cos θ, sin θ)
            coordinates are not bounded).
        obstacles: the names of the obstacles, in the order they were added.
        weights: ``None`` (unit weights), or the (nv,) tangent weights of the metric that :meth:`space` uses by
            default (the free-flyer's rotation weighted by its body's radius: a turn of θ moves no point of the
            body by more than r θ).
    """

    name: str
    robot: Robot
    description: str
    bounds: tuple[np.ndarray, np.ndarray] | None = None
    obstacles: tuple[str, ...] = field(default=())
    weights: tuple[float, ...] | None = None

    def __post_init__(self) -> None:
        if self.bounds is not None:
            nq = self.robot.nq
            lower = np.array(self.bounds[0], dtype=float).reshape(nq)
            upper = np.array(self.bounds[1], dtype=float).reshape(nq)
            lower.setflags(write=False)
            upper.setflags(write=False)
            object.__setattr__(self, "bounds", (lower, upper))
        if not self.obstacles:
            object.__setattr__(self, "obstacles", tuple(obstacle_names(self.robot)))

    @property
    def nq(self) -> int:
        return self.robot.nq

    def space(self, **options: Any) -> ConfigurationSpace:
        """The :class:`~robokit.planning.space.ConfigurationSpace` of the scene: its bounds and weights;
        ``options``: ``weights=`` (replacing the scene's), ``margin=``."""
        from robokit.planning.space import ConfigurationSpace

        options.setdefault("weights", self.weights)
        return ConfigurationSpace(self.robot, bounds=self.bounds, **options)


def _add(robot: Robot, obstacles: Sequence[Obstacle]) -> None:
    for o in obstacles:
        add_obstacle(robot, o.name, o.shape, o.placement, color=o.color)


def _pyroboplan_pairs(robot: Robot, self_pairs: Sequence[tuple[int, int]]) -> None:
    """The pairs of pyroboplan's example: the SRDF's self pairs, every robot geometry × every obstacle, except
    the base link and the ground plane it stands on."""
    cmodel = robot.collision_model
    obstacles = {cmodel.getGeometryId(name) for name in obstacle_names(robot)}
    ground, base = cmodel.getGeometryId("ground_plane"), "panda_link0"
    pairs = set(self_pairs)
    for g in range(cmodel.ngeoms):
        if g in obstacles:
            continue
        on_base = cmodel.geometryObjects[g].name.startswith(base)
        for o in obstacles:
            if not (o == ground and on_base):
                pairs.add((min(g, o), max(g, o)))
    set_collision_pairs(robot, sorted(pairs))


def _panda(robot: Robot, name: str, description: str) -> Scene:
    self_pairs = [(p.first, p.second) for p in robot.collision_model.collisionPairs]  # the SRDF's
    _add(robot, PANDA_OBSTACLES)
    _pyroboplan_pairs(robot, self_pairs)
    return Scene(name, robot, description)


def _fingers(fingers: Any) -> list[str]:
    return [] if _validate.flag(fingers, "fingers") else list(PANDA_FINGERS)


def panda_scene(*, fingers: bool = False) -> Scene:
    """The Panda of ``robokit.load("panda")`` (example-robot-data) among pyroboplan's five obstacles.

    Args:
        fingers: keep the two finger joints (9 DoF); by default they are locked at the SRDF's reference
            posture and the scene plans in the arm's 7-D joint space (as VAMP's and OMPL's Panda problems do).

    The pairs: the SRDF's 44 self pairs (fingers locked or not) and the 17 robot geometries × 5 obstacles minus
    base–ground (84): 128 pairs.
    """
    robot = load("panda", locked_joints=_fingers(fingers))
    return _panda(
        robot,
        "panda",
        f"Panda (example-robot-data, {robot.nq} DoF) among pyroboplan's five obstacles (ground box, two spheres, "
        "two boxes)",
    )


def _pyroboplan_models() -> str:
    """The folder of pyroboplan's example models, found without importing pyroboplan."""
    from robokit.bench.peers import PeerUnavailable

    try:
        spec = importlib.util.find_spec("pyroboplan")
    except (ImportError, ValueError):
        spec = None
    if spec is None or not spec.submodule_search_locations:
        raise PeerUnavailable(f"pyroboplan is not installed; {PYROBOPLAN_INSTALL} to compare")
    folder = os.path.join(next(iter(spec.submodule_search_locations)), "models")
    if not os.path.isfile(os.path.join(folder, "panda_description", "urdf", "panda.urdf")):
        raise PeerUnavailable(f"pyroboplan has no panda_description in {folder}; {PYROBOPLAN_INSTALL}")
    return folder


def pyroboplan_panda_scene(*, fingers: bool = False) -> Scene:
    """pyroboplan's example scene: its Panda model (``pyroboplan/models/panda_description``: urdf/panda.urdf,
    srdf/panda.srdf, one mesh per link) and the same five obstacles; 74 collision pairs (20 self pairs after
    the SRDF, 11 geometries × 5 obstacles − base–ground = 54).

    Args:
        fingers: as :func:`panda_scene` (locked by default: 7 DoF).

    Raises:
        PeerUnavailable: pyroboplan is not installed (the message gives :data:`PYROBOPLAN_INSTALL`).
    """
    folder = _pyroboplan_models()
    root = os.path.join(folder, "panda_description")
    robot = load(
        os.path.join(root, "urdf", "panda.urdf"),
        srdf=os.path.join(root, "srdf", "panda.srdf"),
        package_dirs=[folder],
        locked_joints=_fingers(fingers),
    )
    robot.name = "pyroboplan_panda"
    return _panda(
        robot,
        "pyroboplan_panda",
        f"pyroboplan 1.3.1's example scene: its Panda model ({robot.nq} DoF) and its five obstacles",
    )


#: The shelf unit of :func:`talos_arm_shelves`: board size (depth x, width y, thickness z) [m], the centre of
#: the unit in the world [m], the heights of the three boards [m], side panels' height [m].
SHELF_BOARD = (0.3, 0.6, 0.02)
SHELF_CENTRE = (0.55, 0.4)
SHELF_HEIGHTS = (-0.3, 0.05, 0.4)
SHELF_SIDE_HEIGHT = 0.9


def talos_arm_shelves() -> Scene:
    """The left arm of Talos (``robokit.load("talos")``, fixed base, every joint but ``arm_left_1..7`` locked
    at the reference posture: 7 DoF) in front of a shelf unit: three boards (:data:`SHELF_BOARD`) at the heights
    :data:`SHELF_HEIGHTS`, between two side panels, centred at :data:`SHELF_CENTRE` (x, y) in front of the left
    shoulder (which is at about (0, 0.16, 0.30)), within the arm's reach.

    Pairs: the SRDF's self pairs between geometries on different joints of the reduced model (the locked body
    is one rigid piece on the universe) and every arm geometry with every shelf part.
    """
    full = load("talos", free_flyer=False)
    locked = [n for n in full.joint_names[1:] if n not in TALOS_ARM]
    robot = load("talos", free_flyer=False, locked_joints=locked)
    set_collision_pairs(robot, self_collision_pairs(robot))
    d, w, t = SHELF_BOARD
    cx, cy = SHELF_CENTRE
    wood = (0.6, 0.45, 0.3, 0.8)
    parts = [
        Obstacle(f"shelf_board_{k}", box(d, w, t), _at(cx, cy, z), wood) for k, z in enumerate(SHELF_HEIGHTS)
    ]
    zc = 0.5 * (SHELF_HEIGHTS[0] + SHELF_HEIGHTS[-1])
    for side, y in (("right", cy - 0.5 * w - 0.5 * t), ("left", cy + 0.5 * w + 0.5 * t)):
        parts.append(Obstacle(f"shelf_side_{side}", box(d, t, SHELF_SIDE_HEIGHT), _at(cx, y, zc), wood))
    _add(robot, parts)
    robot.name = "talos_arm_shelves"
    return Scene(
        "talos_arm_shelves",
        robot,
        "Talos's left arm (7 DoF, the rest locked) in front of a shelf unit of three boards and two side panels",
    )


#: The L-shaped body of :func:`free_flyer_wall`: the bar (length, side) and the foot (length, side) [m].
FREE_FLYER_BAR = (0.5, 0.06)
FREE_FLYER_FOOT = (0.15, 0.06)
#: The wall: side of the square hole, thickness, half-extent [m]; the position bounds of the body's origin [m].
WALL_HOLE = 0.3
WALL_THICKNESS = 0.04
WALL_HALF_EXTENT = 1.5
FREE_FLYER_BOUNDS = ((-1.0, -0.75, -0.75), (1.0, 0.75, 0.75))
#: The largest distance of a point of the L from the joint's origin [m] (a corner of the foot).
FREE_FLYER_RADIUS = math.sqrt(
    (0.5 * FREE_FLYER_BAR[0]) ** 2
    + (FREE_FLYER_FOOT[0] - 0.5 * FREE_FLYER_BAR[1]) ** 2
    + (0.5 * FREE_FLYER_FOOT[1]) ** 2
)


def free_flyer_wall() -> Scene:
    """An L-shaped body on a free-flyer joint (q = (x, y, z, quaternion): SE(3), nq = 7, nv = 6) and a wall in
    the plane x = 0 with a square hole of side :data:`WALL_HOLE` at its centre.

    The L: a bar of :data:`FREE_FLYER_BAR` along its x axis (centred on the joint) and a foot of
    :data:`FREE_FLYER_FOOT` along y at its +x end. The bar (0.5 m) is longer than the hole's side and
    its diagonal (0.42 m): it cannot pass lying in the wall's plane, only bar first, moving roughly along its
    own axis through the hole (the wall is thin, 4 cm: a tilted bar crosses it on a short piece; the foot
    reaches 0.12 m from the bar's axis and fits the 0.15 m half-hole). The wall (four boxes around the hole)
    extends to ±:data:`WALL_HALF_EXTENT`, beyond the reach of a body whose origin stays within
    :data:`FREE_FLYER_BOUNDS`: going round it is impossible. The bounds are both the model's translation limits
    and the scene's ``bounds`` (the quaternion is not bounded). The scene's metric weights the rotation by the body's radius r = :data:`FREE_FLYER_RADIUS`
    (no point of the body is farther from the joint's origin), so that d(q₁, q₂) bounds the motion of its
    points to first order.
    """
    model = pin.Model()
    model.name = "free_flyer_wall"
    jid = model.addJoint(0, pin.JointModelFreeFlyer(), pin.SE3.Identity(), "body")
    model.appendBodyToJoint(jid, pin.Inertia.FromBox(1.0, 0.4, 0.2, 0.06), pin.SE3.Identity())
    jframe = model.addJointFrame(jid, 0)
    fid = model.addBodyFrame("body_link", jid, pin.SE3.Identity(), jframe)
    lo, hi = (np.array(b, dtype=float) for b in FREE_FLYER_BOUNDS)
    model.lowerPositionLimit[:3] = lo
    model.upperPositionLimit[:3] = hi
    bar_l, bar_s = FREE_FLYER_BAR
    foot_l, foot_s = FREE_FLYER_FOOT
    parts = [
        ("body_bar", box(bar_l, bar_s, bar_s), _at(0.0, 0.0, 0.0)),
        ("body_foot", box(foot_s, foot_l, foot_s), _at(0.5 * (bar_l - foot_s), 0.5 * (foot_l - bar_s), 0.0)),
    ]
    cmodel, vmodel = pin.GeometryModel(), pin.GeometryModel()
    for name, shape, M in parts:
        for gm in (cmodel, vmodel):
            go = pin.GeometryObject(name, jid, fid, M, shape)
            go.meshColor = np.array([0.2, 0.55, 0.9, 1.0])
            gm.addGeometryObject(go)
    q0 = np.array([-0.6, 0.0, 0.0, 0.0, 0.0, 0.0, 1.0])
    robot = Robot(model, cmodel, vmodel, name="free_flyer_wall", q0=q0)
    h, t, W = 0.5 * WALL_HOLE, WALL_THICKNESS, WALL_HALF_EXTENT
    grey = (0.7, 0.7, 0.7, 0.6)
    span = W - h  # the boxes above/below span the width; the side ones fill between them
    wall = [
        Obstacle("wall_top", box(t, 2 * W, span), _at(0.0, 0.0, h + 0.5 * span), grey),
        Obstacle("wall_bottom", box(t, 2 * W, span), _at(0.0, 0.0, -h - 0.5 * span), grey),
        Obstacle("wall_left", box(t, span, 2 * h), _at(0.0, h + 0.5 * span, 0.0), grey),
        Obstacle("wall_right", box(t, span, 2 * h), _at(0.0, -h - 0.5 * span, 0.0), grey),
    ]
    _add(robot, wall)
    nan = np.full(4, np.nan)
    return Scene(
        "free_flyer_wall",
        robot,
        f"an L-shaped body (SE(3)) through a {WALL_HOLE} m square hole in a wall",
        bounds=(np.concatenate([lo, nan]), np.concatenate([hi, nan])),
        weights=(1.0, 1.0, 1.0, *(3 * (FREE_FLYER_RADIUS,))),
    )


#: The boxes of :func:`planar_scene`: (centre x, centre y, width, height) [m] in the unit square; the first two
#: leave a gap of 0.1 m at x = 0.5 between y = 0.5 and 0.6.
PLANAR_BOXES = (
    (0.5, 0.25, 0.1, 0.5),
    (0.5, 0.8, 0.1, 0.4),
    (0.2, 0.7, 0.2, 0.1),
    (0.8, 0.3, 0.15, 0.15),
)
#: The disc's radius and the bar's (length, width) [m] of :func:`planar_scene`.
PLANAR_DISC = 0.03
PLANAR_BAR = (0.16, 0.04)


def planar_scene(*, rotation: bool = False) -> Scene:
    """A 2-D scene in the unit square [0, 1]² (the plane z = 0) with the boxes :data:`PLANAR_BOXES` (0.1 m tall).

    Args:
        rotation: ``False`` (default): a disc of radius :data:`PLANAR_DISC` on two prismatic joints ``x`` and
            ``y`` with limits [0, 1] — C is the square, C_obs the boxes grown by the radius; ``True``: a bar of
            :data:`PLANAR_BAR` on a planar joint (q = (x, y, cos θ, sin θ): SE(2), nq = 4, nv = 3), with the
            position bounds [0, 1]² as the model's limits and the scene's ``bounds``.
    """
    rotation = _validate.flag(rotation, "rotation")
    model = pin.Model()
    model.name = "planar_scene"
    inertia = pin.Inertia.FromCylinder(0.1, PLANAR_DISC, 0.02)
    if rotation:
        jid = model.addJoint(0, pin.JointModelPlanar(), pin.SE3.Identity(), "planar")
        model.lowerPositionLimit[:2] = 0.0
        model.upperPositionLimit[:2] = 1.0
        shape: coal.CollisionGeometry = box(PLANAR_BAR[0], PLANAR_BAR[1], 0.02)
        q0 = np.array([0.1, 0.1, 1.0, 0.0])
    else:
        jx = model.addJoint(
            0,
            pin.JointModelPX(),
            pin.SE3.Identity(),
            "x",
            np.array([10.0]),
            np.array([1.0]),
            np.array([0.0]),
            np.array([1.0]),
        )
        model.appendBodyToJoint(jx, pin.Inertia.Zero(), pin.SE3.Identity())
        jid = model.addJoint(
            jx,
            pin.JointModelPY(),
            pin.SE3.Identity(),
            "y",
            np.array([10.0]),
            np.array([1.0]),
            np.array([0.0]),
            np.array([1.0]),
        )
        shape = cylinder(PLANAR_DISC, 0.02)
        q0 = np.array([0.1, 0.1])
    model.appendBodyToJoint(jid, inertia, pin.SE3.Identity())
    jframe = model.addJointFrame(jid, 0)
    fid = model.addBodyFrame("body_link", jid, pin.SE3.Identity(), jframe)
    cmodel, vmodel = pin.GeometryModel(), pin.GeometryModel()
    for gm in (cmodel, vmodel):
        go = pin.GeometryObject("body", jid, fid, pin.SE3.Identity(), shape)
        go.meshColor = np.array([0.2, 0.55, 0.9, 1.0])
        gm.addGeometryObject(go)
    robot = Robot(model, cmodel, vmodel, name="planar_scene", q0=q0)
    _add(
        robot,
        [
            Obstacle(f"box_{k}", box(w, h, 0.1), _at(x, y, 0.0), (0.85, 0.3, 0.25, 0.7))
            for k, (x, y, w, h) in enumerate(PLANAR_BOXES)
        ],
    )
    bounds = None
    what = "a disc on two prismatic joints (C = [0, 1]²)"
    if rotation:
        nan = np.full(2, np.nan)
        bounds = (np.concatenate([np.zeros(2), nan]), np.concatenate([np.ones(2), nan]))
        what = "a bar on a planar joint (SE(2), x, y in [0, 1])"
    return Scene(
        "planar_rotation" if rotation else "planar", robot, f"{what} among four boxes", bounds=bounds
    )


#: The scenes by name (the Panda scene of pyroboplan's package only when it is installed).
SCENES = {
    "panda": panda_scene,
    "pyroboplan_panda": pyroboplan_panda_scene,
    "talos_arm_shelves": talos_arm_shelves,
    "free_flyer_wall": free_flyer_wall,
    "planar": planar_scene,
}


def scene(name: str) -> Scene:
    """The scene ``name`` (a key of :data:`SCENES`), built afresh.

    Raises:
        InvalidArgument: an unknown name (the message lists them). PeerUnavailable: ``"pyroboplan_panda"``
        without pyroboplan.
    """
    return SCENES[_validate.choice(name, tuple(SCENES), "scene")]()


# -- problems ------------------------------------------------------------------------------------------------


@dataclass(frozen=True, eq=False)
class Problem:
    """Seeded start/goal pairs on a scene: ``starts`` and ``goals`` (n, nq), read-only, both within the bounds and
    collision-free, and ``seeds`` (n,): one seed per problem for the planners' ``rng``."""

    scene: str
    starts: np.ndarray
    goals: np.ndarray
    seeds: tuple[int, ...]
    attempts: int  #: configurations drawn to find them
    resolution: float  #: of the straight-segment test [rad]

    def __len__(self) -> int:
        return len(self.seeds)

    def __iter__(self) -> Any:
        return iter(zip(self.starts, self.goals, strict=True))


def _segment_collides(robot: Robot, q1: np.ndarray, q2: np.ndarray, resolution: float) -> bool:
    """Raw sampled check of the geodesic q1 → q2: some sample at steps ≤ ``resolution`` collides."""
    model, data, cmodel, cdata = robot.model, robot.data, robot.collision_model, robot.collision_data
    n = max(1, math.ceil(float(np.linalg.norm(pin.difference(model, q1, q2))) / resolution))
    for k in range(1, n):
        if pin.computeCollisions(model, data, cmodel, cdata, pin.interpolate(model, q1, q2, k / n), True):
            return True
    return False


def problems(
    scene_or_robot: Scene | Robot,
    n: int,
    rng: Any,
    *,
    bounds: tuple[Any, Any] | None = None,
    trivial: bool = False,
    resolution: float = PROBLEM_RESOLUTION,
    max_attempts: int | None = None,
) -> Problem:
    """``n`` seeded planning problems on a scene: start/goal pairs drawn uniformly on the manifold within the
    bounds (:meth:`ConfigurationSpace.sample <robokit.planning.space.ConfigurationSpace.sample>`), each kept
    when both are collision-free (raw ``pin.computeCollisions`` on the scene's pairs) and — unless ``trivial``
    — the straight segment between them (the geodesic ``pin.interpolate``) is *not* free: one of its samples at
    steps ≤ ``resolution`` collides. A colliding sample proves that the segment is not free, so every problem
    needs more than one edge; the converse is not checked (a segment free at this resolution may still graze
    an obstacle: such pairs are dropped, never kept as "hard").

    Args:
        scene_or_robot: a :class:`Scene` (its bounds) or a Robot (its joint limits, or ``bounds``).
        n: number of problems (≥ 1).
        rng: a seed or a numpy Generator: the same seed gives the same problems.
        bounds: with a Robot, the ``bounds`` of its ConfigurationSpace (a Scene brings its own).
        trivial: keep pairs joined by a free straight segment too.
        resolution: of the straight-segment test [rad] (> 0).
        max_attempts: configurations drawn at most (default 1000 n + 1000); fewer problems are not returned:
            running out raises InvalidArgument (the scene is nearly all in collision).

    Returns:
        A :class:`Problem`, with one planner seed per problem drawn from the same generator.
    """
    from robokit.planning.space import ConfigurationSpace

    if isinstance(scene_or_robot, Scene):
        if bounds is not None:
            raise InvalidArgument("bounds: a Scene brings its own bounds; pass bounds with a Robot only")
        robot, name, bounds = scene_or_robot.robot, scene_or_robot.name, scene_or_robot.bounds
    elif isinstance(scene_or_robot, Robot):
        robot, name = scene_or_robot, scene_or_robot.name
    else:
        raise InvalidArgument(
            f"scene_or_robot: expected a planning Scene or a robokit.Robot, received {type(scene_or_robot).__name__}"
        )
    n = _validate.integer(n, "n", minimum=1)
    trivial = _validate.flag(trivial, "trivial")
    resolution = _validate.scalar(resolution, "resolution [rad]", positive=True)
    budget = (
        1000 * n + 1000
        if max_attempts is None
        else _validate.integer(max_attempts, "max_attempts", minimum=2)
    )
    gen = (
        rng
        if isinstance(rng, np.random.Generator)
        else np.random.default_rng(_validate.integer(rng, "rng", minimum=0))
    )
    space = ConfigurationSpace(robot, bounds=bounds)
    model, data, cmodel, cdata = robot.model, robot.data, robot.collision_model, robot.collision_data

    def free() -> np.ndarray | None:
        q = space.sample(gen)
        return None if pin.computeCollisions(model, data, cmodel, cdata, q, True) else q

    starts: list[np.ndarray] = []
    goals: list[np.ndarray] = []
    attempts = 0
    start: np.ndarray | None = None
    while len(starts) < n:
        if attempts >= budget:
            raise InvalidArgument(
                f"problems: only {len(starts)} of {n} problems found on {name!r} in {attempts} draws "
                "(max_attempts): the scene is nearly all in collision"
            )
        attempts += 1
        q = free()
        if q is None:
            continue
        if start is None:
            start = q
            continue
        if trivial or _segment_collides(robot, start, q, resolution):
            starts.append(start)
            goals.append(q)
        start = None  # a pair joined by a free segment is dropped whole: the pairs kept are independent
    S, G = np.array(starts), np.array(goals)
    S.setflags(write=False)
    G.setflags(write=False)
    seeds = tuple(int(s) for s in gen.integers(0, 2**31 - 1, size=n))
    return Problem(name, S, G, seeds, attempts, resolution)
