"""End-to-end: ``python -m dipe evaluate`` on the synthetic smoke world with real networks.

The checkpoints are untrained networks saved in the trainer's layout (training is not what is
tested here); the numbers are therefore poor, but every protocol must run on the real readers,
write its JSON where the report reads it, and keep its bookkeeping straight: counts of images,
snippets and pixels, region amounts that add up, the scaling each supervision gets.
"""

from __future__ import annotations

import json
import subprocess
import sys
from pathlib import Path

import numpy as np
import pytest
import torch

from dipe.config import load_config
from dipe.data import eval_samples
from dipe.evaluate import evaluate
from dipe.evaluate.eigen import EigenProtocol
from dipe.evaluate.predict import checkpoint_path, load_variant, predict_depths
from dipe.evaluate.regions import KITTI_REGIONS

REPO = Path(__file__).resolve().parents[1]
PARAMS = REPO / "params.yaml"

pytestmark = pytest.mark.slow

# the smoke world, smaller still (this module's time budget), and a tiny network input
SMALLER_WORLD = ["synthetic.kitti.train_drives=1", "synthetic.kitti.frames_per_drive=6",
                 "synthetic.kitti.test_frames_per_drive=3", "synthetic.kitti.benchmark_val_frames=3",
                 "synthetic.odometry.frames_per_sequence=6", "synthetic.cityscapes.width=128",
                 "synthetic.cityscapes.height=64"]
TINY_NET = ["train.height=64", "train.width=64", *SMALLER_WORLD]


@pytest.fixture(scope="module")
def world(tmp_path_factory) -> Path:
    """The synthetic smoke world, generated once for this module into a temporary folder."""
    root = tmp_path_factory.mktemp("eval_smoke_world")
    sets = [f"data.root={root}", *SMALLER_WORLD]
    subprocess.run([sys.executable, "-m", "dipe", "synth", "--params", str(PARAMS), "--profile",
                    "smoke", *[x for s in sets for x in ("--set", s)]], cwd=REPO, check=True,
                   stdout=subprocess.DEVNULL, stderr=subprocess.DEVNULL)
    return root


@pytest.fixture(scope="module")
def out(tmp_path_factory) -> Path:
    return tmp_path_factory.mktemp("eval_out")


def _cfg(variant: str, world: Path, out: Path, *extra: str):
    return load_config(variant, "smoke", [f"data.root={world}", f"paths.runs={out / 'runs'}",
                                          f"paths.results={out / 'results'}", *TINY_NET, *extra],
                       PARAMS)


def _checkpoint(cfg, epoch: int = 1, kind: str = "last") -> Path:
    """Untrained networks of the variant, saved as the trainer saves them."""
    from dipe.config import to_dict
    from dipe.io import atomic_torch_save
    from dipe.nets import build_models

    torch.manual_seed(0)
    models = build_models(cfg.method)
    state = {"epoch": epoch, "step": 2 * epoch, "depth": models.depth.state_dict(),
             "config": to_dict(cfg), "val": {"abs_rel": 0.5}}
    if models.pose is not None:
        state["pose"] = models.pose.state_dict()
    path = checkpoint_path(cfg).with_name(f"{kind}.pt")
    atomic_torch_save(state, path)
    return path


def _read(cfg, protocol: str) -> dict:
    return json.loads((Path(cfg.results_dir) / "metrics" / protocol / f"{cfg.variant}.json").read_text())


def test_eigen_and_regions_for_a_monocular_variant(world, out):
    cfg = _cfg("dipe", world, out)
    _checkpoint(cfg)
    loaded = load_variant(cfg, device="cpu")
    eigen = evaluate(cfg, "eigen", progress=False, loaded=loaded)
    on_disk = _read(cfg, "eigen")
    assert on_disk["metrics"] == pytest.approx(eigen["metrics"])
    assert on_disk["label"] == "DiPE" and on_disk["profile"] == "smoke"
    assert on_disk["checkpoint"]["epoch"] == 1 and on_disk["checkpoint"]["kind"] == "last"
    assert set(on_disk["intervals"]) == set(on_disk["metrics"])
    n_test = len((world / "splits" / "eigen" / "test_files.txt").read_text().splitlines())
    assert on_disk["num_images"] + len(on_disk["images_without_gt"]) == n_test
    assert on_disk["ratios"]["count"] == on_disk["num_images"]  # per-image median scaling

    # the driver's numbers are the protocol's on the same predictions
    from dipe.data import eval_samples

    manual = EigenProtocol("median")
    for sample in eval_samples(cfg, "eigen"):
        pred = predict_depths(loaded.depth, [sample.image], loaded.height, loaded.width)[0]
        manual.add(sample.depth_gt, pred, sample.name)
    assert manual.summary()["metrics"] == pytest.approx(eigen["metrics"], rel=1e-5)
    # the errors' direction under the Eigen protocol's own scaling and clamping, by hand
    from dipe.evaluate.eigen import median_ratio, resize_prediction, scale_and_clamp, valid_mask

    ratios = []
    for sample in eval_samples(cfg, "eigen"):
        pred = predict_depths(loaded.depth, [sample.image], loaded.height, loaded.width)[0]
        mask = valid_mask(sample.depth_gt, 1e-3, 80.0, True)
        gt_v = sample.depth_gt[mask].astype(np.float64)
        pred_v = resize_prediction(pred, sample.depth_gt.shape)[mask].astype(np.float64)
        pred_v = scale_and_clamp(pred_v, median_ratio(gt_v, pred_v), 1e-3, 80.0)
        ratios.append(np.log(pred_v / gt_v))
    ratios = np.concatenate(ratios)
    assert on_disk["bias"]["median_log_ratio"] == pytest.approx(np.median(ratios), abs=1e-5)
    assert on_disk["bias"]["pixels"] == ratios.size == on_disk["num_pixels"]

    regions = evaluate(cfg, "regions", progress=False, loaded=loaded)
    assert list(regions["regions"]) == list(KITTI_REGIONS)
    r = regions["regions"]
    assert r["background"]["amount"] + r["dynamic"]["amount"] == regions["total_pixels"]
    assert sum(r[k]["amount"] for k in ("similar", "dissimilar", "slow", "pedestrian", "cyclist")) \
        == r["dynamic"]["amount"]
    assert r["background"]["percent"] + r["dynamic"]["percent"] == pytest.approx(100.0)
    assert regions["total_pixels"] == on_disk["num_pixels"]  # the Eigen mask, split by region
    assert regions["scale_from"] == "background"


