"""dipe.data.augment: colour jitter (against closed-form colour operations), the pyramid, sparse
depth resizing, and jitter applied identically to every frame of a training sample."""

from __future__ import annotations

import colorsys

import numpy as np
import pytest
import torch

from dipe.data import build_dataset
from dipe.data.augment import (JitterParams, apply_jitter, build_pyramid, flip_intrinsics, resize_sparse_depth,
                               sample_jitter)
from tests.data_fixtures import kitti_world, make_cfg


def rgb(*pixels) -> np.ndarray:
    """(1,1,N,3) float32 frames from RGB triples."""
    return np.array(pixels, np.float32).reshape(1, 1, -1, 3)


def test_brightness_scales_and_clips():
    out = apply_jitter(rgb((0.2, 0.4, 0.9)), JitterParams(brightness=1.2))
    np.testing.assert_allclose(out.ravel(), [0.24, 0.48, 1.0], rtol=1e-6)


def test_contrast_blends_with_each_frames_own_mean_luma():
    frames = np.stack([rgb((0.2, 0.2, 0.2), (0.6, 0.6, 0.6))[0], rgb((0.5, 0.5, 0.5), (0.5, 0.5, 0.5))[0]])
    out = apply_jitter(frames, JitterParams(contrast=0.5))
    np.testing.assert_allclose(out[0].reshape(-1, 3)[:, 0], [0.3, 0.5], rtol=1e-5)  # mean luma 0.4
    np.testing.assert_allclose(out[1], frames[1], rtol=1e-6)  # its own mean (0.5), not frame 0's


def test_saturation_zero_is_grey():
    out = apply_jitter(rgb((1.0, 0.0, 0.0)), JitterParams(saturation=0.0))
    np.testing.assert_allclose(out.ravel(), [0.299] * 3, rtol=1e-5)


def test_hue_shift_rotates_colours():
    out = apply_jitter(rgb((1.0, 0.0, 0.0), (0.2, 0.6, 0.4)), JitterParams(hue=0.1))
    np.testing.assert_allclose(out[0, 0, 0], colorsys.hsv_to_rgb(0.1, 1.0, 1.0), atol=1e-5)
    h, s, v = colorsys.rgb_to_hsv(0.2, 0.6, 0.4)
    np.testing.assert_allclose(out[0, 0, 1], colorsys.hsv_to_rgb((h + 0.1) % 1, s, v), atol=1e-5)
    back = apply_jitter(out, JitterParams(hue=-0.1))
    np.testing.assert_allclose(back.ravel(), [1, 0, 0, 0.2, 0.6, 0.4], atol=1e-5)


def test_order_matters_and_is_followed():
    pixel = rgb((0.9, 0.3, 0.1))  # red clips at 1 after brightness
    a = apply_jitter(pixel, JitterParams(brightness=1.5, saturation=0.5, order=(0, 2, 1, 3)))
    b = apply_jitter(pixel, JitterParams(brightness=1.5, saturation=0.5, order=(2, 0, 1, 3)))
    bright = np.minimum(np.array([0.9, 0.3, 0.1]) * 1.5, 1)
    gray = bright @ [0.299, 0.587, 0.114]
    np.testing.assert_allclose(a.ravel(), 0.5 * bright + 0.5 * gray, rtol=1e-5)
    assert not np.allclose(a, b)


def test_sampled_parameters_stay_in_their_ranges():
    gen = torch.Generator().manual_seed(0)
    draws = [sample_jitter(generator=gen) for _ in range(200)]
    for name, lo, hi in (("brightness", 0.8, 1.2), ("contrast", 0.8, 1.2), ("saturation", 0.8, 1.2), ("hue", -0.1, 0.1)):
        values = [getattr(d, name) for d in draws]
        assert lo <= min(values) and max(values) <= hi and max(values) - min(values) > 0.3 * (hi - lo)
    assert all(sorted(d.order) == [0, 1, 2, 3] for d in draws)


def lanczos_reference(image: np.ndarray, height: int, width: int) -> np.ndarray:
    """An independent antialiased Lanczos-3 resize of (H,W,3) uint8, written from the filter's
    definition as Pillow documents it (Resample.c): for a shrink factor s the kernel
    sinc(x) sinc(x/3) is stretched to a support of 3s, taps at the input pixel centres around the
    output pixel's centre (i + 0.5) s, weights normalised; horizontal pass, then vertical, each
    rounded to uint8."""
    def lanczos(x):
        x = np.abs(x)
        return np.where(x < 3, np.sinc(x) * np.sinc(x / 3), 0.0)

    def resample_rows(img, out_len):  # along axis 1
        n = img.shape[1]
        scale = n / out_len
        support = 3 * max(scale, 1.0)
        out = np.empty((img.shape[0], out_len, img.shape[2]))
        for i in range(out_len):
            centre = (i + 0.5) * scale
            lo, hi = max(int(centre - support + 0.5), 0), min(int(centre + support + 0.5), n)
            taps = np.arange(lo, hi)
            w = lanczos((taps + 0.5 - centre) / max(scale, 1.0))
            out[:, i] = np.tensordot(img[:, lo:hi].astype(np.float64), w / w.sum(), axes=([1], [0]))
        return np.clip(np.rint(out), 0, 255).astype(np.uint8)

    once = resample_rows(image, width)
    return resample_rows(once.transpose(1, 0, 2), height).transpose(1, 0, 2)


