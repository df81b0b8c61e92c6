"""The road network of one synthetic drive: a centreline of straights, curves and sharp turns
(curvature changes linearly, as on real roads), its cross-section (lanes, bike lanes, parking,
kerbs, sidewalks), perpendicular side streets at junctions, and the lookup from a ground point to
road coordinates (s along the centreline, d to its left) that ground textures and labels use.

Right-hand traffic: the ego lane is d in [-lane, 0], the oncoming lane d in [0, lane].
"""

from __future__ import annotations

from dataclasses import dataclass, field

import numpy as np

__all__ = ["CrossSection", "Junction", "Road", "random_road"]


@dataclass(frozen=True)
class CrossSection:
    """Widths (metres) of the bands from the centreline outwards, the same on both sides."""

    lane: float = 3.3
    bike: float = 1.4
    parking: float = 2.3
    kerb: float = 0.25
    sidewalk: float = 3.0
    dashed_centre: bool = True

    @property
    def bike_centre(self) -> float:
        return self.lane + 0.5 * self.bike

    @property
    def parking_centre(self) -> float:
        return self.lane + self.bike + 0.5 * self.parking

    @property
    def road_half(self) -> float:
        """Kerb line: the road surface is |d| < road_half."""
        return self.lane + self.bike + self.parking

    @property
    def sidewalk_outer(self) -> float:
        return self.road_half + self.kerb + self.sidewalk


