"""Exporting a checkpoint's networks: the files, the JSON beside each, and the check.

``export_checkpoint(checkpoint, out, formats, ...)`` writes, per network ("depth"; "pose" where the
checkpoint has one) and format, ``out/<network>.onnx`` or ``out/<network>.pt`` and
``out/<network>.<ext>.json`` (``dipe.predict.exported.sidecar_path``), both atomically. Each
export is then loaded by the runtime prediction uses (``dipe.predict.exported.ExportedModel``:
onnxruntime / ``torch.jit.load``) and run on the check frames at two batch sizes (1 and all of
them; the trace / export example has 2), and its outputs compared with the eager module's
(``dipe.export.check``); the JSON records the differences and ``passed``, and
:class:`ExportCheckError` is raised when an export fails its check.

Check frames: the first frames of ``check_inputs`` (images, folders, videos; real frames), else
seeded uniform noise at the export size (the JSON says which).
"""

from __future__ import annotations

import hashlib
from dataclasses import dataclass
from pathlib import Path
from typing import Any, Sequence

import numpy as np
import torch
from tqdm import tqdm

from dipe.errors import DipeInputError
from dipe.export.check import compare
from dipe.export.formats import ONNX_OPSET, exporter_versions, onnx_bytes, torchscript_bytes
from dipe.export.source import ExportSource, check_size, load_source
from dipe.export.wrappers import DEPTH_OUTPUTS, POSE_OUTPUTS, DepthOutput, PoseOutput

__all__ = ["FORMAT_SUFFIX", "CHECK_FRAMES", "ExportCheckError", "Exported", "export_checkpoint",
           "check_frames"]

FORMAT_SUFFIX = {"torchscript": ".pt", "onnx": ".onnx"}
CHECK_FRAMES = 4  # the default number of check frames (a pose window of N frames needs N or more)
NETWORKS = ("depth", "pose")


class ExportCheckError(DipeInputError):
    """An exported model whose outputs differ from the eager model's beyond the tolerance."""


@dataclass(frozen=True)
class Exported:
    """One written export: ``network``, ``format``, the ``model`` file, its ``meta`` JSON path and
    the ``check`` record."""

    network: str
    format: str
    model: Path
    meta: Path
    check: dict[str, Any]


def check_frames(inputs: Sequence[str | Path] | None, count: int, height: int,
                 width: int) -> tuple[list[np.ndarray], str]:
    """(up to ``count`` (H,W,3) uint8 RGB frames, what they are): the first frames of ``inputs`` in
    order, or seeded uniform noise at ``height`` x ``width`` without inputs."""
    from dipe.predict.run import expand_inputs, iter_frames

    if not inputs:
        rng = np.random.default_rng(0)
        frames = [rng.integers(0, 256, (height, width, 3), dtype=np.uint8) for _ in range(count)]
        return frames, f"{count} frames of seeded uniform noise (numpy default_rng(0)); give --check-inputs for real frames"
    items, _, missing = expand_inputs(inputs)
    if missing:
        raise DipeInputError(f"--check-inputs {missing[0][0]}: {missing[0][1]}")
    frames, names = [], []
    for item in items:
        for frame in iter_frames(item):
            if len(frames) == count:
                break
            frames.append(frame)
            names.append(item.path.name)
        if len(frames) == count:
            break
    if not frames:
        raise DipeInputError(f"--check-inputs {', '.join(map(str, inputs))}: no images or video frames")
    counts = {n: names.count(n) for n in dict.fromkeys(names)}
    return frames, f"{len(frames)} frames: " + ", ".join(f"{n} ({c})" if c > 1 else n for n, c in counts.items())


def _serialise(module: torch.nn.Module, example: torch.Tensor, fmt: str, input_name: str,
               outputs: Sequence[str], opset: int) -> bytes:
    if fmt == "torchscript":
        return torchscript_bytes(module, example)
    return onnx_bytes(module, example, input_name, outputs, opset)


def _exporter(fmt: str, opset: int) -> dict[str, Any]:
    if fmt == "torchscript":
        return {"method": "torch.jit.trace, torch.jit.save", **exporter_versions()}
    return {"method": "torch.onnx.export(dynamo=True) (the torch.export-based exporter)", "opset": opset,
            **exporter_versions()}


