"""The compiled step of :class:`~robokit.simulation.Simulator` (``robokit/simulation/_step.cpp``): loading it,
and running the simulator's steps through it.

The step is an accelerator of the Python loop of ``model="ncp"`` (§5.5.1 at the velocity level) with the
solvers ``"pinocchio_pgs"`` (the default: Pinocchio's PGS, its own cone step and stopping rule) and ``"pgs"``
(robokit's :func:`robokit.contact.ncp.pgs`): the same detection on the detector's GeometryData
(:mod:`robokit.contact.detection`: its requests, margin and pair table), the same J_c (R_c by
:func:`robokit._conventions.contact_rotation`), G_c, stabilised free term, solver with its stopping rule and
warm start by position (the simulator's rule: the nearest previous point of the pair within WARM_RADIUS, its
normal within WARM_ANGLE), integration and failure rules — in C++, so that a run costs one call, not one per
step. A Python controller runs the compiled step once per step; a constant τ (or none) runs the whole run in
one call. It is refused when it was built against another Pinocchio than the one imported, or from another
version of ``_step.cpp`` (``API_VERSION``).
"""

from __future__ import annotations

import importlib.util
import struct
import time
from typing import TYPE_CHECKING, Any, NamedTuple

import numpy as np
import pinocchio as pin

from robokit.contact.detection import _Detector, _detector
from robokit.contact.friction import _VERSION as _FRICTION_VERSION
from robokit.errors import InvalidArgument
from robokit.simulation.simulator import (
    BACKENDS,
    ContactPoints,
    SimulationResult,
    SimulatorOptions,
    StepResult,
    _no_contacts,
)

if TYPE_CHECKING:
    from robokit.robot import Robot

__all__ = ["BACKENDS", "COMPILED_STEP", "COVERED", "CompiledStep", "compiled_step", "load_core"]

#: The interface version of robokit/simulation/_step.cpp that this module calls.
_CORE_API = 2

#: The configurations the compiled step runs: model → its solvers.
COVERED: dict[str, tuple[str, ...]] = {"ncp": ("pinocchio_pgs", "pgs")}
#: The core's number of each solver it runs.
_SOLVER_CODES = {"pgs": 0, "pinocchio_pgs": 1}

#: Why the compiled PGS stopped, by the core's number (robokit.contact.ncp's reasons, and the loop's "no
#: contact").
SOLVER_REASONS = ("converged", "max_iterations", "diverged", "no contact", "diverged (non-finite forces)")
_OK, _NOT_CONVERGED, _TOO_FAST, _NONFINITE_VELOCITY, _NONFINITE_STATE, _ERROR = range(6)


def load_core() -> tuple[Any, str]:
    """The compiled step and a sentence on its state; ``None`` when it cannot be used."""
    try:
        from robokit.simulation import _step
    except ImportError as exc:
        if importlib.util.find_spec("robokit.simulation._step") is None:
            return None, (
                "not available: not built (the install found no C++17 compiler, or the build failed); "
                "reinstall robokit with one to build it"
            )
        return None, f"not available: it does not load ({exc}); reinstall robokit to rebuild it"
    if pin.__version__ != _step.PINOCCHIO_VERSION:
        return None, (
            f"not used: built against Pinocchio {_step.PINOCCHIO_VERSION}, Pinocchio {pin.__version__} is "
            "imported; reinstall robokit to rebuild it"
        )
    if getattr(_step, "API_VERSION", None) != _CORE_API:
        return (
            None,
            "not used: built from another robokit/simulation/_step.cpp; reinstall robokit to rebuild it",
        )
    return _step, f"robokit.simulation._step, built against Pinocchio {_step.PINOCCHIO_VERSION}"


CORE: Any
#: Whether the simulator can run its compiled step, as a sentence (``"robokit.simulation._step, built against
#: …"`` when it can, else why not).
COMPILED_STEP: str
CORE, COMPILED_STEP = load_core()


