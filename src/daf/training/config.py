"""Typed, frozen configuration of a DAF training run (Algorithm 1) and its validation.

The tree is ``RunConfig(env, model, optim, planner, loop, seed, method)``. Nothing here is ever
written back: derived values are computed where they are used. :func:`config_from_dict`
reads the JSON written beside every run.
"""

from __future__ import annotations

import dataclasses
from collections.abc import Mapping
from dataclasses import dataclass, field, replace
from typing import Any, Literal

from daf.models.config import ModelConfig
from daf.planning.config import PlannerConfig
from daf.training.seeds import VALIDATION

GOAL_LABELS = ("own", "all", "every-step")


class ConfigError(ValueError):
    """A configuration that cannot run; the message names the field and what is allowed."""


@dataclass(frozen=True)
class EnvConfig:
    """Which env to learn in."""

    domain: str = "synthetic"
    """Env domain for ``daf.make`` ("synthetic", "tool-use", ...)."""
    task: str = "chain"
    """Task or task mixture trained on (e.g. "tool-use" draws red or blue per episode)."""
    step_budget: int | None = None
    """Task horizon T per episode (None: the env's default)."""
    kwargs: dict[str, int | float | str | bool] = field(default_factory=dict)
    """Extra keyword arguments of the env constructor (e.g. num_locks for "synthetic")."""


@dataclass(frozen=True)
class OptimConfig:
    """Model fitting (the inner loop of Algorithm 1)."""

    batch_size: int = 64
    """B: windows per update."""
    overshoot: int = 6
    """H: length of each training window (overshooting length)."""
    updates_per_iter: int = 50
    """K: gradient updates per iteration."""
    lr: float = 1e-3
    """Adam learning rate."""
    grad_clip: float = 100.0
    """Gradient norm clip."""
    param_goal_weight: float = 0.0
    """Extra weight w of the goal-reaching steps in the f_theta loss (beyond the paper; 0 =
    every afforded executed step alike): a step after which some task's goal skill became
    afforded weighs 1 + w (``daf.training.overshooting.goal_reaching_steps``). Needs
    ``model.param_bins`` and ``loop.goal_labels="every-step"``."""
    reconstruction_weight: float = 0.0
    """Weight of the observation reconstruction term, g(z_t) against the observed state o_t
    at every step of the rollout (beyond the paper; 0 = off; DAF only, needs
    ``model.obs_decoder``; see ``daf.training.overshooting``)."""
    augment_shift: int = 0
    """Random-shift augmentation of image observations in training (beyond the paper; 0 =
    off): every frame a minibatch reads is moved by up to this many pixels along each axis,
    the edges repeated (``daf.training.augment``); image envs only."""


