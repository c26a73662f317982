"""The URDF check that :func:`robokit.load` runs before Pinocchio builds a model.

Pinocchio reads URDF with urdfdom, which forgives too much. An ``<inertial>``, ``<visual>`` or ``<collision>``
element with a number that does not parse (``<mass value="abc"/>``, ``<box size="1 1"/>``) is dropped, the
reason printed on stderr, and the model is built anyway: a massless link, a missing geometry. A malformed
joint gives only "does not contain a valid URDF model", with the reason again on stderr alone, and links that
no joint connects to the root are left out without a word.

:func:`check_urdf` reads the file with expat (the standard library's XML parser; 3 ms for the Panda, 10–20 ms
for Talos, a few per cent of loading either) and checks what urdfdom would let through or leave unexplained:

- every number that urdfdom reads, in the format it accepts (spaces before a number but not after it, no
  ``nan``/``inf``/hex, finite): mass, the six inertia entries, origin ``xyz``/``rpy``, axis, limits, dynamics,
  mimic, calibration, safety controller, geometry sizes, mesh scale, colours; masses and sizes ≥ 0;
- the elements urdfdom requires where it would drop their parent silently (an inertial's ``<mass>`` and
  ``<inertia>``, a visual's ``<geometry>`` of a known shape, a mesh's ``filename``, a limit's effort and
  velocity);
- joint types among the six of URDF, a non-zero axis for the moving ones, lower ≤ upper;
- the tree: link and joint names unique, every joint's parent and child links defined, no link the child of
  two joints, exactly one root, every link reachable from it.

Each problem is reported with the file, the line and the element (``link 'base' > inertial > mass``).
:func:`captured_stderr` catches what urdfdom prints while Pinocchio builds the model, so that the errors the
check does not foresee are raised too, with urdfdom's own words.
"""

from __future__ import annotations

import contextlib
import math
import os
import re
import sys
import tempfile
from collections.abc import Iterator
from dataclasses import dataclass, field
from xml.parsers import expat

from robokit.errors import ModelLoadError

__all__ = ["JOINT_TYPES", "captured_stderr", "check_urdf", "urdf_errors"]

#: The joint types of the URDF specification (urdfdom refuses any other).
JOINT_TYPES = ("revolute", "continuous", "prismatic", "fixed", "floating", "planar")
#: Joint types whose ``<axis>`` is used (for ``planar``, the normal of the plane).
_AXIS_JOINTS = ("revolute", "continuous", "prismatic", "planar")
#: The geometry shapes urdfdom knows; any other makes it drop the visual or collision.
_SHAPES = ("box", "cylinder", "sphere", "mesh")
_INERTIA = ("ixx", "ixy", "ixz", "iyy", "iyz", "izz")
#: A number as urdfdom reads it (C++ ``istream >> double`` to the end of the string): optional spaces before
#: it, none after, ASCII decimal notation only.
_NUMBER = re.compile(r"[ \t\n\r\f\v]*[+-]?(?:[0-9]+\.?[0-9]*|\.[0-9]+)(?:[eE][+-]?[0-9]+)?")
#: How many problems a ModelLoadError lists.
MAX_REPORTED = 8


@dataclass(slots=True)
class _Element:
    tag: str
    attrib: dict[str, str]
    line: int
    children: list[_Element] = field(default_factory=list)

    def find(self, tag: str) -> _Element | None:
        return next((c for c in self.children if c.tag == tag), None)

    def findall(self, tag: str) -> list[_Element]:
        return [c for c in self.children if c.tag == tag]


def _parse(path: str) -> _Element:
    """The XML tree of the file, each element with its line; raises ModelLoadError for malformed XML."""
    stack: list[_Element] = []
    roots: list[_Element] = []
    parser = expat.ParserCreate()

    def start(tag: str, attrib: dict[str, str]) -> None:
        element = _Element(tag, attrib, parser.CurrentLineNumber)
        (stack[-1].children if stack else roots).append(element)
        stack.append(element)

    def end(tag: str) -> None:
        stack.pop()

    parser.StartElementHandler = start
    parser.EndElementHandler = end
    try:
        with open(path, "rb") as f:
            parser.ParseFile(f)
    except expat.ExpatError as exc:
        raise ModelLoadError(f"{path}: not well-formed XML: {exc}") from exc
    except OSError as exc:
        raise ModelLoadError(f"{path}: cannot be read: {exc}") from exc
    return roots[0]


