"""``method.dataset: folder``: training on your own camera's frames.

A sequence is a folder of consecutive frames (sorted by file name) or a video file, whose frames
are extracted once with OpenCV into ``data.folder.cache`` as JPEGs of ``data.folder.jpeg_quality``
(95: under a third of PNG's size, read 2.6 times as fast, about one grey level from the decoded
frame: ``python -m benchmarks video_cache``). Every ``stride``-th frame is kept. One
camera for every sequence: ``data.folder.intrinsics`` is a YAML file with ``fx, fy, cx, cy`` in
pixels plus ``width, height`` (the image size they are for; frames of another size with the same
aspect ratio are fine, the intrinsics scale with the image), or normalised values (``fx / width``,
``cx / width``, ``fy / height``, ``cy / height``) with ``normalised: true``.

The split lists are generated (``<cache>/splits/{train,val}_files.txt``, one ``<sequence index>
<frame position>`` per line): in each sequence, every frame whose neighbours ``method.frames``
exist is a sample, the last ``val_fraction`` of them validation. There is no ground truth, so the
trainer validates on its loss and there is no test split.

``check_sequence`` catches the usual mistakes before training starts, each with what to do:
fewer than three frames, frames of different sizes, intrinsics that look unnormalised or
normalised with the wrong image size, and too little motion between consecutive frames.
"""

from __future__ import annotations

import hashlib
import json
import os
import shutil
from dataclasses import dataclass
from pathlib import Path
from typing import Any, Sequence

import cv2
import numpy as np
import yaml
from PIL import Image
from tqdm import tqdm

from dipe.data.calib import Camera
from dipe.data.errors import DataError
from dipe.data.images import read_bgr
from dipe.data.source import FrameSource
from dipe.data.splits import SplitLine, read_split_file, write_split_file

__all__ = ["IMAGE_EXTENSIONS", "VIDEO_EXTENSIONS", "FolderIntrinsics", "read_intrinsics",
           "write_intrinsics", "extract_video", "list_frames", "sequence_frames", "check_sequence",
           "motion_level", "folder_split_lines", "FolderSource", "build_folder_source",
           "write_video", "video_from_world"]

IMAGE_EXTENSIONS = (".png", ".jpg", ".jpeg", ".bmp", ".tif", ".tiff", ".webp")
VIDEO_EXTENSIONS = (".mp4", ".avi", ".mov", ".mkv", ".webm", ".m4v", ".mpg", ".mpeg")
MIN_FRAMES = 3
# a principal point this far (as a fraction of the image) from the centre, or pixel focal lengths
# whose ratio fx/fy is outside [1/ASPECT_TOLERANCE, ASPECT_TOLERANCE], is not a real camera's
CENTRE_TOLERANCE = 0.3
ASPECT_TOLERANCE = 1.25
MOTION_PAIRS = 32  # consecutive pairs the motion check looks at (evenly spread)
MOTION_SIZE = (128, 96)  # the size frames are compared at (W, H)
JPEG_QUALITY = 95  # of a video's extracted frames (data.folder.jpeg_quality)
# their chroma kept at full resolution: a video's frames are chroma-subsampled already, and
# OpenCV's default 4:2:0 on another grid adds its own loss (benchmarks/video_cache.py)
JPEG_SAMPLING = "4:4:4"
_JPEG_PARAMS = [cv2.IMWRITE_JPEG_SAMPLING_FACTOR, cv2.IMWRITE_JPEG_SAMPLING_FACTOR_444]


# ----------------------------------------------------------------------------------------------
# Intrinsics
# ----------------------------------------------------------------------------------------------
@dataclass(frozen=True)
class FolderIntrinsics:
    """The camera of a folder dataset: ``K_normalised`` (3,3) (first row / width, second / height),
    ``size`` (width, height) the pixel values were given for (None when given normalised)."""

    K_normalised: np.ndarray
    size: tuple[int, int] | None
    source: str

    def camera(self, size: tuple[int, int]) -> Camera:
        """The pixel camera of an image of ``size`` (width, height)."""
        K = np.array(self.K_normalised, dtype=np.float64, copy=True)
        K[0, :] *= size[0]
        K[1, :] *= size[1]
        K[2, :] = (0.0, 0.0, 1.0)
        return Camera(K=K, size=tuple(size), baseline=0.0, source=self.source, check_size=True)


