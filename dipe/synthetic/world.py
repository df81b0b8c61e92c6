"""One synthetic world: a road with its scenery, the ego vehicle's drive along it and the moving
agents, at a fixed list of frame times. Also the ground and sky appearance the renderer asks for.

``build_world`` is deterministic in its seed: the same seed gives the same world, bit for bit.
Its constants: lengths in metres, speeds in m/s, noise frequencies in cycles per metre; a
random quantity's range ``(lo, hi)`` is drawn from uniformly.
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
class _Fbm:
    """One fractal-noise layer of a surface: its lowest ``frequency``, its ``octaves``, and the
    ``first_octave`` of the noise table's per-octave rotations and offsets it uses (layers that
    start at different octaves do not look alike)."""

    frequency: float
    octaves: int
    first_octave: int = 0

    def __call__(self, noise: NoiseTable, x: np.ndarray, y: np.ndarray,
                 footprint: np.ndarray) -> np.ndarray:
        """The layer at ground points (x, y) with pixel footprints ``footprint``, in [0, 1]."""
        return noise.fbm(x, y, self.frequency, self.octaves, footprint, octave0=self.first_octave)


# ---------------------------------------------------------------------------- ground appearance
_SIDE_STREET_TOLERANCE = 1e-6  # a side street begins at the main road's kerb line, less rounding

_ASPHALT_GRAIN = _Fbm(0.12, 7)  # the asphalt's large-scale grey variation
_ASPHALT_PATCH = _Fbm(0.05, 3, 8)  # repaired patches, a shade darker
_ASPHALT_GRIT = _Fbm(0.7, 4, 11)  # grit, 0.7-6 cycles per metre
_ASPHALT_STAIN = _Fbm(0.35, 3, 5)  # tar stains
_PATCH_SHIFT_X = 311.0  # where the patch layer samples the noise, apart from the grain's
_STAIN_SHIFT = (-173.0, 59.0)  # the same for the stains, in x and y
_PATCH_EDGES = (0.55, 0.62)  # patch noise: from no patch to a whole one (smoothstep)
_STAIN_EDGES = (0.58, 0.7)  # stain noise: from no stain to a whole one
_ASPHALT_GREY = 0.30  # the asphalt's mean grey
_GRAIN_CONTRAST = 0.30  # grey per unit of grain noise about its mean
_GRIT_CONTRAST = 0.45  # grey per unit of grit noise about its mean
_PATCH_DARKENING = 0.2  # share of the grey a whole patch takes away
_STAIN_DARKENING = 0.3  # share of the grey a whole stain takes away
_BIKE_LANE_TINT = (1.45, 0.85, 0.78)  # the bike lanes' red surface, as a factor on the asphalt
_PARKING_LANE_BRIGHTNESS = 1.1  # the parking lanes' lighter asphalt

_CENTRE_LINE_HALF_WIDTH = 0.06  # the centre lines (main road and side streets)
_CENTRE_DASH = (9.0, 3.0)  # a dashed centre line's period and dash length
_LANE_EDGE_HALF_WIDTH = 0.07  # the line between a driving lane and the bike lane
_BIKE_EDGE_HALF_WIDTH = 0.06  # the dashed line between the bike lane and the parking lane
_BIKE_EDGE_DASH = (2.0, 1.0)  # its period and dash length
_BAY_LINE = (6.0, 0.12)  # the parking bays' period and the width of the line between two bays
_BAY_LINE_PAINT = 0.8  # how much paint a bay line has (a worn white)
_ZEBRA_BAND = (0.5, 4.0)  # the zebra crossing across a side street: from/to past the sidewalk's outer edge
_ZEBRA_STRIPE = (1.0, 0.5)  # the zebra's period and stripe width
_PAINT_WHITE = (0.86, 0.86, 0.84)  # the road markings' colour
_PAINT_SHADE = (0.9, 0.2)  # markings' brightness: shade[0] + shade[1] * the asphalt's grain noise

_KERB_NOISE = _Fbm(1.0, 5)  # the kerb stones' texture
_KERB_GREY = 0.58  # their mean grey
_KERB_CONTRAST = 0.2  # grey per unit of noise about its mean
_KERB_TINT = (1.0, 1.0, 0.98)

_SIDEWALK_NOISE = _Fbm(0.5, 6)  # the sidewalk's texture
_TILE = 0.4  # a sidewalk tile's side
_GROUT = 0.05  # the grout's width, in tiles
_TILE_SHADE_FADE = 0.3  # a footprint this wide no longer shows the tiles' own shades
_TILE_GREY = 0.54  # a tile's mean grey
_TILE_SHADE_CONTRAST = 0.12  # grey per unit of a tile's own shade about its mean
_SIDEWALK_CONTRAST = 0.2  # grey per unit of texture noise about its mean
_GROUT_GREY = (0.36, 0.1)  # the grout's grey: grey[0] + grey[1] * the texture noise
_SIDEWALK_TINT = (1.0, 0.97, 0.92)

_TERRAIN_NOISE = _Fbm(0.25, 6, 4)  # the terrain's texture, also its brightness
_DIRT_NOISE = _Fbm(0.04, 3, 12)  # where the grass gives way to dirt
_DIRT_SHIFT_Y = 97.0  # where the dirt layer samples the noise, apart from the texture's
_DIRT_EDGES = (0.35, 0.65)  # dirt noise: from grass to dirt (smoothstep)
_GRASS = (0.24, 0.34, 0.13)
_DIRT = (0.42, 0.37, 0.28)
_TERRAIN_BRIGHTNESS = (0.6, 0.9)  # brightness[0] + brightness[1] * the texture noise

# ------------------------------------------------------------------------------- sky appearance
_HORIZON = (0.86, 0.89, 0.93)  # the sky's colour at the horizon
_ZENITH = (0.40, 0.58, 0.86)  # its colour at the top of the gradient (times the sky tint)
_ZENITH_FROM = 0.55  # the sine of the elevation where the gradient reaches the zenith colour
_CLOUD_MIN_ELEVATION = 0.02  # the sine of elevation below which rays meet the cloud plane as at it
_CLOUD_FOOTPRINT = 0.004  # a pixel's footprint on the cloud plane straight up (grows as 1/sin^2)
_CLOUDS = _Fbm(0.6, 6, 10)  # the cloud layer's noise
_CLOUD_EDGES = (0.45, 0.75)  # cloud noise: from clear sky to a whole cloud
_CLOUD_FADE_IN = (0.02, 0.15)  # the sine of elevation over which the clouds fade in above the horizon
_CLOUD_WHITE = (0.95, 0.95, 0.96)

# ---------------------------------------------------------------------------------- construction
_ROAD_BEHIND = 50.0  # road kept behind the ego's start
_ROAD_AHEAD = 170.0  # road kept ahead of the ego's end
_SCENERY_INSET = (5.0, 10.0)  # the scenery starts this far after the road's start / ends before its end
_EGO_SPEED_SPREAD = (0.85, 1.15)  # the drive's initial speed, as a factor on the spec's mean speed
_EGO_SPEED_SWING = (0.0, 0.15)  # the drive's speed swing, as a share of its initial speed
_EGO_SPEED_SWING_RATE = (0.3, 0.8)  # its angular frequency, rad/s
_FORCED_JUNCTION_AHEAD = (25.0, 45.0)  # a test drive's junction: this far past the middle of the drive
_URBAN_JUNCTIONS_PER_100M = 0.5  # side streets of an urban (Cityscapes-like) road
_MIXED_JUNCTIONS_PER_100M = 0.35  # side streets of a mixed (KITTI-like) road
_VIEW_BEHIND = 10.0  # the stretch of road in view starts this far behind the ego's start
_VIEW_AHEAD = 80.0  # and ends this far ahead of its end
_GUARANTEED_AHEAD = (10.0, 35.0)  # a test drive's guaranteed agent: this far ahead at a random moment
_AGENT_SEED_BASES = 1 << 20  # the agents' seeds count up from a base drawn among this many
_AGENT_SEED_STRIDE = 64  # bases lie this far apart
_COLLISION_CHECK_STEP = 0.05  # s between the instants at which agents are checked for collisions


@dataclass(frozen=True)
class _VehicleMix:
    """Which vehicles a stream of traffic holds: the ``truck`` and ``bus`` shares, the rest cars."""

    truck: float
    bus: float


_TRAFFIC = _VehicleMix(truck=0.08, bus=0.04)  # vehicles ahead and oncoming
_JAM_TRAFFIC = _VehicleMix(truck=0.1, bus=0.03)  # a queue in the oncoming lane
_CROSSING_TRAFFIC = _VehicleMix(truck=0.05, bus=0.02)  # vehicles on the side streets
_CRAWLING_TRAFFIC = _VehicleMix(truck=0.05, bus=0.0)  # vehicles crawling along the parking lanes
_PARKED_VEHICLES = _VehicleMix(truck=0.06, bus=0.0)

_SIMILAR_STRETCH = 60.0  # road over which agents.similar (per 100 m) counts the vehicles ahead
_SIMILAR_GAP_SWING = (0.0, 2.0)  # the amplitude of its gap's slow variation
_SIMILAR_GAP_RATE = (0.15, 0.5)  # the variation's angular frequency, rad/s
_JAM_START = (0.0, 5.0)  # the queue's first vehicle: this far into the stretch in view
_JAM_SPEED = (0.5, 3.0)
_JAM_SPACING = (2.0, 6.0)  # the gap between two vehicles of the queue
_ONCOMING_SPEED = (7.0, 13.0)  # the oncoming platoon's speed
_ONCOMING_START = 20.0  # oncoming vehicles start at least this far into the stretch in view
_CROSSING_JUNCTIONS = (10.0, 60.0)  # junctions with crossing traffic: from this far ahead of the ego's
                                    # start to this far past its end
_CROSSING_EGO_BEFORE = (12.0, 60.0)  # a vehicle crosses while the ego is this far before the junction
_CROSSING_EGO_BEFORE_TEST = 45.0  # on a test drive at most this far (so that it is in view)
_CROSSING_TIME_MARGIN = 0.3  # s: a crossing at least this long after the first / before the last frame
_CROSSING_SPEED = (6.0, 11.0)
_CRAWLING_SPEED = (0.5, 2.5)
_CRAWLING_START = 15.0  # crawling vehicles start at least this far into the stretch in view
_CYCLIST_SPEED = (3.5, 6.5)  # one speed per side of the road
_CYCLIST_SIDE = (0.65, 0.35)  # the shares of cyclists on the ego's side and the oncoming side
_CYCLIST_START = 12.0  # cyclists start at least this far into the stretch in view
_PEDESTRIAN_KERB_CLEARANCE = 0.4  # pedestrians walk at least this far from the kerb
_PEDESTRIAN_OUTER_CLEARANCE = 1.2  # and this far from the sidewalk's outer edge
_PEDESTRIAN_SPEED = (0.8, 1.6)
_PEDESTRIANS_GUARANTEED = 3  # in view on a test drive
_PEDESTRIAN_START = 5.0  # pedestrians start at least this far into the stretch in view
_PARKED_FROM = 10.0  # parked vehicles: from this far after the road's start
_PARKED_TO = 20.0  # to this far before its end
_PARKED_JUNCTION_MARGIN = 3.0  # and not within this of a junction's mouth
_PARKED_OFFSET = (-0.1, 0.15)  # a parked vehicle's offset from the parking lane's centre, outwards
_PARKED_REVERSED = 0.15  # the share of parked vehicles facing against the road

# ------------------------------------------------------------------------------------- the look
_VIBRATION_RATE = (0.8, 2.0)  # Hz, of the camera's pitch, roll and heave
_VIBRATION_AMPLITUDE = (np.deg2rad(0.25), np.deg2rad(0.2), 0.01)  # pitch, roll (rad), heave (m)
_VIBRATION_SPREAD = (0.5, 1.5)  # each amplitude's factor
_SUN_ELEVATION = (25, 65)  # degrees
_ASPHALT_TINT_SPREAD = 0.04  # each channel of the asphalt's tint: 1 +- this
_SKY_TINT_SPREAD = 0.08  # each channel of the sky's tint: 1 +- this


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
    signed lateral offset ``d`` and ``abs_d = |d|``, pixel ``footprint``; which surface each lies
    on (boolean masks); and on side streets the junction's along/across coordinates ``side_u``,
    ``side_w`` and whether a point of the main road is at a side street's mouth (``at_mouth``)."""

    x: np.ndarray
    y: np.ndarray
    s: np.ndarray
    d: np.ndarray
    abs_d: np.ndarray
    footprint: np.ndarray
    on_road: np.ndarray  # the main road's carriageway
    on_kerb: np.ndarray
    on_sidewalk: np.ndarray
    on_terrain: np.ndarray
    on_side_street: np.ndarray  # a side street's carriageway
    at_mouth: np.ndarray
    side_u: np.ndarray
    side_w: np.ndarray


