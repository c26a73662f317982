"""A robot at a configuration q with its forward kinematics computed once (§3.2): what the tasks read.

:class:`Configuration` runs ``pin.forwardKinematics`` once, in ``robot.data``, and gives the placements
⁰M_f(q), the frame Jacobians (the joint Jacobians are computed once, lazily, for every frame) and the centre
of mass with its Jacobian. Every task of :mod:`robokit.ik.tasks` evaluates e(q) and ∂e/∂q on one
Configuration, so a level of several tasks, or the error, Jacobian and measured errors of one task, cost one
kinematics pass. What depends on q only (the frame placements, and what a task derives from them) is
computed once per Configuration and kept with it: read again, it needs neither a Pinocchio call nor a check.

Because it works in ``robot.data``, building another Configuration of the same robot, or any Pinocchio call
on ``robot.data``, moves the kinematics to another q. A Configuration notices it before each read of
``robot.data`` and then computes its own kinematics again, so it is never silently stale. The test is cheap:
that this Configuration is the last one computed in that data (an identity check), and that the placements
of the leaf joints (each depends on every joint above it, so a move of any branch of a tree changes one)
and, once computed, the joint Jacobians are still the bytes it left there.

Not thread-safe: the Configurations of one robot share ``robot.data``, so two threads that read them at
the same time overwrite each other's kinematics between the check and the read. Give each thread its own
:class:`~robokit.robot.Robot` (or ``Robot(robot.model)``, which has a data of its own).
"""

from __future__ import annotations

import itertools
import weakref
from typing import TYPE_CHECKING, Any

import numpy as np
import pinocchio as pin

from robokit._validate import configuration as _checked_configuration
from robokit.errors import InvalidArgument

if TYPE_CHECKING:
    from robokit.robot import Robot

__all__ = ["REFERENCES", "Configuration"]

#: The reference frames of :meth:`Configuration.jacobian` (Pinocchio's names, lower case).
REFERENCES = {
    "local": pin.LOCAL,
    "world": pin.WORLD,
    "local_world_aligned": pin.LOCAL_WORLD_ALIGNED,
}

_STAMPS = itertools.count(1)


class _Watch:
    """What a Configuration checks in one ``pin.Data``: the stamp of the Configuration whose kinematics are
    there now, views of the placements of the leaf joints (the joints that are nobody's parent) and a view of
    the joint Jacobians ``data.J``."""

    __slots__ = ("J", "data", "model", "stamp", "views")

    def __init__(self, model: pin.Model, data: pin.Data) -> None:
        self.model, self.data, self.stamp = model, data, 0
        parents = set(model.parents[1:])
        oMi = data.oMi
        leaves = [j for j in range(1, model.njoints) if j not in parents]
        #: numpy views into data: they follow every Pinocchio call that moves the kinematics (and keep data
        #: alive)
        self.views = tuple(v for j in leaves for v in (oMi[j].translation, oMi[j].rotation))
        self.J = data.J

    def fingerprint(self) -> bytes:
        return b"".join(map(_tobytes, self.views))


_tobytes = np.ndarray.tobytes

#: id(robot) → (a weak reference to the robot, the _Watch of its model and data): the entry goes with the
#: robot (the views of a watch keep its data alive, so a registry keyed by the data would keep every data).
_WATCHES: dict[int, tuple[weakref.ref[Robot], _Watch]] = {}


def _watch(robot: Robot) -> _Watch:
    entry = _WATCHES.get(id(robot))
    if entry is not None and entry[0]() is robot:
        watch = entry[1]
        if watch.data is robot.data and watch.model is robot.model:
            return watch
    key = id(robot)
    watch = _Watch(robot.model, robot.data)
    _WATCHES[key] = (weakref.ref(robot, lambda _: _WATCHES.pop(key, None)), watch)
    return watch