@dataclass(frozen=True)
class Junction:
    """A side street crossing the main road perpendicularly at arclength ``s``."""

    s: float
    half_width: float  # half of the side street's carriageway
    sidewalk: float
    length: float  # how far it extends from the main road's centreline on each side
    center: np.ndarray = field(default_factory=lambda: np.zeros(2))
    tangent: np.ndarray = field(default_factory=lambda: np.array([1.0, 0.0]))  # main road direction

    def local(self, xy: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
        """(N,2) world points -> (u along the side street (to the main road's left), w along the
        main road) relative to the crossing."""
        rel = xy - self.center
        normal = np.array([-self.tangent[1], self.tangent[0]])
        return rel @ normal, rel @ self.tangent


class Road:
    """A centreline sampled every ``step`` metres from curvature pieces.

    ``pieces``: list of (length, curvature_start, curvature_end); the centreline starts at the
    origin heading along world x.
    """

    def __init__(self, pieces: list[tuple[float, float, float]], section: CrossSection,
                 junctions: list[float] = (), junction_half_width: float = 4.0,
                 junction_length: float = 60.0, step: float = 0.5, s_offset: float = 0.0) -> None:
        self.section = section
        self.step = step
        kappa = []
        for length, k0, k1 in pieces:
            n = max(1, int(round(length / step)))
            kappa.append(np.linspace(k0, k1, n, endpoint=False))
        kappa = np.concatenate(kappa)
        heading = np.concatenate([[0.0], np.cumsum(kappa * step)])
        mid = 0.5 * (heading[1:] + heading[:-1])
        xy = np.concatenate([[[0.0, 0.0]], np.cumsum(step * np.stack([np.cos(mid), np.sin(mid)], 1), 0)])
        self.s = np.arange(len(heading)) * step - s_offset
        self.xy = xy
        self.heading = heading
        self.length = self.s[-1] - self.s[0]
        self.junctions = []
        for sj in junctions:
            c, h = self.pose_at(np.array([sj]))
            self.junctions.append(Junction(float(sj), junction_half_width, section.sidewalk,
                                           junction_length, c[0], np.array([np.cos(h[0]), np.sin(h[0])])))
        self._build_grid()

    # ---------------------------------------------------------------- centreline queries
    def pose_at(self, s: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
        """Centreline points (N,2) and headings (N,) at arclengths ``s`` (N,)."""
        s = np.asarray(s, dtype=np.float64)
        x = np.interp(s, self.s, self.xy[:, 0])
        y = np.interp(s, self.s, self.xy[:, 1])
        h = np.interp(s, self.s, self.heading)
        # beyond the ends: continue straight
        for end, sel in ((0, s < self.s[0]), (-1, s > self.s[-1])):
            if np.any(sel):
                ds = s[sel] - self.s[end]
                x[sel] = self.xy[end, 0] + ds * np.cos(self.heading[end])
                y[sel] = self.xy[end, 1] + ds * np.sin(self.heading[end])
        return np.stack([x, y], axis=-1), h

    def point_at(self, s: np.ndarray, d: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
        """World points (N,2) at road coordinates (s, d) and the road heading there (N,)."""
        c, h = self.pose_at(s)
        d = np.asarray(d, dtype=np.float64)
        return c + d[..., None] * np.stack([-np.sin(h), np.cos(h)], axis=-1), h

    # ---------------------------------------------------------------- world -> road coordinates
    def _build_grid(self, cell: float = 2.0, margin: float = 110.0) -> None:
        """For every 2 m cell around the road, the index of the centreline sample nearest to the
        cell's centre (coarse samples, then refined locally per query)."""
        lo = self.xy.min(0) - margin
        hi = self.xy.max(0) + margin
        shape = np.ceil((hi - lo) / cell).astype(int) + 1
        self._grid_lo, self._grid_cell, self._grid_shape = lo, cell, shape
        gx = lo[0] + (np.arange(shape[0]) + 0.5) * cell
        gy = lo[1] + (np.arange(shape[1]) + 0.5) * cell
        coarse_every = max(1, int(round(2.0 / self.step)))
        coarse = np.arange(0, len(self.s), coarse_every)
        cxy = self.xy[coarse]
        best = np.empty((shape[0], shape[1]), dtype=np.int64)
        best_d = np.full((shape[0], shape[1]), np.inf)
        chunk = 16
        for i in range(0, len(coarse), chunk):
            px = cxy[i:i + chunk, 0][:, None, None]
            py = cxy[i:i + chunk, 1][:, None, None]
            d2 = (gx[None, :, None] - px) ** 2 + (gy[None, None, :] - py) ** 2
            arg = d2.argmin(0)
            val = np.take_along_axis(d2, arg[None], 0)[0]
            better = val < best_d
            best[better] = coarse[i + arg[better]]
            best_d[better] = val[better]
        self._grid = best
        self._coarse_every = coarse_every

    def road_coords(self, xy: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
        """(N,2) world ground points -> arclength s (N,) and signed lateral offset d (N,) (left
        positive) relative to the nearest point of the centreline. Far from the road (outside
        the lookup grid) d is +-1e3."""
        xy = np.asarray(xy, dtype=np.float64)
        ij = np.floor((xy - self._grid_lo) / self._grid_cell).astype(np.int64)
        inside = np.all((ij >= 0) & (ij < self._grid_shape), axis=1)
        ij = np.where(inside[:, None], ij, 0)
        i = self._grid[ij[:, 0], ij[:, 1]]
        n = len(self.s)
        cos_h, sin_h = np.cos(self.heading), np.sin(self.heading)
        px, py = xy[:, 0], xy[:, 1]
        # slide along the centreline by the projection on the local tangent (converges in a few
        # steps where the curvature radius exceeds the lateral distance)
        for _ in range(3):
            along = (px - self.xy[i, 0]) * cos_h[i] + (py - self.xy[i, 1]) * sin_h[i]
            i = np.clip(i + np.rint(along / self.step).astype(np.int64), 0, n - 2)
        best_d2 = np.full(len(xy), np.inf)
        best_s = np.zeros(len(xy))
        best_d = np.zeros(len(xy))
        for off in (-1, 0):
            i0 = np.clip(i + off, 0, n - 2)
            ax, ay = self.xy[i0, 0], self.xy[i0, 1]
            sx, sy = self.xy[i0 + 1, 0] - ax, self.xy[i0 + 1, 1] - ay
            rx, ry = px - ax, py - ay
            L2 = sx * sx + sy * sy
            tau = np.clip((rx * sx + ry * sy) / L2, 0.0, 1.0)
            fx, fy = rx - tau * sx, ry - tau * sy
            d2 = fx * fx + fy * fy
            better = d2 < best_d2
            cross = sx * ry - sy * rx
            best_d2 = np.where(better, d2, best_d2)
            best_s = np.where(better, self.s[i0] + tau * self.step, best_s)
            best_d = np.where(better, np.copysign(np.sqrt(d2), cross), best_d)
        best_d = np.where(inside, best_d, 1e3)
        return best_s, best_d

    def in_junction(self, s: np.ndarray, margin: float = 0.0) -> np.ndarray:
        """True where arclength ``s`` is inside a side street's mouth (plus ``margin``)."""
        out = np.zeros(np.shape(s), dtype=bool)
        for j in self.junctions:
            out |= np.abs(np.asarray(s) - j.s) < j.half_width + j.sidewalk + margin
        return out


def random_road(rng: np.random.Generator, length: float, s_offset: float, *, sharp_turns: float = 0.5,
                junctions_per_100m: float = 0.6, force_junction_at: float | None = None,
                urban: bool = False) -> Road:
    """A random road of about ``length`` metres whose arclength 0 lies ``s_offset`` metres after
    its start. Straights alternate with gentle curves (radius 60-250 m) and, with probability
    ``sharp_turns`` per piece, 90-degree turns of radius 18-30 m. Junctions sit on straights."""
    pieces: list[tuple[float, float, float]] = []
    straights: list[tuple[float, float]] = []  # (s_start, s_end) in road arclength
    total = 0.0
    first = True
    while total < length:
        straight = rng.uniform(40.0, 90.0) if first else rng.uniform(15.0, 70.0)
        first = False
        pieces.append((straight, 0.0, 0.0))
        straights.append((total - s_offset, total + straight - s_offset))
        total += straight
        if total >= length:
            break
        sign = rng.choice([-1.0, 1.0])
        if rng.random() < sharp_turns:
            radius = rng.uniform(18.0, 30.0)
            angle = np.deg2rad(rng.uniform(60.0, 95.0))
        else:
            radius = rng.uniform(60.0, 250.0)
            angle = np.deg2rad(rng.uniform(10.0, 40.0))
        k = sign / radius
        ease = min(10.0, 0.25 * radius * angle)
        arc = max(radius * angle - ease, 1.0)
        pieces += [(ease, 0.0, k), (arc, k, k), (ease, k, 0.0)]
        total += 2 * ease + arc
    lane = rng.uniform(3.0, 3.5)
    section = CrossSection(
        lane=lane, bike=rng.uniform(1.2, 1.8), parking=rng.uniform(2.1, 2.5),
        kerb=0.25, sidewalk=rng.uniform(2.0, 3.0) if urban else rng.uniform(2.0, 4.0),
        dashed_centre=bool(rng.random() < 0.75),
    )
    junction_s: list[float] = []
    candidates = [(a + 25.0, b - 25.0) for a, b in straights if b - a > 50.0]
    if force_junction_at is not None:
        fits = [c for c in candidates if c[0] <= force_junction_at <= c[1]]
        if fits:
            junction_s.append(float(force_junction_at))
        elif candidates:  # nearest straight
            best = min(candidates, key=lambda c: min(abs(c[0] - force_junction_at), abs(c[1] - force_junction_at)))
            junction_s.append(float(np.clip(force_junction_at, best[0], best[1])))
    for a, b in candidates:
        n = rng.poisson(junctions_per_100m * (b - a) / 100.0)
        for _ in range(n):
            sj = rng.uniform(a, b)
            if all(abs(sj - o) > 40.0 for o in junction_s):
                junction_s.append(float(sj))
    return Road(pieces, section, sorted(junction_s), junction_half_width=rng.uniform(3.5, 5.0),
                s_offset=s_offset)