def _ground_points(road: Road, xy: np.ndarray, footprint: np.ndarray) -> _GroundPoints:
    """Classify ground points (M,2) with footprints (M,) by the road's cross-section and its
    junctions' side streets."""
    section = road.section
    s, d = road.road_coords(xy)
    junction_uw = [j.local(xy) for j in road.junctions]
    s, d = s.astype(np.float32), d.astype(np.float32)
    footprint = footprint.astype(np.float32)
    abs_d = np.abs(d)
    x, y = xy[:, 0].astype(np.float32), xy[:, 1].astype(np.float32)
    count = len(xy)
    # classes on the main road's cross-section
    on_road = abs_d < section.road_half
    on_kerb = (abs_d >= section.road_half) & (abs_d < section.road_half + section.kerb)
    on_sidewalk = (abs_d >= section.road_half + section.kerb) & (abs_d < section.sidewalk_outer)
    on_side_street = np.zeros(count, bool)
    on_side_sidewalk = np.zeros(count, bool)
    at_mouth = np.zeros(count, bool)
    side_u = np.zeros(count, np.float32)
    side_w = np.zeros(count, np.float32)
    for junction, (u, w) in zip(road.junctions, junction_uw):
        u, w = u.astype(np.float32), w.astype(np.float32)
        abs_w = np.abs(w)
        along = (np.abs(u) < junction.length) & (abs_d >= section.road_half - _SIDE_STREET_TOLERANCE)
        carriageway = along & (abs_w < junction.half_width)
        sidewalk = along & (abs_w >= junction.half_width) & (abs_w < junction.half_width + junction.sidewalk)
        on_side_street |= carriageway
        on_side_sidewalk |= sidewalk & ~on_side_street
        at_mouth |= (abs_w < junction.half_width + junction.sidewalk) & on_road
        side_u = np.where(carriageway, u, side_u)
        side_w = np.where(carriageway, w, side_w)
    on_kerb &= ~on_side_street
    on_sidewalk = (on_sidewalk | on_side_sidewalk) & ~on_side_street
    on_terrain = ~(on_road | on_kerb | on_sidewalk | on_side_street)
    return _GroundPoints(x, y, s, d, abs_d, footprint, on_road, on_kerb, on_sidewalk, on_terrain,
                         on_side_street, at_mouth, side_u, side_w)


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
        """Albedo (M,3) and Cityscapes id (M,) of ground points (M,2) with footprints ``fp`` (M,).

        Steps: where each point lies (road, side street, kerb, sidewalk, terrain), then each
        surface's appearance over its points.
        """
        g = _ground_points(self.road, xy, fp)
        semantic = np.full(len(xy), CS.TERRAIN, np.uint8)
        out = np.zeros((len(xy), 3), np.float32)
        surfaces = ((g.on_road | g.on_side_street, self._asphalt, CS.ROAD),
                    (g.on_kerb, self._kerb, CS.SIDEWALK),
                    (g.on_sidewalk, self._sidewalk, CS.SIDEWALK),
                    (g.on_terrain, self._terrain, CS.TERRAIN))
        for mask, albedo, class_id in surfaces:
            idx = np.flatnonzero(mask)
            if len(idx):
                out[idx] = albedo(g, idx)
                semantic[idx] = class_id
        return np.clip(out, 0, 1), semantic

    def _asphalt(self, g: _GroundPoints, idx: np.ndarray) -> np.ndarray:
        """Albedo (len(idx),3) of asphalt at the points ``idx`` of ``g``: the main road's lanes,
        bike and parking lanes and paint, the side streets' centre lines and zebra crossings."""
        noise, section = self.noise, self.road.section
        x, y, footprint = g.x[idx], g.y[idx], g.footprint[idx]
        s, d, abs_d = g.s[idx], g.d[idx], g.abs_d[idx]
        grain = _ASPHALT_GRAIN(noise, x, y, footprint)
        patch = smoothstep(*_PATCH_EDGES, _ASPHALT_PATCH(noise, x + _PATCH_SHIFT_X, y, footprint))
        # grit and tar stains at 0.7-6 cycles per metre: the texture a photometric loss sees on
        # the road at training resolution (without them a third of the road's pixels at 192x64
        # were within 2 grey levels of their neighbours, and mini never learned the ground plane)
        grit = _ASPHALT_GRIT(noise, x, y, footprint)
        stain = smoothstep(*_STAIN_EDGES,
                           _ASPHALT_STAIN(noise, x + _STAIN_SHIFT[0], y + _STAIN_SHIFT[1], footprint))
        grey = ((_ASPHALT_GREY + _GRAIN_CONTRAST * (grain - 0.5) + _GRIT_CONTRAST * (grit - 0.5))
                * (1.0 - _PATCH_DARKENING * patch) * (1.0 - _STAIN_DARKENING * stain))
        colour = grey[:, None] * self.tint[None]
        at_mouth = g.at_mouth[idx]
        on_main = g.on_road[idx] & ~g.on_side_street[idx]
        bike_lane = on_main & (abs_d >= section.lane) & (abs_d < section.lane + section.bike) & ~at_mouth
        colour[bike_lane] *= np.array(_BIKE_LANE_TINT)
        parking_lane = on_main & (abs_d >= section.lane + section.bike) & ~at_mouth
        colour[parking_lane] *= _PARKING_LANE_BRIGHTNESS
        paint = np.zeros(len(idx), np.float32)
        centre_line = box_coverage(d, -_CENTRE_LINE_HALF_WIDTH, _CENTRE_LINE_HALF_WIDTH, footprint)
        if section.dashed_centre:
            centre_line = centre_line * _dashes(s, _CENTRE_DASH, footprint)
        paint += centre_line * on_main
        lane_edge = box_coverage(abs_d, section.lane - _LANE_EDGE_HALF_WIDTH,
                                 section.lane + _LANE_EDGE_HALF_WIDTH, footprint)
        bike_edge = box_coverage(abs_d, section.lane + section.bike - _BIKE_EDGE_HALF_WIDTH,
                                 section.lane + section.bike + _BIKE_EDGE_HALF_WIDTH, footprint) * \
            _dashes(s, _BIKE_EDGE_DASH, footprint)
        bay_lines = _dashes(s, _BAY_LINE, footprint) * parking_lane
        paint += (lane_edge + bike_edge + _BAY_LINE_PAINT * bay_lines) * on_main * ~at_mouth
        # side streets: dashed centre line and a zebra crossing at the mouth
        on_side_street = g.on_side_street[idx]
        side_u, side_w = g.side_u[idx], g.side_w[idx]
        side_centre_line = (box_coverage(side_w, -_CENTRE_LINE_HALF_WIDTH, _CENTRE_LINE_HALF_WIDTH, footprint)
                            * _dashes(side_u, _CENTRE_DASH, footprint))
        zebra_band = box_coverage(np.abs(side_u), section.sidewalk_outer + _ZEBRA_BAND[0],
                                  section.sidewalk_outer + _ZEBRA_BAND[1], footprint)
        zebra = zebra_band * _dashes(side_w, _ZEBRA_STRIPE, footprint)
        paint += on_side_street * np.maximum(side_centre_line * (1 - zebra_band), zebra)
        paint = np.clip(paint, 0.0, 1.0)
        white = np.array(_PAINT_WHITE) * (_PAINT_SHADE[0] + _PAINT_SHADE[1] * grain)[:, None]
        return colour * (1 - paint[:, None]) + white * paint[:, None]

    def _kerb(self, g: _GroundPoints, idx: np.ndarray) -> np.ndarray:
        """Albedo (len(idx),3) of the kerb stones at the points ``idx`` of ``g``."""
        noise = _KERB_NOISE(self.noise, g.x[idx], g.y[idx], g.footprint[idx])
        return (_KERB_GREY + _KERB_CONTRAST * (noise - 0.5))[:, None] * np.array(_KERB_TINT)

    def _sidewalk(self, g: _GroundPoints, idx: np.ndarray) -> np.ndarray:
        """Albedo (len(idx),3) of the sidewalks at the points ``idx`` of ``g``: square tiles with
        grout, each tile its own shade."""
        section, footprint = self.road.section, g.footprint[idx]
        noise = _SIDEWALK_NOISE(self.noise, g.x[idx], g.y[idx], footprint)
        tile_u = g.s[idx] / _TILE  # tile coordinates along and across the road
        tile_v = (g.abs_d[idx] - section.road_half) / _TILE
        tile_col, tile_row = np.floor(tile_u), np.floor(tile_v)
        tile = (box_coverage(tile_u - tile_col, _GROUT, 1.0, footprint / _TILE)
                * box_coverage(tile_v - tile_row, _GROUT, 1.0, footprint / _TILE))
        shade = (hash01(tile_col, tile_row, np.sign(g.d[idx])) - 0.5) * np.clip(1 - footprint / _TILE_SHADE_FADE, 0, 1)
        tile_grey = (_TILE_GREY + _TILE_SHADE_CONTRAST * shade + _SIDEWALK_CONTRAST * (noise - 0.5))
        grout_grey = _GROUT_GREY[0] + _GROUT_GREY[1] * noise
        grey = grout_grey * (1 - tile) + tile_grey * tile
        return grey[:, None] * np.array(_SIDEWALK_TINT)

    def _terrain(self, g: _GroundPoints, idx: np.ndarray) -> np.ndarray:
        """Albedo (len(idx),3) of the terrain at the points ``idx`` of ``g``: grass and dirt."""
        x, y, footprint = g.x[idx], g.y[idx], g.footprint[idx]
        noise = _TERRAIN_NOISE(self.noise, x, y, footprint)
        dirt = smoothstep(*_DIRT_EDGES, _DIRT_NOISE(self.noise, x, y + _DIRT_SHIFT_Y, footprint))
        return ((np.array(_GRASS) * (1 - dirt[:, None]) + np.array(_DIRT) * dirt[:, None])
                * (_TERRAIN_BRIGHTNESS[0] + _TERRAIN_BRIGHTNESS[1] * noise)[:, None])

    def sky(self, dirs: np.ndarray) -> np.ndarray:
        """Colour (M,3) of the sky in unit directions (M,3): a gradient and a cloud layer."""
        dirs = dirs.astype(np.float32)
        elevation = np.clip(dirs[:, 2], -1.0, 1.0)  # its sine
        zenith = np.array(_ZENITH) * self.sky_tint
        w = smoothstep(0.0, _ZENITH_FROM, elevation)[:, None]
        colour = np.array(_HORIZON) * (1 - w) + zenith * w
        up = np.maximum(elevation, _CLOUD_MIN_ELEVATION)
        cloud_x, cloud_y = dirs[:, 0] / up, dirs[:, 1] / up  # where the ray meets the cloud plane
        footprint = _CLOUD_FOOTPRINT / up ** 2
        cloud = smoothstep(*_CLOUD_EDGES, _CLOUDS(self.noise, cloud_x, cloud_y, footprint)) \
            * smoothstep(*_CLOUD_FADE_IN, elevation)
        return colour * (1 - cloud[:, None]) + np.array(_CLOUD_WHITE) * cloud[:, None]


