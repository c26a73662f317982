"""Benchmark topic ``dynamics`` (§5.2): inverse and direct dynamics, robokit vs raw Pinocchio vs textbook vs peers.

    M(q) q̈ + C(q, q̇) q̇ + G(q) = τ        (§5.2, without contact forces)

Three groups of cases, every number measured in the run that prints it:

**Robots** (panda, talos). Each concept of :mod:`robokit.dynamics` — ``inverse_dynamics`` (``pin.rnea``),
``forward_dynamics`` (``pin.aba``), ``mass_matrix`` (``pin.crba``), ``nonlinear_effects``
(``pin.nonLinearEffects``) and the two analytical derivatives (``pin.computeRNEADerivatives``,
``pin.computeABADerivatives``) — against the raw Pinocchio call it wraps, on its own ``Data``; robokit's
timings are the public functions with their input validation. Targets (issue 4): robokit within
:data:`TARGETS` × raw for RNEA and ABA (2.5× on the Panda, 1.5× on Talos). The textbook path
(:mod:`robokit.textbook.dynamics`, numpy) is timed beside them where it has the concept:
``forward_dynamics`` against the textbook ABA (``forward_dynamics``, the same O(n) algorithm), and a second
line ``forward_dynamics[naive dense]`` against the textbook naive route (``forward_dynamics_naive``: CRBA,
bias, dense Cholesky solve).
Its ``max_error`` is max |textbook − fast| over a seeded sample of states whose first configuration is the
neutral one (the Panda stretched up, the axes of joints 1, 3 and 5 on one line; Talos with straight knees:
kinematic singularities; M(q) stays positive definite there, metric ``cond_M_max`` says how well
conditioned).

**Peers** on the Panda, when importable (``pip install -e ".[peers]"``; each missing one is skipped with a
line saying why), through their adapters in :mod:`robokit.bench.peers`: MuJoCo's ``mj_inverse`` and
``mj_forward`` on the example-robot-data Panda URDF with the meshes stripped (:mod:`~robokit.bench.peers.mujoco_`:
MuJoCo's compiler reads URDF, same masses and inertias; joint damping set to 0 — Pinocchio's RNEA and ABA have
none —, armature and gravity Pinocchio's, constraints disabled because MuJoCo turns the fingers' ``<mimic>``
into an equality constraint that Pinocchio ignores), and roboticstoolbox-python's
``Robot.rne`` (pure Python) on the same URDF without the two finger joints: on the full Panda, rtb 1.5's
``rne`` mis-handles the fingers hung off the fixed hand link, so it is timed where it is right, against
``pin.rnea`` on the same 7-joint model, and its error on the full Panda is recorded (metric
``error_on_full_panda``). ``max_error`` is max |peer − Pinocchio| over a seeded sample of states. Baseline
``pinocchio``.

**Scaling** (§5.2: ABA is O(n), the naive route O(n³)) on :func:`robokit.serial_chain` chains of n revolute
links, n in :data:`SIZES` (``--quick``: :data:`QUICK_SIZES`): ``aba`` (``pin.aba``, the baseline),
``crba`` (M alone; O(n²) on a chain, where every joint moves every body after it), ``crba_cholesky`` (M by
CRBA, nle, then LAPACK ``dpotrf`` + ``dpotrs`` on τ − nle), ``crba_inverse`` (the naive dense inverse, M⁻¹ by
``dgetrf`` + ``dgetri``, then M⁻¹ (τ − nle)) and the O(n³) parts on their own — ``cholesky_factor``
(``dpotrf`` of a fixed M) and ``inverse`` (``dgetrf`` + ``dgetri``) —, then the textbook ``forward_dynamics``
(ABA) and ``forward_dynamics_naive`` (numpy, n ≤ :data:`TEXTBOOK_MAX_N`). The LAPACK routines are called
directly (``scipy.linalg.lapack``): ``scipy.linalg.cho_factor`` adds about 4 µs of argument checks per call
(4.5 µs at n = 2 against 0.6 µs for ``dpotrf`` alone), which was 80 % of its time at n = 20 and flattened its
fitted exponent. Each chain's case checks LAPACK's ``info`` and records, as metrics ``rel_diff_scipy`` and
``rel_diff_numpy``, max |Δ| / max |·| of the raw calls against ``cho_factor`` / ``cho_solve`` and
``np.linalg.inv`` on the state timed. ``max_error`` is max |q̈ − q̈_aba| on that state. The BLAS runs on one
thread (:func:`robokit.bench.run` sets it for every topic, as Pinocchio is single-threaded, and records the
thread pools threadpoolctl reports in the JSON header): on a loaded two-core machine its threads made a
100 × 100 inverse 300× slower.

:func:`summary` fits k in t ∝ n^k by least squares on log t vs log n and prints, first, k over
n ≥ :data:`FIT_MIN_N` (metric ``scaling_exponent``; n = 50, 100, 200, three points in the full and the quick
run; a fit on two points is flagged as such, on fewer it is not made), then the slope of the last segment
(n = 100 → 200, ``last_segment_exponent``), then k over all n, labelled as such (``all_n_exponent``): below
n ≈ 50 a call's fixed cost (Python → C, argument conversion, about 0.3–1 µs) is a large part of the time even
for the raw calls, which flattens the all-n fit; it is not an algorithmic exponent. Even over n ≥ 50 the
O(n³) factorisations come out well below 3 (2.0–2.5 for ``dpotrf``, 2.3–2.8 for ``dgetrf`` + ``dgetri`` over
six full runs on a shared two-core machine, whose load moved every exponent by up to ±0.2 between runs): LAPACK's flop rate still rises with n in this range
(``dpotrf``'s n³/3 flops ran at about 4 Gflop/s at n = 50 and 14 Gflop/s at n = 200), so the cube is not
reached before n = 200. The textbook implementations are timed at n ≤ :data:`TEXTBOOK_MAX_N` only and fitted over all n:
their time is the Python interpreter's work per joint (a few hundred µs already at n = 2), so their k ≈ 1
says how Python loops scale, not that the naive route is O(n) — it is no evidence for the O(n) / O(n³) of
§5.2. The log-log plot goes to :func:`scaling_plot_path`.
"""

