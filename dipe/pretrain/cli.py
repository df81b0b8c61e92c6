"""``python -m dipe pretrain``: the encoder's shared start for a profile (``dipe.pretrain``).

A profile whose ``train.weights`` does not name ``<paths.runs>/<profile>/pretrain/encoder.pt``
(``paper``: ``imagenet``) has nothing to pretrain: the command then only writes ``metrics.json``
saying so, so the pipeline stage runs under every profile. A ``train.decoder_weights`` that names
``<paths.runs>/<profile>/pretrain/decoder.pt`` needs ``pretrain.head: decoder``.
"""

from __future__ import annotations

import argparse

from dipe.cli import add_common


def add_arguments(parser: argparse.ArgumentParser) -> None:
    add_common(parser, variant=False)


def main(args: argparse.Namespace) -> int:
    from dipe.config import load_config
    from dipe.io import atomic_write_json
    from dipe.pretrain.run import pretrain, pretrain_paths

    # the segmentation task reads the KITTI Eigen-Zhou split, whichever variant is default
    cfg = load_config("dipe", args.profile, args.overrides, args.params)
    paths = pretrain_paths(cfg)
    weights = cfg.train.weights
    named = (weights not in ("scratch", "imagenet")
             and cfg.resolve_path(weights).resolve() == paths["encoder"].resolve())
    decoder = cfg.train.decoder_weights
    if (decoder is not None and cfg.pretrain.head != "decoder"
            and cfg.resolve_path(decoder).resolve() == paths["decoder"].resolve()):
        from dipe.config import ConfigError

        raise ConfigError(f"profiles.{cfg.profile}.train.decoder_weights = {decoder!r} names the "
                          f"pretrained decoder, but profiles.{cfg.profile}.pretrain.head = "
                          f"{cfg.pretrain.head!r} writes none; set pretrain.head: decoder")
    if not named:
        print(f"[pretrain {cfg.profile}] train.weights = {weights!r} does not name "
              f"{paths['encoder']}: nothing to pretrain")
        atomic_write_json(paths["metrics"], {"skipped": True, "train_weights": weights})
        return 0
    pretrain(cfg)
    return 0
