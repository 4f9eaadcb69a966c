"""``daf rollout`` (scripted agents) and ``daf demo`` (a trained agent planning)."""

from __future__ import annotations

import json
from dataclasses import dataclass, replace
from pathlib import Path
from typing import Any, Literal

from daf.cli.common import check_seeds, progress_bar
from daf.errors import DafError

AgentName = Literal["oracle", "plan-skeleton", "random"]


@dataclass(frozen=True)
class Rollout:
    """Run a scripted agent (oracle, plan skeleton, random skills) for seeded episodes."""

    env: str = "tool-use"
    """Env: a domain (tool-use, kitchen, synthetic), a Gymnasium id or package.module:Class."""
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
    from daf.baselines.plan_skeleton import PlanSkeletonAgent

    return PlanSkeletonAgent(skeletons, seed=seed)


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
    bar = progress_bar(cmd.episodes, f"{cmd.agent} on {cmd.env}")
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


DEMO_CHECKPOINT = "tool_use_demo.pt"


@dataclass(frozen=True)
class Demo:
    """A trained DAF agent plans in its run's env: prints each skill it tries, writes a video."""

    checkpoint: Path | None = None
    """Model to plan with; default: the small Tool-Use model that ships with daf."""
    task: str | None = None
    """A task of the checkpoint's env (default: the run's; the shipped model's: tool-use)."""
    episodes: int = 2
    seed: int = 0
    """Episode j uses env seed seed + j. The shipped model (the tool-use experiment's DAF,
    seed 0, at 1000 episodes) solves red in 40 and blue in 36 of 40 held-out episodes
    (``daf eval --checkpoint src/daf/assets/tool_use_demo.pt --episodes 40``), so some
    episodes fail; with the default both episodes (blue, in the video, then red) are solved."""
    video: Path | None = Path("daf-demo.mp4")
    """Video of the first episode (.mp4 or .gif); --video None to skip."""


class _Narrated:
    """Wraps an agent and remembers the skills it tried this episode, each marked
    infeasible where the env refused it."""

    name = "daf"

    def __init__(self, agent: Any, names: tuple[str, ...]) -> None:
        self.agent, self.names = agent, names
        self.log: list[str] = []
        self.frames: list[Any] | None = None  # a frame before each skill, if set

    def reset(self, env: Any, obs: Any, info: Any) -> None:
        self.log, self.env = [], env
        self.agent.reset(env, obs, info)

    def act(self, obs: Any, info: Any) -> Any:
        if self.frames is not None:
            self.frames.append(self.env.render())
        return self.agent.act(obs, info)

    def step_taken(self, action: Any, info: Any) -> None:
        """Log the skill with whether the env found it feasible (an infeasible attempt costs
        a step and changes nothing)."""
        mark = "" if info["feasible"] else " (infeasible)"
        self.log.append(f"{self.names[action['skill']]}{mark}")


def packaged_checkpoint() -> Path:
    from importlib.resources import files

    return Path(str(files("daf") / "assets" / DEMO_CHECKPOINT))


def run_demo(cmd: Demo) -> int:
    from daf.agents.daf_agent import DAFAgent
    from daf.rollout import check_video_path, run_episode, write_video
    from daf.training.envs import check_same_env, make_env

    ckpt = cmd.checkpoint or packaged_checkpoint()
    if cmd.video is not None:
        check_video_path(cmd.video)
    if cmd.episodes < 1:
        raise DafError(f"--episodes must be at least 1, got {cmd.episodes}")
    check_seeds(cmd.seed, cmd.episodes)
    agent = DAFAgent(ckpt, seed=cmd.seed)
    env_cfg = agent.config.env
    env = make_env(replace(env_cfg, task=cmd.task or env_cfg.task))
    narrated = _Narrated(agent, env.library.names)
    frames: list[Any] = []
    successes = 0
    env_any: Any = env
    try:
        check_same_env(f"checkpoint {ckpt}", agent.library, agent.obs_shape, env,
                       env_cfg.domain)
        for ep in range(cmd.episodes):
            if cmd.video is not None and ep == 0:
                narrated.frames = None if hasattr(env, "frame_sink") else frames  # 1 per skill
                env_any.frame_sink, env_any.frame_every = frames.append, 16
            res = run_episode(env, narrated, cmd.seed + ep, on_step=narrated.step_taken)
            if narrated.frames is not None:
                frames.append(env.render())  # the episode's last state
            narrated.frames = env_any.frame_sink = None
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
