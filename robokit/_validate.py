"""The one place that checks inputs: numbers, flags and choices, shapes, finiteness, rotations, configurations.

Public robokit functions validate once at their boundary with these helpers and then call Pinocchio raw;
no module re-implements them. Options (the fields of a frozen options dataclass, checked in its
``__post_init__``) go through :func:`scalar` (a real number, optionally > 0 or ≥ 0), :func:`integer`
(optionally within bounds), :func:`flag` (a bool) and :func:`choice` (one of a list of values, listed in the
message); none of them takes ``True`` or ``"0.5"`` for a number. Every error raised here is an
:class:`~robokit.errors.InvalidInput`.
The checks on configurations are deliberately lean (one shape test, one finiteness test, Pinocchio's own
``isNormalized`` only where the model has quaternion or unit-complex joints): a Panda forward kinematics costs
about half a microsecond, and the validation must not cost more.
"""

from __future__ import annotations

import difflib
import math
import operator
import sys
from collections.abc import Iterable, Sequence
from typing import TYPE_CHECKING, Any, NoReturn

import numpy as np
import pinocchio as pin

from robokit.errors import DimensionError, InvalidArgument, InvalidConfiguration, NonFiniteInput, NotARotation

if TYPE_CHECKING:
    from robokit.robot import Robot

#: Tolerance on ‖RᵀR − I‖_F and |det R − 1| below which a matrix is accepted as a rotation.
ROTATION_TOLERANCE = 1e-6
#: Tolerance on the norm of quaternions (and unit complex numbers) inside configurations.
NORMALIZATION_TOLERANCE = 1e-8

_FLOAT64 = np.dtype(np.float64)
#: Position of the most significant byte (sign + top 7 exponent bits) of a float64 in memory.
_TOP_BYTE = 7 if sys.byteorder == "little" else 0


def _as_float_array(x: Any, name: str) -> np.ndarray:
    """``x`` converted to float64; only integer and real floating-point data are accepted (no bool, complex,
    strings or objects, which numpy would otherwise convert, or truncate, without a word).

    Raises:
        InvalidArgument: data that are not real numbers, or nested sequences of unequal lengths (no shape).
            (Not an InvalidConfiguration: a string given as a torque is not a configuration.)
    """
    try:
        arr = np.asarray(x)
    except (TypeError, ValueError) as exc:  # ragged nested sequences (numpy ≥ 1.24), unconvertible objects
        raise InvalidArgument(
            f"{name}: expected an array of real numbers, received {type(x).__name__} that numpy cannot read "
            f"as one (nested sequences of unequal lengths?): {exc}"
        ) from None
    if arr.dtype.kind not in "iuf":
        raise InvalidArgument(
            f"{name}: expected real numbers, received an array of dtype {arr.dtype} ({type(x).__name__})"
        )
    return arr.astype(np.float64, copy=False)


def _raise_non_finite(x: np.ndarray, name: str) -> None:
    bad = np.flatnonzero(~np.isfinite(x))
    if bad.size:
        raise NonFiniteInput(
            f"{name}: non-finite values at indices {bad.tolist()}: {x.ravel()[bad].tolist()}"
        )


def check_finite(x: np.ndarray, name: str) -> None:
    """Raise :class:`NonFiniteInput` if the float64 array ``x`` holds NaN or ±inf.

    One C-level pass over the bytes: NaN and ±inf have all 11 exponent bits set, so the top byte of their
    float64 is 0x7F or 0xFF; a finite number has such a top byte only if |x| ≥ 2¹⁰⁰⁹, and then the exact
    test runs and passes. (About 0.1 µs, against 0.3-0.5 µs for ``sum(x.tolist())`` or ``x.dot(x)``.)
    :func:`configuration` and :func:`tangent` inline the same test.
    """
    if x.dtype is not _FLOAT64:
        _raise_non_finite(x, name)  # the exact test, for any other dtype
        return
    top = x.tobytes()[_TOP_BYTE::8]
    if 0x7F in top or 0xFF in top:
        _raise_non_finite(x, name)


def all_finite(x: np.ndarray) -> bool:
    """True when the float64 array ``x`` holds no NaN or ±inf (nor |x| ≥ 2¹⁰⁰⁹, which only overflow makes).

    A byte test (~0.1 µs, 8× faster than ``np.isfinite(x).all()``) for checking results on hot paths.
    """
    top = x.tobytes()[_TOP_BYTE::8]
    return not (0x7F in top or 0xFF in top) or bool(np.isfinite(x).all())