@dataclass(frozen=True)
class LoopConfig:
    """Experience collection, evaluation and checkpoints."""

    seed_episodes: int = 50
    """Random-skill episodes that seed the replay buffer D."""
    rollouts_per_iter: int = 10
    """R: planner episodes collected per iteration."""
    total_episodes: int = 1000
    """Stop after this many env episodes (seed episodes included)."""
    explore_epsilon: float = 0.1
    """Per-step probability of an exploratory step instead of the planner's choice."""
    unsure_below: float = 0.0
    """Unsure exploration (beyond the paper; 0 = off): a step whose chosen plan is predicted
    to reach the goal with probability below this is, with probability ``unsure_epsilon``,
    taken by the explorer instead, so states the model sees no way out of (blue still in its
    pipe with red on the target) are explored where the planner's choice is arbitrary."""
    unsure_epsilon: float = 0.5
    """Probability of exploring at an unsure step (``unsure_below``)."""
    unsure_explorer: str = ""
    """Who takes the unsure steps: "" (the same as ``explorer``), "affordance" or
    "feasible-walk"; the epsilon steps stay with ``explorer``."""
    explorer: str = "affordance"
    """Exploratory step: "affordance" (a random skill, its parameters picked by f_A, see
    ``explore_params``) or "feasible-walk" (random skills checked with the env's
    feasibility checker, the first feasible one executed)."""
    explore_params: str = "best"
    """How the "affordance" explorer picks theta among its 16 uniform draws: "best" (the
    one f_A likes best) or "afforded" (beyond the paper: a uniformly random one of those
    f_A predicts afforded, f_A >= 0.5; :class:`~daf.planning.explore.AffordanceExplorer`)."""
    seed_policy: str = "random"
    """Seed episodes: "random" (uniformly random skills) or "feasible-walk"."""
    walk_tries: int = 30
    """Proposals a feasible-walk step may check before executing the last one anyway."""
    chain_prob: float = 0.0
    """Stepping-stone exploration (beyond the paper; 0 = off): the probability that a
    training episode whose own task the model cannot yet plan for first plans to the goals
    of the other training tasks it can reach (:class:`~daf.planning.explore.SteppingStones`;
    a task counts as plannable where its best plan is predicted to complete with probability
    at least :data:`~daf.planning.explore.CHAIN_BELOW`). Needs a task mixture."""
    lead_prob: float = 0.0
    """Stepping stones in front of plannable tasks too (beyond the paper; 0 = off): the
    probability that a training episode whose own task the model can plan for first plans
    to the other reachable tasks' goals, so shared skills are also learned from the states
    those tasks leave behind (blue after red, on the way to stack). Needs a task mixture."""
    affordance_probes: int = 0
    """Affordance probes (beyond the paper; 0 = off, Algorithm 1's data): at every state a
    training episode records, this many (skill, theta) drawn uniformly from the library's
    non-goal skills and their parameter boxes are put to the env's feasibility checker
    (``env.is_feasible``: preconditions, workspace, collisions, motion plan, decided before
    execution; no env step, the world unchanged) and kept as side labels of that row, which
    overshooting trains f_A on at the row's rolled-out latent. So the latent f_trans
    imagines after a grasp of the hook that closes on nothing is told that poke is not
    afforded there, although the planner never attempts it (see ``daf.training.collector``).
    DAF only."""
    archive_prob: float = 0.0
    """Archive starts (beyond the paper, domain cells; 0 = off): the probability that a
    training episode first returns to a rarely visited cell of the env's
    ``exploration_cell`` by replaying the shortest feasible path that reached it, then
    explores from there (Go-Explore's "return, then explore";
    :mod:`daf.training.archive`). Evaluation never uses it."""
    goal_labels: str = "own"
    """Goal skills labelled at the end of each training episode: "own" (the episode's goal
    after a success, the goal step) or "all" (beyond the paper: every goal skill of the
    library, after every episode, each labelled by the env's feasibility checker, so f_A
    learns that one task's goal state is not another's; DAF only) or "every-step" (beyond
    the paper: "all", and every row also carries whether each task's goal skill is afforded
    at its observation, so f_A is trained on goal skills at every rollout position; DAF
    only, see ``daf.training.collector``)."""
    eval_every: int = 100
    """E: evaluate every E collected episodes (0: only at the end)."""
    eval_episodes: int = 20
    """Held-out evaluation episodes per task."""
    eval_seed: int = VALIDATION.first
    """First seed of the fixed held-out evaluation episodes: the validation seeds
    (``daf.training.seeds``); training episodes draw their seeds below it, and it may not
    reach the test seeds (``eval_seed + eval_episodes <= 3_000_000``)."""
    eval_num_samples: int | None = None
    """Beyond the paper: N, the plans per decision of the greedy planner at evaluation
    (None: ``planner.num_samples``, the collection's N). More plans at evaluation alone
    leave training and its data as they are; ``daf eval`` plans with it too."""
    checkpoint_every: int = 200
    """Write a checkpoint every this many episodes (and always at the end)."""
    buffer_capacity: int = 1_000_000
    """Replay buffer capacity in steps (oldest episodes are evicted first)."""
    torch_threads: int = 1
    """torch intra-op threads while training (small models run best on one; more threads
    on a busy machine can stall in spin-waits)."""


@dataclass(frozen=True)
class RunConfig:
    """Everything that determines a training run."""

    env: EnvConfig = field(default_factory=EnvConfig)
    model: ModelConfig = field(default_factory=ModelConfig)
    optim: OptimConfig = field(default_factory=OptimConfig)
    planner: PlannerConfig = field(default_factory=PlannerConfig)
    loop: LoopConfig = field(default_factory=LoopConfig)
    seed: int = 0
    """Seed of every random number generator of the run."""
    init_from: str | None = None
    """Fine-tuning: a model file (``checkpoints/model_*.pt``, ``latest.pt`` or a shipped
    policy) or a run folder (its latest model snapshot) whose weights initialise the model
    before the seed episodes; the library, observation shape and model config must match.
    The optimizer, replay buffer and counters start fresh."""
    init_fresh: tuple[str, ...] = ()
    """Fine-tuning, beyond the paper: parts of the model left at their fresh initialisation
    instead of taken from ``init_from`` (any of :data:`MODEL_PARTS`; without ``init_from``
    every part is fresh anyway). ``("proposal",)`` drops the source task's f_pi, whose skill
    choices otherwise lead the new task's exploration back to the source's skeleton."""
    method: Literal["daf", "gc-planet"] = "daf"
    """What is learned and planned with: "daf" (f_A trained on affordance labels, plans
    scored by predicted completion probability) or "gc-planet" (the paper's baseline: a
    task-conditioned reward head trained on the sparse reward, plans scored by predicted
    return; needs ``model.reward_head`` and an explorer that does not use f_A)."""


METHODS = ("daf", "gc-planet")
MODEL_PARTS = ("encoder", "dynamics", "affordance", "proposal", "reward", "decoder",
               "param_proposal")
"""The model's parts by name (f_enc, f_trans, f_A, f_pi, GC-PlaNet's reward head, the
observation decoder, f_theta): what ``RunConfig.init_fresh`` may name."""


MAX_PROBES = 64
"""Most affordance probes per recorded state (``loop.affordance_probes``)."""
SEED_LIMIT = 2**32
"""Seeds (run, env and evaluation seeds) lie in [0, SEED_LIMIT), what numpy and Gymnasium take."""


