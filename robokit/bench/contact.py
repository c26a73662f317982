"""Benchmark topic ``contact`` (§5.4–5.5, §7 intro): Delassus, the bilateral KKT solve, the NCP solvers and the
simulator against MuJoCo.

Four groups of cases, every number measured in the run that prints it (ratios, not absolute times: the
machine is shared):

**Delassus' matrix** G_c = J_c M⁻¹ J_cᵀ (§5.4.2–5.4.3) on :func:`robokit.serial_chain` chains of n revolute
links, n in :data:`SIZES` (``--quick``: :data:`QUICK_SIZES`), one point contact at the frame ``"tip"`` (3 rows),
and on Talos with its two soles welded (two 6-D frame contacts, 12 rows, nv = 38). Implementations:
``cholesky`` (the baseline: :func:`robokit.contact.delassus`, ``method="cholesky"``, Pinocchio's constraint
Cholesky of §5.4.3), ``dense`` (``method="dense"``: M⁻¹ formed), the raw Pinocchio calls on models built once
— ``pinocchio`` (``pin.computeDelassusMatrix`` on the legacy ``RigidConstraintModel`` list),
``pinocchio_cholesky`` (WORLD-convention CRBA, ``calc`` of the new-API models,
``ConstraintCholeskyDecomposition.compute``, the Cholesky expression's ``matrix()``) and ``pinocchio_dense``
(``pin.computeMinverse`` then J M⁻¹ Jᵀ) — and the textbook (numpy) ``textbook_cholesky`` (tree factorisation)
and ``textbook_dense`` (n ≤ :data:`TEXTBOOK_MAX_N`). ``max_error`` = max |G − G_cholesky|.
:func:`summary` fits k in t ∝ n^k over n ≥ :data:`FIT_MIN_N` (metric ``scaling_exponent``), the last segment
(``last_segment_exponent``) and all n (``all_n_exponent``), as the ``dynamics`` topic does, and writes the
log-log plot to :func:`scaling_plot_path`.

**Bilateral contacts** (§5.4): the textbook KKT solve (5.4.5) (:func:`robokit.textbook.contact.bilateral`,
``method="kkt"``, dense numpy) against the fast path (:func:`robokit.contact.bilateral`, its default method)
and raw ``pin.constraintDynamics`` on legacy models built once, on Solo-12 with its 4 feet (point contacts
held bilaterally) and Talos with its 2 soles welded; ``max_error`` = max |q̈ − q̈_robokit|. Skipped with a line
while :mod:`robokit.contact.bilateral` is not there.

**NCP solvers** (§5.5.1) on the box stacks :func:`robokit.simulation.scenes.boxes` (n = 1, 8, 27) at rest: the
boxes put exactly on each other (centres a/2 + layer·a), the contacts detected there
(:func:`robokit.contact.detect`, 4 corners per face), one velocity-level solve of step dt (v = 0, τ = 0: the
impulses that stop one step of gravity), to the tolerance :data:`TOLERANCE`. Solvers:
:func:`robokit.contact.unilateral` with ``solver=`` ``"pgs"`` (the baseline), ``"admm"``,
``"pinocchio_pgs"``, ``"pinocchio_admm"``, ``"relaxed_qp"``, and the textbook PGS
(:func:`robokit.textbook.contact.unilateral`). Metrics: ``iterations``, ``converged``, ``ncp_residual`` — the
same residual for every solver, :func:`robokit.contact.ncp.ncp_residual` of (p = dt·λ, σ = J_c v⁺), whatever
each solver's own stopping rule (the textbook's is a step-size rule) — and ``max_error`` = max |v⁺ − v⁺_admm|
(the forces of a stack are not unique: 4 corners per face; v⁺ is what a step uses).

**Simulator vs MuJoCo** (§7 intro; issue 12 §5): :class:`robokit.simulation.Simulator` (its defaults: the NCP
at the velocity level, Pinocchio's PGS) against MuJoCo (:mod:`robokit.bench.peers.mujoco_contact`: the same
boxes, masses, inertias, μ = :data:`MU`, dt = :data:`DT`, gravity; elliptic cone, Newton solver, stiff
constraints — stated in that module) on the scenes :data:`SIM_SCENES`: 1, 8 and 27 boxes dropped on the floor
(``boxes_1``, ``boxes_8``, ``boxes_27``) and a box on an incline (``incline``, θ = :data:`STICK_ANGLE`). Each
scene is first run for :data:`SETTLE_S` s from its initial state (the drop), with the whole run's steps/s as
metric ``drop_steps_per_s``; the rest states are compared (metric ``rest_difference_m``: max over boxes of the
distance between robokit's and MuJoCo's centres; ``rest_error_m``: each one's distance to the exact rest);
then steps are timed side by side at that rest state (each impl one ``step()`` / ``mj_step`` call from
Python), and :func:`summary` writes ``steps_per_s`` = 1 / median step time on each record. Target:
robokit ≥ 0.1 × MuJoCo's steps/s on ``boxes_1`` and ``boxes_8`` (:data:`STEPS_TARGET`; a
:class:`~robokit.bench.Target` robokit ≤ 10 × MuJoCo's step time). The incline records carry the stick/slip
check: at θ = :data:`STICK_ANGLE` (tan θ < μ) the displacement down the slope (``stick_displacement_m``,
sticks when below :data:`STICK_TOLERANCE`); at θ = :data:`SLIP_ANGLE` (tan θ > μ) the acceleration down the
slope fitted over the second half of the run (``slip_acceleration``) against g(sin θ − μ cos θ)
(``slip_acceleration_expected``, ``slip_acceleration_error``), and the largest lift of the box off the slope
while sliding (``slip_max_lift_m``: MuJoCo's convex contact model separates sliding bodies by about μ‖v_T‖·dt
per step, the inconsistency §5.5.2 describes). Where robokit's step is slower than the target, robokit's
records of ``boxes_1`` and ``boxes_8`` carry a cProfile breakdown of the step (metrics ``profile_*``: the
fraction of the step in detection, free motion, J_c, Delassus, the solver, integration, and the Python step
around them; :func:`profile_step`).

MuJoCo missing: its rows are skipped with a line saying which peer and how to install it
(``pip install -e ".[peers]"``); robokit's simulator rows are still there.
"""

