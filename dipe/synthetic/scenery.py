"""The static scene along a road: building facades and walls at varying setbacks, hedges, trees,
street lamps, traffic signs, and buildings along the side streets. Nothing here moves; all of it
is background (motion label 0)."""

from __future__ import annotations

import numpy as np

from dipe.synthetic.labels import CS
from dipe.synthetic.prims import ELLIPSOID, Mat, PrimBuilder, Prims
from dipe.synthetic.rig import rot_z
from dipe.synthetic.road import Road

__all__ = ["build_scenery"]

FACADE_COLOURS = np.array([
    [0.80, 0.74, 0.62], [0.72, 0.70, 0.66], [0.62, 0.38, 0.30], [0.85, 0.82, 0.74],
    [0.55, 0.56, 0.58], [0.78, 0.62, 0.45], [0.66, 0.72, 0.74], [0.90, 0.88, 0.82],
    [0.48, 0.40, 0.36], [0.75, 0.68, 0.55],
])
SIGN_COLOURS = np.array([[0.8, 0.08, 0.06], [0.1, 0.25, 0.7], [0.85, 0.65, 0.05]])


def _footprint_ok(road: Road, centre: np.ndarray, heading: float, half_l: float, half_w: float,
                  clearance: float, own_junction: int | None = None) -> bool:
    """No part of the footprint (centre (2,), half extents) comes closer than ``clearance`` to
    the main road's centreline, nor enters a side street."""
    c, s = np.cos(heading), np.sin(heading)
    fx, fy = np.array([c, s]), np.array([-s, c])
    pts = np.array([centre + a * half_l * fx + b * half_w * fy
                    for a in (-1, 0, 1) for b in (-1, 0, 1)])
    _, d = road.road_coords(pts)
    if np.any(np.abs(d) < clearance):
        return False
    for j_i, j in enumerate(road.junctions):
        u, w = j.local(pts)
        inside = (np.abs(w) < j.half_width + j.sidewalk + 0.5) & (np.abs(u) < j.length + 5)
        if inside.any():
            return False
    return True


def _building(pb: PrimBuilder, rng: np.random.Generator, centre: np.ndarray, heading: float,
              length: float, depth: float, height: float) -> None:
    col = FACADE_COLOURS[rng.integers(len(FACADE_COLOURS))] * rng.uniform(0.85, 1.1)
    pb.add([centre[0], centre[1], height / 2], rot_z(heading), [length / 2, depth / 2, height / 2],
           Mat.FACADE, col, rng.integers(1 << 30), CS.BUILDING)


def _tree(pb: PrimBuilder, rng: np.random.Generator, xy: np.ndarray) -> None:
    trunk_h = rng.uniform(2.0, 3.5)
    r = rng.uniform(1.3, 2.6)
    rz = r * rng.uniform(0.8, 1.3)
    seed = rng.integers(1 << 30)
    pb.add([xy[0], xy[1], trunk_h / 2], np.eye(3), [0.15, 0.15, trunk_h / 2], Mat.TRUNK,
           [0.35, 0.26, 0.18], seed, CS.VEGETATION)
    green = np.array([0.22, 0.36, 0.14]) * rng.uniform(0.8, 1.2) + rng.uniform(-0.04, 0.04, 3)
    pb.add([xy[0], xy[1], trunk_h + 0.8 * rz], rot_z(rng.uniform(0, np.pi)), [r, r * rng.uniform(0.8, 1.1), rz],
           Mat.CROWN, green, seed + 1, CS.VEGETATION, shape=ELLIPSOID)


def _lamp(pb: PrimBuilder, rng: np.random.Generator, xy: np.ndarray, heading: float, side: float) -> None:
    h = rng.uniform(6.0, 8.0)
    seed = rng.integers(1 << 30)
    grey = [0.45, 0.46, 0.48]
    pb.add([xy[0], xy[1], h / 2], rot_z(heading), [0.09, 0.09, h / 2], Mat.POLE, grey, seed, CS.POLE)
    arm = 1.6
    n = np.array([-np.sin(heading), np.cos(heading)]) * (-side)  # towards the road
    c = xy + n * arm / 2
    pb.add([c[0], c[1], h - 0.1], rot_z(heading), [0.08, arm / 2, 0.07], Mat.POLE, grey, seed + 1, CS.POLE)


