"""Hand-made scenes with a closed-form answer for the truth measurements: a textured wall and a
textured square patch facing the camera, the camera driving forward along its optical axis."""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np
import torch

WIDTH, HEIGHT, FOCAL = 128, 96, 100.0


def _texture(x: np.ndarray, y: np.ndarray, seed: int, frequency: float) -> np.ndarray:
    """(…,3) smooth colour texture of surface coordinates (metres): a few random sinusoids."""
    rng = np.random.default_rng(seed)
    out = np.zeros(x.shape + (3,))
    for _ in range(6):
        angle, phase = rng.uniform(0, np.pi), rng.uniform(0, 2 * np.pi, 3)
        freq = frequency * rng.uniform(0.5, 1.5)
        wave = np.cos(angle) * x + np.sin(angle) * y
        out += 0.07 * np.sin(2 * np.pi * freq * wave[..., None] + phase)
    return np.clip(0.5 + out, 0, 1)


@dataclass(frozen=True)
class PatchScene:
    """A wall at ``wall_depth`` and a square patch (half size ``half_size``) on the optical axis,
    ``patch_depth`` ahead of the camera at frame 0. Per frame the camera moves ``camera_step``
    forward and the patch ``patch_step`` toward the camera (negative: away, with the camera)."""

    wall_depth: float = 30.0
    patch_depth: float = 10.0
    half_size: float = 2.0
    camera_step: float = 1.0
    patch_step: float = 0.0

    @property
    def K(self) -> torch.Tensor:
        return torch.tensor([[FOCAL, 0, (WIDTH - 1) / 2], [0, FOCAL, (HEIGHT - 1) / 2], [0, 0, 1]],
                            dtype=torch.float32)

    def render(self, frame: int) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
        """Frame ``frame``'s (H,W,3) image in [0,1], (H,W) depth and (H,W) patch mask."""
        v, u = np.mgrid[0:HEIGHT, 0:WIDTH].astype(np.float64)
        dx, dy = (u - (WIDTH - 1) / 2) / FOCAL, (v - (HEIGHT - 1) / 2) / FOCAL
        camera_z = frame * self.camera_step
        patch_z = self.patch_depth - frame * self.patch_step  # in the world
        patch_distance = patch_z - camera_z
        px, py = patch_distance * dx, patch_distance * dy
        on_patch = (patch_distance > 0) & (np.abs(px) <= self.half_size) & (np.abs(py) <= self.half_size)
        wall_distance = self.wall_depth - camera_z
        wx, wy = wall_distance * dx, wall_distance * dy
        image = np.where(on_patch[..., None], _texture(px, py, 1, 1.2), _texture(wx, wy, 2, 0.35))
        depth = np.where(on_patch, patch_distance, wall_distance)
        return image.astype(np.float32), depth.astype(np.float32), on_patch

    def sample(self) -> dict[str, torch.Tensor]:
        """Target frame 0 with sources -1 and +1: tensors as :mod:`dipe.truth` takes them."""
        image, depth, patch = self.render(0)
        sources = [self.render(k) for k in (-1, 1)]
        to_tensor = lambda a: torch.from_numpy(a).permute(2, 0, 1).unsqueeze(0)  # noqa: E731
        transforms = torch.stack([torch.eye(4) for _ in (-1, 1)])
        for i, k in enumerate((-1, 1)):
            transforms[i, 2, 3] = -k * self.camera_step  # target camera -> source camera
        return {"target": to_tensor(image), "sources": torch.cat([to_tensor(s[0]) for s in sources]),
                "depth": torch.from_numpy(depth), "source_depths": torch.stack(
                    [torch.from_numpy(s[1]) for s in sources]),
                "patch": torch.from_numpy(patch), "K": self.K, "transforms": transforms}