def _number(values: dict, key: str, path: Path) -> float:
    if key not in values:
        raise DataError(f"{path}: missing key {key!r} (an intrinsics file needs fx, fy, cx, cy and "
                        "width, height, or `normalised: true`)")
    value = values[key]
    if isinstance(value, bool) or not isinstance(value, (int, float)) or not np.isfinite(value):
        raise DataError(f"{path}: key {key!r} = {value!r} is not a number")
    return float(value)


def read_intrinsics(path: str | Path) -> FolderIntrinsics:
    """Read an intrinsics YAML (see the module docstring); checks values that cannot be right."""
    path = Path(path)
    if not path.is_file():
        raise DataError(f"{path}: no such intrinsics file (set data.folder.intrinsics in params.yaml)")
    try:
        values = yaml.safe_load(path.read_text())
    except yaml.YAMLError as err:
        raise DataError(f"{path}: not a YAML file: {str(err).splitlines()[0]}") from None
    if not isinstance(values, dict):
        raise DataError(f"{path}: expected a mapping with fx, fy, cx, cy, got {type(values).__name__}")
    known = {"fx", "fy", "cx", "cy", "width", "height", "normalised"}
    for key in values:
        if key not in known:
            raise DataError(f"{path}: unknown key {key!r} (known: {', '.join(sorted(known))})")
    fx, fy, cx, cy = (_number(values, k, path) for k in ("fx", "fy", "cx", "cy"))
    if fx <= 0 or fy <= 0:
        raise DataError(f"{path}: focal lengths must be > 0, got fx={fx}, fy={fy}")
    normalised = values.get("normalised", False)
    if not isinstance(normalised, bool):
        raise DataError(f"{path}: key 'normalised' = {normalised!r}: expected true or false")
    if normalised:
        if "width" in values or "height" in values:
            raise DataError(f"{path}: give either normalised values or width/height, not both")
        if max(cx, cy) > 1.5 or max(fx, fy) > 20:
            raise DataError(
                f"{path}: says `normalised: true` but fx={fx:g}, fy={fy:g}, cx={cx:g}, cy={cy:g} look "
                "like pixels (normalised cx, cy are near 0.5); drop `normalised` and give width, "
                "height, or divide fx, cx by the width and fy, cy by the height")
        size = None
        K = np.array([[fx, 0.0, cx], [0.0, fy, cy], [0.0, 0.0, 1.0]])
    else:
        if "width" not in values or "height" not in values:
            hint = (" (they look normalised: add `normalised: true`)" if max(cx, cy) <= 1.5
                    else "")
            raise DataError(f"{path}: pixel intrinsics need the image size they are for: add "
                            f"width and height{hint}")
        width, height = (_number(values, k, path) for k in ("width", "height"))
        if width != int(width) or height != int(height) or width < 1 or height < 1:
            raise DataError(f"{path}: width, height = {width:g}, {height:g}: not a positive image size")
        if max(cx, cy) <= 1.5:  # a principal point in pixels is far above 1
            raise DataError(
                f"{path}: fx={fx:g}, fy={fy:g}, cx={cx:g}, cy={cy:g} look normalised, not pixels of a "
                f"{int(width)}x{int(height)} image; add `normalised: true` and remove width, height")
        size = (int(width), int(height))
        K = np.array([[fx / width, 0.0, cx / width], [0.0, fy / height, cy / height], [0.0, 0.0, 1.0]])
    return FolderIntrinsics(K_normalised=K, size=size, source=str(path))


def write_intrinsics(path: str | Path, K: np.ndarray, size: tuple[int, int]) -> Path:
    """Write pixel intrinsics (3,3) of an image of ``size`` (width, height) as an intrinsics YAML."""
    from dipe.io import atomic_write_text

    text = yaml.safe_dump({"fx": float(K[0, 0]), "fy": float(K[1, 1]), "cx": float(K[0, 2]),
                           "cy": float(K[1, 2]), "width": int(size[0]), "height": int(size[1])},
                          sort_keys=False)
    return atomic_write_text(path, text)


