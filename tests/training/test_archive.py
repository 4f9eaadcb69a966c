"""Archive starts (Go-Explore's "return, then explore"), on the lock chain and in Tool-Use."""

from __future__ import annotations

from dataclasses import replace
from pathlib import Path

import numpy as np
import pytest
import torch
from test_loop import tiny

from daf.agents import make_oracle
from daf.envs.synthetic import LockChainEnv
from daf.envs.tool_use import ToolUseEnv
from daf.planning import RandomSkillPolicy
from daf.planning.explore import FeasibleWalk
from daf.training import load_checkpoint, resume, train
from daf.training.archive import CellArchive
from daf.training.collector import SerialCollector
from daf.training.config import ConfigError
from daf.training.logger import read_csv
from daf.training.loop import Trainer


def test_the_archive_keeps_the_shortest_path_and_counts_visits() -> None:
    archive = CellArchive(1.0)
    long = [(0, [0.1]), (3, [0.2]), (1, [0.3])]
    assert archive.observe("chain", (2,), 7, "chain", long, 10)
    assert not archive.observe("chain", (2,), 8, "chain", long[1:], 10)
    cell = archive.cells["chain:2"]
    assert (cell.seed, cell.actions, cell.visits) == (8, [(3, [0.2]), (1, [0.3])], 2)
    # a path as long as the task horizon is not kept (no step would be left for the goal)
    assert not archive.observe("chain", (3,), 9, "chain", long, 3)
    assert "chain:3" not in archive.cells
    archive.observe("chain", (2,), 9, "chain", long, 10)
    assert archive.cells["chain:2"].seed == 8  # not shorter: the kept path stays
    copy = CellArchive(1.0)
    copy.load(archive.state())
    assert copy.cells == archive.cells


def test_rarely_visited_cells_are_drawn_most() -> None:
    archive = CellArchive(1.0)
    archive.observe("chain", (0,), 1, "chain", [], 10)
    for _ in range(99):
        archive.observe("chain", (0,), 1, "chain", [], 10)
    archive.observe("chain", (1,), 2, "chain", [(0, [0.5])], 10)
    drawn = [archive.draw(seed) for seed in range(200)]
    rare = sum(c is archive.cells["chain:1"] for c in drawn if c is not None)
    assert rare > 150  # weights 1/sqrt(2) against 1/sqrt(101): about 88% of draws
    assert archive.started == 200
    assert all(CellArchive(0.0, archive.cells).draw(s) is None for s in range(50))
    assert CellArchive(1.0).draw(0) is None  # empty


def test_episodes_return_to_archived_cells_and_explore_deeper() -> None:
    """A random policy on a 6-lock chain: with archive starts it gets further than from the
    start state every time, and a returned episode replays its path first."""
    def deepest(archive: CellArchive | None) -> tuple[int, list[int]]:
        env = LockChainEnv(num_locks=6, window=0.3, step_budget=12)
        collector = SerialCollector(env, record_goal_step=False, archive=archive)
        policy = RandomSkillPolicy(env.library, np.random.default_rng(0))
        episodes = collector.collect(policy, list(range(300)))
        return max(int(e.obs[-1][:6].sum()) for e in episodes), [
            int(e.obs[0][:6].sum()) for e in episodes]

    plain, _ = deepest(None)
    archive = CellArchive(0.8)
    deep, first_rows = deepest(archive)
    assert deep >= plain + 2, (plain, deep)
    assert archive.started > 150
    assert max(archive.cells) == f"chain:{max(int(k.split(':')[1]) for k in archive.cells)}"
    # the first row of every episode is a start state: the path is replayed as rows
    assert set(first_rows) == {0}
    # goal states are never archived: a return there would end the episode on arrival
    assert "chain:6" not in archive.cells and "chain:5" in archive.cells
    # every kept path replays, from its seed, to its cell
    env = LockChainEnv(num_locks=6, window=0.3, step_budget=12)
    for key, cell in archive.cells.items():
        env.reset(seed=cell.seed, options={"task": cell.reset_task})
        for skill, params in cell.actions:
            _, _, _, _, info = env.step({"skill": skill, "params": np.asarray(params, np.float32)})
            assert info["feasible"]
        assert CellArchive.key(env.task, env.exploration_cell()) == key


def test_tool_use_cells_name_the_progress_of_each_cube() -> None:
    """(held, red, blue) before and after the oracle has put red on the target."""
    env = ToolUseEnv(task="stack", render_mode=None)
    obs, info = env.reset(seed=4)
    assert env.exploration_cell() == (0, 0, 0)  # nothing held, red beyond the wall, blue in
    _, _, reached = make_oracle("tool-use", 0).play(env, obs, info, "red", 8)
    assert reached and env.exploration_cell() == (0, 2, 0)
    env.close()


def test_archive_runs_resume_as_if_never_stopped(tmp_path: Path) -> None:
    cfg = replace(tiny(), loop=replace(tiny().loop, archive_prob=0.5))
    full, cut = tmp_path / "full", tmp_path / "cut"
    train(cfg, full)
    train(cfg, cut, stop_after=16)
    resume(cut)
    rows = [{k: v for k, v in r.items() if k != "wall_s"} for r in read_csv(full / "train.csv")]
    assert rows == [{k: v for k, v in r.items() if k != "wall_s"}
                    for r in read_csv(cut / "train.csv")]
    assert sum(int(r["archive_starts"]) for r in rows) > 0
    a, b = (load_checkpoint(d / "checkpoints" / "latest.pt") for d in (full, cut))
    assert a.archive == b.archive and a.archive is not None
    for name, tensor in a.model.items():
        assert torch.equal(tensor, b.model[name]), name


def test_archive_starts_need_cells_and_a_probability(tmp_path: Path) -> None:
    from daf.envs.base import SkillEnv

    class NoCells(LockChainEnv):
        exploration_cell = SkillEnv.exploration_cell  # type: ignore[assignment]

    cfg = replace(tiny(), loop=replace(tiny().loop, archive_prob=0.5))
    with pytest.raises(ConfigError, match="needs exploration cells, which NoCells does not"):
        Trainer(cfg, tmp_path / "run", env=NoCells(num_locks=3, window=0.4, step_budget=12))
    with pytest.raises(ConfigError, match=r"loop.archive_prob must be in \[0, 1\]"):
        train(replace(cfg, loop=replace(cfg.loop, archive_prob=1.5)), tmp_path / "bad")


def test_tool_use_replays_reach_their_cells_exactly() -> None:
    """In the physics domain too a return replays its path: every reset builds a fresh world
    and each RRT query has its own seed, so nothing of the episodes run before matters."""
    env = ToolUseEnv(task="stack", render_mode=None)
    archive = CellArchive(0.7)
    collector = SerialCollector(env, record_goal_step=False, archive=archive)
    rng = np.random.default_rng(3)
    collector.collect(FeasibleWalk(env.library, rng, env.is_feasible), list(range(10)))
    assert archive.started >= 3 and archive.replays_cut == 0
    deep = [(k, c) for k, c in archive.cells.items() if len(c.actions) >= 2]
    assert deep
    for key, cell in deep:
        env.reset(seed=cell.seed, options={"task": cell.reset_task})
        for skill, params in cell.actions:
            _, _, _, _, info = env.step({"skill": skill, "params": np.asarray(params, np.float32)})
            assert info["feasible"]
        assert CellArchive.key(env.task, env.exploration_cell()) == key
    env.close()


