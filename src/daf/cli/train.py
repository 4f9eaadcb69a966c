"""``daf train``, ``daf configs`` and ``daf eval``."""

from __future__ import annotations

import json
from dataclasses import dataclass, field
from pathlib import Path

import tyro

from daf.cli.common import check_split_seeds, check_threads, progress_bar
from daf.errors import DafError
from daf.training.config import RunConfig


@dataclass(frozen=True)
class Train:
    """Train DAF (Algorithm 1) from a named configuration, any field overridden.

    ``daf configs`` lists the names; e.g. ``daf train stack --config.loop.total-episodes 500
    --out runs/stack``."""

    name: tyro.conf.Positional[str] = "tool-use"
    """Named configuration (tool-use, stack, kitchen-pixels, ...; ``daf configs``)."""
    preset: str | None = None
    """Alias of the positional name (the earlier spelling)."""
    out: Path | None = None
    """Run folder (logs, checkpoints); default: runs/<name>-seed<seed>."""
    resume: Path | None = None
    """Continue the run in this folder from its latest checkpoint; of the other flags only
    --threads and a larger --config.loop.total-episodes (extending the run) apply."""
    threads: int | None = None
    """torch threads for this invocation, started or resumed (default: the run's
    loop.torch_threads); the run's config keeps its own."""
    env_kwargs: str | None = None
    """The env constructor's keyword arguments as a JSON object, replacing the
    configuration's env.kwargs (e.g. '{"num_blocks": 3}'). With --config.env.domain naming
    another env than the configuration's, its env.kwargs and env.step-budget (which belong
    to its own env) are dropped unless given."""
    config: RunConfig = field(default_factory=RunConfig)
    """The run configuration (defaults: the named configuration's)."""


def own_env(cmd: Train) -> RunConfig:
    """``cmd.config`` with the env section a run of another env needs: the named
    configuration's env kwargs and step budget dropped where --config.env.domain changed
    the env, ``--env-kwargs`` applied."""
    from dataclasses import replace

    from daf.configs import CONFIGS

    cfg = cmd.config
    env = cfg.env
    named = CONFIGS[cmd.name].config.env if cmd.name in CONFIGS else None
    if named is not None and env.domain != named.domain:
        env = replace(env, kwargs={} if env.kwargs == named.kwargs else env.kwargs,
                      step_budget=None if env.step_budget == named.step_budget
                      else env.step_budget)
    if cmd.env_kwargs is not None:
        try:
            kwargs = json.loads(cmd.env_kwargs)
        except json.JSONDecodeError as err:
            raise DafError(f"--env-kwargs must be a JSON object, got {cmd.env_kwargs!r} "
                           f"({err.msg})") from None
        if not isinstance(kwargs, dict):
            raise DafError(f"--env-kwargs must be a JSON object, got {cmd.env_kwargs!r}")
        env = replace(env, kwargs=kwargs)
    return replace(cfg, env=env)


def run_train(cmd: Train) -> int:
    from daf.training import resume, train

    check_threads(cmd.threads)
    if cmd.resume is not None:
        from daf.configs import get_config
        from daf.training.runs import resume_budget

        budget = resume_budget(cmd.config, get_config(cmd.name), cmd.out)
        summary = resume(cmd.resume, threads=cmd.threads, total_episodes=budget)
    else:
        out = cmd.out or Path("runs") / f"{cmd.name}-seed{cmd.config.seed}"
        summary = train(own_env(cmd), out, threads=cmd.threads)
    result = {"run_dir": str(summary.run_dir), "episodes": summary.episodes,
              "updates": summary.updates}
    if summary.last_eval is not None:
        result.update(summary.last_eval.to_dict())
    print(json.dumps(result))
    return 0


@dataclass(frozen=True)
class Configs:
    """List the named configurations, or print one's every field as JSON."""

    name: tyro.conf.Positional[str | None] = None
    """A configuration to print in full (default: list them all, one line each)."""
    json: bool = False
    """List as JSON: [{"name": ..., "kind": ..., "description": ...}, ...]."""


