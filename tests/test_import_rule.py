"""The import rule of dipe/__init__.py, checked: no module imports a part of dipe it may not."""

from __future__ import annotations

import ast
from pathlib import Path

PACKAGE = Path(__file__).resolve().parents[1] / "dipe"
BASE = {"errors", "io", "config", "kernels"}
# part -> the parts it may import beyond BASE (and itself)
ALLOWED = {
    "errors": set(), "io": set(), "config": {"errors"}, "kernels": set(),
    "geometry": set(), "photometric": set(), "masks": {"photometric", "geometry"},
    "objective": {"geometry", "photometric", "masks"},
    "nets": {"geometry"},
    "data": {"geometry"},
    "synthetic": {"geometry"},
    "evaluate": {"data", "nets", "geometry", "metrics"},
    "metrics": set(), "optim": set(),
    "train": {"geometry", "photometric", "masks", "objective", "nets", "data", "evaluate", "metrics", "optim"},
    "report": {"evaluate"},
    "predict": {"data", "nets"},
    "export": {"data", "nets", "geometry", "predict"},
    "pretrain": {"data", "nets", "geometry", "optim"},
    "repro": set(),
    "dag": set(),
    "status": {"repro", "dag"},
    "truth": {"geometry", "photometric", "masks", "data", "evaluate", "metrics"},
}
# parts that may not import even BASE: the rule's foundations, the pure metric functions, the
# optimiser and the kernels' pin (loaded by dipe/__init__.py before anything else)
STANDALONE = {"errors": set(), "io": {"errors"}, "metrics": set(), "optim": set(), "kernels": set()}
ROUTERS = {"cli", "__main__"}  # dipe/cli.py routes every subcommand (lazily) and may import anything


def _part(path: Path) -> str:
    rel = path.relative_to(PACKAGE)
    return rel.parts[0].removesuffix(".py")


def _imports(path: Path) -> set[str]:
    parts = set()
    for node in ast.walk(ast.parse(path.read_text())):
        if isinstance(node, ast.ImportFrom) and node.module and node.level == 0:
            names = node.module.split(".")
            if names[0] == "dipe":
                if len(names) > 1:
                    parts.add(names[1])
                else:
                    parts.update(alias.name for alias in node.names)
        elif isinstance(node, ast.Import):
            for alias in node.names:
                names = alias.name.split(".")
                if names[0] == "dipe" and len(names) > 1:
                    parts.add(names[1])
    return parts


def test_every_module_keeps_to_the_import_rule():
    broken = []
    for path in sorted(PACKAGE.rglob("*.py")):
        part = _part(path)
        if part in ROUTERS or part == "__init__":
            continue
        assert part in ALLOWED, f"{path}: part {part!r} is not in the import rule; add it"
        allowed = STANDALONE[part] | {part} if part in STANDALONE else ALLOWED[part] | BASE | {part}
        if path.name == "cli.py" or path.name.endswith("_cli.py"):  # a part's command-line
            # module uses dipe.cli's shared options
            allowed.add("cli")
        for imported in _imports(path) - allowed:
            broken.append(f"{path.relative_to(PACKAGE.parent)} imports dipe.{imported}")
    assert not broken, "\n".join(broken)