def _dashes(along: np.ndarray, period_and_length: tuple[float, float], footprint: np.ndarray) -> np.ndarray:
    """Coverage of a pixel of width ``footprint`` at ``along`` by dashes of ``period_and_length``
    (each dash starting at a multiple of the period)."""
    period, length = period_and_length
    return box_coverage(np.mod(along, period), 0.0, length, footprint)


# ---------------------------------------------------------------------------------- construction
def _poisson(rng: np.random.Generator, density_per_100m: float, length: float, minimum: int = 0) -> int:
    return max(minimum, int(rng.poisson(max(density_per_100m, 0.0) * max(length, 0.0) / 100.0)))


def _vehicle(rng: np.random.Generator, mix: _VehicleMix = _TRAFFIC) -> ag.AgentTemplate:
    """A car, truck or bus, drawn with the shares of ``mix``."""
    r = rng.random()
    if r < mix.bus:
        return ag.bus(rng)
    if r < mix.bus + mix.truck:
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
        return -_VIEW_BEHIND

    @property
    def s_view_hi(self) -> float:
        return self.s_end + _VIEW_AHEAD

    def add(self, template: ag.AgentTemplate, motion, pattern: int) -> None:
        self.next_seed += 1
        self.candidates.append(ag.Agent(template, motion, pattern, self.next_seed))

    def at_least(self, n: int) -> int:
        """The minimum count of a motion pattern: ``n`` on a test drive, else 0."""
        return n if self.guarantee else 0

    def in_view_s(self, v: float) -> float:
        """For the guaranteed agents of a test drive: the s0 of an agent moving at v along the road
        that is ``_GUARANTEED_AHEAD`` of the ego at a random moment of the drive."""
        rng, times = self.rng, self.times
        t_star = rng.uniform(times[0], times[-1])
        return float(self.ego.s(np.array([t_star]))[0]) + rng.uniform(*_GUARANTEED_AHEAD) - v * t_star


