"""Probe why short ``mini`` trainings swing: train one variant with the library's own
pieces (config, networks, objective, data order) and, every ``--every`` steps, measure on the
same weights

- ``val40_eval``: abs rel on the training loop's fixed validation subset, BatchNorm in eval mode
  (running statistics): what the loop's curve shows;
- ``valall_eval``: the same on the whole validation split (is the 40-sample subset noise?);
- ``val40_batchstats``: abs rel with BatchNorm normalising by each validation batch's own
  statistics (a copy of the net in train mode): do the running statistics lag the weights?
- ``sat_min`` / ``sat_max``: share of predicted pixels within 2 % of ``min_depth`` / ``max_depth``
  (does depth collapse to the range limits?); ``disp_std``: spread of the sigmoid disparity;
- ``train/loss`` and the photometric term (mean over the last ``--every`` steps).

Writes ``<out>.tsv`` (one row per measurement) and ``<out>.json`` (the settings and the rows).
A probe, not part of the pipeline: ``python experiments/probe_learning.py --variant dipe --steps 300
--every 30 --out experiments/results/p1_scratch --set train.learning_rate=1e-4``.
"""

from __future__ import annotations

import argparse
import copy
import json
import time
from pathlib import Path

import numpy as np
import torch
from torch.utils.data import DataLoader, Subset

from dipe import geometry
from dipe.config import load_config, to_dict
from dipe.data import batch_to_device
from dipe.train.loop import _datasets, _seed_everything, _training_module, _weights_arguments
from dipe.train.sampling import IndexSampler, derived_seed, epoch_indices, validation_indices
from dipe.optim import adam
from dipe.train.schedule import learning_rate, step_learning_rate
from dipe.train.validate import collate, image_depth_errors


