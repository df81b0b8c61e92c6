"""Generate a whole synthetic world into a data root, in the real datasets' layouts.

``generate`` plans the world (``plan.py``), writes the per-date calibrations, runs one job per
KITTI drive, odometry sequence and Cityscapes snippet (in parallel processes), writes the split
lists, and finally ``synthetic_manifest.json`` with a hash of every setting that shapes the
output and ``content_sha256``, a digest of every file written (``content_digest``), so two worlds
can be proved the same byte for byte. A root whose manifest hash matches is left alone; one whose hash differs is regenerated
(the generator only ever deletes folders of a root that carries its manifest).
"""

from __future__ import annotations

import contextlib
import fcntl
import hashlib
import json
import multiprocessing
import os
import shutil
import time
from concurrent.futures import ProcessPoolExecutor
from dataclasses import dataclass
from pathlib import Path

import numpy as np

from dipe.config import DataConfig, SyntheticConfig, to_dict
from dipe.io import atomic_write_json
from dipe.synthetic import formats as fmt
from dipe.synthetic.jobs import KittiDriveJob, OdometryJob, SnippetJob, drive_rig, run_job
from dipe.synthetic.plan import ANNOTATED_FRAME, EDGE, SNIPPET_LENGTH, Layout, Plan, make_plan, seed_sequence
from dipe.synthetic.rig import axis_angle, round_written

__all__ = ["GENERATOR_VERSION", "MANIFEST", "GenerateResult", "generate", "settings_hash", "read_manifest",
           "content_digest"]

GENERATOR_VERSION = 1
MANIFEST = "synthetic_manifest.json"
LOCK = ".synth.lock"
_THREAD_VARS = ("OMP_NUM_THREADS", "OPENBLAS_NUM_THREADS", "MKL_NUM_THREADS")


@dataclass(frozen=True)
class GenerateResult:
    root: Path
    manifest: dict
    skipped: bool  # the root was already complete for these settings
    seconds: float


def code_hash() -> str:
    """SHA-256 of the generator's own source files: a code change invalidates old worlds."""
    h = hashlib.sha256()
    for path in sorted(Path(__file__).parent.glob("*.py")):
        if path.name in ("cli.py", "preview.py", "consistency.py", "__init__.py"):
            continue
        h.update(path.name.encode() + b"\0" + path.read_bytes())
    return h.hexdigest()


def _settings(syn: SyntheticConfig, data: DataConfig) -> dict:
    layout = {k: getattr(data, k) for k in ("kitti_raw", "kitti_depth", "kitti_odometry", "cityscapes",
                                           "splits", "motion_labels", "image_ext")}
    return {"generator": "dipe.synthetic", "version": GENERATOR_VERSION, "code": code_hash(),
            "synthetic": to_dict(syn), "layout": layout}


def content_digest(root: str | Path, files: list[Path] | None = None) -> str:
    """SHA-256 over every file of a world: each file's path relative to ``root`` and its bytes.

    ``files``: the files to digest (default: every file under ``root`` but the manifest and the
    lock), taken in sorted relative-path order, so the digest does not depend on listing order.
    """
    root = Path(root)
    if files is None:
        files = [p for p in root.rglob("*") if p.is_file() and p.name not in (MANIFEST, LOCK)]
    h = hashlib.sha256()
    for rel in sorted(p.relative_to(root).as_posix() for p in files):
        data = (root / rel).read_bytes()
        h.update(rel.encode() + b"\0" + str(len(data)).encode() + b"\0")
        h.update(data)
    return h.hexdigest()


def settings_hash(syn: SyntheticConfig, data: DataConfig) -> str:
    """SHA-256 of every setting that shapes the generated files."""
    return hashlib.sha256(json.dumps(_settings(syn, data), sort_keys=True).encode()).hexdigest()


def read_manifest(root: str | Path) -> dict | None:
    path = Path(root) / MANIFEST
    if not path.is_file():
        return None
    try:
        return json.loads(path.read_text())
    except json.JSONDecodeError:
        return None