from __future__ import annotations

import functools
import os
import xml.etree.ElementTree as ET
from collections.abc import Callable, Iterator, Sequence
from typing import Any

import numpy as np
import pinocchio as pin
from scipy.linalg import lapack  # imported with the topic, before robokit.bench.run limits the BLAS threads

from robokit import dynamics as fast
from robokit import load, serial_chain
from robokit.bench import Case, Target, peers
from robokit.bench.peers import urdf
from robokit.bench.scaling import Exponents, Scaling
from robokit.robot import Robot

__all__ = [
    "FIT_MIN_N",
    "QUICK_SIZES",
    "SCALING_IMPLS",
    "SIZES",
    "TARGETS",
    "TEXTBOOK_MAX_N",
    "Exponents",
    "cases",
    "scaling_plot_path",
    "summary",
]

TOPIC = "dynamics"
#: robot → speed target of robokit vs raw Pinocchio for inverse_dynamics (RNEA) and forward_dynamics (ABA)
TARGETS: dict[str, float] = {"panda": 2.5, "talos": 1.5}
#: Chain lengths n of the scaling cases, full run and ``--quick``. Up to n = 200 LAPACK's O(n³) factorisations
#: are still far from their cube (fitted over n ≥ 50 their exponents come out 2–2.8). Longer chains are out of
#: reach here:
#: Pinocchio 4.1's ``Data`` of an n-joint chain takes about 32 n³ bytes (258 MB at n = 200, 852 MB at 300).
SIZES = (2, 5, 10, 20, 50, 100, 200)
QUICK_SIZES = (2, 10, 50, 100, 200)
#: Largest n for the (pure numpy) textbook implementations in the scaling cases.
TEXTBOOK_MAX_N = 50
#: Smallest n of the reported exponent fit (metric ``scaling_exponent``): below it the fixed cost of a call
#: (Python → C, argument conversion, LAPACK's set-up: about 0.6 µs for ``dpotrf`` at n = 2) is a large part
#: of the time. Three sizes in the full run and in ``--quick`` (50, 100, 200).
FIT_MIN_N = 50
#: Implementations of a scaling case, in display order (the textbook ones only for n ≤ TEXTBOOK_MAX_N).
SCALING_IMPLS = (
    "aba",
    "crba",
    "crba_cholesky",
    "crba_inverse",
    "cholesky_factor",
    "inverse",
    "textbook_aba",
    "textbook_naive",
)

