"""``daf check-env`` / ``daf.check_env``: passes the shipped domains, catches broken envs."""

from __future__ import annotations

import numpy as np
import pytest

import daf
from daf.cli import main
from daf.envs.synthetic import LockChainEnv


class MovingQueryEnv(LockChainEnv):
    """Broken: a feasibility query of knock(door) nudges the distractor (the shift of a
    gripper pose a collision query left behind)."""

    def _feasible(self, skill: int, native: np.ndarray) -> bool:
        if skill == self.num_locks + 1:
            self._distractor += 1.2e-3
        return super()._feasible(skill, native)


class NoisyReplayEnv(LockChainEnv):
    """Broken: opening a lock draws solver noise from an RNG nobody seeds."""

    noise = np.random.default_rng()

    def _execute(self, skill: int, native: np.ndarray) -> None:
        super()._execute(skill, native)
        self._distractor += float(self.noise.normal(0.0, 1.5e-4))


class InfeasibleStepMovesEnv(LockChainEnv):
    """Broken: step executes even what is not afforded (a wiggle moves the distractor)."""

    def step(self, action):  # type: ignore[no-untyped-def]
        self._distractor += 0.01
        return super().step(action)


class GoalCrashEnv(LockChainEnv):
    """Broken: _feasible indexes the parameters of every skill, goal skills included."""

    def _feasible(self, skill: int, native: np.ndarray) -> bool:
        if float(native[0]) > 2.0:  # IndexError for the goal skill's empty vector
            return False
        return super()._feasible(skill, native)


def by_name(env: object, queries: int = 40) -> dict[str, daf.CheckResult]:
    return {r.name: r for r in daf.check_env(env, queries=queries)}  # type: ignore[arg-type]


def test_the_lock_chain_passes_every_check() -> None:
    results = daf.check_env(daf.make("synthetic"), queries=40)
    assert [r.name for r in results] == ["gymnasium", "library", "pure-queries",
                                         "infeasible-steps", "goal-skills", "replay",
                                         "bad-actions"]
    assert all(r.ok for r in results), [r.line() for r in results if not r.ok]


@pytest.mark.parametrize("target", ["synthetic", "tool-use", "kitchen", "daf/LockChain-v0"])
def test_check_env_exits_0_on_each_shipped_domain(
        target: str, capsys: pytest.CaptureFixture[str]) -> None:
    assert main(["check-env", target, "--queries", "20"]) == 0
    out = capsys.readouterr().out.splitlines()
    assert len(out) == 8 and all(" ok" in line for line in out[:7]), out
    assert out[-1] == f"{target}: 7 of 7 checks passed"


def test_a_query_that_moves_the_world_fails_with_its_counterexample(
        capsys: pytest.CaptureFixture[str]) -> None:
    failed = {n: r for n, r in by_name(MovingQueryEnv()).items() if not r.ok}
    assert "pure-queries" in failed
    assert "knock(door)" in failed["pure-queries"].detail
    assert "0.0012" in failed["pure-queries"].detail  # how far it moved
    assert main(["check-env", f"{__name__}:MovingQueryEnv", "--queries", "40"]) == 1
    lines = capsys.readouterr().out.splitlines()
    bad = [line for line in lines if "FAILED" in line]
    assert bad and bad[0].startswith("pure-queries      FAILED: query ")
    assert lines[-1].endswith("checks passed") and "7 of 7" not in lines[-1]


def test_same_seed_replays_that_differ_fail(capsys: pytest.CaptureFixture[str]) -> None:
    failed = {n: r for n, r in by_name(NoisyReplayEnv()).items() if not r.ok}
    assert "replay" in failed and "pure-queries" not in failed, failed
    assert "two replays differ" in failed["replay"].detail
    assert main(["check-env", f"{__name__}:NoisyReplayEnv", "--queries", "20"]) == 1
    assert any(line.startswith("replay            FAILED: seed ")
               for line in capsys.readouterr().out.splitlines())


def test_an_infeasible_step_that_changes_the_world_fails() -> None:
    failed = {n: r for n, r in by_name(InfeasibleStepMovesEnv()).items() if not r.ok}
    assert "infeasible-steps" in failed
    assert "changed the world" in failed["infeasible-steps"].detail


def test_a_goal_skill_the_feasibility_hook_cannot_answer_fails() -> None:
    failed = {n: r for n, r in by_name(GoalCrashEnv()).items() if not r.ok}
    assert "goal-skills" in failed
    assert failed["goal-skills"].detail.startswith("raised IndexError")


@pytest.mark.parametrize(("target", "message"), [
    ("no_such_pkg.envs:MyEnv", "no module named 'no_such_pkg'"),
    ("daf.envs.synthetic:Nope", "has no 'Nope'; its SkillEnv classes: LockChainEnv"),
    ("daf.envs.synthetic:in_bin", "has no 'in_bin'"),
    ("daf.envs.synthetic:SkillLibrary", "SkillLibrary is not a subclass"),
    ("CartPole-v1", "CartPole-v1"),
    ("nonsense", "unknown"),
])
def test_a_bad_target_is_one_line(target: str, message: str,
                                  capsys: pytest.CaptureFixture[str]) -> None:
    assert main(["check-env", target]) == 2
    err = capsys.readouterr().err
    assert err.count("\n") == 1 and message in err, err
    assert "package.module:Class" in err


def test_bad_kwargs_are_one_line(capsys: pytest.CaptureFixture[str]) -> None:
    assert main(["check-env", "synthetic", "--kwargs", '{"colour": 3}']) == 2
    assert main(["check-env", "synthetic", "--kwargs", "[1]"]) == 2
    err = capsys.readouterr().err.splitlines()
    assert len(err) == 2 and "colour" in err[0] and "JSON object" in err[1]
