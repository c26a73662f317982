"""robokit — the course notes "Introduction to Robotics" (Carpentier, Caron, de Mont-Marin) as a toolkit.

Every concept of the notes is a documented function backed by Pinocchio, Coal and ProxSuite (the *fast path*),
next to a plain-numpy *textbook* implementation that follows the notes' formulas.

Subpackages (import them explicitly, e.g. ``from robokit import spatial``):

- ``robokit.spatial``     Chapter 2 — rotations, quaternions, Euler angles, exp/log on SO(3) and SE(3).
- ``robokit.kinematics``  Chapter 3 — forward kinematics, joint models Kᵢ and Sᵢ, frame Jacobians.
- ``robokit.dynamics``    Chapter 5 — RNEA, CRBA, ABA, energies, derivatives, simulation on the manifold.
- ``robokit.collision``   Chapter 7 (with §6.2) — shapes, obstacles, bounding volumes, broad and narrow phase.
- ``robokit.planning``    Chapter 6 — configuration spaces, samplers, certified edges, PRM and RRT planners.
- ``robokit.control``     Chapter 8 (with §6.3.3) — optimal control: LQR, iLQR, DDP, FDDP, box-DDP, MPC.
- ``robokit.batch``       one call mapped over many items: serial, a pool of processes, or a Dask cluster.
- ``robokit.textbook``    the notes' formulas in numpy, same names as the fast path, one module per chapter.
- ``robokit.errata``      the notes' printed formulas evaluated against Pinocchio: what is wrong, measured.
- ``robokit.course``      the course map: section → functions, tests, benchmark, example.
- ``robokit.viewer``      Meshcat viewer (127.0.0.1 only) and static HTML export.
- ``robokit.bench``       benchmarks: fast vs textbook vs raw Pinocchio, medians and ratios, JSON out.
- ``robokit.tour``        the guided tour of the chapters (``make tour``).

The top level holds the robots (:func:`load`, :class:`Robot`, :func:`available_models`, :func:`serial_chain`) and the errors.
"""

from robokit.errors import (
    BrowserNotFound,
    DimensionError,
    FrameNotFound,
    InvalidArgument,
    InvalidConfiguration,
    InvalidInput,
    JointNotFound,
    ModelFileNotFound,
    ModelLoadError,
    ModelNotFound,
    NameNotFound,
    NonFiniteInput,
    NotARotation,
    RobokitError,
    SingularMassMatrix,
    ViewerError,
)
from robokit.robot import ModelInfo, Robot, available_models, load, serial_chain

__version__ = "0.1.0"

__all__ = [
    "BrowserNotFound",
    "DimensionError",
    "FrameNotFound",
    "InvalidArgument",
    "InvalidConfiguration",
    "InvalidInput",
    "JointNotFound",
    "ModelFileNotFound",
    "ModelInfo",
    "ModelLoadError",
    "ModelNotFound",
    "NameNotFound",
    "NonFiniteInput",
    "NotARotation",
    "RobokitError",
    "Robot",
    "SingularMassMatrix",
    "ViewerError",
    "__version__",
    "available_models",
    "load",
    "serial_chain",
]
