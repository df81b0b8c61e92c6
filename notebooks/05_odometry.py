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
# # Stage 5 — ego-motion (Table V)
#
# DiPE's pose network with 2, 3 and 5 input frames, trained on the odometry sequences 00-08 and
# evaluated on 09 and 10: absolute trajectory error of 5-frame snippets (first frame aligned, one
# scale per snippet), mean ± std over snippets, in metres.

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

show_markdown(claims_section(stage.metrics_root / "tables" / "claims.csv", ['table5.']))

# %% [markdown]
# ## Validation curves
# The odometry split has no depth ground truth: the trainer validates on the mean objective.

# %%
show_curves(stage, ["V"], metric="val/loss")

# %% [markdown]
# ## Table V

# %%
tables = show_tables(stage, ["V"])

# %% [markdown]
# Every other variant evaluated under this protocol, if any (a new variant in `params.yaml`
# appears here beside the base row, with its overrides):

# %%
variants = show_variants(stage, "odometry")

# %% [markdown]
# ## What the numbers show

# %%
for sequence in ["09", "10"]:
    key = f"{sequence}/ate_mean"
    print(findings.compare_rows(tables["V"], "odom_dipe_5", "odom_dipe_3", key))
    print(findings.compare_rows(tables["V"], "odom_dipe_3", "odom_dipe_2", key))