from __future__ import annotations

import cProfile
import functools
import importlib
import math
import os
import pstats
import time
from collections.abc import Callable, Iterator
from typing import Any, NamedTuple

import numpy as np
import pinocchio as pin

from robokit import contact, load, serial_chain
from robokit.bench import Case, Target, peers
from robokit.bench.scaling import Exponents, Scaling
from robokit.robot import Robot

__all__ = [
    "DT",
    "FIT_MIN_N",
    "MU",
    "QUICK_SIZES",
    "SCALING_IMPLS",
    "SIM_SCENES",
    "SIZES",
    "SOLVERS",
    "STEPS_TARGET",
    "TEXTBOOK_MAX_N",
    "Exponents",
    "cases",
    "profile_step",
    "scaling_plot_path",
    "summary",
]

TOPIC = "contact"
#: Chain lengths n of the Delassus scaling, full run and ``--quick``.
SIZES = (2, 5, 10, 20, 50, 100, 200)
QUICK_SIZES = (2, 10, 50, 100, 200)
#: Smallest n of the reported exponent fit (below it a call's fixed cost dominates).
FIT_MIN_N = 50
#: Largest n for the textbook (numpy) Delassus routes (``--quick``: QUICK_TEXTBOOK_MAX_N).
TEXTBOOK_MAX_N = 50
QUICK_TEXTBOOK_MAX_N = 10
#: Implementations of a Delassus case, in display order.
SCALING_IMPLS = (
    "cholesky",
    "dense",
    "pinocchio",
    "pinocchio_cholesky",
    "pinocchio_dense",
    "textbook_cholesky",
    "textbook_dense",
)
#: The simulator scenes' time step [s] and Coulomb μ (box 0.1 m, 1 kg: :func:`robokit.simulation.scenes.boxes`).
DT = 2e-3
MU = 0.5
#: Box stacks of the solver cases (``--quick``: QUICK_STACKS).
STACKS = (1, 8, 27)
QUICK_STACKS = (1,)
#: The NCP solvers timed (robokit's :func:`robokit.contact.unilateral` and the textbook PGS).
SOLVERS = ("pgs", "admm", "pinocchio_pgs", "pinocchio_admm", "relaxed_qp", "textbook_pgs")
#: The solvers' tolerance and iteration budget.
TOLERANCE = 1e-8
MAX_ITERATIONS = 5000
#: The simulator scenes (the issue's record names); ``--quick`` leaves out the 27 boxes, whose step takes
#: about 0.1–0.2 s here (Pinocchio's PGS on ~130 resting contacts, often at its 500-iteration budget).
SIM_SCENES = ("boxes_1", "boxes_8", "boxes_27", "incline")
QUICK_SIM_SCENES = ("boxes_1", "boxes_8", "incline")
#: robokit's steps/s must be at least this fraction of MuJoCo's on these scenes.
STEPS_TARGET = 0.1
TARGET_SCENES = ("boxes_1", "boxes_8")
#: Incline angles [rad]: tan 0.3 = 0.31 < μ (sticks), tan 0.6 = 0.68 > μ (slides).
STICK_ANGLE = 0.3
SLIP_ANGLE = 0.6
#: A box moving less than this down the slope over the stick run sticks [m].
STICK_TOLERANCE = 1e-3
#: Simulated time of the drop / settle run and of the incline runs [s], full and ``--quick``.
SETTLE_S = {False: 1.0, True: 0.3}
INCLINE_S = {False: 0.6, True: 0.3}
#: Steps profiled per scene (cProfile) and the rest-state tolerance the issue asks for [m].
PROFILE_STEPS = {False: 200, True: 20}
REST_TOLERANCE = 1e-3

_SCALING_NAME = "delassus scaling"
GRAVITY = 9.81

#: What this run's :func:`cases` skipped, with why: :func:`summary` reports it.
_run_state: dict[str, list[str]] = {"skipped": []}


def cases(quick: bool, rng: np.random.Generator) -> Iterator[Case]:
    _run_state["skipped"] = []
    yield from _delassus_cases(quick, rng)
    yield from _bilateral_cases(quick, rng)
    yield from _solver_cases(quick)
    yield from _simulator_cases(quick)


def _skip(what: str, exc: BaseException) -> None:
    _run_state["skipped"].append(f"{what} skipped ({peers.skip_reason(exc)})")


def _max_abs(x: Any, y: Any) -> float:
    return float(np.max(np.abs(np.asarray(x, dtype=float) - np.asarray(y, dtype=float))))


# -- Delassus: dense vs Cholesky, on chains and on Talos ---------------------------------------------------------


class _DelassusProblem(NamedTuple):
    robot: Robot
    q: np.ndarray
    contacts: list[contact.Contact]


