"""Robots: :func:`load` and :class:`Robot`.

A :class:`Robot` bundles what Pinocchio needs — ``model``, ``data``, ``collision_model``, ``collision_data``,
``visual_model`` — with the reference posture ``q0`` and name lookups prepared once at load time. Nothing is
hidden: every attribute is the Pinocchio object itself, so a user can drop down to ``pinocchio`` at any time.

Models come from three places (see :func:`available_models`):

- robokit's own course robots in ``models/`` (planar 2R and 3R arms, a double pendulum, a free-flying cube),
  shipped inside the package;
- every robot of example-robot-data (``panda``, ``ur5``, ``talos``, ``solo12``, ...);
- any URDF file path, with an optional SRDF for collision-pair filtering and reference postures.
"""

from __future__ import annotations

import contextlib
import importlib.resources
import os
from collections.abc import Iterable, Mapping, Sequence
from dataclasses import dataclass
from typing import Any

import numpy as np
import pinocchio as pin

from robokit import _urdf, _validate
from robokit.errors import (
    DimensionError,
    FrameNotFound,
    InvalidArgument,
    InvalidConfiguration,
    JointNotFound,
    ModelFileNotFound,
    ModelLoadError,
    ModelNotFound,
)

#: Reference postures looked up in an SRDF, in this order, to choose ``Robot.q0``.
REFERENCE_POSTURES = ("default", "half_sitting", "standing", "neutral", "home")


@dataclass(frozen=True)
class ModelInfo:
    """One entry of the model registry."""

    name: str
    source: str  #: "robokit" or "example-robot-data"
    description: str
    free_flyer: bool  #: whether the root of the model floats by default
    urdf: str = ""  #: file name inside robokit's models/ (robokit models only)
    srdf: str = ""


_OWN_MODELS: tuple[ModelInfo, ...] = (
    ModelInfo(
        "planar_2r",
        "robokit",
        "planar 2R arm in the x-z plane (§3 examples), uniform rods",
        False,
        "planar_2r.urdf",
        "planar_2r.srdf",
    ),
    ModelInfo(
        "planar_3r",
        "robokit",
        "planar 3R arm in the x-z plane (§3, §4 examples), uniform rods",
        False,
        "planar_3r.urdf",
        "planar_3r.srdf",
    ),
    ModelInfo(
        "planar_double_pendulum",
        "robokit",
        "compound double pendulum hanging along −z (§5)",
        False,
        "planar_double_pendulum.urdf",
    ),
    ModelInfo(
        "free_cube", "robokit", "free-flying 0.2 m cube of 1 kg (free-flyer root, §5)", True, "free_cube.urdf"
    ),
)


def _erd_robots() -> dict[str, Any]:
    from example_robot_data.robots_loader import ROBOTS

    return dict(ROBOTS)


def available_models() -> list[ModelInfo]:
    """Every model :func:`load` accepts by name: robokit's own first, then example-robot-data's, sorted."""
    own = {m.name for m in _OWN_MODELS}
    erd = []
    for name, loader in sorted(_erd_robots().items()):
        if name in own:
            continue
        if loader.urdf_filename:
            description = f"{loader.path}/{loader.urdf_filename}"
        else:  # the Python wheels of Pinocchio are built without SDFormat
            description = f"{loader.path}/{loader.sdf_filename} (SDF: needs a Pinocchio built with SDFormat)"
        erd.append(ModelInfo(name, "example-robot-data", description, bool(loader.free_flyer)))
    return [*_OWN_MODELS, *erd]


def models_dir() -> str:
    """The folder holding robokit's own URDF/SRDF files (inside the installed package)."""
    return str(importlib.resources.files("robokit.models"))


