"""Checks that an env keeps the :class:`~daf.envs.base.SkillEnv` contract (``daf check-env``).

``check_env(env)`` runs each check below on ``env`` and returns one :class:`CheckResult` per
check, with the first counterexample where one fails:

* ``gymnasium``: Gymnasium's own ``check_env`` (spaces, reset/step signatures, seeding);
* ``library``: the skill library is well formed (one goal skill per task, without
  parameters), the spaces match it, the state has ``state_dim`` entries, skeletons (if any)
  name the env's skills and end with the task's goal skill;
* ``pure-queries``: ``queries`` random feasibility queries, at states along a random walk,
  leave the observation bitwise unchanged;
* ``infeasible-steps``: a step the env reports infeasible changes nothing, and ``step``
  reports the affordance ``is_feasible`` gave;
* ``goal-skills``: every task's goal skill answers through the feasibility hook with a bool,
  ``goal_reached`` agrees with ``is_feasible`` of the goal skill, and success agrees with it;
* ``replay``: two resets with the same seed and the same actions give bitwise the same
  observations, rewards and affordances, with another episode run in between;
* ``bad-actions``: malformed actions and unknown tasks raise
  :class:`~daf.skills.library.InvalidActionError` and change nothing.
"""

from __future__ import annotations

import warnings
from collections.abc import Callable
from dataclasses import dataclass
from typing import Any

import numpy as np

from daf.envs.base import SkillEnv
from daf.skills.library import InvalidActionError


@dataclass(frozen=True)
class CheckResult:
    """One check: its name, whether it passed, and what failed (or a note) in one line."""

    name: str
    ok: bool
    detail: str = ""

    def line(self) -> str:
        status = "ok" if self.ok else "FAILED"
        return f"{self.name:<17} {status}" + (f": {self.detail}" if self.detail else "")


class _Fail(Exception):
    """A counterexample (the message is the one line reported)."""


def _random_action(env: SkillEnv, rng: np.random.Generator) -> dict[str, Any]:
    lib = env.library
    return {"skill": int(rng.integers(lib.num_skills)),
            "params": rng.uniform(-1.0, 1.0, lib.max_params).astype(np.float32)}


def _show(env: SkillEnv, action: dict[str, Any]) -> str:
    s = int(action["skill"])
    native = env.library.to_native(s, action["params"])
    return f"{env.library.names[s]} {np.round(native, 4).tolist()}"


def _diff(a: np.ndarray, b: np.ndarray) -> str:
    if a.shape != b.shape:
        return f"shape {a.shape} became {b.shape}"
    d = np.abs(a.astype(np.float64) - b.astype(np.float64))
    d = np.where(np.isnan(d), np.inf, d)
    i = int(np.argmax(d))
    where = tuple(int(k) for k in np.unravel_index(i, a.shape))
    return f"by up to {d.flat[i]:.3g} (entry {where[0] if len(where) == 1 else where})"


def _same(a: np.ndarray, b: np.ndarray) -> bool:
    return a.shape == b.shape and a.dtype == b.dtype and a.tobytes() == b.tobytes()


def _obs_diff(a: dict[str, Any], b: dict[str, Any]) -> str | None:
    """None when two observations are bitwise equal, else where they differ."""
    if set(a) != set(b):
        return f"keys {sorted(a)} became {sorted(b)}"
    for key in sorted(a):
        x, y = np.asarray(a[key]), np.asarray(b[key])
        if not _same(x, y):
            return f"obs[{key!r}] differs {_diff(x, y)}"
    return None


def _advance(env: SkillEnv, rng: np.random.Generator, seed: list[int], tries: int = 20) -> None:
    """One step of a random walk that prefers afforded skills; a new episode when one ends."""
    action = _random_action(env, rng)
    for _ in range(tries):
        if env.is_feasible(action):
            break
        action = _random_action(env, rng)
    _, _, terminated, truncated, _ = env.step(action)
    if terminated or truncated:
        seed[0] += 1
        env.reset(seed=seed[0])


def check_gymnasium(env: SkillEnv, **_rest: Any) -> str:
    from gymnasium.utils.env_checker import check_env as gym_check

    with warnings.catch_warnings():
        warnings.simplefilter("ignore")  # e.g. unbounded state boxes: allowed here
        gym_check(env, skip_render_check=False)
    return ""


