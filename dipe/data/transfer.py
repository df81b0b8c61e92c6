"""What crosses the DataLoader's worker boundary, and its conversion on the device.

Items and batches hold their images as uint8 (``IMAGE_KEYS``: ``"color"`` list over scales of
(B,F,3,h,w), ``"color_aug"`` (B,F,3,H,W), ``"stereo_color"`` list over scales of (B,3,h,w)): a
quarter of float32's bytes through the workers' shared memory and the host-to-device copy. The
training loop moves a batch with ``batch_to_device``, which copies every tensor and then turns
the images into float32 in [0,1] (``x / 255``) on the device.
"""

from __future__ import annotations

from collections.abc import Mapping
from typing import Any

import torch

__all__ = ["IMAGE_KEYS", "images_to_float", "batch_to_device"]

IMAGE_KEYS = ("color", "color_aug", "stereo_color")


def _to_float(value: Any, key: str) -> Any:
    if isinstance(value, torch.Tensor):
        if value.dtype != torch.uint8:
            raise TypeError(f"images_to_float: {key!r} holds {value.dtype}, expected uint8 images")
        return value.float().div_(255.0)
    if isinstance(value, (list, tuple)):
        return type(value)(_to_float(v, key) for v in value)
    return value


def images_to_float(batch: Mapping[str, Any]) -> dict[str, Any]:
    """A new dict: the uint8 images of ``IMAGE_KEYS`` as float32 in [0,1] (on their device); every
    other entry as it is."""
    return {k: _to_float(v, k) if k in IMAGE_KEYS else v for k, v in batch.items()}


def _move(obj: Any, device: torch.device) -> Any:
    if isinstance(obj, torch.Tensor):
        return obj.to(device, non_blocking=True)
    if isinstance(obj, Mapping):
        return {k: _move(v, device) for k, v in obj.items()}
    if isinstance(obj, (list, tuple)):
        return type(obj)(_move(v, device) for v in obj)
    return obj


def batch_to_device(batch: Any, device: torch.device | str) -> Any:
    """Move every tensor of a (nested) batch to ``device``; a batch dict's images then become
    float32 in [0,1] there (``images_to_float``)."""
    moved = _move(batch, torch.device(device))
    return images_to_float(moved) if isinstance(moved, Mapping) else moved
