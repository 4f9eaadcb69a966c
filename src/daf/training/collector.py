"""Experience collection: run a policy in a SkillEnv and record episodes.

The learner sees only what any :class:`~daf.envs.base.SkillEnv` offers: the skill library,
the observation arrays, ``step`` and ``is_feasible``. :class:`Collector` is the one interface
the training loop calls, so a parallel collector can replace :class:`SerialCollector`
without touching the loop.

Goal step. The env terminates as soon as the goal holds, so the goal skill is almost never
attempted during an episode and f_A would never see it afforded. After a successful
episode the collector therefore appends one extra step: the final observation, the task's
goal skill with uniformly drawn parameters, and the label ``env.is_feasible(goal)`` (which
is 1 in a goal state). The extra step does not count as an env step.

Goal labels of every task (``goal_labels="all"``, beyond the paper). A goal skill is a
no-op whose affordance is exactly "this goal holds", and the goal step above labels only
the episode's own goal, only in its own goal states. Trained on a task mixture, f_A then
never sees another task's goal skill *un*afforded in a goal state: with red on the target
it predicts blue's ``on_target(cube2)`` afforded too (measured on the tool-use DAF models:
the blue planner hooks red onto the target in most failed blue episodes, with predicted
completion near 1). With ``"all"`` every episode ends with one labelled attempt of each
goal skill of the library at the final observation (the own goal first after a success),
each labelled by ``env.is_feasible``; in a failed episode these are all the goal steps.

Goal labels of every step (``goal_labels="every-step"``, beyond the paper). "all" labels
goal skills only in final states, but the planner evaluates f_A of goal skills at every
imagined position of a plan, in states no label ever described: a tool-use stack model
scored ``[grasp(tool), on_target(cube2)]`` up to 0.99 with blue still in its pipe
(``scripts/probe_blue_after_red.py``). With "every-step" each row also records, as side
labels, whether the goal skill of every library task is afforded at the row's observation
(``env.goal_reached``: a goal skill is a no-op, so asking costs no env step and changes
nothing), and the goal steps of "all" are recorded as well. These labels ride on the rows
that are there anyway: no row is added, no window lengthened.

Rejected proposals. A policy may return, under ``"rejected"``, actions it checked with
``env.is_feasible`` and found infeasible (see :class:`~daf.planning.explore.FeasibleWalk`);
they are recorded as infeasible attempts at the current observation, before the executed
step, and cost no env step.

Affordance probes (``affordance_probes`` Q > 0, beyond the paper). Probes ride on the
rows, as the goal labels of every step do: at every
state the episode records (before each executed step, and at the final observation), Q
(skill, theta) are drawn uniformly from the library's non-goal skills and their parameter
boxes, put to ``env.is_feasible`` (no env step; the world unchanged) and kept, both
outcomes, as side labels of that row; overshooting trains f_A on them at the row's
rolled-out latent (:func:`~daf.training.overshooting.probe_label_loss`). The rows of
rejected proposals share the next row's state and carry none (label -1). The draws come
from a generator of their own, seeded by the episode's seed, so turning probes on changes
no other draw of the episode.

Archive starts (``archive``, beyond the paper; :mod:`daf.training.archive`). Every state a
training episode passes through is offered to the archive with the feasible skills that
led there; an episode the archive sends home resets to the archived episode's seed and
replays those skills (recorded as the episode's first rows, as executed) before the policy
takes over, with the task horizon T still ahead of it (reset option ``extra_steps``).
"""

from __future__ import annotations

from collections.abc import Callable, Mapping, Sequence
from dataclasses import dataclass, field
from typing import Any, Protocol

import numpy as np

from daf.envs.base import SkillEnv
from daf.models.world_model import obs_array
from daf.planning.policy import Policy, begin_episode
from daf.training.archive import CellArchive
from daf.training.buffer import Episode
from daf.training.config import GOAL_LABELS


