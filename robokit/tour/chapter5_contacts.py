"""Tour, Chapter 5 (part 2) — contact dynamics (§5.3–5.6): the soft contact's stiffness, rigid bilateral
contacts (five routes to one solution, Delassus' matrix), unilateral contacts with Coulomb friction (stick and
slip, every solver), the relaxed problem's gap, inverse dynamics with contacts, every contact model on one
scene, and the simulator's scenes with their contact forces drawn as arrows."""

from __future__ import annotations

import io
import time
from collections.abc import Callable, Sequence
from dataclasses import dataclass, field
from typing import TYPE_CHECKING, Any

import numpy as np
import pinocchio as pin

from robokit import contact, load
from robokit.contact import Contact
from robokit.contact.relaxed import relaxation_gap
from robokit.contact.unilateral import RELAXED_QP_REGULARIZATION, UNILATERAL_SOLVERS, unilateral
from robokit.simulation import scenes
from robokit.tour import Chapter, Image, Scene

if TYPE_CHECKING:
    from matplotlib.figure import Figure

    from robokit.robot import Robot

#: Time between two frames of the exported animations [s] (the simulations are subsampled to it).
FRAME_DT, FRAME_DT_QUICK = 0.04, 0.1
#: Standard gravity [m/s²] (Pinocchio's models use it).
GRAVITY = 9.81
SOLO_FEET = ("FL_FOOT", "FR_FOOT", "HL_FOOT", "HR_FOOT")
TALOS_FEET = ("left_sole_link", "right_sole_link")
#: Repetitions of the Delassus timings (the median is printed).
DELASSUS_ROUNDS = 21
#: The cube of (c)–(g): side [m], mass [kg], Coulomb's μ (the benchmark's box).
CUBE_SIZE, CUBE_MASS, MU = 0.1, 1.0, 0.5
#: (c) The horizontal pushes, as fractions of μ m g: one below the friction limit (stick), one above (slip).
PUSH_RATIOS = (0.5, 1.5)
#: (d) The regularisations R of the relaxed problem [1/kg] (acceleration level: R is added to G_c).
REGULARIZATIONS = (1e-6, 1e-4, 1e-2, 1e-1)


@dataclass
class Part:
    """What one part of the chapter adds: its lines, images and scenes."""

    lines: list[str] = field(default_factory=list)
    images: list[Image] = field(default_factory=list)
    scenes: list[Scene] = field(default_factory=list)


# -- contacts and forces in the world (for the force arrows) ---------------------------------------------------


def contact_arrows(
    robot: Robot, q: np.ndarray, contacts: Sequence[Contact], forces: np.ndarray
) -> np.ndarray:
    """The contact points and forces of one state in the world: ``(k, 6)`` rows [p_C (3,) [m], f (3,) [N]].

    A point contact's λ = [λ_t1, λ_t2, λ_n] is in the axes R_c = :func:`robokit.contact.contact_rotation`
    (normal), so f = R_c λ; a frame contact's λ = [f; τ] is in C's LOCAL axes, so f = R_C f (the moment is not
    drawn). p_C is the origin of C = the robot frame ∘ the contact's placement (§5.2's J_cᵀλ acts there)."""
    if not contacts:
        return np.zeros((0, 6))
    model = robot.model
    data = model.createData()
    pin.framesForwardKinematics(model, data, q)
    rows, start = [], 0
    for c in contacts:
        oMc = data.oMf[robot.frame_id(c.frame)] * c.placement
        lam = np.asarray(forces[start : start + c.size], dtype=float)
        start += c.size
        world = c.rotation @ lam if c.kind == "point" else oMc.rotation @ lam[:3]
        rows.append(np.concatenate([oMc.translation, world]))
    return np.array(rows)


# -- plots ----------------------------------------------------------------------------------------------------


def _figure(rows: int, size: tuple[float, float]) -> tuple[Figure, np.ndarray]:
    from matplotlib.backends.backend_agg import FigureCanvasAgg  # the Agg backend, no pyplot, no display
    from matplotlib.figure import Figure

    fig = Figure(figsize=size, dpi=100)
    FigureCanvasAgg(fig)
    axes = fig.subplots(rows, 1, squeeze=False).ravel()
    fig.subplots_adjust(left=0.09, right=0.72, bottom=0.09, top=0.93, hspace=0.35)
    return fig, axes


