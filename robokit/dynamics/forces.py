"""External forces on links, the λ of §5.2's J_cᵀ(q) λ_c term, turned into what Pinocchio's algorithms take.

A user gives forces where they act: ``{frame: force}``, each a ``pin.Force`` or a ``(6,)`` array
[f (N); τ (N·m)], applied at a frame of the model (a link, a joint, an operational frame) and expressed in
``reference``:

- ``"local"``: the frame's own axes, moment about the frame's origin (a force fixed in the link);
- ``"world"``: the world axes, moment about the world origin;
- ``"local_world_aligned"``: the world axes, moment about the frame's origin (a force at a point, with
  world-fixed direction, e.g. a push).

Pinocchio's ``rnea``/``aba`` take one force per joint in the joint's LOCAL frame, ``ʲf = ʲX*_f f``, with the
dual action of the frame's placement; forces on frames of the same joint add up. Applying ``f`` on a frame
is the same as adding ``Jᵀ f`` to the joint torques, with J the frame Jacobian in the same ``reference``.
"""

from __future__ import annotations

from collections.abc import Mapping
from typing import TYPE_CHECKING, Any

import numpy as np
import pinocchio as pin

from robokit._conventions import reference_frame
from robokit._validate import configuration, vector
from robokit.errors import InvalidArgument

if TYPE_CHECKING:
    from robokit.robot import Robot

#: A mapping {frame name or index: pin.Force or (6,) array [f; τ]}.
Forces = Mapping[Any, Any]

_LOCAL = pin.ReferenceFrame.LOCAL
_WORLD = pin.ReferenceFrame.WORLD


def _force_vector(x: Any, name: str) -> np.ndarray:
    if isinstance(x, pin.Force):
        x = x.vector
    return vector(x, 6, name)


def resolve(robot: Robot, forces: Forces) -> list[tuple[int, np.ndarray]]:
    """``forces`` checked once: a list of (frame index, (6,) force) pairs, a snapshot of the mapping.

    Raises:
        InvalidArgument: ``forces`` is not a mapping. FrameNotFound: unknown frame. DimensionError,
        NonFiniteInput: a force that is not 6 finite numbers.
    """
    if not isinstance(forces, Mapping):
        raise InvalidArgument(
            f"forces: expected a mapping {{frame name or index: pin.Force or (6,) [f; τ]}}, "
            f"received {type(forces).__name__}"
        )
    return [
        (robot.frame_id(key), _force_vector(value, f"forces[{key!r}]").copy())
        for key, value in forces.items()
    ]


def in_joint_frames(
    robot: Robot, q: np.ndarray, resolved: list[tuple[int, np.ndarray]], rf: pin.ReferenceFrame
) -> list[pin.Force]:
    """The ``njoints`` local joint forces of the :func:`resolve`-d forces expressed in ``rf``, at a valid q
    (unchecked: the inner loops call this; forward kinematics runs on ``robot.data`` unless ``rf`` is LOCAL)."""
    model, data = robot.model, robot.data
    fext = [pin.Force.Zero() for _ in range(model.njoints)]
    if rf != _LOCAL and resolved:
        pin.forwardKinematics(model, data, q)
    for fid, f in resolved:
        frame = model.frames[fid]
        joint = frame.parentJoint
        if rf == _LOCAL:
            fj = frame.placement.act(pin.Force(f))
        elif rf == _WORLD:
            fj = data.oMi[joint].actInv(pin.Force(f))
        else:  # LOCAL_WORLD_ALIGNED: shift the moment from the frame's origin to the world origin first
            p = (data.oMi[joint] * frame.placement).translation
            fj = data.oMi[joint].actInv(pin.SE3(np.eye(3), p).act(pin.Force(f)))
        fext[joint] += fj
    return fext


def joint_forces(robot: Robot, q: Any, forces: Forces, reference: Any = "local") -> list[pin.Force]:
    """The ``njoints`` forces ``fext`` (each in its joint's local frame) that ``forces`` amount to: what
    ``pin.rnea`` and ``pin.aba`` take.

    Args:
        robot: the robot.
        q: configuration ``(nq,)`` (used only for ``"world"`` and ``"local_world_aligned"``, which depend on
            where the frames are; forward kinematics is then run on ``robot.data``).
        forces: ``{frame: force}``, see the module docstring.
        reference: ``"local"``, ``"world"`` or ``"local_world_aligned"`` (or a ``pin.ReferenceFrame``).

    Raises:
        InvalidArgument: ``forces`` is not a mapping, or a bad ``reference``. FrameNotFound: unknown frame.
        DimensionError, NonFiniteInput: a force that is not 6 finite numbers. DimensionError,
        NonFiniteInput, InvalidConfiguration: a bad q.
    """
    q = configuration(robot, q)
    return in_joint_frames(robot, q, resolve(robot, forces), reference_frame(reference))
