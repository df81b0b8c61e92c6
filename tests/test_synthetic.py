"""The synthetic world end to end: a tiny world is generated (twice) and read back through its
files: same seed gives the same bytes; the layouts, calibrations, splits and label encodings are
the real datasets'; warping with the exact depth and pose reproduces the static background and
not the moving objects; velodyne points land on the rendered depth; Cityscapes disparities decode
to the rendered depth."""

from __future__ import annotations

import dataclasses
import hashlib
import json
import os
import re
import subprocess
import sys
from pathlib import Path

import cv2
import numpy as np
import pytest

from dipe.config import (AgentsConfig, CityscapesWorldConfig, DataConfig, KittiWorldConfig,
                         OdometryWorldConfig, SyntheticConfig)
from dipe.data.kitti import depth_from_velodyne
from dipe.synthetic import MOTION, generate, settings_hash
from dipe.synthetic.consistency import photometric_consistency
from dipe.synthetic.generate import content_digest
from dipe.synthetic.plan import make_plan

CITYSCAPES_IDS = set(range(0, 34))  # official labelIds 0..33 (-1, the licence plate, is never written)

TINY = SyntheticConfig(
    seed=7,
    kitti=KittiWorldConfig(width=192, height=60, dates=2, train_drives=1, val_drives=1, test_drives=1,
                           frames_per_drive=8, test_frames_per_drive=3, benchmark_val_frames=2),
    odometry=OdometryWorldConfig(sequences=11, frames_per_sequence=5, width=96, height=32),
    cityscapes=CityscapesWorldConfig(width=96, height=48, train_cities=1, val_cities=1, test_cities=1,
                                     snippets_per_city=1),
    agents=AgentsConfig(),
)
DATA = DataConfig(root="unused")
# The TINY world's content digest (``content_digest``: every file's path and bytes), as the generator
# wrote it when this line was last set, with OpenCV's and numpy's kernels held to the x86-64
# baseline (:data:`BASELINE_KERNELS`): they pick their float kernels by the CPU's vector
# instructions, and the sensor model's blur then rounds a few pixels one grey level apart under
# AVX-512, AVX2 or SSE (docs/contracts.md), so the world the pipeline writes with the fastest
# kernels is the same only on the same CPU type; the baseline kernels are the same instructions
# on every x86-64 CPU. A change meant to leave the world alone (a refactor) must keep the digest. A
# change meant to change the world (geometry, textures, formats, draws): check the new world (e.g.
# ``python -m dipe synth --profile smoke --out DIR --contact-sheet sheet.png``), then set this to
# the digest the failing test prints, saying in the commit why the world changed.
TINY_CONTENT_SHA256 = "1f118cecc77e69abac2036b2c1a9651af539425d80b36318d24b49b485867fda"
BASELINE_KERNELS = {
    # every feature OpenCV dispatches to beyond its baseline (SSE3); those this CPU lacks are
    # reported on stderr and skipped
    "OPENCV_CPU_DISABLE": "SSE4.1,SSE4.2,POPCNT,AVX,FP16,AVX2,FMA3,AVX_VNNI,AVX512F,AVX512-COMMON,"
                          "AVX512-SKX,AVX512-CLX,AVX512-CNL,AVX512-ICL",
    "NPY_DISABLE_CPU_FEATURES": "X86_V3 X86_V4 AVX512_ICL AVX512_SPR",  # numpy beyond x86-64-v2
}


def _digest(root: Path) -> dict[str, str]:
    return {str(p.relative_to(root)): hashlib.sha256(p.read_bytes()).hexdigest()
            for p in sorted(root.rglob("*")) if p.is_file()}


@pytest.fixture(scope="module")
def world(tmp_path_factory) -> Path:
    root = tmp_path_factory.mktemp("synth") / "world"
    result = generate(TINY, DATA, root, workers=2, progress=False)
    assert not result.skipped
    return root


def _truth(world: Path, drive: str):
    return np.load(world / "truth" / "kitti_raw" / f"{drive}.npz")


def _test_lines(world: Path) -> list[list[str]]:
    return [ln.split() for ln in (world / "splits/eigen/test_files.txt").read_text().splitlines()]


