"""How well a model's decoder of the state reads the Kitchen bead counts from single frames.

For a run with ``model.decoder_target="state"``: draws up to ``--rows`` rows of the run's
buffer where a bead count is at least 3 and as many where it is 0, decodes g(f_enc(frame))
of a model snapshot, and prints per (object, bead kind) the mean decoded count on each
side beside the true mean. Separates "the encoder does not see the beads" from "the run
never gets the beads there". Then the beans read into a mug that holds none: on rows where
it holds tea (3 or more) and on rows where it holds neither, the mean decoded beans and
the share read at 3 or more (tea mistaken for beans).

    RUN=runs/kitchen-pixels-high/daf-archive-goals-state-decoder-hopeless-explore-seed0
    python scripts/probe_state_decoder.py $RUN/checkpoints/latest.pt \\
        $RUN/checkpoints/model_001000.pt
"""

from __future__ import annotations

import argparse
from pathlib import Path

import numpy as np
import torch

from daf.envs.kitchen import COUNTED, STATE_DIM, count_column
from daf.envs.kitchen_scene import BEAD_KINDS
from daf.errors import run_script
from daf.training.checkpoint import load_checkpoint
from daf.training.evaluate import load_model


def main() -> None:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("checkpoint", type=Path, help="the run's checkpoint (its buffer)")
    ap.add_argument("model", type=Path, help="the model snapshot to probe")
    ap.add_argument("--rows", type=int, default=200)
    ap.add_argument("--seed", type=int, default=0)
    args = ap.parse_args()
    torch.set_num_threads(1)
    b = load_checkpoint(args.checkpoint).buffer
    states = b.get("states")
    if states is None or states.ndim != 2 or states.shape[1] != STATE_DIM:
        raise SystemExit(f"{args.checkpoint} records no Kitchen state vectors "
                         "(model.decoder_target='state')")
    model = load_model(args.model)
    if getattr(model, "decoder_target", None) != "state":
        raise SystemExit(f"{args.model} has no decoder of the state")
    frames, index = b["frames"], b["frame_index"]
    rng = np.random.default_rng(args.seed)
    for obj in COUNTED:
        for kind in BEAD_KINDS:
            column = count_column(obj, kind)
            parts = []
            for name, rows in (("at least 3", np.flatnonzero(states[:, column] >= 3)),
                               ("none", np.flatnonzero(states[:, column] == 0))):
                if len(rows) == 0:
                    parts.append(f"{name}: no rows")
                    continue
                pick = rng.choice(rows, min(args.rows, len(rows)), replace=False)
                with torch.no_grad():
                    decoded = model.decode_obs(model.encode(torch.from_numpy(
                        frames[index[pick]])))[:, column].numpy()
                parts.append(f"{name} ({len(rows)} rows): decoded {decoded.mean():.2f}, "
                             f"true {states[pick, column].mean():.2f}")
            print(f"{kind} in {obj}: " + "; ".join(parts), flush=True)
    beans, tea = count_column("mug", "bean"), count_column("mug", "tea")
    for name, rows in (("tea (3 or more)", np.flatnonzero((states[:, tea] >= 3)
                                                           & (states[:, beans] == 0))),
                       ("neither", np.flatnonzero((states[:, tea] == 0)
                                                  & (states[:, beans] == 0)))):
        if len(rows) == 0:
            print(f"beans read into a mug with {name} and no beans: no rows")
            continue
        pick = rng.choice(rows, min(args.rows, len(rows)), replace=False)
        with torch.no_grad():
            decoded = model.decode_obs(model.encode(torch.from_numpy(
                frames[index[pick]])))[:, beans].numpy()
        print(f"beans read into a mug with {name} and no beans ({len(rows)} rows, "
              f"{len(pick)} read): {decoded.mean():.2f} in the mean, 3 or more in "
              f"{(decoded >= 3).mean():.2f}", flush=True)


if __name__ == "__main__":
    run_script(main)
