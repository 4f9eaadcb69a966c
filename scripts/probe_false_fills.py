"""How often one imagined pour fills the coffee machine's hopper from a mug without beans.

For a Kitchen run that decodes the env's state (``model.decoder_target="state"``): takes
the rows of the run's buffer where a feasible ``pour(coffee_machine)`` was executed with
no bean in the mug and none in the hopper (the true next state: still none), rolls one
step of f_trans from f_enc of the row's frame with the recorded parameters and with
parameters drawn uniformly from the skill's box, and prints the mean decoded hopper count
and the share of rows where it is 3 or more: the tail of false fills that MPC's argmax
over N sampled plans can pick from.

    RUN=runs/kitchen-pixels-high/NAME-seed0
    python scripts/probe_false_fills.py $RUN/checkpoints/latest.pt $RUN/checkpoints/model_001500.pt
"""

from __future__ import annotations

import argparse
from pathlib import Path

import numpy as np
import torch

from daf.envs.kitchen import count_column
from daf.training.buffer import row_states
from daf.training.checkpoint import load_checkpoint
from daf.training.evaluate import load_model


def main() -> None:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("checkpoint", type=Path, help="the run's checkpoint (its buffer)")
    ap.add_argument("model", type=Path, help="the model snapshot to probe")
    ap.add_argument("--seed", type=int, default=0, help="seeds the uniform parameters")
    args = ap.parse_args()
    torch.set_num_threads(1)
    ckpt = load_checkpoint(args.checkpoint)
    b, lib = ckpt.buffer, ckpt.library
    states = row_states(b, ckpt.state_dim)
    if states is None or "frames" not in b:
        raise SystemExit(f"{args.checkpoint}: a pixel run that records the env's states "
                         "is needed (model.decoder_target='state')")
    model = load_model(args.model)
    pour = lib.index("pour(coffee_machine)")
    mug, hopper = count_column("mug", "bean"), count_column("coffee_machine", "bean")
    rows = np.flatnonzero((b["skills"] == pour) & (b["feasible"] == 1)
                          & (states[:, mug] < 1) & (states[:, hopper] < 1))
    print(f"{args.checkpoint}: {len(rows)} feasible pours into the machine from a mug "
          f"without beans into an empty hopper; one imagined step, decoded by {args.model}:")
    if not len(rows):
        return
    gen = torch.Generator().manual_seed(args.seed)
    mask = torch.as_tensor(lib.param_mask()[pour], dtype=torch.float32)
    recorded = torch.as_tensor(b["params"][rows])
    uniform = (torch.rand(recorded.shape, generator=gen) * 2 - 1) * mask
    with torch.inference_mode():
        z = model.encode(torch.as_tensor(b["frames"][b["frame_index"][rows]]))
        for name, theta in (("recorded", recorded), ("uniform", uniform)):
            s = model.transition(model.initial(z), torch.full((len(rows),), pour), theta)
            beans = model.decode_obs(model.latent(s)).numpy()[:, hopper]
            print(f"  {name} parameters: hopper {beans.mean():.2f} beans in the mean, "
                  f"3 or more in {(beans >= 3).mean():.2f} of the rows (max {beans.max():.1f})")


if __name__ == "__main__":
    main()