class _Checker:
    def __init__(self, path: str) -> None:
        self.path = path
        self.problems: list[str] = []

    def report(self, element: _Element, where: str, message: str) -> None:
        self.problems.append(f"line {element.line}: {where}: {message}")

    # -- numbers ------------------------------------------------------------------------------------------
    def number(
        self, element: _Element, where: str, attr: str, *, required: bool = False, nonnegative: bool = False
    ) -> float | None:
        text = element.attrib.get(attr)
        if text is None:
            if required:
                self.report(element, where, f"missing attribute {attr}")
            return None
        if not _NUMBER.fullmatch(text) or not math.isfinite(value := float(text)):
            self.report(element, where, f"{attr}={text!r} is not a finite number")
            return None
        if nonnegative and value < 0.0:
            self.report(element, where, f"{attr}={text!r} is negative")
        return value

    def numbers(
        self,
        element: _Element,
        where: str,
        attr: str,
        size: int,
        *,
        required: bool = False,
        nonnegative: bool = False,
    ) -> list[float] | None:
        text = element.attrib.get(attr)
        if text is None:
            if required:
                self.report(element, where, f"missing attribute {attr}")
            return None
        pieces = [p for p in text.split(" ") if p]  # urdfdom splits on spaces only
        if len(pieces) != size:
            self.report(element, where, f"{attr}={text!r} has {len(pieces)} numbers, expected {size}")
            return None
        bad = [p for p in pieces if not _NUMBER.fullmatch(p) or not math.isfinite(float(p))]
        if bad:
            self.report(element, where, f"{attr}={text!r}: {bad[0]!r} is not a finite number")
            return None
        values = [float(p) for p in pieces]
        if nonnegative and min(values) < 0.0:
            self.report(element, where, f"{attr}={text!r} has a negative entry")
        return values

    def origin(self, parent: _Element, where: str) -> None:
        origin = parent.find("origin")
        if origin is not None:
            for attr in ("xyz", "rpy"):
                self.numbers(origin, f"{where} > origin", attr, 3)

    # -- links --------------------------------------------------------------------------------------------
    def link(self, link: _Element, name: str) -> None:
        where = f"link {name!r}"
        inertials = link.findall("inertial")
        if len(inertials) > 1:
            self.report(inertials[1], where, "more than one <inertial> (urdfdom reads the first only)")
        if inertials:
            self.inertial(inertials[0], f"{where} > inertial")
        for kind in ("visual", "collision"):
            for element in link.findall(kind):
                self.shape(element, f"{where} > {kind}", kind)

    def inertial(self, inertial: _Element, where: str) -> None:
        consequence = " (urdfdom would drop the <inertial>: a massless link)"
        self.origin(inertial, where)
        mass = inertial.find("mass")
        if mass is None:
            self.report(inertial, where, "no <mass value=...> element" + consequence)
        else:
            self.number(mass, f"{where} > mass", "value", required=True, nonnegative=True)
        inertia = inertial.find("inertia")
        if inertia is None:
            self.report(inertial, where, "no <inertia ixx=... izz=...> element" + consequence)
        else:
            for attr in _INERTIA:
                self.number(inertia, f"{where} > inertia", attr, required=True)

    def shape(self, element: _Element, where: str, kind: str) -> None:
        self.origin(element, where)
        geometry = element.find("geometry")
        if geometry is None or not geometry.children:
            self.report(element, where, f"no <geometry> with a shape (urdfdom would drop the <{kind}>)")
        else:
            shape = geometry.children[0]  # urdfdom reads the first child
            at = f"{where} > geometry > {shape.tag}"
            if shape.tag == "box":
                self.numbers(shape, at, "size", 3, required=True, nonnegative=True)
            elif shape.tag == "sphere":
                self.number(shape, at, "radius", required=True, nonnegative=True)
            elif shape.tag == "cylinder":
                self.number(shape, at, "radius", required=True, nonnegative=True)
                self.number(shape, at, "length", required=True, nonnegative=True)
            elif shape.tag == "mesh":
                if not shape.attrib.get("filename"):
                    self.report(shape, at, "missing attribute filename")
                self.numbers(shape, at, "scale", 3)
            else:
                self.report(
                    shape,
                    f"{where} > geometry",
                    f"unknown shape <{shape.tag}> (URDF knows {', '.join(_SHAPES)}; urdfdom would drop the "
                    f"<{kind}>)",
                )
        for material in element.findall("material"):
            self.material(material, f"{where} > material")

    def material(self, material: _Element, where: str) -> None:
        color = material.find("color")
        if color is not None:
            self.numbers(color, f"{where} > color", "rgba", 4, required=True)

    # -- joints -------------------------------------------------------------------------------------------
    def joint(self, joint: _Element, name: str) -> tuple[str | None, str | None]:
        """Checks the joint's own elements; returns its (parent, child) link names (None when missing)."""
        where = f"joint {name!r}"
        kind = joint.attrib.get("type")
        if kind is None:
            self.report(joint, where, f"missing attribute type (one of {', '.join(JOINT_TYPES)})")
        elif kind not in JOINT_TYPES:
            self.report(joint, where, f"unknown type {kind!r} (URDF joint types: {', '.join(JOINT_TYPES)})")
        self.origin(joint, where)
        axis = joint.find("axis")
        if axis is not None:
            xyz = self.numbers(axis, f"{where} > axis", "xyz", 3)
            if xyz is not None and kind in _AXIS_JOINTS and not any(xyz):
                self.report(axis, f"{where} > axis", "xyz is the zero vector: the joint would not move")
        limit = joint.find("limit")
        if limit is None and kind in ("revolute", "prismatic"):
            self.report(joint, where, f"a {kind} joint needs <limit effort=... velocity=...>")
        if limit is not None:
            at = f"{where} > limit"
            lower, upper = self.number(limit, at, "lower"), self.number(limit, at, "upper")
            self.number(limit, at, "effort", required=True)
            self.number(limit, at, "velocity", required=True)
            if lower is not None and upper is not None and lower > upper:
                self.report(limit, at, f"lower={lower:g} > upper={upper:g}")
        for tag, attrs in (
            ("dynamics", ("damping", "friction")),
            ("mimic", ("multiplier", "offset")),
            ("calibration", ("rising", "falling")),
            ("safety_controller", ("soft_lower_limit", "soft_upper_limit", "k_position", "k_velocity")),
        ):
            element = joint.find(tag)
            if element is not None:
                for attr in attrs:
                    self.number(element, f"{where} > {tag}", attr)
        ends = []
        for end in ("parent", "child"):
            element = joint.find(end)
            link = element.attrib.get("link") if element is not None else None
            if not link:
                self.report(joint, where, f"no <{end} link=...>")
            ends.append(link)
        return ends[0], ends[1]

    # -- the whole file -----------------------------------------------------------------------------------
    def robot(self, root: _Element) -> None:
        if root.tag != "robot":
            self.report(root, f"<{root.tag}>", "the root element of a URDF must be <robot>")
            return
        if not root.attrib.get("name"):
            self.report(root, "robot", "missing attribute name")
        links: dict[str, _Element] = {}
        for link in root.findall("link"):
            name = link.attrib.get("name")
            if not name:
                self.report(link, "link", "missing attribute name")
                continue
            if name in links:
                self.report(
                    link, f"link {name!r}", f"duplicate link name (first defined line {links[name].line})"
                )
                continue
            links[name] = link
            self.link(link, name)
        for material in root.findall("material"):
            self.material(material, f"material {material.attrib.get('name', '')!r}")
        if not links:
            self.report(root, "robot", "no <link> element")
            return
        joints: dict[str, _Element] = {}
        tree = True  # False once a joint cannot be placed in the tree (the root and cycle checks then skip)
        parent_of: dict[str, str] = {}  # child link -> joint name
        children: dict[str, list[str]] = {}  # parent link -> child links
        for joint in root.findall("joint"):
            name = joint.attrib.get("name")
            if not name:
                self.report(joint, "joint", "missing attribute name")
                tree = False
                continue
            if name in joints:
                self.report(
                    joint, f"joint {name!r}", f"duplicate joint name (first defined line {joints[name].line})"
                )
                tree = False
                continue
            joints[name] = joint
            parent, child = self.joint(joint, name)
            for end, end_link in (("parent", parent), ("child", child)):
                if end_link and end_link not in links:
                    self.report(joint, f"joint {name!r} > {end}", f"link {end_link!r} is not defined")
            if parent is None or child is None or parent not in links or child not in links:
                tree = False
                continue
            if child in parent_of:
                self.report(
                    joint,
                    f"joint {name!r} > child",
                    f"link {child!r} is already the child of joint {parent_of[child]!r}",
                )
                tree = False
                continue
            parent_of[child] = name
            children.setdefault(parent, []).append(child)
        if not tree:
            return
        roots = [name for name in links if name not in parent_of]
        if len(roots) != 1:
            found = (
                f"{len(roots)} ({', '.join(map(repr, roots))})" if roots else "none: the joints form a cycle"
            )
            self.report(
                root, "robot", f"expected exactly one root link (a link no joint has as child), found {found}"
            )
            return
        reached, todo = set(roots), list(roots)
        while todo:
            for child in children.get(todo.pop(), ()):
                if child not in reached:
                    reached.add(child)
                    todo.append(child)
        unreached = [name for name in links if name not in reached]
        if unreached:
            self.report(
                links[unreached[0]],
                f"link {unreached[0]!r}",
                f"not connected to the root link {roots[0]!r}: the joints among {unreached} form a cycle",
            )


