"""What an export starts from: the networks of a checkpoint and what they predict.

``load_source(path, height, width)`` reads any checkpoint ``dipe.predict.load_predictor`` reads
(this project's ``last.pt`` / run folder, or the authors' Monodepth2 folder ``encoder.pth`` +
``depth.pth`` [+ ``pose_encoder.pth`` + ``pose.pth``]) and returns the depth network with its scale
and factor (as prediction uses them), the pose network where the checkpoint has one (monocular
training), the training size and a record of the checkpoint: its path, layout and SHA-256 (one
file's, or for the authors' folder a digest of its files' hashes, which are listed too).
"""

from __future__ import annotations

import dataclasses
import hashlib
from dataclasses import dataclass, field
from pathlib import Path
from typing import Any

import torch.nn as nn

from dipe.errors import DipeInputError

__all__ = ["ExportSource", "load_source", "check_size"]


@dataclass
class ExportSource:
    """A checkpoint's networks for export (CPU, eval mode).

    ``depth_kind``: "sigmoid" (a U-Net with sigmoid disparity heads) or "ordinal" (the DORN-style
    model); ``pose_frames``: N, the frames the pose network stacks; ``pose_outputs``: m, the poses
    it predicts; ``pose_input`` "pairs" / "all"; ``frame_ids`` the training's frame ids where known."""

    depth: nn.Module
    depth_kind: str
    scale: str
    depth_factor: float
    min_depth: float
    max_depth: float
    training_size: tuple[int, int] | None
    checkpoint: dict[str, Any]
    pose: nn.Module | None = None
    pose_input: str | None = None
    pose_frames: int | None = None
    pose_outputs: int | None = None
    frame_ids: list[Any] | None = field(default=None)


def check_size(height: int | None, width: int | None) -> None:
    """A DipeInputError unless each given size is a positive multiple of 32."""
    for value, name in ((height, "height"), (width, "width")):
        if value is not None and (value < 32 or value % 32):
            raise DipeInputError(f"--{name} {value}: the network input size must be a multiple of 32")


def _authors_record(folder: Path) -> dict[str, Any]:
    from dipe.nets.authors import AUTHORS_FILES
    from dipe.io import file_sha256

    files = {name: file_sha256(folder / name) for name in AUTHORS_FILES if (folder / name).is_file()}
    digest = hashlib.sha256("".join(f"{name} {h}\n" for name, h in files.items()).encode()).hexdigest()
    return {"sha256": digest, "sha256_of": "the lines '<file> <sha256>' of the files below",
            "files": files}


def load_source(path: str | Path, height: int | None = None, width: int | None = None,
                pose: bool = True) -> ExportSource:
    """The networks and record of the checkpoint at ``path`` (see the module docstring);
    ``height``/``width`` only matter for an authors' folder that records no training size;
    ``pose=False``: the pose network is not read (``source.pose`` is None)."""
    from dipe.nets import OrdinalDepthNet
    from dipe.io import file_sha256
    from dipe.predict.model import load_predictor, resolve_checkpoint

    check_size(height, width)
    layout, resolved = resolve_checkpoint(path)
    if layout == "authors":
        training = _authors_size(resolved)
        if training is None and not (height and width):
            raise DipeInputError(f"{resolved / 'encoder.pth'}: records no height/width; give the export "
                                 "size (--height, --width)")
        predictor = load_predictor(resolved, "cpu", *((None, None) if training else (height, width)))
        record = _authors_record(resolved)
        pose_net, pose_input, frame_ids = _authors_pose(resolved) if pose else (None, None, None)
    else:
        predictor = load_predictor(resolved, "cpu")
        training = (predictor.height, predictor.width)
        record = {"sha256": file_sha256(resolved)}
        pose_net, pose_input, frame_ids = _our_pose(resolved) if pose else (None, None, None)
    info = predictor.info
    record = {"path": str(resolved), "layout": info.get("layout"), **record,
              **{k: info[k] for k in ("supervision", "variant", "profile", "epoch", "step") if k in info}}
    net = predictor.depth_net.eval()
    source = ExportSource(depth=net, depth_kind="ordinal" if isinstance(net, OrdinalDepthNet) else "sigmoid",
                          scale=predictor.scale, depth_factor=float(predictor.depth_factor),
                          min_depth=float(net.min_depth), max_depth=float(net.max_depth),
                          training_size=training, checkpoint=record)
    if pose_net is not None:
        source.pose, source.pose_input = pose_net.eval(), pose_input
        source.pose_frames, source.pose_outputs = pose_net.num_input_images, pose_net.decoder.num_outputs
        source.frame_ids = frame_ids
    return source


def _authors_size(folder: Path) -> tuple[int, int] | None:
    """The training (height, width) ``encoder.pth`` records, or None."""
    from dipe.io import load_checkpoint

    state = load_checkpoint(folder / "encoder.pth")
    return (int(state["height"]), int(state["width"])) if "height" in state and "width" in state else None


def _authors_pose(folder: Path) -> tuple[nn.Module | None, str | None, list[Any] | None]:
    from dipe.nets import load_authors_checkpoint

    if not ((folder / "pose_encoder.pth").is_file() and (folder / "pose.pth").is_file()):
        return None, None, None
    pose = load_authors_checkpoint(folder).pose
    if pose is None:
        return None, None, None
    frames = pose.num_input_images
    return pose, "pairs" if frames == 2 else "all", None  # the frame ids are not in the files


def _our_pose(path: Path) -> tuple[nn.Module | None, str | None, list[Any] | None]:
    from dipe.config import MethodConfig
    from dipe.io import load_checkpoint
    from dipe.nets import build_models

    ckpt = load_checkpoint(path)
    if "pose" not in ckpt:
        return None, None, None
    method = ckpt["config"].get("method") or {}
    known = {f.name for f in dataclasses.fields(MethodConfig)}
    method = MethodConfig(**{k: v for k, v in method.items() if k in known})
    pose = build_models(method, weights="scratch").pose
    if pose is None:
        raise DipeInputError(f"{path}: has 'pose' weights but config.method.supervision = "
                             f"{method.supervision!r} builds no pose network")
    try:
        pose.load_state_dict(ckpt["pose"])
    except RuntimeError as err:
        raise DipeInputError(f"{path}: the pose weights do not fit config.method: {err}") from None
    return pose, method.pose_input, list(method.frames)
