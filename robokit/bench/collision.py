"""Benchmark topic ``collision`` (Chapters 6.2 and 7): broad phase, narrow phase, robot collision checking.

Three groups of cases, every number measured in the run that prints it:

**Broad phase (§7.1)**, one case per scene size N = 10, 100, 1 000, 10 000 (``--quick``: up to 1 000).
A scene of N boxes, spheres and capsules at constant density (the cube holding them grows like N^⅓) moves
along a precomputed, seeded, periodic trajectory of :data:`STEPS` steps: each object oscillates about its
own rest pose (a few cm, a few tenths of a radian per step), so the trajectory can be replayed in a loop
without a jump. One timed call is one step of a simulator: the objects move, ``BroadPhase.update`` (all N
placements) and ``BroadPhase.pairs()``. Implementations: every :data:`robokit.collision.managers.METHODS`
(``naive`` O(N²) test of every pair, the baseline; ``sap`` the textbook Sweep and Prune warm-started from the
previous order; the Coal managers) and ``update_only``, the part of a step that every method shares (the
validation of the N placements and the N AABBs recomputed, vectorised, by Coal's ``computeAABB`` formula), timed without
``pairs()``. Before timing, all methods are run side by side on the first steps of the trajectory and their
pair sets compared with ``naive``'s: ``max_error`` is the total number of pairs in the symmetric differences
(0: all methods agree), metric ``pairs`` the mean number of overlapping pairs per step. :func:`summary` fits
the scaling exponent k of t ∝ N^k per method (least squares on log t vs log N over the sizes run), prints
it and records it as metric ``scaling_exponent`` of every broad-phase record.

**Narrow phase (§7.2)**, one case per kind of pair (box–box, sphere–sphere, convex hulls of two of the
Panda's collision meshes) and per regime (separated, penetrating), on a seeded sample of pairs; one timed
call runs the whole sample. Implementations: ``coal_raw`` (``coal.distance`` with a signed-distance request,
the reference), ``coal_default``, ``coal_polyak``, ``coal_nesterov`` (:func:`robokit.collision.narrow_phase.
distance` with each ``gjk_variant``: the gap to ``coal_raw`` is the wrapper, which validates the inputs and
re-runs Coal's GJK on the side to read its iteration counter), ``gjk`` (textbook GJK + EPA, §7.2.4) and
``frank_wolfe`` (textbook, §7.2.3, with a budget of :data:`FRANK_WOLFE_BUDGET` iterations), and
``frank_wolfe_away`` (the same with Wolfe's away steps, which stop its zig-zag on polytopes). Baseline
``coal_default``. Metrics: mean ``iterations`` per pair (Coal's GJK counter; the textbook GJK also counts its
EPA support points), ``unconverged`` and ``wrong_verdict`` (in_collision differs from Coal's) counts.
``max_error`` is max |d − d_coal_raw| [m]; Frank-Wolfe has no EPA (it reports d = 0 on contact), so on
penetrating pairs its error is measured against max(d_coal_raw, 0), i.e. it only checks the verdict.

**Robot (§6.2)**: the Panda in a cluttered scene (:data:`N_OBSTACLES` seeded boxes, spheres and capsules
around the arm, added with :func:`~robokit.collision.obstacles.add_obstacle`) queried at
:data:`N_CONFIGURATIONS` seeded random configurations, a mix of free and colliding ones as a planner sees
them; one timed call queries them all, in the same order for every implementation. ``in_collision`` vs the
raw ``pin.computeCollisions(model, data, cmodel, cdata, q, True)`` it wraps (target: within 1.1×), on the
meshes and on :func:`~robokit.collision.convex.convex_hulls`; then meshes vs hulls for ``in_collision`` and
``distance_to_collision`` (baseline ``meshes``; :func:`summary` prints the speed-ups).
"""

from __future__ import annotations

import math
from collections.abc import Callable, Iterator, Sequence
from typing import Any

import coal
import numpy as np
import pinocchio as pin

from robokit import load
from robokit.bench import Case, Target
from robokit.bench.scaling import fit_exponent
from robokit.collision import shapes
from robokit.collision.checking import distance_to_collision, in_collision
from robokit.collision.convex import convex_hulls
from robokit.collision.managers import METHODS, BroadPhase
from robokit.collision.narrow_phase import distance
from robokit.collision.obstacles import add_obstacle
from robokit.robot import Robot
from robokit.textbook import collision as textbook

