"""Where does the model believe a grasp of the hook holds it, against where it does?

At the initial state of a held-out blue episode, grasp(tool) is tried in the env at every
point of a grid over its (x, y) parameters (z at the middle of its range) and marked where
the tool is then held. For each model, the belief at a grid point is the highest predicted
affordance of poke(cube2) (over 64 random poke parameters) in the latent state f_trans
predicts after that grasp: what MPC relies on when it plans grasp(tool), poke(cube2), ...
Prints the mean belief on the grasps that hold the tool and on those that miss, how many
grid points are believed above 0.9 and how many of those hold the tool (what a planner
that takes the best-scored grasp can hope for) and, with ``--show``, both maps (rows:
grasp y from +1 down to -1; ``#`` holds the tool; digits: belief x 10).

    python scripts/probe_grasp_belief.py runs/tool-use/daf-seed{0,1,2}/checkpoints/model_001000.pt
"""

from __future__ import annotations

import argparse
from pathlib import Path

import numpy as np
import torch

from daf.envs.tool_use import ToolUseEnv
from daf.models import DAFModel
from daf.models.world_model import obs_array, obs_tensor
from daf.training.evaluate import load_model


def grasp_grid(nx: int, ny: int) -> tuple[np.ndarray, np.ndarray]:
    return np.linspace(-0.95, 0.95, nx), np.linspace(-0.95, 0.95, ny)


def holds(env: ToolUseEnv, seed: int, xs: np.ndarray, ys: np.ndarray) -> np.ndarray:
    """``(ny, nx)`` whether grasp(tool) at each grid point holds the tool (from the env)."""
    lib = env.library
    grasp = lib.index("grasp(tool)")
    out = np.zeros((len(ys), len(xs)), dtype=bool)
    for i, y in enumerate(ys):
        for j, x in enumerate(xs):
            env.reset(seed=seed)
            theta = np.zeros(lib.max_params, dtype=np.float32)
            theta[:2] = (x, y)
            env.step({"skill": grasp, "params": theta})
            out[i, j] = env.held == "tool"
    return out


@torch.inference_mode()
def belief(model: DAFModel, env: ToolUseEnv, obs: np.ndarray, xs: np.ndarray,
           ys: np.ndarray, samples: int = 64) -> np.ndarray:
    """``(ny, nx)`` max over poke parameters of f_A(poke(cube2)) after the imagined grasp."""
    lib = env.library
    grasp, poke = lib.index("grasp(tool)"), lib.index("poke(cube2)")
    mask = torch.from_numpy(lib.param_mask())
    theta = torch.zeros(len(ys) * len(xs), lib.max_params)
    theta[:, :2] = torch.tensor([[x, y] for y in ys for x in xs], dtype=torch.float32)
    n = theta.shape[0]
    s1 = model.initial(model.encode(obs_tensor(obs).unsqueeze(0)))
    z2 = model.latent(model.transition(s1.expand(n, -1), torch.full((n,), grasp),
                                       theta * mask[grasp]))
    gen = torch.Generator().manual_seed(0)
    poke_theta = (2 * torch.rand(samples, lib.max_params, generator=gen) - 1) * mask[poke]
    a = torch.sigmoid(model.affordance_logits(
        z2.repeat_interleave(samples, 0), torch.full((n * samples,), poke),
        poke_theta.repeat(n, 1))).reshape(n, samples)
    return a.max(dim=1).values.reshape(len(ys), len(xs)).numpy()


def main() -> None:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("models", type=Path, nargs="+")
    ap.add_argument("--seed", type=int, default=1_000_003, help="env seed of the blue episode")
    ap.add_argument("--grid", type=int, nargs=2, default=(39, 20), metavar=("NX", "NY"))
    ap.add_argument("--show", action="store_true", help="print both maps")
    args = ap.parse_args()
    torch.set_num_threads(1)
    env = ToolUseEnv(task="blue", render_mode=None)
    xs, ys = grasp_grid(*args.grid)
    truth = holds(env, args.seed, xs, ys)
    obs, _ = env.reset(seed=args.seed)
    x0 = obs_array(obs)
    print(f"env seed {args.seed}: grasp(tool) holds the tool at {int(truth.sum())} of "
          f"{truth.size} grid points")
    for path in args.models:
        b = belief(load_model(path), env, x0, xs, ys)
        sure = b > 0.9
        print(f"{path}: belief on holding grasps {b[truth].mean():.2f}, on misses "
              f"{b[~truth].mean():.2f}; believed > 0.9: {int(sure.sum())} grid points, "
              f"{int((sure & truth).sum())} of them hold the tool "
              f"({(sure & truth).sum() / max(1, sure.sum()):.2f})")
        if args.show:
            for i in range(len(ys) - 1, -1, -1):
                marks = "".join("#" if t else "." for t in truth[i])
                digits = "".join(str(min(9, int(v * 10))) for v in b[i])
                print(f"  {ys[i]:+.2f} {marks}  {digits}")
    env.close()


if __name__ == "__main__":
    main()
