"""Fig. 3 (photometric-error distribution) and the qualitative depth grid."""

from __future__ import annotations

import matplotlib

matplotlib.use("Agg")

import numpy as np  # noqa: E402
import pytest  # noqa: E402

from dipe.report.figures import (ErrorSnapshot, GridSample, _spread, depth_grid_figure,  # noqa: E402
                                 disparity_image, error_distribution_figure, find_snapshots,
                                 load_snapshots, save_fig3, save_figure, snapshot_from_arrays)

PNG_MAGIC = b"\x89PNG\r\n\x1a\n"


def _snapshot(label="s", bounds=(0.195, 0.595), mu=0.3, sigma=0.1):
    errors = (np.arange(100, dtype=np.float32) / 100).reshape(2, 5, 10)  # 0.00 .. 0.99
    return ErrorSnapshot(errors=errors, mu=mu, sigma=sigma, bounds=bounds, label=label)


def _vertical_lines(ax):
    return sorted(float(line.get_xdata()[0]) for line in ax.get_lines())


def test_fig3_draws_the_bounds_and_the_kept_share():
    snaps = [_snapshot("before training"), _snapshot("after epoch 2", (0.095, 0.305), 0.2),
             _snapshot("end", (-0.1, 1.5), 0.5)]
    fig = error_distribution_figure(snaps)
    axes = fig.get_axes()
    assert len(axes) == 3
    assert _vertical_lines(axes[0]) == pytest.approx([0.195, 0.3, 0.595])
    assert _vertical_lines(axes[1]) == pytest.approx([0.095, 0.2, 0.305])
    # values 0.20..0.59 lie strictly inside (0.195, 0.595): 40 of 100
    assert "before training" in axes[0].get_title() and "40% of pixels" in axes[0].get_title()
    assert "21% of pixels" in axes[1].get_title()  # 0.10 .. 0.30
    assert "100% of pixels" in axes[2].get_title()
    # every error value is counted: the density integrates to one over the shared bins
    heights = [p.get_height() for p in axes[0].patches]
    widths = [p.get_width() for p in axes[0].patches]
    assert float(np.dot(heights, widths)) == pytest.approx(1.0)
    assert axes[0].get_xlim()[1] >= 1.5  # the axis covers the largest upper bound
    legend = [t.get_text() for t in axes[0].get_legend().get_texts()]
    assert legend[0].startswith("μ − 1σ") and legend[1].startswith("μ + 0.5σ")


def test_fig3_rejects_empty_input():
    with pytest.raises(ValueError, match="no snapshots"):
        error_distribution_figure([])
    nan = ErrorSnapshot(np.full((1, 2, 2), np.nan, np.float32), 0.0, 0.0, (0.0, 0.0), "bad")
    with pytest.raises(ValueError, match="'bad'.*no finite"):
        error_distribution_figure([nan])


def _trainer_npz(path, epoch, scale=1.0):
    """A snapshot in the format ``dipe.train.snapshots`` documents."""
    rng = np.random.default_rng(epoch)
    errors = (rng.gamma(2.0, 0.05, (2, 6, 8)) * scale).astype(np.float32)
    mu, sigma = float(errors.mean()), float(errors.std())
    path.parent.mkdir(parents=True, exist_ok=True)
    np.savez_compressed(path, errors=errors, mu=np.float64(mu), sigma=np.float64(sigma),
                        bounds=np.array([mu - sigma, mu + 0.5 * sigma]), lower=np.float64(1.0),
                        upper=np.float64(0.5), epoch=np.int64(epoch), step=np.int64(epoch * 10),
                        index=np.int64(0), sources=np.array(["-1", "1"]))
    return errors


def test_snapshots_load_in_epoch_order_with_labels(tmp_path):
    run = tmp_path / "run"
    for epoch in (10, 0, 2):
        _trainer_npz(run / "snapshots" / f"pe_epoch{epoch:03d}.npz", epoch)
    (run / "snapshots" / "notes.txt").write_text("not a snapshot")
    assert [p.name for p in find_snapshots(run)] == ["pe_epoch000.npz", "pe_epoch002.npz",
                                                     "pe_epoch010.npz"]
    snaps = load_snapshots(run)
    assert [s.label for s in snaps] == ["before training", "after epoch 2",
                                        "end of training (epoch 10)"]
    assert snaps[1].bounds[1] == pytest.approx(snaps[1].mu + 0.5 * snaps[1].sigma)
    assert snaps[0].errors.shape == (2, 6, 8)
    out = save_fig3(snaps, tmp_path / "results")
    assert out == tmp_path / "results" / "figures" / "fig3_error_distribution.png"
    assert out.read_bytes()[:8] == PNG_MAGIC
    assert load_snapshots(tmp_path / "elsewhere") == []


