"""The planner's skill sampler draws from (1 - eps) f_pi + eps uniform, and nothing else."""

from __future__ import annotations

import torch

from daf.planning import PlannerConfig
from daf.planning.shooting import SkillSampler
from daf.skills.library import SkillLibrary, SkillSpec

LIB = SkillLibrary(
    skills=tuple(SkillSpec("s", f"o{k}", (0.0,), (1.0,), ("x",)) for k in range(5))
    + (SkillSpec("done", "g", goal_for=("t",)),),
    tasks=("t",),
)


class FixedProposal:
    """f_pi with fixed logits per row (row r of z selects row r of the table)."""

    def __init__(self, logits: torch.Tensor) -> None:
        self.logits = logits

    def proposal_logits(self, z: torch.Tensor) -> torch.Tensor:
        return self.logits[z[:, 0].long()]


def _sampler(logits: torch.Tensor, uniform_mix: float) -> SkillSampler:
    return SkillSampler(FixedProposal(logits), LIB,  # type: ignore[arg-type]
                        PlannerConfig(num_samples=8, horizon=2, uniform_mix=uniform_mix))


def test_shared_row_frequencies_match_the_mixture() -> None:
    logits = torch.log(torch.tensor([[0.5, 0.3, 0.2, 0.0, 0.0, 0.0]]) + 1e-30)
    sampler = _sampler(logits, uniform_mix=0.1)
    n = 60_000
    draws = sampler._sample_skills(torch.zeros(1, 1), n, torch.Generator().manual_seed(0))
    freq = torch.bincount(draws, minlength=6).float() / n
    expected = 0.9 * torch.tensor([0.5, 0.3, 0.2, 0.0, 0.0, 0.0]) + 0.1 / 6
    assert draws.shape == (n,) and torch.allclose(freq, expected, atol=0.01)


def test_per_row_draws_follow_each_row_and_never_take_impossible_skills() -> None:
    table = torch.full((2, 6), -1e9)
    table[0, 1] = 0.0  # row 0: only skill 1
    table[1, 3:5] = 0.0  # row 1: skills 3 and 4, equally
    sampler = _sampler(table, uniform_mix=0.0)
    z = torch.tensor([[0.0], [1.0]]).repeat(5000, 1)  # rows alternate 0, 1
    draws = sampler._sample_skills(z, z.shape[0], torch.Generator().manual_seed(1))
    assert set(draws[0::2].tolist()) == {1}
    assert set(draws[1::2].tolist()) == {3, 4}
    assert abs(float((draws[1::2] == 3).float().mean()) - 0.5) < 0.03
