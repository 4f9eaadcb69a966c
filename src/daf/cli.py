"""The ``daf`` command: ``daf rollout``, ``daf demo``, ``daf train``, ``daf eval``, ...

Each subcommand is a frozen dataclass read by tyro; its field docstrings are its ``--help``.
This module is the one place that wires envs, agents, models and the training loop together.
"""

from __future__ import annotations

import json
import sys
from collections.abc import Callable, Sequence
from dataclasses import dataclass, field
from pathlib import Path
from typing import Any, Literal

import tyro

from daf.errors import DafError, run_reporting
from daf.runtime import tune_malloc_from_env
from daf.training.config import RunConfig

AgentName = Literal["oracle", "plan-skeleton", "random"]


@dataclass(frozen=True)
class Rollout:
    """Run a scripted agent (oracle, plan skeleton, random skills) for seeded episodes."""

    env: str = "tool-use"
    """Env domain (tool-use, kitchen, synthetic)."""
    task: str | None = None
    """Task or task mixture; default: the env's default (tool-use: red or blue per episode)."""
    agent: AgentName = "oracle"
    """oracle: privileged ground-truth skeleton search; plan-skeleton: the paper's open-loop
    baseline (true skeleton, random parameters); random: uniformly random skills."""
    episodes: int = 10
    seed: int = 0
    """Episode i uses seed + i."""
    json: bool = False
    """Print one JSON object with the summary instead of a table."""
    video: Path | None = None
    """Write the first episode as MP4 or GIF to this path."""
    episodes_json: bool = False
    """Include per-episode results in the JSON."""


class RandomAgent:
    """Uniformly random skill choice and parameters (the seeding policy of Algorithm 1)."""

    name = "random"

    def __init__(self, seed: int) -> None:
        import numpy as np

        self.rng = np.random.default_rng(seed)
        self.n, self.d = 1, 1

    def reset(self, env: Any, obs: dict[str, Any], info: dict[str, Any]) -> None:
        self.n, self.d = env.library.num_skills, env.library.max_params

    def act(self, obs: dict[str, Any], info: dict[str, Any]) -> dict[str, Any]:
        import numpy as np

        return {"skill": int(self.rng.integers(self.n)),
                "params": self.rng.uniform(-1, 1, self.d).astype(np.float32)}


def make_agent(name: str, env: Any, env_name: str, seed: int) -> Any:
    if name == "random":
        return RandomAgent(seed)
    if name == "oracle":
        from daf.agents import make_oracle

        try:
            return make_oracle(env_name, seed)
        except KeyError as err:
            raise DafError(str(err.args[0])) from None
    skeletons = getattr(env, "skeletons", None)
    if not skeletons:
        raise DafError(f"the {env_name} env publishes no ground-truth skeletons, so it has no "
                       "plan-skeleton baseline; use --agent random")
    from daf.agents.plan_skeleton import PlanSkeletonAgent

    return PlanSkeletonAgent(skeletons, seed=seed)


def check_threads(threads: int | None) -> None:
    """``--threads``: unset, or a whole number of at least 1."""
    if threads is not None and (isinstance(threads, bool) or threads < 1):
        raise DafError(f"--threads must be at least 1, got {threads}")


def check_seeds(first: int, episodes: int) -> None:
    """Episodes use env seeds first .. first + episodes - 1, which must lie in [0, 2^32)."""
    from daf.training.config import SEED_LIMIT

    if not 0 <= first or first + episodes > SEED_LIMIT:
        raise DafError(f"--seed must be an int in [0, 2^32 - episodes], got {first}")


