"""Depth for images, folders and videos: what is read, and what is written per frame.

Inputs (``expand_inputs``): image files (any format OpenCV reads), folders (their image files,
sorted; other files are listed as ignored, never skipped silently) and video files (by extension,
``dipe.data.folder.VIDEO_EXTENSIONS``, read with OpenCV frame by frame).

Outputs under ``out/`` per frame ``<name>`` (an image's stem; ``<folder>/<stem>`` for a folder's
images; ``<video stem>/<frame:06d>`` for a video):

- ``<name>_depth.npy``: (H0,W0) float32 depth at the image's own size (relative or metres, see
  ``predict.json``);
- ``<name>_depth.png``: the same as a 16-bit PNG, depth x 256 (KITTI's encoding; 0 = none, capped
  at 65535 / 256 = 256 m);
- ``<name>_disp.png``: the disparity colour-mapped (``magma``), normalised per frame from its
  minimum to its ``percentile``-th percentile (95, as the authors' figures);
- a video also gets ``<video stem>_side_by_side.mp4`` (frame | colour-mapped disparity);
- ``predict.json``: the checkpoint, its scale ("metric" / "relative"), the encodings, and which
  inputs were written and which could not be read.
"""

from __future__ import annotations

from dataclasses import dataclass, field
from pathlib import Path
from typing import Any, Iterator, Sequence

import cv2
import numpy as np
from tqdm import tqdm

from dipe.data.errors import DataError
from dipe.data.folder import IMAGE_EXTENSIONS, VIDEO_EXTENSIONS
from dipe.data.images import read_rgb
from dipe.errors import DipeInputError

__all__ = ["InputItem", "expand_inputs", "iter_frames", "colour_disparity", "depth_to_png16",
           "PNG_DEPTH_SCALE", "PredictionSummary", "predict_to_folder"]

PNG_DEPTH_SCALE = 256.0


@dataclass(frozen=True)
class InputItem:
    """One input: ``kind`` "image" or "video", its ``path``, and ``name`` (where its outputs go)."""

    kind: str
    path: Path
    name: str


def expand_inputs(inputs: Sequence[str | Path]) -> tuple[list[InputItem], list[Path], list[tuple[str, str]]]:
    """(items, ignored non-image files of the folders, missing inputs as (path, reason)).

    Raises a DipeInputError when two inputs would write the same output name."""
    items: list[InputItem] = []
    ignored: list[Path] = []
    missing: list[tuple[str, str]] = []
    for raw in inputs:
        path = Path(raw)
        if path.is_dir():
            for child in sorted(path.iterdir()):
                if child.is_file() and child.suffix.lower() in IMAGE_EXTENSIONS:
                    items.append(InputItem("image", child, f"{path.name or 'input'}/{child.stem}"))
                elif child.is_file() and child.suffix.lower() in VIDEO_EXTENSIONS:
                    items.append(InputItem("video", child, f"{path.name or 'input'}/{child.stem}"))
                else:
                    ignored.append(child)
        elif path.is_file():
            kind = "video" if path.suffix.lower() in VIDEO_EXTENSIONS else "image"
            items.append(InputItem(kind, path, path.stem))
        else:
            missing.append((str(path), "no such file or folder"))
    seen: dict[str, Path] = {}
    for item in items:
        if item.name in seen:
            raise DipeInputError(f"{item.path} and {seen[item.name]} would both write outputs named "
                                 f"{item.name!r}; rename one or predict them in separate runs")
        seen[item.name] = item.path
    return items, ignored, missing


def iter_frames(item: InputItem) -> Iterator[np.ndarray]:
    """The (H,W,3) uint8 RGB frames of an input (one for an image). Raises a DataError naming
    the file when it cannot be read."""
    if item.kind == "image":
        yield read_rgb(item.path)
        return
    capture = cv2.VideoCapture(str(item.path))
    if not capture.isOpened():
        raise DataError(f"{item.path}: OpenCV cannot open this video (unsupported codec or not a video)")
    count = 0
    try:
        while True:
            ok, frame = capture.read()
            if not ok:
                break
            count += 1
            yield cv2.cvtColor(frame, cv2.COLOR_BGR2RGB)
    finally:
        capture.release()
    if count == 0:
        raise DataError(f"{item.path}: no frame could be read from this video")


def _video_info(path: Path) -> tuple[int | None, float]:
    capture = cv2.VideoCapture(str(path))
    total = int(capture.get(cv2.CAP_PROP_FRAME_COUNT)) if capture.isOpened() else 0
    fps = float(capture.get(cv2.CAP_PROP_FPS)) if capture.isOpened() else 0.0
    capture.release()
    return (total or None), (fps if fps > 0 else 10.0)


def colour_disparity(disp: np.ndarray, percentile: float = 95.0, cmap: str = "magma") -> np.ndarray:
    """(H,W) disparity -> (H,W,3) uint8 RGB: ``cmap`` over [min, ``percentile``-th percentile]
    (values above it saturate)."""
    from matplotlib import colormaps

    if not 0 < percentile <= 100:
        raise DipeInputError(f"percentile = {percentile}: must be in (0, 100]")
    lo = float(np.min(disp))
    hi = float(np.percentile(disp, percentile))
    scaled = np.clip((disp - lo) / max(hi - lo, 1e-12), 0.0, 1.0)
    rgba = colormaps[cmap](scaled)
    return (rgba[..., :3] * 255.0 + 0.5).astype(np.uint8)


def depth_to_png16(depth: np.ndarray) -> np.ndarray:
    """(H,W) depth -> (H,W) uint16, depth x 256 rounded, capped at 65535."""
    return np.clip(np.round(depth * PNG_DEPTH_SCALE), 0, 65535).astype(np.uint16)


