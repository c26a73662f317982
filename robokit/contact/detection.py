"""Contacts from collision detection (§7 intro, step 1 "detect"): the robot's collision pairs as :class:`Contact`\\ s.

The simulator of §7 runs, at each step, (1) collision detection, (2) collision resolution (the contact models
of §5.3–5.5), (3) time integration. :func:`detect` is step 1: it runs the broad and narrow phases of Coal on
the collision pairs of ``robot.collision_model`` (robot–obstacle pairs from :func:`robokit.collision.add_obstacle`
and body–body pairs, :mod:`robokit.collision.pairs`) and turns every colliding pair into point contacts:

- the contact *patch* of the pair (``pin.computeContactPatches``: the polygon where the two shapes meet, a box
  resting flat on a half-space gives its 4 corners, so that it rests flat), or with ``patches=False`` Coal's
  single deepest point per pair;
- each point C is the midpoint of the two witness points x₁ ∈ A₁, x₂ ∈ A₂; its normal n points from the other
  side into the body that carries ``Contact.frame``; its penetration is (x₁ − x₂)·n_12 where n_12 is Coal's
  normal from A₁ to A₂ (> 0: overlapping; Coal's own ``penetration_depth`` is its negative, a signed distance).

Which side is the body: a geometry fixed to the world (joint 0: the obstacles, a fixed base) is never the body
(``other=None``); between two moving geometries the first of the pair carries ``frame`` and the second
``other`` (body–body contact, λ on the first, −λ on the second). ``frame`` is the geometry's ``parentFrame``
(its link), or a frame of its joint when the geometry has none.

Margin: with ``margin`` = ε > 0, pairs closer than ε are reported too, with a negative penetration (the gap);
the velocity-level simulator lets such a contact close by at most its gap in one step (no force before).

Detection keeps its own ``pin.GeometryData`` per robot (with ``enable_contact`` on and its own security
margins), so it never changes the requests of ``robot.collision_data`` that :mod:`robokit.collision.checking`
owns. μ comes from :mod:`robokit.contact.friction` (or the ``mu`` given).
"""

from __future__ import annotations

import math
import weakref
from typing import TYPE_CHECKING, Any, NamedTuple

import numpy as np
import pinocchio as pin

from robokit import _validate
from robokit._conventions import Contact, contact_rotation
from robokit.contact.friction import _VERSION as _FRICTION_VERSION
from robokit.contact.friction import _lookup as _friction_lookup
from robokit.errors import InvalidArgument

if TYPE_CHECKING:
    from robokit.robot import Robot

__all__ = ["detect"]


class RawContacts(NamedTuple):
    """Detected contact points as arrays (what the simulator's loop reads; :func:`detect` builds Contacts).

    K points: ``frame``/``joint`` (K,) the body side's frame and joint; ``other``/``other_joint`` (K,) the
    other side's (−1 / 0 for the world); ``point`` (K, 3) world position of C [m]; ``normal`` (K, 3) world
    unit normal into the body; ``penetration`` (K,) [m] (> 0 overlapping); ``mu`` (K,) (NaN: none
    registered); ``pair`` (K,) index of the collision pair; ``key`` K names ``"geomA|geomB#k"``.
    """

    frame: np.ndarray
    joint: np.ndarray
    other: np.ndarray
    other_joint: np.ndarray
    point: np.ndarray
    normal: np.ndarray
    penetration: np.ndarray
    mu: np.ndarray
    pair: np.ndarray
    key: list[str]


def _geometry_frame(model: pin.Model, go: pin.GeometryObject) -> int:
    """The frame that carries geometry ``go``: its ``parentFrame``, else a frame of its joint."""
    joint, fid = go.parentJoint, go.parentFrame
    if 0 <= fid < model.nframes and model.frames[fid].parentJoint == joint and (fid > 0 or joint == 0):
        return int(fid)
    candidates = [k for k, f in enumerate(model.frames) if f.parentJoint == joint]
    joints = [k for k in candidates if model.frames[k].type == pin.FrameType.JOINT]
    if joints or candidates:
        return int((joints or candidates)[0])
    raise InvalidArgument(f"geometry {go.name!r}: no frame of the model sits on its joint {joint}")


