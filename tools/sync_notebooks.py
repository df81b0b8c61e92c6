"""Write each notebook's ``.ipynb`` from its jupytext percent-format ``.py`` (the source).

    python tools/sync_notebooks.py           # rewrite notebooks/*.ipynb from notebooks/*.py
    python tools/sync_notebooks.py --check   # exit 1 naming every pair that is out of sync

The ``.ipynb`` is what papermill runs and DVC hashes; it is stored without outputs, with cell ids
``<notebook>-<index>`` so that an unchanged ``.py`` gives a byte-identical ``.ipynb`` (and DVC does
not rerun the stage). Edit the ``.py`` (lintable code), then run this; tests/test_notebooks_sync.py
fails if a pair differs.
"""

from __future__ import annotations

import argparse
import sys
from pathlib import Path

import jupytext
import nbformat

NOTEBOOKS = Path(__file__).resolve().parents[1] / "notebooks"
KERNELSPEC = {"display_name": "Python 3", "language": "python", "name": "python3"}


def notebook_text(source: Path) -> str:
    """The ``.ipynb`` text for one percent-format ``source``: no outputs, stable ids."""
    nb = jupytext.read(source, fmt="py:percent")
    nb.metadata = {"kernelspec": KERNELSPEC,
                   "jupytext": {"formats": "ipynb,py:percent"},
                   "language_info": {"name": "python"}}
    for index, cell in enumerate(nb.cells):
        cell.id = f"{source.stem}-{index:02d}"
        if cell.cell_type == "code":
            cell.outputs = []
            cell.execution_count = None
        cell.metadata = {k: v for k, v in cell.metadata.items() if k == "tags"}
    nb.nbformat, nb.nbformat_minor = 4, 5
    nbformat.validate(nb)
    return nbformat.writes(nb) + "\n"


def out_of_sync(folder: Path = NOTEBOOKS) -> list[str]:
    """Problems: a ``.py`` whose ``.ipynb`` differs or is missing, an ``.ipynb`` without ``.py``."""
    problems = []
    for source in sorted(folder.glob("*.py")):
        target = source.with_suffix(".ipynb")
        if not target.is_file():
            problems.append(f"{target}: missing (run python tools/sync_notebooks.py)")
        elif target.read_text() != notebook_text(source):
            problems.append(f"{target}: differs from {source.name} "
                            "(run python tools/sync_notebooks.py)")
    for target in sorted(folder.glob("*.ipynb")):
        if not target.with_suffix(".py").is_file():
            problems.append(f"{target}: no paired {target.with_suffix('.py').name}")
    return problems


def main(argv: list[str] | None = None) -> int:
    parser = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    parser.add_argument("--check", action="store_true", help="only report pairs out of sync")
    args = parser.parse_args(argv)
    if args.check:
        problems = out_of_sync()
        for problem in problems:
            print(problem, file=sys.stderr)
        return 1 if problems else 0
    for source in sorted(NOTEBOOKS.glob("*.py")):
        target = source.with_suffix(".ipynb")
        text = notebook_text(source)
        if not target.is_file() or target.read_text() != text:
            target.write_text(text)
            print(f"wrote {target}")
    return 0


if __name__ == "__main__":
    sys.exit(main())
