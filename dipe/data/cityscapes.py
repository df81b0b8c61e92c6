"""Cityscapes: frames, cameras, depth from disparity, the object/background masks of Table VI.

On disk (``<cityscapes>/``)::

    leftImg8bit_sequence/<split>/<city>/<city>_<seq:06d>_<frame:06d>_leftImg8bit.png   30-frame snippets
    rightImg8bit_sequence/<split>/<city>/<city>_<seq>_<frame>_rightImg8bit.png
    disparity/<split>/<city>/<city>_<seq>_<frame>_disparity.png        uint16; p > 0: d = (p - 1) / 256
    camera/<split>/<city>/<city>_<seq>_<frame>_camera.json             {"extrinsic": {"baseline"}, "intrinsic": {"fx","fy","u0","v0"}}
    gtFine/<split>/<city>/<city>_<seq>_<frame>_gtFine_labelIds.png     official label ids

Disparity, camera and labels exist for the annotated (20th) frame of each snippet; any other frame
uses its snippet's camera file. The bottom quarter of every image (the ego car's bonnet; 256 of
1024 rows) is dropped before anything else, which leaves the principal point where it was.
"""

from __future__ import annotations

import json
import re
from dataclasses import dataclass
from functools import lru_cache
from pathlib import Path

import numpy as np

from dipe.data.calib import Camera
from dipe.data.errors import DataError
from dipe.data.images import png_size, read_uint16_png
from dipe.data.source import FrameSource
from dipe.data.splits import CITYSCAPES_ANNOTATED, CITYSCAPES_SNIPPET, SplitLine

__all__ = ["CityscapesLine", "parse_cityscapes_line", "cityscapes_path", "crop_rows", "crop_bottom",
           "read_camera_json", "cityscapes_camera", "camera_json_for", "depth_from_disparity",
           "read_disparity_depth", "OBJECT_LABEL_IDS", "NOMINAL_K_NORMALISED", "object_background_masks",
           "CityscapesSource"]

OFFICIAL_SPLITS = ("train", "val", "test", "train_extra")

# The objects of Table VI as official labelIds (person 24, rider 25, car 26, truck 27, bus 28,
# caravan 29, trailer 30, train 31, motorcycle 32, bicycle 33), two readings (the config key
# ``evaluate.cityscapes_objects``): "code", the authors' released evaluation (``23 < id < 33``,
# bicycle left out: the default, what the tables measured), and "text", the paper's list (24-33).
OBJECT_LABEL_IDS: dict[str, tuple[int, ...]] = {"code": tuple(range(24, 33)), "text": tuple(range(24, 34))}

# The nominal Cityscapes camera of the authors' loader (datasets/cityscapes_dataset.py): fx, fy,
# cy in pixels of the 2048 x 1024 image; after dropping the bottom 256 rows the normalised K is
# [[fx/2048, 0, 0.5], [0, fy/768, cy/768]] (principal point x at the centre), one K for every
# image. The synthetic world's cameras are this camera scaled to the world's size (with a
# +-0.5 % per-city variation), so the same normalised K is its nominal camera too.
NOMINAL_FX, NOMINAL_FY, NOMINAL_CY = 2262.52, 2265.3017905988554, 513.137
NOMINAL_WIDTH, NOMINAL_CROPPED_HEIGHT = 2048, 768
NOMINAL_K_NORMALISED: tuple[tuple[float, ...], ...] = (
    (NOMINAL_FX / NOMINAL_WIDTH, 0.0, 0.5),
    (0.0, NOMINAL_FY / NOMINAL_CROPPED_HEIGHT, NOMINAL_CY / NOMINAL_CROPPED_HEIGHT),
    (0.0, 0.0, 1.0),
)

_SUFFIX = {
    "left": ("leftImg8bit_sequence", "leftImg8bit.png"),
    "right": ("rightImg8bit_sequence", "rightImg8bit.png"),
    "disparity": ("disparity", "disparity.png"),
    "camera": ("camera", "camera.json"),
    "labelIds": ("gtFine", "gtFine_labelIds.png"),
}


@dataclass(frozen=True)
class CityscapesLine:
    split: str
    city: str
    seq: int
    frame: int
    line: SplitLine


