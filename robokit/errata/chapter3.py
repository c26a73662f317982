"""Errata of Chapter 3 (forward kinematics), found by computation.

The ``printed_*`` functions are the formulas of Chapter 3 transcribed as printed, in plain numpy (Pinocchio
is only used to read a joint's own motion subspace Sᵢ, which §3.1.2 defines). Each erratum of :data:`ERRATA`
measures the printed formula or claim, and the corrected one (the textbook layer
:mod:`robokit.textbook.kinematics`, or Pinocchio's manifold operations), against Pinocchio on the same inputs.

A ``reading_*`` function is not a printed formula: it is what a printed identification says when read
literally (𝕊¹ ≃ ℝ of §3.1.1: angles as points of a line); the entry that uses it is a remark, not an error.
Withdrawn after a read under the notes' most natural reading: §3.2.1's "Q = ⨉ Qᵢ ≃ ℝ^{Σnᵢ}", which follows
from §3.1.1's stated convention (each joint parameterised by real numbers) and is mentioned in the §3.1.1
remark.

Robots: ``planar_3r`` (robokit's own, 3 revolute joints about y), ``panda`` (7 revolute joints and 2
prismatic fingers) and ``talos`` (free-flyer root, nq = 39, nv = 38). Panda and Talos are built from the URDF
files that ``robokit.load`` uses, kinematics only (no meshes), so that each check runs in milliseconds.
"""

from __future__ import annotations

import functools
import math
import os

import numpy as np
import pinocchio as pin

import robokit
from robokit.errata import Erratum, max_error, min_error
from robokit.textbook import kinematics as tbk

__all__ = [
    "ERRATA",
    "printed_jacobian",
    "printed_revolute_K",
    "printed_revolute_S",
    "printed_revolute_joint_speed",
    "reading_angle_distance",
]


# ---------------------------------------------------------------------------------------------------------
# The printed formulas
# ---------------------------------------------------------------------------------------------------------


def printed_revolute_K(q: float) -> np.ndarray:
    """§3.1.1: the revolute joint Kᵢ : 𝕊¹ ≃ ℝ → SE(3), q ↦ [[cos q, −sin q, 0, 0], [sin q, cos q, 0, 0], ...].

    q [rad]. Returns (4, 4).
    """
    c, s = np.cos(q), np.sin(q)
    return np.array([[c, -s, 0.0, 0.0], [s, c, 0.0, 0.0], [0.0, 0.0, 1.0, 0.0], [0.0, 0.0, 0.0, 1.0]])


def printed_revolute_joint_speed(q: float, q_dot: float) -> tuple[np.ndarray, np.ndarray]:
    """§3.1.2: kᵢ : T_q𝕊¹ ≃ ℝ² → se(3), (q, q̇) ↦ (v, w) = ((0, 0, 0, 0, 0, 0), (0, 0, 0, 0, 0, 1)).

    Returns the two printed 6-vectors (v, w); neither depends on q or q̇.
    """
    return np.zeros(6), np.array([0.0, 0.0, 0.0, 0.0, 0.0, 1.0])


def printed_revolute_S(q: float) -> np.ndarray:
    """§3.1.2: Sᵢ(q) = (0, 0, 0, 0, 0, 1) ∈ ℳ₆,₁(ℝ), the revolute joint's motion subspace. Returns (6, 1)."""
    return np.array([[0.0], [0.0], [0.0], [0.0], [0.0], [1.0]])


def reading_angle_distance(theta1: float, theta2: float) -> float:
    """§3.1.1 "Qᵢ = 𝕊¹ ≃ ℝ" read literally: the distance of two revolute-joint configurations is that of their
    angles on the line ℝ, |θ₂ − θ₁|, the length of the straight path from θ₁ to θ₂.

    Not printed as a formula: it is what the identification 𝕊¹ ≃ ℝ makes of a distance. θ [rad]; returns [rad].
    """
    return abs(theta2 - theta1)


