"""Sorting: a planar domain in pure Python, the env of docs/own-domain.md.

Two blocks, red and blue, lie on a unit table. The red bin is the strip x < 0.25, the blue
bin the strip x > 0.75; every episode puts both blocks in the middle, at least 0.3 apart.
A free-floating hand sorts them with three parameterised skills:

* ``pick(red)``, ``pick(blue)`` with a grasp point (x, y) on the table: afforded when the
  hand is empty (the precondition) and the point lies within ``reach`` of the block;
* ``place(table)`` with a target (x, y): afforded when the hand holds a block and the target
  is at least ``clearance`` from the other block (no collision);
* the goal skills ``in_bin(red)`` (task ``red``) and ``in_bin(blue)`` (task ``blue``):
  afforded when that block rests in its bin. Task ``either`` draws red or blue per episode.

A task takes two steps, pick then place, and the goal skill's check: the skeleton of
``red`` is ``pick(red), place(table), in_bin(red)``. Observation ``"state"``:
``[red_x, red_y, blue_x, blue_y, holds_red, holds_blue]``.

    daf check-env examples.sorting.sorting_env:SortingEnv
"""

from __future__ import annotations

from collections.abc import Mapping
from typing import ClassVar

import numpy as np

from daf.envs.base import SkillEnv
from daf.skills.library import InvalidActionError, SkillLibrary, SkillSpec

BLOCKS = ("red", "blue")
BIN_EDGE = {"red": 0.25, "blue": 0.75}
COLOURS = {"red": (220, 50, 50), "blue": (50, 80, 220)}


def in_bin(block: str, x: float) -> bool:
    return x < BIN_EDGE["red"] if block == "red" else x > BIN_EDGE["blue"]


class SortingEnv(SkillEnv):
    """Put the red block in the left bin or the blue block in the right one."""

    task_mixtures: ClassVar[Mapping[str, tuple[str, ...]]] = {"either": BLOCKS}
    default_budgets: ClassVar[Mapping[str, int]] = {"red": 6, "blue": 6}

    def __init__(self, task: str = "either", reach: float = 0.2, clearance: float = 0.2,
                 obs: str = "state", step_budget: int | None = None, image_size: int = 64,
                 render_mode: str | None = "rgb_array") -> None:
        for name, value in (("reach", reach), ("clearance", clearance)):
            if not 0.0 < value < 0.5:
                raise InvalidActionError(f"{name} must be in (0, 0.5), got {value!r}")
        self.reach, self.clearance = float(reach), float(clearance)
        super().__init__(task=task, obs=obs, step_budget=step_budget, image_size=image_size,
                         render_mode=render_mode)
        self.pos = np.zeros((2, 2))
        """Block positions (row 0 red, row 1 blue)."""
        self.held: int | None = None
        """Index of the block in the hand, or None."""

    @property
    def skeletons(self) -> Mapping[str, tuple[str, ...]]:
        return {b: (f"pick({b})", "place(table)", f"in_bin({b})") for b in BLOCKS}

    # ------------------------------------------------------------------ hooks
    def _build_library(self) -> SkillLibrary:
        xy = ((0.0, 0.0), (1.0, 1.0), ("x", "y"))
        skills = [SkillSpec("pick", b, *xy) for b in BLOCKS]
        skills.append(SkillSpec("place", "table", *xy))
        skills += [SkillSpec("in_bin", b, goal_for=(b,)) for b in BLOCKS]
        return SkillLibrary(skills=tuple(skills), tasks=BLOCKS)

    def _state_dim(self) -> int:
        return 6

    def _state(self) -> np.ndarray:
        held = [float(self.held == i) for i in range(2)]
        return np.concatenate([self.pos.ravel(), held]).astype(np.float32)

    def _reset_world(self, rng: np.random.Generator, task: str) -> None:
        self.held = None
        while True:  # both blocks outside the bins, far enough apart to pick either
            self.pos = np.column_stack([rng.uniform(0.3, 0.7, 2), rng.uniform(0.1, 0.9, 2)])
            if np.linalg.norm(self.pos[0] - self.pos[1]) >= 0.3:
                return

    def _feasible(self, skill: int, native: np.ndarray) -> bool:
        if skill < 2:  # pick(block): hand empty, grasp point within reach
            return self.held is None and bool(
                np.linalg.norm(native - self.pos[skill]) <= self.reach)
        if skill == 2:  # place(table): something held, target clear of the other block
            if self.held is None:
                return False
            return bool(np.linalg.norm(native - self.pos[1 - self.held]) >= self.clearance)
        block = skill - 3  # in_bin(block): answers through this hook with no parameters
        return self.held != block and in_bin(BLOCKS[block], float(self.pos[block, 0]))

    def _execute(self, skill: int, native: np.ndarray) -> None:
        if skill < 2:
            self.held = skill
        elif skill == 2 and self.held is not None:
            self.pos[self.held] = native
            self.held = None

    def _render_rgb(self, width: int, height: int) -> np.ndarray:
        img = np.full((height, width, 3), 235, dtype=np.uint8)
        img[:, : int(width * BIN_EDGE["red"])] = (250, 205, 205)
        img[:, int(width * BIN_EDGE["blue"]):] = (205, 215, 250)
        half = max(1, width // 20)
        for i, block in enumerate(BLOCKS):
            cx, cy = int(self.pos[i, 0] * (width - 1)), int(self.pos[i, 1] * (height - 1))
            colour = np.array(COLOURS[block]) // (2 if self.held == i else 1)
            img[max(0, cy - half): cy + half + 1, max(0, cx - half): cx + half + 1] = colour
        return img