def parse_cityscapes_line(line: SplitLine) -> CityscapesLine:
    """``<official_split> <city> <seq> <frame>`` (ours) or the authors'
    ``<official_split>/<city> <seq><frame> l`` -> CityscapesLine."""
    f = line.fields
    if len(f) == 3 and "/" in f[0] and len(f[1]) == 12 and f[1].isdigit():
        split, city = f[0].split("/", 1)
        seq, frame = f[1][:6], f[1][6:]
    elif len(f) == 4:
        split, city, seq, frame = f
    else:
        raise line.error("expected '<official_split> <city> <seq:06d> <frame:06d>'")
    if split not in OFFICIAL_SPLITS:
        raise line.error(f"split {split!r} is not one of {', '.join(OFFICIAL_SPLITS)}")
    if not (seq.isdigit() and frame.isdigit()):
        raise line.error(f"sequence {seq!r} / frame {frame!r} are not non-negative integers")
    return CityscapesLine(split, city, int(seq), int(frame), line)


def cityscapes_path(root: Path, kind: str, split: str, city: str, seq: int, frame: int) -> Path:
    """Path of one file of kind left | right | disparity | camera | labelIds."""
    folder, suffix = _SUFFIX[kind]
    return Path(root) / folder / split / city / f"{city}_{seq:06d}_{frame:06d}_{suffix}"


def crop_rows(height: int) -> int:
    """Rows kept after dropping the bottom quarter (768 of 1024)."""
    return height - height // 4


def crop_bottom(image: np.ndarray) -> np.ndarray:
    """Drop the bottom quarter of the rows of (H,W,...) (a view)."""
    return image[:crop_rows(image.shape[0])]


def read_camera_json(path: str | Path) -> dict[str, float]:
    """fx, fy, u0, v0, baseline of a camera file, or an error naming the file and the key."""
    path = Path(path)
    if not path.is_file():
        raise DataError(f"{path}: no such camera file")
    try:
        data = json.loads(path.read_text())
    except json.JSONDecodeError as err:
        raise DataError(f"{path}: not valid JSON: {err}") from None
    out = {}
    for section, keys in (("intrinsic", ("fx", "fy", "u0", "v0")), ("extrinsic", ("baseline",))):
        block = data.get(section) if isinstance(data, dict) else None
        if not isinstance(block, dict):
            raise DataError(f"{path}: missing key {section!r}")
        for key in keys:
            value = block.get(key)
            if isinstance(value, bool) or not isinstance(value, (int, float)) or not np.isfinite(value):
                raise DataError(f"{path}: key '{section}.{key}' is missing or not a number: {value!r}")
            out[key] = float(value)
    if out["fx"] <= 0 or out["fy"] <= 0 or out["baseline"] <= 0:
        raise DataError(f"{path}: 'intrinsic.fx', 'intrinsic.fy' and 'extrinsic.baseline' must be > 0")
    return out


_CAM_NAME = re.compile(r"^(?P<city>.+)_(?P<seq>\d{6})_(?P<frame>\d{6})_camera\.json$")


@lru_cache(maxsize=512)
def _camera_index(folder: str) -> dict[int, tuple[int, ...]]:
    index: dict[int, list[int]] = {}
    path = Path(folder)
    if path.is_dir():
        for p in path.iterdir():
            m = _CAM_NAME.match(p.name)
            if m:
                index.setdefault(int(m["seq"]), []).append(int(m["frame"]))
    return {k: tuple(sorted(v)) for k, v in index.items()}


def camera_json_for(root: Path, split: str, city: str, seq: int, frame: int) -> Path:
    """The camera file of a frame: its own, else that of its snippet's annotated frame."""
    own = cityscapes_path(root, "camera", split, city, seq, frame)
    if own.is_file():
        return own
    folder = own.parent
    annotated = _camera_index(str(folder)).get(seq, ())
    first, last = CITYSCAPES_ANNOTATED, CITYSCAPES_SNIPPET - 1 - CITYSCAPES_ANNOTATED
    inside = [a for a in annotated if a - first <= frame <= a + last]
    candidates = inside or list(annotated)
    if not candidates:
        raise DataError(f"{own}: no such camera file, and no camera file of sequence {seq:06d} "
                        f"in {folder}")
    best = min(candidates, key=lambda a: abs(a - frame))
    return cityscapes_path(root, "camera", split, city, seq, best)


def cityscapes_camera(camera_json: Path, size: tuple[int, int]) -> Camera:
    """The left camera for an image of ``size`` (W,H) after the crop (intrinsics unchanged)."""
    cam = read_camera_json(camera_json)
    K = np.array([[cam["fx"], 0.0, cam["u0"]], [0.0, cam["fy"], cam["v0"]], [0.0, 0.0, 1.0]])
    return Camera(K=K, size=size, baseline=cam["baseline"], source=str(camera_json), check_size=False)


