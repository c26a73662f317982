"""Crocoddyl's side of ``robokit bench control``, run in its own Python: the optimal-control peer
[Mastalli et al. 2020].

Crocoddyl 3.2.1 from PyPI is built against Pinocchio 4.0 and is binary-incompatible with the Pinocchio 4.1 of
robokit's environment (beside pin 4.1 it segfaults in ``solve`` on its arm example and converges to a wrong
cost on its double pendulum), so it is never imported here. It lives in a virtual environment of its own
(``make peers-control``: ``.venv-crocoddyl`` with ``pin==4.0.0``, ``crocoddyl==3.2.1``, numpy), and this
adapter runs :mod:`robokit.bench.peers.crocoddyl_runner` there in a subprocess, passing the problems as data
(``ShootingProblem.describe()``: URDF, frames, weights, horizon, dt, x₀, initial guess) as JSON on stdin and
reading back cost, iterations, times and the trajectory.

Unlike the other adapters, importing this module does not test the peer (it imports no peer): the test is
:func:`available` / :func:`environment`, which find the interpreter — the environment variable
:data:`ENV_VAR`, else ``<checkout>/.venv-crocoddyl/bin/python`` — and check in a subprocess that it imports
crocoddyl and a Pinocchio 4.0; a missing or unusable environment raises
:class:`~robokit.bench.peers.PeerUnavailable` whose message says to run ``make peers-control``.
"""

from __future__ import annotations

import functools
import json
import os
import subprocess
import sys
from collections.abc import Mapping, Sequence
from dataclasses import dataclass
from pathlib import Path
from typing import Any

from robokit.bench.peers import PeerUnavailable
from robokit.errors import RobokitError

__all__ = [
    "ENV_VAR",
    "INSTALL_HINT",
    "PINOCCHIO_SERIES",
    "RUNNER",
    "SOLVERS",
    "Environment",
    "PeerFailed",
    "available",
    "default_python",
    "environment",
    "find_python",
    "request",
    "solve",
    "version",
]

#: The environment variable naming the Python of Crocoddyl's environment.
ENV_VAR = "ROBOKIT_CROCODDYL_PYTHON"
#: How to create that environment (from a checkout of robokit).
INSTALL_HINT = "run `make peers-control` (a .venv-crocoddyl with pin==4.0.0 and crocoddyl==3.2.1)"
#: The Pinocchio series Crocoddyl 3.2.1's wheels are built against.
PINOCCHIO_SERIES = "4.0"
#: The script run in Crocoddyl's environment.
RUNNER = Path(__file__).with_name("crocoddyl_runner.py")
#: The solver names the runner knows (Crocoddyl's SolverFDDP, SolverBoxFDDP, SolverDDP, SolverBoxDDP).
SOLVERS = ("fddp", "box_fddp", "ddp", "box_ddp")

#: Seconds allowed for the interpreter check (the first import of crocoddyl reads large shared libraries).
CHECK_TIMEOUT_S = 120.0


class PeerFailed(RobokitError, RuntimeError):
    """Crocoddyl's environment was found but the runner failed: it crashed, timed out or wrote no results."""


@dataclass(frozen=True)
class Environment:
    """The Python of Crocoddyl's environment and the versions it imports."""

    python: str
    crocoddyl: str
    pinocchio: str
    numpy: str


def default_python() -> Path:
    """``<checkout>/.venv-crocoddyl/bin/python`` (``Scripts/python.exe`` on Windows), the checkout being the
    folder above the ``robokit`` package."""
    root = Path(__file__).resolve().parents[3]
    sub = ("Scripts", "python.exe") if os.name == "nt" else ("bin", "python")
    return root.joinpath(".venv-crocoddyl", *sub)


