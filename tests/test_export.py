"""``python -m dipe export`` and ``predict --model``: the exported files give the eager networks'
depth and poses on real frames (onnxruntime for ONNX, torch.jit for TorchScript), at other batch
sizes than they were exported with; the JSON says what goes in and comes out; prediction from an
exported model loads no training code; bad input is named."""

from __future__ import annotations

import hashlib
import json
import os
import shutil
import subprocess
import sys
from pathlib import Path

import numpy as np
import pytest
import torch

from dipe.config import load_config, to_dict
from dipe.data.images import read_rgb
from dipe.io import atomic_torch_save
from dipe.nets import build_models, save_authors_checkpoint
from tests.test_predict import NET, PARAMS, REPO, smoke_frames  # noqa: F401 (a fixture)

RTOL = 1e-4  # dipe.export.check's depth tolerance, the figure the JSON states


def mono_checkpoint(folder: Path, seed: int = 0):
    """A randomly initialised DiPE (depth and pose networks) saved as this project's checkpoint."""
    torch.manual_seed(seed)
    cfg = load_config("dipe", "smoke", NET, params_path=PARAMS)
    models = build_models(cfg.method, weights="scratch")
    models.depth.eval()
    models.pose.eval()
    ckpt = {"epoch": 1, "step": 2, "depth": models.depth.state_dict(), "pose": models.pose.state_dict(),
            "config": to_dict(cfg)}
    return atomic_torch_save(ckpt, folder / "runs" / "dipe" / "checkpoints" / "last.pt"), models


@pytest.fixture(scope="module")
def exported(tmp_path_factory, smoke_frames):
    """Both networks of a mono checkpoint exported in both formats, checked on real smoke frames."""
    from dipe.cli import main as cli_main

    root = tmp_path_factory.mktemp("export")
    path, models = mono_checkpoint(root)
    assert cli_main(["export", "--checkpoint", str(path), "--format", "both", "--out", str(root / "out"),
                     "--check-inputs", str(smoke_frames[0].parent), "--quiet"]) == 0
    return root / "out", path, models


def real_batch(smoke_frames) -> np.ndarray:
    """The smoke frames (80x256 KITTI-like drive frames) at the network size: (3,3,64,128)."""
    from dipe.predict.model import prepare_batch

    return prepare_batch([read_rgb(f) for f in smoke_frames], 64, 128).numpy()


def rel_diff(a: np.ndarray, b: np.ndarray) -> float:
    return float(np.max(np.abs(a.astype(np.float64) - b) / np.abs(b)))


@pytest.mark.parametrize("suffix", [".onnx", ".pt"])
def test_exported_depth_and_poses_match_the_eager_networks_on_real_frames(exported, smoke_frames, suffix):
    from dipe import geometry
    from dipe.predict.exported import ExportedModel

    out, _, models = exported
    batch = real_batch(smoke_frames)  # batch 3: exported with 2, checked at 1 and 4
    depth = ExportedModel(out / f"depth{suffix}", device="cpu").run(batch)[0]
    with torch.no_grad():
        eager = models.depth.predict_depth(torch.from_numpy(batch)).numpy()
    assert depth.shape == (3, 1, 64, 128)
    print(f"depth{suffix}: max relative difference from eager {rel_diff(depth, eager):.2e}")
    assert rel_diff(depth, eager) < RTOL
    pairs = np.stack([batch[0:2].reshape(6, 64, 128), batch[1:3].reshape(6, 64, 128)])
    axisangle, translation, transform = ExportedModel(out / f"pose{suffix}", device="cpu").run(pairs)
    with torch.no_grad():
        a, t = models.pose(torch.from_numpy(pairs))
        matrix = geometry.pose_to_matrix(a, t)
    assert transform.shape == (2, 1, 4, 4)
    for got, want in ((axisangle, a), (translation, t), (transform, matrix)):
        np.testing.assert_allclose(got, want.numpy(), rtol=1e-4, atol=1e-6)
    meta = json.loads((out / f"depth{suffix}.json").read_text())
    assert meta["check"]["passed"] and meta["check"]["batch_sizes"] == [1, 4]
    assert meta["check"]["inputs"] == "4 frames: " + ", ".join(f.name for f in sorted(smoke_frames[0].parent.iterdir())[:4])
    assert meta["check"]["max_rel_diff"] < RTOL


