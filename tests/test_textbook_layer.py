"""The textbook layer imports nothing from the fast path (issue 11 §3, rule 2 of the contributor notes), and its
modules use the fast modules' names: what both need lives in robokit._validate, robokit._conventions or robokit.results."""

from __future__ import annotations

import ast
import importlib
import inspect
import types
from pathlib import Path

import numpy as np
import pytest

from robokit.errors import InvalidArgument

ROOT = Path(__file__).resolve().parents[1]
TEXTBOOK = sorted((ROOT / "robokit" / "textbook").glob("*.py"))
#: What a textbook module may import from robokit (besides robokit.textbook itself).
ALLOWED = {
    "robokit",
    "robokit._validate",
    "robokit._conventions",
    "robokit.errors",
    "robokit.results",
    "robokit.robot",
}


def _robokit_imports(path: Path) -> list[tuple[int, str]]:
    found = []
    for node in ast.walk(ast.parse(path.read_text(encoding="utf-8"))):
        if isinstance(node, ast.ImportFrom) and node.module and node.level == 0:
            names = [node.module] if node.module != "robokit" else [f"robokit.{a.name}" for a in node.names]
            found += [(node.lineno, n) for n in names]
        elif isinstance(node, ast.Import):
            found += [(node.lineno, a.name) for a in node.names]
    return [(line, name) for line, name in found if name == "robokit" or name.startswith("robokit.")]


@pytest.mark.parametrize("path", TEXTBOOK, ids=[p.name for p in TEXTBOOK])
def test_the_textbook_imports_nothing_from_the_fast_path(path: Path) -> None:
    bad = [
        f"line {line}: {name}"
        for line, name in _robokit_imports(path)
        if name not in ALLOWED and not name.startswith("robokit.textbook")
    ]
    assert not bad, f"{path.name} imports from the fast path: {bad}"


@pytest.mark.parametrize(
    "chapter", ["spatial", "kinematics", "dynamics", "collision", "contact", "planning", "control"]
)
def test_the_shared_conventions_are_one_object_in_both_layers(chapter: str) -> None:
    """A name that both layers export and that is not a function of the layer (a constant, a result type, a
    convention) is the same object in both: defined once."""
    fast = importlib.import_module(f"robokit.{chapter}")
    textbook = importlib.import_module(f"robokit.textbook.{chapter}")
    for name in sorted(set(fast.__all__) & set(textbook.__all__)):
        a, b = getattr(fast, name), getattr(textbook, name)
        if not callable(a) or isinstance(a, type):
            assert a is b, (
                f"robokit.{chapter}.{name} and robokit.textbook.{chapter}.{name} are two definitions"
            )


RAGGED = [[0.0, 0.0, 1.0], [1.0, 0.0]]


@pytest.mark.parametrize(
    "call",
    [
        lambda tb, robot: tb.ik.residual(robot, robot.q0, RAGGED, "ee"),
        lambda tb, robot: tb.ik.solve(robot, RAGGED, "ee"),
        lambda tb, robot: tb.collision.closest_point_on_simplex(RAGGED),
        lambda tb, robot: tb.collision.naive_pairs(RAGGED, RAGGED),
        lambda tb, robot: tb.spatial.act(np.eye(4), RAGGED),
        lambda tb, robot: tb.kinematics.frame_placement(robot, [[0.0], [0.0, 1.0]], "ee"),
        lambda tb, robot: tb.dynamics.gravity(robot, ["0", "0", "0"]),
    ],
    ids=[
        "ik.residual",
        "ik.solve",
        "closest_point_on_simplex",
        "naive_pairs",
        "act",
        "frame_placement",
        "gravity",
    ],
)
def test_rows_of_unequal_lengths_and_strings_are_typed_errors(call) -> None:  # type: ignore[no-untyped-def]
    """What numpy cannot read as an array of real numbers is an InvalidArgument, not numpy's bare ValueError."""
    from conftest import cached_robot

    names = ("spatial", "kinematics", "dynamics", "collision", "ik")
    tb = types.SimpleNamespace(**{n: importlib.import_module(f"robokit.textbook.{n}") for n in names})
    with pytest.raises(InvalidArgument, match="real numbers"):
        call(tb, cached_robot("planar_3r"))


def _parameters(fn: object) -> list[tuple[str, object, object]]:
    return [(p.name, p.kind, p.default) for p in inspect.signature(fn).parameters.values()]  # type: ignore[arg-type]


@pytest.mark.parametrize("chapter", ["spatial", "kinematics", "dynamics", "collision", "ik"])
def test_a_function_of_both_layers_is_called_the_same_way(chapter: str) -> None:
    """Same name, same parameters (names, kinds, defaults; only the types of the results differ: pin.SE3 in
    the fast path, 4×4 arrays in the textbook). ``ik.solve`` takes its tuning numbers as an ``IKOptions`` in
    the fast path and as keywords in the textbook: there only the positional part is compared."""
    fast = importlib.import_module(f"robokit.{chapter}")
    textbook = importlib.import_module(f"robokit.textbook.{chapter}")
    shared = [
        n for n in sorted(set(fast.__all__) & set(textbook.__all__)) if inspect.isfunction(getattr(fast, n))
    ]
    assert shared or chapter == "collision"  # collision shares its result type only
    for name in shared:
        a, b = _parameters(getattr(fast, name)), _parameters(getattr(textbook, name))
        if chapter == "ik":
            positional = (inspect.Parameter.POSITIONAL_ONLY, inspect.Parameter.POSITIONAL_OR_KEYWORD)
            a, b = ([p for p in params if p[1] in positional] for params in (a, b))
        assert a == b, f"{chapter}.{name}: fast {a} ≠ textbook {b}"
