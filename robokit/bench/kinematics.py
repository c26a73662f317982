"""Benchmark topic ``kinematics`` (Chapter 3) on panda, ur5 and talos.

The raw baselines are the cheapest Pinocchio calls that give the same result:
``forwardKinematics`` + ``updateFramePlacement`` for :func:`robokit.kinematics.frame_placement`,
``computeFrameJacobian`` for :func:`robokit.kinematics.frame_jacobian`, ``forwardKinematics`` for
:func:`robokit.kinematics.forward_kinematics`. robokit's timings include its full input validation.
Targets (issue 2): robokit within 3× of raw on the Panda, 2× on Talos, for frame_placement and frame_jacobian.
"""

from __future__ import annotations

from collections.abc import Iterator
from functools import partial

import numpy as np
import pinocchio as pin

from robokit import kinematics as fast
from robokit import load
from robokit.bench import Case, Target
from robokit.textbook import kinematics as textbook

#: robot → (end-effector frame, speed target of robokit vs raw Pinocchio)
ROBOTS: dict[str, tuple[str, float]] = {
    "panda": ("panda_hand", 3.0),
    "ur5": ("tool0", 3.0),
    "talos": ("gripper_left_base_link", 2.0),
}


def cases(quick: bool, rng: np.random.Generator) -> Iterator[Case]:
    n_acc = 5 if quick else 25
    for name, (frame, factor) in ROBOTS.items():
        robot = load(name)
        model, data = robot.model, robot.model.createData()
        fid = robot.frame_id(frame)
        qs = [robot.random_configuration(rng) for _ in range(n_acc)]
        q = qs[0]
        fk_err = max(
            float(
                np.max(
                    np.abs(
                        fast.frame_placement(robot, x, frame).homogeneous
                        - textbook.frame_placement(robot, x, frame)
                    )
                )
            )
            for x in qs
        )

        def raw_placement(
            q: np.ndarray = q, model: pin.Model = model, data: pin.Data = data, fid: int = fid
        ) -> pin.SE3:
            pin.forwardKinematics(model, data, q)
            return pin.updateFramePlacement(model, data, fid)

        yield Case(
            "kinematics",
            "frame_placement",
            "3.2.1",
            name,
            {
                "robokit": partial(fast.frame_placement, robot, q, frame),
                "pinocchio": raw_placement,
                "textbook": partial(textbook.frame_placement, robot, q, frame),
            },
            {"textbook": fk_err},
            (Target("robokit", "pinocchio", factor),),
        )

        for ref, rf in (("local", pin.LOCAL), ("world", pin.WORLD)):
            jac_err = max(
                float(
                    np.max(
                        np.abs(
                            fast.frame_jacobian(robot, x, frame, ref)
                            - textbook.frame_jacobian(robot, x, frame, ref)
                        )
                    )
                )
                for x in qs
            )
            yield Case(
                "kinematics",
                f"frame_jacobian[{ref}]",
                "3.2.2",
                name,
                {
                    "robokit": partial(fast.frame_jacobian, robot, q, frame, ref),
                    "pinocchio": partial(pin.computeFrameJacobian, model, data, q, fid, rf),
                    "textbook": partial(textbook.frame_jacobian, robot, q, frame, ref),
                },
                {"textbook": jac_err},
                (Target("robokit", "pinocchio", factor),),
            )

        all_err = max(
            max(
                float(np.max(np.abs(a.homogeneous - b)))
                for a, b in zip(
                    fast.forward_kinematics(robot, x), textbook.forward_kinematics(robot, x), strict=True
                )
            )
            for x in qs
        )

        def raw_all(q: np.ndarray = q, model: pin.Model = model, data: pin.Data = data) -> list[pin.SE3]:
            pin.forwardKinematics(model, data, q)
            return data.oMi.tolist(True)  # real copies (list(data.oMi) aliases data's memory)

        yield Case(
            "kinematics",
            "forward_kinematics",
            "3.2.1",
            name,
            {
                "robokit": partial(fast.forward_kinematics, robot, q),
                "pinocchio": raw_all,
                "textbook": partial(textbook.forward_kinematics, robot, q),
            },
            {"textbook": all_err},
            note="all joint placements, copied out of data.oMi",
        )