def _write_image(path: Path, image: np.ndarray) -> None:
    from dipe.io import atomic_write_bytes

    bgr = cv2.cvtColor(image, cv2.COLOR_RGB2BGR) if image.ndim == 3 else image
    ok, encoded = cv2.imencode(".png", bgr)
    if not ok:
        raise DataError(f"{path}: cannot encode the PNG")
    atomic_write_bytes(path, encoded.tobytes())


def _write_npy(path: Path, array: np.ndarray) -> None:
    import io

    from dipe.io import atomic_write_bytes

    buffer = io.BytesIO()
    np.save(buffer, array)
    atomic_write_bytes(path, buffer.getvalue())


@dataclass
class PredictionSummary:
    """What a run wrote: ``written`` inputs (name -> frames), ``failed`` (path, reason), ``ignored``,
    ``depths`` the depth maps when kept."""

    written: dict[str, int] = field(default_factory=dict)
    depths: list[np.ndarray] = field(default_factory=list)
    failed: list[tuple[str, str]] = field(default_factory=list)
    ignored: list[str] = field(default_factory=list)

    def message(self) -> str:
        frames = sum(self.written.values())
        text = f"wrote {len(self.written)} input(s), {frames} frame(s)"
        if self.ignored:
            text += f"; ignored {len(self.ignored)} file(s) that are not images or videos: " + ", ".join(self.ignored)
        if self.failed:
            text += f"; could not read {len(self.failed)}: " + "; ".join(f"{p} ({r})" for p, r in self.failed)
        return text


def write_frame(out: Path, name: str, image: np.ndarray, depth: np.ndarray, percentile: float,
                cmap: str) -> np.ndarray:
    """Write one frame's ``.npy``, 16-bit PNG and colour-mapped disparity; returns the latter."""
    base = out / name
    base.parent.mkdir(parents=True, exist_ok=True)
    _write_npy(base.with_name(base.name + "_depth.npy"), depth)
    _write_image(base.with_name(base.name + "_depth.png"), depth_to_png16(depth))
    colour = colour_disparity(1.0 / depth, percentile, cmap)
    _write_image(base.with_name(base.name + "_disp.png"), colour)
    return colour


def _predict_video(predictor: Any, item: InputItem, out: Path, percentile: float, cmap: str,
                   progress: bool, side_by_side: bool, keep: list | None = None) -> int:
    total, fps = _video_info(item.path)
    writer, tmp, count = None, out / f".{item.name}_side_by_side.tmp.mp4", 0
    final = out / f"{item.name}_side_by_side.mp4"
    try:
        for frame in tqdm(iter_frames(item), total=total, desc=item.path.name, unit="frame",
                          disable=not progress):
            depth = predictor.depth([frame])[0]
            colour = write_frame(out, f"{item.name}/{count:06d}", frame, depth, percentile, cmap)
            if keep is not None:
                keep.append(depth)
            if side_by_side:
                pair = np.concatenate([frame, colour], axis=1)
                if writer is None:
                    tmp.parent.mkdir(parents=True, exist_ok=True)
                    writer = cv2.VideoWriter(str(tmp), cv2.VideoWriter_fourcc(*"mp4v"), fps,
                                             (pair.shape[1], pair.shape[0]))
                    if not writer.isOpened():
                        raise DataError(f"{final}: OpenCV cannot write an mp4v video here")
                writer.write(cv2.cvtColor(pair, cv2.COLOR_RGB2BGR))
            count += 1
    finally:
        if writer is not None:
            writer.release()
    if writer is not None:
        tmp.replace(final)
    return count


def predict_to_folder(predictor: Any, inputs: Sequence[str | Path], out: str | Path, *,
                      percentile: float = 95.0, cmap: str = "magma", progress: bool = True,
                      side_by_side: bool = True, keep: bool = False) -> PredictionSummary:
    """Predict every input (see the module docstring) into ``out``, in order; an input that cannot
    be read is recorded in the summary (and ``predict.json``) and the run goes on. ``keep``: the
    depth maps are also kept in ``summary.depths``, in order."""
    from dipe.io import atomic_write_json

    out = Path(out)
    out.mkdir(parents=True, exist_ok=True)
    items, ignored, missing = expand_inputs(inputs)
    summary = PredictionSummary(failed=list(missing), ignored=[str(p) for p in ignored])
    n_images = sum(item.kind == "image" for item in items)
    bar = tqdm(total=n_images, desc="images", unit="image", disable=not progress or n_images < 2)
    for item in items:  # in input order
        try:
            if item.kind == "image":
                frame = next(iter_frames(item))
                depth = predictor.depth([frame])[0]
                write_frame(out, item.name, frame, depth, percentile, cmap)
                summary.written[item.name] = 1
                summary.depths.extend([depth] if keep else [])
                bar.update(1)
            else:
                summary.written[item.name] = _predict_video(predictor, item, out, percentile, cmap,
                                                            progress, side_by_side, summary.depths if keep else None)
        except DataError as err:
            summary.failed.append((str(item.path), str(err).split(": ", 1)[-1]))
    bar.close()
    metadata = {
        **predictor.metadata(),
        "units": "metres" if predictor.scale == "metric" else
                 "relative (monocular training: one unknown scale per sequence)",
        "depth_png": f"uint16, depth x {PNG_DEPTH_SCALE:g}, 0 = none",
        "disparity_colour": {"cmap": cmap, "normalised": f"per frame, min to {percentile:g}th percentile"},
        "written": summary.written,
        "failed": [{"input": p, "reason": r} for p, r in summary.failed],
        "ignored": summary.ignored,
    }
    atomic_write_json(out / "predict.json", metadata)
    return summary
