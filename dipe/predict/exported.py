"""Running a model written by ``python -m dipe export``: no checkpoint, no training code.

An exported network is a file (``depth.onnx`` / ``depth.pt``, ``pose.onnx`` / ``pose.pt``) and the
JSON beside it (the file's name + ``.json``, e.g. ``depth.onnx.json``) that says what goes in and
what comes out (see ``docs/deploy.md``). :class:`ExportedModel` runs one on numpy arrays: ONNX
through onnxruntime (CPU, or CUDA where onnxruntime has it), TorchScript through
``torch.jit.load``. :func:`load_exported` gives an :class:`ExportedPredictor` for a depth model,
which ``dipe.predict.run`` uses as it uses a checkpoint's :class:`dipe.predict.Predictor`.

Imports of the project: ``dipe.errors``, ``dipe.io`` (reading the JSON) and
``dipe.predict.model``'s pre- and post-processing (``prepare_batch``: the training resize from
``dipe.data.images``; ``depth_at_sizes``); never ``dipe.nets``, ``dipe.config`` or ``dipe.train``.
"""

from __future__ import annotations

import warnings
from dataclasses import dataclass, field
from pathlib import Path
from typing import Any, Sequence

import numpy as np

from dipe.errors import DipeInputError
from dipe.io import file_sha256

__all__ = ["EXPORT_VERSION", "FORMATS", "ExportedModelError", "ExportedModel", "ExportedPredictor",
           "sidecar_path", "read_sidecar", "file_sha256", "load_exported"]

EXPORT_VERSION = 1
FORMATS = {".onnx": "onnx", ".pt": "torchscript"}  # file suffix -> format
_REQUIRED = ("dipe_export", "network", "format", "file", "sha256", "input", "outputs")


class ExportedModelError(DipeInputError):
    """An exported model file, or the JSON beside it, that cannot be used."""


def sidecar_path(model: str | Path) -> Path:
    """The JSON written beside an exported model: ``depth.onnx`` -> ``depth.onnx.json``."""
    model = Path(model)
    return model.with_name(model.name + ".json")


def read_sidecar(model: str | Path) -> dict[str, Any]:
    """The JSON beside ``model``, checked: its keys, its format against the file's suffix, and
    the model file's SHA-256 against the one it records (a JSON of another export is refused)."""
    from dipe.io import read_json

    model = Path(model)
    if not model.is_file():
        raise ExportedModelError(f"{model}: no such exported model file")
    if model.suffix not in FORMATS:
        raise ExportedModelError(f"{model}: an exported model ends in {' or '.join(FORMATS)} "
                                 "(python -m dipe export writes them)")
    meta_path = sidecar_path(model)
    if not meta_path.is_file():
        raise ExportedModelError(f"{meta_path}: missing; python -m dipe export writes it beside "
                                 f"{model.name} (input size, output units); copy it with the model")
    meta = read_json(meta_path)
    missing = [key for key in _REQUIRED if not isinstance(meta, dict) or key not in meta]
    if missing:
        raise ExportedModelError(f"{meta_path}: not an export description; missing key(s) {', '.join(missing)}")
    if meta["dipe_export"] != EXPORT_VERSION:
        raise ExportedModelError(f"{meta_path}: dipe_export = {meta['dipe_export']!r}; this version "
                                 f"reads {EXPORT_VERSION}")
    if meta["format"] != FORMATS[model.suffix]:
        raise ExportedModelError(f"{meta_path}: format = {meta['format']!r}, but {model.name} is "
                                 f"{FORMATS[model.suffix]}")
    actual = file_sha256(model)
    if actual != meta["sha256"]:
        raise ExportedModelError(f"{meta_path}: sha256 = {meta['sha256'][:12]}..., but {model.name} has "
                                 f"{actual[:12]}...; this JSON describes another export")
    if meta.get("check", {}).get("passed") is False:
        raise ExportedModelError(f"{meta_path}: check.passed = false: this export did not reproduce "
                                 "the checkpoint's outputs (see check); export it again")
    return meta


