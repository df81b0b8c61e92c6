# ---
# jupyter:
#   jupytext:
#     formats: ipynb,py:percent
#   kernelspec:
#     display_name: Python 3
#     language: python
#     name: python3
# ---

# %% [markdown]
# # Stage 1 — data preparation
#
# For a synthetic profile this generates the embedded driving world in the real datasets' on-disk formats (KITTI raw, KITTI depth benchmark, KITTI odometry, Cityscapes, the motion-pattern labels and the split lists); for the `paper` profile it checks that the real datasets are where `params.yaml` says. Then it exports the Eigen test ground truth (velodyne → depth maps) and shows what the data look like.

# %% tags=["parameters"]
profile = "smoke"      # smoke | mini | paper
results_dir = None     # None: a temporary folder (smoke runs write nothing into the repo)

# %%
from pathlib import Path
import json, os, tempfile

import dipe  # first: it holds the CPU kernels to AVX2 (dipe.kernels) before numpy loads
import matplotlib
matplotlib.use("Agg")
import matplotlib.pyplot as plt

from dipe.config import find_repo_root, load_config

ROOT = find_repo_root()
RESULTS = Path(results_dir) if results_dir else Path(tempfile.mkdtemp(prefix="dipe-smoke-"))
cfg = load_config("dipe", profile, params_path=ROOT / "params.yaml")
print(f"profile {cfg.profile}: data in {os.path.relpath(cfg.data_path('kitti_raw').parent, ROOT)}, "
      f"results in {os.path.relpath(RESULTS, ROOT)}")

# %% [markdown]
# ## The world (or the real data)
#
# Generation is skipped when the folder already holds a complete world for the same settings (a manifest records their hash).

# %%
from dipe.data.inventory import check_datasets

if cfg.data.synthetic:
    from dipe.synthetic import generate
    world = generate(cfg.synthetic, cfg.data, ROOT / cfg.data.root, progress=False)
    manifest = world.manifest
    # the same line whether this run generated the world or found it complete (an executed
    # notebook must not depend on how the run began)
    print(f"world: {manifest['files']} files, {manifest['bytes'] / 1e6:.1f} MB, "
          f"content digest {manifest['content_sha256'][:12]}")
else:
    manifest = None
summary = check_datasets(cfg)
for name, count in summary.items():
    print(f"{name:>28}: {count}")

# %% [markdown]
# ## Eigen test ground truth
#
# Velodyne scans projected through velodyne → camera → rectified camera 2, nearest point per pixel, as the Eigen protocol evaluates.

# %%
from dipe.data import export_eigen_gt
gt_path = export_eigen_gt(cfg, progress=False)
print(os.path.relpath(gt_path, ROOT))

# %% [markdown]
# ## What the data look like
#
# The first Eigen test samples as the evaluation sees them (image, velodyne ground truth, motion-pattern labels), then, for the synthetic world, its exact dense depth and labels (0 background, 1 similar, 2 dissimilar, 3 slow, 4 pedestrian, 5 cyclist).

# %%
from dipe.data.inventory import eval_contact_sheet
from dipe.report.notebook import show_image
sheet = eval_contact_sheet(cfg, RESULTS / "figures" / "data_contact_sheet.png")
show_image(sheet)
if cfg.data.synthetic:  # the world's own truth: dense depth and labels of every pixel
    from dipe.synthetic.preview import contact_sheet
    world_sheet = contact_sheet(ROOT / cfg.data.root, RESULTS / "figures" / "synthetic_contact_sheet.png")
    show_image(world_sheet)

# %% [markdown]
# ## Motion patterns in the test set
#
# The share of evaluated pixels per motion pattern (the paper's KITTI labels: 96.29 % background, 3.71 % dynamic).

# %%
from dipe.io import atomic_write_json
from dipe.data.inventory import motion_pattern_shares
shares = motion_pattern_shares(cfg)
print(json.dumps(shares, indent=1))
record = {"profile": cfg.profile, "datasets": summary, "eigen_test_motion_patterns": shares}
atomic_write_json(RESULTS / "metrics" / "data" / f"{cfg.profile}.json", record)
# the stamp later stages depend on: absent in a fresh clone, so `dvc repro` prepares the data
# `world`: the digest of every file of the synthetic world, so dvc.lock proves a regenerated
# world the same byte for byte (and a change of the generator that writes the same files
# retrains nothing)
atomic_write_json(ROOT / "data" / "prepared" / f"{cfg.profile}.json",
                  dict(record, world=manifest and manifest["content_sha256"]));