class _Detector:
    """The collision pairs of one robot prepared once: sides, frames, names, μ, and a GeometryData of its own."""

    def __init__(self, robot: Robot) -> None:
        model, cmodel = robot.model, robot.collision_model
        self.robot_ref = weakref.ref(robot)
        self.cmodel = cmodel
        self.ngeoms = cmodel.ngeoms
        self.npairs = len(cmodel.collisionPairs)
        self.gdata = cmodel.createData()
        for request in self.gdata.collisionRequests:
            request.enable_contact = True
        self.margin = 0.0
        geoms = cmodel.geometryObjects
        frames = [_geometry_frame(model, go) if go.parentJoint != 0 else -1 for go in geoms]
        self.pairs: list[tuple[int, int, int, int, int, int, str]] = []
        # per pair k: (k, sign, frame, joint, other, other_joint, name prefix) with sign the factor turning
        # Coal's normal (A1 → A2) into the normal into the body
        self.mu_names: list[tuple[str, str]] = []
        for k, p in enumerate(cmodel.collisionPairs):
            i, j = p.first, p.second
            ji, jj = geoms[i].parentJoint, geoms[j].parentJoint
            if ji == 0 and jj == 0:
                continue
            if ji == 0:  # A1 is the world: the body is A2, its normal is n_12
                body, other, sign = j, i, 1
            else:  # the body is A1 (world or moving A2): its normal is −n_12
                body, other, sign = i, j, -1
            jo = geoms[other].parentJoint
            self.pairs.append(
                (
                    k,
                    sign,
                    frames[body],
                    geoms[body].parentJoint,
                    frames[other] if jo != 0 else -1,
                    jo,
                    f"{geoms[body].name}|{geoms[other].name}#",
                )
            )
            self.mu_names.append((geoms[body].name, geoms[other].name))
        self.friction_version = -1
        self.mu = np.full(len(self.pairs), np.nan)
        table = np.array([p[:6] for p in self.pairs], dtype=np.intp).reshape(-1, 6)
        self.pair, self.frame, self.joint = table[:, 0], table[:, 2], table[:, 3]
        self.other, self.other_joint = table[:, 4], table[:, 5]
        self.sign = table[:, 1].astype(float)
        self.keys: list[list[str]] = [[f"{p[6]}{i}" for i in range(4)] for p in self.pairs]
        self.results = [self.gdata.collisionResults[k] for k, *_ in self.pairs]
        self.patches = [self.gdata.contactPatchResults[k] for k, *_ in self.pairs]

    def stale(self, robot: Robot) -> bool:
        cmodel = robot.collision_model
        return (
            cmodel is not self.cmodel
            or cmodel.ngeoms != self.ngeoms
            or len(cmodel.collisionPairs) != self.npairs
        )

    def refresh_friction(self, robot: Robot) -> None:
        if self.friction_version != _FRICTION_VERSION[0]:
            for n, (a, b) in enumerate(self.mu_names):
                mu = _friction_lookup(robot, a, b)
                self.mu[n] = np.nan if mu is None else mu
            self.friction_version = _FRICTION_VERSION[0]

    def set_margin(self, margin: float) -> None:
        if margin != self.margin:
            for request in self.gdata.collisionRequests:
                request.security_margin = margin
            self.margin = margin

    def run(self, robot: Robot, q: np.ndarray, patches: bool) -> RawContacts:
        """Broad + narrow phase at q (q already checked; the margin already set)."""
        gdata = self.gdata
        if self.friction_version != _FRICTION_VERSION[0]:
            self.refresh_friction(robot)
        pin.computeCollisions(robot.model, robot.data, self.cmodel, gdata, q, False)
        if patches:
            pin.computeContactPatches(self.cmodel, gdata)
        owner: list[int] = []  # per point: the index n of its pair in self.pairs
        key: list[str] = []
        p1s: list[np.ndarray] = []
        p2s: list[np.ndarray] = []
        normals: list[np.ndarray] = []
        keys = self.keys
        for n, res in enumerate(self.results):
            if not res.isCollision():
                continue
            count = 0
            if patches:
                presult = self.patches[n]
                for c in range(presult.numContactPatches()):
                    patch = presult.getContactPatch(c)
                    normal = patch.getNormal()
                    for i in range(patch.size()):
                        p1s.append(patch.getPointShape1(i))
                        p2s.append(patch.getPointShape2(i))
                        normals.append(normal)
                    count += patch.size()
            else:
                for c in range(res.numContacts()):
                    contact = res.getContact(c)
                    p1s.append(contact.getNearestPoint1())
                    p2s.append(contact.getNearestPoint2())
                    normals.append(contact.normal)
                count = res.numContacts()
            names = keys[n]
            while len(names) < count:
                names.append(f"{self.pairs[n][6]}{len(names)}")
            key.extend(names[:count])
            owner.extend([n] * count)
        if not key:
            return _EMPTY
        idx = np.array(owner, dtype=np.intp)
        P1, P2, N = np.array(p1s), np.array(p2s), np.array(normals)
        penetration = ((P1 - P2) * N).sum(axis=1)
        normal = N * self.sign[idx][:, None]
        point = 0.5 * (P1 + P2)
        raw = RawContacts(
            self.frame[idx],
            self.joint[idx],
            self.other[idx],
            self.other_joint[idx],
            point,
            normal,
            penetration,
            self.mu[idx],
            self.pair[idx],
            key,
        )
        if not math.isfinite(float(penetration.sum() + point.sum() + normal.sum())):
            # a degenerate pair (two crossing meshes: no normal) gives no contact
            ok = np.isfinite(penetration) & np.isfinite(point).all(axis=1) & np.isfinite(normal).all(axis=1)
            keep = np.flatnonzero(ok)
            raw = RawContacts(
                raw.frame[keep],
                raw.joint[keep],
                raw.other[keep],
                raw.other_joint[keep],
                point[keep],
                normal[keep],
                penetration[keep],
                raw.mu[keep],
                raw.pair[keep],
                [key[i] for i in keep],
            )
        return raw


