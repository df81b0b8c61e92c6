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
        """Albedo (M,3) and Cityscapes id (M,) of ground points (M,2) with footprints (M,)."""
        nt = self.noise
        sec = self.road.section
        s, d = self.road.road_coords(xy)
        junction_uw = [j.local(xy) for j in self.road.junctions]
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
        for j, (u, w) in zip(self.road.junctions, junction_uw):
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

        semantic = np.full(M, CS.TERRAIN, np.uint8)
        out = np.zeros((M, 3), np.float32)
        asphalt_idx = np.flatnonzero(road_m | side_road)
        if len(asphalt_idx):
            i = asphalt_idx
            a = nt.fbm(x[i], y[i], 0.12, 7, fp[i])
            patch = smoothstep(0.55, 0.62, nt.fbm(x[i] + 311.0, y[i], 0.05, 3, fp[i], octave0=8))
            grey = (0.30 + 0.30 * (a - 0.5)) * (1.0 - 0.2 * patch)
            col = grey[:, None] * self.tint[None]
            sd, sad, fpi = s[i], ad[i], fp[i]
            on_main = road_m[i] & ~side_road[i]
            bike = on_main & (sad >= sec.lane) & (sad < sec.lane + sec.bike) & ~mouth[i]
            col[bike] *= np.array([1.45, 0.85, 0.78])
            park = on_main & (sad >= sec.lane + sec.bike) & ~mouth[i]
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
            paint += (edge + bike_edge + 0.8 * bays) * on_main * ~mouth[i]
            # side streets: dashed centre line and a zebra crossing at the mouth
            sr = side_road[i]
            us, ws = u_side[i], w_side[i]
            side_centre = box_coverage(ws, -0.06, 0.06, fpi) * box_coverage(np.mod(us, 9.0), 0.0, 3.0, fpi)
            zebra_band = box_coverage(np.abs(us), sec.sidewalk_outer + 0.5, sec.sidewalk_outer + 4.0, fpi)
            zebra = zebra_band * box_coverage(np.mod(ws, 1.0), 0.0, 0.5, fpi / 1.0)
            paint += sr * np.maximum(side_centre * (1 - zebra_band), zebra)
            paint = np.clip(paint, 0.0, 1.0)
            white = np.array([0.86, 0.86, 0.84]) * (0.9 + 0.2 * a)[:, None]
            out[i] = col * (1 - paint[:, None]) + white * paint[:, None]
            semantic[i] = CS.ROAD
        k = np.flatnonzero(kerb_m)
        if len(k):
            g = nt.fbm(x[k], y[k], 1.0, 5, fp[k])
            out[k] = (0.58 + 0.2 * (g - 0.5))[:, None] * np.array([1.0, 1.0, 0.98])
            semantic[k] = CS.SIDEWALK
        wk = np.flatnonzero(walk_m)
        if len(wk):
            g = nt.fbm(x[wk], y[wk], 0.5, 6, fp[wk])
            tu = s[wk] / 0.4
            tv = (ad[wk] - sec.road_half) / 0.4
            iu, iv = np.floor(tu), np.floor(tv)
            tile = box_coverage(tu - iu, 0.05, 1.0, fp[wk] / 0.4) * box_coverage(tv - iv, 0.05, 1.0, fp[wk] / 0.4)
            var = (hash01(iu, iv, np.sign(d[wk])) - 0.5) * np.clip(1 - fp[wk] / 0.3, 0, 1)
            base = (0.54 + 0.12 * var + 0.2 * (g - 0.5))
            grout = 0.36 + 0.1 * g
            v = grout * (1 - tile) + base * tile
            out[wk] = v[:, None] * np.array([1.0, 0.97, 0.92])
            semantic[wk] = CS.SIDEWALK
        tr = np.flatnonzero(terrain_m)
        if len(tr):
            g = nt.fbm(x[tr], y[tr], 0.25, 6, fp[tr], octave0=4)
            m = smoothstep(0.35, 0.65, nt.fbm(x[tr], y[tr] + 97.0, 0.04, 3, fp[tr], octave0=12))
            grass = np.array([0.24, 0.34, 0.13])
            dirt = np.array([0.42, 0.37, 0.28])
            out[tr] = (grass * (1 - m[:, None]) + dirt * m[:, None]) * (0.6 + 0.9 * g)[:, None]
            semantic[tr] = CS.TERRAIN
        return np.clip(out, 0, 1), semantic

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


