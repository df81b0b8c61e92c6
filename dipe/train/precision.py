"""The networks' arithmetic: float32, or bfloat16 autocast over the depth and pose networks only.

``train.precision: bf16`` runs each network's forward pass (and so its backward pass) under
``torch.autocast(dtype=torch.bfloat16)`` and hands its outputs back as float32, so that the
warping, the photometric errors, the outlier band's mean and standard deviation, the losses and
the optimiser (whose parameters and Adam moments stay float32) never see bfloat16.
``train.channels_last`` keeps the networks' weights and inputs in NHWC order (oneDNN's and
cuDNN's fast layout for bfloat16 convolutions). With the defaults (fp32, contiguous) every call is
the network's own, untouched.
"""

from __future__ import annotations

from dataclasses import dataclass
from typing import Any

import torch
from torch import nn

from dipe import kernels

__all__ = ["NetworkPrecision", "to_float32", "native_bf16", "precision_notice"]


def to_float32(obj: Any) -> Any:
    """``obj`` (a tensor, or lists, tuples and dicts of them) with floating tensors as float32."""
    if isinstance(obj, torch.Tensor):
        return obj.float() if obj.is_floating_point() and obj.dtype != torch.float32 else obj
    if isinstance(obj, dict):
        return {k: to_float32(v) for k, v in obj.items()}
    if isinstance(obj, (list, tuple)):
        return type(obj)(to_float32(v) for v in obj)
    return obj


@dataclass(frozen=True)
class NetworkPrecision:
    """How a network is run: ``precision`` "fp32" | "bf16", ``channels_last``."""

    precision: str = "fp32"
    channels_last: bool = False

    @property
    def plain(self) -> bool:
        return self.precision == "fp32" and not self.channels_last

    def prepare(self, net: nn.Module) -> nn.Module:
        """``net`` in this memory format (in place; returned)."""
        return net.to(memory_format=torch.channels_last) if self.channels_last else net

    def run(self, net: nn.Module, images: torch.Tensor) -> Any:
        """``net(images)`` (images (B,C,H,W)) under this precision; floating outputs float32."""
        if self.plain:
            return net(images)
        if self.channels_last:
            images = images.contiguous(memory_format=torch.channels_last)
        if self.precision == "bf16":
            with torch.autocast(device_type=images.device.type, dtype=torch.bfloat16):
                return to_float32(net(images))
        return net(images)

    def wrap(self, net: nn.Module | None) -> Any:
        """A callable that runs ``net`` as :meth:`run` does, with ``net``'s attributes (for
        ``dipe.nets.predict_poses``); ``net`` itself when the precision is plain."""
        if net is None or self.plain:
            return net
        return _Running(net, self)


class _Running:
    def __init__(self, net: nn.Module, precision: NetworkPrecision):
        self._net, self._precision = net, precision

    def __call__(self, images: torch.Tensor) -> Any:
        return self._precision.run(self._net, images)

    def __getattr__(self, name: str) -> Any:
        return getattr(self._net, name)


def native_bf16(device: torch.device) -> bool:
    """Whether ``device`` computes bfloat16 natively: CUDA with bf16 support, or a CPU with
    AVX512-BF16 or AMX-BF16 whose kernels are not pinned to AVX2 (``dipe.kernels``)."""
    if device.type == "cuda":
        return bool(torch.cuda.is_bf16_supported())
    if device.type != "cpu":
        return False
    flags = kernels._cpu_flags() or set()
    has = bool({"avx512_bf16", "amx_bf16"} & flags)
    return has and kernels.torch_capability() not in ("AVX2", "DEFAULT")


def precision_notice(precision: NetworkPrecision, device: torch.device) -> str | None:
    """One line for the start of a bf16 run on a device that only emulates it; None otherwise."""
    if precision.precision != "bf16" or native_bf16(device):
        return None
    if device.type == "cpu" and {"avx512_bf16", "amx_bf16"} & (kernels._cpu_flags() or set()):
        return ("train.precision bf16 with the CPU kernels pinned to AVX2: bfloat16 is emulated "
                "and slower than fp32; set DIPE_KERNELS=native to use this CPU's AVX512-BF16/AMX")
    return (f"train.precision bf16 on a {device.type.upper()} without native bfloat16: emulated, "
            "slower than fp32 (the run goes on in bf16 as asked)")
