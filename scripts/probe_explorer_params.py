"""Where the affordance explorer puts the mug at the coffee machine, by its theta selection.

At the rows of a Kitchen run's buffer where the hopper holds 5 beans and the mug is held in
a side grasp (the state vector of every row: the hand-defined features, or the states a
run with ``model.decoder_target="state"`` records), asks the run's model, through
:class:`~daf.planning.explore.AffordanceExplorer` itself, for ``--draws`` parameter choices
of ``place(machine_platform)`` with each selection ("best": the one of 16 uniform draws f_A
likes best; "afforded": a random one of those f_A predicts afforded) and counts how many
command the mug's centre within 0.02 of the spout (|dx|, |dy| < 0.02 of the platform's
centre, 0.4 in the [-1, 1] units: roughly the window the coffee tap needs; uniform draws
hit it 0.16 of the time). Also prints the mean of f_A over a grid of (dx, dy) there.

    RUN=runs/kitchen-pixels/features-archive-goals-decoder-hopeless-explore-seed0
    python scripts/probe_explorer_params.py $RUN/checkpoints/latest.pt \
        $RUN/checkpoints/model_000400.pt --before 460
"""

from __future__ import annotations

import argparse
from pathlib import Path

import numpy as np
import torch

from daf.envs.kitchen import HOLDS_MUG, MIN_BEANS, SIDE_MODE, STATE_DIM, count_column
from daf.errors import run_script
from daf.models.world_model import obs_tensor
from daf.planning.config import EXPLORE_SELECTIONS
from daf.planning.explore import AffordanceExplorer
from daf.training.buffer import row_states
from daf.training.checkpoint import load_checkpoint
from daf.training.evaluate import load_model

WINDOW = 0.4
"""0.02 of the platform's +-0.05 box, in the [-1, 1] units of the parameters."""


def main() -> None:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("checkpoint", type=Path, help="a run checkpoint (its buffer is read)")
    ap.add_argument("model", type=Path, help="the model to ask (a snapshot of the same run)")
    ap.add_argument("--before", type=int, default=None,
                    help="only rows of the run's episodes numbered below this")
    ap.add_argument("--rows", type=int, default=200, help="at most this many rows (the first)")
    ap.add_argument("--draws", type=int, default=10, help="explorer choices per row")
    ap.add_argument("--seed", type=int, default=0)
    args = ap.parse_args()
    torch.set_num_threads(1)
    ckpt = load_checkpoint(args.checkpoint)
    b, lib = ckpt.buffer, ckpt.library
    states = row_states(b, STATE_DIM)
    if states is None:
        raise SystemExit(f"{args.checkpoint} is not a Kitchen run on the features (obs='state') "
                         "nor one that records the state (model.decoder_target='state')")
    frames = b["frames"] if "frames" in b else b["obs"]
    index = b["frame_index"] if "frames" in b else np.arange(len(states))
    keep = ((states[:, count_column("coffee_machine", "bean")] >= MIN_BEANS)
            & (states[:, HOLDS_MUG] > 0.5) & (states[:, SIDE_MODE] > 0.5))
    if args.before is not None:
        keep &= b["episode"] < args.before
    rows = np.flatnonzero(keep)[: args.rows]
    if len(rows) == 0:
        raise SystemExit(f"{args.checkpoint}: no row with {MIN_BEANS} beans in the hopper and "
                         "the mug held in a side grasp")
    model = load_model(args.model)
    skill = lib.index("place(machine_platform)")
    print(f"{args.model}: {len(rows)} rows of {args.checkpoint}")
    for selection in EXPLORE_SELECTIONS:
        gen = torch.Generator().manual_seed(args.seed)
        explorer = AffordanceExplorer(model, lib, gen, selection=selection)
        hits = 0
        for r in rows:
            x = obs_tensor(frames[index[[r]]])
            for _ in range(args.draws):
                hits += bool((np.abs(explorer.choose_params(x, skill)[:2]) < WINDOW).all())
        n = len(rows) * args.draws
        print(f"  {selection}: {hits} of {n} choices under the spout ({hits / n:.3f}; "
              f"uniform draws: {WINDOW ** 2:.2f})")
    g = np.linspace(-1.0, 1.0, 11)
    grid = torch.zeros(len(g) ** 2, lib.max_params)
    grid[:, 0] = torch.as_tensor(np.tile(g, len(g)), dtype=torch.float32)  # dx
    grid[:, 1] = torch.as_tensor(np.repeat(g, len(g)), dtype=torch.float32)  # dy
    total = torch.zeros(len(grid))
    with torch.inference_mode():
        for r in rows:
            z = model.encode(obs_tensor(frames[index[[r]]])).expand(len(grid), -1)
            total += torch.sigmoid(model.affordance_logits(
                z, torch.full((len(grid),), skill), grid))
    mean = (total / len(rows)).reshape(len(g), len(g)).numpy()
    print("  mean f_A(place(machine_platform)) over (dx, dy); rows dy = -1 .. 1, columns dx:")
    for line in mean:
        print("   " + " ".join(f"{v:.2f}" for v in line))


if __name__ == "__main__":
    run_script(main)