def test_snapshots_written_by_the_trainer_load(tmp_path):
    from dipe.train import snapshots

    errors = np.random.default_rng(0).random((2, 4, 6)).astype(np.float32)
    data = {"errors": errors, "mu": np.float64(errors.mean()), "sigma": np.float64(errors.std()),
            "bounds": np.array([0.1, 0.7]), "lower": np.float64(1.0), "upper": np.float64(0.5)}
    snapshots.save_snapshot(tmp_path, 0, 0, 3, data)
    snapshots.save_snapshot(tmp_path, 4, 40, 3, data)
    loaded = load_snapshots(tmp_path)
    assert [s.epoch for s in loaded] == [0, 4]
    assert np.array_equal(loaded[1].errors, errors) and loaded[1].bounds == (0.1, 0.7)


def test_snapshot_with_a_missing_array_names_it():
    with pytest.raises(ValueError, match="pe_epoch001.npz: missing array 'bounds'"):
        snapshot_from_arrays({"errors": np.zeros((1, 2, 2)), "mu": 0.0, "sigma": 0.0},
                             source="pe_epoch001.npz")
    with pytest.raises(ValueError, match=r"\(S,H,W\)"):
        snapshot_from_arrays({"errors": np.zeros(4), "mu": 0, "sigma": 0, "bounds": [0, 1]})


# ------------------------------------------------------------------------------------------
# Depth grids
# ------------------------------------------------------------------------------------------
def test_disparity_image():
    depth = np.full((10, 10), 2.0)
    assert np.allclose(disparity_image(depth), 1.0)
    depth[0, 0] = 0.0  # invalid
    depth[1, 1:4] = 1.0  # 3 of 99 valid pixels at twice the disparity: above the 95th percentile
    shown = disparity_image(depth)
    assert shown[0, 0] == 0.0 and np.all(shown[1, 1:4] == 1.0) and np.allclose(shown[2:], 1.0)
    assert np.allclose(disparity_image(depth, percentile=100.0)[2:], 0.5)
    assert np.all(disparity_image(np.zeros((2, 2))) == 0)


def test_spread_makes_sparse_depth_visible():
    gt = np.zeros((5, 5))
    gt[2, 2] = 10.0
    gt[0, 4] = 5.0
    out = _spread(gt, 1)
    assert np.all(out[1:4, 1:4][out[1:4, 1:4] > 0] > 0)
    assert out[1, 1] == 10.0 and out[3, 3] == 10.0
    assert out[1, 3] == 5.0  # neighbour of both: the nearer (5 m) wins
    assert out[4, 0] == 0.0  # no GT within the radius


def test_depth_grid_layout():
    rng = np.random.default_rng(0)
    image = (rng.random((20, 60, 3)) * 255).astype(np.uint8)
    preds = {"DiPE": rng.uniform(1, 50, (10, 30)), "Baseline II": rng.uniform(1, 50, (10, 30))}
    samples = [GridSample(image, preds, gt=np.where(rng.random((20, 60)) < 0.1, 10.0, 0.0),
                          name=f"#{i}") for i in range(3)]
    fig = depth_grid_figure(samples)
    axes = np.array(fig.get_axes()).reshape(4, 3)  # image, GT, 2 predictions x 3 samples
    assert [axes[r, 0].get_ylabel() for r in range(4)] == ["image", "ground truth", "DiPE",
                                                          "Baseline II"]
    assert [axes[0, c].get_title() for c in range(3)] == ["#0", "#1", "#2"]
    assert axes[2, 1].get_images()[0].get_array().shape == (10, 30)
    no_gt = depth_grid_figure([GridSample(image, preds)])
    assert len(no_gt.get_axes()) == 3
    with pytest.raises(ValueError, match="differ from the first"):
        depth_grid_figure([GridSample(image, preds), GridSample(image, {"DiPE": preds["DiPE"]})])
    with pytest.raises(ValueError, match=r"\(H,W,3\)"):
        depth_grid_figure([GridSample(image[..., 0], preds)])


def test_save_figure_writes_a_png(tmp_path):
    path = save_figure(error_distribution_figure([_snapshot()]), tmp_path / "a" / "f.png")
    assert path.read_bytes()[:8] == PNG_MAGIC
    assert [p.name for p in path.parent.iterdir()] == ["f.png"]