# ----------------------------------------------------------------------------------- determinism
def test_same_seed_same_bytes_and_skip(world, tmp_path):
    again = tmp_path / "again"
    generate(TINY, DATA, again, workers=1, progress=False)  # another order of the jobs
    a, b = _digest(world), _digest(again)
    assert len(a) > 300
    assert a == b
    # complete for the same settings: nothing is redone
    before = (again / "synthetic_manifest.json").stat().st_mtime_ns
    assert generate(TINY, DATA, again, progress=False).skipped
    assert (again / "synthetic_manifest.json").stat().st_mtime_ns == before
    # a different seed is a different world
    other = SyntheticConfig(**{**TINY.__dict__, "seed": 8})
    assert settings_hash(other, DATA) != settings_hash(TINY, DATA)


def test_the_world_is_the_pinned_world_byte_for_byte(world, tmp_path):
    digest = content_digest(world)
    assert json.loads((world / "synthetic_manifest.json").read_text())["content_sha256"] == digest
    # the same world with the baseline kernels, in a process of its own (the kernels are chosen
    # when OpenCV and numpy are imported)
    root = tmp_path / "baseline"
    script = ("import importlib.util, sys; spec = importlib.util.spec_from_file_location('t', sys.argv[1]); "
              "t = importlib.util.module_from_spec(spec); spec.loader.exec_module(t); "
              "from dipe.synthetic import generate; generate(t.TINY, t.DATA, sys.argv[2], workers=1, progress=False)")
    proc = subprocess.run([sys.executable, "-c", script, __file__, str(root)], capture_output=True, text=True,
                          env={**os.environ, **BASELINE_KERNELS}, timeout=600)
    assert proc.returncode == 0, proc.stderr[-3000:]
    baseline = content_digest(root)
    assert baseline == TINY_CONTENT_SHA256, f"the TINY world changed: its digest is now {baseline}"


def test_refuses_to_overwrite_a_folder_it_did_not_write(tmp_path):
    (tmp_path / "kitti_raw").mkdir()
    (tmp_path / "kitti_raw" / "precious.txt").write_text("real data")
    with pytest.raises(FileExistsError, match="refusing to overwrite"):
        generate(TINY, DATA, tmp_path, progress=False)
    assert (tmp_path / "kitti_raw" / "precious.txt").read_text() == "real data"


# ---------------------------------------------------------------------------------- KITTI layout
def _calib(path: Path) -> dict[str, np.ndarray]:
    out = {}
    for line in path.read_text().splitlines():
        key, value = line.split(":", 1)
        try:
            out[key] = np.array([float(v) for v in value.split()])
        except ValueError:
            out[key] = value.strip()
    return out


def test_kitti_raw_layout_and_calibration_keys(world):
    plan = make_plan(TINY)
    for date, w, h in plan.dates:
        cam = _calib(world / "kitti_raw" / date / "calib_cam_to_cam.txt")
        expected = {"calib_time", "corner_dist"} | {f"{k}_0{c}" for c in range(4)
                                                    for k in ("S", "K", "D", "R", "T", "S_rect", "R_rect", "P_rect")}
        assert set(cam) == expected
        assert list(cam["S_rect_02"]) == [w, h] and cam["P_rect_02"].size == 12 and cam["R_rect_00"].size == 9
        # baseline from the rectified projections, as readers compute it
        baseline = cam["P_rect_02"][3] / cam["P_rect_02"][0] - cam["P_rect_03"][3] / cam["P_rect_03"][0]
        assert baseline == pytest.approx(0.54, abs=1e-4)
        velo = _calib(world / "kitti_raw" / date / "calib_velo_to_cam.txt")
        assert set(velo) == {"calib_time", "R", "T", "delta_f", "delta_c"}
        assert set(_calib(world / "kitti_raw" / date / "calib_imu_to_velo.txt")) == {"calib_time", "R", "T"}
    for d in plan.drives:
        base = world / "kitti_raw" / d.date / d.folder
        for sub in ("image_02", "image_03"):
            files = sorted((base / sub / "data").iterdir())
            assert [f.name for f in files] == [f"{i:010d}.png" for i in range(d.frames)]
            img = cv2.imread(str(files[0]))
            assert img.shape == (d.height, d.width, 3)
            assert len((base / sub / "timestamps.txt").read_text().splitlines()) == d.frames
        scans = sorted((base / "velodyne_points" / "data").glob("*.bin"))
        assert len(scans) == d.frames
        pts = np.fromfile(scans[0], dtype=np.float32).reshape(-1, 4)
        assert len(pts) > 1000 and np.all(np.linalg.norm(pts[:, :3], axis=1) <= 120.0 + 1e-3)
        assert np.all((pts[:, 3] >= 0) & (pts[:, 3] <= 1))
        # x forward, z up: the road is about 1.73 m below the scanner
        ground = pts[np.abs(pts[:, 1]) < 1.0]
        assert np.median(ground[ground[:, 0] < 15, 2]) == pytest.approx(-1.73, abs=0.1)


