"""The in-memory frame cache (``dipe.data.frame_cache``, ``data.frame_cache_mib``): items are the
same bytes with and without it, a frame read once is not read again, and the budget holds."""

from __future__ import annotations

import numpy as np
import pytest
import torch

import dipe.data.datasets as datasets
from dipe.data import build_dataset
from dipe.data.frame_cache import FrameCache
from tests.data_fixtures import kitti_world, make_cfg


def test_cache_keeps_pyramids_up_to_its_budget_read_only():
    cache = FrameCache(budget_bytes=2 * 15)
    frame = np.arange(12, dtype=np.uint8).reshape(2, 2, 3)
    level1 = np.full((1, 1, 3), 7, np.uint8)
    assert cache.get(("a", False)) is None
    cache.put(("a", False), (frame, level1), (4, 2))
    frame[0, 0, 0] = 99  # the cache holds its own copies
    (kept, kept1), size = cache.get(("a", False))
    assert kept[0, 0, 0] == 0 and kept1[0, 0, 0] == 7 and size == (4, 2)
    assert not kept.flags.writeable and not kept1.flags.writeable
    cache.put(("a", True), (frame, level1), (4, 2))
    cache.put(("b", False), (frame, level1), (4, 2))  # over the budget: not kept
    assert len(cache) == 2 and cache.nbytes == 30 and cache.get(("b", False)) is None
    assert (cache.hits, cache.misses) == (1, 2)
    assert cache.peek(("a", True)) is not None and cache.peek(("c", False)) is None
    assert (cache.hits, cache.misses) == (1, 2)  # peeking counts neither
    with pytest.raises(ValueError, match="budget_bytes"):
        FrameCache(-1)


def _items(dataset, seed: int) -> list[dict]:
    torch.manual_seed(seed)  # the flips and the jitter
    return [dataset[i] for i in range(len(dataset))]


def _assert_same(a: dict, b: dict) -> None:
    assert a["flipped"] == b["flipped"]
    assert torch.equal(a["color_aug"], b["color_aug"]) and torch.equal(a["K"], b["K"])
    for key in ("color", "stereo_color"):
        for x, y in zip(a.get(key, []), b.get(key, [])):
            assert torch.equal(x, y), key


@pytest.mark.parametrize("variant, resize", [("dipe", "lanczos"), ("dipe", "area"), ("monodepth2_s", "lanczos")])
def test_cached_items_are_the_bytes_read_from_disk_and_reads_stop(tmp_path, monkeypatch, variant, resize):
    kitti_world(tmp_path)
    reads = []
    original = datasets.read_bgr
    monkeypatch.setattr(datasets, "read_bgr", lambda path: reads.append(path) or original(path))
    uncached = build_dataset(make_cfg(tmp_path, "data.frame_cache_mib=0", f"data.resize={resize}",
                                      variant=variant), "train")
    cached = build_dataset(make_cfg(tmp_path, f"data.resize={resize}", variant=variant), "train")
    frames = len(cached.options.offsets) + cached.options.stereo

    reference = _items(uncached, 0)
    assert len(reads) == len(uncached) * frames and len(uncached.cache) == 0
    drawn = set(reads)
    reads.clear()
    first = _items(cached, 0)
    assert sorted(reads) == sorted(drawn)  # every frame read once, mirrored or not
    assert cached.cache.hits + cached.cache.misses == len(cached) * frames
    reads.clear()
    hits = cached.cache.hits
    second = _items(cached, 0)
    assert reads == [] and cached.cache.hits - hits == len(cached) * frames  # everything from memory
    for a, b, c in zip(reference, first, second):
        _assert_same(a, b)
        _assert_same(a, c)
    assert {item["flipped"] for item in reference} == {False, True}  # both kinds compared


def test_the_mirror_image_of_a_cached_frame_is_built_from_memory(tmp_path, monkeypatch):
    kitti_world(tmp_path)
    reads = []
    original = datasets.read_bgr
    monkeypatch.setattr(datasets, "read_bgr", lambda path: reads.append(path) or original(path))
    options = ("train.jitter=false",)
    cached = build_dataset(make_cfg(tmp_path, *options), "train")
    uncached = build_dataset(make_cfg(tmp_path, "data.frame_cache_mib=0", *options), "train")

    def item(dataset, flipped: bool) -> dict:
        for seed in range(100):  # the first draw of an item decides its flip
            torch.manual_seed(seed)
            if bool(torch.rand(()) < 0.5) == flipped:
                torch.manual_seed(seed)
                out = dataset[1]
                assert out["flipped"] == flipped
                return out
        raise AssertionError("no seed gives that flip")

    item(cached, False)
    assert len(reads) == len(cached.options.offsets)
    reads.clear()
    mirrored = item(cached, True)
    assert reads == [] and len(cached.cache) == 2 * len(cached.options.offsets)
    _assert_same(mirrored, item(uncached, True))


def test_budget_is_shared_out_among_the_workers(tmp_path):
    kitti_world(tmp_path)
    one = build_dataset(make_cfg(tmp_path, "data.frame_cache_mib=8"), "train")
    four = build_dataset(make_cfg(tmp_path, "data.frame_cache_mib=8", "data.num_workers=4"), "train")
    assert one.cache.budget_bytes == 8 * 2**20 and four.cache.budget_bytes == 2 * 2**20
