"""Loading a depth network for prediction from any checkpoint this project or the authors wrote.

``load_predictor(path)`` accepts

- this project's checkpoint file (``runs/<profile>/<variant>/checkpoints/last.pt`` or ``best.pt``),
  or a run folder / its ``checkpoints/`` folder (``last.pt`` is used): the networks are rebuilt
  from the ``config.method`` stored in the checkpoint, at the ``config.train`` resolution;
- a folder in the authors' released (Monodepth2) layout, ``encoder.pth`` + ``depth.pth``
  (``dipe.nets.load_authors_checkpoint``), at the resolution stored in ``encoder.pth``.

Scale: stereo- and depth-supervised networks predict metric depth; a monocular one only relative
depth (an unknown scale per video). Stereo models trained with Monodepth2's 0.1 baseline (the
authors' and this project's ``method.stereo_baseline: monodepth2``) predict metres after a factor
of 5.4 (KITTI's 0.54 m baseline / 0.1), the factor the evaluation applies
(``dipe.nets.units.depth_scale_factor``); it is applied and recorded, so a prediction in metres is
the depth the tables score.
"""

from __future__ import annotations

import dataclasses
from dataclasses import dataclass, field
from pathlib import Path
from typing import Any, Sequence

import numpy as np
import torch
import torch.nn.functional as F

from dipe.errors import DipeInputError
from dipe.io import file_sha256

__all__ = ["Predictor", "load_predictor", "resolve_checkpoint", "prepare_batch", "depth_at_sizes"]


class CheckpointError(DipeInputError):
    """A checkpoint path that is not a checkpoint this project can read."""


@dataclass
class Predictor:
    """A depth network ready to predict: ``height`` x ``width`` its input, ``depth_factor`` what
    its depth is multiplied by, ``scale`` "metric" or "relative", ``info`` where it came from."""

    depth_net: torch.nn.Module
    height: int
    width: int
    device: torch.device
    scale: str
    depth_factor: float = 1.0
    info: dict[str, Any] = field(default_factory=dict)

    @torch.no_grad()
    def depth(self, images: Sequence[np.ndarray]) -> list[np.ndarray]:
        """Depth (H0,W0) float32 of each (H0,W0,3) uint8 RGB image, at the image's own size; the
        images go through the network as one batch (callers chunk: ``dipe.predict.batch``).

        Each image is resized to the network input as in training (``prepare_batch``); the
        predicted disparity (1/depth) is resized back bilinearly and inverted (``depth_at_sizes``).
        """
        if not len(images):
            return []
        batch = prepare_batch(images, self.height, self.width).to(self.device)
        depth = self.depth_net.predict_depth(batch).float()  # (B,1,h,w)
        return depth_at_sizes(depth, [np.asarray(image).shape[:2] for image in images], self.depth_factor)

    def metadata(self) -> dict[str, Any]:
        return {**self.info, "scale": self.scale, "depth_factor": self.depth_factor,
                "network_input": {"height": self.height, "width": self.width}}


def prepare_batch(images: Sequence[np.ndarray], height: int, width: int) -> torch.Tensor:
    """(H0,W0,3) uint8 RGB images of any sizes -> (B,3,height,width) float32 in [0,1], each resized
    as in training (``dipe.data.prepare_image``: Pillow's Lanczos)."""
    from dipe.data import prepare_image

    return torch.cat([prepare_image(np.asarray(image), height, width) for image in images])


def depth_at_sizes(depth: torch.Tensor, sizes: Sequence[tuple[int, int]], factor: float = 1.0) -> list[np.ndarray]:
    """Network-size depth (B,1,h,w) -> ``factor`` x depth (H0,W0) float32 per image, ``sizes`` the
    (H0,W0) of each: the disparity (1/depth) is resized bilinearly and inverted."""
    if depth.dim() != 4 or depth.shape[1] != 1 or depth.shape[0] != len(sizes):
        raise ValueError(f"depth_at_sizes: depth {tuple(depth.shape)} for {len(sizes)} image(s); "
                         "expected (B,1,h,w) with B the image count")
    out = []
    for k, size in enumerate(sizes):
        disp = F.interpolate(1.0 / depth[k:k + 1].float(), size=tuple(size), mode="bilinear",
                             align_corners=False)
        out.append((factor / disp[0, 0]).cpu().numpy().astype(np.float32))
    return out


def resolve_checkpoint(path: str | Path) -> tuple[str, Path]:
    """("ours", file) or ("authors", folder) for a checkpoint file, run folder or authors' folder."""
    path = Path(path)
    if path.is_file():
        return "ours", path
    if path.is_dir():
        if (path / "encoder.pth").is_file() and (path / "depth.pth").is_file():
            return "authors", path
        for candidate in (path / "last.pt", path / "checkpoints" / "last.pt"):
            if candidate.is_file():
                return "ours", candidate
        raise CheckpointError(
            f"{path}: no checkpoint here (looked for last.pt, checkpoints/last.pt, and the authors' "
            "encoder.pth + depth.pth); " + _HOW_TO_GET_ONE)
    raise CheckpointError(f"{path}: no such checkpoint file or folder; " + _HOW_TO_GET_ONE)