def find_python(env: Mapping[str, str] | None = None) -> str:
    """The interpreter of Crocoddyl's environment: ``$ROBOKIT_CROCODDYL_PYTHON`` if set, else
    :func:`default_python`. Raises :class:`PeerUnavailable` (with the install hint) when it is not there."""
    env = os.environ if env is None else env
    given = env.get(ENV_VAR, "").strip()
    if given:
        if not (os.path.isfile(given) and os.access(given, os.X_OK)):
            raise PeerUnavailable(f"crocoddyl: {ENV_VAR}={given!r} is not an executable file; {INSTALL_HINT}")
        return given
    path = default_python()
    if not path.is_file():
        raise PeerUnavailable(
            f"crocoddyl: no Crocoddyl environment ({path} not found, {ENV_VAR} not set); {INSTALL_HINT} to compare"
        )
    return str(path)


def _child_env() -> dict[str, str]:
    """The subprocess's environment: robokit's Python paths removed, one thread for OpenMP and BLAS."""
    env = {
        k: v
        for k, v in os.environ.items()
        if k not in ("PYTHONPATH", "PYTHONHOME", "PYTHONSTARTUP", "VIRTUAL_ENV")
    }
    env.update(OMP_NUM_THREADS="1", OPENBLAS_NUM_THREADS="1", MKL_NUM_THREADS="1", PYTHONNOUSERSITE="1")
    return env


_CHECK = (
    "import json, numpy, pinocchio, crocoddyl; "
    "print(json.dumps({'crocoddyl': crocoddyl.__version__, 'pinocchio': pinocchio.__version__, "
    "'numpy': numpy.__version__}))"
)


@functools.lru_cache(maxsize=8)
def _check(python: str) -> Environment:
    try:
        proc = subprocess.run(
            [python, "-c", _CHECK], capture_output=True, text=True, timeout=CHECK_TIMEOUT_S, env=_child_env()
        )
    except (OSError, subprocess.TimeoutExpired) as exc:
        raise PeerUnavailable(
            f"crocoddyl: {python} cannot be run ({type(exc).__name__}: {exc}); {INSTALL_HINT}"
        ) from exc
    if proc.returncode != 0:
        last = (proc.stderr.strip().splitlines() or [f"exit status {proc.returncode}"])[-1]
        raise PeerUnavailable(
            f"crocoddyl: {python} cannot import crocoddyl and pinocchio ({last}); {INSTALL_HINT}"
        )
    try:
        versions = json.loads(proc.stdout.strip().splitlines()[-1])
    except (ValueError, IndexError) as exc:
        raise PeerUnavailable(
            f"crocoddyl: {python} wrote no versions ({proc.stdout!r}); {INSTALL_HINT}"
        ) from exc
    found = Environment(
        python, str(versions["crocoddyl"]), str(versions["pinocchio"]), str(versions["numpy"])
    )
    if found.pinocchio.split(".")[:2] != PINOCCHIO_SERIES.split("."):
        raise PeerUnavailable(
            f"crocoddyl: {python} has crocoddyl {found.crocoddyl} beside pinocchio {found.pinocchio}; Crocoddyl's "
            f"wheels need pinocchio {PINOCCHIO_SERIES}.x (they are binary-incompatible with 4.1); {INSTALL_HINT}"
        )
    return found


def environment(python: str | None = None) -> Environment:
    """Crocoddyl's environment, checked (once per interpreter) in a subprocess: it imports numpy, pinocchio
    and crocoddyl, and its Pinocchio is a 4.0. Raises :class:`PeerUnavailable` saying why not."""
    return _check(python or find_python())


def available(python: str | None = None) -> str | None:
    """``None`` when Crocoddyl's environment can be used, else why not (with the install hint)."""
    try:
        environment(python)
    except PeerUnavailable as exc:
        return str(exc)
    return None


def version(python: str | None = None) -> str:
    """Crocoddyl's version in its environment (raises :class:`PeerUnavailable` when there is none)."""
    return environment(python).crocoddyl


