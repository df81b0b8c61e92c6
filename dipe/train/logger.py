"""Training curves the DVC way: a thin layer over dvclive writing ``<run_dir>/dvclive/``
(``metrics.json``, the summary ``dvc metrics``/``dvc exp show`` read, and ``plots/metrics/**.tsv``,
the curves ``dvc plots`` draws), with the global optimisation step as the x axis.

dvclive is told not to write a ``dvc.yaml`` or save experiments itself: the pipeline's ``dvc.yaml``
declares these files. On resume the curves are cut back to the checkpoint's step first, so points
logged after the last checkpoint by a killed run are not duplicated.
"""

from __future__ import annotations

import json
import math
from pathlib import Path
from typing import Mapping

__all__ = ["RunLogger", "NullLogger", "truncate_curves"]


class NullLogger:
    """The logger of ranks other than 0: accepts everything, writes nothing."""

    def log(self, step: int, values: Mapping[str, float]) -> None:
        pass

    def close(self) -> None:
        pass


class RunLogger(NullLogger):
    """Logs scalar metrics at a step; ``values`` names are paths like ``"train/loss"``."""

    def __init__(self, directory: str | Path, resume_step: int | None = None):
        from dvclive import Live

        self.directory = Path(directory)
        if resume_step is not None:
            truncate_curves(self.directory, resume_step)
        self._live = Live(str(self.directory), resume=resume_step is not None, save_dvc_exp=False,
                          dvcyaml=None, report=None)

    def log(self, step: int, values: Mapping[str, float]) -> None:
        self._live.step = int(step)
        for name, value in values.items():
            value = float(value)
            if math.isfinite(value):
                self._live.log_metric(name, value)
        self._live.make_summary()

    def close(self) -> None:
        self._live.make_summary()


def truncate_curves(directory: str | Path, max_step: int) -> None:
    """Drop every curve point with ``step > max_step`` from ``<directory>/plots/metrics/**.tsv``
    and the summary's step, so a resumed run continues the curves where its checkpoint left off."""
    directory = Path(directory)
    for tsv in sorted((directory / "plots" / "metrics").rglob("*.tsv")):
        lines = tsv.read_text().splitlines()
        if not lines:
            continue
        header = lines[0].split("\t")
        if "step" not in header:
            raise ValueError(f"{tsv}: a dvclive curve without a 'step' column")
        col = header.index("step")
        kept = [lines[0]] + [ln for ln in lines[1:] if ln and int(ln.split("\t")[col]) <= max_step]
        tsv.write_text("\n".join(kept) + "\n")
    summary = directory / "metrics.json"
    if summary.is_file():
        data = json.loads(summary.read_text())
        data["step"] = int(max_step)
        summary.write_text(json.dumps(data, indent=4) + "\n")
