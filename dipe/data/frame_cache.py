"""Frames read once: the network-size pyramids a dataset has built from its frames, kept in memory.

A training of the ``mini`` profile reads each of its training frames about four times (144 steps
of 4 samples over 456 samples, three frames each, neighbours shared), half of them mirrored,
and its 40 validation samples once per validation; decoding the PNG, resizing it to the network
and resizing it again for every level of the pyramid is most of a sample's cost. The cache keeps
the result of exactly that work per (frame, mirrored or not): ``read`` + crop + size check +
``resize_image`` + BGR -> RGB + mirror + ``build_pyramid``, before anything that depends on the
sample's other draw, the colour jitter. So a cached item is bit-identical to one read from disk.

It fills first come and never evicts: with the uniform random order of training, keeping the
first frames is as good as any replacement policy, and costs no bookkeeping. Once the budget is
spent, further frames are built from disk each time.

It lives in the process that reads: with ``data.num_workers: 0`` (``mini``) the training process
for the whole run; with workers, each worker for one epoch (the training loop builds a DataLoader
per epoch), and the budget is shared out among them (``build_dataset``).
"""

from __future__ import annotations

from typing import Hashable, Sequence

import numpy as np

__all__ = ["FrameCache"]


class FrameCache:
    """Key (a frame's path and whether it is mirrored) -> (pyramid: tuple of uint8 arrays, one
    per scale, (W0,H0) on-disk size), up to ``budget_bytes`` of image data (0: off). Entries are
    read-only (``writeable = False``)."""

    def __init__(self, budget_bytes: int) -> None:
        if budget_bytes < 0:
            raise ValueError(f"FrameCache: budget_bytes must be >= 0, got {budget_bytes}")
        self.budget_bytes = int(budget_bytes)
        self.nbytes = 0
        self.hits = 0
        self.misses = 0
        self._entries: dict[Hashable, tuple[tuple[np.ndarray, ...], tuple[int, int]]] = {}

    def __len__(self) -> int:
        return len(self._entries)

    def get(self, key: Hashable) -> tuple[tuple[np.ndarray, ...], tuple[int, int]] | None:
        """The cached pyramid and on-disk size under ``key``, or None (counted as a miss)."""
        entry = self._entries.get(key)
        if entry is None:
            self.misses += 1
        else:
            self.hits += 1
        return entry

    def peek(self, key: Hashable) -> tuple[tuple[np.ndarray, ...], tuple[int, int]] | None:
        """``get`` without counting a hit or a miss."""
        return self._entries.get(key)

    def put(self, key: Hashable, pyramid: Sequence[np.ndarray], size: tuple[int, int]) -> None:
        """Keep ``pyramid`` (private copies, made read-only) if the budget has room for all of it."""
        nbytes = sum(level.nbytes for level in pyramid)
        if key in self._entries or self.nbytes + nbytes > self.budget_bytes:
            return
        kept = tuple(np.array(level, copy=True) for level in pyramid)
        for level in kept:
            level.flags.writeable = False
        self._entries[key] = (kept, (int(size[0]), int(size[1])))
        self.nbytes += nbytes