def printed_jacobian(robot: robokit.Robot, q: np.ndarray, frame: str | int) -> np.ndarray:
    """§3.2.2: J(q) = [S₁(q₁) ⋯ Sₙ(qₙ)], ⁰kₙ(q, q̇) = Σᵢ kᵢ(qᵢ, q̇ᵢ) = J(q) q̇. Returns (6, nv).

    Sᵢ(qᵢ) is joint i's own motion subspace (§3.1.2: the twist of Kᵢ, in the joint's frame), placed in the
    columns of joint i for the joints 1 … n of the chain from the root to ``frame`` (other columns are 0), and
    the columns are summed as printed: nothing expresses them in a common frame.
    """
    model = robot.model
    data = model.createData()
    pin.forwardKinematics(model, data, q)
    joint = model.frames[robot.frame_id(frame)].parentJoint
    J = np.zeros((6, model.nv))
    for j in model.supports[joint][1:]:
        jm = model.joints[j]
        J[:, jm.idx_v : jm.idx_v + jm.nv] = np.asarray(data.joints[j].S, dtype=float).reshape(6, jm.nv)
    return J


# ---------------------------------------------------------------------------------------------------------
# Robots and models
# ---------------------------------------------------------------------------------------------------------


@functools.cache
def _robot(name: str) -> robokit.Robot:
    """``planar_3r`` by robokit.load; ``panda``, ``talos`` from example-robot-data's URDF, kinematics only."""
    if name == "planar_3r":
        return robokit.load(name)
    from example_robot_data import getModelPath
    from example_robot_data.robots_loader import ROBOTS

    loader = ROBOTS[name]
    relative = os.path.join(loader.path, loader.urdf_subpath, loader.urdf_filename)
    urdf = os.path.join(getModelPath(relative), relative)
    model = (
        pin.buildModelFromUrdf(urdf, pin.JointModelFreeFlyer())
        if loader.free_flyer
        else pin.buildModelFromUrdf(urdf)
    )
    return robokit.Robot(model, name=name, urdf_path=urdf)


@functools.cache
def _continuous_joint_model() -> pin.Model:
    """One continuous revolute joint about z (JointModelRUBZ): q stored as (cos θ, sin θ), nq = 2, nv = 1."""
    model = pin.Model()
    model.addJoint(0, pin.JointModelRUBZ(), pin.SE3.Identity(), "continuous")
    return model


@functools.cache
def _revolute_joint_model() -> tuple[pin.Model, pin.Data]:
    """One revolute joint about z (JointModelRZ), nq = nv = 1."""
    model = pin.Model()
    model.addJoint(0, pin.JointModelRZ(), pin.SE3.Identity(), "revolute")
    return model, model.createData()


# ---------------------------------------------------------------------------------------------------------
# Checks: each returns (printed_error, corrected_error)
# ---------------------------------------------------------------------------------------------------------


def _circle_distance(theta1: float, theta2: float) -> float:
    """Geodesic distance on 𝕊¹ = ℝ/2πℤ: |θ₂ − θ₁| brought into [0, π] [rad]."""
    d = theta2 - theta1
    return abs(math.atan2(math.sin(d), math.cos(d)))


def _check_circle_is_not_line(rng: np.random.Generator) -> tuple[float, float]:
    model = _continuous_joint_model()
    pairs = np.pi - rng.uniform(0.0, 2 * np.pi, (200, 2))  # angles as a user stores them, in (−π, π]
    printed, corrected = [], []
    for t1, t2 in pairs:
        q1, q2 = (np.array([np.cos(t), np.sin(t)]) for t in (t1, t2))
        geodesic = abs(float(pin.difference(model, q1, q2)[0]))  # truth: the tangent from q1 to q2 on 𝕊¹
        printed.append(abs(reading_angle_distance(t1, t2) - geodesic))
        corrected.append(abs(_circle_distance(t1, t2) - geodesic))
    return max_error(printed), max_error(corrected)


