"""robokit._validate: the one place that checks inputs (rotations, vectors, configurations)."""

from __future__ import annotations

import math

import numpy as np
import pinocchio as pin
import pytest
from conftest import cached_robot

from robokit import _validate
from robokit.errors import (
    DimensionError,
    InvalidArgument,
    InvalidConfiguration,
    InvalidInput,
    NonFiniteInput,
    NotARotation,
)


def test_rotation_accepts_rotations_and_returns_them(rng: np.random.Generator) -> None:
    for _ in range(20):
        R = pin.exp3(rng.normal(size=3))
        assert _validate.rotation(R) is R


@pytest.mark.parametrize(
    ("matrix", "what"),
    [
        (np.diag([1.0, 1.0, -1.0]), "reflection"),
        (np.diag([1.0, 2.0, 1.0]), "not orthonormal"),
        (np.eye(3) + 1e-3, "not orthonormal"),
    ],
)
def test_rotation_rejects_with_the_measured_defect(matrix: np.ndarray, what: str) -> None:
    with pytest.raises(NotARotation, match=what) as info:
        _validate.rotation(matrix)
    err = info.value
    assert isinstance(err, ValueError)
    assert err.orthogonality_defect == pytest.approx(np.linalg.norm(matrix.T @ matrix - np.eye(3)))
    assert err.determinant == pytest.approx(np.linalg.det(matrix))


def test_rotation_rejects_nan_and_bad_shapes() -> None:
    bad = np.eye(3)
    bad[1, 2] = np.nan
    with pytest.raises(NonFiniteInput, match=r"\[5\]"):
        _validate.rotation(bad)
    with pytest.raises(DimensionError) as info:
        _validate.rotation(np.eye(4))
    assert info.value.expected == (3, 3) and info.value.received == (4, 4)
    with pytest.raises(InvalidArgument, match="real numbers"):  # a type error, not a configuration
        _validate.rotation("not a matrix")


def test_project_to_rotation_is_the_nearest_rotation(rng: np.random.Generator) -> None:
    for _ in range(20):
        R = pin.exp3(rng.normal(size=3))
        noisy = R + 1e-2 * rng.normal(size=(3, 3))
        P = _validate.rotation(noisy, project=True)
        assert np.allclose(P.T @ P, np.eye(3), atol=1e-12) and np.linalg.det(P) == pytest.approx(1.0)
        np.testing.assert_allclose(_validate.project_to_rotation(P), P, atol=1e-12)  # idempotent
        others = [pin.exp3(pin.log3(P) + 1e-3 * rng.normal(size=3)) for _ in range(10)]
        assert all(np.linalg.norm(noisy - P) <= np.linalg.norm(noisy - Q) for Q in others)
    # a reflection projects onto a rotation (det forced to +1), not onto itself
    P = _validate.project_to_rotation(np.diag([1.0, 1.0, -1.0]))
    assert np.linalg.det(P) == pytest.approx(1.0)


def test_configuration_checks(rng: np.random.Generator) -> None:
    talos = cached_robot("talos")
    q = talos.random_configuration(rng)
    assert _validate.configuration(talos, q) is q
    with pytest.raises(DimensionError) as info:
        _validate.configuration(talos, q[:-1])
    assert info.value.expected == (talos.nq,) and info.value.received == (talos.nq - 1,)
    for value in (np.nan, np.inf, -np.inf):
        bad = q.copy()
        bad[10] = value
        with pytest.raises(NonFiniteInput, match=r"\[10\]"):
            _validate.configuration(talos, bad)
    unnormalised = q.copy()
    unnormalised[3:7] *= 1.1
    with pytest.raises(InvalidConfiguration, match="normalised"):
        _validate.configuration(talos, unnormalised)
    huge = q.copy()
    huge[10] = 1e307  # finite, beyond the fast byte test's range: the exact test must accept it
    assert _validate.configuration(talos, huge) is huge
    panda = cached_robot("panda")
    as_list = panda.q0.tolist()
    np.testing.assert_array_equal(_validate.configuration(panda, as_list), panda.q0)


def test_tangent_and_vector() -> None:
    panda = cached_robot("panda")
    with pytest.raises(DimensionError):
        _validate.tangent(panda, np.zeros(panda.nv + 1))
    with pytest.raises(NonFiniteInput):
        _validate.tangent(panda, np.full(panda.nv, np.nan))
    np.testing.assert_array_equal(_validate.vector([1, 2, 3], 3), [1.0, 2.0, 3.0])
    with pytest.raises(DimensionError):
        _validate.vector(np.zeros((3, 1)), 3)