def _delassus_impls(p: _DelassusProblem, textbook: bool) -> dict[str, Callable[[], object]]:
    """The Delassus routes of one (robot, q, contacts), raw Pinocchio models built once here."""
    from robokit.contact.constraints import constraint_models_raw, rigid_constraint_models_raw
    from robokit.contact.kinematics import check_contacts, jacobian_raw, resolve

    robot, q, cs = p
    model, data = robot.model, robot.data  # one Data (a 200-link chain's takes ~258 MB)
    resolved = resolve(robot, check_contacts(cs))
    pin.forwardKinematics(model, data, q)
    rigid, rigid_data = rigid_constraint_models_raw(model, data, resolved, (0.0, 0.0))
    pin.initConstraintDynamics(model, data, rigid, rigid_data)
    cms, cds = constraint_models_raw(model, data, resolved, bilateral=True)
    pin.computeJointJacobians(model, data, q)
    J = jacobian_raw(model, data, resolved).copy()

    def pinocchio_cholesky() -> np.ndarray:
        pin.crba(model, data, q, pin.Convention.WORLD)
        for cm, cd in zip(cms, cds, strict=True):
            cm.calc(model, data, cd)
        chol = pin.ConstraintCholeskyDecomposition(model, data, cms, cds)
        chol.compute(model, data, cms, cds, 1e-12)
        return np.array(chol.getDelassusOperatorCholeskyExpression().matrix(), copy=True)

    def pinocchio_dense() -> np.ndarray:
        return np.asarray(J @ pin.computeMinverse(model, data, q) @ J.T)

    impls: dict[str, Callable[[], object]] = {
        "cholesky": functools.partial(contact.delassus, robot, q, cs, method="cholesky"),
        "dense": functools.partial(contact.delassus, robot, q, cs, method="dense"),
        "pinocchio": functools.partial(pin.computeDelassusMatrix, model, data, q, rigid, rigid_data, 0.0),
        "pinocchio_cholesky": pinocchio_cholesky,
        "pinocchio_dense": pinocchio_dense,
    }
    if textbook:
        from robokit.textbook import contact as tb

        impls["textbook_cholesky"] = functools.partial(tb.delassus, robot, q, cs, method="cholesky")
        impls["textbook_dense"] = functools.partial(tb.delassus, robot, q, cs, method="dense")
    return impls


def _delassus_case(name: str, robot_name: str, p: _DelassusProblem, textbook: bool, note: str) -> Case:
    impls = _delassus_impls(p, textbook)
    reference = np.asarray(impls["cholesky"]())
    max_error = {impl: _max_abs(np.asarray(fn()), reference) for impl, fn in impls.items()}
    m, nv = reference.shape[0], p.robot.nv
    metrics = {impl: {"n": float(nv), "rows": float(m)} for impl in impls}
    metrics["cholesky"]["max_abs_G"] = float(np.abs(reference).max())
    return Case(
        TOPIC,
        name,
        "5.4.3",
        robot_name,
        impls,
        max_error,
        baseline="cholesky",
        metrics=metrics,
        note=(
            f"{note}; G_c = J_c M⁻¹ J_cᵀ ({m} × {m}, nv = {nv}); cholesky / dense = robokit.contact.delassus "
            "(with its input validation); pinocchio = pin.computeDelassusMatrix (legacy RigidConstraintModel, "
            "built once); pinocchio_cholesky = crba(WORLD) + calc + ConstraintCholeskyDecomposition.compute "
            "(ε = 1e-12) + the Cholesky expression's matrix(); pinocchio_dense = computeMinverse then J M⁻¹ Jᵀ; "
            "textbook = numpy (tree Cholesky / dense solve); max_error = max |G − G_cholesky|"
        ),
    )


def _delassus_cases(quick: bool, rng: np.random.Generator) -> Iterator[Case]:
    for n in QUICK_SIZES if quick else SIZES:
        robot = serial_chain(n, rng=rng)
        q = robot.random_configuration(rng)
        p = _DelassusProblem(robot, q, [contact.Contact("tip")])
        yield _delassus_case(
            f"{_SCALING_NAME}[n={n}]",
            "serial_chain",
            p,
            n <= (QUICK_TEXTBOOK_MAX_N if quick else TEXTBOOK_MAX_N),
            f"a seeded serial chain of {n} revolute links, one point contact at its tip",
        )
    talos = load("talos")
    feet = [contact.Contact(f, kind="frame") for f in ("left_sole_link", "right_sole_link")]
    yield _delassus_case(
        "delassus", "talos", _DelassusProblem(talos, talos.q0.copy(), feet), True, "Talos, both soles welded"
    )


# -- bilateral: textbook KKT vs the fast path ---------------------------------------------------------------------


def _bilateral_problems() -> list[tuple[str, Robot, list[contact.Contact]]]:
    solo = load("solo12")
    talos = load("talos")
    return [
        ("solo12", solo, [contact.Contact(f) for f in ("FL_FOOT", "FR_FOOT", "HL_FOOT", "HR_FOOT")]),
        ("talos", talos, [contact.Contact(f, kind="frame") for f in ("left_sole_link", "right_sole_link")]),
    ]


