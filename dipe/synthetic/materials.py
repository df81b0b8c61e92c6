"""Surface textures (albedo) of the primitives, as functions of the hit point in the primitive's
own frame: facades with windows, brick walls, foliage, poles and signs, cars with lights, plates,
windows and wheels, trucks, buses, people, bicycles. Stripes and windows are anti-aliased with the
pixel footprint, noise octaves are band-limited, so static surfaces look alike from frame to frame.
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from dipe.synthetic.noise import NoiseTable, box_coverage, hash01
from dipe.synthetic.prims import Mat

__all__ = ["SurfacePoints", "albedo"]


@dataclass
class SurfacePoints:
    """M hit points on primitives: local position p (M,3), face axis (M,) and sign (M,) of boxes
    (ellipsoids: axis -1), half extents (M,3), base colour (M,3), texture seed (M,), footprint (M,)
    in metres."""

    p: np.ndarray
    axis: np.ndarray
    sign: np.ndarray
    half: np.ndarray
    colour: np.ndarray
    seed: np.ndarray
    fp: np.ndarray

    def take(self, idx: np.ndarray) -> "SurfacePoints":
        return SurfacePoints(self.p[idx], self.axis[idx], self.sign[idx], self.half[idx],
                             self.colour[idx], self.seed[idx], self.fp[idx])

    def face_uv(self) -> tuple[np.ndarray, np.ndarray]:
        """Face coordinates from the face's lower-left edge: sides (y|x, z), top (x, y)."""
        x, y, z = self.p[:, 0] + self.half[:, 0], self.p[:, 1] + self.half[:, 1], self.p[:, 2] + self.half[:, 2]
        u = np.where(self.axis == 0, y, x)
        v = np.where(self.axis == 2, y, z)
        return u, v


def _mix(a: np.ndarray, b: np.ndarray, w: np.ndarray) -> np.ndarray:
    return a * (1.0 - w[:, None]) + b * w[:, None]


def _rgb(c, n: int) -> np.ndarray:
    return np.broadcast_to(np.asarray(c, dtype=np.float32), (n, 3))


def _detail(fp: np.ndarray, size: float) -> np.ndarray:
    """How much per-cell random variation survives at footprint ``fp`` for cells of ``size``."""
    return np.clip(1.0 - fp / size, 0.0, 1.0)


def _facade(sp: SurfacePoints, nt: NoiseTable) -> np.ndarray:
    n = len(sp.seed)
    u, h = sp.face_uv()
    seed = sp.seed
    grain = nt.fbm(u + seed % 97, h + 3.1 * (seed % 13), 1.5, 4, sp.fp)
    base = sp.colour * (0.78 + 0.45 * (grain - 0.5))[:, None]
    base = _mix(base, base * 0.6, box_coverage(h, -1.0, 0.5, sp.fp))  # plinth
    floor_h = 3.0 + 0.6 * hash01(seed, 1)
    col_w = 2.3 + 1.7 * hash01(seed, 2)
    top = 2.0 * sp.half[:, 2]
    row = np.floor(h / floor_h)
    col = np.floor(u / col_w)
    fu = u / col_w - col
    fv = h / floor_h - row
    fpu, fpv = sp.fp / col_w, sp.fp / floor_h
    upper = (row >= 1) & (h < top - 0.9)
    win = box_coverage(fu, 0.24, 0.76, fpu) * box_coverage(fv, 0.3, 0.82, fpv) * upper
    frame = box_coverage(fu, 0.2, 0.8, fpu) * box_coverage(fv, 0.26, 0.86, fpv) * upper - win
    shop = (hash01(seed, 3) > 0.45) & (row == 0)
    win = win + box_coverage(fu, 0.08, 0.92, fpu) * box_coverage(fv, 0.12, 0.8, fpv) * shop
    var = hash01(col, row, seed) * _detail(sp.fp, col_w)
    glass = np.stack([0.10 + 0.30 * var, 0.12 + 0.30 * var, 0.16 + 0.32 * var], -1)
    lit = (hash01(col, row, seed, 7) > 0.9) * _detail(sp.fp, col_w)
    glass = _mix(glass, _rgb((0.85, 0.75, 0.45), n), 0.7 * lit)
    frame_col = _rgb((0.82, 0.82, 0.80), n)
    out = _mix(base, frame_col, np.clip(frame, 0, 1))
    out = _mix(out, glass, np.clip(win, 0, 1))
    roof = sp.axis == 2
    out[roof] = np.array([0.28, 0.25, 0.24]) * (0.8 + 0.4 * grain[roof, None])
    return out


