"""dipe.evaluate.predict: the glue between the networks and the protocols.

The pose test uses an *oracle* pose network: each snippet image is a constant grey level that
encodes its frame index, and the oracle answers every input stack with the true motion between
the frames it sees, in the output convention of ``dipe.nets`` (pairs: earlier -> later; all: one
``T_{0->s}`` per source in temporal order). Chaining its answers through the real
``dipe.nets.predict_poses`` and our windows must reproduce the ground-truth snippet exactly, which
pins every ordering and inversion convention of the odometry path.
"""

from __future__ import annotations

import math

import cv2
import numpy as np
import pytest
import torch

from dipe.config import load_config
from dipe.evaluate.odometry import relative_to_first, snippet_errors
from dipe.evaluate.predict import checkpoint_path, load_variant, predict_depths, predict_snippet_poses

HEIGHT, WIDTH = 64, 96


def _trajectory(length: int, seed: int = 0) -> np.ndarray:
    rng = np.random.default_rng(seed)
    poses = [np.eye(4)]
    for _ in range(length - 1):
        step = np.eye(4)
        step[:3, :3] = cv2.Rodrigues(rng.normal(scale=0.05, size=3))[0]
        step[:3, 3] = [0.2 * rng.normal(), 0.05 * rng.normal(), 1.0 + 0.1 * rng.normal()]
        poses.append(poses[-1] @ step)
    return np.array(poses)


def _grey(k: int) -> int:
    return 40 + 30 * k


class OraclePoseNet(torch.nn.Module):
    """Reads the frame indices from the grey levels; answers the true motion (see module doc)."""

    def __init__(self, world: np.ndarray, num_frames: int, temporal_offsets: list[int]):
        super().__init__()
        self.world = world
        self.num_frames = num_frames
        self.target_slot = sorted(temporal_offsets).index(0) if num_frames > 2 else None

    @property
    def num_input_images(self) -> int:
        return self.num_frames

    def _params(self, a: int, b: int) -> tuple[np.ndarray, np.ndarray]:
        t = np.linalg.inv(self.world[b]) @ self.world[a]  # T_{a->b}
        return cv2.Rodrigues(t[:3, :3])[0].ravel(), t[:3, 3]

    def forward(self, stack: torch.Tensor):
        grey = stack.mean(dim=(2, 3)).view(stack.shape[0], self.num_frames, 3)[..., 0] * 255
        index = ((grey - 40) / 30).round().long().numpy()
        rows_a, rows_t = [], []
        for frames in index:
            if self.target_slot is None:  # pair (earlier, later): motion earlier -> later
                pairs = [(frames[0], frames[1])]
            else:  # all frames: T_{0->s} for each source in temporal order
                target = frames[self.target_slot]
                pairs = [(target, f) for i, f in enumerate(frames) if i != self.target_slot]
            params = [self._params(a, b) for a, b in pairs]
            rows_a.append([p[0] for p in params])
            rows_t.append([p[1] for p in params])
        return (torch.tensor(np.array(rows_a), dtype=torch.float64),
                torch.tensor(np.array(rows_t), dtype=torch.float64))


@pytest.mark.parametrize("frames,pose_input,num_frames", [
    ([0, -1, 1], "pairs", 2), ([0, -1, 1], "all", 3), ([0, -2, -1, 1, 2], "all", 5)])
def test_snippet_poses_from_an_oracle_network_reproduce_the_ground_truth(frames, pose_input,
                                                                         num_frames):
    world = _trajectory(5, seed=2)
    images = np.stack([np.full((20, 30, 3), _grey(k), np.uint8) for k in range(5)])
    oracle = OraclePoseNet(world, num_frames, frames)
    pred = predict_snippet_poses(oracle, images, frames, pose_input, HEIGHT, WIDTH)
    np.testing.assert_allclose(pred, relative_to_first(world), atol=1e-6)
    ate_value, re_value = snippet_errors(relative_to_first(world), pred)
    assert ate_value < 1e-6 and re_value < 1e-6


def test_predict_depths_shapes_positivity_and_flip():
    cfg = load_config("dipe", "smoke")
    from dipe.nets import build_models

    net = build_models(cfg.method).depth.eval()
    rng = np.random.default_rng(0)
    images = [rng.integers(0, 255, (80, 256, 3), dtype=np.uint8) for _ in range(2)]
    plain = predict_depths(net, images, HEIGHT, WIDTH)
    assert len(plain) == 2 and plain[0].shape == (HEIGHT, WIDTH)
    assert all(np.all(p > 0) and np.all(np.isfinite(p)) for p in plain)
    from dipe.data import prepare_image

    with torch.no_grad():
        direct = net.predict_depth(prepare_image(images[0], HEIGHT, WIDTH))[0, 0].numpy()
    np.testing.assert_allclose(plain[0], direct, rtol=1e-5)
    flipped = predict_depths(net, images, HEIGHT, WIDTH, flip=True)
    # the left border column comes from the mirrored image's prediction, mirrored back
    with torch.no_grad():
        mirror = net.predict_depth(torch.flip(prepare_image(images[0], HEIGHT, WIDTH), [3]))[0, 0]
    np.testing.assert_allclose(flipped[0][:, 0], mirror.numpy()[:, -1], rtol=1e-4)
    assert not np.allclose(flipped[0], plain[0])


def test_missing_checkpoint_names_the_path_and_says_to_train(tmp_path):
    cfg = load_config("dipe", "smoke", [f"paths.runs={tmp_path / 'runs'}"])
    with pytest.raises(FileNotFoundError) as err:
        load_variant(cfg)
    assert str(checkpoint_path(cfg)) in str(err.value)
    assert "python -m dipe train --variant dipe --profile smoke" in str(err.value)


def test_load_variant_reads_weights_and_training_resolution(tmp_path):
    from dipe.io import atomic_torch_save
    from dipe.nets import build_models

    cfg = load_config("dipe", "smoke", [f"paths.runs={tmp_path / 'runs'}"])
    models = build_models(cfg.method)
    with torch.no_grad():
        for p in models.depth.parameters():
            p.fill_(0.01)
    atomic_torch_save({"epoch": 3, "step": 12, "depth": models.depth.state_dict(),
                       "pose": models.pose.state_dict(),
                       "config": {"train": {"height": 32, "width": 64}}, "val": {"abs_rel": 0.3}},
                      checkpoint_path(cfg))
    loaded = load_variant(cfg, device="cpu")
    assert (loaded.epoch, loaded.step, loaded.height, loaded.width) == (3, 12, 32, 64)
    assert all(torch.all(p == 0.01) for p in loaded.depth.parameters())
    assert not loaded.depth.training and loaded.pose is not None
    assert math.isclose(loaded.val["abs_rel"], 0.3)
