"""PyTorch's speed options on the ``mini`` training step, each against eager fp32, results checked.

Each option trains DiPE on ``mini`` (its size and batch: 192x64, batch 4) for a few steps from
the same seed, the same initial weights and the same batches as the eager fp32 reference, in a
fresh subprocess, then validates (``dipe.train.validate`` on the profile's validation subset):

- ``eager``: the reference; ``eager_seed1``: the same with another seed (weights and batch order),
  the run-to-run noise that "within noise" is measured against;
- ``channels_last``: both networks in channels-last memory format;
- ``bf16_autocast``: networks and objective under ``torch.autocast("cpu", torch.bfloat16)``;
- ``compile``: ``torch.compile`` of the depth and pose networks (inductor; the first step's time is
  the compilation, excluded from the median);
- ``adam_loop`` / ``adam_foreach``: Adam's per-parameter loop (PyTorch's default on the CPU, the
  trainer's before it took the fused form) / its multi-tensor form, against the trainer's
  optimiser (``dipe.optim.adam``: fused) that every other row uses.

Reported per option: median step time (steps after the first two) and of its Adam update alone
(``optimizer.step()``), the speed-up over eager, the relative deviation of the first step's loss
from eager's (same weights and batch: float noise shows as ~1e-6, a changed computation as more)
and the largest over all steps (Adam amplifies float noise once the weights move), and the
validation metrics after the last step next to eager's and the seed-to-seed difference.
"""

from __future__ import annotations

import argparse
import json
import os
import subprocess
import sys
from typing import Any

from benchmarks.common import REPO, Settings, Stopwatch, median, mini_config, table

NAME = "options"
OPTIONS = ["eager", "eager_seed1", "channels_last", "bf16_autocast", "compile", "adam_loop", "adam_foreach"]


def child(spec: dict) -> dict:
    """Train ``spec["steps"]`` steps with ``spec["option"]``; losses, timings, validation."""
    import contextlib
    import random

    import numpy as np
    import torch
    from torch.utils.data import DataLoader, RandomSampler, Subset

    from dipe.data import build_dataset
    from dipe.train.sampling import validation_indices
    from dipe.optim import adam
    from dipe.train.tasks import build_training_module, to_device
    from dipe.train.validate import collate, validate

    option, seed = spec["option"], 1 if spec["option"] == "eager_seed1" else 0
    if spec["threads"]:
        torch.set_num_threads(spec["threads"])
    cfg = mini_config()
    random.seed(seed)
    np.random.seed(seed)
    torch.manual_seed(seed)
    module = build_training_module(cfg.method, weights="scratch").train()
    params = [p for net in module.nets.values() for p in net.parameters()]
    forms = {"adam_loop": {"foreach": False}, "adam_foreach": {"foreach": True}}
    optimizer = (torch.optim.Adam(params, lr=cfg.train.learning_rate, **forms[option]) if option in forms
                 else adam(params, lr=cfg.train.learning_rate))
    if option == "channels_last":
        module.depth.to(memory_format=torch.channels_last)
        module.pose.to(memory_format=torch.channels_last)
    if option == "compile":
        module.depth = torch.compile(module.depth)
        module.pose = torch.compile(module.pose)
    autocast = (lambda: torch.autocast("cpu", dtype=torch.bfloat16)) if option == "bf16_autocast" \
        else contextlib.nullcontext
    train_set = build_dataset(cfg, "train")
    loader = DataLoader(train_set, batch_size=cfg.batch_size, drop_last=True, collate_fn=collate,
                        sampler=RandomSampler(train_set, replacement=True, num_samples=10 ** 6,
                                              generator=torch.Generator().manual_seed(seed)))
    watch, losses = Stopwatch(), []
    for step, batch in zip(range(spec["steps"]), loader):
        start = watch.mark()
        batch = to_device(batch, "cpu")
        with autocast():
            out = module(batch, outlier_enabled=step >= cfg.train.outlier_warmup_steps)
        optimizer.zero_grad(set_to_none=True)
        out.loss.backward()
        before_adam = watch.mark()
        optimizer.step()
        end = watch.mark()
        watch.add("first" if step == 0 else ("warm" if step == 1 else "step"), start, end)
        if step > 1:
            watch.add("adam", before_adam, end)
        losses.append(float(out.loss.detach()))
    val_set = build_dataset(cfg, "val", augment=False, with_depth=True)
    subset = validation_indices(len(val_set), cfg.train.val_fraction, cfg.train.val_max_samples)
    val_loader = DataLoader(Subset(val_set, subset), batch_size=cfg.batch_size, collate_fn=collate)
    with autocast():
        metrics = validate(module, val_loader, torch.device("cpu"), median_scaling=True,
                           min_depth=cfg.evaluate.min_depth, max_depth=cfg.evaluate.max_depth,
                           progress=False)
    return {**spec, "seed": seed, "losses": losses, "timing": watch.summary(), "val": metrics}


