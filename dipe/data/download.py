"""``python -m dipe data splits --download``: the published split lists and motion labels.

The split lists of the real datasets are public files of Monodepth2 (nianticlabs/monodepth2,
``splits/``) and of the DiPE authors (HalleyJiang/DiPE: the Cityscapes lists and the
motion-pattern labels of the Eigen test images). They are fetched from raw.githubusercontent.com
at pinned commits, into the data folder (never into git).

Checksums: every file is pinned. ``split_files.sha256`` beside this module holds the SHA-256 of
each file as downloaded (computed from git snapshots of both repositories at the pinned commits);
a file is installed only when what arrives matches, else it is refused and nothing is written for
it. The lock file ``<splits>/splits.sha256`` records what was installed (so a second run skips
it; ``--force`` fetches and verifies again).

Nothing else in the project downloads anything.
"""

from __future__ import annotations

import hashlib
import urllib.request
from dataclasses import dataclass
from pathlib import Path
from typing import Callable, Iterable

from dipe.data.errors import DataError
from dipe.io import atomic_write_bytes, atomic_write_text

__all__ = ["SplitFile", "SPLIT_DOWNLOADS", "download_splits", "read_lock", "LOCK_NAME",
           "MONODEPTH2_COMMIT", "DIPE_COMMIT", "convert_cityscapes_list", "PINNED_CHECKSUMS",
           "read_pinned_checksums"]

LOCK_NAME = "splits.sha256"
MONODEPTH2_COMMIT = "bd03a9ec1305082e80199bc2753ef5adb252e405"
DIPE_COMMIT = "e5517857df0bef5a60719e6f3f7c645629dd05f2"
_MONODEPTH2 = f"https://raw.githubusercontent.com/nianticlabs/monodepth2/{MONODEPTH2_COMMIT}/splits"
_DIPE = f"https://raw.githubusercontent.com/HalleyJiang/DiPE/{DIPE_COMMIT}/splits"
EIGEN_TEST_IMAGES = 697


def convert_cityscapes_list(data: bytes, source: str = "") -> bytes:
    """The DiPE authors' Cityscapes lines (``val/frankfurt 000000000294 l``: official split/city,
    sequence and frame run together, side) -> ours (``val frankfurt 000000 000294``)."""
    out = []
    for line_no, raw in enumerate(data.decode("utf-8").splitlines(), 1):
        fields = raw.split()
        if not fields:
            continue
        if len(fields) != 3 or "/" not in fields[0] or len(fields[1]) != 12 or not fields[1].isdigit():
            raise DataError(f"{source}:{line_no}: expected '<split>/<city> <seq><frame> l', got {raw!r}")
        split, city = fields[0].split("/", 1)
        out.append(f"{split} {city} {fields[1][:6]} {fields[1][6:]}\n")
    return "".join(out).encode("utf-8")


@dataclass(frozen=True)
class SplitFile:
    """One published file: where it comes from, its pinned SHA-256, where it goes (``folder`` is
    a cfg.data_path name, ``dest`` relative to it) and an optional conversion into our format
    (the checksum is of the file as downloaded)."""

    name: str
    url: str
    sha256: str
    folder: str
    dest: str
    group: str
    convert: Callable[[bytes, str], bytes] | None = None


PINNED_CHECKSUMS = Path(__file__).with_name("split_files.sha256")


def read_pinned_checksums(path: Path = PINNED_CHECKSUMS) -> dict[str, str]:
    """``<sha256>  <name>`` lines (``#`` comments) of the pinned checksum file -> {name: sha256}."""
    out = {}
    for line_no, line in enumerate(path.read_text().splitlines(), 1):
        if not line.strip() or line.startswith("#"):
            continue
        parts = line.split(None, 1)
        if len(parts) != 2 or len(parts[0]) != 64:
            raise DataError(f"{path}:{line_no}: expected '<sha256>  <name>', got {line!r}")
        out[parts[1].strip()] = parts[0].lower()
    return out


