"""A learning probe from the trainer itself: train one variant exactly as its pipeline
stage does (``python -m dipe train``, the profile's settings plus ``--set`` overrides) into a
scratch run folder, and write its validation curve (the loop's abs rel on the validation subset,
BatchNorm in eval mode, after every epoch) as a probe file that ``experiments/probes.py`` reads:
``<out>.json`` (settings and rows ``{"step", "val40_eval", "train_loss"}``) and ``<out>.tsv``.

Unlike ``experiments/probe_learning.py`` (which re-implements the loop to measure more things every few
steps), the numbers are the pipeline's own: a probe of the profile's recipe with ``--set
train.seed=1`` is what ``train@dipe_seed1`` gives.

    python experiments/probe_trainer.py --variant dipe_seed1 --out experiments/results/r_lr2e-4_s1 \\
        --set train.learning_rate=2e-4 [--runs /tmp/probe-runs]
    python experiments/probe_trainer.py --from-run /tmp/probe-runs/mini/dipe_seed1 --out ...  # no training

Run two at a time on two cores with ``OMP_NUM_THREADS=1 taskset -c <core>``.

Every training probe also records the gradient's global L2 norm at each step (all parameters of
the trainer's one Adam optimiser, before its step) as ``grad_norm`` in the JSON, which leaves the
training untouched. ``--clip-grad-norm X`` additionally clips it to X before each Adam step
(``torch.nn.utils.clip_grad_norm_``): a probe of a remedy that the trainer does not offer (the
authors' recipe does not clip), recorded in the probe's overrides as ``probe:clip_grad_norm=X``.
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


class GradientNorms:
    """While active, wraps ``torch.optim.Adam.step``: records the global L2 norm of the gradients
    of the optimiser's parameters (one value per call, i.e. per training step) and, with
    ``clip`` set, scales them to at most ``clip`` first."""

    def __init__(self, clip: float | None = None):
        self.clip, self.norms = clip, []

    def __enter__(self) -> "GradientNorms":
        import torch
        from torch.nn.utils import clip_grads_with_norm_, get_total_norm

        self._adam, original = torch.optim.Adam, torch.optim.Adam.step
        probe = self

        def step(optimizer, *args, **kwargs):
            params = [p for g in optimizer.param_groups for p in g["params"] if p.grad is not None]
            norm = get_total_norm([p.grad for p in params])
            if probe.clip is not None:
                clip_grads_with_norm_(params, probe.clip, norm)
            probe.norms.append(float(norm))
            return original(optimizer, *args, **kwargs)

        self._adam.step, self._original = step, original
        return self

    def __exit__(self, *exc) -> None:
        self._adam.step = self._original


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.split("\n")[0])
    parser.add_argument("--variant", default="dipe")
    parser.add_argument("--profile", default=None)
    parser.add_argument("--out", required=True, help="probe path without suffix")
    parser.add_argument("--set", action="append", default=[], dest="overrides")
    parser.add_argument("--runs", default=None, help="scratch runs folder (default: a temporary one)")
    parser.add_argument("--from-run", default=None, help="a finished run folder: convert, do not train")
    parser.add_argument("--clip-grad-norm", type=float, default=None,
                        help="clip the gradient's global norm to this before each Adam step (a probe patch)")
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
        with GradientNorms(args.clip_grad_norm) as gradients:
            result = train(cfg, restart=True)
        overrides = args.overrides + ([f"probe:clip_grad_norm={args.clip_grad_norm:g}"]
                                      if args.clip_grad_norm is not None else [])
        probe = probe_from_run(Path(result.run_dir))
        probe["grad_norm"] = [round(n, 6) for n in gradients.norms]
        write_probe(probe, out, overrides)
    print(f"{out}.json: {args.variant} {' '.join(overrides)}")


if __name__ == "__main__":
    main()
