"""Flip post-processing (Monodepth, Godard et al. 2017), optional and beyond the paper's tables.

The network also sees the mirrored image; its disparity, mirrored back, is blended with the plain
one: the mean in the middle, and near each side border the prediction whose view had that border
in the interior (the 5 % strip at the left edge takes the mirrored prediction, the right one the
plain prediction, with a linear ramp over the next 5 %). With ``x`` the column position in [0, 1]:
``m_l = 1 − clip(20 (x − 0.05), 0, 1)``, ``m_r = m_l`` mirrored, and
``out = m_r · d + m_l · d_f + (1 − m_l − m_r) · (d + d_f)/2``.
"""

from __future__ import annotations

import numpy as np

__all__ = ["flip_blend_weights", "flip_post_process"]


def flip_blend_weights(width: int) -> tuple[np.ndarray, np.ndarray]:
    """(W,) weights ``m_l`` (for the mirrored prediction) and ``m_r`` (for the plain one)."""
    x = np.linspace(0.0, 1.0, width)
    left = 1.0 - np.clip(20.0 * (x - 0.05), 0.0, 1.0)
    return left, left[::-1].copy()


def flip_post_process(disparity: np.ndarray, flipped_back: np.ndarray) -> np.ndarray:
    """Blend a disparity (...,H,W) with the prediction of the mirrored image mirrored back."""
    d = np.asarray(disparity, dtype=np.float32)
    f = np.asarray(flipped_back, dtype=np.float32)
    if d.shape != f.shape:
        raise ValueError(f"flip_post_process: shapes {d.shape} and {f.shape} differ")
    m_l, m_r = (w.astype(np.float32) for w in flip_blend_weights(d.shape[-1]))
    return m_r * d + m_l * f + (1.0 - m_l - m_r) * 0.5 * (d + f)
