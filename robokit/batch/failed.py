"""A failed item of a sweep: the error of one call, kept in the results in place of its value."""

from __future__ import annotations

from collections.abc import Iterable
from dataclasses import dataclass
from typing import Any

__all__ = ["Failed", "failures", "succeeded"]


@dataclass(frozen=True)
class Failed:
    """Item ``index`` raised: ``type`` is the exception's class name, ``message`` its text, ``traceback`` where it
    was raised (on the worker). It is falsy, so ``[r for r in results if r]`` keeps the values (unless a value
    is falsy itself: :func:`succeeded` tests the type)."""

    index: int
    type: str
    message: str
    traceback: str = ""

    def __bool__(self) -> bool:
        return False

    def __str__(self) -> str:
        return f"{self.type}: {self.message}"


def failures(results: Iterable[Any]) -> list[Failed]:
    """The :class:`Failed` entries of ``results``, in order."""
    return [r for r in results if isinstance(r, Failed)]


def succeeded(results: Iterable[Any]) -> list[Any]:
    """The results that are not :class:`Failed`, in order (what the calls returned)."""
    return [r for r in results if not isinstance(r, Failed)]