#: The Python and numpy types accepted as real numbers (bool and numpy.bool_ are refused explicitly: they are
#: ints to Python, but ``True`` given as a step size is a mistake, not 1.0).
_REAL_TYPES = (int, float, np.integer, np.floating)
_INTEGER_TYPES = (int, np.integer)


def _describe(x: Any) -> str:
    """``x`` for a message: its type and (short) repr."""
    text = repr(x)
    return f"{type(x).__name__} {text if len(text) <= 60 else text[:57] + '...'}"


def scalar(
    x: Any,
    name: str = "x",
    *,
    positive: bool = False,
    nonnegative: bool = False,
    finite: bool = True,
) -> float:
    """``x`` as a Python float: a real number (int, float, numpy integer or floating, or a 0-d array of one).

    Refused: ``bool`` and ``numpy.bool_`` (``True`` is not 1.0 here), strings (``"0.5"``), ``None``, complex
    numbers and every other object; NaN always; ±inf unless ``finite=False``.

    Args:
        x: the value.
        name: how the message names it (``"dt"``, ``"IKOptions.damping"``, ``"margin [m]"``).
        positive: require x > 0. nonnegative: require x ≥ 0.
        finite: refuse ±inf (default); with ``finite=False`` ±inf pass (a "no limit" value), NaN never does.

    Raises:
        InvalidArgument: not a real number, or the sign condition fails.
        DimensionError: an array that is not 0-d.
        NonFiniteInput: NaN, or ±inf with ``finite=True``.
    """
    if type(x) is float:  # the common case first
        value = x
    elif isinstance(x, (bool, np.bool_)) or not isinstance(x, _REAL_TYPES):
        if type(x) is np.ndarray and x.dtype.kind in "iuf":
            if x.shape != ():
                raise DimensionError(name, (), x.shape)
            value = float(x)
        else:
            raise InvalidArgument(f"{name}: expected a real number, received {_describe(x)}")
    else:
        try:
            value = float(x)
        except OverflowError:  # an int beyond ±1.8e308
            raise InvalidArgument(f"{name}: expected a real number within ±1.8e308, received {x!r}") from None
    if not math.isfinite(value) and (finite or value != value):
        raise NonFiniteInput(f"{name}: expected a finite number, received {value}")
    if positive and not value > 0.0:
        raise InvalidArgument(f"{name}: expected a positive number (> 0), received {value}")
    if nonnegative and not value >= 0.0:
        raise InvalidArgument(f"{name}: expected a non-negative number (≥ 0), received {value}")
    return value


def integer(x: Any, name: str = "n", *, minimum: int | None = None, maximum: int | None = None) -> int:
    """``x`` as a Python int: an ``int`` or numpy integer (not ``bool``, not a float such as ``3.0``, not a
    string), optionally within [``minimum``, ``maximum``].

    Raises:
        InvalidArgument: not an integer, or outside the bounds (the message states them).
    """
    if isinstance(x, (bool, np.bool_)) or not isinstance(x, _INTEGER_TYPES):
        raise InvalidArgument(f"{name}: expected an integer, received {_describe(x)}")
    value = int(x)
    if (minimum is not None and value < minimum) or (maximum is not None and value > maximum):
        if maximum is None:
            expected = f"≥ {minimum}"
        elif minimum is None:
            expected = f"≤ {maximum}"
        else:
            expected = f"in [{minimum}, {maximum}]"
        raise InvalidArgument(f"{name}: expected an integer {expected}, received {value}")
    return value


def rng(x: Any, name: str = "rng", *, optional: bool = True) -> int | np.random.Generator | None:
    """``x`` when it is a source of randomness: a seed (an int ≥ 0, not a bool), a numpy Generator, or None (fresh
    entropy; refused when not ``optional``, for functions whose ``rng`` must be explicit). A seed is returned
    as an int.

    Raises:
        InvalidArgument: anything else, or a negative seed.
    """
    if isinstance(x, np.random.Generator) or (x is None and optional):
        return x
    expected = "a seed (int ≥ 0), a numpy Generator" + (" or None" if optional else "")
    if isinstance(x, (bool, np.bool_)) or x is None:
        raise InvalidArgument(f"{name}: expected {expected}, received {x!r}")
    try:
        seed = operator.index(x)
    except TypeError:
        raise InvalidArgument(f"{name}: expected {expected}, received {_describe(x)}") from None
    if seed < 0:
        raise InvalidArgument(f"{name}: expected {expected}, received {seed}")
    return seed


