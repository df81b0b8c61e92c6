"""The folder-of-frames dataset (``method.dataset: folder``, dipe.data.folder): intrinsics files,
the checks on a user's frames (each fires on a bad input made here and stays quiet on good input),
the generated split lists, a video in place of a folder, and a smoke training of ``own_folder``."""

from __future__ import annotations

import json
from pathlib import Path

import cv2
import numpy as np
import pytest

from dipe.config import load_config
from dipe.data.errors import DataError
from dipe.data.folder import (check_intrinsics, check_sequence, folder_split_lines, list_frames,
                              motion_level, read_intrinsics, write_intrinsics, write_video)
from dipe.errors import DipeInputError

REPO = Path(__file__).resolve().parents[1]
PARAMS = REPO / "params.yaml"
W, H = 128, 64  # frames on disk (W, H)


def moving_frames(count: int, width: int = W, height: int = H, shift: int = 3, seed: int = 0) -> list[np.ndarray]:
    """(H,W,3) uint8 RGB: one smooth random texture panned ``shift`` px per frame (a camera
    moving sideways), so every frame differs from its neighbours and can be told apart."""
    rng = np.random.default_rng(seed)
    base = cv2.resize(rng.integers(0, 256, (height // 4, (width + shift * count) // 4, 3), dtype=np.uint8),
                      (width + shift * count, height), interpolation=cv2.INTER_LINEAR)
    return [np.ascontiguousarray(base[:, k * shift:k * shift + width]) for k in range(count)]


def write_frames(folder: Path, frames: list[np.ndarray], ext: str = ".png") -> list[Path]:
    folder.mkdir(parents=True, exist_ok=True)
    paths = []
    for k, frame in enumerate(frames):
        path = folder / f"{k:04d}{ext}"
        assert cv2.imwrite(str(path), cv2.cvtColor(frame, cv2.COLOR_RGB2BGR))
        paths.append(path)
    return paths


def write_yaml(path: Path, text: str) -> Path:
    path.write_text(text)
    return path


GOOD_PIXELS = f"fx: 70.0\nfy: 68.0\ncx: 63.0\ncy: 31.0\nwidth: {W}\nheight: {H}\n"


def folder_cfg(tmp_path: Path, sequences: list[Path], intrinsics: Path, *extra: str):
    sets = [f"data.folder.sequences=[{', '.join(map(str, sequences))}]",
            f"data.folder.intrinsics={intrinsics}", f"data.folder.cache={tmp_path / 'cache'}",
            "train.height=64", "train.width=128", *extra]
    return load_config("own_folder", "smoke", sets, params_path=PARAMS)


# ---------------------------------------------------------------------------------- intrinsics
def test_pixel_intrinsics_are_normalised_by_their_image_size(tmp_path):
    intr = read_intrinsics(write_yaml(tmp_path / "k.yaml", GOOD_PIXELS))
    np.testing.assert_allclose(intr.K_normalised, [[70 / 128, 0, 63 / 128], [0, 68 / 64, 31 / 64], [0, 0, 1]])
    assert intr.size == (W, H)
    # frames of half the size (same aspect): the pixel camera halves
    camera = intr.camera((64, 32))
    np.testing.assert_allclose(camera.K, [[35, 0, 31.5], [0, 34, 15.5], [0, 0, 1]])
    check_intrinsics(intr, (64, 32), "frames")  # quiet on good input


def test_normalised_intrinsics_and_the_writer_round_trip(tmp_path):
    intr = read_intrinsics(write_yaml(tmp_path / "n.yaml", "fx: 0.58\nfy: 1.9\ncx: 0.5\ncy: 0.49\nnormalised: true\n"))
    assert intr.size is None and intr.K_normalised[1, 1] == 1.9
    check_intrinsics(intr, (1242, 375), "frames")  # KITTI-like: fx = 720 px, fy = 712 px
    K = np.array([[100.0, 0, 60], [0, 101, 30], [0, 0, 1]])
    back = read_intrinsics(write_intrinsics(tmp_path / "w.yaml", K, (120, 60)))
    np.testing.assert_allclose(back.camera((120, 60)).K, K)


@pytest.mark.parametrize("text,needle", [
    ("fx: 700\nfy: 700\ncx: 620\ncy: 187\nnormalised: true\n", "look like pixels"),
    ("fx: 0.58\nfy: 1.9\ncx: 0.5\ncy: 0.49\n", "look normalised: add `normalised: true`"),
    ("fx: 0.58\nfy: 1.9\ncx: 0.5\ncy: 0.49\nwidth: 128\nheight: 64\n", "look normalised, not pixels"),
    ("fx: 700\nfy: 700\ncx: 620\n", "missing key 'cy'"),
    ("fx: 70\nfy: 70\ncx: 64\ncy: 32\nwidth: 128\nheight: 64\nfocal: 3\n", "unknown key 'focal'"),
])
def test_bad_intrinsics_files_say_what_to_do(tmp_path, text, needle):
    with pytest.raises(DataError, match="k.yaml") as err:
        read_intrinsics(write_yaml(tmp_path / "k.yaml", text))
    assert needle in str(err.value)
    assert isinstance(err.value, DipeInputError)


def test_intrinsics_that_do_not_fit_the_frames_are_caught(tmp_path):
    # pixel values for a 4:3 image, frames 2:1
    intr = read_intrinsics(write_yaml(tmp_path / "a.yaml", "fx: 500\nfy: 500\ncx: 320\ncy: 240\nwidth: 640\nheight: 480\n"))
    with pytest.raises(DataError, match="another aspect ratio"):
        check_intrinsics(intr, (W, H), "seq")
    # x normalised with three times the width: cx = 0.167
    intr = read_intrinsics(write_yaml(tmp_path / "b.yaml", "fx: 0.18\nfy: 1.06\ncx: 0.167\ncy: 0.5\nnormalised: true\n"))
    with pytest.raises(DataError, match="far from the centre.*another image size"):
        check_intrinsics(intr, (W, H), "seq")
    # x normalised with twice the width: the centre is still plausible, the pixels are not square
    intr = read_intrinsics(write_yaml(tmp_path / "b2.yaml", "fx: 0.27\nfy: 1.06\ncx: 0.25\ncy: 0.5\nnormalised: true\n"))
    with pytest.raises(DataError, match="ratio 0.51.*wrong image size"):
        check_intrinsics(intr, (W, H), "seq")
    # normalised with width and height swapped: fx/W' and fy/H' give pixel focal lengths 4:1
    fx_px = 70.0
    intr = read_intrinsics(write_yaml(tmp_path / "c.yaml",
                                      f"fx: {fx_px / H}\nfy: {fx_px / W}\ncx: 0.5\ncy: 0.5\nnormalised: true\n"))
    with pytest.raises(DataError, match="width and height swapped"):
        check_intrinsics(intr, (W, H), "seq")


# ---------------------------------------------------------------------------------- the frames
def test_sequence_checks_fire_on_bad_frames_and_stay_quiet_on_good_ones(tmp_path):
    intr = read_intrinsics(write_yaml(tmp_path / "k.yaml", GOOD_PIXELS))
    good = write_frames(tmp_path / "good", moving_frames(6))
    assert check_sequence(good, "good", intr, 1, 1.0) == (W, H)
    with pytest.raises(DataError, match="2 frame\\(s\\) after stride 1.*at least 3"):
        check_sequence(good[:2], "short", intr, 1, 1.0)
    odd = write_frames(tmp_path / "odd", moving_frames(4))
    assert cv2.imwrite(str(odd[2]), np.zeros((H, W + 2, 3), np.uint8))
    with pytest.raises(DataError, match=f"0002.png: frame is {W + 2}x{H} but .*one size"):
        check_sequence(odd, "odd", intr, 1, 1.0)
    still = write_frames(tmp_path / "still", [moving_frames(1)[0]] * 5)
    assert motion_level(still) == 0.0
    with pytest.raises(DataError, match="barely differ.*larger data.folder.stride \\(now 1"):
        check_sequence(still, "still", intr, 1, 1.0)
    check_sequence(still, "still", intr, 1, 0.0)  # min_motion 0 disables the check
    assert motion_level(good) > 10  # panned random texture: large grey-level differences


def test_split_lines_hand_computed():
    lines = folder_split_lines([6, 3], [0, -1, 1], 0.25)
    # sequence 0: positions 1..4, the last quarter (1) for validation; sequence 1: position 1 only
    assert lines == {"train": ["0 1", "0 2", "0 3", "1 1"], "val": ["0 4"]}
    # positions 2..4 (3), half of 3 = 1.5 rounded up: 2 for validation
    assert folder_split_lines([7], [0, -2, 2], 0.5) == {"train": ["0 2"], "val": ["0 3", "0 4"]}
    # 0.01 of 3 rounds to 0, but a sequence of two or more samples gives one to validation
    assert folder_split_lines([5], [0, -1, 1], 0.01) == {"train": ["0 1", "0 2"], "val": ["0 3"]}


def test_folder_dataset_reads_the_right_neighbours_with_stride(tmp_path):
    from dipe.data import build_dataset

    frames = moving_frames(11)
    write_frames(tmp_path / "seq", frames)
    intr = write_yaml(tmp_path / "k.yaml", GOOD_PIXELS)
    cfg = folder_cfg(tmp_path, [tmp_path / "seq"], intr, "data.folder.stride=2", "data.folder.val_fraction=0.3")
    train = build_dataset(cfg, "train", augment=False)
    # stride 2 keeps frames 0,2,...,10 (6); positions 1..4 are samples; 30% of 4 -> 1 val
    assert len(train) == 3 and len(build_dataset(cfg, "val")) == 1
    item = train[0]  # position 1: frame 2, neighbours frames 0 and 4
    color = item["color"][0].numpy()  # uint8 across the worker boundary (docs/contracts.md)
    assert color.dtype == np.uint8
    for k, expected in enumerate((2, 0, 4)):  # cfg.method.frames order (0, -1, 1)
        np.testing.assert_array_equal(color[k].transpose(1, 2, 0), frames[expected])
    np.testing.assert_allclose(item["K"].numpy()[:3, :3], [[70, 0, 63], [0, 68, 31], [0, 0, 1]], atol=1e-5)
    split_dir = next((tmp_path / "cache" / "splits").iterdir())
    assert (split_dir / "train_files.txt").read_text() == "0 1\n0 2\n0 3\n"
    with pytest.raises(DataError, match="no 'test' split"):
        build_dataset(cfg, "test")


def decoded_frames(video: Path) -> list[np.ndarray]:
    """Every frame of ``video`` as OpenCV decodes it, (H,W,3) uint8 BGR."""
    capture = cv2.VideoCapture(str(video))
    frames = []
    while True:
        ok, frame = capture.read()
        if not ok:
            return frames
        frames.append(frame)


def test_a_video_in_place_of_a_folder_is_extracted_once_as_jpegs_close_to_its_frames(tmp_path):
    from dipe.data.datasets import build_source

    video = write_video(moving_frames(8), tmp_path / "phone.mp4", fps=10)
    cfg = folder_cfg(tmp_path, [video], write_yaml(tmp_path / "k.yaml", GOOD_PIXELS))
    source = build_source(cfg, "train")
    extracted = list_frames(source.frame_path(0).parent)
    assert len(extracted) == 8 and source.sizes == [(W, H)]
    assert {p.suffix for p in extracted} == {".jpg"}
    done = extracted[0].parent / "done.json"
    assert json.loads(done.read_text()) == {"video": str(video.resolve()), "frames": 8,
                                            "format": "jpeg", "quality": 95, "sampling": "4:4:4"}
    decoded = decoded_frames(video)
    for k, path in enumerate(extracted):
        error = np.abs(cv2.imread(str(path)).astype(float) - decoded[k]).mean()
        assert error < 3.0  # grey levels (of a texture of colour noise): quality 95 keeps the frame
        if k:  # and it is frame k, not a neighbour (the texture pans 3 px a frame)
            assert error < np.abs(cv2.imread(str(path)).astype(float) - decoded[k - 1]).mean() / 4
    assert sum(p.stat().st_size for p in extracted) < 0.5 * sum(
        len(cv2.imencode(".png", f)[1]) for f in decoded)
    stamp = extracted[0].stat().st_mtime_ns
    build_source(cfg, "val")
    assert extracted[0].stat().st_mtime_ns == stamp  # not extracted again
    assert [p.name for p in (tmp_path / "cache" / "videos").iterdir()] == [done.parent.name]


def test_the_video_cache_is_rebuilt_when_the_video_or_the_quality_changes(tmp_path):
    from dipe.data.folder import extract_video

    video = write_video(moving_frames(6), tmp_path / "phone.mp4", fps=10)
    first = extract_video(video, tmp_path / "cache", progress=False)
    assert extract_video(video, tmp_path / "cache", progress=False) == first
    coarse = extract_video(video, tmp_path / "cache", progress=False, quality=20)
    assert coarse != first and not first.exists()  # the other quality's cache is removed
    assert json.loads((coarse / "done.json").read_text())["quality"] == 20
    assert sum(p.stat().st_size for p in list_frames(coarse)) < sum(
        p.stat().st_size for p in list_frames(extract_video(video, tmp_path / "cache", progress=False)))
    write_video(moving_frames(7, seed=1), video, fps=10)  # the file replaced by another video
    again = extract_video(video, tmp_path / "cache", progress=False)
    assert len(list_frames(again)) == 7
    assert [p.name for p in (tmp_path / "cache" / "videos").iterdir()] == [again.name]
    other = write_video(moving_frames(5), tmp_path / "other" / "phone.mp4", fps=10)
    extract_video(other, tmp_path / "cache", progress=False)  # same name, another file: both kept
    assert again.is_dir() and len(list((tmp_path / "cache" / "videos").iterdir())) == 2


def test_an_interrupted_extraction_leaves_no_cache_that_is_taken_as_complete(tmp_path, monkeypatch):
    import subprocess
    import sys

    from dipe.data import folder as folder_module

    video = write_video(moving_frames(6), tmp_path / "phone.mp4", fps=10)
    videos = tmp_path / "cache" / "videos"
    real_imwrite, written = cv2.imwrite, []

    def imwrite_then_fail(path, image, params=()):
        if len(written) == 3:
            raise KeyboardInterrupt  # the user's Ctrl-C in the middle of the extraction
        written.append(path)
        return real_imwrite(path, image, params)

    monkeypatch.setattr(folder_module.cv2, "imwrite", imwrite_then_fail)
    with pytest.raises(KeyboardInterrupt):
        folder_module.extract_video(video, tmp_path / "cache", progress=False)
    assert written and not list(videos.iterdir())  # the frames written so far are gone
    monkeypatch.setattr(folder_module.cv2, "imwrite", real_imwrite)
    # a killed extraction's work folder (its process is gone) and an incomplete folder in place
    dead = subprocess.run([sys.executable, "-c", "import os; print(os.getpid())"], capture_output=True,
                          text=True, check=True).stdout.strip()
    name = f"phone-{folder_module._video_key(video, 95)}"
    (videos / f".{name}.tmp{dead}").mkdir()
    (videos / name).mkdir()
    (videos / name / "000000.jpg").write_bytes(b"half")
    folder = folder_module.extract_video(video, tmp_path / "cache", progress=False)
    assert folder == videos / name and len(list_frames(folder)) == 6
    assert all(cv2.imread(str(p)) is not None for p in list_frames(folder))
    assert [p.name for p in videos.iterdir()] == [name]


def test_config_errors_of_the_folder_dataset(tmp_path):
    from dipe.config import ConfigError
    from dipe.data.datasets import build_source

    with pytest.raises(ConfigError, match="one camera"):
        load_config("own_folder", "smoke", ["method.intrinsics=averaged"], params_path=PARAMS)
    cfg = load_config("own_folder", "smoke", ["data.folder.sequences=[]"], params_path=PARAMS)
    with pytest.raises(DataError, match="data.folder.sequences is empty"):
        build_source(cfg, "train")
    cfg = folder_cfg(tmp_path, [tmp_path / "nothing"], write_yaml(tmp_path / "k.yaml", GOOD_PIXELS))
    with pytest.raises(DataError, match="nothing: no such folder of frames"):
        build_source(cfg, "train")


@pytest.mark.slow
def test_own_folder_trains_on_a_video(tmp_path):
    from dipe.cli import main as cli_main
    from dipe.io import load_checkpoint

    video = write_video(moving_frames(8), tmp_path / "phone.mp4", fps=10)
    intr = write_yaml(tmp_path / "k.yaml", GOOD_PIXELS)
    sets = [f"data.folder.sequences=[{video}]", f"data.folder.intrinsics={intr}",
            f"data.folder.cache={tmp_path / 'cache'}", f"paths.runs={tmp_path / 'runs'}",
            "train.height=64", "train.width=128", "train.epochs=1", "train.steps_per_epoch=2",
            "train.batch_size=2", "train.val_max_samples=1"]
    argv = ["train", "--params", str(PARAMS), "--profile", "smoke", "--variant", "own_folder",
            *[x for s in sets for x in ("--set", s)]]
    assert cli_main(argv) == 0
    run = tmp_path / "runs" / "smoke" / "own_folder"
    assert json.loads((run / "done.json").read_text())["steps"] == 2
    ckpt = load_checkpoint(run / "checkpoints" / "last.pt")
    assert ckpt["config"]["method"]["dataset"] == "folder" and np.isfinite(ckpt["val"]["loss"])


@pytest.mark.slow
def test_video_from_world_writes_a_drive_and_its_camera(tmp_path):
    import subprocess
    import sys

    from dipe.cli import main as cli_main
    from dipe.data.kitti import load_kitti_calibration

    subprocess.run([sys.executable, "-m", "dipe", "synth", "--params", str(PARAMS), "--profile", "smoke",
                    "--quiet"], cwd=REPO, check=True, stdout=subprocess.DEVNULL)
    cfg = load_config("dipe", "smoke", params_path=PARAMS)
    drive = sorted(cfg.data_path("kitti_raw").glob("*/*_sync"))[1]
    assert cli_main(["data", "video-from-world", "--params", str(PARAMS), "--profile", "smoke",
                     "--drive", "1", "--out", str(tmp_path / "v.mp4"), "--intrinsics", str(tmp_path / "k.yaml")]) == 0
    capture = cv2.VideoCapture(str(tmp_path / "v.mp4"))
    assert int(capture.get(cv2.CAP_PROP_FRAME_COUNT)) == len(list((drive / "image_02" / "data").iterdir()))
    camera = load_kitti_calibration(drive.parent).camera(2)
    intr = read_intrinsics(tmp_path / "k.yaml")
    np.testing.assert_allclose(intr.camera(camera.size).K, camera.K, rtol=1e-6)
    with pytest.raises(DataError, match="--drive 99"):
        from dipe.data.folder import video_from_world
        video_from_world(cfg, tmp_path / "x.mp4", tmp_path / "x.yaml", drive=99)