def run_configs(cmd: Configs) -> int:
    from daf.configs import CONFIGS, config_names, named_config
    from daf.training.config import config_to_dict

    if cmd.name is not None:
        print(json.dumps(config_to_dict(named_config(cmd.name).config), indent=2))
        return 0
    names = config_names()
    if cmd.json:
        print(json.dumps([{"name": n, "kind": CONFIGS[n].kind,
                           "description": CONFIGS[n].description} for n in names]))
        return 0
    width = max(len(n) for n in names)
    for n in names:
        print(f"{n:<{width}}  {CONFIGS[n].kind:<11}  {CONFIGS[n].description}")
    return 0


@dataclass(frozen=True)
class Eval:
    """Evaluate a trained model (greedy MPC, no exploration) on held-out seeds, per task.

    ``--split validation`` (the default) plays the seeds training evaluates on and variants
    are chosen on; ``--split test`` the test seeds, for the numbers of record only (``daf
    test-eval`` runs it for each run of an experiment and writes its test_summary.json)."""

    checkpoint: Path
    """A checkpoint (runs/NAME/checkpoints/latest.pt) or a model file (model_*.pt)."""
    episodes: int = 20
    """Episodes per task."""
    split: str = "validation"
    """Which held-out seeds (``daf.training.seeds``): validation (1_000_000..1_999_999) or
    test (3_000_000..3_999_999); episode j of every task uses the split's first seed + j."""
    seed: int | None = None
    """Another first seed within the validation seeds (episode j uses seed + j; default:
    their first, 1_000_000). Refused with --split test, whose seeds are fixed."""
    out: Path | None = None
    """Also write the JSON result, each episode's success included, to this file."""
    tasks: tuple[str, ...] = ()
    """Evaluate only these of the run's tasks (default: all of them)."""
    json: bool = False
    num_samples: int | None = None
    """Override the run's planner N (a planner ablation on the same model; default: the
    run's evaluation N, ``loop.eval_num_samples`` where set)."""
    length_penalty: float | None = None
    """Override the planner's per-step length penalty on log C (>= 0; DAF only)."""
    param_proposal: float | None = None
    """Override the share of plan steps whose theta is drawn from the learned f_theta (in
    [0, 1]; DAF models with ``model.param_bins`` > 0 only; 0 = uniform, the paper)."""
    threads: int = 1
    """torch threads for the planner: one by default, as ``daf train`` uses, so that several
    evaluations and training runs can share a machine (threads that outnumber the cores wait
    on each other); give more on an otherwise idle machine."""


def run_eval(cmd: Eval) -> int:
    from daf.training import evaluate_checkpoint

    if cmd.episodes < 1:
        raise DafError(f"--episodes must be at least 1, got {cmd.episodes}")
    check_threads(cmd.threads)
    import torch

    torch.set_num_threads(cmd.threads)
    first = check_split_seeds(cmd.split, cmd.seed, cmd.episodes)
    overrides = {k: v for k, v in (("num_samples", cmd.num_samples),
                                   ("length_penalty", cmd.length_penalty),
                                   ("param_proposal", cmd.param_proposal))
                 if v is not None}
    bar = progress_bar(None, f"daf eval ({cmd.split} seeds)")
    try:
        result = evaluate_checkpoint(cmd.checkpoint, episodes=cmd.episodes, seed=first,
                                     planner_overrides=overrides, tasks=cmd.tasks or None,
                                     progress=lambda episode: bar.update(1))
    finally:
        bar.close()
    out = {"checkpoint": str(cmd.checkpoint), "split": cmd.split,
           "seeds": [first, first + cmd.episodes - 1], **result.to_dict(),
           "model_episodes": result.model_episodes,
           "episode_success": {t: [int(x) for x in v]
                               for t, v in result.episode_success.items()},
           "planner_overrides": overrides}
    if cmd.out is not None:
        from daf.experiments.derived import atomic_write

        atomic_write(cmd.out, json.dumps(out) + "\n")
    if cmd.json:
        print(json.dumps(out))
    else:
        for task, s in result.success.items():
            print(f"{task:>12}: {s:.2f}")
        print(f"{'mean':>12}: {result.mean:.2f}  ({cmd.episodes} episodes per task, "
              f"{cmd.split} seeds {first}..{first + cmd.episodes - 1})")
    return 0
