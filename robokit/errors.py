"""robokit's typed errors.

One root, :class:`RobokitError`; every subclass also inherits the built-in exception a Python user would
catch (``ValueError``, ``KeyError``, ``FileNotFoundError``, ``RuntimeError``), and its message says what was
expected, what came, and, for names, the closest valid choices. Every exception class defined anywhere in
robokit derives from :class:`RobokitError`.

The tree::

    RobokitError
    ├── InvalidInput (ValueError)          a bad input value
    │   ├── DimensionError                 wrong shape
    │   ├── NonFiniteInput                 NaN or ±inf
    │   ├── InvalidArgument                not a number, or an option or number outside its valid set
    │   ├── NotARotation                   a 3×3 matrix not in SO(3)
    │   └── InvalidConfiguration           not a point of the configuration space (a quaternion not unit)
    │       ├── OutsideLimits              a planning endpoint outside the joint limits or bounds (names the joint)
    │       └── ConfigurationInCollision   a planning endpoint in C_obs (names the colliding pair)
    ├── NameNotFound (KeyError)            FrameNotFound, JointNotFound, GeometryNotFound, ModelNotFound
    ├── UnsupportedJoint (NotImplementedError), SingularMassMatrix (ValueError)
    ├── ModelFileNotFound (FileNotFoundError), ModelLoadError (ValueError), OutputError (OSError)
    ├── ViewerError (RuntimeError)         BrowserNotFound
    ├── BatchError (RuntimeError)          a sweep of robokit.batch that cannot run or resume
    │   ├── DaskUnavailable (ImportError)  the dask engine without dask[distributed] installed
    │   ├── RobotMismatch                  a worker's rebuilt robot differs from the caller's
    │   └── StoreMismatch                  a results folder that holds another sweep
    ├── robokit.errata.EmptySample (RuntimeError)   an errata check that measured nothing
    └── robokit.bench.peers.PeerUnavailable (ImportError)   a benchmark peer that is not installed
"""

from __future__ import annotations

import difflib
from collections.abc import Iterable


class RobokitError(Exception):
    """Root of every error robokit raises on purpose."""

    def __str__(self) -> str:  # KeyError would otherwise print the repr of the message
        return str(self.args[0]) if self.args else ""


class InvalidInput(RobokitError, ValueError):
    """An input value that robokit cannot use: the parent of :class:`DimensionError` (wrong shape),
    :class:`NonFiniteInput` (NaN or ±inf), :class:`InvalidArgument` (an option or number out of its valid set),
    :class:`NotARotation` (a matrix not in SO(3)) and :class:`InvalidConfiguration` (not a point of the
    configuration space). Catch it to catch any bad input; catch a subclass to catch one kind."""


class DimensionError(InvalidInput):
    """An array has the wrong shape: ``expected`` and ``received`` hold both."""

    def __init__(self, name: str, expected: tuple[int, ...], received: tuple[int, ...]) -> None:
        self.name, self.expected, self.received = name, expected, received
        super().__init__(f"{name}: expected shape {expected}, received shape {received}")


class InvalidConfiguration(InvalidInput):
    """A configuration (or velocity) of the right size is not a point of the configuration space."""


class OutsideLimits(InvalidConfiguration):
    """A configuration that a planner must start or end at lies outside the joint limits (or the bounds of the
    configuration space): ``joint`` names the first joint out, ``value`` and ``limits`` say by how much."""

    def __init__(self, message: str, *, joint: str, value: float, limits: tuple[float, float]) -> None:
        self.joint, self.value, self.limits = joint, value, limits
        super().__init__(message)


class ConfigurationInCollision(InvalidConfiguration):
    """A configuration that a planner must start or end at is in C_obs (§6.2.1): ``pair`` holds the names of the
    two colliding geometries and ``links`` the links (frames) that carry them."""

    def __init__(self, message: str, *, pair: tuple[str, str], links: tuple[str, str]) -> None:
        self.pair, self.links = pair, links
        super().__init__(message)


class InvalidArgument(InvalidInput):
    """An option, keyword or number has a value outside its valid set: a string where a number goes, a bool
    where a number goes, a negative step, an unknown choice (the message lists the valid choices)."""


class UnsupportedJoint(RobokitError, NotImplementedError):
    """A joint type that this code path does not implement (the message names the type and the joint)."""


class SingularMassMatrix(RobokitError, ValueError):
    """M(q) is singular, so q̈ is undefined: some degree of freedom moves no mass and has no rotor inertia
    (``joints`` names the joints whose columns of M are zero)."""

    def __init__(self, message: str, joints: Iterable[str] = ()) -> None:
        self.joints = list(joints)
        super().__init__(message)


class NonFiniteInput(InvalidInput):
    """An input holds NaN or ±infinity (the message gives the indices and the values).

    Not an :class:`InvalidConfiguration`: a NaN in a torque or a step size is not a configuration."""


class NotARotation(InvalidInput):
    """A 3×3 matrix is not in SO(3): ``orthogonality_defect`` is ‖RᵀR − I‖_F, ``determinant`` is det R."""

    def __init__(self, message: str, orthogonality_defect: float, determinant: float) -> None:
        self.orthogonality_defect, self.determinant = orthogonality_defect, determinant
        super().__init__(message)


class NameNotFound(RobokitError, KeyError):
    """A name (frame, joint, model) does not exist; ``closest`` lists the nearest valid names."""

    kind = "name"

    def __init__(self, name: str, valid: Iterable[str]) -> None:
        valid = list(valid)
        self.name = name
        self.closest = difflib.get_close_matches(name, valid, n=5, cutoff=0.4)
        hint = f"closest: {', '.join(self.closest)}" if self.closest else f"{len(valid)} valid names"
        super().__init__(f"unknown {self.kind} {name!r} ({hint})")


class FrameNotFound(NameNotFound):
    kind = "frame"


class JointNotFound(NameNotFound):
    kind = "joint"


class GeometryNotFound(NameNotFound):
    """An unknown geometry, obstacle or link name of a collision model."""

    kind = "geometry"


class ModelNotFound(NameNotFound):
    kind = "robot model"


class ModelFileNotFound(RobokitError, FileNotFoundError):
    """A URDF/SRDF/mesh path does not exist."""


class ModelLoadError(RobokitError, ValueError):
    """A model file exists but cannot be parsed or built."""


class OutputError(RobokitError, OSError):
    """An output file (JSON, HTML page) cannot be written."""


class ViewerError(RobokitError, RuntimeError):
    """The Meshcat viewer could not start, connect or render."""


class BrowserNotFound(ViewerError):
    """No headless Chromium is installed (``apt-get install chromium``)."""


class BatchError(RobokitError, RuntimeError):
    """A sweep of :mod:`robokit.batch` cannot run or resume (the engine failed, a worker could not build the
    robot, ...). An item whose call raises is not one: it becomes a :class:`robokit.batch.Failed` entry."""


class DaskUnavailable(BatchError, ImportError):
    """The ``dask`` engine (or a scheduler address) was asked for, and ``dask[distributed]`` is not installed;
    the message says how to install it."""


class RobotMismatch(BatchError):
    """The robot that a worker rebuilt from a :class:`robokit.batch.RobotDescription` differs from the robot the
    caller described (another URDF at the same path, a model changed in memory): ``differences`` names what."""

    def __init__(self, message: str, differences: Iterable[str] = ()) -> None:
        self.differences = list(differences)
        super().__init__(message)


class StoreMismatch(BatchError):
    """A results folder given to :func:`robokit.batch.map` holds the chunks of another sweep (another function,
    items, robot, seed or arguments), which a resume would mix with this one."""