def _drive_and_road(rng: np.random.Generator, spec: WorldSpec, times: np.ndarray,
                    behind: float, ahead: float) -> tuple[ag.EgoMotion, float, Road]:
    """The ego's drive (speed around ``spec.ego_speed``), its arclength at the last frame, and a
    random road long enough for it (with a junction in view on a test drive)."""
    v0 = spec.ego_speed * rng.uniform(*_EGO_SPEED_SPREAD)
    ego = ag.EgoMotion(s0=0.0, v0=v0, a=rng.uniform(*_EGO_SPEED_SWING), w=rng.uniform(*_EGO_SPEED_SWING_RATE))
    s_end = float(ego.s(np.array([times[-1]]))[0])
    forced_junction = rng.uniform(*_FORCED_JUNCTION_AHEAD) + 0.5 * s_end if spec.guarantee_patterns else None
    junctions = _URBAN_JUNCTIONS_PER_100M if spec.urban else _MIXED_JUNCTIONS_PER_100M
    road = random_road(rng, behind + s_end + ahead, behind, sharp_turns=spec.sharp_turns,
                       junctions_per_100m=junctions, force_junction_at=forced_junction, urban=spec.urban)
    return ego, s_end, road


def _similar(p: _Placement, a: AgentsConfig) -> None:
    """Similar motion: ahead in the ego lane, the gap varying slowly."""
    rng = p.rng
    for _ in range(_poisson(rng, a.similar, _SIMILAR_STRETCH, p.at_least(1))):
        gap = rng.uniform(*a.similar_gap)
        swing = rng.uniform(*_SIMILAR_GAP_SWING)
        p.add(_vehicle(rng), ag.RoadMotion(p.ego_d, gap, follow=1.0, amp=swing, w=rng.uniform(*_SIMILAR_GAP_RATE),
                                           phase=rng.uniform(0, 2 * np.pi)), MOTION.SIMILAR)


