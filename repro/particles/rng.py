"""Random streams keyed by the task: one xoshiro256++ stream per chunk of agents.

A stream is named by a *key* (a seed plus a tuple of words such as ``("sde", "run")``).  The
key goes into a :class:`numpy.random.SeedSequence` as its spawn key, so every task draws from
its own independent stream and the same key always gives the same numbers.  Agents are split
into chunks of a fixed size (``CHUNK``, independent of the thread count); chunk ``k`` gets the
stream seeded by ``SeedSequence(seed, spawn_key=key + (k,))`` (``repro.particles.xoshiro``:
the generator and its uniform and normal draws, compiled into the kernels).  A compiled kernel
processes each chunk on one thread in a fixed order, so results are identical whatever the
number of threads.  Serial tasks (initial positions, bootstrap draws) use a numpy Generator of
the same key (:meth:`Streams.generator`).
"""

from __future__ import annotations

import hashlib
from dataclasses import dataclass

import numpy as np

from ..errors import ReproInputError, require_count
from .xoshiro import Xoshiro256, seed_state

#: agents per chunk (per stream); fixed so that results never depend on the thread count
CHUNK = 512


def _word(part) -> int:
    """A stable 32-bit integer for one component of a key (ints are kept, strings hashed)."""
    if isinstance(part, (bool, np.bool_)):
        raise ReproInputError(f"stream key parts must be ints or strings; got {part!r}")
    if isinstance(part, (int, np.integer)):
        if int(part) < 0:
            raise ReproInputError(f"stream key integers must be >= 0; got {part}")
        return int(part)
    if isinstance(part, str):
        return int.from_bytes(hashlib.sha256(part.encode()).digest()[:4], "little")
    raise ReproInputError(f"stream key parts must be ints or strings; got {type(part).__name__}")


@dataclass(frozen=True)
class Streams:
    """The random streams of one task: ``Streams(seed, ("hybrid", "brockett"))``."""

    seed: int
    key: tuple = ()

    def __post_init__(self) -> None:
        if isinstance(self.seed, bool) or not isinstance(self.seed, (int, np.integer)) or int(self.seed) < 0:
            raise ReproInputError(f"seed must be an integer >= 0; got {self.seed!r}")
        object.__setattr__(self, "key", tuple(self.key) if isinstance(self.key, (tuple, list)) else (self.key,))
        for part in self.key:
            _word(part)

    @property
    def words(self) -> tuple[int, ...]:
        return tuple(_word(p) for p in self.key)

    def child(self, *parts) -> "Streams":
        """The streams of a sub-task (key extended by ``parts``)."""
        return Streams(self.seed, self.key + tuple(parts))

    def sequence(self, *parts) -> np.random.SeedSequence:
        return np.random.SeedSequence(int(self.seed), spawn_key=self.words + tuple(_word(p) for p in parts))

    def generator(self, *parts) -> np.random.Generator:
        """One Generator for a serial task (initial positions, bootstrap draws ...)."""
        return np.random.Generator(np.random.PCG64(self.sequence(*parts)))

    def chunk_sequences(self, n_agents: int, *parts) -> list[np.random.SeedSequence]:
        """The SeedSequence of every chunk of ``CHUNK`` agents: chunk k has the spawn key key + parts + (k,)."""
        n = require_count("number of agents", n_agents, minimum=1)
        base = self.words + tuple(_word(p) for p in parts)
        return [np.random.SeedSequence(int(self.seed), spawn_key=base + (k,)) for k in range(n_chunks(n))]

    def chunk_states(self, n_agents: int, *parts) -> np.ndarray:
        """The (chunks, 4) uint64 xoshiro256++ states of the kernels, one row per chunk, advanced in place."""
        return np.stack([seed_state(q) for q in self.chunk_sequences(n_agents, *parts)])

    def chunk_generators(self, n_agents: int, *parts) -> list[Xoshiro256]:
        """The chunks' streams as Python handles (``Xoshiro256``: the kernels' draws, from fresh states)."""
        return list(map(Xoshiro256, self.chunk_states(n_agents, *parts)))


def n_chunks(n_agents: int) -> int:
    return (int(n_agents) + CHUNK - 1) // CHUNK


def chunk_bounds(n_agents: int) -> np.ndarray:
    """Start index of every chunk plus the end: chunk k is agents [b[k], b[k+1])."""
    n = int(n_agents)
    return np.minimum(np.arange(n_chunks(n) + 1, dtype=np.int64) * CHUNK, n)


__all__ = ["CHUNK", "Streams", "n_chunks", "chunk_bounds"]
