"""The units of work of the generator, one per KITTI drive, odometry sequence and Cityscapes
snippet: build the world, render every frame for every sensor, write the files. Each job is
deterministic in (seed, its ids) alone, so jobs can run in any order and in parallel."""

from __future__ import annotations

import dataclasses
from dataclasses import dataclass

import cv2
import numpy as np

from dipe.config import SyntheticConfig
from dipe.synthetic import formats as fmt
from dipe.synthetic.labels import CS, CS_OBJECT_IDS
from dipe.synthetic.plan import (ANNOTATED_FRAME, SNIPPET_LENGTH, DrivePlan, Layout, OdometryPlan,
                                 SnippetPlan, seed_sequence)
from dipe.synthetic.render import Frame, cast_scan, render_camera
from dipe.synthetic.rig import (CityscapesRig, KittiRig, PinholeCamera, cityscapes_rig,
                                kitti_rig, make_pose, round_written)
from dipe.synthetic.sensor import expose, exposure_gains
from dipe.synthetic.world import World, WorldSpec, build_world

__all__ = ["KittiDriveJob", "OdometryJob", "SnippetJob", "run_job", "velodyne_beams",
           "project_scan", "lidar_fov_mask", "drive_rig", "drive_world", "kitti_camera_poses",
           "odometry_rig", "snippet_world", "city_rig", "hood_mask", "VELODYNE_RANGE"]

VELODYNE_RANGE = 120.0


def velodyne_beams() -> np.ndarray:
    """The 64 beam elevations (radians) of an HDL-64E: 32 from +2 to -8.33 deg, 32 from -8.83 to
    -24.33 deg."""
    upper = 2.0 - np.arange(32) / 3.0
    lower = -8.83 - 0.5 * np.arange(32)
    return np.deg2rad(np.concatenate([upper, lower]))


def velodyne_azimuths(step_deg: float, sector_deg: float) -> np.ndarray:
    half = 0.5 * sector_deg
    return np.deg2rad(np.arange(-half, half + 1e-9, step_deg))


def project_scan(points: np.ndarray, T_cam_velo: np.ndarray, K: np.ndarray, shape: tuple[int, int]) -> np.ndarray:
    """Sparse depth (H,W) of velodyne points (N,3) in camera coordinates (nearest point per pixel,
    pixel = rounded projection, points behind the velodyne dropped), 0 = none."""
    pts = points[points[:, 0] > 0]
    pc = pts @ T_cam_velo[:3, :3].T + T_cam_velo[:3, 3]
    pc = pc[pc[:, 2] > 0.1]
    uv = pc @ K.T
    u = np.rint(uv[:, 0] / uv[:, 2]).astype(np.int64)
    v = np.rint(uv[:, 1] / uv[:, 2]).astype(np.int64)
    H, W = shape
    ok = (u >= 0) & (u < W) & (v >= 0) & (v < H)
    u, v, z = u[ok], v[ok], pc[ok, 2]
    depth = np.full(H * W, np.inf)
    np.minimum.at(depth, v * W + u, z)
    depth[~np.isfinite(depth)] = 0.0
    return depth.reshape(H, W).astype(np.float32)


def lidar_fov_mask(cam: PinholeCamera, T_cam_velo: np.ndarray) -> np.ndarray:
    """(H,W) True where a pixel's ray lies inside the velodyne's vertical field of view."""
    beams = velodyne_beams()
    d = cam.ray_directions().reshape(-1, 3) @ T_cam_velo[:3, :3]  # camera ray in the velodyne frame
    el = np.arcsin(d[:, 2] / np.linalg.norm(d, axis=1))
    return ((el <= beams.max() + 1e-3) & (el >= beams.min() - 1e-3)).reshape(cam.height, cam.width)


def _lift(height: float) -> np.ndarray:
    return make_pose(np.eye(3), np.array([0.0, 0.0, height]))


def _frame_times(seed: int, domain: str, key: tuple[int, ...], n: int, rate: float, jitter: float) -> np.ndarray:
    rng = np.random.default_rng(seed_sequence(seed, domain, *key))
    t = np.arange(n) / rate + rng.uniform(-jitter, jitter, n)
    return np.round(t, 6)


