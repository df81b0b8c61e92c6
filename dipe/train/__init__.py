"""The trainer: any variant of ``params.yaml``, resumable, observable, multi-GPU via ``torchrun``.

Python calls (the notebooks')::

    from dipe.train import train, train_variant
    result = train_variant("dipe", profile="smoke")      # -> RunResult
    result = train(load_config("dipe"), restart=False)

Command line: ``python -m dipe train --variant NAME [--profile P] [--set train.epochs=3]
[--restart]``; several processes: ``torchrun --nproc_per_node N -m dipe train --variant NAME``.

Modules: ``loop`` (the run), ``run_folder`` (its files: resume, identity, stale runs, done),
``trainer`` (one optimisation step), ``hooks`` (curves and timing of the steps), ``result``
(``done.json`` / ``timing.json``), ``tasks`` (the forward pass per supervision kind), ``schedule`` (lr,
steps, snapshot epochs), ``sampling`` (data order and shards), ``state`` (checkpoint content, RNG,
config identity), ``validate`` (validation metrics), ``snapshots`` (Fig. 3 data), ``logger``
(dvclive curves), ``guards`` (non-finite loss), ``distributed`` (process group).
"""

from dipe.train.guards import NonFiniteLossError
from dipe.train.loop import RunConflictError, RunResult, run_paths, train, train_variant

__all__ = ["train", "train_variant", "RunResult", "RunConflictError", "NonFiniteLossError",
           "run_paths"]
