"""The probes of the plans MPC chooses: scripts/probe_plan_outcomes.py (play a plan out from
a saved world, compare decoded counts), probe_memory_plans.py (the suffixes of successful
sequences) and probe_oracle_plans.py (f_A of given steps, as the planner scores them)."""

from __future__ import annotations

import math
from pathlib import Path

import numpy as np
import pytest
import torch
from script_loader import load_script

import daf
from daf.models.world_model import obs_array, obs_tensor
from daf.planning.shooting import ShootingPlanner
from daf.training.checkpoint import load_policy
from daf.training.evaluate import load_model

DEMO = Path(__file__).parents[2] / "src" / "daf" / "assets" / "tool_use_demo.pt"


@pytest.fixture(scope="module")
def kitchen():  # type: ignore[no-untyped-def]
    env = daf.make("kitchen", task="get-coffee", obs="state")
    env.reset(seed=0)
    yield env
    env.close()


def test_play_out_restores_the_world_and_stops_at_an_infeasible_step(kitchen) -> None:  # type: ignore[no-untyped-def]
    probe = load_script("probe_plan_outcomes")
    lib = kitchen.library
    before = kitchen.state_vector()
    open_ = lib.index("open(drawer)")
    pour = lib.index("pour(coffee_machine)")
    goal = lib.goal_skill("get-coffee")
    skills = (open_, pour, open_, goal)
    params = np.stack([lib.from_native(open_, [0.0, 0.0, 0.03, 0.2]),
                       lib.from_native(pour, [0.0, 0.04, 2.6]),
                       lib.from_native(open_, [0.0, 0.0, 0.03, 0.2]),
                       np.zeros(lib.max_params, np.float32)])
    reached, steps, states = probe.play_out(kitchen, skills, params, goal, "get-coffee")
    # the drawer opens; pouring with an empty hand is infeasible, so the play stops there
    assert (reached, steps, len(states)) == (False, 1, 1)
    assert not np.allclose(states[0], before)
    np.testing.assert_allclose(kitchen.state_vector(), before, atol=1e-4)
    assert kitchen.drawer_opening() < 0.05


def test_first_apart_names_the_first_step_and_count_that_leave_the_world() -> None:
    probe = load_script("probe_plan_outcomes")
    mug, hopper = probe.COUNTS["beans in mug"], probe.COUNTS["beans in hopper"]
    real = [np.zeros(40, np.float32) for _ in range(3)]
    imagined = [r.copy() for r in real]
    assert probe.first_apart(imagined, real) is None
    imagined[1][hopper] = 6.0
    imagined[2][mug] = 2.9  # under 3 beads apart
    assert probe.first_apart(imagined, real) == (1, "beans in hopper")
    # a play that stopped early compares only the steps played
    assert probe.first_apart(imagined, real[:1]) is None


def test_memory_suffixes_keep_the_feasible_steps_before_the_goal_held() -> None:
    probe = load_script("probe_memory_plans")
    # episode 0: steps 1, 2(infeasible), 9 (a goal skill), 3, then the goal holds at row 4;
    # episode 1: the goal never holds; episode 2: steps 4, 5, goal at row 2
    skills = np.array([1, 2, 9, 3, 7, 1, 1, 4, 5, 6])
    feasible = np.array([1, 0, 1, 1, 1, 1, 1, 1, 1, 1], np.float32)
    episode = np.array([0, 0, 0, 0, 0, 1, 1, 2, 2, 2])
    goals = np.zeros((10, 2), np.float32)
    goals[4, 1] = goals[9, 1] = 1.0
    goals[0, 0] = 1.0  # another task's goal held: not read for task 1
    params = np.arange(20, dtype=np.float32).reshape(10, 2)
    buffer = {"skills": skills, "feasible": feasible, "episode": episode, "goals": goals,
              "params": params}
    n, suffixes = probe.memory_suffixes(buffer, 1, {9}, max_len=8, before=10**9)
    assert n == 2
    s0 = ((1, (0.0, 1.0)), (3, (6.0, 7.0)))
    s2 = ((4, (14.0, 15.0)), (5, (16.0, 17.0)))
    assert set(suffixes) == {s0, s0[1:], s2, s2[1:]}
    assert set(probe.memory_suffixes(buffer, 1, {9}, max_len=1, before=10**9)[1]) == {
        s0[1:], s2[1:]}
    assert probe.memory_suffixes(buffer, 1, {9}, max_len=8, before=2)[0] == 1
    skills_t, params_t, lens = probe.as_tensors([s0, s2[1:]], h=4, p=2)
    assert skills_t.tolist() == [[1, 3, 0], [5, 0, 0]] and lens.tolist() == [2, 1]
    assert params_t[1, 0].tolist() == [16.0, 17.0]


def test_step_affordances_multiply_to_the_planners_score_and_its_choice_is_read_off_samples(
) -> None:
    probe = load_script("probe_oracle_plans")
    policy = load_policy(DEMO)
    model = load_model(policy)
    env = daf.make("tool-use", task="blue")
    obs, _ = env.reset(seed=3)
    lib = env.library
    planner = ShootingPlanner(model, lib, policy.config.planner)
    goal = lib.goal_skill("blue")
    gen = torch.Generator().manual_seed(0)
    plan = planner.plan(obs_array(obs), goal, gen)
    assert plan.all_params is not None
    a = probe.step_affordances(planner, obs_array(obs), list(plan.skills),
                               list(plan.all_params))
    assert len(a) == len(plan.skills) and all(0.0 <= v <= 1.0 for v in a)
    assert math.prod(a) == pytest.approx(plan.score, rel=1e-4, abs=1e-9)
    h, p = policy.config.planner.horizon, plan.all_params.shape[1]
    k = len(plan.skills) - 1
    skills = torch.zeros(1, h - 1, dtype=torch.long)
    params = torch.zeros(1, h - 1, p)
    skills[0, :k] = torch.tensor(plan.skills[:-1])
    params[0, :k] = torch.as_tensor(plan.all_params[:-1])
    goal_params = torch.zeros(1, h, p)
    goal_params[0, k] = torch.as_tensor(plan.all_params[-1])
    with torch.inference_mode():
        log_c = planner.score(model.encode(obs_tensor(obs_array(obs)).unsqueeze(0)), skills,
                              params, goal, goal_params)
    assert float(log_c[k, 0].exp()) == pytest.approx(plan.score, rel=1e-4, abs=1e-9)
    # the plan read off one full draw is the one plan() picks from the same random numbers
    x = obs_tensor(obs_array(obs)).unsqueeze(0)
    samples = planner.sample(x, goal, torch.Generator().manual_seed(0))
    skills_c, c = probe.chosen_plan(planner, samples, goal)
    assert skills_c == plan.skills and c == pytest.approx(plan.score, rel=1e-5)
    env.close()
