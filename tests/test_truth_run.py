"""``python -m dipe truth`` end to end on a small synthetic smoke world: the mechanism, the floor
and Fig. 3 by pattern land in one JSON with their bookkeeping straight, the world's static
background asks for its true depth, and real data get a clear "no truth"."""

from __future__ import annotations

import json
import subprocess
import sys
from pathlib import Path

import numpy as np
import pytest

from dipe.config import load_config

REPO = Path(__file__).resolve().parents[1]
PARAMS = REPO / "params.yaml"

pytestmark = pytest.mark.slow

SMALLER_WORLD = ["synthetic.kitti.train_drives=1", "synthetic.kitti.frames_per_drive=8",
                 "synthetic.kitti.test_frames_per_drive=3", "synthetic.kitti.benchmark_val_frames=3",
                 "synthetic.odometry.frames_per_sequence=6", "synthetic.cityscapes.width=128",
                 "synthetic.cityscapes.height=64"]


@pytest.fixture(scope="module")
def world(tmp_path_factory) -> Path:
    root = tmp_path_factory.mktemp("truth_smoke_world")
    sets = [f"data.root={root}", *SMALLER_WORLD]
    subprocess.run([sys.executable, "-m", "dipe", "synth", "--params", str(PARAMS), "--profile",
                    "smoke", *[x for s in sets for x in ("--set", s)]], cwd=REPO, check=True,
                   stdout=subprocess.DEVNULL, stderr=subprocess.DEVNULL)
    from dipe.data import export_eigen_gt

    export_eigen_gt(_cfg(root, root.parent / "unused"), progress=False)
    return root


def _cfg(world: Path, out: Path, *extra: str):
    return load_config("dipe", "smoke", [f"data.root={world}", f"paths.runs={out / 'runs'}",
                                         f"paths.results={out / 'results'}", *SMALLER_WORLD,
                                         "evaluate.bootstrap_samples=20", *extra], PARAMS)


def _left_index(world: Path) -> int:
    lines = (world / "splits" / "eigen_zhou" / "val_files.txt").read_text().splitlines()
    return next(i for i, line in enumerate(lines) if line.endswith(" l"))


