"""Does the Cityscapes rows' fragility on ``mini`` come from the size of its Cityscapes world, or
from the camera matrix they train with?

``mini``'s world holds 10 Cityscapes training snippets (2 cities x 5; 260 samples), 5 validation
frames and 10 test frames. This trains ``cs_dipe_no_outlier`` (the row that failed one seed in ten)
at the pipeline's settings on ``mini``'s world and on a probe world whose Cityscapes part has six
times the snippets (``synthetic.cityscapes.snippets_per_city=30``: 60 training snippets, 30
validation and 60 test frames; its KITTI part cut down, unused here), and scores every run on both
worlds' test frames, so that what the training set does is told apart from what the few test
frames do. Each world's rows train with the authors' fixed Cityscapes K (``method.intrinsics:
nominal``, the pipeline's; principal point at x = 0.5 of the width, where the authors' loader
defines cx = 1096.98 of 2048, 0.536, and leaves it unused) and with each image's own calibration
(``calibrated``: the world's camera, cx 0.536).

    python -m dipe synth --profile mini --set synthetic.cityscapes.snippets_per_city=30 \\
        --set synthetic.kitti.train_drives=8 --set synthetic.kitti.val_drives=4 \\
        --set synthetic.kitti.test_drives=4 --set data.root=data/synthetic/cs_probe
    python experiments/cityscapes_world_size.py train --world probe --seeds 0 1 2 3 4
    python experiments/cityscapes_world_size.py train --world mini --intrinsics calibrated --seeds 4
    python experiments/cityscapes_world_size.py evaluate
    python experiments/cityscapes_world_size.py report

Runs: ``runs/fragile/cs_dipe_no_outlier_seed<N>_<tag>_avx2`` (``fragile_rows.py``'s layout; the
tag ``rerun`` on mini's world, ``probe30`` on the probe, ``_calib`` appended for calibrated); scores under ``runs/fragile/cs_eval``;
the report goes to ``experiments/results/cityscapes_world_size.json``, whose rows of runs that are
no longer here are kept (a world that is not here is not scored).
"""

from __future__ import annotations

import argparse
import json
import os
import subprocess
import sys
from pathlib import Path
from typing import Sequence

REPO = Path(__file__).resolve().parents[1]
sys.path.insert(0, str(REPO / "experiments"))
sys.path.insert(0, str(REPO))

import fragile_rows  # noqa: E402

ROW = "cs_dipe_no_outlier"
WORLDS = {"mini": "data/synthetic/mini", "probe": "data/synthetic/cs_probe"}
INTRINSICS = ("nominal", "calibrated")
TAGS = {"rerun": ("mini", "nominal"), "calib": ("mini", "calibrated"),
        "probe30": ("probe", "nominal"), "probe30_calib": ("probe", "calibrated")}
"""A run's tag: (the world it trained on, its camera matrix)."""
SCORES = REPO / "runs" / "fragile" / "cs_eval"
OUT = REPO / "experiments" / "results" / "cityscapes_world_size.json"


def tag_of(world: str, intrinsics: str) -> str:
    return next(tag for tag, key in TAGS.items() if key == (world, intrinsics))


def trained_runs() -> list[tuple[str, int, Path]]:
    """(tag, seed, runs folder) of every run of :data:`TAGS`."""
    runs = []
    for tag in TAGS:
        for folder in sorted(fragile_rows.RUNS.glob(f"{ROW}_seed*_{tag}_avx2")):
            seed = int(folder.name.split("_seed")[1].split("_")[0])
            if folder.name == fragile_rows.run_name(ROW, seed, "avx2", tag):  # not ..._probe30_calib for _calib
                runs.append((tag, seed, folder))
    return runs


def train(world: str, intrinsics: str, seeds: Sequence[int]) -> int:
    root = WORLDS[world]
    return max(fragile_rows.train(ROW, seed, "avx2", "mini", [f"data.root={root}",
                                  f"method.intrinsics={intrinsics}"], tag_of(world, intrinsics), None)
               for seed in seeds)


