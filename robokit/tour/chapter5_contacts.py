"""Tour, Chapter 5 (part 2) — contact dynamics (§5.3–5.6): the soft contact's stiffness, rigid bilateral
contacts (five routes to one solution, Delassus' matrix), unilateral contacts with Coulomb friction (stick and
slip, every solver), the relaxed problem's gap, inverse dynamics with contacts, every contact model on one
scene, and the simulator's scenes with their contact forces drawn as arrows."""

from __future__ import annotations

import io
import math
import time
from collections.abc import Callable, Sequence
from dataclasses import dataclass, field
from typing import TYPE_CHECKING, Any

import numpy as np
import pinocchio as pin

from robokit import contact, dynamics, load
from robokit.contact import Contact
from robokit.contact.bilateral import BILATERAL_METHODS, bilateral, contact_rank
from robokit.contact.inverse_dynamics import AccelerationTask, InverseDynamics
from robokit.contact.soft import largest_stable_step, measure_stable_step
from robokit.ik.configuration import Configuration
from robokit.ik.tasks import ComTask, OrientationTask, PostureTask
from robokit.simulation import SimulationResult, Simulator, scenes
from robokit.tour import Chapter, Image, Scene
from robokit.viewer import Viewer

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
#: Seed of (b)'s random velocities and torques.
BILATERAL_SEED = 3
#: The cube of (c)–(g): side [m], mass [kg], Coulomb's μ (the benchmark's box).
CUBE_SIZE, CUBE_MASS, MU = 0.1, 1.0, 0.5
#: (c) The horizontal pushes, as fractions of μ m g: one below the friction limit (stick), one above (slip).
PUSH_RATIOS = (0.5, 1.5)
#: (d) The regularisations R of the relaxed problem [1/kg] (acceleration level: R is added to G_c).
REGULARIZATIONS = (1e-6, 1e-4, 1e-2, 1e-1)
#: (a) The soft contact's sweep: stiffnesses k [N/m] (those measured in quick mode), the damping b [N·s/m], the
#: measurement's run length (steps), relative tolerance, and the initial normal velocity it starts with [m/s].
SOFT_STIFFNESSES = (1e3, 1e4, 1e5, 1e6)
SOFT_MEASURED, SOFT_MEASURED_QUICK = (1e4, 1e5, 1e6), (1e5,)
#: The plot's predicted curve: k from 10^a to 10^b [N/m]; its slope is fitted where k ≥ SOFT_STIFF [N/m].
SOFT_PLOT_DECADES, SOFT_STIFF = (2.0, 7.0), 1e5
SOFT_DAMPING = 20.0
SOFT_MEASURE_STEPS, SOFT_MEASURE_RTOL, SOFT_KICK = 150, 2e-2, -0.01
#: (f) The model comparison: the step [s], the drop (centre height [m], horizontal speed [m/s]), the run [s],
#: the soft model's two stiffnesses [N/m] and damping [N·s/m], the relaxed model's two R [s/kg].
COMPARE_DT = 2e-3
DROP_HEIGHT, DROP_SPEED = 0.07, 1.5
COMPARE_DURATION, COMPARE_DURATION_QUICK = 0.5, 0.4
COMPARE_STIFFNESSES, COMPARE_SOFT_DAMPING = (2e3, 2e4), 100.0
COMPARE_REGULARIZATIONS = (1e-6, 1e-3)
#: The cube has landed once its lowest corner is this close to the floor [m] (the hops are measured after).
LANDED = 1e-4
#: (g) The scenes: the step [s]; the incline's angles [rad] (one sticks, one slides) and run [s]; the boxes; the pendulum's run [s]; the arrows' scales [N per m drawn].
SCENE_DT = 2e-3
INCLINE_ANGLES = (0.3, 0.6)
INCLINE_DURATION, INCLINE_DURATION_QUICK = 1.0, 0.5
#: A contact at most this far apart counts as touching [m].
TOUCHING = 1e-9
BOXES, BOXES_DURATION, BOXES_DURATION_QUICK = 8, 1.0, 0.5
PENDULUM_DURATION = 3.0
CUBE_ARROW_N_PER_M, PENDULUM_ARROW_N_PER_M = 20.0, 100.0
#: (e) Solo-12's sway: Coulomb's μ, the CoM's amplitude [m] and period [s], the tasks' K_p [1/s²] (K_v = 2√K_p),
#: the posture task (on the joints only: zero weight on the base's six coordinates), the simulator's step and
#: the run's duration [s], and the arrows' scale [N per m drawn].
SOLO_MU = 0.8
SWAY_AMPLITUDE, SWAY_PERIOD, SWAY_KP = 0.03, 1.0, 100.0
SWAY_POSTURE_KP, SWAY_POSTURE_WEIGHT = 10.0, 1e-4
SOLO_DT, SOLO_DURATION, SOLO_DURATION_QUICK = 5e-3, 2.0, 1.5
SOLO_ARROW_N_PER_M = 40.0


@dataclass
class Part:
    """What one part of the chapter adds: its lines, images and scenes."""

    lines: list[str] = field(default_factory=list)
    images: list[Image] = field(default_factory=list)
    scenes: list[Scene] = field(default_factory=list)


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


# -- (a) the soft contact's stiffness lesson (§5.3) ----------------------------------------------------------