def _depth_meta(source: ExportSource, height: int, width: int) -> dict[str, Any]:
    f = source.depth_factor
    from_ = ("the scale-0 sigmoid disparity s: depth = 1 / (1/max + (1/min - 1/max) s) with the "
             "checkpoint's min/max depth" if source.depth_kind == "sigmoid" else
             "the ordinal model's decoded SID bin (midpoint of its interval)")
    return {
        "input": {"name": "image", "shape": ["batch", 3, height, width], "dtype": "float32",
                  "height": height, "width": width, "layout": "NCHW, RGB", "range": [0.0, 1.0],
                  "resize": (f"each image to {width}x{height} with Pillow's Lanczos filter "
                             "(Image.resize(..., Image.LANCZOS)), as in training, then / 255"),
                  "normalisation": {"inside_model": True, "mean": 0.45, "std": 0.225,
                                    "note": "the model computes (x - 0.45) / 0.225 itself: give raw RGB / 255"}},
        "outputs": [{"name": "depth", "shape": ["batch", 1, height, width], "dtype": "float32",
                     "scale": source.scale,
                     "units": "metres" if source.scale == "metric" else
                              "relative (monocular training: one unknown scale per sequence)",
                     "min_depth": source.min_depth * f, "max_depth": source.max_depth * f,
                     "depth_factor": f, "from": from_ + (f", x {f:g}" if f != 1.0 else ""),
                     "to_image_size": ("resize the disparity 1/depth bilinearly (half-pixel "
                                       "centres) to the image's size and invert it")}],
    }


def _pose_meta(source: ExportSource, height: int, width: int) -> dict[str, Any]:
    n, m = source.pose_frames, source.pose_outputs
    if source.pose_input == "pairs":
        order = ("two frames I_a, I_b with a earlier than b, stacked [I_a, I_b] on the channel axis; "
                 "transform = T_a->b, taking 3-D points from camera a's coordinates to camera b's "
                 "(training uses T_0->s = pose(I_0, I_s) for a later source s and the inverse of "
                 "pose(I_s, I_0) for an earlier one)")
    else:
        order = (f"the {n} frames of frame_ids in temporal order, stacked on the channel axis; "
                 "output k is T_0->s_k for the k-th source s_k in temporal order (frame 0, the "
                 "target, excluded), taking 3-D points from camera 0's coordinates to camera s_k's")
    units = "same scale as the depth model's output (relative for monocular training)"
    return {
        "input": {"name": "frames", "shape": ["batch", 3 * n, height, width], "dtype": "float32",
                  "frames": n, "height": height, "width": width, "layout": "NCHW, RGB per frame",
                  "range": [0.0, 1.0], "pose_input": source.pose_input, "frame_ids": source.frame_ids,
                  "order": order, "resize": f"each frame to {width}x{height} with Pillow's Lanczos filter, then / 255",
                  "normalisation": {"inside_model": True, "mean": 0.45, "std": 0.225}},
        "outputs": [{"name": "axisangle", "shape": ["batch", m, 3], "dtype": "float32",
                     "units": "radians (axis x angle)"},
                    {"name": "translation", "shape": ["batch", m, 3], "dtype": "float32", "units": units},
                    {"name": "transform", "shape": ["batch", m, 4, 4], "dtype": "float32",
                     "units": f"rigid 4x4 [[R, t], [0, 1]]; t in the {units}"}],
    }


def _windows(batch: np.ndarray, n: int) -> np.ndarray:
    """(F,3,H,W) frames -> (F-n+1, 3n, H, W): each window of n consecutive frames stacked."""
    return np.stack([batch[i:i + n].reshape(3 * n, *batch.shape[2:]) for i in range(len(batch) - n + 1)])


def _eager(module: torch.nn.Module, x: np.ndarray) -> list[np.ndarray]:
    with torch.no_grad():
        out = module(torch.from_numpy(x))
    return [o.numpy() for o in (out if isinstance(out, tuple) else (out,))]


