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
# # Stage 3 — the ablations (Table III), the scale factor f and Fig. 3
#
# **What the paper claims.** DiPE makes two changes to a Monodepth2-style recipe, and Table III
# credits each with part of the gain on the Eigen split: *weighted multi-scale* (the loss of scale
# r weighted by f^r) and *outlier masking* (a pixel counts only while its photometric error lies
# within μ − lσ … μ + uσ of the sample's errors) each lower abs rel when added alone, and DiPE,
# with both, is the best row, (a) on Baseline I (no masks) and (b) on Baseline II (Monodepth2's
# masks). The paper chose f = 0.25 among 1.0, 0.5, 0.25 and 0.125 on the validation split (no
# numbers given; the f-sweep below reproduces it on the test split). Fig. 3 shows why the mask
# works: the photometric errors of occluded pixels and of objects moving against the camera sit in
# the upper tail of the distribution, beyond μ + 0.5σ.
#
# Below: the two tables (ours beside the paper's), every further variant evaluated on the Eigen
# split, Fig. 3, then what the numbers show, computed from them. How `mini` trains and why:
# `docs/mini.md`; the probes behind its recipe: `experiments/README.md`.

# %% tags=["parameters"]
profile = "smoke"      # smoke | mini | paper
results_dir = None     # None: a temporary folder (smoke runs write nothing into the repo)

# %%
import dipe  # first: it holds the CPU kernels to AVX2 (dipe.kernels) before numpy loads
import matplotlib

matplotlib.use("Agg")
from dipe.report import findings
from dipe.report.notebook import (show_curves, show_image, show_replicate_curves, show_tables,
                                  show_variants)
from dipe.report.stage import open_stage

stage = open_stage(profile, results_dir)
print(f"profile {stage.profile}: metrics from {stage.relative(stage.metrics_root)}, "
      f"writing to {stage.relative(stage.results)}")

# %% [markdown]
# The verdicts of the claims scorecard (`results/tables/claims.md`, `python -m dipe claims`) on
# this stage's claims:

# %%
from dipe.report.claims import claims_section
from dipe.report.notebook import show_markdown

show_markdown(claims_section(stage.metrics_root / "tables" / "claims.csv", ['table3.', 'efficiency.', 'mechanism.outlier_band']))

# %% [markdown]
# ## Table III and the f-sweep

# %%
tables = show_tables(stage, ["III", "f_sweep"])

# %% [markdown]
# ## Every other variant evaluated on the Eigen split
# Variants no row of the paper maps (a new ablation in `params.yaml`, the seed replicates), beside
# the base row, with their overrides.

# %%
variants = show_variants(stage, "eigen")

# %% [markdown]
# ## Fig. 3 — the photometric-error distribution during training
# One validation sample of the DiPE run before training, early and at the end, with the outlier
# bounds μ − σ and μ + 0.5σ.

# %%
from dipe.report.figures import load_snapshots, save_fig3

snapshots = load_snapshots(stage.run_dir("dipe"))
if snapshots:
    show_image(save_fig3(snapshots, stage.results))
    for snap in snapshots:
        print(f"{snap.label}: mu {snap.mu:.4f}, sigma {snap.sigma:.4f}, "
              f"kept between {snap.bounds[0]:.4f} and {snap.bounds[1]:.4f}")
else:
    print("no snapshots yet: train dipe under this profile first")

# %% [markdown]
# ## What the numbers show
# Each sentence is computed from the tables above: the two rows' abs rel, whether the other row's
# value lies inside the first one's 95 % interval, and, where both rows were trained with several
# seeds, whether the difference of their seed means exceeds the seed spread. A difference inside
# either is not a finding.

# %%
for sentence in [
    findings.compare_rows(tables["III"], "baseline1_dipe", "baseline1"),
    findings.compare_rows(tables["III"], "dipe", "baseline2"),
    findings.compare_rows(tables["III"], "dipe", "baseline2_weighted"),
    findings.compare_rows(tables["III"], "dipe", "baseline2_outlier"),
    findings.compare_rows(tables["III"], "dipe", "baseline2_fullres_outlier"),
    findings.best_row(tables["III"]),
    findings.best_row(tables["f_sweep"]),
]:
    print(sentence)

# %% [markdown]
# ## Validation curves
# Abs rel on the validation subset during training, for the rows above and any seed replicates
# `pipeline.seeds` trains. The default run trains each row once; the study
# (`results/notebooks/07_study.ipynb`) trains DiPE and its ablation at five paired seeds and
# measures the seed noise.

# %%
show_curves(stage, ["III"])
show_curves(stage, ["f_sweep"])
show_replicate_curves(stage)