def test_split_files_have_the_real_line_formats(world):
    splits = world / "splits"
    kitti = re.compile(r"^\d{4}_\d\d_\d\d/\d{4}_\d\d_\d\d_drive_\d{4}_sync \d+ [lr]$")
    for name in ("eigen_zhou/train_files.txt", "eigen_zhou/val_files.txt", "benchmark/train_files.txt",
                 "benchmark/val_files.txt"):
        lines = (splits / name).read_text().splitlines()
        assert lines and all(kitti.match(ln) for ln in lines), name
    test = (splits / "eigen/test_files.txt").read_text().splitlines()
    assert len(test) == 3 and all(re.match(r"^\S+ \d{10} l$", ln) for ln in test)
    train_drives = {ln.split()[0] for ln in (splits / "eigen_zhou/train_files.txt").read_text().splitlines()}
    assert not train_drives & {ln.split()[0] for ln in test}  # test drives are not trained on
    odom = (splits / "odom/train_files.txt").read_text().splitlines()
    assert odom and all(re.match(r"^[0-8] \d+ l$", ln) for ln in odom)
    assert (splits / "odom/test_files_09.txt").read_text().splitlines()[0] == "9 0 l"
    assert (splits / "odom/test_files_10.txt").exists()
    cs = re.compile(r"^(train|val|test) [a-z]+ \d{6} \d{6}$")
    val = (splits / "cityscapes/val_files.txt").read_text().splitlines()
    test_cs = (splits / "cityscapes/test_files.txt").read_text().splitlines()
    assert val[0].startswith("test ") and test_cs[0].startswith("val ")  # as the paper uses them
    for name in ("train", "val", "test"):
        assert all(cs.match(ln) for ln in (splits / f"cityscapes/{name}_files.txt").read_text().splitlines())
    # the frames of every KITTI train line have both neighbours
    for ln in (splits / "eigen_zhou/train_files.txt").read_text().splitlines():
        folder, frame, _ = ln.split()
        for f in (int(frame) - 1, int(frame) + 1):
            assert (world / "kitti_raw" / folder / "image_02" / "data" / f"{f:010d}.png").is_file()


def test_motion_labels_of_the_eigen_test_frames(world):
    lines = _test_lines(world)
    labels = sorted((world / "motion_labels" / "eigen").iterdir())
    assert [p.name for p in labels] == [f"{i:03d}.png" for i in range(len(lines))]
    seen = set()
    for i, (folder, frame, _) in enumerate(lines):
        lab = cv2.imread(str(labels[i]), cv2.IMREAD_UNCHANGED)
        img = cv2.imread(str(world / "kitti_raw" / folder / "image_02" / "data" / f"{frame}.png"))
        assert lab.dtype == np.uint8 and lab.shape == img.shape[:2]
        assert set(np.unique(lab)) <= set(range(6))
        truth = _truth(world, folder.split("/")[1])
        assert np.array_equal(lab, truth["motion"][int(frame)])
        seen |= set(np.unique(lab).tolist())
    assert len(seen) >= 3  # several motion patterns even in three tiny frames


def test_labels_mark_exactly_the_agents_that_move(world):
    from dipe.synthetic.jobs import drive_world

    plan = make_plan(TINY)
    drive = next(d for d in plan.drives if d.role == "test")
    w = drive_world(TINY, drive)
    truth = _truth(world, drive.folder)
    moved = np.abs(np.diff(w.agents.poses, axis=0)).max(axis=(0, 2)) > 1e-9  # (A,)
    patterns = np.array([a.pattern for a in w.agents.agents])
    assert np.array_equal(moved, patterns > 0)  # parked cars stand still, every moving agent is labelled
    inst, motion = truth["instance"], truth["motion"]
    moving_ids = 1 + np.flatnonzero(moved)
    on_moving = np.isin(inst, moving_ids)
    assert on_moving.any()
    assert np.array_equal(motion > 0, on_moving)


def test_warping_reproduces_the_static_background_not_the_moving_objects(world):
    stats = photometric_consistency(world)
    assert stats["static_pixels"] > 10000 and stats["moving_pixels"] > 500
    print(f"median photometric error: static {stats['static_median']:.4f}, "
          f"moving {stats['moving_median']:.4f}")
    assert stats["static_median"] < 0.015  # sensor noise, exposure drift and blur only
    assert stats["static_median"] < 0.5 * stats["moving_median"]