def generator(x: Any, name: str = "rng", *, optional: bool = True) -> np.random.Generator:
    """:func:`rng`'s value as a numpy Generator: a Generator as it is (its stream continues), a seed through
    ``np.random.default_rng``, None as fresh entropy."""
    x = rng(x, name, optional=optional)
    return x if isinstance(x, np.random.Generator) else np.random.default_rng(x)


def flag(x: Any, name: str) -> bool:
    """``x`` as a bool; only ``bool`` and ``numpy.bool_`` are accepted (``"no"`` or ``0`` are not ``False``).

    Raises:
        InvalidArgument: anything else.
    """
    if isinstance(x, (bool, np.bool_)):
        return bool(x)
    raise InvalidArgument(f"{name}: expected a bool (True or False), received {_describe(x)}")


def _kind(x: Any) -> Any:
    """What :func:`choice` compares before the values: bools, strings, integers and floats apart (numpy's
    scalars with Python's), any other value by its type."""
    for kind in ((bool, np.bool_), (str, np.str_), _INTEGER_TYPES, (float, np.floating)):
        if isinstance(x, kind):
            return kind
    return type(x)


def choice(x: Any, choices: Iterable[Any], name: str) -> Any:
    """The one of ``choices`` equal to ``x`` (e.g. the names of the methods an option accepts), else an error
    that lists them (and, for a misspelt string, the closest). Values of different kinds never match: ``True``
    is not ``1``, ``1.0`` is not ``1``, ``"1"`` is not ``1``.

    Raises:
        InvalidArgument: ``x`` is not one of ``choices``.
    """
    valid = tuple(choices)
    kind = _kind(x)
    for c in valid:
        if _kind(c) != kind:
            continue
        try:
            if x == c:
                return c
        except (TypeError, ValueError):  # an array compared with a choice
            continue
    listed = ", ".join(map(repr, valid))
    hint = ""
    if isinstance(x, str):
        close = difflib.get_close_matches(x, [c for c in valid if isinstance(c, str)], n=1, cutoff=0.6)
        hint = f" (did you mean {close[0]!r}?)" if close else ""
    raise InvalidArgument(f"{name}: expected one of {listed}, received {_describe(x)}{hint}")


def vector(x: Any, size: int, name: str = "x") -> np.ndarray:
    """``x`` as a finite float64 vector of shape ``(size,)``."""
    arr = x if type(x) is np.ndarray and x.dtype is _FLOAT64 else _as_float_array(x, name)
    if arr.shape != (size,):
        raise DimensionError(name, (size,), arr.shape)
    check_finite(arr, name)
    return arr


def points(x: Any, name: str = "points", *, single: bool = True) -> np.ndarray:
    """``x`` as finite points [m] in float64: N points of shape (N, 3) or, when ``single`` is true, also one
    point of shape (3,) (returned as it came: (3,)). Strings, bools and ragged rows are refused.

    Raises:
        DimensionError: another shape (``expected`` is (-1, 3): any number of rows). NonFiniteInput: NaN, ±inf.
        InvalidArgument: data that are not real numbers.
    """
    arr = x if type(x) is np.ndarray and x.dtype is _FLOAT64 else _as_float_array(x, name)
    if single and arr.ndim == 1:
        return vector(arr, 3, name)
    if arr.ndim != 2 or arr.shape[1] != 3:
        raise DimensionError(name, (-1, 3), arr.shape)  # -1: any number of points
    check_finite(arr, name)
    return arr


def bound_vector(x: Any, size: int, name: str = "x") -> np.ndarray:
    """``x`` as a float64 vector of bounds of shape ``(size,)``: ±inf allowed (no bound there), NaN refused."""
    arr = x if type(x) is np.ndarray and x.dtype is _FLOAT64 else _as_float_array(x, name)
    if arr.shape != (size,):
        raise DimensionError(name, (size,), arr.shape)
    bad = np.flatnonzero(np.isnan(arr))
    if bad.size:
        raise NonFiniteInput(f"{name}: NaN at indices {bad.tolist()}")
    return arr


