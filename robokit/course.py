"""The course map: every section of the notes → the code, tests, benchmark and example that cover it.

This table is data: ``robokit map`` prints it, the tests check it (every section of the notes is present,
every registered function exists and is exercised by one of the listed test files), and the tour and README
read it. Sections that later issues will bring are ``planned``.
"""

from __future__ import annotations

import importlib
from collections.abc import Callable
from dataclasses import dataclass, field, replace
from typing import Any

#: The numbered entries of the notes' table of contents, from 2.2 to 8, with their titles.
SECTIONS: tuple[tuple[str, str], ...] = (
    ("2.2", "Points, frames and transformations"),
    ("2.2.1", "Position of a point in space"),
    ("2.2.2", "Position and orientation of a body in space"),
    ("2.2.3", "Rotation matrices"),
    ("2.3", "Rotation representations"),
    ("2.3.1", "Euler angles"),
    ("2.3.2", "Axis-angle and quaternions"),
    ("2.4", "Angular velocity of rotation matrices"),
    ("2.5", "Exponential and logarithm map"),
    ("2.6", "Rigid Body Transformations"),
    ("2.6.1", "Definition"),
    ("2.6.2", "Homogeneous transformations"),
    ("2.6.3", "Linear and angular velocities"),
    ("3", "Forward Kinematics"),
    ("3.1", "Articulations and joint speed"),
    ("3.1.1", "Joint types and degrees of freedom"),
    ("3.1.2", "Joint speed"),
    ("3.2", "Direct geometry"),
    ("3.2.1", "Transformation matrix"),
    ("3.2.2", "Kinematic Jacobian"),
    ("4", "Inverse Kinematics"),
    ("4.1", "Optimization problem and resolution"),
    ("4.2", "Trajectory tracking"),
    ("4.3", "Exploiting the redundancy of solutions"),
    ("4.3.1", "Relaxed approach"),
    ("4.3.2", "Strict approach"),
    ("5", "Direct and Inverse Dynamics"),
    ("5.1", "Physical equations"),
    ("5.2", "Contact forces"),
    ("5.3", "Soft contact"),
    ("5.4", "Rigid bilateral contacts"),
    ("5.4.1", "Optimization problem"),
    ("5.4.2", "Solution using the KKT conditions"),
    ("5.4.3", "Sparse Cholesky factorization"),
    ("5.4.4", "The maximum dissipation principle"),
    ("5.5", "Rigid unilateral contacts"),
    ("5.5.1", "Unilateral contact as a Nonlinear Complementarity Problem"),
    ("5.5.2", "Relaxed contact problem"),
    ("5.6", "Inverse dynamics"),
    ("6", "Motion Planning"),
    ("6.1", "Configuration space"),
    ("6.1.1", "Definitions"),
    ("6.1.2", "Joints"),
    ("6.1.3", "Examples"),
    ("6.2", "Obstacles and collisions"),
    ("6.2.1", "Representations and modelisation"),
    ("6.2.2", "Example: translation without rotation of a rigid body"),
    ("6.3", "Motion planning algorithms"),
    ("6.3.1", "Algorithm paradigms"),
    ("6.3.2", "Combinatorial planning"),
    ("6.3.3", "Trajectory optimization (local planning)"),
    ("6.4", "Sampling-based motion planning (probabilistic planning)"),
    ("6.4.1", "Principle"),
    ("6.4.2", "Sampling"),
    ("6.4.3", "Collision detection"),
    ("6.4.4", "Probabilistic roadmap"),
    ("6.4.5", "Tree"),
    ("7", "Collision Detection"),
    ("7.1", "The broad phase"),
    ("7.1.1", "Bounding volumes"),
    ("7.1.2", "Example of bounding volumes"),
    ("7.1.3", "Dynamic tree representation"),
    ("7.1.4", "Sweep and Prune algorithm"),
    ("7.2", "The narrow phase"),
    ("7.2.1", "Introduction"),
    ("7.2.2", "Minkowski-based algorithms"),
    ("7.2.3", "Frank-Wolfe algorithm"),
    ("7.2.4", "GJK algorithm"),
    ("8", "Optimal Control"),
)


