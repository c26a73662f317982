"""robokit's error tree: every exception class robokit defines is a RobokitError; InvalidInput is the parent of
the five bad-input errors; NonFiniteInput is not an InvalidConfiguration."""

from __future__ import annotations

import ast
import builtins
import importlib
import importlib.util
import inspect
import pathlib
import pkgutil
import types

import numpy as np
import pytest

import robokit
from robokit import _validate, errors
from robokit.errors import (
    DimensionError,
    InvalidArgument,
    InvalidConfiguration,
    InvalidInput,
    NonFiniteInput,
    NotARotation,
    RobokitError,
)

BAD_INPUT_ERRORS = (DimensionError, NonFiniteInput, InvalidArgument, NotARotation, InvalidConfiguration)


def _robokit_modules() -> tuple[list[types.ModuleType], list[str], dict[str, str]]:
    """Every module of the robokit package (``__main__`` modules, which run the CLI, excepted), imported;
    the modules that need an optional package that is not installed (the benchmark's peers); and the modules
    that failed to import for another reason, with their error."""
    modules: list[types.ModuleType] = []
    optional: list[str] = []
    failed: dict[str, str] = {}
    pending = ["robokit"]
    while pending:
        name = pending.pop()
        try:
            module = importlib.import_module(name)
        except ModuleNotFoundError as exc:
            if exc.name and exc.name.split(".")[0] != "robokit":
                optional.append(name)  # a peer library that is not installed
            else:
                failed[name] = f"{type(exc).__name__}: {exc}"
            continue
        except Exception as exc:  # report every module that cannot be imported, not only the first
            failed[name] = f"{type(exc).__name__}: {exc}"
            continue
        modules.append(module)
        if hasattr(module, "__path__"):
            for info in pkgutil.iter_modules(module.__path__, f"{name}."):
                if not info.name.endswith(".__main__"):
                    pending.append(info.name)
    return modules, optional, failed


_BUILTIN_EXCEPTIONS = {
    name for name, obj in vars(builtins).items() if inspect.isclass(obj) and issubclass(obj, BaseException)
}


def _unrooted_classes_in_source(module_name: str) -> list[str]:
    """Classes of a module that cannot be imported here whose bases are all built-in exceptions (read from
    its source: such a class cannot be a RobokitError)."""
    spec = importlib.util.find_spec(module_name)
    assert spec is not None and spec.origin is not None
    tree = ast.parse(pathlib.Path(spec.origin).read_text("utf-8"))
    out = []
    for node in ast.walk(tree):
        if isinstance(node, ast.ClassDef) and node.bases:
            names = {base.id if isinstance(base, ast.Name) else "" for base in node.bases}
            if names <= _BUILTIN_EXCEPTIONS:
                out.append(f"{module_name}.{node.name}")
    return out


def _exception_classes(module: types.ModuleType) -> list[type[BaseException]]:
    """The exception classes defined (not only imported) in ``module``, warnings excepted."""
    return [
        obj
        for obj in vars(module).values()
        if inspect.isclass(obj)
        and issubclass(obj, BaseException)
        and not issubclass(obj, Warning)
        and obj.__module__ == module.__name__
    ]


def test_every_exception_class_of_robokit_is_a_robokit_error() -> None:
    modules, optional, failed = _robokit_modules()
    assert not failed, f"modules that cannot be imported: {failed}"
    unrooted = [name for module in optional for name in _unrooted_classes_in_source(module)]
    assert not unrooted, f"exception classes not rooted at robokit.RobokitError: {unrooted}"
    assert len(modules) > 40  # the walk really went through the subpackages
    found = {f"{cls.__module__}.{cls.__qualname__}": cls for m in modules for cls in _exception_classes(m)}
    assert "robokit.errata.EmptySample" in found  # the errata's own error is found by the walk
    outside = sorted(name for name, cls in found.items() if not issubclass(cls, RobokitError))
    assert not outside, f"exception classes not rooted at robokit.RobokitError: {outside}"
    # and each also derives from the built-in exception a user would catch (ValueError, KeyError, ...)
    for name, cls in found.items():
        if cls is not RobokitError:
            builtin = [b for b in cls.__mro__ if b.__module__ == "builtins"]
            assert builtin[0] not in (Exception, BaseException), name


def test_invalid_input_is_the_parent_of_the_bad_input_errors() -> None:
    assert issubclass(InvalidInput, RobokitError) and issubclass(InvalidInput, ValueError)
    for error in BAD_INPUT_ERRORS:
        assert error.__bases__ == (InvalidInput,), error
        assert issubclass(error, ValueError)
    assert not issubclass(NonFiniteInput, InvalidConfiguration)  # a NaN in τ is not an invalid configuration
    assert robokit.InvalidInput is InvalidInput


def test_every_bad_input_is_caught_as_invalid_input() -> None:
    robot = robokit.load("planar_2r")
    bad_inputs = [
        (lambda: _validate.configuration(robot, np.zeros(3)), DimensionError),
        (lambda: _validate.tangent(robot, [np.nan, 0.0]), NonFiniteInput),
        (lambda: _validate.scalar("0.5", "dt"), InvalidArgument),
        (lambda: _validate.rotation(np.diag([1.0, 1.0, -1.0])), NotARotation),
        (lambda: _validate.homogeneous_matrix(2 * np.eye(4)), InvalidConfiguration),
    ]
    for call, error in bad_inputs:
        with pytest.raises(InvalidInput) as info:
            call()
        assert type(info.value) is error


def test_errors_module_exports_what_it_defines() -> None:
    defined = [cls.__name__ for cls in _exception_classes(errors)]
    assert "InvalidInput" in defined and "RobokitError" in defined
    for name in (
        "InvalidInput",
        *(cls.__name__ for cls in BAD_INPUT_ERRORS),
        "RobokitError",
        "FrameNotFound",
    ):
        assert name in robokit.__all__
