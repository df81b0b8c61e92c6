"""``python -m dipe status``: what ``dvc repro`` would run, in a few lines.

Plain ``dvc status`` reports every ``dvc.yaml`` of the repository: on a complete default
pipeline it lists the study's stages (``study/dvc.yaml``, run by ``./run.sh repro --study``) until
the study has run, and a changed ablation's two stages drown among them. This reports the default
pipeline's stale stages grouped by family (``train@*: dipe_u1``), then one line on the study
(``--study``: the study's stages in the same form). ``./run.sh dvc status`` with no other
argument runs this; any other ``dvc status ...`` goes to DVC as typed.
"""

from __future__ import annotations

import argparse
from collections import defaultdict
from typing import Iterable, Mapping, Sequence

from dipe.dag import family
from dipe.repro import PIPELINES, dvc_stale

__all__ = ["group_stale", "render", "add_arguments", "main"]


def group_stale(stale: Iterable[str]) -> dict[str, list[str]]:
    """family -> the items of its stale stages (``train@*`` -> ``[dipe, dorn]``; a plain stage is
    its own family with no items), in sorted order."""
    groups: dict[str, list[str]] = defaultdict(list)
    for stage in sorted(stale):
        name = stage.split(":", 1)[-1]
        groups[family(name)].extend([name.split("@", 1)[1]] if "@" in name else [])
    return dict(groups)


def render(title: str, stale: Iterable[str], width: int = 100) -> list[str]:
    """Lines: ``title: up to date`` or ``title: N stages not up to date`` and one line per family."""
    stale = sorted(stale)
    if not stale:
        return [f"{title}: up to date"]
    lines = [f"{title}: {len(stale)} stage{'s' if len(stale) != 1 else ''} not up to date "
             "(what `dvc repro` would run)"]
    for fam, items in group_stale(stale).items():
        text = f"  {fam}" + (f" ({len(items)}): " + ", ".join(items) if items else "")
        lines.append(text if len(text) <= width else text[: width - 3] + "...")
    return lines


def add_arguments(parser: argparse.ArgumentParser) -> None:
    parser.add_argument("--study", action="store_true",
                        help="the study's stages (study/dvc.yaml) in full, not only their count")


def main(args: argparse.Namespace) -> int:
    try:
        default = dvc_stale(".", PIPELINES["default"].file)
        study_file = PIPELINES["study"].file
        study = dvc_stale(".", study_file)
    except RuntimeError as err:
        print(f"error: {err}")
        return 1
    lines = render(f"default pipeline ({PIPELINES['default'].file})", default)
    if args.study:
        lines += render(f"the study ({study_file})", study)
    elif study:
        lines.append(f"the study ({study_file}, `./run.sh repro --study`): {len(study)} stages not up "
                     "to date; `python -m dipe status --study` lists them")
    else:
        lines.append(f"the study ({study_file}): up to date")
    print("\n".join(lines))
    return 0