def test_stereo_and_depth_models_are_not_scaled(world, out):
    for variant in ("monodepth2_s", "dorn"):
        cfg = _cfg(variant, world, out, "evaluate.bootstrap_samples=0")
        _checkpoint(cfg)
        result = evaluate(cfg, "eigen", progress=False)
        assert result["ratios"] is None and result["scaling"].startswith("none")
        assert "intervals" not in result
        assert np.isfinite(list(result["metrics"].values())).all()
        assert result["depth_scale_factor"] == (5.4 if variant == "monodepth2_s" else 1.0)


def test_predict_gives_the_depth_the_evaluator_scores(world, out):
    """What `python -m dipe predict` calls metric depth is the evaluator's: on each test frame the
    median ratio of the predictor's depth to the ground truth equals that of the depth the Eigen
    protocol scores (the network's depth x the stereo factor 5.4, no median scaling), for the
    stereo and the depth-supervised models."""
    from dipe.evaluate.eigen import depth_scale_factor, resize_prediction, valid_mask
    from dipe.evaluate.predict import load_variant, predict_depths
    from dipe.predict import load_predictor

    for variant in ("monodepth2_s", "dorn"):
        cfg = _cfg(variant, world, out, "evaluate.bootstrap_samples=0")
        path = _checkpoint(cfg)
        predictor = load_predictor(path, device="cpu")
        assert predictor.scale == "metric"
        factor = depth_scale_factor(cfg.method.supervision, cfg.method.stereo_baseline)
        assert predictor.depth_factor == factor == (5.4 if variant == "monodepth2_s" else 1.0)
        loaded = load_variant(cfg)
        for sample in list(eval_samples(cfg, "eigen"))[:2]:
            mask = valid_mask(sample.depth_gt, 1e-3, 80.0, True)
            gt = sample.depth_gt[mask]
            scored = resize_prediction(predict_depths(loaded.depth, [sample.image], loaded.height,
                                                      loaded.width)[0], sample.depth_gt.shape) * factor
            given = predictor.depth([sample.image])[0]
            assert np.median(given[mask] / gt) == pytest.approx(np.median(scored[mask] / gt), rel=1e-4)


def test_stereo_depth_is_multiplied_by_5_4_before_the_clamp(world, out):
    """Monodepth2's evaluate_depth.py: stereo predictions x STEREO_SCALE_FACTOR = 5.4, no median
    scaling; recomputed here from the same predictions times 5.4 through the bare protocol, and
    the metric-baseline option leaves them unscaled."""
    from dipe.evaluate.predict import load_variant, predict_depths
    cfg = _cfg("monodepth2_s", world, out, "evaluate.bootstrap_samples=0")
    _checkpoint(cfg)
    result = evaluate(cfg, "eigen", progress=False, write=False)
    loaded = load_variant(cfg)
    manual, unscaled = EigenProtocol(scaling="none"), EigenProtocol(scaling="none")
    for sample in eval_samples(cfg, "eigen"):
        pred = predict_depths(loaded.depth, [sample.image], loaded.height, loaded.width)[0]
        manual.add(sample.depth_gt, pred * 5.4, sample.name)
        unscaled.add(sample.depth_gt, pred, sample.name)
    assert manual.summary()["metrics"] == pytest.approx(result["metrics"], rel=1e-5)
    metric = evaluate(_cfg("monodepth2_s", world, out, "evaluate.bootstrap_samples=0",
                           "method.stereo_baseline=metric"), "eigen", progress=False, write=False)
    assert metric["depth_scale_factor"] == 1.0
    assert unscaled.summary()["metrics"] == pytest.approx(metric["metrics"], rel=1e-5)


