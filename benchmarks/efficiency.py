"""The paper's efficiency claim: one training step at 640x192 per multi-scale scheme.

The paper (Sec. III-C, Sec. IV) trains its weighted scheme with less computation and memory than
Monodepth2's full-resolution scheme (9 h instead of 12 h on a Titan Xp, batch 16 instead of 12).
Here: one step (networks' forward, objective, backward, Adam) of the standard, full-resolution and
weighted schemes, all with DiPE's masks (so only the scheme differs), plus the full-resolution
scheme with Monodepth2's masks (identity automasking + minimum reprojection), each in a FRESH
subprocess so that each peak memory is its own. Random images, scratch weights (cost does not
depend on the values). Reported: median step time and peak memory, and the ratios
weighted / full-resolution and standard / full-resolution (both with DiPE's masks).

Peak memory: on the CPU the growth of the process's peak resident set (``VmHWM`` in
/proc/self/status; ``ru_maxrss`` would do but for the reset below) over its resident set after setup (networks, optimiser and batch built, no step taken: the growth includes
the gradients and Adam's state), and ``step_peak_over_rest_mb``: a step's peak over the resident
set after the first step (Linux resets the peak through /proc/self/clear_refs). The child runs
with a fixed glibc mmap threshold so that freed tensors leave the resident set at once (with the
default, glibc keeps freed blocks and the peaks measure the allocator, not the step); torch's CPU
allocations are invisible to tracemalloc. On CUDA: ``torch.cuda.max_memory_allocated`` over the
steps (peak statistics reset after setup), at batch 12 and 16 as the paper. The CUDA path has not
been run on a GPU in this repository's development (none was available): treat it as untested.
"""

from __future__ import annotations

import argparse
import json
import os
import subprocess
import sys
from pathlib import Path
from typing import Any

from benchmarks.common import REPO, Settings, Stopwatch, median, mini_config, table

NAME = "efficiency"
DIPE_MASKS = ["principled", "auto", "min_reprojection", "outlier"]
MONODEPTH2_MASKS = ["identity_automask", "min_reprojection"]
CASES = [("standard", "dipe"), ("full_resolution", "dipe"), ("weighted", "dipe"),
         ("full_resolution", "monodepth2")]


def random_batch(method: Any, batch: int, height: int, width: int, device: Any) -> dict:
    """A collated training batch as it reaches the training module (after the device move): float
    images in [0,1], ``color`` a 4-level pyramid of (B,F,3,h,w), ``color_aug`` (B,F,3,H,W), K."""
    import torch
    import torch.nn.functional as F

    gen = torch.Generator().manual_seed(0)
    frames = len(method.frames)
    full = torch.rand(batch * frames, 3, height, width, generator=gen)
    color = [full if r == 0 else F.interpolate(full, scale_factor=0.5 ** r, mode="area")
             for r in range(method.num_scales)]
    color = [c.reshape(batch, frames, *c.shape[1:]).to(device) for c in color]
    K = torch.eye(4).repeat(batch, 1, 1)
    K[:, 0, 0], K[:, 1, 1] = 0.58 * width, 1.92 * height
    K[:, 0, 2], K[:, 1, 2] = 0.5 * width, 0.5 * height
    return {"color": color, "color_aug": color[0], "K": K.to(device)}


def proc_status_mb(key: str) -> float:
    """``VmRSS``/``VmHWM`` of this process from /proc/self/status, MiB."""
    for line in Path("/proc/self/status").read_text().splitlines():
        if line.startswith(key + ":"):
            return int(line.split()[1]) / 1024
    raise KeyError(f"/proc/self/status: no {key}")


def reset_peak_rss() -> float | None:
    """Reset this process's peak resident set (Linux: ``5`` into /proc/self/clear_refs) and return
    the resident set now (MiB); None where the kernel does not offer it."""
    try:
        Path("/proc/self/clear_refs").write_text("5")
        return proc_status_mb("VmRSS")
    except OSError:
        return None


def child(spec: dict) -> dict:
    """One case in this (fresh) process: median step time and peak memory."""
    import torch

    from dipe.optim import adam
    from dipe.train.tasks import build_training_module

    if spec["threads"]:
        torch.set_num_threads(spec["threads"])
    device = torch.device(spec["device"])
    masks = DIPE_MASKS if spec["masks"] == "dipe" else MONODEPTH2_MASKS
    cfg = mini_config(f"method.multiscale={spec['scheme']}", f"method.masks={json.dumps(masks)}")
    torch.manual_seed(0)
    module = build_training_module(cfg.method, weights="scratch").to(device).train()
    params = [p for net in module.nets.values() for p in net.parameters()]
    optimizer = adam(params, lr=1e-4)
    batch = random_batch(cfg.method, spec["batch"], spec["height"], spec["width"], device)
    rss_setup = proc_status_mb("VmRSS")
    if device.type == "cuda":
        torch.cuda.synchronize()
        setup_cuda = torch.cuda.memory_allocated(device) / 2 ** 20
        torch.cuda.reset_peak_memory_stats(device)
    watch = Stopwatch(device)
    rest = None
    for i in range(spec["repeats"] + 1):
        start = watch.mark()
        out = module(batch, outlier_enabled=True)
        optimizer.zero_grad(set_to_none=True)
        out.loss.backward()
        optimizer.step()
        if i:  # the first step warms up
            watch.add("step", start, watch.mark())
        else:
            del out
            peak_before_reset = proc_status_mb("VmHWM")  # set-up and the warm-up step
            rest = reset_peak_rss()  # gradients and Adam state exist from here on
    peak_after = proc_status_mb("VmHWM")  # since the reset (all of it where there was none)
    result = {**spec, "step": watch.summary()["step"], "peak_rss_mb": max(peak_before_reset, peak_after),
              "rss_after_setup_mb": rss_setup, "loss": float(out.loss.detach())}
    if rest is not None:
        result["step_peak_over_rest_mb"] = peak_after - rest
    if device.type == "cuda":
        result["peak_cuda_mb"] = torch.cuda.max_memory_allocated(device) / 2 ** 20
        result["cuda_after_setup_mb"] = setup_cuda
        result["peak_memory_mb"] = result["peak_cuda_mb"]
    else:
        result["peak_memory_mb"] = result["peak_rss_mb"] - rss_setup
    return result


