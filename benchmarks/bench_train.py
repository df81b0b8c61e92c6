"""Training throughput and memory: trains one variant (default: the ``mini`` profile's DiPE) from
scratch into a temporary runs folder and prints samples per second, peak memory, the number of
steps and the validation abs rel before training (step 0) and at the end.

    python benchmarks/bench_train.py                        # mini DiPE, the profile's full run
    python benchmarks/bench_train.py --set train.epochs=1   # shorter
    python benchmarks/bench_train.py --profile smoke --variant monodepth2_m

Needs the profile's world (``python -m dipe synth --profile mini``). Samples per second count
training steps only (validation and checkpoints excluded); peak memory is the process's peak
resident set on the CPU, or the peak allocated CUDA memory on a GPU.

Note (2-core CPU, no other load): a ``mini`` run is 4 epochs x 60 steps = 240 steps of batch 8
(1,920 samples, about 0.9 s a step, 9 samples/s, 1.6 GB peak, under 4 minutes with validation).
That is enough to learn, not to converge: DiPE's median-scaled validation abs rel went from
0.521 at step 0 (an untrained network's almost constant depth) to 0.428 at step 240, with its
curve 0.517 / 0.497 / 0.448 / 0.428 after the four epochs (the outlier mask switches on at step
100, the learning rate drops after epoch 3); DiPE without the outlier mask reached 0.470. One
seed each; how much another seed moves these numbers was not measured.
"""

from __future__ import annotations

import argparse
import math
import statistics
import sys
import tempfile
import time
from pathlib import Path

REPO = Path(__file__).resolve().parents[1]
sys.path.insert(0, str(REPO))

from dipe.cli import add_common  # noqa: E402
from dipe.config import load_config  # noqa: E402


def _curve(path: Path) -> list[tuple[int, float]]:
    rows = path.read_text().splitlines()[1:]
    return [(int(r.split("\t")[0]), float(r.split("\t")[1])) for r in rows]


def main(argv: list[str] | None = None) -> int:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    add_common(parser)
    parser.add_argument("--keep", default=None, metavar="DIR",
                        help="train into DIR/runs and keep it (default: a temporary folder)")
    args = parser.parse_args(argv)
    params = args.params if Path(args.params).is_absolute() else str(REPO / args.params)

    import torch

    from dipe.train import train

    with tempfile.TemporaryDirectory(prefix="bench_train_") as tmp:
        runs = Path(args.keep or tmp) / "runs"
        cfg = load_config(args.variant, args.profile or "mini",
                          [*args.overrides, f"paths.runs={runs}"], params)
        start = time.perf_counter()
        result = train(cfg, restart=True)
        wall = time.perf_counter() - start
        curves = Path(result.run_dir) / "dvclive" / "plots" / "metrics"
        windows = [v for _, v in _curve(curves / "train" / "samples_per_second.tsv")]
        val_curve = _curve(curves / "val" / "abs_rel.tsv")
    t = cfg.train
    before = result.initial_val.get("abs_rel", math.nan)
    after = result.final_val.get("abs_rel", math.nan)
    best = result.best_val.get("abs_rel", math.nan)
    device = "cuda" if torch.cuda.is_available() else f"cpu ({torch.get_num_threads()} threads)"
    print(f"variant {cfg.variant}, profile {cfg.profile}, {t.width}x{t.height}, batch {cfg.batch_size}, "
          f"device {device}")
    print(f"steps: {result.steps} ({t.epochs} epochs x {result.steps // max(1, t.epochs)}), "
          f"outlier warm-up {t.outlier_warmup_steps} steps")
    print(f"samples/s: {result.samples_per_second:.2f} over all steps; median of the "
          f"{len(windows)} logging windows {statistics.median(windows):.2f} (robust to other load)")
    print(f"peak memory: {result.peak_memory_mb:.0f} MiB")
    print(f"val abs rel: step 0 {before:.4f} -> end {after:.4f} (best {best:.4f}, epoch "
          f"{result.best_epoch})")
    print("val abs rel by step: " + ", ".join(f"{step}: {value:.4f}" for step, value in val_curve))
    print(f"wall time: {wall:.1f} s (training, validation, checkpoints)")
    return 0


if __name__ == "__main__":
    sys.exit(main())