def sprung_cube() -> tuple[Robot, np.ndarray, list[Contact]]:
    """The cube on four soft corners, each anchored on the floor below it (so p is its height,
    :func:`robokit.contact.gap`): (robot, q resting on the corners, contacts)."""
    robot, q, _ = scenes.cube_drop(height=0.5 * CUBE_SIZE, size=CUBE_SIZE, mass=CUBE_MASS, mu=MU)
    corners = []
    for c in cube_corners(CUBE_SIZE, MU):
        below = c.placement.translation * np.array([1.0, 1.0, 0.0])
        corners.append(Contact(c.frame, c.placement, mu=MU, anchor=pin.SE3(np.eye(3), below), name=c.name))
    return robot, q, corners


def equilibrium(q: np.ndarray, stiffness: float) -> np.ndarray:
    """The resting q of :func:`sprung_cube` lowered by the springs' static sink m g / 4k."""
    out = q.copy()
    out[2] -= CUBE_MASS * GRAVITY / (4.0 * stiffness)
    return out


@dataclass(frozen=True)
class StableSteps:
    """(a)'s sweep: per stiffness k, the predicted bounds and (for some) the measured one [s]."""

    stiffness: np.ndarray
    predicted: np.ndarray  #: the coupled bound (largest eigenvalue of the sprung block of G_c)
    per_contact: np.ndarray  #: one corner alone (its own diagonal block)
    undamped: np.ndarray  #: 2/ω
    omega: np.ndarray
    zeta: np.ndarray
    measured: np.ndarray  #: NaN where not measured


def stable_steps(stiffnesses: Sequence[float] | np.ndarray, measured: Sequence[float]) -> StableSteps:
    """:func:`robokit.contact.soft.largest_stable_step` for each k, and
    :func:`~robokit.contact.soft.measure_stable_step` (bisection on simulated runs) for the k in ``measured``."""
    rows = []
    kick = np.zeros(6)
    kick[2] = SOFT_KICK
    robot, rest, corners = sprung_cube()
    for k in stiffnesses:
        q = equilibrium(rest, k)
        bound = largest_stable_step(robot, q, corners, stiffness=k, damping=SOFT_DAMPING)
        found = math.nan
        if k in measured:
            found = measure_stable_step(
                robot,
                q,
                kick,
                corners,
                stiffness=k,
                damping=SOFT_DAMPING,
                duration=1e-9,  # the run is min_steps long, whatever dt
                min_steps=SOFT_MEASURE_STEPS,
                rtol=SOFT_MEASURE_RTOL,
            )
        rows.append(
            (
                bound.dt,
                float(np.min(bound.per_contact)),
                2.0 / bound.omega,
                bound.omega,
                bound.damping_ratio,
                found,
            )
        )
    a = np.array(rows)
    return StableSteps(np.array(stiffnesses, dtype=float), *(a[:, i] for i in range(6)))


def stable_step_plot(sweep: StableSteps, curve: StableSteps, dt_sim: float) -> bytes:
    """A PNG: the largest stable step against k on log-log axes: the ``curve``'s bounds, ``sweep``'s
    measurements."""
    fig, (ax,) = _figure(1, (10.0, 5.5))
    ax.loglog(curve.stiffness, curve.undamped, ":", color="gray", label="2/ω (no damping)")
    ax.loglog(
        curve.stiffness,
        curve.predicted,
        "-",
        color="tab:blue",
        label="predicted, coupled (largest mode of G_c)",
    )
    ax.loglog(
        curve.stiffness, curve.per_contact, "--", color="tab:green", label="predicted, one corner alone"
    )
    k = sweep.stiffness
    done = np.isfinite(sweep.measured)
    ax.loglog(k[done], sweep.measured[done], "s", color="tab:red", ms=8, label="measured (bisection on runs)")
    ax.axhline(dt_sim, color="black", lw=0.8, ls="-.", label=f"the simulator's Δt = {dt_sim * 1e3:g} ms")
    ax.set_xlabel("stiffness k [N/m]")
    ax.set_ylabel("largest stable Δt [s]")
    ax.set_title(f"Soft contact (§5.3), semi-implicit Euler: Δt_max ∝ k^(−1/2) (b = {SOFT_DAMPING:g} N·s/m)")
    ax.grid(alpha=0.3, which="both")
    ax.legend(loc="center left", bbox_to_anchor=(1.01, 0.5), fontsize=8)
    return _png(fig)


