"""Return-maximising shooting MPC: the planner of the GC-PlaNet baseline.

It samples exactly as :class:`~daf.planning.shooting.ShootingPlanner` does (N plans of H
skills, pi_i ~ (1 - eps) f_pi(z_i) + eps uniform, theta_i ~ U[-1, 1]) so that a comparison
with DAF isolates the model, but scores a plan by its predicted return (PlaNet's objective)

    R(n) = sum_{i=1}^{H} sigmoid(r(z_{i+1}, g)),  z_{i+1} = f_trans(z_i, pi_i, theta_i)

where r(z, g) is the task-conditioned reward head and g the task whose goal skill was asked
for. The reward of step i is read at the state it leads to (as in training, see
:mod:`daf.baselines.gc_planet`). There is no goal-directed filtering and no affordance:
goal skills are ordinary (no-op) skills here. The best of the N plans is returned (exact
ties go to the lowest index); MPC executes its first step.
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np
import torch

from daf.models.world_model import RewardModel, obs_tensor
from daf.planning.config import PlannerConfig
from daf.planning.shooting import Plan, SkillSampler
from daf.skills.library import SkillLibrary


@dataclass(frozen=True)
class ReturnSamples:
    """All N sampled plans of one decision with their predicted returns."""

    skills: torch.Tensor
    """``(N, H)`` sampled skills pi_1..pi_H."""
    params: torch.Tensor
    """``(N, H, P)`` their parameters theta."""
    rewards: torch.Tensor
    """``(N, H)`` predicted reward sigmoid(r(z_{i+1}, g)) after each step."""

    @property
    def returns(self) -> torch.Tensor:
        """``(N,)`` predicted return R(n)."""
        return self.rewards.sum(dim=1)


class ReturnPlanner(SkillSampler):
    """Random shooting MPC over skill plans scored by a learned task-conditioned reward."""

    def __init__(self, model: RewardModel, library: SkillLibrary, cfg: PlannerConfig) -> None:
        super().__init__(model, library, cfg)
        self.reward_model = model
        self.goal_to_task = {library.goal_skill(t): i for i, t in enumerate(library.tasks)}

    def task_of(self, goal: int) -> int:
        """The task index whose goal skill is ``goal``."""
        if goal not in self.goal_to_task:
            raise ValueError(f"skill {goal} is not the goal skill of any task")
        return self.goal_to_task[goal]

    @torch.inference_mode()
    def sample_returns(
        self,
        obs: torch.Tensor,
        task: int,
        generator: torch.Generator,
        first_skill: torch.Tensor | None = None,
        first_params: torch.Tensor | None = None,
    ) -> ReturnSamples:
        """Sample N plans from ``obs`` (1, *obs) and predict their rewards for ``task``.

        ``first_skill`` ``(N,)`` / ``first_params`` ``(N, P)`` force the first step.
        """
        n = self.cfg.num_samples if first_skill is None else int(first_skill.shape[0])
        h = self.cfg.horizon
        tasks = torch.full((n,), task, dtype=torch.long)
        z1 = self.model.encode(obs)  # (1, D)
        s = self.model.initial(z1.expand(n, -1))  # (N, S_dyn)
        skills, params, rewards = [], [], []
        for i in range(h):
            z = self.model.latent(s)  # (N, D)
            pi = self._sample_skills(z1 if i == 0 else z, n, generator)  # (N,)
            theta = self._uniform_params(pi, generator)  # (N, P)
            if i == 0 and first_skill is not None:
                pi = first_skill
                if first_params is not None:
                    theta = first_params * self.param_mask[pi]
            s = self.model.transition(s, pi, theta)
            r = self.reward_model.reward_logits(self.model.latent(s), tasks)  # (N,)
            skills.append(pi)
            params.append(theta)
            rewards.append(torch.sigmoid(r.float()))
        return ReturnSamples(
            skills=torch.stack(skills, dim=1),
            params=torch.stack(params, dim=1),
            rewards=torch.stack(rewards, dim=1),
        )

    def plan(self, obs: np.ndarray, goal: int, generator: torch.Generator) -> Plan:
        """The plan of highest predicted return for the task whose goal skill is ``goal``."""
        x = obs_tensor(obs).unsqueeze(0)  # (1, *obs); uint8 frames stay uint8
        samples = self.sample_returns(x, self.task_of(goal), generator)
        returns = samples.returns  # (N,)
        row = int(torch.argmax(returns))
        return Plan(
            skill=int(samples.skills[row, 0]),
            params=samples.params[row, 0].numpy().astype(np.float32),
            skills=tuple(int(k) for k in samples.skills[row].tolist()),
            score=float(returns[row]),
            all_params=samples.params[row].numpy().astype(np.float32),
            completion=float(samples.rewards[row].max()),
        )