class Robot:
    """A kinematic tree with its geometry, ready for robokit's algorithms.

    Attributes:
        name: model name (registry name or URDF stem).
        model, data: ``pin.Model`` and its ``pin.Data``.
        collision_model, collision_data: ``pin.GeometryModel`` / ``pin.GeometryData`` for collisions.
        visual_model, visual_data: the same for display.
        q0: reference posture ``(nq,)`` (the SRDF's "default"/"half_sitting"/... or ``pin.neutral``).
        reference_configurations: every named posture of the SRDF.
        urdf_path, srdf_path: the files the robot came from (``None`` when built in code).

    ``Robot(model, ..., q0=q)`` checks ``q`` as every configuration is checked (DimensionError, NonFiniteInput,
    InvalidArgument for data that are not real numbers, InvalidConfiguration for a quaternion that is not unit).

    A Robot holds what every chapter needs; the state of one chapter lives with that chapter (the obstacles
    of Chapter 7: :func:`robokit.collision.obstacle_names`).
    """

    def __init__(
        self,
        model: pin.Model,
        collision_model: pin.GeometryModel | None = None,
        visual_model: pin.GeometryModel | None = None,
        *,
        name: str | None = None,
        q0: np.ndarray | None = None,
        urdf_path: str | None = None,
        srdf_path: str | None = None,
    ) -> None:
        self.model = model
        self.name = name or model.name
        self.data = model.createData()
        self.collision_model = collision_model if collision_model is not None else pin.GeometryModel()
        self.collision_data = self.collision_model.createData()
        self.visual_model = visual_model if visual_model is not None else pin.GeometryModel()
        self.visual_data = self.visual_model.createData()
        self.urdf_path, self.srdf_path = urdf_path, srdf_path
        #: how :func:`load` built the model (``source``: the name or path it was given, ``srdf``, ``gravity``,
        #: ``free_flyer``, ``package_dirs``, ``locked_joints`` as {name: values}), for another process to rebuild
        #: it (:func:`robokit.batch.describe`); empty for models built in memory
        self.load_options: dict[str, Any] = {}
        self.q_shape: tuple[int] = (model.nq,)
        self.v_shape: tuple[int] = (model.nv,)
        #: True when some joint stores a unit quaternion or unit complex (nq_j ≠ nv_j): free-flyer,
        #: spherical, planar, continuous revolute; configurations of such robots are checked with isNormalized.
        self.has_normalized_joints = any(j.nq != j.nv for j in model.joints)
        self.reference_configurations = {
            item.key(): np.array(item.data(), dtype=float) for item in model.referenceConfigurations
        }
        self._frame_ids: dict[str, int] = {}
        for fid, frame in enumerate(model.frames):
            self._frame_ids.setdefault(frame.name, fid)  # same rule as model.getFrameId: first match
        self._joint_ids: dict[str, int] = {n: j for j, n in enumerate(model.names)}
        # a copy, checked as every configuration is (shape, real finite numbers, unit quaternions)
        q0 = pin.neutral(model) if q0 is None else _validate.configuration(self, q0, "q0").copy()
        q0.setflags(write=False)
        self.q0 = q0

    # -- sizes and names ----------------------------------------------------------------------------------
    @property
    def nq(self) -> int:
        """Dimension of the configuration vector (≥ nv: quaternions take 4 numbers for 3 DoF)."""
        return int(self.model.nq)

    @property
    def nv(self) -> int:
        """Number of degrees of freedom (dimension of the tangent space)."""
        return int(self.model.nv)

    @property
    def frame_names(self) -> list[str]:
        return [f.name for f in self.model.frames]

    @property
    def joint_names(self) -> list[str]:
        """Joint names, ``universe`` (joint 0) first."""
        return list(self.model.names)

    def frame_id(self, frame: str | int) -> int:
        """Index of ``frame`` in ``model.frames``; raises :class:`FrameNotFound` with the closest names.

        (``model.getFrameId`` silently returns ``nframes`` for an unknown name.)
        """
        try:
            return self._frame_ids[frame]  # type: ignore[index]  # the hot path: one dict lookup
        except (KeyError, TypeError):
            fid = _index(frame, self.model.nframes)
        if fid is None:
            raise FrameNotFound(str(frame), self._frame_ids)
        return fid

    def joint_id(self, joint: str | int) -> int:
        """Index of ``joint`` in ``model.joints``; raises :class:`JointNotFound` with the closest names."""
        try:
            return self._joint_ids[joint]  # type: ignore[index]
        except (KeyError, TypeError):
            jid = _index(joint, self.model.njoints)
        if jid is None:
            raise JointNotFound(str(joint), self._joint_ids)
        return jid

    def rebuild_geometry_data(self) -> None:
        """Recreate ``collision_data`` and ``visual_data`` after ``collision_model`` or ``visual_model`` changed
        (geometries or collision pairs added or removed); the new data has default requests (zero margins)."""
        self.collision_data = self.collision_model.createData()
        self.visual_data = self.visual_model.createData()

    # -- configurations -----------------------------------------------------------------------------------
    @property
    def lower_limits(self) -> np.ndarray:
        return self.model.lowerPositionLimit.copy()

    @property
    def upper_limits(self) -> np.ndarray:
        return self.model.upperPositionLimit.copy()

    def neutral(self) -> np.ndarray:
        """The neutral configuration ``pin.neutral(model)`` (zero angles, identity quaternions)."""
        return pin.neutral(self.model)

    def random_configuration(self, rng: np.random.Generator | int | None = None) -> np.ndarray:
        """A random configuration, uniform within the joint limits, from an explicit seeded generator.

        Quaternions (free-flyer, spherical joints) are uniform on SO(3); continuous joints and planar joints
        draw their angle uniformly in [−π, π). Coordinates whose limits are unbounded (±DBL_MAX) are drawn in
        [−1, 1] for prismatic coordinates and [−π, π] otherwise. Other joints with nq ≠ nv (composites
        holding a spherical joint, for instance) fall back to ``pin.randomConfiguration`` within bounded
        limits for their block, which is not seeded.
        """
        gen = np.random.default_rng(rng)
        model = self.model
        q = pin.neutral(model)
        lo, hi = model.lowerPositionLimit, model.upperPositionLimit
        fallback = None
        for joint in model.joints[1:]:
            kind, i, nq = joint.shortname(), joint.idx_q, joint.nq
            if kind == "JointModelFreeFlyer":
                q[i : i + 3] = _uniform(gen, lo[i : i + 3], hi[i : i + 3], 1.0)
                q[i + 3 : i + 7] = _random_quaternion(gen)
            elif kind == "JointModelSpherical":
                q[i : i + 4] = _random_quaternion(gen)
            elif kind == "JointModelPlanar":
                q[i : i + 2] = _uniform(gen, lo[i : i + 2], hi[i : i + 2], 1.0)
                theta = gen.uniform(-np.pi, np.pi)
                q[i + 2 : i + 4] = np.cos(theta), np.sin(theta)
            elif nq == 2 and joint.nv == 1:  # continuous revolute (RUBX/Y/Z, unbounded unaligned)
                theta = gen.uniform(-np.pi, np.pi)
                q[i : i + 2] = np.cos(theta), np.sin(theta)
            elif nq == joint.nv:  # vector-space joints (revolute, prismatic, ..., composites of them)
                scale = (
                    1.0
                    if ("Prismatic" in kind or "Translation" in kind or kind[-2:] in ("PX", "PY", "PZ"))
                    else np.pi
                )
                q[i : i + nq] = _uniform(gen, lo[i : i + nq], hi[i : i + nq], scale)
            else:
                if fallback is None:  # Pinocchio's own sampler, within bounded limits
                    bounded = (np.abs(lo) < 1e10) & (np.abs(hi) < 1e10)
                    fallback = pin.randomConfiguration(
                        model, np.where(bounded, lo, -1.0), np.where(bounded, hi, 1.0)
                    )
                q[i : i + nq] = fallback[i : i + nq]
        return q

    def __repr__(self) -> str:
        return (
            f"Robot({self.name!r}, nq={self.nq}, nv={self.nv}, frames={self.model.nframes}, "
            f"collision geometries={self.collision_model.ngeoms}, pairs={len(self.collision_model.collisionPairs)})"
        )


