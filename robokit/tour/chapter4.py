"""Tour, Chapter 4 — inverse kinematics (§4.1–4.3) on the Panda with its fingers locked (frame ``panda_hand``):
a target pose reached within the joint limits, a circle tracked by closed-loop IK with the hand's trace, and
two conflicting tasks combined with weights and with a strict priority."""

from __future__ import annotations

import io
import math
from typing import TYPE_CHECKING

import numpy as np
import pinocchio as pin

from robokit import kinematics, load
from robokit.ik import priority, solver, tracking
from robokit.ik.limits import limited_coordinates
from robokit.robot import PANDA_FINGERS
from robokit.textbook import ik as textbook
from robokit.tour import Chapter, Image, Scene
from robokit.viewer import Viewer

if TYPE_CHECKING:
    from matplotlib.figure import Figure

    from robokit.robot import Robot

HAND = "panda_hand"

#: (a) The target: the hand at this world position [m], turned by this angle about the world z axis [deg]
#: from its orientation at q0 (the hand pointing down).
TARGET_POSITION = np.array([0.45, 0.3, 0.3])
TARGET_YAW = 60.0
#: Seeded random starts of the robust solver and of the textbook Newton–Raphson, same target.
RANDOM_STARTS = 10
#: Duration of the displayed motion q0 → q* (an interpolation on the manifold, quintic in time) [s].
REACH_DURATION = 2.0

#: (b) The circle: radius [m], period [s], plane ⟂ world x; its first point is CIRCLE_OFFSET [m] in front of
#: the hand at q0 (along world x), so the tracking starts with that error and corrects it (ė = −λe).
CIRCLE_RADIUS, CIRCLE_PERIOD, CIRCLE_OFFSET = 0.1, 4.0, 0.05
CIRCLE_GAIN, CIRCLE_DT = 20.0, 0.01  # λ [1/s], Δt [s]
#: Tracking tolerances: position [m], rotation [rad] (those of the Chapter 4 conventions).
TRACK_TOLERANCES = (1e-4, 1e-3)

#: (c) The two tasks' gains [1/s], the weighted runs' ratios α₁/α₂ (α₂ = 1), the loop's step and duration [s].
TOP_GAIN, POSTURE_GAIN = 10.0, 1.0
RATIOS = (1.0, 10.0, 100.0, 1000.0)
PRIORITY_DT, PRIORITY_DURATION = 0.01, 3.0
#: Still frames between the runs of the priority scene [s].
HOLD = 0.5

#: Time between two frames of the exported animations [s].
FRAME_DT, FRAME_DT_QUICK = 0.04, 0.1


def target_pose(robot: Robot) -> pin.SE3:
    """M* = (Rz(TARGET_YAW) R_hand(q0), TARGET_POSITION): the hand's orientation at q0 turned about world z."""
    R0 = kinematics.frame_placement(robot, robot.q0, HAND).rotation
    return pin.SE3(pin.utils.rotate("z", math.radians(TARGET_YAW)) @ R0, TARGET_POSITION.copy())


def limit_excess(robot: Robot, q: np.ndarray) -> np.ndarray:
    """How far each limited coordinate of q ``(..., nq)`` is beyond its position limits [rad or m]:
    max(lower − q, q − upper) ``(..., n_lim)``, ≤ 0 within the limits (minus the margin to the nearer one)."""
    iq, _, lo, hi = limited_coordinates(robot)
    x = np.asarray(q)[..., iq]
    return np.maximum(lo - x, x - hi)


def beyond_modulo_2pi(robot: Robot, q: np.ndarray) -> bool:
    """Whether q ``(nq,)`` is beyond a limit even with each angle brought by multiples of 2π as close to its
    range as it goes (every limited coordinate of the Panda is a revolute angle)."""
    iq, _, lo, hi = limited_coordinates(robot)
    return bool(np.any(lo + np.mod(np.asarray(q)[iq] - lo, 2.0 * math.pi) > hi))


