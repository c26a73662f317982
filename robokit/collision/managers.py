"""The broad phase (§7.1): which pairs of objects of a scene have overlapping world AABBs.

An object is a pair (coal shape, placement ``pin.SE3`` of the shape in the world). Its bounding volume is the
world axis-aligned bounding box of the shape's local AABB once rotated (so a rotated sphere gets the AABB of
its rotated cube), by the formula of Coal's ``coal.CollisionObject.computeAABB``, vectorised over the
objects. (Coal skips the rotation when it is within 1e-12 of the identity; the box here is then larger by
~1e-12 m: conservative.) Two boxes overlap
when their closed intervals overlap on the three axes: touching boxes count. The narrow phase (§7.2) then
runs only on the pairs returned here.

Methods, all returning exactly the same set of pairs (i, j), i < j:

- ``"naive"``: every pair tested (:func:`robokit.textbook.collision.naive_pairs`, numpy), O(N²).
- ``"sap"``: the textbook Sweep and Prune of §7.1.4 (:func:`~robokit.textbook.collision.sweep_and_prune`),
  warm-started from the previous sort order by :meth:`BroadPhase.update`.
- ``"dynamic_tree"``: the dynamic AABB tree of §7.1.3, ``coal.DynamicAABBTreeCollisionManager``.
- ``"coal_sap"``: Coal's Sweep and Prune, ``coal.SaPCollisionManager``.
- ``"ssap"``: Coal's simple SaP (sorted along the axis of largest variance), ``coal.SSaPCollisionManager``.
- ``"interval_tree"``: ``coal.IntervalTreeCollisionManager``.

How the pairs are read out of a Coal manager. Coal's Python bindings cannot subclass the callback that a
manager calls on each pair whose AABBs overlap, and ``CollisionCallBackCollect`` does not expose its list.
So each object gets a *proxy* ``coal.CollisionObject`` registered in the manager: a unit sphere at the origin
(all proxies overlap, so the narrow phase that ``CollisionCallBackDefault`` runs on each pair the manager
hands it always reports exactly one contact) whose AABB is overwritten with the object's world AABB (the
managers read ``getAABB()`` and never recompute it). The contacts name the proxy geometries, hence the
objects. Measured on Coal 3.0.3, and handled here:

- the managers disagree on *touching* boxes (``IntervalTreeCollisionManager`` and the batch build of
  ``SaPCollisionManager`` miss some, depending on the order of equal coordinates), so the proxy boxes are
  enlarged by one ulp (and at least 1e-100 m) on each side, and the candidate pairs are then filtered by the
  exact closed-interval test on the true boxes;
- ``SaPCollisionManager.registerObject`` (one object at a time) misses pairs and reports some twice, and its
  incremental ``update()`` misses pairs after some motions: the objects are registered in one batch, and
  ``"coal_sap"`` rebuilds the manager (a fresh batch sort) at each :meth:`BroadPhase.update`;
- ``IntervalTreeCollisionManager.update(objects)`` (the moved objects only) misses pairs, is slow (0.8 s for
  1 500 of 3 000 objects) and crashes when all objects move: ``"interval_tree"`` calls ``update()``, which
  checks every object (15-30 ms for N = 3 000) and is exact;
- ``DynamicAABBTreeArrayCollisionManager`` is not offered: it crashes (segmentation fault) on boxes larger
  than about 1e154 m and when the only object of a one-object scene is updated, and after updates it misses
  pairs between objects whose boxes are identical (tilted half-spaces, big obstacles at one place). (No
  manager is built for fewer than 2 objects: there are no pairs.)

Unbounded shapes (``coal.Halfspace``, ``coal.Plane``, whose local AABB is ±1.8e308 and whose rotated AABB
comes out of Coal as ±inf and meaningless values such as 1.1e308) get their exact world AABB: bounded on one
side along axis k when the world normal is exactly ±e_k, unbounded otherwise. Every AABB is then clipped to
[−:data:`BOUND`, :data:`BOUND`]³ with BOUND = 1e50 m, far beyond any scene; clipping is monotone, so it never
removes an overlap (objects entirely beyond 1e50 m would only get false positives).
"""

from __future__ import annotations

import math
from collections.abc import Iterable, Mapping
from typing import Any

import coal
import numpy as np
import pinocchio as pin

from robokit._validate import choice, se3_arrays
from robokit.errors import DimensionError, InvalidArgument
from robokit.textbook.collision import naive_pairs, sweep_and_prune

__all__ = ["BOUND", "METHODS", "BroadPhase", "broad_phase", "world_aabbs"]

#: Every world AABB is clipped to [−BOUND, BOUND]³ [m] (unbounded shapes; see the module docstring).
BOUND = 1e50

