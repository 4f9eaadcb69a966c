"""Does the model know blue's skills after red is on the target? f_A along the oracle's blue.

For each seed the stack env is reset twice: once left at its start (red beyond the wall,
the state blue's own episodes begin from), once after the privileged oracle has put red on
the target (the state a stack episode reaches halfway; the hook lies where the hook stroke
left it). From each, the oracle plays blue's skeleton (grasp(tool), poke(cube2),
grasp(cube2), place(target)) as far as its steps are feasible (after red, place(target) is
not: red is in the way; there the centred place(cube1) that stack needs is asked instead).
Before each step the model's belief that it is afforded, sigmoid f_A(f_enc(o), pi, theta)
at the *observed* state, is recorded.
The env's checker says every recorded step is afforded, so a low belief is f_enc / f_A not
carrying what they learned from blue's own episodes over to the states stack passes
through (no imagination involved: every belief is read at a real state).

    python scripts/probe_blue_belief_after_red.py \
        runs/stack-goals/daf-unsure-seed0/checkpoints/model_000800.pt --episodes 10
"""

from __future__ import annotations

import argparse
from pathlib import Path
from typing import Any

import numpy as np
import torch

from daf.agents.oracle import ToolUseOracle
from daf.envs.tool_use import ToolUseEnv
from daf.errors import run_script
from daf.models.world_model import obs_array, obs_tensor
from daf.training.checkpoint import load_policy
from daf.training.evaluate import load_model

STEPS = ("grasp(tool)", "poke(cube2)", "grasp(cube2)", "place(target)")
STACK_STEP = "place(cube1)"
"""With cube2 held after red: the centred placement on cube1 that stack needs next."""


def main() -> None:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("model", type=Path)
    ap.add_argument("--episodes", type=int, default=10)
    args = ap.parse_args()
    torch.set_num_threads(1)
    policy = load_policy(args.model)
    model = load_model(policy)
    features = str(policy.config.env.kwargs.get("features", "world"))
    env = ToolUseEnv(task="stack", render_mode=None, features=features)
    lib = env.library
    beliefs: dict[str, dict[str, list[float]]] = {c: {s: [] for s in (*STEPS, STACK_STEP)}
                                                  for c in ("start", "after red")}

    def belief(obs: dict[str, Any], action: dict[str, Any]) -> float:
        x = obs_tensor(obs_array(obs)).unsqueeze(0)
        with torch.inference_mode():
            logit = model.affordance_logits(
                model.encode(x), torch.tensor([int(action["skill"])]),
                torch.as_tensor(np.asarray(action["params"], np.float32))[None])
        return float(torch.sigmoid(logit)[0])

    for seed in range(args.episodes):
        for cond in ("start", "after red"):
            obs, info = env.reset(seed=seed)
            if cond == "after red":
                obs, info, ok = ToolUseOracle(seed=seed).play(env, obs, info, "red", max_steps=7)
                if not ok:
                    continue
            oracle = ToolUseOracle(seed=seed)
            oracle.reset(env, obs, info, task="blue")
            for _ in range(len(STEPS)):
                action = oracle.act(obs, info)
                name = lib.skills[int(action["skill"])].name
                if name not in STEPS or not env.is_feasible(action):
                    break
                beliefs[cond][name].append(belief(obs, action))
                obs, _, terminated, _, info = env.step(action)
                if terminated:
                    break
            place = lib.action(STACK_STEP)  # centred on cube1
            if cond == "after red" and env.held == "cube2" and env.is_feasible(place):
                beliefs[cond][STACK_STEP].append(belief(obs, place))
    print(f"{args.model}: oracle's blue steps, model belief at the observed state "
          f"(median over episodes, n)")
    for cond in ("start", "after red"):
        row = ", ".join(f"{s} {np.median(v):.2f} ({len(v)})" if v else f"{s} -"
                        for s, v in beliefs[cond].items())
        print(f"  {cond:9s}: {row}")
    env.close()


if __name__ == "__main__":
    run_script(main)
