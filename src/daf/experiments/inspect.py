"""``daf inspect RUN_DIR``: what a run has learned and what its data holds, in numbers.

Reads the run folder only: ``eval.csv`` (validation success per task), ``train.csv``
(training success), and the replay buffer D of ``checkpoints/latest.pt``: per task how many
episodes reached the goal, how many rows are in a goal state (where step goal labels were
recorded), and each skill's feasible fraction among the attempts. Writes the report as
``inspect.json`` and a figure of the skills' feasible fractions beside the logs.
"""

from __future__ import annotations

import csv
import json
from dataclasses import dataclass, field
from pathlib import Path
from typing import Any

import numpy as np

from daf.errors import DafError


@dataclass(frozen=True)
class SkillStats:
    name: str
    attempts: int
    feasible: int

    @property
    def fraction(self) -> float:
        return self.feasible / self.attempts if self.attempts else 0.0


@dataclass(frozen=True)
class TaskStats:
    task: str
    episodes: int
    """Training episodes of this task held in the buffer."""
    reached: int
    """Of those, the episodes that reached the task's goal (its goal step was recorded)."""
    goal_rows: int | None
    """Rows whose observation is in the task's goal set (step goal labels), or None where
    the run did not record them."""


@dataclass(frozen=True)
class Report:
    run_dir: Path
    episodes: int
    """Collected episodes at the latest checkpoint."""
    validation: dict[str, float]
    """The last evaluation's success per task (``eval.csv``)."""
    best_validation: dict[str, tuple[float, int]]
    """Per task the best evaluation's success and the episodes it was at."""
    training: dict[str, float]
    """Mean training success over the last 100 episodes, per task (``train.csv``)."""
    tasks: list[TaskStats] = field(default_factory=list)
    skills: list[SkillStats] = field(default_factory=list)

    def to_dict(self) -> dict[str, Any]:
        return {
            "run_dir": str(self.run_dir), "episodes": self.episodes,
            "validation": self.validation,
            "best_validation": {t: {"success": s, "episodes": n}
                                for t, (s, n) in self.best_validation.items()},
            "training_last_100": self.training,
            "buffer": {t.task: {"episodes": t.episodes, "reached_goal": t.reached,
                                "goal_rows": t.goal_rows} for t in self.tasks},
            "skills": {s.name: {"attempts": s.attempts, "feasible": s.feasible,
                                "fraction": round(s.fraction, 4)} for s in self.skills},
        }


def _rows(path: Path) -> list[dict[str, str]]:
    if not path.is_file():
        return []
    with path.open() as f:
        return list(csv.DictReader(f))


def _success_columns(row: dict[str, str], prefix: str) -> dict[str, float]:
    return {k[len(prefix):]: float(v) for k, v in row.items()
            if k.startswith(prefix) and k != f"{prefix}mean" and v not in ("", None)}


def read_validation(run_dir: Path) -> tuple[dict[str, float], dict[str, tuple[float, int]]]:
    """The last evaluation per task, and the best one with its episode count."""
    rows = _rows(run_dir / "eval.csv")
    if not rows:
        return {}, {}
    best: dict[str, tuple[float, int]] = {}
    for row in rows:
        n = int(float(row["episodes"]))
        for task, s in _success_columns(row, "success/").items():
            if task not in best or s > best[task][0]:
                best[task] = (s, n)
    return _success_columns(rows[-1], "success/"), best


def read_training(run_dir: Path, window: int = 100) -> dict[str, float]:
    """Mean training success per task over the iterations of the last ``window`` episodes."""
    rows = _rows(run_dir / "train.csv")
    if not rows:
        return {}
    last = int(float(rows[-1]["episodes"]))
    recent = [r for r in rows if int(float(r["episodes"])) > last - window]
    per: dict[str, list[float]] = {}
    for row in recent:
        for task, s in _success_columns(row, "train_success/").items():
            per.setdefault(task, []).append(s)
    return {t: float(np.mean(v)) for t, v in per.items()}