_SCALING_NAME = "forward_dynamics scaling"
_PEER_PREFIX = "vs peers"
_FINGER_JOINTS = ("panda_finger_joint1", "panda_finger_joint2")

#: The peers this run's :func:`cases` skipped, with why: :func:`summary` reports them.
_run_state: dict[str, list[str]] = {"skipped": []}


def cases(quick: bool, rng: np.random.Generator) -> Iterator[Case]:
    _run_state["skipped"] = []
    yield from _robot_cases(quick, rng)
    yield from _peer_cases(quick, rng)
    yield from _scaling_cases(quick, rng)


# -- states and errors -------------------------------------------------------------------------------------------


def _states(robot: Robot, count: int, rng: np.random.Generator) -> list[tuple[np.ndarray, ...]]:
    """``count`` seeded states (q, q̇, q̈, τ = RNEA(q, q̇, q̈)), q̇ and q̈ ~ N(0, 1); the first q is the neutral
    configuration, the others uniform within the joint limits."""
    model, data = robot.model, robot.model.createData()
    out: list[tuple[np.ndarray, ...]] = []
    for k in range(count):
        q = pin.neutral(model) if k == 0 else robot.random_configuration(rng)
        v, a = rng.normal(size=model.nv), rng.normal(size=model.nv)
        out.append((q, v, a, pin.rnea(model, data, q, v, a)))
    return out


def _max_error(f: Callable[..., Any], g: Callable[..., Any], inputs: Sequence[tuple[Any, ...]]) -> float:
    """max over the inputs of max |f(x) − g(x)| (entrywise, over arrays or tuples of arrays)."""

    def flat(y: Any) -> np.ndarray:
        return np.concatenate([np.ravel(z) for z in y]) if isinstance(y, tuple) else np.ravel(y)

    return max(float(np.max(np.abs(flat(f(*x)) - flat(g(*x))))) for x in inputs)


# -- robots: robokit vs raw Pinocchio vs textbook ------------------------------------------------------------------