__all__ = ["FRANK_WOLFE_BUDGET", "N_CONFIGURATIONS", "N_OBSTACLES", "STEPS", "cases", "summary"]

TOPIC = "collision"
#: Steps of the periodic trajectory of the broad-phase scenes.
STEPS = 16
#: Iteration budget of the textbook Frank-Wolfe here (its default, 10 000, takes 0.2 s on each pair whose
#: closest points lie inside faces, where Frank-Wolfe converges like O(1/k)).
FRANK_WOLFE_BUDGET = 1000
#: Obstacles around the Panda and configurations queried per timed call (robot cases).
N_OBSTACLES = 15
N_CONFIGURATIONS = 50

_BROAD_SIZES = (10, 100, 1000, 10_000)
_BROAD_NAME = "broad_phase"
_SPEEDUP_CASES = ("in_collision meshes→hulls", "distance_to_collision meshes→hulls")


def cases(quick: bool, rng: np.random.Generator) -> Iterator[Case]:
    yield from _narrow_phase_cases(quick, rng)
    yield from _robot_cases(quick, rng)
    yield from _broad_phase_cases(quick, rng)  # last: its large scenes are built after the others' inputs


# -- broad phase (§7.1) ----------------------------------------------------------------------------------------


def _random_rotations(rng: np.random.Generator, n: int) -> np.ndarray:
    """(n, 3, 3) rotations uniform on SO(3) (normalised Gaussian quaternions)."""
    return np.array([pin.Quaternion(*rng.normal(size=4)).normalized().matrix() for _ in range(n)])


def _moving_scene(
    n: int, rng: np.random.Generator
) -> tuple[list[tuple[coal.CollisionGeometry, pin.SE3]], list[list[pin.SE3]]]:
    """N objects (sizes 5-30 cm) at a constant density of 8 per m³ in a cube of side N^⅓ / 2 [m], and the
    :data:`STEPS` placements of each along a periodic trajectory: position p_i + a_i sin θ_t, rotation
    R_i exp(ω_i sin θ_t), θ_t = 2π t / STEPS + φ_i, with |a_i| ≤ 5.2 cm and |ω_i| = 0.3 rad (at most 2 cm and
    0.12 rad per step)."""
    side = 0.5 * n ** (1.0 / 3.0)  # [m]
    geoms: list[coal.CollisionGeometry] = []
    for i in range(n):
        kind = i % 3
        if kind == 0:
            geoms.append(shapes.box(*rng.uniform(0.05, 0.3, 3)))
        elif kind == 1:
            geoms.append(shapes.sphere(float(rng.uniform(0.03, 0.15))))
        else:
            geoms.append(shapes.capsule(float(rng.uniform(0.02, 0.08)), float(rng.uniform(0.1, 0.3))))
    rest_p = rng.uniform(0.0, side, (n, 3))
    rest_R = _random_rotations(rng, n)
    amp = rng.uniform(-0.03, 0.03, (n, 3))
    axes = rng.normal(size=(n, 3))
    omega = 0.3 * axes / np.linalg.norm(axes, axis=1, keepdims=True)
    phase = rng.uniform(0.0, 2 * np.pi, n)
    steps = []
    for t in range(STEPS):
        s = np.sin(2 * np.pi * t / STEPS + phase)
        p = rest_p + amp * s[:, None]
        steps.append([pin.SE3(rest_R[i] @ pin.exp3(omega[i] * s[i]), p[i]) for i in range(n)])
    return list(zip(geoms, steps[0], strict=True)), steps


class _SceneStep:
    """One simulator step per call: the next placements of the trajectory, ``update``, then ``pairs()``."""

    def __init__(self, bp: BroadPhase, steps: Sequence[Sequence[pin.SE3]]) -> None:
        self.bp, self.steps, self.t = bp, steps, 0

    def move(self) -> None:
        self.t = (self.t + 1) % len(self.steps)
        self.bp.update(self.steps[self.t])

    def __call__(self) -> set[tuple[int, int]]:
        self.move()
        return self.bp.pairs()


