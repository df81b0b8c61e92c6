"""Scrubbing an executed notebook (dipe.report.scrub): the wall-clock times and the checkout's
absolute path go, everything else stays, so two runs of the same code in two checkouts scrub to
the same bytes."""

from __future__ import annotations

import json

from dipe.report.scrub import scrub_file, scrub_notebook


def _executed(root: str, start: str, seconds: float, injected_id: str = "f31c5e71") -> dict:
    """An executed notebook as papermill writes it: times in the notebook's and the cells' metadata."""
    times = {"start_time": start, "end_time": start, "duration": seconds}
    return {
        "metadata": {"papermill": {**times, "parameters": {"profile": "mini"}, "exception": False}},
        "nbformat": 4, "nbformat_minor": 5,
        "cells": [
            {"cell_type": "code", "id": injected_id, "metadata": {"tags": ["injected-parameters"],
                                                                 "papermill": dict(times)},
             "source": 'profile = "mini"', "outputs": []},
            {"cell_type": "code", "id": "nb-02",
             "metadata": {"execution": {"iopub.execute_input": start}, "papermill": {**times, "status": "completed"}},
             "source": "print(path)",
             "outputs": [{"output_type": "stream", "name": "stdout", "text": [f"{root}/runs/mini/dipe\n", root]}]},
        ],
    }


def test_scrub_removes_the_times_and_the_checkouts_path_only():
    nb = scrub_notebook(_executed("/home/a/dipe", "2026-12-23T15:00:00", 12.0), "/home/a/dipe")
    assert nb["metadata"]["papermill"] == {"parameters": {"profile": "mini"}, "exception": False}
    assert nb["cells"][0]["metadata"] == {"tags": ["injected-parameters"], "papermill": {}}
    assert [c["id"] for c in nb["cells"]] == ["injected-parameters", "nb-02"]  # papermill's random id fixed
    assert nb["cells"][1]["metadata"] == {"papermill": {"status": "completed"}}
    assert nb["cells"][1]["outputs"][0]["text"] == ["./runs/mini/dipe\n", "."]
    assert [c["source"] for c in nb["cells"]] == ['profile = "mini"', "print(path)"]


def test_two_checkouts_scrub_to_the_same_bytes(tmp_path):
    texts = []
    for checkout, start, seconds, cell_id in (("a", "2026-12-23T15:00:00", 12.0, "f31c5e71"),
                                              ("b", "2026-12-24T09:30:00", 14.5, "b1517901")):
        root = tmp_path / checkout
        path = root / "results" / "notebooks" / "x.ipynb"
        path.parent.mkdir(parents=True)
        path.write_text(json.dumps(_executed(str(root.resolve()), start, seconds, cell_id)))
        scrub_file(path, root=root)
        texts.append(path.read_bytes())
    assert texts[0] == texts[1]
    assert b"2026-12" not in texts[0] and str(tmp_path).encode() not in texts[0]
