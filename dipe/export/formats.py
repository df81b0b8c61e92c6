"""Serialising a module: TorchScript (``torch.jit.trace``) and ONNX (``torch.onnx.export``).

Both take a module whose ``forward`` has one tensor input (B, C, H, W) and keep the batch size B
free; H and W are fixed at the example's.

- TorchScript: ``torch.jit.trace`` on the example, saved with ``torch.jit.save``. The networks have
  no data-dependent control flow, so the trace is the whole computation (the encoder's input-shape
  check becomes a constant of the trace: it is what the tracer warns about, silenced here).
  PyTorch marks ``torch.jit`` deprecated in favour of ``torch.export``; ``torch.jit.load`` reads
  the file in this version (2.13) and in C++ (libtorch).
- ONNX: the ``torch.export``-based exporter (``torch.onnx.export(..., dynamo=True)``), opset
  :data:`ONNX_OPSET` (18) by default, the batch dimension a symbol named ``batch``; the weights
  are stored inside the ``.onnx`` file.
"""

from __future__ import annotations

import io
import logging
import warnings
from typing import Sequence

import torch
import torch.nn as nn

__all__ = ["ONNX_OPSET", "MIN_OPSET", "torchscript_bytes", "onnx_bytes", "exporter_versions"]

ONNX_OPSET = 18
MIN_OPSET = 18  # the torch.export-based exporter's lowest native opset
MAX_BATCH = 4096


def torchscript_bytes(module: nn.Module, example: torch.Tensor) -> bytes:
    """``module`` traced on ``example`` (B,C,H,W) and saved: the bytes of a ``.pt`` file."""
    with warnings.catch_warnings():
        warnings.filterwarnings("ignore", category=torch.jit.TracerWarning)
        warnings.filterwarnings("ignore", message=r".*torch\.jit\.\w+` is deprecated")
        traced = torch.jit.trace(module.eval(), (example,), check_trace=False)
        buffer = io.BytesIO()
        torch.jit.save(traced, buffer)
    return buffer.getvalue()


def onnx_bytes(module: nn.Module, example: torch.Tensor, input_name: str, output_names: Sequence[str],
               opset: int = ONNX_OPSET) -> bytes:
    """``module`` exported to ONNX at ``opset`` with a free batch size: the bytes of a ``.onnx`` file."""
    if opset < MIN_OPSET:
        raise ValueError(f"opset {opset}: the torch.export-based ONNX exporter needs {MIN_OPSET} or later")
    batch = torch.export.Dim("batch", min=1, max=MAX_BATCH)
    # the exporter logs that torchvision's detection ops are unavailable (these networks use none)
    registration = logging.getLogger("torch.onnx._internal.exporter._registration")
    level = registration.level
    registration.setLevel(logging.ERROR)
    try:
        with warnings.catch_warnings():
            warnings.simplefilter("ignore")
            program = torch.onnx.export(module.eval(), (example,), None, input_names=[input_name],
                                        output_names=list(output_names), opset_version=opset,
                                        dynamo=True, dynamic_shapes=({0: batch},), verbose=False)
    finally:
        registration.setLevel(level)
    return program.model_proto.SerializeToString()


def exporter_versions() -> dict[str, str]:
    """The versions that wrote an export (torch, and onnx where installed)."""
    versions = {"torch": torch.__version__}
    try:
        import onnx

        versions["onnx"] = onnx.__version__
    except ImportError:
        pass
    return versions
