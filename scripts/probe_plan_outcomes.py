"""Do the plans MPC chooses reach the goal when played out? Predicted C against the outcome.

Runs greedy MPC (the checkpoint's own planner config and env) on held-out episodes of a
task (seeds 1000000..; get-coffee by default). At every decision the chosen plan
(pi_1..pi_k, g) with predicted completion C is also played open loop from a saved copy of
the world: its steps before g are executed in order (the play stops at the first
infeasible one) and the outcome is whether the task's goal holds afterwards. The world is
then restored and MPC goes on with the plan's first step as usual. Prints, per band of C,
the decisions and the share whose plan reached the goal: a calibrated model's bands
match their C; an overconfident one chooses plans that believe in more than the world
gives.

For a Kitchen model that decodes the env's state (``model.decoder_target="state"``) it also
compares, along each chosen plan, the bead counts decoded from the imagined latents
(g(z) after each step rolled with f_trans from f_enc(o_t)) with the true ones after each
step played: the beans in the mug, the beans in the coffee machine's hopper and the
coffee in the mug. For every plan that believed (C >= 0.5) and missed, the first step
after which one of them differs by 3 beads or more is named; the counts of those steps
say where imagination leaves the world, and the counts the world held at those decisions
(tea in the mug or in the machine too) say from where. (The play-outs restore the world,
but its physics need not resume bit-identically, so later decisions can differ from a
plain ``daf eval``.)

    python scripts/probe_plan_outcomes.py \
        runs/kitchen-pixels-high/NAME-seed0/checkpoints/model_001500.pt --episodes 10
"""

from __future__ import annotations

import argparse
import json
from collections import Counter
from pathlib import Path

import numpy as np
import torch

from daf.envs.kitchen import KitchenEnv, count_column
from daf.errors import run_script
from daf.models.world_model import obs_array
from daf.planning.methods import make_planner
from daf.planning.shooting import ShootingPlanner
from daf.training.checkpoint import load_policy
from daf.training.envs import make_env
from daf.training.evaluate import load_model

BANDS = (0.0, 0.01, 0.1, 0.5, 0.9, 1.0001)
COUNTS = {"beans in mug": count_column("mug", "bean"),
          "beans in hopper": count_column("coffee_machine", "bean"),
          "coffee in mug": count_column("mug", "coffee")}
"""The Kitchen bead counts compared along a plan: name -> column of the state vector."""
BEFORE = {**COUNTS, "tea in mug": count_column("mug", "tea"),
          "tea in machine": count_column("coffee_machine", "tea")}
"""The counts recorded at the decision itself, for the plans that believed and missed."""
APART = 3.0
"""Beads by which an imagined count must differ from the true one to count as apart."""


def play_out(env: object, skills: tuple[int, ...], params: np.ndarray, goal: int,
             task: str) -> tuple[bool, int, list[np.ndarray]]:
    """Execute ``skills`` but the goal skill from a saved copy of the world; (whether the
    task's goal then holds, the steps executed feasibly, the state vector after each of
    them). The world is restored."""
    snap = env.save_state()  # type: ignore[attr-defined]
    done, states = 0, []
    try:
        for k, theta in zip(skills, params, strict=True):
            if k == goal:
                break
            _, _, _, _, info = env.step({"skill": int(k),  # type: ignore[attr-defined]
                                         "params": np.asarray(theta, np.float32)})
            if not info["feasible"]:
                break
            done += 1
            states.append(env.state_vector())  # type: ignore[attr-defined]
        reached = bool(env.goal_reached(task))  # type: ignore[attr-defined]
    finally:
        env.restore_state(snap)  # type: ignore[attr-defined]
        env.discard_state(snap)  # type: ignore[attr-defined]
    return reached, done, states


@torch.inference_mode()
def imagined_states(planner: ShootingPlanner, obs: np.ndarray, skills: tuple[int, ...],
                    params: np.ndarray, goal: int) -> list[np.ndarray]:
    """g(z) after each step before the goal skill, rolled with f_trans from f_enc(obs)
    (:meth:`ShootingPlanner.history_state`)."""
    before_goal = list(skills).index(goal) if goal in skills else len(skills)
    return [planner.model.decode_obs(planner.model.latent(  # type: ignore[attr-defined]
                planner.history_state(obs, skills[:i], params[:i])))[0].numpy()
            for i in range(1, before_goal + 1)]


