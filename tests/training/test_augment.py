from __future__ import annotations

import numpy as np
import pytest

from daf.training.augment import random_shift


def test_each_frame_moves_by_its_own_offset_within_the_pad() -> None:
    rng = np.random.default_rng(0)
    frames = rng.integers(0, 256, size=(64, 12, 10, 3)).astype(np.uint8)
    shifted = random_shift(frames, 2, np.random.default_rng(1))
    assert shifted.shape == frames.shape and shifted.dtype == np.uint8
    offsets = set()
    for before, after in zip(frames, shifted, strict=True):
        # the middle of the shifted frame is the original's middle moved by (dy, dx)
        found = [(dy, dx) for dy in range(-2, 3) for dx in range(-2, 3)
                 if np.array_equal(after[2:-2, 2:-2], before[2 + dy:10 + dy, 2 + dx:8 + dx])]
        assert len(found) == 1
        offsets.add(found[0])
    assert len(offsets) > 10  # drawn per frame, not once per batch
    assert random_shift(frames, 0, rng) is frames


def test_moved_in_pixels_repeat_the_border() -> None:
    frame = np.arange(16, dtype=np.uint8).reshape(1, 4, 4, 1)
    for seed in range(20):
        out = random_shift(frame, 1, np.random.default_rng(seed))[0, :, :, 0]
        assert set(out.ravel()) <= set(frame.ravel())
        assert out[0, 0] in (0, 1, 4, 5)  # a corner comes from the corner's neighbourhood
    with pytest.raises(ValueError, match=r"needs frames \(N, H, W, C\)"):
        random_shift(frame[0], 1, np.random.default_rng(0))
