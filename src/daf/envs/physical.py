"""What the PyBullet domains share: a driven gripper, skills planned before they execute.

A :class:`PhysicalSkillEnv` decides a skill's affordance by planning it (a motion plan in
the domain's collision world, or ``None``) and executes the same plan physically; the plan of
the last query is cached, so ``step`` after ``is_feasible`` (or the step's own check) does not
plan twice. Domains fill in ``_build_scene`` (their bodies, built anew at every reset),
``_context`` (what a skill planner may look at) and ``skill_planners`` (skill type ->
planner function).
"""

from __future__ import annotations

from abc import abstractmethod
from collections.abc import Callable, Mapping
from typing import Any, ClassVar

import numpy as np
import pybullet as p

from daf.envs.base import SkillEnv
from daf.sim.gripper import DrivenGripper
from daf.sim.transforms import Transform
from daf.skills.library import SkillSpec

SkillPlanner = Callable[[Any, str, np.ndarray], Any]
"""(context, object name, native theta) -> a list of motions, or None if infeasible."""


class PhysicalSkillEnv(SkillEnv):
    """Base of the PyBullet domains (Tool-Use, Kitchen)."""

    skill_planners: ClassVar[Mapping[str, SkillPlanner]] = {}
    world: Any
    """The domain's collision world (queries only; closed with the env)."""

    def _init_physics(self) -> None:
        """Connect a simulation and build the scene in it (call once, from ``__init__``)."""
        self.client = p.connect(p.DIRECT)
        self.hand = self._new_scene()
        self.held: str | None = None
        self.held_tf: Transform | None = None
        self._plan_cache: tuple[tuple[int, bytes, int], Any] | None = None
        self._version = 0
        """Bumped whenever the world changes, so a cached plan is never reused stale."""
        self.frame_sink: Callable[[np.ndarray], None] | None = None
        """If set, receives an RGB frame every ``frame_every`` physics steps (for videos)."""
        self.frame_every = 12
        self.frame_size = 256

    def close(self) -> None:
        """Disconnect the simulation and the collision world (safe to call twice)."""
        if getattr(self, "client", -1) >= 0:
            p.disconnect(physicsClientId=self.client)
            self.client = -1
            self.world.close()
        super().close()

    @abstractmethod
    def _build_scene(self) -> DrivenGripper:
        """Create the domain's bodies in the empty simulation ``self.client`` (gravity, time
        step and solver settings included) and return the gripper that drives skills."""

    def _new_scene(self) -> DrivenGripper:
        hand = self._build_scene()
        hand.on_step = self._on_step
        return hand

    def _rebuild_scene(self) -> None:
        """Empty the simulation and build the scene again (the first thing a reset does).

        PyBullet carries solver and contact state from step to step that moving the bodies
        back does not clear (nor did ``restoreState`` of a saved start, a new drive
        constraint or ``deterministicOverlappingPairs``, all tried): an episode's physics
        then depended, by 1e-5 m at first, on the episodes the process ran before. In a
        fresh world it depends on the episode's seed and actions only, so a snapshot
        evaluated inside a training process and in a new ``daf eval`` behaves the same, and
        an archived path replays as it was recorded (``tests/envs``: same seed and actions,
        same observations, also after another episode)."""
        p.resetSimulation(physicsClientId=self.client)
        self.hand = self._new_scene()
        self.held, self.held_tf = None, None
        self._version += 1

    @abstractmethod
    def _context(self) -> Any:
        """What a skill planner may look at (synced collision world, poses, what is held)."""

    def _plan(self, skill: int, native: np.ndarray) -> Any:
        key = (skill, np.asarray(native, dtype=np.float64).tobytes(), self._version)
        if self._plan_cache is not None and self._plan_cache[0] == key:
            return self._plan_cache[1]
        spec = self.library.skills[skill]
        plan = self.skill_planners[spec.skill_type](self._context(), spec.obj, native)
        self._plan_cache = (key, plan)
        return plan

    @abstractmethod
    def _goal_holds(self, spec: SkillSpec) -> bool:
        """Affordance of a goal skill: whether the current state is in its goal set."""

    @abstractmethod
    def _run(self, motion: Any) -> None:
        """Execute one motion of a skill's plan physically."""

    def _after_execute(self) -> None:
        """What the world does after a skill (e.g. dispensers releasing beads)."""

    def _feasible(self, skill: int, native: np.ndarray) -> bool:
        spec = self.library.skills[skill]
        if spec.is_goal:
            return self._goal_holds(spec)
        return self._plan(skill, native) is not None

    def _execute(self, skill: int, native: np.ndarray) -> None:
        if self.library.skills[skill].is_goal:
            return  # goal skills are no-ops
        plan = self._plan(skill, native)
        assert plan is not None, "_execute is only called on feasible skills"
        for motion in plan:
            self._run(motion)
        self._after_execute()
        self._version += 1

    def _release(self) -> None:
        self.hand.release()
        self.held, self.held_tf = None, None

    def _step_physics(self, n: int) -> None:
        self.hand.step(n)

    @property
    def physics_steps(self) -> int:
        return self.hand.steps

    def _on_step(self, steps: int) -> None:
        if self.frame_sink is not None and steps % self.frame_every == 0:
            self.frame_sink(self._render_rgb(self.frame_size, self.frame_size))

    def discard_state(self, snap: Any) -> None:
        """Free a snapshot taken with ``save_state``."""
        p.removeState(snap.state_id, physicsClientId=self.client)
