"""``python -m dipe predict`` / ``dipe.predict``: depth for images, folders and videos from this
project's checkpoints and the authors' layout; files of the right sizes and encodings, the depth
the saved model gives in the library, the scale said in predict.json, unreadable inputs named."""

from __future__ import annotations

import json
import subprocess
import sys
from pathlib import Path

import cv2
import numpy as np
import pytest
import torch

from dipe.config import load_config, to_dict
from dipe.data.folder import write_video
from dipe.data.images import read_rgb
from dipe.io import atomic_torch_save
from dipe.nets import build_models, save_authors_checkpoint

REPO = Path(__file__).resolve().parents[1]
PARAMS = REPO / "params.yaml"
NET = ["train.height=64", "train.width=128"]


@pytest.fixture(scope="module")
def smoke_frames() -> list[Path]:
    """Three frames of the synthetic smoke world (generated once, shared, read-only)."""
    subprocess.run([sys.executable, "-m", "dipe", "synth", "--params", str(PARAMS), "--profile", "smoke",
                    "--quiet"], cwd=REPO, check=True, stdout=subprocess.DEVNULL)
    cfg = load_config("dipe", "smoke", params_path=PARAMS)
    folder = next(sorted(cfg.data_path("kitti_raw").glob("*/*_sync"))[0].glob("image_02/data"))
    return sorted(folder.iterdir())[:3]


def saved_model(tmp_path: Path, variant: str = "dipe", seed: int = 0):
    """A randomly initialised variant saved as this project's checkpoint; (path, depth net)."""
    torch.manual_seed(seed)
    cfg = load_config(variant, "smoke", NET, params_path=PARAMS)
    models = build_models(cfg.method, weights="scratch")
    ckpt = {"epoch": 1, "step": 2, "depth": models.depth.state_dict(), "config": to_dict(cfg)}
    path = atomic_torch_save(ckpt, tmp_path / "runs" / variant / "checkpoints" / "last.pt")
    return path, models


def library_depth(depth_net, image: np.ndarray) -> np.ndarray:
    """The evaluation's own prediction (dipe.evaluate.predict) at network resolution."""
    from dipe.evaluate.predict import predict_depths

    return predict_depths(depth_net.eval(), [image], 64, 128)[0]


def test_an_image_at_network_size_gives_the_library_depth(tmp_path):
    import dipe.predict

    path, models = saved_model(tmp_path)
    image = np.random.default_rng(0).integers(0, 256, (64, 128, 3), dtype=np.uint8)
    (depth,) = dipe.predict(image, checkpoint=path, device="cpu")  # the module is callable
    np.testing.assert_allclose(depth, library_depth(models.depth, image), rtol=1e-5)
    # the run folder works as the checkpoint too
    (again,) = dipe.predict.predict([image], tmp_path / "runs" / "dipe", device="cpu")
    np.testing.assert_array_equal(again, depth)


def test_smoke_frames_give_files_of_their_size(tmp_path, smoke_frames):
    from dipe.predict import load_predictor, predict_to_folder

    path, models = saved_model(tmp_path)
    predictor = load_predictor(path, "cpu")
    summary = predict_to_folder(predictor, [smoke_frames[0].parent], tmp_path / "out", progress=False)
    assert len(summary.written) == len(list(smoke_frames[0].parent.iterdir())) and not summary.failed
    meta = json.loads((tmp_path / "out" / "predict.json").read_text())
    # relative depth: the PNG's scale puts 4x the first batch's largest depth at 65535, rounded
    # down to 3 significant digits
    scale = meta["depth_png_scale"]
    batch = sorted((tmp_path / "out" / "data").glob("*_depth.npy"))[:summary.batch_size]
    first = max(float(np.load(f).max()) for f in batch)
    assert 0.99 * 65535 / (4 * first) <= scale <= 65535 / (4 * first) and meta["depth_png_capped_pixels"] == 0
    assert meta["depth_png"] == f"uint16, depth x {scale:g}, 0 = none"
    for frame in smoke_frames:
        image = read_rgb(frame)
        base = tmp_path / "out" / "data" / frame.stem
        depth = np.load(f"{base}_depth.npy")
        assert depth.shape == image.shape[:2] and depth.dtype == np.float32  # 80x256, not 64x128
        png = cv2.imread(f"{base}_depth.png", cv2.IMREAD_UNCHANGED)
        assert png.dtype == np.uint16 and png.shape == depth.shape
        np.testing.assert_allclose(png / scale, depth, atol=0.5 / scale + 1e-6)
        # the range is used: KITTI's x 256 would give this untrained net's 0.20-0.21 four levels
        assert len(np.unique(png)) > 50 * len(np.unique(np.round(depth * 256)))
        colour = cv2.imread(f"{base}_disp.png")
        assert colour.shape == (*image.shape[:2], 3)
        # resized back: area-averaging the full-size disparity to the network size gives the
        # library's disparity up to the resampling
        small = cv2.resize(1.0 / depth, (128, 64), interpolation=cv2.INTER_AREA)
        lib = 1.0 / library_depth(models.depth, image)
        assert np.median(np.abs(small - lib) / lib) < 0.02
    assert meta["scale"] == "relative" and meta["layout"] == "dipe" and meta["network_input"] == {"height": 64, "width": 128}


