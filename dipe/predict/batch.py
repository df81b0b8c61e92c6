"""How many frames go through the network at once, and chunking a frame stream into batches.

``default_batch_size(height, width, device)``, the rule behind ``predict --batch-size``'s default:
a quarter of the memory available now (``MemAvailable`` of ``/proc/meminfo`` on the CPU, the free
memory ``torch.cuda.mem_get_info`` reports on a GPU) divided by ``BYTES_PER_PIXEL`` x the network
input's pixels, between 1 and ``CPU_CAP`` (8) on the CPU or ``GPU_CAP`` (32) on a GPU.
``BYTES_PER_PIXEL`` (1536) is above the peak memory of a ResNet-18 depth network's forward pass
without gradients, measured at 640x192 (~920 bytes per input pixel at batch 1, ~580 at batch 8;
ResNet-50 ~1050 at batch 4). The CPU cap is low because a CPU gains little from larger batches
while the memory and the latency of a batch keep growing.
"""

from __future__ import annotations

import os
from itertools import islice
from typing import Iterable, Iterator, TypeVar

__all__ = ["BYTES_PER_PIXEL", "CPU_CAP", "GPU_CAP", "available_memory", "default_batch_size", "batched"]

BYTES_PER_PIXEL = 1536
CPU_CAP = 8
GPU_CAP = 32
MEMORY_SHARE = 0.25

T = TypeVar("T")


def available_memory(device: str = "cpu") -> int:
    """Bytes free for a batch now: the GPU's free memory for a CUDA ``device``, else the system's
    available memory (``/proc/meminfo``'s ``MemAvailable``; the free pages where it is missing)."""
    if str(device).startswith("cuda"):
        import torch

        free, _ = torch.cuda.mem_get_info(torch.device(device))
        return int(free)
    try:
        with open("/proc/meminfo") as handle:
            for line in handle:
                if line.startswith("MemAvailable:"):
                    return int(line.split()[1]) * 1024
    except OSError:
        pass
    return int(os.sysconf("SC_AVPHYS_PAGES") * os.sysconf("SC_PAGE_SIZE"))


def default_batch_size(height: int, width: int, device: str = "cpu", memory: int | None = None) -> int:
    """The batch size for a ``height`` x ``width`` network input on ``device`` (see the module
    docstring); ``memory``: the available bytes (default: measured now)."""
    memory = available_memory(device) if memory is None else int(memory)
    cap = GPU_CAP if str(device).startswith("cuda") else CPU_CAP
    fits = int(MEMORY_SHARE * memory // (BYTES_PER_PIXEL * height * width))
    return max(1, min(cap, fits))


def batched(items: Iterable[T], size: int) -> Iterator[list[T]]:
    """Consecutive lists of ``size`` items (the last one shorter), in order."""
    if size < 1:
        raise ValueError(f"batch size = {size}: need at least 1")
    iterator = iter(items)
    while chunk := list(islice(iterator, size)):
        yield chunk
