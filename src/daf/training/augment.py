"""Random-shift augmentation of image observations in training (beyond the paper).

An image encoder trained on a replay buffer of a few thousand frames fits those frames
and reads new ones far worse: refitted on a Kitchen pixel run's buffer, f_enc's state error
was 2.8-3.7 on the buffer's frames and 21-37 on 100 later episodes no weights had seen
(``scripts/probe_distill_refit.py --held-out``; shifts of 4 pixels did not close that gap,
``docs/results.md``). Shifting each training frame by a few
pixels, the edges replicated, is the augmentation of DrQ (Kostrikov et al., 2020) and RAD
(Laskin et al., 2020) for that overfitting: the scene's content and the relations between
its objects stay, their absolute place in the frame moves. Planning reads frames as they
are.
"""

from __future__ import annotations

import numpy as np


def random_shift(frames: np.ndarray, pad: int, rng: np.random.Generator) -> np.ndarray:
    """Each frame of ``frames`` ``(N, H, W, C)`` moved by its own integer offset drawn
    uniformly from [-pad, pad]^2, the border pixels repeated into what moves in; a new
    array of the same shape and dtype (``frames`` itself if ``pad`` is 0)."""
    if pad == 0:
        return frames
    if frames.ndim != 4:
        raise ValueError(f"random_shift needs frames (N, H, W, C), got shape {frames.shape}")
    n, h, w = frames.shape[:3]
    padded = np.pad(frames, ((0, 0), (pad, pad), (pad, pad), (0, 0)), mode="edge")
    dy = np.asarray(rng.integers(0, 2 * pad + 1, size=n))
    dx = np.asarray(rng.integers(0, 2 * pad + 1, size=n))
    rows = (dy[:, None] + np.arange(h)[None, :])[:, :, None]  # (N, H, 1)
    cols = (dx[:, None] + np.arange(w)[None, :])[:, None, :]  # (N, 1, W)
    return padded[np.arange(n)[:, None, None], rows, cols]
