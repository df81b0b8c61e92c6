"""Keep the headline metrics of an earlier committed pipeline run, read from git history.

The pipeline overwrites ``results/metrics/`` on every run, so the figures of an earlier run of the
same code (on another machine, say) are only in git. This writes them into one JSON under
``experiments/results/``, with the commit and the machine they came from, so that a notebook can set
them beside the current run's without reading git at run time::

    ./run.sh python experiments/snapshot_run_metrics.py --rev fb27643 \
        --machine "Intel Xeon @ 2.00 GHz, 2 cores" --out experiments/results/pipeline_run_fb27643.json

Per variant: the Eigen protocol's abs rel and a1 (``results/metrics/eigen/<variant>.json``) and
the regions protocol's background and dynamic abs rel (``results/metrics/regions/<variant>.json``).
"""

from __future__ import annotations

import argparse
import json
import subprocess
import sys
from pathlib import Path

from probes import headline_metrics

REPO = Path(__file__).resolve().parents[1]


def _git(*args: str) -> str:
    done = subprocess.run(["git", *args], cwd=REPO, capture_output=True, text=True)
    if done.returncode != 0:
        raise SystemExit(f"git {' '.join(args)}: {done.stderr.strip()}")
    return done.stdout


def _metrics_at(rev: str, protocol: str) -> dict[str, dict]:
    """``{variant: metrics JSON}`` of ``results/metrics/<protocol>/`` at ``rev``."""
    folder = f"results/metrics/{protocol}/"
    names = [n for n in _git("ls-tree", "--name-only", rev, folder).split() if n.endswith(".json")]
    return {Path(n).stem: json.loads(_git("show", f"{rev}:{n}")) for n in names}


def snapshot(rev: str, machine: str) -> dict:
    commit = _git("rev-parse", rev).strip()
    eigen = _metrics_at(commit, "eigen")
    regions = _metrics_at(commit, "regions")
    profiles = {data["profile"] for data in eigen.values()}
    if len(profiles) != 1:
        raise SystemExit(f"{commit[:7]}: results/metrics/eigen/ holds profiles {sorted(profiles)}, not one")
    rows = []
    for variant in sorted(eigen):
        rows.append({"variant": variant, **headline_metrics(eigen[variant], regions.get(variant))})
    return {"what": f"the headline metrics of the pipeline run committed at {commit[:7]} ({machine})",
            "commit": commit, "machine": machine, "profile": profiles.pop(),
            "command": f"experiments/snapshot_run_metrics.py --rev {rev} --machine {machine!r}",
            "rows": rows}


def main(argv: list[str] | None = None) -> int:
    parser = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    parser.add_argument("--rev", required=True, help="the commit whose results/metrics/ to read")
    parser.add_argument("--machine", required=True, help="the CPU (or GPU) that run was made on")
    parser.add_argument("--out", required=True, type=Path)
    args = parser.parse_args(argv)
    data = snapshot(args.rev, args.machine)
    args.out.write_text(json.dumps(data, indent=1) + "\n")
    print(f"{len(data['rows'])} variants of {data['commit'][:7]} -> {args.out}")
    return 0


if __name__ == "__main__":
    sys.exit(main())
