"""The affordance explorer's theta selection: f_A's best draw, or any draw f_A affords."""

from __future__ import annotations

import numpy as np
import pytest
import torch

import daf
from daf.planning.explore import AffordanceExplorer
from daf.training.config import ConfigError, LoopConfig, RunConfig
from daf.training.validation import validate


class RampModel:
    """f_A rising along theta_0: afforded (logit >= 0) for theta_0 >= ``edge``, best at 1."""

    def __init__(self, edge: float) -> None:
        self.edge = edge

    def encode(self, obs: torch.Tensor) -> torch.Tensor:
        return torch.zeros(obs.shape[0], 1)

    def affordance_logits(self, z: torch.Tensor, skill: torch.Tensor,
                          params: torch.Tensor) -> torch.Tensor:
        return 4.0 * (params[:, 0] - self.edge)


def _choices(selection: str, edge: float, n: int = 400) -> tuple[np.ndarray, int]:
    env = daf.make("synthetic", task="chain")
    lib = env.library
    env.close()
    skill = next(i for i, s in enumerate(lib.skills) if s.dim > 0)
    explorer = AffordanceExplorer(RampModel(edge), lib, torch.Generator().manual_seed(0),  # type: ignore[arg-type]
                                  selection=selection)
    x = torch.zeros(1, 3)
    return np.array([explorer.choose_params(x, skill)[0] for _ in range(n)]), skill


def test_best_sits_at_the_peak_and_afforded_covers_the_afforded_region() -> None:
    best, _ = _choices("best", edge=-0.5)
    afforded, _ = _choices("afforded", edge=-0.5)
    # the best of 16 uniform draws on [-1, 1] lies above 0.6 with probability 1 - 0.8^16
    assert np.mean(best > 0.6) > 0.9
    # a random afforded draw is uniform on [-0.5, 1]: never below the edge, often low
    assert afforded.min() >= -0.5
    assert 0.15 < np.mean(afforded < 0.0) < 0.5
    assert abs(afforded.mean() - 0.25) < 0.1


def test_afforded_falls_back_to_the_best_draw_when_none_is_afforded() -> None:
    best, _ = _choices("best", edge=2.0, n=50)  # f_A < 0.5 everywhere in the box
    afforded, _ = _choices("afforded", edge=2.0, n=50)
    assert np.array_equal(best, afforded)


def test_unknown_selection_is_refused() -> None:
    env = daf.make("synthetic", task="chain")
    with pytest.raises(ValueError, match="selection must be one of best, afforded, got 'x'"):
        AffordanceExplorer(RampModel(0.0), env.library, torch.Generator(),  # type: ignore[arg-type]
                           selection="x")
    env.close()
    with pytest.raises(ConfigError,
                       match="loop.explore_params must be one of best, afforded, got 'all'"):
        validate(RunConfig(loop=LoopConfig(explore_params="all")))