def _broad_phase_cases(quick: bool, rng: np.random.Generator) -> Iterator[Case]:
    sizes = [n for n in _BROAD_SIZES if not quick or n <= 1000]
    for n in sizes:
        objects, steps = _moving_scene(n, rng)
        runners = {m: _SceneStep(BroadPhase(objects, method=m), steps) for m in METHODS}
        # all methods side by side on the first steps: their pair sets must be naive's
        n_check = 2 if n > 1000 else (3 if quick else STEPS)
        disagreements = dict.fromkeys(runners, 0)
        pair_counts: dict[str, list[int]] = {m: [] for m in runners}
        for _ in range(n_check):
            found = {m: run() for m, run in runners.items()}
            reference = found["naive"]
            for m, pairs in found.items():
                disagreements[m] += len(pairs ^ reference)
                pair_counts[m].append(len(pairs))
        impls: dict[str, Callable[[], object]] = dict(runners)
        impls["update_only"] = _SceneStep(BroadPhase(objects, method="naive"), steps).move
        metrics = {m: {"N": float(n), "pairs": float(np.mean(c))} for m, c in pair_counts.items()}
        metrics["update_only"] = {"N": float(n)}
        yield Case(
            TOPIC,
            f"{_BROAD_NAME}[N={n}]",
            "7.1",
            "",
            impls,
            {m: float(d) for m, d in disagreements.items()},
            baseline="naive",
            metrics=metrics,
            rounds=9 if n > 1000 else None,
            note=(
                f"one call = one step of a moving scene of {n} boxes, spheres and capsules: BroadPhase.update "
                f"(all N placements) + pairs(); max_error = pairs differing from naive's over {n_check} steps; "
                "update_only = the update alone (validation + AABBs), the cost every method shares"
            ),
        )


# -- narrow phase (§7.2) ---------------------------------------------------------------------------------------

_NarrowPair = tuple[coal.CollisionGeometry, pin.SE3, coal.CollisionGeometry, pin.SE3]


def _signed_request() -> coal.DistanceRequest:
    req = coal.DistanceRequest()
    req.enable_signed_distance = True
    return req


def _centre_and_radius(shape: coal.CollisionGeometry) -> tuple[np.ndarray, float]:
    """A centre (local frame) and the radius of a ball about it that holds the shape [m]."""
    if isinstance(shape, coal.Sphere):
        return np.zeros(3), float(shape.radius)
    P = shapes.vertices(shape)
    c = P.mean(axis=0)
    return c, float(np.max(np.linalg.norm(P - c, axis=1)))


def _pair_sample(
    make: Callable[[], tuple[coal.CollisionGeometry, coal.CollisionGeometry]],
    n: int,
    penetrating: bool,
    rng: np.random.Generator,
) -> list[_NarrowPair]:
    """``n`` placed pairs, all separated (d > 1 mm) or all penetrating (d < −1 mm) by Coal's signed distance:
    shape 1 centred at the origin, shape 2 in a random direction at a random distance within reach."""
    req, out = _signed_request(), []
    for _ in range(10_000):
        s1, s2 = make()
        (c1, r1), (c2, r2) = _centre_and_radius(s1), _centre_and_radius(s2)
        R1, R2 = _random_rotations(rng, 2)
        u = rng.normal(size=3)
        u /= np.linalg.norm(u)
        reach = (0.8 if penetrating else 1.3) * (r1 + r2)
        M1 = pin.SE3(R1, -R1 @ c1)
        M2 = pin.SE3(R2, float(rng.uniform(0.0, reach)) * u - R2 @ c2)
        d = coal.distance(s1, M1, s2, M2, req, coal.DistanceResult())
        if (d < -1e-3) if penetrating else (d > 1e-3):
            out.append((s1, M1, s2, M2))
            if len(out) == n:
                return out
    raise RuntimeError("could not draw the narrow-phase sample")  # pragma: no cover (never seen)