def check_intrinsics(intrinsics: FolderIntrinsics, frame_size: tuple[int, int], where: str) -> None:
    """The intrinsics fit frames of ``frame_size`` (width, height): same aspect ratio as the size
    they were given for, principal point near the centre, square-ish pixels."""
    K = intrinsics.K_normalised
    w, h = frame_size
    if intrinsics.size is not None:
        cw, ch = intrinsics.size
        if abs(cw / ch - w / h) > 0.01 * (w / h):
            raise DataError(
                f"{intrinsics.source}: the intrinsics are for a {cw}x{ch} image but the frames of "
                f"{where} are {w}x{h} (another aspect ratio: cropped?); calibrate at the frames' size "
                "or set width, height to the size the calibration was made for")
    cx, cy = K[0, 2], K[1, 2]
    if abs(cx - 0.5) > CENTRE_TOLERANCE or abs(cy - 0.5) > CENTRE_TOLERANCE:
        how = (f"the principal point ({cx * w:.1f}, {cy * h:.1f}) px" if intrinsics.size is None
               else f"cx, cy at ({cx:.2f}, {cy:.2f}) of the {intrinsics.size[0]}x{intrinsics.size[1]} image")
        raise DataError(
            f"{intrinsics.source}: {how} is far from the centre of the {w}x{h} frames of {where}: "
            "were the values normalised with another image size (or width, height wrong)? "
            "Normalise fx, cx by the width and fy, cy by the height of the frames")
    ratio = (K[0, 0] * w) / (K[1, 1] * h)  # pixel fx / fy: about 1 for real cameras
    if not 1 / ASPECT_TOLERANCE <= ratio <= ASPECT_TOLERANCE:
        raise DataError(
            f"{intrinsics.source}: for the {w}x{h} frames of {where} the focal lengths are "
            f"fx={K[0, 0] * w:.1f} px, fy={K[1, 1] * h:.1f} px (ratio {ratio:.2f}, real cameras have "
            "about 1): were fx, fy normalised with the wrong image size (width and height swapped?)")


# ----------------------------------------------------------------------------------------------
# Frames: folders and videos
# ----------------------------------------------------------------------------------------------
def list_frames(folder: Path) -> list[Path]:
    """The image files of ``folder``, sorted by name."""
    if not folder.is_dir():
        raise DataError(f"{folder}: no such folder of frames (data.folder.sequences)")
    return sorted(p for p in folder.iterdir() if p.is_file() and p.suffix.lower() in IMAGE_EXTENSIONS)


def _video_key(video: Path, quality: int) -> str:
    """What a video's cache is valid for: the file (path, size, modification time) and the JPEG
    quality of its frames; any change gives another cache folder."""
    stat = video.stat()
    text = f"{video.resolve()}|{stat.st_size}|{stat.st_mtime_ns}|jpeg{quality}|{JPEG_SAMPLING}"
    return hashlib.sha256(text.encode()).hexdigest()[:12]


def _pid_alive(pid: int) -> bool:
    try:
        os.kill(pid, 0)
    except ProcessLookupError:
        return False
    except PermissionError:
        return True
    return True


def _remove_stale_caches(video: Path, keep: Path) -> None:
    """Remove the other caches of ``video`` (an earlier version of the file, another quality) and
    the temporary folders of extractions of it whose process is gone."""
    for entry in keep.parent.iterdir():
        if entry == keep or not entry.is_dir() or not entry.name.lstrip(".").startswith(f"{video.stem}-"):
            continue
        if entry.name.startswith("."):  # .<stem>-<key>.tmp<pid>: an extraction's work folder
            pid = entry.name.rpartition(".tmp")[2]
            stale = pid.isdigit() and not _pid_alive(int(pid))
        else:
            stamp = entry / "done.json"
            stale = stamp.is_file() and json.loads(stamp.read_text()).get("video") == str(video.resolve())
        if stale:
            shutil.rmtree(entry, ignore_errors=True)


