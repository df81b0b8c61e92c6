"""Make an executed notebook depend only on what it computed: ``python -m dipe.report.scrub NB``.

Papermill and the kernel stamp every executed notebook with wall-clock times (the notebook's and
each cell's ``start_time``, ``end_time``, ``duration``; the kernel's ``execution`` timestamps),
and outputs may print the checkout's absolute path. Two runs of the same code on the same data
then differ in bytes, and a fresh clone's ``dvc repro`` leaves ``git status`` dirty. ``scrub``
removes the times and writes the repository root as ``.``; everything else (outputs, the
parameters papermill injected, each cell's status) is kept. Papermill also gives the cell of
injected parameters a random id on every run; ``scrub`` names it ``injected-parameters`` (the
cell's tag, unique in a notebook). The file is rewritten atomically.
"""

from __future__ import annotations

import json
import sys
from pathlib import Path
from typing import Any

from dipe.io import atomic_write_bytes

__all__ = ["scrub_notebook", "scrub_file"]

_TIMES = ("start_time", "end_time", "duration")
INJECTED = "injected-parameters"
"""The tag papermill gives the cell of parameters it injected, and the id ``scrub`` gives it."""


def _replace_root(value: Any, root: str) -> Any:
    """``value`` with every occurrence of ``root`` (an absolute path) written as ``.``."""
    if isinstance(value, str):
        return value.replace(root + "/", "./").replace(root, ".")
    if isinstance(value, list):
        return [_replace_root(v, root) for v in value]
    if isinstance(value, dict):
        return {k: _replace_root(v, root) for k, v in value.items()}
    return value


def scrub_notebook(notebook: dict, root: str | None = None) -> dict:
    """A copy of the notebook (nbformat JSON) without wall-clock times and, where ``root`` is
    given, with that absolute path written as ``.`` in every text output; the cell of injected
    parameters gets the fixed id :data:`INJECTED`."""
    nb = json.loads(json.dumps(notebook))
    for key in _TIMES:
        nb.get("metadata", {}).get("papermill", {}).pop(key, None)
    for cell in nb.get("cells", []):
        meta = cell.get("metadata", {})
        meta.pop("execution", None)
        if INJECTED in meta.get("tags", []) and "id" in cell:
            cell["id"] = INJECTED
        for key in _TIMES:
            meta.get("papermill", {}).pop(key, None)
        if root and cell.get("outputs"):
            cell["outputs"] = _replace_root(cell["outputs"], root.rstrip("/"))
    return nb


def scrub_file(path: str | Path, root: str | Path | None = None) -> None:
    """Scrub the notebook at ``path`` in place (``root``: default the current directory)."""
    path = Path(path)
    try:
        notebook = json.loads(path.read_text())
    except (OSError, json.JSONDecodeError) as exc:
        raise SystemExit(f"{path}: not a readable notebook ({exc})") from exc
    root = str(Path(root if root is not None else Path.cwd()).resolve())
    text = json.dumps(scrub_notebook(notebook, root), indent=1, ensure_ascii=False) + "\n"
    atomic_write_bytes(path, text.encode())


def main(argv: list[str] | None = None) -> int:
    paths = sys.argv[1:] if argv is None else argv
    if not paths:
        print("usage: python -m dipe.report.scrub NOTEBOOK.ipynb [...]", file=sys.stderr)
        return 2
    for path in paths:
        scrub_file(path)
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