def _jam(p: _Placement) -> None:
    """Slow motion: a queue in the oncoming lane."""
    rng = p.rng
    s = p.s_view_lo + rng.uniform(*_JAM_START)
    v = rng.uniform(*_JAM_SPEED)
    while s < p.s_view_hi + v * p.duration:
        template = _vehicle(rng, _JAM_TRAFFIC)
        p.add(template, ag.RoadMotion(-p.ego_d, s, v=-v, reverse=True), MOTION.SLOW)
        s += template.length + rng.uniform(*_JAM_SPACING)


def _oncoming(p: _Placement, a: AgentsConfig) -> None:
    """Dissimilar motion: oncoming traffic at one platoon speed (no overtaking)."""
    rng = p.rng
    v = rng.uniform(*_ONCOMING_SPEED)
    span = p.s_view_hi + (v + p.ego_speed) * p.duration - p.s_view_lo
    for n in range(_poisson(rng, a.oncoming, span, p.at_least(1))):
        s0 = p.in_view_s(-v) if (p.guarantee and n == 0) else rng.uniform(p.s_view_lo + _ONCOMING_START,
                                                                          p.s_view_hi + v * p.duration)
        p.add(_vehicle(rng), ag.RoadMotion(-p.ego_d, s0, v=-v, reverse=True), MOTION.DISSIMILAR)


