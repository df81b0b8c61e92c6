"""Measurements against the synthetic world's truth: the paper's mechanism without training noise.

The synthetic world knows every pixel's depth, motion pattern and object instance, and the true
ego-motion. With those in place of the networks' outputs, the training's own photometric error and
masks show what the objective asks of each motion pattern before any network has learned:

- :mod:`dipe.truth.reprojection`: the photometric error of the sources warped with a given depth
  and the true poses, and whether each target pixel is visible in each source (pure tensors);
- :mod:`dipe.truth.optimum`: the photometric optimum ``s*`` of a region, the depth scale that
  minimises its mean min-over-sources error (paper Sec. III-A, Fig. 2);
- :mod:`dipe.truth.kept`: the share of each pattern's pixels each mask keeps (Sec. III-B/D);
- :mod:`dipe.truth.floor`: the evaluation protocols applied to the world's exact depth (the
  ground truth's own floor);
- :mod:`dipe.truth.frames`: the world's frames, truth and poses at the network's resolution;
- :mod:`dipe.truth.run`: ``python -m dipe truth``, all of it into ``results/metrics/truth/``.

May import ``dipe.config``, ``dipe.io``, ``dipe.errors``, ``dipe.geometry``, ``dipe.photometric``,
``dipe.masks``, ``dipe.data``, ``dipe.evaluate`` and ``dipe.metrics``.
"""