def soft_part(quick: bool) -> Part:
    sweep = stable_steps(SOFT_STIFFNESSES, SOFT_MEASURED_QUICK if quick else SOFT_MEASURED)
    curve = stable_steps(np.logspace(*SOFT_PLOT_DECADES, 21), ())
    stiff = curve.stiffness >= SOFT_STIFF
    slope = float(np.polyfit(np.log(curve.stiffness[stiff]), np.log(curve.predicted[stiff]), 1)[0])
    lines = [
        f"(a) Soft contact (§5.3), λ_n = max(−k p − b ṗ, 0) (5.3.1), the {CUBE_MASS:g} kg cube on four sprung "
        f"corners, b = {SOFT_DAMPING:g} N·s/m: the largest stable step of semi-implicit Euler,",
        "  predicted dt < (2/ω)(√(1 + ζ²) − ζ), ω = √(k g), ζ = b√g/(2√k) (g the largest eigenvalue of the sprung "
        "block of G_c), and measured by bisection on simulated runs:",
        "       k [N/m]    ω [rad/s]     ζ     2/ω [ms]  predicted [ms]  one corner [ms]  measured [ms]",
    ]
    for i, k in enumerate(sweep.stiffness):
        found = f"{sweep.measured[i] * 1e3:10.3f}" if math.isfinite(sweep.measured[i]) else "         —"
        lines.append(
            f"    {k:10.0e}   {sweep.omega[i]:9.1f}   {sweep.zeta[i]:6.3f}   {sweep.undamped[i] * 1e3:8.3f}"
            f"   {sweep.predicted[i] * 1e3:10.3f}   {sweep.per_contact[i] * 1e3:12.3f}    {found}"
        )
    lines.append(
        f"  slope of log Δt_max against log k for k ≥ {SOFT_STIFF:.0e} N/m (where ζ → 0): {slope:.3f}, i.e. "
        f"k^(−1/2): a contact 100× stiffer needs a {10 ** (-2 * slope):.1f}× shorter "
        "step; the rigid limit k → ∞ has no stable step. The measured step is at or above the coupled bound "
        "(conservative), near one corner's"
    )
    image = Image(
        "ch5c_soft_stable_step",
        f"Soft contact: the largest stable time step against the stiffness k (b = {SOFT_DAMPING:g} N·s/m), "
        "predicted and measured",
        stable_step_plot(sweep, curve, COMPARE_DT),
    )
    return Part(lines, [image])


# -- (b) bilateral contacts (§5.4) ----------------------------------------------------------------------------


def solo_feet(mu: float | None = None) -> list[Contact]:
    """Solo-12's four feet as point contacts on the floor (normal +z)."""
    return [Contact(foot, mu=mu, name=foot) for foot in SOLO_FEET]


def talos_feet() -> list[Contact]:
    """Talos's two soles welded to the floor (6-D frame contacts)."""
    return [Contact(foot, kind="frame", name=foot) for foot in TALOS_FEET]


def _delassus_lines(cases: list[tuple[str, Robot, np.ndarray, list[Contact]]], rounds: int) -> list[str]:
    lines = [
        f"  Delassus' matrix G_c = J_c M⁻¹ J_cᵀ, dense (M⁻¹ formed) vs the constraint Cholesky (§5.4.3), time "
        f"the median of {rounds}:"
    ]
    for label, robot, q, contacts in cases:
        dense = contact.delassus(robot, q, contacts, method="dense")
        chol = contact.delassus(robot, q, contacts, method="cholesky")
        t_dense = _median_s(lambda: contact.delassus(robot, q, contacts, method="dense"), rounds)  # noqa: B023
        t_chol = _median_s(lambda: contact.delassus(robot, q, contacts, method="cholesky"), rounds)  # noqa: B023
        eig = np.linalg.eigvalsh(dense)
        lines.append(
            f"    {label}: {dense.shape[0]}×{dense.shape[1]}, eigenvalues in [{eig[0]:.2e}, {eig[-1]:.2e}], "
            f"max |ΔG| = {np.max(np.abs(dense - chol)):.1e}; {t_dense * 1e6:.0f} µs vs {t_chol * 1e6:.0f} µs"
        )
    lines.append(
        "    (at nv ≤ 38 both are bound by Python and Pinocchio's call overhead; `robokit bench contact` times "
        "the scaling)"
    )
    return lines


def _five_methods(label: str, robot: Robot, contacts: list[Contact], rng: np.random.Generator) -> list[str]:
    """The five routes of :func:`robokit.contact.bilateral` at q0 with a seeded random q̇ and τ (zero on a
    free-flyer's coordinates), each against the KKT solve (5.4.5)."""
    q = robot.q0
    v = rng.uniform(-0.5, 0.5, robot.nv)
    tau = np.zeros(robot.nv)
    tau[6:] = rng.uniform(-2.0, 2.0, robot.nv - 6)
    sols = {m: bilateral(robot, q, v, tau, contacts, method=m) for m in BILATERAL_METHODS}
    ref = sols["kkt"]
    assert ref.acceleration is not None
    rows = []
    for m, sol in sols.items():
        assert sol.acceleration is not None
        rows.append(
            f"{m} {np.max(np.abs(sol.acceleration - ref.acceleration)):.0e}/"
            f"{np.max(np.abs(sol.forces - ref.forces)):.0e}"
        )
    worst = max(max(s.residuals.dynamics, s.residuals.constraint) for s in sols.values())
    return [
        f"  {label}: max |Δq̈| / |Δλ| against the KKT solve (5.4.5): " + ", ".join(rows[1:]),
        f"    every route converged: {all(s.converged for s in sols.values())}; worst residual "
        f"(‖M q̈ + C q̇ + G − τ − J_cᵀλ‖∞, ‖J_c q̈ + γ_c‖∞) {worst:.1e}",
    ]