def _stats_add(stats: dict, frame: Frame, valid: np.ndarray | None = None) -> None:
    m = frame.motion if valid is None else frame.motion[valid]
    counts = np.bincount(m.ravel(), minlength=6)[:6]
    stats["pixels"] = stats.get("pixels", 0) + int(m.size)
    for p in range(6):
        stats[f"motion_{p}"] = stats.get(f"motion_{p}", 0) + int(counts[p])


# ------------------------------------------------------------------------------------------ KITTI
def drive_rig(syn: SyntheticConfig, date_index: int, width: int, height: int) -> KittiRig:
    return kitti_rig(np.random.default_rng(seed_sequence(syn.seed, "kitti_rig", date_index)), width, height)


def drive_world(syn: SyntheticConfig, drive: DrivePlan) -> World:
    k = syn.kitti
    times = _frame_times(syn.seed, "kitti_times", (drive.index,), drive.frames, k.frame_rate, 0.002)
    spec = WorldSpec(tuple(times), k.ego_speed, syn.agents, urban=False, sharp_turns=0.35,
                     guarantee_patterns=drive.role in k.pattern_guarantee)
    return build_world(seed_sequence(syn.seed, "kitti_world", drive.index), spec)


def kitti_camera_poses(world: World, rig: KittiRig, i: int) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
    """T_world_velodyne, T_world_cam2, T_world_cam3 at frame i."""
    T_wv = world.vehicle_pose(i) @ _lift(rig.velo_height)
    # np.linalg.inv, not a transpose: the written rotations are rounded, hence not exactly
    # orthonormal, and a reader inverts exactly what the files say
    return T_wv, T_wv @ np.linalg.inv(rig.T_cam_velo(2)), T_wv @ np.linalg.inv(rig.T_cam_velo(3))