def test_the_json_states_input_normalisation_units_and_hashes(exported):
    import onnx

    out, path, _ = exported
    meta = json.loads((out / "depth.onnx.json").read_text())
    assert meta["input"]["shape"] == ["batch", 3, 64, 128] and meta["input"]["range"] == [0.0, 1.0]
    assert meta["input"]["normalisation"] == {"inside_model": True, "mean": 0.45, "std": 0.225,
                                              "note": meta["input"]["normalisation"]["note"]}
    output = meta["outputs"][0]
    assert (output["scale"], output["min_depth"], output["max_depth"], output["depth_factor"]) == ("relative", 0.1, 100.0, 1.0)
    assert meta["checkpoint"]["sha256"] == hashlib.sha256(path.read_bytes()).hexdigest()
    assert meta["checkpoint"]["variant"] == "dipe" and meta["training_size"] == {"height": 64, "width": 128}
    assert meta["sha256"] == hashlib.sha256((out / "depth.onnx").read_bytes()).hexdigest()
    model = onnx.load(str(out / "depth.onnx"))
    assert meta["exporter"]["opset"] == 18
    assert [o.version for o in model.opset_import if o.domain in ("", "ai.onnx")] == [18]
    assert model.graph.input[0].type.tensor_type.shape.dim[0].dim_param == "batch"  # dynamic batch
    pose = json.loads((out / "pose.pt.json").read_text())
    assert pose["input"]["shape"] == ["batch", 6, 64, 128] and pose["input"]["pose_input"] == "pairs"
    assert [o["name"] for o in pose["outputs"]] == ["axisangle", "translation", "transform"]


def test_predict_with_an_exported_model_loads_no_training_code(exported, smoke_frames, tmp_path):
    """``predict --model depth.onnx`` in a fresh process: the depth of the checkpoint's predictor
    at the image's own size, with none of nets / config / train / geometry imported."""
    from dipe.predict import load_predictor

    out, path, _ = exported
    script = ("import json, sys\nfrom dipe.cli import main\n"
              f"rc = main(['predict', '--model', {str(out / 'depth.onnx')!r}, {str(smoke_frames[0])!r}, "
              f"'--out', {str(tmp_path / 'pred')!r}, '--quiet', '--batch-size', '2'])\n"
              "print(json.dumps(sorted(m for m in sys.modules if m.startswith('dipe'))))\nsys.exit(rc)\n")
    proc = subprocess.run([sys.executable, "-c", script], cwd=REPO, capture_output=True, text=True,
                          env={**os.environ, "PYTHONPATH": str(REPO), "OMP_NUM_THREADS": "1"})
    assert proc.returncode == 0, proc.stderr
    modules = json.loads(proc.stdout.strip().splitlines()[-1])
    assert "dipe.predict.exported" in modules
    for part in ("dipe.nets", "dipe.config", "dipe.train", "dipe.geometry", "dipe.export", "dipe.evaluate"):
        assert not any(m == part or m.startswith(part + ".") for m in modules), part
    depth = np.load(tmp_path / "pred" / f"{smoke_frames[0].stem}_depth.npy")
    want = load_predictor(path, "cpu").depth([read_rgb(smoke_frames[0])])[0]
    assert depth.shape == (80, 256)
    assert rel_diff(depth, want) < RTOL
    meta = json.loads((tmp_path / "pred" / "predict.json").read_text())
    assert meta["format"] == "onnx" and meta["runtime"].startswith("onnxruntime")
    assert meta["checkpoint_sha256"] == hashlib.sha256(path.read_bytes()).hexdigest()
    # the library takes an export as its checkpoint too (TorchScript here)
    import dipe.predict

    (again,) = dipe.predict(read_rgb(smoke_frames[0]), out / "depth.pt", device="cpu")
    assert rel_diff(again, want) < RTOL


