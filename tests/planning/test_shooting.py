from __future__ import annotations

from dataclasses import replace

import numpy as np
import pytest
import torch

import daf
from daf.envs.synthetic import LockChainEnv, _window_bases
from daf.planning import Plan, PlannerConfig, PlannerConfigError, PlannerPolicy, ShootingPlanner
from daf.skills.library import SkillLibrary
from daf.training.envs import obs_shape

BIG = 30.0


class ChainOracleModel:
    """A hand-written perfect latent model of LockChain: z is the state itself."""

    def __init__(self, env: LockChainEnv) -> None:
        self.k = env.num_locks
        self.window = env.window
        self.bases = torch.tensor(_window_bases(self.k), dtype=torch.float32)
        self.num_skills = env.library.num_skills

    def encode(self, obs: torch.Tensor) -> torch.Tensor:
        return obs

    def initial(self, z: torch.Tensor) -> torch.Tensor:
        return z

    def latent(self, s: torch.Tensor) -> torch.Tensor:
        return s

    def transition(
        self, s: torch.Tensor, skill: torch.Tensor, params: torch.Tensor
    ) -> torch.Tensor:
        out = s.clone()
        rows = torch.nonzero(skill < self.k).squeeze(-1)
        out[rows, skill[rows]] = 1.0  # executed open(lock_k): lock k is open
        return out

    def affordance_logits(
        self, z: torch.Tensor, skill: torch.Tensor, params: torch.Tensor
    ) -> torch.Tensor:
        k = self.k
        opened = z[:, :k] > 0.5  # (B, K)
        centres = (self.bases[None] + 0.3 * z[:, k : k + 1]).clamp(0.15, 0.85)  # (B, K)
        angle = (params[:, 0] + 1) / 2
        lock = skill.clamp(max=k - 1)
        rows = torch.arange(len(skill))
        prev_open = torch.where(lock == 0, torch.ones_like(angle, dtype=torch.bool),
                                opened[rows, (lock - 1).clamp(min=0)])
        in_window = (angle - centres[rows, lock]).abs() <= self.window / 2
        ok_open = ~opened[rows, lock] & prev_open & in_window
        ok = torch.where(skill < k, ok_open, torch.ones_like(ok_open))  # wiggle
        ok = torch.where(skill == k + 1, (params[:, 0] > 0.4) & (params[:, 1] > 0.4), ok)
        ok = torch.where(skill == k + 2, opened.all(dim=1), ok)
        return torch.where(ok, BIG, -BIG)

    def proposal_logits(self, z: torch.Tensor) -> torch.Tensor:
        logits = torch.zeros(z.shape[0], self.num_skills)
        nxt = (z[:, : self.k] > 0.5).sum(dim=1).clamp(max=self.k - 1)
        logits[torch.arange(z.shape[0]), nxt] = 3.0  # favour the next lock
        return logits


class CounterModel:
    """z counts steps taken; every skill is afforded except the goal before two steps."""

    def __init__(self, library: SkillLibrary, goal: int) -> None:
        self.num_skills = library.num_skills
        self.goal = goal

    def encode(self, obs: torch.Tensor) -> torch.Tensor:
        return torch.zeros(obs.shape[0], 1)

    def initial(self, z: torch.Tensor) -> torch.Tensor:
        return z

    def latent(self, s: torch.Tensor) -> torch.Tensor:
        return s

    def transition(
        self, s: torch.Tensor, skill: torch.Tensor, params: torch.Tensor
    ) -> torch.Tensor:
        return s + 1.0

    def affordance_logits(
        self, z: torch.Tensor, skill: torch.Tensor, params: torch.Tensor
    ) -> torch.Tensor:
        goal_ok = z[:, 0] >= 2
        return torch.where((skill != self.goal) | goal_ok, BIG, -BIG)

    def proposal_logits(self, z: torch.Tensor) -> torch.Tensor:
        return torch.zeros(z.shape[0], self.num_skills)


def _env(num_locks: int = 3) -> LockChainEnv:
    env = daf.make("synthetic", num_locks=num_locks)
    assert isinstance(env, LockChainEnv)
    return env