def _redundant_cube() -> list[str]:
    """The cube welded to the floor at its four bottom corners (4 × 6 rows, rank 6): the proximal route."""
    robot, q, _ = scenes.cube_drop(height=0.5 * CUBE_SIZE, size=CUBE_SIZE, mass=CUBE_MASS, mu=MU)
    corners = [Contact(c.frame, c.placement, kind="frame", name=c.name) for c in cube_corners(CUBE_SIZE, MU)]
    zero = np.zeros(robot.nv)
    sols = {m: bilateral(robot, q, zero, zero, corners, method=m) for m in BILATERAL_METHODS}
    normal = [float(sols["kkt"].force(i)[2]) for i in range(len(corners))]
    status = ", ".join(
        f"{m} {s.iterations} it. {'converged' if s.converged else s.reason}" for m, s in sols.items()
    )
    accel = max(float(np.max(np.abs(s.acceleration))) for s in sols.values() if s.acceleration is not None)
    return [
        f"  the cube welded at its 4 bottom corners (frame contacts: {6 * len(corners)} rows, rank "
        f"{contact_rank(contact.jacobian(robot, q, corners))}): redundant = {sols['kkt'].redundant}, proximal "
        f"ρ = {sols['kkt'].regularization:.2g}:",
        f"    {status}; max |q̈| = {accel:.1e}, normal forces "
        + ", ".join(f"{f:.4f}" for f in normal)
        + f" N (m g / 4 = {CUBE_MASS * GRAVITY / 4:.4f} N, the minimum-norm split)",
    ]


def bilateral_part(quick: bool) -> Part:
    solo = load("solo12")
    talos = load("talos")
    rounds = 5 if quick else DELASSUS_ROUNDS
    cases = [
        (f"Solo-12, four feet (point, nv = {solo.nv})", solo, solo.q0, solo_feet()),
        (f"Talos, two soles (frame, nv = {talos.nv})", talos, talos.q0, talos_feet()),
    ]
    rng = np.random.default_rng(BILATERAL_SEED)
    lines = [
        "(b) Rigid bilateral contacts (§5.4): KKT (5.4.5), Schur λ = −G_c⁻¹a_{c,f}, Pinocchio's "
        "constraintDynamics, the primal QP (5.4.2) and the dual QP (§5.4.4), seeded q̇ and τ at q0:"
    ]
    for label, robot, _, contacts in cases:
        lines += _five_methods(label.split(",")[0], robot, contacts, rng)
    lines += _redundant_cube()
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
        f"its four bottom corners (μ = {MU:g}, G_c {3 * len(corners)}×{3 * len(corners)} of rank "
        f"{contact_rank(contact.jacobian(robot, q, corners))}: redundant), "
        f"pushed along x at its centre; μ m g = {limit:.3f} N",
        "  solver           push   q̈_x [m/s²] (Coulomb)   q̈_z [m/s²]  iterations  complementarity   cone"
        "      time",
    ]
    for ratio in PUSH_RATIOS:
        force = ratio * limit
        expected = max(force - limit, 0.0) / CUBE_MASS
        tau = push(robot, force)
        for solver in contact.UNILATERAL_SOLVERS:
            sol = contact.unilateral(robot, q, v, tau, corners, solver=solver)
            assert sol.acceleration is not None
            a = sol.acceleration
            r = sol.residuals
            lines.append(
                f"  {solver:15s} {ratio:4.1f} μmg {a[0]:+9.5f} ({expected:+.5f})   {a[2]:+9.1e}   {sol.iterations:7d}"
                f"       {r.complementarity:9.1e}   {r.cone:7.1e}  {sol.time_s * 1e3:5.1f} ms"
            )
    lines.append(
        "  relaxed_qp is §5.5.2's relaxation (R = "
        f"{contact.RELAXED_QP_REGULARIZATION:g}, friction pyramid), not the NCP: under the slip it lifts the cube (q̈_z > 0)"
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
        gaps = contact.relaxation_gap(robot, q, v, tau, corners, REGULARIZATIONS, cone="exact")
        flat = contact.relaxation_gap(robot, q, v, tau, corners, REGULARIZATIONS, cone="pyramid")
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
        "push is along t₁, where the 4-facet pyramid's vertex lies on the cone)",
    ]
    return Part(lines)


# -- simulations: energies, penetrations, the force arrows --------------------------------------------------


def energies(robot: Robot, result: SimulationResult) -> np.ndarray:
    """E = T + V ``(len(result),)`` [J] along a simulated motion (§5.1)."""
    return np.array(
        [dynamics.mechanical_energy(robot, q, v) for q, v in zip(result.q, result.v, strict=True)]
    )


def frames(result: SimulationResult, frame_dt: float) -> tuple[np.ndarray, list[np.ndarray], float]:
    """The motion subsampled to about ``frame_dt`` [s] between frames: (configurations, the force arrows of
    each frame, the frames' dt). Frame k shows sample i = k·stride and the contacts and forces of the step
    that starts there (:attr:`SimulationResult.contacts`, world points and R_c λ), of the last step at the
    end."""
    stride = max(1, round(frame_dt / result.dt))
    idx = np.arange(0, len(result), stride)
    arrows = []
    for i in idx:
        if not result.contacts:
            arrows.append(np.zeros((0, 6)))
            continue
        points = result.contacts[min(int(i), len(result.contacts) - 1)]
        arrows.append(np.hstack([points.point, points.world_forces()]) if points.names else np.zeros((0, 6)))
    return np.asarray(result.q[idx]), arrows, stride * result.dt


def _animate(viewer: Viewer, result: SimulationResult, frame_dt: float, newtons_per_m: float) -> None:
    qs, arrows, dt = frames(result, frame_dt)
    viewer.animate(qs, dt=dt, arrows=arrows, arrow_scale=1.0 / newtons_per_m)


# -- (e) inverse dynamics with contacts (§5.6): Solo-12 swaying on its four feet ------------------------------