def _crossing(p: _Placement, a: AgentsConfig) -> None:
    """Dissimilar motion: on side streets, crossing while the ego is ``_CROSSING_EGO_BEFORE`` the
    junction (``a.crossing`` vehicles per junction)."""
    rng, times = p.rng, p.times
    nearest, farthest = _CROSSING_EGO_BEFORE
    for index, junction in enumerate(p.road.junctions):
        if not (_CROSSING_JUNCTIONS[0] < junction.s < p.s_end + _CROSSING_JUNCTIONS[1]):
            continue
        for _ in range(_poisson(rng, 100.0 * a.crossing, 1.0, p.at_least(1))):
            t_lo = p.ego.time_at(junction.s - (_CROSSING_EGO_BEFORE_TEST if p.guarantee else farthest))
            t_hi = p.ego.time_at(junction.s - nearest)
            lo = max(t_lo, times[0] + _CROSSING_TIME_MARGIN)
            hi = min(t_hi, times[-1] - _CROSSING_TIME_MARGIN)
            if hi <= lo:
                continue
            v = rng.uniform(*_CROSSING_SPEED) * rng.choice([-1.0, 1.0])
            w = 0.5 * junction.half_width * np.sign(v)  # in the middle of its side of the street
            p.add(_vehicle(rng, _CROSSING_TRAFFIC), ag.CrossMotion(index, v, rng.uniform(lo, hi), w),
                  MOTION.DISSIMILAR)