def _robot_cases(quick: bool, rng: np.random.Generator) -> Iterator[Case]:
    from robokit.textbook import dynamics as textbook

    n_acc = 3 if quick else 10
    for name, factor in TARGETS.items():
        robot = load(name)
        model, data = robot.model, robot.model.createData()
        states = _states(robot, n_acc, rng)
        q, v, a, tau = states[-1]  # the timed state: a random one
        qva = [(robot, x[0], x[1], x[2]) for x in states]
        qvt = [(robot, x[0], x[1], x[3]) for x in states]
        cond = max(float(np.linalg.cond(fast.mass_matrix(robot, x[0]))) for x in states)
        sample = (
            f"textbook error = max |textbook − robokit| over {n_acc} seeded states (the first at the neutral "
            f"configuration, max cond M = {cond:.1e})"
        )
        target = (Target("robokit", "pinocchio", factor),)
        # (concept, fast, raw on its own Data, textbook or None, inputs, targets, note)
        rows: list[
            tuple[str, Callable[..., Any], Callable[[], Any], Callable[..., Any] | None, list[Any], Any, str]
        ]
        rows = [
            (
                "inverse_dynamics",
                fast.inverse_dynamics,
                functools.partial(pin.rnea, model, data, q, v, a),
                textbook.inverse_dynamics,
                qva,
                target,
                "RNEA; textbook: the two passes in numpy",
            ),
            (
                "forward_dynamics",
                fast.forward_dynamics,
                functools.partial(pin.aba, model, data, q, v, tau),
                textbook.forward_dynamics,
                qvt,
                target,
                "ABA; textbook: forward_dynamics, the same O(n) algorithm in numpy",
            ),
            (
                "forward_dynamics[naive dense]",
                fast.forward_dynamics,
                functools.partial(pin.aba, model, data, q, v, tau),
                textbook.forward_dynamics_naive,
                qvt,
                (),
                "ABA; textbook: the naive route, CRBA + bias + dense Cholesky solve of M q̈ = τ − nle",
            ),
            (
                "mass_matrix",
                fast.mass_matrix,
                functools.partial(pin.crba, model, data, q),
                textbook.mass_matrix,
                [x[:2] for x in qva],
                (),
                "CRBA, full symmetric M",
            ),
            (
                "nonlinear_effects",
                fast.nonlinear_effects,
                functools.partial(pin.nonLinearEffects, model, data, q, v),
                textbook.nonlinear_effects,
                [x[:3] for x in qva],
                (),
                "C(q, q̇) q̇ + G(q) = RNEA(q, q̇, 0)",
            ),
            (
                "inverse_dynamics_derivatives",
                fast.inverse_dynamics_derivatives,
                functools.partial(pin.computeRNEADerivatives, model, data, q, v, a),
                None,
                qva,
                (),
                "∂τ/∂(q, q̇, q̈); robokit copies the three matrices out of Data, the raw call returns views",
            ),
            (
                "forward_dynamics_derivatives",
                fast.forward_dynamics_derivatives,
                functools.partial(pin.computeABADerivatives, model, data, q, v, tau),
                None,
                qvt,
                (),
                "∂q̈/∂(q, q̇, τ); robokit copies the three matrices out of Data, the raw call returns views",
            ),
        ]
        for concept, f, raw, tb, inputs, targets, what in rows:
            timed_args = inputs[-1]
            impls: dict[str, Callable[[], object]] = {
                "robokit": functools.partial(f, *timed_args),
                "pinocchio": raw,
            }
            max_error: dict[str, float] = {}
            metrics: dict[str, dict[str, float]] = {}
            if tb is not None:
                impls["textbook"] = functools.partial(tb, *timed_args)
                max_error["textbook"] = _max_error(tb, f, inputs)
                if concept.startswith("forward_dynamics"):
                    metrics["textbook"] = {"cond_M_max": cond}
            yield Case(
                TOPIC,
                concept,
                "5.2",
                name,
                impls,
                max_error,
                targets,
                note=f"{what}; robokit with its input validation, raw on its own Data; {sample}",
                metrics=metrics,
            )


# -- peers: MuJoCo, roboticstoolbox-python ----------------------------------------------------------------------


def _skip(peer: str, exc: BaseException) -> None:
    """Record that ``peer`` (a key of :data:`robokit.bench.peers.ADAPTERS`) was skipped, and why."""
    _run_state["skipped"].append(f"peer {peers.distribution(peer)} skipped ({peers.skip_reason(exc)})")


def _peer_cases(quick: bool, rng: np.random.Generator) -> Iterator[Case]:
    robot = load("panda")
    model, data = robot.model, robot.model.createData()
    root = urdf.without_meshes(str(robot.urdf_path))  # example-robot-data's panda.urdf
    states = _states(robot, 3 if quick else 10, rng)
    q, v, a, tau = states[-1]
    try:
        mj_inverse, mj_forward = peers.adapter("mujoco").dynamics(
            ET.tostring(root, encoding="unicode"), robot
        )
    except Exception as exc:
        _skip("mujoco", exc)
    else:
        note = (
            f"the Panda (nv = {model.nv}); max_error = max |peer − Pinocchio| over {len(states)} seeded states; "
            "mujoco: the example-robot-data URDF without meshes, damping 0, constraints off (finger mimic); "
        )
        yield Case(
            TOPIC,
            f"inverse_dynamics {_PEER_PREFIX}",
            "5.2",
            "panda",
            {
                "pinocchio": functools.partial(pin.rnea, model, data, q, v, a),
                "robokit": functools.partial(fast.inverse_dynamics, robot, q, v, a),
                "mujoco": functools.partial(mj_inverse, q, v, a),
            },
            {
                "mujoco": _max_error(
                    mj_inverse, functools.partial(pin.rnea, model, data), [x[:3] for x in states]
                )
            },
            baseline="pinocchio",
            note=note + "mujoco = mj_inverse (its position stage also runs CRBA and factorises M)",
        )
        yield Case(
            TOPIC,
            f"forward_dynamics {_PEER_PREFIX}",
            "5.2",
            "panda",
            {
                "pinocchio": functools.partial(pin.aba, model, data, q, v, tau),
                "robokit": functools.partial(fast.forward_dynamics, robot, q, v, tau),
                "mujoco": functools.partial(mj_forward, q, v, tau),
            },
            {
                "mujoco": _max_error(
                    mj_forward, functools.partial(pin.aba, model, data), [(x[0], x[1], x[3]) for x in states]
                )
            },
            baseline="pinocchio",
            note=note + "mujoco = mj_forward with qfrc_applied = τ (CRBA + sparse LDLᵀ solve, not ABA)",
        )
    yield from _rtb_case(robot, root, states)