def matrix(x: Any, shape: tuple[int, int], name: str = "M") -> np.ndarray:
    """``x`` as a finite float64 array of the given shape."""
    arr = x if type(x) is np.ndarray and x.dtype is _FLOAT64 else _as_float_array(x, name)
    if arr.shape != shape:
        raise DimensionError(name, shape, arr.shape)
    check_finite(arr, name)
    return arr


def project_to_rotation(R: np.ndarray) -> np.ndarray:
    """The rotation closest to ``R`` in Frobenius norm (polar decomposition by SVD, det forced to +1)."""
    U, _, Vt = np.linalg.svd(R)
    D = np.diag([1.0, 1.0, np.sign(np.linalg.det(U @ Vt)) or 1.0])
    return U @ D @ Vt


def rotation(
    R: Any, name: str = "R", *, project: bool = False, tol: float = ROTATION_TOLERANCE
) -> np.ndarray:
    """``R`` as a rotation matrix of SO(3) (§2.2.3, eq. 2.2.1: RRᵀ = I and det R = +1).

    With ``project=True`` a finite 3×3 matrix is replaced by the nearest rotation instead of being rejected
    (useful for matrices that drifted numerically). Otherwise a matrix whose defect exceeds ``tol`` raises
    :class:`~robokit.errors.NotARotation` with the measured defect. The check runs on nine Python floats:
    about 1 µs, where ``np.linalg.norm`` and ``det`` cost several.
    """
    arr = R if type(R) is np.ndarray and R.dtype is _FLOAT64 else _as_float_array(R, name)
    if arr.shape != (3, 3):
        raise DimensionError(name, (3, 3), arr.shape)
    a, b, c, d, e, f, g, h, i = arr.ravel().tolist()
    if not math.isfinite(a + b + c + d + e + f + g + h + i):
        _raise_non_finite(arr, name)
    if project:
        return project_to_rotation(arr)
    _check_rotation(a, b, c, d, e, f, g, h, i, name, tol)
    return arr


def _check_rotation(
    a: float,
    b: float,
    c: float,
    d: float,
    e: float,
    f: float,
    g: float,
    h: float,
    i: float,
    name: str,
    tol: float,
) -> None:
    """Raise :class:`NotARotation` unless the finite row-major [[a, b, c], [d, e, f], [g, h, i]] is in SO(3)."""
    n11, n22, n33 = a * a + d * d + g * g - 1.0, b * b + e * e + h * h - 1.0, c * c + f * f + i * i - 1.0
    n12, n13, n23 = a * b + d * e + g * h, a * c + d * f + g * i, b * c + e * f + h * i
    defect = math.sqrt(n11 * n11 + n22 * n22 + n33 * n33 + 2.0 * (n12 * n12 + n13 * n13 + n23 * n23))
    det = a * (e * i - f * h) - b * (d * i - f * g) + c * (d * h - e * g)
    if defect > tol or abs(det - 1.0) > tol:
        what = "a reflection (det −1)" if det < 0 else "not orthonormal"
        raise NotARotation(
            f"{name} is not a rotation matrix: {what}; ‖RᵀR − I‖_F = {defect:.3g}, det R = {det:.6g} "
            f"(tolerance {tol:g}); pass project=True to use the nearest rotation",
            defect,
            det,
        )


def homogeneous_matrix(M: Any, name: str = "M", *, project: bool = False) -> np.ndarray:
    """``M`` as a 4×4 homogeneous matrix of SE(3) (§2.6.2): last row [0 0 0 1], rotation block in SO(3).

    Anything with a ``homogeneous`` attribute (a ``pin.SE3``) is read through it. With ``project=True`` the
    rotation block is replaced by the nearest rotation (a new array is returned); otherwise a rotation defect
    raises :class:`~robokit.errors.NotARotation`.
    """
    arr = matrix(getattr(M, "homogeneous", M), (4, 4), name)
    last = arr[3].tolist()
    if last != [0.0, 0.0, 0.0, 1.0] and not np.allclose(
        last, [0.0, 0.0, 0.0, 1.0]
    ):  # exact test first: cheap
        raise InvalidConfiguration(
            f"{name}: the last row of a homogeneous matrix must be [0 0 0 1], got {arr[3]}"
        )
    R = rotation(arr[:3, :3], f"{name}[:3, :3]", project=project)
    if project:
        arr = arr.copy()
        arr[:3, :3] = R
    return arr