def _narrow_impls(sample: list[_NarrowPair]) -> dict[str, Callable[[], list[Any]]]:
    """Each implementation as one callable over the whole sample (returns the per-pair results)."""
    req = _signed_request()

    def coal_raw() -> list[Any]:
        return [coal.distance(s1, M1, s2, M2, req, coal.DistanceResult()) for s1, M1, s2, M2 in sample]

    def robokit(variant: str) -> Callable[[], list[Any]]:
        def run() -> list[Any]:
            return [distance(s1, M1, s2, M2, gjk_variant=variant) for s1, M1, s2, M2 in sample]

        return run

    def gjk() -> list[Any]:
        return [textbook.gjk(s1, M1, s2, M2) for s1, M1, s2, M2 in sample]

    def frank_wolfe(away_steps: bool) -> Callable[[], list[Any]]:
        def run() -> list[Any]:
            return [
                textbook.frank_wolfe(s1, M1, s2, M2, max_iterations=FRANK_WOLFE_BUDGET, away_steps=away_steps)
                for s1, M1, s2, M2 in sample
            ]

        return run

    return {
        "coal_default": robokit("default"),
        "coal_raw": coal_raw,
        "coal_polyak": robokit("polyak"),
        "coal_nesterov": robokit("nesterov"),
        "gjk": gjk,
        "frank_wolfe": frank_wolfe(False),
        "frank_wolfe_away": frank_wolfe(True),
    }


def _panda_hulls() -> list[coal.ConvexBase]:
    """Convex hulls of the Panda's collision meshes (links 0-7 and the hand)."""
    cmodel = load("panda").collision_model
    return [
        shapes.convex_hull_of(go.geometry)
        for go in cmodel.geometryObjects
        if isinstance(go.geometry, coal.BVHModelBase)
    ]


def _narrow_phase_cases(quick: bool, rng: np.random.Generator) -> Iterator[Case]:
    n_pairs = 4 if quick else 16
    hulls = _panda_hulls()

    def boxes() -> tuple[coal.CollisionGeometry, coal.CollisionGeometry]:
        return shapes.box(*rng.uniform(0.05, 0.3, 3)), shapes.box(*rng.uniform(0.05, 0.3, 3))

    def spheres() -> tuple[coal.CollisionGeometry, coal.CollisionGeometry]:
        return shapes.sphere(float(rng.uniform(0.03, 0.15))), shapes.sphere(float(rng.uniform(0.03, 0.15)))

    def panda_hulls() -> tuple[coal.CollisionGeometry, coal.CollisionGeometry]:
        i, j = rng.integers(len(hulls), size=2)
        return hulls[i], hulls[j]

    kinds: list[tuple[str, str, Callable[[], tuple[coal.CollisionGeometry, coal.CollisionGeometry]], str]] = [
        ("box–box", "", boxes, "boxes of sides 5-30 cm"),
        (
            "sphere–sphere",
            "",
            spheres,
            "spheres of radii 3-15 cm; Coal solves sphere–sphere in closed form (no GJK: 0 iterations, and "
            "the three gjk variants run the same code)",
        ),
        ("hull–hull", "panda", panda_hulls, "convex hulls (102-152 vertices) of two Panda collision meshes"),
    ]
    for label, robot, make, what in kinds:
        for penetrating in (False, True):
            sample = _pair_sample(make, n_pairs, penetrating, rng)
            impls = _narrow_impls(sample)
            results = {name: fn() for name, fn in impls.items()}
            reference = [float(d) for d in results["coal_raw"]]
            max_error: dict[str, float] = {}
            metrics: dict[str, dict[str, float]] = {}
            for name, res in results.items():
                if name == "coal_raw":
                    continue
                target = [max(d, 0.0) for d in reference] if name.startswith("frank_wolfe") else reference
                max_error[name] = max(abs(float(r.distance) - d) for r, d in zip(res, target, strict=True))
                metrics[name] = {
                    "iterations": float(np.mean([r.iterations for r in res])),
                    "unconverged": float(sum(not r.converged for r in res)),
                    "wrong_verdict": float(
                        sum(bool(r.in_collision) != (d <= 0.0) for r, d in zip(res, reference, strict=True))
                    ),
                }
            max_error["coal_raw"] = 0.0
            regime = "penetrating" if penetrating else "separated"
            yield Case(
                TOPIC,
                f"distance {label} {regime} ({n_pairs} pairs/call)",
                "7.2",
                robot,
                dict(impls),
                max_error,
                baseline="coal_default",
                metrics=metrics,
                rounds=None if quick else 15,
                note=(
                    f"{what}; one call = the {n_pairs} {regime} pairs; max_error = max |d − d_coal_raw| [m] "
                    "(frank_wolfe, frank_wolfe_away: against max(d_coal_raw, 0), no EPA); Frank-Wolfe budget "
                    f"{FRANK_WOLFE_BUDGET} iterations; textbook gjk iterations include its EPA support points"
                ),
            )


