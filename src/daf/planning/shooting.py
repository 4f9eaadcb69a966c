"""PlanWithAffordance (Algorithm 2): shooting MPC over goal-directed skill plans.

N plans are rolled out in parallel in the latent space: at each position i = 1..H a skill
pi_i ~ f_pi(z_i) (mixed with a uniform distribution) and parameters theta_i ~ U[-1, 1] (or,
with ``PlannerConfig.param_proposal``, in part from the learned f_theta(theta | z_i, pi_i))
are sampled, the affordance a_i = f_A(z_i, pi_i, theta_i) is predicted and z_{i+1} =
f_trans(z_i, pi_i, theta_i) is rolled forward.

Goal-directed plans only (Definition 2): a plan must end with the task's goal skill g. Plans
that reach the goal before H are allowed by forcing g at every position: for every sampled
plan n and every end position i the candidate ``(pi_1..pi_{i-1}, g)`` has the approximate
completion probability (Eq. 6)

    C(n, i) = prod_{j < i} sigmoid(f_A(z_j, pi_j, theta_j)) * sigmoid(f_A(z_i, g, theta^g_i))

computed in log space. The planner returns the first skill of the best of the N x H
candidates; plans that do not end in g are never scored. Candidates are ranked by
``log C(n, i) - length_penalty * i``: with receding-horizon control and a step budget, a
plan padded with always-feasible no-op skills completes just as surely as the direct one,
and without the penalty MPC keeps postponing progress (exact ties go to the shorter plan).
All N plans are evaluated as batched tensor operations; the only Python loop is over H.
With ``PlannerConfig.bound`` (the default; beyond the paper, exact) :meth:`ShootingPlanner.plan`
drops a plan from the batch once none of its later candidates can outrank the best one
found so far (branch and bound: log C never rises along a plan), so the later positions
run on fewer rows; the plan chosen and the random numbers drawn are those of the full
rollout.

For analysis (the plan-score heatmaps) :meth:`ShootingPlanner.sample` can force the first
step of every plan to a given skill and parameters; the rest is sampled as usual.
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np
import torch
from torch.nn import functional as F

from daf.models.world_model import LatentModel, obs_tensor
from daf.planning.config import PlannerConfig, PlannerConfigError
from daf.skills.library import SkillLibrary


@dataclass(frozen=True)
class PlanSamples:
    """All N sampled plans of one decision with their goal-directed scores."""

    skills: torch.Tensor
    """``(N, H - 1)`` sampled skills pi_1..pi_{H-1} (position H only takes the goal skill)."""
    params: torch.Tensor
    """``(N, H - 1, P)`` their parameters theta, masked to each skill's dimensions."""
    goal_params: torch.Tensor
    """``(N, H, P)`` parameters of the goal skill forced at each position."""
    log_scores: torch.Tensor
    """``(H, N)`` log C(n, i): plan n truncated to i - 1 sampled skills then the goal skill."""


@dataclass(frozen=True)
class Plan:
    """The chosen goal-directed plan; MPC executes only its first step."""

    skill: int
    """pi* of the first step."""
    params: np.ndarray
    """theta* of the first step, ``(P,)`` float32 in [-1, 1]."""
    skills: tuple[int, ...]
    """The whole plan, ending in the goal skill."""
    score: float
    """Predicted completion probability of the whole plan."""
    all_params: np.ndarray | None = None
    """``(len(skills), P)`` theta of every step of the plan (None where not recorded)."""
    completion: float | None = None
    """The planner's predicted probability that the plan reaches the goal (DAF: ``score``;
    GC-PlaNet: the highest predicted per-step reward along it); None: use ``score``."""

    @property
    def confidence(self) -> float:
        """Predicted probability of reaching the goal, comparable across planners."""
        return self.score if self.completion is None else self.completion


