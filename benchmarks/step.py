"""The training step, taken apart: data, networks' forward, objective, backward, optimiser.

Per multi-scale scheme (standard, full_resolution, weighted; DiPE's masks, the outlier mask on) at
the ``mini`` size and batch (params.yaml: 192x64, batch 4) and the paper's size (640x192, a small
batch on the CPU), on batches of the ``mini`` synthetic world (``data/synthetic/mini``; ``--profile smoke``: the smoke world, for the tests; at 640x192 its 416x128 frames are
upsampled by the loader, which costs the same as downsampling KITTI's).

Phases of one step, each timed with a device sync at its boundaries, medians over repeated steps:

- ``data``: the next batch from a DataLoader set up as the trainer sets it up (the profile's
  ``data.num_workers``, its collate) plus the move to the device;
- ``networks_forward``: depth network on the target, pose network on each pair;
- ``objective_forward``: ``module.objective`` on the networks' outputs;
- ``backward``: ``loss.backward()`` through objective and networks;
- ``optimiser``: ``Adam.step()`` (plus ``zero_grad``).

``objective_backward`` is timed apart (the objective's forward untimed, then its backward, from
detached copies of the networks' outputs as leaves), so ``objective`` = its forward + backward and
``objective_share`` = objective / compute step (networks_forward + objective_forward + backward +
optimiser; data excluded). The phase split replicates ``MonoTask.forward`` (networks, then the
objective on the un-jittered pyramids).

``whole_step`` (weighted at the mini size only): the step as the trainer runs it, ``module(batch)``
+ backward + optimiser with the real loader, and on one cached batch, against ``networks_fwd_bwd``:
the networks' forward and backward alone on the same batch (a surrogate loss: the sum of the
outputs' means); the three interleaved, twice the repeats. The issue's target: whole step (real
loader) <= 1.15 x networks_fwd_bwd. Those steps come first in a training, when the frame cache
is still filling; so ``loader_over_training`` also takes the loader alone (next batch, to the
device) through one whole training's batches from a fresh dataset, as a training meets them:
its mean per step (the run's loader time over its steps) against the cached-batch step.

``precision`` (at the ``mini`` size and batch, one thread): the networks' forward and backward
(depth on the target, pose on each pair) per arithmetic, each in a process of its own since the
CPU kernels are chosen when torch loads (``dipe.kernels``): fp32 on the pipelines' pinned AVX2
kernels, and fp32, fp32 channels-last, bf16 autocast and bf16 channels-last on the machine's own
(``DIPE_KERNELS=native``; ``train.precision``, ``train.channels_last``). Their GFLOP are counted
(``torch.utils.flop_counter.FlopCounterMode``, forward and backward), not estimated; the achieved
GFLOP/s is set against the core's peak: fp32 lanes of its widest vector unit the kernels use
(16 for AVX-512, 8 for AVX2) x 2 (an FMA) x 2 FMA units (assumed: the /proc/cpuinfo flags do not
say) x its clock (/proc/cpuinfo ``cpu MHz``); bf16's peak is twice fp32's where the CPU has
AVX512-BF16 (a VDPBF16PS does two multiply-adds per fp32 lane), and not applicable without native
bf16.
"""

from __future__ import annotations

import json
import os
import subprocess
import sys
from typing import Any, Iterator

from benchmarks.common import (REPO, SCHEMES, Settings, Stopwatch, batch_to_device, median, mini_config,
                               table, training_epochs)

NAME = "step"


def sizes(settings: Settings) -> list[dict[str, int]]:
    """(height, width, batch) of the two sizes: ``mini``'s training size and batch (params.yaml),
    and 640x192 with a small batch on the CPU, the paper's 12 on CUDA."""
    if settings.quick:
        return [{"height": 64, "width": 192, "batch": 2}]
    mini = mini_config().train
    large_batch = 12 if settings.device.startswith("cuda") else 2
    return [{"height": mini.height, "width": mini.width, "batch": mini.batch_size},
            {"height": 192, "width": 640, "batch": large_batch}]


def config_for(scheme: str, height: int, width: int, batch: int, profile: str = "mini") -> Any:
    return mini_config(f"method.multiscale={scheme}", f"train.height={height}", f"train.width={width}",
                       f"train.batch_size={batch}", f"train.batch_size_full_resolution={batch}",
                       profile=profile)