def test_benchmark_cityscapes_and_odometry(world, out):
    cfg = _cfg("benchmark_dipe", world, out)
    _checkpoint(cfg)
    bench = evaluate(cfg, "benchmark", progress=False)
    assert set(bench["metrics"]) == {"silog", "sq_rel", "abs_rel", "irmse"}
    assert bench["scale_images"] == min(cfg.evaluate.benchmark_scale_images, bench["num_images"])
    assert bench["scale"] > 0

    cfg = _cfg("cs_dipe", world, out)
    _checkpoint(cfg)
    cs = evaluate(cfg, "cityscapes", progress=False)
    assert set(cs["regions"]) == {"background", "objects"}
    assert cs["regions"]["background"]["amount"] + cs["regions"]["objects"]["amount"] \
        == cs["total_pixels"]
    assert cs["object_label_ids"] == list(range(24, 33)) and "code" in cs["object_label_ids_from"]

    cfg = _cfg("odom_dipe_3", world, out)
    _checkpoint(cfg)
    odom = evaluate(cfg, "odometry", progress=False)
    frames = cfg.synthetic.odometry.frames_per_sequence
    for seq in ("09", "10"):
        s = odom["sequences"][seq]
        assert s["num_snippets"] == frames - 5  # the authors' range(N - 5)
        assert s["ate_mean"] >= 0 and s["ate_std"] >= 0 and 0 <= s["re_mean"] <= np.pi
    assert _read(cfg, "odometry")["sequences"]["09"]["ate_mean"] == pytest.approx(
        odom["sequences"]["09"]["ate_mean"])


def test_odometry_needs_a_pose_network(world, out):
    cfg = _cfg("dorn", world, out)
    _checkpoint(cfg)
    with pytest.raises(ValueError, match="no pose network"):
        evaluate(cfg, "odometry", progress=False, write=False)


def test_cli_writes_each_protocol_and_selects_the_checkpoint(world, out, capsys):
    from dipe.cli import main

    cfg = _cfg("baseline2", world, out)
    _checkpoint(cfg, epoch=2, kind="last")
    sets = [f"data.root={world}", f"paths.runs={out / 'runs'}", f"paths.results={out / 'results'}",
            *TINY_NET, "evaluate.checkpoint=last", "evaluate.bootstrap_samples=10",
            "evaluate.flip_post_process=true"]
    argv = ["evaluate", "--params", str(PARAMS), "--profile", "smoke", "--variant", "baseline2",
            "--protocol", "eigen", "regions", "--quiet", *[x for s in sets for x in ("--set", s)]]
    assert main(argv) == 0
    printed = capsys.readouterr().out
    assert "eigen / baseline2: abs_rel" in printed and "regions / baseline2: background" in printed
    for protocol in ("eigen", "regions"):
        data = _read(cfg, protocol)
        assert data["checkpoint"]["kind"] == "last" and data["checkpoint"]["epoch"] == 2
        assert data["flip_post_process"] is True
    # no best.pt: selecting it names the missing file (the default is last.pt)
    argv = ["evaluate", "--params", str(PARAMS), "--profile", "smoke", "--variant", "baseline2",
            "--protocol", "eigen", *[x for s in sets[:3 + len(TINY_NET)] for x in ("--set", s)],
            "--set", "evaluate.checkpoint=best"]
    assert main(argv) == 2
    assert "best.pt" in capsys.readouterr().err


def test_cli_evaluates_with_the_trainings_thread_count(world, out, monkeypatch):
    """``train.cpu_threads`` fixes the evaluation's intra-op threads too (the numbers then do not
    depend on the cores a stage may use); unset, the process's own count stays."""
    import dipe.evaluate.run as run_module
    from dipe.cli import main

    cfg = _cfg("baseline2", world, out)
    _checkpoint(cfg, epoch=1, kind="last")
    seen = []
    real_evaluate = run_module.evaluate

    def spy(*args, **kwargs):
        seen.append(torch.get_num_threads())
        return real_evaluate(*args, **kwargs)

    monkeypatch.setattr(run_module, "evaluate", spy)
    sets = [f"data.root={world}", f"paths.runs={out / 'runs'}", f"paths.results={out / 'results'}",
            *TINY_NET, "evaluate.bootstrap_samples=10"]
    argv = ["evaluate", "--params", str(PARAMS), "--profile", "smoke", "--variant", "baseline2",
            "--protocol", "eigen", "--quiet", *[x for s in sets for x in ("--set", s)]]
    before = torch.get_num_threads()
    try:
        torch.set_num_threads(2)
        assert main([*argv, "--set", "train.cpu_threads=1"]) == 0
        torch.set_num_threads(2)
        assert main([*argv, "--set", "train.cpu_threads=null"]) == 0
    finally:
        torch.set_num_threads(before)
    assert seen == [1, 2]
