"""§5.1–5.2 in numpy (robokit.textbook.dynamics) against Pinocchio, finite differences and closed forms.

Tolerances are relative to max(1, ‖reference‖∞): the recursive algorithms agree with Pinocchio to ≤ 2e-15
(robots and random trees below), so ``EXACT`` = 1e-13 leaves a margin of ~50; the round trips through M⁻¹
and the finite-difference checks state their own. The finite differences are Richardson-extrapolated
central differences (truncation O(h⁴)), and their tolerances are ~10× the worst error measured over 60
seeds (or more, as stated) of the fixture's sampling, not only on the fixture's seed.
"""

from __future__ import annotations

import inspect
from collections.abc import Callable
from typing import Any

import numpy as np
import pinocchio as pin
import pytest
from conftest import AXIS, cached_robot, every_joint_kind

import robokit
from robokit import dynamics as dyn
from robokit.errors import (
    DimensionError,
    FrameNotFound,
    InvalidArgument,
    NonFiniteInput,
    SingularMassMatrix,
    UnsupportedJoint,
)
from robokit.textbook import dynamics as td

#: robot → number of seeded samples (Talos costs ~15 ms per sample for all the algorithms)
SAMPLES = {
    "panda": 3,
    "ur5": 3,
    "talos": 2,
    "solo12": 3,
    "planar_2r": 4,
    "planar_3r": 4,
    "planar_double_pendulum": 4,
    "free_cube": 4,
}
PLANAR = ["planar_2r", "planar_3r", "planar_double_pendulum"]
EXACT = 1e-13
#: τ → q̈ → τ and M q̈ + bias = τ pass through M⁻¹ (cond(M) ≈ 8e4 on Talos): measured ≤ 4e-14
ROUND_TRIP = 1e-12
#: Step [rad or m] of the extrapolated differences (h = 1e-3 … 2e-3 measured best; 1e-5 plain: ~1e-9)
FD_STEP = 2e-3


def rel_err(x: Any, ref: Any) -> float:
    ref = np.asarray(ref, dtype=float)
    return float(np.max(np.abs(np.asarray(x) - ref)) / max(1.0, float(np.max(np.abs(ref)))))


def derivative(robot: robokit.Robot, f: Callable[[np.ndarray], Any], q: np.ndarray, d: np.ndarray, h: float):
    """d/ds f(q ⊕ s d) at s = 0: central differences D(s) extrapolated (Richardson), (4 D(h/2) − D(h)) / 3."""

    def central(s: float) -> np.ndarray:
        plus, minus = pin.integrate(robot.model, q, s * d), pin.integrate(robot.model, q, -s * d)
        return (np.asarray(f(plus), dtype=float) - np.asarray(f(minus), dtype=float)) / (2 * s)

    return (4 * central(h / 2) - central(h)) / 3


REFERENCES = ["local", "world", "local_world_aligned"]


def joint_frames(robot: robokit.Robot) -> dict[int, int]:
    """joint → index of its own frame (type JOINT, at the joint: placement identity)."""
    out: dict[int, int] = {}
    for fid, frame in enumerate(robot.model.frames):
        if frame.type == pin.FrameType.JOINT and frame.parentJoint > 0:
            out.setdefault(frame.parentJoint, fid)
    assert len(out) == robot.model.njoints - 1
    assert all(robot.model.frames[fid].placement == pin.SE3.Identity() for fid in out.values())
    return out


def forces(robot: robokit.Robot, rng: np.random.Generator) -> tuple[dict[int, np.ndarray], list[pin.Force]]:
    """Random external forces, one on each joint's own frame: as the ``{frame index: (6,)}`` mapping that both
    layers take, and as Pinocchio's fext (the same forces, LOCAL joint frames, universe zero)."""
    frames = joint_frames(robot)
    f = {j: rng.normal(size=6) * 5 for j in range(1, robot.model.njoints)}
    return {frames[j]: x for j, x in f.items()}, [pin.Force.Zero()] + [pin.Force(f[j]) for j in sorted(f)]


def samples(name: str, rng: np.random.Generator) -> list[tuple[np.ndarray, ...]]:
    """(q, v, a, τ) tuples: the robot's reference posture first, then random ones."""
    robot = cached_robot(name)
    nv = robot.model.nv
    out = []
    for k in range(SAMPLES[name]):
        q = robot.q0.copy() if k == 0 else robot.random_configuration(rng)
        out.append((q, rng.normal(size=nv), rng.normal(size=nv), rng.normal(size=nv) * 3))
    return out


def build_tree(kinds: list[pin.JointModel], seed: int = 7) -> robokit.Robot:
    """A random tree over ``kinds`` numbered depth-first (each joint hangs on the previous one or on one of
    its ancestors — Pinocchio's algorithms assume this numbering), random placements, inertias, armature."""
    gen = np.random.default_rng(seed)
    model = pin.Model()
    branch = [0]
    for i, jm in enumerate(kinds, start=1):
        parent = branch[-1] if gen.uniform() < 0.6 else int(gen.choice(branch))
        branch = branch[: branch.index(parent) + 1]
        placement = pin.SE3(pin.exp3(gen.normal(size=3)), gen.normal(size=3) * 0.3)
        jid = model.addJoint(parent, jm, placement, f"j{i}")
        model.addJointFrame(jid)  # a frame at the joint, to apply forces on (as a URDF's joints have)
        branch.append(jid)
        A = gen.normal(size=(3, 3))
        inertia = pin.Inertia(
            gen.uniform(0.5, 2.0), gen.normal(size=3) * 0.2, 0.1 * A @ A.T + 0.01 * np.eye(3)
        )
        model.appendBodyToJoint(jid, inertia, pin.SE3.Identity())
    model.armature = gen.uniform(0.0, 0.1, model.nv)
    return robokit.Robot(model, name="random_tree")


