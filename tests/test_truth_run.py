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
