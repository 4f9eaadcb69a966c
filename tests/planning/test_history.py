"""planner.history_steps: MPC planning from the state rolled through the episode's last
executed skills (daf.planning.history)."""

from __future__ import annotations

from typing import Any

import numpy as np
import pytest
import torch

import daf
from daf.models import DAFModel, ModelConfig
from daf.planning import PlannerConfig, PlannerConfigError, PlannerPolicy, ShootingPlanner
from daf.planning.history import EpisodeHistory
from daf.planning.policy import EpsilonExplore, RandomSkillPolicy
from daf.training.collector import SerialCollector
from daf.training.envs import obs_shape


def _planner(history_steps: int = 0, rnn: bool = True) -> tuple[Any, ShootingPlanner]:
    env = daf.make("synthetic", num_locks=3)
    torch.manual_seed(0)
    cfg = ModelConfig(latent_dim=8, hidden_dim=32, rnn_dim=16,
                      dynamics="recurrent" if rnn else "mlp")
    model = DAFModel(env.library, obs_shape(env), cfg).eval()
    return env, ShootingPlanner(model, env.library, PlannerConfig(
        num_samples=128, horizon=4, history_steps=history_steps))


@pytest.mark.parametrize("rnn", [True, False])
def test_a_start_of_no_steps_plans_as_the_observation_does(rnn: bool) -> None:
    env, planner = _planner(rnn=rnn)
    obs, _ = env.reset(seed=0)
    x, goal = obs["state"], env.library.goal_skill("chain")
    start = planner.history_state(x, [], [])
    model = planner.model
    with torch.no_grad():
        torch.testing.assert_close(start, model.initial(model.encode(torch.as_tensor(x)[None])))
    a = planner.plan(x, goal, torch.Generator().manual_seed(1))
    b = planner.plan(x, goal, torch.Generator().manual_seed(1), start=start)
    assert a.skills == b.skills and a.score == pytest.approx(b.score, rel=1e-5)
    np.testing.assert_allclose(a.params, b.params)
    env.close()


def test_the_start_state_is_the_rollout_through_the_executed_skills() -> None:
    env, planner = _planner()
    obs, _ = env.reset(seed=0)
    x, model, p = obs["state"], planner.model, env.library.max_params
    skills, params = [0, 2], [np.full(p, 0.3, np.float32), np.full(p, -0.5, np.float32)]
    start = planner.history_state(x, skills, params)
    with torch.no_grad():
        s = model.initial(model.encode(torch.as_tensor(x)[None]))
        for k, theta in zip(skills, params, strict=True):
            s = model.transition(s, torch.tensor([k]), torch.from_numpy(theta)[None])
    torch.testing.assert_close(start, s)
    goal = env.library.goal_skill("chain")
    # a plan from it is scored from the rolled state, not from the observation
    a = planner.plan(x, goal, torch.Generator().manual_seed(1))
    b = planner.plan(x, goal, torch.Generator().manual_seed(1), start=start)
    assert a.score != pytest.approx(b.score, rel=1e-4)
    env.close()


def _act(k: int) -> dict[str, Any]:
    return {"skill": k, "params": np.full(2, 0.1 * k, np.float32)}


class _Spy:
    def __init__(self) -> None:
        self.calls: list[tuple[np.ndarray, list[int]]] = []

    def history_state(self, frame: np.ndarray, skills: list[int], params: list[Any]) -> str:
        self.calls.append((frame, skills))
        return "state"


def test_the_history_keeps_the_last_feasible_steps_and_the_frame_before_them() -> None:
    o = [np.full(3, float(i)) for i in range(5)]
    h = EpisodeHistory(2)
    h.begin({"state": o[0]})
    spy = _Spy()
    assert h.start(spy, o[0]) is None  # nothing executed yet
    h.observe(o[0], _act(1), True, o[1])
    h.observe(o[1], _act(7), False, o[1])  # infeasible: the world and the state stay
    h.observe(o[1], _act(2), True, o[2])
    h.observe(o[2], _act(3), True, o[3])
    assert h.start(spy, o[3]) == "state"
    frame, skills = spy.calls[-1]
    assert skills == [2, 3]
    np.testing.assert_array_equal(frame, o[1])  # before the oldest kept step
    assert h.start(spy, o[4]) is None  # not where the last reported step ended
    # a step from elsewhere (one not reported): what came before is dropped
    h.observe(o[4], _act(4), True, o[0])
    h.start(spy, o[0])
    frame, skills = spy.calls[-1]
    assert skills == [4]
    np.testing.assert_array_equal(frame, o[4])
    h.begin({"state": o[2]})
    assert h.start(spy, o[2]) is None
    with pytest.raises(ValueError, match="non-negative int"):
        EpisodeHistory(-1)


class _Recording(ShootingPlanner):
    """The planner, noting the start state of every decision in ``calls``."""

    calls: list[tuple[str, torch.Tensor | None]]

    def plan(self, obs: np.ndarray, goal: int, generator: torch.Generator,
             start: torch.Tensor | None = None) -> Any:
        self.calls.append(("plan", start))
        return super().plan(obs, goal, generator, start=start)


@pytest.mark.parametrize("steps", [0, 2])
def test_the_collector_tells_the_policy_every_step_and_it_plans_from_them(steps: int) -> None:
    """Every decision of the planner starts from the rollout through the episode's last
    ``steps`` feasible steps, the explorer's included, from the observation before the
    oldest of them (none: from the observation)."""
    env, base = _planner(history_steps=steps)
    planner = _Recording(base.model, env.library, base.cfg)
    planner.calls = calls = []
    walk = RandomSkillPolicy(env.library, np.random.default_rng(0))

    def explore(obs: Any) -> dict[str, Any]:
        calls.append(("walk", None))
        return walk(obs)

    policy = EpsilonExplore(PlannerPolicy(planner, env.library, torch.Generator().manual_seed(0)),
                            explore, 0.5, np.random.default_rng(1))
    episodes = SerialCollector(env, record_goal_step=False).collect(policy, [0, 1, 2])
    env.close()
    steps_in_order = [(e, t) for e in episodes for t in range(len(e.skills))]
    assert len(calls) == len(steps_in_order)
    checked = with_history = 0
    for (who, start), (e, t) in zip(calls, steps_in_order, strict=True):
        if who != "plan":
            continue
        checked += 1
        done = [k for k in range(t) if e.feasible[k]][-steps:] if steps else []
        if not done:
            assert start is None
            continue
        with_history += 1
        expect = base.history_state(e.obs[done[0]], [int(e.skills[k]) for k in done],
                                    [e.params[k] for k in done])
        assert start is not None
        torch.testing.assert_close(start, expect)
    assert checked > 0 and (with_history > 0) == (steps > 0)


def test_a_planner_without_history_support_is_refused() -> None:
    class ObservationOnly:
        cfg = PlannerConfig(history_steps=3)

    env = daf.make("synthetic", num_locks=3)
    with pytest.raises(PlannerConfigError, match="history_steps=3 needs DAF's shooting"):
        PlannerPolicy(ObservationOnly(), env.library, torch.Generator())  # type: ignore[arg-type]
    env.close()
    with pytest.raises(PlannerConfigError, match="planner.history_steps"):
        PlannerConfig(history_steps=-2).validate()