def _bilateral_cases(quick: bool, rng: np.random.Generator) -> Iterator[Case]:
    try:
        fast = importlib.import_module("robokit.contact.bilateral").bilateral
        from robokit.textbook import contact as tb
    except (ImportError, AttributeError) as exc:
        _skip("bilateral (robokit.contact.bilateral vs the textbook KKT)", exc)
        return
    from robokit.contact.constraints import rigid_constraint_models_raw
    from robokit.contact.kinematics import check_contacts, resolve

    for name, robot, cs in _bilateral_problems():
        model, data = robot.model, robot.data
        q = robot.q0.copy()
        states = [(rng.normal(size=robot.nv), rng.normal(size=robot.nv)) for _ in range(2 if quick else 5)]
        v, tau = states[-1]
        resolved = resolve(robot, check_contacts(cs))
        pin.forwardKinematics(model, data, q)
        rigid, rigid_data = rigid_constraint_models_raw(model, data, resolved, (0.0, 0.0))
        raw_data = model.createData()
        pin.initConstraintDynamics(model, raw_data, rigid, rigid_data)
        settings = pin.ProximalSettings(1e-12, 1e-12, 0.0, 1)

        raw = functools.partial(
            pin.constraintDynamics, model, raw_data, q, v, tau, rigid, rigid_data, settings
        )

        def accel(solution: Any) -> np.ndarray:
            return np.asarray(solution.acceleration)

        error_tb = max(
            _max_abs(accel(tb.bilateral(robot, q, x, t, cs, method="kkt")), accel(fast(robot, q, x, t, cs)))
            for x, t in states
        )
        error_raw = max(
            _max_abs(
                pin.constraintDynamics(model, raw_data, q, x, t, rigid, rigid_data, settings),
                accel(fast(robot, q, x, t, cs)),
            )
            for x, t in states
        )
        m = sum(c.size for c in cs)
        yield Case(
            TOPIC,
            "bilateral",
            "5.4",
            name,
            {
                "robokit": functools.partial(fast, robot, q, v, tau, cs),
                "pinocchio": raw,
                "textbook": functools.partial(tb.bilateral, robot, q, v, tau, cs, method="kkt"),
            },
            {"textbook": error_tb, "pinocchio": error_raw},
            note=(
                f"{name}: {len(cs)} contacts held bilaterally ({m} rows, nv = {robot.nv}) at q0, seeded (q̇, τ); "
                "robokit = robokit.contact.bilateral (default method, with its validation), pinocchio = "
                "pin.constraintDynamics on legacy models built once (ProximalSettings(1e-12, 1e-12, 0, 1)), "
                "textbook = robokit.textbook.contact.bilateral(method='kkt'), the dense KKT system (5.4.5); "
                f"max_error = max |q̈ − q̈_robokit| over {len(states)} states"
            ),
        )


# -- the NCP solvers on box stacks at rest -----------------------------------------------------------------------


def resting(robot: Robot, q0: np.ndarray, size: float = 0.1) -> np.ndarray:
    """The configuration of :func:`robokit.simulation.scenes.boxes` with every box put down exactly: each layer
    on the one below (centre height a/2 + layer·a), the horizontal grid kept, orientations unchanged."""
    from robokit.simulation.scenes import BOX_GAP

    q = q0.copy().reshape(-1, 7)
    layer = np.round((q[:, 2] - (0.5 * size + BOX_GAP)) / (size + BOX_GAP))
    q[:, 2] = 0.5 * size + layer * size
    return q.reshape(-1)


class _Stack(NamedTuple):
    robot: Robot
    q: np.ndarray
    contacts: list[contact.Contact]
    J: np.ndarray


def _stack(n: int) -> _Stack:
    from robokit.simulation import scenes

    robot, q0, _ = scenes.boxes(n, mu=MU)
    q = resting(robot, q0)
    cs = contact.detect(robot, q, margin=1e-4, mu=MU)
    return _Stack(robot, q, cs, contact.jacobian(robot, q, cs))


def _solver_fn(name: str, s: _Stack) -> Callable[[], Any]:
    """Zero-argument callable of one solver's velocity-level solve of the stack."""
    zeros = np.zeros(s.robot.nv)
    if name == "textbook_pgs":
        from robokit.textbook import contact as tb

        return functools.partial(
            tb.unilateral,
            s.robot,
            s.q,
            zeros,
            zeros,
            s.contacts,
            solver="pgs",
            dt=DT,
            tolerance=TOLERANCE,
            max_iterations=MAX_ITERATIONS,
        )
    unilateral = importlib.import_module("robokit.contact.unilateral").unilateral
    return functools.partial(
        unilateral,
        s.robot,
        s.q,
        zeros,
        zeros,
        s.contacts,
        solver=name,
        dt=DT,
        tolerance=TOLERANCE,
        max_iterations=MAX_ITERATIONS,
    )


def _solver_cases(quick: bool) -> Iterator[Case]:
    from robokit.contact.ncp import ncp_residual

    for n in QUICK_STACKS if quick else STACKS:
        s = _stack(n)
        impls: dict[str, Callable[[], object]] = {}
        outcomes: dict[str, Any] = {}
        for name in SOLVERS:
            try:
                fn = _solver_fn(name, s)
                outcomes[name] = fn()
            except Exception as exc:  # a solver not there yet, or failing: a line, not a crash
                _skip(f"solver {name} on boxes_{n}", exc)
                continue
            impls[name] = fn
        if not impls:
            continue
        reference = outcomes.get("admm", next(iter(outcomes.values())))
        metrics: dict[str, dict[str, float]] = {}
        max_error: dict[str, float] = {}
        for name, sol in outcomes.items():
            velocity = np.asarray(sol.velocity)
            residual = ncp_residual(DT * np.asarray(sol.forces), s.J @ velocity, s.contacts)
            metrics[name] = {
                "iterations": float(sol.iterations),
                "converged": float(bool(sol.converged)),
                "ncp_residual": residual.total,
                "contacts": float(len(s.contacts)),
                "rows": float(3 * len(s.contacts)),
            }
            max_error[name] = _max_abs(velocity, reference.velocity)
        yield Case(
            TOPIC,
            f"unilateral[boxes_{n}]",
            "5.5.1",
            f"boxes_{n}",
            impls,
            max_error,
            baseline="pgs" if "pgs" in impls else next(iter(impls)),
            metrics=metrics,
            rounds=7 if n < 27 else 3,
            note=(
                f"{n} box(es) of 0.1 m, 1 kg at rest (stacked exactly), {len(s.contacts)} detected point contacts "
                f"({3 * len(s.contacts)} rows), μ = {MU}, one velocity-level solve of dt = {DT} s from v = 0, "
                f"tolerance {TOLERANCE:g}, at most {MAX_ITERATIONS} iterations; robokit.contact.unilateral("
                "solver=...) with its validation, J_c and G_c; textbook_pgs = robokit.textbook.contact."
                "unilateral(solver='pgs') (numpy; stops on its step size); ncp_residual = the NCP residual of "
                "(dt·λ, J_c v⁺) for every solver (robokit.contact.ncp.ncp_residual); max_error = max |v⁺ − "
                "v⁺_admm| [m/s] (the forces of redundant corners are not unique)"
            ),
        )