def _export_one(network: str, module: torch.nn.Module, inputs: np.ndarray, fmt: str, out: Path,
                meta: dict[str, Any], opset: int, kind: str) -> Exported:
    from dipe.io import atomic_write_bytes, atomic_write_json
    from dipe.predict.exported import ExportedModel, sidecar_path

    names = [o["name"] for o in meta["outputs"]]
    meta = dict(meta)
    checked_on = meta.pop("check_inputs")
    data = _serialise(module, torch.from_numpy(inputs[:2]), fmt, meta["input"]["name"], names, opset)
    path = atomic_write_bytes(out / f"{network}{FORMAT_SUFFIX[fmt]}", data)
    meta = {"dipe_export": 1, "network": network, "format": fmt, "file": path.name,
            "sha256": hashlib.sha256(data).hexdigest(), "bytes": len(data), "exporter": _exporter(fmt, opset),
            **meta}
    runtime = ExportedModel(path, meta, device="cpu")
    sizes = sorted({1, len(inputs)})
    eager, exported = [], []
    for size in sizes:
        eager += _eager(module, inputs[:size])
        exported += runtime.run(inputs[:size])
    check = compare(eager, exported, kind)
    meta["check"] = {"inputs": checked_on, "runtime": runtime.runtime, "batch_sizes": sizes, **check}
    meta_path = atomic_write_json(sidecar_path(path), meta)
    if not check["passed"]:
        raise ExportCheckError(f"{path}: its outputs differ from the eager model's beyond the "
                               f"tolerance ({check}); see {meta_path}")
    return Exported(network, fmt, path, meta_path, meta["check"])


def export_checkpoint(checkpoint: str | Path, out: str | Path, formats: Sequence[str] = ("onnx",), *,
                      height: int | None = None, width: int | None = None,
                      networks: Sequence[str] = NETWORKS, check_inputs: Sequence[str | Path] | None = None,
                      opset: int = ONNX_OPSET, progress: bool = False) -> list[Exported]:
    """Export ``checkpoint``'s networks (see the module docstring) at ``height`` x ``width``
    (default: the training size; multiples of 32). ``networks``: "depth" and/or "pose" ("pose" is
    skipped where the checkpoint has none unless it is the only one asked for, which is an error)."""
    unknown = [f for f in formats if f not in FORMAT_SUFFIX] + [n for n in networks if n not in NETWORKS]
    if unknown or not formats or not networks:
        raise DipeInputError(f"export: unknown format or network {unknown or 'none given'}; formats are "
                             f"{', '.join(FORMAT_SUFFIX)}, networks {', '.join(NETWORKS)}")
    check_size(height, width)
    source = load_source(checkpoint, height, width, pose="pose" in networks)
    height = height or source.training_size[0]
    width = width or source.training_size[1]
    wanted = [n for n in networks if n == "depth" or source.pose is not None]
    if not wanted:
        raise DipeInputError(f"{checkpoint}: has no pose network (only monocular training has one)")
    frames, described = check_frames(check_inputs, max(CHECK_FRAMES, (source.pose_frames or 1) + 2),
                                     height, width)
    from dipe.predict.model import prepare_batch

    batch = prepare_batch(frames, height, width).numpy()  # (F,3,H,W)
    sized = {"export_size": {"height": height, "width": width},
             "training_size": (None if source.training_size is None else
                               {"height": source.training_size[0], "width": source.training_size[1]}),
             "checkpoint": source.checkpoint}
    plans = []
    if "depth" in wanted:
        plans.append(("depth", DepthOutput(source.depth, source.depth_factor).eval(), batch,
                      _depth_meta(source, height, width), source.depth_kind))
    if "pose" in wanted:
        if len(batch) < source.pose_frames:
            raise DipeInputError(f"--check-inputs: {len(batch)} frame(s); the pose network stacks "
                                 f"{source.pose_frames}")
        plans.append(("pose", PoseOutput(source.pose).eval(), _windows(batch, source.pose_frames),
                      _pose_meta(source, height, width), "pose"))
    out = Path(out)
    results = []
    steps = [(plan, fmt) for plan in plans for fmt in formats]
    for (network, module, inputs, meta, kind), fmt in tqdm(steps, desc="export", unit="model",
                                                           disable=not progress):
        meta = {**meta, **sized, "check_inputs": described}
        results.append(_export_one(network, module, inputs, fmt, out, meta, opset, kind))
    return results