def _sign(pb: PrimBuilder, rng: np.random.Generator, xy: np.ndarray, heading: float) -> None:
    """A traffic sign facing traffic that drives in direction ``heading``."""
    h = rng.uniform(2.2, 2.8)
    seed = rng.integers(1 << 30)
    pb.add([xy[0], xy[1], h / 2], rot_z(heading), [0.04, 0.04, h / 2], Mat.POLE, [0.5, 0.5, 0.52], seed, CS.POLE)
    size = rng.uniform(0.3, 0.4)
    col = SIGN_COLOURS[rng.integers(len(SIGN_COLOURS))]
    # local +x of the plate faces oncoming traffic (against ``heading``)
    pb.add([xy[0], xy[1], h + size], rot_z(heading + np.pi), [0.02, size, size], Mat.SIGN, col, seed + 1,
           CS.TRAFFIC_SIGN)


def _frontage_building(pb: PrimBuilder, rng: np.random.Generator, road: Road, side: float, sc: float,
                       length: float, urban: bool) -> None:
    """A building centred at arclength ``sc``, set back from the sidewalk; moved further back and
    made shallower (up to three tries) until it keeps clear of the road and side streets."""
    outer = road.section.sidewalk_outer
    setback = rng.uniform(0.0, 2.5) if urban else rng.uniform(0.5, 7.0)
    depth = rng.uniform(8.0, 16.0)
    height = rng.uniform(10.0, 24.0) if urban else rng.uniform(5.0, 20.0)
    for _ in range(3):
        xy, h = road.point_at(np.array([sc]), np.array([side * (outer + setback + depth / 2)]))
        if _footprint_ok(road, xy[0], h[0], length / 2, depth / 2, outer + 0.2):
            _building(pb, rng, xy[0], h[0], length, depth, height)
            break
        setback += 2.0
        depth *= 0.7


def _frontage_wall(pb: PrimBuilder, rng: np.random.Generator, road: Road, side: float, s: float,
                   length: float) -> None:
    """A garden wall or a hedge along ``[s, s + length]``, with up to two trees behind it."""
    outer = road.section.sidewalk_outer
    sc = s + length / 2
    setback = rng.uniform(0.0, 1.5)
    xy, h = road.point_at(np.array([sc]), np.array([side * (outer + setback + 0.2)]))
    if _footprint_ok(road, xy[0], h[0], length / 2, 0.2, outer):
        hedge = rng.random() < 0.4
        height = rng.uniform(1.0, 1.8) if hedge else rng.uniform(1.0, 2.6)
        thick = 0.8 if hedge else 0.3
        if hedge:
            col = np.array([0.2, 0.33, 0.13]) * rng.uniform(0.8, 1.2)
            pb.add([xy[0, 0], xy[0, 1], height / 2], rot_z(h[0]), [length / 2, thick / 2, height / 2],
                   Mat.HEDGE, col, rng.integers(1 << 30), CS.VEGETATION)
        else:
            col = np.array([0.62, 0.33, 0.25]) * rng.uniform(0.8, 1.15)
            pb.add([xy[0, 0], xy[0, 1], height / 2], rot_z(h[0]), [length / 2, thick / 2, height / 2],
                   Mat.WALL, col, rng.integers(1 << 30), CS.WALL)
    for _ in range(rng.integers(0, 3)):
        xy, _ = road.point_at(np.array([s + rng.uniform(0, length)]),
                              np.array([side * (outer + setback + rng.uniform(2.5, 6.0))]))
        if _footprint_ok(road, xy[0], 0.0, 0.3, 0.3, outer + 1.5):
            _tree(pb, rng, xy[0])


def _frontage_open(pb: PrimBuilder, rng: np.random.Generator, road: Road, side: float, s: float,
                   length: float) -> None:
    """Open ground along ``[s, s + length]`` with one to three trees."""
    outer = road.section.sidewalk_outer
    for _ in range(rng.integers(1, 4)):
        xy, _ = road.point_at(np.array([s + rng.uniform(0, length)]),
                              np.array([side * (outer + rng.uniform(2.0, 10.0))]))
        if _footprint_ok(road, xy[0], 0.0, 0.3, 0.3, outer + 1.5):
            _tree(pb, rng, xy[0])


def _frontage(pb: PrimBuilder, rng: np.random.Generator, road: Road, side: float, s_lo: float,
              s_hi: float, urban: bool) -> None:
    """One side's frontage from ``s_lo`` to ``s_hi``: buildings, walls with hedges, open ground
    with trees, one after the other (none across a junction)."""
    s = s_lo + rng.uniform(0, 8)
    while s < s_hi:
        kind = rng.choice(["building", "wall", "open"], p=[0.9, 0.07, 0.03] if urban else [0.62, 0.22, 0.16])
        length = rng.uniform(10.0, 30.0) if kind == "building" else rng.uniform(8.0, 25.0)
        if road.in_junction(np.array([s, s + length / 2, s + length]), margin=2.0).any():
            s += 3.0
            continue
        if kind == "building":
            _frontage_building(pb, rng, road, side, s + length / 2, length, urban)
        elif kind == "wall":
            _frontage_wall(pb, rng, road, side, s, length)
        else:
            _frontage_open(pb, rng, road, side, s, length)
        s += length + (rng.uniform(0.0, 2.0) if urban else rng.uniform(0.0, 7.0))


