"""docs/performance.md is rendered from the benchmarks' JSON alone (hand-made JSON here)."""

from __future__ import annotations

import json

from benchmarks.document import WHAT, render_document, write_document


def _record(name: str, **body) -> dict:
    return {"benchmark": name, "date_utc": "2030-01-02T03:04:05Z", "seconds": 12.0,
            "loadavg_before": [0.5, 0.4, 0.3],
            "machine": {"processor": "x86_64", "cpu_count": 2, "usable_cores": 2, "torch": "2.13.0",
                        "torch_threads": 1, "device": "cpu", "loadavg": [1.5, 1.0, 0.5]}, **body}


def test_each_json_becomes_a_section_with_its_machine_and_table(tmp_path):
    (tmp_path / "checkpoint.json").write_text(json.dumps(_record(
        "checkpoint", profile="mini", variant="dipe", bytes=322_244_523, epochs=6, per_epoch_s=1.73,
        per_training_s=10.4, phases={"build": {"wall_s": 0.02, "cpu_s": 0.02},
                                     "write": {"wall_s": 0.98, "cpu_s": 0.20}})))
    (tmp_path / "synth.json").write_text(json.dumps(_record(
        "synth", rows=[{"format": "KITTI raw 416x128", "frames": 8, "frames_per_second": 4.1,
                        "cpu_ms_per_frame": 244.0}])))
    text = render_document(tmp_path)
    assert text.startswith("# Performance")
    assert text.index("## checkpoint") < text.index("## synth")  # the default set's order
    section = text[text.index("## checkpoint"):text.index("## synth")]
    assert WHAT["checkpoint"] in section
    assert ("Measured 2030-01-02T03:04:05Z; x86_64, 2 cores; torch 2.13.0, 1 thread(s); device cpu; "
            "load average 0.5 before, 1.5 after; 12 s.") in section
    assert "dipe: 322 MB" in section and "per epoch 1.73 s; x 6 epochs = 10.4 s per training" in section
    assert "KITTI raw 416x128" in text and "4.1" in text
    assert "Not run on this machine (no JSON): `step`, `loader`, `eval`, `pipeline`, `efficiency`" in text


def test_no_json_at_all_says_so_and_write_document_writes_the_file(tmp_path):
    text = render_document(tmp_path / "none")
    assert "## " not in text and "Not run on this machine" in text
    out = write_document(tmp_path / "none", tmp_path / "docs" / "performance.md")
    assert out.read_text() == text