def first_apart(imagined: list[np.ndarray], real: list[np.ndarray]) -> tuple[int, str] | None:
    """(step index, count name) of the first played step after which an imagined count of
    :data:`COUNTS` is :data:`APART` or more from the true one; None if none is."""
    for i, (a, b) in enumerate(zip(imagined, real, strict=False)):
        for name, col in COUNTS.items():
            if abs(float(a[col]) - float(b[col])) >= APART:
                return i, name
    return None


def main() -> None:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("model", type=Path)
    ap.add_argument("--episodes", type=int, default=10)
    ap.add_argument("--seed", type=int, default=1_000_000)
    ap.add_argument("--task", default="get-coffee")
    ap.add_argument("--out", type=Path, help="also write every decision as JSON")
    args = ap.parse_args()
    torch.set_num_threads(1)
    policy = load_policy(args.model)
    env = make_env(policy.config.env)
    if not hasattr(env, "save_state"):
        raise SystemExit(f"the {policy.config.env.domain!r} env cannot save its world")
    lib = env.library
    planner = make_planner(policy.config.method, load_model(policy), lib,
                           policy.config.planner)
    decodes = (isinstance(env, KitchenEnv) and isinstance(planner, ShootingPlanner)
               and policy.config.model.obs_decoder
               and policy.config.model.decoder_target == "state")
    apart: Counter[str] = Counter()
    gen = torch.Generator().manual_seed(args.seed)
    goal = lib.goal_skill(args.task)
    rows = []
    wins = 0
    for j in range(args.episodes):
        obs, info = env.reset(seed=args.seed + j, options={"task": args.task})
        done, t = False, 0
        while not done:
            x = obs_array(obs)
            plan = planner.plan(x, goal, gen)
            assert plan.all_params is not None
            reached, steps, real = play_out(env, plan.skills, plan.all_params, goal,
                                            args.task)
            names = [lib.skills[k].name for k in plan.skills]
            row = {"episode": j, "t": t, "c": plan.confidence, "reached": reached,
                   "steps_played": steps, "plan": names}
            note = ""
            if decodes and plan.confidence >= 0.5 and not reached:
                imagined = imagined_states(planner, x, plan.skills, plan.all_params, goal)
                where = first_apart(imagined, real)
                key = "none" if where is None else f"{names[where[0]]}: {where[1]}"
                apart[key] += 1
                row["apart"] = key
                row["counts"] = {n: {"imagined": [float(a[c]) for a in imagined],
                                     "real": [float(b[c]) for b in real]}
                                 for n, c in COUNTS.items()}
                now = env.state_vector()
                row["before"] = {n: float(now[c]) for n, c in BEFORE.items()}
                note = f" [apart after {key}]"
            rows.append(row)
            print(f"  episode {j} t={t} C {plan.confidence:.3g} "
                  f"{'reached' if reached else 'missed'} ({steps} of {len(names) - 1} "
                  f"steps before g feasible): {' '.join(names)}{note}", flush=True)
            obs, _, terminated, truncated, info = env.step(
                {"skill": plan.skill, "params": plan.params})
            done = terminated or truncated
            t += 1
        wins += bool(info["success"])
        print(f"episode {j}: {'success' if info['success'] else 'failure'} in {t} steps",
              flush=True)
    env.close()
    print(f"{args.model}: {args.episodes} {args.task} episodes, {wins} successes; "
          f"{len(rows)} decisions, chosen plans played out open loop by band of C:")
    for lo, hi in zip(BANDS[:-1], BANDS[1:], strict=True):
        band = [r for r in rows if lo <= r["c"] < hi]
        if band:
            hit = sum(r["reached"] for r in band)
            print(f"  C in [{lo:g}, {min(hi, 1.0):g}{']' if hi > 1 else ')'}: "
                  f"{len(band):>3} decisions, goal reached by {hit} "
                  f"({hit / len(band):.2f}), median C "
                  f"{float(np.median([r['c'] for r in band])):.3g}")
    if apart:
        print(f"believed (C >= 0.5) and missed, the first step after which a decoded count "
              f"is {APART:g} or more beads from the true one:")
        for key, n in apart.most_common():
            print(f"  {key}: {n}")
        missed = [r for r in rows if "before" in r]
        print("  at those decisions the world held (decisions with 3 or more):")
        for name in BEFORE:
            held = sum(r["before"][name] >= APART for r in missed)
            print(f"    {name}: {held} of {len(missed)}")
    if args.out is not None:
        args.out.parent.mkdir(parents=True, exist_ok=True)
        args.out.write_text(json.dumps({"model": str(args.model), "task": args.task,
                                        "decisions": rows}, indent=1) + "\n")


if __name__ == "__main__":
    run_script(main)
