"""MuJoCo's side of ``robokit bench contact``: the simulator scenes (free boxes on half-spaces) as MJCF strings.

The benchmark describes a scene as plain data — the free boxes (:class:`Box`: full side lengths, mass,
principal inertia, initial centre and orientation) and the fixed half-spaces (:class:`HalfSpace`, the solid
side n·x ≤ d) — read from robokit's own scene (:mod:`robokit.simulation.scenes`), and :func:`scene_xml`
writes the same scene for MuJoCo: each box a body with a free joint, an explicit ``<inertial>`` (robokit's mass
and inertia, not MuJoCo's from the geometry) and a box geom; each half-space a plane geom whose z axis is n at
d·n. Gravity, the time step and Coulomb's μ are robokit's.

Contact model (stated, since MuJoCo's contacts are soft and robokit's are rigid): ``cone="elliptic"`` (the
exact Coulomb cone ‖λ_T‖ ≤ μ λ_n, the cone robokit's NCP solvers use; ``condim=3``: sliding friction only, no
torsional or rolling friction), μ on every geom (MuJoCo takes the larger of a pair's, so the pair's is μ),
the constraint solver :data:`SOLVER_OPTIONS` (Newton, 100 iterations, tolerance 1e-10), semi-implicit
``Euler`` integration (velocity then position, like robokit's simulator), and the constraint softness
:data:`SOLREF` / :data:`SOLIMP` — a time constant of 2·dt (the stiffest MuJoCo recommends, ``solref`` below
2 × timestep is clamped) and an impedance of 0.99–0.999 over 1 mm, so that a resting stack sinks by a fraction
of a millimetre rather than MuJoCo's default few millimetres.

:mod:`mujoco` is imported at the top: the benchmark imports this module only after
:func:`robokit.bench.peers.adapter` ``("mujoco")`` succeeded, which is how a missing MuJoCo is reported.
"""

from __future__ import annotations

import math
from collections.abc import Sequence
from typing import Any, NamedTuple

import mujoco
import numpy as np

__all__ = ["SOLIMP", "SOLREF", "SOLVER_OPTIONS", "Box", "HalfSpace", "Scene", "scene", "scene_xml", "version"]

#: MuJoCo's constraint solver settings used by every scene (MJCF ``<option>`` attributes).
SOLVER_OPTIONS: dict[str, str] = {
    "integrator": "Euler",
    "cone": "elliptic",
    "solver": "Newton",
    "iterations": "100",
    "tolerance": "1e-10",
}
#: ``solref`` = (time constant as a multiple of dt, damping ratio): 2·dt, critically damped.
SOLREF = (2.0, 1.0)
#: ``solimp`` = (d₀, d_width, width [m], midpoint, power): impedance 0.99 at contact, 0.999 from 1 mm deep.
SOLIMP = (0.99, 0.999, 0.001, 0.5, 2.0)


def version() -> str:
    return str(mujoco.__version__)


class Box(NamedTuple):
    """A free box: full side lengths [m], mass [kg], principal inertia about its centre (its own axes)
    [kg m²], initial centre [m] and orientation (w, x, y, z) in the world."""

    name: str
    size: tuple[float, ...]
    mass: float
    inertia: tuple[float, ...]
    position: tuple[float, ...]
    quaternion: tuple[float, ...]


class HalfSpace(NamedTuple):
    """The fixed solid {x | n·x ≤ d}: unit normal n (world) and offset d [m]."""

    name: str
    normal: tuple[float, ...]
    offset: float


def _numbers(x: Sequence[float]) -> str:
    return " ".join(repr(float(v)) for v in x)


