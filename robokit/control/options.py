"""The options of the optimal control solvers (§8): one frozen dataclass for the whole DDP family, defined in
:mod:`robokit._conventions` because the textbook iLQR reads the same options."""

from robokit._conventions import SolverOptions

__all__ = ["SolverOptions"]
