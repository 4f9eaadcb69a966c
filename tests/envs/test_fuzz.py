"""Fuzz: 1,000 uniformly random skill calls per domain, from seeded resets.

No call crashes; every observation lies in the observation space and is finite; an
infeasible step leaves the observation exactly as it was; ``info`` is well formed (and the
reward, ``terminated`` and ``truncated`` agree with it). Tool-Use is fuzzed from 16 x 16
images, Kitchen and the lock chain from states. Half the calls draw their skill among those
whose hand precondition holds, so that walks reach states deeper than the first skill.
"""

from __future__ import annotations

from typing import Any

import numpy as np
import pytest

import daf
from daf.envs.base import SkillEnv
from daf.skills import kitchen_scene as S

CALLS = 1000
DOMAINS: dict[str, dict[str, Any]] = {
    "tool-use": {"task": "tool-use", "obs": "image", "image_size": 16},
    "kitchen": {"task": "kitchen"},
    "synthetic": {"task": "chain"},
}
HELD = {"tool-use": (None, "tool", "cube1", "cube2"), "kitchen": (None, "mug", "drawer"),
        "synthetic": (None,)}


def check_obs(env: SkillEnv, obs: dict[str, Any]) -> None:
    assert env.observation_space.contains(obs), {k: np.asarray(v).dtype for k, v in obs.items()}
    for key in ("state", "image"):
        if key in obs:
            assert np.all(np.isfinite(obs[key]))


def check_info(env: SkillEnv, domain: str, info: dict[str, Any], steps: int) -> None:
    assert isinstance(info["feasible"], bool) and isinstance(info["success"], bool)
    assert info["task"] == env.task and info["task"] in env.library.tasks
    assert info["steps"] == steps == env.steps
    assert info.get("held") in HELD[domain], info.get("held")
    if domain == "kitchen":
        assert info["mode"] in ("top", "side")
        spilled = info["spilled"]
        assert set(spilled) == set(S.BEAD_KINDS)
        assert all(isinstance(n, int) and 0 <= n <= S.BEADS_PER_SOURCE
                   for n in spilled.values())


def plausible(env: SkillEnv, held: str | None) -> list[int]:
    """The non-goal skills that need what the hand holds (empty: grasp, open; full: the
    rest), so that the walk gets past the first skill of a chain."""
    pick = ("grasp", "open")
    out = [i for i, s in enumerate(env.library.skills) if not s.is_goal
           and (s.skill_type in pick) == (held is None)]
    return out or list(range(env.library.num_skills))


def same(a: dict[str, Any], b: dict[str, Any]) -> bool:
    return a.keys() == b.keys() and all(np.array_equal(a[k], b[k]) for k in a)


@pytest.mark.parametrize("domain", list(DOMAINS))
def test_random_skill_calls(domain: str) -> None:
    env = daf.make(domain, **DOMAINS[domain])
    lib = env.library
    rng = np.random.default_rng(0)
    obs, info = env.reset(seed=0)
    check_obs(env, obs)
    check_info(env, domain, info, 0)
    episodes, feasible, infeasible = 1, 0, 0
    try:
        for _ in range(CALLS):
            skill = int(rng.integers(lib.num_skills))
            if rng.random() < 0.5:  # half the calls: a skill whose hand precondition holds
                skill = int(rng.choice(plausible(env, info.get("held"))))
            action = {"skill": skill,
                      "params": rng.uniform(-1, 1, lib.max_params).astype(np.float32)}
            steps = env.steps
            new, reward, terminated, truncated, info = env.step(action)
            check_obs(env, new)
            check_info(env, domain, info, steps + 1)
            assert reward == float(info["success"]) == float(terminated)
            assert truncated == (not terminated and env.steps >= env.step_budget)
            if info["feasible"]:
                feasible += 1
            else:
                infeasible += 1
                assert same(new, obs), "an infeasible step changed the observation"
            obs = new
            if terminated or truncated:
                obs, info = env.reset(seed=episodes)
                episodes += 1
                check_obs(env, obs)
                check_info(env, domain, info, 0)
    finally:
        env.close()
    # both kinds of step were exercised, over several episodes
    assert feasible >= 20 and infeasible >= 20 and episodes >= 10, (feasible, infeasible,
                                                                     episodes)
