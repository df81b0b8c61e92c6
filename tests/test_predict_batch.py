"""Batched prediction: batches give the depth of one frame at a time, videos stream (with
``--no-frame-files`` nothing per frame is written), the speed is reported, and the default batch
size follows its rule."""

from __future__ import annotations

import json

import cv2
import numpy as np
import pytest

from dipe.data.folder import write_video
from tests.test_predict import saved_model


def _decoded(video) -> list[np.ndarray]:
    capture = cv2.VideoCapture(str(video))
    frames = []
    while True:
        ok, frame = capture.read()
        if not ok:
            break
        frames.append(cv2.cvtColor(frame, cv2.COLOR_BGR2RGB))
    return frames


def test_batches_give_the_depth_of_one_frame_at_a_time(tmp_path):
    import dipe.predict
    from dipe.predict import load_predictor

    path, _ = saved_model(tmp_path)
    rng = np.random.default_rng(0)
    video = write_video([rng.integers(0, 256, (48, 96, 3), dtype=np.uint8) for _ in range(5)], tmp_path / "v.mp4")
    image = rng.integers(0, 256, (30, 70, 3), dtype=np.uint8)  # another size in the same batch
    depths = dipe.predict([video, image], path, device="cpu", batch_size=4)  # batches of 4 and 2
    predictor = load_predictor(path, "cpu")
    singles = [predictor.depth([f])[0] for f in _decoded(video)] + predictor.depth([image])
    assert [d.shape for d in depths] == [(48, 96)] * 5 + [(30, 70)]
    for got, want in zip(depths, singles):
        np.testing.assert_allclose(got, want, rtol=1e-5)


def test_a_video_streams_without_frame_files_and_the_speed_is_reported(tmp_path, capsys):
    from dipe.cli import main as cli_main

    path, _ = saved_model(tmp_path)
    rng = np.random.default_rng(1)
    video = write_video([rng.integers(0, 256, (40, 80, 3), dtype=np.uint8) for _ in range(5)], tmp_path / "clip.mp4")
    cv2.imwrite(str(tmp_path / "still.png"), rng.integers(0, 256, (40, 80, 3), dtype=np.uint8))
    out = tmp_path / "out"
    assert cli_main(["predict", "--checkpoint", str(path), str(video), str(tmp_path / "still.png"),
                     "--out", str(out), "--device", "cpu", "--quiet", "--batch-size", "2",
                     "--no-frame-files"]) == 0
    printed = capsys.readouterr().out
    assert "wrote 2 input(s), 6 frame(s) at" in printed and "frames/s" in printed and "batch 2" in printed
    assert not (out / "clip").exists()  # no file per video frame
    assert (out / "still_depth.npy").is_file()  # images still get theirs
    side = cv2.VideoCapture(str(out / "clip_side_by_side.mp4"))
    assert int(side.get(cv2.CAP_PROP_FRAME_COUNT)) == 5
    meta = json.loads((out / "predict.json").read_text())
    assert meta["written"] == {"clip": 5, "still": 1} and meta["video_frame_files"] is False
    speed = meta["speed"]
    assert speed["frames"] == 6 and speed["batch_size"] == 2
    assert speed["frames_per_second"] > 0 and speed["network_frames_per_second"] >= speed["frames_per_second"]
    assert cli_main(["predict", "--checkpoint", str(path), str(video), "--out", str(out), "--no-video",
                     "--no-frame-files", "--quiet"]) == 2
    assert "would write nothing" in capsys.readouterr().err
    assert cli_main(["predict", "--checkpoint", str(path), str(video), "--out", str(out),
                     "--batch-size", "0", "--quiet"]) == 2
    assert "--batch-size 0: need at least 1" in capsys.readouterr().err


def test_the_default_batch_size_follows_its_rule():
    from dipe.predict.batch import BYTES_PER_PIXEL, batched, default_batch_size

    gib = 1 << 30
    # a quarter of 4 GiB over 1536 bytes x 640 x 192 pixels = 5.7 frames
    assert default_batch_size(192, 640, "cpu", memory=4 * gib) == int(gib // (BYTES_PER_PIXEL * 192 * 640)) == 5
    assert default_batch_size(192, 640, "cpu", memory=1000 * gib) == 8  # the CPU cap
    assert default_batch_size(192, 640, "cuda:0", memory=1000 * gib) == 32  # the GPU cap
    assert default_batch_size(192, 640, "cpu", memory=1) == 1
    assert 1 <= default_batch_size(64, 192) <= 8  # measured on this machine
    assert list(batched(range(5), 2)) == [[0, 1], [2, 3], [4]]
    with pytest.raises(ValueError, match="batch size = 0"):
        list(batched(range(3), 0))
