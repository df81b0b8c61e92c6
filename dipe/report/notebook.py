"""What every stage notebook shows, as one call each: the validation curves of a table's
variants, its tables, a qualitative grid. The notebooks narrate; these render through IPython's
display (the notebooks' kernel) and print what is missing instead of failing on it.

Images and Markdown are published as their own MIME type only (``show_png``,
``show_markdown``), so an executed notebook carries no ``<IPython.core.display.Image object>``
text beside them, and a cell that ends with ``show_grid`` echoes no path."""

from __future__ import annotations

import base64
from pathlib import Path
from typing import Any, Sequence

from dipe.report.curves import curves_figure, figure_png

__all__ = ["show_png", "show_image", "show_markdown", "show_curves", "show_replicate_curves",
           "show_tables", "show_variants", "show_grid"]


def show_png(png: bytes) -> None:
    """Display PNG bytes (image/png only)."""
    from IPython.display import display

    display({"image/png": base64.b64encode(png).decode("ascii")}, raw=True)


def show_image(path: str | Path) -> None:
    """Display the PNG file ``path``."""
    show_png(Path(path).read_bytes())


def show_markdown(text: str) -> None:
    """Display Markdown (text/markdown only)."""
    from IPython.display import display

    display({"text/markdown": text}, raw=True)


def _display_curves(stage: Any, variants: Sequence[str], metric: str) -> None:
    """One figure of the ``metric`` curves of ``variants``; names the runs without one."""
    fig, absent = curves_figure(stage.runs(variants), metric)
    if fig is not None:
        show_png(figure_png(fig))
    if absent:
        print("no curve yet (not trained under this profile):", ", ".join(absent))


def show_curves(stage: Any, table_ids: Sequence[str], metric: str = "val/abs_rel") -> None:
    """The ``metric`` curves (dvclive) of every variant the tables ``table_ids`` name."""
    variants, undefined = stage.table_variants(table_ids)
    if undefined:
        print("not in params.yaml (rows show —):", ", ".join(undefined))
    _display_curves(stage, variants, metric)


def show_replicate_curves(stage: Any, metric: str = "val/abs_rel") -> None:
    """The ``metric`` curves of each variant trained at more seeds (``pipeline.seeds``) next to
    its replicates: one figure per base variant."""
    from dipe.config import pipeline_replicates

    replicates = pipeline_replicates(stage.params)
    if not replicates:
        print("no seed runs in params.yaml (pipeline.seeds)")
    for base, names in replicates.items():
        _display_curves(stage, [base, *names], metric)


def show_tables(stage: Any, table_ids: Sequence[str]) -> dict[str, Any]:
    """Build, write and display the tables ``table_ids``; returns them by id."""
    tables = stage.tables(table_ids)
    for table in tables:
        show_markdown(stage.markdown(table))
    return {t.id: t for t in tables}


def show_variants(stage: Any, protocol: str) -> Any:
    """Write and display ``variants_<protocol>``: the variants evaluated under ``protocol`` that
    no paper row maps (a new ablation, the seed replicates), beside the base row."""
    table = stage.variants(protocol)
    show_markdown(stage.markdown(table))
    return table


def show_grid(stage: Any, variants: Sequence[str], filename: str, **kwargs: Any) -> None:
    """Draw, write and display the qualitative grid of ``variants`` (``stage.qualitative``)."""
    path = stage.qualitative(variants, filename, **kwargs)
    if path is None:
        print(f"{filename} not drawn: a variant of {list(variants)} has no checkpoint yet")
    else:
        show_image(path)
