"""The objective alone: its forward and backward per scheme and mask set, at both sizes.

From detached copies of the networks' outputs (disparities and transforms as leaves) on a random
batch (``benchmarks.efficiency.random_batch``), so that only ``DiPEObjective`` is timed: standard,
full_resolution and weighted with DiPE's masks, and full_resolution with Monodepth2's. For the
objective's share of a whole step see the ``step`` benchmark.
"""

from __future__ import annotations

import json
from typing import Any

from benchmarks.common import Settings, Stopwatch, median, mini_config, table
from benchmarks.efficiency import CASES, DIPE_MASKS, MONODEPTH2_MASKS, random_batch
from benchmarks.step import build, network_outputs, objective_output, sizes

NAME = "objective"


def measure(scheme: str, masks: str, size: dict[str, int], settings: Settings) -> dict[str, Any]:
    names = DIPE_MASKS if masks == "dipe" else MONODEPTH2_MASKS
    cfg = mini_config(f"method.multiscale={scheme}", f"method.masks={json.dumps(names)}")
    module, _ = build(cfg, settings.device)
    batch = random_batch(cfg.method, size["batch"], size["height"], size["width"], settings.device)
    disparities, transforms = network_outputs(module, batch)
    disparities = [d.detach().requires_grad_() for d in disparities]
    transforms = {k: t.detach().requires_grad_() for k, t in transforms.items()}
    watch = Stopwatch(settings.device)
    for i in range(settings.reps() + 1):
        a = watch.mark()
        out = objective_output(module, batch, disparities, transforms)
        b = watch.mark()
        out.loss.backward()
        c = watch.mark()
        if i:
            watch.add("forward", a, b)
            watch.add("backward", b, c)
        for leaf in [*disparities, *transforms.values()]:
            leaf.grad = None
    timing = watch.summary()
    return {"scheme": scheme, "masks": masks, **size, "timing": timing,
            "forward_s": median(timing["forward"], settings.clock),
            "backward_s": median(timing["backward"], settings.clock)}


def run(settings: Settings) -> dict:
    rows = [measure(scheme, masks, size, settings) for size in sizes(settings) for scheme, masks in CASES]
    return {"rows": rows, "clock": settings.clock, "note": " ".join(__doc__.split("\n\n")[1].split())}


def report(result: dict) -> str:
    rows = [[f"{r['scheme']} ({r['masks']})", f"{r['width']}x{r['height']} b{r['batch']}",
             f"{r['forward_s']:.3f}", f"{r['backward_s']:.3f}", f"{r['forward_s'] + r['backward_s']:.3f}"]
            for r in result["rows"]]
    return (f"objective alone ({result['clock']} s, medians)\n"
            + table(rows, ["scheme (masks)", "size", "forward", "backward", "total"]))