def evaluate() -> int:
    """Every trained run's last checkpoint on each world's Cityscapes test frames."""
    codes = []
    for tag, seed, folder in trained_runs():
        intrinsics = TAGS[tag][1]
        for tested, root in WORLDS.items():
            if not (REPO / root).is_dir():
                print(f"evaluate: {root} is not here; {tag}_seed{seed} is not scored on the {tested} world")
                continue
            out = SCORES / f"{tag}_seed{seed}_on_{tested}"
            if (out / "metrics" / "cityscapes" / f"{ROW}_seed{seed}.json").is_file():
                continue
            command = [sys.executable, "-m", "dipe", "evaluate", "--profile", "mini", "--variant",
                       f"{ROW}_seed{seed}", "--protocol", "cityscapes", "--quiet",
                       "--set", f"paths.runs={folder}", "--set", f"paths.results={out}",
                       "--set", f"data.root={root}", "--set", f"method.intrinsics={intrinsics}"]
            codes.append(subprocess.run(command, cwd=REPO, env={**os.environ, "DIPE_KERNELS": "avx2"}).returncode)
    return max(codes, default=0)


def report() -> dict:
    """The rows of every finished run here, over the report's earlier rows (runs not here keep theirs)."""
    from dipe.report.curves import load_curve
    from dipe.report.runs import check_run

    rows = json.loads(OUT.read_text()) if OUT.is_file() else {}
    for tag, seed, folder in trained_runs():
        trained, intrinsics = TAGS[tag]
        run_dir = folder / "mini" / f"{ROW}_seed{seed}"
        if not (run_dir / "done.json").is_file():
            continue  # still training
        check = check_run(ROW, run_dir)
        curve = [value for _, value in (load_curve(run_dir, "val/abs_rel") or [])]
        late = curve[3:]  # epochs 3-6
        swing = max(abs(b - a) for a, b in zip(late, late[1:])) if len(late) > 1 else None
        entry = {"world": trained, "intrinsics": intrinsics, "seed": seed, "status": check.status, "val_curve": curve,
                 "largest_late_swing": swing, "test": {}}
        name = f"{tag}_seed{seed}"
        previous = rows.get(name, {})
        same_run = previous.get("val_curve") == curve
        for tested in WORLDS:
            path = SCORES / f"{tag}_seed{seed}_on_{tested}" / "metrics" / "cityscapes" / f"{ROW}_seed{seed}.json"
            if path.is_file():
                scores = json.loads(path.read_text())
                regions = scores["regions"]
                entry["test"][tested] = {"images": scores["num_images"], **{
                    region: regions[region]["metrics"]["abs_rel"] for region in ("background", "objects")},
                    **{f"{region}_bias": regions[region]["bias"]["median_log_ratio"]
                       for region in ("background", "objects")}}
            elif same_run and previous.get("test", {}).get(tested):
                entry["test"][tested] = previous["test"][tested]  # scored before on a world not here now
        rows[name] = entry
    return rows


def main(argv: Sequence[str] | None = None) -> int:
    parser = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    sub = parser.add_subparsers(dest="command", required=True)
    run = sub.add_parser("train")
    run.add_argument("--world", choices=sorted(WORLDS), required=True)
    run.add_argument("--intrinsics", choices=sorted(INTRINSICS), default="nominal")
    run.add_argument("--seeds", type=int, nargs="+", default=[0, 1, 2, 3, 4])
    sub.add_parser("evaluate")
    sub.add_parser("report")
    args = parser.parse_args(argv)
    if args.command == "train":
        return train(args.world, args.intrinsics, args.seeds)
    if args.command == "evaluate":
        return evaluate()
    rows = report()
    OUT.write_text(json.dumps(rows, indent=1) + "\n")
    print(f"{'run':20s} {'status':9s} {'val: start -> end':18s} {'late swing':>10s}   test abs rel "
          "background / objects on mini's 10 and the probe's 60 frames")
    for name, entry in rows.items():
        curve = entry["val_curve"]
        tests = "   ".join(f"{w}: {t['background']:.3f} / {t['objects']:.3f}" for w, t in entry["test"].items())
        swing = entry["largest_late_swing"]
        print(f"{name:20s} {entry['status']:9s} {curve[0]:.3f} -> {curve[-1]:.3f}     "
              f"{swing if swing is None else format(swing, '.3f'):>10}   {tests}")
    return 0


if __name__ == "__main__":
    sys.exit(main())
