"""The ``daf`` command: ``daf rollout``, ``daf demo``, ``daf train``, ``daf eval``, ...

Each subcommand is a frozen dataclass read by tyro; its field docstrings are its ``--help``.
This module is the one place that wires envs, agents, models and the training loop together.
"""

from __future__ import annotations

import json
import sys
from collections.abc import Callable, Sequence
from dataclasses import dataclass
from pathlib import Path
from typing import Any, Literal

import tyro

from daf.errors import DafError, is_user_error

AgentName = Literal["oracle", "plan-skeleton", "random"]


@dataclass(frozen=True)
class Rollout:
    """Run a scripted agent (oracle, plan skeleton, random skills) for seeded episodes."""

    env: str = "tool-use"
    """Env domain (tool-use, synthetic)."""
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


def make_agent(name: str, env_name: str, seed: int) -> Any:
    if name == "random":
        return RandomAgent(seed)
    if env_name != "tool-use":
        raise DafError(f"agent {name!r} exists for the tool-use env only; use --agent random")
    from daf.skills.tool_use import SKELETONS

    if name == "oracle":
        from daf.agents.oracle import ToolUseOracle

        return ToolUseOracle(seed=seed)
    from daf.agents.plan_skeleton import PlanSkeletonAgent

    return PlanSkeletonAgent(SKELETONS, seed=seed)


def run_rollout(cmd: Rollout) -> int:
    import daf
    from daf.rollout import run_episodes

    if cmd.episodes < 1:
        raise DafError(f"--episodes must be at least 1, got {cmd.episodes}")
    kwargs: dict[str, Any] = {}
    if cmd.task is not None:
        kwargs["task"] = cmd.task
    env = daf.make(cmd.env, **kwargs)
    agent = make_agent(cmd.agent, cmd.env, cmd.seed)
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


def _progress(total: int, desc: str) -> Any:
    from tqdm import tqdm

    return tqdm(total=total, desc=desc, disable=None, file=sys.stderr, leave=False)


COMMANDS: dict[str, tuple[type, Callable[[Any], int]]] = {
    "rollout": (Rollout, run_rollout),
}


def main(argv: Sequence[str] | None = None) -> int:
    """Entry point of the ``daf`` console command."""
    args = list(sys.argv[1:] if argv is None else argv)
    commands = COMMANDS
    if not args or args[0] not in commands:
        if args and not args[0].startswith("-"):
            print(f"daf: error: unknown command {args[0]!r}; allowed: {', '.join(commands)}",
                  file=sys.stderr)
            return 2
        print("usage: daf {" + ",".join(commands) + "} [--help]", file=sys.stderr)
        return 0 if args and args[0] in ("-h", "--help") else 2
    name = args[0]
    cls, run = commands[name]
    cmd: Any = tyro.cli(cls, args=args[1:], prog=f"daf {name}")
    try:
        return run(cmd)
    except KeyboardInterrupt:
        print("daf: interrupted", file=sys.stderr)
        return 130
    except Exception as exc:  # user errors become one line; anything else is a bug
        if is_user_error(exc):
            print(f"daf {name}: error: {exc}", file=sys.stderr)
            return 2
        raise


if __name__ == "__main__":
    raise SystemExit(main())