def _check_joint_speed(rng: np.random.Generator) -> tuple[float, float]:
    model, data = _revolute_joint_model()
    printed, corrected = [], []
    for q, q_dot in zip(rng.uniform(-np.pi, np.pi, 100), rng.uniform(-10.0, 10.0, 100), strict=True):
        pin.forwardKinematics(model, data, np.array([q]), np.array([q_dot]))
        truth = data.v[1].vector  # relative twist [v; w] of the joint, by Pinocchio
        _, twist = printed_revolute_joint_speed(q, q_dot)
        printed.append(np.linalg.norm(twist - truth))
        corrected.append(np.linalg.norm(printed_revolute_S(q) @ np.array([q_dot]) - truth))
    return max_error(printed), max_error(corrected)


_REFERENCES = {"local": pin.LOCAL, "world": pin.WORLD, "local_world_aligned": pin.LOCAL_WORLD_ALIGNED}


def _check_jacobian(rng: np.random.Generator) -> tuple[float, float]:
    printed: dict[str, list[float]] = {name: [] for name in _REFERENCES}
    corrected = []
    for name, frame in (("planar_3r", "ee"), ("panda", "panda_hand")):
        robot = _robot(name)
        model, data = robot.model, robot.model.createData()
        fid = robot.frame_id(frame)
        for _ in range(25):
            q = robot.random_configuration(rng)
            J_printed = printed_jacobian(robot, q, frame)
            for ref, rf in _REFERENCES.items():
                truth = pin.computeFrameJacobian(model, data, q, fid, rf)
                scale = np.linalg.norm(truth)
                printed[ref].append(np.linalg.norm(J_printed - truth) / scale)
                corrected.append(np.linalg.norm(tbk.frame_jacobian(robot, q, frame, ref) - truth) / scale)
    # the print does not say in which frame J is expressed: it is given its best reading
    return min_error([max_error(errs) for errs in printed.values()]), max_error(corrected)


# ---------------------------------------------------------------------------------------------------------
# The errata
# ---------------------------------------------------------------------------------------------------------