# -- the simulator against MuJoCo --------------------------------------------------------------------------------


def _scene(name: str, angle: float = STICK_ANGLE) -> tuple[Robot, np.ndarray, np.ndarray]:
    from robokit.simulation import scenes

    if name == "incline":
        return scenes.box_on_incline(angle, mu=MU)
    return scenes.boxes(int(name.split("_")[1]), mu=MU)


def describe(robot: Robot, q0: np.ndarray) -> tuple[list[Any], list[Any]]:
    """The scene as the MuJoCo adapter's plain data: one :class:`~robokit.bench.peers.mujoco_contact.Box` per
    free box (its coal.Box, its joint's inertia, its initial placement), one
    :class:`~robokit.bench.peers.mujoco_contact.HalfSpace` per world half-space.

    Raises:
        RuntimeError: a geometry that is neither a box on a free-flyer nor a world half-space.
    """
    import coal

    from robokit.bench.peers import mujoco_contact as mc

    model = robot.model
    boxes, halfspaces = [], []
    for go in robot.collision_model.geometryObjects:
        g = go.geometry
        if go.parentJoint == 0 and isinstance(g, coal.Halfspace):
            R, t = go.placement.rotation, go.placement.translation
            n = R @ np.asarray(g.n)
            halfspaces.append(mc.HalfSpace(go.name, tuple(map(float, n)), float(g.d + n @ t)))
        elif isinstance(g, coal.Box) and model.joints[go.parentJoint].shortname() == "JointModelFreeFlyer":
            if not go.placement.isIdentity():
                raise RuntimeError(f"geometry {go.name}: a box off its body's origin is not described")
            j = go.parentJoint
            qj = q0[model.idx_qs[j] : model.idx_qs[j] + 7]
            inertia = model.inertias[j]
            if (
                np.abs(inertia.lever).max() > 0.0
                or np.abs(np.diag(np.diag(inertia.inertia)) - inertia.inertia).max() > 0.0
            ):
                raise RuntimeError(f"geometry {go.name}: its body's inertia is not diagonal about its centre")
            boxes.append(
                mc.Box(
                    go.name,
                    tuple(map(float, 2.0 * np.asarray(g.halfSide))),
                    float(inertia.mass),
                    tuple(map(float, np.diag(inertia.inertia))),
                    tuple(map(float, qj[:3])),
                    (float(qj[6]), float(qj[3]), float(qj[4]), float(qj[5])),
                )
            )
        else:
            raise RuntimeError(f"geometry {go.name} ({type(g).__name__}) has no MuJoCo counterpart here")
    return boxes, halfspaces


def _mujoco() -> Any:
    """The MuJoCo contact adapter, or raises :class:`~robokit.bench.peers.PeerUnavailable` (with the install
    hint) when MuJoCo is not importable."""
    peers.adapter("mujoco")  # the test of the peer, with its install hint
    return importlib.import_module("robokit.bench.peers.mujoco_contact")


def _exact_rest(name: str, robot: Robot, q0: np.ndarray, size: float = 0.1) -> np.ndarray:
    """The box centres at rest (n, 3): stacked exactly (boxes), or where they start (the incline, 0.1 mm up)."""
    if name == "incline":
        return q0.reshape(-1, 7)[:, :3].copy()
    return resting(robot, q0, size).reshape(-1, 7)[:, :3]


def _centres(q: np.ndarray) -> np.ndarray:
    return np.asarray(q, dtype=float).reshape(-1, 7)[:, :3].copy()


class _Incline(NamedTuple):
    """The stick and slip runs of one simulator: displacement down the slope at STICK_ANGLE, fitted
    acceleration and largest lift off the slope at SLIP_ANGLE."""

    stick_displacement: float
    slip_acceleration: float
    slip_max_lift: float


def _fit_acceleration(t: np.ndarray, s: np.ndarray) -> float:
    """a of the least-squares s(t) = s₀ + v₀ t + ½ a t² over the second half of the samples."""
    k = len(t) // 2
    return float(2.0 * np.polyfit(t[k:], s[k:], 2)[0])


def _incline_runs(
    trajectory: Callable[[float, float], tuple[np.ndarray, np.ndarray]], duration: float
) -> _Incline:
    """``trajectory(angle, duration)`` → (t (N,), centres (N, 3)) of the incline box under one simulator."""
    from robokit.simulation.scenes import incline_direction, incline_normal

    t, c = trajectory(STICK_ANGLE, duration)
    d = incline_direction(STICK_ANGLE)
    stick = float(abs((c[-1] - c[0]) @ d))
    t, c = trajectory(SLIP_ANGLE, duration)
    d, n = incline_direction(SLIP_ANGLE), incline_normal(SLIP_ANGLE)
    return _Incline(stick, _fit_acceleration(t, c @ d), float((c @ n).max() - 0.05))


def _robokit_incline(angle: float, duration: float) -> tuple[np.ndarray, np.ndarray]:
    from robokit.simulation import Simulator

    robot, q0, v0 = _scene("incline", angle)
    result = Simulator(robot, dt=DT, mu=MU, on_failure="continue").run(q0, v0, duration)
    if not result.success:
        raise RuntimeError(f"robokit's simulator failed on the incline θ = {angle}: {result.reason}")
    return np.asarray(result.t), np.asarray(result.q)[:, :3]


