"""How often one imagined pour fills the coffee machine's hopper from a mug without beans.

For a Kitchen run that decodes the env's state (``model.decoder_target="state"``): takes
the rows of the run's buffer where a feasible ``pour(coffee_machine)`` was executed with
no bean in the mug and none in the hopper (the true next state: still none), rolls one
step of f_trans from f_enc of the row's frame with the recorded parameters and with
parameters drawn uniformly from the skill's box, and prints the mean decoded hopper count
and the share of rows where it is 3 or more: the tail of false fills that MPC's argmax
over N sampled plans can pick from.

With ``--episodes K`` it also asks the same at the states MPC reaches: greedy MPC (the
snapshot's own planner) plays K held-out get-coffee episodes (seeds 1000000..), and at every
decision where the world holds no bean in the mug and none in the hopper, all N sampled
plans are rolled with f_trans; every pour into the machine that no place under the bean
tap precedes in its plan (so the mug is still empty there) is a pour from an empty mug,
and the share of them after which the decoded hopper holds 3 or more beans is that
decision's false-fill rate, over all such pours and over those the plan believes feasible
up to and including the pour (product of f_A 0.5 or more). Against the buffer's rate,
it says whether the states MPC plans from are worse, or whether the argmax only picks the
same tail. Each such decision's line also gives the mug's beans f_enc reads from the frame
and from the frame moved by each of the eight one-pixel moves.

    RUN=runs/kitchen-pixels-high/NAME-seed0
    python scripts/probe_false_fills.py $RUN/checkpoints/latest.pt \
        $RUN/checkpoints/model_001500.pt --episodes 10
"""

from __future__ import annotations

import argparse
import sys
from pathlib import Path
from typing import Any

import numpy as np
import torch

from daf.envs.kitchen import count_column
from daf.errors import run_script
from daf.models.world_model import obs_array, obs_tensor
from daf.planning.methods import make_planner
from daf.planning.shooting import ShootingPlanner
from daf.training.buffer import row_states
from daf.training.checkpoint import load_checkpoint, load_policy
from daf.training.envs import make_env
from daf.training.evaluate import load_model

sys.path.insert(0, str(Path(__file__).parent))
from probe_shift_reading import moved  # noqa: E402  (a sibling script)

FULL = 3.0
"""Decoded hopper beans that count as a fill."""
NUDGES = tuple((dy, dx) for dy in (-1, 0, 1) for dx in (-1, 0, 1) if (dy, dx) != (0, 0))
"""The eight one-pixel moves of a decision's frame f_enc also reads."""


def empty_pours(skills: torch.Tensor, pour: int, fill: int) -> torch.Tensor:
    """``(N, L)`` bool: the positions of sampled plans ``skills`` ``(N, L)`` that pour into
    the machine with no ``fill`` step (the place under the bean tap) before them in the
    plan."""
    filled_before = torch.cumsum((skills == fill).long(), dim=1) - (skills == fill).long()
    return (skills == pour) & (filled_before == 0)


@torch.inference_mode()
def rolled_counts(model: Any, z1: torch.Tensor, skills: torch.Tensor,
                  params: torch.Tensor, column: int) -> tuple[torch.Tensor, torch.Tensor]:
    """For N plans from the latent z_1 ``(1, D)``: the decoded state column ``column``
    after each step ``(N, L)`` and log prod_{j<=i} f_A(z_j, pi_j, theta_j) ``(N, L)``."""
    n, length = skills.shape
    s = model.initial(z1.expand(n, -1))
    counts, log_a = [], []
    done = torch.zeros(n)
    for i in range(length):
        z = model.latent(s)
        done = done + torch.nn.functional.logsigmoid(
            model.affordance_logits(z, skills[:, i], params[:, i]).float())
        s = model.transition(s, skills[:, i], params[:, i])
        counts.append(model.decode_obs(model.latent(s))[:, column])
        log_a.append(done)
    return torch.stack(counts, dim=1), torch.stack(log_a, dim=1)