ERRATA: tuple[Erratum, ...] = (
    Erratum(
        section="3.1.1",
        title="𝕊¹ ≃ ℝ: the angle parameterises the circle, it does not make it a line",
        printed=(
            "Consider for instance the revolute joint, which constrains the motion of two bodies around a "
            "fixed axis. It is parameterized by the angle θ ∈ ℝ, therefore the configuration space is Qᵢ = 𝕊¹"
            " ≃ ℝ (one degree of freedom). ... Kᵢ : 𝕊¹ ≃ ℝ → SE(3)"
        ),
        corrected=(
            "Qᵢ = 𝕊¹ ≅ ℝ/2πℤ for a continuous joint (Pinocchio stores (cos θ, sin θ)): two configurations are "
            "|atan2(sin(θ₂ − θ₁), cos(θ₂ − θ₁))| ≤ π apart (pin.difference), not |θ₂ − θ₁|; ℝ is only a "
            "covering (Kᵢ(θ + 2π) = Kᵢ(θ)), or an interval of it for a joint with limits"
        ),
        explanation=(
            "Read as ℝ, two placements of the joint on either side of the cut at ±π, with their angles stored "
            "in (−π, π], are almost 2π apart although a small rotation joins them: a distance, a path or an "
            "interpolation taken on the line goes the long way round the circle."
        ),
        metric=(
            "max |d(θ₁, θ₂) − |pin.difference(q₁, q₂)|| [rad] on a JointModelRUBZ (q = (cos θ, sin θ)) over "
            "200 random pairs (θ₁, θ₂) uniform in (−π, π]² (the error is 2|θ₂ − θ₁| − 2π when the pair is "
            "more than π apart on the line, 0 otherwise); printed: d = |θ₂ − θ₁|, the straight path in ℝ (the reading of 𝕊¹ ≃ ℝ); corrected: the "
            "geodesic d = |atan2(sin(θ₂ − θ₁), cos(θ₂ − θ₁))|"
        ),
        check=_check_circle_is_not_line,
        threshold=1.0,
        tolerance=1e-9,
        kind="remark",
        hypothesis=(
            "“≃” read as “is parameterised by”: θ ∈ ℝ covers the circle (Kᵢ(θ + 2π) = Kᵢ(θ)) and is a chart "
            "of it only locally, or on an interval for a joint with limits; a distance, path or interpolation"
            " must be taken on 𝕊¹. The same holds for Q = ⨉ᵢ Qᵢ ≃ ℝ^{Σnᵢ} of §3.2.1, which follows from this "
            "convention"
        ),
    ),
    Erratum(
        section="3.1.2",
        title="revolute joint speed printed without q̇",
        printed=(
            "In the case of the revolute joint, the speed of the joint is given by: kᵢ : T_q𝕊¹ ≃ ℝ² → se(3), "
            "(q, q̇) ↦ (v, w) = ((0, 0, 0, 0, 0, 0), (0, 0, 0, 0, 0, 1))"
        ),
        corrected=(
            "kᵢ(q, q̇) = Sᵢ(q) q̇ = (v, w) = ((0, 0, 0), (0, 0, q̇)), i.e. the 6-vector (0, 0, 0, 0, 0, q̇)"
        ),
        explanation=(
            "The printed value is Sᵢ itself, the twist for q̇ = 1 whatever q̇ is, and it is written as two "
            "6-vectors (12 numbers) where se(3) has 3 + 3. (Also T_q𝕊¹ ≃ ℝ; the pairs (q, q̇) form T𝕊¹ ≅ 𝕊¹ "
            "× ℝ, not ℝ².)"
        ),
        metric=(
            "max ‖k_printed − ν‖ over 100 random (q, q̇ ∈ [−10, 10]), ν = data.v[1] of a Pinocchio revolute "
            "joint about z; the printed pair is read as the twist of its second 6-vector; corrected Sᵢ(q)q̇ "
            "with the printed Sᵢ"
        ),
        check=_check_joint_speed,
        threshold=0.5,
        tolerance=1e-12,
        kind="error",
        evaluates=(
            "printed_revolute_joint_speed(q, q̇): the printed (v, w), read as the twist of its second "
            "6-vector (0, 0, 0, 0, 0, 1), on 100 random (q, q̇ ∈ [−10, 10])"
        ),
        truth=(
            "data.v[1] of a Pinocchio revolute joint about z (JointModelRZ) after forwardKinematics(q, q̇): "
            "the twist (0, 0, 0, 0, 0, q̇)"
        ),
    ),
    Erratum(
        section="3.2.2",
        title="J(q) = [S₁ ⋯ Sₙ] needs every Sᵢ in one frame",
        printed=(
            "Therefore, one can link the spatial speed of a body to the joint speed using the relation: "
            "⁰kₙ(q, q̇) = Σᵢ kᵢ(qᵢ, q̇ᵢ) = [S₁(q₁) ⋯ Sₙ(qₙ)] (q̇₁, …, q̇ₙ) = J(q) q̇"
        ),
        corrected=(
            "⁰vₙ = Σᵢ Ad(⁰Mᵢ(q)) Sᵢ(qᵢ) q̇ᵢ: J(q) = [Ad(⁰M₁)S₁ ⋯ Ad(⁰Mₙ)Sₙ] (WORLD), or ⁿJ = Ad(ⁿM₀) ⁰J in "
            "the frame of body n"
        ),
        explanation=(
            "Each kᵢ is a twist in joint i's own frame; twists in different frames cannot be added, and the "
            "printed J is a constant matrix while the true one depends on q."
        ),
        metric=(
            "relative error ‖J − J_pin‖_F/‖J_pin‖_F, J_pin = pin.computeFrameJacobian, max over 25 random q "
            "on planar_3r ('ee') and panda ('panda_hand'); printed: the best of the LOCAL / WORLD / "
            "LOCAL_WORLD_ALIGNED readings; corrected: textbook frame_jacobian, max over the three references"
        ),
        check=_check_jacobian,
        threshold=0.1,
        tolerance=1e-9,
        kind="error",
        evaluates=(
            "printed_jacobian(robot, q, frame): the columns S₁(q₁) ⋯ Sₙ(qₙ), each in its joint's own frame, "
            "side by side as printed, on planar_3r ('ee') and panda ('panda_hand'); the best of its LOCAL / "
            "WORLD / LOCAL_WORLD_ALIGNED readings"
        ),
        truth="pin.computeFrameJacobian in the same reference frame",
    ),
)
