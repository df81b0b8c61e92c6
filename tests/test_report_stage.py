"""Notebook helpers: validation curves from dvclive logs, the picking of qualitative samples."""

from __future__ import annotations

from types import SimpleNamespace

import numpy as np
import pytest

from dipe.report.curves import curve_path, curves_figure, figure_png, load_curve


def _write_curve(run_dir, metric, points):
    path = curve_path(run_dir, metric)
    path.parent.mkdir(parents=True, exist_ok=True)
    leaf = metric.rsplit("/", 1)[-1]
    path.write_text("timestamp\tstep\t" + leaf + "\n"
                    + "".join(f"{1000 + s}\t{s}\t{v}\n" for s, v in points))


def test_curves_read_the_dvclive_tsv(tmp_path):
    _write_curve(tmp_path / "a", "val/abs_rel", [(0, 0.5), (60, 0.45), (120, 0.4)])
    assert load_curve(tmp_path / "a", "val/abs_rel") == [(0, 0.5), (60, 0.45), (120, 0.4)]
    assert load_curve(tmp_path / "b", "val/abs_rel") is None
    fig, absent = curves_figure({"a": tmp_path / "a", "b": tmp_path / "b"})
    assert absent == ["b"]
    line, = fig.axes[0].get_lines()
    assert list(line.get_xdata()) == [0, 60, 120] and list(line.get_ydata()) == [0.5, 0.45, 0.4]
    assert figure_png(fig).startswith(b"\x89PNG")
    assert curves_figure({"b": tmp_path / "b"}) == (None, ["b"])


def test_a_curve_with_other_columns_is_a_clear_error(tmp_path):
    path = curve_path(tmp_path, "val/abs_rel")
    path.parent.mkdir(parents=True)
    path.write_text("timestamp\tstep\trmse\n1\t0\t3.0\n")
    with pytest.raises(ValueError, match="abs_rel.tsv: expected the columns 'step' and 'abs_rel'"):
        load_curve(tmp_path, "val/abs_rel")


def test_pick_samples_prefers_the_label_with_most_pixels():
    from dipe.evaluate.qualitative import pick_samples

    def sample(name, pixels):
        labels = np.zeros((4, 5), np.uint8)
        labels.flat[:pixels] = 2
        return SimpleNamespace(name=name, motion_labels=labels)

    samples = [sample("a", 1), sample("b", 7), sample("c", 0), sample("d", 7)]
    assert [s.name for s in pick_samples(samples, 2)] == ["a", "b"]
    assert [s.name for s in pick_samples(samples, 3, prefer_label=2)] == ["b", "d", "a"]
    with pytest.raises(ValueError, match="count must be >= 1"):
        pick_samples(samples, 0)
    with pytest.raises(ValueError, match="x: no motion labels"):
        pick_samples([SimpleNamespace(name="x", motion_labels=None)], 1, prefer_label=2)
