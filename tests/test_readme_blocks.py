"""Every code block of the README runs as written: its Python, its `python -m dipe` commands (in
a folder holding what they name: a checkpoint at runs/mini/dipe, photo.jpg, frames/, drive.mp4)
and the own-data walk-through end to end on the smoke profile; its YAML is valid params.yaml
content. `./run.sh repro` and `./run.sh test` are the two commands this suite is and the end-to-end
smoke pipeline runs (tests/test_pipeline_e2e.py); they are checked to be run.sh's."""

from __future__ import annotations

import re
import shlex
import shutil
import subprocess
import sys
from pathlib import Path

import cv2
import numpy as np
import pytest
import yaml

REPO = Path(__file__).resolve().parents[1]
BLOCK = re.compile(r"^```(?P<lang>\w+)\n(?P<body>.*?)^```", re.S | re.M)
RUN_SH = {"./run.sh repro", "./run.sh test"}


def blocks() -> list[tuple[str, str]]:
    return [(m["lang"], m["body"]) for m in BLOCK.finditer((REPO / "README.md").read_text())]


def commands(body: str) -> list[str]:
    """A bash block's commands: continuation lines joined, comments dropped."""
    joined = re.sub(r"\\\n\s*", " ", body)
    return [line.split(" #", 1)[0].strip() for line in joined.splitlines()
            if line.strip() and not line.strip().startswith("#")]


@pytest.fixture(scope="module")
def sandbox(tmp_path_factory) -> Path:
    """A folder with params.yaml and what the README's commands name."""
    import torch

    from dipe.config import load_config, to_dict
    from dipe.data.folder import write_video
    from dipe.io import atomic_torch_save
    from dipe.nets import build_models

    root = tmp_path_factory.mktemp("readme")
    shutil.copy2(REPO / "params.yaml", root / "params.yaml")
    cfg = load_config("dipe", "mini", params_path=root / "params.yaml")
    torch.manual_seed(0)
    models = build_models(cfg.method)
    atomic_torch_save({"epoch": 1, "step": 1, "depth": models.depth.state_dict(), "pose": models.pose.state_dict(),
                       "config": to_dict(cfg)}, root / "runs" / "mini" / "dipe" / "checkpoints" / "last.pt")
    rng = np.random.default_rng(0)
    cv2.imwrite(str(root / "photo.jpg"), rng.integers(0, 256, (90, 160, 3), dtype=np.uint8))
    (root / "frames").mkdir()
    for i in range(2):
        cv2.imwrite(str(root / "frames" / f"{i:03d}.png"), rng.integers(0, 256, (60, 120, 3), dtype=np.uint8))
    write_video([rng.integers(0, 256, (48, 64, 3), dtype=np.uint8) for _ in range(4)], root / "drive.mp4", fps=4)
    return root


def _run(command: str, cwd: Path) -> subprocess.CompletedProcess:
    args = shlex.split(command)
    assert args[:3] == ["python", "-m", "dipe"], command
    return subprocess.run([sys.executable, *args[1:]], cwd=cwd, capture_output=True, text=True, timeout=600)


def test_the_readme_has_the_blocks_this_test_runs():
    langs = [lang for lang, _ in blocks()]
    assert langs.count("bash") >= 3 and "python" in langs and langs.count("yaml") >= 2


def test_the_two_commands_are_run_shs():
    first = commands(blocks()[0][1])
    assert set(first) == RUN_SH
    text = (REPO / "run.sh").read_text()
    assert "  repro) " in text and "  test)  " in text


def test_every_python_block_runs(sandbox):
    for lang, body in blocks():
        if lang == "python":
            proc = subprocess.run([sys.executable, "-c", body], cwd=sandbox, capture_output=True, text=True,
                                  timeout=600)
            assert proc.returncode == 0, body + proc.stderr[-3000:]
            assert "float32" in proc.stdout


def test_every_dipe_command_runs(sandbox):
    ran = 0
    for lang, body in blocks():
        if lang != "bash":
            continue
        for command in commands(body):
            if command in RUN_SH:
                continue
            proc = _run(command, sandbox)
            assert proc.returncode == 0, command + "\n" + proc.stdout[-2000:] + proc.stderr[-3000:]
            ran += 1
    assert ran >= 4  # the predict line and the walk-through's three
    assert (sandbox / "depth" / "predict.json").is_file()
    assert (sandbox / "results" / "figures" / "own_data_smoke.png").is_file()


def test_every_yaml_block_is_params_yaml_content(sandbox):
    from dipe.config import load_config

    for lang, body in blocks():
        if lang != "yaml":
            continue
        block = yaml.safe_load(body.replace("[..., ", "[").replace(", ...]", "]"))
        if "variants" in block:  # the ablation: a variant, trained and evaluated
            params = yaml.safe_load((REPO / "params.yaml").read_text())
            params["variants"].update(block["variants"])
            for name in block["variants"]:
                params["pipeline"]["train"].append(name)
                params["pipeline"]["evaluate"]["eigen"].append(name)
            path = sandbox / "ablation.yaml"
            path.write_text(yaml.safe_dump(params))
            for name in block["variants"]:
                assert load_config(name, "mini", params_path=path).method.outlier_upper == 1.0
        else:  # the own-data settings: a profile's data.folder, validated as params.yaml is
            params = yaml.safe_load((REPO / "params.yaml").read_text())
            params["profiles"]["smoke"]["data"]["folder"] = block["data"]["folder"]
            path = sandbox / "own.yaml"
            path.write_text(yaml.safe_dump(params))
            folder = load_config("own_folder", "smoke", params_path=path).data.folder
            assert folder.stride == 3 and len(folder.sequences) == 2