def depth_from_disparity(disparity_png: np.ndarray, baseline: float, fx: float) -> np.ndarray:
    """(H,W) uint16 disparity PNG values -> (H,W) float32 depth in metres, 0 = none.

    d = (p - 1) / 256 for p > 0; depth = baseline * fx / d where d > 0.
    """
    p = disparity_png.astype(np.float64)
    d = np.where(p > 0, (p - 1.0) / 256.0, 0.0)
    depth = np.zeros(p.shape, np.float32)
    valid = d > 0
    depth[valid] = (baseline * fx / d[valid]).astype(np.float32)
    return depth


def read_disparity_depth(root: Path, split: str, city: str, seq: int, frame: int,
                         crop: bool = True) -> np.ndarray:
    """Ground-truth depth (H,W) float32 of an annotated frame (bottom quarter dropped if ``crop``)."""
    path = cityscapes_path(root, "disparity", split, city, seq, frame)
    if not path.is_file():
        raise DataError(f"{path}: no such disparity file")
    cam = read_camera_json(camera_json_for(root, split, city, seq, frame))
    depth = depth_from_disparity(read_uint16_png(path), cam["baseline"], cam["fx"])
    return crop_bottom(depth) if crop else depth


def object_background_masks(label_ids: np.ndarray, valid: np.ndarray | None = None,
                            objects_from: str = "code") -> tuple[np.ndarray, np.ndarray]:
    """(objects, background) bool masks (H,W) from Cityscapes labelIds (H,W).

    objects: the ids of ``OBJECT_LABEL_IDS[objects_from]`` ("code": 24-32, "text": 24-33);
    background: every other pixel. With ``valid`` (e.g. depth_gt > 0) both are restricted to it.
    """
    if objects_from not in OBJECT_LABEL_IDS:
        raise ValueError(f"object_background_masks: objects_from must be one of "
                         f"{', '.join(OBJECT_LABEL_IDS)}, got {objects_from!r}")
    objects = np.isin(label_ids, OBJECT_LABEL_IDS[objects_from])
    background = ~objects
    if valid is not None:
        if valid.shape != label_ids.shape:
            raise ValueError(f"object_background_masks: valid {valid.shape} != labels {label_ids.shape}")
        objects, background = objects & valid, background & valid
    return objects, background


class CityscapesSource(FrameSource):
    """The samples of a Cityscapes split (ours: ``cityscapes/{train,val,test}_files.txt``)."""

    dataset = "cityscapes"
    crop_bottom_quarter = True

    def __init__(self, root: Path, lines: list[SplitLine]) -> None:
        self.root = Path(root)
        self.lines = [parse_cityscapes_line(line) for line in lines]
        self._sizes: dict[tuple[str, str], tuple[int, int]] = {}

    def frame_location(self, index: int, offset: int = 0, partner: bool = False) -> tuple[str, str]:
        s = self.lines[index]
        folder, suffix = _SUFFIX["right" if partner else "left"]
        return (f"{self.root}/{folder}/{s.split}/{s.city}",
                f"{s.city}_{s.seq:06d}_{s.frame + offset:06d}_{suffix}")

    def camera(self, index: int, partner: bool = False) -> Camera:
        s = self.lines[index]
        key = (s.split, s.city)
        if key not in self._sizes:
            w, h = png_size(self.frame_path(index))
            self._sizes[key] = (w, crop_rows(h))
        cam = cityscapes_camera(camera_json_for(self.root, s.split, s.city, s.seq, s.frame), self._sizes[key])
        if partner:  # the right camera: same intrinsics, the left one at -baseline
            return Camera(K=cam.K, size=cam.size, baseline=-cam.baseline, source=cam.source)
        return cam

    def group(self, index: int) -> tuple[str, str]:
        s = self.lines[index]
        return (s.split, s.city)

    def depth_files(self, index: int) -> list[Path]:
        s = self.lines[index]
        return [cityscapes_path(self.root, "disparity", s.split, s.city, s.seq, s.frame)]

    def depth(self, index: int) -> np.ndarray:
        s = self.lines[index]
        return read_disparity_depth(self.root, s.split, s.city, s.seq, s.frame, crop=True)
