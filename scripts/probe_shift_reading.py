"""Is a pixel model's reading of the Kitchen bead counts locked to the pixel grid?

For a run with ``model.decoder_target="state"``: draws up to ``--rows`` rows of the run's
buffer where a count (beans in the mug, tea in the mug, beans in the hopper) is 3 or more
and as many where it is 0, and decodes g(f_enc(frame)) of each model file given, from the
frames as rendered and from the same frames moved by a pixel or two (the edges repeated,
as ``optim.augment_shift`` moves them in training). An encoder that reads the scene reads
about the same from a frame moved by a pixel (about a centimetre at the high camera's
table); one fitted to the exact pixels of its frames does not.

    RUN=runs/kitchen-pixels-high/NAME-seed0
    python scripts/probe_shift_reading.py $RUN/checkpoints/latest.pt \\
        $RUN/checkpoints/model_001500.pt runs/refit/NAME_shift1.pt
"""

from __future__ import annotations

import argparse
from pathlib import Path

import numpy as np
import torch

from daf.envs.kitchen import count_column
from daf.errors import run_script
from daf.training.buffer import row_states
from daf.training.checkpoint import load_checkpoint
from daf.training.evaluate import load_model

SHIFTS = ((0, 0), (0, 1), (1, 0), (-1, -1), (2, 0), (0, -2))
"""(rows down, columns right) each frame is moved by."""
COUNTS = {"beans in mug": ("mug", "bean"), "tea in mug": ("mug", "tea"),
          "beans in hopper": ("coffee_machine", "bean")}


def moved(frames: np.ndarray, dy: int, dx: int) -> np.ndarray:
    """``frames`` ``(N, H, W, C)`` moved ``dy`` pixels down and ``dx`` right, the border
    pixels repeated into what moves in."""
    pad = max(abs(dy), abs(dx))
    if pad == 0:
        return frames
    h, w = frames.shape[1:3]
    padded = np.pad(frames, ((0, 0), (pad, pad), (pad, pad), (0, 0)), mode="edge")
    return np.ascontiguousarray(padded[:, pad - dy:pad - dy + h, pad - dx:pad - dx + w])


def main() -> None:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("checkpoint", type=Path, help="the run's checkpoint (its buffer)")
    ap.add_argument("models", type=Path, nargs="+", help="model files to read with")
    ap.add_argument("--rows", type=int, default=150)
    ap.add_argument("--seed", type=int, default=0)
    args = ap.parse_args()
    if args.rows < 1:
        raise SystemExit(f"--rows must be a positive int, got {args.rows}")
    torch.set_num_threads(1)
    ckpt = load_checkpoint(args.checkpoint)
    b = ckpt.buffer
    states = row_states(b, ckpt.state_dim)
    if states is None or "frames" not in b:
        raise SystemExit(f"{args.checkpoint}: a pixel run that records the env's states "
                         "is needed (model.decoder_target='state')")
    print(f"decoded means at shifts (down, right) {', '.join(map(str, SHIFTS))}")
    for path in args.models:
        model = load_model(path)
        rng = np.random.default_rng(args.seed)
        print(path)
        for name, (obj, kind) in COUNTS.items():
            column = count_column(obj, kind)
            for label, rows in (("3 or more", np.flatnonzero(states[:, column] >= 3)),
                                ("none", np.flatnonzero(states[:, column] == 0))):
                if len(rows) == 0:
                    print(f"  {name}, {label}: no rows")
                    continue
                pick = rng.choice(rows, min(args.rows, len(rows)), replace=False)
                frames = b["frames"][b["frame_index"][pick]]
                with torch.no_grad():
                    read = [float(model.decode_obs(model.encode(torch.from_numpy(
                        moved(frames, dy, dx))))[:, column].mean()) for dy, dx in SHIFTS]
                print(f"  {name}, {label} ({len(pick)} rows, true "
                      f"{states[pick, column].mean():.2f}): "
                      + " ".join(f"{r:.2f}" for r in read), flush=True)


if __name__ == "__main__":
    run_script(main)