def se3(M: Any, name: str = "M", *, project: bool = False) -> pin.SE3:
    """``M`` (``pin.SE3`` or 4×4 homogeneous matrix) as a ``pin.SE3`` whose rotation block is in SO(3).

    A ``pin.SE3`` accepts any 3×3 block and any numbers, so its rotation is checked too (or projected with
    ``project=True``), and its translation is checked finite.
    """
    if isinstance(M, pin.SE3):
        if not project:  # one conversion, then sixteen floats (the hot path of ik.solve)
            (a, b, c, x), (d, e, f, y), (g, h, i, z), _ = M.homogeneous.tolist()
            if not math.isfinite(a + b + c + d + e + f + g + h + i + x + y + z):
                matrix(M.homogeneous, (4, 4), name)  # NonFiniteInput naming the entries
            _check_rotation(a, b, c, d, e, f, g, h, i, f"{name}.rotation", ROTATION_TOLERANCE)
            return M
        return pin.SE3(rotation(M.rotation, project=True), M.translation)
    return pin.SE3(homogeneous_matrix(M, name, project=project))


def se3_arrays(
    placements: Sequence[Any], name: str = "M", *, labels: Sequence[str] | None = None
) -> tuple[np.ndarray, np.ndarray]:
    """Rotations (k, 3, 3) and translations (k, 3) of k placements (``pin.SE3`` or 4×4 matrices), every
    rotation checked in SO(3) as :func:`se3` does, in one vectorised pass (for scenes of many objects).

    Raises the error :func:`se3` raises for a bad placement, named ``labels[i]`` (default ``name[i]``): 4×4
    matrices are checked as they come, the rotations of ``pin.SE3`` together at the end (the first bad one).
    """
    k = len(placements)
    R, t = np.empty((k, 3, 3)), np.empty((k, 3))
    for i, M in enumerate(placements):
        if not isinstance(M, pin.SE3):
            M = se3(M, labels[i] if labels is not None else f"{name}[{i}]")
        R[i], t[i] = M.rotation, M.translation
    gram = np.einsum("kji,kjl->kil", R, R) - np.eye(3)
    defect = np.sqrt(np.einsum("kij,kij->k", gram, gram))
    det = np.linalg.det(R) if k else np.empty(0)
    bad = np.flatnonzero(~((defect <= ROTATION_TOLERANCE) & (np.abs(det - 1.0) <= ROTATION_TOLERANCE)))
    bad_t = np.flatnonzero(~np.isfinite(t).all(axis=1))
    if bad.size or bad_t.size:
        i = int(min(bad.min(initial=k), bad_t.min(initial=k)))
        label = labels[i] if labels is not None else f"{name}[{i}]"
        rotation(R[i], f"{label}.rotation")
        vector(t[i], 3, f"{label}.translation")
    return R, t


def robot(x: Any, name: str = "robot") -> Robot:
    """``x`` if it is a :class:`robokit.Robot`, else :class:`InvalidArgument` saying what was given."""
    from robokit.robot import Robot as _Robot

    if not isinstance(x, _Robot):
        _not_a_robot(x)
    return x


def square_matrix(M: Any, n: int | None = None, name: str = "M") -> np.ndarray:
    """``M`` as a finite float64 n × n matrix (any n when None; a scalar is 1 × 1 when n is 1)."""
    arr = _as_float_array(M, name)
    if arr.ndim == 0 and n == 1:
        arr = arr.reshape(1, 1)
    if arr.ndim != 2 or arr.shape[0] != arr.shape[1] or (n is not None and arr.shape[0] != n):
        raise DimensionError(f"{name} (square)", (n if n is not None else -1,) * 2, arr.shape)
    check_finite(arr, name)
    return arr


def symmetric(M: np.ndarray, name: str = "M", *, definite: bool) -> np.ndarray:
    """The square ``M`` checked symmetric and positive definite (``definite``) or semi-definite (by its
    eigenvalues, to rounding), returned symmetrised."""
    if not np.allclose(M, M.T, rtol=1e-10, atol=1e-12 * max(1.0, float(np.abs(M).max(initial=0.0)))):
        raise InvalidArgument(f"{name}: expected a symmetric matrix")
    S = 0.5 * (M + M.T)
    w = np.linalg.eigvalsh(S)
    if definite and w.min() <= 0.0:
        raise InvalidArgument(
            f"{name}: expected a positive definite matrix (smallest eigenvalue {w.min():.3g})"
        )
    if not definite and w.min() < -1e-12 * max(1.0, float(np.abs(w).max())):
        raise InvalidArgument(
            f"{name}: expected a positive semi-definite matrix (smallest eigenvalue {w.min():.3g})"
        )
    return S


