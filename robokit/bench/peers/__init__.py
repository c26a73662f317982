"""The peers the benchmarks time beside robokit, one adapter module per peer, each found by importing it.

An adapter is a module of this package named after its peer with a trailing underscore (``pink_``, ``mink_``,
``mujoco_``, ``roboticstoolbox_``), so that its name never shadows the peer's own package. It imports its peer
at its top: importing the adapter *is* the test of whether the peer can be used, and nothing else in robokit
imports a peer. :func:`adapter` imports one (raising :class:`PeerUnavailable`, with the install hint, when the
peer is missing); :func:`available` gives the reason as a string, or ``None``. The peers are the ``[peers]``
extra of robokit (``pip install -e ".[peers]"``).

What an adapter offers:

- the IK peers (``pink_``, ``mink_``, ``roboticstoolbox_``): ``make_solver(problem, rng, **options) ->``
  :class:`robokit.bench.ik.Prepared` — the solver of one :class:`robokit.bench.ik.Problem` (target index →
  :class:`robokit.bench.ik.Outcome`), the sentence describing it that goes into the record's note, and its
  forward kinematics' largest error against Pinocchio's. ``pink_`` takes ``qp_solver="daqp" | "proxqp"``.
- the planning peers (``ompl_``, ``pyroboplan_``): ``make_planner(space, ...) ->``
  :class:`robokit.bench.planning.Prepared` — the planner on one scene's ConfigurationSpace
  ((q_start, q_goal, seed) → :class:`robokit.bench.planning.Outcome`) and the sentence describing it.
  pyroboplan is not in the extra (its metadata pins Pinocchio 4.0): :data:`INSTALL_HINTS` gives its command.
- the dynamics peers: ``mujoco_.dynamics(urdf_xml, robot)`` (``mj_inverse`` and ``mj_forward`` as functions of
  (q, v, a) and (q, v, τ)), ``roboticstoolbox_.robot(urdf_tree)`` (whose ``rne`` is timed).

The raw Pinocchio damped-least-squares baseline is :mod:`robokit.bench.peers.dls` (no peer: always there), and
the URDF surgery the peers need (meshes stripped, the chain to a frame, locked joints baked in) is
:mod:`robokit.bench.peers.urdf`.
"""

from __future__ import annotations

import importlib
from types import ModuleType

from robokit.errors import RobokitError

__all__ = [
    "ADAPTERS",
    "INSTALL_HINT",
    "INSTALL_HINTS",
    "PeerUnavailable",
    "adapter",
    "available",
    "distribution",
    "skip_reason",
]

#: How to install every peer (from a checkout of robokit).
INSTALL_HINT = 'pip install -e ".[peers]"'

#: peer → (its adapter module in this package, the distribution that provides it).
ADAPTERS: dict[str, tuple[str, str]] = {
    "pink": ("pink_", "pin-pink"),
    "mink": ("mink_", "mink"),
    "mujoco": ("mujoco_", "mujoco"),
    "roboticstoolbox": ("roboticstoolbox_", "roboticstoolbox-python"),
    "ompl": ("ompl_", "ompl"),
    "pyroboplan": ("pyroboplan_", "pyroboplan"),
}

#: Peers that the ``[peers]`` extra cannot carry, with their own install command: pyroboplan's metadata pins
#: Pinocchio 4.0 (its code runs on 4.1), so it is installed without its dependencies.
INSTALL_HINTS: dict[str, str] = {
    "pyroboplan": f"pip install --no-deps pyroboplan==1.3.1 (its metadata pins Pinocchio 4.0; not in {INSTALL_HINT})",
}


class PeerUnavailable(RobokitError, ImportError):
    """A peer of the benchmarks cannot be used (not installed, or without a part the benchmark needs); the
    message says why and how to install the peers."""


def distribution(peer: str) -> str:
    """The distribution to install for ``peer`` (a key of :data:`ADAPTERS`)."""
    return _entry(peer)[1]


def adapter(peer: str) -> ModuleType:
    """The adapter module of ``peer`` (a key of :data:`ADAPTERS`), imported.

    Raises :class:`PeerUnavailable` when the import fails for want of the peer (or of one of its
    dependencies); an import error inside robokit itself is a bug and propagates as it is."""
    module, dist = _entry(peer)
    try:
        return importlib.import_module(f"{__name__}.{module}")
    except ImportError as exc:
        if isinstance(exc, PeerUnavailable) or (exc.name or "").split(".")[0] == "robokit":
            raise
        raise PeerUnavailable(
            f"{dist} is not importable ({type(exc).__name__}: {exc}); {INSTALL_HINTS.get(peer, INSTALL_HINT)} to compare"
        ) from exc


def available(peer: str) -> str | None:
    """``None`` when ``peer``'s adapter imports, else why not (with the install hint)."""
    try:
        adapter(peer)
    except PeerUnavailable as exc:
        return str(exc)
    return None


def skip_reason(exc: BaseException) -> str:
    """One line saying why a solver or a peer's case was skipped: a :class:`PeerUnavailable`'s own message
    (which carries the install hint), else the exception's type and the first line of its message."""
    text = str(exc) if isinstance(exc, PeerUnavailable) else f"{type(exc).__name__}: {exc}"
    return text.splitlines()[0] if text else type(exc).__name__


def _entry(peer: str) -> tuple[str, str]:
    if peer not in ADAPTERS:
        from robokit.errors import InvalidArgument

        raise InvalidArgument(f"unknown peer {peer!r}; the peers are {sorted(ADAPTERS)}")
    return ADAPTERS[peer]