def _rtb_case(robot: Robot, root: ET.Element, states: list[tuple[np.ndarray, ...]]) -> Iterator[Case]:
    model, data = robot.model, robot.model.createData()
    arm_root = urdf.without_joints(root, _FINGER_JOINTS)
    try:
        rtb = peers.adapter("roboticstoolbox")
        full, arm = rtb.robot(root), rtb.robot(arm_root)
        arm_model = pin.buildModelFromXML(ET.tostring(arm_root, encoding="unicode"))
        if list(arm_model.names) != list(model.names)[: arm_model.njoints] or full.n != model.nv:
            raise RuntimeError("the joints read from the URDF are not the Panda's")
    except Exception as exc:
        _skip("roboticstoolbox", exc)
        return
    arm_data = arm_model.createData()
    full_error = _max_error(full.rne, functools.partial(pin.rnea, model, data), [x[:3] for x in states])
    nv = arm_model.nv
    arm_states = [(x[0][:nv], x[1][:nv], x[2][:nv]) for x in states]  # the same states, fingers dropped
    q, v, a = arm_states[-1]
    error = _max_error(arm.rne, functools.partial(pin.rnea, arm_model, arm_data), arm_states)
    yield Case(
        TOPIC,
        f"inverse_dynamics {_PEER_PREFIX} (arm)",
        "5.2",
        "panda",
        {
            "pinocchio": functools.partial(pin.rnea, arm_model, arm_data, q, v, a),
            "rtb": functools.partial(arm.rne, q, v, a),
        },
        {"rtb": error},
        baseline="pinocchio",
        metrics={"rtb": {"error_on_full_panda": full_error}},
        note=(
            f"the Panda URDF without its two finger joints (nv = {arm_model.nv}: arm + hand, same inertias), "
            "pinocchio = pin.rnea on that model, rtb = roboticstoolbox-python's Robot.rne (pure Python); "
            f"max_error over {len(arm_states)} seeded states; on the full Panda "
            + (
                f"rtb's rne is wrong by max |Δτ| = {full_error:.2g} N·m (rtb 1.5 mis-handles the finger joints "
                "behind the fixed hand link, and the sign of the second finger's flipped axis)"
                if full_error > 1e-9
                else f"rtb's rne agrees too (max |Δτ| = {full_error:.1e} N·m)"
            )
        ),
    )


# -- scaling on serial chains -----------------------------------------------------------------------------------


def _cholesky_solve(M: np.ndarray, b: np.ndarray) -> np.ndarray:
    """x (n,) with M x = b for M (n, n) symmetric positive definite: LAPACK ``dpotrf`` (M = UᵀU, U upper
    triangular, n³/3 flops) then ``dpotrs`` (two triangular solves, 2n² flops), called directly (no scipy
    wrapper around them). Untimed callers check the factorisation with :func:`_check_lapack` first."""
    U, _ = lapack.dpotrf(M, lower=0, clean=0)
    return np.asarray(lapack.dpotrs(U, b, lower=0)[0])


def _inverse(M: np.ndarray, lwork: int) -> np.ndarray:
    """M⁻¹ (n, n) of an invertible M (n, n): LAPACK ``dgetrf`` (PM = LU, 2n³/3 flops) then ``dgetri`` (inverts
    from the factors, 4n³/3 flops), called directly; ``lwork`` = ``dgetri_lwork(n)``, the workspace for the
    blocked algorithm."""
    lu, piv, _ = lapack.dgetrf(M)
    return np.asarray(lapack.dgetri(lu, piv, lwork=lwork)[0])