def test_the_road_is_textured_at_training_resolution(tmp_path):
    """A photometric loss learns nothing where the image is flat. In this world at mini's size
    (416x128, resized to the 192x64 training size by the loader's own resize), the first world's
    road had 35 % of its pixels within 2 grey levels of their neighbours and a median gradient of
    2 levels, and mini's networks never learned the ground plane; with the asphalt's grit and
    stains it is 7.5 % and 7 levels."""
    from dipe.data.images import resize_image

    syn = dataclasses.replace(TINY, kitti=dataclasses.replace(
        TINY.kitti, width=416, height=128, dates=1, frames_per_drive=6, test_frames_per_drive=2))
    root = tmp_path / "world"
    generate(syn, DATA, root, workers=2, progress=False)
    road_gradients = []
    for npz in sorted((root / "truth" / "kitti_raw").glob("*.npz")):
        truth = np.load(npz)
        frames = sorted(root.glob(f"kitti_raw/*/{npz.stem}/image_02/data/*.png"))
        assert len(frames) == len(truth["semantic"])
        for path, semantic in zip(frames, truth["semantic"]):
            grey = resize_image(cv2.imread(str(path), cv2.IMREAD_GRAYSCALE), 64, 192).astype(np.float32)
            labels = cv2.resize(semantic, (192, 64), interpolation=cv2.INTER_NEAREST)
            gradient = np.maximum(np.abs(np.diff(grey, axis=1))[:-1], np.abs(np.diff(grey, axis=0))[:, :-1])
            road = labels[:-1, :-1] == 7  # Cityscapes labelId "road"
            road_gradients.append(gradient[road])
    g = np.concatenate(road_gradients)
    assert g.size > 5000
    print(f"road pixels within 2 grey levels of a neighbour: {np.mean(g < 2):.1%}, median {np.median(g):.1f}")
    assert np.mean(g < 2) < 0.15
    assert np.median(g) >= 4.0


# -------------------------------------------------------------------------------- velodyne / GT
def _project_points(date_dir: Path, scan: Path) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
    """A minimal, independent KITTI projection of a scan into camera 2: P_rect_02 R_rect_00 [R|T]
    from the written files. Returns u, v (sub-pixel, 0-based) and camera z of the points in front."""
    cam = _calib(date_dir / "calib_cam_to_cam.txt")
    velo = _calib(date_dir / "calib_velo_to_cam.txt")
    T = np.eye(4)
    T[:3, :3] = velo["R"].reshape(3, 3)
    T[:3, 3] = velo["T"]
    R = np.eye(4)
    R[:3, :3] = cam["R_rect_00"].reshape(3, 3)
    P = cam["P_rect_02"].reshape(3, 4) @ R @ T
    pts = np.fromfile(scan, dtype=np.float32).reshape(-1, 4)[:, :3].astype(np.float64)
    pts = pts[pts[:, 0] >= 0]
    uvw = pts @ P[:, :3].T + P[:, 3]
    z = uvw[:, 2]
    keep = z > 0.1
    return uvw[keep, 0] / z[keep], uvw[keep, 1] / z[keep], z[keep]


def _sparse_depth(u, v, z, shape) -> np.ndarray:
    """Rounded pixels, nearest point per pixel, 0 = none."""
    ui, vi = np.round(u).astype(int), np.round(v).astype(int)
    ok = (ui >= 0) & (vi >= 0) & (ui < shape[1]) & (vi < shape[0])
    depth = np.full(shape, np.inf)
    np.minimum.at(depth, (vi[ok], ui[ok]), z[ok])
    depth[np.isinf(depth)] = 0
    return depth


