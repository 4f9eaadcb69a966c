"""``daf check-env``: does an env keep the SkillEnv contract?"""

from __future__ import annotations

import json
from dataclasses import dataclass

import tyro

from daf.errors import DafError


@dataclass(frozen=True)
class CheckEnv:
    """Check that an env keeps the SkillEnv contract (pure feasibility queries, replays, ...).

    TARGET is a registered domain (tool-use, kitchen, synthetic), a Gymnasium id, or an
    import path package.module:Class (the current directory is on the import path). One
    line per check, ok or the first counterexample; exit status 0 only when all pass."""

    target: tyro.conf.Positional[str]
    """The env: a domain, a Gymnasium id or package.module:Class."""
    kwargs: str = "{}"
    """Keyword arguments of the env's constructor, a JSON object (e.g. '{"obs": "image"}')."""
    task: str | None = None
    """The task to build the env for (default: the env's own default)."""
    queries: int = 200
    """Random feasibility queries per query check."""
    seed: int = 0
    """Seed of the checks' episodes and random actions."""


def run_check_env(cmd: CheckEnv) -> int:
    from daf.envs.checker import check_env
    from daf.envs.registry import make

    try:
        kwargs = json.loads(cmd.kwargs)
    except json.JSONDecodeError as err:
        raise DafError(f"--kwargs must be a JSON object, got {cmd.kwargs!r} ({err.msg})") from None
    if not isinstance(kwargs, dict):
        raise DafError(f"--kwargs must be a JSON object, got {cmd.kwargs!r}")
    if cmd.queries < 1:
        raise DafError(f"--queries must be at least 1, got {cmd.queries}")
    if cmd.task is not None:
        kwargs["task"] = cmd.task
    try:
        env = make(cmd.target, **kwargs)
    except TypeError as err:
        if "argument" not in str(err):
            raise
        raise DafError(f"{cmd.target} does not take the arguments {sorted(kwargs)}: "
                       f"{err}") from None
    try:
        results = check_env(env, queries=cmd.queries, seed=cmd.seed)
    finally:
        env.close()
    for r in results:
        print(r.line())
    failed = sum(not r.ok for r in results)
    print(f"{cmd.target}: {len(results) - failed} of {len(results)} checks passed")
    return 0 if failed == 0 else 1