def build(cfg: Any, device: Any) -> tuple[Any, Any]:
    """(training module in train mode on ``device``, its Adam optimiser); scratch weights, seed 0."""
    import torch

    from dipe.optim import adam
    from dipe.train.tasks import build_training_module

    torch.manual_seed(0)
    module = build_training_module(cfg.method, weights="scratch").to(device).train()
    params = [p for net in module.nets.values() for p in net.parameters()]
    return module, adam(params, lr=cfg.train.learning_rate)


def batches(cfg: Any, device: Any) -> Iterator[Any]:
    """Endless training batches (collated, not yet on the device) as the trainer draws them: a
    DataLoader per epoch configured like the trainer's (the profile's ``data.num_workers``, its
    collate) over the trainer's sample order, from a fresh dataset, so its frame cache starts
    empty as a training's does."""
    from torch.utils.data import DataLoader

    from dipe.data import build_dataset, worker_init_fn
    from dipe.train.sampling import IndexSampler
    from dipe.train.validate import collate

    dataset = build_dataset(cfg, "train")
    for indices in training_epochs(cfg, dataset):
        yield from DataLoader(dataset, batch_size=cfg.batch_size, sampler=IndexSampler(indices),
                              drop_last=True, num_workers=cfg.data.num_workers, collate_fn=collate,
                              pin_memory=str(device).startswith("cuda"), worker_init_fn=worker_init_fn)


def network_outputs(module: Any, batch: Any) -> tuple[list, dict]:
    """The networks' part of ``MonoTask.forward``: (disparities per scale, transforms per source)."""
    frame_ids = list(module.method.frames)
    color_aug = batch["color_aug"]
    disparities = module.depth(color_aug[:, 0])
    frames = {fid: color_aug[:, i] for i, fid in enumerate(frame_ids)}
    transforms = module.predict_poses(module.pose, frames, frame_ids, module.method.pose_input)
    return disparities, transforms


def objective_output(module: Any, batch: Any, disparities: Any, transforms: Any) -> Any:
    """The objective's part of ``MonoTask.forward``."""
    frame_ids = list(module.method.frames)
    color = batch["color"]
    target = [c[:, 0] for c in color]
    sources = {fid: [c[:, i] for c in color] for i, fid in enumerate(frame_ids) if fid != 0}
    return module.objective(target=target, sources=sources, disparities=disparities,
                            transforms=transforms, K=batch["K"], outlier_enabled=True)


def surrogate_loss(disparities: Any, transforms: Any) -> Any:
    """A loss that costs nothing but reaches every network output: the sum of their means."""
    loss = sum(d.mean() for d in disparities)
    return loss + sum(t.mean() for t in transforms.values())


def phases(module: Any, optimizer: Any, stream: Iterator[Any], device: Any, repeats: int) -> dict:
    """The five phases over ``repeats`` steps (after one warm-up step): Stopwatch summaries."""
    names = ("data", "networks_forward", "objective_forward", "backward", "optimiser")
    watch = Stopwatch(device)
    for i in range(repeats + 1):
        marks = [watch.mark()]
        batch = batch_to_device(next(stream), device)
        marks.append(watch.mark())
        disparities, transforms = network_outputs(module, batch)
        marks.append(watch.mark())
        out = objective_output(module, batch, disparities, transforms)
        marks.append(watch.mark())
        optimizer.zero_grad(set_to_none=True)
        out.loss.backward()
        marks.append(watch.mark())
        optimizer.step()
        marks.append(watch.mark())
        if i:  # the first step warms up
            for name, a, b in zip(names, marks, marks[1:]):
                watch.add(name, a, b)
    return watch.summary()


def objective_backward(module: Any, batch: Any, device: Any, repeats: int) -> dict:
    """The objective's backward alone: networks' outputs detached into leaves, forward untimed."""
    disparities, transforms = network_outputs(module, batch)
    disparities = [d.detach().requires_grad_() for d in disparities]
    transforms = {k: t.detach().requires_grad_() for k, t in transforms.items()}
    watch = Stopwatch(device)
    for i in range(repeats + 1):
        out = objective_output(module, batch, disparities, transforms)
        start = watch.mark()
        out.loss.backward()
        if i:
            watch.add("objective_backward", start, watch.mark())
        for leaf in [*disparities, *transforms.values()]:
            leaf.grad = None
    return watch.summary()["objective_backward"]


