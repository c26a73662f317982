"""One entry point for every sampling-based planner of §6.4, and the base class they share.

The motion planning problem of §6.2.2: given q_start, q_goal ∈ C_free, a continuous path
γ ∈ C⁰([0, 1], C_free) with γ(0) = q_start and γ(1) = q_goal. Every planner here returns it as waypoints,
consecutive ones joined by the geodesic of the manifold (``pin.interpolate``), each such edge certified free by
the space's edge check (:mod:`robokit.planning.edges`).

- :func:`plan`  ``plan(robot_or_space, q_start, q_goal, *, planner="rrt_connect", rng=0, time_limit=10.0,
  max_iterations=None, options=None) -> PlanResult``: the planner named ``planner`` (one of :data:`PLANNERS`)
  with its frozen options dataclass; one function per planner with the same signature minus ``planner``
  (:func:`prm`, :func:`lazy_prm`, :func:`visibility_prm`, :func:`rrt`, :func:`rrt_connect`, :func:`rrt_star`),
  the names that :mod:`robokit.textbook.planning` gives its twins.
- :class:`Planner`  the base: ``Planner(space, options)`` then ``solve(q_start, q_goal, *, rng, time_limit,
  max_iterations)``; a subclass names itself and its options (``class PRM(Planner, name="prm",
  options=PRMOptions)``), which registers it (:func:`register` does the same by hand); it writes
  ``_solve(run)`` and builds its result with :meth:`Run.success` or :meth:`Run.failure`.
- :class:`Run`  one call's validated endpoints, random generator and budget (``time_limit`` [s],
  ``max_iterations``), and the one definition of a :class:`~robokit.results.PlanResult`: its time, its
  read-only path, its length (``space.path_length``, the metric of the manifold) and its count of collision
  checks (what ``space.checks`` grew by during the call).

What is validated, once, here: the planner's name (:class:`~robokit.errors.InvalidArgument` listing
:data:`PLANNERS`), the options' type, ``time_limit`` > 0 (InvalidArgument; NaN:
:class:`~robokit.errors.NonFiniteInput`), ``max_iterations`` ≥ 1 or None, ``rng`` (a seed ≥ 0, a numpy
Generator or None) and both endpoints through ``space.check_endpoint`` (DimensionError, NonFiniteInput,
:class:`~robokit.errors.OutsideLimits` naming the joint, :class:`~robokit.errors.ConfigurationInCollision`
naming the pair and the links). A robot whose translation is unbounded (a free-flyer, a planar joint) needs a
:class:`~robokit.planning.space.ConfigurationSpace` with ``bounds``: passing the robot raises InvalidArgument
naming the joint. A budget exhausted is no error: ``success=False``, ``reason`` ``"time limit"`` or
``"iteration limit"``, ``path`` of shape (0, nq), ``length`` inf.
"""

from __future__ import annotations

import importlib
import math
import time
from collections.abc import Sequence
from typing import Any, ClassVar

import numpy as np

from robokit import _validate
from robokit.errors import InvalidArgument
from robokit.planning.space import ConfigurationSpace
from robokit.results import PlanResult
from robokit.robot import Robot

__all__ = [
    "ITERATION_LIMIT",
    "PLANNERS",
    "TIME_LIMIT",
    "Planner",
    "Run",
    "as_space",
    "lazy_prm",
    "plan",
    "planner_class",
    "prm",
    "register",
    "rrt",
    "rrt_connect",
    "rrt_star",
    "visibility_prm",
]

#: The planners :func:`plan` knows, by name (RRT family: :mod:`robokit.planning.tree`; PRM family:
#: :mod:`robokit.planning.roadmap`).
PLANNERS = ("rrt_connect", "rrt", "rrt_star", "prm", "lazy_prm", "visibility_prm")

#: Reasons a run stops without a path because its budget is spent.
TIME_LIMIT = "time limit"
ITERATION_LIMIT = "iteration limit"

#: Modules whose import registers the planners of :data:`PLANNERS`.
_MODULES = ("robokit.planning.roadmap", "robokit.planning.tree")

_CLASSES: dict[str, type[Planner]] = {}

_perf_counter = time.perf_counter