def _index(x: object, n: int) -> int | None:
    """``x`` as an index in [0, n) when it is an integer (not a bool), else None."""
    if isinstance(x, (int, np.integer)) and not isinstance(x, bool) and 0 <= x < n:
        return int(x)
    return None


def _uniform(gen: np.random.Generator, lo: np.ndarray, hi: np.ndarray, scale: float) -> np.ndarray:
    bounded = np.isfinite(lo) & np.isfinite(hi) & (np.abs(lo) < 1e10) & (np.abs(hi) < 1e10)
    return gen.uniform(np.where(bounded, lo, -scale), np.where(bounded, hi, scale))


def _random_quaternion(gen: np.random.Generator) -> np.ndarray:
    """A uniform random unit quaternion, coefficients (x, y, z, w) as Pinocchio stores them."""
    x = gen.normal(size=4)
    return x / np.linalg.norm(x)


# -- loading ----------------------------------------------------------------------------------------------


def _choose_q0(model: pin.Model, preferred: str | None = None) -> np.ndarray:
    refs = {item.key(): np.array(item.data()) for item in model.referenceConfigurations}
    for key in (preferred, *REFERENCE_POSTURES):
        if key and key in refs:
            return pin.normalize(model, refs[key])
    if refs:
        return pin.normalize(model, next(iter(refs.values())))
    return pin.neutral(model)


