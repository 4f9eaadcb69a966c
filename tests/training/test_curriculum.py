"""Scripted starts (privileged curriculum over start states)."""

from __future__ import annotations

from dataclasses import replace
from pathlib import Path

import numpy as np
import pytest

from daf.agents import make_oracle
from daf.configs import get_config as preset
from daf.envs.tool_use import ToolUseEnv
from daf.planning import PlannerConfig, RandomSkillPolicy
from daf.training.collector import SerialCollector
from daf.training.config import ConfigError, LoopConfig, RunConfig
from daf.training.curriculum import ScriptedStart
from daf.training.loop import Trainer


def _start(prob: float) -> ScriptedStart:
    return ScriptedStart(lambda seed: make_oracle("tool-use", seed), "red", ("stack",), prob)


def test_a_scripted_stack_episode_starts_with_red_on_the_target() -> None:
    env, start = ToolUseEnv(task="stack", render_mode=None), _start(1.0)
    firsts = []
    for _ in range(2):  # the same seed starts the same way
        obs, info = env.reset(seed=4)
        assert not env.goal_reached("red")
        obs = start(env, 4, obs, info)
        assert env.goal_reached("red") and not env.goal_reached("stack")
        assert 0 < env.steps < env.step_budget
        firsts.append(obs["state"].copy())
    np.testing.assert_array_equal(firsts[0], firsts[1])
    assert start.started == start.reached == 2
    # episodes of other tasks, and a probability of 0, keep the env's start state
    for task, s in (("blue", _start(1.0)), ("stack", _start(0.0))):
        obs, info = env.reset(seed=4, options={"task": task})
        before = obs["state"].copy()
        np.testing.assert_array_equal(s(env, 4, obs, info)["state"], before)
        assert env.steps == 0 and s.started == 0
    env.close()


def test_about_prob_of_the_episodes_start_scripted() -> None:
    env, start = ToolUseEnv(task="stack", render_mode=None), _start(0.5)
    for seed in range(16):
        obs, info = env.reset(seed=seed)
        start(env, seed, obs, info)
    assert 3 <= start.started <= 13  # 16 fair coins: outside this in under 1% of draws
    env.close()


def test_the_collector_records_the_episode_from_where_the_learner_took_over() -> None:
    env = ToolUseEnv(task="stack", render_mode=None)
    policy = RandomSkillPolicy(env.library, np.random.default_rng(0))
    (ep,) = SerialCollector(env, start=_start(1.0)).collect(policy, [4])
    cube1_xy = ep.obs[0, 7:9]  # red's position in the first recorded observation
    np.testing.assert_allclose(cube1_xy, (0.4, 0.0), atol=0.05)  # on the target
    assert ep.env_steps - len(ep) >= 4  # the oracle's red steps count, unrecorded
    env.close()


def _scripted_cfg(**loop: object) -> RunConfig:
    cfg = preset("stack-paper")
    loop = {"scripted_start": "red", "scripted_start_tasks": ("stack",),
            "scripted_start_prob": 0.5, **loop}
    return replace(cfg, loop=replace(cfg.loop, **loop))  # type: ignore[arg-type]


def test_bad_scripted_start_configs_are_one_line_errors(tmp_path: Path) -> None:
    with pytest.raises(ConfigError, match="needs loop.scripted_start"):
        Trainer(_scripted_cfg(scripted_start_tasks=()), tmp_path / "a")
    with pytest.raises(ConfigError, match="unknown task 'green'; the env's tasks are red"):
        Trainer(_scripted_cfg(scripted_start="green"), tmp_path / "b")
    synthetic = preset("synthetic-fast")
    no_oracle = replace(synthetic, loop=replace(
        synthetic.loop, scripted_start="chain", scripted_start_tasks=("chain",),
        scripted_start_prob=0.5))
    with pytest.raises(ConfigError, match="needs an oracle: no oracle for the synthetic env; "
                                          "oracles exist for tool-use, kitchen"):
        Trainer(no_oracle, tmp_path / "c")
    with pytest.raises(ConfigError, match=r"scripted_start_prob must be in \[0, 1\]"):
        Trainer(_scripted_cfg(scripted_start_prob=1.5), tmp_path / "d")


def test_training_logs_scripted_starts_and_evaluation_never_uses_them(tmp_path: Path) -> None:
    cfg = _scripted_cfg()
    cfg = replace(cfg, env=replace(cfg.env, task="stack"),
                  optim=replace(cfg.optim, batch_size=8, updates_per_iter=2),
                  planner=PlannerConfig(num_samples=16, horizon=9),
                  loop=replace(cfg.loop, seed_episodes=6, rollouts_per_iter=6,
                               total_episodes=12, eval_every=0, eval_episodes=1,
                               scripted_start_prob=1.0))
    assert isinstance(cfg.loop, LoopConfig)
    trainer = Trainer(cfg, tmp_path / "run")
    summary = trainer.run()
    assert summary.episodes == 12
    assert trainer.start is not None and trainer.start.started == 6  # the last collection's
    trainer.start.started = 0
    trainer.evaluate()
    assert trainer.start.started == 0