def _png(fig: Figure) -> bytes:
    buffer = io.BytesIO()
    fig.savefig(buffer, format="png")
    return buffer.getvalue()


def _median_s(f: Callable[[], Any], rounds: int) -> float:
    times = []
    for _ in range(rounds):
        t0 = time.perf_counter()
        f()
        times.append(time.perf_counter() - t0)
    return float(np.median(times))


# -- (b) bilateral contacts (§5.4) ----------------------------------------------------------------------------


def solo_feet(mu: float | None = None) -> list[Contact]:
    """Solo-12's four feet as point contacts on the floor (normal +z)."""
    return [Contact(foot, mu=mu, name=foot) for foot in SOLO_FEET]


def talos_feet() -> list[Contact]:
    """Talos's two soles welded to the floor (6-D frame contacts)."""
    return [Contact(foot, kind="frame", name=foot) for foot in TALOS_FEET]


def _delassus_lines(cases: list[tuple[str, Robot, np.ndarray, list[Contact]]], rounds: int) -> list[str]:
    lines = []
    for label, robot, q, contacts in cases:
        dense = contact.delassus(robot, q, contacts, method="dense")
        chol = contact.delassus(robot, q, contacts, method="cholesky")
        t_dense = _median_s(lambda: contact.delassus(robot, q, contacts, method="dense"), rounds)  # noqa: B023
        t_chol = _median_s(lambda: contact.delassus(robot, q, contacts, method="cholesky"), rounds)  # noqa: B023
        eig = np.linalg.eigvalsh(dense)
        lines.append(
            f"  {label}: G_c {dense.shape[0]}×{dense.shape[1]}, eigenvalues in [{eig[0]:.2e}, {eig[-1]:.2e}]; "
            f"dense J_c M⁻¹ J_cᵀ vs constraint Cholesky (§5.4.3): max |ΔG| = "
            f"{np.max(np.abs(dense - chol)):.1e}, {t_dense * 1e6:.0f} µs vs {t_chol * 1e6:.0f} µs"
        )
    return lines


def bilateral_part(quick: bool) -> Part:
    solo = load("solo12")
    talos = load("talos")
    rounds = 5 if quick else DELASSUS_ROUNDS
    cases = [
        (f"Solo-12, four feet (point, nv = {solo.nv})", solo, solo.q0, solo_feet()),
        (f"Talos, two soles (frame, nv = {talos.nv})", talos, talos.q0, talos_feet()),
    ]
    lines = ["(b) Rigid bilateral contacts (§5.4), at the robots' reference postures:"]
    lines += _delassus_lines(cases, rounds)
    return Part(lines)


# -- (c) unilateral contacts with friction (§5.5.1) and (d) the relaxed problem (§5.5.2) ----------------------


def cube_corners(size: float, mu: float) -> list[Contact]:
    """The four bottom corners of the cube of :func:`robokit.simulation.scenes.cube_drop` (frame
    ``box_0_link`` at its centre) as point contacts on the floor, Coulomb's μ."""
    h = 0.5 * size
    return [
        Contact("box_0_link", pin.SE3(np.eye(3), np.array([sx * h, sy * h, -h])), mu=mu, name=f"corner_{i}")
        for i, (sx, sy) in enumerate(((1, 1), (1, -1), (-1, 1), (-1, -1)))
    ]


def resting_cube() -> tuple[Robot, np.ndarray, list[Contact], float]:
    """The cube of :func:`~robokit.simulation.scenes.cube_drop` resting on the floor, its four bottom corners
    as contacts: (robot, q, contacts, m g [N])."""
    robot, q, _ = scenes.cube_drop(height=0.5 * CUBE_SIZE, size=CUBE_SIZE, mass=CUBE_MASS, mu=MU)
    return robot, q, cube_corners(CUBE_SIZE, MU), CUBE_MASS * GRAVITY


def push(robot: Robot, force: float) -> np.ndarray:
    """τ of a horizontal push ``force`` [N] along world x at the cube's centre (its free-flyer's joint torque:
    the force in the body's axes, which are the world's at rest)."""
    tau = np.zeros(robot.nv)
    tau[0] = force
    return tau


