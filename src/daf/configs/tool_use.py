"""Tool-Use configurations: red and blue learned jointly (the paper's Fig. 3, left) and the
tool-use + stack mixture (Fig. 3, right).

The paper does not list its hyperparameters; these are this project's: H = 9 covers the
9-step stack skeleton, N = 1000 plans per decision, K = 300 updates of B = 64 windows per
R = 10 episodes, 200 feasible-walk seed episodes, a fifth of the steps exploratory.
"""

from __future__ import annotations

from dataclasses import replace

from daf.models.config import ModelConfig
from daf.planning.config import PlannerConfig
from daf.training.config import EnvConfig, LoopConfig, OptimConfig, RunConfig

from . import NamedConfig

_MODEL = ModelConfig(latent_dim=64, hidden_dim=256, num_layers=2, dynamics="recurrent")
_OPTIM = OptimConfig(batch_size=64, overshoot=9, updates_per_iter=300, lr=1e-3)
_PLANNER = PlannerConfig(num_samples=1000, horizon=9, uniform_mix=0.1)
_LOOP = LoopConfig(
    seed_episodes=200,
    rollouts_per_iter=10,
    total_episodes=1000,
    explore_epsilon=0.2,
    explorer="feasible-walk",
    seed_policy="feasible-walk",
    goal_labels="all",
    eval_every=100,
    eval_episodes=20,
    checkpoint_every=100,
)

TOOL_USE_PAPER = RunConfig(
    env=EnvConfig(domain="tool-use", task="tool-use"),
    model=_MODEL,
    optim=_OPTIM,
    planner=_PLANNER,
    loop=_LOOP,
)
TOOL_USE = replace(
    TOOL_USE_PAPER,
    loop=replace(_LOOP, affordance_probes=4, eval_num_samples=3000),
)

_STACK_LOOP = replace(_LOOP, total_episodes=1500, chain_prob=0.5, lead_prob=0.5)
STACK_PAPER = RunConfig(
    env=EnvConfig(domain="tool-use", task="tool-use-stack"),
    model=_MODEL,
    optim=_OPTIM,
    planner=_PLANNER,
    loop=_STACK_LOOP,
)
STACK = RunConfig(
    env=EnvConfig(domain="tool-use", task="tool-use-stack"),
    model=replace(_MODEL, obs_decoder=True, param_bins=16),
    optim=replace(_OPTIM, reconstruction_weight=1.0, param_goal_weight=10.0),
    planner=replace(_PLANNER, param_proposal=0.9),
    loop=replace(_STACK_LOOP, goal_labels="every-step", archive_prob=0.5),
)


def _mlp(cfg: RunConfig) -> RunConfig:
    return replace(cfg, model=replace(cfg.model, dynamics="mlp"))


def _gc_planet(cfg: RunConfig) -> RunConfig:
    return replace(cfg, method="gc-planet", model=replace(cfg.model, reward_head=True),
                   loop=replace(cfg.loop, goal_labels="own"))


CONFIGS = (
    NamedConfig(
        "tool-use", "recommended",
        "Tool-Use red and blue (Fig. 3, left): DAF with 4 affordance probes per recorded "
        "state, evaluated with N = 3000 plans", TOOL_USE),
    NamedConfig(
        "stack", "recommended",
        "Tool-Use + stack (Fig. 3, right): DAF with archive starts, a state decoder, step "
        "goal labels and a learned parameter proposal f_theta fitted goal-weighted", STACK),
    NamedConfig(
        "tool-use-paper", "paper",
        "Tool-Use red and blue (Fig. 3, left): the paper's DAF (recurrent f_trans), all "
        "goal skills labelled", TOOL_USE_PAPER),
    NamedConfig(
        "stack-paper", "paper",
        "Tool-Use + stack (Fig. 3, right): the paper's DAF, with stepping-stone goals for "
        "tasks not yet plannable", STACK_PAPER),
    NamedConfig(
        "tool-use-mlp", "baseline",
        "Tool-Use red and blue (Fig. 3, left): DAF without the RNN (MLP f_trans)",
        _mlp(TOOL_USE_PAPER)),
    NamedConfig(
        "stack-mlp", "baseline",
        "Tool-Use + stack (Fig. 3, right): DAF without the RNN (MLP f_trans)",
        _mlp(STACK_PAPER)),
    NamedConfig(
        "tool-use-gcplanet", "baseline",
        "Tool-Use red and blue (Fig. 3, left): GC-PlaNet, a reward head and return planner "
        "on the same data budget", _gc_planet(TOOL_USE_PAPER)),
    NamedConfig(
        "stack-gcplanet", "baseline",
        "Tool-Use + stack (Fig. 3, right): GC-PlaNet on the same data budget",
        _gc_planet(STACK_PAPER)),
)
