"""The ray caster: exact depth, colour and labels of the synthetic world, for pinhole cameras and
for a spinning-lidar scan.

Rays are cast against the ground plane (z = 0) analytically and against boxes and ellipsoids in
each primitive's own frame (slab test / quadric). For a pinhole camera every primitive is only
tested on the pixels inside its projected, near-clipped bounding rectangle, which is exact for a
convex body; for the lidar, on the azimuth columns its corners span. The nearest hit wins
(z-buffer); surfaces are then textured and lit in one vectorised pass.
"""

from __future__ import annotations

from dataclasses import dataclass
from typing import Protocol

import numpy as np

from dipe.synthetic.labels import CS
from dipe.synthetic.materials import SurfacePoints, albedo
from dipe.synthetic.noise import NoiseTable
from dipe.synthetic.prims import ELLIPSOID, Prims
from dipe.synthetic.rig import PinholeCamera

__all__ = ["Scene", "Frame", "render_camera", "cast_scan", "GROUND", "SKY"]

GROUND = -1
SKY = -2
NEAR = 0.05
_EDGES = [(i, i | b) for b in (1, 2, 4) for i in range(8) if not i & b]


class Scene(Protocol):
    """What the renderer needs from a world at one instant."""

    noise: NoiseTable
    sun: np.ndarray  # (3,) unit vector towards the sun

    def ground(self, xy: np.ndarray, fp: np.ndarray) -> tuple[np.ndarray, np.ndarray]: ...  # (M,3), (M,)

    def sky(self, dirs: np.ndarray) -> np.ndarray: ...  # (M,3) unit dirs -> (M,3)


@dataclass
class Frame:
    """One rendered view. rgb (H,W,3) float32 in [0,1] before any sensor effects; depth (H,W)
    float32 z-depth in metres (inf: sky); semantic (H,W) uint8 Cityscapes ids; motion (H,W) uint8
    motion patterns; instance (H,W) int32 (0 = none)."""

    rgb: np.ndarray
    depth: np.ndarray
    semantic: np.ndarray
    motion: np.ndarray
    instance: np.ndarray


def _cull(prims: Prims, origin: np.ndarray, max_range: float) -> Prims:
    dist = np.linalg.norm(prims.center - origin, axis=1) - np.linalg.norm(prims.half, axis=1)
    return prims.subset(np.flatnonzero(dist < max_range))


def _camera_rects(prims: Prims, origin: np.ndarray, R_wc: np.ndarray, cam: PinholeCamera
                  ) -> tuple[np.ndarray, np.ndarray]:
    """(N,4) [r0, r1, c0, c1) pixel rectangles that contain each primitive's projection, and (N,)
    a lower bound of its z-depth."""
    pc = (prims.corners() - origin) @ R_wc  # (N,8,3) in camera coordinates
    ea = [e[0] for e in _EDGES]
    eb = [e[1] for e in _EDGES]
    a, b = pc[:, ea], pc[:, eb]
    za, zb = a[..., 2], b[..., 2]
    crosses = (za - NEAR) * (zb - NEAR) < 0
    with np.errstate(divide="ignore", invalid="ignore"):
        lam = np.where(crosses, (NEAR - za) / (zb - za), 0.0)
    clipped = a + lam[..., None] * (b - a)
    pts = np.concatenate([pc, clipped], axis=1)
    valid = np.concatenate([pc[..., 2] >= NEAR, crosses], axis=1)
    z = np.where(valid, np.maximum(pts[..., 2], NEAR), 1.0)
    K = cam.K
    u = K[0, 0] * pts[..., 0] / z + K[0, 1] * pts[..., 1] / z + K[0, 2]
    v = K[1, 1] * pts[..., 1] / z + K[1, 2]
    big = 1e9
    umin = np.where(valid, u, big).min(1)
    umax = np.where(valid, u, -big).max(1)
    vmin = np.where(valid, v, big).min(1)
    vmax = np.where(valid, v, -big).max(1)
    rects = np.stack([np.floor(vmin) - 1, np.ceil(vmax) + 2, np.floor(umin) - 1, np.ceil(umax) + 2], 1)
    rects = np.clip(np.nan_to_num(rects, nan=0.0, posinf=big, neginf=-big), -1, big)
    rects[:, 0:2] = np.clip(rects[:, 0:2], 0, cam.height)
    rects[:, 2:4] = np.clip(rects[:, 2:4], 0, cam.width)
    rects[~valid.any(1)] = 0
    znear = np.where(valid, pts[..., 2], big).min(1)
    return rects.astype(np.int64), znear


def _ground_t(origin: np.ndarray, dirs: np.ndarray) -> np.ndarray:
    dz = dirs[..., 2]
    with np.errstate(divide="ignore", invalid="ignore"):
        t = np.where(dz < -1e-12, -origin[2] / dz, np.inf)
    return t


