"""Write the pipeline notebooks (stored without outputs). Run: python tools/make_notebooks.py

Notebooks narrate and plot; every computation is a call into `dipe`. Each has a `parameters`
cell whose defaults are the smoke run (what `pytest --nbval-lax` executes); DVC runs them through
papermill with the pipeline's parameters.
"""

from pathlib import Path

import nbformat
from nbformat.v4 import new_code_cell, new_markdown_cell, new_notebook

HERE = Path(__file__).resolve().parents[1] / "notebooks"

SETUP = '''\
from pathlib import Path
import json, tempfile

import matplotlib
matplotlib.use("Agg")
import matplotlib.pyplot as plt

from dipe.config import find_repo_root, load_config

ROOT = find_repo_root()
RESULTS = Path(results_dir) if results_dir else Path(tempfile.mkdtemp(prefix="dipe-smoke-"))
cfg = load_config("dipe", profile, params_path=ROOT / "params.yaml")
print(f"profile {cfg.profile}: data in {cfg.data_path('kitti_raw').parent}, results in {RESULTS}")'''


def data_prep() -> nbformat.NotebookNode:
    nb = new_notebook()
    nb.cells = [
        new_markdown_cell(
            "# Stage 1 — data preparation\n\n"
            "For a synthetic profile this generates the embedded driving world in the real "
            "datasets' on-disk formats (KITTI raw, KITTI depth benchmark, KITTI odometry, "
            "Cityscapes, the motion-pattern labels and the split lists); for the `paper` profile "
            "it checks that the real datasets are where `params.yaml` says. Then it exports the "
            "Eigen test ground truth (velodyne → depth maps) and shows what the data look like."),
        new_code_cell('profile = "smoke"      # smoke | mini | paper\nresults_dir = None     # None: a temporary folder (smoke runs write nothing into the repo)',
                      metadata={"tags": ["parameters"]}),
        new_code_cell(SETUP),
        new_markdown_cell("## The world (or the real data)\n\n"
                          "Generation is skipped when the folder already holds a complete world "
                          "for the same settings (a manifest records their hash)."),
        new_code_cell('''\
from dipe.data.inventory import check_datasets

if cfg.data.synthetic:
    from dipe.synthetic import generate
    world = generate(cfg.synthetic, cfg.data, ROOT / cfg.data.root, progress=False)
    manifest = world.manifest
    print(("up to date: " if world.skipped else "generated: ")
          + f"{manifest['files']} files, {manifest['bytes'] / 1e6:.1f} MB")
else:
    manifest = None
summary = check_datasets(cfg)
for name, count in summary.items():
    print(f"{name:>28}: {count}")'''),
        new_markdown_cell("## Eigen test ground truth\n\n"
                          "Velodyne scans projected through velodyne → camera → rectified camera "
                          "2, nearest point per pixel, as the Eigen protocol evaluates."),
        new_code_cell('''\
from dipe.data import export_eigen_gt
gt_path = export_eigen_gt(cfg)
print(gt_path)'''),
        new_markdown_cell("## What the data look like\n\n"
                          "The first Eigen test samples as the evaluation sees them (image, velodyne ground "
                          "truth, motion-pattern labels), then, for the synthetic world, its exact "
                          "dense depth and labels "
                          "(0 background, 1 similar, 2 dissimilar, 3 slow, 4 pedestrian, 5 cyclist)."),
        new_code_cell('''\
from IPython.display import Image, display
from dipe.data.inventory import eval_contact_sheet
sheet = eval_contact_sheet(cfg, RESULTS / "figures" / "data_contact_sheet.png")
display(Image(filename=str(sheet)))
if cfg.data.synthetic:  # the world's own truth: dense depth and labels of every pixel
    from dipe.synthetic.preview import contact_sheet
    world_sheet = contact_sheet(ROOT / cfg.data.root, RESULTS / "figures" / "synthetic_contact_sheet.png")
    display(Image(filename=str(world_sheet)))'''),
        new_markdown_cell("## Motion patterns in the test set\n\n"
                          "The share of evaluated pixels per motion pattern (the paper's KITTI "
                          "labels: 96.29 % background, 3.71 % dynamic)."),
        new_code_cell('''\
from dipe.io import atomic_write_json
from dipe.data.inventory import motion_pattern_shares
shares = motion_pattern_shares(cfg)
print(json.dumps(shares, indent=1))
record = {"profile": cfg.profile, "datasets": summary, "eigen_test_motion_patterns": shares}
atomic_write_json(RESULTS / "metrics" / "data" / f"{cfg.profile}.json", record)
# the stamp later stages depend on: absent in a fresh clone, so `dvc repro` prepares the data
atomic_write_json(ROOT / "data" / "prepared" / f"{cfg.profile}.json",
                  dict(record, world=manifest and manifest["settings_hash"]))'''),
    ]
    return nb


NOTEBOOKS = {"01_data_prep.ipynb": data_prep}

if __name__ == "__main__":
    HERE.mkdir(exist_ok=True)
    for name, build in NOTEBOOKS.items():
        nb = build()
        nb.metadata["kernelspec"] = {"name": "python3", "display_name": "Python 3", "language": "python"}
        nbformat.write(nb, HERE / name)
        print(HERE / name)