def test_a_video_gives_every_frame_and_a_side_by_side_video(tmp_path):
    from dipe.cli import main as cli_main
    from dipe.predict import load_predictor

    path, _ = saved_model(tmp_path)
    rng = np.random.default_rng(1)
    frames = [rng.integers(0, 256, (50, 100, 3), dtype=np.uint8) for _ in range(5)]
    video = write_video(frames, tmp_path / "clip.mp4", fps=5)
    assert cli_main(["predict", "--checkpoint", str(path), str(video), "--out", str(tmp_path / "out"),
                     "--device", "cpu", "--quiet"]) == 0
    decoded = []
    capture = cv2.VideoCapture(str(video))
    while True:
        ok, frame = capture.read()
        if not ok:
            break
        decoded.append(cv2.cvtColor(frame, cv2.COLOR_BGR2RGB))
    predictor = load_predictor(path, "cpu")
    for k, frame in enumerate(decoded):
        depth = np.load(tmp_path / "out" / "clip" / f"{k:06d}_depth.npy")
        assert depth.shape == (50, 100)
        np.testing.assert_allclose(depth, predictor.depth([frame])[0], rtol=1e-5)
    assert len(decoded) == 5 and not (tmp_path / "out" / "clip" / "000005_depth.npy").exists()
    side = cv2.VideoCapture(str(tmp_path / "out" / "clip_side_by_side.mp4"))
    assert int(side.get(cv2.CAP_PROP_FRAME_COUNT)) == 5
    assert (int(side.get(cv2.CAP_PROP_FRAME_WIDTH)), int(side.get(cv2.CAP_PROP_FRAME_HEIGHT))) == (200, 50)
    # H.264 (browsers play it), and predict.json says so
    fourcc = int(side.get(cv2.CAP_PROP_FOURCC)).to_bytes(4, "little").decode()
    assert fourcc in ("avc1", "h264", "H264")
    meta = json.loads((tmp_path / "out" / "predict.json").read_text())
    assert meta["written"] == {"clip": 5} and meta["side_by_side_codec"].startswith("H.264")


def test_authors_layout_and_the_scale_of_stereo_models(tmp_path):
    from dipe.predict import load_predictor

    path, models = saved_model(tmp_path)
    image = np.random.default_rng(2).integers(0, 256, (64, 128, 3), dtype=np.uint8)
    ours = load_predictor(path, "cpu").depth([image])[0]
    mono = save_authors_checkpoint(models, tmp_path / "mono", 64, 128, use_stereo=False)
    predictor = load_predictor(mono, "cpu")
    assert predictor.scale == "relative" and (predictor.height, predictor.width) == (64, 128)
    np.testing.assert_allclose(predictor.depth([image])[0], ours, rtol=1e-5)
    stereo = save_authors_checkpoint(models, tmp_path / "stereo", 64, 128, use_stereo=True)
    predictor = load_predictor(stereo, "cpu")
    assert predictor.scale == "metric" and predictor.depth_factor == 5.4
    np.testing.assert_allclose(predictor.depth([image])[0], 5.4 * ours, rtol=1e-5)
    # this project's stereo and depth-supervised checkpoints are metric
    for variant in ("monodepth2_s", "dorn"):
        p, _ = saved_model(tmp_path / variant, variant)
        assert load_predictor(p, "cpu").scale == "metric"