def reach_motion(robot: Robot, q0: np.ndarray, q1: np.ndarray, frames: int) -> np.ndarray:
    """``frames`` configurations ``(frames, nq)`` from q0 to q1: pin.interpolate at s = 10τ³ − 15τ⁴ + 6τ⁵."""
    tau = np.linspace(0.0, 1.0, frames)
    s = tau**3 * (10.0 + tau * (-15.0 + 6.0 * tau))
    return np.array([pin.interpolate(robot.model, q0, q1, float(x)) for x in s])


def hand_positions(robot: Robot, qs: np.ndarray) -> np.ndarray:
    """The hand's world position ``(T, 3)`` [m] at each configuration of ``qs`` ``(T, nq)``."""
    return np.array([kinematics.frame_placement(robot, q, HAND).translation for q in qs])


def _figure(rows: int, size: tuple[float, float]) -> tuple[Figure, np.ndarray]:
    """A figure of ``rows`` axes sharing t, legends to their right. The margins are fixed by hand: the
    constrained layout measures every tick label of the log axes and costs more than the drawing."""
    from matplotlib.backends.backend_agg import FigureCanvasAgg  # the Agg backend, no pyplot, no display
    from matplotlib.figure import Figure

    fig = Figure(figsize=size, dpi=100)
    FigureCanvasAgg(fig)
    axes = fig.subplots(rows, 1, sharex=True, squeeze=False).ravel()
    fig.subplots_adjust(left=0.08, right=0.72, bottom=0.08, top=0.94, hspace=0.25)
    return fig, axes


def _png(fig: Figure) -> bytes:
    buffer = io.BytesIO()
    fig.savefig(buffer, format="png")
    return buffer.getvalue()


def tracking_plot(
    runs: dict[str, tracking.TrackingResult],
    tolerances: tuple[float, float],
    gain: float,
    steady: float,
    lag: float,
) -> bytes:
    """A PNG: position error ‖p − p*‖ [m] and rotation error ‖log₃(R*ᵀR)‖ [rad] against t (log scale) for
    each run (label → result), with the tolerances, the profile e₀e^{−λt} and the predicted steady errors."""
    fig, (top, bottom) = _figure(2, (11.0, 6.5))
    styles = ("-", "--", ":")
    first = next(iter(runs.values()))
    t = first.t
    for (label, run), style in zip(runs.items(), styles, strict=False):
        top.plot(run.t, np.maximum(run.position_error, 1e-12), style, label=label)
        bottom.plot(run.t, np.maximum(run.rotation_error, 1e-12), style, label=label)
    e0 = float(first.position_error[0])
    top.plot(t, e0 * np.exp(-gain * t), color="gray", lw=0.8, label=f"e₀ e^(−λt), λ = {gain:g} 1/s")
    top.axhline(steady, color="tab:green", lw=0.8, ls="-.", label=f"‖a*‖Δt / 2λ = {steady:.1e} m")
    top.axhline(lag, color="tab:purple", lw=0.8, ls="-.", label=f"‖v*‖ / λ = {lag:.1e} m (no feed-forward)")
    top.axhline(tolerances[0], color="tab:red", lw=0.8, label=f"tolerance {tolerances[0]:g} m")
    bottom.axhline(tolerances[1], color="tab:red", lw=0.8, label=f"tolerance {tolerances[1]:g} rad")
    top.set_yscale("log")
    bottom.set_yscale("log")
    top.set_ylim(bottom=1e-7)
    bottom.set_ylim(bottom=1e-9)
    top.set_ylabel("‖p − p*‖ [m]")
    bottom.set_ylabel("‖log₃(R*ᵀ R)‖ [rad]")
    bottom.set_xlabel("t [s]")
    top.set_title("Tracking a circle with the Panda's hand (§4.2): error over time")
    for ax in (top, bottom):
        ax.grid(alpha=0.3, which="both")
        ax.legend(loc="center left", bbox_to_anchor=(1.01, 0.5), fontsize=8)
    return _png(fig)


