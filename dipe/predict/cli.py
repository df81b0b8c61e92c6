"""``python -m dipe predict (--checkpoint PATH | --model FILE) INPUT... --out DIR``: depth for images,
folders, videos.

``--model``: a file of ``python -m dipe export`` (``depth.onnx`` run by onnxruntime, ``depth.pt``
by ``torch.jit.load``) with its JSON beside it; no checkpoint or training code is read.
Exit status 0 when every input was written, 1 when some could not be read (they are named).
"""

from __future__ import annotations

import argparse
import sys
from pathlib import Path

__all__ = ["add_arguments", "main"]


def add_arguments(parser: argparse.ArgumentParser) -> None:
    parser.add_argument("inputs", nargs="+", metavar="INPUT", help="image files, folders of images, video files")
    source = parser.add_mutually_exclusive_group(required=True)
    source.add_argument("--checkpoint",
                        help="a dipe checkpoint (runs/<profile>/<variant>/checkpoints/last.pt, or the run "
                             "folder) or an authors'-layout folder (encoder.pth, depth.pth)")
    source.add_argument("--model", help="an exported depth model (depth.onnx or depth.pt of python -m dipe "
                                        "export, its .json beside it)")
    parser.add_argument("--out", required=True, help="output folder")
    parser.add_argument("--recursive", action="store_true",
                        help="read the images and videos of the input folders' subfolders too "
                             "(outputs under <folder>/<subfolder>/)")
    parser.add_argument("--batch-size", type=int, default=None,
                        help="frames per forward pass (default: sized to the machine's free memory and "
                             "the network input, at most 8 on a CPU and 32 on a GPU)")
    parser.add_argument("--threads", type=int, default=None,
                        help="CPU threads for the network (default: the runtime's own, all cores)")
    parser.add_argument("--percentile", type=float, default=95.0,
                        help="colour-map the disparity from its minimum to this percentile (default: %(default)s)")
    parser.add_argument("--cmap", default="magma", help="matplotlib colour map (default: %(default)s)")
    parser.add_argument("--device", default=None,
                        help="torch device (default: cuda when available; an ONNX model runs on the CPU "
                             "unless given cuda)")
    parser.add_argument("--height", type=int, default=None, help="network input height (authors' layout only)")
    parser.add_argument("--width", type=int, default=None, help="network input width (authors' layout only)")
    parser.add_argument("--no-video", action="store_true", help="no side-by-side video for video inputs")
    parser.add_argument("--no-frame-files", action="store_true",
                        help="video inputs: no files per frame, only the side-by-side video")
    parser.add_argument("--quiet", action="store_true", help="no progress bars")
    parser.add_argument("--figure", default=None, metavar="PNG",
                        help="also draw a figure of a few evenly spread frames and their disparity")
    parser.add_argument("--figure-frames", type=int, default=3, help="frames in --figure (default: %(default)s)")


def _predictor(args: argparse.Namespace):
    from dipe.errors import DipeInputError

    if args.threads is not None and args.threads < 1:
        raise DipeInputError(f"--threads {args.threads}: need at least 1")
    if args.model:
        from dipe.predict.exported import load_exported

        if args.height or args.width:
            raise DipeInputError(f"{args.model}: an exported model has a fixed input size (its .json); "
                                 "export again with --height/--width for another")
        return load_exported(args.model, args.device, args.threads)
    from dipe.predict.model import load_predictor

    if args.threads:
        import torch

        torch.set_num_threads(args.threads)
    return load_predictor(args.checkpoint, args.device, args.height, args.width)


def main(args: argparse.Namespace) -> int:
    from matplotlib import colormaps

    from dipe.errors import DipeInputError
    from dipe.predict.run import predict_to_folder

    if args.cmap not in colormaps:
        raise DipeInputError(f"--cmap {args.cmap!r}: not a matplotlib colour map")
    if args.batch_size is not None and args.batch_size < 1:
        raise DipeInputError(f"--batch-size {args.batch_size}: need at least 1")
    predictor = _predictor(args)
    summary = predict_to_folder(predictor, args.inputs, args.out, percentile=args.percentile,
                                cmap=args.cmap, progress=not args.quiet, side_by_side=not args.no_video,
                                batch_size=args.batch_size, frame_files=not args.no_frame_files,
                                recursive=args.recursive)
    print(f"{summary.message()}; {predictor.scale} depth; {Path(args.out) / 'predict.json'}",
          file=sys.stderr if summary.failed else sys.stdout)
    if args.figure:
        from dipe.predict.figure import prediction_figure

        readable = [p for p in args.inputs if p not in {f for f, _ in summary.failed}]
        info = predictor.metadata()
        title = (f"{info.get('variant') or info.get('checkpoint') or info.get('model')}: "
                 f"{info.get('step', '?')} training steps, {predictor.scale} depth")
        print(prediction_figure(predictor, readable, args.figure, args.figure_frames, args.percentile,
                                args.cmap, title))
    return 1 if summary.failed else 0
