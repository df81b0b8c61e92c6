"""Predictions of a trained variant: load its checkpoint, predict depth maps and snippet poses.

* ``load_variant(cfg)``: the networks of ``cfg.method`` (``dipe.nets.build_models``) with the
  weights of ``<run_dir>/checkpoints/<cfg.evaluate.checkpoint>.pt`` (``best`` or ``last``),
  in eval mode, on the GPU when there is one.
* ``predict_depths``: images (H0,W0,3) uint8 -> depth maps (H,W) at network resolution through
  ``dipe.data.prepare_image`` (the resize training uses) and ``depth.predict_depth``; optionally
  with flip post-processing (``dipe.evaluate.postprocess``, on disparity).
* ``predict_snippet_poses``: a snippet (L,H0,W0,3) -> (L,4,4) camera-to-first poses from the pose
  network's windows (``dipe.evaluate.odometry.pose_windows``), fused as the authors do.
"""

from __future__ import annotations

from dataclasses import dataclass
from pathlib import Path
from typing import Any, Sequence

import numpy as np
import torch

from dipe.evaluate.odometry import fuse_windows, pose_windows
from dipe.evaluate.postprocess import flip_post_process

__all__ = ["LoadedVariant", "checkpoint_path", "load_variant", "predict_depths",
           "predict_snippet_poses", "default_device"]


def default_device() -> torch.device:
    return torch.device("cuda" if torch.cuda.is_available() else "cpu")


@dataclass
class LoadedVariant:
    """A variant's networks ready for evaluation and where they came from."""

    depth: torch.nn.Module
    pose: torch.nn.Module | None
    path: Path
    epoch: int | None
    step: int | None
    height: int
    width: int
    device: torch.device
    val: dict | None = None


def checkpoint_path(cfg: Any) -> Path:
    """``<run_dir>/checkpoints/{best,last}.pt`` as ``cfg.evaluate.checkpoint`` selects."""
    return Path(cfg.run_dir) / "checkpoints" / f"{cfg.evaluate.checkpoint}.pt"


def _plain_int(value: Any) -> int | None:
    if isinstance(value, torch.Tensor):
        value = value.item()
    return None if value is None else int(value)


def load_variant(cfg: Any, device: torch.device | str | None = None) -> LoadedVariant:
    """Build ``cfg.method``'s networks and load the trained weights.

    Raises ``FileNotFoundError`` naming the checkpoint when the variant has not been trained and
    ``dipe.errors.CheckpointError`` (naming it and the ``train --restart`` to run) when the file
    cannot be read.
    The network input size is the training resolution recorded in the checkpoint (its
    ``config.train.height/width``), else ``cfg.train``'s.
    """
    from dipe.io import load_checkpoint
    from dipe.nets import build_models

    path = checkpoint_path(cfg)
    if not path.is_file():
        raise FileNotFoundError(
            f"{path}: no checkpoint for variant {cfg.variant!r} (profile {cfg.profile!r}); train it "
            f"first: python -m dipe train --variant {cfg.variant} --profile {cfg.profile}")
    ckpt = load_checkpoint(path, remedy=(
        f"train the variant again: python -m dipe train --variant {cfg.variant} "
        f"--profile {cfg.profile} --restart"))
    device = torch.device(device) if device is not None else default_device()
    models = build_models(cfg.method, weights="scratch")
    parts = [("depth", models.depth), ("pose", models.pose)]
    for key, net in parts:
        if net is None:
            continue
        if key not in ckpt:
            raise ValueError(f"{path}: has no {key!r} weights but variant {cfg.variant!r} needs a "
                             f"{key} network")
        try:
            net.load_state_dict(ckpt[key])
        except RuntimeError as err:
            raise ValueError(
                f"{path}: the {key} weights do not fit variant {cfg.variant!r} as params.yaml "
                f"defines it now (was the variant changed after training? retrain it): {err}"
            ) from err
        net.to(device).eval()
    train = ((ckpt.get("config") or {}).get("train") or {})
    height = int(train.get("height", cfg.train.height))
    width = int(train.get("width", cfg.train.width))
    val = ckpt.get("val")
    return LoadedVariant(depth=models.depth, pose=models.pose, path=path,
                         epoch=_plain_int(ckpt.get("epoch")), step=_plain_int(ckpt.get("step")),
                         height=height, width=width, device=device,
                         val={k: float(v) for k, v in val.items()} if isinstance(val, dict) else None)


@torch.no_grad()
def predict_depths(depth_net: torch.nn.Module, images: Sequence[np.ndarray], height: int,
                   width: int, device: torch.device | str = "cpu",
                   flip: bool = False, resize: str = "lanczos") -> list[np.ndarray]:
    """Depth maps (height,width) float32 for a batch of (H0,W0,3) uint8 RGB images, resized to the
    network with ``resize`` (``cfg.data.resize``, as in training)."""
    from dipe.data import prepare_image

    if not images:
        return []
    batch = torch.cat([prepare_image(image, height, width, resize) for image in images]).to(device)
    depth = depth_net.predict_depth(batch)[:, 0]
    if not flip:
        return list(depth.float().cpu().numpy())
    mirrored = depth_net.predict_depth(torch.flip(batch, dims=[3]))[:, 0]
    disp = (1.0 / depth).float().cpu().numpy()
    disp_mirrored_back = (1.0 / torch.flip(mirrored, dims=[2])).float().cpu().numpy()
    blended = flip_post_process(disp, disp_mirrored_back)
    return list(1.0 / blended)


@torch.no_grad()
def predict_snippet_poses(pose_net: torch.nn.Module, images: np.ndarray, frame_ids: Sequence[int],
                          pose_input: str, height: int, width: int,
                          device: torch.device | str = "cpu", resize: str = "lanczos") -> np.ndarray:
    """(L,4,4) camera-to-first poses of a snippet (L,H0,W0,3) uint8 from the pose network.

    Each window (``pose_windows``) is one network call, batched together; its ``T_{c→s}`` from
    ``dipe.nets.predict_poses`` go to ``fuse_windows`` (overlapping estimates averaged, chained).
    """
    from dipe.data import prepare_image
    from dipe.nets import predict_poses

    length = len(images)
    windows = pose_windows(length, frame_ids, pose_input)
    tensors = [prepare_image(np.asarray(image), height, width, resize).to(device) for image in images]
    offsets = windows[0].offsets
    frames = {o: torch.cat([tensors[w.center + o] for w in windows]) for o in offsets}
    transforms = predict_poses(pose_net, frames, list(offsets), pose_input)
    edges = []
    for s, t in transforms.items():
        t = t.double().cpu().numpy()
        for k, w in enumerate(windows):
            edges.append((w.center, w.center + int(s), t[k]))
    return fuse_windows(length, edges)