def uncovered(options: SimulatorOptions) -> str | None:
    """Why the compiled step does not run ``options`` (None: it does)."""
    solvers = COVERED.get(options.model)
    if solvers is None:
        return f"the compiled step runs model {', '.join(map(repr, COVERED))}, not {options.model!r}"
    if options.solver not in solvers:
        return (
            f"the compiled step runs the {options.model} solver {', '.join(map(repr, solvers))}, "
            f"not {options.solver!r}"
        )
    return None


def compiled_step(robot: Robot, options: SimulatorOptions) -> CompiledStep | None:
    """The compiled step for ``options.backend``: a :class:`CompiledStep` (``"compiled"``, or ``"auto"`` where it
    is built and covers the configuration), None for the Python loop.

    Raises:
        InvalidArgument: ``backend="compiled"`` where the step is not built or does not cover the configuration.
    """
    if options.backend == "python":
        return None
    why = uncovered(options)
    if why is None and CORE is None:
        why = f"robokit.simulation._step is {COMPILED_STEP}"
    if why is not None:
        if options.backend == "compiled":
            raise InvalidArgument(f"backend='compiled': {why}")
        return None
    return CompiledStep(robot, options)


class Chunk(NamedTuple):
    """What one call of the core returns (see ``_step.run``'s docstring), as arrays."""

    done: int
    status: int
    message: str
    q: np.ndarray  # (done + 1, nq)
    v: np.ndarray  # (done + 1, nv)
    offsets: np.ndarray  # (tried + 1,): step k's contacts are [offsets[k], offsets[k + 1])
    ids: np.ndarray  # (K_total, 2) int64: pair n, point k
    point: np.ndarray
    normal: np.ndarray
    penetration: np.ndarray
    forces: np.ndarray  # (K_total, 3)
    iterations: np.ndarray
    converged: np.ndarray
    complementarity: np.ndarray
    penetration_max: np.ndarray
    time_s: np.ndarray
    solver_reason: np.ndarray
    speed: float