def linear_quadratic(A: Any, B: Any, Q: Any, R: Any) -> tuple[np.ndarray, np.ndarray, np.ndarray, np.ndarray]:
    """(A, B, Q, R) of an LQR problem: A n × n, B n × m (or (n,) for one input), Q n × n symmetric ≥ 0, R m × m
    symmetric > 0."""
    A_ = square_matrix(A, None, "A")
    n = A_.shape[0]
    B_ = _as_float_array(B, "B")
    if B_.ndim == 1 and B_.shape == (n,):
        B_ = B_.reshape(n, 1)
    if B_.ndim != 2 or B_.shape[0] != n:
        raise DimensionError("B (n × m)", (n, -1), B_.shape)
    check_finite(B_, "B")
    Q_ = symmetric(square_matrix(Q, n, "Q"), "Q", definite=False)
    R_ = symmetric(square_matrix(R, B_.shape[1], "R"), "R", definite=True)
    return A_, B_, Q_, R_


def box_bounds(lower: Any, upper: Any, size: int, name: str = "bounds") -> tuple[np.ndarray, np.ndarray]:
    """(lower, upper) as float64 ``(size,)`` bound vectors (±inf: no bound there) with lower ≤ upper."""
    lo = bound_vector(lower, size, f"{name}: lower")
    hi = bound_vector(upper, size, f"{name}: upper")
    bad = np.flatnonzero(lo > hi)
    if bad.size:
        raise InvalidArgument(
            f"{name}: lower > upper at indices {bad.tolist()} ({lo[bad].tolist()} > {hi[bad].tolist()})"
        )
    return lo.copy(), hi.copy()


def _not_a_robot(robot: Any) -> NoReturn:
    raise InvalidArgument(
        f"robot: expected a robokit.Robot (from robokit.load, or robokit.Robot(model)), "
        f"received {type(robot).__module__}.{type(robot).__name__}"
    )


def configuration(robot: Robot, q: Any, name: str = "q") -> np.ndarray:
    """``q`` as a valid configuration of ``robot``: shape ``(nq,)``, finite, unit quaternions.

    Raises :class:`DimensionError`, :class:`NonFiniteInput` or :class:`InvalidConfiguration` with the
    expected and received values (:class:`InvalidArgument` for data that are not real numbers). This is the
    hot-path check of every public kinematics function.
    """
    if type(q) is not np.ndarray or q.dtype is not _FLOAT64:
        q = _as_float_array(q, name)
    try:
        shape = robot.q_shape
    except AttributeError:
        _not_a_robot(robot)
    if q.shape != shape:
        raise DimensionError(name, shape, q.shape)
    top = q.tobytes()[_TOP_BYTE::8]  # finiteness, inlined from check_finite (this is the hot path)
    if 0x7F in top or 0xFF in top:
        _raise_non_finite(q, name)
    if robot.has_normalized_joints and not pin.isNormalized(robot.model, q, NORMALIZATION_TOLERANCE):
        raise InvalidConfiguration(
            f"{name}: the quaternion / unit-complex components are not normalised "
            f"(tolerance {NORMALIZATION_TOLERANCE:g}); use pinocchio.normalize(robot.model, q) first"
        )
    return q


def tangent(robot: Robot, v: Any, name: str = "v") -> np.ndarray:
    """``v`` as a finite tangent vector (velocity, acceleration, torque) of shape ``(nv,)``."""
    if type(v) is not np.ndarray or v.dtype is not _FLOAT64:
        v = _as_float_array(v, name)
    try:
        shape = robot.v_shape
    except AttributeError:
        _not_a_robot(robot)
    if v.shape != shape:
        raise DimensionError(name, shape, v.shape)
    top = v.tobytes()[_TOP_BYTE::8]  # finiteness, inlined from check_finite
    if 0x7F in top or 0xFF in top:
        _raise_non_finite(v, name)
    return v