def _table() -> list[SplitFile]:
    pinned = read_pinned_checksums()
    files = []

    def add(name: str, url: str, folder: str, dest: str, group: str, convert=None) -> None:
        if name not in pinned:
            raise DataError(f"{PINNED_CHECKSUMS}: no SHA-256 for {name!r}")
        files.append(SplitFile(name, url, pinned[name], folder, dest, group, convert))

    for path in ("eigen_zhou/train_files.txt", "eigen_zhou/val_files.txt",
                 "eigen_full/train_files.txt", "eigen_full/val_files.txt", "eigen/test_files.txt",
                 "benchmark/train_files.txt", "benchmark/val_files.txt",
                 "odom/train_files.txt", "odom/val_files.txt",
                 "odom/test_files_09.txt", "odom/test_files_10.txt"):
        add(f"monodepth2/{path}", f"{_MONODEPTH2}/{path}", "splits", path, path.split("/")[0])
    for ours, theirs in (("train", "train"), ("val", "val"), ("test", "test")):
        add(f"dipe/cityscapes/{theirs}_files.txt", f"{_DIPE}/cityscapes/{theirs}_files.txt",
            "splits", f"cityscapes/{ours}_files.txt", "cityscapes", convert_cityscapes_list)
    for i in range(1, EIGEN_TEST_IMAGES + 1):
        add(f"dipe/kitti_eigen/labels/{i:03d}.png", f"{_DIPE}/kitti_eigen/labels/{i:03d}.png",
            "motion_labels", f"eigen/{i:03d}.png", "motion_labels")
    return files


# The table: every published file with its pinned SHA-256 (from split_files.sha256).
SPLIT_DOWNLOADS: list[SplitFile] = _table()


def read_lock(path: Path) -> dict[str, str]:
    """``<sha256>  <name>`` lines of a lock file -> {name: sha256}."""
    if not path.is_file():
        return {}
    out = {}
    for line_no, line in enumerate(path.read_text().splitlines(), 1):
        if not line.strip():
            continue
        parts = line.split(None, 1)
        if len(parts) != 2 or len(parts[0]) != 64:
            raise DataError(f"{path}:{line_no}: expected '<sha256>  <name>', got {line!r}")
        out[parts[1].strip()] = parts[0].lower()
    return out


def _write_lock(path: Path, lock: dict[str, str]) -> None:
    atomic_write_text(path, "".join(f"{sha}  {name}\n" for name, sha in sorted(lock.items())))


def _fetch(url: str, timeout: float = 60.0) -> bytes:
    try:
        with urllib.request.urlopen(url, timeout=timeout) as response:  # noqa: S310 (user-run, checksummed)
            return response.read()
    except OSError as err:  # URLError is an OSError
        raise DataError(f"{url}: download failed: {err}") from None


def download_splits(folders: Callable[[str], Path], groups: Iterable[str] | None = None,
                    force: bool = False, table: list[SplitFile] | None = None,
                    progress: bool = True) -> dict[str, list[str]]:
    """Fetch, verify against the pinned SHA-256 and install the published files.

    ``folders(name)`` maps a folder name ("splits", "motion_labels") to its path (cfg.data_path).
    Returns {"installed": [...], "skipped": [...]} (file names; skipped: installed earlier with
    the same pinned hash, per the lock file); raises a DataError listing every file whose
    download did not match its pinned hash, after installing the others.
    """
    from tqdm import tqdm

    table = SPLIT_DOWNLOADS if table is None else table
    wanted = set(groups) if groups else None
    if wanted is not None:
        known = {f.group for f in table}
        unknown = wanted - known
        if unknown:
            raise DataError(f"unknown split group(s) {sorted(unknown)}; known: {sorted(known)}")
    lock_path = folders("splits") / LOCK_NAME
    lock = read_lock(lock_path)
    result: dict[str, list[str]] = {"installed": [], "skipped": []}
    refused: list[str] = []
    chosen = [f for f in table if wanted is None or f.group in wanted]
    try:
        for item in tqdm(chosen, desc="split files", disable=not progress):
            dest = folders(item.folder) / item.dest
            expected = item.sha256.lower()
            if dest.is_file() and not force and lock.get(item.name) == expected:
                result["skipped"].append(item.name)
                continue
            data = _fetch(item.url)
            seen = hashlib.sha256(data).hexdigest()
            if seen != expected:
                refused.append(f"{item.name} ({item.url}): SHA-256 {seen} does not match the pinned {expected}")
                continue
            lock[item.name] = seen
            atomic_write_bytes(dest, item.convert(data, item.url) if item.convert else data)
            result["installed"].append(item.name)
    finally:
        if result["installed"]:
            _write_lock(lock_path, lock)
    if refused:
        shown = "\n  ".join(refused[:20])
        more = f"\n  ... and {len(refused) - 20} more" if len(refused) > 20 else ""
        raise DataError(f"refused {len(refused)} file(s) (installed {len(result['installed'])}):\n  {shown}{more}")
    return result