@dataclass(frozen=True)
class Coverage:
    """What covers one section: dotted names of functions, test files, benchmark topic, example scripts."""

    fast: tuple[str, ...] = ()
    textbook: tuple[str, ...] = ()
    tests: tuple[str, ...] = ()
    benchmark: tuple[str, ...] = ()
    example: tuple[str, ...] = ()
    planned: str = ""  #: for planned sections: what will bring them
    #: for done sections without a textbook twin where the reader would expect one: why none is needed
    no_textbook: str = ""


@dataclass(frozen=True)
class Entry:
    section: str
    title: str
    status: str  #: "done" or "planned"
    coverage: Coverage = field(default_factory=Coverage)

    def record(self) -> dict[str, object]:
        c = self.coverage
        return {
            "section": self.section,
            "title": self.title,
            "status": self.status,
            "fast": list(c.fast),
            "textbook": list(c.textbook),
            "tests": list(c.tests),
            "benchmark": list(c.benchmark),
            "example": list(c.example),
            "no_textbook": c.no_textbook,
        }


_SP, _TS = "robokit.spatial.", "robokit.textbook.spatial."
_KI, _TK = "robokit.kinematics.", "robokit.textbook.kinematics."
_EX2, _EX3 = "examples/ch2_position_orientation", "examples/ch3_forward_kinematics"


def _pairs(fast: str, textbook: str, *names: str) -> tuple[tuple[str, ...], tuple[str, ...]]:
    return tuple(fast + n for n in names), tuple(textbook + n for n in names)


def _spatial(*names: str, tests: tuple[str, ...], example: str, extra_fast: tuple[str, ...] = ()) -> Coverage:
    fast, textbook = _pairs(_SP, _TS, *names)
    return Coverage(fast + extra_fast, textbook, tests, ("spatial",), (f"{_EX2}/{example}",))


def _kinematics(
    *names: str, tests: tuple[str, ...], example: str, extra_fast: tuple[str, ...] = ()
) -> Coverage:
    fast, textbook = _pairs(_KI, _TK, *names)
    return Coverage(fast + extra_fast, textbook, tests, ("kinematics",), (f"{_EX3}/{example}",))


_T_ROT = (
    "tests/spatial/test_spatial_rotations.py",
    "tests/spatial/test_spatial_cross.py",
    "tests/test_validate.py",
)
_T_REP = (
    "tests/spatial/test_spatial_rotations.py",
    "tests/spatial/test_spatial_cross.py",
    "tests/spatial/test_spatial_errors.py",
)
_T_EXP = ("tests/spatial/test_spatial_exp_log.py", "tests/spatial/test_spatial_cross.py")
_T_SE3 = ("tests/spatial/test_spatial_homogeneous.py", "tests/spatial/test_spatial_cross.py")
_T_FK = ("tests/kinematics/test_kinematics_forward.py", "tests/kinematics/test_kinematics_tree.py")
_T_JNT = ("tests/kinematics/test_kinematics_joints.py",)
_T_JAC = ("tests/kinematics/test_kinematics_jacobian.py",)


def _with(c: Coverage, **more: tuple[str, ...]) -> Coverage:
    """``c`` with more names, tests, benchmarks or examples appended (a section served by two chapters)."""
    changes: dict[str, Any] = {k: (*getattr(c, k), *v) for k, v in more.items()}
    return replace(c, **changes)


def _chapter(package: str, topic: str, examples: str) -> Callable[..., Coverage]:
    """The Coverage builder of one chapter: ``robokit.<package>.`` names, ``robokit.textbook.<package>.``
    twins, benchmark ``topic``, examples in ``examples/``."""

    def cover(
        fast: tuple[str, ...],
        textbook: tuple[str, ...],
        *,
        tests: tuple[str, ...],
        example: str,
        no_textbook: str = "",
    ) -> Coverage:
        return Coverage(
            tuple(f"robokit.{package}.{n}" for n in fast),
            tuple(f"robokit.textbook.{package}.{n}" for n in textbook),
            tests,
            (topic,),
            (f"{examples}/{example}",),
            no_textbook=no_textbook,
        )

    return cover