def priority_plot(demo: priority.PriorityDemonstration, joint: str) -> bytes:
    """A PNG: the top task's error over time under each weighting, under the strict hierarchy and under the
    hierarchical QP (log scale), and how far the joints go beyond their limits (``joint`` the worst)."""
    fig, (errors, excess) = _figure(2, (11.0, 6.5))
    t = demo.t
    for ratio, err in zip(demo.ratios, demo.top_error_weighted, strict=True):
        errors.plot(t, np.maximum(err, 1e-12), label=f"weighted, α₁/α₂ = {ratio:g}")
    errors.plot(t, np.maximum(demo.top_error_strict, 1e-12), "k--", lw=1.5, label="strict (null space)")
    errors.plot(
        t, np.maximum(demo.top_error_hqp, 1e-12), ":", color="tab:green", lw=2, label="hierarchical QP"
    )
    errors.set_yscale("log")
    errors.set_ylim(bottom=1e-8)  # the runs start at 0 (p* is the hand at q0)
    errors.set_ylabel("top task ‖p − p*‖ [m]")
    errors.set_title("Keep the hand (top task), reach a far posture: weighted (§4.3.1) vs strict (§4.3.2)")
    for ratio, excess_w in zip(demo.ratios, demo.limit_violation_weighted, strict=True):
        excess.plot(t, excess_w, label=f"weighted, α₁/α₂ = {ratio:g}")
    excess.plot(t, demo.limit_violation_strict, "k--", lw=1.5, label="strict (null space)")
    excess.plot(t, demo.limit_violation_hqp, ":", color="tab:green", lw=2, label="hierarchical QP")
    excess.set_ylabel("largest excess beyond a joint limit [rad]")
    excess.set_xlabel("t [s]")
    excess.set_title(f"The posture task drives {joint} beyond its limit; only the QP keeps the limits")
    for ax in (errors, excess):
        ax.grid(alpha=0.3, which="both")
        ax.legend(loc="center left", bbox_to_anchor=(1.01, 0.5), fontsize=8)
    return _png(fig)


def _point(p: np.ndarray) -> str:
    return "(" + ", ".join(f"{x:.3f}" for x in p) + ")"


def _joint_of(robot: Robot, iq: int) -> str:
    """The name of the joint that owns configuration coordinate ``iq``."""
    model = robot.model
    for joint, name in zip(model.joints[1:], model.names[1:], strict=True):
        if joint.idx_q <= iq < joint.idx_q + joint.nq:
            return str(name)
    raise IndexError(iq)


def _hold(qs: np.ndarray, frames: int) -> np.ndarray:
    return np.vstack([qs, np.repeat(qs[-1:], frames, axis=0)])