CONSTANT_S_KINDS = [k for k in every_joint_kind() if k.shortname() in td.CONSTANT_SUBSPACE_JOINTS]
VECTOR_SPACE_KINDS = [
    pin.JointModelRX(),
    pin.JointModelRevoluteUnaligned(AXIS),
    pin.JointModelRUBY(),
    pin.JointModelPrismaticUnaligned(AXIS),
    pin.JointModelHelicalUnaligned(AXIS, 0.5),
    pin.JointModelTranslation(),
    pin.JointModelSphericalZYX(),
    pin.JointModelUniversal(np.array([0.0, 0.0, 1.0]), AXIS),
    pin.JointModelEllipsoid(0.2, 0.1, 0.3),
]


def check_against_pinocchio(robot: robokit.Robot, cases: list[tuple[np.ndarray, ...]], rng: Any) -> None:
    model, data = robot.model, robot.model.createData()
    for q, v, a, tau in cases:
        f, F = forces(robot, rng)
        assert rel_err(td.inverse_dynamics(robot, q, v, a), pin.rnea(model, data, q, v, a)) < EXACT
        tau_f = pin.rnea(model, data, q, v, a, F)
        assert rel_err(td.inverse_dynamics(robot, q, v, a, forces=f), tau_f) < EXACT
        as_pin = {k: pin.Force(x) for k, x in f.items()}
        assert rel_err(td.inverse_dynamics(robot, q, v, a, forces=as_pin), tau_f) < EXACT
        for reference in REFERENCES:  # the frame → joint conversion, against Pinocchio's rnea with its fext
            fext = dyn.joint_forces(robot, q, f, reference)
            got = td.inverse_dynamics(robot, q, v, a, forces=f, reference=reference)
            assert rel_err(got, pin.rnea(model, data, q, v, a, fext)) < EXACT
        assert rel_err(td.mass_matrix(robot, q), pin.crba(model, data, q)) < EXACT
        assert rel_err(td.nonlinear_effects(robot, q, v), pin.nonLinearEffects(model, data, q, v)) < EXACT
        assert rel_err(td.gravity(robot, q), pin.computeGeneralizedGravity(model, data, q)) < EXACT
        assert rel_err(td.coriolis_matrix(robot, q, v), pin.computeCoriolisMatrix(model, data, q, v)) < EXACT
        ddq = pin.aba(model, data, q, v, tau, F)
        assert rel_err(td.forward_dynamics(robot, q, v, tau, forces=f), ddq) < EXACT
        assert rel_err(td.forward_dynamics_naive(robot, q, v, tau, forces=f), ddq) < EXACT
        ddq0 = pin.aba(model, data, q, v, tau)
        assert rel_err(td.forward_dynamics(robot, q, v, tau), ddq0) < EXACT
        assert rel_err(td.forward_dynamics_naive(robot, q, v, tau), ddq0) < EXACT
        assert rel_err(td.potential_energy(robot, q), pin.computePotentialEnergy(model, data, q)) < EXACT
        assert rel_err(td.center_of_mass(robot, q), pin.centerOfMass(model, data, q)) < EXACT
        # ½ q̇ᵀ M q̇ rather than pin.computeKineticEnergy: see test_kinetic_energy_armature_quirk
        T_ref = 0.5 * v @ pin.crba(model, data, q) @ v
        assert rel_err(td.kinetic_energy(robot, q, v), T_ref) < EXACT
        assert (
            rel_err(td.mechanical_energy(robot, q, v), T_ref + pin.computePotentialEnergy(model, data, q))
            < EXACT
        )


@pytest.mark.parametrize("name", list(SAMPLES))
def test_matches_pinocchio(name: str, rng: np.random.Generator) -> None:
    robot = cached_robot(name)
    model, data = robot.model, robot.model.createData()
    cases = samples(name, rng)
    check_against_pinocchio(robot, cases, rng)
    for q, v, _, _ in cases:  # no unaligned joint with armature on these robots: Pinocchio's T is exact
        assert rel_err(td.kinetic_energy(robot, q, v), pin.computeKineticEnergy(model, data, q, v)) < EXACT
    pin.computeTotalMass(model, data)
    assert abs(td.total_mass(robot) - data.mass[0]) < 1e-12


def test_every_constant_subspace_joint(rng: np.random.Generator) -> None:
    """A depth-first random tree with all 19 supported joint types, random inertias and armatures."""
    robot = build_tree(CONSTANT_S_KINDS)
    built = {j.shortname() for j in robot.model.joints[1:]}
    assert built == td.CONSTANT_SUBSPACE_JOINTS - {"JointModelRevoluteUnboundedUnaligned"}  # see below
    nv = robot.model.nv
    cases = [
        (robot.random_configuration(rng), rng.normal(size=nv), rng.normal(size=nv), rng.normal(size=nv))
        for _ in range(3)
    ]
    check_against_pinocchio(robot, cases, rng)


#: a continuous revolute joint about an unaligned axis can only be built from a model file
URDF_UNBOUNDED_UNALIGNED = """<robot name="unbounded_unaligned">
  <link name="base"/>
  <link name="a"><inertial><origin xyz="0.1 -0.2 0.3" rpy="0.3 0.2 0.1"/><mass value="1.3"/>
    <inertia ixx="0.02" ixy="0.001" ixz="-0.002" iyy="0.03" iyz="0.003" izz="0.04"/></inertial></link>
  <link name="b"><inertial><origin xyz="0.0 0.1 -0.4" rpy="0 0 0"/><mass value="0.7"/>
    <inertia ixx="0.01" ixy="0" ixz="0" iyy="0.02" iyz="0" izz="0.015"/></inertial></link>
  <joint name="j1" type="continuous"><parent link="base"/><child link="a"/>
    <origin xyz="0.1 0.2 0.3" rpy="0.1 0.2 0.3"/><axis xyz="0 0.6 0.8"/></joint>
  <joint name="j2" type="continuous"><parent link="a"/><child link="b"/>
    <origin xyz="0.3 0 -0.2" rpy="-0.4 0.1 0.5"/><axis xyz="0.48 0.6 0.64"/></joint>
</robot>"""


