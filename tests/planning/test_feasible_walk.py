from __future__ import annotations

import numpy as np

import daf
from daf.planning.explore import FeasibleWalk
from daf.training.collector import SerialCollector


def test_walk_executes_only_feasible_skills_and_records_rejections() -> None:
    env = daf.make("synthetic", task="chain")
    collector = SerialCollector(env)
    walk = FeasibleWalk(env.library, np.random.default_rng(0), collector.is_feasible,
                        tries=50, record_rejected=2)
    episodes = collector.collect(walk, seeds=[0, 1, 2], task="chain")
    for ep in episodes:
        assert ep.env_steps == env.step_budget or ep.success
        executed = len(ep) - int(ep.success)  # minus the recorded goal step
        assert executed >= ep.env_steps
        # rejected proposals are recorded as infeasible rows; executed ones are feasible
        assert 0 < (ep.feasible == 0).sum() <= 2 * ep.env_steps
        assert (ep.feasible == 1).sum() >= ep.env_steps - 1
    env.close()


def test_walk_reaches_goals_that_uniform_random_skills_miss() -> None:
    from daf.planning.policy import RandomSkillPolicy

    env = daf.make("synthetic", task="chain")
    collector = SerialCollector(env)
    seeds = list(range(40))
    rng = np.random.default_rng(0)
    walk = collector.collect(FeasibleWalk(env.library, rng, collector.is_feasible), seeds)
    rand = collector.collect(RandomSkillPolicy(env.library, rng), seeds)
    assert np.mean([e.success for e in walk]) > np.mean([e.success for e in rand])
    env.close()