# method -> (Coal manager, how BroadPhase.update tells it about moved objects: "moved" = manager.update(the
# moved proxies), "all" = manager.update() (checks every object), "rebuild" = clear and register all again).
_COAL_MANAGERS: dict[str, tuple[type, str]] = {
    "dynamic_tree": (coal.DynamicAABBTreeCollisionManager, "moved"),
    "coal_sap": (coal.SaPCollisionManager, "rebuild"),
    "ssap": (coal.SSaPCollisionManager, "moved"),
    "interval_tree": (coal.IntervalTreeCollisionManager, "all"),
}
#: The valid values of ``method``.
METHODS: tuple[str, ...] = ("naive", "sap", *_COAL_MANAGERS)

_PAD = 1e-100  # [m] minimum enlargement of the proxy boxes (keeps their volume > 0, which Coal checks)


def _validate_method(method: Any) -> str:
    return str(choice(method, METHODS, "method"))


def _validate_objects(objects: Any) -> tuple[list[coal.CollisionGeometry], np.ndarray, np.ndarray]:
    """The shapes and the placements' rotations (N, 3, 3) and translations (N, 3) of ``objects``."""
    if isinstance(objects, (str, bytes, Mapping)) or not isinstance(objects, Iterable):
        raise InvalidArgument(
            f"objects: expected a sequence of pairs (coal shape, pin.SE3), received {type(objects).__name__}"
        )
    shapes: list[coal.CollisionGeometry] = []
    placements: list[Any] = []
    for i, item in enumerate(objects):
        try:
            shape, M = item
        except (TypeError, ValueError):
            raise InvalidArgument(
                f"objects[{i}]: expected a pair (coal shape, pin.SE3), received {type(item).__name__}"
            ) from None
        if not isinstance(shape, coal.CollisionGeometry):
            raise InvalidArgument(
                f"objects[{i}][0]: expected a coal shape (coal.CollisionGeometry: coal.Box, coal.Sphere, "
                f"coal.Convex, coal.BVHModelOBBRSS, ...), received {type(shape).__name__}"
            )
        shapes.append(shape)
        placements.append(M)
    R, t = se3_arrays(placements, labels=[f"objects[{i}][1]" for i in range(len(placements))])  # copies
    return shapes, R, t


def _unbounded_aabb(shape: coal.Halfspace | coal.Plane, M: pin.SE3) -> tuple[np.ndarray, np.ndarray]:
    """World AABB of the half-space {x : n·x ≤ d} or the plane {x : n·x = d} placed at M: in the world the
    normal is R n and the offset d + (R n)·p. Bounded (on one side for a half-space, both for a plane) along
    axis k only if R n is exactly ±e_k; otherwise the set is unbounded along every axis."""
    n = M.rotation @ np.asarray(shape.n, dtype=float)
    d = float(shape.d) + float(n @ M.translation)
    lower, upper = np.full(3, -BOUND), np.full(3, BOUND)
    nonzero = np.flatnonzero(n)
    if nonzero.size == 1:
        k = int(nonzero[0])
        bound = min(max(d / n[k], -BOUND), BOUND)
        if isinstance(shape, coal.Plane):
            lower[k] = upper[k] = bound
        elif n[k] > 0:
            upper[k] = bound  # x_k ≤ d / n_k
        else:
            lower[k] = bound  # x_k ≥ d / n_k
    return lower, upper


class _Scene:
    """The objects: shapes, placements (rotations R (N, 3, 3), translations t (N, 3)) and world AABBs (lower,
    upper), (N, 3) each, recomputed for the moved objects."""

    def __init__(self, shapes: list[coal.CollisionGeometry], R: np.ndarray, t: np.ndarray) -> None:
        self.shapes, self.R, self.t = shapes, R, t
        n = len(shapes)
        self.unbounded = [k for k, s in enumerate(shapes) if isinstance(s, (coal.Halfspace, coal.Plane))]
        self.local_lower, self.local_upper = np.zeros((n, 3)), np.zeros((n, 3))
        for k, shape in enumerate(shapes):
            if k not in self.unbounded:
                shape.computeLocalAABB()
                self.local_lower[k], self.local_upper[k] = shape.aabb_local.min_, shape.aabb_local.max_
        bad = np.flatnonzero(~np.isfinite(self.local_lower + self.local_upper).all(axis=1))
        if bad.size:  # never seen for a bounded shape; a clear error rather than a wrong answer
            k = int(bad[0])
            raise InvalidArgument(
                f"objects[{k}]: Coal returned a non-finite local AABB for this {type(shapes[k]).__name__}: "
                f"{self.local_lower[k].tolist()}, {self.local_upper[k].tolist()}"
            )
        self.lower, self.upper = np.empty((n, 3)), np.empty((n, 3))
        self.compute(np.arange(n))

    def placement(self, k: int) -> pin.SE3:
        return pin.SE3(self.R[k], self.t[k])

    def compute(self, rows: np.ndarray) -> None:
        """Recompute the AABBs of the objects ``rows`` from their current placements: the box of the rotated
        local AABB, t + Σⱼ min(R_kj lo_j, R_kj hi_j) ≤ x_k ≤ t + Σⱼ max(...) — the formula of Coal's
        ``CollisionObject.computeAABB`` (Arvo's), vectorised over the objects."""
        R, lo, hi = self.R[rows], self.local_lower[rows][:, None, :], self.local_upper[rows][:, None, :]
        a, b = R * lo, R * hi
        t = self.t[rows]
        self.lower[rows] = np.clip(t + np.minimum(a, b).sum(axis=2), -BOUND, BOUND)
        self.upper[rows] = np.clip(t + np.maximum(a, b).sum(axis=2), -BOUND, BOUND)
        if self.unbounded:
            for k in set(self.unbounded).intersection(rows.tolist()):
                self.lower[k], self.upper[k] = _unbounded_aabb(self.shapes[k], self.placement(k))