def request(
    problems: Sequence[Mapping[str, Any]],
    *,
    solver: str = "fddp",
    max_iterations: int = 200,
    repeats: int = 5,
    threshold: float = 1e-9,
    nthreads: int = 1,
) -> dict[str, Any]:
    """The runner's request document: the problems as data and the solve options (see
    :mod:`robokit.bench.peers.crocoddyl_runner`). A problem may carry its own ``"solver"``."""
    from robokit import _validate

    solver = _validate.choice(solver, SOLVERS, "solver")
    for i, p in enumerate(problems):
        if "solver" in p:
            _validate.choice(p["solver"], SOLVERS, f"problems[{i}].solver")
    return {
        "problems": [dict(p) for p in problems],
        "solver": solver,
        "max_iterations": _validate.integer(max_iterations, "max_iterations", minimum=1),
        "repeats": _validate.integer(repeats, "repeats", minimum=1),
        "threshold": _validate.scalar(threshold, "threshold", positive=True),
        "nthreads": _validate.integer(nthreads, "nthreads", minimum=1),
    }


def solve(
    problems: Sequence[Mapping[str, Any]],
    *,
    solver: str = "fddp",
    max_iterations: int = 200,
    repeats: int = 5,
    threshold: float = 1e-9,
    nthreads: int = 1,
    timeout: float = 600.0,
    python: str | None = None,
    package_dirs: Sequence[str] = (),
) -> list[dict[str, Any]]:
    """Solve ``problems`` (each a ``ShootingProblem.describe()`` dict) with Crocoddyl in its environment.

    Returns one dict per problem, in order: ``{name, solver, final_cost, iterations, converged, stop,
    feasibility, median_s, times, xs, us, nthreads, crocoddyl, pinocchio, ...}`` (``xs`` (T+1) × nx and ``us``
    T × nu as lists; the first solve's; ``times`` of ``repeats`` solves, a fresh solver each), or ``{name,
    error}`` for a problem the runner could not build or solve. Raises :class:`PeerUnavailable` when there is no
    usable environment, :class:`PeerFailed` when the runner crashes, exceeds ``timeout`` [s] or writes no
    results. ``package_dirs``: folders where relative URDF paths are looked up."""
    doc = request(
        problems,
        solver=solver,
        max_iterations=max_iterations,
        repeats=repeats,
        threshold=threshold,
        nthreads=nthreads,
    )
    env = environment(python)
    cmd = [env.python, str(RUNNER)]
    for d in package_dirs:
        cmd += ["--package-dir", str(d)]
    try:
        proc = subprocess.run(
            cmd, input=json.dumps(doc), capture_output=True, text=True, timeout=timeout, env=_child_env()
        )
    except subprocess.TimeoutExpired as exc:
        raise PeerFailed(f"crocoddyl runner: no answer within {timeout:g} s") from exc
    except OSError as exc:
        raise PeerFailed(f"crocoddyl runner: cannot run {env.python} ({exc})") from exc
    if proc.returncode != 0:
        tail = "\n".join(proc.stderr.strip().splitlines()[-5:]) or f"exit status {proc.returncode}"
        raise PeerFailed(f"crocoddyl runner failed (exit status {proc.returncode}): {tail}")
    try:
        out = json.loads(proc.stdout)
        results = out["results"]
    except (ValueError, KeyError, TypeError) as exc:
        raise PeerFailed(f"crocoddyl runner wrote no results ({type(exc).__name__}: {exc})") from exc
    if not isinstance(results, list) or len(results) != len(doc["problems"]):
        raise PeerFailed(f"crocoddyl runner: {len(doc['problems'])} problems sent, results {results!r:.200}")
    return [dict(r) for r in results]


if __name__ == "__main__":  # pragma: no cover - a manual check: python -m robokit.bench.peers.crocoddyl_
    reason = available()
    print(reason or f"Crocoddyl environment: {environment()}")
    sys.exit(1 if reason else 0)