def test_unbounded_unaligned_joint(rng: np.random.Generator) -> None:
    robot = robokit.Robot(pin.buildModelFromXML(URDF_UNBOUNDED_UNALIGNED))
    assert {j.shortname() for j in robot.model.joints[1:]} == {"JointModelRevoluteUnboundedUnaligned"}
    cases = [(robot.random_configuration(rng), *rng.normal(size=(3, 2))) for _ in range(3)]
    check_against_pinocchio(robot, cases, rng)
    data = robot.model.createData()
    for q, v, a, _ in cases:  # a circle joint: Lagrange applies too (measured ≤ 2.0e-12 over 600 samples)
        assert rel_err(td.lagrange_equations(robot, q, v, a), pin.rnea(robot.model, data, q, v, a)) < 4e-11


def test_kinetic_energy_armature_quirk(rng: np.random.Generator) -> None:
    """pin.computeKineticEnergy (4.1) leaves the armature of RevoluteUnaligned and HelicalUnaligned joints
    out of T, while crba/rnea/aba include it; the textbook T is ½ q̇ᵀ M q̇ with M = pin.crba."""
    robot = build_tree(CONSTANT_S_KINDS)
    model, data = robot.model, robot.model.createData()
    q, v = robot.random_configuration(rng), rng.normal(size=model.nv)
    T = td.kinetic_energy(robot, q, v)
    missing = sum(
        0.5 * model.armature[j.idx_v] * v[j.idx_v] ** 2
        for j in model.joints[1:]
        if j.shortname() in ("JointModelRevoluteUnaligned", "JointModelHelicalUnaligned")
    )
    assert missing > 1e-4
    assert abs(T - missing - pin.computeKineticEnergy(model, data, q, v)) < 1e-12 * T


@pytest.mark.parametrize("name", list(SAMPLES))
def test_mass_matrix_symmetric_positive_definite(name: str, rng: np.random.Generator) -> None:
    robot = cached_robot(name)
    for q, *_ in samples(name, rng):
        M = td.mass_matrix(robot, q)
        np.testing.assert_array_equal(M, M.T)  # built symmetric block by block
        assert np.linalg.eigvalsh(M).min() > 1e-6


@pytest.mark.parametrize("name", list(SAMPLES))
def test_mdot_minus_2c_skew(name: str, rng: np.random.Generator) -> None:
    """Ṁ − 2C skew-symmetric, Ṁ = d/ds M(q ⊕ s q̇) by extrapolated central differences with the step
    h = 1e-3/‖q̇‖ (q moves 1e-3 along q̇/‖q̇‖ whatever the speed: the error scales with ‖q̇‖ only).
    Measured over seeds 0–59 of these samples: max |N + Nᵀ| / (max(1, ‖M‖∞) ‖q̇‖) = 2.3e-12 (panda; plain
    differences at h = 1e-5: 1.2e-9, and ∝ ‖q̇‖³)."""
    robot = cached_robot(name)
    largest = 0.0
    for q, v, _, _ in samples(name, rng):
        speed = float(np.linalg.norm(v))
        Mdot = derivative(robot, lambda x: td.mass_matrix(robot, x), q, v, 1e-3 / speed)
        N = Mdot - 2 * td.coriolis_matrix(robot, q, v)
        assert np.abs(N + N.T).max() < 2e-11 * max(1.0, np.abs(td.mass_matrix(robot, q)).max()) * speed
        largest = max(largest, float(np.abs(N).max()))
    assert largest > 1e-3  # not skew by being zero


@pytest.mark.parametrize("name", ["planar_3r", "panda", "ur5"])
def test_coriolis_is_christoffel(name: str, rng: np.random.Generator) -> None:
    """On vector-space robots C_kj = Σᵢ Γᵢⱼₖ q̇ᵢ, Γᵢⱼₖ = ½(∂ᵢM_kj + ∂ⱼM_ki − ∂ₖM_ij), ∂M extrapolated central
    differences (h = ``FD_STEP``; measured ≤ 9.3e-13 over seeds 0–59)."""
    robot = cached_robot(name)
    nv = robot.model.nv
    q, v = robot.random_configuration(rng), rng.normal(size=nv)
    dM = np.array([derivative(robot, lambda x: td.mass_matrix(robot, x), q, e, FD_STEP) for e in np.eye(nv)])
    gamma = 0.5 * (dM.transpose(1, 2, 0) + dM.transpose(1, 0, 2) - dM)  # [k, j, i] = Γᵢⱼₖ
    assert rel_err(td.coriolis_matrix(robot, q, v), gamma @ v) < 1e-11


def test_coriolis_is_not_christoffel_with_quasi_velocities(rng: np.random.Generator) -> None:
    """A free-flyer's v is a body twist, not q̇: the free cube's M is constant (zero Christoffel symbols)
    while C q̇ = nle − G ≠ 0 (the ω × m v, ω × I ω terms), and C is what carries them."""
    robot = cached_robot("free_cube")
    q, v = robot.random_configuration(rng), rng.normal(size=6)
    dM = np.array([derivative(robot, lambda x: td.mass_matrix(robot, x), q, e, FD_STEP) for e in np.eye(6)])
    assert np.abs(dM).max() < 1e-12
    C = td.coriolis_matrix(robot, q, v)
    assert np.abs(C @ v).max() > 0.1
    assert rel_err(C @ v, td.nonlinear_effects(robot, q, v) - td.gravity(robot, q)) < EXACT


@pytest.mark.parametrize("name", list(SAMPLES))
def test_coriolis_and_gravity_decompose_nle(name: str, rng: np.random.Generator) -> None:
    robot = cached_robot(name)
    for q, v, _, _ in samples(name, rng):
        nle = td.nonlinear_effects(robot, q, v)
        assert rel_err(td.coriolis_matrix(robot, q, v) @ v + td.gravity(robot, q), nle) < EXACT
        zero = np.zeros(robot.model.nv)
        assert rel_err(td.inverse_dynamics(robot, q, v, zero), nle) < EXACT