def whole_steps(module: Any, optimizer: Any, stream: Iterator[Any], raw: Any, cached: Any, device: Any,
                repeats: int) -> dict:
    """Interleaved, so that a change of load on a shared machine hits all three alike:

    - ``networks_fwd_bwd``: the networks' own forward + backward on ``cached`` (``raw`` on the
      device, surrogate loss);
    - ``real_loader`` / ``cached_batch``: whole steps as ``dipe.train.loop`` runs them (next batch,
      to the device, ``module(batch)``, zero_grad, backward, Adam step) with the real loader / on
      the one loader batch ``raw`` (uint8 on the host, as the loader hands it over).
    """
    def networks():
        module.zero_grad(set_to_none=True)
        surrogate_loss(*network_outputs(module, cached)).backward()

    def step(batch):
        batch = batch_to_device(batch, device)
        out = module(batch, outlier_enabled=True)
        optimizer.zero_grad(set_to_none=True)
        out.loss.backward()
        optimizer.step()

    runs = {"networks_fwd_bwd": networks, "real_loader": lambda: step(next(stream)),
            "cached_batch": lambda: step(raw)}
    watch = Stopwatch(device)
    for i in range(repeats + 1):
        for name, fn in runs.items():
            start = watch.mark()
            fn()
            if i:  # the first round warms up
                watch.add(name, start, watch.mark())
    return watch.summary()


def loader_over_training(cfg: Any, device: Any) -> dict:
    """The loader alone over one whole training's batches (``train.epochs`` epochs in the
    trainer's order, a fresh dataset whose frame cache fills as a training's does): per-step
    Stopwatch summary and the mean CPU and wall seconds per step."""
    from dipe.data import build_dataset
    from dipe.train.schedule import steps_per_epoch

    steps = cfg.train.epochs * steps_per_epoch(cfg.train, len(build_dataset(cfg, "train")), cfg.batch_size)
    stream = batches(cfg, device)
    watch = Stopwatch(device)
    for _ in range(steps):
        start = watch.mark()
        batch_to_device(next(stream), device)
        watch.add("loader", start, watch.mark())
    return {"steps": steps, "per_step": watch.summary()["loader"],
            "mean_cpu_s": sum(watch.cpu["loader"]) / steps, "mean_wall_s": sum(watch.wall["loader"]) / steps}


def breakdown(scheme: str, size: dict[str, int], settings: Settings, whole: bool) -> dict:
    """One scheme at one size: phases, objective backward and share, optionally the whole step."""
    cfg = config_for(scheme, size["height"], size["width"], size["batch"], settings.profile)
    device, clock = settings.device, settings.clock
    module, optimizer = build(cfg, device)
    stream = batches(cfg, device)
    repeats = settings.reps()
    timings = phases(module, optimizer, stream, device, repeats)
    raw = next(stream)
    cached = batch_to_device(raw, device)
    obj_bwd = objective_backward(module, cached, device, repeats)
    med = {k: median(v, clock) for k, v in timings.items()}
    compute = med["networks_forward"] + med["objective_forward"] + med["backward"] + med["optimiser"]
    objective = med["objective_forward"] + median(obj_bwd, clock)
    row: dict[str, Any] = {
        "scheme": scheme, **size, "masks": list(cfg.method.masks), "num_workers": cfg.data.num_workers,
        "clock": clock, "phases": timings, "objective_backward": obj_bwd,
        "compute_step_s": compute, "step_with_data_s": compute + med["data"],
        "objective_s": objective, "objective_share": objective / compute,
        "networks_backward_s": med["backward"] - median(obj_bwd, clock),
        "samples_per_second": size["batch"] / (compute + med["data"]),
        "loader_image_dtype": str(raw["color_aug"].dtype),
    }
    if whole:
        whole_timings = whole_steps(module, optimizer, stream, raw, cached, device, 2 * repeats)
        nets, real, on_cache = (whole_timings[k] for k in ("networks_fwd_bwd", "real_loader", "cached_batch"))
        real_s, cached_s, nets_s = (median(t, clock) for t in (real, on_cache, nets))
        row["whole_step"] = {
            "networks_fwd_bwd": nets, "real_loader": real, "cached_batch": on_cache,
            "real_loader_s": real_s, "cached_batch_s": cached_s, "networks_fwd_bwd_s": nets_s,
            "ratio_to_networks": real_s / nets_s, "ratio_cached_to_networks": cached_s / nets_s,
            "loader_overhead": real_s / cached_s - 1.0,
            "samples_per_second": size["batch"] / real_s, "target_ratio": 1.15}
        over_training = loader_over_training(cfg, device)
        loader_s = over_training[f"mean_{clock}_s"]
        row["whole_step"]["loader_over_training"] = {
            **over_training, "loader_overhead": loader_s / cached_s,
            "ratio_to_networks": (cached_s + loader_s) / nets_s}
    return row


