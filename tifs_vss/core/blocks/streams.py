"""The random streams of the blocks (docs/architecture.md: ``numpy.random.default_rng([seed, block_id])``).

A single run draws from one stream per block. A vectorized ensemble draws (N, ...) from that one stream, so its
members are N realizations of one seed. An ensemble of given member seeds (:class:`MemberSeeds`) draws each
member's row from its own stream ``[seed_i, block_id]``: member i draws exactly what the single run of seed_i
draws, so a Monte Carlo of seeds can be flown vectorized, seed for seed.
"""

from __future__ import annotations

from collections.abc import Sequence
from dataclasses import dataclass
from typing import Any

import numpy as np


@dataclass(frozen=True)
class MemberSeeds:
    """The scenario seed of each ensemble member, for the stream of block ``block_id``."""

    seeds: tuple[int, ...]
    block_id: int

    def __post_init__(self):
        if not self.seeds:
            raise ValueError("member seeds: at least one seed")


class MemberStreams:
    """One generator per member; a draw of shape (N, ...) takes row i from member i's stream."""

    def __init__(self, member_seeds: MemberSeeds):
        self.generators = [np.random.default_rng([int(s), member_seeds.block_id]) for s in member_seeds.seeds]

    def standard_normal(self, size: int | Sequence[int]) -> np.ndarray:
        shape = (int(size),) if np.ndim(size) == 0 else tuple(int(n) for n in size)
        if not shape or shape[0] != len(self.generators):
            raise ValueError(f"a draw of shape {shape} for {len(self.generators)} member streams")
        return np.stack([g.standard_normal(shape[1:]) for g in self.generators])


def generator(seed: Any) -> Any:
    """The stream of ``seed``: :class:`MemberStreams` for :class:`MemberSeeds`, else ``default_rng(seed)``."""
    return MemberStreams(seed) if isinstance(seed, MemberSeeds) else np.random.default_rng(seed)


def block_seed(seed: int, block_id: int, member_seeds: Sequence[int] | None = None) -> Any:
    """What a block is seeded with: ``[seed, block_id]``, or the members' own seeds when given."""
    if member_seeds:
        return MemberSeeds(tuple(int(s) for s in member_seeds), int(block_id))
    return [seed, block_id]
