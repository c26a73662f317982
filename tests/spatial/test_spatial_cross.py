"""Fast path vs textbook vs raw Pinocchio, function by function, on seeded random inputs.

The two implementations must have the same public names, signatures and results (up to rounding, and up to
the sign of the logarithm at angle π, which random inputs do not hit).
"""

from __future__ import annotations

import inspect
from collections.abc import Callable

import numpy as np
import pinocchio as pin
import pytest

import robokit.spatial as fast
import robokit.textbook.spatial as textbook


def unit(rng: np.random.Generator, n: int = 3) -> np.ndarray:
    x = rng.normal(size=n)
    return x / np.linalg.norm(x)


def H(M) -> np.ndarray:
    return M.homogeneous if isinstance(M, pin.SE3) else np.asarray(M)


def rotation(rng):
    return pin.Quaternion(unit(rng, 4)).matrix()


def pose(rng):
    return pin.SE3(rotation(rng), rng.normal(size=3)).homogeneous


def twist(rng):
    return np.concatenate([rng.normal(size=3), rng.uniform(0, 3) * unit(rng)])


def rpy(rng):
    return np.array([rng.uniform(-3, 3), rng.uniform(-1.5, 1.5), rng.uniform(-3, 3)])


def quat(rng):
    q = unit(rng, 4)
    return q * np.sign(q[3])


# name -> (random arguments, Pinocchio reference computed from the same arguments)
CASES: dict[str, tuple[Callable, Callable]] = {
    "skew": (lambda g: (g.normal(size=3),), pin.skew),
    "unskew": (lambda g: (pin.skew(g.normal(size=3)),), pin.unSkew),
    "rot_x": (lambda g: (g.uniform(-4, 4),), lambda a: pin.AngleAxis(a, np.array([1.0, 0, 0])).matrix()),
    "rot_y": (lambda g: (g.uniform(-4, 4),), lambda a: pin.AngleAxis(a, np.array([0, 1.0, 0])).matrix()),
    "rot_z": (lambda g: (g.uniform(-4, 4),), lambda a: pin.AngleAxis(a, np.array([0, 0, 1.0])).matrix()),
    "rpy_to_matrix": (lambda g: (rpy(g),), pin.rpy.rpyToMatrix),
    "matrix_to_rpy": (lambda g: (rotation(g),), pin.rpy.matrixToRpy),
    "quat_to_matrix": (lambda g: (quat(g),), lambda q: pin.Quaternion(q).matrix()),
    "matrix_to_quat": (
        lambda g: (rotation(g),),
        lambda R: (lambda c: c * np.sign(c[3]))(pin.Quaternion(R).coeffs()),
    ),
    "axis_angle_to_matrix": (
        lambda g: (unit(g), g.uniform(-4, 4)),
        lambda k, a: pin.AngleAxis(a, k).matrix(),
    ),
    "matrix_to_axis_angle": (
        lambda g: (rotation(g),),
        lambda R: (lambda aa: (aa.axis, aa.angle))(pin.AngleAxis(R)),
    ),
    "exp3": (lambda g: (g.uniform(0, 3) * unit(g),), pin.exp3),
    "log3": (lambda g: (rotation(g),), pin.log3),
    "exp6": (lambda g: (twist(g),), lambda nu: pin.exp6(nu).homogeneous),
    "log6": (lambda g: (pose(g),), lambda M: pin.log6(pin.SE3(M)).vector),
    "jexp3": (lambda g: (g.uniform(0, 3) * unit(g),), pin.Jexp3),
    "jlog3": (lambda g: (rotation(g),), pin.Jlog3),
    "jexp6": (lambda g: (twist(g),), pin.Jexp6),
    "jlog6": (lambda g: (pose(g),), lambda M: pin.Jlog6(pin.SE3(M))),
    "rotation_distance": (
        lambda g: (rotation(g), rotation(g)),
        lambda A, B: np.linalg.norm(pin.log3(A.T @ B)),
    ),
    "pose_distance": (
        lambda g: (pose(g), pose(g)),
        lambda A, B: np.linalg.norm(pin.log6(pin.SE3(A).actInv(pin.SE3(B))).vector),
    ),
    "homogeneous": (lambda g: (rotation(g), g.normal(size=3)), lambda R, p: pin.SE3(R, p).homogeneous),
    "se3_inverse": (lambda g: (pose(g),), lambda M: pin.SE3(M).inverse().homogeneous),
    "compose": (lambda g: (pose(g), pose(g)), lambda A, B: (pin.SE3(A) * pin.SE3(B)).homogeneous),
    "act": (
        lambda g: (pose(g), g.normal(size=(5, 3))),
        lambda M, P: np.array([pin.SE3(M).act(p) for p in P]),
    ),
    "adjoint": (lambda g: (pose(g),), lambda M: pin.SE3(M).action),
}


def test_every_public_name_is_covered_and_shared():
    assert sorted(fast.__all__) == sorted(textbook.__all__)
    functions = sorted(n for n in fast.__all__ if n != "AxisAngle")
    assert functions == sorted(CASES)
    for name in functions:  # same parameters; the SE(3) return types differ by design (pin.SE3 vs 4×4)
        f, t = getattr(fast, name), getattr(textbook, name)
        assert inspect.signature(f).parameters == inspect.signature(t).parameters, name
        assert "§" in t.__doc__ or "not in the notes" in t.__doc__, f"textbook.{name} cites no section"


def flat(x) -> np.ndarray:
    if isinstance(x, tuple):
        return np.concatenate([np.ravel(H(v)) for v in x])
    return np.ravel(H(x))


@pytest.mark.parametrize("name", sorted(CASES))
def test_fast_textbook_and_pinocchio_agree(name):
    make_args, reference = CASES[name]
    rng = np.random.default_rng(sum(map(ord, name)))  # a fixed seed per function
    for _ in range(30):
        args = make_args(rng)
        expected = flat(reference(*args))
        tol = (
            1e-10
            if name in ("log3", "log6", "jlog3", "jlog6", "rotation_distance", "pose_distance")
            else 1e-12
        )
        np.testing.assert_allclose(
            flat(getattr(fast, name)(*args)), expected, atol=tol, err_msg=f"fast.{name}"
        )
        np.testing.assert_allclose(
            flat(getattr(textbook, name)(*args)), expected, atol=tol, err_msg=f"textbook.{name}"
        )


def test_fast_path_returns_pin_se3_textbook_arrays(rng):
    nu, M = rng.normal(size=6), pose(rng)
    for name, args in [("exp6", (nu,)), ("se3_inverse", (M,)), ("compose", (M, M))]:
        assert isinstance(getattr(fast, name)(*args), pin.SE3)
        out = getattr(textbook, name)(*args)
        assert isinstance(out, np.ndarray) and out.shape == (4, 4)
    assert isinstance(fast.homogeneous(np.eye(3), np.zeros(3)), np.ndarray)
    for impl in (fast, textbook):  # a pin.SE3 argument is accepted everywhere
        np.testing.assert_allclose(impl.log6(pin.SE3(M)), impl.log6(M), atol=1e-14)