def extract_video(video: str | Path, cache: str | Path, progress: bool = True,
                  quality: int = JPEG_QUALITY) -> Path:
    """Extract every frame of ``video`` as a JPEG of ``quality`` into a folder under ``cache``
    (once: the folder is reused while the video file and the quality are the same). Returns it.

    The frames are written into a temporary folder that is renamed into place with its
    ``done.json`` when complete, so an interrupted extraction leaves no folder that is taken for a
    cache; the caches of earlier versions of the file or another quality are removed then.
    """
    from dipe.io import atomic_write_json

    video = Path(video)
    if not video.is_file():
        raise DataError(f"{video}: no such video file (data.folder.sequences)")
    folder = Path(cache) / "videos" / f"{video.stem}-{_video_key(video, quality)}"
    if (folder / "done.json").is_file():
        return folder
    capture = cv2.VideoCapture(str(video))
    if not capture.isOpened():
        raise DataError(f"{video}: OpenCV cannot open this video (unsupported codec or not a video)")
    work = folder.with_name(f".{folder.name}.tmp{os.getpid()}")
    shutil.rmtree(work, ignore_errors=True)
    work.mkdir(parents=True)
    total = int(capture.get(cv2.CAP_PROP_FRAME_COUNT)) or None
    count = 0
    try:
        with tqdm(total=total, desc=f"extract {video.name}", unit="frame", disable=not progress) as bar:
            while True:
                ok, frame = capture.read()
                if not ok:
                    break
                path = work / f"{count:06d}.jpg"
                if not cv2.imwrite(str(path), frame, [cv2.IMWRITE_JPEG_QUALITY, int(quality), *_JPEG_PARAMS]):
                    raise DataError(f"{path}: cannot write the extracted frame")
                count += 1
                bar.update(1)
        if count == 0:
            raise DataError(f"{video}: no frame could be read from this video")
        atomic_write_json(work / "done.json", {"video": str(video.resolve()), "frames": count,
                                               "format": "jpeg", "quality": int(quality),
                                               "sampling": JPEG_SAMPLING})
        if folder.exists() and not (folder / "done.json").is_file():
            shutil.rmtree(folder)  # an incomplete folder left by an older version of this code
        try:
            work.rename(folder)
        except OSError:  # another process finished the same extraction first
            if not (folder / "done.json").is_file():
                raise
    finally:
        capture.release()
        shutil.rmtree(work, ignore_errors=True)
    _remove_stale_caches(video, folder)
    return folder


def sequence_frames(sequence: str | Path, cache: str | Path, stride: int, progress: bool = True,
                    quality: int = JPEG_QUALITY) -> list[Path]:
    """The kept frames (every ``stride``-th) of a sequence: a folder of frames or a video (its
    frames extracted as JPEGs of ``quality``)."""
    sequence = Path(sequence)
    if sequence.suffix.lower() in VIDEO_EXTENSIONS:
        folder = extract_video(sequence, cache, progress, quality)
    else:
        folder = sequence
    return list_frames(folder)[::stride]


def _frame_size(path: Path) -> tuple[int, int]:
    try:
        with Image.open(path) as image:
            return image.size
    except (OSError, ValueError) as err:
        raise DataError(f"{path}: cannot read the image ({err})") from None


def _grey_small(path: Path) -> np.ndarray:
    image = read_bgr(path)
    grey = cv2.cvtColor(image, cv2.COLOR_BGR2GRAY)
    return cv2.resize(grey, MOTION_SIZE, interpolation=cv2.INTER_AREA).astype(np.float32)


def motion_level(frames: Sequence[Path], pairs: int = MOTION_PAIRS) -> float:
    """Median over up to ``pairs`` evenly spread consecutive pairs of the mean absolute
    grey-level difference (0-255) between the two frames (compared at ``MOTION_SIZE``)."""
    if len(frames) < 2:
        return 0.0
    starts = np.unique(np.linspace(0, len(frames) - 2, min(pairs, len(frames) - 1)).round().astype(int))
    diffs = [float(np.mean(np.abs(_grey_small(frames[i + 1]) - _grey_small(frames[i])))) for i in starts]
    return float(np.median(diffs))


def check_sequence(frames: Sequence[Path], name: str, intrinsics: FolderIntrinsics, stride: int,
                   min_motion: float, min_frames: int = MIN_FRAMES, progress: bool = False) -> tuple[int, int]:
    """Check one sequence's kept frames; returns their size (width, height).

    Raises a DataError saying what to do when the sequence has fewer than ``min_frames`` frames,
    frames of different sizes, intrinsics that do not fit the frames (``check_intrinsics``), or a
    motion level (``motion_level``) below ``min_motion``.
    """
    if len(frames) < min_frames:
        raise DataError(
            f"{name}: {len(frames)} frame(s) after stride {stride}; training needs at least "
            f"{min_frames} consecutive frames per sequence (add frames or lower data.folder.stride)")
    size = None
    for path in tqdm(frames, desc=f"check {Path(name).name}", unit="frame", disable=not progress):
        frame_size = _frame_size(path)
        if size is None:
            size = frame_size
        elif frame_size != size:
            raise DataError(f"{path}: frame is {frame_size[0]}x{frame_size[1]} but {frames[0]} is "
                            f"{size[0]}x{size[1]}; all frames of a sequence must have one size "
                            "(resize or crop them alike)")
    check_intrinsics(intrinsics, size, name)
    if min_motion > 0:
        level = motion_level(frames)
        if level < min_motion:
            raise DataError(
                f"{name}: consecutive frames barely differ (median mean absolute difference "
                f"{level:.2f} grey levels < data.folder.min_motion = {min_motion:g}): the camera "
                f"hardly moves between frames; use a larger data.folder.stride (now {stride}, try "
                f"{stride * max(2, int(np.ceil(min_motion / max(level, 1e-3))))}) or drop the still parts")
    return size


