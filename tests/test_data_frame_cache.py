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


def test_cache_keeps_frames_up_to_its_budget_read_only():
    cache = FrameCache(budget_bytes=2 * 12)
    frame = np.arange(12, dtype=np.uint8).reshape(2, 2, 3)
    assert cache.get("a") is None
    cache.put("a", frame, (4, 2))
    frame[0, 0, 0] = 99  # the cache holds its own copy
    kept, size = cache.get("a")
    assert kept[0, 0, 0] == 0 and size == (4, 2) and not kept.flags.writeable
    cache.put("b", frame, (4, 2))
    cache.put("c", frame, (4, 2))  # over the budget: not kept
    assert len(cache) == 2 and cache.nbytes == 24 and cache.get("c") is None
    assert (cache.hits, cache.misses) == (1, 2)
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


@pytest.mark.parametrize("variant", ["dipe", "monodepth2_s"])
def test_cached_items_are_the_bytes_read_from_disk_and_reads_stop(tmp_path, monkeypatch, variant):
    kitti_world(tmp_path)
    reads = []
    original = datasets.read_bgr
    monkeypatch.setattr(datasets, "read_bgr", lambda path: reads.append(path) or original(path))
    uncached = build_dataset(make_cfg(tmp_path, "data.frame_cache_mib=0", variant=variant), "train")
    cached = build_dataset(make_cfg(tmp_path, variant=variant), "train")
    frames = len(cached.options.offsets) + cached.options.stereo

    reference = _items(uncached, 0)
    assert len(reads) == len(uncached) * frames and len(uncached.cache) == 0
    reads.clear()
    first = _items(cached, 0)
    assert len(set(reads)) == len(reads)  # a frame two samples share is read once
    assert len(reads) + cached.cache.hits == len(cached) * frames
    assert cached.cache.hits > 0 or variant == "monodepth2_s"  # stereo shares no frames
    reads.clear()
    second = _items(cached, 0)
    assert reads == []  # everything from memory
    for a, b, c in zip(reference, first, second):
        _assert_same(a, b)
        _assert_same(a, c)
    assert {item["flipped"] for item in reference} == {False, True}  # both kinds compared


def test_budget_is_shared_out_among_the_workers(tmp_path):
    kitti_world(tmp_path)
    one = build_dataset(make_cfg(tmp_path, "data.frame_cache_mib=8"), "train")
    four = build_dataset(make_cfg(tmp_path, "data.frame_cache_mib=8", "data.num_workers=4"), "train")
    assert one.cache.budget_bytes == 8 * 2**20 and four.cache.budget_bytes == 2 * 2**20