def _mujoco_incline(mc: Any, angle: float, duration: float) -> tuple[np.ndarray, np.ndarray]:
    robot, q0, _ = _scene("incline", angle)
    boxes, halfspaces = describe(robot, q0)
    s = mc.scene(boxes, halfspaces, dt=DT, mu=MU)
    steps = round(duration / DT)
    t, c = [s.time], [s.positions()[0]]
    for _ in range(steps):
        s.step()
        t.append(s.time)
        c.append(s.positions()[0])
    return np.array(t), np.array(c)


#: cProfile categories of a simulator step: label → the simulator's Python function whose cumulative time it is.
#: Pinocchio's calls (Boost.Python) are invisible to cProfile: their time is in their caller's, so ``free_motion``
#: is ``pin.aba``, ``resolve_other`` holds computeJointJacobians, computeMinverse and the numpy products
#: G = dt J M⁻¹Jᵀ, g, v⁺, and ``step_other`` pin.integrate / normalize and the step's bookkeeping.
PROFILE_FUNCTIONS: dict[str, tuple[str, str]] = {
    "detection": ("detection.py", "_detect_raw"),
    "free_motion": ("simulator.py", "_free"),
    "jacobian": ("kinematics.py", "point_jacobian"),
    "solver": ("simulator.py", "_ncp_solve"),
}


def profile_step(step: Callable[[], object], steps: int) -> dict[str, float]:
    """cProfile of ``steps`` calls of ``step`` (a :class:`~robokit.simulation.Simulator`'s ``step``), as fractions
    of the profiled time: :data:`PROFILE_FUNCTIONS` (cumulative times), ``resolve_other`` (the rest of the
    contact resolution ``_resolve_ncp``), ``step_other`` (the rest of ``_step``: integration and bookkeeping),
    ``outside_step`` (``step``'s input check around ``_step``); ``profiled_step_s`` the profiled time per step
    (cProfile's overhead included: read the fractions). A function the simulator does not have counts 0."""
    profiler = cProfile.Profile()
    profiler.enable()
    for _ in range(steps):
        step()
    profiler.disable()
    stats: Any = getattr(pstats.Stats(profiler), "stats")  # noqa: B009 (not in the stubs)
    total = sum(v[2] for v in stats.values())  # every function's self time: the whole profiled time

    def cumulative(file: str, name: str) -> float:
        return sum(v[3] for (f, _, n), v in stats.items() if f.endswith(file) and n == name)

    parts = {label: cumulative(*where) for label, where in PROFILE_FUNCTIONS.items()}
    resolve = cumulative("simulator.py", "_resolve_ncp")
    inner = cumulative("simulator.py", "_step")
    parts["resolve_other"] = max(0.0, resolve - parts["free_motion"] - parts["jacobian"] - parts["solver"])
    parts["step_other"] = max(0.0, inner - parts["detection"] - resolve)
    parts["outside_step"] = max(0.0, total - inner)
    out = {label: t / total if total else 0.0 for label, t in parts.items()}
    out["profiled_step_s"] = total / steps
    return out


def pinocchio_calls(robot: Robot, q: np.ndarray, v: np.ndarray, *, repeat: int = 200) -> float:
    """Time [s] of the compiled calls one NCP step of the simulator makes on (q, v), called back to back
    without Python around them: pin.aba, computeJointJacobians, computeMinverse, integrate — the floor of a
    step that keeps Pinocchio's algorithms and removes the Python (detection and the solver excluded)."""
    model, data = robot.model, robot.model.createData()
    tau = np.zeros(robot.nv)
    dq = DT * v
    t0 = time.perf_counter()
    for _ in range(repeat):
        pin.aba(model, data, q, v, tau)
        pin.computeJointJacobians(model, data, q)
        pin.computeMinverse(model, data, q)
        pin.integrate(model, q, dq)
    return (time.perf_counter() - t0) / repeat