def sway(t: float | np.ndarray) -> tuple[Any, Any, Any]:
    """The CoM's sideways offset y*(t) = A s(t) sin(ωt) [m], its velocity and acceleration: s the quintic
    ramp 10τ³ − 15τ⁴ + 6τ⁵ (τ = t / period, capped at 1) starts it from rest over the first period."""
    w = 2.0 * np.pi / SWAY_PERIOD
    tau = np.minimum(np.asarray(t, dtype=float) / SWAY_PERIOD, 1.0)
    ramp = tau**3 * (10.0 + tau * (-15.0 + 6.0 * tau))
    d_ramp = np.where(tau < 1.0, 30.0 * tau**2 * (1.0 - tau) ** 2 / SWAY_PERIOD, 0.0)
    dd_ramp = np.where(tau < 1.0, 60.0 * tau * (1.0 - tau) * (1.0 - 2.0 * tau) / SWAY_PERIOD**2, 0.0)
    sin, cos = np.sin(w * np.asarray(t)), np.cos(w * np.asarray(t))
    A = SWAY_AMPLITUDE
    return (
        A * ramp * sin,
        A * (d_ramp * sin + ramp * w * cos),
        A * (dd_ramp * sin + 2.0 * d_ramp * w * cos - ramp * w * w * sin),
    )


def sway_tasks(c0: np.ndarray, q0: np.ndarray, t: float) -> list[AccelerationTask]:
    """The tasks at time t: the centre of mass on c*(t) = c₀ + y*(t) e_y (:func:`sway`; its velocity the
    feed-forward, its acceleration a* of (5.6.2)), the base level, the joints near the standing posture (a
    small weight: what the first two leave free)."""
    y, dy, ddy = (float(x) for x in sway(t))
    e_y = np.array([0.0, 1.0, 0.0])
    com = ComTask(c0 + y * e_y, gain=1.0, velocity=dy * e_y)
    posture = PostureTask(q0, gain=1.0, weights=np.concatenate([np.zeros(6), np.ones(len(q0) - 7)]))
    return [
        AccelerationTask(com, kp=SWAY_KP, acceleration=ddy * e_y),
        AccelerationTask(OrientationTask(np.eye(3), "base_link", gain=1.0), kp=SWAY_KP),
        AccelerationTask(posture, kp=SWAY_POSTURE_KP, weight=SWAY_POSTURE_WEIGHT),
    ]


@dataclass(frozen=True)
class Sway:
    """Solo-12 swaying under the inverse-dynamics QP (closed loop in the NCP simulator)."""

    robot: Robot
    result: SimulationResult
    com: np.ndarray  #: (T, 3) [m]
    target: np.ndarray  #: (T, 3) c*(t) [m]
    solve_s: np.ndarray  #: the QP's time per step [s]
    weight: float  #: m g [N]


def solo_sway(duration: float) -> Sway:
    """Run :func:`robokit.simulation.scenes.solo12_standing` with :class:`InverseDynamics` as the controller."""
    robot, q0, v0 = scenes.solo12_standing(mu=SOLO_MU)
    c0 = Configuration(robot, q0).com().copy()
    controller = InverseDynamics(
        robot, sway_tasks(c0, q0, 0.0), solo_feet(SOLO_MU), schedule=lambda t: sway_tasks(c0, q0, t)
    )
    times: list[float] = []

    def timed(t: float, q: np.ndarray, v: np.ndarray) -> np.ndarray:
        tau = controller(t, q, v)
        assert controller.last is not None
        times.append(controller.last.time_s)
        return tau

    result = Simulator(robot, dt=SOLO_DT).run(q0, v0, duration, controller=timed)
    com = np.array([Configuration(robot, q).com() for q in result.q])
    target = c0 + np.outer(sway(result.t)[0], [0.0, 1.0, 0.0])
    weight = float(sum(i.mass for i in robot.model.inertias)) * GRAVITY
    return Sway(robot, result, com, target, np.array(times), weight)


def inverse_dynamics_part(quick: bool, frame_dt: float) -> Part:
    sway = solo_sway(SOLO_DURATION_QUICK if quick else SOLO_DURATION)
    r = sway.result
    err = np.linalg.norm(sway.com - sway.target, axis=1)
    normal = np.array([c.forces[:, 2] for c in r.contacts])  # (T − 1, 4): the feet always touch
    total = normal.sum(axis=1)
    tangential = np.array([np.hypot(c.forces[:, 0], c.forces[:, 1]) / c.forces[:, 2] for c in r.contacts])
    lines = [
        f"(e) Inverse dynamics with contacts (§5.6): Solo-12 (nv = {sway.robot.nv}) standing on its four feet "
        f"(μ = {SOLO_MU:g}), its centre of mass swaying ±{SWAY_AMPLITUDE * 100:g} cm sideways, period "
        f"{SWAY_PERIOD:g} s: τ from one ProxSuite QP per step (CoM and base-orientation tasks with the law "
        f"(5.6.2), K_p = {SWAY_KP:g}, friction pyramids), closed loop in the NCP simulator, Δt = "
        f"{SOLO_DT * 1e3:g} ms for {r.duration:g} s: success {r.success}",
        f"  (the sway's amplitude ramps up over the first period) CoM error ‖c − c*‖: max {err.max() * 1e3:.2f} "
        f"mm, at the end {err[-1] * 1e3:.2f} mm; the base's y in [{r.q[:, 1].min() * 100:.2f}, "
        f"{r.q[:, 1].max() * 100:.2f}] cm, its height within {np.ptp(r.q[:, 2]) * 1e3:.2f} mm",
        f"  foot normal forces in [{normal.min():.2f}, {normal.max():.2f}] N, their sum in [{total.min():.2f}, "
        f"{total.max():.2f}] N (m g = {sway.weight:.2f} N); largest ‖λ_T‖/λ_n {tangential.max():.3f} "
        f"(< μ = {SOLO_MU:g}); penetration ≤ {r.penetration.max():.1e} m",
        f"  QP solve {np.median(sway.solve_s) * 1e3:.2f} ms (median), simulator step "
        f"{np.median(r.time_s) * 1e3:.2f} ms",
    ]

    def scene(viewer: Viewer) -> None:
        viewer.set_camera(position=(0.9, -0.9, 0.5), target=(0.0, 0.0, 0.15))
        _animate(viewer, r, frame_dt, SOLO_ARROW_N_PER_M)

    title = (
        f"Solo-12 swaying its CoM ±{SWAY_AMPLITUDE * 100:g} cm under the inverse-dynamics QP (§5.6), foot "
        "forces as arrows"
    )
    return Part(lines, scenes=[Scene("ch5c_solo12_standing", title, sway.robot, scene)])


