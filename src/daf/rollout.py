"""Run an agent for a number of seeded episodes and summarise what happened."""

from __future__ import annotations

import time
from collections.abc import Callable
from dataclasses import asdict, dataclass, field
from pathlib import Path
from typing import Any

import numpy as np

from daf.agents.base import Agent
from daf.envs.base import SkillEnv
from daf.errors import DafError

VIDEO_SUFFIXES = (".mp4", ".gif")


def check_video_path(path: Path) -> None:
    if Path(path).suffix.lower() not in VIDEO_SUFFIXES:
        raise DafError(f"video path must end in .mp4 or .gif, got {Path(path).name!r}")


@dataclass
class EpisodeResult:
    seed: int
    task: str
    success: bool
    steps: int
    feasible_steps: int
    seconds: float


@dataclass
class RolloutSummary:
    episodes: int
    success_rate: float
    mean_steps: float
    feasible_fraction: float
    """Fraction of attempted skills that were feasible."""
    success_by_task: dict[str, float]
    median_episode_seconds: float
    results: list[EpisodeResult] = field(default_factory=list)

    def to_json(self, with_episodes: bool = False) -> dict[str, Any]:
        d = asdict(self)
        if not with_episodes:
            d.pop("results")
        return d


def run_episode(env: SkillEnv, agent: Agent, seed: int, task: str | None = None,
                on_step: Callable[[dict[str, Any], dict[str, Any]], object] | None = None,
                ) -> EpisodeResult:
    """One episode of ``agent`` from ``reset(seed=seed)``; ``on_step(action, info)`` is
    told of every step taken (``info["feasible"]``: whether the skill was afforded)."""
    t0 = time.perf_counter()
    obs, info = env.reset(seed=seed, options={"task": task} if task else None)
    agent.reset(env, obs, info)
    feasible = 0
    done = False
    while not done:
        action = agent.act(obs, info)
        obs, _, terminated, truncated, info = env.step(action)
        if on_step is not None:
            on_step(action, info)
        feasible += int(info["feasible"])
        done = terminated or truncated
    return EpisodeResult(seed, info["task"], bool(info["success"]), env.steps, feasible,
                         time.perf_counter() - t0)


def run_episodes(
    env: SkillEnv, agent: Agent, episodes: int, seed: int = 0, task: str | None = None,
    video: Path | None = None, progress: Callable[[EpisodeResult], None] | None = None,
) -> RolloutSummary:
    """Episodes with seeds ``seed .. seed + episodes - 1``; ``video`` records the first one."""
    if video is not None:
        check_video_path(video)
    results = []
    for i in range(episodes):
        frames: list[np.ndarray] = []
        if video is not None and i == 0:
            env_any: Any = env
            if not hasattr(env_any, "frame_sink"):
                raise DafError(f"{type(env).__name__} cannot record videos")
            env_any.frame_sink = frames.append
        try:
            res = run_episode(env, agent, seed + i, task)
        finally:
            if video is not None and i == 0:
                env_any.frame_sink = None
        if video is not None and i == 0:
            frames.append(env.render() if not frames else frames[-1])
            write_video(video, frames)
        results.append(res)
        if progress is not None:
            progress(res)
    return summarise(results)


def summarise(results: list[EpisodeResult]) -> RolloutSummary:
    n = len(results)
    tasks = sorted({r.task for r in results})
    steps = sum(r.steps for r in results)
    return RolloutSummary(
        episodes=n,
        success_rate=float(np.mean([r.success for r in results])) if n else 0.0,
        mean_steps=float(np.mean([r.steps for r in results])) if n else 0.0,
        feasible_fraction=sum(r.feasible_steps for r in results) / steps if steps else 0.0,
        success_by_task={t: float(np.mean([r.success for r in results if r.task == t]))
                         for t in tasks},
        median_episode_seconds=float(np.median([r.seconds for r in results])) if n else 0.0,
        results=results,
    )


def write_video(path: Path, frames: list[np.ndarray], fps: int = 20) -> None:
    """Write frames as MP4 (``.mp4``) or GIF (``.gif``)."""
    import imageio.v2 as imageio

    path = Path(path)
    check_video_path(path)
    suffix = path.suffix.lower()
    path.parent.mkdir(parents=True, exist_ok=True)
    stack: Any = list(frames)
    if suffix == ".gif":
        imageio.mimsave(path, stack, duration=1000 / fps, loop=0)
    else:
        imageio.mimsave(path, stack, fps=fps, macro_block_size=16)