def _simulator_cases(quick: bool) -> Iterator[Case]:
    try:
        from robokit.simulation import Simulator
    except ImportError as exc:
        _skip("simulator (robokit.simulation.Simulator)", exc)
        return
    try:
        mc: Any = _mujoco()
    except peers.PeerUnavailable as exc:
        _skip("peer mujoco", exc)
        mc = None
    settle = SETTLE_S[quick]
    steps = round(settle / DT)
    for name in QUICK_SIM_SCENES if quick else SIM_SCENES:
        robot, q0, v0 = _scene(name)
        exact = _exact_rest(name, robot, q0)
        sim = Simulator(robot, dt=DT, mu=MU, on_failure="continue")
        t0 = time.perf_counter()
        result = sim.run(q0, v0, settle)
        drop_wall = time.perf_counter() - t0
        if not result.success:
            _skip(f"simulator scene {name}", RuntimeError(result.reason))
            continue
        rk_rest = _centres(result.q[-1])
        metrics: dict[str, dict[str, float]] = {
            "robokit": {
                "drop_steps_per_s": float(result.steps_per_s),
                "drop_wall_steps_per_s": (len(result.t) - 1) / drop_wall,
                "rest_error_m": float(np.linalg.norm(rk_rest - exact, axis=1).max()),
                "boxes": float(len(exact)),
                "contacts_at_rest": float(len(result.contacts[-1].names)),
                "iterations_at_rest": float(result.iterations[-1]),
                "unconverged_steps": float(np.count_nonzero(~np.asarray(result.converged, dtype=bool))),
            }
        }
        sim.reset(result.q[-1], result.v[-1])
        impls: dict[str, Callable[[], object]] = {"robokit": sim.step}
        notes = [
            f"{name}: {len(exact)} box(es) 0.1 m, 1 kg, μ = {MU}, dt = {DT} s, g = 9.81; first {settle} s from "
            "the scene's initial state (the drop), then single steps timed side by side at the rest state; "
            "robokit = Simulator(robot, dt, mu, on_failure='continue') defaults (NCP at the velocity level, "
            f"pinocchio_pgs, tolerance 1e-8, 500 iterations, margin 1 cm; backend: {sim.backend}); "
            "unconverged_steps = steps whose solver "
            "stopped at its iteration budget (the run goes on with its last iterate)"
        ]
        mj: Any = None
        if mc is not None:
            try:
                boxes, halfspaces = describe(robot, q0)
                mj = mc.scene(boxes, halfspaces, dt=DT, mu=MU)
            except Exception as exc:  # a scene MuJoCo cannot be given: a line, not a crash
                _skip(f"mujoco on {name}", exc)
        if mj is not None:
            t0 = time.perf_counter()
            mj.run(steps)
            mj_wall = time.perf_counter() - t0
            mj_rest = mj.positions()
            diff = float(np.linalg.norm(rk_rest - mj_rest, axis=1).max())
            metrics["mujoco"] = {
                "drop_steps_per_s": steps / mj_wall,
                "rest_error_m": float(np.linalg.norm(mj_rest - exact, axis=1).max()),
                "boxes": float(len(exact)),
                "contacts_at_rest": float(mj.contacts()),
            }
            for impl in metrics:
                metrics[impl]["rest_difference_m"] = diff
                metrics[impl]["rest_within_tolerance"] = float(diff <= REST_TOLERANCE)
            impls["mujoco"] = mj.step
            notes.append(
                f"mujoco {mc.version()} = mj_step on the same scene as MJCF ({mc.SOLVER_OPTIONS['cone']} cone, "
                f"{mc.SOLVER_OPTIONS['solver']} solver, {mc.SOLVER_OPTIONS['iterations']} iterations, tolerance "
                f"{mc.SOLVER_OPTIONS['tolerance']}, {mc.SOLVER_OPTIONS['integrator']} integrator, solref = "
                f"({mc.SOLREF[0]}·dt, {mc.SOLREF[1]}), solimp = {mc.SOLIMP}, condim 3); rest_difference_m = max "
                f"distance between the two simulators' box centres after {settle} s (tolerance {REST_TOLERANCE} m)"
            )
        if name == "incline":
            duration = INCLINE_S[quick]
            runs: dict[str, _Incline] = {}
            trajectories = {"robokit": _robokit_incline}
            if mj is not None:
                trajectories["mujoco"] = functools.partial(_mujoco_incline, mc)
            for impl, trajectory in trajectories.items():
                try:
                    runs[impl] = _incline_runs(trajectory, duration)
                except Exception as exc:  # a failed run: reported, the timing rows stay
                    _skip(f"incline stick/slip check of {impl}", exc)
            expected = GRAVITY * (math.sin(SLIP_ANGLE) - MU * math.cos(SLIP_ANGLE))
            for impl, r in runs.items():
                metrics[impl].update(
                    stick_displacement_m=r.stick_displacement,
                    sticks=float(r.stick_displacement < STICK_TOLERANCE),
                    slip_acceleration=r.slip_acceleration,
                    slip_acceleration_expected=expected,
                    slip_acceleration_error=abs(r.slip_acceleration - expected) / expected,
                    slides=float(r.slip_acceleration > 0.5 * expected),
                    slip_max_lift_m=r.slip_max_lift,
                )
            notes.append(
                f"incline: timed at θ = {STICK_ANGLE} rad (tan θ < μ: sticks); stick run at θ = {STICK_ANGLE} and "
                f"slip run at θ = {SLIP_ANGLE} rad for {duration} s each, from rest 0.1 mm above the slope; "
                f"slip_acceleration fitted over the second half, expected g(sin θ − μ cos θ) = {expected:.4f} m/s²"
            )
        targets = (Target("robokit", "mujoco", 1.0 / STEPS_TARGET),) if name in TARGET_SCENES and mj else ()
        if name in TARGET_SCENES:
            # the profile of the Python loop (the compiled step, the default backend, is one call to cProfile)
            py = Simulator(robot, dt=DT, mu=MU, on_failure="continue", backend="python")
            py.reset(result.q[-1], result.v[-1])
            metrics["robokit"].update(
                {f"profile_{k}": v for k, v in profile_step(py.step, PROFILE_STEPS[quick]).items()}
            )
            metrics["robokit"]["pinocchio_calls_s"] = pinocchio_calls(robot, result.q[-1], result.v[-1])
            sim.reset(result.q[-1], result.v[-1])
            notes.append(
                "profile_* (robokit): cProfile of the rest-state step of the Python loop (backend='python'), "
                "fractions of the profiled time: detection "
                "(_detect_raw: Coal's broad and narrow phases, patches, to arrays), free_motion (pin.aba), "
                "jacobian (J_c from data.J, R_c), solver (Pinocchio's PGS and its constraint lists), "
                "resolve_other (computeJointJacobians, computeMinverse, G = dt J M⁻¹Jᵀ, g, v⁺, warm starts), "
                "step_other (pin.integrate, checks, the StepResult), outside_step (the input check of step()); "
                "pinocchio_calls_s = aba + computeJointJacobians + computeMinverse + integrate called back to "
                "back (the compiled work of a step without detection and solver)"
            )
        yield Case(
            TOPIC,
            name,
            "7",
            name,
            impls,
            {},
            targets,
            note="; ".join(notes),
            baseline="mujoco" if "mujoco" in impls else "robokit",
            metrics=metrics,
        )


