"""Typed configuration of the shooting MPC planner (Algorithm 2)."""

from __future__ import annotations

from dataclasses import dataclass

PRECISIONS = ("float32", "bfloat16")
SELECTIONS = ("best", "medoid")
EXPLORE_SELECTIONS = ("best", "afforded")
"""How the affordance explorer picks theta among its draws (:mod:`daf.planning.explore`)."""


class PlannerConfigError(ValueError):
    """A planner configuration field outside what is allowed (one-line message)."""


@dataclass(frozen=True)
class PlannerConfig:
    """Hyperparameters of PlanWithAffordance."""

    num_samples: int = 1000
    """N: plans sampled per decision. Measured on Tool-Use models trained with N = 1000
    (1000 episodes, 80 held-out blue episodes each, ``scripts/ablate_num_samples.sh``):
    planning with N = 3000 at evaluation (``daf eval --num-samples 3000``) raised blue from
    0.83 to 0.91 with affordance probes (3 seeds), from 0.84 to 0.91 for the ensemble (4) and
    from 0.70 to 0.77 for the preset (3, one of which had not learned blue by 1000: 0.45
    to 0.46); N = 10000 added nothing more. A decision costs about N / 1000 times as much
    (``benchmarks/bench_num_samples.py``)."""
    horizon: int = 9
    """H: planning horizon, the longest plan (goal skill included) that is considered."""
    uniform_mix: float = 0.1
    """Probability mass mixed uniformly into f_pi when sampling skills (0 = pure f_pi)."""
    length_penalty: float = 0.02
    """Subtracted from log C per plan step, so that of two plans about equally likely to
    complete the shorter wins (0 = the paper's pure completion probability)."""
    goal_skills_inside: bool = True
    """Whether goal skills may be sampled at the positions before a plan's end (True = the
    paper's sampler, pi ~ f_pi over every skill). A goal skill changes nothing, so inside a
    plan it is a no-op step; with False (beyond the paper) the sampler draws only the
    library's other skills there, and the task's goal skill still ends every plan. In the
    stack setting, with red on the target, MPC opened plans with red's own goal skill
    (``scripts/probe_blue_after_red.py``)."""
    first_step_gain: float = 0.0
    """Necessary first steps (beyond the paper; 0 = off): a candidate plan is only chosen if
    its first step raises the predicted completion probability by at least this much over
    the rest of the same plan scored from the current state, C(pi_1..pi_i, g) -
    C(pi_2..pi_i, g) >= gain. Without it MPC executes steps it expects to do nothing (in
    Tool-Use a grasp of the hook aimed to miss, padding plans whose next grasp holds), which
    cost a step each and, where the expectation is wrong, pick the tool up. Costs a second
    rollout of the N plans per decision. If no candidate passes, the unfiltered best is
    taken."""
    param_proposal: float = 0.0
    """Share of the sampled plan steps whose parameters come from the model's learned
    proposal f_theta (``ModelConfig.param_bins``; beyond the paper): for each plan and
    position, with this probability theta is drawn bin by bin from f_theta(theta | z_i,
    pi_i) and uniformly within each bin, otherwise theta ~ U[-1, 1] as in the paper (0).
    The uniform share keeps every parameter reachable. The goal skills' parameters stay
    uniform. Needs a model with f_theta."""
    refine_iters: int = 0
    """Rounds of elite perturbation of the sampled parameters after random shooting
    (beyond the paper; 0 = the paper's random shooting). Each round re-scores N plans.
    Measured on the tool-use DAF models at 1000 episodes (``scripts/ablate_refinement.sh``),
    2 rounds *lower* success (3 seeds, 40 episodes each: red 1.00 -> 0.80, blue 0.75 ->
    0.58): the search exploits the model's optimistic errors, so the default stays 0."""
    refine_elites: int = 20
    """Plans whose skill sequences seed each refinement round."""
    refine_std: float = 0.1
    """Std of the first round's parameter noise (parameters live in [-1, 1]); halved per round."""

    selection: str = "best"
    """Which candidate MPC executes the first step of (beyond the paper): "best" (the paper:
    the highest-ranked of the N x H candidates) or "medoid". The best of thousands of plans
    is where f_A errs most optimistically (the winner's curse the calibration diagram
    shows): the trained tool-use models believe grasps of the hook held in a band about
    three times wider than the arm (``scripts/probe_grasp_belief.py``), and the argmax lands
    anywhere in it. With "medoid" the elites are the sampled plans (each ranked by its best
    end) that open with the best plan's first skill and score at least
    ``selection_min_ratio`` of its completion probability, and the chosen plan is the elite
    whose first-step parameters have the least summed distance to the other elites' (the
    medoid: a sampled plan, in the middle of the region the model believes in rather than
    at its optimistic edge). Not the elites with the very highest scores: those cluster
    where the model is most optimistic."""
    selection_min_ratio: float = 0.5
    """An elite's predicted completion is at least this fraction of the best plan's
    (``selection="medoid"`` only)."""

    precision: str = "float32"
    """Arithmetic of the latent rollout (beyond the paper): "float32", or "bfloat16", which
    runs the networks under CPU autocast (bf16 matrix products, on CPUs with AMX several
    times faster than float32) while scores are accumulated in float32. Measured by
    ``benchmarks/bench_planner.py`` and ``scripts/ablate_precision.sh``."""

    compile: bool = False
    """Compile the batched network call of each plan position of DAF's planner (f_A on
    the sampled and goal skills, f_trans) with ``torch.compile`` (beyond the paper; needs a
    C++ compiler, costs 10-40 s at the first decision and again for each new N). The weights
    stay live: a model updated in place is planned with as updated. Measured by
    ``benchmarks/bench_planner.py``."""

    history_steps: int = 0
    """Plan from the episode's recent history (beyond the paper; 0 = the paper: z_1 =
    f_enc(o_t) of the current observation alone). With K > 0, MPC starts every plan from
    the dynamics state rolled, as in training, from f_enc of the observation before the
    last K executed (feasible) skills of the episode through those skills; infeasible
    attempts leave the state as it is, as they leave the world. The overshooting objective
    trains f_trans over windows of ``optim.overshoot`` steps, and a plan's own steps come
    on top of the K, so only short plans from a short history stay inside what it was
    trained on. Where the history is unknown (the first step of an episode, a step the
    policy was not told about) the plan starts from the current observation.

    Why: on a Kitchen pixel model (400 episodes) 8 steps into a training window the state
    decoder read the bean counts about 6 times more accurately, and f_A predicted the
    recorded skills' feasibility with a sixth of the BCE, from the rolled-out latent than
    from the encoder's reading of the same frame (``scripts/probe_rollout_decoder.py``).
    But planning from it did not help that model: get-tea 0.75 on its 20 held-out episodes
    with K = 2, 4 or 8 against 0.90 with K = 0, and at 500 episodes 0.90 with K = 2 and 0;
    get-coffee 0.00 either way (``daf eval --history-steps K``,
    ``results/probes/history_planning/``); hence 0."""

    bound: bool = True
    """Branch and bound (beyond the paper; exact): :meth:`ShootingPlanner.plan` stops
    rolling a plan forward once none of its later candidates can outrank the best candidate
    found so far. log C never rises along a plan and the length penalty only grows, so after
    position i every later candidate of plan n ranks at most log prod_{j<=i} a_j -
    length_penalty (i + 2); a plan whose bound is below the best ranked candidate is dropped
    from the batch. The random draws are those of the full rollout, so the chosen plan is
    the same (up to the float rounding of smaller matrix products) at a fraction of the
    rows: on the shipped Tool-Use model about a third, on a 1500-episode stack model about
    half (``benchmarks/bench_planner.py``). Used with ``selection = "best"``, no refinement,
    no first-step filter and no compilation (each of those needs every plan's scores or
    fixed shapes); the plan-score figures always roll out every plan."""

    def validate(self) -> None:
        """Raise :class:`PlannerConfigError` naming the first bad field."""
        for name in ("num_samples", "horizon"):
            value = getattr(self, name)
            if isinstance(value, bool) or not isinstance(value, int) or value < 1:
                raise PlannerConfigError(f"planner.{name} must be a positive int, got {value!r}")
        if not 0.0 <= self.uniform_mix <= 1.0:
            raise PlannerConfigError(
                f"planner.uniform_mix must be in [0, 1], got {self.uniform_mix!r}"
            )
        if (isinstance(self.param_proposal, bool)
                or not isinstance(self.param_proposal, int | float)
                or not 0.0 <= self.param_proposal <= 1.0):
            raise PlannerConfigError(
                f"planner.param_proposal must be in [0, 1], got {self.param_proposal!r}")
        for name in ("refine_iters", "history_steps"):
            value = getattr(self, name)
            if isinstance(value, bool) or not isinstance(value, int) or value < 0:
                raise PlannerConfigError(f"planner.{name} must be a non-negative int, "
                                         f"got {value!r}")
        if (isinstance(self.refine_elites, bool) or not isinstance(self.refine_elites, int)
                or self.refine_elites < 1):
            raise PlannerConfigError(f"planner.refine_elites must be a positive int, "
                                     f"got {self.refine_elites!r}")
        if not isinstance(self.compile, bool):
            raise PlannerConfigError(f"planner.compile must be true or false, "
                                     f"got {self.compile!r}")
        if self.precision not in PRECISIONS:
            raise PlannerConfigError(f"planner.precision must be one of {', '.join(PRECISIONS)}, "
                                     f"got {self.precision!r}")
        if not self.refine_std > 0.0:
            raise PlannerConfigError(f"planner.refine_std must be > 0, got {self.refine_std!r}")
        if not isinstance(self.bound, bool):
            raise PlannerConfigError(f"planner.bound must be true or false, got {self.bound!r}")
        if not isinstance(self.goal_skills_inside, bool):
            raise PlannerConfigError(f"planner.goal_skills_inside must be true or false, "
                                     f"got {self.goal_skills_inside!r}")
        gain = self.first_step_gain
        if isinstance(gain, bool) or not isinstance(gain, int | float) or not 0.0 <= gain <= 1.0:
            raise PlannerConfigError(f"planner.first_step_gain must be in [0, 1], got {gain!r}")
        if self.selection not in SELECTIONS:
            raise PlannerConfigError(f"planner.selection must be one of {', '.join(SELECTIONS)}, "
                                     f"got {self.selection!r}")
        ratio = self.selection_min_ratio
        if isinstance(ratio, bool) or not isinstance(ratio, int | float) or not 0.0 < ratio <= 1.0:
            raise PlannerConfigError(f"planner.selection_min_ratio must be in (0, 1], "
                                     f"got {ratio!r}")
        if not self.length_penalty >= 0.0:
            raise PlannerConfigError(
                f"planner.length_penalty must be >= 0, got {self.length_penalty!r}"
            )