def _cast(origin: np.ndarray, dirs: np.ndarray, prims: Prims, rects: np.ndarray, tnear: np.ndarray
          ) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
    """Nearest hit parameter t (R,C), primitive index (R,C) (GROUND, SKY or >= 0) and hit point in
    the primitive's frame (R,C,3) of rays origin + t * dirs (R,C,3), testing primitive k on
    rects[k] only. ``tnear`` (N,) bounds each primitive's t from below: primitives are visited
    nearest first, and one whose whole rectangle is already covered by nearer hits is skipped."""
    t_best = _ground_t(origin, dirs)
    pid = np.where(np.isfinite(t_best), GROUND, SKY).astype(np.int32)
    local = np.zeros(dirs.shape)
    todo = np.flatnonzero((rects[:, 1] > rects[:, 0]) & (rects[:, 3] > rects[:, 2]))
    for k in todo[np.argsort(tnear[todo], kind="stable")]:
        r0, r1, c0, c1 = rects[k]
        if t_best[r0:r1, c0:c1].max() < tnear[k]:
            continue
        d = dirs[r0:r1, c0:c1]
        R = prims.R[k]
        h = prims.half[k]
        ol = (origin - prims.center[k]) @ R  # R^T (o - c)
        dl = d @ R
        if prims.shape[k] == ELLIPSOID:
            os_, ds = ol / h, dl / h
            qa = (ds * ds).sum(-1)
            qb = 2.0 * (ds @ os_)
            qc = float(os_ @ os_) - 1.0
            disc = qb * qb - 4.0 * qa * qc
            hit = disc > 0
            t = np.where(hit, (-qb - np.sqrt(np.maximum(disc, 0.0))) / (2.0 * qa), np.inf)
            hit &= t > 0
        else:
            with np.errstate(divide="ignore", invalid="ignore"):
                inv = 1.0 / dl
                ta = (-h - ol) * inv
                tb = (h - ol) * inv
            lo_ = np.minimum(ta, tb)
            hi_ = np.maximum(ta, tb)
            tmin = np.maximum(np.maximum(lo_[..., 0], lo_[..., 1]), lo_[..., 2])
            tmax = np.minimum(np.minimum(hi_[..., 0], hi_[..., 1]), hi_[..., 2])
            hit = (tmax >= tmin) & (tmin > 0)
            t = tmin
        cur = t_best[r0:r1, c0:c1]
        closer = hit & (t < cur)
        if closer.any():
            tc = t[closer]
            cur[closer] = tc
            pid[r0:r1, c0:c1][closer] = k
            local[r0:r1, c0:c1][closer] = ol + tc[:, None] * dl[closer]
    return t_best, pid, local


def _surface(scene: Scene, prims: Prims, origin: np.ndarray, dirs: np.ndarray, t: np.ndarray,
             pid: np.ndarray, local: np.ndarray, fp_per_t: np.ndarray | float) -> tuple[np.ndarray, ...]:
    """Flat rays (M,) with their hits (t, pid, local hit point (M,3)): albedo (M,3), normal (M,3),
    semantic, motion, instance."""
    M = len(t)
    alb = np.zeros((M, 3))
    normal = np.zeros((M, 3))
    normal[:, 2] = 1.0
    semantic = np.full(M, CS.SKY, np.uint8)
    motion = np.zeros(M, np.uint8)
    instance = np.zeros(M, np.int32)
    dnorm = np.linalg.norm(dirs, axis=1)
    fp_base = np.where(np.isfinite(t), t, 0.0) * fp_per_t

    sky = pid == SKY
    if sky.any():
        alb[sky] = scene.sky(dirs[sky] / dnorm[sky, None])
    g = np.flatnonzero(pid == GROUND)
    if len(g):
        p = origin[None, :2] + t[g, None] * dirs[g, :2]
        cos = np.abs(dirs[g, 2]) / dnorm[g]
        a, s = scene.ground(p, fp_base[g] / np.maximum(cos, 0.05))
        alb[g], semantic[g] = a, s
    b = np.flatnonzero(pid >= 0)
    if len(b):
        k = pid[b]
        half = prims.half[k]
        pl = local[b]
        is_ell = prims.shape[k] == ELLIPSOID
        rows = np.arange(len(b))
        axis = (np.abs(pl) / half).argmax(1)
        sign = np.sign(pl[rows, axis])
        nw = prims.R[k, :, axis] * sign[:, None]
        if is_ell.any():
            e = np.flatnonzero(is_ell)
            ne = pl[e] / half[e] ** 2
            ne /= np.linalg.norm(ne, axis=1, keepdims=True)
            nw[e] = np.einsum("mij,mj->mi", prims.R[k[e]], ne)
        axis = np.where(is_ell, -1, axis)
        normal[b] = nw
        cos = np.abs((nw * dirs[b]).sum(1)) / dnorm[b]
        sp = SurfacePoints(pl, axis, sign, half, prims.color[k], prims.seed[k],
                           fp_base[b] / np.maximum(cos, 0.1))
        alb[b] = albedo(prims.material[k], sp, scene.noise)
        semantic[b] = prims.semantic[k]
        motion[b] = prims.motion[k]
        instance[b] = prims.instance[k]
    return alb, normal, semantic, motion, instance