_EMPTY = RawContacts(
    np.zeros(0, dtype=np.intp),
    np.zeros(0, dtype=np.intp),
    np.zeros(0, dtype=np.intp),
    np.zeros(0, dtype=np.intp),
    np.zeros((0, 3)),
    np.zeros((0, 3)),
    np.zeros(0),
    np.zeros(0),
    np.zeros(0, dtype=np.intp),
    [],
)

#: Robot → its detector (rebuilt when the collision model, its geometries or its pairs change).
_DETECTORS: weakref.WeakKeyDictionary[Robot, _Detector] = weakref.WeakKeyDictionary()


def _detector(robot: Robot) -> _Detector:
    det = _DETECTORS.get(robot)
    if det is None or det.stale(robot):
        det = _Detector(robot)
        _DETECTORS[robot] = det
    return det


def _detect_raw(robot: Robot, q: np.ndarray, margin: float, patches: bool) -> RawContacts:
    """:func:`detect` without the checks and without building Contacts (the simulator's step 1)."""
    det = _detector(robot)
    det.set_margin(margin)
    return det.run(robot, q, patches)


def _contacts(robot: Robot, raw: RawContacts, mu: float | None) -> list[Contact]:
    """Contacts from raw detections; robot.data holds the joint placements of the detection."""
    model, data = robot.model, robot.data
    out = []
    for k in range(len(raw.key)):
        fid = int(raw.frame[k])
        oMf = data.oMi[int(raw.joint[k])] * model.frames[fid].placement
        Rc = contact_rotation(raw.normal[k])
        fMc = oMf.actInv(pin.SE3(Rc, raw.point[k]))
        mu_k = mu if mu is not None else (None if math.isnan(raw.mu[k]) else float(raw.mu[k]))
        other = None if raw.other[k] < 0 else int(raw.other[k])
        out.append(
            Contact(
                fid,
                fMc,
                mu=mu_k,
                normal=raw.normal[k],
                other=other,
                penetration=float(raw.penetration[k]),
                name=raw.key[k],
            )
        )
    return out


def detect(
    robot: Robot,
    q: Any,
    *,
    margin: float = 0.0,
    mu: float | None = None,
    patches: bool = True,
) -> list[Contact]:
    """The robot's contacts at q: every colliding collision pair turned into point :class:`Contact`\\ s (§7 intro).

    Args:
        robot: the robot, its collision pairs and obstacles (``robot.collision_model``).
        q: configuration (nq,).
        margin: ε ≥ 0 [m]: pairs closer than ε count too (their contacts have penetration −gap < 0).
        mu: Coulomb's μ ≥ 0 for every contact; None (default) takes each pair's μ from
            :func:`robokit.contact.friction` (None when none is registered).
        patches: True (default): the contact patch of each pair (a box on a plane: its 4 corners); False:
            Coal's single deepest point per pair.

    Returns:
        The contacts, in the order of the collision pairs (the points of one pair in Coal's order), each with
        ``frame`` (the body's link frame), ``placement`` (C in that frame, its z axis the normal), ``normal``
        (world, into the body), ``other`` (None for the world, else the other body's frame),
        ``penetration`` [m] and ``name`` ``"geomA|geomB#k"`` (geomA on ``frame``'s body, k-th point of the
        pair).

    Raises:
        DimensionError, NonFiniteInput, InvalidConfiguration: a bad q. InvalidArgument: a negative margin,
        μ < 0, ``patches`` not a bool.
    """
    q = _validate.configuration(robot, q)
    m = _validate.scalar(margin, "margin [m]", nonnegative=True)
    mu_value = None if mu is None else _validate.scalar(mu, "mu", nonnegative=True)
    use_patches = _validate.flag(patches, "patches")
    raw = _detect_raw(robot, q, m, use_patches)
    return _contacts(robot, raw, mu_value)
