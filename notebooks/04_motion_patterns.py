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
# # Stage 4 — depth per motion pattern (Table IV) and the mechanism behind it
#
# The paper's claim: occluded and moving pixels have large photometric errors, an object moving
# toward the camera is pulled too near by them, and masking them as outliers makes the networks
# learn such objects better (Sec. III-A/B, Table IV). This stage tests it twice: on the world's
# truth, where no training noise enters (what the objective asks of each motion pattern and what
# each mask keeps), and on the trained rows (Table IV, with the direction of each region's errors).
# The default run trains each row once; the study (`results/notebooks/07_study.ipynb`) decides
# DiPE against its ablation over five paired seeds at four times this length, and the README's
# scorecard takes its verdicts where it scores a claim. This run's verdicts, from the claims
# scorecard (`results/tables/claims.md`):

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

# %%
from dipe.report.claims import claims_section
from dipe.report.notebook import show_image, show_markdown

show_markdown(claims_section(stage.metrics_root / "tables" / "claims.csv",
                             ["mechanism.", "bias.", "table4."]))

# %% [markdown]
# ## The mechanism, at the truth
#
# For every Eigen test frame (and frames of the training split) at the network's resolution:
# the true depth of each object instance scaled by s, the sources warped with the true
# ego-motion, the training's own photometric error (SSIM + L1, minimum over the sources). s* is
# the scale where an instance's mean error is lowest: 1 for a static surface, below 1 when the
# objective would pull the object nearer, above 1 when it would push it away. Then the masks'
# decisions at the exact depth and pose: what each keeps of each pattern's (pixel, source) pairs.

# %%
from dipe.report import mechanism

truth = stage.truth()
training = (truth or {}).get("training") or {}


def show_figure(name, figure, reason):
    """Save and show a figure; every figure the stage declares exists, saying why it is empty."""
    figure = figure if figure is not None else mechanism.unavailable_figure(reason)
    figure.savefig(stage.figure_path(name), dpi=110)
    show_image(stage.figure_path(name))


no_truth = "no truth metrics under this profile (python -m dipe truth; synthetic worlds only)"
if truth is None:
    print(no_truth)
else:
    test = truth["mechanism"]["test"]
    show_markdown(mechanism.mechanism_markdown(test))
    for sentence in mechanism.mechanism_sentences(test):
        print(sentence)
show_figure("mechanism_optimum.png", truth and mechanism.optimum_figure(truth["mechanism"]), no_truth)
show_figure("mechanism_kept.png", truth and mechanism.kept_figure(truth["mechanism"]["test"]), no_truth)

# %% [markdown]
# ## Fig. 3 by motion pattern
#
# The DiPE run's fixed validation sample, split by the world's labels: the share of each
# pattern's pairs above the outlier band's upper bound before training, early and at the end.

# %%
if training.get("snapshots"):
    print("sample:", training["sample"]["name"])
show_figure("fig3_by_pattern.png",
            mechanism.training_figure(training) if training.get("snapshots") else None,
            training.get("reason") or "no snapshots of the dipe run under this profile yet")

# %% [markdown]
# ## Table IV (pixel amounts per region: the paper's and ours)
#
# Bias: the median of log(scaled prediction / ground truth) over the region's pixels, + = too
# far; the exact depth's rows are the floor of the protocol on this world.

# %%
tables = show_tables(stage, ["IV"])

# %% [markdown]
# ## The other variants evaluated per motion pattern
#
# Variants in `pipeline.evaluate.regions` that no row of the paper maps, beside the base method.

# %%
variants = show_variants(stage, "regions")

# %% [markdown]
# ## What the numbers show
# DiPE against DiPE without outlier masking and against Monodepth2-M, region by region. The 95 %
# interval is over test images; where `pipeline.seeds` gives a row more seeds, the sentence
# also says whether the difference of the seed means exceeds the seed spread (a difference inside
# either is not a finding).

# %%
for region in ["background", "dynamic", "dissimilar", "similar", "slow"]:
    print(findings.compare_rows(tables["IV"], "dipe", "baseline2_weighted", region=region))
    print(findings.compare_rows(tables["IV"], "dipe", "monodepth2_m", region=region))

# %% [markdown]
# ## Qualitative results on oncoming vehicles (as the paper's Fig. 5)
# The test images with the most pixels of dissimilarly moving objects (label 2).

# %%
show_grid(stage, ["baseline2", "monodepth2_m", "dipe"], "fig5_qualitative_moving.png", prefer_label=2);
