"""Time planning decisions of several planners on the same observations, interleaved.

Shared by the benchmarks that compare planner settings on one trained model
(``bench_param_proposal.py``, ``bench_num_samples.py``): decision k plans from the start
state of the env's episode with seed k, every planner in turn with a generator seeded k, so
that all of them see the same observations and the same machine load.
"""

from __future__ import annotations

import time
from collections.abc import Hashable, Mapping

import torch

from daf.envs.base import SkillEnv
from daf.models.world_model import obs_array
from daf.planning import ShootingPlanner


def paired_decision_times(
    env: SkillEnv, goal: int, planners: Mapping[Hashable, ShootingPlanner], decisions: int,
    warmup: int = 2,
) -> dict[Hashable, list[float]]:
    """Seconds per decision for each planner, ``decisions`` of them after ``warmup``."""
    times: dict[Hashable, list[float]] = {key: [] for key in planners}
    for k in range(decisions + warmup):
        obs, _ = env.reset(seed=k)
        x = obs_array(obs)
        for key, planner in planners.items():
            gen = torch.Generator().manual_seed(k)
            start = time.perf_counter()
            planner.plan(x, goal, gen)
            if k >= warmup:
                times[key].append(time.perf_counter() - start)
    return times