@pytest.mark.parametrize("name", list(SAMPLES))
def test_gravity_is_gradient_of_potential(name: str, rng: np.random.Generator) -> None:
    """G(q) = ∂V/∂q (tangent increments), extrapolated central differences, h = ``FD_STEP`` (measured
    ≤ 1.9e-12 relative over seeds 0–59 on every robot; plain h = 1e-5: 1.8e-10, rounding ε|V|/h)."""
    robot = cached_robot(name)
    q = robot.random_configuration(rng)
    dV = [
        derivative(robot, lambda x: td.potential_energy(robot, x), q, e, FD_STEP)
        for e in np.eye(robot.model.nv)
    ]
    assert rel_err(dV, td.gravity(robot, q)) < 2e-11


@pytest.mark.parametrize("name", list(SAMPLES))
def test_aba_inverts_rnea(name: str, rng: np.random.Generator) -> None:
    robot = cached_robot(name)
    for q, v, _, tau in samples(name, rng):
        f, _ = forces(robot, rng)
        ddq = td.forward_dynamics(robot, q, v, tau, forces=f)
        assert rel_err(td.inverse_dynamics(robot, q, v, ddq, forces=f), tau) < ROUND_TRIP
        assert rel_err(td.forward_dynamics_naive(robot, q, v, tau, forces=f), ddq) < EXACT
        M = td.mass_matrix(robot, q)
        bias = td.inverse_dynamics(robot, q, v, np.zeros(robot.model.nv), forces=f)
        assert rel_err(M @ ddq + bias, tau) < ROUND_TRIP


def test_forces_are_minus_jacobian_transpose_force(rng: np.random.Generator) -> None:
    """A force fᵢ on joint i's own frame (LOCAL) enters τ as −Jᵢᵀ fᵢ (Jᵢ the LOCAL joint Jacobian)."""
    robot = cached_robot("talos")
    model, data = robot.model, robot.model.createData()
    q, v, a = robot.random_configuration(rng), rng.normal(size=model.nv), rng.normal(size=model.nv)
    f, F = forces(robot, rng)
    pin.computeJointJacobians(model, data, q)
    expected = td.inverse_dynamics(robot, q, v, a) - sum(
        pin.getJointJacobian(model, data, i, pin.LOCAL).T @ F[i].vector for i in range(1, model.njoints)
    )
    assert rel_err(td.inverse_dynamics(robot, q, v, a, forces=f), expected) < EXACT
    on_universe = {**f, 0: rng.normal(size=6) * 100}  # frame 0 is the universe's: it does not move
    np.testing.assert_array_equal(
        td.inverse_dynamics(robot, q, v, a, forces=on_universe), td.inverse_dynamics(robot, q, v, a, forces=f)
    )
    by_name = {model.frames[k].name: x.tolist() for k, x in f.items()}  # names and lists work as well
    np.testing.assert_array_equal(
        td.inverse_dynamics(robot, q, v, a, forces=by_name), td.inverse_dynamics(robot, q, v, a, forces=f)
    )


def test_potential_energy_sign() -> None:
    """V = Σ mᵢ 9.81 zᵢ: the straight-down double pendulum sits at V = −9.81 (0.5 + 1.5) = −19.62 J."""
    robot = cached_robot("planar_double_pendulum")
    down = td.double_pendulum_configuration(np.zeros(2))
    np.testing.assert_array_equal(down, pin.neutral(robot.model))
    assert abs(td.potential_energy(robot, down) + 19.62) < 1e-12
    up = td.double_pendulum_configuration(np.array([np.pi, 0.0]))
    assert abs(td.potential_energy(robot, up) - 19.62) < 1e-12
    np.testing.assert_allclose(td.center_of_mass(robot, up), [0.0, 0.0, 1.0], atol=1e-15)


@pytest.mark.parametrize("name", PLANAR)
def test_lagrange_equals_rnea(name: str, rng: np.random.Generator) -> None:
    """Euler–Lagrange from T and V (∂M/∂q, ∂V/∂q extrapolated central differences, h = 2e-3): measured
    ≤ 3.8e-12 relative over seeds 0–199 of these samples (800 per arm, |q̇ᵢ| up to ~8 rad/s)."""
    robot = cached_robot(name)
    model, data = robot.model, robot.model.createData()
    for q, v, a, _ in samples(name, rng):
        tau = pin.rnea(model, data, q, 2 * v, a)
        assert rel_err(td.lagrange_equations(robot, q, 2 * v, a), tau) < 4e-11


def test_lagrange_other_vector_space_joints(rng: np.random.Generator) -> None:
    """Spherical ZYX, universal, ellipsoid, helical, translation... (v = q̇): Lagrange still equals RNEA,
    although the recursive textbook algorithms refuse these joints (measured ≤ 2.2e-12 over 400 samples)."""
    robot = build_tree(VECTOR_SPACE_KINDS)
    model, data = robot.model, robot.model.createData()
    for _ in range(2):
        q, v, a = robot.random_configuration(rng), rng.normal(size=model.nv), rng.normal(size=model.nv)
        assert rel_err(td.lagrange_equations(robot, q, v, a), pin.rnea(model, data, q, v, a)) < 4e-11
    assert rel_err(td.potential_energy(robot, q), pin.computePotentialEnergy(model, data, q)) < EXACT
    assert rel_err(td.center_of_mass(robot, q), pin.centerOfMass(model, data, q)) < EXACT


