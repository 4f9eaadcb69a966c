"""scripts/probe_stack_failures.py: its classes of a stack episode, on the cells an oracle
episode passes through and on prefixes of them (how far a failed episode got)."""

from __future__ import annotations

import pytest
from script_loader import load_script

from daf.agents.oracle import ToolUseOracle
from daf.envs.tool_use import ToolUseEnv


@pytest.fixture(scope="module")
def oracle_cells() -> tuple[list[tuple[int, ...]], bool]:
    """The exploration cells of one oracle stack episode, before and after every step."""
    env = ToolUseEnv(task="stack", render_mode=None)
    obs, info = env.reset(seed=3)
    oracle = ToolUseOracle(seed=0)
    oracle.reset(env, obs, info)
    cells, done = [env.exploration_cell()], False
    while not done:
        obs, _, terminated, truncated, info = env.step(oracle.act(obs, info))
        cells.append(env.exploration_cell())
        done = terminated or truncated
    env.close()
    return cells, bool(info["success"])


def test_each_prefix_of_an_oracle_stack_episode_is_classed_by_its_furthest_stage(
    oracle_cells: tuple[list[tuple[int, ...]], bool],
) -> None:
    classify = load_script("probe_stack_failures").classify
    cells, success = oracle_cells
    assert success and classify(cells, True) == "success"
    red_on = next(k for k, c in enumerate(cells) if c[1] == 2)
    blue_out = next(k for k, c in enumerate(cells) if c[2] >= 1)
    blue_held = next(k for k, c in enumerate(cells) if c[0] == 3)
    assert red_on < blue_out < blue_held  # the skeleton's order: red first, then poke blue
    assert classify(cells[:red_on], False) == "red-not-on-target"
    assert classify(cells[: red_on + 1], False) == "blue-not-out"
    assert classify(cells[: blue_out + 1], False) == "blue-not-held"
    assert classify(cells[: blue_held + 1], False) == "blue-not-on-red"
    # red knocked off the target after it was there: the class says so
    lost = (cells[blue_out][0], 1, cells[blue_out][2])
    assert classify([*cells[: blue_out + 1], lost], False) == "blue-not-held red-lost"


def test_blue_held_before_red_reached_the_target_does_not_count() -> None:
    classify = load_script("probe_stack_failures").classify
    # blue poked out and held first, then dropped; red reaches the target afterwards and
    # blue is not held again
    cells = [(0, 0, 0), (1, 0, 0), (1, 0, 1), (3, 0, 1), (0, 0, 1), (1, 1, 1), (0, 2, 1)]
    assert classify(cells, False) == "blue-not-held"
