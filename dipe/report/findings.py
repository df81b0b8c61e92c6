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
    if round(abs(a - b), decimals) == 0:
        verdict = f"equal to {decimals} decimals"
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
            f"({'lower' if lower else 'higher'} is better): {verdict}{overlap}."
            + _seed_sentence(row_a.cells[key], row_b.cells[key], name_a, name_b, decimals))


def _seed_sentence(cell_a, cell_b, name_a: str, name_b: str, decimals: int) -> str:
    """Whether the difference of the seed means exceeds the larger seed std (both need seeds)."""
    if cell_a.seed_mean is None or cell_b.seed_mean is None:
        missing = [n for n, c in ((name_a, cell_a), (name_b, cell_b)) if c.seed_mean is None]
        return f" (No seed spread for {', '.join(missing)}: one run each.)"
    diff = abs(cell_a.seed_mean - cell_b.seed_mean)
    spread = max(cell_a.seed_std, cell_b.seed_std)
    return (f" Over seeds: {cell_a.seed_mean:.{decimals}f} ± {cell_a.seed_std:.{decimals}f} "
            f"({cell_a.seed_count} runs) vs {cell_b.seed_mean:.{decimals}f} ± "
            f"{cell_b.seed_std:.{decimals}f} ({cell_b.seed_count} runs); the difference of the "
            f"means, {diff:.{decimals}f}, {'exceeds' if diff > spread else 'does not exceed'} "
            f"the larger seed std ({spread:.{decimals}f}).")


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
