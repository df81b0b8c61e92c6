"""The mechanism section of the motion-pattern stage: tables, figures and computed sentences from
the truth metrics (``results/metrics/truth/<profile>.json``, written by ``python -m dipe truth``).

Pure functions of the parsed JSON; figures are matplotlib figures the notebook displays and saves.
"""

from __future__ import annotations

from typing import Any, Mapping, Sequence

__all__ = ["PATTERN_LABELS", "MASK_LABELS", "mechanism_markdown", "mechanism_sentences",
           "kept_figure", "optimum_figure", "training_figure", "unavailable_figure"]

PATTERN_LABELS: dict[str, str] = {
    "background": "background", "dynamic": "dynamic", "similar": "similarly moving",
    "dissimilar": "dissimilarly moving", "slow": "slow vehicles", "pedestrian": "pedestrians",
    "cyclist": "cyclists"}

MASK_LABELS: dict[str, str] = {
    "outlier": "outlier band", "min_reprojection": "min. reprojection",
    "identity_automask": "Monodepth2 automask", "auto": "auto-mask (Eq. 7)",
    "principled": "principled box", "dipe": "DiPE (all four)"}


def _pct(value: float | None) -> str:
    return "—" if value is None else f"{100 * value:.0f} %"


def _num(value: float | None, digits: int = 2) -> str:
    return "—" if value is None else f"{value:.{digits}f}"


def mechanism_markdown(summary: Mapping[str, Any]) -> str:
    """One split's mechanism (``truth["mechanism"]["test"]``) as a Markdown table: per pattern
    the photometric optimum and the share each mask keeps at the true depth and ego-motion."""
    optimum, kept = summary["optimum"], summary["kept"]
    masks = list(MASK_LABELS)
    header = (["Pattern", "instances", "s* median (quartiles)", "s* < 0.8", "s* > 1.25"]
              + [f"kept: {MASK_LABELS[m]}" for m in masks])
    lines = ["| " + " | ".join(header) + " |", "|" + "|".join("---" for _ in header) + "|"]
    for pattern, label in PATTERN_LABELS.items():
        o = optimum[pattern]
        quartiles = ("—" if o["median"] is None else
                     f"{o['median']:.2f} ({o['q25']:.2f}–{o['q75']:.2f})")
        cells = [label, str(o["regions"]), quartiles, _pct(o["share_below"]), _pct(o["share_above"])]
        cells += [_pct(kept[m][pattern]["share"]) for m in masks]
        lines.append("| " + " | ".join(cells) + " |")
    detection = summary["outlier_detection"]["above_upper"]
    lines += ["", f"{summary['frames']} frames. s*: the depth scale minimising the mean "
              "min-over-sources photometric error of each object instance (the background: one "
              "region per frame), pixel-weighted over instances; grid "
              f"{summary['scale_grid']['low']:g}–{summary['scale_grid']['high']:g} "
              f"({summary['scale_grid']['count']} log-spaced scales), so 4.00 means \"at least 4\". "
              "Kept: the share of the pattern's (pixel, source) pairs a mask keeps when depth and "
              "ego-motion are exact. The band's drops above μ + uσ against \"truth: moving or "
              f"occluded\": precision {_num(detection['precision'])}, recall "
              f"{_num(detection['recall'])}."]
    return "\n".join(lines) + "\n"


def mechanism_sentences(summary: Mapping[str, Any]) -> list[str]:
    """Two or three sentences computed from one split's mechanism."""
    o, k = summary["optimum"], summary["kept"]["outlier"]
    auto = summary["kept"]["auto"]
    out = []
    dis, sim, bg = o["dissimilar"], o["similar"], o["background"]
    if dis["median"] is not None and bg["median"] is not None:
        out.append(f"At the true ego-motion the photometric error asks for oncoming and crossing "
                   f"vehicles at {dis['median']:.2f}× their depth (median over "
                   f"{dis['regions']} instances; {_pct(dis['share_below'])} of their pixels below "
                   f"0.8×), for the background at {bg['median']:.2f}×"
                   + (f", and for vehicles moving with the camera at {sim['median']:.2f}× or more "
                      "(the \"dark holes\")." if sim["median"] is not None else "."))
    if k["background"]["share"] is not None and k["dissimilar"]["share"] is not None:
        out.append(f"The outlier band keeps {_pct(k['background']['share'])} of the background's "
                   f"pairs but {_pct(k['dissimilar']['share'])} of the dissimilarly and "
                   f"{_pct(k['similar']['share'])} of the similarly moving vehicles'; the auto-mask "
                   f"keeps {_pct(auto['similar']['share'])} of the latter, which is why DiPE needs both.")
    return out