def _snapshot(cfg, epoch: int, index: int) -> None:
    """A Fig. 3 snapshot of validation sample ``index`` in the trainer's layout
    (dipe.train.snapshots)."""
    folder = Path(cfg.run_dir) / "snapshots"
    folder.mkdir(parents=True, exist_ok=True)
    errors = np.full((2, int(cfg.train.height), int(cfg.train.width)), 0.1, np.float32)
    errors[:, :, : int(cfg.train.width) // 2] = 0.5  # the left half is above the upper bound
    np.savez(folder / f"pe_epoch{epoch:03d}.npz", errors=errors, mu=0.3, sigma=0.2,
             bounds=np.array([0.05, 0.4]), lower=1.0, upper=0.5, sources=np.array(["-1", "1"]),
             epoch=epoch, step=2 * epoch, index=index)


def test_truth_measures_the_mechanism_the_floor_and_fig3_by_pattern(world, tmp_path):
    from dipe.truth.run import measure, truth_metrics_path

    cfg = _cfg(world, tmp_path)
    for epoch in (0, 1):
        _snapshot(cfg, epoch, _left_index(world))
    result = measure(cfg, progress=False, train_frames=3)
    on_disk = json.loads(truth_metrics_path(cfg).read_text())
    assert on_disk["mechanism"]["test"]["frames"] == result["mechanism"]["test"]["frames"] > 0
    test = on_disk["mechanism"]["test"]
    background = test["optimum"]["background"]
    assert background["regions"] == test["frames"]  # one background region per frame
    assert background["median"] == pytest.approx(1.0)  # static: its true depth
    kept = test["kept"]
    for mask, per_pattern in kept.items():
        for pattern, node in per_pattern.items():
            if node["pairs"]:
                assert 0.0 <= node["share"] <= 1.0, (mask, pattern)
    assert kept["min_reprojection"]["background"]["share"] >= 0.5 - 1e-9  # one source wins
    pairs = kept["outlier"]
    assert pairs["dynamic"]["pairs"] == sum(pairs[p]["pairs"] for p in
                                            ("similar", "dissimilar", "slow", "pedestrian", "cyclist"))
    assert 1 <= on_disk["mechanism"]["train"]["frames"] <= 3  # frames at a drive's end are skipped
    floor = on_disk["floor"]
    for kind in ("full_resolution", "network_size"):
        assert floor["eigen"][kind]["metrics"]["abs_rel"] < 0.3
        assert floor["regions"][kind]["regions"]["background"]["metrics"] is not None
    assert 0.0 <= floor["velodyne_disagreement"]["share"] < 0.5
    training = on_disk["training"]
    assert [s["epoch"] for s in training["snapshots"]] == [0, 1]
    every = training["snapshots"][0]["patterns"]["background"]
    assert every["above"] + every["inside"] <= 1.0 + 1e-9
    assert training["sample"]["name"].endswith(" l")
    # the left half of the map is above the upper bound: the background's share follows its pixels
    from dipe.truth.snapshots import snapshot_patterns

    right = [i for i, line in enumerate((world / "splits" / "eigen_zhou" / "val_files.txt")
                                        .read_text().splitlines()) if line.endswith(" r")]
    if right:
        _snapshot(cfg, 0, right[0])
        for path in (Path(cfg.run_dir) / "snapshots").glob("pe_epoch001.npz"):
            path.unlink()
        other = snapshot_patterns(cfg, cfg.run_dir, {"background": (0,)})
        assert other["snapshots"] == [] and "left camera" in other["reason"]


def test_real_data_have_no_truth_and_say_so(world, tmp_path):
    from dipe.truth.run import measure, truth_metrics_path

    cfg = _cfg(world, tmp_path, "data.synthetic=false")
    assert measure(cfg, progress=False)["skipped"] is True
    assert "no dense truth" in json.loads(truth_metrics_path(cfg).read_text())["reason"]


def test_a_world_without_truth_files_names_the_missing_file(world, tmp_path):
    from dipe.data.errors import DataError
    from dipe.truth.frames import truth_frames

    cfg = _cfg(world, tmp_path, "data.truth=no_such_folder")
    with pytest.raises(DataError, match="no_such_folder"):
        next(truth_frames(cfg, "test"))


def test_the_mechanism_section_renders_from_the_truth_metrics(world, tmp_path):
    import matplotlib

    matplotlib.use("Agg")
    from dipe.report import mechanism
    from dipe.truth.run import measure

    cfg = _cfg(world, tmp_path)
    _snapshot(cfg, 0, _left_index(world))
    truth = measure(cfg, write=False, progress=False, train_frames=2)
    test = truth["mechanism"]["test"]
    table = mechanism.mechanism_markdown(test)
    assert table.count("\n|") == len(mechanism.PATTERN_LABELS) + 1
    assert f"{test['frames']} frames" in table
    sentences = mechanism.mechanism_sentences(test)
    assert sentences and f"{test['optimum']['background']['median']:.2f}×" in sentences[0]
    for figure in (mechanism.kept_figure(test), mechanism.optimum_figure(truth["mechanism"]),
                   mechanism.training_figure(truth["training"])):
        figure.savefig(tmp_path / "figure.png")
        assert (tmp_path / "figure.png").stat().st_size > 1000


def test_oracle_items_and_validation_truth_on_the_world(world, tmp_path):
    """Training items of the oracle variant carry its mask, and are otherwise the very items of
    DiPE (the same random draws); validation items carry the exact depth and labels of the
    target, which agree with the velodyne ground truth, and a prediction equal to the truth
    scores 0 in every pattern."""
    import torch

    from dipe.data import build_dataset
    from dipe.data.truth import DriveTruth
    from dipe.train.validate import collate, validate

    oracle_cfg = _cfg(world, tmp_path, "method.masks=[principled, auto, min_reprojection, oracle]")
    dipe_cfg = _cfg(world, tmp_path)
    oracle_set, dipe_set = build_dataset(oracle_cfg, "train"), build_dataset(dipe_cfg, "train")
    assert "oracle_keep" not in dipe_set[0]
    truth = DriveTruth(world / "truth" / "kitti_raw")
    dropped_moving = 0
    for index in range(len(oracle_set)):
        torch.manual_seed(index)
        item = oracle_set[index]
        torch.manual_seed(index)
        plain = dipe_set[index]
        assert torch.equal(item["color_aug"], plain["color_aug"]) and item["flipped"] == plain["flipped"]
        keep = item["oracle_keep"]
        assert keep.dtype == torch.bool and keep.shape == (2, *item["color_aug"].shape[-2:])
        line = oracle_set.source.line(index)
        _, motion, _, _ = truth.frames(line.fields[0], line.fields[-1], [int(line.fields[1])])
        moving = torch.from_numpy(cv2_nearest(motion[0], keep.shape[-2:]) > 0)
        if item["flipped"]:
            moving = moving.flip(-1)
        assert not (keep & moving).any()  # a moving pixel is never kept
        dropped_moving += int(moving.sum())
    assert dropped_moving > 0  # the world's training drives have moving objects

    val = build_dataset(dipe_cfg, "val", with_depth=True)
    items = [val[i] for i in range(len(val))]
    for item in items:
        assert item["truth_depth"].shape == item["depth_gt"].shape == item["motion_gt"].shape
    depth_gt = torch.stack([i["depth_gt"] for i in items])
    truth_depth = torch.stack([i["truth_depth"] for i in items])
    both = (depth_gt > 0) & (truth_depth > 0) & (depth_gt < 80)
    agreement = ((depth_gt[both] - truth_depth[both]).abs() / truth_depth[both]).median()
    assert float(agreement) < 0.02

    class Perfect:
        """A training module whose depth network predicts the truth of the batch it is shown."""
        training = False

        def __init__(self):
            self.depth = self
            self.current = None

        def eval(self):
            return self

        def train(self, mode=True):
            return self

        def predict_depth(self, images):
            return torch.nn.functional.interpolate(self.current, size=images.shape[-2:], mode="nearest")

    perfect = Perfect()
    batches = []
    for start in range(0, len(items), 4):
        batch = collate(items[start:start + 4])
        batches.append(batch)

    def feed():
        for batch in batches:
            perfect.current = batch["truth_depth"].float().clamp(min=1e-3)
            yield batch

    metrics = validate(perfect, feed(), torch.device("cpu"), median_scaling=True, progress=False)
    assert metrics["background/abs_rel"] < 0.05 and abs(metrics["background/bias"]) < 0.02
    assert "dynamic/abs_rel" in metrics and abs(metrics["dynamic/bias"]) < 0.05


def cv2_nearest(array, size):
    import cv2
    import numpy as np

    moving = np.isin(array, (1, 2, 3, 4, 5)).astype(np.uint8)
    return cv2.resize(moving, (size[1], size[0]), interpolation=cv2.INTER_NEAREST)
