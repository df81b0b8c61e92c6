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
# # Stage 2 — DiPE and the reference methods (Tables I and II)
#
# DiPE and our re-implementations of the reference rows (Monodepth2-M, Monodepth2-S, a
# DORN-style ordinal regression) are trained by the `train@<variant>` stages and evaluated on
# the Eigen split (Table I) and on the KITTI depth benchmark split (Table II) by the
# `eval_eigen@<variant>` / `eval_benchmark@<variant>` stages. This notebook shows their
# validation curves, the two tables (ours beside the paper's), and Fig. 4-style depth maps.

# %% tags=["parameters"]
profile = "smoke"      # smoke | mini | paper
results_dir = None     # None: a temporary folder (smoke runs write nothing into the repo)

# %%
import dipe  # first: it holds the CPU kernels to AVX2 (dipe.kernels) before numpy loads
import matplotlib

matplotlib.use("Agg")
from dipe.report import findings
from dipe.report.notebook import show_curves, show_grid, show_tables, show_variants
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

show_markdown(claims_section(stage.metrics_root / "tables" / "claims.csv", ['table3.outlier', 'table4.stereo_vs_mono']))

# %% [markdown]
# ## Validation curves
# Abs rel on the fixed validation subset, logged by the trainer (dvclive) at step 0 and after
# every epoch; the last checkpoint is evaluated (`evaluate.checkpoint: last`, as the authors and
# Monodepth2 evaluate the final weights).

# %%
show_curves(stage, ["I", "II"])

# %% [markdown]
# ## Tables I and II

# %%
tables = show_tables(stage, ["I", "II"])

# %% [markdown]
# Every other variant evaluated under this protocol, if any (a new variant in `params.yaml`
# appears here beside the base row, with its overrides):

# %%
variants = show_variants(stage, "benchmark")

# %% [markdown]
# ## What the numbers show
# Computed from the tables above (lower abs rel is better).

# %%
for sentence in [
    findings.compare_rows(tables["I"], "dipe", "monodepth2_m"),
    findings.compare_rows(tables["I"], "dipe", "monodepth2_s"),
    findings.best_row(tables["I"]),
    findings.compare_rows(tables["II"], "benchmark_dipe", "benchmark_monodepth2", "silog", decimals=2),
]:
    print(sentence)

# %% [markdown]
# ## Qualitative results (as the paper's Fig. 4)
# The first Eigen test images: input, ground truth (velodyne, spread for visibility), and the
# depth of Baseline II, Monodepth2-M and DiPE as normalised disparity.

# %%
show_grid(stage, ["baseline2", "monodepth2_m", "dipe"], "fig4_qualitative_eigen.png")