def planar_arm(seed: int, *, axis2_sign: float = 1.0, tilt: float = 0.0) -> robokit.Robot:
    """A general planar arm of two revolute joints (RevoluteUnaligned) with parallel axes: random placement of
    joint 1 (gravity partly along the axes), random ¹P₂ (rotation and offsets, along the axes too), centres
    of mass off the rods and out of the plane, full random inertia tensors. ``axis2_sign`` = −1 makes the
    axes antiparallel, ``tilt`` [rad] turns joint 2's axis away from parallel."""
    gen = np.random.default_rng(seed)
    model = pin.Model()
    a1 = gen.normal(size=3)
    a1 /= np.linalg.norm(a1)
    j1 = model.addJoint(
        0,
        pin.JointModelRevoluteUnaligned(a1),
        pin.SE3(pin.exp3(gen.normal(size=3)), gen.normal(size=3)),
        "shoulder",
    )
    R12 = pin.exp3(gen.normal(size=3))
    a2 = R12.T @ (axis2_sign * a1)
    normal = np.cross(a2, gen.normal(size=3))
    a2 = pin.exp3(tilt * normal / np.linalg.norm(normal)) @ a2
    j2 = model.addJoint(j1, pin.JointModelRevoluteUnaligned(a2), pin.SE3(R12, gen.normal(size=3)), "elbow")
    for jid in (j1, j2):
        A = gen.normal(size=(3, 3))
        inertia = pin.Inertia(
            gen.uniform(0.5, 2.0), gen.normal(size=3) * 0.5, 0.1 * A @ A.T + 0.01 * np.eye(3)
        )
        model.appendBodyToJoint(jid, inertia, pin.SE3.Identity())
    return robokit.Robot(model, name=f"planar_arm_{seed}")


def check_closed_form(robot: robokit.Robot, rng: np.random.Generator, n: int = 6) -> None:
    model, data = robot.model, robot.model.createData()
    params = td.double_pendulum_parameters(robot)
    for k in range(n):
        q = robot.random_configuration(rng) if k else pin.neutral(model)
        v, a = rng.normal(size=2) * 3, rng.normal(size=2)
        theta = td.double_pendulum_angles(robot, q)
        tau = td.double_pendulum_closed_form(theta, v, a, **params._asdict())
        assert rel_err(tau, pin.rnea(model, data, q, v, a)) < EXACT
        assert rel_err(tau, td.inverse_dynamics(robot, q, v, a)) < EXACT


def test_double_pendulum_closed_form(rng: np.random.Generator) -> None:
    robot = cached_robot("planar_double_pendulum")
    params = td.double_pendulum_parameters(robot)
    assert params == td.DoublePendulum(
        m1=1.0, m2=1.0, l1=1.0, r1=0.5, r2=0.5, I1=0.0834333, I2=0.0834333, g=9.81
    )  # hanging rods: every rest direction 0
    check_closed_form(robot, rng)
    for _ in range(3):
        q = robot.random_configuration(rng)
        np.testing.assert_allclose(
            td.double_pendulum_configuration(td.double_pendulum_angles(robot, q)), q, atol=1e-15
        )
    # near-singular: stretched upside down, where the gravity torques vanish and change sign
    q_up = td.double_pendulum_configuration(np.array([np.pi - 1e-9, 0.0]))
    tau_up = td.double_pendulum_closed_form(
        td.double_pendulum_angles(robot, q_up), [0, 0], [0, 0], **params._asdict()
    )
    assert rel_err(tau_up, td.gravity(robot, q_up)) < EXACT
    assert np.all(np.abs(tau_up) < 1e-7)


def test_double_pendulum_closed_form_on_planar_2r(rng: np.random.Generator) -> None:
    """planar_2r: RY joints, rods along +x at q = 0, centres of mass at mid-length: rest directions −π/2
    from the downward vertical (the old closed form, rods hanging, was off by ~19 N·m here)."""
    robot = cached_robot("planar_2r")
    p = td.double_pendulum_parameters(robot)
    assert (p.m1, p.m2, p.l1, p.r1, p.r2, p.g) == (1.0, 0.8, 1.0, 0.5, 0.4, 9.81)
    np.testing.assert_allclose([p.phi1, p.phi12, p.phi2], [-np.pi / 2] * 3, rtol=0, atol=1e-15)
    check_closed_form(robot, rng)
    # stretched horizontally at rest: G = −g (m₁ r₁ + m₂ (l₁ + r₂), m₂ r₂), the largest holding torques
    tau = td.double_pendulum_closed_form([0.0, 0.0], [0, 0], [0, 0], **p._asdict())
    np.testing.assert_allclose(tau, [-9.81 * (0.5 + 0.8 * 1.4), -9.81 * 0.32], rtol=1e-15)


@pytest.mark.parametrize("seed", [0, 1, 2])
def test_double_pendulum_closed_form_on_a_general_planar_arm(seed: int, rng: np.random.Generator) -> None:
    """Unaligned parallel axes, a tilted base, offsets along the axes, centres of mass off the rods, full
    inertia tensors: the closed form reads its planar parameters from the model and equals RNEA."""
    robot = planar_arm(seed)
    p = td.double_pendulum_parameters(robot)
    assert 0 < p.g < 9.81  # gravity is partly along the axes
    assert len({round(x, 6) for x in (p.phi1, p.phi12, p.phi2)}) == 3
    check_closed_form(robot, rng)


