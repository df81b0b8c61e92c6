"""What a pipeline notebook does, as library calls: resolve its profile, build and write its
tables, find its runs, draw its qualitative grid. The notebooks only narrate and display.

``results_dir`` None (the notebooks' smoke default under pytest) writes into a temporary folder;
metrics and runs are always read from where the pipeline's stages write them (``paths`` of
params.yaml, beside it).
"""

from __future__ import annotations

import json
import os
import tempfile
from dataclasses import dataclass
from pathlib import Path
from typing import Any, Mapping, Sequence

from dipe.config import (find_repo_root, load_config, load_params, pipeline_evaluated_runs,
                         pipeline_replicates)
from dipe.report.cli import profile_note, run_checks, training_notes, variant_labels
from dipe.report.paper import load_paper_numbers
from dipe.report.render import render_markdown, write_table
from dipe.report.runs import RunCheck
from dipe.report.tables import Table, build_tables
from dipe.report.variants import (VariantsTable, build_variants_table, load_variant_metrics,
                                  render_variants_markdown, write_variants_table)

__all__ = ["Stage", "open_stage"]


@dataclass(frozen=True)
class Stage:
    profile: str
    root: Path          # the repository (params.yaml's folder)
    results: Path       # where this notebook writes tables and figures
    metrics_root: Path  # where the evaluation stages wrote results/metrics/
    params: Mapping[str, Any]
    synthetic: bool

    @property
    def params_path(self) -> Path:
        return self.root / "params.yaml"

    def config(self, variant: str) -> Any:
        return load_config(variant, self.profile, params_path=self.params_path)

    def run_dir(self, variant: str) -> Path:
        return Path(self.config(variant).run_dir)

    def labels(self) -> dict[str, str]:
        return variant_labels(self.params)

    def run_checks(self) -> dict[str, RunCheck]:
        """variant -> whether its training learned, from the run folders present here."""
        return run_checks(self.params, self.profile, self.params_path)

    def tables(self, table_ids: Sequence[str]) -> list[Table]:
        """Build the tables from the metrics and write each as md/csv/tex under results/tables."""
        tables = build_tables(self.metrics_root, load_paper_numbers(), self.labels(), table_ids,
                              notes=[profile_note(self.profile, self.synthetic)],
                              replicates=pipeline_replicates(self.params),
                              variant_notes=training_notes(self.params, self.profile),
                              run_checks=self.run_checks(),
                              floor=(self.truth() or {}).get("floor"))
        for table in tables:
            write_table(table, self.results / "tables")
        return tables

    def figure_path(self, name: str) -> Path:
        """``<results>/figures/<name>``, its folder made."""
        folder = self.results / "figures"
        folder.mkdir(parents=True, exist_ok=True)
        return folder / name

    def truth(self) -> dict | None:
        """The truth metrics of this profile (``python -m dipe truth``), None where absent."""
        path = self.metrics_root / "metrics" / "truth" / f"{self.profile}.json"
        if not path.is_file():
            return None
        data = json.loads(path.read_text())
        return None if data.get("skipped") else data

    def variants(self, protocol: str) -> VariantsTable:
        """The variants evaluated under ``protocol`` that no paper row maps, beside the base
        row, written to ``results/tables/variants_<protocol>.{md,csv}``."""
        names, files = load_variant_metrics(self.metrics_root, protocol,
                                            pipeline_evaluated_runs(self.params, protocol))
        table = build_variants_table(load_paper_numbers(), protocol, self.params, files, names,
                                     self.labels(), pipeline_replicates(self.params),
                                     self.run_checks())
        write_variants_table(table, self.results / "tables")
        return table

    def markdown(self, table: Table | VariantsTable) -> str:
        if isinstance(table, VariantsTable):
            return render_variants_markdown(table)
        return render_markdown(table)

    def relative(self, path: str | Path) -> str:
        """``path`` relative to the repository where it lies inside it (what the notebooks print,
        so an executed notebook names no checkout path); other paths as they are."""
        path = Path(path).resolve()
        root = self.root.resolve()
        return os.path.relpath(path, root) if path.is_relative_to(root) else str(path)

    def table_variants(self, table_ids: Sequence[str]) -> tuple[list[str], list[str]]:
        """The variants reproducing rows of these tables (paper_numbers.yaml), in table order:
        (those defined in params.yaml, those that are not)."""
        paper = load_paper_numbers()
        wanted = list(dict.fromkeys(v for t in table_ids for v in paper.table(t).variants()))
        known = self.params.get("variants") or {}
        return [v for v in wanted if v in known], [v for v in wanted if v not in known]

    def runs(self, variants: Sequence[str]) -> dict[str, Path]:
        """label (``<variant>: <params.yaml label>``) -> run folder, for the curves."""
        labels = self.labels()
        return {f"{v}: {labels.get(v, v)}": self.run_dir(v) for v in variants}

    def qualitative(self, variants: Sequence[str], filename: str, protocol: str = "eigen",
                    count: int = 3, prefer_label: int | None = None) -> Path | None:
        """The grid (image, GT, one row per variant) written to ``results/figures/<filename>``;
        None (and nothing written) if a variant has no checkpoint yet."""
        from dipe.evaluate.predict import checkpoint_path
        from dipe.evaluate.qualitative import predict_samples
        from dipe.report.figures import GridSample, depth_grid_figure, save_figure

        cfgs = {self.labels().get(v, v): self.config(v) for v in variants}
        if not all(checkpoint_path(c).is_file() for c in cfgs.values()):
            return None
        samples = predict_samples(cfgs, protocol, count, prefer_label)
        grid = [GridSample(image=s.image, predictions=s.predictions, gt=s.depth_gt,
                           name=s.name if s.label_pixels is None
                           else f"{s.name} ({s.label_pixels} px of motion label {prefer_label})")
                for s in samples]
        return save_figure(depth_grid_figure(grid), self.results / "figures" / filename)


def open_stage(profile: str, results_dir: str | None) -> Stage:
    root = find_repo_root()
    params = load_params(root / "params.yaml")
    cfg = load_config("dipe", profile, params_path=root / "params.yaml")
    results = (Path(results_dir) if results_dir
               else Path(tempfile.mkdtemp(prefix="dipe-smoke-")))
    if not results.is_absolute():
        results = root / results
    return Stage(profile=cfg.profile, root=root, results=results,
                 metrics_root=Path(cfg.results_dir), params=params,
                 synthetic=bool(cfg.data.synthetic))
