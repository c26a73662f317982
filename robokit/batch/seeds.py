"""One random stream per item: ``np.random.SeedSequence(rng).spawn(n)[i]`` for item i, wherever it runs.

A child of ``SeedSequence.spawn`` is the parent's entropy with the spawn key extended by the child's number, so a
worker computes item i's stream from (entropy, spawn key, i) alone, without the caller making the n children or
sending them. The streams therefore do not depend on the engine, the chunking or the number of workers.
"""

from __future__ import annotations

from dataclasses import dataclass
from typing import Any

import numpy as np

from robokit import _validate
from robokit.errors import InvalidArgument

__all__ = ["ItemSeeds"]


@dataclass(frozen=True)
class ItemSeeds:
    """The root of a sweep's streams: item i gets ``generator(i)`` = ``default_rng(root.spawn(n)[i])``, computed
    from the fields below alone.

    Attributes:
        entropy: the root's entropy (an int, or a tuple of ints).
        spawn_key: the root's spawn key.
        pool_size: the root's pool size.
        first: the number of children the root had spawned before (the items' streams come after them).
    """

    entropy: Any
    spawn_key: tuple[int, ...]
    pool_size: int
    first: int

    @classmethod
    def of(cls, rng: Any) -> ItemSeeds:
        """The streams of ``n`` items from ``rng``: a seed (int ≥ 0), a ``np.random.SeedSequence`` (the children it
        would spawn next: ``rng.spawn(n)``), a numpy Generator (its bit generator's SeedSequence, so that
        ``default_rng(5)`` gives the streams of ``5``) or None (fresh entropy). The object given is not advanced:
        the same ``rng`` gives the same streams again, which is what resuming a stored sweep needs.

        Raises:
            InvalidArgument: anything else, a negative seed.
        """
        if isinstance(rng, np.random.Generator):
            seq = rng.bit_generator.seed_seq
            if not isinstance(seq, np.random.SeedSequence):
                raise InvalidArgument("rng: this Generator has no SeedSequence to spawn from; pass a seed")
            rng = seq
        if isinstance(rng, np.random.SeedSequence):
            return cls(rng.entropy, tuple(rng.spawn_key), rng.pool_size, rng.n_children_spawned)
        seed = _validate.rng(rng, "rng (a seed, a SeedSequence, a Generator or None)")
        assert not isinstance(seed, np.random.Generator)  # taken above
        root = np.random.SeedSequence(seed)
        return cls(root.entropy, (), root.pool_size, 0)

    def sequence(self, i: int) -> np.random.SeedSequence:
        """Item i's ``SeedSequence``."""
        return np.random.SeedSequence(
            self.entropy, spawn_key=(*self.spawn_key, self.first + i), pool_size=self.pool_size
        )

    def generator(self, i: int) -> np.random.Generator:
        """Item i's Generator (PCG64, as ``np.random.default_rng``)."""
        return np.random.default_rng(self.sequence(i))
