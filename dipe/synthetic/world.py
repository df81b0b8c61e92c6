"""One synthetic world: a road with its scenery, the ego vehicle's drive along it and the moving
agents, at a fixed list of frame times. Also the ground and sky appearance the renderer asks for.

``build_world`` is deterministic in its seed: the same seed gives the same world, bit for bit.
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from dipe.config import AgentsConfig
from dipe.synthetic import agents as ag
from dipe.synthetic.labels import CS, MOTION
from dipe.synthetic.noise import NoiseTable, box_coverage, hash01, smoothstep
from dipe.synthetic.prims import Prims
from dipe.synthetic.rig import vehicle_pose
from dipe.synthetic.road import Road, random_road
from dipe.synthetic.scenery import build_scenery

__all__ = ["World", "WorldSpec", "build_world"]


@dataclass(frozen=True)
class WorldSpec:
    """How to build a world: frame ``times`` (F,) in seconds, mean ego speed (m/s), agent
    densities, an urban (Cityscapes-like) or mixed (KITTI-like) scene, how often the road makes a
    sharp turn, and whether every motion pattern must be present (test drives)."""

    times: tuple[float, ...]
    ego_speed: float
    agents: AgentsConfig
    urban: bool = False
    sharp_turns: float = 0.4
    guarantee_patterns: bool = False


@dataclass(frozen=True)
class _GroundPoints:
    """Ground points (M of them) in the road's terms, float32: world ``x``, ``y``, arclength ``s``,
    signed lateral offset ``d`` and ``ad = |d|``, footprint ``fp``; which surface each lies on
    (boolean masks); and on side streets the junction's along/across coordinates ``u_side``,
    ``w_side`` and whether a point of the main road is at a side street's ``mouth``."""

    x: np.ndarray
    y: np.ndarray
    s: np.ndarray
    d: np.ndarray
    ad: np.ndarray
    fp: np.ndarray
    road_m: np.ndarray
    kerb_m: np.ndarray
    walk_m: np.ndarray
    terrain_m: np.ndarray
    side_road: np.ndarray
    mouth: np.ndarray
    u_side: np.ndarray
    w_side: np.ndarray


def _ground_points(road: Road, xy: np.ndarray, fp: np.ndarray) -> _GroundPoints:
    """Classify ground points (M,2) with footprints (M,) by the road's cross-section and its
    junctions' side streets."""
    sec = road.section
    s, d = road.road_coords(xy)
    junction_uw = [j.local(xy) for j in road.junctions]
    s, d = s.astype(np.float32), d.astype(np.float32)
    fp = fp.astype(np.float32)
    ad = np.abs(d)
    x, y = xy[:, 0].astype(np.float32), xy[:, 1].astype(np.float32)
    M = len(xy)
    # classes on the main road's cross-section
    road_m = ad < sec.road_half
    kerb_m = (ad >= sec.road_half) & (ad < sec.road_half + sec.kerb)
    walk_m = (ad >= sec.road_half + sec.kerb) & (ad < sec.sidewalk_outer)
    side_road = np.zeros(M, bool)
    side_walk = np.zeros(M, bool)
    mouth = np.zeros(M, bool)
    u_side = np.zeros(M, np.float32)
    w_side = np.zeros(M, np.float32)
    for j, (u, w) in zip(road.junctions, junction_uw):
        u, w = u.astype(np.float32), w.astype(np.float32)
        aw = np.abs(w)
        along = (np.abs(u) < j.length) & (ad >= sec.road_half - 1e-6)
        sr = along & (aw < j.half_width)
        sw = along & (aw >= j.half_width) & (aw < j.half_width + j.sidewalk)
        side_road |= sr
        side_walk |= sw & ~side_road
        mouth |= (aw < j.half_width + j.sidewalk) & road_m
        u_side = np.where(sr, u, u_side)
        w_side = np.where(sr, w, w_side)
    kerb_m &= ~side_road
    walk_m = (walk_m | side_walk) & ~side_road
    terrain_m = ~(road_m | kerb_m | walk_m | side_road)
    return _GroundPoints(x, y, s, d, ad, fp, road_m, kerb_m, walk_m, terrain_m, side_road, mouth,
                         u_side, w_side)