class SkillSampler:
    """The sampler of Algorithm 2: pi ~ f_pi mixed with uniform, theta ~ U[-1, 1]."""

    def __init__(self, model: LatentModel, library: SkillLibrary, cfg: PlannerConfig) -> None:
        cfg.validate()
        self.model = model
        self.cfg = cfg
        self.num_skills = library.num_skills
        self.max_params = library.max_params
        self.param_mask = torch.from_numpy(library.param_mask())  # (S, P)
        self.param_bins = int(getattr(model, "param_bins", 0))
        if cfg.param_proposal > 0 and not self.param_bins:
            raise PlannerConfigError(
                f"planner.param_proposal={cfg.param_proposal} needs a model with a parameter "
                "proposal (model.param_bins > 0); this model has none")

    def _uniform_params(
        self, skills: torch.Tensor, generator: torch.Generator
    ) -> torch.Tensor:
        """theta ~ U[-1, 1] for each skill, zero where the skill has no parameter."""
        u = torch.rand(skills.shape + (self.max_params,), generator=generator)
        return (2.0 * u - 1.0) * self.param_mask[skills]  # (..., P)

    def _param_draws(
        self, pi: torch.Tensor, generator: torch.Generator
    ) -> tuple[torch.Tensor, torch.Tensor, torch.Tensor]:
        """The random numbers of one position's parameters with ``cfg.param_proposal`` > 0,
        for N plans: u ``(N, P)`` (the uniform theta, or the place within a bin), whether
        each plan draws from f_theta ``(N,)``, and v ``(N, P)`` (the bins' inverse CDF)."""
        u = torch.rand(pi.shape + (self.max_params,), generator=generator)
        pick = torch.rand(pi.shape[0], generator=generator) < self.cfg.param_proposal
        v = torch.rand(pi.shape + (self.max_params,), generator=generator)
        return u, pick, v

    def _placeholder_params(self, pi: torch.Tensor, generator: torch.Generator) -> torch.Tensor:
        """Parameters of bounded-out plans: the random numbers of :meth:`_sample_params`
        for N plans, without evaluating f_theta."""
        if self.cfg.param_proposal == 0:
            return self._uniform_params(pi, generator)
        u, _, _ = self._param_draws(pi, generator)
        return (2.0 * u - 1.0) * self.param_mask[pi]

    def _sample_params(
        self, pi: torch.Tensor, z: torch.Tensor, generator: torch.Generator,
        rows: torch.Tensor | None = None,
    ) -> torch.Tensor:
        """theta for the sampled skills pi ``(N,)``: uniform, or with probability
        ``cfg.param_proposal`` per plan from f_theta(. | z, pi), a bin per dimension by
        inverse CDF and a uniform position within it. ``z`` holds the latents of every plan
        ``(N, D)``, one shared row ``(1, D)``, or with ``rows`` ``(R,)`` only those plans'
        ``(R, D)``; the random numbers drawn are those of N plans whatever ``rows``. f_theta
        is evaluated only for the plans that draw from it."""
        if self.cfg.param_proposal == 0:
            return self._uniform_params(pi, generator)
        u, pick, v = self._param_draws(pi, generator)
        theta = 2.0 * u - 1.0
        rows = torch.arange(pi.shape[0]) if rows is None else rows
        drawn = pick[rows]  # (R,): which of the rows z holds draw from f_theta
        sel = rows[drawn]
        if sel.numel():
            zs = z if z.shape[0] == 1 else z[drawn]
            logits = self.model.param_logits(  # type: ignore[attr-defined]
                zs, pi[sel]).float()  # (R', P, K)
            k = self.param_bins
            probs = (logits - logits.amax(dim=-1, keepdim=True)).exp_()
            cdf = probs.cumsum(dim=-1)  # (R', P, K)
            target = v[sel].unsqueeze(-1) * cdf[..., -1:]  # (R', P, 1)
            bins = torch.searchsorted(cdf.contiguous(), target.contiguous(),
                                      right=True).squeeze(-1).clamp(max=k - 1)  # (R', P)
            theta[sel] = -1.0 + (bins.to(u.dtype) + u[sel]) * (2.0 / k)
        return theta * self.param_mask[pi]  # (N, P)

    def _sample_skills(
        self, z: torch.Tensor, n: int, generator: torch.Generator,
        rows: torch.Tensor | None = None,
    ) -> torch.Tensor:
        """pi ~ (1 - eps) f_pi(z) + eps * uniform: ``(N or 1, D) -> (N,)``.

        A single row of z (the shared z_1) is evaluated once and sampled N times. Sampling
        is by inverse CDF (one uniform number per plan against the cumulative
        probabilities), the same distribution as ``torch.multinomial`` at a fraction of its
        cost on N rows of a few skills (it took 15% of a decision). With ``rows`` ``(R,)``
        z holds only those plans' latents ``(R, D)``: N uniform numbers are drawn all the
        same (the generator advances as for N plans) and the R plans' skills returned.
        """
        logits = self.model.proposal_logits(z).float()
        # softmax written out: F.softmax over a last dimension of a dozen skills cost
        # several times these three operations on N rows
        probs = (logits - logits.amax(dim=-1, keepdim=True)).exp_()
        probs.div_(probs.sum(dim=-1, keepdim=True))
        eps = self.cfg.uniform_mix
        probs = (1.0 - eps) * probs + eps / self.num_skills
        cdf = probs.cumsum(dim=-1)  # (N or R or 1, S)
        u = torch.rand(n, 1, generator=generator)
        if rows is not None:
            u = u[rows]
        u = u * cdf[:, -1:]  # (N or R, 1), in [0, total)
        # the first skill whose cumulative probability exceeds u: skills of probability 0
        # are never drawn; the clamp guards against rounding at the top end
        index = torch.searchsorted(cdf.expand(u.shape[0], -1).contiguous(), u, right=True)
        return index.squeeze(-1).clamp(max=self.num_skills - 1)