def test_double_pendulum_refusals() -> None:
    with pytest.raises(InvalidArgument, match="not parallel"):
        td.double_pendulum_parameters(planar_arm(0, axis2_sign=-1.0))
    with pytest.raises(InvalidArgument, match="not parallel"):
        td.double_pendulum_parameters(planar_arm(0, tilt=1e-6))
    for second in (pin.JointModelPZ(), pin.JointModelHY(0.1), pin.JointModelSpherical()):
        model = pin.Model()
        j1 = model.addJoint(0, pin.JointModelRY(), pin.SE3.Identity(), "j1")
        j2 = model.addJoint(j1, second, pin.SE3(np.eye(3), np.array([0.0, 0.0, -1.0])), "j2")
        for jid in (j1, j2):
            model.appendBodyToJoint(jid, pin.Inertia.FromSphere(1.0, 0.1), pin.SE3.Identity())
        robot = robokit.Robot(model)
        with pytest.raises(UnsupportedJoint, match=rf"'j2' is a {second.shortname()}"):
            td.double_pendulum_parameters(robot)
        with pytest.raises(UnsupportedJoint, match="one angle per revolute joint"):
            td.double_pendulum_angles(robot, pin.neutral(model))  # a length is not an angle
    two_roots = pin.Model()
    for name in ("a", "b"):
        jid = two_roots.addJoint(0, pin.JointModelRY(), pin.SE3.Identity(), name)
        two_roots.appendBodyToJoint(jid, pin.Inertia.FromSphere(1.0, 0.1), pin.SE3.Identity())
    with pytest.raises(InvalidArgument, match="hangs on the universe"):
        td.double_pendulum_parameters(robokit.Robot(two_roots))
    geared = robokit.Robot(pin.Model(cached_robot("planar_2r").model))
    geared.model.armature = np.array([0.0, 0.01])
    with pytest.raises(InvalidArgument, match="armature"):
        td.double_pendulum_parameters(geared)


def test_double_pendulum_angles_on_bounded_revolute() -> None:
    robot = cached_robot("planar_2r")
    np.testing.assert_array_equal(td.double_pendulum_angles(robot, [0.3, -1.2]), [0.3, -1.2])


# -- joints and bad inputs -----------------------------------------------------------------------------------


@pytest.mark.parametrize(
    "joint",
    [
        pin.JointModelSphericalZYX(),
        pin.JointModelUniversal(np.array([1.0, 0.0, 0.0]), AXIS),
        pin.JointModelEllipsoid(0.1, 0.2, 0.3),
    ],
    ids=lambda j: j.shortname(),
)
def test_q_dependent_subspace_unsupported(joint: pin.JointModel) -> None:
    model = pin.Model()
    jid = model.addJoint(0, pin.JointModelRX(), pin.SE3.Identity(), "first")
    jid = model.addJoint(jid, joint, pin.SE3.Identity(), "bad")
    model.appendBodyToJoint(jid, pin.Inertia.FromSphere(1.0, 0.1), pin.SE3.Identity())
    robot = robokit.Robot(model)
    q, v = pin.neutral(model), np.zeros(model.nv)
    calls: list[Callable[[], object]] = [
        lambda: td.inverse_dynamics(robot, q, v, v),
        lambda: td.mass_matrix(robot, q),
        lambda: td.nonlinear_effects(robot, q, v),
        lambda: td.gravity(robot, q),
        lambda: td.coriolis_matrix(robot, q, v),
        lambda: td.forward_dynamics_naive(robot, q, v, v),
        lambda: td.forward_dynamics(robot, q, v, v),
        lambda: td.kinetic_energy(robot, q, v),
    ]
    for call in calls:
        with pytest.raises(UnsupportedJoint, match=rf"'bad' is a {joint.shortname()}"):
            call()
    assert np.isfinite(td.potential_energy(robot, q))  # placements only: every joint type


@pytest.mark.parametrize("name", ["free_cube", "talos", "solo12"])
def test_lagrange_refuses_quasi_velocities(name: str) -> None:
    robot = cached_robot(name)
    zero = np.zeros(robot.model.nv)
    with pytest.raises(UnsupportedJoint, match="JointModelFreeFlyer"):
        td.lagrange_equations(robot, robot.q0, zero, zero)


def _all_calls(robot: robokit.Robot) -> dict[str, Callable[..., object]]:
    return {
        "inverse_dynamics": lambda q, v, a: td.inverse_dynamics(robot, q, v, a),
        "nonlinear_effects": lambda q, v, a: td.nonlinear_effects(robot, q, v),
        "coriolis_matrix": lambda q, v, a: td.coriolis_matrix(robot, q, v),
        "forward_dynamics_naive": lambda q, v, a: td.forward_dynamics_naive(robot, q, v, a),
        "forward_dynamics": lambda q, v, a: td.forward_dynamics(robot, q, v, a),
        "kinetic_energy": lambda q, v, a: td.kinetic_energy(robot, q, v),
        "mass_matrix": lambda q, v, a: td.mass_matrix(robot, q),
        "gravity": lambda q, v, a: td.gravity(robot, q),
        "potential_energy": lambda q, v, a: td.potential_energy(robot, q),
        "center_of_mass": lambda q, v, a: td.center_of_mass(robot, q),
    }


@pytest.mark.parametrize("name", ["panda", "planar_double_pendulum", "talos"])
def test_bad_sizes_and_non_finite(name: str) -> None:
    robot = cached_robot(name)
    nq, nv = robot.model.nq, robot.model.nv
    q, v = robot.q0.copy(), np.zeros(nv)
    takes_v = {
        "inverse_dynamics",
        "nonlinear_effects",
        "coriolis_matrix",
        "forward_dynamics_naive",
        "forward_dynamics",
        "kinetic_energy",
    }
    takes_a = {"inverse_dynamics", "forward_dynamics_naive", "forward_dynamics"}
    for fname, call in _all_calls(robot).items():
        with pytest.raises(DimensionError) as err:
            call(np.zeros(nq + 1), v, v)
        assert (err.value.expected, err.value.received) == ((nq,), (nq + 1,))
        bad_q = q.copy()
        bad_q[-1] = np.nan
        with pytest.raises(NonFiniteInput, match=rf"indices \[{nq - 1}\]"):
            call(bad_q, v, v)
        if fname in takes_v:
            with pytest.raises(DimensionError):
                call(q, np.zeros(nv - 1), v)
            with pytest.raises(NonFiniteInput):
                call(q, np.full(nv, np.inf), v)
        if fname in takes_a:
            with pytest.raises(DimensionError):
                call(q, v, np.zeros((nv, 1)))
            with pytest.raises(NonFiniteInput):
                call(q, v, np.full(nv, np.nan))
    if name in PLANAR:
        with pytest.raises(DimensionError):
            td.lagrange_equations(robot, q, v, np.zeros(nv + 2))