def _abs_rel(depth_net, loader, batch_stats: bool, cfg) -> tuple[float, dict[str, float]]:
    net = copy.deepcopy(depth_net) if batch_stats else depth_net
    net.train(batch_stats)
    values, sat_min, sat_max, disp_std = [], [], [], []
    lo, hi = cfg.method.min_depth, cfg.method.max_depth
    with torch.no_grad():
        for batch in loader:
            batch = batch_to_device(batch, "cpu")
            image = batch["color_aug"][:, 0]
            disp = net(image)[0]
            depth = geometry.disp_to_depth(disp, lo, hi)[1]
            sat_min.append(float((depth < lo * 1.02).float().mean()))
            sat_max.append(float((depth > hi * 0.98).float().mean()))
            disp_std.append(float(disp.std()))
            for b in range(image.shape[0]):
                errors = image_depth_errors(batch["depth_gt"][b], depth[b], True,
                                            cfg.evaluate.min_depth, cfg.evaluate.max_depth)
                if errors is not None:
                    values.append(errors["abs_rel"])
    depth_net.train(True)
    return float(np.mean(values)), {"sat_min": float(np.mean(sat_min)),
                                    "sat_max": float(np.mean(sat_max)),
                                    "disp_std": float(np.mean(disp_std)), "n": len(values)}


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.split("\n")[0])
    parser.add_argument("--variant", default="dipe")
    parser.add_argument("--profile", default="mini")
    parser.add_argument("--steps", type=int, default=300)
    parser.add_argument("--every", type=int, default=30)
    parser.add_argument("--full-val-every", type=int, default=2, help="valall every k-th point")
    parser.add_argument("--out", required=True)
    parser.add_argument("--set", action="append", default=[], dest="overrides")
    parser.add_argument("--save", action="store_true",
                        help="write <run_dir>/checkpoints/last.pt at the end (for dipe evaluate "
                             "--set evaluate.checkpoint=last)")
    args = parser.parse_args()

    cfg = load_config(args.variant, args.profile, args.overrides)
    torch.set_num_threads(int(__import__("os").environ.get("OMP_NUM_THREADS", "2")))
    _seed_everything(derived_seed("init", cfg.train.seed))
    module = _training_module(cfg.method, **_weights_arguments(cfg))
    params = [p for net in module.nets.values() for p in net.parameters()]
    optimizer = adam(params, lr=cfg.train.learning_rate)
    train_set, val_set = _datasets(cfg)
    sub = validation_indices(len(val_set), cfg.train.val_fraction, cfg.train.val_max_samples)
    bs = cfg.batch_size
    val40 = DataLoader(Subset(val_set, sub), batch_size=bs, collate_fn=collate)
    valall = DataLoader(val_set, batch_size=bs, collate_fn=collate)
    steps_per_epoch = cfg.train.steps_per_epoch or len(train_set) // bs
    _seed_everything(derived_seed("run", cfg.train.seed, 0))
    rows, window, step, started = [], [], 0, time.perf_counter()
    out = Path(args.out)
    out.parent.mkdir(parents=True, exist_ok=True)

    def measure() -> None:
        a, stats = _abs_rel(module.depth, val40, False, cfg)
        b, _ = _abs_rel(module.depth, val40, True, cfg)
        point = len(rows)
        c = _abs_rel(module.depth, valall, False, cfg)[0] if point % args.full_val_every == 0 else float("nan")
        row = {"step": step, "val40_eval": a, "val40_batchstats": b, "valall_eval": c, **stats,
               "train_loss": float(np.mean([w[0] for w in window])) if window else float("nan"),
               "train_photometric": float(np.mean([w[1] for w in window])) if window else float("nan"),
               "seconds": time.perf_counter() - started}
        rows.append(row)
        window.clear()
        print(json.dumps(row), flush=True)
        header = list(rows[0])
        out.with_suffix(".tsv").write_text("\t".join(header) + "\n" + "".join(
            "\t".join(f"{r[k]:.6g}" if isinstance(r[k], float) else str(r[k]) for k in header) + "\n"
            for r in rows))
        out.with_suffix(".json").write_text(json.dumps(
            {"variant": args.variant, "profile": args.profile, "overrides": args.overrides,
             "steps": args.steps, "every": args.every, "val_subset": len(sub),
             "val_all": len(val_set), "config_train": to_dict(cfg)["train"], "rows": rows}, indent=1))

    measure()
    epoch = 0
    while step < args.steps:
        lr = learning_rate(cfg.train, epoch)
        for group in optimizer.param_groups:
            group["lr"] = lr
        indices = epoch_indices(len(train_set), cfg.train.seed, epoch, 0, 1, steps_per_epoch * bs)
        loader = DataLoader(train_set, batch_size=bs, sampler=IndexSampler(indices), drop_last=True,
                            collate_fn=collate, num_workers=cfg.data.num_workers,
                            generator=torch.Generator().manual_seed(
                                derived_seed("loader", cfg.train.seed, epoch, 0)))
        for batch in loader:
            batch = batch_to_device(batch, "cpu")
            for group in optimizer.param_groups:
                group["lr"] = step_learning_rate(cfg.train, epoch, step)
            output = module(batch, outlier_enabled=step >= cfg.train.outlier_warmup_steps)
            optimizer.zero_grad(set_to_none=True)
            output.loss.backward()
            optimizer.step()
            step += 1
            photo = float(output.terms["photometric"])
            window.append((float(output.loss.detach()), photo))
            if step % args.every == 0:
                measure()
            if step >= args.steps:
                break
        epoch += 1
    if args.save:
        from dipe.io import atomic_write_bytes
        import io

        buffer = io.BytesIO()
        torch.save({"depth": module.depth.state_dict(), "pose": module.pose.state_dict(),
                    "config": to_dict(cfg), "epoch": epoch, "step": step,
                    "val": {"abs_rel": rows[-1]["val40_eval"]}}, buffer)
        atomic_write_bytes(Path(cfg.run_dir) / "checkpoints" / "last.pt", buffer.getvalue())


if __name__ == "__main__":
    main()
