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
# # Stage 6 — Cityscapes (Table VI)
#
# Trained and tested on Cityscapes (frames 0, -2, +2; the bottom quarter with the ego hood
# cropped). Objects are the Cityscapes object classes (the labelIds the evaluation records, in
# the table's notes); background is every other pixel with ground truth.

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

show_markdown(claims_section(stage.metrics_root / "tables" / "claims.csv", ['table6.']))

# %% [markdown]
# ## Validation curves

# %%
show_curves(stage, ["VI"])

# %% [markdown]
# ## Table VI

# %%
tables = show_tables(stage, ["VI"])

# %% [markdown]
# Every other variant evaluated under this protocol, if any (a new variant in `params.yaml`
# appears here beside the base row, with its overrides):

# %%
variants = show_variants(stage, "cityscapes")

# %% [markdown]
# ## What the numbers show

# %%
for region in ["background", "objects"]:
    print(findings.compare_rows(tables["VI"], "cs_dipe", "cs_baseline2", region=region))
    print(findings.compare_rows(tables["VI"], "cs_dipe", "cs_dipe_no_outlier", region=region))
    print(findings.compare_rows(tables["VI"], "cs_dipe", "cs_monodepth2", region=region))

# %% [markdown]
# ## Qualitative results (as the paper's Fig. 7)

# %%
show_grid(stage, ["cs_baseline2", "cs_monodepth2", "cs_dipe"], "fig7_qualitative_cityscapes.png",
          protocol="cityscapes")