def buffer_stats(buffer: dict[str, np.ndarray], library: Any) -> tuple[list[TaskStats],
                                                                        list[SkillStats]]:
    """Per task the episodes and goal-reaching episodes held in the replay buffer, and per
    skill its attempts and feasible ones (goal steps excluded from the skills)."""
    skills = buffer["skills"].astype(np.int64)
    feasible = buffer["feasible"] > 0.5
    episode = buffer["episode"].astype(np.int64)
    task = buffer["task"].astype(np.int64)
    goals = buffer.get("goals")
    has_goals = goals is not None and goals.ndim == 2 and goals.shape[1] == len(library.tasks)
    tasks = []
    for t, name in enumerate(library.tasks):
        mine = task == t
        episodes = np.unique(episode[mine])
        goal = library.goal_skill(name)
        reached = np.unique(episode[mine & (skills == goal) & feasible])
        goal_rows = int((goals[:, t] > 0.5).sum()) if has_goals else None  # type: ignore[index]
        tasks.append(TaskStats(name, len(episodes), len(reached), goal_rows))
    stats = []
    for k, spec in enumerate(library.skills):
        if spec.is_goal:
            continue
        mine = skills == k
        stats.append(SkillStats(spec.name, int(mine.sum()), int((mine & feasible).sum())))
    return tasks, stats


def inspect_run(run_dir: Path) -> Report:
    """The report of the run in ``run_dir``; a folder that is not a run is one line."""
    from daf.training.checkpoint import CHECKPOINT_DIR, LATEST, load_checkpoint

    if not (run_dir / "config.json").is_file():
        raise DafError(f"{run_dir} is not a daf run folder (no config.json); give a folder "
                       "written by daf train")
    validation, best = read_validation(run_dir)
    training = read_training(run_dir)
    latest = run_dir / CHECKPOINT_DIR / LATEST
    if not latest.is_file():
        return Report(run_dir, 0, validation, best, training)
    ckpt = load_checkpoint(latest)
    tasks, skills = buffer_stats(ckpt.buffer, ckpt.library)
    return Report(run_dir, int(ckpt.counters.get("episodes", 0)), validation, best, training,
                  tasks, skills)


def format_report(report: Report) -> str:
    """The report as a few lines of text."""
    lines = [f"run {report.run_dir}: {report.episodes} episodes collected"]
    for task in sorted(set(report.validation) | set(report.training)):
        best = report.best_validation.get(task)
        best_text = f" (best {best[0]:.2f} at {best[1]})" if best else ""
        val = report.validation.get(task)
        train = report.training.get(task)
        lines.append(f"  {task}: validation {'-' if val is None else f'{val:.2f}'}{best_text}; "
                     f"training, last 100 episodes, {'-' if train is None else f'{train:.2f}'}")
    if report.tasks:
        lines.append("  replay buffer, per task: episodes, reached the goal, rows in a goal "
                     "state")
        for t in report.tasks:
            rows = "not recorded" if t.goal_rows is None else str(t.goal_rows)
            lines.append(f"    {t.task}: {t.episodes}, {t.reached}, {rows}")
        lines.append("  skills, feasible / attempted:")
        for s in report.skills:
            lines.append(f"    {s.name}: {s.feasible} / {s.attempts} ({s.fraction:.2f})")
    return "\n".join(lines)


def write_figures(report: Report, out: Path) -> list[Path]:
    """The run's learning curves and a bar chart of the skills' feasible fractions."""
    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    from daf.experiments.derived import atomic_write

    out.mkdir(parents=True, exist_ok=True)
    paths = []
    if report.skills:
        fig, ax = plt.subplots(figsize=(7, 0.3 * len(report.skills) + 1.2))
        ax.barh([s.name for s in report.skills], [s.fraction for s in report.skills])
        ax.set_xlim(0, 1)
        ax.set_xlabel("feasible fraction of the attempts in the replay buffer")
        ax.invert_yaxis()
        fig.tight_layout()
        path = out / "inspect_skills.png"
        fig.savefig(path, dpi=100)
        plt.close(fig)
        paths.append(path)
    path = out / "inspect.json"
    atomic_write(path, json.dumps(report.to_dict(), indent=2) + "\n")
    paths.append(path)
    return paths