def run_case(spec: dict) -> dict:
    """``child(spec)`` in a fresh interpreter (its own peak memory)."""
    env = {**os.environ, "PYTHONPATH": os.pathsep.join(
        [str(REPO), *filter(None, [os.environ.get("PYTHONPATH")])]),  # this checkout's dipe first
        # a fixed mmap threshold: glibc then returns every large freed block to the system at once,
        # so that the resident set follows the live tensors (and its peak is theirs)
        "MALLOC_MMAP_THRESHOLD_": "131072"}
    proc = subprocess.run([sys.executable, "-m", "benchmarks.efficiency", "--child", json.dumps(spec)],
                          cwd=REPO, env=env, capture_output=True, text=True)
    if proc.returncode != 0:
        raise RuntimeError(f"efficiency case {spec}: the subprocess failed:\n{proc.stderr[-3000:]}")
    return json.loads(proc.stdout.strip().splitlines()[-1])


def ratios(rows: list[dict], clock: str) -> dict:
    """Per batch size: time and memory of standard and weighted over full resolution (DiPE masks)."""
    out = {}
    for batch in sorted({r["batch"] for r in rows}):
        by = {r["scheme"]: r for r in rows if r["batch"] == batch and r["masks"] == "dipe"}
        full = by["full_resolution"]
        out[str(batch)] = {
            f"{scheme}_over_full_resolution": {
                "time": median(by[scheme]["step"], clock) / median(full["step"], clock),
                "memory": by[scheme]["peak_memory_mb"] / full["peak_memory_mb"],
                **({"memory_step_peak_over_rest": by[scheme]["step_peak_over_rest_mb"]
                    / full["step_peak_over_rest_mb"]} if full.get("step_peak_over_rest_mb") else {})}
            for scheme in ("weighted", "standard")}
    return out


def run(settings: Settings) -> dict:
    cuda = settings.device.startswith("cuda")
    height, width = (64, 192) if settings.quick else (192, 640)
    batches = [1] if settings.quick else ([12, 16] if cuda else [2])
    rows = []
    for batch in batches:
        for scheme, masks in CASES:
            rows.append(run_case({"scheme": scheme, "masks": masks, "batch": batch, "height": height,
                                  "width": width, "device": settings.device,
                                  "repeats": settings.reps(), "threads": settings.threads}))
    return {"rows": rows, "clock": settings.clock, "ratios": ratios(rows, settings.clock),
            "memory_measure": "peak CUDA allocated" if cuda else "peak RSS growth over setup",
            "paper": "weighted trains in 9 h at batch 16 vs full resolution 12 h at batch 12 (Titan Xp)",
            "cuda_path_tested": False if cuda else None,
            "note": " ".join(__doc__.split("\n\n")[1].split())}


def report(result: dict) -> str:
    clock = result["clock"]
    rows = [[f"{r['scheme']} ({r['masks']} masks)", f"{r['width']}x{r['height']} b{r['batch']}",
             f"{median(r['step'], clock):.3f}", f"{r['peak_memory_mb']:.0f}",
             f"{r['step_peak_over_rest_mb']:.0f}" if r.get("step_peak_over_rest_mb") else "-"]
            for r in result["rows"]]
    lines = [f"one training step ({clock} s, median) and peak memory ({result['memory_measure']}, MiB; "
             "CPU also: a step's peak over the steady state after the first step)",
             table(rows, ["scheme", "size", "step s", "peak MiB", "step peak MiB"])]
    for batch, r in result["ratios"].items():
        lines.append(f"batch {batch}: " + "; ".join(
            f"{k.replace('_over_', ' / ')}: time {v['time']:.2f}, memory {v['memory']:.2f}"
            + (f" (step peak {v['memory_step_peak_over_rest']:.2f})" if "memory_step_peak_over_rest" in v else "")
            for k, v in r.items()))
    return "\n".join(lines)


if __name__ == "__main__":
    parser = argparse.ArgumentParser(description="one efficiency case (used by python -m benchmarks)")
    parser.add_argument("--child", required=True, help="the case as JSON")
    print(json.dumps(child(json.loads(parser.parse_args().child))))