class Configuration:
    """A robot at a configuration q with its forward kinematics computed once (§3.2); what tasks read.

    Attributes:
        robot: the robot. model, data: ``robot.model`` and ``robot.data`` (the kinematics live there).
        q: the configuration ``(nq,)``, a read-only copy.

    Args:
        robot: the robot.
        q: its configuration ``(nq,)``; validated (shape, finite, unit quaternions) unless ``check=False``
            (for hot loops that pass a q they already checked).

    Raises:
        DimensionError, NonFiniteInput, InvalidConfiguration: a bad q (with ``check=True``).
        InvalidArgument: not a robot.
    """

    __slots__ = (
        "_derived",
        "_fingerprint",
        "_jacobian_bytes",
        "_placements",
        "_stamp",
        "_watch",
        "data",
        "model",
        "q",
        "robot",
    )

    def __init__(self, robot: Robot, q: Any, *, check: bool = True) -> None:
        q = _checked_configuration(robot, q) if check else q
        self.robot = robot
        self.model: pin.Model = robot.model
        self.data: pin.Data = robot.data
        self.q = q.copy() if type(q) is np.ndarray and q.dtype == np.float64 else np.array(q, dtype=float)
        self.q.flags.writeable = False
        self._watch = _watch(robot)
        #: what depends on q only, kept with the Configuration (valid whatever moves robot.data later): the
        #: frame placements, and per task what it derives from them (its residual and error, read by its
        #: error, Jacobian and measured errors; shared, not to be modified)
        self._placements: dict[int, pin.SE3] = {}
        self._derived: dict[Any, Any] = {}
        self._compute()

    # -- keeping the kinematics current ------------------------------------------------------------------

    def _compute(self) -> None:
        pin.forwardKinematics(self.model, self.data, self.q)
        watch = self._watch
        self._stamp = watch.stamp = next(_STAMPS)
        self._fingerprint = watch.fingerprint()
        self._jacobian_bytes: bytes | None = None

    def is_current(self) -> bool:
        """Whether ``robot.data`` still holds this Configuration's kinematics."""
        watch = self._watch
        return watch.stamp == self._stamp and watch.fingerprint() == self._fingerprint

    def _current(self) -> None:
        if not self.is_current():
            self._compute()

    def _joint_jacobians(self) -> None:
        """Current kinematics with ``data.J`` (the joint Jacobians, once per q)."""
        self._current()
        J = self._watch.J
        if self._jacobian_bytes is None or self._jacobian_bytes != J.tobytes():
            # the same q: the placements it recomputes are the bytes of the fingerprint again
            pin.computeJointJacobians(self.model, self.data, self.q)
            self._jacobian_bytes = J.tobytes()

    # -- what tasks read ---------------------------------------------------------------------------------

    def frame_id(self, frame: str | int) -> int:
        """The index of ``frame`` (name or index); raises :class:`~robokit.errors.FrameNotFound`."""
        return self.robot.frame_id(frame)

    def _placement(self, fid: int) -> pin.SE3:
        """⁰M_f for the frame index ``fid``, computed once per Configuration and shared (do not modify it)."""
        M = self._placements.get(fid)
        if M is None:
            self._current()
            M = self._placements[fid] = pin.updateFramePlacement(self.model, self.data, fid).copy()
        return M

    def placement(self, frame: str | int) -> pin.SE3:
        """⁰M_f(q), the placement of ``frame`` in the world (``pin.updateFramePlacement``), a copy."""
        return self._placement(self.robot.frame_id(frame)).copy()

    def jacobian(self, frame: str | int, reference: str = "local") -> np.ndarray:
        """The frame Jacobian ``(6, nv)`` [linear; angular] in ``reference``: ``"local"`` (ᶠJ, the frame's own
        axes), ``"world"`` or ``"local_world_aligned"`` (the frame's origin, world axes).

        Raises:
            FrameNotFound: unknown frame. InvalidArgument: unknown reference.
        """
        try:
            ref = REFERENCES[reference]
        except (KeyError, TypeError):
            raise InvalidArgument(
                f"reference: expected one of {', '.join(map(repr, REFERENCES))}, received {reference!r}"
            ) from None
        return self._jacobian(self.robot.frame_id(frame), ref)

    def _jacobian(self, fid: int, reference: pin.ReferenceFrame) -> np.ndarray:
        """The frame Jacobian of the frame index ``fid`` in a Pinocchio reference frame (a new array)."""
        self._joint_jacobians()
        return pin.getFrameJacobian(self.model, self.data, fid, reference)

    def com(self) -> np.ndarray:
        """c(q), the centre of mass ``(3,)`` [m] in the world."""
        self._current()
        return np.array(pin.centerOfMass(self.model, self.data, pin.POSITION, False))

    def com_jacobian(self) -> np.ndarray:
        """J_c(q) ``(3, nv)``, ċ = J_c q̇ (world axes)."""
        self._joint_jacobians()
        return np.array(pin.jacobianCenterOfMass(self.model, self.data, False))

    def __repr__(self) -> str:
        return f"Configuration({self.robot.name!r}, q={np.array2string(self.q, precision=4)})"