def test_samples_are_batched_with_the_documented_shapes() -> None:
    env = _env()
    lib = env.library
    planner = ShootingPlanner(ChainOracleModel(env), lib, PlannerConfig(num_samples=64, horizon=5))
    obs, _ = env.reset(seed=0)
    x = torch.as_tensor(obs["state"])[None]
    out = planner.sample(x, lib.goal_skill("chain"), torch.Generator().manual_seed(0))
    assert out.skills.shape == (64, 4)
    assert out.params.shape == (64, 4, lib.max_params)
    assert out.goal_params.shape == (64, 5, lib.max_params)
    assert out.log_scores.shape == (5, 64)
    # parameters are masked to each skill's dimensions and lie in [-1, 1]
    mask = torch.from_numpy(lib.param_mask())[out.skills]
    assert torch.all(out.params[mask == 0] == 0)
    assert torch.all(out.params.abs() <= 1)


def test_planning_from_a_shared_first_state_scores_as_the_expanded_one() -> None:
    from daf.models import DAFModel, ModelConfig

    env = _env()
    lib = env.library
    torch.manual_seed(0)
    model = DAFModel(lib, obs_shape(env),
                     ModelConfig(latent_dim=8, hidden_dim=32, rnn_dim=16)).eval()
    obs, _ = env.reset(seed=0)
    x = torch.as_tensor(obs["state"])[None]
    goal = lib.goal_skill("chain")
    planner = ShootingPlanner(model, lib, PlannerConfig(num_samples=256, horizon=5))
    shared = planner.sample(x, goal, torch.Generator().manual_seed(3))
    model.shares_first_state = False  # type: ignore[misc]  # the planner expands z_1 to N rows
    expanded = planner.sample(x, goal, torch.Generator().manual_seed(3))
    torch.testing.assert_close(shared.skills, expanded.skills)
    torch.testing.assert_close(shared.log_scores, expanded.log_scores)


def test_same_generator_seed_same_decision() -> None:
    env = _env()
    planner = ShootingPlanner(ChainOracleModel(env), env.library, PlannerConfig(num_samples=128))
    obs, _ = env.reset(seed=1)
    goal = env.library.goal_skill("chain")
    a = planner.plan(obs["state"], goal, torch.Generator().manual_seed(5))
    b = planner.plan(obs["state"], goal, torch.Generator().manual_seed(5))
    assert a.skills == b.skills
    np.testing.assert_array_equal(a.params, b.params)


def test_only_goal_directed_plans_are_chosen_and_shorter_ones_win() -> None:
    env = _env()
    goal = env.library.goal_skill("chain")
    planner = ShootingPlanner(
        CounterModel(env.library, goal), env.library, PlannerConfig(num_samples=200, horizon=6)
    )
    obs, _ = env.reset(seed=0)
    samples = planner.sample(torch.as_tensor(obs["state"])[None], goal,
                             torch.Generator().manual_seed(0))
    # every non-goal skill is afforded, so a plan of only non-goal skills would score 1;
    # only goal-ended candidates are scored, and those ending before step 3 score ~0.
    assert torch.all(samples.log_scores[:2] < -20)
    assert torch.all(samples.log_scores[2:].max(dim=1).values > -1e-6)
    for seed in range(10):
        plan = planner.plan(obs["state"], goal, torch.Generator().manual_seed(seed))
        assert plan.skills[-1] == goal
        assert len(plan.skills) == 3  # the shortest complete plan
        assert plan.skill != goal
        assert plan.score > 0.99


def test_perfect_model_picks_the_feasible_plan() -> None:
    env = _env(num_locks=3)
    lib = env.library
    goal = lib.goal_skill("chain")
    planner = ShootingPlanner(ChainOracleModel(env), lib,
                              PlannerConfig(num_samples=1000, horizon=5, uniform_mix=0.1))
    obs, _ = env.reset(seed=4)
    plan = planner.plan(obs["state"], goal, torch.Generator().manual_seed(0))
    assert plan.skills == (0, 1, 2, goal)
    assert plan.score > 0.99
    assert env.is_feasible({"skill": plan.skill, "params": plan.params})


@pytest.mark.parametrize("seed", [0, 1, 2])
def test_mpc_with_perfect_model_solves_the_env(seed: int) -> None:
    env = _env(num_locks=3)
    planner = ShootingPlanner(ChainOracleModel(env), env.library,
                              PlannerConfig(num_samples=500, horizon=5))
    policy = PlannerPolicy(planner, env.library, torch.Generator().manual_seed(seed))
    obs, _ = env.reset(seed=seed)
    for _ in range(env.step_budget):
        obs, _, terminated, truncated, info = env.step(policy(obs))
        assert info["feasible"]
        if terminated or truncated:
            break
    assert info["success"] and env.steps == 3


