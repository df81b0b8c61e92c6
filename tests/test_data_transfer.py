"""dipe.data.transfer: uint8 images across the worker boundary, float32 in [0,1] on the device."""

from __future__ import annotations

import pytest
import torch
from torch.utils.data import default_collate

from dipe.data import batch_to_device, images_to_float
from dipe.train.tasks import to_device


def _item(value: int = 51) -> dict:
    color = [torch.full((3, 3, 8 >> r, 16 >> r), value, dtype=torch.uint8) for r in range(2)]
    return {"color": color, "color_aug": color[0], "stereo_color": [c[0] for c in color],
            "K": torch.eye(4), "depth_gt": torch.full((1, 4, 4), 7.5), "index": 3, "flipped": False}


def test_images_become_float_in_0_1_and_everything_else_stays():
    batch = batch_to_device(default_collate([_item(51), _item(255)]), "cpu")
    assert [c.dtype for c in batch["color"]] == [torch.float32, torch.float32]
    assert batch["color"][0].shape == (2, 3, 3, 8, 16) and batch["color"][1].shape == (2, 3, 3, 4, 8)
    assert batch["color"][1][0].unique().tolist() == [pytest.approx(0.2)]  # 51 / 255
    assert batch["color_aug"][1].unique().tolist() == [1.0]
    assert batch["stereo_color"][0].dtype == torch.float32 and batch["stereo_color"][0].shape == (2, 3, 8, 16)
    assert torch.equal(batch["K"], torch.eye(4).expand(2, 4, 4))
    assert batch["depth_gt"].dtype == torch.float32 and batch["depth_gt"].max().item() == 7.5  # not divided
    assert batch["index"].tolist() == [3, 3]


def test_the_training_loops_to_device_is_the_data_conversion():
    batch = default_collate([_item(102)])
    moved = to_device(batch, torch.device("cpu"))
    assert moved["color_aug"].dtype == torch.float32
    assert moved["color_aug"].max().item() == pytest.approx(0.4)
    assert batch["color_aug"].dtype == torch.uint8  # the input batch is left as it was


def test_float_images_are_refused():
    with pytest.raises(TypeError, match="'color_aug' holds torch.float32"):
        images_to_float({"color_aug": torch.zeros(1, 3, 4, 4)})
