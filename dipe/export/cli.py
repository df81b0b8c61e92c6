"""``python -m dipe export --checkpoint CKPT --format onnx|torchscript|both --out DIR``.

Writes ``DIR/depth.onnx`` (or ``.pt``) and, for a monocular checkpoint, ``DIR/pose.onnx``, each with
its JSON (``depth.onnx.json``). Exit status 0 when every export passed its check against the
eager model, 2 on bad input or a failed check (named).
"""

from __future__ import annotations

import argparse

__all__ = ["add_arguments", "main"]


def add_arguments(parser: argparse.ArgumentParser) -> None:
    from dipe.export.formats import ONNX_OPSET

    parser.add_argument("--checkpoint", required=True,
                        help="a dipe checkpoint (last.pt, or the run folder) or an authors'-layout folder "
                             "(encoder.pth, depth.pth [, pose_encoder.pth, pose.pth])")
    parser.add_argument("--format", required=True, choices=["onnx", "torchscript", "both"],
                        help="onnx (.onnx, through torch.onnx), torchscript (.pt, torch.jit.trace), or both")
    parser.add_argument("--out", required=True, help="output folder")
    parser.add_argument("--height", type=int, default=None,
                        help="network input height, a multiple of 32 (default: the training size)")
    parser.add_argument("--width", type=int, default=None,
                        help="network input width, a multiple of 32 (default: the training size)")
    parser.add_argument("--networks", nargs="+", default=["depth", "pose"], choices=["depth", "pose"],
                        help="which networks (default: depth, and pose where the checkpoint has one)")
    parser.add_argument("--check-inputs", nargs="+", default=None, metavar="INPUT",
                        help="images, folders or videos whose first frames the export is checked on "
                             "(default: seeded noise)")
    parser.add_argument("--opset", type=int, default=ONNX_OPSET, help="ONNX opset (default: %(default)s)")
    parser.add_argument("--quiet", action="store_true", help="no progress bar")


def main(args: argparse.Namespace) -> int:
    from dipe.export.run import export_checkpoint

    formats = ["torchscript", "onnx"] if args.format == "both" else [args.format]
    if args.opset < 18:
        from dipe.errors import DipeInputError

        raise DipeInputError(f"--opset {args.opset}: the torch.export-based ONNX exporter writes opset 18 or later")
    results = export_checkpoint(args.checkpoint, args.out, formats, height=args.height, width=args.width,
                                networks=list(dict.fromkeys(args.networks)), check_inputs=args.check_inputs,
                                opset=args.opset, progress=not args.quiet)
    for r in results:
        diff = (f"max relative difference {r.check['max_rel_diff']:.1e}" if "max_rel_diff" in r.check
                else f"max absolute difference {r.check['max_abs_diff']:.1e}")
        print(f"{r.model} ({r.network}, {r.format}): checked against the eager model with "
              f"{r.check['runtime']} at batch sizes {r.check['batch_sizes']}, {diff}; {r.meta}")
    if "pose" in args.networks and not any(r.network == "pose" for r in results):
        print(f"{args.checkpoint}: no pose network (stereo or depth-supervised training); exported the depth network")
    return 0