def run_rollout(cmd: Rollout) -> int:
    import daf
    from daf.rollout import run_episodes

    if cmd.episodes < 1:
        raise DafError(f"--episodes must be at least 1, got {cmd.episodes}")
    check_seeds(cmd.seed, cmd.episodes)
    kwargs: dict[str, Any] = {}
    if cmd.task is not None:
        kwargs["task"] = cmd.task
    env = daf.make(cmd.env, **kwargs)
    agent = make_agent(cmd.agent, env, cmd.env, cmd.seed)
    bar = _progress(cmd.episodes, f"{cmd.agent} on {cmd.env}")
    try:
        summary = run_episodes(env, agent, cmd.episodes, cmd.seed, video=cmd.video,
                               progress=lambda r: bar.update(1))
    finally:
        bar.close()
        env.close()
    out = summary.to_json(with_episodes=cmd.episodes_json)
    out.update(env=cmd.env, task=cmd.task or env.task_name, agent=cmd.agent, seed=cmd.seed)
    if cmd.video is not None:
        out["video"] = str(cmd.video)
    if cmd.json:
        print(json.dumps(out))
    else:
        for key in ("agent", "env", "task", "episodes", "success_rate", "success_by_task",
                    "mean_steps", "feasible_fraction", "median_episode_seconds", "video"):
            if key in out:
                print(f"{key:>24}: {out[key]}")
    return 0


@dataclass(frozen=True)
class Train:
    """Train DAF (Algorithm 1) from a named configuration (``daf configs`` lists them); every
    field can be overridden, e.g. ``daf train stack --config.loop.total-episodes 500``."""

    name: tyro.conf.Positional[str] = "tool-use"
    """Named configuration (tool-use, stack, kitchen-pixels, ...; ``daf configs``)."""
    preset: str | None = None
    """Alias of the positional name (the earlier spelling)."""
    out: Path | None = None
    """Run folder (logs, checkpoints); default: runs/<name>-seed<seed>."""
    resume: Path | None = None
    """Continue the run in this folder from its latest checkpoint (other flags but
    --threads ignored)."""
    threads: int | None = None
    """torch threads for this invocation, started or resumed (default: the run's
    loop.torch_threads); the run's config keeps its own."""
    config: RunConfig = field(default_factory=RunConfig)
    """The run configuration (defaults: the named configuration's)."""


def run_train(cmd: Train) -> int:
    from daf.training import resume, train

    check_threads(cmd.threads)
    if cmd.resume is not None:
        summary = resume(cmd.resume, threads=cmd.threads)
    else:
        out = cmd.out or Path("runs") / f"{cmd.name}-seed{cmd.config.seed}"
        summary = train(cmd.config, out, threads=cmd.threads)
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
    """Evaluate a trained model (greedy MPC, no exploration) on held-out seeds, per task."""

    checkpoint: Path
    """A checkpoint (runs/NAME/checkpoints/latest.pt) or a model file (model_*.pt)."""
    episodes: int = 20
    """Episodes per task."""
    seed: int = 1_000_000
    """Episode j of every task uses seed + j."""
    tasks: tuple[str, ...] = ()
    """Evaluate only these of the run's tasks (default: all of them)."""
    json: bool = False
    num_samples: int | None = None
    """Override the run's planner N (a planner ablation on the same model; default: the
    run's evaluation N, ``loop.eval_num_samples`` where set)."""
    refine_iters: int | None = None
    """Override the run's rounds of parameter refinement (DAF only; 0 = random shooting)."""
    precision: str | None = None
    """Override the planner's arithmetic: float32 or bfloat16."""
    length_penalty: float | None = None
    """Override the planner's per-step length penalty on log C (>= 0; DAF only)."""
    first_step_gain: float | None = None
    """Override the planner's necessary-first-step filter (in [0, 1], 0 = off; DAF only)."""
    selection: str | None = None
    """Override which plan MPC executes: best (the paper) or medoid (DAF only)."""
    goal_skills_inside: bool | None = None
    """Override whether goal skills may be sampled before a plan's end (the paper: yes)."""
    param_proposal: float | None = None
    """Override the share of plan steps whose theta is drawn from the learned f_theta (in
    [0, 1]; DAF models with ``model.param_bins`` > 0 only; 0 = uniform, the paper)."""
    history_steps: int | None = None
    """Override how many of the episode's last executed skills MPC plans through (>= 0;
    0 = the paper, plan from the current observation; DAF only)."""
    ensemble_combine: str | None = None
    """Override how an ensemble checkpoint combines its members' f_A per step: mean (their
    geometric mean) or min (the least of them); ensemble checkpoints only."""
    compile: bool = False
    """Compile the planner's network calls (torch.compile; a C++ compiler is needed, the
    first decision takes 10-40 s)."""
    threads: int | None = None
    """torch threads for the planner (default: torch's own, one per core). Give 1 when
    several evaluations or training runs share the machine, as ``daf train`` does
    (``loop.torch_threads``): threads that outnumber the cores wait on each other."""


