"""Frames read once: the network-size images a dataset has decoded and resized, kept in memory.

A training of the ``mini`` profile reads each of its training frames about twice (72 steps of 8
samples over 456 samples, three frames each, neighbours shared) and its 40 validation samples
once per epoch; decoding the PNG and resizing it to the network is most of a sample's cost. The
cache keeps the result of exactly that work (``read`` + crop + size check + ``resize_image``, BGR,
before anything that depends on the sample's draws: flip, jitter, pyramid), so a cached item is
bit-identical to one read from disk.

It fills first come and never evicts: with the uniform random order of training, keeping the
first frames is as good as any replacement policy, and costs no bookkeeping. Once the budget is
spent, further frames are read from disk each time.

It lives in the process that reads: with ``data.num_workers: 0`` (``mini``) the training process
for the whole run; with workers, each worker for one epoch (the training loop builds a DataLoader
per epoch), and the budget is shared out among them (``build_dataset``).
"""

from __future__ import annotations

from pathlib import Path

import numpy as np

__all__ = ["FrameCache"]


class FrameCache:
    """Path -> ((h,w,3) uint8 frame at network size, (W0,H0) on-disk size), up to
    ``budget_bytes`` of image data (0: off). Entries are read-only (``writeable = False``)."""

    def __init__(self, budget_bytes: int) -> None:
        if budget_bytes < 0:
            raise ValueError(f"FrameCache: budget_bytes must be >= 0, got {budget_bytes}")
        self.budget_bytes = int(budget_bytes)
        self.nbytes = 0
        self.hits = 0
        self.misses = 0
        self._frames: dict[Path, tuple[np.ndarray, tuple[int, int]]] = {}

    def __len__(self) -> int:
        return len(self._frames)

    def get(self, path: Path) -> tuple[np.ndarray, tuple[int, int]] | None:
        """The cached frame and on-disk size of ``path``, or None (counted as a miss)."""
        entry = self._frames.get(path)
        if entry is None:
            self.misses += 1
        else:
            self.hits += 1
        return entry

    def put(self, path: Path, frame: np.ndarray, size: tuple[int, int]) -> None:
        """Keep ``frame`` (a private copy, made read-only) if the budget has room for it."""
        if path in self._frames or self.nbytes + frame.nbytes > self.budget_bytes:
            return
        kept = np.array(frame, copy=True)
        kept.flags.writeable = False
        self._frames[path] = (kept, (int(size[0]), int(size[1])))
        self.nbytes += kept.nbytes