def test_unreadable_inputs_are_named_and_the_rest_is_written(tmp_path, capsys):
    from dipe.cli import main as cli_main
    from dipe.data.errors import DataError
    import dipe.predict

    path, _ = saved_model(tmp_path)
    folder = tmp_path / "photos"
    folder.mkdir()
    good = np.random.default_rng(3).integers(0, 256, (40, 70, 3), dtype=np.uint8)
    cv2.imwrite(str(folder / "a.jpg"), good)
    (folder / "b.png").write_bytes(b"not a png")
    (folder / "notes.txt").write_text("hello")
    rc = cli_main(["predict", "--checkpoint", str(path), str(folder), str(tmp_path / "gone.png"),
                   "--out", str(tmp_path / "out"), "--device", "cpu", "--quiet"])
    err = capsys.readouterr().err
    assert rc == 1
    assert "wrote 1 input(s)" in err and "b.png" in err and "gone.png" in err and "notes.txt" in err
    meta = json.loads((tmp_path / "out" / "predict.json").read_text())
    assert meta["written"] == {"photos/a": 1}
    assert sorted(Path(f["input"]).name for f in meta["failed"]) == ["b.png", "gone.png"]
    assert np.load(tmp_path / "out" / "photos" / "a_depth.npy").shape == (40, 70)
    with pytest.raises(DataError, match="b.png: cannot read"):
        dipe.predict(folder / "b.png", path, device="cpu")
    assert cli_main(["predict", "--checkpoint", str(tmp_path / "nowhere"), str(folder),
                     "--out", str(tmp_path / "o2")]) == 2
    assert "nowhere: no such checkpoint" in capsys.readouterr().err


def test_colour_map_is_normalised_at_the_percentile():
    from matplotlib import colormaps

    from dipe.predict.run import colour_disparity

    disp = np.linspace(1.0, 2.0, 101).reshape(1, 101)  # 95th percentile = 1.95
    colour = colour_disparity(disp, 95.0)
    magma = colormaps["magma"]
    np.testing.assert_array_equal(colour[0, 0], np.round(np.array(magma(0.0)[:3]) * 255))
    np.testing.assert_array_equal(colour[0, 95], colour[0, 100])  # saturated above 1.95
    np.testing.assert_array_equal(colour[0, 100], np.round(np.array(magma(1.0)[:3]) * 255))
    np.testing.assert_array_equal(colour[0, 50], np.round(np.array(magma(0.5 / 0.95)[:3]) * 255))


def test_the_figure_shows_evenly_spread_frames(tmp_path):
    from dipe.cli import main as cli_main
    from dipe.predict.figure import _pick

    assert _pick(3, 12) == [0, 6, 11] and _pick(3, 2) == [0, 1]
    path, _ = saved_model(tmp_path)
    rng = np.random.default_rng(4)
    video = write_video([rng.integers(0, 256, (48, 96, 3), dtype=np.uint8) for _ in range(4)],
                        tmp_path / "v.mp4")
    figure = tmp_path / "fig.png"
    assert cli_main(["predict", "--checkpoint", str(path), str(video), "--out", str(tmp_path / "out"),
                     "--device", "cpu", "--quiet", "--figure", str(figure), "--figure-frames", "2"]) == 0
    image = cv2.imread(str(figure))
    assert image is not None and image.shape[1] > image.shape[0]  # two rows of frame | disparity


def test_predict_with_out_returns_the_written_depths_in_input_order(tmp_path):
    import dipe.predict

    path, _ = saved_model(tmp_path)
    rng = np.random.default_rng(5)
    video = write_video([rng.integers(0, 256, (40, 80, 3), dtype=np.uint8) for _ in range(3)], tmp_path / "v.mp4")
    image = tmp_path / "z.png"
    cv2.imwrite(str(image), rng.integers(0, 256, (30, 60, 3), dtype=np.uint8))
    depths = dipe.predict([video, image], path, out=tmp_path / "out", device="cpu")
    assert [d.shape for d in depths] == [(40, 80)] * 3 + [(30, 60)]  # the video first, as given
    np.testing.assert_array_equal(depths[1], np.load(tmp_path / "out" / "v" / "000001_depth.npy"))
    np.testing.assert_array_equal(depths[3], np.load(tmp_path / "out" / "z_depth.npy"))
    (tmp_path / "photos").mkdir()
    cv2.imwrite(str(tmp_path / "photos" / "a.png"), rng.integers(0, 256, (30, 60, 3), dtype=np.uint8))
    (tmp_path / "photos" / "readme.txt").write_text("x")
    with pytest.warns(UserWarning, match="ignored 1 file.*readme.txt"):
        assert len(dipe.predict(tmp_path / "photos", path, device="cpu")) == 1


