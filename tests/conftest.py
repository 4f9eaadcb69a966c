from __future__ import annotations

from collections.abc import Callable, Iterator, Sequence
from dataclasses import replace
from pathlib import Path

import numpy as np
import pytest
import torch

import daf
from daf.configs import get_config
from daf.envs.base import SkillEnv
from daf.envs.tool_use import ToolUseEnv
from daf.models import DAFModel
from daf.training.checkpoint import PolicyFile, save_policy
from daf.training.envs import make_env, obs_shape


@pytest.fixture
def tool_env() -> Iterator[ToolUseEnv]:
    env = daf.make("tool-use", task="red")
    assert isinstance(env, ToolUseEnv)
    yield env
    env.close()



CountCalls = Callable[[object, str], list[int]]


@pytest.fixture
def count_calls(monkeypatch: pytest.MonkeyPatch) -> CountCalls:
    """``count_calls(module, name)`` wraps ``module.name`` so that every call appends to the
    list it returns (and still runs the real function)."""

    def wrap(module: object, name: str) -> list[int]:
        real = getattr(module, name)
        calls: list[int] = []

        def counted(*args: object, **kwargs: object) -> object:
            calls.append(1)
            return real(*args, **kwargs)

        monkeypatch.setattr(module, name, counted)
        return calls

    return wrap


@pytest.fixture
def evaluated_planners(monkeypatch: pytest.MonkeyPatch) -> list[object]:
    """The planners that greedy evaluations run, in order: every call of
    ``evaluate_planner`` (through ``daf.training.evaluate`` or the loop's import of it) is
    recorded here and still runs the real function."""
    import importlib

    # the package re-exports the function evaluate, which shadows the module of that name
    evaluate_module = importlib.import_module("daf.training.evaluate")
    real = evaluate_module.evaluate_planner
    planners: list[object] = []

    def recorded(planner: object, *args: object, **kwargs: object) -> object:
        planners.append(planner)
        return real(planner, *args, **kwargs)  # type: ignore[arg-type]

    monkeypatch.setattr(evaluate_module, "evaluate_planner", recorded)
    monkeypatch.setattr(importlib.import_module("daf.training.loop"), "evaluate_planner",
                        recorded)
    return planners


StateTrace = Callable[[SkillEnv, int, Sequence[tuple[str, Sequence[float] | None]]], np.ndarray]


@pytest.fixture
def state_trace() -> StateTrace:
    """``state_trace(env, seed, steps)``: the state vectors of a reset with ``seed`` and of
    every named skill stepped after it with its native parameters, ``(len(steps) + 1, dim)``."""

    def trace(env: SkillEnv, seed: int,
              steps: Sequence[tuple[str, Sequence[float] | None]]) -> np.ndarray:
        obs, _ = env.reset(seed=seed)
        out = [obs["state"]]
        for name, native in steps:
            obs, *_ = env.step(env.library.action(name, native))
            out.append(obs["state"])
        return np.stack(out)

    return trace


@pytest.fixture
def tiny_snapshot() -> Callable[[Path, str, int], Path]:
    """Write an untrained, small model of a named configuration as a model file (its
    weights seeded by the episode count it is labelled with) and return its path."""
    def make(path: Path, name: str, episodes: int) -> Path:
        cfg = get_config(name)
        cfg = replace(cfg, model=replace(cfg.model, hidden_dim=32, rnn_dim=32, latent_dim=16),
                      planner=replace(cfg.planner, num_samples=64))
        env = make_env(cfg.env)
        torch.manual_seed(episodes)
        model = DAFModel(env.library, obs_shape(env), cfg.model)
        save_policy(path, PolicyFile(cfg, env.library, obs_shape(env), model.state_dict(),
                                     episodes))
        env.close()
        return path

    return make
