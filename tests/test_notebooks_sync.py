"""The notebooks' .py (jupytext percent, the source) and .ipynb (what papermill runs and DVC
hashes) are in sync, and regenerating an unchanged notebook changes no byte (stable cell ids)."""

from __future__ import annotations

import importlib.util
import json
import shutil
from pathlib import Path

import pytest

pytest.importorskip("jupytext")
REPO = Path(__file__).resolve().parents[1]
STAGES = ["01_data_prep", "02_train_baselines", "03_ablations", "04_motion_patterns",
          "05_odometry", "06_cityscapes", "07_study"]


def _tool():
    spec = importlib.util.spec_from_file_location("sync_notebooks", REPO / "tools" / "sync_notebooks.py")
    module = importlib.util.module_from_spec(spec)
    spec.loader.exec_module(module)
    return module


def test_every_stage_has_a_pair():
    for stage in STAGES:
        assert (REPO / "notebooks" / f"{stage}.py").is_file(), stage
        assert (REPO / "notebooks" / f"{stage}.ipynb").is_file(), stage


def test_pairs_are_in_sync():
    assert _tool().out_of_sync() == []


def test_stored_notebooks_have_no_outputs_stable_ids_and_a_parameters_cell():
    for stage in STAGES:
        nb = json.loads((REPO / "notebooks" / f"{stage}.ipynb").read_text())
        ids = [cell["id"] for cell in nb["cells"]]
        assert ids == [f"{stage}-{i:02d}" for i in range(len(ids))]
        code = [c for c in nb["cells"] if c["cell_type"] == "code"]
        assert all(c["outputs"] == [] and c["execution_count"] is None for c in code)
        params = [c for c in code if "parameters" in c["metadata"].get("tags", [])]
        # the study's notebook reads its own pipeline's results, under no profile
        expected = 'results_dir = None' if stage == "07_study" else 'profile = "smoke"'
        assert len(params) == 1 and expected in "".join(params[0]["source"])


def test_regeneration_is_byte_identical_and_an_edit_is_caught(tmp_path):
    tool = _tool()
    for name in ("03_ablations.py", "03_ablations.ipynb"):
        shutil.copy(REPO / "notebooks" / name, tmp_path / name)
    source = tmp_path / "03_ablations.py"
    assert tool.notebook_text(source) == (tmp_path / "03_ablations.ipynb").read_text()
    assert tool.out_of_sync(tmp_path) == []
    source.write_text(source.read_text().replace("## Table III and the f-sweep", "## Edited"))
    problems = tool.out_of_sync(tmp_path)
    assert len(problems) == 1 and "03_ablations.ipynb: differs from 03_ablations.py" in problems[0]
    (tmp_path / "orphan.ipynb").write_text("{}")
    assert any("orphan.ipynb: no paired orphan.py" in p for p in tool.out_of_sync(tmp_path))
