"""The Gymnasium base class every skill env (Tool-Use, Kitchen, a user's own) derives from,
and the contract such an env keeps (the one place it is written down).

The contract, in the paper's terms:

* an action is one parameterised skill ``(pi, theta)``: ``{"skill": int, "params": ndarray}``
  with ``params`` normalised to ``[-1, 1]`` (see :mod:`daf.skills.library`);
* ``step`` first decides the affordance ``a = A_{pi,theta}(s)`` (``info["feasible"]``); an
  infeasible attempt costs a step and changes nothing; a feasible one is executed;
* the reward is sparse: 1 on the step that reaches the task's goal set, else 0;
  ``terminated`` on success, ``truncated`` when the step budget T is spent;
* the observation is a dict with the task index under ``"task"`` and either ``"state"``
  (low-dimensional) or ``"image"`` (RGB, uint8).

Subclasses fill in a few hooks; the public methods (``reset``, ``step``, ``is_feasible``,
``goal_reached``, ``render``) validate the input and call them. Every hook's guarantee is
checked by ``daf check-env`` (:func:`daf.envs.checker.check_env`).

Hooks a subclass fills in (all required):

``_build_library() -> SkillLibrary``
    The skills, their native parameter boxes, the tasks and one goal skill per task
    (``SkillSpec(..., goal_for=(task,))``, a skill with no parameters). Called at the start
    of ``__init__``: it may read only the attributes the subclass set before calling
    ``super().__init__``. Parameter boxes are continuous: the planner draws every parameter
    uniformly from its box and the networks read it as a real number; a parameter that takes
    one of k values is best one skill per value (see docs/own-domain.md).
``_state_dim() -> int`` and ``_state() -> ndarray``
    The low-dimensional state of the world (the ``"state"`` observation; float32-castable,
    shape ``(state_dim,)``).
``_reset_world(rng, task)``
    Build the episode's world from ``rng`` (the env's ``np_random``, seeded by
    ``reset(seed=)``) and nothing else: no global ``np.random``, ``random`` or torch state,
    no wall clock, nothing left from earlier episodes. If the env drives its own RNGs or a
    simulator, seed them from ``rng`` here (``rng.integers(2**31)``). Guarantee: the same
    seed and the same actions give bitwise the same observations, whatever the process ran
    before.
``_feasible(skill, native) -> bool``
    The affordance of ``skill`` with native parameters at the current state. Guarantees: it
    never changes the world (not even by rounding: the observation is bitwise the same after
    any number of queries; simulate in a copy or a separate client); it answers for goal
    skills too: ``goal_reached(task)`` calls it with the goal skill and a zero-length
    parameter vector, and that answer *is* the task's success test.
``_execute(skill, native)``
    Carry out a skill that ``_feasible`` afforded. ``step`` never calls it for an
    infeasible one, so an infeasible step changes nothing but the step counter.
``_render_rgb(width, height) -> ndarray``
    An RGB frame ``(height, width, 3)`` uint8 (for ``obs="image"``, videos and
    ``render()``); a plain drawing is fine.

Optional:

* ``skeletons``: a ``Mapping[task, tuple[skill name, ...]]`` attribute or property, the
  ground-truth skill sequence per task; the learner uses it only to refuse a planning
  horizon shorter than a task's plan, ``daf rollout --agent plan-skeleton`` to play it;
* ``task_mixtures`` and ``default_budgets`` (class attributes): task names that draw one of
  several tasks per episode, and the step budget T per task (default 10);
* ``exploration_cell`` / ``exploration_progress``: coarse state cells for archive starts
  (``loop.archive_prob``), ``info_extra`` for entries of ``info``;
* a scripted oracle (:func:`daf.agents.make_oracle`, for ``loop.scripted_start``): the
  shipped domains only;
* ``render``: inherited; override ``_render_rgb`` with anything that draws.

What a learner assumes beyond the hooks: training, its periodic evaluation and its
feasibility checks share one env instance (``reset`` must fully rebuild the episode);
observations and ``info`` are read right after each call, never kept by the env; the
constructor takes ``task=`` and ``step_budget=`` (None: the env's default) plus any keyword
arguments of your own, so that ``EnvConfig(domain="pkg.module:Class", task=...,
kwargs={...})`` can build it again (``daf eval``, ``daf train --resume``). The keyword
arguments an env was constructed with are recorded (:meth:`SkillEnv.constructor_args`), so
a run started from Python with an env object writes the env's own spec to its config.

Seeding: ``reset(seed=s)`` reseeds ``self.np_random`` (Gymnasium's rule) and passes it to
``_reset_world``; ``reset()`` without a seed continues the stream. Episodes of training and
evaluation each get their own seed, so determinism under ``reset(seed=)`` is what makes a
run, an evaluation and a resumed run repeat.
"""

