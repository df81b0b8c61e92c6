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
# ## How much of what the networks see moves
#
# The paper's argument rests on the moving objects being few: in KITTI's Eigen test set they hold 3.2 % of all pixels (the authors' labels) and 3.71 % of the ground-truth pixels (Table IV). Each motion pattern's share per split (all pixels of the split's frames; the test's also of its ground-truth pixels, as Table IV counts them), × KITTI's in brackets; then how often each pattern is in a frame, how many of the vehicles are parked, and where the oncoming and crossing vehicles stand. On the real data only the test split has labels.

# %%
from dipe.evaluate.traffic import traffic_statistics
from dipe.io import atomic_write_json
from dipe.report.notebook import show_markdown
from dipe.report.traffic import KITTI_FACTOR, kitti_like, traffic_markdown, worst_factor
traffic = traffic_statistics(cfg)
show_markdown(traffic_markdown({cfg.profile: traffic}))
for split, ratios in traffic["ratio_to_kitti"].items():
    factor = worst_factor(ratios)
    print(f"{split}: every moving pattern within {factor:.2f}x of KITTI's share" if factor
          else f"{split}: a moving pattern is absent")
if "train" in traffic["splits"]:
    print(f"training and validation splits within {KITTI_FACTOR}x of KITTI's for every pattern:",
          kitti_like(traffic))
record = {"profile": cfg.profile, "datasets": summary, "traffic": traffic}
atomic_write_json(RESULTS / "metrics" / "data" / f"{cfg.profile}.json", record)
# the stamp later stages depend on: absent in a fresh clone, so `dvc repro` prepares the data
# `world`: the digest of every file of the synthetic world, so dvc.lock proves a regenerated
# world the same byte for byte (and a change of the generator that writes the same files
# retrains nothing)
atomic_write_json(ROOT / "data" / "prepared" / f"{cfg.profile}.json",
                  {"profile": cfg.profile, "datasets": summary,
                   "world": manifest and manifest["content_sha256"]});