_collision = _chapter("collision", "collision", "examples/ch7_collision_detection")
_T_ROBOT = ("tests/collision/test_collision_robot.py", "tests/collision/test_collision_segment.py")
_T_SHAPES = ("tests/collision/test_collision_shapes.py",)
_T_BV = ("tests/collision/test_collision_bounding_volumes.py",)
_T_BROAD = ("tests/collision/test_collision_broad_phase.py",)
#: §7.1.1–7.1.2 have no textbook twin, and this is why.
_BV_IS_TEXTBOOK = (
    "no textbook twin is needed: robokit.collision.bounding_volumes is itself plain numpy on the textbook "
    "support function h_A(d) of robokit.textbook.collision.support (AABB = [−h_A(−eₖ), h_A(eₖ)] on each "
    "axis, OBB the same along PCA axes, sphere from the vertices or the primitive's closed form; only "
    "ConvexHullBV's overlap test calls Coal's GJK), so a second copy would repeat it line for line"
)
#: §6.2–6.2.1 have no textbook twin, and this is why.
_OBSTACLES_ARE_DATA = (
    "no textbook twin is needed: obstacles and the robot's collision model are data (Coal shapes on "
    "Pinocchio's GeometryModel, placed by forward kinematics), and the two algorithms that q ∈ C_obs runs "
    "on them have their numpy twins under §7 (broad phase: sweep_and_prune; narrow phase: gjk)"
)
_T_NARROW = (
    "tests/collision/test_collision_narrow_phase.py",
    "tests/collision/test_collision_textbook_narrow.py",
)


_planning = _chapter("planning", "planning", "examples/ch6_motion_planning")
_control = _chapter("control", "control", "examples/ch8_optimal_control")
_T_OCP = (
    "tests/control/test_solvers.py",
    "tests/control/test_derivatives.py",
    "tests/control/test_textbook_control.py",
    "tests/control/test_inputs.py",
)
_T_OC = (
    *_T_OCP,
    "tests/control/test_lqr.py",
    "tests/control/test_mpc.py",
    "tests/control/test_box_qp.py",
    "tests/control/test_solver_classes.py",
)
_T_SPACE = ("tests/planning/test_planning_space.py", "tests/planning/test_planning_neighbors.py")
_T_SAMPLERS = ("tests/planning/test_planning_sampling.py",)
_T_EDGES = ("tests/planning/test_planning_edges.py", "tests/collision/test_collision_certified.py")
_T_PLAN = ("tests/planning/test_planning_plan.py", "tests/planning/test_planning_textbook.py")
_T_PRM = ("tests/planning/test_planning_prm.py", "tests/planning/test_planning_textbook.py")
_T_RRT = (
    "tests/planning/test_planning_rrt.py",
    "tests/planning/test_planning_shortcut.py",
    "tests/planning/test_planning_timing.py",
    "tests/planning/test_planning_textbook.py",
)
_T_PLANE = ("tests/planning/test_planning_combinatorial.py",)
_PLANE = ("c_obstacle", "vertical_decomposition", "plan_cells", "visibility_graph", "shortest_path")
#: §6.1's configuration space has no textbook twin, and this is why.
_SPACE_IS_PINOCCHIO = (
    "no textbook twin is needed: the configuration space is Pinocchio's Lie-group operations on the model "
    "(difference, integrate, interpolate; the metric ‖W (q₂ ⊖ q₁)‖ on them), which the textbook planners of "
    "robokit.textbook.planning call the same way, sampling joint by joint inside their own loops"
)
#: §6.4.2's samplers have no textbook twin, and this is why.
_SAMPLERS_ARE_NUMPY = (
    "no textbook twin is needed: the samplers are themselves numpy and scipy.stats.qmc on the space's "
    "bounds, and the notes describe no sampler beyond the uniform one that the textbook planners draw "
    "joint by joint"
)