def unilateral_part() -> Part:
    robot, q, corners, weight = resting_cube()
    v = np.zeros(robot.nv)
    limit = MU * weight
    lines = [
        f"(c) Unilateral contacts with Coulomb friction (§5.5.1): the {CUBE_MASS:g} kg, {CUBE_SIZE:g} m cube on "
        f"its four bottom corners (μ = {MU:g}, G_c {3 * len(corners)}×{3 * len(corners)} of rank 6: redundant), "
        f"pushed along x at its centre; μ m g = {limit:.3f} N",
        "  solver           push   q̈_x [m/s²] (Coulomb)   q̈_z [m/s²]  iterations  complementarity   cone"
        "      time",
    ]
    for ratio in PUSH_RATIOS:
        force = ratio * limit
        expected = max(force - limit, 0.0) / CUBE_MASS
        tau = push(robot, force)
        for solver in UNILATERAL_SOLVERS:
            sol = unilateral(robot, q, v, tau, corners, solver=solver)
            assert sol.acceleration is not None
            a = sol.acceleration
            r = sol.residuals
            lines.append(
                f"  {solver:15s} {ratio:4.1f} μmg {a[0]:+9.5f} ({expected:+.5f})   {a[2]:+9.1e}   {sol.iterations:7d}"
                f"       {r.complementarity:9.1e}   {r.cone:7.1e}  {sol.time_s * 1e3:5.1f} ms"
            )
    lines.append(
        "  relaxed_qp is §5.5.2's relaxation (R = "
        f"{RELAXED_QP_REGULARIZATION:g}, friction pyramid), not the NCP: under the slip it lifts the cube (q̈_z > 0)"
    )
    return Part(lines)


def relaxed_part() -> Part:
    robot, q, corners, weight = resting_cube()
    v = np.zeros(robot.nv)
    lines = [
        "(d) The relaxed problem (§5.5.2): min ½λᵀ(G_c + R)λ + λᵀa_{c,f} over the cones, no complementarity; the "
        "cube of (c), against robokit's ADMM on the NCP (σ = G_c λ + a_{c,f}, the true contact acceleration):",
        "  push      NCP ‖σ_T‖   R [1/kg]   ‖Δq̈‖∞     ‖σ_T‖ (slip)  −σ_n (sinking)  σ_n (lift)  complementarity",
    ]
    cone_gap = 0.0
    for ratio in PUSH_RATIOS:
        tau = push(robot, ratio * MU * weight)
        gaps = relaxation_gap(robot, q, v, tau, corners, REGULARIZATIONS, cone="exact")
        flat = relaxation_gap(robot, q, v, tau, corners, REGULARIZATIONS, cone="pyramid")
        cone_gap = max(
            cone_gap, max(abs(a.motion_gap - b.motion_gap) for a, b in zip(gaps, flat, strict=True))
        )
        for k, g in enumerate(gaps):
            head = f"{ratio:g} μmg   {g.reference_slip:9.2e}" if k == 0 else " " * 19
            lines.append(
                f"  {head}   {g.regularization:7.0e}   {g.motion_gap:8.2e}   {g.slip:10.2e}   {g.sinking:12.2e}"
                f"   {g.lift:10.2e}   {g.complementarity:10.2e}"
            )
    lines += [
        "  sticking: the relaxed cube slides at rest (‖σ_T‖ ∝ R) and sinks (−σ_n ∝ R); sliding: it slides slower "
        "than Coulomb's law and lifts off (σ_n = μ‖σ_T‖) even as R → 0: no complementarity, no Signorini",
        f"  exact cones (ADMM) vs the friction pyramid (ProxSuite QP): ‖Δq̈‖∞ gaps within {cone_gap:.1e} (the "
        "push is along one of the pyramid's axes)",
    ]
    return Part(lines)


def build(quick: bool = False) -> Chapter:
    parts = [bilateral_part(quick), unilateral_part(), relaxed_part()]
    lines: list[str] = [
        "M q̈ + C(q, q̇)q̇ + G(q) = τ + J_cᵀλ (§5.2); each model of §5.3–5.5 is one way to find λ, "
        "G_c = J_c M⁻¹ J_cᵀ is Delassus' matrix, a_{c,f} = J_c q̈_f + γ_c the free contact acceleration."
    ]
    images: list[Image] = []
    scenes: list[Scene] = []
    for part in parts:
        lines += part.lines
        images += part.images
        scenes += part.scenes
    return Chapter("5", "Dynamics (part 2): contact dynamics", lines, scenes, images)