def _load_urdf(
    urdf: str,
    srdf: str | None,
    package_dirs: Sequence[str | os.PathLike[str]] | None,
    free_flyer: bool,
    posture: str | None = None,
) -> tuple[pin.Model, pin.GeometryModel, pin.GeometryModel, np.ndarray]:
    urdf = os.fspath(urdf)
    if not os.path.isfile(urdf):
        raise ModelFileNotFound(f"URDF file not found: {urdf!r}")
    if srdf is not None and not os.path.isfile(srdf):
        raise ModelFileNotFound(f"SRDF file not found: {srdf!r}")
    dirs = [os.fspath(d) for d in package_dirs] if package_dirs else []
    dirs += _default_package_dirs(urdf)
    _urdf.check_urdf(urdf)  # urdfdom drops malformed elements with a message on stderr only
    error: Exception | None = None
    with _urdf.captured_stderr() as parser_errors:  # what the check above did not foresee
        try:
            model, cmodel, vmodel = pin.buildModelsFromUrdf(
                urdf, package_dirs=dirs, root_joint=pin.JointModelFreeFlyer() if free_flyer else None
            )
        except (RuntimeError, ValueError, OSError) as exc:
            error = exc
    if error is not None or parser_errors:
        detail = str(error) if error is not None else "the URDF parser reported errors"
        if parser_errors:
            detail += f" (urdfdom: {'; '.join(parser_errors)})"
        hint = ""
        if "package://" in detail:
            hint = "; pass package_dirs=[the folder that contains the package named in that path]"
        raise ModelLoadError(f"cannot build a model from {urdf!r}: {detail}{hint}") from error
    if free_flyer:  # same convention as example-robot-data: the free-flyer translation is bounded to ±1 m
        lo, hi = model.lowerPositionLimit, model.upperPositionLimit
        lo[:7], hi[:7] = -1.0, 1.0
        model.lowerPositionLimit, model.upperPositionLimit = lo, hi
    if srdf is not None:
        try:
            cmodel.addAllCollisionPairs()
            pin.removeCollisionPairs(model, cmodel, srdf, False)
            pin.loadReferenceConfigurations(model, srdf, False)
        except (RuntimeError, ValueError) as exc:
            raise ModelLoadError(f"cannot read the SRDF {srdf!r}: {exc}") from exc
    return model, cmodel, vmodel, _choose_q0(model, posture)


def _default_package_dirs(urdf: str) -> list[str]:
    """Folders that may contain the ``package://`` roots of a URDF: its parents and example-robot-data's."""
    dirs, d = [], os.path.dirname(os.path.abspath(urdf))
    for _ in range(4):
        dirs.append(d)
        d = os.path.dirname(d)
    with contextlib.suppress(Exception):
        from example_robot_data import getModelPath

        dirs.append(os.path.join(getModelPath("panda_description"), "..", ".."))
    return dirs