@pytest.mark.parametrize(
    "fn",
    [
        dyn.inverse_dynamics,
        dyn.forward_dynamics,
        td.inverse_dynamics,
        td.forward_dynamics_naive,
        td.forward_dynamics,
    ],
    ids=lambda f: f"{f.__module__.split('.')[1]}.{f.__name__}",
)
def test_bad_forces(fn: Callable[..., np.ndarray]) -> None:
    """The same errors from both layers: ``forces`` must be a mapping frame → six finite numbers."""
    robot = cached_robot("panda")
    q, v = robot.q0, np.zeros(robot.model.nv)
    with pytest.raises(InvalidArgument, match="forces: expected a mapping"):
        fn(robot, q, v, v, forces=[np.zeros(6)] * robot.model.njoints)  # the old per-joint list
    with pytest.raises(InvalidArgument, match="forces: expected a mapping"):
        fn(robot, q, v, v, forces=3.0)
    with pytest.raises(DimensionError, match=r"forces\['panda_hand'\]"):
        fn(robot, q, v, v, forces={"panda_hand": np.zeros(3)})
    with pytest.raises(NonFiniteInput, match=r"forces\['panda_hand'\]"):
        fn(robot, q, v, v, forces={"panda_hand": [0, 0, np.nan, 0, 0, 0]})
    with pytest.raises(FrameNotFound):
        fn(robot, q, v, v, forces={"panda_handle": np.zeros(6)})
    for bad in ("global", "LOCAL", None):
        with pytest.raises(InvalidArgument, match="reference: expected one of"):
            fn(robot, q, v, v, forces=None, reference=bad)  # checked even without forces
    with pytest.raises(TypeError):
        fn(robot, q, v, v, fext=[np.zeros(6)] * robot.model.njoints)  # the old keyword is gone


def test_bad_closed_form_and_parameters() -> None:
    params = td.double_pendulum_parameters(cached_robot("planar_double_pendulum"))._asdict()
    with pytest.raises(DimensionError):
        td.double_pendulum_closed_form(np.zeros(3), np.zeros(2), np.zeros(2), **params)
    with pytest.raises(NonFiniteInput):
        td.double_pendulum_closed_form(np.zeros(2), [np.nan, 0.0], np.zeros(2), **params)
    with pytest.raises(InvalidArgument, match="m1"):
        td.double_pendulum_closed_form(np.zeros(2), np.zeros(2), np.zeros(2), **{**params, "m1": -1.0})
    with pytest.raises(InvalidArgument, match="2"):
        td.double_pendulum_parameters(cached_robot("planar_3r"))
    with pytest.raises(UnsupportedJoint):
        td.double_pendulum_angles(cached_robot("free_cube"), cached_robot("free_cube").q0)
    with pytest.raises(DimensionError):
        td.double_pendulum_configuration(np.zeros(3))


def test_massless_center_of_mass() -> None:
    model = pin.Model()
    model.addJoint(0, pin.JointModelRZ(), pin.SE3.Identity(), "j")
    robot = robokit.Robot(model)
    with pytest.raises(InvalidArgument, match="no mass"):
        td.center_of_mass(robot, np.zeros(1))
    assert td.total_mass(robot) == 0.0


def massless_tip(tip_mass: float = 0.0, armature: float = 0.0) -> robokit.Robot:
    """A pendulum whose second joint carries no body (``tip_mass`` = 0) and no armature: M(q) singular."""
    model = pin.Model()
    j1 = model.addJoint(0, pin.JointModelRY(), pin.SE3.Identity(), "j1")
    model.appendBodyToJoint(j1, pin.Inertia.FromSphere(1.0, 0.1), pin.SE3(np.eye(3), np.array([0, 0, -0.5])))
    j2 = model.addJoint(j1, pin.JointModelRY(), pin.SE3(np.eye(3), np.array([0, 0, -1.0])), "j2")
    if tip_mass:
        model.appendBodyToJoint(
            j2, pin.Inertia.FromSphere(tip_mass, 0.1), pin.SE3(np.eye(3), np.array([0.0, 0.0, -0.5]))
        )
    model.armature = np.array([0.0, armature])
    return robokit.Robot(model, name="massless_tip")


def coaxial_pair() -> robokit.Robot:
    """Two coaxial joints with nothing between them: every column of M is non-zero, yet q̇ = (1, −1, 0)
    moves nothing."""
    model = pin.Model()
    j1 = model.addJoint(0, pin.JointModelRY(), pin.SE3.Identity(), "j1")
    j2 = model.addJoint(j1, pin.JointModelRY(), pin.SE3.Identity(), "j2")
    model.appendBodyToJoint(
        j2, pin.Inertia.FromSphere(1.0, 0.1), pin.SE3(np.eye(3), np.array([0.3, 0, -0.5]))
    )
    j3 = model.addJoint(j2, pin.JointModelRX(), pin.SE3(np.eye(3), np.array([0, 0, -1.0])), "j3")
    model.appendBodyToJoint(j3, pin.Inertia.FromSphere(1.0, 0.1), pin.SE3(np.eye(3), np.array([0, 0, -0.5])))
    return robokit.Robot(model, name="coaxial")


def free_body_with_empty_ball() -> robokit.Robot:
    """A free-flyer carrying a spherical joint with no body on it (a 3-DoF zero block of M)."""
    model = pin.Model()
    base = model.addJoint(0, pin.JointModelFreeFlyer(), pin.SE3.Identity(), "base")
    model.appendBodyToJoint(base, pin.Inertia.FromSphere(1.0, 0.1), pin.SE3.Identity())
    model.addJoint(base, pin.JointModelSpherical(), pin.SE3(np.eye(3), np.array([0, 0, -1.0])), "ball")
    return robokit.Robot(model, name="empty_ball")


