"""Benchmark topic ``spatial`` (Chapter 2): robokit.spatial vs robokit.textbook.spatial vs raw Pinocchio.

Accuracy: the textbook function is evaluated against the fast path on random inputs plus the near-singular
ones of Chapter 2 (rotation angles near 0 and π, pitch near ±π/2), and the largest error is reported.
"""

from __future__ import annotations

import itertools
from collections.abc import Callable, Iterator, Sequence
from typing import Any

import numpy as np
import pinocchio as pin

from robokit import spatial as fast
from robokit.bench import Case
from robokit.textbook import spatial as textbook

_NEAR_SINGULAR_ANGLES = (0.0, 1e-9, 1e-5, 1.0, np.pi - 1e-5, np.pi - 1e-9, np.pi)


def _as_array(x: Any) -> np.ndarray:
    if isinstance(x, pin.SE3):
        return x.homogeneous
    if isinstance(x, tuple):  # (axis, angle)
        return np.concatenate([np.ravel(v) for v in x])
    return np.asarray(x, dtype=float)


def _max_error(
    f: Callable[..., Any],
    g: Callable[..., Any],
    inputs: Sequence[tuple[Any, ...]],
    compare: Callable[[Any, Any], float] | None = None,
) -> float:
    cmp = compare or (lambda a, b: float(np.max(np.abs(_as_array(a) - _as_array(b)))))
    return max(cmp(f(*args), g(*args)) for args in inputs)


def _quat_error(a: Any, b: Any) -> float:  # q and −q are the same rotation (double cover)
    a, b = np.asarray(a), np.asarray(b)
    return float(min(np.max(np.abs(a - b)), np.max(np.abs(a + b))))


def _rpy_error(a: Any, b: Any) -> float:  # Euler angles are not unique at gimbal lock: compare the rotations
    return float(np.max(np.abs(fast.rpy_to_matrix(a) - fast.rpy_to_matrix(b))))