class Collector(Protocol):
    """Runs one episode per seed and returns them in seed order.

    A collector pops ``"rejected"`` from each action before stepping the env (see the module
    docstring) and counts the affordance probes of its last :meth:`collect`.
    """

    probes: int
    probes_afforded: int

    def collect(
        self, policy: Policy, seeds: Sequence[int], task: str | None = None,
        progress: Callable[[Episode], object] | None = None,
    ) -> list[Episode]: ...

    def stats(self) -> dict[str, float]:
        """What the last collection did beyond its episodes, for the training log."""
        ...

    def is_feasible(self, action: dict[str, object]) -> bool:
        """The feasibility checker of the env the current episode runs in."""
        ...


class SerialCollector:
    """Collects episodes one after another in a single env."""

    def __init__(self, env: SkillEnv, record_goal_step: bool = True,
                 goal_labels: str = "own", archive: CellArchive | None = None,
                 record_states: bool = False, affordance_probes: int = 0) -> None:
        if goal_labels not in GOAL_LABELS:
            raise ValueError(f"goal_labels must be one of {', '.join(GOAL_LABELS)}, "
                             f"got {goal_labels!r}")
        self.env = env
        self.record_goal_step = record_goal_step
        self.goal_labels = goal_labels
        self.archive = archive
        """Archive starts of training episodes (None: off); every state the episodes pass
        through is offered to it (:mod:`daf.training.archive`)."""
        self.record_states = record_states
        """Record the env's state vector on every row (the target of a decoder of the
        state, ``model.decoder_target="state"``)."""
        self.affordance_probes = affordance_probes
        """Affordance probes per recorded state (0: none)."""
        lib = env.library
        self._probe_skills = np.array([i for i, s in enumerate(lib.skills) if not s.is_goal],
                                      dtype=np.int64)
        self._param_mask = lib.param_mask()
        if affordance_probes and not len(self._probe_skills):
            raise ValueError("affordance probes need a skill library with non-goal skills")
        self.probes = 0
        """Affordance probes put to the checker during the last :meth:`collect`."""
        self.probes_afforded = 0
        """Of those, the ones found afforded."""

    def stats(self) -> dict[str, float]:
        """The affordance probes of the last collection, for the training log (none when
        the run puts no probes)."""
        if not self.affordance_probes:
            return {}
        return {"probes": self.probes, "probes_afforded": self.probes_afforded}

    def is_feasible(self, action: dict[str, object]) -> bool:
        """The feasibility checker of the env the current episode runs in."""
        return self.env.is_feasible(action)

    def collect(
        self, policy: Policy, seeds: Sequence[int], task: str | None = None,
        progress: Callable[[Episode], object] | None = None,
    ) -> list[Episode]:
        """One episode per seed, in seed order; ``progress`` is told of each as it ends."""
        self.probes = self.probes_afforded = 0
        if self.archive is not None:
            self.archive.reset_counts()
        out = []
        for seed in seeds:
            out.append(self._episode(policy, int(seed), task))
            if progress is not None:
                progress(out[-1])
        return out

    def _episode(self, policy: Policy, seed: int, task: str | None) -> Episode:
        env, lib = self.env, self.env.library
        home = self.archive.draw(seed) if self.archive is not None else None
        if home is not None:  # return to an archived cell: its seed, then its skills
            seed, task = home.seed, home.reset_task
        replay: list[dict[str, Any]] = [{"skill": s, "params": np.asarray(p, dtype=np.float32)}
                                        for s, p in (home.actions if home is not None else ())]
        options: dict[str, Any] = {} if task is None else {"task": task}
        if replay:  # the way back is not taken out of the explore budget
            options["extra_steps"] = len(replay)
        obs, info = env.reset(seed=seed, options=options or None)
        path: list[tuple[int, list[float]]] = []  # the feasible skills since the reset
        self._offer(seed, task, path)
        if not replay:
            begin_episode(policy, obs)
        rows = _Rows()
        probe_rng = np.random.default_rng([seed, PROBE_STREAM])
        success, done = False, False
        while not done:
            replayed = bool(replay)
            action: dict[str, Any] = replay.pop(0) if replayed else dict(policy(obs))
            goals = self._goal_labels_now()  # of the state before the step, as the obs
            state = self._state_now()
            for probe in action.pop("rejected", ()):
                rows.add(obs_array(obs), probe, 0.0, goals, state, self._no_probes())
            probes = self._probes_now(probe_rng)
            # taken before the step, and copied: an env may reuse its arrays
            before = np.array(obs_array(obs), copy=True)
            obs, _, terminated, truncated, info = env.step(action)
            rows.add(before, action, float(info["feasible"]), goals, state, probes)
            success = bool(info["success"])
            done = terminated or truncated
            if info["feasible"]:
                path.append((int(action["skill"]),
                             [float(x) for x in np.asarray(action["params"], np.float32)]))
                if not success:  # a return to a goal state would end the episode on arrival
                    self._offer(seed, task, path)
            elif replayed:
                replay.clear()  # the replay diverged (see daf.training.archive): explore here
                if self.archive is not None:
                    self.archive.replays_cut += 1
            if replayed and not replay and not done:
                begin_episode(policy, obs)
        env_steps = env.steps
        if self.record_goal_step:
            rng, mask = np.random.default_rng(seed), lib.param_mask()
            goals, state = self._goal_labels_now(), self._state_now()
            for i, goal in enumerate(self._goal_steps(success)):
                theta = (rng.uniform(-1.0, 1.0, lib.max_params) * mask[goal]).astype(np.float32)
                step = {"skill": goal, "params": theta}
                # the final state's probes ride on its first goal step (its only row)
                probes = self._probes_now(probe_rng) if i == 0 else self._no_probes()
                rows.add(obs_array(obs), step, float(env.is_feasible(step)), goals, state,
                         probes)
        return Episode(
            obs=_stack_obs(rows.obs),
            skills=np.asarray(rows.skills, dtype=np.int64),
            params=np.stack(rows.params).astype(np.float32),
            feasible=np.asarray(rows.feasible, dtype=np.float32),
            task=lib.task_index(env.task),
            success=success,
            env_steps=env_steps,
            goals=np.asarray(rows.goals, dtype=np.float32) if self.every_step else None,
            states=(np.stack([s for s in rows.states if s is not None]).astype(np.float32)
                    if self.record_states else None),
            **rows.probe_arrays(self.affordance_probes, lib.max_params),
        )

    def _offer(self, seed: int, task: str | None, path: list[tuple[int, list[float]]]) -> None:
        """Show the archive the current state's cell and the path that reached it."""
        if self.archive is None:
            return
        env = self.env
        cell = env.exploration_cell()
        if cell is None:
            raise ValueError(f"{type(env).__name__} defines no exploration cells")
        self.archive.observe(env.task, cell, seed, task if task is not None else env.task_name,
                             path, env.horizon)

    @property
    def every_step(self) -> bool:
        """Whether rows carry the goal labels of every task (``goal_labels="every-step"``)."""
        return self.goal_labels == "every-step"

    def _goal_labels_now(self) -> np.ndarray | None:
        """``(G,)`` whether each library task's goal holds in the current state (None
        unless ``goal_labels="every-step"``)."""
        if not self.every_step:
            return None
        env = self.env
        return np.array([env.goal_reached(t) for t in env.library.tasks], dtype=np.float32)

    def _state_now(self) -> np.ndarray | None:
        """``(S,)`` the env's state vector now (None unless ``record_states``)."""
        return self.env.state_vector() if self.record_states else None

    def _probes_now(self, rng: np.random.Generator) -> _Probes | None:
        """The affordance probes of the current state: Q uniformly drawn non-goal skills and
        parameters, each labelled by the env's checker (None when probes are off)."""
        q = self.affordance_probes
        if not q:
            return None
        lib = self.env.library
        skills = rng.choice(self._probe_skills, size=q)
        params = (rng.uniform(-1.0, 1.0, (q, lib.max_params))
                  * self._param_mask[skills]).astype(np.float32)
        labels = np.array([self.env.is_feasible({"skill": int(k), "params": th})
                           for k, th in zip(skills, params, strict=True)], dtype=np.float32)
        self.probes += q
        self.probes_afforded += int(labels.sum())
        return _Probes(skills.astype(np.int64), params, labels)

    def _no_probes(self) -> _Probes | None:
        """A row without probes (labels -1), or None when probes are off."""
        q = self.affordance_probes
        if not q:
            return None
        d = self.env.library.max_params
        return _Probes(np.zeros(q, np.int64), np.zeros((q, d), np.float32),
                       np.full(q, -1.0, np.float32))

    def _goal_steps(self, success: bool) -> list[int]:
        """Goal skills attempted after the episode: the own one after a success, and with
        ``goal_labels="all"`` every other goal skill of the library too."""
        lib = self.env.library
        own = [lib.goal_skill(self.env.task)] if success else []
        if self.goal_labels == "own":  # "every-step" records the goal steps of "all"
            return own
        others = sorted({lib.goal_skill(t) for t in lib.tasks} - set(own))
        return own + others