def _street_furniture(pb: PrimBuilder, rng: np.random.Generator, road: Road, side: float, s_lo: float,
                      s_hi: float) -> None:
    """One side's lamps (every 22-40 m) and traffic signs (every 30-80 m) on the sidewalk."""
    sec = road.section
    s = s_lo + rng.uniform(0, 20)
    while s < s_hi:
        if not road.in_junction(np.array([s]), margin=1.0)[0]:
            xy, h = road.point_at(np.array([s]), np.array([side * (sec.road_half + sec.kerb + 0.45)]))
            _lamp(pb, rng, xy[0], h[0], side)
        s += rng.uniform(22.0, 40.0)
    s = s_lo + rng.uniform(0, 30)
    while s < s_hi:
        if not road.in_junction(np.array([s]), margin=1.0)[0]:
            xy, h = road.point_at(np.array([s]), np.array([side * (sec.road_half + sec.kerb + 0.35)]))
            _sign(pb, rng, xy[0], h[0] if side < 0 else h[0] + np.pi)
        s += rng.uniform(30.0, 80.0)


def _tree_row(pb: PrimBuilder, rng: np.random.Generator, road: Road, side: float, s_lo: float,
              s_hi: float) -> None:
    """One side's row of street trees at the sidewalk's outer edge, every 8-16 m."""
    outer = road.section.sidewalk_outer
    s = s_lo + rng.uniform(0, 10)
    while s < s_hi:
        if not road.in_junction(np.array([s]), margin=2.0)[0]:
            xy, _ = road.point_at(np.array([s]), np.array([side * (outer - 0.7)]))
            _tree(pb, rng, xy[0])
        s += rng.uniform(8.0, 16.0)


def _side_street_buildings(pb: PrimBuilder, rng: np.random.Generator, road: Road, s_lo: float,
                           s_hi: float) -> None:
    """Buildings along both sides of every side street near ``[s_lo, s_hi]``."""
    outer = road.section.sidewalk_outer
    for j in road.junctions:
        if not (s_lo - 30 < j.s < s_hi + 30):
            continue
        normal = np.array([-j.tangent[1], j.tangent[0]])
        heading = float(np.arctan2(normal[1], normal[0]))
        for u_sign in (-1.0, 1.0):
            for w_sign in (-1.0, 1.0):
                u = outer + rng.uniform(3.0, 8.0)
                while u < j.length - 5:
                    length = rng.uniform(10.0, 25.0)
                    depth = rng.uniform(8.0, 14.0)
                    w = w_sign * (j.half_width + j.sidewalk + rng.uniform(0.5, 4.0) + depth / 2)
                    centre = j.center + u_sign * (u + length / 2) * normal + w * j.tangent
                    c, s_ = np.cos(heading), np.sin(heading)
                    pts = np.array([centre + a * length / 2 * np.array([c, s_]) + b * depth / 2 * np.array([-s_, c])
                                    for a in (-1, 0, 1) for b in (-1, 0, 1)])
                    _, d = road.road_coords(pts)
                    if np.all(np.abs(d) > outer + 0.2):
                        _building(pb, rng, centre, heading, length, depth, rng.uniform(6.0, 20.0))
                    u += length + rng.uniform(0.0, 5.0)


def build_scenery(rng: np.random.Generator, road: Road, s_lo: float, s_hi: float, *, urban: bool) -> Prims:
    """Static primitives along both sides of ``road`` between arclengths ``s_lo`` and ``s_hi``.

    Per side: whether it is tree-lined, its frontage, its street furniture, its tree row; then the
    side streets' buildings. The order fixes the random draws.
    """
    pb = PrimBuilder()
    for side in (-1.0, 1.0):
        tree_lined = rng.random() < (0.35 if urban else 0.55)
        _frontage(pb, rng, road, side, s_lo, s_hi, urban)
        _street_furniture(pb, rng, road, side, s_lo, s_hi)
        if tree_lined:
            _tree_row(pb, rng, road, side, s_lo, s_hi)
    _side_street_buildings(pb, rng, road, s_lo, s_hi)
    return pb.build()
