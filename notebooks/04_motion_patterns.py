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
# # Stage 4 — depth per motion pattern (Table IV)
#
# The Eigen test pixels split by the motion-pattern labels (background; dynamic = similar,
# dissimilar (oncoming, crossing), slow, pedestrian, cyclist), each variant median-scaled on the
# background only, metrics averaged per region. The question of the paper: does outlier masking
# help on dissimilarly moving objects?

# %% tags=["parameters"]
profile = "smoke"      # smoke | mini | paper
results_dir = None     # None: a temporary folder (smoke runs write nothing into the repo)

# %%
import matplotlib

matplotlib.use("Agg")
from IPython.display import Image, Markdown, display

from dipe.report import findings
from dipe.report.curves import curves_figure, figure_png
from dipe.report.stage import open_stage

stage = open_stage(profile, results_dir)
print(f"profile {stage.profile}: metrics from {stage.metrics_root}, writing to {stage.results}")


def show_curves(table_ids, metric="val/abs_rel"):
    variants, undefined = stage.table_variants(table_ids)
    if undefined:
        print("not in params.yaml (rows show —):", ", ".join(undefined))
    fig, absent = curves_figure(stage.runs(variants), metric)
    if fig is not None:
        display(Image(data=figure_png(fig)))
    if absent:
        print("no curve yet (not trained under this profile):", ", ".join(absent))


def show_tables(ids):
    tables = stage.tables(ids)
    for table in tables:
        display(Markdown(stage.markdown(table)))
    return {t.id: t for t in tables}


def show_grid(variants, filename, **kwargs):
    path = stage.qualitative(variants, filename, **kwargs)
    if path is None:
        print(f"{filename} not drawn: a variant of {variants} has no checkpoint yet")
    else:
        display(Image(filename=str(path)))

# %% [markdown]
# ## Validation curves

# %%
show_curves(["IV"])

# %% [markdown]
# ## Table IV (pixel amounts per region: the paper's and ours)

# %%
tables = show_tables(["IV"])

# %% [markdown]
# ## What the numbers show
# DiPE against DiPE without outlier masking and against Monodepth2-M, region by region. The 95 %
# interval is over test images; where `pipeline.replicates` gives a row more seeds, the sentence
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
show_grid(["baseline2", "monodepth2_m", "dipe"], "fig5_qualitative_moving.png", prefer_label=2)