def run_case(spec: dict, timeout: float) -> dict:
    env = {**os.environ, "PYTHONPATH": os.pathsep.join(
        [str(REPO), *filter(None, [os.environ.get("PYTHONPATH")])])}
    try:
        proc = subprocess.run([sys.executable, "-m", "benchmarks.options", "--child", json.dumps(spec)],
                              cwd=REPO, env=env, capture_output=True, text=True, timeout=timeout)
    except subprocess.TimeoutExpired:
        return {**spec, "error": f"timed out after {timeout:.0f} s"}
    if proc.returncode != 0:
        return {**spec, "error": proc.stderr.strip().splitlines()[-1] if proc.stderr.strip() else
                f"exit {proc.returncode}"}
    return json.loads(proc.stdout.strip().splitlines()[-1])


def compare(rows: list[dict], clock: str) -> None:
    """Adds speed-up, loss deviation and validation differences against ``eager`` to each row."""
    eager = next(r for r in rows if r["option"] == "eager")
    if "error" in eager:
        raise RuntimeError(f"the eager reference run failed ({eager['error']}); nothing to compare "
                           "against (on a busy machine, raise the time limit or run fewer options)")
    base = median(eager["timing"]["step"], clock)
    noise = next((r for r in rows if r["option"] == "eager_seed1" and "error" not in r), None)
    for r in rows:
        if "error" in r:
            continue
        r["step_s"] = median(r["timing"]["step"], clock)
        r["adam_s"] = median(r["timing"]["adam"], clock)
        r["speedup"] = base / r["step_s"]
        r["first_step_s"] = r["timing"]["first"][clock]["median"]
        devs = [abs(a - b) / abs(b) for a, b in zip(r["losses"], eager["losses"])]
        r["first_loss_rel_dev"], r["max_loss_rel_dev"] = devs[0], max(devs)
        r["val_abs_rel_diff"] = r["val"]["abs_rel"] - eager["val"]["abs_rel"]
        if noise is not None:
            r["seed_noise_abs_rel"] = abs(noise["val"]["abs_rel"] - eager["val"]["abs_rel"])


def run(settings: Settings) -> dict:
    steps = 4 if settings.quick else 12
    names = ["eager", "channels_last"] if settings.quick else OPTIONS
    rows = [run_case({"option": name, "steps": steps, "threads": settings.threads},
                     timeout=120 if settings.quick else 900) for name in names]
    compare(rows, settings.clock)
    train = mini_config().train
    return {"rows": rows, "steps": steps, "clock": settings.clock,
            "size": f"{train.width}x{train.height} b{train.batch_size}",
            "note": " ".join(__doc__.split("\n\n")[1].split())}


def report(result: dict) -> str:
    rows = []
    for r in result["rows"]:
        if "error" in r:
            rows.append([r["option"], "failed: " + r["error"][:60], "", "", "", "", "", ""])
            continue
        rows.append([r["option"], f"{r['step_s']:.3f}", f"{r['speedup']:.2f}x", f"{r['adam_s']:.3f}",
                     f"{r['first_step_s']:.1f}",
                     f"{r['first_loss_rel_dev']:.1e}", f"{r['max_loss_rel_dev']:.1e}",
                     f"{r['val']['abs_rel']:.4f} ({r['val_abs_rel_diff']:+.4f})"])
    noise = next((r.get("seed_noise_abs_rel") for r in result["rows"] if "seed_noise_abs_rel" in r), None)
    size = result.get("size", "mini")
    lines = [f"mini step ({size}, {result['clock']} s), {result['steps']} training steps per option",
             table(rows, ["option", "step s", "vs eager", "Adam s", "1st step s", "loss dev step 1",
                         "max loss dev", "val abs rel (vs eager)"])]
    if noise is not None:
        lines.append(f"seed-to-seed difference of val abs rel (the noise): {noise:.4f}")
    return "\n".join(lines)


if __name__ == "__main__":
    parser = argparse.ArgumentParser(description="one option run (used by python -m benchmarks)")
    parser.add_argument("--child", required=True, help="the run as JSON")
    print(json.dumps(child(json.loads(parser.parse_args().child))))