def _z_to(n: np.ndarray) -> tuple[float, float, float, float]:
    """The quaternion (w, x, y, z) of the shortest rotation taking e_z to the unit vector n."""
    c = float(np.clip(n[2], -1.0, 1.0))
    axis = np.cross([0.0, 0.0, 1.0], n)
    s = float(np.linalg.norm(axis))
    if s < 1e-12:
        return (1.0, 0.0, 0.0, 0.0) if c > 0 else (0.0, 1.0, 0.0, 0.0)
    half = 0.5 * math.atan2(s, c)
    a = axis / s * math.sin(half)
    return (math.cos(half), float(a[0]), float(a[1]), float(a[2]))


def scene_xml(
    boxes: Sequence[Box],
    halfspaces: Sequence[HalfSpace],
    *,
    dt: float,
    mu: float,
    gravity: Sequence[float] = (0.0, 0.0, -9.81),
) -> str:
    """The MJCF of the scene (see the module docstring for the contact model and solver settings)."""
    options = " ".join(f'{k}="{v}"' for k, v in SOLVER_OPTIONS.items())
    solref = f"{SOLREF[0] * dt!r} {SOLREF[1]!r}"
    lines = [
        '<mujoco model="robokit_bench_contact">',
        f'  <option timestep="{dt!r}" gravity="{_numbers(gravity)}" {options}/>',
        "  <default>",
        f'    <geom condim="3" friction="{mu!r} 0 0" solref="{solref}" solimp="{_numbers(SOLIMP)}"/>',
        "  </default>",
        "  <worldbody>",
    ]
    for h in halfspaces:
        n = np.asarray(h.normal, dtype=float)
        n = n / np.linalg.norm(n)
        lines.append(
            f'    <geom name="{h.name}" type="plane" size="0 0 1" pos="{_numbers(h.offset * n)}" '
            f'quat="{_numbers(_z_to(n))}"/>'
        )
    for b in boxes:
        lines += [
            f'    <body name="{b.name}" pos="{_numbers(b.position)}" quat="{_numbers(b.quaternion)}">',
            f'      <freejoint name="{b.name}"/>',
            f'      <inertial pos="0 0 0" mass="{b.mass!r}" diaginertia="{_numbers(b.inertia)}"/>',
            f'      <geom name="{b.name}" type="box" size="{_numbers(0.5 * np.asarray(b.size))}"/>',
            "    </body>",
        ]
    lines += ["  </worldbody>", "</mujoco>"]
    return "\n".join(lines)


class Scene:
    """A compiled scene: ``step()`` is one ``mj_step``; ``positions()`` the boxes' centres (n, 3) [m],
    ``velocities()`` their linear velocities (n, 3) [m/s] (world), ``contacts()`` MuJoCo's active contacts."""

    def __init__(self, xml: str, count: int) -> None:
        self.xml = xml
        self.model: Any = mujoco.MjModel.from_xml_string(xml)
        self.data: Any = mujoco.MjData(self.model)
        self.count = count
        mujoco.mj_forward(self.model, self.data)

    def step(self) -> None:
        mujoco.mj_step(self.model, self.data)

    def run(self, steps: int) -> None:
        for _ in range(steps):
            mujoco.mj_step(self.model, self.data)

    def reset(self) -> None:
        mujoco.mj_resetData(self.model, self.data)
        mujoco.mj_forward(self.model, self.data)

    def positions(self) -> np.ndarray:
        return np.array(self.data.qpos, dtype=float).reshape(self.count, 7)[:, :3].copy()

    def velocities(self) -> np.ndarray:
        return np.array(self.data.qvel, dtype=float).reshape(self.count, 6)[:, :3].copy()

    def contacts(self) -> int:
        return int(self.data.ncon)

    @property
    def time(self) -> float:
        return float(self.data.time)


def scene(
    boxes: Sequence[Box],
    halfspaces: Sequence[HalfSpace],
    *,
    dt: float,
    mu: float,
    gravity: Sequence[float] = (0.0, 0.0, -9.81),
) -> Scene:
    """The compiled :class:`Scene` of :func:`scene_xml`, at its initial state."""
    return Scene(scene_xml(boxes, halfspaces, dt=dt, mu=mu, gravity=gravity), len(boxes))