@pytest.mark.parametrize(
    "cfg, field",
    [
        (PlannerConfig(num_samples=0), "num_samples"),
        (PlannerConfig(horizon=-1), "horizon"),
        (PlannerConfig(uniform_mix=1.5), "uniform_mix"),
        (PlannerConfig(length_penalty=-0.1), "length_penalty"),
        (PlannerConfig(refine_iters=-1), "refine_iters"),
        (PlannerConfig(refine_elites=0), "refine_elites"),
        (PlannerConfig(refine_std=0.0), "refine_std"),
        (PlannerConfig(first_step_gain=1.5), "first_step_gain"),
        (PlannerConfig(selection="mean"), "selection"),
        (PlannerConfig(selection_min_ratio=0.0), "selection_min_ratio"),
    ],
)
def test_bad_planner_config_names_the_field(cfg: PlannerConfig, field: str) -> None:
    env = _env()
    with pytest.raises(PlannerConfigError, match=f"planner.{field}"):
        ShootingPlanner(ChainOracleModel(env), env.library, cfg)


class WindowModel(CounterModel):
    """One skill whose affordance peaks smoothly at theta = 0.73; the goal is afforded after
    it. Random shooting with few samples rarely lands near the peak."""

    PEAK = 0.73

    def transition(
        self, s: torch.Tensor, skill: torch.Tensor, params: torch.Tensor
    ) -> torch.Tensor:
        return torch.where((skill == 0)[:, None], torch.ones_like(s), s)

    def affordance_logits(
        self, z: torch.Tensor, skill: torch.Tensor, params: torch.Tensor
    ) -> torch.Tensor:
        push = 8.0 * torch.exp(-(((params[:, 0] - self.PEAK) / 0.1) ** 2)) - 4.0
        return torch.where(skill == 0, push, torch.where(z[:, 0] > 0.5, BIG, -BIG))


def test_refinement_never_loses_the_best_plan_and_finds_narrow_parameters() -> None:
    from daf.skills.library import SkillSpec

    lib = SkillLibrary(skills=(SkillSpec("push", "box", (-1.0,), (1.0,), ("a",)),
                               SkillSpec("done", "box", goal_for=("t",))), tasks=("t",))
    model = WindowModel(lib, goal=1)
    obs = np.zeros(1, dtype=np.float32)
    base = PlannerConfig(num_samples=16, horizon=2, uniform_mix=0.0)
    plain = ShootingPlanner(model, lib, base)
    refined = ShootingPlanner(model, lib, PlannerConfig(
        num_samples=16, horizon=2, uniform_mix=0.0, refine_iters=3, refine_elites=4))
    gains = []
    for seed in range(20):
        a = plain.plan(obs, 1, torch.Generator().manual_seed(seed))
        b = refined.plan(obs, 1, torch.Generator().manual_seed(seed))
        assert b.score >= a.score - 1e-6  # the originals' best is kept
        assert b.skills == (0, 1)
        gains.append(abs(a.params[0] - WindowModel.PEAK) - abs(b.params[0] - WindowModel.PEAK))
    assert np.mean(gains) > 0.01  # refined parameters sit closer to the narrow peak


class EdgyModel(CounterModel):
    """push(a) is believed afforded for a in [0.1, 0.9] (the goal then holds), most
    optimistically at the edges of that band, as a model that believes a grasp holds in a band
    wider than the object: the best plan opens at an edge."""

    def transition(
        self, s: torch.Tensor, skill: torch.Tensor, params: torch.Tensor
    ) -> torch.Tensor:
        inside = (skill == 0) & ((params[:, 0] - 0.5).abs() <= 0.4)
        return torch.where(inside[:, None], torch.ones_like(s), s)

    def affordance_logits(
        self, z: torch.Tensor, skill: torch.Tensor, params: torch.Tensor
    ) -> torch.Tensor:
        off = (params[:, 0] - 0.5).abs()
        push = torch.where(off <= 0.4, 3.0 + 2.0 * off, torch.full_like(off, -BIG))
        return torch.where(skill == 0, push, torch.where(z[:, 0] > 0.5, BIG, -BIG))


