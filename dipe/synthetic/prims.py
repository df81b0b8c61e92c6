"""Primitives of the synthetic world: oriented boxes and ellipsoids with a material, a colour, a
texture seed and labels, stored as arrays (one row per primitive) so the renderer can gather them.
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np

__all__ = ["BOX", "ELLIPSOID", "Mat", "Prims"]

BOX = 0
ELLIPSOID = 1


class Mat:
    """Material ids (what texture function a primitive's surface uses)."""

    FACADE = 1
    WALL = 2
    HEDGE = 3
    POLE = 4
    SIGN = 5
    TRUNK = 6
    CROWN = 7
    CAR_BODY = 8
    CAR_CABIN = 9
    CHASSIS = 10
    TRUCK_BOX = 11
    BUS = 12
    SKIN = 13
    CLOTH = 14
    BIKE = 15


@dataclass
class Prims:
    """N primitives. ``R`` maps local to world (columns are the local axes), ``half`` are the
    half extents along the local axes; a box's local frame is x forward (length), y left, z up.
    Shapes: shape/material/seed/semantic/motion/instance (N,), center/half/color (N,3), R (N,3,3).
    """

    shape: np.ndarray
    center: np.ndarray
    R: np.ndarray
    half: np.ndarray
    material: np.ndarray
    color: np.ndarray
    seed: np.ndarray
    semantic: np.ndarray
    motion: np.ndarray
    instance: np.ndarray

    def __len__(self) -> int:
        return len(self.shape)

    @staticmethod
    def empty() -> "Prims":
        return Prims(np.zeros(0, np.int8), np.zeros((0, 3)), np.zeros((0, 3, 3)), np.zeros((0, 3)),
                     np.zeros(0, np.int16), np.zeros((0, 3)), np.zeros(0, np.int64),
                     np.zeros(0, np.uint8), np.zeros(0, np.uint8), np.zeros(0, np.int32))

    @staticmethod
    def concat(parts: list["Prims"]) -> "Prims":
        parts = [p for p in parts if len(p)]
        if not parts:
            return Prims.empty()
        return Prims(*(np.concatenate([getattr(p, f) for p in parts]) for f in Prims.__dataclass_fields__))

    def subset(self, index: np.ndarray) -> "Prims":
        return Prims(*(getattr(self, f)[index] for f in Prims.__dataclass_fields__))

    def corners(self) -> np.ndarray:
        """(N,8,3) world corners of each primitive's box (an ellipsoid's bounding box)."""
        signs = np.array([[sx, sy, sz] for sx in (-1, 1) for sy in (-1, 1) for sz in (-1, 1)], float)
        local = signs[None] * self.half[:, None, :]  # (N,8,3)
        return self.center[:, None, :] + np.einsum("nij,nkj->nki", self.R, local)


class PrimBuilder:
    """Collects primitives one at a time (scene construction), then freezes them into Prims."""

    def __init__(self) -> None:
        self.rows: list[tuple] = []

    def add(self, center, R, half, material, color, seed, semantic, motion=0, instance=0,
            shape=BOX) -> None:
        self.rows.append((shape, np.asarray(center, float), np.asarray(R, float), np.asarray(half, float),
                          material, np.asarray(color, float), int(seed), semantic, motion, instance))

    def build(self) -> Prims:
        if not self.rows:
            return Prims.empty()
        cols = list(zip(*self.rows))
        return Prims(np.array(cols[0], np.int8), np.stack(cols[1]), np.stack(cols[2]), np.stack(cols[3]),
                     np.array(cols[4], np.int16), np.stack(cols[5]), np.array(cols[6], np.int64),
                     np.array(cols[7], np.uint8), np.array(cols[8], np.uint8), np.array(cols[9], np.int32))