def _wall(sp: SurfacePoints, nt: NoiseTable) -> np.ndarray:
    n = len(sp.seed)
    u, h = sp.face_uv()
    grain = nt.fbm(u, h + (sp.seed % 31), 3.0, 4, sp.fp)
    concrete = hash01(sp.seed, 11) < 0.4
    row = np.floor(h / 0.25)
    shift = 0.275 * (row % 2)
    bu = (u + shift) / 0.55
    bcol = np.floor(bu)
    brick = box_coverage(bu - bcol, 0.04, 1.0, sp.fp / 0.55) * box_coverage(h / 0.25 - row, 0.1, 1.0, sp.fp / 0.25)
    var = (hash01(bcol, row, sp.seed) - 0.5) * _detail(sp.fp, 0.4)
    brick_col = sp.colour * (0.85 + 0.3 * var + 0.25 * (grain - 0.5))[:, None]
    mortar = _rgb((0.72, 0.71, 0.68), n)
    bricks = _mix(mortar, brick_col, brick)
    plain = _rgb((0.62, 0.62, 0.6), n) * (0.75 + 0.5 * grain)[:, None]
    return np.where(concrete[:, None], plain, bricks)


def _foliage(sp: SurfacePoints, nt: NoiseTable) -> np.ndarray:
    p = sp.p
    off = (sp.seed % 101).astype(float)
    if np.all(sp.axis >= 0):
        u, v = sp.face_uv()
        a = nt.fbm(u + off, v, 2.5, 5, sp.fp)
        b = nt.fbm(v - off, u, 7.0, 3, sp.fp, octave0=5)
    else:
        a = nt.fbm(p[:, 0] + 0.6 * p[:, 2] + off, p[:, 1] - 0.4 * p[:, 2], 2.5, 5, sp.fp)
        b = nt.fbm(p[:, 1] + 0.5 * p[:, 2] - off, p[:, 0] + 0.3 * p[:, 2], 7.0, 3, sp.fp, octave0=5)
    leaf = np.clip(0.35 + 1.3 * (a - 0.5) + 0.9 * (b - 0.5) + 0.4, 0.05, 1.4)
    return sp.colour * leaf[:, None]


def _pole(sp: SurfacePoints, nt: NoiseTable) -> np.ndarray:
    g = nt.fbm(sp.p[:, 0] * 0.2 + sp.p[:, 1], sp.p[:, 2] + (sp.seed % 17), 1.0, 3, sp.fp)
    return sp.colour * (0.85 + 0.3 * (g - 0.5))[:, None]


def _sign(sp: SurfacePoints, nt: NoiseTable) -> np.ndarray:
    n = len(sp.seed)
    y, z = sp.p[:, 1] / sp.half[:, 1], sp.p[:, 2] / sp.half[:, 2]
    r = np.sqrt(y * y + z * z)
    fp = sp.fp / sp.half[:, 1]
    disc = box_coverage(r, -1.0, 0.98, fp)
    ring = disc - box_coverage(r, -1.0, 0.72, fp)
    bar = box_coverage(z, -0.15, 0.15, fp) * box_coverage(y, -0.55, 0.55, fp)
    face = _mix(_rgb((0.6, 0.6, 0.62), n), _rgb((0.92, 0.92, 0.9), n), disc)
    face = _mix(face, sp.colour, np.clip(ring, 0, 1))
    face = _mix(face, sp.colour * 0.3, bar * (hash01(sp.seed, 5) > 0.5))
    front = (sp.axis == 0) & (sp.sign > 0)
    return np.where(front[:, None], face, _rgb((0.55, 0.55, 0.57), n))


def _trunk(sp: SurfacePoints, nt: NoiseTable) -> np.ndarray:
    u, v = sp.face_uv()
    g = nt.fbm(u * 4.0 + (sp.seed % 23), v * 0.7, 2.0, 4, sp.fp)
    return sp.colour * (0.6 + 0.8 * (g - 0.3))[:, None]