def test_medoid_selection_executes_the_middle_of_the_believed_band() -> None:
    from daf.skills.library import SkillSpec

    lib = SkillLibrary(skills=(SkillSpec("push", "box", (-1.0,), (1.0,), ("a",)),
                               SkillSpec("done", "box", goal_for=("t",))), tasks=("t",))
    model = EdgyModel(lib, goal=1)
    obs = np.zeros(1, dtype=np.float32)
    cfg = PlannerConfig(num_samples=256, horizon=3, uniform_mix=0.0)
    best = ShootingPlanner(model, lib, cfg)
    medoid = ShootingPlanner(model, lib, replace(cfg, selection="medoid"))
    off_best, off_medoid = [], []
    for seed in range(20):
        a = best.plan(obs, 1, torch.Generator().manual_seed(seed))
        b = medoid.plan(obs, 1, torch.Generator().manual_seed(seed))
        assert a.skill == b.skill == 0 and b.skills[-1] == 1
        # the medoid is an elite: within selection_min_ratio of the best plan's completion
        assert b.score >= 0.5 * a.score - 1e-6 and b.score <= a.score + 1e-6
        off_best.append(abs(float(a.params[0]) - 0.5))
        off_medoid.append(abs(float(b.params[0]) - 0.5))
    assert np.mean(off_best) > 0.3  # the argmax sits at the band's optimistic edge
    assert np.mean(off_medoid) < 0.15  # the medoid in its middle


def test_medoid_selection_keeps_a_goal_that_already_holds() -> None:
    from daf.skills.library import SkillSpec

    class Holding(EdgyModel):
        def encode(self, obs: torch.Tensor) -> torch.Tensor:
            return torch.ones(obs.shape[0], 1)  # the goal holds from the start

    lib = SkillLibrary(skills=(SkillSpec("push", "box", (-1.0,), (1.0,), ("a",)),
                               SkillSpec("done", "box", goal_for=("t",))), tasks=("t",))
    planner = ShootingPlanner(Holding(lib, goal=1), lib, PlannerConfig(
        num_samples=32, horizon=3, uniform_mix=0.0, selection="medoid"))
    plan = planner.plan(np.zeros(1, dtype=np.float32), 1, torch.Generator().manual_seed(0))
    assert plan.skills == (1,)  # the goal skill alone, not the medoid of longer plans


class GrabModel(CounterModel):
    """z = [held]. grab(a) holds the object where a > 0, and there it is predicted feasible
    with probability 0.5 + 0.49 a; where a <= 0 it closes on nothing, a sure no-op (as a
    grasp of the hook that misses it). wiggle is a sure no-op; the goal needs the hold."""

    def transition(
        self, s: torch.Tensor, skill: torch.Tensor, params: torch.Tensor
    ) -> torch.Tensor:
        hit = (skill == 0) & (params[:, 0] > 0)
        return torch.where(hit[:, None], torch.ones_like(s), s)

    def affordance_logits(
        self, z: torch.Tensor, skill: torch.Tensor, params: torch.Tensor
    ) -> torch.Tensor:
        held = z[:, 0] > 0.5
        p = (0.5 + 0.49 * params[:, 0]).clamp(1e-3, 1 - 1e-3)
        grab = torch.where(params[:, 0] > 0, torch.log(p / (1 - p)), torch.full_like(p, BIG))
        grab = torch.where(held, torch.full_like(p, -BIG), grab)
        goal = torch.where(held, BIG, -BIG)
        return torch.where(skill == 0, grab, torch.where(skill == 2, goal, BIG))


