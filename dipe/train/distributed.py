"""Process-group plumbing for ``torchrun``: which rank this process is, on which device, and the
few collective operations the trainer needs (barrier, agreement on a flag, a parameter checksum).

Without ``torchrun`` (``WORLD_SIZE`` unset or 1) everything here is a no-op on one process.
Backend: NCCL when CUDA is available, gloo on the CPU.
"""

from __future__ import annotations

import os
from dataclasses import dataclass
from typing import Iterable

import torch
import torch.distributed as dist

__all__ = ["DistContext", "init_distributed", "cpu_threads"]


@dataclass
class DistContext:
    rank: int
    world_size: int
    local_rank: int
    local_world_size: int
    device: torch.device
    owns_group: bool = False  # this process created the group and destroys it at the end

    @property
    def is_main(self) -> bool:
        return self.rank == 0

    @property
    def distributed(self) -> bool:
        return self.world_size > 1

    def barrier(self) -> None:
        if self.distributed:
            dist.barrier()

    def all_true(self, flag: bool) -> bool:
        """True on every rank when ``flag`` is true on every rank."""
        if not self.distributed:
            return bool(flag)
        value = torch.tensor([1.0 if flag else 0.0], device=self._comm_device())
        dist.all_reduce(value, op=dist.ReduceOp.MIN)
        return bool(value.item() > 0.5)

    def same_on_all_ranks(self, tensors: Iterable[torch.Tensor]) -> bool:
        """Whether a float64 checksum of ``tensors`` agrees on all ranks (DDP keeps replicas equal)."""
        total = sum(float(t.detach().double().sum()) for t in tensors)
        if not self.distributed:
            return True
        value = torch.tensor([total, -total], dtype=torch.float64, device=self._comm_device())
        dist.all_reduce(value, op=dist.ReduceOp.MAX)
        return abs(value[0].item() + value[1].item()) <= 1e-9 * max(1.0, abs(total))

    def gather_checksums(self, tensors: Iterable[torch.Tensor]) -> list[float]:
        """The float64 sum of ``tensors`` on every rank, in rank order (one entry without DDP)."""
        total = torch.tensor([sum(float(t.detach().double().sum()) for t in tensors)],
                             dtype=torch.float64, device=self._comm_device())
        if not self.distributed:
            return [float(total.item())]
        gathered = [torch.zeros_like(total) for _ in range(self.world_size)]
        dist.all_gather(gathered, total)
        return [float(t.item()) for t in gathered]

    def _comm_device(self) -> torch.device:
        return self.device if self.device.type == "cuda" else torch.device("cpu")

    def close(self) -> None:
        if self.owns_group and dist.is_initialized():
            dist.destroy_process_group()
            self.owns_group = False


def cpu_threads(local_world_size: int = 1) -> int:
    """Intra-op threads for one of ``local_world_size`` processes on this machine's usable cores."""
    try:
        cores = len(os.sched_getaffinity(0))
    except AttributeError:  # not Linux
        cores = os.cpu_count() or 1
    return max(1, cores // max(1, local_world_size))


def init_distributed() -> DistContext:
    """Join the ``torchrun`` process group if there is one; pick this rank's device."""
    world_size = int(os.environ.get("WORLD_SIZE", "1"))
    rank = int(os.environ.get("RANK", "0"))
    local_rank = int(os.environ.get("LOCAL_RANK", "0"))
    local_world_size = int(os.environ.get("LOCAL_WORLD_SIZE", str(world_size)))
    cuda = torch.cuda.is_available()
    device = torch.device(f"cuda:{local_rank}" if cuda else "cpu")
    if cuda:
        torch.cuda.set_device(device)
    owns = False
    if world_size > 1 and not dist.is_initialized():
        dist.init_process_group(backend="nccl" if cuda else "gloo")
        owns = True
    return DistContext(rank=rank, world_size=world_size, local_rank=local_rank,
                       local_world_size=local_world_size, device=device, owns_group=owns)