@pytest.mark.parametrize(
    "bad", [np.array([1j, 0.0, 0.0]), ["1", "2", "3"], np.array([True, False, True]), [None] * 3]
)
def test_only_real_numbers_are_accepted(bad: object) -> None:
    with pytest.raises(InvalidArgument, match=r"real numbers") as info:
        _validate.vector(bad, 3)
    assert not isinstance(info.value, InvalidConfiguration)  # a string is not "an invalid configuration"


def test_ragged_sequences_are_refused_with_a_typed_error() -> None:
    with pytest.raises(InvalidArgument, match="unequal lengths"):
        _validate.matrix([[1.0, 2.0, 3.0], [1.0, 2.0]], (2, 3))


def test_a_pinocchio_model_is_not_a_robot() -> None:
    panda = cached_robot("panda")
    with pytest.raises(InvalidArgument, match=r"robokit\.Robot"):
        _validate.configuration(panda.model, panda.q0)
    with pytest.raises(InvalidArgument, match=r"robokit\.Robot"):
        _validate.tangent(None, np.zeros(9))


def test_se3_arrays_checks_every_placement_and_names_the_first_bad_one() -> None:
    Ms = [pin.SE3(pin.exp3(w), w) for w in np.random.default_rng(3).normal(size=(5, 3))]
    R, t = _validate.se3_arrays([*Ms[:4], Ms[4].homogeneous], "objects")
    for k, M in enumerate(Ms):
        np.testing.assert_array_equal(R[k], M.rotation)
        np.testing.assert_array_equal(t[k], M.translation)
    R[0, 0, 0] = 7.0  # the arrays are copies
    assert Ms[0].rotation[0, 0] != 7.0
    bad = pin.SE3(Ms[2].rotation * 1.01, Ms[2].translation)  # a pin.SE3 holds any 3×3 block
    with pytest.raises(NotARotation, match=r"objects\[2\]\.rotation"):
        _validate.se3_arrays([Ms[0], Ms[1], bad, bad], "objects")
    nan = pin.SE3(Ms[1].rotation, np.array([0.0, np.nan, 0.0]))
    with pytest.raises(NonFiniteInput, match=r"objects\[1\]\.translation"):
        _validate.se3_arrays([Ms[0], nan], "objects")
    R0, t0 = _validate.se3_arrays([], "objects")
    assert R0.shape == (0, 3, 3) and t0.shape == (0, 3)


def test_all_finite_matches_numpy_on_every_kind_of_value() -> None:
    from robokit._validate import all_finite

    rng = np.random.default_rng(8)
    samples = [rng.normal(size=n) * 10.0 ** rng.integers(-300, 300, n) for n in (1, 5, 40)]
    samples += [
        np.array([1.0, np.nan]),
        np.array([-np.inf]),
        np.array([np.inf, 0.0]),
        np.array([1e308, -1e308]),
    ]
    samples += [np.zeros(0), np.array([-0.0, 5e-324]), np.array([2.0**1010, -(2.0**1015)])]
    for x in samples:
        assert all_finite(x) == bool(np.isfinite(x).all()), x


# -- numbers, flags and choices: the one definition every option check goes through ---------------------------


@pytest.mark.parametrize(
    "bad", [True, False, np.bool_(True), "0.5", "1", b"1", None, 1j, [0.5], (0.5,), object()]
)
def test_scalar_refuses_what_is_not_a_real_number(bad: object) -> None:
    with pytest.raises(InvalidArgument, match=r"^dt: expected a real number, received ") as info:
        _validate.scalar(bad, "dt")
    assert type(bad).__name__ in str(info.value)


def test_scalar_accepts_real_numbers_as_python_floats() -> None:
    for x, expected in [
        (0.5, 0.5),
        (3, 3.0),
        (np.float32(0.25), 0.25),
        (np.int64(-2), -2.0),
        (np.uint8(7), 7.0),
        (np.array(1.5), 1.5),
        (np.array(4), 4.0),
    ]:
        value = _validate.scalar(x, "x")
        assert type(value) is float and value == expected
    with pytest.raises(DimensionError, match=r"^angle: expected shape \(\)"):
        _validate.scalar(np.zeros(2), "angle")
    with pytest.raises(InvalidArgument, match="real number"):
        _validate.scalar(np.array(True), "x")
    with pytest.raises(InvalidArgument, match="within"):
        _validate.scalar(10**400, "x")