def _prepare_root(layout: Layout, manifest: dict | None) -> None:
    """Delete what an earlier generation left, refusing to touch a root that is not ours."""
    if manifest is None:
        for path in layout.owned():
            if path.exists() and any(path.iterdir()):
                raise FileExistsError(
                    f"{path}: exists and is not empty, but {layout.root / MANIFEST} is missing, so this is "
                    "not a world written by `dipe synth`; refusing to overwrite it (remove it or choose "
                    "another --out)")
    (layout.root / MANIFEST).unlink(missing_ok=True)
    for path in layout.owned():
        if path.exists():
            shutil.rmtree(path)
    layout.root.mkdir(parents=True, exist_ok=True)


# ------------------------------------------------------------------------------- calibration files
def _write_kitti_calibs(syn: SyntheticConfig, layout: Layout, plan: Plan) -> None:
    for di, (date, w, h) in enumerate(plan.dates):
        rig = drive_rig(syn, di, w, h)
        rng = np.random.default_rng(seed_sequence(syn.seed, "kitti_rig", di, 99))
        month = {"09": "Sep", "10": "Oct"}.get(date[5:7], "Oct")
        lines = [f"calib_time: {date[8:10]}-{month}-{date[:4]} 13:57:47", fmt.calib_line("corner_dist", [9.95e-2])]
        raw_w, raw_h = round(w * 1392 / 1242), round(h * 512 / 375)
        for c in range(4):
            f = rig.K[0, 0] * 1.36 * (1 + 0.01 * rng.uniform(-1, 1))
            K_raw = np.array([[f, 0, raw_w / 2 + rng.uniform(-5, 5)], [0, f * 0.997, raw_h * 0.455], [0, 0, 1]])
            D = [-0.37 + 0.01 * rng.normal(), 0.2 + 0.01 * rng.normal(), 2e-3 * rng.normal(), 1e-3 * rng.normal(),
                 -0.07 + 0.01 * rng.normal()]
            R = axis_angle(rng.normal(0, 0.004, 3)) if c else np.eye(3)
            T = {0: [0, 0, 0], 1: [-0.537, 0.005, -0.005], 2: [0.059, -0.0013, 0.0052], 3: [-0.473, 0.0024, 0.0035]}[c]
            R_rect = rig.R_rect if c == 0 else round_written(axis_angle(rng.normal(0, 0.006, 3)))
            lines += [fmt.calib_line(f"S_0{c}", [raw_w, raw_h]), fmt.calib_line(f"K_0{c}", K_raw),
                      fmt.calib_line(f"D_0{c}", D), fmt.calib_line(f"R_0{c}", R), fmt.calib_line(f"T_0{c}", T),
                      fmt.calib_line(f"S_rect_0{c}", [w, h]), fmt.calib_line(f"R_rect_0{c}", R_rect),
                      fmt.calib_line(f"P_rect_0{c}", rig.P_rect[c])]
        folder = layout.kitti_raw / date
        fmt.write_text(folder / "calib_cam_to_cam.txt", "\n".join(lines) + "\n")
        fmt.write_text(folder / "calib_velo_to_cam.txt", "\n".join([
            "calib_time: 15-Mar-2012 11:37:16", fmt.calib_line("R", rig.T_cam0_velo[:3, :3]),
            fmt.calib_line("T", rig.T_cam0_velo[:3, 3]), fmt.calib_line("delta_f", [0, 0]),
            fmt.calib_line("delta_c", [0, 0])]) + "\n")
        fmt.write_text(folder / "calib_imu_to_velo.txt", "\n".join([
            "calib_time: 25-May-2012 16:47:16", fmt.calib_line("R", rig.T_velo_imu[:3, :3]),
            fmt.calib_line("T", rig.T_velo_imu[:3, 3])]) + "\n")