@dataclass(frozen=True)
class KittiDriveJob:
    syn: SyntheticConfig
    layout: Layout
    drive: DrivePlan
    crop: tuple[int, int]  # (width, height) of val_selection_cropped

    @property
    def cost(self) -> float:
        return self.drive.frames * self.drive.width * self.drive.height * 2.6

    def run(self) -> dict:
        syn, lay, dr = self.syn, self.layout, self.drive
        rig = drive_rig(syn, dr.date_index, dr.width, dr.height)
        cam = rig.camera()
        world = drive_world(syn, dr)
        base = lay.kitti_raw / dr.date / dr.folder
        ext = lay.image_ext
        beams = velodyne_beams()
        az = velodyne_azimuths(syn.kitti.velodyne_step_deg, syn.kitti.velodyne_sector_deg)
        T_cv = {c: rig.T_cam_velo(c) for c in (2, 3)}
        fov = {c: lidar_fov_mask(cam, T_cv[c]) for c in (2, 3)}
        gt_root = lay.kitti_depth / "data_depth_annotated" / dr.benchmark / dr.folder / "proj_depth" / "groundtruth"
        sel_root = lay.kitti_depth / "depth_selection" / "val_selection_cropped"
        test_index = {f: dr.test_index0 + j for j, f in enumerate(dr.test_frames)}
        truth = {"depth": [], "motion": [], "semantic": [], "instance": [], "pose": [],
                 "depth_right": [], "motion_right": [], "pose_right": []}
        stats: dict = {"frames": dr.frames}
        test_stats: dict = {}
        gains = {c: exposure_gains(dr.frames, syn.realism.exposure_jitter,
                                   np.random.default_rng(seed_sequence(syn.seed, "kitti_sensor", dr.index, c)))
                 for c in (2, 3)}
        # .jpg frames get their JPEG artefacts from being written as JPEG, not twice
        realism = syn.realism if ext == ".png" else dataclasses.replace(syn.realism, jpeg_quality=0)
        for i in range(dr.frames):
            prims = world.prims(i)
            T_wv, T_w2, T_w3 = kitti_camera_poses(world, rig, i)
            name = f"{i:010d}"
            frames = {}
            for c, T in ((2, T_w2), (3, T_w3)):
                fr = render_camera(world, prims, cam, T)
                frames[c] = fr
                rng = np.random.default_rng(seed_sequence(syn.seed, "kitti_sensor", dr.index, i, c))
                img = expose(fr.rgb, realism, rng, gains[c][i])
                fmt.write_image(base / f"image_0{c}" / "data" / f"{name}{ext}", img,
                                syn.realism.jpeg_quality or 95)
                if c == 2:
                    left_img = img
                if i in dr.gt_frames:
                    gt = np.where(fov[c] & (fr.depth <= VELODYNE_RANGE), fr.depth, 0.0)
                    fmt.write_depth_png(gt_root / f"image_0{c}" / f"{name}.png", gt)
            points, refl = cast_scan(world, prims, T_wv, beams, az, VELODYNE_RANGE)
            fmt.write_velodyne(base / "velodyne_points" / "data" / f"{name}.bin", points, refl)
            left = frames[2]
            _stats_add(stats, left)
            if i in test_index:
                fmt.write_png_u8(lay.motion_labels / "eigen" / f"{test_index[i]:03d}.png", left.motion)
                _stats_add(test_stats, left, np.isfinite(left.depth) & (left.depth < 80.0))
            if i in dr.selection:
                self._write_selection(sel_root, dr, i, left_img, left.depth, fov[2], points, T_cv[2], cam)
            truth["depth"].append(_truth_depth(left.depth))
            truth["motion"].append(left.motion)
            truth["semantic"].append(left.semantic)
            truth["instance"].append(left.instance.astype(np.uint16))
            truth["pose"].append(T_w2)
            truth["depth_right"].append(_truth_depth(frames[3].depth))
            truth["motion_right"].append(frames[3].motion)
            truth["pose_right"].append(T_w3)
        stamps = _timestamps(world.times, dr.date)
        for sub in ("image_02", "image_03", "velodyne_points"):
            fmt.write_text(base / sub / "timestamps.txt", stamps)
        if syn.truth:
            np.savez_compressed(_truth_path(lay, "kitti_raw", dr.folder),
                                depth=np.stack(truth["depth"]), motion=np.stack(truth["motion"]),
                                semantic=np.stack(truth["semantic"]), instance=np.stack(truth["instance"]),
                                pose=np.stack(truth["pose"]), K=rig.K, times=world.times,
                                depth_right=np.stack(truth["depth_right"]),
                                motion_right=np.stack(truth["motion_right"]),
                                pose_right=np.stack(truth["pose_right"]))
        stats["agents"] = _agent_counts(world)
        return {"kind": "kitti", "drive": dr.folder, "role": dr.role, "stats": stats, "test_stats": test_stats}

    def _write_selection(self, root, dr: DrivePlan, i: int, img, depth, fov, points, T_cv, cam) -> None:
        cw, ch = self.crop
        H, W = depth.shape
        top = H - ch
        left = (W - cw) // 2
        name = f"{i:010d}"
        prefix = f"{dr.folder}"
        gt = np.where(fov & (depth <= VELODYNE_RANGE), depth, 0.0)
        raw = project_scan(points, T_cv, cam.K, (H, W))
        sl = (slice(top, top + ch), slice(left, left + cw))
        fmt.write_image(root / "image" / f"{prefix}_image_{name}_image_02.png", img[sl])
        fmt.write_depth_png(root / "groundtruth_depth" / f"{prefix}_groundtruth_depth_{name}_image_02.png", gt[sl])
        fmt.write_depth_png(root / "velodyne_raw" / f"{prefix}_velodyne_raw_{name}_image_02.png", raw[sl])
        K = cam.K.copy()
        K[0, 2] -= left
        K[1, 2] -= top
        fmt.write_text(root / "intrinsics" / f"{prefix}_image_{name}_image_02.txt",
                       " ".join(f"{v:.6e}" for v in K.ravel()) + "\n")


def _truth_depth(depth: np.ndarray) -> np.ndarray:
    """A camera's depth as the truth file stores it: float16 metres, 0 where no surface (sky)."""
    return np.minimum(np.where(np.isfinite(depth), depth, 0.0), 6e4).astype(np.float16)


def _truth_path(layout: Layout, group: str, name: str):
    path = layout.truth / group / f"{name}.npz"
    path.parent.mkdir(parents=True, exist_ok=True)
    return path


def _timestamps(times: np.ndarray, date: str) -> str:
    y, m, d = date.split("_")
    base = 13 * 3600 + 2 * 60 + 25.0
    lines = []
    for t in times:
        s = base + float(t)
        hh, rem = divmod(s, 3600)
        mm, ss = divmod(rem, 60)
        lines.append(f"{y}-{m}-{d} {int(hh):02d}:{int(mm):02d}:{ss:012.9f}")
    return "\n".join(lines) + "\n"