def decision_rates(model_path: Path, episodes: int, seed: int) -> None:
    """The false-fill rates of the pours from an empty mug among the sampled plans at the
    decisions of greedy MPC where mug and hopper hold no beans (see the module docstring)."""
    policy = load_policy(model_path)
    env = make_env(policy.config.env)
    lib = env.library
    planner = make_planner(policy.config.method, load_model(policy), lib,
                           policy.config.planner)
    if not isinstance(planner, ShootingPlanner):
        raise SystemExit(f"{model_path}: this probe reads the shooting planner's samples")
    pour, fill = lib.index("pour(coffee_machine)"), lib.index("place(bean_tap)")
    mug, hopper = count_column("mug", "bean"), count_column("coffee_machine", "bean")
    goal = lib.goal_skill("get-coffee")
    gen, probe_gen = torch.Generator().manual_seed(seed), torch.Generator().manual_seed(seed)
    rates, believed_rates, pours, believed_pours = [], [], 0, 0
    tea = count_column("mug", "tea")
    # per step executed last: (rate, the mug's true tea, its beans and tea read by f_enc)
    by_last: dict[str, list[tuple[float, float, float, float]]] = {}
    for j in range(episodes):
        obs, _ = env.reset(seed=seed + j, options={"task": "get-coffee"})
        done, last, t = False, "(start)", 0
        while not done:
            x = obs_array(obs)
            now = env.state_vector()
            if now[mug] < 1 and now[hopper] < 1:  # its own draws: MPC draws as without it
                samples = planner.sample(obs_tensor(x).unsqueeze(0), goal, probe_gen)
                with torch.inference_mode():
                    z1 = planner.model.encode(obs_tensor(x).unsqueeze(0))
                counts, log_a = rolled_counts(planner.model, z1, samples.skills,
                                              samples.params, hopper)
                at = empty_pours(samples.skills, pour, fill)
                believed = at & (log_a >= np.log(0.5))
                if at.any():
                    pours += int(at.sum())
                    rates.append(float((counts[at] >= FULL).float().mean()))
                if believed.any():
                    believed_pours += int(believed.sum())
                    believed_rates.append(float((counts[believed] >= FULL).float().mean()))
                    with torch.inference_mode():
                        g = planner.model.decode_obs(z1)[0]
                        nudged = planner.model.decode_obs(planner.model.encode(
                            obs_tensor(np.stack([moved(x[None], dy, dx)[0]
                                                 for dy, dx in NUDGES]))))[:, mug]
                    by_last.setdefault(last, []).append(
                        (believed_rates[-1], float(now[tea]), float(g[mug]), float(g[tea])))
                    print(f"    episode {j} t={t} after {last}: rate {believed_rates[-1]:.3f}"
                          f"; mug tea {now[tea]:.0f}, decoded beans {float(g[mug]):.2f}, "
                          f"tea {float(g[tea]):.1f} (moved by a pixel: beans "
                          f"{float(nudged.median()):.2f} in the median, at most "
                          f"{float(nudged.max()):.2f}); held {env.held}", flush=True)
            plan = planner.plan(x, goal, gen)
            last, t = lib.skills[plan.skill].name, t + 1
            obs, _, terminated, truncated, _ = env.step(
                {"skill": plan.skill, "params": plan.params})
            done = terminated or truncated
        print(f"  episode {j}: {len(rates)} decisions with mug and hopper empty so far",
              flush=True)
    env.close()
    if not rates:
        print("  no decision with the mug and hopper empty had a pour in its samples")
        return
    print(f"at {len(rates)} decisions of greedy MPC with no bean in the mug or hopper "
          f"({episodes} get-coffee episodes): {pours} sampled pours from an empty mug, "
          f"hopper decoded {FULL:g}+ after them in {np.median(rates):.3f} of them in the "
          f"median decision (mean {np.mean(rates):.3f}, max {np.max(rates):.3f})")
    if believed_rates:
        print(f"  of those believed feasible up to the pour (prod f_A >= 0.5): "
              f"{believed_pours} pours at {len(believed_rates)} decisions, "
              f"{np.median(believed_rates):.3f} in the median decision "
              f"(mean {np.mean(believed_rates):.3f}); decisions at 0.1 or more: "
              f"{sum(r >= 0.1 for r in believed_rates)}")
        print("  by the step MPC executed last (decisions, mean rate, at 0.1 or more; "
              "the mug's tea true, and its beans and tea decoded from f_enc, means):")
        for name, rows in sorted(by_last.items(),
                                 key=lambda kv: -float(np.mean([r[0] for r in kv[1]]))):
            rate, t, b, d = np.mean(rows, axis=0)
            print(f"    {name}: {len(rows)}, {rate:.3f}, {sum(r[0] >= 0.1 for r in rows)}; "
                  f"tea {t:.1f}, decoded beans {b:.2f}, tea {d:.1f}")


def main() -> None:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("checkpoint", type=Path, help="the run's checkpoint (its buffer)")
    ap.add_argument("model", type=Path, help="the model snapshot to probe")
    ap.add_argument("--seed", type=int, default=0, help="seeds the uniform parameters")
    ap.add_argument("--episodes", type=int, default=0,
                    help="also measure at the decisions of this many held-out MPC episodes")
    args = ap.parse_args()
    if args.episodes < 0:
        raise SystemExit(f"--episodes must be 0 or more, got {args.episodes}")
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
    if len(rows):
        buffer_rates(model, b, rows, pour, hopper, lib.param_mask()[pour], args.seed)
    if args.episodes:
        decision_rates(args.model, args.episodes, 1_000_000)


def buffer_rates(model: Any, b: dict[str, np.ndarray], rows: np.ndarray, pour: int, hopper: int,
                 mask_row: np.ndarray, seed: int) -> None:
    """The buffer's rate: one imagined pour from each of ``rows``, with the recorded and
    with uniform parameters."""
    gen = torch.Generator().manual_seed(seed)
    mask = torch.as_tensor(mask_row, dtype=torch.float32)
    recorded = torch.as_tensor(b["params"][rows])
    uniform = (torch.rand(recorded.shape, generator=gen) * 2 - 1) * mask
    with torch.inference_mode():
        z = model.encode(torch.as_tensor(b["frames"][b["frame_index"][rows]]))
        for name, theta in (("recorded", recorded), ("uniform", uniform)):
            s = model.transition(model.initial(z), torch.full((len(rows),), pour), theta)
            beans = model.decode_obs(model.latent(s)).numpy()[:, hopper]
            print(f"  {name} parameters: hopper {beans.mean():.2f} beans in the mean, "
                  f"3 or more in {(beans >= FULL).mean():.2f} of the rows (max {beans.max():.1f})")


if __name__ == "__main__":
    run_script(main)
