"""``python -m dipe <command>``: the command line.

Each subcommand lives in the module that owns its concern and provides two functions,
``add_arguments(parser)`` and ``main(args) -> int``; this file only routes, importing the owner
lazily: ``python -m dipe --help`` imports none of them, ``python -m dipe config`` does not pay
for torch.
"""

from __future__ import annotations

import argparse
import importlib
import sys
from pathlib import Path
from typing import Sequence

from dipe.errors import DipeInputError

DESCRIPTION = ("dipe: a reproducible replication of DiPE (Jiang et al., \"Unsupervised Monocular\n"
               "Depth Perception: Focusing on Moving Objects\", IEEE Sensors Journal).")
EXAMPLES = """examples:
  ./run.sh repro                                      the whole pipeline (params.yaml's profile)
  python -m dipe summary                              the headline numbers from results/
  python -m dipe config --variant dipe                a variant's resolved settings
  python -m dipe train --variant dipe --set train.epochs=2
  python -m dipe evaluate --variant dipe --protocol eigen
  python -m dipe predict --checkpoint runs/mini/dipe photo.jpg --out depth/
  python -m dipe claims                               the claims scorecard from results/
  python -m dipe report readme                        rewrite README.md's generated blocks
  python -m dipe dag                                  the pipeline's stages and what each needs

python -m dipe COMMAND --help describes a command's options."""
FALLBACK_PROFILES = ("smoke", "mini", "study", "paper")

COMMANDS: dict[str, tuple[str, str]] = {
    "config": ("dipe.config.cli", "print the resolved configuration of a variant"),
    "synth": ("dipe.synthetic.cli", "generate the synthetic world in the real datasets' formats"),
    "data": ("dipe.data.cli", "dataset tools: split lists, ground-truth export, checks"),
    "pretrain": ("dipe.pretrain.cli", "pretrain the encoder's shared start (segmentation)"),
    "train": ("dipe.train.cli", "train a variant from params.yaml"),
    "evaluate": ("dipe.evaluate.cli", "evaluate a trained variant under a protocol"),
    "truth": ("dipe.truth.cli", "the paper's mechanism, measured on the world's truth"),
    "traffic": ("dipe.report.traffic_cli", "each motion pattern's share per split, beside KITTI's"),
    "claims": ("dipe.report.claims_cli", "the claims scorecard: the paper's claims, tested"),
    "report": ("dipe.report.cli", "render the paper's tables and figures from results/"),
    "predict": ("dipe.predict.cli", "depth for your own images, folders and videos"),
    "export": ("dipe.export.cli", "export a trained model as TorchScript or ONNX"),
    "repro": ("dipe.repro", "dvc repro, with the training stages run side by side (--jobs)"),
    "summary": ("dipe.report.summary", "print the headline numbers from results/tables/"),
    "dag": ("dipe.dag", "the pipeline's graph in 80 columns, its stages grouped by family"),
    "status": ("dipe.status", "the stages dvc repro would run, grouped by family"),
    "plots": ("dipe.report.plots_cli", "the training curves per row family, on one offline page"),
    "compare": ("dipe.report.compare", "this checkout's results against the committed ones"),
}


def profile_names(params: str | Path = "params.yaml") -> tuple[str, ...]:
    """The profiles ``params`` defines (read without validation; the standard three where the
    file is not there or not readable)."""
    import yaml

    try:
        names = tuple(str(n) for n in (yaml.safe_load(Path(params).read_text()) or {})["profiles"])
    except (OSError, KeyError, TypeError, ValueError, yaml.YAMLError):
        return FALLBACK_PROFILES  # a broken file is reported, naming it, when a command reads it
    return names or FALLBACK_PROFILES


def add_common(parser: argparse.ArgumentParser, variant: bool = True) -> None:
    """Options every config-driven subcommand shares."""
    parser.add_argument("--params", default="params.yaml", help="parameters file (default: %(default)s)")
    names = profile_names()
    parser.add_argument("--profile", default=None, metavar="{" + ",".join(names) + "}",
                        help=f"profile to use, one of {', '.join(names)} (default: params.yaml's "
                             "`profile`)")
    if variant:
        parser.add_argument("--variant", default="dipe", help="variant name under `variants` (default: %(default)s)")
    parser.add_argument("--set", dest="overrides", action="append", default=[], metavar="KEY=VALUE",
                        help="override a setting, e.g. --set train.epochs=3 (repeatable)")


def build_parser(command: str | None = None) -> argparse.ArgumentParser:
    """The parser; only ``command``'s module is imported (none when it is None: the top-level
    help lists the commands from :data:`COMMANDS` alone)."""
    from dipe import __version__

    parser = argparse.ArgumentParser(prog="python -m dipe", description=DESCRIPTION, epilog=EXAMPLES,
                                     formatter_class=argparse.RawDescriptionHelpFormatter)
    parser.add_argument("--version", action="version", version=f"dipe {__version__}")
    sub = parser.add_subparsers(dest="command", required=True, metavar="COMMAND")
    for name, (module_name, help_text) in COMMANDS.items():
        command_parser = sub.add_parser(name, help=help_text, description=help_text)
        if name == command:
            module = importlib.import_module(module_name)
            module.add_arguments(command_parser)
            command_parser.set_defaults(_module=module)
    return parser


def main(argv: Sequence[str] | None = None) -> int:
    argv = list(sys.argv[1:] if argv is None else argv)
    command = next((a for a in argv if a in COMMANDS), None)
    args = build_parser(command).parse_args(argv)
    try:
        return int(args._module.main(args) or 0)
    except (DipeInputError, FileNotFoundError) as err:
        print(f"error: {err}", file=sys.stderr)
        return 2


if __name__ == "__main__":
    sys.exit(main())