def run_eval(cmd: Eval) -> int:
    from daf.training import evaluate_checkpoint

    if cmd.episodes < 1:
        raise DafError(f"--episodes must be at least 1, got {cmd.episodes}")
    check_threads(cmd.threads)
    if cmd.threads is not None:
        import torch

        torch.set_num_threads(cmd.threads)
    check_seeds(cmd.seed, cmd.episodes)
    overrides = {k: v for k, v in (("num_samples", cmd.num_samples),
                                   ("refine_iters", cmd.refine_iters),
                                   ("precision", cmd.precision),
                                   ("length_penalty", cmd.length_penalty),
                                   ("first_step_gain", cmd.first_step_gain),
                                   ("selection", cmd.selection),
                                   ("goal_skills_inside", cmd.goal_skills_inside),
                                   ("param_proposal", cmd.param_proposal),
                                   ("history_steps", cmd.history_steps))
                 if v is not None}
    if cmd.compile:
        overrides["compile"] = True
    result = evaluate_checkpoint(cmd.checkpoint, episodes=cmd.episodes, seed=cmd.seed,
                                 planner_overrides=overrides, tasks=cmd.tasks or None,
                                 ensemble_combine=cmd.ensemble_combine)
    out = {"checkpoint": str(cmd.checkpoint), **result.to_dict(), "planner_overrides": overrides}
    if cmd.ensemble_combine is not None:
        out["ensemble_combine"] = cmd.ensemble_combine
    if cmd.json:
        print(json.dumps(out))
    else:
        for task, s in result.success.items():
            print(f"{task:>12}: {s:.2f}")
        print(f"{'mean':>12}: {result.mean:.2f}  ({cmd.episodes} episodes per task)")
    return 0


DEMO_CHECKPOINT = "tool_use_demo.pt"


@dataclass(frozen=True)
class Demo:
    """A trained DAF agent plans in Tool-Use: prints each skill it tries and writes a video."""

    checkpoint: Path | None = None
    """Model to plan with; default: the small Tool-Use model that ships with daf."""
    task: str = "tool-use"
    """red, blue, or tool-use (red or blue drawn per episode)."""
    episodes: int = 2
    seed: int = 0
    """Episode j uses env seed seed + j. The shipped model (the tool-use experiment's DAF,
    seed 0, at 1000 episodes) solves red in 40 and blue in 36 of 40 held-out episodes
    (``daf eval --checkpoint src/daf/assets/tool_use_demo.pt --episodes 40``), so some
    episodes fail; with the default both episodes (blue, in the video, then red) are solved."""
    video: Path | None = Path("daf-demo.mp4")
    """Video of the first episode (.mp4 or .gif); --video None to skip."""


class _Narrated:
    """Wraps an agent and remembers the skill names it chose this episode."""

    name = "daf"

    def __init__(self, agent: Any, names: tuple[str, ...]) -> None:
        self.agent, self.names = agent, names
        self.log: list[str] = []

    def reset(self, env: Any, obs: Any, info: Any) -> None:
        self.log = []
        self.agent.reset(env, obs, info)

    def act(self, obs: Any, info: Any) -> Any:
        action = self.agent.act(obs, info)
        self.log.append(self.names[action["skill"]])
        return action


