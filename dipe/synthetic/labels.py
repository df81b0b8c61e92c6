"""Label encodings the synthetic world writes: Cityscapes label ids and the paper's motion
patterns. Depends on nothing."""

from __future__ import annotations

__all__ = ["CS", "MOTION", "MOTION_NAMES", "CS_OBJECT_IDS"]


class CS:
    """Official Cityscapes ``labelIds`` (cityscapesScripts ``labels.py``)."""

    UNLABELED = 0
    EGO_VEHICLE = 1
    STATIC = 4
    DYNAMIC = 5
    GROUND = 6
    ROAD = 7
    SIDEWALK = 8
    PARKING = 9
    BUILDING = 11
    WALL = 12
    FENCE = 13
    POLE = 17
    TRAFFIC_LIGHT = 19
    TRAFFIC_SIGN = 20
    VEGETATION = 21
    TERRAIN = 22
    SKY = 23
    PERSON = 24
    RIDER = 25
    CAR = 26
    TRUCK = 27
    BUS = 28
    CARAVAN = 29
    TRAILER = 30
    TRAIN = 31
    MOTORCYCLE = 32
    BICYCLE = 33


CS_OBJECT_IDS = (CS.PERSON, CS.RIDER, CS.CAR, CS.TRUCK, CS.BUS, CS.CARAVAN, CS.TRAILER, CS.TRAIN,
                 CS.MOTORCYCLE, CS.BICYCLE)
"""The paper's Cityscapes "objects" (Table VI); everything else is background."""


class MOTION:
    """The paper's motion-pattern label encoding (its KITTI Eigen test labels)."""

    BACKGROUND = 0  # static objects included
    SIMILAR = 1  # vehicles ahead in the ego lane at about ego speed
    DISSIMILAR = 2  # oncoming or crossing vehicles
    SLOW = 3  # vehicles in jams or crawling in crowded streets
    PEDESTRIAN = 4
    CYCLIST = 5


MOTION_NAMES = {0: "background", 1: "similar", 2: "dissimilar", 3: "slow", 4: "pedestrian",
                5: "cyclist"}