# -- summary and plot ---------------------------------------------------------------------------------------------


def _legend(impl: str, e: Exponents) -> str:
    """The plot's legend entry: k over n ≥ FIT_MIN_N, the textbook's over all n."""
    if impl in _SCALING.textbook:
        return impl + (f": k = {e.all_n:.2f} over all n (Python)" if e.all_n is not None else "")
    return impl + (f": k = {e.large_n:.2f} for n ≥ {FIT_MIN_N}" if e.large_n is not None else "")


#: The Delassus chains: their exponents, metrics and log-log plot (the textbook routes dashed, the reference
#: slopes through the Cholesky route).
_SCALING = Scaling(
    prefix=_SCALING_NAME,
    impls=SCALING_IMPLS,
    fit_min_n=FIT_MIN_N,
    plot_name="contact_delassus_scaling",
    title=(
        "Delassus' matrix G_c = J_c M⁻¹ J_cᵀ on serial chains (§5.4.3): dense vs constraint Cholesky\n"
        f"measured t ∝ n^k, k fitted over n ≥ {FIT_MIN_N} (dotted), one BLAS thread"
    ),
    xlabel="n (revolute links of the serial chain; one point contact at the tip)",
    legend=_legend,
    reference="cholesky",
    textbook=frozenset({"textbook_cholesky", "textbook_dense"}),
    dashed=frozenset({"textbook_cholesky", "textbook_dense"}),
)
scaling_plot_path = _SCALING.plot_path


def _sim_lines(records: list[dict[str, object]]) -> list[str]:
    by: dict[str, dict[str, dict[str, Any]]] = {}
    for r in records:
        if str(r["name"]) in SIM_SCENES:
            by.setdefault(str(r["name"]), {})[str(r["impl"])] = r
    lines = []
    for name, impls in by.items():
        rk, mj = impls.get("robokit", {}), impls.get("mujoco")
        m = rk.get("metrics", {})
        text = f"    {name}: robokit {rk.get('steps_per_s', math.nan):.0f} steps/s"
        if mj is not None:
            ratio = rk["steps_per_s"] / mj["steps_per_s"]
            text += (
                f", mujoco {mj['steps_per_s']:.0f} steps/s, robokit/mujoco = {ratio:.3f}"
                + (
                    f" (target ≥ {STEPS_TARGET}: {'met' if ratio >= STEPS_TARGET else 'MISSED'})"
                    if name in TARGET_SCENES
                    else ""
                )
                + f"; rest states {m.get('rest_difference_m', math.nan) * 1e3:.3f} mm apart"
            )
        lines.append(text)
        if name == "incline":
            for impl, r in impls.items():
                x: Any = r.get("metrics", {})
                lines.append(
                    f"      incline {impl}: θ = {STICK_ANGLE} {'sticks' if x.get('sticks') else 'SLIDES'} "
                    f"({x.get('stick_displacement_m', math.nan) * 1e3:.3f} mm), θ = {SLIP_ANGLE} "
                    f"{'slides' if x.get('slides') else 'STICKS'}, a = {x.get('slip_acceleration', math.nan):.4f} "
                    f"m/s² (expected {x.get('slip_acceleration_expected', math.nan):.4f}, "
                    f"{x.get('slip_acceleration_error', math.nan) * 100:.1f} % off), lift while sliding "
                    f"{x.get('slip_max_lift_m', math.nan) * 1e3:.2f} mm"
                )
        if "profile_outside_step" in m:
            parts = [
                f"{k[len('profile_') :]} {v * 100:.0f} %"
                for k, v in m.items()
                if k.startswith("profile_") and k != "profile_profiled_step_s"
            ]
            floor = m.get("pinocchio_calls_s")
            lines.append(
                f"      robokit step profile ({name}): "
                + ", ".join(parts)
                + (
                    f"; the compiled calls alone (aba, J, M⁻¹, integrate): {floor * 1e6:.1f} µs"
                    if floor
                    else ""
                )
            )
    return lines


def summary(records: list[dict[str, object]], *, json_path: str | os.PathLike[str] | None = None) -> str:
    """Lines printed after the topic's table: the Delassus exponents (also written into the chain records as
    metrics ``scaling_exponent``, ``scaling_exponent_points``, ``last_segment_exponent``, ``all_n_exponent``)
    and the plot's path (raises :class:`~robokit.errors.OutputError` when it cannot be written), the
    simulator's steps/s (``steps_per_s`` written on every simulator record), the ratio to MuJoCo, the rest
    states, the incline checks, robokit's step profile, and what was skipped."""
    lines: list[str] = []
    fit = _SCALING.summarise(records, json_path=json_path)
    if fit is not None:
        fitted = {impl: e for impl, e in fit.exponents.items() if e.large_n is not None}
        lines.append(
            f"Delassus on serial chains: k of t ∝ n^k over n ≥ {FIT_MIN_N}: "
            + ", ".join(f"{impl} {e.large_n:.2f}" for impl, e in fitted.items())
        )
        whole = {impl: e for impl, e in fit.exponents.items() if e.all_n is not None}
        lines.append(
            "    all n (flattened by the fixed per-call cost at small n): "
            + ", ".join(f"{impl} {e.all_n:.2f}" for impl, e in whole.items())
        )
        lines.append(f"scaling plot: {fit.plot}")
    for r in records:
        t = r.get("median_s")
        if str(r["name"]) in SIM_SCENES and isinstance(t, float) and t > 0.0:
            r["steps_per_s"] = 1.0 / t
    sim = _sim_lines(records)
    if sim:
        lines.append("simulator (steps/s = 1 / median step time at rest, single Python calls):")
        lines.extend(sim)
    if records:
        lines.extend(_run_state["skipped"])
    return "\n".join(lines)