def test_scalar_sign_and_finiteness() -> None:
    for x in (math.nan, math.inf, -math.inf, np.float64("nan")):
        with pytest.raises(NonFiniteInput, match=r"^gain: expected a finite number"):
            _validate.scalar(x, "gain")
    assert _validate.scalar(math.inf, "time_budget", positive=True, finite=False) == math.inf
    with pytest.raises(NonFiniteInput):  # NaN is never a value, even with finite=False
        _validate.scalar(math.nan, "time_budget", finite=False)
    with pytest.raises(InvalidArgument, match=r"^dt: expected a positive number \(> 0\), received 0.0"):
        _validate.scalar(0.0, "dt", positive=True)
    with pytest.raises(
        InvalidArgument, match=r"^margin: expected a non-negative number \(≥ 0\), received -1e-09"
    ):
        _validate.scalar(-1e-9, "margin", nonnegative=True)
    assert _validate.scalar(0, "margin", nonnegative=True) == 0.0
    assert _validate.scalar(-0.0, "margin", nonnegative=True) == 0.0


@pytest.mark.parametrize("bad", [True, np.bool_(False), 3.0, "3", None, np.array(3)])
def test_integer_refuses_bools_floats_and_strings(bad: object) -> None:
    with pytest.raises(InvalidArgument, match=r"^max_iterations: expected an integer, received "):
        _validate.integer(bad, "max_iterations")


def test_integer_bounds() -> None:
    assert _validate.integer(np.int32(5), "n", minimum=1) == 5 and type(_validate.integer(np.int32(5))) is int
    assert _validate.integer(0, "n", minimum=0, maximum=0) == 0
    with pytest.raises(InvalidArgument, match=r"^n: expected an integer ≥ 1, received 0$"):
        _validate.integer(0, "n", minimum=1)
    with pytest.raises(InvalidArgument, match=r"^n: expected an integer ≤ 9, received 10$"):
        _validate.integer(10, "n", maximum=9)
    with pytest.raises(
        InvalidArgument, match=r"^size\[0\]: expected an integer in \[1, 8192\], received 9000$"
    ):
        _validate.integer(9000, "size[0]", minimum=1, maximum=8192)


def test_flag() -> None:
    assert _validate.flag(True, "closed") is True and _validate.flag(np.bool_(False), "closed") is False
    for bad in (0, 1, "yes", "False", None, np.array([True])):
        with pytest.raises(InvalidArgument, match=r"^closed: expected a bool"):
            _validate.flag(bad, "closed")


def test_choice_lists_the_valid_values() -> None:
    methods = ("naive", "sap", "coal")
    assert _validate.choice("sap", methods, "method") == "sap"
    with pytest.raises(
        InvalidArgument, match=r"^method: expected one of 'naive', 'sap', 'coal', received str 'sapp'"
    ):
        _validate.choice("sapp", methods, "method")
    with pytest.raises(InvalidArgument, match=r"did you mean 'sap'\?"):
        _validate.choice("sapp", methods, "method")
    for bad in (None, 0, np.zeros(3), ["sap"]):
        with pytest.raises(InvalidArgument, match="expected one of"):
            _validate.choice(bad, methods, "method")
    axes = (0, 1, 2, None)
    assert _validate.choice(np.int64(2), axes, "axis") == 2 and _validate.choice(None, axes, "axis") is None
    for wrong in (True, np.bool_(True), "1", 1.0, 1.5):  # True == 1 == 1.0 in Python, but not axis 1
        with pytest.raises(InvalidArgument, match=r"^axis: expected one of 0, 1, 2, None"):
            _validate.choice(wrong, axes, "axis")


def test_error_types_of_the_shared_checks() -> None:
    """NaN is a NonFiniteInput, not an InvalidConfiguration; all bad inputs are InvalidInput (ValueError)."""
    panda = cached_robot("panda")
    tau = np.zeros(panda.nv)
    tau[2] = np.nan
    with pytest.raises(NonFiniteInput) as info:
        _validate.tangent(panda, tau, "tau")
    assert not isinstance(info.value, InvalidConfiguration)
    assert isinstance(info.value, InvalidInput) and isinstance(info.value, ValueError)


def test_rng_is_a_seed_a_generator_or_none() -> None:
    """One rule for every ``rng`` argument: a seed int ≥ 0 (numpy ints too), a Generator (its stream continues),
    None (fresh entropy) unless the function wants an explicit one; bools, floats, strings, negatives refused."""
    gen = np.random.default_rng(3)
    assert _validate.rng(gen) is gen and _validate.generator(gen) is gen
    assert _validate.rng(np.int64(7)) == 7 and type(_validate.rng(np.int64(7))) is int
    assert _validate.rng(None) is None and isinstance(_validate.generator(None), np.random.Generator)
    a, b = _validate.generator(5).random(4), np.random.default_rng(5).random(4)
    np.testing.assert_array_equal(a, b)
    for bad in (True, np.bool_(False), 1.0, "0", -1, [0]):
        with pytest.raises(InvalidArgument, match=r"^rng: expected a seed"):
            _validate.generator(bad)
    with pytest.raises(InvalidArgument, match="numpy Generator, received None"):
        _validate.generator(None, optional=False)