def test_an_authors_stereo_model_exports_metric_depth_at_a_given_size(exported, tmp_path):
    from dipe.cli import main as cli_main
    from dipe.predict.exported import ExportedModel

    _, _, models = exported
    folder = save_authors_checkpoint(type(models)(depth=models.depth), tmp_path / "authors", 64, 128, use_stereo=True)
    assert cli_main(["export", "--checkpoint", str(folder), "--format", "torchscript", "--networks", "depth",
                     "--height", "96", "--width", "160", "--out", str(tmp_path / "out"), "--quiet"]) == 0
    assert not (tmp_path / "out" / "pose.pt").exists()
    meta = json.loads((tmp_path / "out" / "depth.pt.json").read_text())
    output = meta["outputs"][0]
    assert output["scale"] == "metric" and output["units"] == "metres" and output["depth_factor"] == 5.4
    assert output["min_depth"] == pytest.approx(0.54) and output["max_depth"] == pytest.approx(540.0)
    assert meta["export_size"] == {"height": 96, "width": 160} and meta["training_size"] == {"height": 64, "width": 128}
    assert set(meta["checkpoint"]["files"]) == {"encoder.pth", "depth.pth"}
    assert meta["checkpoint"]["files"]["depth.pth"] == hashlib.sha256((folder / "depth.pth").read_bytes()).hexdigest()
    x = np.random.default_rng(0).random((2, 3, 96, 160), dtype=np.float32)
    with torch.no_grad():
        eager = 5.4 * models.depth.predict_depth(torch.from_numpy(x)).numpy()
    assert rel_diff(ExportedModel(tmp_path / "out" / "depth.pt").run(x)[0], eager) < RTOL
    # an authors' monocular folder with its pose network: the pose alone
    mono = save_authors_checkpoint(models, tmp_path / "mono", 64, 128, use_stereo=False)
    assert cli_main(["export", "--checkpoint", str(mono), "--format", "torchscript", "--networks", "pose",
                     "--out", str(tmp_path / "pose"), "--quiet"]) == 0
    assert not (tmp_path / "pose" / "depth.pt").exists()
    meta = json.loads((tmp_path / "pose" / "pose.pt.json").read_text())
    assert meta["input"]["pose_input"] == "pairs" and meta["input"]["frame_ids"] is None
    pairs = np.random.default_rng(1).random((3, 6, 64, 128), dtype=np.float32)
    with torch.no_grad():
        axisangle, translation = models.pose(torch.from_numpy(pairs))
    got = ExportedModel(tmp_path / "pose" / "pose.pt").run(pairs)
    np.testing.assert_allclose(got[0], axisangle.numpy(), rtol=1e-4, atol=1e-6)
    np.testing.assert_allclose(got[1], translation.numpy(), rtol=1e-4, atol=1e-6)