# -- (f) every contact model on one scene (issue §4) --------------------------------------------------------


@dataclass(frozen=True)
class ModelRun:
    """One contact model on the drop-and-slide scene."""

    label: str
    result: SimulationResult
    offset: float  #: t of the run's first sample in the scene [s] (the bilateral run starts at touchdown)
    depth: np.ndarray  #: the lowest corner's depth below the floor per sample [m]
    height: np.ndarray  #: the lowest corner's height above the floor per sample [m] (< 0: penetrating)
    energy: np.ndarray  #: E − E(scene start) per sample [J]


def lowest_corner(q: np.ndarray, size: float) -> np.ndarray:
    """The height of the cube's lowest corner above the floor z = 0 at each configuration ``(T, 7)`` [m]."""
    corners = (
        0.5 * size * np.array([[x, y, z] for x in (-1, 1) for y in (-1, 1) for z in (-1, 1)], dtype=float)
    )
    out = np.empty(len(q))
    for k, x in enumerate(q):
        R = pin.Quaternion(x[6], x[3], x[4], x[5]).toRotationMatrix()
        out[k] = float(np.min(x[2] + corners @ R[2]))
    return out


def drop_and_slide(quick: bool) -> tuple[Robot, list[ModelRun]]:
    """The cube dropped from DROP_HEIGHT with a horizontal speed DROP_SPEED, under every model of §5.3–5.5."""
    robot, q0, v0 = scenes.cube_drop(height=DROP_HEIGHT, size=CUBE_SIZE, mass=CUBE_MASS, mu=MU)
    v0 = v0.copy()
    v0[0] = DROP_SPEED
    duration = COMPARE_DURATION_QUICK if quick else COMPARE_DURATION
    E0 = dynamics.mechanical_energy(robot, q0, v0)
    runs: list[ModelRun] = []

    def add(label: str, result: SimulationResult, offset: float = 0.0) -> None:
        height = lowest_corner(result.q, CUBE_SIZE)
        runs.append(
            ModelRun(label, result, offset, np.maximum(-height, 0.0), height, energies(robot, result) - E0)
        )

    for k in COMPARE_STIFFNESSES:
        sim = Simulator(robot, dt=COMPARE_DT, model="soft", stiffness=k, damping=COMPARE_SOFT_DAMPING)
        add(f"soft, k = {k:.0e} N/m", sim.run(q0, v0, duration))
    for solver, name in (("pinocchio_pgs", "PGS"), ("pinocchio_admm", "ADMM")):
        sim = Simulator(robot, dt=COMPARE_DT, model="ncp", solver=solver)
        add(f"NCP, {name}", sim.run(q0, v0, duration))
    ncp = runs[len(COMPARE_STIFFNESSES)].result
    # bilateral (§5.4) while all contacts are closed: from the NCP run's first step with the four corners on
    # the floor, every corner held where it is
    touch = next(
        i for i, c in enumerate(ncp.contacts) if len(c.names) == 4 and float(c.penetration.min()) > -1e-9
    )
    bilateral_run = Simulator(robot, dt=COMPARE_DT, model="bilateral").run(
        ncp.q[touch], ncp.v[touch], duration - float(ncp.t[touch])
    )
    add("bilateral (from touchdown)", bilateral_run, float(ncp.t[touch]))
    for R in COMPARE_REGULARIZATIONS:
        sim = Simulator(robot, dt=COMPARE_DT, model="relaxed", solver="pyramid", regularization=R)
        add(f"relaxed, R = {R:.0e}", sim.run(q0, v0, duration))
    return robot, runs


def comparison_plot(runs: list[ModelRun]) -> bytes:
    """A PNG: the lowest corner's height, the position x and E − E₀ over time, one curve per model."""
    fig, (height, slide, energy) = _figure(3, (11.0, 8.5))
    for run in runs:
        t = run.result.t + run.offset
        height.plot(t, run.height * 1e3, label=run.label)
        slide.plot(t, run.result.q[:, 0], label=run.label)
        energy.plot(t, run.energy, label=run.label)
    height.set_ylim(-2.5, 12.0)
    height.set_ylabel("lowest corner's height [mm]")
    height.set_title("One drop-and-slide, every contact model: penetration (height < 0), slide, energy")
    slide.set_ylabel("x [m]")
    energy.set_ylabel("E − E₀ [J]")
    energy.set_xlabel("t [s]")
    for ax in (height, slide, energy):
        ax.grid(alpha=0.3)
        ax.legend(loc="center left", bbox_to_anchor=(1.01, 0.5), fontsize=8)
    return _png(fig)