def _lock(
    model: pin.Model,
    cmodel: pin.GeometryModel,
    vmodel: pin.GeometryModel,
    q0: np.ndarray,
    locked: Iterable[str] | Mapping[str, Any],
) -> tuple[pin.Model, pin.GeometryModel, pin.GeometryModel, np.ndarray]:
    """Reduced model with ``locked`` joints fixed at their value in ``q0`` (or the value given in a mapping)."""
    q_ref = np.array(q0, dtype=float)
    ids, valid = [], {n: j for j, n in enumerate(model.names) if j > 0}
    if isinstance(locked, str):  # one name, not a sequence of letters
        locked = (locked,)
    items = locked.items() if isinstance(locked, Mapping) else ((name, None) for name in locked)
    for name, value in items:
        if name not in valid:
            raise JointNotFound(str(name), valid)
        jid = valid[name]
        joint = model.joints[jid]
        if value is not None:
            label = f"locked_joints[{name!r}]"
            val = np.atleast_1d(_validate._as_float_array(value, label))
            if val.shape != (joint.nq,):
                raise DimensionError(label, (joint.nq,), val.shape)
            _validate.check_finite(val, label)
            lo = model.lowerPositionLimit[joint.idx_q : joint.idx_q + joint.nq]
            hi = model.upperPositionLimit[joint.idx_q : joint.idx_q + joint.nq]
            if joint.nq == joint.nv and not np.all((lo <= val) & (val <= hi)):
                raise InvalidConfiguration(
                    f"{label} = {val.tolist()} is outside the joint limits [{lo.tolist()}, {hi.tolist()}]"
                )
            q_ref[joint.idx_q : joint.idx_q + joint.nq] = val
        ids.append(jid)
    if not pin.isNormalized(model, q_ref, _validate.NORMALIZATION_TOLERANCE):
        raise InvalidConfiguration(
            "locked_joints: the quaternion / unit-complex values given are not normalised"
        )
    if not ids:
        return model, cmodel, vmodel, q0
    reduced, (rc, rv) = pin.buildReducedModel(model, [cmodel, vmodel], sorted(set(ids)), q_ref)
    q0_red = pin.neutral(reduced)
    for j in range(1, reduced.njoints):
        src = model.joints[model.getJointId(reduced.names[j])]
        dst = reduced.joints[j]
        q0_red[dst.idx_q : dst.idx_q + dst.nq] = q_ref[src.idx_q : src.idx_q + src.nq]
    return reduced, rc, rv, q0_red