def _agent_counts(world: World) -> dict:
    counts = {f"motion_{p}": 0 for p in range(6)}
    for a in world.agents.agents:
        counts[f"motion_{a.pattern}"] += 1
    return counts


# --------------------------------------------------------------------------------------- odometry
def odometry_rig(syn: SyntheticConfig, sequence: int) -> KittiRig:
    o = syn.odometry
    return kitti_rig(np.random.default_rng(seed_sequence(syn.seed, "odom_rig", sequence)), o.width, o.height)


@dataclass(frozen=True)
class OdometryJob:
    syn: SyntheticConfig
    layout: Layout
    seq: OdometryPlan

    @property
    def cost(self) -> float:
        o = self.syn.odometry
        return self.seq.frames * o.width * o.height * 2.0

    def run(self) -> dict:
        syn, lay = self.syn, self.layout
        o = syn.odometry
        n = self.seq.sequence
        rig = odometry_rig(syn, n)
        cam = rig.camera()
        times = np.round(np.arange(self.seq.frames) / o.frame_rate, 6)
        spec = WorldSpec(tuple(times), o.ego_speed, syn.agents, urban=False, sharp_turns=o.sharp_turns)
        world = build_world(seed_sequence(syn.seed, "odom_world", n), spec)
        base = lay.kitti_odometry / "sequences" / f"{n:02d}"
        t2 = np.linalg.solve(rig.K, rig.P_rect[2][:, 3])
        T_c2_c0 = make_pose(np.eye(3), t2)
        poses = []
        gains = {c: exposure_gains(self.seq.frames, syn.realism.exposure_jitter,
                                   np.random.default_rng(seed_sequence(syn.seed, "odom_sensor", n, c)))
                 for c in (2, 3)}
        for i in range(self.seq.frames):
            prims = world.prims(i)
            T_wv, T_w2, T_w3 = kitti_camera_poses(world, rig, i)
            for c, T in ((2, T_w2), (3, T_w3)):
                fr = render_camera(world, prims, cam, T)
                rng = np.random.default_rng(seed_sequence(syn.seed, "odom_sensor", n, i, c))
                fmt.write_image(base / f"image_{c}" / f"{i:06d}.png", expose(fr.rgb, syn.realism, rng, gains[c][i]))
            poses.append(T_w2 @ T_c2_c0)
        T0_inv = np.linalg.inv(poses[0])
        rel = [round_written((T0_inv @ T)[:3].ravel()) for T in poses]
        Tr = (make_pose(rig.R_rect, np.zeros(3)) @ rig.T_cam0_velo)[:3]
        calib = "\n".join([fmt.calib_line(f"P{c}", rig.P_rect[c]) for c in range(4)]
                          + [fmt.calib_line("Tr", round_written(Tr))]) + "\n"
        fmt.write_text(base / "calib.txt", calib)
        fmt.write_text(base / "times.txt", "".join(f"{t:.6e}\n" for t in times))
        if n <= 10:
            fmt.write_text(lay.kitti_odometry / "poses" / f"{n:02d}.txt",
                           "".join(" ".join(f"{v:.6e}" for v in r) + "\n" for r in rel))
        return {"kind": "odometry", "sequence": n, "stats": {"frames": self.seq.frames,
                                                               "agents": _agent_counts(world)}}


# ------------------------------------------------------------------------------------- Cityscapes
def city_rig(syn: SyntheticConfig, city_index: int) -> CityscapesRig:
    c = syn.cityscapes
    return cityscapes_rig(np.random.default_rng(seed_sequence(syn.seed, "cs_rig", city_index)), c.width, c.height)


def hood_mask(width: int, height: int) -> np.ndarray:
    """(H,W) True on the ego vehicle's hood: below a gentle curve from 80 % of the height at the
    centre to 88 % at the sides, always inside the bottom quarter that the pipeline drops."""
    xn = (np.arange(width) - (width - 1) / 2) / ((width - 1) / 2)
    top = height * (0.80 + 0.08 * xn ** 2)
    return np.arange(height)[:, None] >= top[None, :]


def _hood_colour(width: int, height: int) -> np.ndarray:
    v = np.linspace(0, 1, height)[:, None]
    u = np.linspace(-1, 1, width)[None, :]
    base = 0.16 + 0.12 * np.exp(-((u * 1.5) ** 2)) * (1 - v) + 0.05 * np.cos(6 * u)
    return np.repeat(base[..., None], 3, axis=2) * np.array([0.95, 0.98, 1.05])