def urdf_errors(path: str | os.PathLike[str]) -> list[str]:
    """Every problem :func:`check_urdf` would raise for, as ``"line N: element: problem"`` strings."""
    checker = _Checker(os.fspath(path))
    checker.robot(_parse(checker.path))
    return checker.problems


def check_urdf(path: str | os.PathLike[str]) -> None:
    """Raise :class:`ModelLoadError` naming the file, the line and the element of each problem of a URDF.

    Raises:
        ModelLoadError: malformed XML, or the problems listed in the module docstring.
    """
    path = os.fspath(path)
    problems = urdf_errors(path)
    if problems:
        shown = "; ".join(problems[:MAX_REPORTED])
        more = f"; and {len(problems) - MAX_REPORTED} more" if len(problems) > MAX_REPORTED else ""
        count = "1 problem" if len(problems) == 1 else f"{len(problems)} problems"
        raise ModelLoadError(f"{path}: malformed URDF, {count}: {shown}{more}")


@contextlib.contextmanager
def captured_stderr() -> Iterator[list[str]]:
    """Capture what C++ code prints on the process's stderr (file descriptor 2) inside the block.

    On exit the list holds urdfdom's error messages (the text after ``Error:``); the rest of the output is
    written back to stderr. Where fd 2 cannot be redirected (no stderr) nothing is captured.
    """
    errors: list[str] = []
    try:
        sys.stderr.flush()
        saved = os.dup(2)
    except (OSError, ValueError, AttributeError):
        yield errors
        return
    with tempfile.TemporaryFile() as tmp:
        os.dup2(tmp.fileno(), 2)
        try:
            yield errors
        finally:
            os.dup2(saved, 2)
            os.close(saved)
            tmp.seek(0)
            text = tmp.read().decode(errors="replace")
            rest = []
            for line in text.splitlines():
                stripped = line.strip()
                if stripped.startswith("Error:"):
                    errors.append(stripped[len("Error:") :].strip())
                elif stripped.startswith("at line ") and errors:
                    continue  # urdfdom's source location of the error above
                elif stripped:
                    rest.append(line)
            if rest:
                print("\n".join(rest), file=sys.stderr)