def cases(quick: bool, rng: np.random.Generator) -> Iterator[Case]:
    n = 20 if quick else 200
    axes = rng.normal(size=(n, 3))
    axes /= np.linalg.norm(axes, axis=1, keepdims=True)
    angles = np.concatenate([rng.uniform(0, np.pi, n - len(_NEAR_SINGULAR_ANGLES)), _NEAR_SINGULAR_ANGLES])
    ws = axes * angles[:, None]
    Rs = [pin.exp3(w) for w in ws]
    nus = np.hstack([rng.normal(size=(n, 3)), ws])
    Ms = [pin.exp6(nu) for nu in nus]
    pitches = np.concatenate(
        [
            rng.uniform(-np.pi / 2, np.pi / 2, n - 4),
            [np.pi / 2, -np.pi / 2, np.pi / 2 - 1e-8, -np.pi / 2 + 1e-8],
        ]
    )
    rpys = np.column_stack([rng.uniform(-np.pi, np.pi, n), pitches, rng.uniform(-np.pi, np.pi, n)])
    quats = np.array([pin.Quaternion(R).coeffs() for R in Rs])
    w, R, nu, M, M2 = ws[0], Rs[1], nus[2], Ms[3], Ms[4]
    rpy, quat = rpys[5], quats[6]

    def case(name: str, section: str, impls: dict[str, Callable[[], object]], err: float) -> Case:
        return Case("spatial", name, section, "", impls, {"textbook": err})

    yield case(
        "exp3",
        "2.4",
        {
            "robokit": lambda: fast.exp3(w),
            "pinocchio": lambda: pin.exp3(w),
            "textbook": lambda: textbook.exp3(w),
        },
        _max_error(fast.exp3, textbook.exp3, [(x,) for x in ws]),
    )
    yield case(
        "log3",
        "2.5",
        {
            "robokit": lambda: fast.log3(R),
            "pinocchio": lambda: pin.log3(R),
            "textbook": lambda: textbook.log3(R),
        },
        _max_error(fast.log3, textbook.log3, [(x,) for x in Rs]),
    )
    yield case(
        "exp6",
        "2.6.3",
        {
            "robokit": lambda: fast.exp6(nu),
            "pinocchio": lambda: pin.exp6(nu),
            "textbook": lambda: textbook.exp6(nu),
        },
        _max_error(fast.exp6, textbook.exp6, [(x,) for x in nus]),
    )
    yield case(
        "log6",
        "2.6.3",
        {
            "robokit": lambda: fast.log6(M),
            "pinocchio": lambda: pin.log6(M).vector,
            "textbook": lambda: textbook.log6(M),
        },
        _max_error(fast.log6, textbook.log6, [(x,) for x in Ms]),
    )
    yield case(
        "rpy_to_matrix",
        "2.3.1",
        {
            "robokit": lambda: fast.rpy_to_matrix(rpy),
            "pinocchio": lambda: pin.rpy.rpyToMatrix(rpy),
            "textbook": lambda: textbook.rpy_to_matrix(rpy),
        },
        _max_error(fast.rpy_to_matrix, textbook.rpy_to_matrix, [(x,) for x in rpys]),
    )
    R_rpy = pin.rpy.rpyToMatrix(rpy)
    yield case(
        "matrix_to_rpy",
        "2.3.1",
        {
            "robokit": lambda: fast.matrix_to_rpy(R_rpy),
            "pinocchio": lambda: pin.rpy.matrixToRpy(R_rpy),
            "textbook": lambda: textbook.matrix_to_rpy(R_rpy),
        },
        _max_error(
            fast.matrix_to_rpy, textbook.matrix_to_rpy, [(pin.rpy.rpyToMatrix(x),) for x in rpys], _rpy_error
        ),
    )
    yield case(
        "quat_to_matrix",
        "2.3.2",
        {
            "robokit": lambda: fast.quat_to_matrix(quat),
            "pinocchio": lambda: pin.Quaternion(quat).toRotationMatrix(),
            "textbook": lambda: textbook.quat_to_matrix(quat),
        },
        _max_error(fast.quat_to_matrix, textbook.quat_to_matrix, [(x,) for x in quats]),
    )
    yield case(
        "matrix_to_quat",
        "2.3.2",
        {
            "robokit": lambda: fast.matrix_to_quat(R),
            "pinocchio": lambda: pin.Quaternion(R).coeffs(),
            "textbook": lambda: textbook.matrix_to_quat(R),
        },
        _max_error(fast.matrix_to_quat, textbook.matrix_to_quat, [(x,) for x in Rs], _quat_error),
    )
    yield case(
        "jlog6",
        "2.6.3",
        {
            "robokit": lambda: fast.jlog6(M),
            "pinocchio": lambda: pin.Jlog6(M),
            "textbook": lambda: textbook.jlog6(M),
        },
        _max_error(fast.jlog6, textbook.jlog6, [(x,) for x in Ms]),
    )
    R2 = Rs[7]
    yield case(
        "rotation_distance",
        "2.5",
        {
            "robokit": lambda: fast.rotation_distance(R, R2),
            "pinocchio": lambda: np.linalg.norm(pin.log3(R.T @ R2)),
            "textbook": lambda: textbook.rotation_distance(R, R2),
        },
        _max_error(fast.rotation_distance, textbook.rotation_distance, list(itertools.pairwise(Rs))),
    )
    yield case(
        "pose_distance",
        "2.6.3",
        {
            "robokit": lambda: fast.pose_distance(M, M2),
            "pinocchio": lambda: np.linalg.norm(pin.log6(M.actInv(M2)).vector),
            "textbook": lambda: textbook.pose_distance(M, M2),
        },
        _max_error(fast.pose_distance, textbook.pose_distance, list(itertools.pairwise(Ms))),
    )
    yield case(
        "adjoint",
        "2.6.3",
        {
            "robokit": lambda: fast.adjoint(M),
            "pinocchio": lambda: M.action,
            "textbook": lambda: textbook.adjoint(M),
        },
        _max_error(fast.adjoint, textbook.adjoint, [(x,) for x in Ms]),
    )