def build(quick: bool = False) -> Chapter:
    frame_dt = FRAME_DT_QUICK if quick else FRAME_DT
    robot = load("panda", locked_joints=PANDA_FINGERS)
    q0 = robot.q0.copy()
    hand0 = kinematics.frame_placement(robot, q0, HAND)
    names = [_joint_of(robot, int(i)) for i in limited_coordinates(robot)[0]]

    # (a) §4.1: one target pose, from q0 and from seeded random starts; the textbook Newton–Raphson beside
    M_star = target_pose(robot)
    result = solver.solve(robot, M_star, HAND, q0=q0, rng=0)
    start_rng = np.random.default_rng(4)
    starts = [robot.random_configuration(start_rng) for _ in range(RANDOM_STARTS)]
    robust = [solver.solve(robot, M_star, HAND, q0=q, rng=k) for k, q in enumerate(starts)]
    plain = [textbook.solve(robot, M_star, HAND, q0=q) for q in starts]
    robust_within = sum(r.success and limit_excess(robot, r.q).max() <= 0.0 for r in robust)
    plain_excess = np.array([limit_excess(robot, r.q).max() for r in plain])
    plain_converged = sum(r.success for r in plain)
    plain_outside = int(np.sum(plain_excess > 0.0))
    plain_wrapped = sum(beyond_modulo_2pi(robot, r.q) for r in plain)
    margin = -float(limit_excess(robot, result.q).max())
    turn = math.degrees(float(np.linalg.norm(pin.log3(hand0.rotation.T @ M_star.rotation))))
    times_ms = np.array([r.time_s for r in robust]) * 1e3
    its = np.array([r.iterations for r in robust])

    # (b) §4.2: a circle tracked from q0 (initial error CIRCLE_OFFSET), with and without the feed-forward v*
    start = hand0.translation + np.array([CIRCLE_OFFSET, 0.0, 0.0])
    path = tracking.circle(
        start - np.array([0.0, 0.0, CIRCLE_RADIUS]),
        CIRCLE_RADIUS,
        [1.0, 0.0, 0.0],
        period=CIRCLE_PERIOD,
        orientation=hand0.rotation,
        start=[0.0, 0.0, 1.0],
    )
    tol_p, tol_r = TRACK_TOLERANCES
    track, feedback = (
        tracking.track(
            robot,
            path,
            HAND,
            q0=q0,
            options=tracking.TrackingOptions(
                gain=CIRCLE_GAIN,
                dt=CIRCLE_DT,
                feedforward=feedforward,
                position_tolerance=tol_p,
                rotation_tolerance=tol_r,
            ),
        )
        for feedforward in (True, False)
    )
    accel = float(np.linalg.norm(path.acceleration(0.5 * path.duration)[:3]))  # ‖a*‖ = r ω² [m/s²]
    speed = float(np.linalg.norm(path.velocity(0.5 * path.duration)[:3]))  # ‖v*‖ = r ω [m/s]
    steady = accel * CIRCLE_DT / (2.0 * CIRCLE_GAIN)  # the error that stays while tracking [m]
    lag = speed / CIRCLE_GAIN  # the lag without the feed-forward term [m]
    settled = track.t >= track.settling_time
    below = np.flatnonzero(track.position_error <= tol_p)
    t_reach = float(track.t[below[0]]) if below.size else math.nan
    e0 = float(track.position_error[0])
    fb_settled = feedback.t >= track.settling_time
    trace_length = float(np.sum(np.linalg.norm(np.diff(track.position, axis=0), axis=1)))

    # (c) §4.3: the top task keeps the hand, the second pulls to a far posture; weighted, strict, HQP
    posture = priority.default_posture(robot)
    demo = priority.priority_demonstration(
        robot,
        HAND,
        posture,
        ratios=RATIOS,
        dt=PRIORITY_DT,
        duration=PRIORITY_DURATION,
        top_gain=TOP_GAIN,
        posture_gain=POSTURE_GAIN,
    )
    far = float(np.linalg.norm(kinematics.frame_placement(robot, posture, HAND).translation - demo.target))
    strict_excess = limit_excess(robot, demo.q_strict)
    worst = int(np.unravel_index(np.argmax(strict_excess), strict_excess.shape)[1])
    joint = names[worst]
    final_w = demo.top_error_weighted[:, -1]
    normal = demo.sweep_deviation_normal
    best = int(np.argmin(normal))

    def e(x: float) -> str:
        return f"{x:.1e}"

    lines = [
        f"Panda with locked fingers (nq = nv = {robot.nv}), frame {HAND}; errors e = log6(M*⁻¹M(q)) [lin; ang].",
        f"(a) IK (§4.1, Levenberg–Marquardt, limits as a box): target p* = {_point(M_star.translation)} m, "
        f"{np.linalg.norm(M_star.translation - hand0.translation):.3f} m and {turn:.0f}° from the hand at q0",
        f"  from q0: success {result.success} ({result.reason}), position error {e(result.position_error)} m, "
        f"rotation error {e(result.rotation_error)} rad,",
        f"    {result.iterations} iterations, {result.restarts} restarts, {result.time_s * 1e3:.2f} ms "
        f"({result.backend} search); "
        f"smallest margin to a joint limit {margin:.3f} rad",
        f"  from {RANDOM_STARTS} seeded random starts: {robust_within}/{RANDOM_STARTS} successes within the "
        f"limits, {sum(r.restarts for r in robust)} restarts in all, iterations median {np.median(its):.0f} "
        f"(max {its.max()}), time median {np.median(times_ms):.2f} ms (max {times_ms.max():.2f} ms)",
        f"  textbook Newton–Raphson (§4.1 as corrected, q ⊕ −J⁺f, no limits), same starts: {plain_converged}/"
        f"{RANDOM_STARTS} reach ‖f‖ ≤ 1e-10, but {plain_outside} of them end beyond a joint limit "
        f"(by up to {plain_excess.max():.1f} rad), {plain_wrapped} even with the angles taken modulo 2π",
        f"(b) Tracking (§4.2): a circle of radius {CIRCLE_RADIUS:g} m, one turn in {CIRCLE_PERIOD:g} s, "
        f"orientation fixed; λ = {CIRCLE_GAIN:g} 1/s, Δt = {CIRCLE_DT * 1e3:g} ms ({len(track)} samples)",
        f"  starting {e0:.3f} m off the circle: the position error falls below {tol_p:g} m at t = {t_reach:.2f} s "
        f"(ė = −λe: ln(e₀/{tol_p:g})/λ = {math.log(e0 / tol_p) / CIRCLE_GAIN:.2f} s)",
        f"  after t = {track.settling_time:.2f} s: max position error {e(track.position_error[settled].max())} m "
        f"(‖a*‖Δt/2λ = {e(steady)} m), max rotation error {e(track.rotation_error[settled].max())} rad; "
        f"success {track.success}",
        f"  without the feed-forward v*: median position error {e(float(np.median(feedback.position_error[fb_settled])))} m "
        f"(the lag ‖v*‖/λ = {e(lag)} m); success {feedback.success}",
        f"  the hand's trace: {trace_length:.3f} m (the circle: {2 * math.pi * CIRCLE_RADIUS:.3f} m)",
        f"(c) Two tasks (§4.3): 1. keep the hand where it is at q0 (position task, λ = {TOP_GAIN:g}), 2. a "
        f"posture q* whose hand is {far:.2f} m away (λ = {POSTURE_GAIN:g}); Δt = {PRIORITY_DT * 1e3:g} ms, "
        f"{PRIORITY_DURATION:g} s from q0",
        "  weighted (§4.3.1), top task's error at the end: "
        + ", ".join(f"α₁/α₂ = {a:g}: {e(x)} m" for a, x in zip(demo.ratios, final_w, strict=True)),
        f"  strict (§4.3.2, null-space projection): max error {e(demo.top_error_strict.max())} m, at the end "
        f"{e(demo.top_error_strict[-1])} m; but {joint} ends {demo.limit_violation_strict[-1]:.2f} rad "
        f"beyond its limit (weighted: up to {demo.limit_violation_weighted.max():.2f} rad)",
        f"  hierarchical QP (ProxSuite, limits as bounds): max error {e(demo.top_error_hqp.max())} m, largest "
        f"excess beyond a limit {demo.limit_violation_hqp.max():.1e} rad",
        f"  posture error at the end: weighted (α₁/α₂ = {demo.ratios[0]:g}) {demo.posture_error_weighted[0, -1]:.2f}"
        f" rad, strict {demo.posture_error_strict[-1]:.2f} rad, HQP {demo.posture_error_hqp[-1]:.2f} rad",
        f"  at q₀, α₁/α₂ = 1 … {demo.sweep_ratios[-1]:.0e}: cond(H) up to {demo.sweep_condition.max():.1e}; by the "
        f"normal equations the weighted q̇ comes within {normal[best]:.1e} of the strict one "
        f"(α₁/α₂ = {demo.sweep_ratios[best]:.0e}), then drifts to {normal[-1]:.1e}",
    ]

    # scenes
    reach_frames = max(2, round(REACH_DURATION / frame_dt) + 1)
    reach = reach_motion(robot, q0, result.q, reach_frames)
    reach_trace = hand_positions(robot, reach)
    stride = max(1, round(frame_dt / CIRCLE_DT))
    p_stride = max(1, round(frame_dt / PRIORITY_DT))
    hold = max(1, round(HOLD / frame_dt))
    runs = [demo.q_weighted[0], demo.q_strict, demo.q_hqp]
    sequence = np.vstack([_hold(run[::p_stride], hold) for run in runs])
    traces = [hand_positions(robot, run[::p_stride]) for run in runs]

    def reach_scene(viewer: Viewer) -> None:
        viewer.set_camera(position=(1.2, 1.0, 0.75), target=(0.3, 0.1, 0.35))
        viewer.show_frames([HAND], axis_length=0.12)
        viewer.add_marker("target", M_star, radius=0.02, color=0xE02020)
        viewer.add_triad("target_frame", M_star, scale=0.12)
        viewer.add_path("hand_path", reach_trace, color=0x606060)
        viewer.animate(reach, dt=frame_dt)

    def circle_scene(viewer: Viewer) -> None:
        viewer.set_camera(position=(1.2, -0.55, 0.7), target=(0.35, 0.0, 0.45))
        viewer.show_frames([HAND], axis_length=0.1)
        viewer.add_path("target_circle", track.target_position, color=0x2060E0, closed=True)
        viewer.add_path("hand_trace", track.position, color=0xFF8C00)
        viewer.add_marker("centre", path.center, radius=0.008, color=0x2060E0)
        viewer.animate(track.q[::stride], dt=stride * track.dt)

    def priority_scene(viewer: Viewer) -> None:
        viewer.set_camera(position=(1.15, 0.8, 0.8), target=(0.2, 0.0, 0.4))
        viewer.add_marker("kept", demo.target, radius=0.015, color=0x20A020)
        for name, trace, color in zip(
            ("weighted", "strict", "hqp"), traces, (0xE02020, 0x202020, 0x20A020), strict=True
        ):
            viewer.add_path(f"hand_{name}", trace, color=color)
        viewer.animate(sequence, dt=frame_dt)

    images = [
        Image(
            "ch4_tracking_error",
            f"Tracking a circle (r = {CIRCLE_RADIUS:g} m, {CIRCLE_PERIOD:g} s per turn) with λ = {CIRCLE_GAIN:g} "
            f"1/s, Δt = {CIRCLE_DT * 1e3:g} ms: position and rotation error over time, with and without the "
            "feed-forward v*",
            tracking_plot(
                {"feed-forward v* − λe (exact law)": track, "feedback −λe only": feedback},
                (tol_p, tol_r),
                CIRCLE_GAIN,
                steady,
                lag,
            ),
        ),
        Image(
            "ch4_priority",
            "Two conflicting tasks: the top task's error under weights (α₁/α₂ = "
            + ", ".join(f"{a:g}" for a in demo.ratios)
            + "), strict priority and the hierarchical QP; joint-limit excess; the conditioning sweep at q₀",
            priority_plot(demo, joint),
        ),
    ]
    scenes = [
        Scene(
            "ch4_ik_target",
            f"IK to the target marker: q0 → q* (success {result.success}, {result.iterations} iterations)",
            robot,
            reach_scene,
        ),
        Scene(
            "ch4_circle",
            "Tracking a circle (blue) from q0: the hand's trace (orange)",
            robot,
            circle_scene,
        ),
        Scene(
            "ch4_priority",
            f"Keep the hand, reach a far posture: weighted (α₁/α₂ = {demo.ratios[0]:g}, red trace), then strict "
            "(black), then the hierarchical QP (green), each from q0",
            robot,
            priority_scene,
        ),
    ]
    return Chapter("4", "Inverse kinematics", lines, scenes, images)