def test_necessary_first_steps_are_the_ones_executed() -> None:
    from daf.skills.library import SkillSpec

    lib = SkillLibrary(skills=(SkillSpec("grab", "box", (-1.0,), (1.0,), ("a",)),
                               SkillSpec("wiggle", "box"),
                               SkillSpec("done", "box", goal_for=("t",))), tasks=("t",))
    model = GrabModel(lib, goal=2)
    obs = np.zeros(1, dtype=np.float32)
    base = PlannerConfig(num_samples=64, horizon=4, uniform_mix=0.0, length_penalty=0.0)
    plain = ShootingPlanner(model, lib, base)
    necessary = ShootingPlanner(model, lib, PlannerConfig(
        num_samples=64, horizon=4, uniform_mix=0.0, length_penalty=0.0, first_step_gain=0.05))
    padded = 0
    for seed in range(40):
        a = plain.plan(obs, 2, torch.Generator().manual_seed(seed))
        b = necessary.plan(obs, 2, torch.Generator().manual_seed(seed))
        padded += not (a.skill == 0 and a.params[0] > 0)
        # with the filter the first step is always the grab that holds, and the plan is the
        # direct one: grab, done
        assert b.skill == 0 and b.params[0] > 0 and b.skills == (0, 2)
        assert b.score <= a.score + 1e-6  # the filter only removes candidates
    assert padded >= 10  # without it MPC often opens with a no-op (a miss or a wiggle)
    # the tail of each candidate is its own plan without the first step, scored from z_1:
    # recomputed here step by step from GrabModel's rules
    x = torch.zeros(1, 1)
    samples = necessary.sample(x, 2, torch.Generator().manual_seed(0))
    tails = necessary.tail_scores(x, 2, samples)
    torch.testing.assert_close(tails[0], samples.log_scores[0])

    def completion(steps: list[tuple[int, float]]) -> float:
        held, prob = False, 1.0
        for k, t in [*steps, (2, 0.0)]:  # the goal ends every candidate
            if k == 0:
                prob *= 0.0 if held else (0.5 + 0.49 * t if t > 0 else 1.0)
                held = held or t > 0
            elif k == 2:
                prob *= 1.0 if held else 0.0
        return prob

    for row in range(64):
        for end in range(1, 4):
            tail = list(zip(samples.skills[row, 1:end].tolist(),
                            samples.params[row, 1:end, 0].tolist(), strict=True))
            assert abs(float(tails[end, row].exp()) - completion(tail)) < 1e-3


def test_goal_skills_can_be_kept_out_of_the_inside_of_plans() -> None:
    env = _env()
    lib = env.library
    goals = [k for k, s in enumerate(lib.skills) if s.is_goal]
    model = CounterModel(lib, goal=lib.goal_skill("chain"))
    x = torch.zeros(1, 1)
    drawn = {}
    for inside in (True, False):
        planner = ShootingPlanner(model, lib, PlannerConfig(num_samples=256, horizon=5,
                                                            goal_skills_inside=inside))
        samples = planner.sample(x, lib.goal_skill("chain"), torch.Generator().manual_seed(0))
        drawn[inside] = set(samples.skills.flatten().tolist())
        plan = planner.plan(np.zeros(1, dtype=np.float32), lib.goal_skill("chain"),
                            torch.Generator().manual_seed(0))
        assert plan.skills[-1] == lib.goal_skill("chain")
    assert set(goals) <= drawn[True]  # the paper's sampler proposes them (f_pi is uniform)
    assert not set(goals) & drawn[False]
    assert drawn[False] == set(range(lib.num_skills)) - set(goals)
    with pytest.raises(PlannerConfigError, match="planner.goal_skills_inside must be true"):
        ShootingPlanner(model, lib, PlannerConfig(goal_skills_inside=1))  # type: ignore[arg-type]


def _assert_same_plan(a: Plan, b: Plan) -> None:
    assert a.skills == b.skills
    assert a.all_params is not None and b.all_params is not None
    np.testing.assert_allclose(a.all_params, b.all_params)


@pytest.mark.parametrize("penalty", [0.0, 0.02, 0.3])
def test_branch_and_bound_chooses_the_plan_of_the_full_rollout(penalty: float) -> None:
    from daf.models import DAFModel, ModelConfig

    env = _env(num_locks=4)
    lib = env.library
    torch.manual_seed(1)
    model = DAFModel(lib, obs_shape(env),
                     ModelConfig(latent_dim=8, hidden_dim=32, rnn_dim=16)).eval()
    last = model.affordance.net[-1]
    assert isinstance(last, torch.nn.Linear)
    with torch.no_grad():  # affordances far from 0.5, as a trained model's are
        last.weight.mul_(20.0)
    cfg = PlannerConfig(num_samples=256, horizon=6, length_penalty=penalty)
    bounded = ShootingPlanner(model, lib, cfg)
    full = ShootingPlanner(model, lib, replace(cfg, bound=False))
    goal = lib.goal_skill("chain")
    dropped = 0
    for seed in range(12):
        obs, _ = env.reset(seed=seed)
        x = obs["state"]
        g1, g2 = torch.Generator().manual_seed(seed), torch.Generator().manual_seed(seed)
        a, b = bounded.plan(x, goal, g1), full.plan(x, goal, g2)
        _assert_same_plan(a, b)
        assert a.score == pytest.approx(b.score, rel=1e-5)
        # the same random numbers were drawn: the next decision starts alike
        assert torch.equal(g1.get_state(), g2.get_state())
        scores = bounded.sample(torch.as_tensor(x)[None], goal,
                                torch.Generator().manual_seed(seed), bound=True).log_scores
        dropped += int(torch.isinf(scores).sum())
    assert dropped > 0  # plans were dropped, so the comparison tested the bound