_ik = _chapter("ik", "ik", "examples/ch4_inverse_kinematics")
_T_SOLVE = (
    "tests/ik/test_ik_solve.py",
    "tests/ik/test_ik_compiled.py",
    "tests/ik/test_ik_textbook.py",
    "tests/test_optimization.py",
)
_T_TRACK = ("tests/ik/test_ik_tracking.py", "tests/ik/test_ik_textbook.py")
_T_TASKS = (
    "tests/ik/test_ik_tasks.py",
    "tests/ik/test_ik_configuration.py",
    "tests/ik/test_ik_hierarchy.py",
    "tests/ik/test_ik_textbook.py",
)


_dynamics = _chapter("dynamics", "dynamics", "examples/ch5_dynamics")
_T_DYN = (
    "tests/dynamics/test_dynamics_identities.py",
    "tests/dynamics/test_dynamics_textbook.py",
    "tests/dynamics/test_dynamics_forces.py",
)
_T_SIM = ("tests/dynamics/test_dynamics_integration.py", "tests/dynamics/test_dynamics_textbook.py")


_contact = _chapter("contact", "contact", "examples/ch5_contacts")
_T_CKIN = ("tests/contact/test_kinematics.py", "tests/contact/test_textbook_contact.py")
_T_SOFT = ("tests/contact/test_soft.py", "tests/contact/test_textbook_contact.py")
_T_BIL = ("tests/contact/test_bilateral.py", "tests/contact/test_textbook_contact.py", *_T_CKIN[:1])
_T_NCP = (
    "tests/contact/test_unilateral.py",
    "tests/contact/test_textbook_contact.py",
    "tests/contact/test_detection.py",
    "tests/simulation/test_simulator.py",
)
_T_REL = ("tests/contact/test_relaxed.py", "tests/simulation/test_simulator.py")
_T_ID = ("tests/contact/test_inverse_dynamics.py",)
_KINEMATICS = ("jacobian", "drift", "contact_velocity", "position_error")
#: §5.5.2 has no textbook twin, and this is why.
_RELAXED_IS_A_QP = (
    "no textbook twin is needed: the relaxed problem is one convex QP, ½λᵀ(G_c + R)λ + λᵀa_cf over the friction "
    "pyramid, handed to ProxSuite (or over the exact cone to robokit's ADMM), whose G_c and a_cf are the ones "
    "the textbook layer computes and whose limit R → 0 is checked against the NCP solutions"
)
#: §5.6 has no textbook twin, and this is why.
_INVERSE_DYNAMICS_IS_A_QP = (
    "no textbook twin is needed: the inverse-dynamics problem is one QP in (q̈, τ, λ_c) handed to ProxSuite, "
    "whose rows are the Chapter 4 tasks and the contact terms of the other sections, and whose solution is "
    "certified by the equation of motion and by Pinocchio's contact forward dynamics"
)