# ----------------------------------------------------------------------------------------------
# Split lists and the FrameSource
# ----------------------------------------------------------------------------------------------
def folder_split_lines(lengths: Sequence[int], offsets: Sequence[int], val_fraction: float
                       ) -> dict[str, list[str]]:
    """``{"train": [...], "val": [...]}`` of ``"<sequence> <position>"`` lines: the positions of
    each sequence whose neighbours ``offsets`` exist, the last ``val_fraction`` of them (rounded
    half up; at least one and not all when there are two or more) for validation."""
    lo, hi = -min(offsets), max(offsets)
    out: dict[str, list[str]] = {"train": [], "val": []}
    for seq, length in enumerate(lengths):
        positions = list(range(lo, length - hi))
        n_val = int(np.floor(val_fraction * len(positions) + 0.5))  # rounded half up
        if len(positions) >= 2:
            n_val = min(max(n_val, 1), len(positions) - 1)
        else:
            n_val = 0
        cut = len(positions) - n_val
        out["train"].extend(f"{seq} {p}" for p in positions[:cut])
        out["val"].extend(f"{seq} {p}" for p in positions[cut:])
    return out


@dataclass(frozen=True)
class _FolderLine:
    line: SplitLine
    sequence: int
    position: int


class FolderSource(FrameSource):
    """Samples of a folder dataset: ``frames[s]`` the kept frames of sequence ``s``, ``sizes[s]``
    their (width, height), ``lines`` the parsed split lines."""

    dataset = "folder"

    def __init__(self, frames: Sequence[Sequence[Path]], sizes: Sequence[tuple[int, int]],
                 intrinsics: FolderIntrinsics, lines: Sequence[SplitLine]) -> None:
        self.frames = [list(f) for f in frames]
        self.sizes = list(sizes)
        self.intrinsics = intrinsics
        self.lines = []
        for line in lines:
            try:
                sequence, position = int(line.fields[0]), int(line.fields[1])
            except ValueError:
                raise line.error("expected '<sequence index> <frame position>'") from None
            if not 0 <= sequence < len(self.frames):
                raise line.error(f"sequence {sequence} does not exist ({len(self.frames)} sequences)")
            self.lines.append(_FolderLine(line, sequence, position))

    def frame_location(self, index: int, offset: int = 0, partner: bool = False) -> tuple[str, str]:
        if partner:
            raise self.line(index).error("a folder dataset has no stereo partner (supervision: mono)")
        sample = self.lines[index]
        frames = self.frames[sample.sequence]
        position = sample.position + offset
        if not 0 <= position < len(frames):
            raise self.line(index).error(f"neighbour {offset:+d} is outside the sequence "
                                         f"({len(frames)} frames)")
        path = frames[position]
        return str(path.parent), path.name

    def camera(self, index: int, partner: bool = False) -> Camera:
        return self.intrinsics.camera(self.sizes[self.lines[index].sequence])

    def group(self, index: int) -> int:
        return self.lines[index].sequence


def _resolve(cfg: Any, path: str) -> Path:
    p = Path(path)
    return p if p.is_absolute() else Path(cfg.base_dir) / p


