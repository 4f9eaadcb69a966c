"""Where does the model believe a grasp of the hook lets it poke, against where it does?

At the initial state of a held-out blue episode, grasp(tool) is tried in the env at the
cell centres of the plan-score heatmaps' grid over its (x, y) parameters (z at the middle of
its range); each grid point is marked where the tool is then held and where poke(cube2) is
then afforded at any of 64 fixed random poke parameters (the env's feasibility checker).
For each model, the belief at a grid point is the highest predicted affordance of
poke(cube2) over the same 64 parameters in the latent state f_trans predicts after that
grasp: what MPC relies on when it plans grasp(tool), poke(cube2), ... Prints the mean
belief on the grasps that hold the tool, on those that miss and on those after which poke
is afforded, how many grid points are believed above 0.9 and how many of those hold the
tool and afford poke (what a planner that takes the best-scored grasp can hope for) and,
with ``--show``, both maps (rows: grasp y from +1 down to -1; ``#`` poke afforded, ``+``
the tool held but no poke afforded, ``.`` a miss; digits: belief x 10).

    python scripts/probe_grasp_belief.py results/tool-use/snapshots/daf/model_001000.pt
"""

from __future__ import annotations

import argparse
from pathlib import Path

import numpy as np
import torch

from daf.envs.tool_use import ToolUseEnv
from daf.errors import run_script
from daf.experiments.heatmaps import grasp_grid
from daf.models import LatentModel
from daf.models.world_model import obs_array, obs_tensor
from daf.training.evaluate import load_model


def poke_params(env: ToolUseEnv, samples: int = 64) -> torch.Tensor:
    """``(samples, P)`` the fixed random poke(cube2) parameters belief and truth both use."""
    lib = env.library
    gen = torch.Generator().manual_seed(0)
    mask = torch.from_numpy(lib.param_mask()[lib.index("poke(cube2)")])
    return (2 * torch.rand(samples, lib.max_params, generator=gen) - 1) * mask


def truth(env: ToolUseEnv, seed: int, grid: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
    """``(G, G)`` maps from the env (reset to episode ``seed`` before each grasp): whether
    grasp(tool) at each grid point ``(G, G, P)`` holds the tool, and whether poke(cube2) is
    then afforded at any of the :func:`poke_params`."""
    lib = env.library
    grasp, poke = lib.index("grasp(tool)"), lib.index("poke(cube2)")
    pokes = poke_params(env).numpy()
    held = np.zeros(grid.shape[:2], dtype=bool)
    afforded = np.zeros(grid.shape[:2], dtype=bool)
    for idx in np.ndindex(*grid.shape[:2]):
        env.reset(seed=seed)
        env.step({"skill": grasp, "params": grid[idx]})
        held[idx] = env.held == "tool"
        afforded[idx] = held[idx] and any(
            env.is_feasible({"skill": poke, "params": t}) for t in pokes)
    return held, afforded


@torch.inference_mode()
def belief(model: LatentModel, env: ToolUseEnv, obs: np.ndarray, grid: np.ndarray) -> np.ndarray:
    """``(G, G)`` max over :func:`poke_params` of f_A(poke(cube2)) after the imagined grasp."""
    lib = env.library
    grasp, poke = lib.index("grasp(tool)"), lib.index("poke(cube2)")
    theta = torch.from_numpy(grid.reshape(-1, lib.max_params))
    n = theta.shape[0]
    s1 = model.initial(model.encode(obs_tensor(obs).unsqueeze(0)))
    z2 = model.latent(model.transition(s1.expand(n, -1), torch.full((n,), grasp), theta))
    poke_theta = poke_params(env)
    samples = poke_theta.shape[0]
    a = torch.sigmoid(model.affordance_logits(
        z2.repeat_interleave(samples, 0), torch.full((n * samples,), poke),
        poke_theta.repeat(n, 1))).reshape(n, samples)
    return a.max(dim=1).values.reshape(grid.shape[:2]).numpy()


def main() -> None:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("models", type=Path, nargs="+")
    ap.add_argument("--seed", type=int, default=1_000_003, help="env seed of the blue episode")
    ap.add_argument("--grid", type=int, default=30, help="grid points per axis")
    ap.add_argument("--show", action="store_true", help="print both maps")
    args = ap.parse_args()
    torch.set_num_threads(1)
    env = ToolUseEnv(task="blue", render_mode=None)
    # cell centres of the plan-score heatmaps' grid, z at the middle of its range
    grid = grasp_grid(env.library, env.library.index("grasp(tool)"), args.grid, 0.0)
    held, afforded = truth(env, args.seed, grid)
    obs, _ = env.reset(seed=args.seed)
    x0 = obs_array(obs)
    print(f"env seed {args.seed}: grasp(tool) holds the tool at {int(held.sum())} of "
          f"{held.size} grid points, and poke(cube2) is then afforded at {int(afforded.sum())}")
    for path in args.models:
        b = belief(load_model(path), env, x0, grid)
        sure = b > 0.9
        n = max(1, int(sure.sum()))
        print(f"{path}: belief on holding grasps {b[held].mean():.2f}, on misses "
              f"{b[~held].mean():.2f}, where poke is afforded {b[afforded].mean():.2f}; "
              f"believed > 0.9: {int(sure.sum())} grid points, {int((sure & held).sum())} "
              f"of them hold the tool ({(sure & held).sum() / n:.2f}), "
              f"{int((sure & afforded).sum())} afford poke ({(sure & afforded).sum() / n:.2f})")
        if args.show:  # rows: y from +1 down to -1 ([i, j] is (x_i, y_j))
            for j in range(args.grid - 1, -1, -1):
                marks = "".join("#" if a else "+" if h else "."
                                for h, a in zip(held[:, j], afforded[:, j], strict=True))
                digits = "".join(str(min(9, int(v * 10))) for v in b[:, j])
                print(f"  {grid[0, j, 1]:+.2f} {marks}  {digits}")
    env.close()


if __name__ == "__main__":
    run_script(main)