def _slow(p: _Placement, a: AgentsConfig) -> None:
    """Slow motion: vehicles crawling along the parking lanes."""
    rng, section = p.rng, p.road.section
    for n in range(_poisson(rng, a.slow, p.s_view_hi - p.s_view_lo, p.at_least(1))):
        first = p.guarantee and n == 0
        side = -1.0 if first else rng.choice([-1.0, 1.0])
        v = rng.uniform(*_CRAWLING_SPEED)
        s0 = p.in_view_s(v) if first else rng.uniform(p.s_view_lo + _CRAWLING_START, p.s_view_hi)
        p.add(_vehicle(rng, _CRAWLING_TRAFFIC),
              ag.RoadMotion(side * section.parking_centre, s0, v=-side * v, reverse=side > 0), MOTION.SLOW)


def _cyclists(p: _Placement, a: AgentsConfig) -> None:
    """Cyclists in the bike lanes, one speed per side."""
    rng, section = p.rng, p.road.section
    speeds = {-1.0: rng.uniform(*_CYCLIST_SPEED), 1.0: rng.uniform(*_CYCLIST_SPEED)}
    for n in range(_poisson(rng, a.cyclists, p.s_view_hi - p.s_view_lo, p.at_least(1))):
        first = p.guarantee and n == 0
        side = -1.0 if first else rng.choice([-1.0, 1.0], p=list(_CYCLIST_SIDE))
        s0 = p.in_view_s(speeds[-1.0]) if first else rng.uniform(p.s_view_lo + _CYCLIST_START, p.s_view_hi)
        p.add(ag.cyclist(rng), ag.RoadMotion(side * section.bike_centre, s0, v=-side * speeds[side],
                                             reverse=side > 0), MOTION.CYCLIST)