class World:
    """A built world. ``prims(i)`` are its primitives at frame i, ``vehicle_pose(i)`` the ego
    vehicle frame (x fwd, y left, z up; origin on the road below the rear axle) in the world."""

    def __init__(self, road: Road, static: Prims, agents: ag.AgentSet, times: np.ndarray,
                 ego: ag.EgoMotion, ego_d: float, vibration: np.ndarray, noise: NoiseTable,
                 sun: np.ndarray, tint: np.ndarray, sky_tint: np.ndarray) -> None:
        self.road = road
        self.static = static
        self.agents = agents
        self.times = times
        self.ego = ego
        self.ego_d = ego_d
        self.vibration = vibration  # (F,3) pitch, roll, heave
        self.noise = noise
        self.sun = sun
        self.tint = tint
        self.sky_tint = sky_tint

    def __len__(self) -> int:
        return len(self.times)

    def prims(self, i: int) -> Prims:
        return Prims.concat([self.static, self.agents.prims(i)])

    def vehicle_pose(self, i: int) -> np.ndarray:
        s = self.ego.s(np.array([self.times[i]]))
        xy, h = self.road.point_at(s, np.array([self.ego_d]))
        pitch, roll, heave = self.vibration[i]
        return vehicle_pose(xy[0], float(h[0]), heave, pitch, roll)

    # ------------------------------------------------------------------ appearance
    def ground(self, xy: np.ndarray, fp: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
        """Albedo (M,3) and Cityscapes id (M,) of ground points (M,2) with footprints (M,).

        Steps: where each point lies (road, side street, kerb, sidewalk, terrain), then each
        surface's appearance over its points.
        """
        g = _ground_points(self.road, xy, fp)
        semantic = np.full(len(xy), CS.TERRAIN, np.uint8)
        out = np.zeros((len(xy), 3), np.float32)
        surfaces = ((g.road_m | g.side_road, self._asphalt, CS.ROAD),
                    (g.kerb_m, self._kerb, CS.SIDEWALK),
                    (g.walk_m, self._sidewalk, CS.SIDEWALK),
                    (g.terrain_m, self._terrain, CS.TERRAIN))
        for mask, albedo, class_id in surfaces:
            idx = np.flatnonzero(mask)
            if len(idx):
                out[idx] = albedo(g, idx)
                semantic[idx] = class_id
        return np.clip(out, 0, 1), semantic

    def _asphalt(self, g: _GroundPoints, i: np.ndarray) -> np.ndarray:
        """Albedo (len(i),3) of asphalt: the main road's lanes, bike and parking lanes and paint,
        the side streets' centre lines and zebra crossings."""
        nt, sec = self.noise, self.road.section
        x, y, fp, d = g.x, g.y, g.fp, g.d
        a = nt.fbm(x[i], y[i], 0.12, 7, fp[i])
        patch = smoothstep(0.55, 0.62, nt.fbm(x[i] + 311.0, y[i], 0.05, 3, fp[i], octave0=8))
        # grit and tar stains at 0.7-6 cycles per metre: the texture a photometric loss sees on
        # the road at training resolution (without them a third of the road's pixels at 192x64
        # were within 2 grey levels of their neighbours, and mini never learned the ground plane)
        grit = nt.fbm(x[i], y[i], 0.7, 4, fp[i], octave0=11)
        stain = smoothstep(0.58, 0.7, nt.fbm(x[i] - 173.0, y[i] + 59.0, 0.35, 3, fp[i], octave0=5))
        grey = (0.30 + 0.30 * (a - 0.5) + 0.45 * (grit - 0.5)) * (1.0 - 0.2 * patch) * (1.0 - 0.3 * stain)
        col = grey[:, None] * self.tint[None]
        sd, sad, fpi = g.s[i], g.ad[i], fp[i]
        mouth = g.mouth[i]
        on_main = g.road_m[i] & ~g.side_road[i]
        bike = on_main & (sad >= sec.lane) & (sad < sec.lane + sec.bike) & ~mouth
        col[bike] *= np.array([1.45, 0.85, 0.78])
        park = on_main & (sad >= sec.lane + sec.bike) & ~mouth
        col[park] *= 1.1
        paint = np.zeros(len(i), np.float32)
        centre = box_coverage(d[i], -0.06, 0.06, fpi)
        if sec.dashed_centre:
            centre = centre * box_coverage(np.mod(sd, 9.0), 0.0, 3.0, fpi)
        paint += centre * on_main
        edge = box_coverage(sad, sec.lane - 0.07, sec.lane + 0.07, fpi)
        bike_edge = box_coverage(sad, sec.lane + sec.bike - 0.06, sec.lane + sec.bike + 0.06, fpi) * \
            box_coverage(np.mod(sd, 2.0), 0.0, 1.0, fpi)
        bays = box_coverage(np.mod(sd, 6.0), 0.0, 0.12, fpi) * park
        paint += (edge + bike_edge + 0.8 * bays) * on_main * ~mouth
        # side streets: dashed centre line and a zebra crossing at the mouth
        sr = g.side_road[i]
        us, ws = g.u_side[i], g.w_side[i]
        side_centre = box_coverage(ws, -0.06, 0.06, fpi) * box_coverage(np.mod(us, 9.0), 0.0, 3.0, fpi)
        zebra_band = box_coverage(np.abs(us), sec.sidewalk_outer + 0.5, sec.sidewalk_outer + 4.0, fpi)
        zebra = zebra_band * box_coverage(np.mod(ws, 1.0), 0.0, 0.5, fpi / 1.0)
        paint += sr * np.maximum(side_centre * (1 - zebra_band), zebra)
        paint = np.clip(paint, 0.0, 1.0)
        white = np.array([0.86, 0.86, 0.84]) * (0.9 + 0.2 * a)[:, None]
        return col * (1 - paint[:, None]) + white * paint[:, None]

    def _kerb(self, g: _GroundPoints, k: np.ndarray) -> np.ndarray:
        """Albedo (len(k),3) of the kerb stones."""
        noise = self.noise.fbm(g.x[k], g.y[k], 1.0, 5, g.fp[k])
        return (0.58 + 0.2 * (noise - 0.5))[:, None] * np.array([1.0, 1.0, 0.98])

    def _sidewalk(self, g: _GroundPoints, wk: np.ndarray) -> np.ndarray:
        """Albedo (len(wk),3) of the sidewalks: 0.4 m tiles with grout, each tile its own shade."""
        sec, fp = self.road.section, g.fp
        noise = self.noise.fbm(g.x[wk], g.y[wk], 0.5, 6, fp[wk])
        tu = g.s[wk] / 0.4
        tv = (g.ad[wk] - sec.road_half) / 0.4
        iu, iv = np.floor(tu), np.floor(tv)
        tile = box_coverage(tu - iu, 0.05, 1.0, fp[wk] / 0.4) * box_coverage(tv - iv, 0.05, 1.0, fp[wk] / 0.4)
        var = (hash01(iu, iv, np.sign(g.d[wk])) - 0.5) * np.clip(1 - fp[wk] / 0.3, 0, 1)
        base = (0.54 + 0.12 * var + 0.2 * (noise - 0.5))
        grout = 0.36 + 0.1 * noise
        v = grout * (1 - tile) + base * tile
        return v[:, None] * np.array([1.0, 0.97, 0.92])

    def _terrain(self, g: _GroundPoints, tr: np.ndarray) -> np.ndarray:
        """Albedo (len(tr),3) of the terrain: grass and dirt."""
        nt, x, y, fp = self.noise, g.x, g.y, g.fp
        noise = nt.fbm(x[tr], y[tr], 0.25, 6, fp[tr], octave0=4)
        m = smoothstep(0.35, 0.65, nt.fbm(x[tr], y[tr] + 97.0, 0.04, 3, fp[tr], octave0=12))
        grass = np.array([0.24, 0.34, 0.13])
        dirt = np.array([0.42, 0.37, 0.28])
        return (grass * (1 - m[:, None]) + dirt * m[:, None]) * (0.6 + 0.9 * noise)[:, None]

    def sky(self, dirs: np.ndarray) -> np.ndarray:
        """Colour (M,3) of the sky in unit directions (M,3): a gradient and a cloud layer."""
        dirs = dirs.astype(np.float32)
        el = np.clip(dirs[:, 2], -1.0, 1.0)
        horizon = np.array([0.86, 0.89, 0.93])
        zenith = np.array([0.40, 0.58, 0.86]) * self.sky_tint
        w = smoothstep(0.0, 0.55, el)[:, None]
        col = horizon * (1 - w) + zenith * w
        up = np.maximum(el, 0.02)
        cx, cy = dirs[:, 0] / up, dirs[:, 1] / up
        fp = 0.004 / up ** 2
        cloud = self.noise.fbm(cx, cy, 0.6, 6, fp, octave0=10)
        c = smoothstep(0.45, 0.75, cloud) * smoothstep(0.02, 0.15, el)
        col = col * (1 - c[:, None]) + np.array([0.95, 0.95, 0.96]) * c[:, None]
        return col


# ---------------------------------------------------------------------------------- construction
def _poisson(rng: np.random.Generator, density_per_100m: float, length: float, minimum: int = 0) -> int:
    return max(minimum, int(rng.poisson(max(density_per_100m, 0.0) * max(length, 0.0) / 100.0)))


def _vehicle(rng: np.random.Generator, truck_p: float = 0.08, bus_p: float = 0.04) -> ag.AgentTemplate:
    r = rng.random()
    if r < bus_p:
        return ag.bus(rng)
    if r < bus_p + truck_p:
        return ag.truck(rng)
    return ag.car(rng)


@dataclass
class _Placement:
    """What placing the agents of one motion pattern needs: the agents' random stream, the road
    and the ego's drive, the stretch of road in view, and the candidates placed so far (each with
    its own seed, counted up from a base drawn first)."""

    rng: np.random.Generator
    road: Road
    ego: ag.EgoMotion
    times: np.ndarray  # (F,) frame times, s
    duration: float  # times[-1] - times[0], s
    ego_speed: float  # the drive's initial speed v0, m/s
    ego_d: float  # the ego lane's lateral offset, m
    s_end: float  # the ego's arclength at the last frame, m
    behind: float  # road length kept behind the start, m
    ahead: float  # road length kept ahead of the end, m
    guarantee: bool  # a test drive: at least one agent of every motion pattern
    candidates: list[ag.Agent]
    next_seed: int

    @property
    def s_view_lo(self) -> float:
        return -10.0

    @property
    def s_view_hi(self) -> float:
        return self.s_end + 80.0

    def add(self, template: ag.AgentTemplate, motion, pattern: int) -> None:
        self.next_seed += 1
        self.candidates.append(ag.Agent(template, motion, pattern, self.next_seed))

    def at_least(self, n: int) -> int:
        """The minimum count of a motion pattern: ``n`` on a test drive, else 0."""
        return n if self.guarantee else 0

    def in_view_s(self, v: float) -> float:
        """For the guaranteed agents of a test drive: the s0 of an agent moving at v along the road
        that is 10-35 m ahead of the ego at a random moment of the drive."""
        rng, times = self.rng, self.times
        t_star = rng.uniform(times[0], times[-1])
        return float(self.ego.s(np.array([t_star]))[0]) + rng.uniform(10.0, 35.0) - v * t_star


def _drive_and_road(rng: np.random.Generator, spec: WorldSpec, times: np.ndarray,
                    behind: float, ahead: float) -> tuple[ag.EgoMotion, float, Road]:
    """The ego's drive (speed around ``spec.ego_speed``), its arclength at the last frame, and a
    random road long enough for it (with a junction in view on a test drive)."""
    v0 = spec.ego_speed * rng.uniform(0.85, 1.15)
    ego = ag.EgoMotion(s0=0.0, v0=v0, a=rng.uniform(0.0, 0.15), w=rng.uniform(0.3, 0.8))
    s_end = float(ego.s(np.array([times[-1]]))[0])
    force_j = rng.uniform(25.0, 45.0) + 0.5 * s_end if spec.guarantee_patterns else None
    road = random_road(rng, behind + s_end + ahead, behind, sharp_turns=spec.sharp_turns,
                       junctions_per_100m=0.5 if spec.urban else 0.35, force_junction_at=force_j,
                       urban=spec.urban)
    return ego, s_end, road


def _similar(p: _Placement, a: AgentsConfig) -> None:
    """Similar motion: ahead in the ego lane, the gap varying slowly."""
    rng = p.rng
    for _ in range(_poisson(rng, a.similar, 60.0, p.at_least(1))):
        gap = rng.uniform(9.0, 40.0)
        amp = rng.uniform(0.0, 2.0)
        p.add(_vehicle(rng), ag.RoadMotion(p.ego_d, gap, follow=1.0, amp=amp, w=rng.uniform(0.15, 0.5),
                                           phase=rng.uniform(0, 2 * np.pi)), MOTION.SIMILAR)


def _jam(p: _Placement) -> None:
    """Slow motion: a queue in the oncoming lane."""
    rng = p.rng
    s = p.s_view_lo + rng.uniform(0, 5)
    v = rng.uniform(0.5, 3.0)
    while s < p.s_view_hi + v * p.duration:
        t = _vehicle(rng, truck_p=0.1, bus_p=0.03)
        p.add(t, ag.RoadMotion(-p.ego_d, s, v=-v, reverse=True), MOTION.SLOW)
        s += t.length + rng.uniform(2.0, 6.0)


def _oncoming(p: _Placement, a: AgentsConfig) -> None:
    """Dissimilar motion: oncoming traffic at one platoon speed (no overtaking)."""
    rng = p.rng
    v = rng.uniform(7.0, 13.0)
    span = p.s_view_hi + (v + p.ego_speed) * p.duration - p.s_view_lo
    for n in range(_poisson(rng, a.oncoming, span, p.at_least(1))):
        s0 = p.in_view_s(-v) if (p.guarantee and n == 0) else rng.uniform(p.s_view_lo + 20.0,
                                                                          p.s_view_hi + v * p.duration)
        p.add(_vehicle(rng), ag.RoadMotion(-p.ego_d, s0, v=-v, reverse=True), MOTION.DISSIMILAR)


def _crossing(p: _Placement, a: AgentsConfig) -> None:
    """Dissimilar motion: on side streets, crossing when the ego is 12-60 m before the junction."""
    rng, times = p.rng, p.times
    for j_i, j in enumerate(p.road.junctions):
        if not (10.0 < j.s < p.s_end + 60.0):
            continue
        for _ in range(_poisson(rng, 100.0 * a.crossing, 1.0, p.at_least(1))):
            t_lo = p.ego.time_at(j.s - (45.0 if p.guarantee else 60.0))
            t_hi = p.ego.time_at(j.s - 12.0)
            lo, hi = max(t_lo, times[0] + 0.3), min(t_hi, times[-1] - 0.3)
            if hi <= lo:
                continue
            v = rng.uniform(6.0, 11.0) * rng.choice([-1.0, 1.0])
            w = 0.5 * j.half_width * np.sign(v)
            p.add(_vehicle(rng, truck_p=0.05, bus_p=0.02), ag.CrossMotion(j_i, v, rng.uniform(lo, hi), w),
                  MOTION.DISSIMILAR)


def _slow(p: _Placement, a: AgentsConfig) -> None:
    """Slow motion: vehicles crawling along the parking lanes."""
    rng, sec = p.rng, p.road.section
    for n in range(_poisson(rng, a.slow, p.s_view_hi - p.s_view_lo, p.at_least(1))):
        first = p.guarantee and n == 0
        side = -1.0 if first else rng.choice([-1.0, 1.0])
        v = rng.uniform(0.5, 2.5)
        s0 = p.in_view_s(v) if first else rng.uniform(p.s_view_lo + 15.0, p.s_view_hi)
        p.add(_vehicle(rng, truck_p=0.05, bus_p=0.0),
              ag.RoadMotion(side * sec.parking_centre, s0, v=-side * v, reverse=side > 0), MOTION.SLOW)


def _cyclists(p: _Placement, a: AgentsConfig) -> None:
    """Cyclists in the bike lanes, one speed per side."""
    rng, sec = p.rng, p.road.section
    speeds = {-1.0: rng.uniform(3.5, 6.5), 1.0: rng.uniform(3.5, 6.5)}
    for n in range(_poisson(rng, a.cyclists, p.s_view_hi - p.s_view_lo, p.at_least(1))):
        first = p.guarantee and n == 0
        side = -1.0 if first else rng.choice([-1.0, 1.0], p=[0.65, 0.35])
        s0 = p.in_view_s(speeds[-1.0]) if first else rng.uniform(p.s_view_lo + 12.0, p.s_view_hi)
        p.add(ag.cyclist(rng), ag.RoadMotion(side * sec.bike_centre, s0, v=-side * speeds[side],
                                             reverse=side > 0), MOTION.CYCLIST)


def _pedestrians(p: _Placement, a: AgentsConfig) -> None:
    """Pedestrians walking on the sidewalks (three guaranteed in view on a test drive)."""
    rng, sec = p.rng, p.road.section
    walk_lo, walk_hi = sec.road_half + sec.kerb + 0.4, sec.sidewalk_outer - 1.2
    for n in range(_poisson(rng, a.pedestrians, p.s_view_hi - p.s_view_lo, p.at_least(3))):
        side = rng.choice([-1.0, 1.0])
        v = rng.uniform(0.8, 1.6) * rng.choice([-1.0, 1.0])
        d = side * rng.uniform(walk_lo, max(walk_lo, walk_hi))
        s0 = p.in_view_s(v) if (p.guarantee and n < 3) else rng.uniform(p.s_view_lo + 5.0, p.s_view_hi)
        p.add(ag.pedestrian(rng), ag.RoadMotion(d, s0, v=v, reverse=v < 0), MOTION.PEDESTRIAN)


def _parked(p: _Placement, a: AgentsConfig) -> None:
    """Parked vehicles filling the parking lanes (static: background)."""
    rng, road, sec = p.rng, p.road, p.road.section
    for side in (-1.0, 1.0):
        for _ in range(_poisson(rng, a.parked, p.s_end + p.ahead)):
            s0 = rng.uniform(-p.behind + 10.0, p.s_end + p.ahead - 20.0)
            if road.in_junction(np.array([s0]), margin=3.0)[0]:
                continue
            p.add(_vehicle(rng, truck_p=0.06, bus_p=0.0),
                  ag.RoadMotion(side * (sec.parking_centre + rng.uniform(-0.1, 0.15)), s0,
                                reverse=bool(rng.random() < 0.15)),
                  MOTION.BACKGROUND)


def _place_agents(p: _Placement, a: AgentsConfig) -> list[ag.Agent]:
    """Every motion pattern's candidates, in a fixed order (it fixes the random draws)."""
    _similar(p, a)
    jam = (p.rng.random() < a.jam_probability) and not p.guarantee
    if jam:
        _jam(p)
    else:
        _oncoming(p, a)
    for place in (_crossing, _slow, _cyclists, _pedestrians, _parked):
        place(p, a)
    return p.candidates


@dataclass(frozen=True)
class _Look:
    vibration: np.ndarray  # (F,3) pitch, roll, heave
    sun: np.ndarray  # (3,) unit direction
    tint: np.ndarray  # (3,) asphalt tint
    sky_tint: np.ndarray  # (3,)
    noise: NoiseTable


def _look(rng: np.random.Generator, times: np.ndarray) -> _Look:
    """The camera vibration over ``times`` (F,), the sun, the tints and the noise table."""
    f = rng.uniform(0.8, 2.0, 3)
    phase = rng.uniform(0, 2 * np.pi, 3)
    amp = np.array([np.deg2rad(0.25), np.deg2rad(0.2), 0.01]) * rng.uniform(0.5, 1.5, 3)
    vib = amp[None] * np.sin(2 * np.pi * f[None] * times[:, None] + phase[None])
    sun_az, sun_el = rng.uniform(0, 2 * np.pi), np.deg2rad(rng.uniform(25, 65))
    sun = np.array([np.cos(sun_el) * np.cos(sun_az), np.cos(sun_el) * np.sin(sun_az), np.sin(sun_el)])
    tint = 1.0 + rng.uniform(-0.04, 0.04, 3)
    sky_tint = 1.0 + rng.uniform(-0.08, 0.08, 3)
    return _Look(vib, sun, tint, sky_tint, NoiseTable(int(rng.integers(1 << 31))))


def build_world(seed: np.random.SeedSequence | int, spec: WorldSpec) -> World:
    """Build the world of ``spec`` from ``seed`` (an int or a SeedSequence).

    Steps, each with its own random stream: the ego's drive and the road; the scenery along it;
    the agents of every motion pattern, kept where they do not collide; the look (vibration, sun,
    tints, noise).
    """
    ss = seed if isinstance(seed, np.random.SeedSequence) else np.random.SeedSequence(int(seed))
    rng_road, rng_scene, rng_agents, rng_look = (np.random.default_rng(s) for s in ss.spawn(4))
    times = np.asarray(spec.times, dtype=np.float64)
    behind, ahead = 50.0, 170.0
    ego, s_end, road = _drive_and_road(rng_road, spec, times, behind, ahead)
    static = build_scenery(rng_scene, road, -behind + 5.0, s_end + ahead - 10.0, urban=spec.urban)

    ego_d = -0.5 * road.section.lane
    placement = _Placement(
        rng=rng_agents, road=road, ego=ego, times=times,
        duration=float(times[-1] - times[0]) if len(times) > 1 else 0.0, ego_speed=ego.v0,
        ego_d=ego_d, s_end=s_end, behind=behind, ahead=ahead, guarantee=spec.guarantee_patterns,
        candidates=[], next_seed=int(rng_agents.integers(1 << 20)) * 64)
    candidates = _place_agents(placement, spec.agents)
    check_times = np.arange(times[0], times[-1] + 1e-9, 0.05)
    kept = ag.resolve_collisions(road, candidates, ag.car(np.random.default_rng(0)),
                                 ag.RoadMotion(ego_d, 0.0, follow=1.0), check_times, ego.s(check_times))
    agents = ag.AgentSet(road, kept, times, ego.s(times))

    look = _look(rng_look, times)
    return World(road, static, agents, times, ego, ego_d, look.vibration, look.noise, look.sun,
                 look.tint, look.sky_tint)
