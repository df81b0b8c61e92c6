"""Depth for images, folders and videos: what is read, and what is written per frame.

Inputs (``expand_inputs``): image files (any format OpenCV reads), folders (their image files,
sorted; other files are listed as ignored, never skipped silently) and video files (by extension,
``dipe.data.folder.VIDEO_EXTENSIONS``, decoded with OpenCV frame by frame and streamed to the
network: no frame is written to disk to be read back). Frames go through the network in batches
(``batch_size``; by default sized to the machine, ``dipe.predict.batch``), consecutive inputs'
frames sharing a batch.

Outputs under ``out/`` per frame ``<name>`` (an image's stem; ``<folder>/<stem>`` for a folder's
images; ``<video stem>/<frame:06d>`` for a video):

- ``<name>_depth.npy``: (H0,W0) float32 depth at the image's own size (relative or metres, see
  ``predict.json``);
- ``<name>_depth.png``: the same as a 16-bit PNG, depth x S, 0 = none: for metric depth S = 256
  (KITTI's encoding, capped at 65535 / 256 = 256 m); for relative depth S puts four times the
  first batch's largest depth at 65535, the PNG's whole range for one scale per run (S is
  ``depth_png_scale`` in ``predict.json``, with the count of pixels capped at 65535);
- ``<name>_disp.png``: the disparity colour-mapped (``magma``), normalised per frame from its
  minimum to its ``percentile``-th percentile (95, as the authors' figures);
- a video also gets ``<video stem>_side_by_side.mp4`` (frame | colour-mapped disparity), H.264
  where imageio-ffmpeg is installed (``predict.json`` names the codec); with ``frame_files=False``
  (``--no-frame-files``) that video is all a video writes;
- ``predict.json``: the checkpoint or exported model, its scale ("metric" / "relative"), the
  encodings, the speed (frames per second of the whole run and of prediction alone, the batch
  size), and which inputs were written and which could not be read.
"""

from __future__ import annotations

import os
import time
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
           "PNG_DEPTH_SCALE", "png_depth_scale", "PredictionSummary", "predict_to_folder"]

PNG_DEPTH_SCALE = 256.0
"""Metric depth in the 16-bit PNG: metres x 256 (KITTI's encoding)."""
RELATIVE_PNG_HEADROOM = 4.0
"""Relative depth in the 16-bit PNG: 65535 is this many times the first batch's largest depth."""


def png_depth_scale(scale: str, first_depths: Sequence[np.ndarray]) -> float:
    """The factor depth is multiplied by in the 16-bit PNG: :data:`PNG_DEPTH_SCALE` for metric
    depth; for relative depth the factor (3 significant digits, rounded down) that puts
    :data:`RELATIVE_PNG_HEADROOM` times the largest depth of ``first_depths`` at 65535."""
    if scale == "metric" or not len(first_depths):
        return PNG_DEPTH_SCALE
    largest = max(float(np.max(d)) for d in first_depths)
    if not np.isfinite(largest) or largest <= 0:
        return PNG_DEPTH_SCALE
    raw = 65535.0 / (RELATIVE_PNG_HEADROOM * largest)
    digits = 10.0 ** (np.floor(np.log10(raw)) - 2)
    return float(np.floor(raw / digits) * digits)


@dataclass(frozen=True)
class InputItem:
    """One input: ``kind`` "image" or "video", its ``path``, and ``name`` (where its outputs go)."""

    kind: str
    path: Path
    name: str


def _folder_items(folder: Path, prefix: str, recursive: bool, items: list[InputItem],
                  ignored: list[Path]) -> None:
    """The images and videos of ``folder`` (sorted) as items named ``<prefix>/<stem>``; with
    ``recursive`` its subfolders' too (``<prefix>/<sub>/<stem>``), else they are ignored."""
    for child in sorted(folder.iterdir()):
        if child.is_file() and child.suffix.lower() in IMAGE_EXTENSIONS:
            items.append(InputItem("image", child, f"{prefix}/{child.stem}"))
        elif child.is_file() and child.suffix.lower() in VIDEO_EXTENSIONS:
            items.append(InputItem("video", child, f"{prefix}/{child.stem}"))
        elif child.is_dir() and recursive:
            _folder_items(child, f"{prefix}/{child.name}", True, items, ignored)
        else:
            ignored.append(child)


