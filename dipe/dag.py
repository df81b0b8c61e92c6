"""``python -m dipe dag``: the pipeline's graph in a terminal's width, its stages grouped by family.

``dvc dag`` draws every stage as a node: with a training and up to five evaluations per variant
the drawing is thousands of columns wide. Here the stages of one ``foreach`` or ``matrix`` entry
(``train@dipe``, ``train@dorn``, ...) are one family (``train@*``), listed upstream first with
how many stages it has and the families it directly depends on (the transitive reduction: a
family that is already upstream of another one listed is not repeated). The graph is DVC's own
(``dvc dag --dot``).
"""

from __future__ import annotations

import argparse
import re
import subprocess
import sys
import textwrap
from typing import Iterable, Sequence

__all__ = ["family", "parse_dot", "family_graph", "render", "add_arguments", "main"]

_NODE = re.compile(r'^"(?P<name>[^"]+)";$')
_EDGE = re.compile(r'^"(?P<a>[^"]+)" -> "(?P<b>[^"]+)";$')


def family(stage: str) -> str:
    """The family of a stage name: ``train@dipe`` -> ``train@*``; a stage of another ``dvc.yaml``
    (``study/dvc.yaml:study_train@dipe-0``) keeps its file (``study/dvc.yaml:study_train@*``);
    a plain stage is its own family."""
    return stage.split("@", 1)[0] + "@*" if "@" in stage else stage


def parse_dot(text: str) -> tuple[list[str], list[tuple[str, str]]]:
    """The nodes (in DVC's order) and edges ``(upstream, downstream)`` of ``dvc dag --dot``."""
    nodes, edges = [], []
    for line in text.splitlines():
        line = line.strip()
        if match := _EDGE.match(line):
            edges.append((match["a"], match["b"]))
        elif match := _NODE.match(line):
            nodes.append(match["name"])
    for a, b in edges:
        for name in (a, b):
            if name not in nodes:
                nodes.append(name)
    return nodes, edges


def _reaches(graph: dict[str, set[str]], start: str, goal: str) -> bool:
    seen, todo = set(), [start]
    while todo:
        node = todo.pop()
        if node == goal:
            return True
        if node not in seen:
            seen.add(node)
            todo.extend(graph.get(node, ()))
    return False


def family_graph(nodes: Sequence[str], edges: Iterable[tuple[str, str]]) -> list[tuple[str, int, list[str]]]:
    """``(family, stages, direct upstream families)`` upstream first (a topological order that
    keeps DVC's order where it is free), the upstream families transitively reduced."""
    counts: dict[str, int] = {}
    for node in nodes:
        counts[family(node)] = counts.get(family(node), 0) + 1
    upstream: dict[str, set[str]] = {f: set() for f in counts}
    for a, b in edges:
        if family(a) != family(b):
            upstream[family(b)].add(family(a))
    order, placed = [], set()
    while len(order) < len(counts):
        ready = [f for f in counts if f not in placed and upstream[f] <= placed]
        if not ready:
            raise ValueError("the stage families form a cycle: " + ", ".join(f for f in counts if f not in placed))
        order.append(ready[0])
        placed.add(ready[0])
    rows = []
    for name in order:
        direct = [u for u in order if u in upstream[name]]
        reduced = [u for u in direct if not any(v != u and _reaches(upstream, v, u) for v in direct)]
        rows.append((name, counts[name], reduced))
    return rows


def render(rows: Sequence[tuple[str, int, list[str]]], width: int = 80) -> str:
    """The families as lines of at most ``width`` columns: name, stage count, ``<- upstream``."""
    name_width = max(len(name) for name, _, _ in rows)
    lines = []
    for name, count, upstream in rows:
        head = f"{name:<{name_width}} {count:>3}"
        if not upstream:
            lines.append(head)
            continue
        indent = " " * (len(head) + 4)
        lines.extend(textwrap.wrap(", ".join(upstream), width=width, initial_indent=head + " <- ",
                                   subsequent_indent=indent, break_on_hyphens=False))
    return "\n".join(lines)


def add_arguments(parser: argparse.ArgumentParser) -> None:
    parser.add_argument("--study", action="store_true", help="the study's pipeline (study/dvc.yaml) "
                        "instead of the default one (dvc.yaml)")
    parser.add_argument("--width", type=int, default=80, help="columns (default: %(default)s)")


def main(args: argparse.Namespace) -> int:
    target = "study/dvc.yaml" if args.study else "dvc.yaml"
    proc = subprocess.run([sys.executable, "-m", "dvc", "dag", "--dot", target], capture_output=True, text=True)
    if proc.returncode:
        print(f"error: dvc dag --dot {target} failed:\n{proc.stderr.strip()}", file=sys.stderr)
        return 1
    prefix = f"{target}:"  # the target's own stages without their file's name
    rows = [(name.removeprefix(prefix), count, [u.removeprefix(prefix) for u in upstream])
            for name, count, upstream in family_graph(*parse_dot(proc.stdout))]
    stages = sum(count for _, count, _ in rows)
    print(f"{target}: {stages} stages in {len(rows)} families (count, <- direct upstream)")
    print(render(rows, args.width))
    print("every stage: dvc dag --mermaid " + target)
    return 0