# -- robot (§6.2) ---------------------------------------------------------------------------------------------


def _cluttered_panda(rng: np.random.Generator) -> Robot:
    """The Panda with :data:`N_OBSTACLES` boxes, spheres and capsules (5-40 cm) in its workspace: centres
    0.3 m to 0.9 m from the shoulder and more than 0.3 m from the base's vertical axis, random orientations."""
    robot = load("panda")
    shoulder = np.array([0.0, 0.0, 0.333])
    for k in range(N_OBSTACLES):
        while True:
            p = np.array([*rng.uniform(-0.8, 0.8, 2), rng.uniform(0.0, 1.2)])
            if math.hypot(p[0], p[1]) > 0.3 and 0.3 < np.linalg.norm(p - shoulder) < 0.9:
                break
        kind = k % 3
        if kind == 0:
            shape: coal.CollisionGeometry = shapes.box(*rng.uniform(0.05, 0.25, 3))
        elif kind == 1:
            shape = shapes.sphere(float(rng.uniform(0.04, 0.12)))
        else:
            shape = shapes.capsule(float(rng.uniform(0.02, 0.06)), float(rng.uniform(0.1, 0.4)))
        add_obstacle(robot, f"obstacle_{k}", shape, pin.SE3(_random_rotations(rng, 1)[0], p))
    return robot


def _queries(
    fn: Callable[[Robot, np.ndarray], Any], robot: Robot, qs: list[np.ndarray]
) -> Callable[[], list[Any]]:
    def run() -> list[Any]:
        return [fn(robot, q) for q in qs]

    return run


def _raw_collisions(robot: Robot, q: np.ndarray) -> bool:
    return bool(
        pin.computeCollisions(robot.model, robot.data, robot.collision_model, robot.collision_data, q, True)
    )


def _robot_cases(quick: bool, rng: np.random.Generator) -> Iterator[Case]:
    meshes = _cluttered_panda(rng)
    hulls = convex_hulls(meshes)
    qs = [meshes.random_configuration(rng) for _ in range(N_CONFIGURATIONS)]
    n_pairs = len(meshes.collision_model.collisionPairs)
    scene = f"Panda, {N_OBSTACLES} obstacles, {n_pairs} collision pairs, {len(qs)} random configurations"
    answers: dict[str, list[bool]] = {}
    for label, robot in (("meshes", meshes), ("hulls", hulls)):
        impls: dict[str, Callable[[], list[Any]]] = {
            "robokit": _queries(in_collision, robot, qs),
            "pinocchio": _queries(_raw_collisions, robot, qs),
        }
        ours, raw = impls["robokit"](), impls["pinocchio"]()
        answers[label] = ours
        yield Case(
            TOPIC,
            f"in_collision[{label}] ({len(qs)} q/call)",
            "6.2",
            "panda",
            dict(impls),
            {"pinocchio": float(sum(a != b for a, b in zip(ours, raw, strict=True)))},
            (Target("robokit", "pinocchio", 1.1),),
            metrics={"robokit": {"colliding": float(sum(ours))}, "pinocchio": {"colliding": float(sum(raw))}},
            note=f"{scene} ({label}); one call = the {len(qs)} queries; max_error = answers differing",
        )
    missed = sum(m and not h for m, h in zip(answers["meshes"], answers["hulls"], strict=True))
    extra = sum(h and not m for m, h in zip(answers["meshes"], answers["hulls"], strict=True))
    yield Case(
        TOPIC,
        f"{_SPEEDUP_CASES[0]} ({len(qs)} q/call)",
        "7.2",
        "panda",
        {"meshes": _queries(in_collision, meshes, qs), "hulls": _queries(in_collision, hulls, qs)},
        baseline="meshes",
        metrics={
            "meshes": {"colliding": float(sum(answers["meshes"]))},
            "hulls": {
                "colliding": float(sum(answers["hulls"])),
                "missed": float(missed),
                "extra": float(extra),
            },
        },
        note=(
            f"{scene}; robokit.in_collision on the meshes and on convex_hulls(robot); hulls: missed = mesh "
            "collisions the hulls miss (0: hulls are conservative), extra = hull-only collisions"
        ),
    )
    n_dist = 5 if quick else 10
    dq = qs[:n_dist]
    clearance = {
        label: [distance_to_collision(robot, q).distance for q in dq]
        for label, robot in (("meshes", meshes), ("hulls", hulls))
    }
    yield Case(
        TOPIC,
        f"{_SPEEDUP_CASES[1]} ({n_dist} q/call)",
        "7.2",
        "panda",
        {
            "meshes": _queries(distance_to_collision, meshes, dq),
            "hulls": _queries(distance_to_collision, hulls, dq),
        },
        baseline="meshes",
        metrics={
            label: {"median_clearance_mm": 1e3 * float(np.median(c)), "min_clearance_mm": 1e3 * float(min(c))}
            for label, c in clearance.items()
        },
        rounds=None if quick else 21,
        note=f"{scene}; robokit.distance_to_collision (pin.computeDistances on every pair) on the first {n_dist}",
    )