def _object_vector(objects: Iterable[coal.CollisionObject]) -> Any:
    """A C++ std::vector<coal::CollisionObject*> (coal binds none; pinocchio's converter is the same type)."""
    vec = pin.StdVec_coal_CollisionObjectPointer()
    for obj in objects:
        vec.append(obj)
    return vec


class _CoalPairs:
    """A Coal broad-phase manager on proxy objects (see the module docstring)."""

    def __init__(self, manager_type: type, update_mode: str, scene: _Scene) -> None:
        self.scene, self.update_mode = scene, update_mode
        n = len(scene.shapes)
        self.proxies = [coal.CollisionObject(coal.Sphere(1.0), coal.Transform3s()) for _ in range(n)]
        self.index = {p.collisionGeometry().id(): i for i, p in enumerate(self.proxies)}
        self._write_boxes(range(n))
        self.manager = manager_type()
        self.manager.registerObjects(_object_vector(self.proxies))
        self.manager.setup()

    def _write_boxes(self, indices: Iterable[int]) -> None:
        """Copy the objects' AABBs, enlarged by one ulp (and at least _PAD) per side, into their proxies."""
        rows = list(indices)
        lower, upper = self.scene.lower[rows], self.scene.upper[rows]
        lower = np.minimum(np.nextafter(lower, -math.inf), lower - _PAD)
        upper = np.maximum(np.nextafter(upper, math.inf), upper + _PAD)
        for i, lo, hi in zip(rows, lower, upper, strict=True):
            box = self.proxies[i].getAABB()  # a reference: writing it changes the proxy's AABB
            box.min_ = lo
            box.max_ = hi

    def update(self, moved: list[int]) -> None:
        self._write_boxes(moved)
        if self.update_mode == "moved":
            self.manager.update(_object_vector(self.proxies[i] for i in moved))
        elif self.update_mode == "all":
            self.manager.update()
        else:
            self.manager.clear()
            self.manager.registerObjects(_object_vector(self.proxies))
            self.manager.setup()

    def pairs(self) -> set[tuple[int, int]]:
        n = len(self.proxies)
        callback = coal.CollisionCallBackDefault()
        callback.data.request.num_max_contacts = n * (n - 1) // 2 + 1  # never reached: never stops early
        self.manager.collide(callback)
        index = self.index
        contacts = callback.data.result.getContacts()
        candidates = np.array(
            [(index[c.o1.id()], index[c.o2.id()]) for c in contacts], dtype=np.intp
        ).reshape(-1, 2)
        candidates.sort(axis=1)
        i, j = candidates[:, 0], candidates[:, 1]
        lower, upper = self.scene.lower, self.scene.upper
        overlap = np.all((lower[i] <= upper[j]) & (lower[j] <= upper[i]), axis=1)  # the exact closed test
        return set(map(tuple, candidates[overlap].tolist()))