class RisingGoalModel(CounterModel):
    """z counts steps; every step is afforded with a probability set by theta_1 (0.5 to
    0.998) and the goal from two steps on, more surely the later: the best candidate often
    ends late, and plans whose bound is close to the best so far still win."""

    def affordance_logits(
        self, z: torch.Tensor, skill: torch.Tensor, params: torch.Tensor
    ) -> torch.Tensor:
        goal = torch.where(z[:, 0] >= 2, 3.0 * (z[:, 0] - 2.0), torch.full_like(z[:, 0], -BIG))
        return torch.where(skill == self.goal, goal, 3.0 + 3.0 * params[:, 0])


@pytest.mark.parametrize("penalty", [0.0, 0.02, 0.3])
def test_branch_and_bound_keeps_plans_that_win_late(penalty: float) -> None:
    # a bound tighter than the true one by 0.1 (log space) changes 12 and 9 of these 12
    # decisions at penalties 0 and 0.02 (checked)
    env = _env()
    lib = env.library
    goal = lib.goal_skill("chain")
    model = RisingGoalModel(lib, goal)
    cfg = PlannerConfig(num_samples=256, horizon=6, length_penalty=penalty)
    bounded = ShootingPlanner(model, lib, cfg)
    full = ShootingPlanner(model, lib, replace(cfg, bound=False))
    for seed in range(12):
        obs, _ = env.reset(seed=seed)
        g1, g2 = torch.Generator().manual_seed(seed), torch.Generator().manual_seed(seed)
        a, b = bounded.plan(obs["state"], goal, g1), full.plan(obs["state"], goal, g2)
        _assert_same_plan(a, b)
        assert torch.equal(g1.get_state(), g2.get_state())


def test_branch_and_bound_with_a_model_that_expands_the_first_state() -> None:
    # the oracle's certain affordances bound every plan before H (the early exit)
    env = _env()
    lib = env.library
    cfg = PlannerConfig(num_samples=128, horizon=5)
    goal = lib.goal_skill("chain")
    for seed in range(4):
        obs, _ = env.reset(seed=seed)
        g1, g2 = torch.Generator().manual_seed(seed), torch.Generator().manual_seed(seed)
        a = ShootingPlanner(ChainOracleModel(env), lib, cfg).plan(obs["state"], goal, g1)
        b = ShootingPlanner(ChainOracleModel(env), lib, replace(cfg, bound=False)).plan(
            obs["state"], goal, g2)
        _assert_same_plan(a, b)
        assert torch.equal(g1.get_state(), g2.get_state())


def test_planner_gives_a_task_conditioned_proposal_the_task_it_plans_for() -> None:
    from daf.models import DAFModel, ModelConfig

    env = daf.make("tool-use")
    lib, shape = env.library, obs_shape(env)
    obs = torch.as_tensor(env.reset(seed=0)[0]["state"])[None]
    env.close()
    seen: dict[bool, list[object]] = {}
    for conditioned in (False, True):
        torch.manual_seed(0)
        model = DAFModel(lib, shape, ModelConfig(latent_dim=16, hidden_dim=32, rnn_dim=32,
                                                 task_proposal=conditioned))
        calls: list[object] = []
        inner = model.proposal_logits

        def record(z: torch.Tensor, *task: torch.Tensor, inner=inner, calls=calls):  # type: ignore[no-untyped-def]
            calls.append(task[0].tolist() if task else None)
            return inner(z, *task)

        model.proposal_logits = record  # type: ignore[method-assign,assignment]
        planner = ShootingPlanner(model, lib, PlannerConfig(num_samples=16, horizon=4))
        planner.sample(obs, lib.goal_skill("blue"), torch.Generator().manual_seed(0))
        seen[conditioned] = calls
    blue = list(lib.tasks).index("blue")
    assert seen[False] and all(c is None for c in seen[False])  # f_pi(z): never given a task
    assert seen[True] and all(c == [blue] for c in seen[True])
