"""``python -m dipe report``: render every table (I-VI and the f-sweep) from ``results/metrics/``
into ``results/tables/`` (Markdown, CSV, LaTeX), and Fig. 3 from the DiPE run's snapshots into ``results/figures/``."""

from __future__ import annotations

import argparse
from pathlib import Path
from typing import Any, Mapping, Sequence

from dipe.config import (list_variants, load_config, load_params, pipeline_evaluated_runs,
                         pipeline_replicates, pipeline_runs, variant_train_by_profile)
from dipe.report.paper import load_paper_numbers, unknown_variants
from dipe.report.runs import RunCheck, check_runs

__all__ = ["add_arguments", "main", "variant_labels", "profile_note", "training_notes",
           "run_checks"]

WHAT = ("tables", "readme")


def add_arguments(parser: argparse.ArgumentParser) -> None:
    from dipe.cli import add_common

    add_common(parser, variant=False)
    parser.add_argument("what", nargs="?", choices=WHAT, default="tables",
                        help="tables: every table and Fig. 3 from results/ (the default); readme: "
                             "rewrite README.md's generated blocks from results/tables/")
    parser.add_argument("--tables", nargs="*", default=None, metavar="ID",
                        help="tables to render (I II III IV V VI f_sweep; default: all)")
    parser.add_argument("--fig3-variant", default="dipe",
                        help="the run whose snapshots make Fig. 3 (default: %(default)s)")
    parser.add_argument("--no-figures", action="store_true", help="render the tables only")


def variant_labels(params: Mapping[str, Any]) -> dict[str, str]:
    """variant -> its params.yaml ``label`` (the base method's label where it sets none)."""
    base = (params.get("method") or {}).get("label") or ""
    labels = {name: str((block or {}).get("label") or base or name)
              for name, block in (params.get("variants") or {}).items()}
    for variant, runs in pipeline_replicates(params).items():
        labels.update({run: labels[variant] for run in runs})
    return labels


def profile_note(profile: str, synthetic: bool) -> str:
    text = f"Reproduced under the `{profile}` profile"
    if synthetic:
        text += (" on the embedded synthetic world: the paper's numbers are on real KITTI/Cityscapes,"
                 " so compare the ordering of the rows, not the values")
    return text + "."


def training_notes(params: Mapping[str, Any], profile: str) -> dict[str, str]:
    """variant -> a table note for each variant that trains with settings of its own under
    ``profile`` (``variants.<v>.train_by_profile.<profile>``), e.g. another rate in a short run."""
    labels = variant_labels(params)
    notes = {}
    for name in params.get("variants") or {}:
        own = variant_train_by_profile(params, name, profile)
        if own:
            settings = ", ".join(f"{key} {value}" for key, value in own.items())
            notes[name] = (f"{labels[name]} (`{name}`) trains under `{profile}` with {settings} "
                           f"(variants.{name}.train_by_profile).")
    return notes


def run_checks(params: Mapping[str, Any], profile: str | None, params_path: str | Path,
               overrides: Sequence[str] = ()) -> dict[str, RunCheck]:
    """run -> whether its training learned (:mod:`dipe.report.runs`), for every run the pipeline
    trains (``pipeline.train`` and the seed runs), from its run folder under ``profile``."""
    return check_runs({v: load_config(v, profile, list(overrides), params_path).run_dir
                       for v in pipeline_runs(params)})


def _readme(args: argparse.Namespace) -> int:
    from dipe.report.readme import update_readme

    root = Path(args.params).resolve().parent
    changed = update_readme(root / "README.md", root / "results")
    print(f"{'rewrote' if changed else 'up to date:'} {root / 'README.md'}")
    return 0


def main(args: argparse.Namespace) -> int:
    if args.what == "readme":
        return _readme(args)
    from dipe.report.figures import FIG3_FILENAME, load_snapshots, save_fig3
    from dipe.report.render import write_tables
    from dipe.report.tables import build_tables
    from dipe.report.variants import build_variants_table, load_variant_metrics, write_variants_table

    params = load_params(args.params)
    cfg = load_config(args.fig3_variant, args.profile, args.overrides, args.params)
    paper = load_paper_numbers()
    unknown = unknown_variants(paper, list_variants(params))
    if unknown:
        print(f"warning: paper rows map to variants not in {args.params}: {', '.join(unknown)} "
              "(their rows show —)")
    checks = run_checks(params, cfg.profile, args.params, args.overrides)
    tables = build_tables(cfg.results_dir, paper, variant_labels(params), args.tables,
                          notes=[profile_note(cfg.profile, cfg.data.synthetic)],
                          replicates=pipeline_replicates(params),
                          variant_notes=training_notes(params, cfg.profile), run_checks=checks)
    paths = write_tables(cfg.results_dir, tables)
    protocols = dict.fromkeys(t.protocol for t in tables)
    for protocol in protocols:
        names, files = load_variant_metrics(cfg.results_dir, protocol,
                                            pipeline_evaluated_runs(params, protocol))
        variants = build_variants_table(paper, protocol, params, files, names, variant_labels(params),
                                        pipeline_replicates(params), checks)
        paths += write_variants_table(variants, Path(cfg.results_dir) / "tables")
    for path in paths:
        print(f"wrote {path}")
    if not args.no_figures:
        snapshots = load_snapshots(cfg.run_dir)
        if snapshots:
            print(f"wrote {save_fig3(snapshots, cfg.results_dir)}")
        else:
            print(f"Fig. 3 skipped: no snapshots in {Path(cfg.run_dir) / 'snapshots'} "
                  f"(train `{args.fig3_variant}` first); {FIG3_FILENAME} not written")
    return 0