def _shade(scene: Scene, alb: np.ndarray, normal: np.ndarray, sky: np.ndarray) -> np.ndarray:
    lam = np.maximum(normal @ scene.sun, 0.0)
    light = 0.52 + 0.5 * lam + 0.1 * normal[:, 2]
    out = alb * light[:, None]
    out[sky] = alb[sky]
    return np.clip(out, 0.0, 1.0)


def render_camera(scene: Scene, prims: Prims, cam: PinholeCamera, T_w_c: np.ndarray,
                  max_range: float = 400.0) -> Frame:
    """Render ``prims`` (and the scene's ground and sky) from camera pose ``T_w_c`` (4,4)."""
    origin = T_w_c[:3, 3].copy()
    R_wc = T_w_c[:3, :3]
    prims = _cull(prims, origin, max_range)
    dirs_c = cam.ray_directions()
    dirs = dirs_c @ R_wc.T  # (H,W,3) world directions, camera z-component 1
    rects, znear = _camera_rects(prims, origin, R_wc, cam)
    t, pid, local = _cast(origin, dirs, prims, rects, znear)
    flat_dirs = dirs.reshape(-1, 3)
    flat_t = t.reshape(-1)
    flat_pid = pid.reshape(-1)
    fp_per_t = np.linalg.norm(dirs_c.reshape(-1, 3), axis=1) / cam.K[0, 0]
    alb, normal, semantic, motion, instance = _surface(scene, prims, origin, flat_dirs, flat_t,
                                                       flat_pid, local.reshape(-1, 3), fp_per_t)
    rgb = _shade(scene, alb, normal, flat_pid == SKY)
    H, W = cam.height, cam.width
    depth = np.where(flat_pid == SKY, np.inf, flat_t).astype(np.float32)
    return Frame(rgb.reshape(H, W, 3).astype(np.float32), depth.reshape(H, W),
                 semantic.reshape(H, W), motion.reshape(H, W), instance.reshape(H, W))


def cast_scan(scene: Scene, prims: Prims, T_w_s: np.ndarray, elevations: np.ndarray,
              azimuths: np.ndarray, max_range: float = 120.0) -> tuple[np.ndarray, np.ndarray]:
    """A lidar scan from sensor pose ``T_w_s`` (x fwd, y left, z up): beams at ``elevations``
    (B,) and columns at increasing ``azimuths`` (C,) (radians, 0 = forward, positive = left).
    Returns the hit points (N,3) in the sensor frame and their reflectance (N,) in [0,1];
    rays that hit the sky or go farther than ``max_range`` return nothing."""
    origin = T_w_s[:3, 3].copy()
    R_ws = T_w_s[:3, :3]
    prims = _cull(prims, origin, max_range)
    ce, se = np.cos(elevations)[:, None], np.sin(elevations)[:, None]
    dirs_s = np.stack([ce * np.cos(azimuths)[None], ce * np.sin(azimuths)[None],
                       np.broadcast_to(se, (len(elevations), len(azimuths)))], -1)
    dirs = dirs_s @ R_ws.T
    # columns each primitive spans: azimuths of its corners around the azimuth of its centre
    pc = (prims.corners() - origin) @ R_ws
    centre_az = np.arctan2(prims.center @ R_ws[:, 1] - origin @ R_ws[:, 1],
                           prims.center @ R_ws[:, 0] - origin @ R_ws[:, 0])
    az = np.arctan2(pc[..., 1], pc[..., 0])
    delta = np.mod(az - centre_az[:, None] + np.pi, 2 * np.pi) - np.pi
    lo, hi = centre_az + delta.min(1), centre_az + delta.max(1)
    step = azimuths[1] - azimuths[0] if len(azimuths) > 1 else 1.0
    wide = (hi - lo) > np.pi * 0.95
    c0 = np.where(wide, 0, np.floor((lo - azimuths[0]) / step) - 1)
    c1 = np.where(wide, len(azimuths), np.ceil((hi - azimuths[0]) / step) + 2)
    rects = np.stack([np.zeros(len(prims)), np.full(len(prims), len(elevations)),
                      np.clip(c0, 0, len(azimuths)), np.clip(c1, 0, len(azimuths))], 1).astype(np.int64)
    rnear = np.linalg.norm(prims.center - origin, axis=1) - np.linalg.norm(prims.half, axis=1)
    t, pid, local = _cast(origin, dirs, prims, rects, rnear)
    keep = (pid != SKY) & (t <= max_range)
    t_k, pid_k, dirs_k = t[keep], pid[keep], dirs[keep]
    alb, *_ = _surface(scene, prims, origin, dirs_k, t_k, pid_k, local[keep], 0.0)
    lum = alb @ np.array([0.3, 0.59, 0.11])
    reflectance = np.clip(0.05 + 0.9 * lum, 0.0, 1.0)
    points = t_k[:, None] * dirs_s[keep]
    return points, reflectance