class ExportedModel:
    """One exported network run on numpy arrays.

    ``run(x)``: ``x`` (B, C, H, W) float32 as ``meta["input"]`` says -> its outputs in the order of
    ``meta["outputs"]``, numpy arrays with B first. ``device``: "cpu" or "cuda[:N]" (default: the
    CPU for ONNX, CUDA when torch has it for TorchScript); ``threads``: onnxruntime's intra-op
    threads (None: onnxruntime's default, all cores)."""

    def __init__(self, path: str | Path, meta: dict[str, Any] | None = None, device: str | None = None,
                 threads: int | None = None):
        self.path = Path(path)
        self.meta = read_sidecar(self.path) if meta is None else meta
        self.format = self.meta["format"]
        self.input_name = self.meta["input"]["name"]
        self.output_names = [o["name"] for o in self.meta["outputs"]]
        self.input_shape = tuple(self.meta["input"]["shape"][1:])
        if self.format == "onnx":
            self._open_onnx(device, threads)
        else:
            self._open_torchscript(device)

    def _open_onnx(self, device: str | None, threads: int | None) -> None:
        try:
            import onnxruntime
        except ImportError:
            raise ExportedModelError(f"{self.path}: running ONNX needs onnxruntime "
                                     "(pip install onnxruntime; requirements.txt pins it)") from None
        options = onnxruntime.SessionOptions()
        if threads:
            options.intra_op_num_threads = int(threads)
        providers = ["CPUExecutionProvider"]
        if device and str(device).startswith("cuda"):
            if "CUDAExecutionProvider" not in onnxruntime.get_available_providers():
                raise ExportedModelError(f"device {device}: this onnxruntime has no CUDA provider "
                                         f"(has {', '.join(onnxruntime.get_available_providers())})")
            providers.insert(0, "CUDAExecutionProvider")
        try:
            self._session = onnxruntime.InferenceSession(str(self.path), options, providers=providers)
        except Exception as err:  # a truncated or foreign file
            raise ExportedModelError(f"{self.path}: onnxruntime cannot load it: {err}") from None
        inputs = self._session.get_inputs()
        if [i.name for i in inputs] != [self.input_name] or tuple(inputs[0].shape[1:]) != self.input_shape:
            raise ExportedModelError(
                f"{self.path}: takes {[(i.name, i.shape) for i in inputs]}, but its JSON says "
                f"{self.input_name!r} of shape {self.meta['input']['shape']}")
        self.device = "cuda" if providers[0] == "CUDAExecutionProvider" else "cpu"
        self.runtime = f"onnxruntime {onnxruntime.__version__}"

    def _open_torchscript(self, device: str | None) -> None:
        import torch

        self.device = device or ("cuda" if torch.cuda.is_available() else "cpu")
        try:
            with warnings.catch_warnings():  # torch.jit is deprecated, and still loads these files
                warnings.filterwarnings("ignore", message=r".*torch\.jit\.\w+` is deprecated")
                self._module = torch.jit.load(str(self.path), map_location=self.device).eval()
        except Exception as err:
            raise ExportedModelError(f"{self.path}: torch.jit.load cannot load it: {err}") from None
        self.runtime = f"torch.jit {torch.__version__}"

    def run(self, x: np.ndarray) -> list[np.ndarray]:
        """(B, C, H, W) float32 -> the outputs (see the class)."""
        x = np.ascontiguousarray(x, dtype=np.float32)
        if x.ndim != 4 or tuple(x.shape[1:]) != self.input_shape:
            raise ExportedModelError(f"{self.path}: input of shape {tuple(x.shape)}; it takes "
                                     f"(batch, {', '.join(map(str, self.input_shape))})")
        if self.format == "onnx":
            return list(self._session.run(self.output_names, {self.input_name: x}))
        import torch

        with torch.no_grad():
            out = self._module(torch.from_numpy(x).to(self.device))
        out = out if isinstance(out, (tuple, list)) else (out,)
        return [o.detach().float().cpu().numpy() for o in out]


@dataclass
class ExportedPredictor:
    """An exported depth model ready to predict, with the interface of
    :class:`dipe.predict.Predictor` (``depth``, ``metadata``, ``height``, ``width``, ``scale``,
    ``device``); its depth already carries the checkpoint's factor (``depth_factor`` 1 here)."""

    model: ExportedModel
    height: int
    width: int
    scale: str
    info: dict[str, Any] = field(default_factory=dict)

    @property
    def device(self) -> str:
        return self.model.device

    def depth(self, images: Sequence[np.ndarray]) -> list[np.ndarray]:
        """Depth (H0,W0) float32 of each (H0,W0,3) uint8 RGB image at its own size, the images as
        one batch: resized as in training, the network, the disparity resized back and inverted
        (``dipe.predict.model.prepare_batch`` / ``depth_at_sizes``, as the checkpoint's predictor)."""
        import torch

        from dipe.predict.model import depth_at_sizes, prepare_batch

        if not len(images):
            return []
        batch = prepare_batch(images, self.height, self.width).numpy()
        depth = self.model.run(batch)[0]
        return depth_at_sizes(torch.from_numpy(depth), [np.asarray(i).shape[:2] for i in images])

    def metadata(self) -> dict[str, Any]:
        return {**self.info, "scale": self.scale, "depth_factor": 1.0,
                "network_input": {"height": self.height, "width": self.width}}


def load_exported(path: str | Path, device: str | None = None, threads: int | None = None) -> ExportedPredictor:
    """An :class:`ExportedPredictor` for an exported depth model (``depth.onnx`` / ``depth.pt``)."""
    model = ExportedModel(path, device=device, threads=threads)
    meta = model.meta
    if meta["network"] != "depth":
        raise ExportedModelError(f"{sidecar_path(path)}: network = {meta['network']!r}; predict "
                                 "needs the depth model (depth.onnx / depth.pt)")
    output = meta["outputs"][0]
    source = meta.get("checkpoint", {})
    info = {"model": str(path), "format": meta["format"], "runtime": model.runtime,
            "checkpoint": source.get("path"), "checkpoint_sha256": source.get("sha256"),
            "layout": source.get("layout"), "supervision": source.get("supervision"),
            "variant": source.get("variant"), "step": source.get("step")}
    return ExportedPredictor(model, int(meta["input"]["height"]), int(meta["input"]["width"]),
                             output["scale"], {k: v for k, v in info.items() if v is not None})
