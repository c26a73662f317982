"""Two conflicting tasks: weights (§4.3.1) do not prioritise, a strict hierarchy (§4.3.2) does.

What you will see: the Panda (fingers locked) with task 1 "keep the hand where it is" (a position task) and
task 2 "reach a posture q* whose hand is elsewhere" (a posture task). The same closed loop q ← q ⊕ q̇Δt runs
with q̇ from the weighted sum min α₁‖A₁q̇ − b₁‖² + α₂‖A₂q̇ − b₂‖² for α₁/α₂ = 1 … 1000, and from the
strict hierarchy x* = A₁⁺b₁ + (I − A₁⁺A₁)Ã₂⁺b̃₂ (null-space projection). Under weights the hand drifts away,
by an amount that shrinks only like α₂/α₁; under the strict hierarchy it stays. Neither knows the joint
limits: the posture task drives joint 6 beyond its limit, which the hierarchical QP (ProxSuite, limits as
bounds on q̇) prevents. Then, at q₀ only, very large α₁/α₂ make the weighted problem ill-conditioned (the
"numerically unstable problem" of §4.3.1). With a viewer: the weighted run (α₁/α₂ = 1), then the strict one.
"""

from __future__ import annotations

import sys
from pathlib import Path

import numpy as np

sys.path.insert(0, str(Path(__file__).resolve().parents[1]))
from _common import parse_args, show

import robokit
from robokit import kinematics
from robokit.ik.priority import PANDA_FINGERS, default_posture, priority_demonstration

HAND = "panda_hand"


def main() -> None:
    args = parse_args(__doc__)
    robot = robokit.load("panda", locked_joints=PANDA_FINGERS)
    posture = default_posture(robot)
    demo = priority_demonstration(robot, HAND, posture, ratios=(1.0, 10.0, 100.0, 1000.0))
    far = np.linalg.norm(kinematics.frame_placement(robot, posture, HAND).translation - demo.target)
    print(f"task 1: keep the hand at p = {np.round(demo.target, 3) + 0.0} m; task 2: a posture whose hand is")
    print(f"{far:.2f} m away. Closed loop for {demo.t[-1]:g} s, Δt = {demo.t[1] * 1e3:g} ms.")
    print(
        f"\n{'q̇ from':24s} {'hand error [m]':>15s} {'posture error [rad]':>20s} {'beyond a limit [rad]':>21s}"
    )
    rows = [
        (
            f"weighted α₁/α₂ = {a:g}",
            demo.top_error_weighted[i],
            demo.posture_error_weighted[i],
            demo.limit_violation_weighted[i],
        )
        for i, a in enumerate(demo.ratios)
    ]
    rows.append(
        ("strict (null space)", demo.top_error_strict, demo.posture_error_strict, demo.limit_violation_strict)
    )
    rows.append(("hierarchical QP", demo.top_error_hqp, demo.posture_error_hqp, demo.limit_violation_hqp))
    for label, hand, post, beyond in rows:  # each at the end of the run
        print(f"{label:24s} {hand[-1]:15.1e} {post[-1]:20.2f} {beyond.max():21.2f}")

    # §4.3.1's warning, at q₀: H = α₁A₁ᵀA₁ + α₂A₂ᵀA₂ grows ill-conditioned like α₁/α₂
    print("\nat q₀:  α₁/α₂     cond(H)   |q̇_w − q̇_strict| / |q̇_strict|  (lstsq, normal equations)")
    for a, c, dl, dn in zip(
        demo.sweep_ratios[::3],
        demo.sweep_condition[::3],
        demo.sweep_deviation_lstsq[::3],
        demo.sweep_deviation_normal[::3],
        strict=True,
    ):
        print(f"      {a:8.0e} {c:10.1e}   {dl:10.1e}  {dn:10.1e}")
    if args.headless:
        return
    from robokit.viewer import Viewer

    qs = np.vstack([demo.q_weighted[0][::4], demo.q_strict[::4]])

    def scene(viewer: Viewer) -> None:
        viewer.add_marker("kept", demo.target, radius=0.015, color=0x20A020)
        viewer.animate(qs, dt=0.04)

    show(lambda: Viewer(robot), scene)


if __name__ == "__main__":
    main()
