"""Archive starts: return to rarely reached states, then explore (beyond the paper).

DAF learns a long task only once its goal has been reached in some training episode: until
then f_A has no positive label for the goal skill and every goal-directed plan scores
alike. In Kitchen get-coffee that never happened in 900 episodes (the coffee goal needs
six parameterised steps to land right in a row, about 3e-5 by chance), and in Tool-Use
stack blue was held after red in 0 to 28 of about 200 stack episodes per run. Random
exploration restarts from the env's start states every episode, so progress that an
earlier episode made by luck is not built on.

:class:`CellArchive` is the "return, then explore" idea of Go-Explore (Ecoffet et al.,
Nature 2021) fitted to the loop. Each state a training episode passes through is mapped to
a coarse *cell* by the env (:meth:`~daf.envs.base.SkillEnv.exploration_cell`: domain
knowledge, for example "red on the target, blue out of its pipe, nothing held"; an env
without cells cannot use archive starts); states where the episode's goal holds are left
out, since a return there would end the episode on arrival. The archive keeps, per (task,
cell), the shortest
sequence of feasible skills that reached it from a seeded reset, and how often the cell
was visited. With probability ``loop.archive_prob`` a training episode then starts by
resetting to an archived episode's seed and replaying its feasible skills (infeasible
attempts change nothing, so they are left out), and the loop's own policy continues from
there with the task horizon T ahead of it (the replayed steps are granted on top of the
budget, reset option ``extra_steps``; paths are kept only while shorter than T). Cells
are drawn with weight ``1 / sqrt(1 + visits)``, so rare cells are returned to most.

The replayed steps are real env steps of this episode and are recorded like any other
(rows, affordance labels): the data show the whole path from the start state,
which is what f_trans and f_A must learn to plan it. Motion planning is randomised (RRT),
so a replay may diverge: a replayed step that turns out infeasible ends the replay there.
Evaluation never uses the archive; what is reported is still success from the env's start
states. The archive is plain data (seeds, skills, parameters, counts), checkpointed with
the run, and its draws come from each episode's seed, so a resumed run continues exactly.
"""

from __future__ import annotations

from dataclasses import dataclass, field
from typing import Any

import numpy as np

_STREAM = 0xA2C4
"""Mixed into each episode's seed for the archive draw (independent of the env's)."""


@dataclass
class Cell:
    """How one (task, cell) was first reached most cheaply, and how often it was visited."""

    seed: int
    """The env seed of the episode that reached it."""
    reset_task: str
    """The ``task`` that episode's reset was asked for (a task or a mixture: resetting with
    the same seed and name gives the same task and world)."""
    actions: list[tuple[int, list[float]]]
    """The feasible skills (skill, params) that led there from the reset, in order."""
    visits: int = 0


@dataclass
class CellArchive:
    """The archive of :mod:`daf.training.archive` (see the module docstring)."""

    prob: float
    """Probability that a training episode starts from an archived cell."""
    cells: dict[str, Cell] = field(default_factory=dict)
    started: int = 0
    """Episodes started from the archive since :meth:`reset_counts`."""
    replays_cut: int = 0
    """Of those, the ones whose replay met an infeasible step and ended early."""

    def reset_counts(self) -> None:
        self.started = self.replays_cut = 0

    def stats(self) -> dict[str, float]:
        """What the archive did in the last collection, for the training log."""
        return {"archive_starts": self.started, "archive_cells": len(self.cells),
                "archive_replays_cut": self.replays_cut}

    @staticmethod
    def key(task: str, cell: tuple[int, ...]) -> str:
        return f"{task}:{','.join(str(int(c)) for c in cell)}"

    def observe(self, task: str, cell: tuple[int, ...], seed: int, reset_task: str,
                actions: list[tuple[int, list[float]]], horizon: int) -> bool:
        """Count a visit of ``cell`` in an episode of ``task``; keep ``actions`` as its path
        if the cell is new or the path is shorter (paths of ``horizon`` steps or more, which
        no episode of the task could extend to its goal, are not kept). Returns whether the
        cell was new."""
        k = self.key(task, cell)
        known = self.cells.get(k)
        keep = len(actions) < horizon
        if known is None:
            if not keep:
                return False
            self.cells[k] = Cell(seed, reset_task, [(s, list(p)) for s, p in actions], 1)
            return True
        known.visits += 1
        if keep and len(actions) < len(known.actions):
            known.seed, known.reset_task = seed, reset_task
            known.actions = [(s, list(p)) for s, p in actions]
        return False

    def draw(self, seed: int) -> Cell | None:
        """The cell episode ``seed`` starts from, or None (the env's own start state)."""
        if not self.cells:
            return None
        rng = np.random.default_rng([seed, _STREAM])
        if rng.random() >= self.prob:
            return None
        cells = list(self.cells.values())
        weights = np.array([1.0 / np.sqrt(1.0 + c.visits) for c in cells])
        chosen = cells[int(rng.choice(len(cells), p=weights / weights.sum()))]
        self.started += 1
        return chosen

    # ------------------------------------------------------------ checkpoint
    def state(self) -> dict[str, Any]:
        """Plain data for the checkpoint (floats kept exactly)."""
        return {"cells": {k: {"seed": c.seed, "reset_task": c.reset_task,
                              "actions": [[s, [float(x) for x in p]] for s, p in c.actions],
                              "visits": c.visits}
                          for k, c in self.cells.items()}}

    def load(self, state: dict[str, Any]) -> None:
        self.cells = {k: Cell(int(c["seed"]), str(c["reset_task"]),
                              [(int(s), [float(x) for x in p]) for s, p in c["actions"]],
                              int(c["visits"]))
                      for k, c in state["cells"].items()}