def _pedestrians(p: _Placement, a: AgentsConfig) -> None:
    """Pedestrians walking on the sidewalks (``_PEDESTRIANS_GUARANTEED`` in view on a test drive)."""
    rng, section = p.rng, p.road.section
    walk_lo = section.road_half + section.kerb + _PEDESTRIAN_KERB_CLEARANCE
    walk_hi = section.sidewalk_outer - _PEDESTRIAN_OUTER_CLEARANCE
    guaranteed = _PEDESTRIANS_GUARANTEED
    for n in range(_poisson(rng, a.pedestrians, p.s_view_hi - p.s_view_lo, p.at_least(guaranteed))):
        side = rng.choice([-1.0, 1.0])
        v = rng.uniform(*_PEDESTRIAN_SPEED) * rng.choice([-1.0, 1.0])
        d = side * rng.uniform(walk_lo, max(walk_lo, walk_hi))
        s0 = (p.in_view_s(v) if (p.guarantee and n < guaranteed)
              else rng.uniform(p.s_view_lo + _PEDESTRIAN_START, p.s_view_hi))
        p.add(ag.pedestrian(rng), ag.RoadMotion(d, s0, v=v, reverse=v < 0), MOTION.PEDESTRIAN)


def _parked(p: _Placement, a: AgentsConfig) -> None:
    """Parked vehicles filling the parking lanes (static: background)."""
    rng, road, section = p.rng, p.road, p.road.section
    for side in (-1.0, 1.0):
        for _ in range(_poisson(rng, a.parked, p.s_end + p.ahead)):
            s0 = rng.uniform(-p.behind + _PARKED_FROM, p.s_end + p.ahead - _PARKED_TO)
            if road.in_junction(np.array([s0]), margin=_PARKED_JUNCTION_MARGIN)[0]:
                continue
            p.add(_vehicle(rng, _PARKED_VEHICLES),
                  ag.RoadMotion(side * (section.parking_centre + rng.uniform(*_PARKED_OFFSET)), s0,
                                reverse=bool(rng.random() < _PARKED_REVERSED)),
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
    rate = rng.uniform(*_VIBRATION_RATE, 3)
    phase = rng.uniform(0, 2 * np.pi, 3)
    amplitude = np.array(_VIBRATION_AMPLITUDE) * rng.uniform(*_VIBRATION_SPREAD, 3)
    vibration = amplitude[None] * np.sin(2 * np.pi * rate[None] * times[:, None] + phase[None])
    sun_az, sun_el = rng.uniform(0, 2 * np.pi), np.deg2rad(rng.uniform(*_SUN_ELEVATION))
    sun = np.array([np.cos(sun_el) * np.cos(sun_az), np.cos(sun_el) * np.sin(sun_az), np.sin(sun_el)])
    tint = 1.0 + rng.uniform(-_ASPHALT_TINT_SPREAD, _ASPHALT_TINT_SPREAD, 3)
    sky_tint = 1.0 + rng.uniform(-_SKY_TINT_SPREAD, _SKY_TINT_SPREAD, 3)
    return _Look(vibration, sun, tint, sky_tint, NoiseTable(int(rng.integers(1 << 31))))


def build_world(seed: np.random.SeedSequence | int, spec: WorldSpec) -> World:
    """Build the world of ``spec`` from ``seed`` (an int or a SeedSequence).

    Steps, each with its own random stream: the ego's drive and the road; the scenery along it;
    the agents of every motion pattern, kept where they do not collide; the look (vibration, sun,
    tints, noise).
    """
    ss = seed if isinstance(seed, np.random.SeedSequence) else np.random.SeedSequence(int(seed))
    rng_road, rng_scene, rng_agents, rng_look = (np.random.default_rng(s) for s in ss.spawn(4))
    times = np.asarray(spec.times, dtype=np.float64)
    behind, ahead = _ROAD_BEHIND, _ROAD_AHEAD
    ego, s_end, road = _drive_and_road(rng_road, spec, times, behind, ahead)
    static = build_scenery(rng_scene, road, -behind + _SCENERY_INSET[0], s_end + ahead - _SCENERY_INSET[1],
                           urban=spec.urban)

    ego_d = -0.5 * road.section.lane  # the middle of the ego lane
    placement = _Placement(
        rng=rng_agents, road=road, ego=ego, times=times,
        duration=float(times[-1] - times[0]) if len(times) > 1 else 0.0, ego_speed=ego.v0,
        ego_d=ego_d, s_end=s_end, behind=behind, ahead=ahead, guarantee=spec.guarantee_patterns,
        candidates=[], next_seed=int(rng_agents.integers(_AGENT_SEED_BASES)) * _AGENT_SEED_STRIDE)
    candidates = _place_agents(placement, spec.agents)
    check_times = np.arange(times[0], times[-1] + 1e-9, _COLLISION_CHECK_STEP)
    kept = ag.resolve_collisions(road, candidates, ag.car(np.random.default_rng(0)),
                                 ag.RoadMotion(ego_d, 0.0, follow=1.0), check_times, ego.s(check_times))
    agents = ag.AgentSet(road, kept, times, ego.s(times))

    look = _look(rng_look, times)
    return World(road, static, agents, times, ego, ego_d, look.vibration, look.noise, look.sun,
                 look.tint, look.sky_tint)