_DONE: dict[str, Coverage] = {
    "2.2": _spatial("homogeneous", "act", tests=_T_SE3, example="frames.py"),
    "2.2.1": _spatial("act", tests=_T_SE3, example="frames.py"),
    "2.2.2": _spatial(
        "homogeneous",
        tests=(*_T_SE3, "tests/test_validate.py"),
        example="frames.py",
        extra_fast=("robokit._validate.rotation",),
    ),
    "2.2.3": _spatial(
        "rot_x",
        "rot_y",
        "rot_z",
        tests=_T_ROT,
        example="rotations.py",
        extra_fast=("robokit._validate.rotation", "robokit._validate.project_to_rotation"),
    ),
    "2.3": _spatial(
        "rpy_to_matrix", "quat_to_matrix", "axis_angle_to_matrix", tests=_T_REP, example="rotations.py"
    ),
    "2.3.1": _spatial("rpy_to_matrix", "matrix_to_rpy", tests=_T_REP, example="rotations.py"),
    "2.3.2": _spatial(
        "quat_to_matrix",
        "matrix_to_quat",
        "axis_angle_to_matrix",
        "matrix_to_axis_angle",
        tests=_T_REP,
        example="rotations.py",
    ),
    "2.4": _spatial("skew", "unskew", "exp3", tests=_T_ROT + _T_EXP, example="exp_log.py"),
    "2.5": _spatial(
        "exp3", "log3", "jexp3", "jlog3", "rotation_distance", tests=_T_EXP, example="exp_log.py"
    ),
    "2.6": _spatial("homogeneous", "compose", "se3_inverse", tests=_T_SE3, example="frames.py"),
    "2.6.1": _spatial("compose", "se3_inverse", tests=_T_SE3, example="frames.py"),
    "2.6.2": _spatial("homogeneous", "compose", "se3_inverse", "act", tests=_T_SE3, example="frames.py"),
    "2.6.3": _spatial(
        "exp6",
        "log6",
        "jexp6",
        "jlog6",
        "adjoint",
        "pose_distance",
        tests=_T_EXP + _T_SE3,
        example="exp_log.py",
    ),
    "3": _kinematics(
        "forward_kinematics",
        "frame_placement",
        "frame_jacobian",
        tests=_T_FK + _T_JAC,
        example="forward_kinematics.py",
    ),
    "3.1": _kinematics("joint_transform", "joint_motion_subspace", tests=_T_JNT, example="joints.py"),
    "3.1.1": _kinematics("joint_transform", tests=_T_JNT, example="joints.py"),
    "3.1.2": _kinematics("joint_motion_subspace", tests=_T_JNT, example="joints.py"),
    "3.2": _kinematics("forward_kinematics", "frame_placement", tests=_T_FK, example="forward_kinematics.py"),
    "3.2.1": _kinematics(
        "forward_kinematics", "frame_placement", tests=_T_FK, example="forward_kinematics.py"
    ),
    "3.2.2": _with(
        _kinematics(
            "frame_jacobian",
            "frame_velocity",
            "manipulability",
            tests=_T_JAC,
            example="forward_kinematics.py",
        ),
        tests=("tests/kinematics/test_manipulability.py",),
        example=("examples/ch4_inverse_kinematics/reachability_map.py",),
    ),
    "6.2": _collision(
        ("in_collision", "add_obstacle", "self_collision_pairs", "environment_pairs", "filter_pairs"),
        (),
        tests=_T_ROBOT,
        example="robot_collision.py",
        no_textbook=_OBSTACLES_ARE_DATA,
    ),
    "6.2.1": _collision(
        (
            "box",
            "sphere",
            "capsule",
            "cylinder",
            "halfspace",
            "convex_hull",
            "mesh",
            "load_mesh",
            "in_collision",
        ),
        (),
        tests=(*_T_SHAPES, *_T_ROBOT),
        example="robot_collision.py",
        no_textbook=_OBSTACLES_ARE_DATA,
    ),
    "6": _planning(
        ("plan", "ConfigurationSpace", "PRM", "RRTConnect", "shortcut", "time_parameterize"),
        ("plan",),
        tests=(*_T_PLAN, *_T_PRM, *_T_RRT),
        example="rrt_connect_panda.py",
    ),
    "6.1": _planning(
        ("ConfigurationSpace", "NearestNeighbors"),
        (),
        tests=_T_SPACE,
        example="cspace_torus.py",
        no_textbook=_SPACE_IS_PINOCCHIO,
    ),
    "6.1.1": _planning(
        ("ConfigurationSpace",),
        (),
        tests=_T_SPACE,
        example="cspace_torus.py",
        no_textbook=_SPACE_IS_PINOCCHIO,
    ),
    "6.1.2": _planning(
        ("ConfigurationSpace",),
        (),
        tests=_T_SPACE,
        example="cspace_torus.py",
        no_textbook=_SPACE_IS_PINOCCHIO,
    ),
    "6.1.3": _planning(
        ("ConfigurationSpace", "free_flyer_wall", "talos_arm_shelves"),
        (),
        tests=(*_T_SPACE, "tests/planning/test_planning_scenes.py"),
        example="cspace_torus.py",
        no_textbook=_SPACE_IS_PINOCCHIO,
    ),
    "6.2.2": _planning(
        ("c_obstacle", "c_obstacles", "minkowski_sum", "PolygonScene", "plot_c_obstacles"),
        ("c_obstacle",),
        tests=_T_PLANE,
        example="plane_combinatorial.py",
    ),
    "6.3": _planning(
        ("plan", "plan_cells"),
        ("plan", "plan_cells"),
        tests=(*_T_PLAN, *_T_PLANE),
        example="plane_combinatorial.py",
    ),
    "6.3.1": _planning(
        ("plan", "plan_cells", "shortest_path"),
        ("plan", "plan_cells", "shortest_path"),
        tests=(*_T_PLAN, *_T_PLANE),
        example="plane_combinatorial.py",
    ),
    "6.3.2": _planning(
        (*_PLANE, "plot_cells", "plot_visibility_graph"),
        _PLANE,
        tests=_T_PLANE,
        example="plane_combinatorial.py",
    ),
    "6.4": _planning(
        ("plan", "PRM", "RRT", "RRTConnect", "RRTStar"),
        ("plan",),
        tests=(*_T_PLAN, *_T_PRM, *_T_RRT),
        example="rrt_connect_panda.py",
    ),
    "6.4.1": _planning(
        ("plan", "ConfigurationSpace", "EdgeChecker"),
        ("plan", "edge_free"),
        tests=(*_T_PLAN, *_T_EDGES),
        example="prm_vs_visibility.py",
    ),
    "6.4.2": _planning(
        ("uniform", "halton", "sobol", "gaussian", "bridge_test", "obstacle_based", "sampler_figure"),
        (),
        tests=_T_SAMPLERS,
        example="samplers.py",
        no_textbook=_SAMPLERS_ARE_NUMPY,
    ),
    "6.4.3": _with(
        _planning(
            ("EdgeChecker", "NearestNeighbors"),
            ("edge_free",),
            tests=(*_T_EDGES, *_T_SPACE),
            example="rrt_connect_panda.py",
        ),
        fast=("robokit.collision.certified_segment", "robokit.collision.segment_in_collision"),
    ),
    "6.4.4": _planning(
        ("PRM", "LazyPRM", "VisibilityPRM", "prm", "lazy_prm", "visibility_prm"),
        ("prm", "lazy_prm", "visibility_prm", "dijkstra"),
        tests=_T_PRM,
        example="prm_vs_visibility.py",
    ),
    "6.4.5": _planning(
        ("RRT", "RRTConnect", "RRTStar", "rrt", "rrt_connect", "rrt_star", "shortcut", "time_parameterize"),
        ("rrt", "rrt_connect", "rrt_star"),
        tests=_T_RRT,
        example="rrt_connect_panda.py",
    ),
    "4": _ik(
        ("solve", "track", "strict"),
        ("solve",),
        tests=(*_T_SOLVE, *_T_TRACK, *_T_TASKS),
        example="solve.py",
    ),
    "4.1": _ik(("solve",), ("solve", "residual"), tests=_T_SOLVE, example="solve.py"),
    "4.2": _ik(
        ("track", "straight_line", "circle"), ("tracking_velocity",), tests=_T_TRACK, example="tracking.py"
    ),
    "4.3": _ik(
        (
            "Configuration",
            "FrameTask",
            "PositionTask",
            "OrientationTask",
            "PostureTask",
            "ComTask",
            "JointLimitTask",
        ),
        ("solve_strict",),
        tests=_T_TASKS,
        example="priority.py",
    ),
    "4.3.1": _ik(
        ("weighted", "priority_demonstration"), ("solve_weighted",), tests=_T_TASKS, example="priority.py"
    ),
    "4.3.2": _ik(
        ("strict", "hierarchical_qp"),
        ("prioritized", "solve_strict"),
        tests=_T_TASKS,
        example="priority.py",
    ),
    "5": _dynamics(
        ("inverse_dynamics", "forward_dynamics", "simulate", "rk4", "semi_implicit_euler"),
        ("inverse_dynamics", "forward_dynamics", "forward_dynamics_naive"),
        tests=(*_T_DYN, *_T_SIM),
        example="simulation.py",
    ),
    "5.1": _dynamics(
        (
            "inverse_dynamics",
            "mass_matrix",
            "coriolis_matrix",
            "gravity",
            "nonlinear_effects",
            "kinetic_energy",
            "potential_energy",
            "mechanical_energy",
            "center_of_mass",
        ),
        (
            "inverse_dynamics",
            "mass_matrix",
            "coriolis_matrix",
            "gravity",
            "nonlinear_effects",
            "kinetic_energy",
            "potential_energy",
            "center_of_mass",
            "lagrange_equations",
            "double_pendulum_closed_form",
        ),
        tests=(*_T_DYN, "tests/dynamics/test_dynamics_armature.py"),
        example="inverse_dynamics.py",
    ),
    "5.2": _dynamics(
        (
            "inverse_dynamics",
            "forward_dynamics",
            "mass_matrix_inverse",
            "joint_forces",
            "inverse_dynamics_derivatives",
            "forward_dynamics_derivatives",
        ),
        ("inverse_dynamics", "forward_dynamics", "forward_dynamics_naive", "joint_forces"),
        tests=(*_T_DYN, "tests/dynamics/test_dynamics_derivatives.py"),
        example="forward_dynamics.py",
    ),
    "5.3": _contact(
        ("soft", "largest_stable_step", "measure_stable_step", "gap"),
        ("soft", "gap"),
        tests=_T_SOFT,
        example="soft_vs_rigid.py",
    ),
    "5.4": _contact(
        ("bilateral", "delassus", "free_acceleration", *_KINEMATICS),
        ("bilateral", "delassus", "free_acceleration", *_KINEMATICS),
        tests=_T_BIL,
        example="soft_vs_rigid.py",
    ),
    "5.4.1": _contact(
        ("bilateral", "jacobian", "drift"),
        ("bilateral", "jacobian", "drift"),
        tests=_T_BIL,
        example="soft_vs_rigid.py",
    ),
    "5.4.2": _contact(
        ("bilateral", "delassus", "free_acceleration"),
        ("bilateral", "delassus", "free_acceleration"),
        tests=_T_BIL,
        example="soft_vs_rigid.py",
    ),
    "5.4.3": _contact(("delassus", "bilateral"), ("delassus",), tests=_T_BIL, example="soft_vs_rigid.py"),
    "5.4.4": _contact(("bilateral", "delassus"), ("delassus",), tests=_T_BIL, example="soft_vs_rigid.py"),
    "5.5": _contact(
        ("unilateral", "impact", "detect", "set_friction"),
        ("unilateral",),
        tests=_T_NCP,
        example="incline.py",
    ),
    "5.5.1": _contact(
        ("unilateral", "impact", "detect"), ("unilateral",), tests=_T_NCP, example="incline.py"
    ),
    "5.5.2": _contact(
        ("relaxed", "relaxation_gap"),
        (),
        tests=_T_REL,
        example="soft_vs_rigid.py",
        no_textbook=_RELAXED_IS_A_QP,
    ),
    "5.6": _contact(
        ("inverse_dynamics_qp", "InverseDynamics", "AccelerationTask"),
        (),
        tests=_T_ID,
        example="solo12_standing.py",
        no_textbook=_INVERSE_DYNAMICS_IS_A_QP,
    ),
    # §7's introduction: the simulator's loop, detect → resolve (Chapter 5's models) → integrate
    "7": _with(
        _collision(
            ("broad_phase", "distance", "in_collision", "distance_to_collision", "segment_in_collision"),
            ("sweep_and_prune", "gjk", "frank_wolfe"),
            tests=(*_T_BROAD, *_T_NARROW, *_T_ROBOT),
            example="robot_collision.py",
        ),
        fast=("robokit.simulation.Simulator", "robokit.contact.detect"),
        tests=("tests/simulation/test_simulator.py", "tests/contact/test_detection.py"),
        benchmark=("contact",),
        example=("examples/ch5_contacts/incline.py",),
    ),
    "7.1": _collision(
        ("broad_phase", "BroadPhase", "world_aabbs"),
        ("naive_pairs", "sweep_and_prune"),
        tests=_T_BROAD,
        example="broad_phase.py",
    ),
    "7.1.1": _collision(
        ("BoundingSphere", "AABB", "OBB", "ConvexHullBV"),
        (),
        tests=_T_BV,
        example="bounding_volumes.py",
        no_textbook=_BV_IS_TEXTBOOK,
    ),
    "7.1.2": _collision(
        ("BoundingSphere", "AABB", "OBB", "ConvexHullBV", "convex_hull_of", "convex_hulls"),
        (),
        tests=(*_T_BV, *_T_SHAPES, *_T_ROBOT),
        example="bounding_volumes.py",
        no_textbook=_BV_IS_TEXTBOOK,
    ),
    "7.1.3": _collision(
        ("broad_phase", "BroadPhase"), ("naive_pairs",), tests=_T_BROAD, example="broad_phase.py"
    ),
    "7.1.4": _collision(
        ("broad_phase", "BroadPhase"), ("sweep_and_prune",), tests=_T_BROAD, example="broad_phase.py"
    ),
    "7.2": _collision(
        ("distance", "collide"), ("gjk", "frank_wolfe"), tests=_T_NARROW, example="narrow_phase.py"
    ),
    "7.2.1": _collision(
        ("distance", "distances", "distance_to_collision"),
        ("gjk",),
        tests=(*_T_NARROW, *_T_ROBOT),
        example="narrow_phase.py",
    ),
    "7.2.2": _collision(
        ("distance",),
        ("support", "support_world", "minkowski_support"),
        tests=_T_NARROW,
        example="narrow_phase.py",
    ),
    "6.3.3": _control(
        ("solve", "ShootingProblem", "Knot", "ForwardDynamics", "FramePlacementCost", "CollisionCost"),
        ("solve",),
        tests=_T_OCP,
        example="panda_obstacle.py",
    ),
    "8": _control(
        (
            "solve",
            "ShootingProblem",
            "Knot",
            "MultibodyState",
            "ForwardDynamics",
            "LinearDynamics",
            "StateCost",
            "ControlCost",
            "lqr",
            "riccati",
            "FDDP",
            "quasi_static",
            "MPC",
        ),
        ("solve", "lqr"),
        tests=_T_OC,
        example="double_pendulum_solvers.py",
    ),
    "7.2.3": _collision(("distance",), ("frank_wolfe",), tests=_T_NARROW, example="narrow_phase.py"),
    "7.2.4": _collision(
        ("distance", "collide"),
        ("gjk", "closest_point_on_simplex"),
        tests=_T_NARROW,
        example="narrow_phase.py",
    ),
}