def _check_lapack(M: np.ndarray, lwork: int) -> None:
    """Raise :class:`~robokit.errors.SingularMassMatrix` if LAPACK's ``info`` reports M (n, n) not positive
    definite (``dpotrf``) or singular (``dgetrf``, ``dgetri``): the timed calls skip these checks."""
    from robokit.errors import SingularMassMatrix

    _, info_potrf = lapack.dpotrf(M, lower=0, clean=0)
    lu, piv, info_getrf = lapack.dgetrf(M)
    _, info_getri = lapack.dgetri(lu, piv, lwork=lwork)
    if info_potrf or info_getrf or info_getri:
        raise SingularMassMatrix(
            f"LAPACK on M ({M.shape[0]} × {M.shape[0]}): dpotrf info = {info_potrf}, dgetrf info = "
            f"{info_getrf}, dgetri info = {info_getri} (expected 0: M symmetric positive definite)"
        )


def _relative_difference(x: np.ndarray, y: np.ndarray) -> float:
    """max |x − y| / max |y| (entrywise)."""
    return float(np.max(np.abs(x - y)) / np.max(np.abs(y)))


def _scaling_cases(quick: bool, rng: np.random.Generator) -> Iterator[Case]:
    from scipy.linalg import cho_factor, cho_solve

    from robokit.textbook import dynamics as textbook

    for n in QUICK_SIZES if quick else SIZES:
        robot = serial_chain(n, rng=rng)
        model, data = robot.model, robot.data  # one Data per chain: it takes ~32 n³ bytes
        q = robot.random_configuration(rng)
        v, tau = rng.normal(size=n), rng.normal(size=n)  # [rad/s], [N·m]
        M = pin.crba(model, data, q).copy()  # (n, n), full symmetric in Pinocchio 4.1
        b = tau - pin.nonLinearEffects(model, data, q, v)  # τ − nle (n,) [N·m]
        lwork = int(lapack.dgetri_lwork(n)[0])
        _check_lapack(M, lwork)

        def crba_cholesky(
            model: pin.Model = model,
            data: pin.Data = data,
            q: np.ndarray = q,
            v: np.ndarray = v,
            tau: np.ndarray = tau,
        ) -> np.ndarray:
            M = pin.crba(model, data, q)
            return _cholesky_solve(M, tau - pin.nonLinearEffects(model, data, q, v))

        def crba_inverse(
            model: pin.Model = model,
            data: pin.Data = data,
            q: np.ndarray = q,
            v: np.ndarray = v,
            tau: np.ndarray = tau,
            lwork: int = lwork,
        ) -> np.ndarray:
            M = pin.crba(model, data, q)
            return np.asarray(_inverse(M, lwork) @ (tau - pin.nonLinearEffects(model, data, q, v)))

        impls: dict[str, Callable[[], object]] = {
            "aba": functools.partial(pin.aba, model, data, q, v, tau),
            "crba": functools.partial(pin.crba, model, data, q),
            "crba_cholesky": crba_cholesky,
            "crba_inverse": crba_inverse,
            "cholesky_factor": functools.partial(lapack.dpotrf, M, lower=0, clean=0),
            "inverse": functools.partial(_inverse, M, lwork),
        }
        if n <= TEXTBOOK_MAX_N:
            impls["textbook_aba"] = functools.partial(textbook.forward_dynamics, robot, q, v, tau)
            impls["textbook_naive"] = functools.partial(textbook.forward_dynamics_naive, robot, q, v, tau)
        reference = pin.aba(model, data, q, v, tau)
        max_error: dict[str, float] = {
            impl: float(np.max(np.abs(np.asarray(impls[impl]()) - reference)))
            for impl in ("crba_cholesky", "crba_inverse", "textbook_aba", "textbook_naive")
            if impl in impls
        }
        max_error["aba"] = 0.0
        metrics = {impl: {"n": float(n)} for impl in impls}
        metrics["crba"]["cond_M"] = float(np.linalg.cond(M))
        # the raw LAPACK calls against the library routes they replace, on this state
        scipy_factor = cho_factor(M, lower=False, check_finite=False)[0]
        metrics["cholesky_factor"]["rel_diff_scipy"] = _relative_difference(
            np.triu(lapack.dpotrf(M, lower=0, clean=0)[0]), np.triu(scipy_factor)
        )
        metrics["crba_cholesky"]["rel_diff_scipy"] = _relative_difference(
            np.asarray(crba_cholesky()), np.asarray(cho_solve((scipy_factor, False), b, check_finite=False))
        )
        inverse = np.linalg.inv(M)
        metrics["inverse"]["rel_diff_numpy"] = _relative_difference(_inverse(M, lwork), inverse)
        metrics["crba_inverse"]["rel_diff_numpy"] = _relative_difference(
            np.asarray(crba_inverse()), inverse @ b
        )
        yield Case(
            TOPIC,
            f"{_SCALING_NAME}[n={n}]",
            "5.2",
            "serial_chain",
            impls,
            max_error,
            baseline="aba",
            metrics=metrics,
            note=(
                f"q̈ of a seeded serial chain of {n} revolute links; aba = pin.aba; crba = M alone; "
                "crba_cholesky / crba_inverse = M (CRBA), nle, then LAPACK dpotrf + dpotrs / dgetrf + dgetri "
                "and M⁻¹ @ (τ − nle); cholesky_factor / inverse = dpotrf / dgetrf + dgetri of a fixed M alone "
                "(the O(n³) part), LAPACK called directly (scipy.linalg.lapack) so that scipy's per-call "
                f"checks are not timed; textbook = numpy (n ≤ {TEXTBOOK_MAX_N}); max_error = max |q̈ − q̈_aba|; "
                "rel_diff_scipy / rel_diff_numpy = max |Δ| / max |·| against cho_factor + cho_solve / "
                "np.linalg.inv; BLAS on one thread"
            ),
        )


