"""One training step's forward pass for each kind of supervision, as an ``nn.Module`` so that
DistributedDataParallel can wrap it whole (the pose net runs once per source inside one forward).

- ``mono``: depth of the target, poses to each temporal source (``dipe.nets.predict_poses``),
  the DiPE objective on the un-jittered pyramids.
- ``stereo``: no pose net; the source is the stereo partner ``"s"`` with its known transform.
- ``depth``: the ordinal model against the sparse metric target (``OrdinalObjective``).

Each maps a collated batch (the item dict of ``dipe.data.build_dataset`` with a batch axis) to an
``ObjectiveOutput``. The kind is chosen once, from ``method.supervision``; the step itself holds no
branch on it. The networks run through ``precision`` (``dipe.train.precision``: float32 as they
are, or bfloat16 autocast with float32 outputs); the objective always computes in float32.
"""

from __future__ import annotations

from typing import Any, Callable, Mapping

import torch
from torch import nn

from dipe.config import MethodConfig
from dipe.train.precision import NetworkPrecision

__all__ = ["TrainingModule", "MonoTask", "StereoTask", "SupervisedTask", "TASKS",
           "build_training_module", "to_device"]


class TrainingModule(nn.Module):
    """Networks plus objective. ``nets`` are what checkpoints store; ``photometric`` says whether
    the output carries photometric-error maps and outlier bounds (for the Fig. 3 snapshots)."""

    photometric = True

    def __init__(self, method: MethodConfig, depth: nn.Module, pose: nn.Module | None,
                 objective: Callable[..., Any], precision: NetworkPrecision = NetworkPrecision()):
        super().__init__()
        self.method = method
        self.depth = precision.prepare(depth)
        self.pose = pose if pose is None else precision.prepare(pose)
        self.objective = objective
        self.precision = precision

    @property
    def nets(self) -> dict[str, nn.Module]:
        nets = {"depth": self.depth}
        if self.pose is not None:
            nets["pose"] = self.pose
        return nets

    @property
    def source_names(self) -> list[str]:
        """Names of the source maps, in the order of ``ObjectiveOutput.errors``' S axis."""
        return []

    def forward(self, batch: Mapping[str, Any], outlier_enabled: bool = True) -> Any:
        raise NotImplementedError


class MonoTask(TrainingModule):
    """Monocular: ``batch["color"]`` list over scales of (B,F,3,h,w), ``batch["color_aug"]``
    (B,F,3,H,W), ``batch["K"]`` (B,4,4); frames in ``method.frames`` order, 0 first."""

    def __init__(self, method, depth, pose, objective, precision: NetworkPrecision = NetworkPrecision(),
                 predict_poses: Callable[..., Any] | None = None):
        if pose is None:
            raise ValueError("monocular training needs a pose network (build_models gave none)")
        super().__init__(method, depth, pose, objective, precision)
        if predict_poses is None:
            from dipe.nets import predict_poses
        self.predict_poses = predict_poses

    @property
    def source_names(self) -> list[str]:
        return [str(f) for f in self.method.frames if f != 0]

    def forward(self, batch, outlier_enabled=True):
        frame_ids = list(self.method.frames)
        color, color_aug = batch["color"], batch["color_aug"]
        disparities = self.precision.run(self.depth, color_aug[:, 0])
        frames = {fid: color_aug[:, i] for i, fid in enumerate(frame_ids)}
        transforms = self.predict_poses(self.precision.wrap(self.pose), frames, frame_ids,
                                        self.method.pose_input)
        target = [c[:, 0] for c in color]
        sources = {fid: [c[:, i] for c in color] for i, fid in enumerate(frame_ids) if fid != 0}
        return self.objective(target=target, sources=sources, disparities=disparities,
                              transforms=transforms, K=batch["K"], outlier_enabled=outlier_enabled,
                              oracle_keep=batch.get("oracle_keep"))


class StereoTask(TrainingModule):
    """Stereo: the partner view ``batch["stereo_color"]`` (list over scales of (B,3,h,w)) with
    ``batch["stereo_T"]`` (B,4,4), target->partner in metres; no pose network."""

    def __init__(self, method, depth, pose, objective, precision: NetworkPrecision = NetworkPrecision()):
        if list(method.frames) != [0]:
            raise ValueError(f"method.frames = {method.frames}: stereo training uses the target and "
                             "its stereo partner only; set frames: [0]")
        super().__init__(method, depth, None, objective, precision)

    @property
    def source_names(self) -> list[str]:
        return ["s"]

    def forward(self, batch, outlier_enabled=True):
        color, color_aug = batch["color"], batch["color_aug"]
        disparities = self.precision.run(self.depth, color_aug[:, 0])
        target = [c[:, 0] for c in color]
        return self.objective(target=target, sources={"s": list(batch["stereo_color"])},
                              disparities=disparities, transforms={"s": batch["stereo_T"]},
                              K=batch["K"], outlier_enabled=outlier_enabled)


class SupervisedTask(TrainingModule):
    """Depth-supervised (DORN-style ordinal regression): ``batch["depth_target"]`` (B,1,H,W)
    metres, 0 = none. The outlier switch does not apply."""

    photometric = False

    def __init__(self, method, depth, pose, objective, precision: NetworkPrecision = NetworkPrecision()):
        super().__init__(method, depth, None, objective, precision)

    def forward(self, batch, outlier_enabled=True):
        output = self.precision.run(self.depth, batch["color_aug"][:, 0])
        return self.objective(output, batch["depth_target"])


TASKS: dict[str, type[TrainingModule]] = {"mono": MonoTask, "stereo": StereoTask,
                                          "depth": SupervisedTask}


def build_training_module(method: MethodConfig, weights: str = "scratch",
                          decoder_weights: str | None = None,
                          precision: NetworkPrecision = NetworkPrecision(),
                          initial_depth: float | None = None) -> TrainingModule:
    """Networks (``dipe.nets.build_models``, starting at ``initial_depth`` where given) and
    objective (``dipe.objective``) for ``method``, the networks run at ``precision``."""
    from dipe import objective as objectives
    from dipe.nets import build_models

    models = build_models(method, weights=weights, decoder_weights=decoder_weights, initial_depth=initial_depth)
    if method.supervision == "depth":
        objective = objectives.OrdinalObjective(method)
    else:
        objective = objectives.DiPEObjective(method)
    return TASKS[method.supervision](method, models.depth, models.pose, objective, precision)


def to_device(obj: Any, device: torch.device) -> Any:
    """Move a batch to ``device``, its uint8 images becoming float32 in [0,1] there."""
    from dipe.data import batch_to_device

    return batch_to_device(obj, device)