PROBE_STREAM = 0x9B0BE5
"""Second entropy word of the affordance probes' generator (the first is the episode's
seed), so their draws are a stream of their own."""


@dataclass(frozen=True)
class _Probes:
    """The affordance probes of one row: skills ``(Q,)``, theta ``(Q, P)``, labels ``(Q,)``."""

    skills: np.ndarray
    params: np.ndarray
    labels: np.ndarray


@dataclass
class _Rows:
    """The rows (o_t, pi_t, theta_t, a_t) of one episode, in the order they were attempted."""

    obs: list[np.ndarray] = field(default_factory=list)
    skills: list[int] = field(default_factory=list)
    params: list[np.ndarray] = field(default_factory=list)
    feasible: list[float] = field(default_factory=list)
    goals: list[np.ndarray | None] = field(default_factory=list)
    states: list[np.ndarray | None] = field(default_factory=list)
    probes: list[_Probes | None] = field(default_factory=list)

    def add(self, obs: np.ndarray, step: Mapping[str, Any], feasible: float,
            goals: np.ndarray | None = None, state: np.ndarray | None = None,
            probes: _Probes | None = None) -> None:
        """Record the attempt of ``step`` (skill and params) at ``obs`` with label a_t (and
        the goal labels of every task, the state vector and the affordance probes at
        ``obs``, if kept)."""
        self.obs.append(obs)
        self.skills.append(int(step["skill"]))
        self.params.append(np.asarray(step["params"], dtype=np.float32))
        self.feasible.append(feasible)
        self.goals.append(goals)
        self.states.append(state)
        self.probes.append(probes)

    def probe_arrays(self, q: int, max_params: int) -> dict[str, np.ndarray | None]:
        """The Episode fields of the probes: ``probe_skills`` ``(T, Q)``, ``probe_params``
        ``(T, Q, P)``, ``probe_labels`` ``(T, Q)``; all None when ``q`` is 0."""
        if not q:
            return {"probe_skills": None, "probe_params": None, "probe_labels": None}
        rows = [p for p in self.probes if p is not None]
        if len(rows) != len(self.probes):
            raise ValueError("with affordance probes on, every row needs its probes")
        return {"probe_skills": np.stack([p.skills for p in rows]).reshape(-1, q),
                "probe_params": np.stack([p.params for p in rows]).reshape(-1, q, max_params),
                "probe_labels": np.stack([p.labels for p in rows]).reshape(-1, q)}


def _stack_obs(rows: list[np.ndarray]) -> np.ndarray:
    """``(T, *obs_shape)``: uint8 frames stay uint8 (4x smaller), state vectors float32."""
    obs = np.stack(rows)
    return obs if obs.dtype == np.uint8 else obs.astype(np.float32)