def _car_body(sp: SurfacePoints, nt: NoiseTable) -> np.ndarray:
    n = len(sp.seed)
    x, y, z = sp.p[:, 0], sp.p[:, 1], sp.p[:, 2]
    L, W, H = sp.half[:, 0], sp.half[:, 1], sp.half[:, 2]
    fp = sp.fp
    u, v = sp.face_uv()
    off = (sp.seed % 29).astype(float)
    g = nt.fbm(u + off, v - off, 1.2, 5, fp)
    dirt = nt.fbm(u * 1.7 - off, v * 1.7, 6.0, 3, fp, octave0=6)
    # paint reflects the sky above the crease and the road below; noise for dirt and dents
    sky_refl = np.where(sp.axis == 2, 1.15, 0.72 + 0.45 * np.clip((z + H) / (2 * H), 0, 1) ** 2)
    out = sp.colour * (sky_refl * (0.8 + 0.5 * (g - 0.5)) * (0.85 + 0.3 * dirt))[:, None] + 0.04 * (g - 0.5)[:, None]
    ends = sp.axis == 0
    front = ends & (sp.sign > 0)
    rear = ends & (sp.sign < 0)
    ay = np.abs(y)
    lamp = box_coverage(ay, W - 0.45, W - 0.08, fp) * box_coverage(z, H - 0.22, H - 0.04, fp)
    out = _mix(out, _rgb((0.95, 0.93, 0.8), n), lamp * front)
    grille = box_coverage(ay, -1.0, W - 0.55, fp) * box_coverage(z, -0.12, H - 0.1, fp)
    out = _mix(out, _rgb((0.08, 0.08, 0.09), n), grille * front)
    out = _mix(out, _rgb((0.75, 0.05, 0.04), n), lamp * rear)
    plate = box_coverage(ay, -1.0, 0.26, fp) * box_coverage(z, -0.2, -0.04, fp) * ends
    chars = 0.25 + 0.75 * (hash01(np.floor((y + 0.26) / 0.05), sp.seed) > 0.4)
    out = _mix(out, _rgb((0.92, 0.92, 0.9), n) * np.where(_detail(fp, 0.05) > 0.5, chars, 0.7)[:, None], plate)
    bumper = box_coverage(z, -1.0, -H + 0.12, fp)
    out = _mix(out, out * 0.45, bumper * (sp.axis != 2))
    sides = sp.axis == 1
    for xw in (0.62, -0.62):
        dx = x - xw * L
        dz = z + H + 0.05
        rr = np.sqrt(dx * dx + dz * dz)
        tyre = box_coverage(rr, -1.0, 0.36, fp) * sides
        out = _mix(out, _rgb((0.04, 0.04, 0.04), n), tyre)
        hub = box_coverage(rr, -1.0, 0.17, fp) * sides
        out = _mix(out, _rgb((0.55, 0.55, 0.57), n), hub)
    seam = (box_coverage(x, -0.05 * L - 0.01, -0.05 * L + 0.01, fp)
            + box_coverage(x, 0.35 * L - 0.01, 0.35 * L + 0.01, fp)
            + box_coverage(z, 0.25 * H - 0.012, 0.25 * H + 0.012, fp)) * sides
    handles = (box_coverage(x, 0.05 * L, 0.05 * L + 0.18, fp) + box_coverage(x, 0.45 * L, 0.45 * L + 0.18, fp)) \
        * box_coverage(z, 0.45 * H, 0.6 * H, fp) * sides
    out = _mix(out, out * 0.4, np.clip(seam, 0, 1))
    return _mix(out, _rgb((0.75, 0.75, 0.77), n), np.clip(handles, 0, 1))


def _cabin(sp: SurfacePoints, nt: NoiseTable) -> np.ndarray:
    n = len(sp.seed)
    u, v = sp.face_uv()
    width = np.where(sp.axis == 0, 2 * sp.half[:, 1], 2 * sp.half[:, 0])
    tall = sp.half[:, 2] > 0.5  # truck cab: windows only in the upper part
    lo = np.where(tall, sp.half[:, 2] * 1.0, 0.05)
    glass_w = box_coverage(u, 0.12, width - 0.12, sp.fp) * box_coverage(v, lo, 2 * sp.half[:, 2] - 0.05, sp.fp)
    refl = nt.fbm(u * 0.8 + (sp.seed % 41), v * 1.5, 1.5, 4, sp.fp)
    streak = box_coverage(np.mod(u + 0.6 * v + 0.37 * (sp.seed % 7), 1.3), 0.0, 0.25, sp.fp)
    k = 0.05 + 0.45 * refl ** 2 + 0.25 * streak
    glass = np.stack([k, k * 1.05, k * 1.15], -1)
    out = _mix(sp.colour * 0.95, glass, glass_w * (sp.axis != 2))
    return out


def _chassis(sp: SurfacePoints, nt: NoiseTable) -> np.ndarray:
    g = nt.fbm(sp.p[:, 0] * 2, sp.p[:, 2] * 2 + sp.p[:, 1], 2.0, 3, sp.fp)
    return sp.colour * (0.6 + 0.8 * g)[:, None] + 0.02


def _truck_box(sp: SurfacePoints, nt: NoiseTable) -> np.ndarray:
    n = len(sp.seed)
    u, v = sp.face_uv()
    rib = box_coverage(np.mod(u, 0.45), 0.0, 0.05, sp.fp)
    g = nt.fbm(u * 0.6 + (sp.seed % 37), v * 0.6, 1.5, 5, sp.fp)
    out = sp.colour * (0.75 + 0.5 * (g - 0.5))[:, None]
    out = _mix(out, out * 0.7, rib)
    logo_col = np.stack([hash01(sp.seed, 21), hash01(sp.seed, 22), hash01(sp.seed, 23)], -1)
    logo = box_coverage(u, 1.0, 4.0, sp.fp) * box_coverage(v, 0.8, 2.0, sp.fp) * (sp.axis == 1)
    return _mix(out, logo_col * 0.8, logo)


