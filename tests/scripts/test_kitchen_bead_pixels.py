"""scripts/kitchen_bead_pixels.py: what of the get-coffee chain a camera sees, in pixels."""

from __future__ import annotations

import json
import sys
from pathlib import Path

import pytest
from script_loader import load_script


def test_counts_the_pixels_of_every_filled_container(
        tmp_path: Path, monkeypatch: pytest.MonkeyPatch) -> None:
    script = load_script("kitchen_bead_pixels")
    out = tmp_path / "pixels"
    monkeypatch.setattr(sys, "argv", ["kitchen_bead_pixels", "--seeds", "1", "--cameras",
                                      "high", "--out", str(out)])
    script.main()
    result = json.loads(out.with_suffix(".json").read_text())
    assert result["seeds"] == 1 and result["bead_view_scale"] == 1.0
    pixels = result["pixels"]
    assert set(pixels) == set(script.TARGETS)
    # the oracle's chain fills the mug with beans, the hopper, then the mug with coffee
    for target in script.TARGETS:
        seen = pixels[target]["high"]
        assert seen and all(v >= 0 for v in seen), (target, seen)
        assert result["summary"][target]["high"]["frames"] == len(seen)
    assert max(pixels["hopper beans"]["high"]) > 0


def test_refuses_no_seeds(monkeypatch: pytest.MonkeyPatch) -> None:
    script = load_script("kitchen_bead_pixels")
    monkeypatch.setattr(sys, "argv", ["kitchen_bead_pixels", "--seeds", "0"])
    with pytest.raises(SystemExit, match="--seeds must be >= 1, got 0"):
        script.main()
    monkeypatch.setattr(sys, "argv", ["kitchen_bead_pixels", "--bead-view-scale", "5"])
    with pytest.raises(SystemExit, match=r"bead_view_scale must be a number in \[1, 3\]"):
        script.main()