class ShootingPlanner(SkillSampler):
    """Random shooting MPC over skill plans scored by predicted affordances."""

    @torch.inference_mode()
    def sample(
        self,
        obs: torch.Tensor,
        goal: int,
        generator: torch.Generator,
        first_skill: torch.Tensor | None = None,
        first_params: torch.Tensor | None = None,
        bound: bool = False,
    ) -> PlanSamples:
        """Sample and score N goal-directed plans from one observation ``obs`` (1, *obs).

        ``first_skill`` ``(N,)`` and ``first_params`` ``(N, P)``, if given, replace the
        sampled pi_1, theta_1 of every plan (N is then their length).

        With ``bound`` (branch and bound, :attr:`PlannerConfig.bound`) a plan is dropped
        from the batch after position i once log prod_{j<=i} a_j - length_penalty (i + 2),
        the most any of its later candidates can rank, is below the best ranked candidate
        so far; its later log C are -inf and its later skills and parameters are
        placeholders (skill 0). The random numbers drawn are those of the full rollout.
        """
        n = self.cfg.num_samples if first_skill is None else int(first_skill.shape[0])
        h = self.cfg.horizon
        goal_skill = torch.full((n,), goal, dtype=torch.long)
        goal_params = self._uniform_params(
            torch.full((n, h), goal, dtype=torch.long), generator
        )  # (N, H, P)
        log_done = torch.zeros(n)  # log prod_{j<i} a_j, (N,)
        log_scores = torch.empty(h, n)
        rows: torch.Tensor | None = None  # the plans still rolled forward (None: all N)
        if bound:
            log_scores.fill_(-torch.inf)
            # what a candidate ending at position i loses to the length penalty, as _ranked
            penalty = self.cfg.length_penalty * torch.arange(1, h + 2, dtype=torch.float32)
            best = torch.tensor(-torch.inf)  # the best ranked candidate so far
        skills, params = [], []
        z1 = self.model.encode(obs)  # (1, D)
        s = self._initial(z1, n)  # (N or 1, S_dyn)
        for i in range(h):
            if rows is not None and rows.numel() == 0:  # every plan is bounded
                for _ in range(i, h - 1):  # the draws of the full rollout
                    torch.rand(n, 1, generator=generator)
                    skills.append(torch.zeros(n, dtype=torch.long))
                    params.append(self._placeholder_params(skills[-1], generator))
                break
            z = self.model.latent(s)  # (N or R, D); (1, D) at i = 0 from a shared state
            if i == h - 1:
                goal_i = goal_params[:, i] if rows is None else goal_params[rows, i]
                g = self.model.affordance_logits(z, goal_skill[: goal_i.shape[0]], goal_i)
                last = log_done + F.logsigmoid(g.float())
                if rows is None:
                    log_scores[i] = last
                else:
                    log_scores[i, rows] = last
                break
            if rows is None:
                pi = self._sample_skills(z1 if i == 0 else z, n, generator)  # (N,)
            else:
                pi = torch.zeros(n, dtype=torch.long)
                pi[rows] = self._sample_skills(z, n, generator, rows)
            theta = self._sample_params(pi, z1 if i == 0 else z, generator, rows)  # (N, P)
            if i == 0 and first_skill is not None:
                pi = first_skill
                if first_params is not None:
                    theta = first_params * self.param_mask[pi]
                else:
                    theta = self._uniform_params(pi, generator)
            skills.append(pi)
            params.append(theta)
            if rows is None:
                s, log_done, log_scores[i] = self._advance(
                    s, z, pi, theta, goal_skill, goal_params[:, i], log_done)
                score = log_scores[i]
            else:
                s, log_done, score = self._advance(
                    s, z, pi[rows], theta[rows], goal_skill[: rows.shape[0]],
                    goal_params[rows, i], log_done)
                log_scores[i, rows] = score
            if bound:
                best = torch.maximum(best, (score - penalty[i]).max())
                keep = (log_done - penalty[i + 1]) >= best  # (N or R,)
                if not bool(keep.all()):
                    kept = keep.nonzero().squeeze(1)
                    s, log_done = s[kept], log_done[kept]
                    rows = kept if rows is None else rows[kept]
        empty = torch.empty(n, 0, dtype=torch.long)
        return PlanSamples(
            skills=torch.stack(skills, dim=1) if skills else empty,
            params=torch.stack(params, dim=1) if params else torch.empty(n, 0, self.max_params),
            goal_params=goal_params,
            log_scores=log_scores,
        )

    def _initial(self, z1: torch.Tensor, n: int) -> torch.Tensor:
        """The dynamics state every plan starts from: one shared row ``(1, S_dyn)`` if the
        model evaluates a shared first state against N skills (``shares_first_state``; the
        first position then costs less), else expanded to ``(N, S_dyn)``."""
        if getattr(self.model, "shares_first_state", False):
            return self.model.initial(z1)
        return self.model.initial(z1.expand(n, -1))

    def _advance(
        self, s: torch.Tensor, z: torch.Tensor, pi: torch.Tensor, theta: torch.Tensor,
        goal_skill: torch.Tensor, goal_theta: torch.Tensor, log_done: torch.Tensor,
    ) -> tuple[torch.Tensor, torch.Tensor, torch.Tensor]:
        """One plan position for all N plans: (next state, log prod a_{<=i}, log C(., i))."""
        n = pi.shape[0]
        # f_A for the sampled skill and the forced goal skill in one batched call; a model
        # that shares first states reads z once for both (and a shared z_1 as one row),
        # others get z twice
        shared = z.shape[0] != n or getattr(self.model, "shares_first_state", False)
        logits = self.model.affordance_logits(
            z if shared else torch.cat([z, z]),
            torch.cat([pi, goal_skill]),
            torch.cat([theta, goal_theta]),
        ).float()  # (2N,)
        s = self.model.transition(s, pi, theta)
        score = log_done + F.logsigmoid(logits[n:])
        log_done = log_done + F.logsigmoid(logits[:n])
        return s, log_done, score

    def _ranked(self, log_scores: torch.Tensor) -> torch.Tensor:
        lengths = torch.arange(1, self.cfg.horizon + 1, dtype=torch.float32)[:, None]  # (H, 1)
        return log_scores - self.cfg.length_penalty * lengths  # (H, N)

    def plan(self, obs: np.ndarray, goal: int, generator: torch.Generator) -> Plan:
        """The best goal-directed plan from observation ``obs`` for goal skill ``goal``."""
        x = obs_tensor(obs).unsqueeze(0)  # (1, *obs); uint8 frames stay uint8
        samples = self.sample(x, goal, generator, bound=self.cfg.bound)
        n = samples.log_scores.shape[1]
        ranked = self._ranked(samples.log_scores)  # (H, N)
        best = int(torch.argmax(ranked.reshape(-1)))  # first max: shortest plan
        end, row = divmod(best, n)
        plan_skills = (*samples.skills[row, :end].tolist(), goal)
        steps = torch.cat([samples.params[row, :end], samples.goal_params[row, end : end + 1]])
        return Plan(
            skill=int(plan_skills[0]),
            params=steps[0].numpy().astype(np.float32),
            skills=tuple(int(k) for k in plan_skills),
            score=float(samples.log_scores[end, row].exp()),
            all_params=steps.numpy().astype(np.float32),  # (end + 1, P)
        )
