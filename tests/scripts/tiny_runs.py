"""A tiny pixel run to probe: the synthetic lock chain drawn as 32 x 32 frames, a small
ResNet encoder, optionally with the env's state decoded as a training target."""

from __future__ import annotations

from dataclasses import replace
from pathlib import Path

from daf.models import ModelConfig
from daf.planning import PlannerConfig
from daf.training import preset
from daf.training.config import LoopConfig
from daf.training.loop import train


def train_tiny_image_run(folder: Path, states: bool, updates: int, seed_episodes: int,
                         rollouts: int, num_samples: int) -> Path:
    """Train it into ``folder`` (``seed_episodes`` + one iteration of ``rollouts``
    episodes, ``updates`` updates per iteration); returns its ``checkpoints/latest.pt``."""
    cfg = preset("synthetic-fast")
    cfg = replace(
        cfg, env=replace(cfg.env, kwargs={**cfg.env.kwargs, "obs": "image", "image_size": 32}),
        model=ModelConfig(encoder="resnet", latent_dim=16, hidden_dim=32, rnn_dim=32,
                          conv_channels=(8, 16), conv_strides=(2, 1), obs_decoder=states,
                          decoder_target="state"),
        optim=replace(cfg.optim, batch_size=16, updates_per_iter=updates,
                      reconstruction_weight=0.5 if states else 0.0),
        planner=PlannerConfig(num_samples=num_samples, horizon=4),
        loop=LoopConfig(seed_episodes=seed_episodes, rollouts_per_iter=rollouts,
                        total_episodes=seed_episodes + rollouts, explore_epsilon=0.3,
                        eval_every=0, eval_episodes=1, checkpoint_every=8))
    train(cfg, folder)
    return folder / "checkpoints" / "latest.pt"
