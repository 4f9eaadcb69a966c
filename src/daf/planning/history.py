"""The episode's recent history, which MPC may plan from (``planner.history_steps``).

DAF plans from z_1 = f_enc(o_t), the current observation alone. The overshooting objective
trains f_trans to carry the state through windows of executed skills, and on a Kitchen
pixel model the state rolled 8 steps through a window held the bead counts and the
affordances far better than the encoder's reading of the frame it ended at
(``scripts/probe_rollout_decoder.py``). :class:`EpisodeHistory` keeps what that rollout
needs: the observation before the last K feasible skills of the episode and those skills.
(Planning from it has not helped the one model it was measured on; see
:attr:`~daf.planning.config.PlannerConfig.history_steps`.)

It learns of the steps through :func:`observe_step`, which the collector calls after every
env step a policy chose (and :class:`~daf.agents.daf_agent.DAFAgent` from the infos it is
given). Each step is checked against the last: if the observation a step started from is
not the one the previous step ended at (a step taken by someone not reporting it), the
history is dropped and the plan starts from the current observation again.
"""

from __future__ import annotations

from collections import deque
from collections.abc import Mapping
from typing import Any

import numpy as np
import torch

from daf.models.world_model import obs_array


class EpisodeHistory:
    """The last ``steps`` feasible skills of the episode and the observation before them."""

    def __init__(self, steps: int) -> None:
        if isinstance(steps, bool) or not isinstance(steps, int) or steps < 0:
            raise ValueError(f"history steps must be a non-negative int, got {steps!r}")
        self.steps = steps
        self._kept: deque[tuple[np.ndarray, int, np.ndarray]] = deque(maxlen=max(steps, 1))
        self._last: np.ndarray | None = None
        """The observation the last reported step ended at (None: history unknown)."""

    def begin(self, obs: Mapping[str, Any]) -> None:
        """A new episode starts at ``obs``."""
        if self.steps == 0:
            return
        self._kept.clear()
        self._last = np.array(obs_array(dict(obs)), copy=True)

    def observe(self, before: np.ndarray, action: Mapping[str, Any], feasible: bool,
                after: np.ndarray) -> None:
        """The step from observation array ``before`` with ``action`` was (in)feasible and
        ended at ``after``."""
        if self.steps == 0:
            return
        if self._last is None or not np.array_equal(before, self._last):
            self._kept.clear()  # a step we were not told about: the history is unknown
        if feasible:
            self._kept.append((np.array(before, copy=True), int(action["skill"]),
                               np.asarray(action["params"], dtype=np.float32).copy()))
        self._last = np.array(after, copy=True)

    def start(self, planner: Any, obs: np.ndarray) -> torch.Tensor | None:
        """The dynamics state to plan from at observation array ``obs`` (None: plan from
        ``obs`` itself, when no feasible step is kept or ``obs`` is not where the last
        reported step ended)."""
        if not self._kept or self._last is None or not np.array_equal(obs, self._last):
            return None
        frame = self._kept[0][0]
        return planner.history_state(frame, [k[1] for k in self._kept],
                                     [k[2] for k in self._kept])  # type: ignore[no-any-return]

    def plan(self, planner: Any, obs: np.ndarray, goal: int, generator: torch.Generator
             ) -> Any:
        """``planner``'s plan at observation array ``obs`` for goal skill ``goal``, from the
        history's state where there is one (:meth:`start`), else from ``obs``."""
        start = self.start(planner, obs) if self.steps else None
        if start is None:
            return planner.plan(obs, goal, generator)
        return planner.plan(obs, goal, generator, start=start)


def observe_step(policy: Any, before: np.ndarray, action: Mapping[str, Any], feasible: bool,
                 after: np.ndarray) -> None:
    """Tell ``policy`` that the step it chose from ``before`` was (in)feasible and ended at
    ``after`` (if it wants to know: ``observe_step`` method)."""
    hook = getattr(policy, "observe_step", None)
    if hook is not None:
        hook(before, action, feasible, after)