def build_folder_source(cfg: Any, split: str, progress: bool = True) -> FolderSource:
    """The FolderSource of ``split`` ("train" | "val") of ``cfg.data.folder``: frames listed (videos
    extracted), every sequence checked (``check_sequence``), the split lists written under
    ``<cache>/splits/`` and read back."""
    folder = cfg.data.folder
    if split not in ("train", "val"):
        raise DataError(f"dataset 'folder' has no {split!r} split (train and val only; it has no "
                        "ground truth to test against: use `python -m dipe predict` to look at depth)")
    if not folder.sequences:
        raise DataError("data.folder.sequences is empty: list the folders of frames or videos to "
                        "train on in params.yaml (or --set data.folder.sequences=[path])")
    if not folder.intrinsics:
        raise DataError("data.folder.intrinsics is not set: give the YAML with the camera's fx, fy, "
                        "cx, cy (see the README, 'Your own data')")
    intrinsics = read_intrinsics(_resolve(cfg, folder.intrinsics))
    cache = _resolve(cfg, folder.cache)
    offsets = list(cfg.method.frames)
    min_frames = max(MIN_FRAMES, max(offsets) - min(offsets) + 1)
    frames, sizes = [], []
    for sequence in folder.sequences:
        path = _resolve(cfg, sequence)
        kept = sequence_frames(path, cache, folder.stride, progress, folder.jpeg_quality)
        sizes.append(check_sequence(kept, str(path), intrinsics, folder.stride, folder.min_motion,
                                    min_frames, progress and len(kept) > 200))
        frames.append(kept)
    lines = folder_split_lines([len(f) for f in frames], offsets, folder.val_fraction)
    listing = "".join(f"{i} {_resolve(cfg, s)}\n" for i, s in enumerate(folder.sequences))
    digest = hashlib.sha256((listing + json.dumps([folder.stride, offsets, folder.val_fraction])).encode())
    splits_dir = cache / "splits" / digest.hexdigest()[:12]
    for name, generated in lines.items():  # rewritten each time: the folders may have grown
        write_split_file(splits_dir / f"{name}_files.txt", generated)
    from dipe.io import atomic_write_text

    atomic_write_text(splits_dir / "sequences.txt", listing)
    split_lines = read_split_file(splits_dir / f"{split}_files.txt", (2,))
    if not split_lines:
        raise DataError(f"{splits_dir / f'{split}_files.txt'}: the {split} split is empty (the "
                        f"sequences are too short for frames {offsets}; add frames)")
    return FolderSource(frames, sizes, intrinsics, split_lines)


# ----------------------------------------------------------------------------------------------
# Writing a video (the stand-in for a phone video)
# ----------------------------------------------------------------------------------------------
def write_video(frames: Sequence[np.ndarray], path: str | Path, fps: float = 10.0) -> Path:
    """Write (H,W,3) uint8 RGB frames of one size as an MP4 (``mp4v``) video."""
    path = Path(path)
    if not frames:
        raise DataError(f"{path}: no frames to write")
    height, width = frames[0].shape[:2]
    path.parent.mkdir(parents=True, exist_ok=True)
    tmp = path.with_name(f".{path.stem}.tmp{path.suffix}")
    writer = cv2.VideoWriter(str(tmp), cv2.VideoWriter_fourcc(*"mp4v"), float(fps), (width, height))
    if not writer.isOpened():
        raise DataError(f"{path}: OpenCV cannot write an mp4v video here")
    for frame in frames:
        if frame.shape[:2] != (height, width):
            writer.release()
            tmp.unlink(missing_ok=True)
            raise DataError(f"{path}: frames of different sizes {frame.shape[:2]} and {(height, width)}")
        writer.write(cv2.cvtColor(np.ascontiguousarray(frame), cv2.COLOR_RGB2BGR))
    writer.release()
    tmp.replace(path)
    return path


def video_from_world(cfg: Any, out_video: str | Path, out_intrinsics: str | Path, drive: int = 0,
                     fps: float = 10.0) -> tuple[Path, Path, int]:
    """The stand-in for a phone video: the left-camera frames of drive number ``drive`` (sorted)
    of the KITTI-format world at ``cfg.data_path("kitti_raw")`` (the synthetic world, or real
    KITTI) as an MP4, and its camera (``P_rect_02``) as an intrinsics YAML.
    Returns (video, intrinsics, frames written)."""
    from dipe.data.images import read_rgb
    from dipe.data.kitti import load_kitti_calibration

    root = cfg.data_path("kitti_raw")
    drives = sorted(p for p in root.glob("*/*_sync") if (p / "image_02" / "data").is_dir())
    if not drives:
        raise DataError(f"{root}: no <date>/<drive>_sync/image_02/data folders (generate the world: "
                        f"python -m dipe synth --profile {cfg.profile})")
    if not 0 <= drive < len(drives):
        raise DataError(f"--drive {drive}: the world has {len(drives)} drives (0..{len(drives) - 1})")
    frames = list_frames(drives[drive] / "image_02" / "data")
    camera = load_kitti_calibration(drives[drive].parent).camera(2)
    video = write_video([read_rgb(p) for p in frames], out_video, fps)
    intrinsics = write_intrinsics(out_intrinsics, camera.K, camera.size)
    return video, intrinsics, len(frames)