PRECISIONS = (("fp32, AVX2 kernels (the pipelines')", "fp32", False, "avx2"),
              ("fp32", "fp32", False, "native"), ("fp32, channels-last", "fp32", True, "native"),
              ("bf16 autocast", "bf16", False, "native"), ("bf16 autocast, channels-last", "bf16", True, "native"))
"""(label, train.precision, train.channels_last, DIPE_KERNELS) of the precision rows."""
FMA_UNITS = 2  # assumed per core: /proc/cpuinfo does not tell


def core_peak(kernels_capability: str) -> dict[str, Any]:
    """The core's peak GFLOP/s for fp32 (and bf16 where native) from the vector width torch's
    kernels use (``AVX512`` / ``AVX2`` / other), :data:`FMA_UNITS` and /proc/cpuinfo's clock."""
    from dipe import kernels

    flags = kernels._cpu_flags() or set()
    lanes = {"AVX512": 16, "AVX2": 8}.get(kernels_capability, 4)
    ghz = None
    try:
        for line in open("/proc/cpuinfo"):
            if line.startswith("cpu MHz"):
                ghz = float(line.split(":")[1]) / 1000.0
                break
    except OSError:
        pass
    fp32 = lanes * 2 * FMA_UNITS * ghz if ghz else None
    bf16 = 2 * fp32 if fp32 and kernels_capability == "AVX512" and "avx512_bf16" in flags else None
    return {"ghz": ghz, "fp32_lanes": lanes, "fma_units": FMA_UNITS, "fp32_gflops": fp32,
            "bf16_gflops": bf16, "native_bf16": bool({"avx512_bf16", "amx_bf16"} & flags)}