from __future__ import annotations

from abc import abstractmethod
from collections.abc import Mapping
from typing import Any, ClassVar

import gymnasium as gym
import numpy as np
from gymnasium import spaces

from daf.skills.library import InvalidActionError, SkillLibrary

OBS_MODES = ("state", "image")
MAX_IMAGE_SIZE = 1024
"""The largest square frame an env renders (``image_size``)."""


class SkillEnv(gym.Env[dict[str, Any], dict[str, Any]]):
    """A goal-conditioned env whose actions are parameterised skills."""

    metadata = {"render_modes": ["rgb_array"], "render_fps": 4}
    _constructor_args: tuple[tuple[Any, ...], dict[str, Any]]

    def __new__(cls, *args: Any, **kwargs: Any) -> SkillEnv:
        # Remember what the env was built with, so that a run given an env object can
        # record a spec that builds it again (daf.training.envs.env_config_of).
        self = super().__new__(cls)
        self._constructor_args = (args, dict(kwargs))
        return self

    def constructor_args(self) -> dict[str, Any]:
        """The arguments this env was constructed with, by parameter name (defaults left
        out): what :class:`~daf.training.config.EnvConfig` needs to build it again."""
        import inspect

        args, kwargs = getattr(self, "_constructor_args", ((), {}))
        bound = inspect.signature(type(self).__init__).bind(self, *args, **kwargs)
        out: dict[str, Any] = {}
        for name, value in list(bound.arguments.items())[1:]:
            kind = inspect.signature(type(self).__init__).parameters[name].kind
            if kind is inspect.Parameter.VAR_KEYWORD:
                out.update(value)
            elif kind is not inspect.Parameter.VAR_POSITIONAL:
                out[name] = value
        return out

    #: tasks that draw one of several library tasks at each reset (e.g. "tool-use").
    task_mixtures: ClassVar[Mapping[str, tuple[str, ...]]] = {}
    #: default step budget T per library task.
    default_budgets: ClassVar[Mapping[str, int]] = {}

    def __init__(
        self,
        task: str,
        obs: str = "state",
        step_budget: int | None = None,
        image_size: int = 128,
        render_mode: str | None = "rgb_array",
    ) -> None:
        super().__init__()
        self._closed = False
        self._reset_done = False
        self.library: SkillLibrary = self._build_library()
        if not isinstance(task, str):
            raise InvalidActionError(f"task must be a str, got {task!r}")
        self._check_task(task)
        if not isinstance(obs, str) or obs not in OBS_MODES:
            raise InvalidActionError(f"unknown obs mode {obs!r}; allowed: {', '.join(OBS_MODES)}")
        if step_budget is not None and (isinstance(step_budget, bool)
                                        or not isinstance(step_budget, int | np.integer)
                                        or step_budget < 1):
            raise InvalidActionError(f"step_budget must be a positive int or None, got "
                                     f"{step_budget!r}")
        if (isinstance(image_size, bool) or not isinstance(image_size, int | np.integer)
                or not 16 <= image_size <= MAX_IMAGE_SIZE):
            raise InvalidActionError(f"image_size must be an int in [16, {MAX_IMAGE_SIZE}], "
                                     f"got {image_size!r}")
        if render_mode not in (None, "rgb_array"):
            raise InvalidActionError(f"render_mode must be 'rgb_array' or None, got {render_mode}")
        self.render_mode = render_mode
        self.task_name = task
        self.obs_mode = obs
        self.image_size = image_size
        self._budget_override = step_budget
        self.extra_steps = 0
        """Steps granted on top of the task horizon T this episode (reset option
        ``extra_steps``: archive starts replay their path outside the explore budget)."""
        self.action_space = spaces.Dict(
            {
                "skill": spaces.Discrete(self.library.num_skills),
                "params": spaces.Box(-1.0, 1.0, (self.library.max_params,), np.float32),
            }
        )
        obs_spaces: dict[str, spaces.Space[Any]] = {
            "task": spaces.Discrete(len(self.library.tasks))
        }
        if obs == "state":
            dim = self._state_dim()
            obs_spaces["state"] = spaces.Box(-np.inf, np.inf, (dim,), np.float32)
        else:
            obs_spaces["image"] = spaces.Box(0, 255, (image_size, image_size, 3), np.uint8)
        self.observation_space = spaces.Dict(obs_spaces)
        self.task: str = self.library.tasks[0]
        self.steps = 0

    # ------------------------------------------------------------------ tasks
    @property
    def task_names(self) -> tuple[str, ...]:
        """Every name ``task=`` accepts: library tasks and mixtures."""
        return tuple(self.library.tasks) + tuple(self.task_mixtures)

    def _check_task(self, task: str) -> None:
        if task not in self.task_names:
            raise InvalidActionError(
                f"unknown task {task!r}; allowed: {', '.join(self.task_names)}"
            )

    def _draw_task(self, name: str) -> str:
        options = self.task_mixtures.get(name, (name,))
        return options[int(self.np_random.integers(len(options)))]

    @property
    def step_budget(self) -> int:
        """The step budget of the current episode: the task horizon T plus the episode's
        ``extra_steps`` (0 unless its reset granted some)."""
        return self.horizon + self.extra_steps

    @property
    def horizon(self) -> int:
        """The task horizon T of the current task (the budget of an evaluation episode)."""
        if self._budget_override is not None:
            return self._budget_override
        return self.default_budgets.get(self.task, 10)

    # ------------------------------------------------------------ gym contract
    def _check_open(self) -> None:
        if getattr(self, "_closed", False):
            raise InvalidActionError(f"this {type(self).__name__} is closed; make a new env "
                                     "(daf.make) to go on")

    def _check_ready(self, call: str) -> None:
        """Refuse ``call`` on a closed env or before the first reset."""
        self._check_open()
        if not getattr(self, "_reset_done", True):
            raise InvalidActionError(f"{call}() before reset(): call env.reset(seed=...) "
                                     "first")

    def close(self) -> None:
        """Release the env's resources; any later call but ``close`` is refused in one line."""
        self._closed = True
        super().close()

    def reset(
        self, *, seed: int | None = None, options: dict[str, Any] | None = None
    ) -> tuple[dict[str, Any], dict[str, Any]]:
        self._check_open()
        if options is not None and not isinstance(options, Mapping):
            raise InvalidActionError(f"reset options must be a dict (keys 'task', "
                                     f"'extra_steps') or None, got {options!r}")
        super().reset(seed=seed)
        options = dict(options or {})
        unknown = set(options) - {"task", "extra_steps"}
        if unknown:
            raise InvalidActionError(f"unknown reset options {sorted(unknown)}; "
                                     "allowed: ['extra_steps', 'task']")
        extra = options.get("extra_steps", 0)
        if isinstance(extra, bool) or not isinstance(extra, (int, np.integer)) or extra < 0:
            raise InvalidActionError(f"reset option extra_steps must be an int >= 0, got {extra!r}")
        name = options.get("task", self.task_name)
        self._check_task(name)
        self.extra_steps = int(extra)
        self.task = self._draw_task(name)
        self.steps = 0
        self._reset_world(self.np_random, self.task)
        self._reset_done = True
        return self._observe(), self._info(feasible=True)

    def step(
        self, action: dict[str, Any]
    ) -> tuple[dict[str, Any], float, bool, bool, dict[str, Any]]:
        self._check_ready("step")
        skill, params = self.library.validate(action)
        native = self.library.to_native(skill, params)
        feasible = self._feasible(skill, native)
        if feasible:
            self._execute(skill, native)
        self.steps += 1
        success = self.goal_reached(self.task)
        truncated = (not success) and self.steps >= self.step_budget
        obs = self._observe()
        return obs, float(success), success, truncated, self._info(feasible, success)

    def render(self) -> np.ndarray:  # type: ignore[override]
        """The RGB frame of the fixed camera, ``(H, W, 3)`` uint8."""
        return self._render_rgb(self.image_size, self.image_size)

    # -------------------------------------------------------------- affordance
    def is_feasible(self, action: dict[str, Any]) -> bool:
        """The affordance A_{pi,theta}(s) of ``action`` at the current state, without executing.

        Never changes the world's state.
        """
        self._check_ready("is_feasible")
        skill, params = self.library.validate(action)
        return self._feasible(skill, self.library.to_native(skill, params))

    def goal_reached(self, task: str) -> bool:
        """Whether the goal skill of ``task`` is afforded in the current state."""
        g = self.library.goal_skill(task)
        return self._feasible(g, np.zeros(self.library.skills[g].dim))

    @property
    def state_dim(self) -> int:
        """Length of :meth:`state_vector` (the ``"state"`` observation's, whatever the mode)."""
        return self._state_dim()

    def state_vector(self) -> np.ndarray:
        """The low-dimensional state ``(state_dim,)`` float32 of the current world, whatever
        the observation mode: the ``"state"`` observation itself, and in an image run
        privileged (the decoder's training target with ``model.decoder_target="state"``,
        never an input of the planner)."""
        return self._state().astype(np.float32)

    def exploration_cell(self) -> tuple[int, ...] | None:
        """A coarse discrete description of the current state for archive starts
        (:mod:`daf.training.archive`; domain knowledge, beyond the paper), or None if the
        env defines none. States in one cell count as the same progress."""
        return None

    # ------------------------------------------------------------------ helpers
    def _observe(self) -> dict[str, Any]:
        out: dict[str, Any] = {"task": self.library.task_index(self.task)}
        if self.obs_mode == "state":
            out["state"] = self.state_vector()
        else:
            out["image"] = self.render()
        return out

    def _info(self, feasible: bool, success: bool = False) -> dict[str, Any]:
        return {"feasible": bool(feasible), "success": bool(success), "task": self.task,
                "steps": self.steps, **self.info_extra()}

    def info_extra(self) -> dict[str, Any]:
        """Domain-specific entries of ``info`` (e.g. what the gripper holds)."""
        return {}

    # ------------------------------------------------------------------- hooks
    @abstractmethod
    def _build_library(self) -> SkillLibrary:
        """The env's skill library; called at the start of ``__init__``, so it may read only
        the options a subclass sets before calling ``super().__init__``."""

    @abstractmethod
    def _state_dim(self) -> int: ...

    @abstractmethod
    def _state(self) -> np.ndarray:
        """The low-dimensional observation of the current world state."""

    @abstractmethod
    def _reset_world(self, rng: np.random.Generator, task: str) -> None: ...

    @abstractmethod
    def _feasible(self, skill: int, native: np.ndarray) -> bool:
        """Affordance of skill ``skill`` with native parameters; must not change the world."""

    @abstractmethod
    def _execute(self, skill: int, native: np.ndarray) -> None:
        """Execute a feasible skill in the world."""

    @abstractmethod
    def _render_rgb(self, width: int, height: int) -> np.ndarray: ...