def build_world(seed: np.random.SeedSequence | int, spec: WorldSpec) -> World:
    """Build the world of ``spec`` from ``seed`` (an int or a SeedSequence)."""
    ss = seed if isinstance(seed, np.random.SeedSequence) else np.random.SeedSequence(int(seed))
    rng_road, rng_scene, rng_agents, rng_look = (np.random.default_rng(s) for s in ss.spawn(4))
    times = np.asarray(spec.times, dtype=np.float64)
    T = float(times[-1] - times[0]) if len(times) > 1 else 0.0
    v0 = spec.ego_speed * rng_road.uniform(0.85, 1.15)
    ego = ag.EgoMotion(s0=0.0, v0=v0, a=rng_road.uniform(0.0, 0.15), w=rng_road.uniform(0.3, 0.8))
    s_end = float(ego.s(np.array([times[-1]]))[0])
    behind, ahead = 50.0, 170.0
    force_j = rng_road.uniform(25.0, 45.0) + 0.5 * s_end if spec.guarantee_patterns else None
    road = random_road(rng_road, behind + s_end + ahead, behind, sharp_turns=spec.sharp_turns,
                       junctions_per_100m=0.5 if spec.urban else 0.35, force_junction_at=force_j,
                       urban=spec.urban)
    sec = road.section
    static = build_scenery(rng_scene, road, -behind + 5.0, s_end + ahead - 10.0, urban=spec.urban)

    a = spec.agents
    rng = rng_agents
    g = spec.guarantee_patterns
    ego_d = -0.5 * sec.lane
    s_view_lo, s_view_hi = -10.0, s_end + 80.0
    candidates: list[ag.Agent] = []
    seed_counter = [int(rng.integers(1 << 20)) * 64]

    def add(template, motion, pattern):
        seed_counter[0] += 1
        candidates.append(ag.Agent(template, motion, pattern, seed_counter[0]))

    # similar: ahead in the ego lane, gap varying slowly
    for _ in range(_poisson(rng, a.similar, 60.0, 1 if g else 0)):
        gap = rng.uniform(9.0, 40.0)
        amp = rng.uniform(0.0, 2.0)
        add(_vehicle(rng), ag.RoadMotion(ego_d, gap, follow=1.0, amp=amp, w=rng.uniform(0.15, 0.5),
                                         phase=rng.uniform(0, 2 * np.pi)), MOTION.SIMILAR)
    jam = (rng.random() < a.jam_probability) and not g

    def in_view_s(v: float) -> float:
        """For the guaranteed agents of a test drive: the s0 of an agent moving at v along the road
        that is 10-35 m ahead of the ego at a random moment of the drive."""
        t_star = rng.uniform(times[0], times[-1])
        return float(ego.s(np.array([t_star]))[0]) + rng.uniform(10.0, 35.0) - v * t_star

    if jam:  # a slow queue in the oncoming lane
        s = s_view_lo + rng.uniform(0, 5)
        v = rng.uniform(0.5, 3.0)
        while s < s_view_hi + v * T:
            t = _vehicle(rng, truck_p=0.1, bus_p=0.03)
            add(t, ag.RoadMotion(-ego_d, s, v=-v, reverse=True), MOTION.SLOW)
            s += t.length + rng.uniform(2.0, 6.0)
    else:  # oncoming traffic at one platoon speed (no overtaking)
        v = rng.uniform(7.0, 13.0)
        span = s_view_hi + (v + v0) * T - s_view_lo
        for n in range(_poisson(rng, a.oncoming, span, 1 if g else 0)):
            s0 = in_view_s(-v) if (g and n == 0) else rng.uniform(s_view_lo + 20.0, s_view_hi + v * T)
            add(_vehicle(rng), ag.RoadMotion(-ego_d, s0, v=-v, reverse=True), MOTION.DISSIMILAR)
    # crossing: on side streets, crossing when the ego is 12-60 m before the junction
    for j_i, j in enumerate(road.junctions):
        if not (10.0 < j.s < s_end + 60.0):
            continue
        for _ in range(_poisson(rng, 100.0 * a.crossing, 1.0, 1 if g else 0)):
            t_lo = ego.time_at(j.s - (45.0 if g else 60.0))
            t_hi = ego.time_at(j.s - 12.0)
            lo, hi = max(t_lo, times[0] + 0.3), min(t_hi, times[-1] - 0.3)
            if hi <= lo:
                continue
            v = rng.uniform(6.0, 11.0) * rng.choice([-1.0, 1.0])
            w = 0.5 * j.half_width * np.sign(v)
            add(_vehicle(rng, truck_p=0.05, bus_p=0.02), ag.CrossMotion(j_i, v, rng.uniform(lo, hi), w),
                MOTION.DISSIMILAR)
    # slow: crawling along the parking lanes
    for n in range(_poisson(rng, a.slow, s_view_hi - s_view_lo, 1 if g else 0)):
        first = g and n == 0
        side = -1.0 if first else rng.choice([-1.0, 1.0])
        v = rng.uniform(0.5, 2.5)
        s0 = in_view_s(v) if first else rng.uniform(s_view_lo + 15.0, s_view_hi)
        add(_vehicle(rng, truck_p=0.05, bus_p=0.0),
            ag.RoadMotion(side * sec.parking_centre, s0, v=-side * v, reverse=side > 0), MOTION.SLOW)
    # cyclists in the bike lanes, one speed per side
    speeds = {-1.0: rng.uniform(3.5, 6.5), 1.0: rng.uniform(3.5, 6.5)}
    for n in range(_poisson(rng, a.cyclists, s_view_hi - s_view_lo, 1 if g else 0)):
        first = g and n == 0
        side = -1.0 if first else rng.choice([-1.0, 1.0], p=[0.65, 0.35])
        s0 = in_view_s(speeds[-1.0]) if first else rng.uniform(s_view_lo + 12.0, s_view_hi)
        add(ag.cyclist(rng), ag.RoadMotion(side * sec.bike_centre, s0, v=-side * speeds[side], reverse=side > 0),
            MOTION.CYCLIST)
    # pedestrians walking on the sidewalks
    walk_lo, walk_hi = sec.road_half + sec.kerb + 0.4, sec.sidewalk_outer - 1.2
    for n in range(_poisson(rng, a.pedestrians, s_view_hi - s_view_lo, 3 if g else 0)):
        side = rng.choice([-1.0, 1.0])
        v = rng.uniform(0.8, 1.6) * rng.choice([-1.0, 1.0])
        d = side * rng.uniform(walk_lo, max(walk_lo, walk_hi))
        s0 = in_view_s(v) if (g and n < 3) else rng.uniform(s_view_lo + 5.0, s_view_hi)
        add(ag.pedestrian(rng), ag.RoadMotion(d, s0, v=v, reverse=v < 0), MOTION.PEDESTRIAN)
    # parked vehicles fill the parking lanes (static: background)
    for side in (-1.0, 1.0):
        for _ in range(_poisson(rng, a.parked, s_end + ahead)):
            s0 = rng.uniform(-behind + 10.0, s_end + ahead - 20.0)
            if road.in_junction(np.array([s0]), margin=3.0)[0]:
                continue
            add(_vehicle(rng, truck_p=0.06, bus_p=0.0),
                ag.RoadMotion(side * (sec.parking_centre + rng.uniform(-0.1, 0.15)), s0, reverse=bool(rng.random() < 0.15)),
                MOTION.BACKGROUND)

    check_times = np.arange(times[0], times[-1] + 1e-9, 0.05)
    kept = ag.resolve_collisions(road, candidates, ag.car(np.random.default_rng(0)),
                                 ag.RoadMotion(ego_d, 0.0, follow=1.0), check_times, ego.s(check_times))
    agents = ag.AgentSet(road, kept, times, ego.s(times))

    f = rng_look.uniform(0.8, 2.0, 3)
    phase = rng_look.uniform(0, 2 * np.pi, 3)
    amp = np.array([np.deg2rad(0.25), np.deg2rad(0.2), 0.01]) * rng_look.uniform(0.5, 1.5, 3)
    vib = amp[None] * np.sin(2 * np.pi * f[None] * times[:, None] + phase[None])
    sun_az, sun_el = rng_look.uniform(0, 2 * np.pi), np.deg2rad(rng_look.uniform(25, 65))
    sun = np.array([np.cos(sun_el) * np.cos(sun_az), np.cos(sun_el) * np.sin(sun_az), np.sin(sun_el)])
    tint = 1.0 + rng_look.uniform(-0.04, 0.04, 3)
    sky_tint = 1.0 + rng_look.uniform(-0.08, 0.08, 3)
    noise = NoiseTable(int(rng_look.integers(1 << 31)))
    return World(road, static, agents, times, ego, ego_d, vib, noise, sun, tint, sky_tint)