def load(
    name_or_path: str | os.PathLike[str],
    *,
    srdf: str | os.PathLike[str] | None = None,
    package_dirs: Sequence[str | os.PathLike[str]] | None = None,
    free_flyer: bool | None = None,
    locked_joints: Iterable[str] | Mapping[str, Any] = (),
    gravity: Any = None,
) -> Robot:
    """Load a robot by registry name or URDF path.

    Args:
        name_or_path: a name of :func:`available_models` (``"panda"``, ``"planar_2r"``, ...) or a URDF file.
        srdf: SRDF file (URDF paths only; registry models bring their own): removes the disabled collision
            pairs and gives the reference postures. Without an SRDF the robot has no collision pairs.
        package_dirs: folders where ``package://`` mesh paths are resolved (URDF paths only).
        free_flyer: add a free-flyer root joint (``True``) or a fixed base (``False``). ``None`` keeps what the
            registry says for the model (``talos``, ``solo12``, ``free_cube`` float; ``panda`` does not) and
            means a fixed base for a URDF path.
        locked_joints: joint names to lock at their ``q0`` value, or a mapping ``{name: value}``: the robot is
            the reduced model (the Panda with ``("panda_finger_joint1", "panda_finger_joint2")`` has 7 DoF).
        gravity: the gravity acceleration g (3,) [m/s²] in the world frame, stored in ``robot.model.gravity``
            (angular part zero), which every dynamics function uses; ``None`` keeps Pinocchio's default
            [0, 0, −9.81] (``[0, 0, -1.62]`` on the Moon, ``[0, 0, 0]`` in orbit).

    Raises:
        ModelNotFound: unknown name (the message lists the closest names).
        ModelFileNotFound: a URDF/SRDF path that does not exist.
        ModelLoadError: a malformed URDF (the message names the file, the line and the element) or SRDF.
        JointNotFound: an unknown name in ``locked_joints``.
        InvalidInput: a ``gravity`` that is not a finite (3,) vector of real numbers (DimensionError,
            NonFiniteInput, InvalidArgument).
    """
    g = None if gravity is None else _validate.vector(gravity, 3, "gravity").copy()
    key = os.fspath(name_or_path)
    own = {m.name: m for m in _OWN_MODELS}
    erd_robots = _erd_robots()
    posture = None
    if srdf is not None and (key in own or key in erd_robots):
        raise ModelLoadError(
            f"{key!r} is a registry model with its own SRDF; pass a URDF path to use another SRDF"
        )
    if key in own:
        info = own[key]
        urdf = os.path.join(models_dir(), info.urdf)
        srdf_path = os.path.join(models_dir(), info.srdf) if info.srdf else None
        ff = info.free_flyer if free_flyer is None else free_flyer
        model, cmodel, vmodel, q0 = _load_urdf(urdf, srdf_path, None, ff)
        name = key
    elif key in erd_robots and not key.endswith(".urdf"):
        loader_cls = erd_robots[key]
        ff = bool(loader_cls.free_flyer) if free_flyer is None else free_flyer
        if not loader_cls.urdf_filename and not hasattr(pin, "buildModelFromSdf"):
            raise ModelLoadError(
                f"{key!r} is described in SDF ({loader_cls.sdf_filename}), and this Pinocchio build has no "
                "SDFormat support; load a URDF model instead"
            )
        try:
            loader = loader_cls(verbose=False)
        except Exception as exc:  # example-robot-data raises bare exceptions
            raise ModelLoadError(f"example-robot-data cannot load {key!r}: {exc}") from exc
        urdf, srdf_path = loader.df_path, loader.srdf_path
        if ff == bool(loader_cls.free_flyer):
            wrapper = loader.robot
            model, cmodel, vmodel = wrapper.model, wrapper.collision_model, wrapper.visual_model
            q0 = np.array(wrapper.q0, dtype=float)
        else:
            posture = loader_cls.ref_posture
            model, cmodel, vmodel, q0 = _load_urdf(
                urdf, srdf_path, [os.path.join(loader.model_path, "../..")], ff, posture
            )
        name = key
    else:
        looks_like_path = key.endswith(".urdf") or os.sep in key or os.path.exists(key)
        if not looks_like_path:
            raise ModelNotFound(key, [m.name for m in available_models()])
        urdf = key
        srdf_path = os.fspath(srdf) if srdf is not None else None
        model, cmodel, vmodel, q0 = _load_urdf(urdf, srdf_path, package_dirs, bool(free_flyer))
        name = os.path.splitext(os.path.basename(urdf))[0]
    full, q_full = model, q0
    model, cmodel, vmodel, q0 = _lock(model, cmodel, vmodel, q0, locked_joints)
    if g is not None:
        model.gravity = pin.Motion(g, np.zeros(3))
    robot = Robot(model, cmodel, vmodel, name=name, q0=q0, urdf_path=urdf, srdf_path=srdf_path)
    kept = set(model.names)
    robot.load_options = {
        "source": key,
        "srdf": None if srdf is None else os.fspath(srdf),
        "gravity": None if g is None else g.tolist(),
        "free_flyer": full.njoints > 1 and full.joints[1].shortname() == "JointModelFreeFlyer",
        "package_dirs": _default_package_dirs(urdf)
        if package_dirs is None
        else [os.fspath(d) for d in package_dirs],
        "locked_joints": {
            full.names[j]: np.atleast_1d(np.asarray(locked_joints[full.names[j]], dtype=float)).tolist()
            if isinstance(locked_joints, Mapping) and locked_joints.get(full.names[j]) is not None
            else q_full[full.joints[j].idx_q : full.joints[j].idx_q + full.joints[j].nq].tolist()
            for j in range(1, full.njoints)
            if full.names[j] not in kept
        },
    }
    return robot


