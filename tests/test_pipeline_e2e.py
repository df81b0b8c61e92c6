"""End to end: `dvc repro` of the pipeline on the smoke profile, in a copy of the repository.

This is the user's main command (`./run.sh repro`) with the profile switched to `smoke`, so it
exercises dvc.yaml's templating, papermill, the notebooks and every stage's outputs."""

from __future__ import annotations

import json
import os
import shutil
import subprocess
import sys
from pathlib import Path

import pytest
import yaml

REPO = Path(__file__).resolve().parents[1]
pytestmark = pytest.mark.slow


def _tracked_files() -> list[str]:
    out = subprocess.run(["git", "ls-files", "-co", "--exclude-standard"], cwd=REPO,
                         capture_output=True, text=True, check=True).stdout
    return [line for line in out.splitlines() if line and (REPO / line).is_file()]


@pytest.fixture(scope="module")
def smoke_repo(tmp_path_factory) -> Path:
    root = tmp_path_factory.mktemp("repo")
    for name in _tracked_files():
        if name.startswith("results/"):
            continue  # the pipeline must produce its outputs itself
        (root / name).parent.mkdir(parents=True, exist_ok=True)
        shutil.copy2(REPO / name, root / name)
    params = yaml.safe_load((root / "params.yaml").read_text())
    params["profile"] = "smoke"
    (root / "params.yaml").write_text(yaml.safe_dump(params, sort_keys=False))
    git = ["git", "-c", "user.name=dipe-test", "-c", "user.email=test@dipe.invalid"]
    subprocess.run(["git", "init", "-q"], cwd=root, check=True)
    subprocess.run(["git", "add", "-A"], cwd=root, check=True)
    subprocess.run([*git, "commit", "-qm", "copy"], cwd=root, check=True)
    return root


def test_dvc_repro_smoke_profile(smoke_repo):
    env = dict(os.environ, PATH=f"{Path(sys.executable).parent}{os.pathsep}{os.environ['PATH']}")
    run = subprocess.run(["dvc", "repro", "--no-commit"], cwd=smoke_repo, env=env,
                         capture_output=True, text=True)
    assert run.returncode == 0, run.stdout[-3000:] + run.stderr[-3000:]
    summary = json.loads((smoke_repo / "results/metrics/data/smoke.json").read_text())
    assert summary["profile"] == "smoke"
    assert summary["datasets"]["kitti_eigen_zhou/train"] > 0
    assert summary["eigen_test_motion_patterns"]["dynamic"]["pixels"] > 0
    assert (smoke_repo / "results/figures/data_contact_sheet.png").stat().st_size > 10_000
    stamp = json.loads((smoke_repo / "data/prepared/smoke.json").read_text())
    assert stamp["datasets"] == summary["datasets"] and stamp["world"]
    executed = json.loads((smoke_repo / "results/notebooks/01_data_prep.ipynb").read_text())
    assert any(cell.get("outputs") for cell in executed["cells"] if cell["cell_type"] == "code")
    # a second repro has nothing to do
    again = subprocess.run(["dvc", "status"], cwd=smoke_repo, env=env, capture_output=True, text=True)
    assert "up to date" in again.stdout, again.stdout