def register(name: str, cls: type[Planner]) -> type[Planner]:
    """Make ``cls`` (a :class:`Planner` subclass) the planner that :func:`plan` runs for ``name``.

    A subclass declared ``class X(Planner, name="x", options=XOptions)`` is registered already; the last
    registration of a name wins (a test may swap in its own planner).

    Raises:
        InvalidArgument: ``name`` is not a non-empty string or ``cls`` is not a Planner subclass.
    """
    if not isinstance(name, str) or not name:
        raise InvalidArgument(f"name: expected a non-empty string, received {name!r}")
    if not (isinstance(cls, type) and issubclass(cls, Planner)):
        raise InvalidArgument(f"cls: expected a subclass of robokit.planning.Planner, received {cls!r}")
    cls.name = name
    _CLASSES[name] = cls
    return cls


def _load() -> None:
    """Import the modules that register the planners (lazily: they import this module)."""
    for module in _MODULES:
        try:
            importlib.import_module(module)
        except ModuleNotFoundError as exc:  # a planner module not written yet
            if exc.name != module:
                raise


def planner_class(name: Any) -> type[Planner]:
    """The :class:`Planner` subclass registered for ``name``.

    Raises:
        InvalidArgument: an unknown name (the message lists the known ones and the closest).
    """
    if name not in _CLASSES:
        _load()
    known = tuple(dict.fromkeys((*PLANNERS, *_CLASSES)))
    name = _validate.choice(name, known, "planner")
    if name not in _CLASSES:
        raise InvalidArgument(f"planner: {name!r} is not available (its module did not register it)")
    return _CLASSES[name]


def as_space(robot_or_space: Any) -> ConfigurationSpace:
    """A :class:`ConfigurationSpace` as given, or one with the defaults (the model's limits, unit weights,
    no margin) for a :class:`~robokit.Robot`.

    Raises:
        InvalidArgument: neither a Robot nor a ConfigurationSpace; a robot with an unbounded translation
            (free-flyer, planar joint): pass a ConfigurationSpace with ``bounds``.
    """
    if isinstance(robot_or_space, ConfigurationSpace):
        return robot_or_space
    if isinstance(robot_or_space, Robot):
        return ConfigurationSpace(robot_or_space)
    raise InvalidArgument(
        "robot_or_space: expected a robokit.Robot or a robokit.planning.ConfigurationSpace, received "
        f"{type(robot_or_space).__module__}.{type(robot_or_space).__name__}"
    )


def _budget(time_limit: Any, max_iterations: Any) -> tuple[float, int | None]:
    limit = _validate.scalar(time_limit, "time_limit [s]", positive=True, finite=False)
    iterations = (
        None if max_iterations is None else _validate.integer(max_iterations, "max_iterations", minimum=1)
    )
    return limit, iterations