#: The Panda's finger joints: ``load("panda", locked_joints=PANDA_FINGERS)`` is the 7-DoF arm.
PANDA_FINGERS = ("panda_finger_joint1", "panda_finger_joint2")

#: Longest chain :func:`serial_chain` builds (its Pinocchio Data would take ~4 GB).
MAX_CHAIN_LINKS = 500


def serial_chain(
    n: int,
    *,
    link_length: float = 0.2,
    axes: str = "xyz",
    rng: np.random.Generator | int | None = 0,
    name: str | None = None,
) -> Robot:
    """A serial chain of ``n`` revolute links built in code (the O(n) vs O(n³) examples of §5.2).

    Joint i turns about x, y or z drawn at random (``axes="xyz"``, Pinocchio's aligned joints, as in most
    URDFs) or about a random unit axis (``axes="random"``: then every entry of M(q) is non-zero). It sits
    ``link_length`` [m] along the z axis of joint i − 1, with limits ±π and a random rigid body: mass 0.5–2
    kg, centre of mass halfway along the link, the inertia of a solid box of that mass whose sides are 10–50 %
    of the link. The frame ``"tip"`` is at the end of the last link. A fixed seed gives the same chain.
    Memory: Pinocchio 4.1's ``Data`` of an n-joint chain takes about 32 n³ bytes (258 MB at n = 200), so n
    is capped at :data:`MAX_CHAIN_LINKS`.

    Raises:
        InvalidArgument: ``n`` is not an integer in [1, MAX_CHAIN_LINKS], ``link_length`` not > 0, or
            ``axes`` unknown.
    """
    n = _validate.integer(n, "n", minimum=1)
    if n > MAX_CHAIN_LINKS:
        raise InvalidArgument(
            f"n: at most {MAX_CHAIN_LINKS} links, received {n}: Pinocchio's Data of an n-joint chain takes "
            f"about 32 n³ bytes ({32 * n**3 / 1e9:.0f} GB here)"
        )
    length = _validate.scalar(link_length, "link_length", positive=True)
    axes = _validate.choice(axes, ("xyz", "random"), "axes")
    gen = np.random.default_rng(rng)
    model = pin.Model()
    model.name = name or f"serial_chain_{n}"
    joint_types = (pin.JointModelRX, pin.JointModelRY, pin.JointModelRZ)
    parent, placement = 0, pin.SE3.Identity()
    for i in range(1, n + 1):
        if axes == "xyz":
            joint = joint_types[int(gen.integers(3))]()
        else:
            axis = gen.normal(size=3)
            joint = pin.JointModelRevoluteUnaligned(axis / np.linalg.norm(axis))
        jid = model.addJoint(
            parent,
            joint,
            placement,
            f"joint{i}",
            max_effort=np.array([100.0]),
            max_velocity=np.array([10.0]),
            min_config=np.array([-np.pi]),
            max_config=np.array([np.pi]),
        )
        mass = float(gen.uniform(0.5, 2.0))
        sides = gen.uniform(0.1, 0.5, 3) * length
        inertia = pin.Inertia.FromBox(mass, *sides)
        inertia.lever = np.array([0.0, 0.0, length / 2])
        model.appendBodyToJoint(jid, inertia, pin.SE3.Identity())
        model.addBodyFrame(f"link{i}", jid, pin.SE3.Identity(), model.addJointFrame(jid))
        parent, placement = jid, pin.SE3(np.eye(3), np.array([0.0, 0.0, length]))
    model.addFrame(pin.Frame("tip", parent, model.getFrameId(f"link{n}"), placement, pin.FrameType.OP_FRAME))
    return Robot(model, name=model.name)