def snippet_world(syn: SyntheticConfig, sn: SnippetPlan) -> World:
    c = syn.cityscapes
    times = np.round(np.arange(SNIPPET_LENGTH) / c.frame_rate, 6)
    spec = WorldSpec(tuple(times), c.ego_speed, syn.agents, urban=True, sharp_turns=0.3,
                     guarantee_patterns=sn.paper != "train")
    return build_world(seed_sequence(syn.seed, "cs_world", sn.city_index, sn.sequence), spec)


@dataclass(frozen=True)
class SnippetJob:
    syn: SyntheticConfig
    layout: Layout
    snippet: SnippetPlan

    @property
    def cost(self) -> float:
        c = self.syn.cityscapes
        return SNIPPET_LENGTH * c.width * c.height * 2.0 * 0.88

    def run(self) -> dict:
        syn, lay, sn = self.syn, self.layout, self.snippet
        rig = city_rig(syn, sn.city_index)
        world = snippet_world(syn, sn)
        W, H = rig.width, rig.height
        hood = hood_mask(W, H)
        rows = int(np.max(np.flatnonzero(~hood.all(axis=1)))) + 1  # rows with anything but hood
        cam = PinholeCamera(rig.K, W, rows)
        hood_rgb = _hood_colour(W, H)
        root = lay.cityscapes
        stem = f"{sn.city}_{sn.sequence:06d}"
        stats: dict = {"frames": SNIPPET_LENGTH}
        gains = {r: exposure_gains(SNIPPET_LENGTH, syn.realism.exposure_jitter, np.random.default_rng(
            seed_sequence(syn.seed, "cs_sensor", sn.city_index, sn.sequence, int(r)))) for r in (False, True)}
        for i in range(SNIPPET_LENGTH):
            prims = world.prims(i)
            T_wv = world.vehicle_pose(i)
            name = f"{stem}_{i:06d}"
            for right in (False, True):
                fr = render_camera(world, prims, cam, T_wv @ rig.T_vehicle_cam(right))
                rgb = np.zeros((H, W, 3), np.float32)
                rgb[:rows] = fr.rgb
                rgb[hood] = hood_rgb[hood]
                rng = np.random.default_rng(seed_sequence(syn.seed, "cs_sensor", sn.city_index, sn.sequence, i, int(right)))
                img = expose(rgb, syn.realism, rng, gains[right][i])
                kind = "rightImg8bit" if right else "leftImg8bit"
                fmt.write_image(root / f"{kind}_sequence" / sn.official / sn.city / f"{name}_{kind}.png", img)
                if right or i != ANNOTATED_FRAME:
                    continue
                depth = np.zeros((H, W), np.float32)
                depth[:rows] = np.where(np.isfinite(fr.depth), fr.depth, 0.0)
                depth[hood] = 0.0
                semantic = np.zeros((H, W), np.uint8)
                semantic[:rows] = fr.semantic
                semantic[hood] = CS.EGO_VEHICLE
                fmt.write_image(root / "leftImg8bit" / sn.official / sn.city / f"{name}_leftImg8bit.png", img)
                fmt.write_disparity_png(root / "disparity" / sn.official / sn.city / f"{name}_disparity.png",
                                        depth, rig.fx, rig.baseline)
                fmt.write_json(root / "camera" / sn.official / sn.city / f"{name}_camera.json", rig.camera_json())
                fmt.write_png_u8(root / "gtFine" / sn.official / sn.city / f"{name}_gtFine_labelIds.png", semantic)
                if syn.truth:
                    np.savez_compressed(_truth_path(lay, f"cityscapes/{sn.official}", name), depth=depth,
                                        semantic=semantic, K=rig.K, baseline=rig.baseline)
                objects = np.isin(semantic, CS_OBJECT_IDS)
                stats["annotated_pixels"] = int(semantic[: int(H * 0.75)].size)
                stats["object_pixels"] = int(objects[: int(H * 0.75)].sum())
        stats["agents"] = _agent_counts(world)
        return {"kind": "cityscapes", "snippet": stem, "split": sn.official, "stats": stats}


def run_job(job) -> dict:
    """Run one job (a top-level function, so process pools can pickle it)."""
    cv2.setNumThreads(1)
    return job.run()