def _figure(width: float, height: float):
    import matplotlib.pyplot as plt

    return plt.subplots(figsize=(width, height), constrained_layout=True)


def kept_figure(summary: Mapping[str, Any], masks: Sequence[str] = ("outlier", "auto", "dipe")):
    """Bars: the share of each pattern's pairs each mask keeps at the truth, with the bootstrap
    interval over frames."""
    import numpy as np

    fig, ax = _figure(8.0, 3.2)
    patterns = list(PATTERN_LABELS)
    width = 0.8 / len(masks)
    for i, mask in enumerate(masks):
        node = summary["kept"][mask]
        shares = [node[p]["share"] or 0.0 for p in patterns]
        lows = [s - (node[p]["interval"] or [s, s])[0] for s, p in zip(shares, patterns)]
        highs = [(node[p]["interval"] or [s, s])[1] - s for s, p in zip(shares, patterns)]
        x = np.arange(len(patterns)) + (i - (len(masks) - 1) / 2) * width
        ax.bar(x, shares, width, yerr=[lows, highs], capsize=2, label=MASK_LABELS[mask])
    ax.set_xticks(range(len(patterns)), [PATTERN_LABELS[p] for p in patterns], rotation=20)
    ax.set_ylabel("share of pairs kept")
    ax.set_ylim(0, 1.05)
    ax.set_title("What each mask keeps at the true depth and ego-motion")
    ax.legend(loc="upper center", bbox_to_anchor=(0.5, -0.32), ncol=len(masks), frameon=False)
    return fig


def optimum_figure(summaries: Mapping[str, Mapping[str, Any]]):
    """The photometric optimum s* per pattern (median and quartiles, log scale), one marker per
    split (``summaries``: split name -> mechanism summary)."""
    fig, ax = _figure(8.0, 3.0)
    patterns = list(PATTERN_LABELS)
    for offset, (split, summary) in zip((-0.12, 0.12), summaries.items()):
        for i, pattern in enumerate(patterns):
            node = summary["optimum"][pattern]
            if node["median"] is None:
                continue
            ax.errorbar(i + offset, node["median"],
                        yerr=[[node["median"] - node["q25"]], [node["q75"] - node["median"]]],
                        fmt="o", color="C0" if offset < 0 else "C1", capsize=3,
                        label=split if i == 0 else None)
    ax.axhline(1.0, color="grey", lw=0.8, ls="--")
    ax.set_yscale("log")
    grid = next(iter(summaries.values()))["scale_grid"]
    ax.set_ylim(grid["low"] * 0.9, grid["high"] * 1.1)
    ticks = [t for t in (0.25, 0.5, 1.0, 2.0, 4.0) if grid["low"] <= t <= grid["high"]]
    ax.set_yticks(ticks, [f"{t:g}" for t in ticks])
    ax.minorticks_off()
    ax.set_xticks(range(len(patterns)), [PATTERN_LABELS[p] for p in patterns], rotation=20)
    ax.set_ylabel("s* (depth scale)")
    ax.set_title("The depth the photometric error asks for (1 = the true depth)")
    ax.legend(loc="upper left", frameon=False)
    return fig


def training_figure(training: Mapping[str, Any],
                    patterns: Sequence[str] = ("background", "dynamic", "similar", "dissimilar", "slow")):
    """Fig. 3 decomposed by motion pattern: the share of each pattern's pairs above the band's
    upper bound at each snapshot of the DiPE run (its fixed validation sample)."""
    fig, ax = _figure(6.0, 3.0)
    epochs = [s["epoch"] for s in training["snapshots"]]
    for pattern in patterns:
        values = [(s["patterns"].get(pattern) or {}).get("above") for s in training["snapshots"]]
        if all(v is None for v in values):
            continue
        ax.plot(epochs, [float("nan") if v is None else v for v in values], "o-",
                label=PATTERN_LABELS[pattern])
    ax.set_xlabel("epoch")
    ax.set_ylabel("share above μ + uσ")
    ax.set_ylim(0, 1)
    ax.set_title("Fig. 3's sample: pairs above the band, by pattern")
    ax.legend(loc="upper left", bbox_to_anchor=(1.0, 1.0), frameon=False)
    return fig


def unavailable_figure(reason: str):
    """A figure that says why the measurement it stands for is not there (so every figure the
    pipeline declares exists under every profile)."""
    fig, ax = _figure(6.0, 1.2)
    ax.axis("off")
    ax.text(0.5, 0.5, reason, ha="center", va="center", wrap=True)
    return fig