def packaged_checkpoint() -> Path:
    from importlib.resources import files

    return Path(str(files("daf") / "assets" / DEMO_CHECKPOINT))


def run_demo(cmd: Demo) -> int:
    import daf
    from daf.agents.daf_agent import DAFAgent
    from daf.rollout import check_video_path, run_episode, write_video

    ckpt = cmd.checkpoint or packaged_checkpoint()
    if cmd.video is not None:
        check_video_path(cmd.video)
    if cmd.episodes < 1:
        raise DafError(f"--episodes must be at least 1, got {cmd.episodes}")
    check_seeds(cmd.seed, cmd.episodes)
    agent = DAFAgent(ckpt, seed=cmd.seed)
    env = daf.make(agent.config.env.domain, task=cmd.task, **agent.config.env.kwargs)
    narrated = _Narrated(agent, env.library.names)
    frames: list[Any] = []
    successes = 0
    env_any: Any = env
    try:
        for ep in range(cmd.episodes):
            if cmd.video is not None and ep == 0:
                env_any.frame_sink, env_any.frame_every = frames.append, 16
            res = run_episode(env, narrated, cmd.seed + ep)
            env_any.frame_sink = None
            successes += res.success
            print(f"episode {ep} (seed {cmd.seed + ep}, task {res.task}): "
                  f"{'success' if res.success else 'no success'} in {res.steps} steps: "
                  f"{' -> '.join(narrated.log)} ({res.seconds:.1f} s)")
        if cmd.video is not None:
            write_video(cmd.video, frames or [env.render()])
            print(f"video: {cmd.video}")
    finally:
        env.close()
    print(f"success {successes}/{cmd.episodes} with {ckpt.name} "
          f"(trained on {agent.config.env.task}, {agent.episodes} episodes)")
    return 0


@dataclass(frozen=True)
class Experiment:
    """Run (or resume) a preset sweep of methods x seeds in worker processes; write
    results/<name>/summary.json and the runs' logs."""

    name: tyro.conf.Positional[str]
    """Experiment name (tool-use, stack, kitchen-pixels, ...; an unknown name lists all)."""
    workers: int = 2
    """Runs trained at once (one process each)."""
    methods: tuple[str, ...] = ()
    """Subset of the experiment's methods (default: all)."""
    seeds: tuple[int, ...] = ()
    """Subset of seeds (default: the experiment's)."""
    episodes: int | None = None
    """Override the episode budget of every run (a resumed run stops there too, if it was
    started with a larger one)."""
    runs: Path = Path("runs")
    """Where run folders (checkpoints) go."""
    results: Path = Path("results")
    """Where summaries, logs and figures go."""
    threads: int | None = None
    """torch threads per worker, for started and resumed runs alike (default: each run's
    loop.torch_threads, 1). Keep workers x threads at most the cores."""


def run_experiment_cmd(cmd: Experiment) -> int:
    from daf.experiments.figures import plot_experiment
    from daf.experiments.sweeps import get_experiment, run_experiment

    exp = get_experiment(cmd.name)
    run_experiment(exp, cmd.runs, cmd.results, cmd.workers, cmd.methods or None,
                   cmd.seeds or None, cmd.episodes, cmd.threads)
    print(f"summary: {cmd.results / exp.name / 'summary.json'}")
    for path in plot_experiment(cmd.results / exp.name):
        print(f"figure: {path}")
    return 0


@dataclass(frozen=True)
class Plot:
    """Draw an experiment's figures from its committed logs (results/<name>/)."""

    name: tyro.conf.Positional[str]
    results: Path = Path("results")
    recompute: bool = False
    """Re-run the snapshots for the heatmaps and the calibration diagram even where the data
    cached beside them (plan_scores.npz, calibration.json) matches the snapshot files."""
    methods: tuple[str, ...] = ()
    """Draw only the learning curves of these methods (for example ``daf daf-no-rnn
    gc-planet``, the paper's Fig. 3), to ``learning_curves_<methods>.png``; the other
    figures are left as they are."""