def _bus(sp: SurfacePoints, nt: NoiseTable) -> np.ndarray:
    n = len(sp.seed)
    u, v = sp.face_uv()
    z = sp.p[:, 2]
    g = nt.fbm(u * 0.5 + (sp.seed % 43), v, 1.5, 5, sp.fp)
    out = sp.colour * (0.8 + 0.45 * (g - 0.5))[:, None]
    band = box_coverage(z, -0.05, 0.8, sp.fp) * (sp.axis == 1)
    pillar = box_coverage(np.mod(u, 1.4), 0.0, 0.12, sp.fp)
    glass = _rgb((0.1, 0.12, 0.15), n) * (1.0 + 0.8 * g)[:, None]
    out = _mix(out, glass, band * (1.0 - pillar))
    screen = box_coverage(z, -0.3, 0.95, sp.fp) * box_coverage(u, 0.15, 2 * sp.half[:, 1] - 0.15, sp.fp)
    out = _mix(out, glass, screen * (sp.axis == 0) * (sp.sign > 0))
    tail = box_coverage(z, -0.9, -0.6, sp.fp) * (box_coverage(u, 0.1, 0.4, sp.fp) + box_coverage(u, 2.1, 2.4, sp.fp))
    return _mix(out, _rgb((0.75, 0.05, 0.04), n), np.clip(tail, 0, 1) * (sp.axis == 0) * (sp.sign < 0))


def _skin(sp: SurfacePoints, nt: NoiseTable) -> np.ndarray:
    n = len(sp.seed)
    hair = box_coverage(sp.p[:, 2], 0.03, 1.0, sp.fp) + (sp.axis == 0) * (sp.sign < 0)
    hair_col = _rgb((0.12, 0.08, 0.05), n) * (1.0 + 2.0 * hash01(sp.seed, 3))[:, None]
    return _mix(sp.colour, hair_col, np.clip(hair, 0, 1))


def _cloth(sp: SurfacePoints, nt: NoiseTable) -> np.ndarray:
    u, v = sp.face_uv()
    g = nt.fbm(u * 3 + (sp.seed % 53), v * 3, 2.0, 4, sp.fp)
    out = sp.colour * (0.55 + 0.9 * g)[:, None]
    stripes = (hash01(sp.seed, 9) > 0.5) * box_coverage(np.mod(v, 0.16), 0.0, 0.08, sp.fp)
    return _mix(out, 1.0 - 0.8 * sp.colour, 0.7 * stripes)


def _bike(sp: SurfacePoints, nt: NoiseTable) -> np.ndarray:
    n = len(sp.seed)
    x, z = sp.p[:, 0], sp.p[:, 2]
    out = sp.colour.copy()
    sides = sp.axis == 1
    for xw in (0.52, -0.52):
        rr = np.sqrt((x - xw) ** 2 + (z + 0.1) ** 2)
        tyre = (box_coverage(rr, 0.27, 0.34, sp.fp) * sides)
        out = _mix(out, _rgb((0.03, 0.03, 0.03), n), tyre)
        spokes = box_coverage(rr, -1.0, 0.27, sp.fp) * sides
        out = _mix(out, _rgb((0.35, 0.35, 0.36), n), 0.6 * spokes)
    return out


_TEXTURES = {
    Mat.FACADE: _facade, Mat.WALL: _wall, Mat.HEDGE: _foliage, Mat.POLE: _pole, Mat.SIGN: _sign,
    Mat.TRUNK: _trunk, Mat.CROWN: _foliage, Mat.CAR_BODY: _car_body, Mat.CAR_CABIN: _cabin,
    Mat.CHASSIS: _chassis, Mat.TRUCK_BOX: _truck_box, Mat.BUS: _bus, Mat.SKIN: _skin,
    Mat.CLOTH: _cloth, Mat.BIKE: _bike,
}


def albedo(material: np.ndarray, sp: SurfacePoints, nt: NoiseTable) -> np.ndarray:
    """(M,3) albedo in [0, 1] of M surface points whose primitives have ``material`` (M,); the
    textures are evaluated in float32."""
    out = np.empty((len(material), 3), np.float32)
    f32 = SurfacePoints(sp.p.astype(np.float32), sp.axis, sp.sign.astype(np.float32), sp.half.astype(np.float32),
                        sp.colour.astype(np.float32), sp.seed, sp.fp.astype(np.float32))
    sp = f32
    for mat in np.unique(material):
        idx = np.flatnonzero(material == mat)
        fn = _TEXTURES.get(int(mat))
        if fn is None:
            raise ValueError(f"unknown material id {int(mat)}")
        out[idx] = fn(sp.take(idx), nt)
    return np.clip(out, 0.0, 1.0)
