"""The probes' curves and tables: ``python experiments/plot_probes.py [--compare results]``.

Writes ``experiments/figures/probes.png`` (one panel per question, validation abs rel against the
training step) and ``experiments/probes.md`` (every probe's start, worst and end; the depth-band
tables). ``--compare DIR`` also prints a results folder's headline figures beside the earlier
pipeline run kept in ``experiments/results/pipeline_run_fb27643.json``. What each panel found:
``experiments/README.md``.
"""

from __future__ import annotations

import argparse
import json
import sys
from pathlib import Path

import matplotlib

matplotlib.use("Agg")

from probes import (depth_bands_markdown, load_probes, probes_figure, probes_markdown,  # noqa: E402
                    run_comparison_markdown)

HERE = Path(__file__).resolve().parent
RESULTS = HERE / "results"

PANELS = {
    "1. first world (flat road), DiPE, seed 0": ["u_lr1e-3_144", "u_lr3e-4_144"],
    "2. textured road, DiPE: learning rate, seeds 0/1": ["t_lr1e-3_144", "t_lr1e-3_s1", "t_lr1e-3_w24_s0",
                                                        "t_lr1e-3_w24_s1", "t_lr5e-4_s0", "t_lr5e-4_s1"],
    "3. lr 3e-4: outlier warm-up 24 vs 0, seeds 0-2": ["t_lr3e-4_144", "t_lr3e-4_s1", "t_lr3e-4_s2",
                                                       "t_lr3e-4_ow0", "t_lr3e-4_ow0_s1", "t_lr3e-4_ow0_s2"],
    "4. trainer, lr 2e-4, seeds 0-2: DiPE, DiPE w/o Ol. m.": ["r_lr2e-4_s0", "r_lr2e-4_s1", "r_lr2e-4_s2",
                                                             "r_b2w_lr2e-4_s0", "r_b2w_lr2e-4_s1",
                                                             "r_b2w_lr2e-4_s2"],
    "5. trainer, lr 2e-4, 96 steps: where the swings are": ["r_c8_lr2e-4_s0", "r_b2w_c8_lr2e-4_s1",
                                                           "r_e4_lr2e-4_s0", "r_e4_lr2e-4_s1",
                                                           "r_e4_lr2e-4_s2", "r_b2w_e4_lr2e-4_s1"],
    "6. + 12-step lr warm-up (w12), or lr 1.5e-4": ["r_w12_s0", "r_w12_s1", "r_w12_b2w_s0",
                                                   "r_w12_b2_s0", "r_lr15_s0", "r_lr15_b2_s0"],
    "7. encoder pretrained 150 / 600 / 1200 steps": ["r_pt150_s0", "r_pt150_s1", "r_pt150_s2",
                                                    "r_pt600_s0", "r_pt600_s1", "r_pt600_s2",
                                                    "r_pt1200_s0", "r_pt1200_s1"],
    "8. gradient norm recorded (gn) or clipped to 0.25": ["r_gn_s0", "r_gn_s1", "r_clip025_s0",
                                                         "r_clip025_s1", "r_clip025_s2",
                                                         "r_clip025_b2w_s0", "r_clip025_b2w_s1",
                                                         "r_clip025_b2_s0"],
    "9. seed I's weights with seed J's draws, I, J in 0-2": ["r_pt150_s0", "r_pt150_s1", "r_pt150_s2",
                                                            "r_ds_s0_d1", "r_ds_s0_d2", "r_ds_s1_d0",
                                                            "r_ds_s2_d0", "r_ds_s2_d1"],
    "9. seed I's weights with seed J's draws, seeds 3, 4": ["r_ds_s3_d3", "r_ds_s3_d4", "r_ds_s3_d0",
                                                           "r_ds_s4_d4", "r_ds_s4_d3", "r_ds_s0_d3"],
    "11. pretrained encoder (pt150) or encoder + decoder (decpt)": [
        "r_pt150_s0", "r_pt150_s1", "r_pt150_s2", "r_decpt_s0", "r_decpt_s1", "r_decpt_s2"],
    "13. 72 steps (pt150) or 144 (c12x12), seeds 0 / 1": ["r_pt150_s0", "r_pt150_s1", "r_c12x12_s0",
                                                         "r_c12x12_s1"],
    "14. batch 4: 144 steps (b4x144; b2w: w/o Ol. m.) or 120": [
        "r_b4x144_s0", "r_b4x144_s1", "r_b4x144_s2", "r_b4x144_b2w_s0", "r_b4x120_s0", "r_b4x120_s1"],
    "15. Monodepth2-S (stereo): lr 2e-4, 6e-4, 1e-3": [
        "r_m2s_lr2e-4_s0", "r_m2s_lr6e-4_s0", "r_m2s_lr6e-4_s1", "r_m2s_lr1e-3_s0", "r_m2s_lr1e-3_s1"],
    "16. the recipe trained 144 / 288 / 576 steps": ["r_b4x144_s0", "r_b4x288_s0", "r_b4x576_s0"],
    "18. Cityscapes DiPE w/o outlier masking, seeds 0 / 1 / 2": [
        "r_cs_nool_s0", "r_cs_nool_s1", "r_cs_nool_s2"],
}
TABLE_ONLY = ["t_lr1e-3_ow0", "t_b2w_lr1e-3_s0", "t_b2w_lr1e-3_s1", "t_b2w_lr3e-4_s0", "t_b2w_lr3e-4_s1",
              "r_nojit_s0", "r_nojit_s1", "r_ds_s1_d1"]
DEPTH_BANDS = ("depth_bands_committed.json", "depth_bands_72x8.json", "depth_bands_decpt.json")
EARLIER_RUN = "pipeline_run_fb27643.json"


def main(argv: list[str] | None = None) -> int:
    parser = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    parser.add_argument("--compare", default=None, metavar="RESULTS",
                        help="a results folder to set beside the earlier pipeline run")
    args = parser.parse_args(argv)
    groups = {title: load_probes(RESULTS, names) for title, names in PANELS.items()}
    figure = HERE / "figures" / "probes.png"
    figure.parent.mkdir(exist_ok=True)
    probes_figure(groups).savefig(figure, dpi=80)
    every = list({p.name: p for group in groups.values() for p in group}.values())
    text = ["# The probes: start, worst and end of each validation curve", "",
            probes_markdown(every + load_probes(RESULTS, TABLE_ONLY)), "",
            "# Where the error is: each ground-truth depth band's share of the Eigen abs rel", ""]
    for name in DEPTH_BANDS:
        bands = json.loads((RESULTS / name).read_text())
        text += [f"**{bands['what']}**", "", depth_bands_markdown(bands), ""]
    (HERE / "probes.md").write_text("\n".join(text))
    print(f"wrote {figure.relative_to(HERE.parent)} and experiments/probes.md")
    if args.compare:
        earlier = json.loads((RESULTS / EARLIER_RUN).read_text())
        print(run_comparison_markdown(earlier, args.compare))
    return 0


if __name__ == "__main__":
    sys.exit(main())