def run_plot(cmd: Plot) -> int:
    from daf.experiments.figures import learning_curves, plot_experiment

    folder = cmd.results / cmd.name
    if not (folder / "logs").is_dir():
        raise DafError(f"no logs at {folder / 'logs'}; run `daf experiment {cmd.name}` first")
    if cmd.methods:
        from daf.experiments.sweeps import write_summary

        write_summary(folder)
        print(learning_curves(folder, methods=cmd.methods))
        return 0
    for path in plot_experiment(folder, recompute=cmd.recompute):
        print(path)
    return 0


def _progress(total: int, desc: str) -> Any:
    from tqdm import tqdm

    return tqdm(total=total, desc=desc, disable=None, file=sys.stderr, leave=False)


COMMANDS: dict[str, tuple[type, Callable[[Any], int]]] = {
    "demo": (Demo, run_demo),
    "rollout": (Rollout, run_rollout),
    "train": (Train, run_train),
    "configs": (Configs, run_configs),
    "eval": (Eval, run_eval),
    "experiment": (Experiment, run_experiment_cmd),
    "plot": (Plot, run_plot),
}


def _config_name(args: list[str]) -> tuple[str, list[str]]:
    """The configuration named on a ``daf train`` line (positional or ``--preset``), and the
    arguments with ``--preset X`` turned into the positional name."""
    rest: list[str] = []
    chosen: str | None = None
    i = 0
    while i < len(args):
        a = args[i]
        if a == "--preset" and i + 1 < len(args):
            chosen, i = args[i + 1], i + 2
            continue
        if a.startswith("--preset="):
            chosen = a.split("=", 1)[1]
        else:
            rest.append(a)
        i += 1
    if chosen is not None:
        return chosen, [chosen, *rest]
    if rest and not rest[0].startswith("-"):
        return rest[0], rest
    return "tool-use", rest


def _parse(name: str, cls: type, args: list[str]) -> Any:
    if cls is not Train:
        return tyro.cli(cls, args=args, prog=f"daf {name}")
    from daf.configs import get_config

    chosen, args = _config_name(args)
    for _ in range(2):  # a name after other flags: parse again with its defaults
        cmd = tyro.cli(Train, args=args, prog=f"daf {name}",
                       default=Train(name=chosen, config=get_config(chosen)))
        if cmd.name == chosen:
            return cmd
        chosen = cmd.name
    raise DafError(f"could not settle the configuration name {chosen!r}")


def _usage() -> str:
    """``daf --help``: every subcommand with the first line of its docstring."""
    width = max(len(n) for n in COMMANDS)
    lines = ["usage: daf COMMAND [--help] ...", "", "commands:"]
    for n, (cls, _) in COMMANDS.items():
        first = (cls.__doc__ or "").strip().splitlines()[0]
        lines.append(f"  {n:<{width}}  {first}")
    return "\n".join(lines)


def main(argv: Sequence[str] | None = None) -> int:
    """Entry point of the ``daf`` console command."""
    args = list(sys.argv[1:] if argv is None else argv)
    commands = COMMANDS
    if not args or args[0] not in commands:
        if args and not args[0].startswith("-"):
            print(f"daf: error: unknown command {args[0]!r}; allowed: {', '.join(commands)}",
                  file=sys.stderr)
            return 2
        helping = bool(args) and args[0] in ("-h", "--help")
        print(_usage(), file=sys.stdout if helping else sys.stderr)
        return 0 if helping else 2
    name = args[0]
    cls, run = commands[name]

    def command() -> int:
        tune_malloc_from_env()
        return run(_parse(name, cls, args[1:]))

    return run_reporting(f"daf {name}", command)


if __name__ == "__main__":
    raise SystemExit(main())
