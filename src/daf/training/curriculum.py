"""Scripted starts: a privileged curriculum over start states (beyond the paper).

DAF learns each task by trial and error from the env's own start states. A long task whose
second half the learner's episodes almost never reach gets no data there: in Tool-Use
stack, red is put on the target in about half of the training episodes, but blue is then
held in 0 to 3 of them per run (``scripts/stack_exploration_stats.py``), so f_A never learns
place(cube1) with blue in hand (``scripts/probe_blue_belief_after_red.py``).

:class:`ScriptedStart` lets the domain's privileged oracle play another task's skeleton
(``prefix``, e.g. red) at the start of some training episodes of the chosen tasks (e.g.
stack), and the learner takes over from the state it leaves. The oracle's steps are not
recorded (the episode, as the replay buffer holds it, begins where the learner took over)
and count against the episode's step budget, as a stepping stone's do. Evaluation episodes
never use it: what is reported is still success from the env's start states. It answers
whether the missing experience is what stops a task from being learned; it is not part of
the paper's method, and runs that use it say so in their names.

Every draw comes from the episode's seed, so a resumed run starts the same episodes the
same way without any state to checkpoint.
"""

from __future__ import annotations

from typing import Any

import numpy as np

from daf.envs.base import SkillEnv

_STREAM = 0x5C12
"""Mixed into each episode's seed for the scripted-start draws (independent of the env's)."""


class ScriptedStart:
    """With probability ``prob`` an episode of one of ``tasks`` starts after ``oracle``
    has reached ``prefix``'s goal (or spent ``max_steps`` steps trying)."""

    def __init__(self, oracle_factory: Any, prefix: str, tasks: tuple[str, ...], prob: float,
                 max_steps: int = 8) -> None:
        self.oracle_factory = oracle_factory
        """``seed -> oracle`` with ``play(env, obs, info, task, max_steps)``."""
        self.prefix = prefix
        self.tasks = tasks
        self.prob = prob
        self.max_steps = max_steps
        self.started = 0
        """Episodes started by the oracle since :meth:`reset_counts`."""
        self.reached = 0
        """Of those, the ones in which the prefix's goal held when the learner took over."""

    def reset_counts(self) -> None:
        self.started = self.reached = 0

    def __call__(self, env: SkillEnv, seed: int, obs: dict[str, Any],
                 info: dict[str, Any]) -> dict[str, Any]:
        """The observation the learner starts the episode from."""
        if env.task not in self.tasks:
            return obs
        rng = np.random.default_rng([seed, _STREAM])
        if rng.random() >= self.prob:
            return obs
        oracle = self.oracle_factory(int(rng.integers(2**31)))
        steps = min(self.max_steps, env.step_budget - 1)
        obs, _, reached = oracle.play(env, obs, info, self.prefix, steps)
        self.started += 1
        self.reached += int(reached)
        return obs