class CompiledStep:
    """The compiled step of one simulator: the core's stepper (the detector's pair table, the options), made
    again when the robot's detector is (a new collision model), and the contact names of each step."""

    def __init__(self, robot: Robot, options: SimulatorOptions) -> None:
        self.robot, self.options = robot, options
        self._det: _Detector | None = None
        self._stepper: Any = None
        self._mu = np.zeros(0)
        self._mu_version = -1
        self._names: dict[bytes, tuple[tuple[str, ...], np.ndarray, np.ndarray, np.ndarray]] = {}

    def _prepare(self) -> _Detector:
        robot, opts = self.robot, self.options
        det = _detector(robot)
        if det is not self._det:
            table = np.column_stack([det.pair, det.sign, det.joint, det.other_joint]).astype(float)
            settings = np.array(
                [
                    opts.dt,
                    opts.tolerance,
                    opts.max_iterations,
                    opts.stabilization,
                    opts.max_speed,
                    float(opts.patches),
                    float(opts.on_failure == "stop"),
                    float(robot.has_normalized_joints),
                    float(_SOLVER_CODES[str(opts.solver)]),
                ]
            )
            self._stepper = CORE.make(robot.model, np.ascontiguousarray(table), settings)
            self._det, self._mu_version, self._names = det, -1, {}
        det.set_margin(opts.margin)
        if det.friction_version != _FRICTION_VERSION[0]:
            det.refresh_friction(robot)
        if self._mu_version != det.friction_version or len(self._mu) != len(det.pairs):
            mu = opts.mu
            self._mu = (
                np.full(len(det.pairs), mu) if mu is not None else np.where(np.isnan(det.mu), 0.0, det.mu)
            )
            self._mu_version = det.friction_version
            self._names = {}  # their μ changed
        return det

    def reset(self) -> None:
        """Forget the warm starts."""
        if self._stepper is not None:
            CORE.reset(self._stepper)

    def call(self, q: np.ndarray, v: np.ndarray, tau: np.ndarray, steps: int) -> tuple[Chunk, _Detector]:
        """Up to ``steps`` steps from (q, v) with τ held (checked arrays)."""
        det = self._prepare()
        robot = self.robot
        out = CORE.run(
            self._stepper,
            robot.model,
            robot.data,
            det.cmodel,
            det.gdata,
            q,
            v,
            tau,
            self._mu,
            steps,
        )
        done, status, message, speed = out[0], out[1], out[2], out[3]
        nq = robot.nq
        states = np.frombuffer(out[4]).reshape(done + 1, -1)
        per_step = np.frombuffer(out[5]).reshape(-1, 7)
        ids = np.frombuffer(out[6], dtype=np.int64).reshape(-1, 2)
        contacts = np.frombuffer(out[7]).reshape(-1, 10)
        offsets = np.zeros(len(per_step) + 1, dtype=np.intp)
        np.cumsum(per_step[:, 0].astype(np.intp), out=offsets[1:])
        chunk = Chunk(
            done,
            status,
            message,
            states[:, :nq],
            states[:, nq:],
            offsets,
            ids,
            contacts[:, 0:3],
            contacts[:, 3:6],
            contacts[:, 6],
            contacts[:, 7:10],
            per_step[:, 1].astype(int),
            per_step[:, 2] != 0.0,
            per_step[:, 3],
            per_step[:, 4],
            per_step[:, 5],
            per_step[:, 6].astype(int),
            float(speed),
        )
        return chunk, det

    # -- the simulator's results ------------------------------------------------------------------------
    def points(self, chunk: Chunk, det: _Detector, k: int) -> ContactPoints:
        """The :class:`~robokit.simulation.ContactPoints` of step k of ``chunk``."""
        a, b = int(chunk.offsets[k]), int(chunk.offsets[k + 1])
        if a == b:
            return _no_contacts()
        names, frame, other, mu = self._labels(det, chunk.ids[a:b].tobytes())
        return ContactPoints(
            names,
            frame,
            other,
            chunk.point[a:b],
            chunk.normal[a:b],
            chunk.penetration[a:b],
            mu,
            chunk.forces[a:b],
        )

    def step(self, t: float, q: np.ndarray, v: np.ndarray, tau: np.ndarray) -> StepResult:
        """One step from (t, q, v) (:meth:`Simulator.step`); the result's t is the time after a good step,
        ``time_s`` the whole call's."""
        start = time.perf_counter()
        det = self._prepare()
        robot = self.robot
        _, status, message, speed, states, per_step, ids, contacts = CORE.run(
            self._stepper, robot.model, robot.data, det.cmodel, det.gdata, q, v, tau, self._mu, 1
        )
        K, it_, conv_, comp, pen, _, why = struct.unpack("7d", per_step)
        points = self._points_of(det, int(K), ids, contacts)
        it, conv = int(it_), conv_ != 0.0
        if status != _OK:
            if status == _ERROR:
                it, conv, comp, pen = 0, False, 0.0, 0.0
            reason = self._failure(status, int(why), it, speed, message, t)
            return StepResult(
                t, q, v, points, it, conv, comp, pen, time.perf_counter() - start, False, reason
            )
        X = np.frombuffer(states)
        nq, nv = robot.nq, robot.nv
        q_next, v_next = X[nq + nv : 2 * nq + nv].copy(), X[2 * nq + nv :].copy()
        t_next = t + self.options.dt
        elapsed = time.perf_counter() - start
        return StepResult(
            t_next, q_next, v_next, points, it, conv, comp, pen, elapsed, True, SOLVER_REASONS[int(why)]
        )

    def _points_of(self, det: _Detector, K: int, ids: bytes, contacts: bytes) -> ContactPoints:
        if K == 0:
            return _no_contacts()
        C = np.frombuffer(contacts).reshape(K, 10)
        names, frame, other, mu = self._labels(det, ids)
        return ContactPoints(names, frame, other, C[:, 0:3], C[:, 3:6], C[:, 6], mu, C[:, 7:10])

    def _labels(
        self, det: _Detector, ids: bytes
    ) -> tuple[tuple[str, ...], np.ndarray, np.ndarray, np.ndarray]:
        """Names, frames, other sides and μ of the contacts ``ids`` (pair n, point k), cached by ``ids``."""
        hit = self._names.get(ids)
        if hit is not None:
            return hit
        pk = np.frombuffer(ids, dtype=np.int64).reshape(-1, 2)
        pair = pk[:, 0].astype(np.intp)
        keys = det.keys
        out = []
        for n, i in pk.tolist():
            row = keys[n]
            while len(row) <= i:
                row.append(f"{det.pairs[n][6]}{len(row)}")
            out.append(row[i])
        labels = (tuple(out), det.frame[pair], det.other[pair], self._mu[pair])
        for arr in labels[1:]:
            arr.flags.writeable = False  # shared by the steps that have the same contacts
        if len(self._names) < 4096:
            self._names[ids] = labels
        return labels

    def _failure(self, status: int, why: int, iterations: int, speed: float, message: str, t: float) -> str:
        """The reason of a failed step at time t (the Python loop's sentences)."""
        opts = self.options
        if status == _NOT_CONVERGED:
            return (
                f"the {opts.model} solver ({opts.solver}) failed at t = {t:.6g} s: "
                f"{SOLVER_REASONS[why]} after {iterations} iterations (tolerance {opts.tolerance:g})"
            )
        if status == _TOO_FAST:
            return f"diverged at t = {t:.6g} s: |v| reached {speed:.3g} > max_speed = {opts.max_speed:g}"
        if status in (_NONFINITE_VELOCITY, _NONFINITE_STATE):
            return f"diverged at t = {t:.6g} s: the state became non-finite"
        return f"the {opts.model} solve failed at t = {t:.6g} s: {message}"

    def run(
        self, t: float, q: np.ndarray, v: np.ndarray, tau: np.ndarray, steps: int
    ) -> tuple[SimulationResult, float]:
        """``steps`` steps from (t, q, v) with τ held, in one call: the :class:`SimulationResult` (as
        :meth:`Simulator.run` makes it) and the time after the last good step. ``time_s[k]``: step k's time in
        the core plus an equal share of the call's Python time (the arrays made here)."""
        start = time.perf_counter()
        opts = self.options
        chunk, det = self.call(q, v, tau, steps)
        done = chunk.done
        for _ in range(done):  # the Python loop's time, added step by step
            t += opts.dt
        if chunk.status == _OK:
            success, reason = True, f"{steps} steps of {opts.dt:g} s"
        else:
            k = len(chunk.iterations) - 1
            reason = self._failure(
                chunk.status,
                int(chunk.solver_reason[k]),
                int(chunk.iterations[k]),
                chunk.speed,
                chunk.message,
                t,
            )
            success = False
        unconverged = done - int(chunk.converged[:done].sum())
        if success and unconverged:
            reason += (
                f"; {unconverged} of {done} solves stopped before the tolerance {opts.tolerance:g} "
                f"(max_iterations = {opts.max_iterations}): their last iterates were used"
            )
        T = done + 1
        points = tuple(self.points(chunk, det, k) for k in range(done))
        forces = tuple(p.forces.reshape(-1) for p in points)
        times = chunk.time_s[:done].copy()
        if done:
            times += max(0.0, time.perf_counter() - start - float(chunk.time_s.sum())) / done
        arrays = [
            np.arange(T) * opts.dt,
            np.ascontiguousarray(chunk.q),
            np.ascontiguousarray(chunk.v),
            np.tile(tau, (T, 1)),
            chunk.iterations[:done].copy(),
            chunk.converged[:done].copy(),
            chunk.complementarity[:done].copy(),
            chunk.penetration_max[:done].copy(),
            times,
        ]
        for arr in arrays:
            arr.flags.writeable = False
        t_arr, q_arr, v_arr, tau_arr, it_arr, cv_arr, comp_arr, pen_arr, time_arr = arrays
        result = SimulationResult(
            t_arr,
            q_arr,
            v_arr,
            tau_arr,
            forces,
            points,
            it_arr,
            cv_arr,
            comp_arr,
            pen_arr,
            time_arr,
            opts.dt,
            opts.model,
            str(opts.solver),
            success,
            reason,
            "compiled",
        )
        return result, t
