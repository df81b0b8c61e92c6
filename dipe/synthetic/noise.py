"""Band-limited procedural noise: the texture source of every surface in the synthetic world.

Textures are functions of a surface's own coordinates (ground: world x/y; a box face: its local
u/v), so a static surface looks the same in every frame and a moving one carries its texture
along. Each octave of the fractal noise fades out where the pixel footprint is wider than half its
wavelength (a cheap analytic mip-map), so distant surfaces do not shimmer between frames.

Pure numpy; depends on nothing else in ``dipe``.
"""

from __future__ import annotations

import numpy as np

__all__ = ["NoiseTable", "smoothstep", "box_coverage", "hash01"]


def smoothstep(edge0: float | np.ndarray, edge1: float | np.ndarray, x: np.ndarray) -> np.ndarray:
    """Hermite step from 0 (x <= edge0) to 1 (x >= edge1); arrays broadcast."""
    t = np.minimum(np.maximum((x - edge0) / np.maximum(edge1 - edge0, 1e-9), 0.0), 1.0)
    return t * t * (3.0 - 2.0 * t)


def box_coverage(x: np.ndarray, lo: float | np.ndarray, hi: float | np.ndarray,
                 footprint: np.ndarray) -> np.ndarray:
    """Fraction of a pixel of width ``footprint`` (same units as x) centred on ``x`` that falls in
    ``[lo, hi]``: an anti-aliased stripe (lane markings, window frames). Shapes broadcast."""
    half = 0.5 * np.maximum(footprint, 1e-6)
    inside = np.minimum(x + half, hi) - np.maximum(x - half, lo)
    return np.minimum(np.maximum(inside / (2.0 * half), 0.0), 1.0)


def hash01(*keys: np.ndarray) -> np.ndarray:
    """A deterministic pseudo-random value in [0, 1) per element of the integer arrays ``keys``
    (e.g. a window's column and row and the building's seed)."""
    h = np.uint64(0x9E3779B97F4A7C15)
    for i, key in enumerate(keys):
        k = np.asarray(key).astype(np.int64).astype(np.uint64)
        h = h ^ (k * np.uint64(0xBF58476D1CE4E5B9 + 2 * i))
        h = (h ^ (h >> np.uint64(31))) * np.uint64(0x94D049BB133111EB)
    h = h ^ (h >> np.uint64(29))
    return (h >> np.uint64(40)).astype(np.float32) * np.float32(1.0 / 16777216.0)


class NoiseTable:
    """Value noise from a periodic random lattice (``size`` x ``size``), smooth-interpolated.

    ``value(x, y)`` is in [0, 1] with mean 0.5; ``fbm`` sums octaves, fading each where the
    footprint is too wide for it.
    """

    def __init__(self, seed: int, size: int = 256) -> None:
        if size & (size - 1):
            raise ValueError(f"NoiseTable size {size}: must be a power of two")
        rng = np.random.default_rng(np.random.SeedSequence([int(seed), 0x70153]))
        self.size = size
        self.table = rng.random(size * size).astype(np.float32)
        # a different, irrational-ish offset and rotation per octave hides the lattice period
        self.offsets = rng.random((16, 2)) * size
        angles = rng.random(16) * 2.0 * np.pi
        self.rot = np.stack([np.cos(angles), np.sin(angles)], axis=1)

    def value(self, x: np.ndarray, y: np.ndarray) -> np.ndarray:
        """Value noise at (x, y), lattice spacing 1. Shapes broadcast; float32 in, float32 out."""
        xf = np.floor(x)
        yf = np.floor(y)
        fx = x - xf
        fy = y - yf
        mask = self.size - 1
        ix = xf.astype(np.int64) & mask
        iy = yf.astype(np.int64) & mask
        ix1 = (ix + 1) & mask
        iy1 = (iy + 1) & mask
        t = self.table
        row0 = iy * self.size
        row1 = iy1 * self.size
        a = t[row0 + ix]
        b = t[row0 + ix1]
        c = t[row1 + ix]
        d = t[row1 + ix1]
        sx = fx * fx * (3.0 - 2.0 * fx)
        sy = fy * fy * (3.0 - 2.0 * fy)
        return a + (b - a) * sx + (c - a) * sy + (a - b - c + d) * (sx * sy)

    def fbm(self, x: np.ndarray, y: np.ndarray, frequency: float, octaves: int,
            footprint: np.ndarray | float = 0.0, gain: float = 0.5, octave0: int = 0) -> np.ndarray:
        """Fractal noise in [0, 1] (mean 0.5): ``octaves`` octaves from ``frequency`` (cycles per
        unit of x/y) doubling each time. ``footprint`` is the pixel's size in x/y units; an octave
        of frequency f fades linearly from full at f*footprint = 0.25 to its mean at 0.5."""
        shape = np.broadcast(x, y, footprint).shape
        x = np.broadcast_to(x, shape)
        y = np.broadcast_to(y, shape)
        dtype = np.result_type(x, y, np.float32)
        fp = np.broadcast_to(np.asarray(footprint, dtype=dtype), shape)
        total = np.zeros(shape, dtype)
        norm = 0.0
        amp = 1.0
        for k in range(octaves):
            f = frequency * (2.0 ** k)
            norm += amp
            weight = np.minimum(np.maximum((0.5 - fp * f) * 4.0, 0.0), 1.0)
            active = weight > 0.0
            n_active = int(np.count_nonzero(active))
            c, s = (float(v) for v in self.rot[octave0 + k])
            ox, oy = (float(v) for v in self.offsets[octave0 + k])
            if n_active == 0:
                total += amp * 0.5
            elif n_active < 0.5 * weight.size:  # fine octaves matter only near the camera
                total += amp * 0.5
                xa, ya, wa = x[active], y[active], weight[active]
                val = self.value((c * xa - s * ya) * f + ox, (s * xa + c * ya) * f + oy)
                total[active] += amp * wa * (val - 0.5)
            else:
                val = self.value((c * x - s * y) * f + ox, (s * x + c * y) * f + oy)
                total += amp * (0.5 + weight * (val - 0.5))
            amp *= gain
        return total / norm