_HOW_TO_GET_ONE = ("train one with `./run.sh dvc repro train@dipe` (minutes on the mini profile; "
                   "it writes runs/mini/dipe/checkpoints/last.pt), or download the authors' released "
                   "models (linked from https://github.com/HalleyJiang/DiPE, \"Evaluation\") and pass "
                   "the unpacked folder that holds encoder.pth and depth.pth")


def _method(config: dict, path: Path) -> Any:
    from dipe.config import MethodConfig

    method = dict(config.get("method") or {})
    names = {f.name for f in dataclasses.fields(MethodConfig)}
    unknown = sorted(set(method) - names)
    if unknown:
        raise CheckpointError(f"{path}: config.method has keys this version does not know: "
                              f"{', '.join(unknown)}")
    return MethodConfig(**method)


def _load_ours(path: Path, device: torch.device) -> Predictor:
    from dipe.io import load_checkpoint
    from dipe.nets import build_models
    from dipe.nets.units import depth_scale_factor, is_metric

    from dipe.errors import CheckpointError as UnreadableCheckpoint

    try:
        ckpt = load_checkpoint(path, remedy=_HOW_TO_GET_ONE)
    except UnreadableCheckpoint as err:  # a truncated or foreign file: the message names it
        raise CheckpointError(str(err)) from None
    if not isinstance(ckpt, dict) or "depth" not in ckpt or "config" not in ckpt:
        raise CheckpointError(f"{path}: not a dipe checkpoint (needs 'depth' and 'config'); for the "
                              "authors' layout pass the folder holding encoder.pth and depth.pth")
    method = _method(ckpt["config"], path)
    net = build_models(method, weights="scratch").depth
    try:
        net.load_state_dict(ckpt["depth"])
    except RuntimeError as err:
        raise CheckpointError(f"{path}: the depth weights do not fit config.method: {err}") from None
    train = ckpt["config"].get("train") or {}
    scale = "metric" if is_metric(method.supervision) else "relative"
    info = {"checkpoint": str(path), "checkpoint_sha256": file_sha256(path), "layout": "dipe",
            "supervision": method.supervision,
            "variant": ckpt["config"].get("variant"), "profile": ckpt["config"].get("profile"),
            "epoch": int(ckpt.get("epoch", 0)), "step": int(ckpt.get("step", 0))}
    return Predictor(net.to(device).eval(), int(train["height"]), int(train["width"]), device, scale,
                     depth_scale_factor(method.supervision, method.stereo_baseline), info)


def _load_authors(folder: Path, device: torch.device, height: int | None, width: int | None) -> Predictor:
    from dipe.io import load_checkpoint
    from dipe.nets import load_authors_checkpoint
    from dipe.nets.units import STEREO_SCALE_FACTOR

    models = load_authors_checkpoint(folder)
    stereo = bool(load_checkpoint(folder / "encoder.pth").get("use_stereo", False))
    height = height or models.height
    width = width or models.width
    if not height or not width:
        raise CheckpointError(f"{folder / 'encoder.pth'}: records no height/width; give the "
                              "network input size (--height, --width)")
    info = {"checkpoint": str(folder), "layout": "authors (Monodepth2)",
            "checkpoint_sha256": {name: file_sha256(folder / name) for name in ("encoder.pth", "depth.pth")},
            "supervision": "stereo" if stereo else "mono"}
    return Predictor(models.depth.to(device).eval(), int(height), int(width), device,
                     "metric" if stereo else "relative", STEREO_SCALE_FACTOR if stereo else 1.0, info)


def load_predictor(path: str | Path, device: str | torch.device | None = None,
                   height: int | None = None, width: int | None = None) -> Predictor:
    """A :class:`Predictor` from a checkpoint (see the module docstring). ``height``/``width``
    override the network input size (a multiple of 32) of the authors' layout only."""
    device = torch.device(device) if device is not None else torch.device(
        "cuda" if torch.cuda.is_available() else "cpu")
    for value, name in ((height, "height"), (width, "width")):
        if value is not None and (value < 32 or value % 32):
            raise DipeInputError(f"{name} = {value}: the network input size must be a multiple of 32")
    layout, resolved = resolve_checkpoint(path)
    if layout == "authors":
        return _load_authors(resolved, device, height, width)
    if height or width:
        raise DipeInputError(f"{resolved}: a dipe checkpoint predicts at its training size; "
                             "--height/--width are for the authors' layout")
    return _load_ours(resolved, device)
