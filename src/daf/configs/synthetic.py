"""Small runs on the synthetic lock chain (``daf.envs.synthetic``): a first try in a minute,
and the end-to-end tests."""

from __future__ import annotations

from dataclasses import replace

from daf.models.config import ModelConfig
from daf.planning.config import PlannerConfig
from daf.training.config import EnvConfig, LoopConfig, OptimConfig, RunConfig

from . import NamedConfig

SYNTHETIC_FAST = RunConfig(
    env=EnvConfig(domain="synthetic", task="chain", kwargs={"num_locks": 3, "window": 0.4},
                  step_budget=12),
    model=ModelConfig(latent_dim=32, hidden_dim=64, num_layers=2, dynamics="recurrent",
                      rnn_dim=64),
    optim=OptimConfig(batch_size=64, overshoot=6, updates_per_iter=30, lr=3e-3),
    planner=PlannerConfig(num_samples=256, horizon=6, uniform_mix=0.2),
    loop=LoopConfig(
        seed_episodes=100,
        rollouts_per_iter=5,
        total_episodes=400,
        explore_epsilon=0.3,
        eval_every=50,
        eval_episodes=20,
        checkpoint_every=100,
    ),
)
SYNTHETIC_GCPLANET = replace(
    SYNTHETIC_FAST, method="gc-planet",
    model=replace(SYNTHETIC_FAST.model, reward_head=True),
    loop=replace(SYNTHETIC_FAST.loop, explorer="feasible-walk"))

CONFIGS = (
    NamedConfig(
        "synthetic-fast", "test",
        "The 3-lock synthetic chain, a small DAF model, 400 episodes (a few minutes): tests "
        "and a first try", SYNTHETIC_FAST),
    NamedConfig(
        "synthetic-gcplanet", "test",
        "synthetic-fast with GC-PlaNet: tests of the baseline's path", SYNTHETIC_GCPLANET),
)