# -- summary ----------------------------------------------------------------------------------------------------


def _scaling_exponents(records: list[dict[str, object]]) -> tuple[dict[str, float], dict[str, float]]:
    """Per broad-phase implementation, the fitted exponent of its median step time and that of the pair
    search alone (median minus the median of ``update_only`` at the same N)."""
    times: dict[str, dict[float, float]] = {}
    for r in records:
        metrics, t = r.get("metrics"), r.get("median_s")
        if str(r["name"]).startswith(_BROAD_NAME) and isinstance(metrics, dict) and isinstance(t, float):
            times.setdefault(str(r["impl"]), {})[float(metrics["N"])] = t
    update = times.get("update_only", {})
    whole, search = {}, {}
    for impl, by_n in times.items():
        k = fit_exponent(list(by_n.items()))
        if k is not None:
            whole[impl] = k
        if impl != "update_only":
            k = fit_exponent([(n, t - update[n]) for n, t in by_n.items() if n in update])
            if k is not None:
                search[impl] = k
    return whole, search


def summary(records: list[dict[str, object]]) -> str:
    """Lines printed after the topic's table: the broad-phase scaling exponents (also written into the
    broad-phase records as metrics ``scaling_exponent`` and ``search_scaling_exponent``) and the speed-ups of
    the convex hulls over the meshes."""
    lines = []
    whole, search = _scaling_exponents(records)
    if whole:
        sizes = sorted(
            {int(r["metrics"]["N"]) for r in records if str(r["name"]).startswith(_BROAD_NAME)}  # type: ignore[index]
        )
        for r in records:
            if str(r["name"]).startswith(_BROAD_NAME):
                impl = str(r["impl"])
                for key, fitted in (("scaling_exponent", whole), ("search_scaling_exponent", search)):
                    if impl in fitted:
                        r["metrics"][key] = fitted[impl]  # type: ignore[index]
        lines.append(
            f"broad phase: fitted exponent k of t ∝ N^k (least squares on log t vs log N, N = "
            f"{', '.join(map(str, sizes))}): " + ", ".join(f"{impl} {k:.2f}" for impl, k in whole.items())
        )
        if search:
            lines.append(
                "broad phase, pair search alone (t − t_update_only): "
                + ", ".join(f"{impl} {k:.2f}" for impl, k in search.items())
            )
    speedups = []
    for r in records:
        ratio = r.get("ratio_to_baseline")
        if r["impl"] == "hulls" and isinstance(ratio, float) and ratio > 0:
            what = next((s for s in _SPEEDUP_CASES if str(r["name"]).startswith(s)), None)
            if what is not None:
                speedups.append(f"{what.split()[0]} {1.0 / ratio:.1f}×")
    if speedups:
        lines.append("convex hulls vs meshes (Panda, cluttered scene), speed-up: " + ", ".join(speedups))
    return "\n".join(lines)
