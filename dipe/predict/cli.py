"""``python -m dipe predict --checkpoint PATH INPUT... --out DIR``: depth for images, folders, videos.

Exit status 0 when every input was written, 1 when some could not be read (they are named).
"""

from __future__ import annotations

import argparse
import sys

__all__ = ["add_arguments", "main"]


def add_arguments(parser: argparse.ArgumentParser) -> None:
    parser.add_argument("inputs", nargs="+", metavar="INPUT", help="image files, folders of images, video files")
    parser.add_argument("--checkpoint", required=True,
                        help="a dipe checkpoint (runs/<profile>/<variant>/checkpoints/last.pt, or the run "
                             "folder) or an authors'-layout folder (encoder.pth, depth.pth)")
    parser.add_argument("--out", required=True, help="output folder")
    parser.add_argument("--percentile", type=float, default=95.0,
                        help="colour-map the disparity from its minimum to this percentile (default: %(default)s)")
    parser.add_argument("--cmap", default="magma", help="matplotlib colour map (default: %(default)s)")
    parser.add_argument("--device", default=None, help="torch device (default: cuda when available)")
    parser.add_argument("--height", type=int, default=None, help="network input height (authors' layout only)")
    parser.add_argument("--width", type=int, default=None, help="network input width (authors' layout only)")
    parser.add_argument("--no-video", action="store_true", help="no side-by-side video for video inputs")
    parser.add_argument("--quiet", action="store_true", help="no progress bars")
    parser.add_argument("--figure", default=None, metavar="PNG",
                        help="also draw a figure of a few evenly spread frames and their disparity")
    parser.add_argument("--figure-frames", type=int, default=3, help="frames in --figure (default: %(default)s)")


def main(args: argparse.Namespace) -> int:
    from matplotlib import colormaps

    from dipe.errors import DipeInputError
    from dipe.predict.model import load_predictor
    from dipe.predict.run import predict_to_folder

    if args.cmap not in colormaps:
        raise DipeInputError(f"--cmap {args.cmap!r}: not a matplotlib colour map")
    predictor = load_predictor(args.checkpoint, args.device, args.height, args.width)
    summary = predict_to_folder(predictor, args.inputs, args.out, percentile=args.percentile,
                                cmap=args.cmap, progress=not args.quiet, side_by_side=not args.no_video)
    print(f"{summary.message()}; {predictor.scale} depth; {args.out}/predict.json",
          file=sys.stderr if summary.failed else sys.stdout)
    if args.figure:
        from dipe.predict.figure import prediction_figure

        readable = [p for p in args.inputs if p not in {f for f, _ in summary.failed}]
        info = predictor.metadata()
        title = (f"{info.get('variant') or info['checkpoint']}: {info.get('step', '?')} training steps, "
                 f"{predictor.scale} depth")
        print(prediction_figure(predictor, readable, args.figure, args.figure_frames, args.percentile,
                                args.cmap, title))
    return 1 if summary.failed else 0