def test_png_depth_scale_metric_is_kittis_and_relative_uses_the_range():
    from dipe.predict.run import PNG_DEPTH_SCALE, png_depth_scale

    assert png_depth_scale("metric", [np.full((2, 2), 40.0)]) == PNG_DEPTH_SCALE == 256.0
    assert png_depth_scale("relative", [np.array([[0.2, 1.0]]), np.array([[0.5]])]) == 16300.0  # 65535/4, 3 digits
    assert png_depth_scale("relative", [np.array([[0.407]])]) == 40200.0
    assert png_depth_scale("relative", []) == 256.0


def test_subfolders_are_read_with_recursive_and_named_otherwise(tmp_path):
    from dipe.io import file_sha256
    from dipe.predict import load_predictor, predict_to_folder
    from dipe.predict.run import expand_inputs

    path, _ = saved_model(tmp_path)
    rng = np.random.default_rng(2)
    root = tmp_path / "shots"
    (root / "day2").mkdir(parents=True)
    for name in ("shots/a.png", "shots/day2/b.png"):
        cv2.imwrite(str(tmp_path / name), rng.integers(0, 256, (40, 60, 3), dtype=np.uint8))
    items, ignored, _ = expand_inputs([root])
    assert [i.name for i in items] == ["shots/a"] and ignored == [root / "day2"]
    items, ignored, _ = expand_inputs([root], recursive=True)
    assert [i.name for i in items] == ["shots/a", "shots/day2/b"] and ignored == []
    predictor = load_predictor(path, "cpu")
    flat = predict_to_folder(predictor, [root], tmp_path / "flat", progress=False)
    assert "(subfolders are read with --recursive)" in flat.message()
    deep = predict_to_folder(predictor, [root], tmp_path / "deep", progress=False, recursive=True)
    assert (tmp_path / "deep" / "shots" / "day2" / "b_depth.npy").is_file() and not deep.ignored
    meta = json.loads((tmp_path / "deep" / "predict.json").read_text())
    assert meta["checkpoint_sha256"] == file_sha256(path)  # as an exported model's run records it


def test_a_damaged_video_is_reported_without_the_decoders_noise(tmp_path):
    from dipe.data.errors import DataError
    from dipe.predict.run import InputItem, iter_frames

    rng = np.random.default_rng(3)
    video = write_video([rng.integers(0, 256, (48, 64, 3), dtype=np.uint8) for _ in range(30)],
                        tmp_path / "clip.mp4", fps=10)
    data = bytearray(video.read_bytes())
    for i in range(2000, len(data) - 2000, 7):  # scramble the middle of the stream
        data[i] = (data[i] * 31 + 7) % 256
    damaged = tmp_path / "damaged.mp4"
    damaged.write_bytes(bytes(data))
    code = ("import sys; from pathlib import Path; from dipe.predict.run import InputItem, iter_frames\n"
            "try:\n    n = sum(1 for _ in iter_frames(InputItem('video', Path(sys.argv[1]), 'd')))\n"
            "except Exception as err:\n    print(type(err).__name__, err)")
    proc = subprocess.run([sys.executable, "-c", code, str(damaged)], capture_output=True, text=True, timeout=120)
    assert proc.stderr == ""  # no FFmpeg "[mpeg4 @ 0x...] header damaged" lines
    assert proc.stdout.startswith("DataError") and "decoded" in proc.stdout and "of the 30 frames" in proc.stdout
    assert len(list(iter_frames(InputItem("video", video, "v")))) == 30  # an intact one reads whole
    with pytest.raises(DataError):
        list(iter_frames(InputItem("video", damaged, "d")))
