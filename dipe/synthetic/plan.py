"""What a synthetic world consists of, decided before anything is rendered: the KITTI dates and
drives (and which split each drive feeds), the odometry sequences, the Cityscapes cities and
snippets, the test frames and their indices, and the paths of the real layouts.

Everything here is a pure function of the ``SyntheticConfig`` (and the folder names of
``DataConfig``), so the plan, and hence every file name, is the same on every run.
"""

from __future__ import annotations

from dataclasses import dataclass
from pathlib import Path

import numpy as np

from dipe.config import DataConfig, SyntheticConfig

__all__ = ["Layout", "DrivePlan", "OdometryPlan", "SnippetPlan", "Plan", "make_plan", "date_name",
           "drive_folder", "CS_TRAIN_CITIES", "CS_VAL_CITIES", "CS_TEST_CITIES", "SNIPPET_LENGTH",
           "ANNOTATED_FRAME", "EDGE", "seed_sequence"]

KITTI_DATES = ["2011_09_26", "2011_09_28", "2011_09_29", "2011_09_30", "2011_10_03"]
CS_TRAIN_CITIES = ["aachen", "bochum", "bremen", "cologne", "darmstadt", "dusseldorf", "erfurt", "hamburg",
                   "hanover", "jena", "krefeld", "monchengladbach", "strasbourg", "stuttgart", "tubingen",
                   "ulm", "weimar", "zurich"]
CS_VAL_CITIES = ["frankfurt", "lindau", "munster"]  # official val = the paper's test set
CS_TEST_CITIES = ["berlin", "bielefeld", "bonn", "leverkusen", "mainz", "munich"]  # official test
SNIPPET_LENGTH = 30
ANNOTATED_FRAME = 19  # the 20th frame of each snippet carries the annotations
EDGE = 2  # frames at each end of a drive without both +-2 neighbours (not in the split lists)

# seed domains: every random choice draws from SeedSequence([seed, DOMAIN, ...])
DOMAIN = {"kitti_rig": 1, "kitti_world": 2, "kitti_sensor": 3, "odom_rig": 4, "odom_world": 5,
          "odom_sensor": 6, "cs_rig": 7, "cs_world": 8, "cs_sensor": 9, "splits": 10, "kitti_times": 11}


def seed_sequence(seed: int, domain: str, *keys: int) -> np.random.SeedSequence:
    return np.random.SeedSequence([int(seed), DOMAIN[domain], *[int(k) for k in keys]])


def date_name(i: int) -> str:
    return KITTI_DATES[i] if i < len(KITTI_DATES) else f"2011_10_{4 + i - len(KITTI_DATES):02d}"


def drive_folder(date: str, number: int) -> str:
    return f"{date}_drive_{number:04d}_sync"


def _city(names: list[str], i: int) -> str:
    return names[i] if i < len(names) else f"{names[i % len(names)]}{i // len(names) + 1}"


@dataclass(frozen=True)
class Layout:
    """Where each real-format dataset goes (absolute paths)."""

    root: Path
    kitti_raw: Path
    kitti_depth: Path
    kitti_odometry: Path
    cityscapes: Path
    splits: Path
    motion_labels: Path
    truth: Path
    image_ext: str

    @staticmethod
    def from_data(data: DataConfig, root: Path) -> "Layout":
        root = Path(root)

        def sub(name: str) -> Path:
            p = Path(getattr(data, name))
            return p if p.is_absolute() else root / p

        return Layout(root, sub("kitti_raw"), sub("kitti_depth"), sub("kitti_odometry"), sub("cityscapes"),
                      sub("splits"), sub("motion_labels"), root / "truth", data.image_ext)

    def owned(self) -> list[Path]:
        """Folders the generator writes (and may delete when regenerating)."""
        return [self.kitti_raw, self.kitti_depth, self.kitti_odometry, self.cityscapes, self.splits,
                self.motion_labels, self.truth]