def test_velodyne_points_land_on_the_rendered_depth(world):
    plan = make_plan(TINY)
    for drive in plan.drives:
        truth = _truth(world, drive.folder)
        date_dir = world / "kitti_raw" / drive.date
        for frame in (0, drive.frames - 1):
            scan = date_dir / drive.folder / "velodyne_points" / "data" / f"{frame:010d}.bin"
            dense = truth["depth"][frame].astype(np.float64)
            H, W = dense.shape
            u, v, z = _project_points(date_dir, scan)
            # exact: inverse depth is affine in the pixel coordinates on a plane, so interpolating
            # the rendered inverse depth at the point's sub-pixel position gives back its depth
            # wherever the four pixels around it see the same surface
            inside = (u >= 0) & (v >= 0) & (u < W - 1) & (v < H - 1)
            u, v, z = u[inside], v[inside], z[inside]
            u0, v0 = np.floor(u).astype(int), np.floor(v).astype(int)
            fu, fv = u - u0, v - v0
            quad = np.stack([dense[v0, u0], dense[v0, u0 + 1], dense[v0 + 1, u0], dense[v0 + 1, u0 + 1]])
            ok = (quad > 0).all(0) & (quad.max(0) < 1.1 * quad.min(0))  # one surface, no edge
            inv = 1.0 / np.where(quad > 0, quad, 1.0)
            interp = ((1 - fu) * (1 - fv) * inv[0] + fu * (1 - fv) * inv[1] + (1 - fu) * fv * inv[2]
                      + fu * fv * inv[3])
            rel = np.abs(1.0 / interp[ok] - z[ok]) / z[ok]
            assert ok.sum() > 1000
            assert np.median(rel) < 1e-3  # the float16 truth rounds to 5e-4
            assert np.mean(rel < 1e-2) > 0.95  # the rest: surfaces the scanner sees past the camera's
            # through the project's reader (0-based pixels, camera z): the rendered depth at the
            # rounded pixel, which is at most half a pixel away from the point
            sparse = depth_from_velodyne(date_dir, scan, cam=2, velodyne_depth=False, devkit_offset=False)
            own = _sparse_depth(*_project_points(date_dir, scan), dense.shape)
            assert np.allclose(sparse, own, rtol=1e-5, atol=0)
            hit = (sparse > 0) & (dense > 0)
            rel = np.abs(sparse[hit] - dense[hit]) / dense[hit]
            assert hit.sum() > 1000 and np.median(rel) < 0.015 and np.mean(rel < 0.05) > 0.9


