"""Which samples each rank sees: the training order as a pure function of (seed, epoch), sharded
over ranks like ``DistributedSampler``, and the fixed validation subset.

Because the order of epoch ``e`` depends on nothing but ``(seed, e)``, a run resumed from the
checkpoint of epoch ``e - 1`` sees exactly the batches an uninterrupted run sees.
"""

from __future__ import annotations

import hashlib
from typing import Iterator, Sequence

import torch
from torch.utils.data import Sampler

__all__ = ["derived_seed", "epoch_indices", "validation_indices", "IndexSampler"]


def derived_seed(*parts: int | str) -> int:
    """A 63-bit seed mixed from ``parts`` (stable across processes and Python versions)."""
    digest = hashlib.sha256("/".join(map(str, parts)).encode()).digest()
    return int.from_bytes(digest[:8], "little") & ((1 << 63) - 1)


def epoch_indices(num_samples: int, seed: int, epoch: int, rank: int, world_size: int,
                  per_rank: int) -> list[int]:
    """Sample indices rank ``rank`` trains on in ``epoch``, in order.

    The global order is a concatenation of permutations of ``range(num_samples)`` (pass ``p`` is
    seeded from ``(seed, epoch, p)``), cut to ``per_rank * world_size`` entries; rank ``r`` takes
    every ``world_size``-th entry from ``r``. So the shards are disjoint within a pass and together
    are exactly the global order.
    """
    if num_samples <= 0:
        raise ValueError("epoch_indices: the split is empty")
    if not 0 <= rank < world_size:
        raise ValueError(f"rank {rank} is outside a world of {world_size}")
    total = per_rank * world_size
    order: list[int] = []
    p = 0
    while len(order) < total:
        generator = torch.Generator().manual_seed(derived_seed("order", seed, epoch, p))
        order.extend(torch.randperm(num_samples, generator=generator).tolist())
        p += 1
    return order[:total][rank::world_size]


def validation_indices(num_samples: int, fraction: float, max_samples: int | None) -> list[int]:
    """A fixed, evenly spread subset of the validation split: ``n = round(fraction * N)`` samples
    (at least 1, at most ``max_samples``), sample ``i`` being ``floor(i * N / n)`` — every
    ``1/fraction``-th sample, like the paper's 432 of 4,424."""
    if num_samples <= 0:
        raise ValueError("the validation split is empty")
    n = max(1, round(fraction * num_samples))
    if max_samples is not None:
        n = min(n, max_samples)
    n = min(n, num_samples)
    return [i * num_samples // n for i in range(n)]


class IndexSampler(Sampler[int]):
    """Yields a fixed list of indices (one rank's share of one epoch)."""

    def __init__(self, indices: Sequence[int]):
        self.indices = list(indices)

    def __iter__(self) -> Iterator[int]:
        return iter(self.indices)

    def __len__(self) -> int:
        return len(self.indices)