class BroadPhase:
    """A scene of N objects (coal shape, ``pin.SE3``) and the pairs of them whose world AABBs overlap (§7.1).

    Args:
        objects: sequence of pairs (shape, M): shape a ``coal.CollisionGeometry``, M its placement in the
            world (``pin.SE3`` or 4×4 homogeneous matrix).
        method: one of :data:`METHODS` (module docstring); all give the same pairs.

    :meth:`pairs` returns the overlapping pairs; :meth:`update` moves objects and recomputes only what moved
    (their AABBs; the Coal manager's ``update``; the textbook SaP re-sorts from the previous order).
    ``len(bp)`` is N; :attr:`aabbs` the (lower, upper) corners, each (N, 3) [m].

    Example::

        bp = BroadPhase([(coal.Box(1, 1, 1), pin.SE3.Identity()), (coal.Sphere(0.5), M)])
        bp.pairs()                      # {(0, 1)} if the AABBs overlap
        bp.update({1: M_new})           # move object 1 only
    """

    def __init__(self, objects: Any, method: str = "dynamic_tree") -> None:
        self._method = _validate_method(method)
        self._scene = _Scene(*_validate_objects(objects))
        self._order: np.ndarray | None = None  # "sap": the sort order of the previous sweep
        self._coal: _CoalPairs | None = None
        if (
            self._method in _COAL_MANAGERS and len(self._scene.shapes) > 1
        ):  # < 2 objects: no pairs, and no crash
            self._coal = _CoalPairs(*_COAL_MANAGERS[self._method], self._scene)
        self._pairs: set[tuple[int, int]] | None = None

    @property
    def method(self) -> str:
        return self._method

    @property
    def aabbs(self) -> tuple[np.ndarray, np.ndarray]:
        """(lower, upper): read-only (N, 3) views of the world AABB corners [m], clipped to ±:data:`BOUND`
        (views: they follow later updates)."""
        lower, upper = self._scene.lower.view(), self._scene.upper.view()
        lower.flags.writeable = upper.flags.writeable = False
        return lower, upper

    @property
    def placements(self) -> tuple[pin.SE3, ...]:
        """The current placements (copies)."""
        return tuple(self._scene.placement(k) for k in range(len(self)))

    def __len__(self) -> int:
        return len(self._scene.shapes)

    def __repr__(self) -> str:
        return f"BroadPhase({len(self)} objects, method={self._method!r})"

    def pairs(self) -> set[tuple[int, int]]:
        """The pairs (i, j), i < j, of objects whose world AABBs overlap (touching counts)."""
        if self._pairs is None:
            self._pairs = self._compute()
        return set(self._pairs)

    def _compute(self) -> set[tuple[int, int]]:
        lower, upper = self._scene.lower, self._scene.upper
        if self._method == "naive":
            return naive_pairs(lower, upper)
        if self._method == "sap":
            pairs, self._order = sweep_and_prune(lower, upper, order=self._order)
            return pairs
        return self._coal.pairs() if self._coal is not None else set()

    def update(self, placements: Any) -> None:
        """Move objects: ``placements`` is a sequence of N placements (all objects; those equal to the current
        placement are skipped) or a mapping {index: placement} for the objects that moved.

        All placements are validated before anything changes. Only the moved objects' AABBs are recomputed.
        """
        n = len(self)
        if isinstance(placements, Mapping):
            indices = []
            for k in placements:
                if isinstance(k, bool) or not isinstance(k, (int, np.integer)) or not 0 <= k < n:
                    raise InvalidArgument(
                        f"placements: unknown object index {k!r}; the scene has objects 0 … {n - 1}"
                        if n
                        else f"placements: unknown object index {k!r}; the scene is empty"
                    )
                indices.append(int(k))
            rows = np.array(indices, dtype=np.intp)
            R, t = se3_arrays(list(placements.values()), labels=[f"placements[{k}]" for k in indices])
        elif isinstance(placements, (pin.SE3, np.ndarray, str, bytes)) or not isinstance(
            placements, Iterable
        ):
            raise InvalidArgument(
                "placements: expected a sequence of N pin.SE3 or a mapping {index: pin.SE3}, received "
                f"{type(placements).__name__}"
            )
        else:
            placements = list(placements)
            if len(placements) != n:
                raise DimensionError("placements", (n,), (len(placements),))
            rows = np.arange(n)
            R, t = se3_arrays(placements, "placements")
        scene = self._scene
        changed = (scene.R[rows] != R).any(axis=(1, 2)) | (t != scene.t[rows]).any(axis=1)
        moved = np.unique(rows[changed])
        if not moved.size:
            return
        scene.R[rows[changed]], scene.t[rows[changed]] = R[changed], t[changed]
        scene.compute(moved)
        if self._coal is not None:
            self._coal.update(moved.tolist())
        self._pairs = None


def broad_phase(objects: Any, method: str = "dynamic_tree") -> set[tuple[int, int]]:
    """The pairs (i, j), i < j, of ``objects`` (pairs (coal shape, pin.SE3)) whose world AABBs overlap
    (§7.1); ``method`` is one of :data:`METHODS`, all of which give the same set. See :class:`BroadPhase`."""
    return BroadPhase(objects, method=method).pairs()


def world_aabbs(objects: Any) -> tuple[np.ndarray, np.ndarray]:
    """(lower, upper), each (N, 3) [m]: the world AABBs of ``objects`` as every method of this module uses
    them (the formula of Coal's ``computeAABB``; exact for half-spaces and planes; clipped to ±:data:`BOUND`)."""
    scene = _Scene(*_validate_objects(objects))
    return scene.lower, scene.upper
