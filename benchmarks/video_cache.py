"""Training's video cache (``dipe.data.folder``): its size, its read speed and its error, JPEG vs PNG.

A video of the synthetic world's left-camera frames (``--profile``'s world; 300 frames of the
drives in order, at 416x128) is written as an MP4 (``write_video``, as ``data video-from-world``
does) and its frames are cached three ways into a temporary folder: PNG (lossless: the cache
before JPEG, and the reference), and JPEG at quality 95 with OpenCV's default 4:2:0 chroma and
with full 4:4:4 chroma. Per format:

- ``bytes``: the cache's size on disk (the frames' files);
- ``extract_s``: decoding the video and writing every frame (one timed run: it is the once-only
  cost of a new video);
- ``read_fps``: frames per second of loading cached frames (``dipe.data.images.read_bgr``, what
  the loader does with a frame the in-memory frame cache does not hold; median of repeats);
- ``mean_abs_error``: the mean absolute difference in [0, 255] from the PNG frames (the decoded
  video), ``max_abs_error`` the largest.

The 4:2:0 row is OpenCV's default; ``dipe.data.folder.extract_video`` writes the one that
``JPEG_SAMPLING`` names.
"""

from __future__ import annotations

import tempfile
import time
from pathlib import Path

import numpy as np

from benchmarks.common import Settings, mini_config, table, timed

NAME = "video_cache"
SIZE = (416, 128)  # (W, H): the mini profile's training size
FRAMES = 300
QUALITY = 95


def _world_frames(profile: str, count: int) -> list[np.ndarray]:
    """The first ``count`` left-camera frames of the world's drives (in order), RGB at ``SIZE``."""
    import cv2

    from dipe.data.folder import list_frames
    from dipe.data.images import read_rgb

    root = mini_config(profile=profile).data_path("kitti_raw")
    paths = [p for drive in sorted(root.glob("*/*_sync")) for p in list_frames(drive / "image_02" / "data")]
    if len(paths) < count:
        raise SystemExit(f"{root}: {len(paths)} frames, the benchmark needs {count} (generate the "
                         f"world: python -m dipe synth --profile {profile})")
    return [cv2.resize(read_rgb(p), SIZE, interpolation=cv2.INTER_AREA) for p in paths[:count]]


def _decoded(video: Path) -> list[np.ndarray]:
    import cv2

    capture = cv2.VideoCapture(str(video))
    frames = []
    ok, frame = capture.read()
    while ok:
        frames.append(frame)
        ok, frame = capture.read()
    capture.release()
    return frames


def _write_frames(frames: list[np.ndarray], folder: Path, ext: str, params: list[int]) -> list[Path]:
    import cv2

    folder.mkdir(parents=True)
    paths = [folder / f"{k:06d}{ext}" for k in range(len(frames))]
    for path, frame in zip(paths, frames):
        cv2.imwrite(str(path), frame, params)
    return paths


def run(settings: Settings) -> dict:
    import cv2

    from dipe.data.folder import JPEG_SAMPLING, extract_video, list_frames, write_video
    from dipe.data.images import read_bgr

    count = 12 if settings.quick else FRAMES
    formats = {"png": (".png", []),
               "jpeg95_420": (".jpg", [cv2.IMWRITE_JPEG_QUALITY, QUALITY,
                                       cv2.IMWRITE_JPEG_SAMPLING_FACTOR, cv2.IMWRITE_JPEG_SAMPLING_FACTOR_420]),
               "jpeg95_444": (".jpg", [cv2.IMWRITE_JPEG_QUALITY, QUALITY,
                                       cv2.IMWRITE_JPEG_SAMPLING_FACTOR, cv2.IMWRITE_JPEG_SAMPLING_FACTOR_444])}
    rows = []
    with tempfile.TemporaryDirectory(prefix=".bench_video_cache_") as tmp:
        video = write_video(_world_frames(settings.profile, count), Path(tmp) / "world.mp4", fps=10.0)
        start = time.perf_counter()
        reference = _decoded(video)
        decode_s = time.perf_counter() - start
        cached = {}
        for name, (ext, params) in formats.items():
            start = time.perf_counter()
            cached[name] = _write_frames(_decoded(video), Path(tmp) / name, ext, params)
            cached[name + "_extract_s"] = time.perf_counter() - start
        start = time.perf_counter()
        library = list_frames(extract_video(video, Path(tmp) / "cache", progress=False, quality=QUALITY))
        library_s = time.perf_counter() - start
        for name in formats:
            paths = cached[name]
            errors = [np.abs(read_bgr(p).astype(np.int16) - ref) for p, ref in zip(paths, reference)]
            reading = timed(lambda: [read_bgr(p) for p in paths], settings.reps())
            rows.append({"format": name, "frames": len(paths),
                         "bytes": sum(p.stat().st_size for p in paths),
                         "extract_s": cached[name + "_extract_s"],
                         "read_fps": len(paths) / reading[settings.clock]["median"],
                         "read_timing": reading,
                         "mean_abs_error": float(np.mean([e.mean() for e in errors])),
                         "max_abs_error": int(max(e.max() for e in errors))})
        library_bytes = sum(p.stat().st_size for p in library)
        same = [name for name in formats if name != "png" and sum(
            p.stat().st_size for p in cached[name]) == library_bytes]
    png = rows[0]
    for row in rows:
        row["bytes_vs_png"] = row["bytes"] / png["bytes"]
        row["read_vs_png"] = row["read_fps"] / png["read_fps"]
    return {"profile": settings.profile, "size": list(SIZE), "frames": count, "quality": QUALITY,
            "clock": settings.clock, "decode_s": decode_s, "rows": rows,
            "library": {"sampling": JPEG_SAMPLING, "bytes": library_bytes, "extract_s": library_s,
                        "same_bytes_as": same}}


def report(result: dict) -> str:
    w, h = result["size"]
    rows = [[r["format"], f"{r['bytes'] / 1e6:.2f}", f"{r['bytes_vs_png']:.2f}",
             f"{r['bytes'] / r['frames'] / 1e3:.1f}", f"{r['extract_s']:.2f}", f"{r['read_fps']:.0f}",
             f"{r['read_vs_png']:.2f}", f"{r['mean_abs_error']:.2f}", str(r["max_abs_error"])]
            for r in result["rows"]]
    library = result["library"]
    return "\n".join([
        f"the video cache of {result['frames']} frames of {w}x{h} ({result['profile']} world, MP4 "
        f"decoded in {result['decode_s']:.2f} s); read: frames per {result['clock']} second",
        table(rows, ["format", "MB", "x PNG", "kB/frame", "extract s", "read fps", "x PNG",
                     "mean |err|", "max |err|"]),
        f"extract_video (sampling {library['sampling']}): {library['bytes'] / 1e6:.2f} MB in "
        f"{library['extract_s']:.2f} s (same bytes as: {', '.join(library['same_bytes_as']) or 'none'})"])
