"""dipe: a reproducible replication of DiPE (Jiang et al., IEEE Sensors Journal).

Import rule (who may import whom; keep to it). Every module may import ``dipe.errors``,
``dipe.io``, ``dipe.config`` and ``dipe.kernels``; beyond those:

- ``dipe.errors`` and ``dipe.kernels`` (the CPU kernels' pin, applied here, before torch, numpy
  or OpenCV loads) depend on nothing of the project; ``dipe.io`` and ``dipe.config`` only on
  ``errors``.
- ``dipe.geometry``, ``dipe.photometric``, ``dipe.masks``: pure tensor functions; nothing of the
  project but each other (``masks`` may use ``photometric``).
- ``dipe.objective``: the above. ``dipe.nets``: ``dipe.io`` and ``dipe.geometry``.
- ``dipe.data``: ``config``, ``io``, ``geometry``. ``dipe.synthetic``: ``config``, ``io``,
  ``geometry`` (it writes the formats that ``dipe.data`` reads, without importing the readers).
- ``dipe.metrics``: the metric functions, pure numpy; nothing of the project, not even the three
  above.
- ``dipe.evaluate``: ``config``, ``io``, ``data``, ``nets``, ``geometry``, ``metrics``.
- ``dipe.predict`` (depth for your own images and videos): ``config``, ``io``, ``data``, ``nets``.
- ``dipe.export`` (TorchScript / ONNX export): ``config``, ``io``, ``data``, ``nets``, ``geometry``,
  ``predict``.
- ``dipe.optim``: the optimiser (Adam, fused); nothing of the project.
- ``dipe.pretrain``: ``config``, ``io``, ``data``, ``nets``, ``geometry``, ``optim``.
- ``dipe.truth`` (the paper's mechanism measured on the synthetic world's truth): ``geometry``,
  ``photometric``, ``masks``, ``data``, ``evaluate``, ``metrics``.
- ``dipe.train``: anything above but ``truth``. ``dipe.report``: ``config``, ``io``, ``evaluate``.
- ``dipe.repro`` (``dvc repro`` with the training stages side by side) and ``dipe.dag`` (the
  pipeline's graph): only the three above; they run DVC as a process. ``dipe.status`` (what
  ``dvc repro`` would run): those two.
- ``dipe.cli``: everything, imported lazily per subcommand; a part's own ``cli`` (or
  ``*_cli``) module may import ``dipe.cli`` for the shared options.

``tests/test_import_rule.py`` enforces this.
"""

from dipe import kernels as _kernels

_kernels.pin()

__version__ = "0.1.0"


def __getattr__(name: str):
    """``dipe.predict(...)`` (and any other part, ``dipe.evaluate``, ...) after a plain
    ``import dipe``: the part is imported when first used, so ``import dipe`` stays light."""
    import importlib

    if name.startswith("_"):
        raise AttributeError(name)
    try:
        return importlib.import_module(f"{__name__}.{name}")
    except ModuleNotFoundError as err:
        if err.name != f"{__name__}.{name}":
            raise
        raise AttributeError(f"module 'dipe' has no attribute {name!r}") from None
