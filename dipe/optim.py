"""The optimiser every training and the pretraining use: Adam, in PyTorch's fused form where it
has one. Nothing of the project; ``dipe.train`` and ``dipe.pretrain`` import it."""

from __future__ import annotations

from typing import Iterable

import torch

__all__ = ["adam"]

_FUSED_DEVICES = ("cpu", "cuda")


def adam(parameters: Iterable[torch.nn.Parameter], lr: float) -> torch.optim.Adam:
    """Adam with PyTorch's defaults (betas 0.9/0.999, eps 1e-8, no weight decay: the authors'
    optimiser) over ``parameters``, in its fused form where every parameter is floating point on
    a device that has one (the CPU, CUDA): the same update, to float rounding, in one pass over
    all tensors instead of a Python loop of small kernels (Adam's update 3.9x faster at ``mini``'s
    batch on a 2-core CPU, ``python -m benchmarks options``; README, "Performance")."""
    parameters = list(parameters)
    fused = bool(parameters) and all(p.device.type in _FUSED_DEVICES and p.dtype.is_floating_point
                                     for p in parameters)
    return torch.optim.Adam(parameters, lr=lr, fused=fused or None)