def expand_inputs(inputs: Sequence[str | Path], recursive: bool = False
                  ) -> tuple[list[InputItem], list[Path], list[tuple[str, str]]]:
    """(items, ignored entries of the folders: files that are not images or videos, and
    subfolders unless ``recursive``; missing inputs as (path, reason)).

    Raises a DipeInputError when two inputs would write the same output name."""
    items: list[InputItem] = []
    ignored: list[Path] = []
    missing: list[tuple[str, str]] = []
    for raw in inputs:
        path = Path(raw)
        if path.is_dir():
            _folder_items(path, path.name or "input", recursive, items, ignored)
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
    os.environ.setdefault("OPENCV_FFMPEG_LOGLEVEL", "-8")  # FFmpeg's decoder noise: a damaged video is reported below
    expected = _video_info(item.path)[0]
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
    if expected is not None and count < 0.9 * expected:
        raise DataError(f"{item.path}: decoded {count} of the {expected} frames its container lists "
                        f"(damaged after frame {count}); the frames before were written")


def _video_info(path: Path) -> tuple[int | None, float]:
    os.environ.setdefault("OPENCV_FFMPEG_LOGLEVEL", "-8")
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


def depth_to_png16(depth: np.ndarray, scale: float = PNG_DEPTH_SCALE) -> np.ndarray:
    """(H,W) depth -> (H,W) uint16, depth x ``scale`` rounded, capped at 65535."""
    return np.clip(np.round(depth * scale), 0, 65535).astype(np.uint16)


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
    ``depths`` the depth maps when kept; ``seconds`` the run's wall time, ``network_seconds`` the
    part spent predicting (resize, network, resize back), ``batch_size`` the frames per batch."""

    written: dict[str, int] = field(default_factory=dict)
    depths: list[np.ndarray] = field(default_factory=list)
    failed: list[tuple[str, str]] = field(default_factory=list)
    ignored: list[str] = field(default_factory=list)
    seconds: float = 0.0
    network_seconds: float = 0.0
    batch_size: int = 1

    @property
    def frames(self) -> int:
        return sum(self.written.values())

    def speed(self) -> dict[str, Any]:
        """Frames per second of the whole run (reading, predicting, writing) and of prediction."""
        return {"frames": self.frames, "batch_size": self.batch_size, "seconds": self.seconds,
                "frames_per_second": self.frames / self.seconds if self.seconds > 0 else None,
                "network_frames_per_second": (self.frames / self.network_seconds
                                              if self.network_seconds > 0 else None)}

    def message(self) -> str:
        text = f"wrote {len(self.written)} input(s), {self.frames} frame(s)"
        speed = self.speed()
        if speed["frames_per_second"]:
            text += (f" at {speed['frames_per_second']:.1f} frames/s ({speed['network_frames_per_second']:.1f}"
                     f" predicting, batch {self.batch_size})")
        if self.ignored:
            text += (f"; ignored {len(self.ignored)} entr{'y' if len(self.ignored) == 1 else 'ies'} that are not "
                     "images or videos: " + ", ".join(self.ignored)
                     + (" (subfolders are read with --recursive)" if any(Path(p).is_dir() for p in self.ignored)
                        else ""))
        if self.failed:
            text += f"; could not read {len(self.failed)}: " + "; ".join(f"{p} ({r})" for p, r in self.failed)
        return text


def write_frame(out: Path, name: str, image: np.ndarray, depth: np.ndarray, percentile: float,
                cmap: str, files: bool = True, png_scale: float = PNG_DEPTH_SCALE) -> np.ndarray:
    """Write one frame's ``.npy``, 16-bit PNG (depth x ``png_scale``) and colour-mapped disparity
    (none of them when not ``files``); returns the colour-mapped disparity."""
    colour = colour_disparity(1.0 / depth, percentile, cmap)
    if not files:
        return colour
    base = out / name
    base.parent.mkdir(parents=True, exist_ok=True)
    _write_npy(base.with_name(base.name + "_depth.npy"), depth)
    _write_image(base.with_name(base.name + "_depth.png"), depth_to_png16(depth, png_scale))
    _write_image(base.with_name(base.name + "_disp.png"), colour)
    return colour


VIDEO_CODECS = {"h264": "H.264 (libx264 through imageio-ffmpeg's FFmpeg)",
                "mp4v": "MPEG-4 Part 2 (OpenCV's mp4v; browsers do not play it)"}
"""The side-by-side video's codecs: H.264 where imageio-ffmpeg's FFmpeg is installed (it is in
requirements.txt), else OpenCV's MPEG-4 Part 2."""