def test_lanczos_resize_is_pillows_antialiased_lanczos():
    from dipe.data.images import resize_image
    rng = np.random.default_rng(0)
    smooth = cv2_blur(rng.integers(0, 256, (40, 124, 3)).astype(np.uint8))
    out = resize_image(smooth, 16, 48, "lanczos")
    ref = lanczos_reference(smooth, 16, 48)
    assert np.abs(out.astype(int) - ref.astype(int)).max() <= 1  # Pillow's fixed-point rounding
    import cv2
    lanczos4 = cv2.resize(smooth, (48, 16), interpolation=cv2.INTER_LANCZOS4)
    assert np.abs(lanczos4.astype(int) - ref.astype(int)).mean() > 1.0  # not the same filter


def cv2_blur(image: np.ndarray) -> np.ndarray:
    import cv2
    return cv2.GaussianBlur(image, (5, 5), 1.5)


def test_lanczos_pyramid_resizes_each_level_from_the_one_above():
    rng = np.random.default_rng(1)
    images = np.stack([cv2_blur(rng.integers(0, 256, (16, 32, 3)).astype(np.uint8)) for _ in range(2)])
    levels = build_pyramid(images, 4, "lanczos")
    assert [lvl.shape for lvl in levels] == [(2, 16 >> r, 32 >> r, 3) for r in range(4)]
    assert all(lvl.dtype == np.uint8 for lvl in levels)
    for r in range(1, 4):
        for f in range(2):
            ref = lanczos_reference(levels[r - 1][f], 16 >> r, 32 >> r)
            assert np.abs(levels[r][f].astype(int) - ref.astype(int)).max() <= 1


def test_area_pyramid_halves_by_the_2x2_average():
    images = np.random.default_rng(0).integers(0, 256, (2, 8, 16, 3)).astype(np.uint8)  # (F,H,W,3)
    levels = build_pyramid(images, 4, "area")
    assert [lvl.shape for lvl in levels] == [(2, 8 >> r, 16 >> r, 3) for r in range(4)]
    expect = images.astype(np.float64).reshape(2, 4, 2, 8, 2, 3).mean(axis=(2, 4))
    assert np.abs(levels[1] - expect).max() <= 0.5 + 1e-9
    with pytest.raises(ValueError, match="not divisible"):
        build_pyramid(np.zeros((1, 12, 16, 3), np.uint8), 4)


def test_jitter_on_uint8_is_the_float_jitter_rounded():
    from dipe.data.augment import jitter_uint8
    images = np.array([[[[200, 100, 10]]]], np.uint8)
    np.testing.assert_array_equal(jitter_uint8(images, JitterParams(brightness=1.2)).ravel(), [240, 120, 12])
    rng = np.random.default_rng(2)
    many = rng.integers(0, 256, (2, 4, 6, 3)).astype(np.uint8)
    params = JitterParams(1.1, 0.9, 1.2, 0.05, (3, 1, 0, 2))
    ref = np.rint(apply_jitter(many.astype(np.float32) / 255, params) * 255)
    assert np.abs(jitter_uint8(many, params).astype(int) - ref).max() <= 1


def test_flip_intrinsics():
    K = np.array([[0.58, 0, 0.49], [0, 1.92, 0.5], [0, 0, 1]])
    np.testing.assert_allclose(flip_intrinsics(K), [[0.58, 0, 0.51], [0, 1.92, 0.5], [0, 0, 1]])


def test_sparse_depth_keeps_points_and_the_nearest_one_per_cell():
    depth = np.zeros((4, 8), np.float32)
    depth[0, 0], depth[1, 1] = 5.0, 3.0  # same cell of the 2x4 grid: 3 m wins
    depth[3, 7] = 9.0
    out = resize_sparse_depth(depth, 2, 4)
    expect = np.zeros((2, 4), np.float32)
    expect[0, 0], expect[1, 3] = 3.0, 9.0
    np.testing.assert_array_equal(out, expect)


def test_jitter_is_identical_for_every_frame_of_a_sample(tmp_path):
    kitti_world(tmp_path)
    # make frame 0 equal frame 1 so the jittered versions of the two must be equal too
    drive = tmp_path / "kitti_raw" / "2011_09_26" / "2011_09_26_drive_0001_sync" / "image_02" / "data"
    (drive / f"{0:010d}.png").write_bytes((drive / f"{1:010d}.png").read_bytes())
    dataset = build_dataset(make_cfg(tmp_path, "train.flip=false"), "train", augment=True)
    jittered = 0
    for seed in range(12):
        torch.manual_seed(seed)
        item = dataset[0]  # line "1 l": frames [1, 0, 2]
        torch.testing.assert_close(item["color_aug"][0], item["color_aug"][1])
        changed = not torch.allclose(item["color_aug"], item["color"][0])
        jittered += changed
        if changed:
            assert not torch.allclose(item["color_aug"][2], item["color"][0][2])
    assert 2 <= jittered <= 10  # probability 0.5
