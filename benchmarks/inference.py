"""Depth inference on this CPU: frames per second of eager PyTorch, TorchScript and ONNX.

The DiPE depth network (ResNet-18 encoder, U-Net decoder; scratch weights, the speed does not
depend on their values) as ``python -m dipe export`` writes it (``dipe.export.wrappers.DepthOutput``:
image -> depth), at 192x64 (the ``mini`` profile's size) and 640x192 (the paper's KITTI size), at
batch 1 and batch 8, on one thread and on every usable core (``torch.set_num_threads`` for eager
and TorchScript, onnxruntime's ``intra_op_num_threads`` for ONNX). The exports go through
``dipe.export.formats`` and run through ``dipe.predict.exported.ExportedModel``, as
``predict --model`` runs them. A figure: batch / the median wall time of a forward pass (after a
warm-up pass), in frames per second; each row also records the largest relative depth difference
of the exported outputs from eager.

``--quick``: 192x64, batch 1, one thread, 2 repeats (a check that it runs; figures meaningless).
"""

from __future__ import annotations

import os
import tempfile
from pathlib import Path
from typing import Any

from benchmarks.common import Settings, mini_config, table, timed

NAME = "inference"
SIZES = ((64, 192), (192, 640))  # (height, width)
BATCHES = (1, 8)
RUNTIMES = ("eager", "torchscript", "onnx")


def _network():
    """DiPE's depth network as exported (fully convolutional: one module serves every size)."""
    import torch

    from dipe.export.wrappers import DepthOutput
    from dipe.nets import build_models

    torch.manual_seed(0)
    return DepthOutput(build_models(mini_config().method, weights="scratch").depth).eval()


def _exports(module, height: int, width: int, folder: Path) -> dict[str, tuple[Path, dict[str, Any]]]:
    """The TorchScript and ONNX files of ``module`` with the part of the export JSON the runtime reads."""
    import torch

    from dipe.export.formats import onnx_bytes, torchscript_bytes

    example = torch.rand(2, 3, height, width)
    meta = {"input": {"name": "image", "shape": ["batch", 3, height, width]}, "outputs": [{"name": "depth"}]}
    files = {}
    for fmt, suffix, data in (("torchscript", ".pt", torchscript_bytes(module, example)),
                              ("onnx", ".onnx", onnx_bytes(module, example, "image", ["depth"]))):
        path = folder / f"depth_{height}x{width}{suffix}"
        path.write_bytes(data)
        files[fmt] = (path, {**meta, "format": fmt})
    return files


def _usable_cores() -> int:
    try:
        return len(os.sched_getaffinity(0))
    except AttributeError:
        return os.cpu_count() or 1


def run(settings: Settings) -> dict:
    import numpy as np
    import torch

    from dipe.predict.exported import ExportedModel

    sizes = SIZES[:1] if settings.quick else SIZES
    batches = BATCHES[:1] if settings.quick else BATCHES
    threads = [1] if settings.quick else sorted({1, _usable_cores()})
    reps = settings.reps()
    before = torch.get_num_threads()
    rows = []
    try:
        with tempfile.TemporaryDirectory(prefix="dipe_bench_inference_") as tmp:
            for height, width in sizes:
                module = _network()
                files = _exports(module, height, width, Path(tmp))
                for n in threads:
                    torch.set_num_threads(n)
                    models = {fmt: ExportedModel(path, meta, device="cpu", threads=n)
                              for fmt, (path, meta) in files.items()}
                    for batch in batches:
                        x = np.random.default_rng(0).random((batch, 3, height, width), dtype=np.float32)
                        tensor = torch.from_numpy(x)
                        with torch.no_grad():
                            eager_out = module(tensor).numpy()
                        calls = {"eager": lambda: _eager(module, tensor),
                                 "torchscript": lambda: models["torchscript"].run(x),
                                 "onnx": lambda: models["onnx"].run(x)}
                        row: dict[str, Any] = {"size": f"{width}x{height}", "batch": batch, "threads": n}
                        for name in RUNTIMES:
                            timing = timed(calls[name], reps, warmup=1)
                            row[name] = {"timing": timing, "fps": batch / timing["wall"]["median"]}
                            if name != "eager":
                                out = calls[name]()[0]
                                row[name]["max_rel_diff"] = float(np.max(np.abs(out - eager_out) / eager_out))
                        rows.append(row)
    finally:
        torch.set_num_threads(before)
    return {"rows": rows, "repeats": reps, "usable_cores": _usable_cores(),
            "note": " ".join(__doc__.split("\n\n")[1].split())}


def _eager(module, tensor):
    import torch

    with torch.no_grad():
        return module(tensor)


def report(result: dict) -> str:
    rows = []
    for r in result["rows"]:
        eager = r["eager"]["fps"]
        rows.append([r["size"], r["batch"], r["threads"], f"{eager:.1f}",
                     f"{r['torchscript']['fps']:.1f}", f"{r['onnx']['fps']:.1f}",
                     f"{r['torchscript']['fps'] / eager:.2f}x", f"{r['onnx']['fps'] / eager:.2f}x",
                     f"{max(r['torchscript']['max_rel_diff'], r['onnx']['max_rel_diff']):.0e}"])
    return "\n".join([
        f"depth inference, frames per second (wall, median of {result['repeats']}; "
        f"{result['usable_cores']} usable cores)",
        table(rows, ["size", "batch", "threads", "eager", "torchscript", "onnx", "ts/eager", "onnx/eager",
                     "max rel diff"])])