def check_library(env: SkillEnv, **_rest: Any) -> str:
    lib = env.library
    for task in lib.tasks:
        goals = [s.name for s in lib.skills if task in s.goal_for]
        if len(goals) != 1:
            raise _Fail(f"task {task!r} has goal skills {goals}; it needs exactly one")
    for s in lib.skills:
        if s.is_goal and s.dim:
            raise _Fail(f"goal skill {s.name} has {s.dim} parameters; goal skills take none")
        unknown = [t for t in s.goal_for if t not in lib.tasks]
        if unknown:
            raise _Fail(f"goal skill {s.name} names unknown task {unknown[0]!r}")
    for name, members in env.task_mixtures.items():
        bad = [m for m in members if m not in lib.tasks]
        if bad or not members:
            raise _Fail(f"task mixture {name!r} draws {list(members)}, not library tasks")
    space = env.action_space
    if (space["skill"].n != lib.num_skills  # type: ignore[index]
            or space["params"].shape != (lib.max_params,)):  # type: ignore[index]
        raise _Fail(f"action_space {space} does not match the library's {lib.num_skills} "
                    f"skills and {lib.max_params} parameters")
    obs, _ = env.reset(seed=0)
    if not env.observation_space.contains(obs):
        raise _Fail("the reset observation is not in observation_space")
    state = env.state_vector()
    if state.shape != (env.state_dim,):
        raise _Fail(f"state_vector() has shape {state.shape}, state_dim says {env.state_dim}")
    if not np.all(np.isfinite(state)):
        raise _Fail(f"state_vector() holds NaN or infinite values: {state.tolist()}")
    skeletons = getattr(env, "skeletons", None)
    for task, plan in dict(skeletons or {}).items():
        if task not in lib.tasks:
            raise _Fail(f"skeletons name unknown task {task!r}")
        unknown = [n for n in plan if n not in lib.names]
        if unknown:
            raise _Fail(f"skeleton of {task!r} names unknown skill {unknown[0]!r}")
        if not plan or plan[-1] != lib.names[lib.goal_skill(task)]:
            raise _Fail(f"skeleton of {task!r} must end with its goal skill "
                        f"{lib.names[lib.goal_skill(task)]}")
    return f"{lib.num_skills} skills, tasks {', '.join(lib.tasks)}"


def check_pure_queries(env: SkillEnv, queries: int, seed: int, **_rest: Any) -> str:
    rng = np.random.default_rng(seed)
    episode = [seed]
    env.reset(seed=seed)
    afforded = 0
    for q in range(queries):
        if q and q % 10 == 0:
            _advance(env, rng, episode)
        before, obs_before = env.state_vector(), env._observe()
        action = _random_action(env, rng)
        afforded += bool(env.is_feasible(action))
        after = env.state_vector()
        if not _same(before, after):
            raise _Fail(f"query {q} ({_show(env, action)}) changed the state "
                        f"{_diff(before, after)}")
        changed = _obs_diff(obs_before, env._observe()) if q % 10 == 9 else None
        if changed:
            raise _Fail(f"query {q} ({_show(env, action)}) changed the observation: {changed}")
    return f"{queries} queries, {afforded} afforded"


def check_infeasible_steps(env: SkillEnv, queries: int, seed: int, **_rest: Any) -> str:
    rng = np.random.default_rng(seed + 1)
    episode = [seed]
    env.reset(seed=seed)
    tested = 0
    for q in range(queries):
        if q and q % 10 == 0:
            _advance(env, rng, episode)
        action = _random_action(env, rng)
        if env.is_feasible(action):
            continue
        before, steps = env._observe(), env.steps
        obs, reward, terminated, truncated, info = env.step(action)
        if info.get("feasible") is not False:
            raise _Fail(f"is_feasible said no to {_show(env, action)} but step reported "
                        f"feasible={info.get('feasible')!r}")
        changed = _obs_diff(before, obs)
        if changed:
            raise _Fail(f"infeasible step {_show(env, action)} changed the world: {changed}")
        if env.steps != steps + 1:
            raise _Fail(f"an infeasible step must cost one step; steps went {steps} -> "
                        f"{env.steps}")
        tested += 1
        if terminated or truncated:
            episode[0] += 1
            env.reset(seed=episode[0])
    if tested == 0:
        return f"no infeasible action among {queries} random draws (nothing to check)"
    return f"{tested} infeasible steps"


