"""Deploying a trained model: ``python -m dipe export`` writes its depth network (and, separately,
its pose network) as TorchScript or ONNX, with a JSON beside each (input size and normalisation,
output and its units, min/max depth, the checkpoint's hash, and the check against the eager
model); ``python -m dipe predict --model depth.onnx`` (``dipe.predict.exported``) runs one.

    from dipe.export import export_checkpoint
    export_checkpoint("runs/mini/dipe/checkpoints/last.pt", "deploy/", formats=["onnx"])

Modules: ``source`` (a checkpoint's networks and record), ``wrappers`` (the modules exported:
image -> depth, frames -> poses), ``formats`` (TorchScript / ONNX bytes), ``check`` (exported
against eager, the tolerances), ``run`` (the files and JSON), ``cli``. Users' docs:
``docs/deploy.md``.

Depends on ``config``, ``io``, ``nets``, ``geometry`` and ``predict`` (its checkpoint loading, its
pre-processing and the runtime that runs exports).
"""

from dipe.export.check import TOLERANCES, compare
from dipe.export.formats import ONNX_OPSET
from dipe.export.run import ExportCheckError, Exported, export_checkpoint

__all__ = ["export_checkpoint", "Exported", "ExportCheckError", "ONNX_OPSET", "TOLERANCES", "compare"]