def test_bad_sizes_missing_or_foreign_json_and_wrong_networks_are_named(exported, tmp_path, capsys):
    from dipe.cli import main as cli_main

    out, path, models = exported
    assert cli_main(["export", "--checkpoint", str(path), "--format", "onnx", "--height", "100",
                     "--out", str(tmp_path / "x")]) == 2
    assert "--height 100: the network input size must be a multiple of 32" in capsys.readouterr().err
    stereo = save_authors_checkpoint(type(models)(depth=models.depth), tmp_path / "stereo", 64, 128, True)
    assert cli_main(["export", "--checkpoint", str(stereo), "--format", "onnx", "--networks", "pose",
                     "--out", str(tmp_path / "x")]) == 2
    assert "has no pose network" in capsys.readouterr().err
    lone = tmp_path / "lone"
    lone.mkdir()
    shutil.copy(out / "depth.onnx", lone / "depth.onnx")
    args = ["--out", str(tmp_path / "p"), "--quiet", str(REPO / "params.yaml")]
    assert cli_main(["predict", "--model", str(lone / "depth.onnx"), *args]) == 2
    assert "depth.onnx.json: missing" in capsys.readouterr().err
    shutil.copy(out / "depth.pt.json", lone / "depth.onnx.json")  # another export's JSON
    assert cli_main(["predict", "--model", str(lone / "depth.onnx"), *args]) == 2
    assert "format = 'torchscript', but depth.onnx is onnx" in capsys.readouterr().err
    meta = json.loads((out / "depth.onnx.json").read_text())
    (lone / "depth.onnx.json").write_text(json.dumps({**meta, "sha256": "0" * 64}))
    assert cli_main(["predict", "--model", str(lone / "depth.onnx"), *args]) == 2
    assert "this JSON describes another export" in capsys.readouterr().err
    assert cli_main(["predict", "--model", str(out / "pose.onnx"), *args]) == 2
    assert "network = 'pose'" in capsys.readouterr().err
    assert cli_main(["predict", "--model", str(out / "depth.onnx"), "--height", "64", *args]) == 2
    assert "fixed input size" in capsys.readouterr().err


def test_the_check_fails_on_a_changed_computation():
    """The comparison the export's JSON records flags what is not float noise."""
    from dipe.export.check import compare

    rng = np.random.default_rng(0)
    depth = rng.uniform(1.0, 50.0, (2, 1, 8, 8)).astype(np.float32)
    noise = depth * (1 + rng.uniform(-1e-6, 1e-6, depth.shape)).astype(np.float32)
    assert compare([depth], [noise], "sigmoid")["passed"]
    off = depth.copy()
    off[0, 0, 3, 3] *= 1.01
    result = compare([depth], [off], "sigmoid")
    assert not result["passed"] and result["max_rel_diff"] == pytest.approx(0.01, rel=1e-3)
    assert compare([depth], [off], "ordinal")["passed"] is False  # 1 of 128 pixels > 0.1 %
    assert compare([depth], [depth[:1]], "sigmoid")["passed"] is False  # a lost batch dimension
    pose = rng.normal(0, 0.01, (2, 1, 3)).astype(np.float32)
    assert compare([pose], [pose + 1e-8], "pose")["passed"]
    assert not compare([pose], [pose + 1e-4], "pose")["passed"]


def test_the_deploy_docs_example_runs_with_neither_dipe_nor_torch(exported, smoke_frames, tmp_path):
    """docs/deploy.md's onnxruntime example, in a process where ``import dipe`` and ``import torch``
    fail, gives the eager network's depth of a real frame."""
    from dipe.predict.model import prepare_batch

    out, _, models = exported
    text = (REPO / "docs" / "deploy.md").read_text()
    example = text.split("```python deploy-example\n", 1)[1].split("```", 1)[0]
    (tmp_path / "example.py").write_text(example)
    runner = ("import sys\nsys.modules['dipe'] = None\nsys.modules['torch'] = None\n"
              "sys.argv = sys.argv[1:]\nexec(compile(open(sys.argv[0]).read(), sys.argv[0], 'exec'))\n")
    proc = subprocess.run([sys.executable, "-c", runner, str(tmp_path / "example.py"), str(out / "depth.onnx"),
                           str(smoke_frames[1]), str(tmp_path / "depth.npy")], cwd=tmp_path,
                          capture_output=True, text=True, env={**os.environ, "PYTHONPATH": ""})
    assert proc.returncode == 0, proc.stderr
    with torch.no_grad():
        eager = models.depth.predict_depth(prepare_batch([read_rgb(smoke_frames[1])], 64, 128))[0, 0].numpy()
    assert rel_diff(np.load(tmp_path / "depth.npy"), eager) < RTOL
