"""What every stage notebook shows, as one call each: the validation curves of a table's
variants, its tables, a qualitative grid. The notebooks narrate; these render through IPython's
display (the notebooks' kernel) and print what is missing instead of failing on it."""

from __future__ import annotations

from pathlib import Path
from typing import Any, Sequence

from dipe.report.curves import curves_figure, figure_png

__all__ = ["show_curves", "show_replicate_curves", "show_tables", "show_grid"]


def _display_curves(stage: Any, variants: Sequence[str], metric: str) -> None:
    """One figure of the ``metric`` curves of ``variants``; names the runs without one."""
    from IPython.display import Image, display

    fig, absent = curves_figure(stage.runs(variants), metric)
    if fig is not None:
        display(Image(data=figure_png(fig)))
    if absent:
        print("no curve yet (not trained under this profile):", ", ".join(absent))


def show_curves(stage: Any, table_ids: Sequence[str], metric: str = "val/abs_rel") -> None:
    """The ``metric`` curves (dvclive) of every variant the tables ``table_ids`` name."""
    variants, undefined = stage.table_variants(table_ids)
    if undefined:
        print("not in params.yaml (rows show —):", ", ".join(undefined))
    _display_curves(stage, variants, metric)


def show_replicate_curves(stage: Any, metric: str = "val/abs_rel") -> None:
    """The ``metric`` curves of each seed-replicated variant (``pipeline.replicates``) next to
    its replicates: one figure per base variant."""
    from dipe.config import pipeline_replicates

    replicates = pipeline_replicates(stage.params)
    if not replicates:
        print("no seed replicates in params.yaml (pipeline.replicates)")
    for base, names in replicates.items():
        _display_curves(stage, [base, *names], metric)


def show_tables(stage: Any, table_ids: Sequence[str]) -> dict[str, Any]:
    """Build, write and display the tables ``table_ids``; returns them by id."""
    from IPython.display import Markdown, display

    tables = stage.tables(table_ids)
    for table in tables:
        display(Markdown(stage.markdown(table)))
    return {t.id: t for t in tables}


def show_grid(stage: Any, variants: Sequence[str], filename: str, **kwargs: Any) -> Path | None:
    """Draw and display the qualitative grid of ``variants`` (``stage.qualitative``)."""
    from IPython.display import Image, display

    path = stage.qualitative(variants, filename, **kwargs)
    if path is None:
        print(f"{filename} not drawn: a variant of {list(variants)} has no checkpoint yet")
    else:
        display(Image(filename=str(path)))
    return path