# ------------------------------------------------------------------------------------- split files
def _write_splits(syn: SyntheticConfig, layout: Layout, plan: Plan) -> dict:
    rng = np.random.default_rng(seed_sequence(syn.seed, "splits"))
    out: dict[str, list[str]] = {}

    def lines(drives, sides: bool) -> list[str]:
        rows = []
        for dr in drives:
            for f in dr.gt_frames:
                side = "r" if sides and rng.random() < 0.5 else "l"
                rows.append(f"{dr.date}/{dr.folder} {f} {side}")
        order = rng.permutation(len(rows))
        return [rows[i] for i in order]

    by_role = {r: [d for d in plan.drives if d.role == r] for r in ("train", "val", "test")}
    out["eigen_zhou/train_files.txt"] = lines(by_role["train"], True)
    out["eigen_zhou/val_files.txt"] = lines(by_role["val"], True)
    out["eigen/test_files.txt"] = [f"{d.date}/{d.folder} {f:010d} l" for d in by_role["test"] for f in d.test_frames]
    out["benchmark/train_files.txt"] = lines([d for d in plan.drives if d.benchmark == "train"], True)
    out["benchmark/val_files.txt"] = lines([d for d in plan.drives if d.benchmark == "val"], True)
    odom_rows = [f"{s.sequence} {f} l" for s in plan.odometry if s.sequence <= 8 for f in range(EDGE, s.frames - EDGE)]
    order = rng.permutation(len(odom_rows))
    n_val = max(1, len(odom_rows) // 10)
    out["odom/val_files.txt"] = [odom_rows[i] for i in order[:n_val]]
    out["odom/train_files.txt"] = [odom_rows[i] for i in order[n_val:]]
    for seq in (9, 10):
        s = next((p for p in plan.odometry if p.sequence == seq), None)
        if s is not None:
            out[f"odom/test_files_{seq:02d}.txt"] = [f"{seq} {f} l" for f in range(s.frames - 1)]
    cs: dict[str, list[str]] = {"train": [], "val": [], "test": []}
    for sn in plan.snippets:
        frames = range(2, SNIPPET_LENGTH - 2) if sn.paper == "train" else [ANNOTATED_FRAME]
        cs[sn.paper] += [f"{sn.official} {sn.city} {sn.sequence:06d} {f:06d}" for f in frames]
    for split, rows in cs.items():
        out[f"cityscapes/{split}_files.txt"] = rows
    for rel, rows in out.items():
        fmt.write_text(layout.splits / rel, "".join(r + "\n" for r in rows))
    return {rel: len(rows) for rel, rows in out.items()}


# ------------------------------------------------------------------------------------------ driver
def _jobs(syn: SyntheticConfig, layout: Layout, plan: Plan) -> list:
    jobs = ([KittiDriveJob(syn, layout, d, plan.crop) for d in plan.drives]
            + [OdometryJob(syn, layout, s) for s in plan.odometry]
            + [SnippetJob(syn, layout, s) for s in plan.snippets])
    return jobs


def _summarise(results: list[dict]) -> dict:
    test = {f"motion_{p}": 0 for p in range(6)}
    test["pixels"] = 0
    agents = {f"motion_{p}": 0 for p in range(6)}
    cs_obj = cs_pix = 0
    for r in results:
        for k, v in r.get("test_stats", {}).items():
            test[k] += v
        for k, v in r["stats"].get("agents", {}).items():
            agents[k] += v
        cs_obj += r["stats"].get("object_pixels", 0)
        cs_pix += r["stats"].get("annotated_pixels", 0)
    names = ["background", "similar", "dissimilar", "slow", "pedestrian", "cyclist"]
    px = max(test["pixels"], 1)
    return {
        "eigen_test_pixels_below_80m": test["pixels"],
        "eigen_test_pattern_pixels": {names[p]: test[f"motion_{p}"] for p in range(6)},
        "eigen_test_pattern_percent": {names[p]: round(100.0 * test[f"motion_{p}"] / px, 3) for p in range(6)},
        "agents": {names[p]: agents[f"motion_{p}"] for p in range(6)},
        "cityscapes_object_percent": round(100.0 * cs_obj / max(cs_pix, 1), 3),
    }


@contextlib.contextmanager
def _locked(root: Path):
    """Hold an exclusive lock on ``<root>/.synth.lock`` so that two processes generating into the
    same root take turns (the second then finds the world complete)."""
    root.mkdir(parents=True, exist_ok=True)
    with open(root / LOCK, "w") as handle:
        fcntl.flock(handle, fcntl.LOCK_EX)
        try:
            yield
        finally:
            fcntl.flock(handle, fcntl.LOCK_UN)


def generate(syn: SyntheticConfig, data: DataConfig, root: str | Path, *, workers: int | None = None,
             force: bool = False, progress: bool = True) -> GenerateResult:
    """Write the world of ``syn`` into ``root`` (folder names from ``data``); skip if complete."""
    root = Path(root)
    with _locked(root):
        return _generate(syn, data, root, workers=workers, force=force, progress=progress)


def _generate(syn: SyntheticConfig, data: DataConfig, root: Path, *, workers: int | None,
              force: bool, progress: bool) -> GenerateResult:
    start = time.perf_counter()
    layout = Layout.from_data(data, root)
    for path in layout.owned():  # never write (or delete) outside the world's own root
        if not path.resolve().is_relative_to(root.resolve()):
            raise ValueError(f"{path}: outside the output folder {root}; the synthetic world's dataset "
                             "folders (data.kitti_raw, ...) must be relative paths")
    digest = settings_hash(syn, data)
    manifest = read_manifest(root)
    if manifest is not None and manifest.get("settings_hash") == digest and not force:
        return GenerateResult(root, manifest, True, time.perf_counter() - start)
    plan = make_plan(syn)
    _prepare_root(layout, manifest)
    _write_kitti_calibs(syn, layout, plan)
    jobs = sorted(_jobs(syn, layout, plan), key=lambda j: -j.cost)
    workers = max(1, min(workers or os.cpu_count() or 1, len(jobs)))
    results: list[dict] = []
    bar = None
    if progress:
        from tqdm import tqdm

        bar = tqdm(total=len(jobs), desc="dipe synth", unit="job")
    if workers == 1:
        for job in jobs:
            results.append(run_job(job))
            if bar:
                bar.update()
    else:
        # spawn, not fork: a forked child can inherit a lock held by a BLAS or OpenCV thread of
        # the parent and hang; single-threaded numerics in the workers (they are the parallelism)
        ctx = multiprocessing.get_context("spawn")
        saved = {k: os.environ.get(k) for k in _THREAD_VARS}
        os.environ.update({k: "1" for k in _THREAD_VARS})
        try:
            with ProcessPoolExecutor(max_workers=workers, mp_context=ctx) as pool:
                for res in pool.map(run_job, jobs):
                    results.append(res)
                    if bar:
                        bar.update()
        finally:
            for k, v in saved.items():
                if v is None:
                    os.environ.pop(k, None)
                else:
                    os.environ[k] = v
    if bar:
        bar.close()
    order = {"kitti": 0, "odometry": 1, "cityscapes": 2}
    results.sort(key=lambda r: (order[r["kind"]], str(r.get("drive", r.get("sequence", r.get("snippet"))))))
    split_counts = _write_splits(syn, layout, plan)
    files = [p for p in root.rglob("*") if p.is_file() and p.name not in (MANIFEST, LOCK)]
    manifest = {
        **_settings(syn, data),
        "settings_hash": digest,
        "files": len(files),
        "bytes": int(sum(p.stat().st_size for p in files)),
        "content_sha256": content_digest(root, files),
        "splits": split_counts,
        "kitti": {"dates": [list(d) for d in plan.dates], "drives": len(plan.drives),
                  "val_selection_crop": list(plan.crop)},
        "summary": _summarise(results),
    }
    atomic_write_json(root / MANIFEST, manifest)
    return GenerateResult(root, manifest, False, time.perf_counter() - start)