def check_goal_skills(env: SkillEnv, queries: int, seed: int, **_rest: Any) -> str:
    rng = np.random.default_rng(seed + 2)
    lib = env.library
    reached = 0
    for task in lib.tasks:
        g = lib.goal_skill(task)
        env.reset(seed=seed, options={"task": task})
        for q in range(max(1, queries // 10)):
            before = env.state_vector()
            answer: Any = env._feasible(g, np.zeros(lib.skills[g].dim))
            if not isinstance(answer, bool | np.bool_):
                raise _Fail(f"_feasible({lib.names[g]}, []) returned {answer!r}, not a bool "
                            f"(goal_reached({task!r}) calls it with an empty parameter vector)")
            query = env.is_feasible({"skill": g, "params": np.zeros(lib.max_params,
                                                                      np.float32)})
            if bool(query) != bool(env.goal_reached(task)):
                raise _Fail(f"goal_reached({task!r}) and is_feasible({lib.names[g]}) disagree")
            if not _same(before, env.state_vector()):
                raise _Fail(f"the goal query of {task!r} changed the state")
            reached += bool(answer)
            action = _random_action(env, rng)
            for _ in range(20):
                if env.is_feasible(action):
                    break
                action = _random_action(env, rng)
            reward, terminated, truncated, info = env.step(action)[1:]
            if bool(info.get("success")) != bool(env.goal_reached(env.task)) \
                    or reward != float(bool(info.get("success"))):
                raise _Fail(f"after {_show(env, action)} info['success']={info.get('success')} "
                            f"and reward {reward} but goal_reached={env.goal_reached(env.task)}")
            if terminated or truncated:
                env.reset(seed=seed + q + 1, options={"task": task})
    return f"goal reached at {reached} of the visited states"


def _episode(env: SkillEnv, seed: int, actions: list[dict[str, Any]] | None,
             rng: np.random.Generator) -> tuple[list[dict[str, Any]], list[Any]]:
    """An episode from ``reset(seed=seed)``: the actions given, or a walk drawing them."""
    obs, _ = env.reset(seed=seed)
    trace: list[Any] = [obs]
    taken: list[dict[str, Any]] = []
    done = False
    while not done and (actions is None or len(taken) < len(actions)):
        if actions is None:
            action = _random_action(env, rng)
            for _ in range(20):
                if env.is_feasible(action):
                    break
                action = _random_action(env, rng)
        else:
            action = actions[len(taken)]
        obs, reward, terminated, truncated, info = env.step(action)
        taken.append(action)
        trace.append((obs, reward, bool(info["feasible"])))
        done = terminated or truncated
    return taken, trace


def check_replay(env: SkillEnv, seed: int, episodes: int = 3, **_rest: Any) -> str:
    rng = np.random.default_rng(seed + 3)
    steps = 0
    for e in range(episodes):
        s = seed + 100 + e
        actions, first = _episode(env, s, None, rng)
        _episode(env, s + 1000, None, rng)  # something else in between
        second = _episode(env, s, actions, rng)[1]
        for t, (a, b) in enumerate(zip(first, second, strict=False)):
            obs_a, obs_b = (a, b) if t == 0 else (a[0], b[0])
            changed = _obs_diff(obs_a, obs_b)
            where = "after reset" if t == 0 else f"after step {t} ({_show(env, actions[t - 1])})"
            if changed:
                raise _Fail(f"seed {s}, {where}: two replays differ: {changed}")
            if t and a[1:] != b[1:]:
                raise _Fail(f"seed {s}, {where}: reward/feasible {a[1:]} then {b[1:]}")
        if len(first) != len(second):
            raise _Fail(f"seed {s}: the replay ended after {len(second) - 1} steps, the first "
                        f"run after {len(first) - 1}")
        steps += len(actions)
    return f"{episodes} episodes, {steps} steps"


def check_bad_actions(env: SkillEnv, **_rest: Any) -> str:
    lib = env.library
    good = np.zeros(lib.max_params, np.float32)
    bad: list[tuple[str, Any]] = [
        ("skill out of range", {"skill": lib.num_skills, "params": good}),
        ("negative skill", {"skill": -1, "params": good}),
        ("float skill", {"skill": 0.5, "params": good}),
        ("params of the wrong shape", {"skill": 0, "params": np.zeros(lib.max_params + 1)}),
        ("NaN params", {"skill": 0, "params": np.full(lib.max_params, np.nan)}),
        ("params outside [-1, 1]", {"skill": 0, "params": np.full(lib.max_params, 1.5)}),
        ("a missing key", {"skill": 0}),
        ("not a dict", [0, good]),
    ]
    env.reset(seed=0)
    before = env._observe()
    for what, action in bad:
        for name, call in (("step", env.step), ("is_feasible", env.is_feasible)):
            try:
                call(action)
            except InvalidActionError:
                continue
            except Exception as err:
                raise _Fail(f"{name} with {what} raised {type(err).__name__}, not "
                            "InvalidActionError") from None
            raise _Fail(f"{name} with {what} ({action!r}) raised nothing")
        changed = _obs_diff(before, env._observe())
        if changed:
            raise _Fail(f"a refused action ({what}) changed the world: {changed}")
    try:
        env.reset(seed=0, options={"task": "no-such-task"})
    except InvalidActionError:
        pass
    else:
        raise _Fail("reset with an unknown task raised nothing")
    return f"{len(bad)} kinds refused"


CHECKS: dict[str, Callable[..., str]] = {
    "gymnasium": check_gymnasium,
    "library": check_library,
    "pure-queries": check_pure_queries,
    "infeasible-steps": check_infeasible_steps,
    "goal-skills": check_goal_skills,
    "replay": check_replay,
    "bad-actions": check_bad_actions,
}


def check_env(env: SkillEnv, queries: int = 200, seed: int = 0) -> list[CheckResult]:
    """Run every check of the :class:`SkillEnv` contract on ``env`` (module docstring);
    ``queries`` random feasibility queries per query check. Never raises for a failed
    check: an exception inside one is its failure."""
    if not isinstance(env, SkillEnv):
        return [CheckResult("skill-env", False, f"{type(env).__name__} is not a daf SkillEnv")]
    out = []
    for name, check in CHECKS.items():
        try:
            out.append(CheckResult(name, True, check(env, queries=queries, seed=seed)))
        except _Fail as fail:
            out.append(CheckResult(name, False, str(fail)))
        except Exception as err:  # the env's own bug: report its first line
            first = (str(err).strip().splitlines() or [""])[0]
            out.append(CheckResult(name, False, f"raised {type(err).__name__}: {first}"))
    return out
