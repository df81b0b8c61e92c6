"""A learning probe from the trainer itself (issue 12): train one variant exactly as its pipeline
stage does (``python -m dipe train``, the profile's settings plus ``--set`` overrides) into a
scratch run folder, and write its validation curve (the loop's abs rel on the validation subset,
BatchNorm in eval mode, after every epoch) as a probe file that ``dipe.report.probes`` reads:
``<out>.json`` (settings and rows ``{"step", "val40_eval", "train_loss"}``) and ``<out>.tsv``.

Unlike ``tools/probe_learning.py`` (which re-implements the loop to measure more things every few
steps), the numbers are the pipeline's own: a probe of the profile's recipe with ``--set
train.seed=1`` is what ``train@dipe_seed1`` gives.

    python tools/probe_trainer.py --variant dipe_seed1 --out results/probes/r_lr2e-4_s1 \\
        --set train.learning_rate=2e-4 [--runs /tmp/probe-runs]
    python tools/probe_trainer.py --from-run /tmp/probe-runs/mini/dipe_seed1 --out ...  # no training

Run two at a time on two cores with ``OMP_NUM_THREADS=1 taskset -c <core>``.
"""

from __future__ import annotations

import argparse
import json
import math
import tempfile
from pathlib import Path


def _curve(run_dir: Path, metric: str) -> list[tuple[int, float]]:
    from dipe.report.curves import curve_path, load_curve

    curve = load_curve(run_dir, metric)
    if curve is None:
        raise FileNotFoundError(f"{curve_path(run_dir, metric)}: no such curve "
                                f"(is {run_dir} a finished run folder?)")
    return curve


def probe_from_run(run_dir: Path) -> dict:
    """The probe of a finished run folder: its settings and validation curve (``done.json``, the
    dvclive curves), with the training loss averaged over each epoch's logged steps."""
    done = json.loads((run_dir / "done.json").read_text())
    val = _curve(run_dir, "val/abs_rel")
    loss = _curve(run_dir, "train/loss")
    rows, previous = [], 0
    for step, value in val:
        window = [v for s, v in loss if previous < s <= step]
        rows.append({"step": step, "val40_eval": value,
                     "train_loss": sum(window) / len(window) if window else math.nan})
        previous = step
    return {"variant": done.get("variant", run_dir.name), "profile": done.get("profile"),
            "source": "trainer (python -m dipe train)", "run_dir": str(run_dir),
            "config_train": done.get("config", {}).get("train", {}), "rows": rows}


def write_probe(probe: dict, out: Path, overrides: list[str]) -> None:
    from dipe.io import atomic_write_text

    probe = {**probe, "overrides": overrides}
    atomic_write_text(out.with_suffix(".json"), json.dumps(probe, indent=1, sort_keys=True) + "\n")
    lines = ["step\tval40_eval\ttrain_loss"]
    lines += [f"{r['step']}\t{r['val40_eval']:.6f}\t{r['train_loss']:.6f}" for r in probe["rows"]]
    atomic_write_text(out.with_suffix(".tsv"), "\n".join(lines) + "\n")


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.split("\n")[0])
    parser.add_argument("--variant", default="dipe")
    parser.add_argument("--profile", default=None)
    parser.add_argument("--out", required=True, help="probe path without suffix")
    parser.add_argument("--set", action="append", default=[], dest="overrides")
    parser.add_argument("--runs", default=None, help="scratch runs folder (default: a temporary one)")
    parser.add_argument("--from-run", default=None, help="a finished run folder: convert, do not train")
    args = parser.parse_args()
    out = Path(args.out)
    if args.from_run:
        write_probe(probe_from_run(Path(args.from_run)), out, args.overrides)
        return

    from dipe.config import load_config
    from dipe.train import train

    with tempfile.TemporaryDirectory(prefix="probe-runs-") as scratch:
        runs = Path(args.runs or scratch).resolve()
        cfg = load_config(args.variant, args.profile, [*args.overrides, f"paths.runs={runs}"])
        result = train(cfg, restart=True)
        write_probe(probe_from_run(Path(result.run_dir)), out, args.overrides)
    print(f"{out}.json: {args.variant} {' '.join(args.overrides)}")


if __name__ == "__main__":
    main()