# -- summary and plot ---------------------------------------------------------------------------------------------


def _legend(impl: str, e: Exponents) -> str:
    """The plot's legend entry: n ≥ FIT_MIN_N (flagged on two points) and the last segment; the textbook's all n."""
    if impl in _SCALING.textbook:
        return impl + (f": k = {e.all_n:.2f} over all n (Python overhead)" if e.all_n is not None else "")
    parts = []
    if e.large_n is not None:
        parts.append(
            f"k = {e.large_n:.2f} for n ≥ {FIT_MIN_N}" + (" (2 points)" if len(e.large_n_sizes) == 2 else "")
        )
    if e.last_segment is not None:
        a, z = e.last_segment_sizes
        parts.append(f"{e.last_segment:.2f} for n = {a}→{z}")
    return impl + (": " + ", ".join(parts) if parts else "")


#: The scaling cases: their exponents, metrics and log-log plot (the sizes below FIT_MIN_N shaded, the O(n³)
#: parts alone dashed, the reference slopes through ABA).
_SCALING = Scaling(
    prefix=_SCALING_NAME,
    impls=SCALING_IMPLS,
    fit_min_n=FIT_MIN_N,
    plot_name="dynamics_scaling",
    title=(
        "Forward dynamics on serial chains (§5.2): ABA against CRBA + LAPACK Cholesky / LU inverse\n"
        f"measured t ∝ n^k, k fitted over n ≥ {FIT_MIN_N} (dotted); LAPACK called directly, one BLAS thread"
    ),
    xlabel="n (revolute links of the serial chain)",
    legend=_legend,
    reference="aba",
    textbook=frozenset({"textbook_aba", "textbook_naive"}),
    dashed=frozenset({"cholesky_factor", "inverse"}),
    figsize=(13.0, 6.5),
    shade_unfitted=True,
)
scaling_plot_path = _SCALING.plot_path


def _sizes_text(sizes: Sequence[int]) -> str:
    return ", ".join(map(str, sizes))