_PLANNED: dict[str, str] = {}


def course_map() -> list[Entry]:
    """Every section 2.2 … 8 of the notes, in the notes' order."""
    entries = []
    for number, title in SECTIONS:
        if number in _DONE:
            entries.append(Entry(number, title, "done", _DONE[number]))
        else:
            entries.append(
                Entry(
                    number,
                    title,
                    "planned",
                    Coverage(planned=_PLANNED.get(number) or _PLANNED.get(number.split(".")[0], "")),
                )
            )
    return entries


def resolve(dotted: str) -> object:
    """The object a dotted name of the map refers to (raises ImportError / AttributeError if it is gone)."""
    module, _, attr = dotted.rpartition(".")
    return getattr(importlib.import_module(module), attr)


def format_map(entries: list[Entry]) -> str:
    """A plain-text table for ``robokit map``."""
    lines = [f"{'section':<8} {'status':<8} {'title':<58} covered by"]
    for e in entries:
        c = e.coverage
        what = ", ".join(n.rsplit(".", 1)[1] for n in c.fast) if e.status == "done" else c.planned
        if c.textbook and {n.rsplit(".", 1)[1] for n in c.textbook} != {n.rsplit(".", 1)[1] for n in c.fast}:
            what += "; textbook: " + ", ".join(n.rsplit(".", 1)[1] for n in c.textbook)
        if c.no_textbook:
            what += "; textbook: none, see `robokit map --json`"
        lines.append(f"{e.section:<8} {e.status:<8} {e.title[:58]:<58} {what}")
    done = sum(e.status == "done" for e in entries)
    lines.append(
        f"\n{done} of {len(entries)} sections done; `robokit map --json FILE` has the tests, "
        "benchmarks and examples of each."
    )
    return "\n".join(lines)
