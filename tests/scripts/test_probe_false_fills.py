"""scripts/probe_false_fills.py: which sampled pours come from an empty mug, and the counts
and affordances it rolls for N plans, as the planner's own rollout gives them."""

from __future__ import annotations

from pathlib import Path

import pytest
import torch
from script_loader import load_script
from tiny_runs import train_tiny_image_run

from daf.models.world_model import DAFModel, obs_array, obs_tensor
from daf.planning.shooting import ShootingPlanner
from daf.training.checkpoint import load_policy
from daf.training.envs import make_env
from daf.training.evaluate import load_model


def test_empty_pours_are_the_pours_with_no_fill_before_them_in_the_plan() -> None:
    probe = load_script("probe_false_fills")
    pour, fill = 4, 7
    skills = torch.tensor([[4, 7, 4, 1],
                           [1, 1, 4, 4],
                           [7, 4, 1, 4],
                           [1, 2, 3, 0]])
    assert probe.empty_pours(skills, pour, fill).tolist() == [
        [True, False, False, False],
        [False, False, True, True],
        [False, False, False, False],
        [False, False, False, False]]


def test_rolled_counts_follow_the_planners_rollout_of_each_plan(tmp_path: Path) -> None:
    probe = load_script("probe_false_fills")
    path = train_tiny_image_run(tmp_path / "run", True, updates=4, seed_episodes=10,
                                rollouts=4, num_samples=32)
    policy = load_policy(path)
    model = load_model(policy)
    assert isinstance(model, DAFModel)  # one model with a decoder of the state
    env = make_env(policy.config.env)
    obs, _ = env.reset(seed=0)
    planner = ShootingPlanner(model, env.library, policy.config.planner)
    x = obs_array(obs)
    frame = obs_tensor(x).unsqueeze(0)
    samples = planner.sample(frame, 0, torch.Generator().manual_seed(0))
    with torch.inference_mode():
        z1 = model.encode(frame)
    column = 1
    counts, log_a = probe.rolled_counts(model, z1, samples.skills, samples.params, column)
    n, length = samples.skills.shape
    assert counts.shape == log_a.shape == (n, length)
    assert bool((log_a[:, 1:] <= log_a[:, :-1] + 1e-6).all())  # a product of probabilities
    for row in (0, 5):
        skills = samples.skills[row].tolist()
        params = list(samples.params[row].numpy())
        done = 0.0
        for i in range(length):
            s = planner.history_state(x, skills[:i], params[:i])
            with torch.inference_mode():
                a = torch.nn.functional.logsigmoid(model.affordance_logits(
                    model.latent(s), samples.skills[row:row + 1, i],
                    samples.params[row:row + 1, i]))
                after = planner.history_state(x, skills[:i + 1], params[:i + 1])
                decoded = model.decode_obs(model.latent(after))[0, column]
            done += float(a)
            assert float(log_a[row, i]) == pytest.approx(done, abs=1e-4)
            assert float(counts[row, i]) == pytest.approx(float(decoded), abs=1e-4)