def _exponent_lines(exponents: dict[str, Exponents], sizes: dict[str, list[int]]) -> list[str]:
    """The printed exponents: n ≥ FIT_MIN_N first, then the last segment, all n, and the textbook's
    (``sizes``: impl → the n it was timed at)."""
    dense = {impl: e for impl, e in exponents.items() if impl not in _SCALING.textbook}
    textbook = {impl: e for impl, e in exponents.items() if impl in _SCALING.textbook}
    lines = [
        "forward dynamics on serial chains: exponent k of t ∝ n^k (least squares on log t vs log n; the dense "
        "routes call LAPACK directly: dpotrf/dpotrs, dgetrf/dgetri)"
    ]
    fitted = {impl: e for impl, e in dense.items() if e.large_n is not None}
    if fitted:
        used = sorted({n for e in fitted.values() for n in e.large_n_sizes})
        caveat = (
            " — two points only: k is the slope between them, not a fit"
            if all(len(e.large_n_sizes) == 2 for e in fitted.values())
            else ""
        )
        lines.append(
            f"    n ≥ {FIT_MIN_N} (n = {_sizes_text(used)}){caveat}: "
            + ", ".join(f"{impl} {e.large_n:.2f}" for impl, e in fitted.items())
        )
    elif dense:
        lines.append(f"    n ≥ {FIT_MIN_N}: no fit (fewer than two sizes n ≥ {FIT_MIN_N} measured)")
    segments = {impl: e for impl, e in dense.items() if e.last_segment is not None}
    if segments:
        pairs = {e.last_segment_sizes for e in segments.values()}
        head = "last segment n = {} → {}".format(*next(iter(pairs))) if len(pairs) == 1 else "last segment"
        lines.append(
            f"    {head}: "
            + ", ".join(
                f"{impl} {e.last_segment:.2f}"
                + ("" if len(pairs) == 1 else " (n = {} → {})".format(*e.last_segment_sizes))
                for impl, e in segments.items()
            )
        )
    whole = {impl: e for impl, e in dense.items() if e.all_n is not None}
    if whole:
        every = sorted({n for impl in whole for n in sizes[impl]})
        lines.append(
            f"    all n (n = {_sizes_text(every)}; flattened by the fixed per-call cost at small n, not an algorithmic "
            "exponent): " + ", ".join(f"{impl} {e.all_n:.2f}" for impl, e in whole.items())
        )
    whole = {impl: e for impl, e in textbook.items() if e.all_n is not None}
    if whole:
        lines.append(
            f"    textbook (numpy, n ≤ {TEXTBOOK_MAX_N}), all n: "
            + ", ".join(
                f"{impl} {e.all_n:.2f}"
                + (
                    " [n = {} → {}: ".format(*e.last_segment_sizes) + f"{e.last_segment:.2f}]"
                    if e.last_segment is not None
                    else ""
                )
                for impl, e in whole.items()
            )
            + " — their time is Python's per-joint interpreter work, not evidence of the "
            "O(n) / O(n³) of §5.2"
        )
    return lines


def summary(records: list[dict[str, object]], *, json_path: str | os.PathLike[str] | None = None) -> str:
    """Lines printed after the topic's table: the scaling exponents (also written into the scaling records as
    metrics ``scaling_exponent`` (n ≥ :data:`FIT_MIN_N`, at least two sizes) with ``scaling_exponent_points``,
    ``last_segment_exponent`` and ``all_n_exponent``), the path of the scaling plot (written here; raises
    :class:`~robokit.errors.OutputError` when it cannot be), the peers' speed and accuracy against Pinocchio,
    and the peers skipped."""
    lines: list[str] = []
    fit = _SCALING.summarise(records, json_path=json_path)
    if fit is not None:
        lines.extend(_exponent_lines(fit.exponents, {impl: sorted(by_n) for impl, by_n in fit.times.items()}))
        lines.append(f"scaling plot: {fit.plot}")
    peers = []
    for r in records:
        ratio, err = r.get("ratio_to_baseline"), r.get("max_error")
        if (
            _PEER_PREFIX in str(r["name"])
            and r["impl"] not in ("pinocchio", "robokit")
            and isinstance(ratio, float)
        ):
            what = str(r["name"]).replace(f" {_PEER_PREFIX}", "")
            error = f", max |Δ| {err:.1e}" if isinstance(err, float) else ""
            metrics = r.get("metrics")
            if isinstance(metrics, dict) and "error_on_full_panda" in metrics:
                error += f" (on the full Panda: {metrics['error_on_full_panda']:.1e})"
            peers.append(f"{r['impl']} {what} {ratio:.1f}× Pinocchio{error}")
    if peers:
        lines.append("peers on the Panda: " + "; ".join(peers))
    if records:
        lines.extend(_run_state["skipped"])
    return "\n".join(lines)