def networks_precision(precision: str, channels_last: bool, height: int, width: int, batch: int,
                       repeats: int) -> dict[str, Any]:
    """In this process: the networks' forward + backward (depth on the target, pose on each pair)
    at ``precision``: median CPU seconds over ``repeats`` (one warm-up), the counted GFLOP, the
    GFLOP/s and the kernels torch runs."""
    import time

    import torch
    from torch.utils.flop_counter import FlopCounterMode

    from dipe import kernels
    from dipe.train.precision import NetworkPrecision
    from dipe.train.tasks import build_training_module

    torch.set_num_threads(1)
    cfg = mini_config(f"train.height={height}", f"train.width={width}", f"train.batch_size={batch}")
    torch.manual_seed(0)
    net_precision = NetworkPrecision(precision, channels_last)
    module = build_training_module(cfg.method, weights="scratch", precision=net_precision).train()
    frames = list(cfg.method.frames)
    images = torch.rand(batch, len(frames), 3, height, width)

    def step():
        module.zero_grad(set_to_none=True)
        disparities = net_precision.run(module.depth, images[:, 0])
        by_id = {fid: images[:, i] for i, fid in enumerate(frames)}
        transforms = module.predict_poses(net_precision.wrap(module.pose), by_id, frames, cfg.method.pose_input)
        surrogate_loss(disparities, transforms).backward()

    counter = FlopCounterMode(display=False)
    with counter:
        step()
    seconds = []
    for i in range(repeats + 1):
        start = time.process_time()
        step()
        if i:
            seconds.append(time.process_time() - start)
    seconds.sort()
    med = seconds[len(seconds) // 2]
    gflop = counter.get_total_flops() / 1e9
    capability = kernels.torch_capability()
    return {"precision": precision, "channels_last": channels_last, "seconds": med, "gflop": gflop,
            "gflops_per_s": gflop / med, "torch_cpu_capability": capability,
            "kernels": kernels.requested(), "peak": core_peak(capability)}


def precision_rows(settings: Settings) -> list[dict[str, Any]]:
    """:data:`PRECISIONS` at the mini size and batch, each in its own process (its kernels)."""
    size = sizes(settings)[0]
    rows = []
    for label, precision, channels_last, kernel_setting in PRECISIONS:
        code = ("import json, sys; from benchmarks.step import networks_precision; "
                f"print(json.dumps(networks_precision({precision!r}, {channels_last}, {size['height']}, "
                f"{size['width']}, {size['batch']}, {settings.reps()})))")
        env = {k: v for k, v in os.environ.items() if k not in (
            "ATEN_CPU_CAPABILITY", "ONEDNN_MAX_CPU_ISA", "MKL_CBWR", "NPY_DISABLE_CPU_FEATURES", "OPENCV_CPU_DISABLE")}
        env["DIPE_KERNELS"] = kernel_setting
        proc = subprocess.run([sys.executable, "-c", code], capture_output=True, text=True, env=env,
                              cwd=str(REPO))
        if proc.returncode:
            raise RuntimeError(f"precision row {label!r} failed: {proc.stderr[-2000:]}")
        row = json.loads(proc.stdout.strip().splitlines()[-1])
        peak = row["peak"]["bf16_gflops" if precision == "bf16" else "fp32_gflops"]
        rows.append({"label": label, **size, **row, "peak_gflops": peak,
                     "share_of_peak": row["gflops_per_s"] / peak if peak else None})
    base = next(r for r in rows if r["precision"] == "fp32" and r["kernels"] == "native")
    for row in rows:
        row["speed_up_over_fp32"] = base["seconds"] / row["seconds"]
    return rows


def run(settings: Settings) -> dict:
    rows = []
    for k, size in enumerate(sizes(settings)):
        for scheme in SCHEMES:
            rows.append(breakdown(scheme, size, settings, whole=(k == 0 and scheme == "weighted")))
    return {"rows": rows, "clock": settings.clock, "threads": settings.threads,
            "precision": precision_rows(settings),
            "note": " ".join(__doc__.split("\n\n")[2].split())}


def report(result: dict) -> str:
    lines = []
    header = ["scheme", "size", "data", "nets fwd", "obj fwd", "obj bwd", "backward", "optim",
              "step", "obj share", "samples/s"]
    rows = []
    for r in result["rows"]:
        m = {k: median(v, r["clock"]) for k, v in r["phases"].items()}
        rows.append([r["scheme"], f"{r['width']}x{r['height']} b{r['batch']}", f"{m['data']:.3f}",
                     f"{m['networks_forward']:.3f}", f"{m['objective_forward']:.3f}",
                     f"{median(r['objective_backward'], r['clock']):.3f}", f"{m['backward']:.3f}",
                     f"{m['optimiser']:.3f}", f"{r['compute_step_s']:.3f}",
                     f"{r['objective_share']:.1%}", f"{r['samples_per_second']:.1f}"])
    lines.append(f"training step, {result['clock']} seconds on {result['threads'] or 'all'} thread(s) (medians; "
                 "step = compute without data; obj bwd is part of backward)")
    lines.append(table(rows, header))
    for r in result["rows"]:
        if "whole_step" in r:
            w = r["whole_step"]
            lines.append(
                f"whole {r['scheme']} step {r['width']}x{r['height']} b{r['batch']} as the trainer runs it: "
                f"{w['real_loader_s']:.3f} s real loader, {w['cached_batch_s']:.3f} s cached "
                f"batch (loader {w['loader_overhead']:+.1%}), networks fwd+bwd {w['networks_fwd_bwd_s']:.3f} s "
                f"-> {w['ratio_to_networks']:.2f}x (target <= {w['target_ratio']}x), "
                f"{w['samples_per_second']:.1f} samples/s")
            t = w.get("loader_over_training")
            if t:
                loader_s = t["mean_" + result["clock"] + "_s"]
                lines.append(
                    f"  over one whole training ({t['steps']} steps, the frame cache filling as in a run): loader "
                    f"{loader_s:.3f} s per step "
                    f"({t['loader_overhead']:+.1%} of the cached-batch step) -> {t['ratio_to_networks']:.2f}x")
    if result.get("precision"):
        lines.append(precision_report(result["precision"]))
    return "\n".join(lines)


def precision_report(rows: list[dict[str, Any]]) -> str:
    """The precision rows as a table, with the core's peak and whether bf16 is native."""
    first = rows[0]
    header = ["networks fwd+bwd", "kernels", "seconds", "GFLOP", "GFLOP/s", "peak GFLOP/s", "share of peak",
              "speed-up"]
    body = [[r["label"], r["torch_cpu_capability"], f"{r['seconds']:.3f}", f"{r['gflop']:.1f}",
             f"{r['gflops_per_s']:.0f}", f"{r['peak_gflops']:.0f}" if r["peak_gflops"] else "n/a",
             f"{r['share_of_peak']:.0%}" if r["share_of_peak"] else "n/a (no native bf16)",
             f"{r['speed_up_over_fp32']:.2f}x"] for r in rows]
    peak = first["peak"]
    return (f"networks at {first['width']}x{first['height']} batch {first['batch']}, one thread, CPU time "
            f"(medians); peak: {peak['fma_units']} FMA units (assumed) x 2 x fp32 lanes x "
            f"{peak['ghz'] or float('nan'):.2f} GHz; native bf16: {'yes' if peak['native_bf16'] else 'no'}\n"
            + table(body, header))