def comparison_part(quick: bool, frame_dt: float) -> Part:
    robot, runs = drop_and_slide(quick)
    lines = [
        f"(f) Every contact model on one scene (Δt = {COMPARE_DT * 1e3:g} ms): the cube dropped from "
        f"{(DROP_HEIGHT - 0.5 * CUBE_SIZE) * 100:g} cm with {DROP_SPEED:g} m/s along x, lands, slides "
        f"(μ = {MU:g}) and stops; {runs[0].result.duration:g} s",
        "  model                        max depth  hop after   lowest corner  x at end  ‖q̇‖ at end  E_end − E₀  "
        "max ΔE/step  complementarity  time/step",
        "                                   [mm]   landing [mm]  at end [mm]     [m]                    [J]      "
        "    [J]          [N·m/s]       [µs]",
    ]
    for run in runs:
        r = run.result
        rises = float(np.max(np.diff(run.energy), initial=0.0))
        landed = int(np.argmax(run.height <= LANDED))
        hop = float(np.max(run.height[landed:]))
        comp = f"{r.complementarity.max():11.1e}" if r.model in ("ncp", "relaxed") else "          —"
        lines.append(
            f"  {run.label:27s} {run.depth.max() * 1e3:9.3f}  {hop * 1e3:10.3f}  {run.height[-1] * 1e3:+12.3f}   "
            f"{r.q[-1, 0]:8.4f}"
            f"  {np.linalg.norm(r.v[-1]):10.2e}  {run.energy[-1]:+10.4f}  {rises:+10.1e}   {comp}   "
            f"{np.median(r.time_s) * 1e6:9.0f}"
        )
        assert r.success, r.reason
    lines += [
        "  soft: the springs let the cube sink (deeper for the softer k) and it still rocks on them at the end; "
        "NCP: no penetration, Coulomb's slide, E never rises (beyond the solver's tolerance);",
        "  bilateral: every corner held from the touchdown on, so no slide at all; relaxed: about the same slide, "
        "but it sinks at the impact, then hops (the lift of (d)) and E can rise",
    ]
    ncp = runs[len(COMPARE_STIFFNESSES)].result

    def scene(viewer: Viewer) -> None:
        viewer.set_camera(position=(0.3, -0.8, 0.35), target=(0.15, 0.0, 0.05))
        _animate(viewer, ncp, frame_dt, CUBE_ARROW_N_PER_M)

    image = Image(
        "ch5c_model_comparison",
        "The drop-and-slide under soft (two k), NCP (PGS, ADMM), bilateral (from touchdown) and relaxed (two R) "
        "contact: the lowest corner's height, x and E − E₀ over time",
        comparison_plot(runs),
    )
    title = f"The cube dropped with {DROP_SPEED:g} m/s along x, NCP (PGS): contact forces as arrows"
    return Part(lines, [image], [Scene("ch5c_drop_slide", title, robot, scene)])


# -- (g) the simulator's scenes --------------------------------------------------------------------------------


def touched(result: SimulationResult) -> int:
    """The first sample after the step in which the body touched (a contact at zero gap or closer): the samples
    from it on have the touching step's impulse behind them."""
    return 1 + next(
        k for k, c in enumerate(result.contacts) if c.names and float(c.penetration.max()) >= -TOUCHING
    )


def slope_acceleration(result: SimulationResult, direction: np.ndarray, start: int) -> float:
    """The mean acceleration of a free-flyer's origin along ``direction`` from sample ``start`` on [m/s²]: the
    least-squares slope of its velocity (world frame) against time."""
    speed = []
    for q, v in zip(result.q[start:], result.v[start:], strict=True):
        R = pin.Quaternion(q[6], q[3], q[4], q[5]).toRotationMatrix()
        speed.append(float(direction @ (R @ v[:3])))  # the free-flyer's linear velocity is in its own axes
    return float(np.polyfit(result.t[start:], speed, 1)[0])


def incline_part(quick: bool, frame_dt: float) -> Part:
    duration = INCLINE_DURATION_QUICK if quick else INCLINE_DURATION
    lines = [
        f"(g) The simulator (detect → resolve → integrate, NCP with Pinocchio's PGS, Δt = {SCENE_DT * 1e3:g} ms) "
        "on the shipped scenes:",
        f"  box on an incline, μ = {MU:g}, {duration:g} s from rest (travel and fitted acceleration from touchdown "
        "on): Coulomb says stick for tan θ ≤ μ, else slide at g(sin θ − μ cos θ)",
    ]
    shown: tuple[Robot, SimulationResult] | None = None
    for angle in INCLINE_ANGLES:
        robot, q0, v0 = scenes.box_on_incline(angle=angle, mu=MU, size=CUBE_SIZE, mass=CUBE_MASS)
        result = Simulator(robot, dt=SCENE_DT).run(q0, v0, duration)
        down = scenes.incline_direction(angle)
        start = touched(result)  # the box starts 0.1 mm above the plane: its fall onto it is left out
        travel = float(down @ (result.q[-1, :3] - result.q[start, :3]))
        expected = max(GRAVITY * (math.sin(angle) - MU * math.cos(angle)), 0.0)
        measured = slope_acceleration(result, down, start)
        verdict = "sticks" if math.tan(angle) <= MU else "slides"
        lines.append(
            f"    θ = {math.degrees(angle):4.1f}° (tan θ = {math.tan(angle):.3f}, {verdict}): down the slope "
            f"{travel * 1e3:.4g} mm, acceleration {measured:+.4f} m/s² (g(sin θ − μ cos θ)⁺ = {expected:.4f}, "
            f"|Δ| = {abs(measured - expected):.1e})"
        )
        shown = (robot, result)
    assert shown is not None
    robot, result = shown

    def scene(viewer: Viewer) -> None:
        viewer.set_camera(position=(0.5, -1.6, 0.4), target=(0.4, 0.0, -0.2))
        _animate(viewer, result, frame_dt, CUBE_ARROW_N_PER_M)

    title = f"A box sliding down a {math.degrees(INCLINE_ANGLES[-1]):.0f}° incline (μ = {MU:g}), friction as arrows"
    return Part(lines, scenes=[Scene("ch5c_incline", title, robot, scene)])