@pytest.mark.parametrize(
    ("make", "joints", "reason"),
    [
        (massless_tip, ["j2"], "carry no inertia"),
        (coaxial_pair, ["j1", "j2"], "move no mass together"),
        (free_body_with_empty_ball, ["ball"], "carry no inertia"),
    ],
    ids=["massless_tip", "coaxial", "empty_ball"],
)
def test_singular_mass_matrix_raises(
    make: Callable[[], robokit.Robot], joints: list[str], reason: str, rng: np.random.Generator
) -> None:
    robot = make()
    nv = robot.model.nv
    q, v, tau = robot.random_configuration(rng), rng.normal(size=nv), rng.normal(size=nv)
    M = td.mass_matrix(robot, q)
    assert np.linalg.eigvalsh(M).min() < 1e-14 * np.abs(M).max()  # singular indeed
    for fn in (td.forward_dynamics_naive, td.forward_dynamics):
        with pytest.raises(SingularMassMatrix, match=reason) as err:
            fn(robot, q, v, tau)
        assert err.value.joints == joints
        for name in joints:
            assert repr(name) in str(err.value)
        assert isinstance(err.value, ValueError)
    # the other algorithms need no inverse of M
    assert np.all(np.isfinite(td.inverse_dynamics(robot, q, v, tau)))
    assert np.isfinite(td.kinetic_energy(robot, q, v))


@pytest.mark.parametrize(("tip_mass", "armature"), [(0.0, 1e-3), (1e-9, 0.0)], ids=["armature", "tiny_mass"])
def test_nearly_singular_mass_matrix_is_solved(
    tip_mass: float, armature: float, rng: np.random.Generator
) -> None:
    """An armature alone makes M regular; a tip of 1 µg is ill-conditioned (cond M ~ 1e9) but regular: both
    solve, and agree with pin.aba and with RNEA."""
    robot = massless_tip(tip_mass, armature)
    model, data = robot.model, robot.model.createData()
    for _ in range(3):
        q, v, tau = robot.random_configuration(rng), rng.normal(size=2), rng.normal(size=2)
        ddq = pin.aba(model, data, q, v, tau)
        for fn in (td.forward_dynamics_naive, td.forward_dynamics):
            got = fn(robot, q, v, tau)
            # measured over 300 samples: ≤ 6e-16 against pin.aba, ≤ 3.1e-15 through RNEA (relative)
            assert rel_err(got, ddq) < EXACT
            assert rel_err(td.inverse_dynamics(robot, q, v, got), tau) < EXACT


# -- one naming rule: the same concept has the same name and signature in both layers -----------------------

#: The concepts that robokit.dynamics and robokit.textbook.dynamics both have.
SHARED = [
    "inverse_dynamics",
    "forward_dynamics",
    "mass_matrix",
    "coriolis_matrix",
    "gravity",
    "nonlinear_effects",
    "kinetic_energy",
    "potential_energy",
    "mechanical_energy",
    "center_of_mass",
    "total_mass",
    "joint_forces",
]


def test_same_names_and_signatures_in_both_layers() -> None:
    """Every public name the two layers share takes the same parameters (names, kinds, defaults, order);
    ``forward_dynamics`` is ABA in both, the naive route has a name of its own."""
    assert set(dyn.__all__) & set(td.__all__) == set(SHARED)
    for name in SHARED:
        fast, textbook = inspect.signature(getattr(dyn, name)), inspect.signature(getattr(td, name))
        shape = [(p.name, p.kind, p.default) for p in fast.parameters.values()]
        assert shape == [(p.name, p.kind, p.default) for p in textbook.parameters.values()], name
    naive = inspect.signature(td.forward_dynamics_naive)
    assert list(naive.parameters) == list(inspect.signature(td.forward_dynamics).parameters)
    assert not hasattr(td, "articulated_body")


def _shared_call(impl: Any, name: str, robot: robokit.Robot, state: tuple[np.ndarray, ...], f: dict) -> Any:
    q, v, a, tau = state
    calls: dict[str, Callable[[], Any]] = {
        "inverse_dynamics": lambda: impl.inverse_dynamics(robot, q, v, a, forces=f, reference="world"),
        "forward_dynamics": lambda: impl.forward_dynamics(
            robot, q, v, tau, forces=f, reference="local_world_aligned"
        ),
        "mass_matrix": lambda: impl.mass_matrix(robot, q),
        "coriolis_matrix": lambda: impl.coriolis_matrix(robot, q, v),
        "gravity": lambda: impl.gravity(robot, q),
        "nonlinear_effects": lambda: impl.nonlinear_effects(robot, q, v),
        "kinetic_energy": lambda: impl.kinetic_energy(robot, q, v),
        "potential_energy": lambda: impl.potential_energy(robot, q),
        "mechanical_energy": lambda: impl.mechanical_energy(robot, q, v),
        "center_of_mass": lambda: impl.center_of_mass(robot, q),
        "total_mass": lambda: impl.total_mass(robot),
        "joint_forces": lambda: [
            np.asarray(getattr(x, "vector", x)) for x in impl.joint_forces(robot, q, f, "world")
        ],
    }
    return calls[name]()


@pytest.mark.parametrize("name", SHARED)
@pytest.mark.parametrize("robot_name", ["panda", "solo12"])
def test_both_layers_agree_through_the_same_call(
    name: str, robot_name: str, rng: np.random.Generator
) -> None:
    """The same call, word for word, on robokit.dynamics and robokit.textbook.dynamics gives the same numbers."""
    robot = cached_robot(robot_name)
    state = samples(robot_name, rng)[-1]
    f = {robot.frame_names[-1]: rng.normal(size=6) * 5, robot.frame_names[3]: rng.normal(size=6)}
    fast, textbook = (_shared_call(impl, name, robot, state, f) for impl in (dyn, td))
    assert rel_err(textbook, fast) < 1e-12
