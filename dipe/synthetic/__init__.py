"""The embedded synthetic driving world, written in the real datasets' on-disk formats.

A procedural road world (``road``, ``scenery``, ``agents``, ``world``) is ray-cast (``render``)
for KITTI-like and Cityscapes-like rigs (``rig``), passed through sensor effects (``sensor``) and
written as KITTI raw, the KITTI depth benchmark, KITTI odometry and Cityscapes, plus the paper's
motion-pattern labels and split lists (``plan``, ``jobs``, ``formats``, ``generate``).

Entry points: ``generate(cfg.synthetic, cfg.data, root)`` and ``python -m dipe synth``.

Imports: this package depends on ``dipe.config`` and ``dipe.io`` only.
"""

from dipe.synthetic.generate import GenerateResult, generate, read_manifest, settings_hash
from dipe.synthetic.labels import CS, MOTION, MOTION_NAMES

__all__ = ["generate", "GenerateResult", "read_manifest", "settings_hash", "CS", "MOTION", "MOTION_NAMES"]