def boxes_part(quick: bool, frame_dt: float) -> Part:
    duration = BOXES_DURATION_QUICK if quick else BOXES_DURATION
    robot, q0, v0 = scenes.boxes(BOXES, size=CUBE_SIZE, mass=CUBE_MASS, mu=MU)
    result = Simulator(robot, dt=SCENE_DT).run(q0, v0, duration)
    z = result.q[-1].reshape(BOXES, 7)[:, 2]
    layers = 0.5 * CUBE_SIZE + CUBE_SIZE * np.round((z - 0.5 * CUBE_SIZE) / CUBE_SIZE)
    contacts = np.array([len(c.names) for c in result.contacts])
    lines = [
        f"  {BOXES} boxes (2×2×2) dropped {scenes.BOX_GAP * 100:g} cm apart: {duration:g} s, success {result.success}; "
        f"at the end {contacts[-1]} contact points, heights within {np.max(np.abs(z - layers)) * 1e3:.3f} mm of "
        f"the stacked layers {sorted({round(float(x), 3) for x in layers})} m, largest penetration "
        f"{result.penetration.max() * 1e3:.3f} mm; {result.steps_per_s:.0f} steps/s"
    ]

    def scene(viewer: Viewer) -> None:
        viewer.set_camera(position=(0.7, -0.7, 0.45), target=(0.0, 0.0, 0.1))
        _animate(viewer, result, frame_dt, CUBE_ARROW_N_PER_M)

    title = f"{BOXES} boxes dropped on the floor and on each other (NCP), contact forces as arrows"
    return Part(lines, scenes=[Scene("ch5c_boxes", title, robot, scene)])


def pendulum_part(quick: bool, frame_dt: float) -> Part:
    robot, q0, v0 = scenes.pendulum_wall()
    result = Simulator(robot, dt=SCENE_DT).run(q0, v0, PENDULUM_DURATION)
    E = energies(robot, result)
    touching = np.array([len(c.names) > 0 for c in result.contacts])
    first = int(np.argmax(touching))
    closings = int(np.sum(touching[1:] & ~touching[:-1])) + int(touching[0])
    lines = [
        f"  the double pendulum released into a wall (μ = 0): {PENDULUM_DURATION:g} s; its tip hits the wall at "
        f"t = {result.t[first]:.3f} s (the contact closes {closings}× and is closed {touching.mean() * 100:.0f}% "
        f"of the steps), E from {E[0]:.3f} J to {E[-1]:.3f} J (inelastic),",
        f"    E − E₀ within {np.max(np.abs(E[: first + 1] - E[0])):.1e} J before the impact (semi-implicit Euler's "
        f"own oscillation), largest rise in one step {np.max(np.diff(E)):.1e} J",
    ]

    def scene(viewer: Viewer) -> None:
        viewer.set_camera(position=(0.0, -4.0, 0.0), target=(0.0, 0.0, -0.6))
        _animate(viewer, result, frame_dt, PENDULUM_ARROW_N_PER_M)

    title = "The double pendulum swinging into a wall (impacts, NCP), the wall's force as an arrow"
    return Part(lines, scenes=[Scene("ch5c_pendulum_wall", title, robot, scene)])


def build(quick: bool = False) -> Chapter:
    frame_dt = FRAME_DT_QUICK if quick else FRAME_DT
    parts = [
        soft_part(quick),
        bilateral_part(quick),
        unilateral_part(),
        relaxed_part(),
        inverse_dynamics_part(quick, frame_dt),
        comparison_part(quick, frame_dt),
        incline_part(quick, frame_dt),
        boxes_part(quick, frame_dt),
        pendulum_part(quick, frame_dt),
    ]
    lines: list[str] = [
        "M q̈ + C(q, q̇)q̇ + G(q) = τ + J_cᵀλ (§5.2); each model of §5.3–5.5 is one way to find λ (§5.6 asks "
        "for τ and λ together), G_c = J_c M⁻¹ J_cᵀ is Delassus' matrix, a_{c,f} = J_c q̈_f + γ_c the free contact "
        "acceleration."
    ]
    images: list[Image] = []
    scenes_: list[Scene] = []
    for part in parts:
        lines += part.lines
        images += part.images
        scenes_ += part.scenes
    return Chapter("5", "Dynamics (part 2): contact dynamics", lines, scenes_, images)