class Run:
    """One planner call: validated endpoints, the random generator and the budget, and its result.

    Attributes:
        space: the configuration space.
        planner: the planner's name (the result's ``planner``).
        q_start, q_goal: the validated endpoints ``(nq,)`` (copies, read-only).
        rng: the numpy Generator of every random draw of the call.
        time_limit: wall-clock budget [s] (may be inf). max_iterations: iteration budget or None.
        t0: ``time.perf_counter()`` at the start of the call; checks0: ``space.checks`` then.
    """

    __slots__ = (
        "checks0",
        "deadline",
        "max_iterations",
        "planner",
        "q_goal",
        "q_start",
        "rng",
        "space",
        "t0",
        "time_limit",
    )

    def __init__(
        self,
        space: ConfigurationSpace,
        planner: str,
        q_start: np.ndarray,
        q_goal: np.ndarray,
        *,
        rng: np.random.Generator,
        time_limit: float,
        max_iterations: int | None,
        t0: float | None = None,
    ) -> None:
        self.t0 = _perf_counter() if t0 is None else t0
        self.space, self.planner, self.rng = space, planner, rng
        self.q_start, self.q_goal = q_start, q_goal
        for q in (q_start, q_goal):
            q.setflags(write=False)
        self.time_limit, self.max_iterations = time_limit, max_iterations
        self.deadline = self.t0 + time_limit
        self.checks0 = space.checks

    @classmethod
    def start(
        cls,
        space: ConfigurationSpace,
        planner: str,
        q_start: Any,
        q_goal: Any,
        *,
        rng: Any = 0,
        time_limit: Any = 10.0,
        max_iterations: Any = None,
    ) -> Run:
        """Validate a call (budget, rng, endpoints through ``space.check_endpoint``) and start its clock."""
        t0 = _perf_counter()
        limit, iterations = _budget(time_limit, max_iterations)
        generator = _validate.generator(rng)
        qs = np.array(space.check_endpoint(q_start, "q_start"), dtype=float)
        qg = np.array(space.check_endpoint(q_goal, "q_goal"), dtype=float)
        return cls(space, planner, qs, qg, rng=generator, time_limit=limit, max_iterations=iterations, t0=t0)

    # -- the budget -------------------------------------------------------------------------------------------
    def elapsed(self) -> float:
        """Seconds since the call started."""
        return _perf_counter() - self.t0

    def out_of_time(self) -> bool:
        """The time budget is spent."""
        return _perf_counter() >= self.deadline

    def exhausted(self, iterations: int) -> str:
        """Why the run must stop after ``iterations`` iterations (``"iteration limit"``, ``"time limit"``), or
        ``""`` while budget remains."""
        if self.max_iterations is not None and iterations >= self.max_iterations:
            return ITERATION_LIMIT
        if _perf_counter() >= self.deadline:
            return TIME_LIMIT
        return ""

    @property
    def checks(self) -> int:
        """Collision checks counted by the space since the call started."""
        return int(self.space.checks - self.checks0)

    # -- the result: one definition for every planner --------------------------------------------------------
    def success(
        self,
        path: Sequence[np.ndarray] | np.ndarray,
        *,
        iterations: int,
        nodes: int,
        history: Sequence[tuple[float, float]] = (),
    ) -> PlanResult:
        """The :class:`PlanResult` of a path found: rows from q_start to q_goal (each edge already certified),
        read-only, length along the manifold (``space.path_length``)."""
        waypoints = np.array(path, dtype=float).reshape(-1, self.space.nq)
        waypoints.setflags(write=False)
        return PlanResult(
            success=True,
            path=waypoints,
            length=float(self.space.path_length(waypoints)),
            reason="solved",
            iterations=int(iterations),
            nodes=int(nodes),
            collision_checks=self.checks,
            time_s=self.elapsed(),
            planner=self.planner,
            history=_history(history),
        )

    def failure(
        self,
        reason: str,
        *,
        iterations: int,
        nodes: int,
        history: Sequence[tuple[float, float]] = (),
    ) -> PlanResult:
        """The :class:`PlanResult` of no path: ``path`` (0, nq), ``length`` inf, and ``reason``."""
        empty = np.empty((0, self.space.nq))
        empty.setflags(write=False)
        return PlanResult(
            success=False,
            path=empty,
            length=math.inf,
            reason=str(reason),
            iterations=int(iterations),
            nodes=int(nodes),
            collision_checks=self.checks,
            time_s=self.elapsed(),
            planner=self.planner,
            history=_history(history),
        )


def _history(history: Sequence[tuple[float, float]]) -> tuple[tuple[float, float], ...]:
    return tuple((float(t), float(v)) for t, v in history)


def _options(options: Any, kind: type | None, planner: str) -> Any:
    if kind is None:
        if options is not None:
            raise InvalidArgument(f"options: the planner {planner!r} takes no options, received {options!r}")
        return None
    if options is None:
        return kind()
    if not isinstance(options, kind):
        raise InvalidArgument(
            f"options: the planner {planner!r} takes a {kind.__module__}.{kind.__name__}, received "
            f"{type(options).__module__}.{type(options).__name__}"
        )
    return options


class Planner:
    """The base of every planner: a space, frozen options, and :meth:`solve`.

    A subclass declares its name and its options dataclass in its header, which registers it::

        class PRM(Planner, name="prm", options=PRMOptions):
            def _solve(self, run: Run) -> PlanResult: ...

    and writes :meth:`_solve`, which reads ``run.q_start``, ``run.q_goal``, ``run.rng``, polls
    ``run.exhausted(iterations)`` and returns ``run.success(path, ...)`` or ``run.failure(reason, ...)``.

    Attributes:
        space: the :class:`ConfigurationSpace` (a Robot is given one with the defaults).
        options: the validated options (an instance of the class's ``Options``; its defaults for None).

    Raises (constructor):
        InvalidArgument: ``space`` is neither a Robot nor a ConfigurationSpace, or ``options`` is not the
            planner's options type.
    """

    name: ClassVar[str] = ""
    Options: ClassVar[type | None] = None

    def __init_subclass__(
        cls, *, name: str | None = None, options: type | None = None, **kwargs: Any
    ) -> None:
        super().__init_subclass__(**kwargs)
        if options is not None:
            cls.Options = options
        if name is not None:
            register(name, cls)

    def __init__(self, space: ConfigurationSpace | Robot, options: Any = None) -> None:
        self.space = as_space(space)
        self.options = _options(options, type(self).Options, type(self).name or type(self).__name__)

    def solve(
        self,
        q_start: Any,
        q_goal: Any,
        *,
        rng: Any = 0,
        time_limit: float = 10.0,
        max_iterations: int | None = None,
    ) -> PlanResult:
        """A path from ``q_start`` to ``q_goal`` in C_free, or ``success=False`` with the reason.

        Args:
            q_start, q_goal: configurations ``(nq,)`` in C_free and within the space's bounds.
            rng: seed (int ≥ 0), numpy Generator, or None (fresh entropy) of every random draw.
            time_limit: wall-clock budget [s] (> 0; ``math.inf`` for none).
            max_iterations: budget of the planner's main loop (≥ 1), or None.

        Raises:
            DimensionError, NonFiniteInput, InvalidConfiguration: a malformed endpoint. OutsideLimits: an
            endpoint outside the bounds (names the joint). ConfigurationInCollision: an endpoint in C_obs
            (names the pair). InvalidArgument: a bad budget or rng.
        """
        run = Run.start(
            self.space,
            type(self).name or type(self).__name__,
            q_start,
            q_goal,
            rng=rng,
            time_limit=time_limit,
            max_iterations=max_iterations,
        )
        return self._solve(run)

    def _solve(self, run: Run) -> PlanResult:  # pragma: no cover - every planner writes it
        raise NotImplementedError(f"{type(self).__name__} does not implement _solve")