def video_codec() -> str:
    """``h264`` when imageio-ffmpeg (an FFmpeg with libx264) can be imported, else ``mp4v``."""
    try:
        import imageio_ffmpeg

        imageio_ffmpeg.get_ffmpeg_exe()
    except Exception:  # not installed, or its binary missing for this platform
        return "mp4v"
    return "h264"


class _SideBySide:
    """The ``<video>_side_by_side.mp4`` of one video (frame | colour-mapped disparity), written to
    a temporary file and renamed into place when closed after its last frame: H.264 (yuv420p, the
    size made even) where :func:`video_codec` says so, else OpenCV's mp4v."""

    def __init__(self, out: Path, item: InputItem, codec: str):
        self.final = out / f"{item.name}_side_by_side.mp4"
        self.tmp = out / f".{item.name}_side_by_side.tmp.mp4"
        self.fps = _video_info(item.path)[1]
        self.codec = codec
        self.writer: Any = None

    def _open(self, width: int, height: int) -> None:
        self.tmp.parent.mkdir(parents=True, exist_ok=True)
        if self.codec == "h264":
            import imageio_ffmpeg

            self.writer = imageio_ffmpeg.write_frames(
                str(self.tmp), (width, height), fps=self.fps, codec="libx264", pix_fmt_in="rgb24",
                pix_fmt_out="yuv420p", macro_block_size=1, ffmpeg_log_level="error",
                output_params=["-movflags", "+faststart"])
            self.writer.send(None)  # start the encoder
            return
        self.writer = cv2.VideoWriter(str(self.tmp), cv2.VideoWriter_fourcc(*"mp4v"), self.fps, (width, height))
        if not self.writer.isOpened():
            raise DataError(f"{self.final}: OpenCV cannot write an mp4v video here")

    def write(self, frame: np.ndarray, colour: np.ndarray) -> None:
        pair = np.concatenate([frame, colour], axis=1)
        if self.codec == "h264":  # yuv420p needs an even width and height
            pair = pair[: pair.shape[0] // 2 * 2, : pair.shape[1] // 2 * 2]
        if self.writer is None:
            self._open(pair.shape[1], pair.shape[0])
        if self.codec == "h264":
            self.writer.send(np.ascontiguousarray(pair))
        else:
            self.writer.write(cv2.cvtColor(pair, cv2.COLOR_RGB2BGR))

    def close(self, keep: bool = True) -> None:
        if self.writer is not None:
            if self.codec == "h264":
                self.writer.close()
            else:
                self.writer.release()
            if keep:
                self.tmp.replace(self.final)
            else:
                self.tmp.unlink(missing_ok=True)
            self.writer = None


def _stream(items: Sequence[InputItem], failed: list[tuple[str, str]]) -> Iterator[tuple[InputItem, int, np.ndarray]]:
    """(item, frame index, (H,W,3) uint8 RGB frame) of every input in order, videos decoded frame by
    frame (never written to disk); an input that cannot be read is appended to ``failed``."""
    for item in items:
        try:
            for k, frame in enumerate(iter_frames(item)):
                yield item, k, frame
        except DataError as err:
            failed.append((str(item.path), str(err).split(": ", 1)[-1]))


def _frame_total(items: Sequence[InputItem]) -> int | None:
    counts = [1 if item.kind == "image" else _video_info(item.path)[0] for item in items]
    return None if any(c is None for c in counts) else sum(counts)


def predict_to_folder(predictor: Any, inputs: Sequence[str | Path], out: str | Path, *,
                      percentile: float = 95.0, cmap: str = "magma", progress: bool = True,
                      side_by_side: bool = True, keep: bool = False, batch_size: int | None = None,
                      frame_files: bool = True, recursive: bool = False) -> PredictionSummary:
    """Predict every input (see the module docstring) into ``out``, in order, ``batch_size`` frames
    per forward pass (default ``dipe.predict.batch.default_batch_size``; frames of consecutive
    inputs share batches); an input that cannot be read is recorded in the summary (and
    ``predict.json``) and the run goes on. ``keep``: the depth maps are also kept in
    ``summary.depths``, in order. ``frame_files=False``: a video's frames get no files of their
    own (only the side-by-side video). The speed is in the summary and ``predict.json``."""
    from dipe.io import atomic_write_json
    from dipe.predict.batch import batched, default_batch_size

    started = time.perf_counter()
    out = Path(out)
    out.mkdir(parents=True, exist_ok=True)
    if batch_size is None:
        batch_size = default_batch_size(predictor.height, predictor.width, str(predictor.device))
    if batch_size < 1:
        raise DipeInputError(f"batch size = {batch_size}: need at least 1")
    if not side_by_side and not frame_files:
        raise DipeInputError("no side-by-side video and no frame files: a video would write nothing")
    items, ignored, missing = expand_inputs(inputs, recursive)
    summary = PredictionSummary(failed=list(missing), ignored=[str(p) for p in ignored],
                                batch_size=batch_size)
    bar = tqdm(total=_frame_total(items), desc="frames", unit="frame", disable=not progress)
    png_scale: float | None = None  # set from the first batch (relative depth: its range)
    clipped = 0
    sinks: dict[str, _SideBySide] = {}
    codec, sinks_used = video_codec(), False
    broken: set[str] = set()  # inputs whose outputs could not be written
    try:
        for chunk in batched(_stream(items, summary.failed), batch_size):
            tick = time.perf_counter()
            depths = predictor.depth([frame for _, _, frame in chunk])
            summary.network_seconds += time.perf_counter() - tick
            if png_scale is None:
                png_scale = png_depth_scale(predictor.scale, depths)
            for (item, k, frame), depth in zip(chunk, depths):
                bar.update(1)
                if item.name in broken:
                    continue
                for name in [n for n in sinks if n != item.name]:  # that video has ended
                    sinks.pop(name).close()
                try:
                    video = item.kind == "video"
                    files = frame_files or not video
                    colour = write_frame(out, f"{item.name}/{k:06d}" if video else item.name, frame, depth,
                                         percentile, cmap, files=files, png_scale=png_scale)
                    clipped += int(np.count_nonzero(depth * png_scale > 65535)) if files else 0
                    if video and side_by_side:
                        sinks.setdefault(item.name, _SideBySide(out, item, codec)).write(frame, colour)
                        sinks_used = True
                except DataError as err:
                    broken.add(item.name)
                    summary.written.pop(item.name, None)
                    summary.failed.append((str(item.path), str(err).split(": ", 1)[-1]))
                    if item.name in sinks:
                        sinks.pop(item.name).close(keep=False)
                    continue
                summary.written[item.name] = summary.written.get(item.name, 0) + 1
                if keep:
                    summary.depths.append(depth)
    finally:
        for sink in sinks.values():
            sink.close()
        bar.close()
    summary.seconds = time.perf_counter() - started
    metadata = {
        **predictor.metadata(),
        "units": "metres" if predictor.scale == "metric" else
                 "relative (monocular training: one unknown scale per sequence)",
        "depth_png": f"uint16, depth x {png_scale or PNG_DEPTH_SCALE:g}, 0 = none",
        "depth_png_scale": png_scale or PNG_DEPTH_SCALE,
        "depth_png_capped_pixels": clipped,
        "disparity_colour": {"cmap": cmap, "normalised": f"per frame, min to {percentile:g}th percentile"},
        "video_frame_files": frame_files,
        "side_by_side_codec": VIDEO_CODECS[codec] if sinks_used else None,
        "speed": summary.speed(),
        "written": summary.written,
        "failed": [{"input": p, "reason": r} for p, r in summary.failed],
        "ignored": summary.ignored,
    }
    atomic_write_json(out / "predict.json", metadata)
    return summary
