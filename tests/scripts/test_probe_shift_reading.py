"""scripts/probe_shift_reading.py: frames moved by whole pixels, the edges repeated."""

from __future__ import annotations

import numpy as np
from script_loader import load_script


def test_moved_frames_carry_their_content_down_and_right_and_repeat_the_edges() -> None:
    probe = load_script("probe_shift_reading")
    frames = np.arange(2 * 4 * 5 * 3, dtype=np.uint8).reshape(2, 4, 5, 3)
    assert probe.moved(frames, 0, 0) is frames
    down = probe.moved(frames, 1, 0)
    assert down.shape == frames.shape and down.dtype == frames.dtype
    np.testing.assert_array_equal(down[:, 1:], frames[:, :-1])
    np.testing.assert_array_equal(down[:, 0], frames[:, 0])  # the top row repeated
    left2 = probe.moved(frames, 0, -2)
    np.testing.assert_array_equal(left2[:, :, :-2], frames[:, :, 2:])
    np.testing.assert_array_equal(left2[:, :, -1], frames[:, :, -1])  # the right edge
    diag = probe.moved(frames, -1, 1)
    np.testing.assert_array_equal(diag[:, :-1, 1:], frames[:, 1:, :-1])