def plan(
    robot_or_space: Robot | ConfigurationSpace,
    q_start: Any,
    q_goal: Any,
    *,
    planner: str = "rrt_connect",
    rng: Any = 0,
    time_limit: float = 10.0,
    max_iterations: int | None = None,
    options: Any = None,
) -> PlanResult:
    """A collision-free path from ``q_start`` to ``q_goal`` (§6.2.2, §6.4) by the planner named ``planner``.

    Args:
        robot_or_space: a :class:`~robokit.Robot` whose collision model holds the obstacles and pairs (a
            :class:`ConfigurationSpace` with the model's limits is built for it), or a ConfigurationSpace
            (bounds, weights of the metric, margin).
        q_start, q_goal: configurations ``(nq,)`` in C_free, within the bounds.
        planner: one of :data:`PLANNERS`: ``"rrt_connect"`` (default), ``"rrt"``, ``"rrt_star"``, ``"prm"``,
            ``"lazy_prm"``, ``"visibility_prm"``.
        rng: seed (int ≥ 0, default 0), numpy Generator, or None.
        time_limit: wall-clock budget [s] (> 0). max_iterations: budget of the main loop, or None.
        options: the planner's frozen options (``PRMOptions``, ``VisibilityPRMOptions``, the RRT family's);
            None for its defaults.

    Returns:
        :class:`~robokit.results.PlanResult`: ``path`` (k, nq) from q_start to q_goal on success; else
        ``success=False``, ``path`` (0, nq), ``length`` inf and ``reason``.

    Raises:
        InvalidArgument: unknown planner (lists :data:`PLANNERS`), options of another type, time_limit ≤ 0,
            a bad rng or max_iterations, an unbounded translation without bounds. NonFiniteInput: NaN in a
            number or an endpoint. DimensionError: an endpoint of the wrong size. OutsideLimits,
            ConfigurationInCollision: an endpoint outside the bounds or in C_obs (naming the joint or pair).
    """
    cls = planner_class(planner)
    return cls(as_space(robot_or_space), options).solve(
        q_start, q_goal, rng=rng, time_limit=time_limit, max_iterations=max_iterations
    )


def _named(name: str) -> Any:
    def call(
        robot_or_space: Robot | ConfigurationSpace,
        q_start: Any,
        q_goal: Any,
        *,
        rng: Any = 0,
        time_limit: float = 10.0,
        max_iterations: int | None = None,
        options: Any = None,
    ) -> PlanResult:
        return plan(
            robot_or_space,
            q_start,
            q_goal,
            planner=name,
            rng=rng,
            time_limit=time_limit,
            max_iterations=max_iterations,
            options=options,
        )

    call.__name__ = call.__qualname__ = name
    call.__doc__ = (
        f"``plan(robot_or_space, q_start, q_goal, planner={name!r}, ...)``: see :func:`plan` (same arguments, "
        f"same result)."
    )
    return call


prm = _named("prm")
lazy_prm = _named("lazy_prm")
visibility_prm = _named("visibility_prm")
rrt = _named("rrt")
rrt_connect = _named("rrt_connect")
rrt_star = _named("rrt_star")
