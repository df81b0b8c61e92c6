"""Sentences computed from a built table: what the notebooks say about their numbers. Nothing
here knows a result in advance; every sentence is built from the values it quotes."""

from __future__ import annotations

from dipe.report.tables import Table

__all__ = ["LOWER_IS_BETTER", "compare_rows", "best_row"]

LOWER_IS_BETTER = {"abs_rel": True, "sq_rel": True, "rmse": True, "rmse_log": True,
                   "a1": False, "a2": False, "a3": False, "silog": True, "irmse": True,
                   "ate_mean": True}


def _value(table: Table, variant: str, key: str, region: str | None) -> float | None:
    return table.row(variant=variant, region=region).cells[key].reproduced


def compare_rows(table: Table, variant: str, other: str, key: str = "abs_rel",
                 region: str | None = None, decimals: int = 3) -> str:
    """"<variant label>'s abs_rel (on <region>) is X vs Y for <other label>: ... better." """
    a, b = _value(table, variant, key, region), _value(table, other, key, region)
    row_a = table.row(variant=variant, region=region)
    row_b = table.row(variant=other, region=region)
    name_a, name_b = row_a.variant_label or variant, row_b.variant_label or other
    where = f" on {region} pixels" if region else ""
    if a is None or b is None:
        lacking = ", ".join(v for v, x in ((variant, a), (other, b)) if x is None)
        return f"No comparison of {key}{where}: no metrics for {lacking}."
    lower = LOWER_IS_BETTER.get(key.rsplit("/", 1)[-1], True)
    if a == b:
        verdict = "the same"
    else:
        better = (a < b) == lower
        verdict = f"{name_a if better else name_b} is better by {abs(a - b):.{decimals}f}"
    interval = row_a.cells[key].interval
    overlap = ""
    if interval is not None:
        inside = interval[0] <= b <= interval[1]
        overlap = (f"; {name_b}'s value lies {'inside' if inside else 'outside'} "
                   f"{name_a}'s 95 % interval ({interval[0]:.{decimals}f}–{interval[1]:.{decimals}f})")
    return (f"{name_a}'s {key}{where} is {a:.{decimals}f} vs {b:.{decimals}f} for {name_b} "
            f"({'lower' if lower else 'higher'} is better): {verdict}{overlap}.")


def best_row(table: Table, key: str = "abs_rel", region: str | None = None,
             decimals: int = 3) -> str:
    """Which reproduced row has the best ``key`` (among rows with a value)."""
    rows = [r for r in table.rows if r.variant and r.region == region
            and r.cells[key].reproduced is not None]
    if not rows:
        return f"No reproduced {key} in {table.title.split(':')[0]} yet."
    lower = LOWER_IS_BETTER.get(key.rsplit("/", 1)[-1], True)
    best = (min if lower else max)(rows, key=lambda r: r.cells[key].reproduced)
    return (f"Best {key} among our rows: {best.label} (`{best.variant}`) with "
            f"{best.cells[key].reproduced:.{decimals}f}, of {len(rows)} reproduced rows.")