def test_benchmark_ground_truth_and_selection(world):
    plan = make_plan(TINY)
    for drive in plan.drives:
        truth = _truth(world, drive.folder)
        gt_dir = (world / "kitti_depth" / "data_depth_annotated" / drive.benchmark / drive.folder /
                  "proj_depth" / "groundtruth" / "image_02")
        files = sorted(gt_dir.iterdir())
        assert [f.name for f in files] == [f"{i:010d}.png" for i in drive.gt_frames]
        png = cv2.imread(str(files[0]), cv2.IMREAD_UNCHANGED)
        assert png.dtype == np.uint16
        depth = png / 256.0
        dense = truth["depth"][drive.gt_frames[0]]
        valid = png > 0
        assert valid.mean() > 0.3 and not valid[0].any()  # no lidar returns above +2 degrees
        # the PNG rounds to 1/256 m, the float16 truth to 1/2048 relative
        assert np.all(np.abs(depth[valid] - dense[valid]) <= 0.5 / 256 + dense[valid] / 2048 + 1e-6)
    sel = world / "kitti_depth" / "depth_selection" / "val_selection_cropped"
    images = sorted((sel / "image").iterdir())
    assert len(images) == TINY.kitti.benchmark_val_frames
    cw, ch = plan.crop
    for img_path in images:
        stem = img_path.name.replace("_image_", "_groundtruth_depth_", 1)
        gt = cv2.imread(str(sel / "groundtruth_depth" / stem), cv2.IMREAD_UNCHANGED)
        raw = cv2.imread(str(sel / "velodyne_raw" / img_path.name.replace("_image_", "_velodyne_raw_", 1)),
                         cv2.IMREAD_UNCHANGED)
        img = cv2.imread(str(img_path))
        assert img.shape[:2] == gt.shape == raw.shape == (ch, cw)
        K = np.loadtxt(sel / "intrinsics" / img_path.name.replace(".png", ".txt")).reshape(3, 3)
        m = re.match(r"(.+_sync)_image_(\d{10})_image_02\.png", img_path.name)
        drive = next(d for d in plan.drives if d.folder == m.group(1))
        full_K = _truth(world, drive.folder)["K"]
        assert K[0, 2] == pytest.approx(full_K[0, 2] - (drive.width - cw) // 2, abs=1e-4)
        assert K[1, 2] == pytest.approx(full_K[1, 2] - (drive.height - ch), abs=1e-4)


# -------------------------------------------------------------------------------- odometry
def test_odometry_sequences_and_poses(world):
    odo = world / "kitti_odometry"
    for seq in range(11):
        base = odo / "sequences" / f"{seq:02d}"
        assert len(list((base / "image_2").glob("*.png"))) == 5 and len(list((base / "image_3").glob("*.png"))) == 5
        calib = _calib(base / "calib.txt")
        assert set(calib) == {"P0", "P1", "P2", "P3", "Tr"} and all(v.size == 12 for v in calib.values())
        poses = np.loadtxt(odo / "poses" / f"{seq:02d}.txt").reshape(-1, 3, 4)
        assert len(poses) == 5 and np.allclose(poses[0], np.eye(4)[:3], atol=1e-6)
        for T in poses:
            assert np.allclose(T[:, :3] @ T[:, :3].T, np.eye(3), atol=1e-5)
        step = np.linalg.norm(np.diff(poses[:, :, 3], axis=0), axis=1)
        assert np.all((step > 0.4) & (step < 2.0))  # KITTI-like: about a metre per frame
        assert np.all(poses[1:, 2, 3] > 0)  # forward is camera +z


# ------------------------------------------------------------------------------- Cityscapes
def test_cityscapes_layout_disparity_and_label_ids(world):
    cs = world / "cityscapes"
    disparities = sorted((cs / "disparity").rglob("*_disparity.png"))
    assert len(disparities) == 3
    for path in disparities:
        split, city = path.parent.parent.name, path.parent.name
        stem = path.name.replace("_disparity.png", "")
        assert re.match(rf"{city}_\d{{6}}_000019$", stem)
        seq = sorted((cs / "leftImg8bit_sequence" / split / city).glob(f"{stem[:-7]}_*_leftImg8bit.png"))
        assert len(seq) == 30 and seq[19].name == f"{stem}_leftImg8bit.png"
        assert len(list((cs / "rightImg8bit_sequence" / split / city).glob("*_rightImg8bit.png"))) == 30
        cam = json.loads((cs / "camera" / split / city / f"{stem}_camera.json").read_text())
        assert set(cam["intrinsic"]) == {"fx", "fy", "u0", "v0"} and 0.2 < cam["extrinsic"]["baseline"] < 0.22
        p = cv2.imread(str(path), cv2.IMREAD_UNCHANGED).astype(np.float64)
        assert cv2.imread(str(path), cv2.IMREAD_UNCHANGED).dtype == np.uint16
        d = np.where(p > 0, (p - 1.0) / 256.0, 0.0)  # Cityscapes' definition
        depth = np.where(d > 0, cam["extrinsic"]["baseline"] * cam["intrinsic"]["fx"] / np.maximum(d, 1e-12), 0.0)
        truth = np.load(world / "truth" / "cityscapes" / split / f"{stem}.npz")["depth"]
        valid = truth > 0
        assert np.array_equal(depth > 0, valid)
        bound = (0.5 / 256) / d[valid] + 1e-6  # half a quantisation step of disparity, relative
        assert np.all(np.abs(depth[valid] - truth[valid]) / truth[valid] <= bound * 1.01)
        labels = cv2.imread(str(cs / "gtFine" / split / city / f"{stem}_gtFine_labelIds.png"), cv2.IMREAD_UNCHANGED)
        assert labels.dtype == np.uint8 and labels.shape == p.shape
        ids = set(np.unique(labels).tolist())
        assert ids <= CITYSCAPES_IDS and {1, 7, 11, 23} <= ids  # ego vehicle, road, building, sky
        h = labels.shape[0]
        assert np.all(labels[: int(0.75 * h)] != 1)  # the hood stays inside the bottom quarter
        assert np.all(labels[-1] == 1) and not valid[-1].any()


def test_the_test_set_has_every_motion_pattern_somewhere():
    # Every test drive gets at least one agent of every pattern (checked on the world itself:
    # the tiny world above is too short to show all of them in three frames).
    from dipe.synthetic.jobs import drive_world

    plan = make_plan(TINY)
    drive = next(d for d in plan.drives if d.role == "test")
    patterns = {a.pattern for a in drive_world(TINY, drive).agents.agents}
    assert {MOTION.SIMILAR, MOTION.DISSIMILAR, MOTION.SLOW, MOTION.PEDESTRIAN, MOTION.CYCLIST} <= patterns


def test_never_writes_outside_its_root(tmp_path):
    outside = DataConfig(root="unused", kitti_raw=str(tmp_path / "real_kitti"))
    with pytest.raises(ValueError, match="outside the output folder"):
        generate(TINY, outside, tmp_path / "world", progress=False)
    assert not (tmp_path / "real_kitti").exists()