REMOVED_IN = "46cf119"
"""The last commit whose configuration has the fields of :data:`REMOVED_FIELDS`."""
REMOVED_FIELDS: dict[str, object] = {
    "model.param_octaves": 0,
    "model.task_proposal": False,
    "model.ensemble_size": 1,
    "model.ensemble_combine": "mean",
    "model.dropout": 0.0,
    "model.obs_norm": False,
    "model.keypoint_presence": False,
    "model.keypoint_temperature": 1.0,
    "optim.weight_decay": 0.0,
    "optim.consistency_weight": 0.0,
    "optim.distill_weight": 0.0,
    "optim.ema_decay": 0.0,
    "optim.proposal_weight": 1.0,
    "planner.goal_skills_inside": True,
    "planner.first_step_gain": 0.0,
    "planner.refine_iters": 0,
    "planner.refine_elites": 20,
    "planner.refine_std": 0.1,
    "planner.selection": "best",
    "planner.selection_min_ratio": 0.5,
    "planner.precision": "float32",
    "planner.compile": False,
    "planner.history_steps": 0,
    "loop.probe_follow_ups": False,
    "loop.scripted_start": "",
    "loop.scripted_start_tasks": (),
    "loop.scripted_start_prob": 0.0,
    "loop.archive_progress": 0.0,
    "loop.chain_below": 0.2,
}
"""Fields of older configs (``config.json``, checkpoints) that were removed, each with the
value at which it did nothing: :func:`config_from_dict` drops a removed field that holds that
value and refuses any other (the feature is gone; docs/results.md, "Removed knobs")."""


def _drop_removed(section: str, values: Mapping[str, Any]) -> dict[str, Any]:
    """``values`` of config section ``section`` without its removed fields, each checked to
    hold its no-op value (:data:`REMOVED_FIELDS`)."""
    kept = {}
    for name, value in values.items():
        key = f"{section}.{name}"
        if key not in REMOVED_FIELDS:
            kept[name] = value
            continue
        off = REMOVED_FIELDS[key]
        as_read = tuple(value) if isinstance(value, list) else value  # JSON has no tuples
        if as_read != off or isinstance(value, bool) != isinstance(off, bool):
            raise ConfigError(f"{key}={value!r}: this field was removed (the last commit that "
                              f"has it is {REMOVED_IN}); only its no-op value {off!r} loads")
    return kept


def config_differences(a: RunConfig, b: RunConfig) -> list[str]:
    """The dotted names of the fields whose values differ between ``a`` and ``b``
    (``loop.total_episodes``), in field order."""
    def flat(d: Mapping[str, Any], prefix: str = "") -> dict[str, Any]:
        out: dict[str, Any] = {}
        for key, value in d.items():
            if isinstance(value, Mapping) and key in SECTIONS and not prefix:
                out.update(flat(value, f"{key}."))
            else:
                out[prefix + key] = value
        return out

    fa, fb = flat(config_to_dict(a)), flat(config_to_dict(b))
    return [k for k in dict.fromkeys([*fa, *fb]) if fa.get(k) != fb.get(k)]


SECTIONS = ("env", "model", "optim", "planner", "loop")


def config_to_dict(cfg: RunConfig) -> dict[str, Any]:
    return dataclasses.asdict(cfg)


def eval_planner_config(cfg: RunConfig) -> PlannerConfig:
    """The planner config of the run's greedy evaluation: ``cfg.planner`` with
    ``loop.eval_num_samples`` plans per decision where that is set."""
    n = cfg.loop.eval_num_samples
    return cfg.planner if n is None else replace(cfg.planner, num_samples=n)


def config_from_dict(d: Mapping[str, Any]) -> RunConfig:
    """Inverse of :func:`config_to_dict`; raises :class:`ConfigError` on unknown fields.
    Removed fields (:data:`REMOVED_FIELDS`) are dropped where they hold their no-op value
    and refused otherwise, so the configs of older runs load."""
    sections = {"env": EnvConfig, "model": ModelConfig, "optim": OptimConfig,
                "planner": PlannerConfig, "loop": LoopConfig}
    kwargs: dict[str, Any] = {}
    for key, value in d.items():
        if key == "seed":
            kwargs[key] = int(value)
        elif key == "method":
            kwargs[key] = str(value)
        elif key == "init_from":
            kwargs[key] = None if value is None else str(value)
        elif key == "init_fresh":
            kwargs[key] = tuple(str(v) for v in value)
        elif key in sections:
            cls = sections[key]
            value = _drop_removed(key, value)
            allowed = {f.name for f in dataclasses.fields(cls)}
            unknown = set(value) - allowed
            if unknown:
                raise ConfigError(f"unknown {key} fields {sorted(unknown)}; "
                                  f"allowed: {', '.join(sorted(allowed))}")
            # JSON has no tuples: tuple fields come back as lists
            kwargs[key] = cls(**{k: tuple(v) if isinstance(v, list) else v
                                 for k, v in value.items()})
        else:
            top = [*sections, "seed", "init_from", "init_fresh", "method"]
            raise ConfigError(f"unknown config section {key!r}; allowed: {', '.join(top)}")
    return RunConfig(**kwargs)