@dataclass(frozen=True)
class DrivePlan:
    index: int  # global drive index
    date_index: int
    date: str
    number: int
    role: str  # train | val | test (Eigen-Zhou train/val, Eigen test)
    frames: int
    width: int
    height: int
    test_frames: tuple[int, ...]  # Eigen-like test frames (test drives)
    test_index0: int  # line of test_files.txt of the first of them
    benchmark: str  # train | val (KITTI depth benchmark split)
    selection: tuple[int, ...]  # frames copied into depth_selection/val_selection_cropped

    @property
    def folder(self) -> str:
        return drive_folder(self.date, self.number)

    @property
    def gt_frames(self) -> range:
        return range(EDGE, self.frames - EDGE)


@dataclass(frozen=True)
class OdometryPlan:
    sequence: int
    frames: int


@dataclass(frozen=True)
class SnippetPlan:
    official: str  # train | val | test (Cityscapes' own split names)
    paper: str  # train | val | test (how the paper uses it)
    city: str
    city_index: int
    sequence: int  # snippet id within the city


@dataclass(frozen=True)
class Plan:
    dates: tuple[tuple[str, int, int], ...]  # (name, width, height)
    drives: tuple[DrivePlan, ...]
    odometry: tuple[OdometryPlan, ...]
    snippets: tuple[SnippetPlan, ...]
    crop: tuple[int, int]  # (width, height) of val_selection_cropped


def _spread(n: int, lo: int, hi: int) -> list[int]:
    """``n`` frames spread evenly over [lo, hi) (fewer if the range is shorter)."""
    n = max(0, min(n, hi - lo))
    if n == 0:
        return []
    return sorted({int(round(x)) for x in np.linspace(lo, hi - 1, n)})


def make_plan(syn: SyntheticConfig) -> Plan:
    k = syn.kitti
    if k.frames_per_drive < 2 * EDGE + 1:
        raise ValueError(f"synthetic.kitti.frames_per_drive = {k.frames_per_drive}: needs at least {2 * EDGE + 1}")
    dates = tuple((date_name(i), k.width - 2 * (i % 3), k.height - (i % 3)) for i in range(k.dates))
    roles = ["train"] * k.train_drives + ["val"] * k.val_drives + ["test"] * k.test_drives
    numbers = [0] * k.dates
    drives = []
    test_index = 0
    n_test = k.test_drives
    sel_per_drive = [k.benchmark_val_frames // n_test + (1 if i < k.benchmark_val_frames % n_test else 0)
                     for i in range(n_test)]
    test_seen = 0
    for g, role in enumerate(roles):
        di = g % k.dates
        numbers[di] += 1
        name, w, h = dates[di]
        inner = (EDGE, k.frames_per_drive - EDGE)
        if role == "test":
            tests = tuple(_spread(k.test_frames_per_drive, *inner))
            sel = tuple(_spread(sel_per_drive[test_seen], *inner))
            test_seen += 1
        else:
            tests, sel = (), ()
        drives.append(DrivePlan(g, di, name, numbers[di], role, k.frames_per_drive, w, h, tests, test_index,
                                "val" if role == "test" else "train", sel))
        test_index += len(tests)
    o = syn.odometry
    odometry = tuple(OdometryPlan(s, o.frames_per_sequence) for s in range(o.sequences))
    c = syn.cityscapes
    snippets = []
    groups = [("train", "train", CS_TRAIN_CITIES, c.train_cities), ("test", "val", CS_TEST_CITIES, c.val_cities),
              ("val", "test", CS_VAL_CITIES, c.test_cities)]
    city_index = 0
    for official, paper, names, count in groups:
        for i in range(count):
            city = _city(names, i)
            for s in range(c.snippets_per_city):
                snippets.append(SnippetPlan(official, paper, city, city_index, s))
            city_index += 1
    min_w = min(d[1] for d in dates)
    min_h = min(d[2] for d in dates)
    crop = (int(round(min_w * 1216 / 1242)), int(round(min_h * 352 / 375)))
    return Plan(dates, tuple(drives), odometry, tuple(snippets), crop)
