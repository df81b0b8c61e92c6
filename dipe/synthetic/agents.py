"""Moving agents of the synthetic world and their motion.

Every agent is a rigid set of boxes (a car is chassis + body + cabin, a pedestrian legs + torso +
head, ...) moving along a trajectory that is a pure function of time, so a frame at any time can
be rendered and the motion is the same in every camera. The paper's motion patterns map to:

- similar (1): in the ego lane ahead, gap to the ego varying slowly (speed within ~10 % of ego's);
- dissimilar (2): oncoming in the other lane, or crossing the main road on a side street;
- slow (3): crawling along a parking lane, or a queue in the oncoming lane (a jam);
- pedestrian (4): walking along a sidewalk;  cyclist (5): riding in a bike lane.

Parked vehicles are agents that never move, labelled background (0) as the paper labels static
objects. Agents that would collide with the ego or with each other at any time are dropped.
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from dipe.synthetic.labels import CS
from dipe.synthetic.prims import Mat, Prims
from dipe.synthetic.road import Road

__all__ = ["Part", "AgentTemplate", "Agent", "RoadMotion", "CrossMotion", "EgoMotion",
           "car", "truck", "bus", "pedestrian", "cyclist", "AgentSet", "resolve_collisions"]

CAR_COLOURS = np.array([
    [0.85, 0.85, 0.87], [0.12, 0.12, 0.13], [0.55, 0.56, 0.58], [0.70, 0.08, 0.07],
    [0.10, 0.20, 0.55], [0.80, 0.80, 0.78], [0.25, 0.30, 0.28], [0.60, 0.45, 0.20],
    [0.35, 0.36, 0.40], [0.90, 0.75, 0.10], [0.20, 0.45, 0.25], [0.45, 0.10, 0.30],
])
CLOTH_COLOURS = np.array([
    [0.10, 0.10, 0.12], [0.20, 0.25, 0.45], [0.55, 0.10, 0.10], [0.80, 0.78, 0.70],
    [0.30, 0.45, 0.30], [0.60, 0.55, 0.20], [0.45, 0.30, 0.20], [0.85, 0.40, 0.10],
])
SKIN_COLOURS = np.array([[0.90, 0.72, 0.60], [0.75, 0.55, 0.42], [0.50, 0.35, 0.25], [0.95, 0.80, 0.70]])


@dataclass(frozen=True)
class Part:
    offset: tuple[float, float, float]  # box centre in the agent frame (x fwd, y left, z up)
    half: tuple[float, float, float]
    material: int
    semantic: int
    colour: tuple[float, float, float]


@dataclass(frozen=True)
class AgentTemplate:
    kind: str
    parts: tuple[Part, ...]
    length: float
    width: float

    def circles(self) -> tuple[np.ndarray, float]:
        """Collision footprint: centres along x (k,) and one radius."""
        r = 0.5 * self.width + 0.15
        k = max(1, int(np.ceil(self.length / self.width)))
        xs = np.linspace(-0.5 * self.length + r, 0.5 * self.length - r, k) if k > 1 else np.zeros(1)
        return xs, r


def car(rng: np.random.Generator) -> AgentTemplate:
    L, W = rng.uniform(3.9, 4.8), rng.uniform(1.7, 1.9)
    col = tuple(CAR_COLOURS[rng.integers(len(CAR_COLOURS))] * rng.uniform(0.9, 1.05))
    cabin_h = rng.uniform(0.42, 0.55)
    parts = (
        Part((0.0, 0.0, 0.22), (L / 2 - 0.3, W / 2 - 0.06, 0.22), Mat.CHASSIS, CS.CAR, (0.05, 0.05, 0.05)),
        Part((0.0, 0.0, 0.72), (L / 2, W / 2, 0.28), Mat.CAR_BODY, CS.CAR, col),
        Part((-0.06 * L, 0.0, 1.0 + cabin_h / 2), (0.27 * L, W / 2 - 0.1, cabin_h / 2), Mat.CAR_CABIN, CS.CAR, col),
    )
    return AgentTemplate("car", parts, L, W)


def truck(rng: np.random.Generator) -> AgentTemplate:
    L, W = rng.uniform(6.5, 9.0), rng.uniform(2.3, 2.5)
    cab = tuple(CAR_COLOURS[rng.integers(len(CAR_COLOURS))])
    box = tuple(np.array([0.85, 0.85, 0.82]) * rng.uniform(0.7, 1.05))
    parts = (
        Part((0.0, 0.0, 0.35), (L / 2 - 0.5, W / 2 - 0.1, 0.35), Mat.CHASSIS, CS.TRUCK, (0.05, 0.05, 0.05)),
        Part((L / 2 - 0.95, 0.0, 1.55), (0.95, W / 2 - 0.05, 0.85), Mat.CAR_CABIN, CS.TRUCK, cab),
        Part((-0.95, 0.0, 2.0), (L / 2 - 0.95, W / 2, 1.3), Mat.TRUCK_BOX, CS.TRUCK, box),
    )
    return AgentTemplate("truck", parts, L, W)


def bus(rng: np.random.Generator) -> AgentTemplate:
    L, W = rng.uniform(10.5, 12.0), 2.5
    col = tuple(np.array([[0.85, 0.80, 0.15], [0.80, 0.12, 0.10], [0.9, 0.9, 0.9]])[rng.integers(3)])
    parts = (
        Part((0.0, 0.0, 0.35), (L / 2 - 0.8, W / 2 - 0.1, 0.35), Mat.CHASSIS, CS.BUS, (0.05, 0.05, 0.05)),
        Part((0.0, 0.0, 1.8), (L / 2, W / 2, 1.1), Mat.BUS, CS.BUS, col),
    )
    return AgentTemplate("bus", parts, L, W)


def pedestrian(rng: np.random.Generator) -> AgentTemplate:
    s = rng.uniform(0.88, 1.1)
    legs = tuple(CLOTH_COLOURS[rng.integers(len(CLOTH_COLOURS))])
    torso = tuple(CLOTH_COLOURS[rng.integers(len(CLOTH_COLOURS))])
    skin = tuple(SKIN_COLOURS[rng.integers(len(SKIN_COLOURS))])
    parts = (
        Part((0.0, 0.0, 0.45 * s), (0.12, 0.17, 0.45 * s), Mat.CLOTH, CS.PERSON, legs),
        Part((0.0, 0.0, 1.21 * s), (0.13, 0.22, 0.31 * s), Mat.CLOTH, CS.PERSON, torso),
        Part((0.0, 0.0, 1.64 * s), (0.1, 0.09, 0.12 * s), Mat.SKIN, CS.PERSON, skin),
    )
    return AgentTemplate("pedestrian", parts, 0.5, 0.5)


def cyclist(rng: np.random.Generator) -> AgentTemplate:
    frame = tuple(CAR_COLOURS[rng.integers(len(CAR_COLOURS))] * 0.7)
    torso = tuple(CLOTH_COLOURS[rng.integers(len(CLOTH_COLOURS))])
    skin = tuple(SKIN_COLOURS[rng.integers(len(SKIN_COLOURS))])
    parts = (
        Part((0.0, 0.0, 0.5), (0.85, 0.05, 0.42), Mat.BIKE, CS.BICYCLE, frame),
        Part((-0.05, 0.0, 0.95), (0.18, 0.15, 0.22), Mat.CLOTH, CS.RIDER, torso),
        Part((-0.12, 0.0, 1.42), (0.15, 0.2, 0.28), Mat.CLOTH, CS.RIDER, torso),
        Part((-0.02, 0.0, 1.82), (0.1, 0.09, 0.12), Mat.SKIN, CS.RIDER, skin),
    )
    return AgentTemplate("cyclist", parts, 1.8, 0.7)


# ------------------------------------------------------------------------------------------ motion
@dataclass(frozen=True)
class EgoMotion:
    """Arclength of the ego along the road: speed v0 (1 + a sin(w t))."""

    s0: float
    v0: float
    a: float
    w: float

    def s(self, t: np.ndarray) -> np.ndarray:
        t = np.asarray(t, dtype=np.float64)
        return self.s0 + self.v0 * t + self.v0 * self.a * (1.0 - np.cos(self.w * t)) / self.w

    def time_at(self, s: float) -> float:
        """The time the ego reaches arclength ``s`` (bisection; s increases monotonically)."""
        lo, hi = -1e3, 1e4
        for _ in range(80):
            mid = 0.5 * (lo + hi)
            if self.s(mid) < s:
                lo = mid
            else:
                hi = mid
        return 0.5 * (lo + hi)


@dataclass(frozen=True)
class RoadMotion:
    """Along the road at lateral offset ``d``: s(t) = s0 + follow * s_ego(t) + v t
    + amp sin(w t + phase); ``reverse`` agents face against the road direction."""

    d: float
    s0: float
    v: float = 0.0
    follow: float = 0.0
    amp: float = 0.0
    w: float = 0.0
    phase: float = 0.0
    reverse: bool = False

    def pose(self, road: Road, t: np.ndarray, s_ego: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
        s = self.s0 + self.follow * s_ego + self.v * t + self.amp * np.sin(self.w * t + self.phase)
        xy, h = road.point_at(s, np.full_like(s, self.d))
        return xy, h + (np.pi if self.reverse else 0.0)


@dataclass(frozen=True)
class CrossMotion:
    """On side street ``junction``: u(t) = v (t - t_cross) with u along the street (0 on the main
    road's centreline), at offset ``w`` along the main road."""

    junction: int
    v: float
    t_cross: float
    w: float

    def pose(self, road: Road, t: np.ndarray, s_ego: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
        j = road.junctions[self.junction]
        normal = np.array([-j.tangent[1], j.tangent[0]])
        u = self.v * (np.asarray(t) - self.t_cross)
        xy = j.center[None] + u[:, None] * normal[None] + self.w * j.tangent[None]
        heading = np.arctan2(normal[1], normal[0]) + (0.0 if self.v > 0 else np.pi)
        return xy, np.full(len(u), heading)


@dataclass(frozen=True)
class Agent:
    template: AgentTemplate
    motion: RoadMotion | CrossMotion
    pattern: int  # MOTION.*
    seed: int


def resolve_collisions(road: Road, agents: list[Agent], ego_template: AgentTemplate,
                       ego_motion: RoadMotion, times: np.ndarray, s_ego: np.ndarray) -> list[Agent]:
    """Keep agents in the given priority order, dropping any whose footprint ever overlaps the
    ego's or an already kept agent's at ``times`` (a fine time grid)."""

    def footprint(template: AgentTemplate, motion) -> tuple[np.ndarray, float]:
        xy, h = motion.pose(road, times, s_ego)
        xs, r = template.circles()
        fwd = np.stack([np.cos(h), np.sin(h)], -1)
        return xy[:, None, :] + xs[None, :, None] * fwd[:, None, :], r  # (T,k,2)

    kept: list[Agent] = []
    shapes = [footprint(ego_template, ego_motion)]
    for agent in agents:
        pts, r = footprint(agent.template, agent.motion)
        clash = False
        for other, r2 in shapes:
            d2 = ((pts[:, :, None, :] - other[:, None, :, :]) ** 2).sum(-1)
            if np.any(d2 < (r + r2) ** 2):
                clash = True
                break
        if not clash:
            kept.append(agent)
            shapes.append((pts, r))
    return kept


class AgentSet:
    """All agents of a world with their poses at the world's frame times, turned into primitives
    per frame."""

    def __init__(self, road: Road, agents: list[Agent], times: np.ndarray, s_ego: np.ndarray,
                 first_instance: int = 1) -> None:
        self.agents = agents
        self.times = times
        rows = []
        poses = []
        for a_i, agent in enumerate(agents):
            xy, h = agent.motion.pose(road, times, s_ego)
            poses.append(np.concatenate([xy, h[:, None]], axis=1))
            for p_i, part in enumerate(agent.template.parts):
                motion = agent.pattern
                rows.append((a_i, part.offset, part.half, part.material, part.semantic, part.colour,
                             agent.seed * 8 + p_i, motion, first_instance + a_i))
        self.poses = np.stack(poses, 1) if poses else np.zeros((len(times), 0, 3))  # (F,A,3)
        if rows:
            cols = list(zip(*rows))
            self.part_agent = np.array(cols[0], np.int64)
            self.offset = np.array(cols[1], float)
            self.half = np.array(cols[2], float)
            self.material = np.array(cols[3], np.int16)
            self.semantic = np.array(cols[4], np.uint8)
            self.colour = np.array(cols[5], float)
            self.seed = np.array(cols[6], np.int64)
            self.motion = np.array(cols[7], np.uint8)
            self.instance = np.array(cols[8], np.int32)
        else:
            self.part_agent = np.zeros(0, np.int64)

    def prims(self, frame: int) -> Prims:
        """The agents' primitives at frame index ``frame`` of ``times``."""
        if len(self.part_agent) == 0:
            return Prims.empty()
        pose = self.poses[frame][self.part_agent]  # (P,3)
        c, s = np.cos(pose[:, 2]), np.sin(pose[:, 2])
        R = np.zeros((len(pose), 3, 3))
        R[:, 0, 0], R[:, 0, 1], R[:, 1, 0], R[:, 1, 1], R[:, 2, 2] = c, -s, s, c, 1.0
        centre = np.empty((len(pose), 3))
        centre[:, 0] = pose[:, 0] + c * self.offset[:, 0] - s * self.offset[:, 1]
        centre[:, 1] = pose[:, 1] + s * self.offset[:, 0] + c * self.offset[:, 1]
        centre[:, 2] = self.offset[:, 2]
        return Prims(np.zeros(len(pose), np.int8), centre, R, self.half, self.material, self.colour,
                     self.seed, self.semantic, self.motion, self.instance)
