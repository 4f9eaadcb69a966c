from __future__ import annotations

import math
from collections.abc import Callable
from dataclasses import replace
from pathlib import Path

import numpy as np
import pytest
import torch

import daf
from daf.experiments.heatmaps import (
    HeatmapConfig,
    cell_corners_world,
    grasp_grid,
    plan_score_heatmaps,
    plan_scores,
)
from daf.planning import PlannerConfig

BIG = 30.0


class OneLockOracle:
    """Perfect model of a 1-lock chain with the window centred at native 0.5."""

    def __init__(self, num_skills: int, goal: int) -> None:
        self.num_skills = num_skills
        self.goal = goal

    def encode(self, obs: torch.Tensor) -> torch.Tensor:
        return obs[:, :1]

    def initial(self, z: torch.Tensor) -> torch.Tensor:
        return z

    def latent(self, s: torch.Tensor) -> torch.Tensor:
        return s

    def transition(self, s: torch.Tensor, skill: torch.Tensor, params: torch.Tensor
                   ) -> torch.Tensor:
        return torch.maximum(s, (skill == 0).float()[:, None])

    def affordance_logits(self, z: torch.Tensor, skill: torch.Tensor, params: torch.Tensor
                          ) -> torch.Tensor:
        opened = z[:, 0] > 0.5
        in_window = params[:, 0].abs() <= 0.2  # normalised angle 0 = native 0.5
        ok = torch.where(skill == 0, ~opened & in_window, torch.ones_like(opened))
        ok = torch.where(skill == self.goal, opened, ok)
        return torch.where(ok, BIG, -BIG)

    def proposal_logits(self, z: torch.Tensor) -> torch.Tensor:
        return torch.zeros(z.shape[0], self.num_skills)


def test_plan_scores_are_high_only_where_the_first_step_is_afforded() -> None:
    env = daf.make("synthetic", num_locks=1)
    lib = env.library
    goal = lib.goal_skill("chain")
    model = OneLockOracle(lib.num_skills, goal)
    first = np.zeros((3, lib.max_params), dtype=np.float32)
    first[:, 0] = [0.0, 0.9, -0.9]  # in the window, outside, outside
    gen = torch.Generator().manual_seed(0)
    obs = np.zeros(3, dtype=np.float32)
    scores = plan_scores(model, "daf", lib, PlannerConfig(horizon=3, length_penalty=0.0),  # type: ignore[arg-type]
                         obs, "chain", 0, first, 16, gen)
    assert scores[0] == pytest.approx(1.0, abs=1e-6)
    assert scores[1] < 1e-6 and scores[2] < 1e-6
    env.close()


def test_grasp_grid_maps_to_world_through_the_tool_yaw() -> None:
    env = daf.make("tool-use", task="red")
    lib = env.library
    k = lib.index("grasp(tool)")
    params = grasp_grid(lib, k, 4, z=0.5)
    assert params.shape == (4, 4, lib.max_params)
    assert params[0, 0, 0] == pytest.approx(-0.75) and params[3, 0, 0] == pytest.approx(0.75)
    assert params[0, 3, 1] == pytest.approx(0.75) and np.all(params[..., 2] == 0.5)
    spec = lib.skills[k]
    wx, wy = cell_corners_world(lib, k, 4, (1.0, 2.0), math.pi / 2)
    # yaw 90 degrees: the tool frame's +x is world +y, its +y is world -x
    assert wy[-1, 0] - wy[0, 0] == pytest.approx(spec.high[0] - spec.low[0])
    assert wx[0, -1] - wx[0, 0] == pytest.approx(-(spec.high[1] - spec.low[1]))
    assert wx[0, 0] == pytest.approx(1.0 - spec.low[1]) and wy[0, 0] == pytest.approx(
        2.0 + spec.low[0])
    env.close()


def test_heatmaps_of_both_methods_are_written(
        tiny_snapshot: Callable[[Path, str, int], Path], tmp_path: Path) -> None:
    snaps = {
        "DAF": [tiny_snapshot(tmp_path / "d400.pt", "tool-use-paper", 400),
                tiny_snapshot(tmp_path / "d200.pt", "tool-use-paper", 200)],
        "GC-PlaNet": [tiny_snapshot(tmp_path / "g200.pt", "tool-use-gcplanet", 200)],
    }
    out = plan_score_heatmaps(snaps, tmp_path / "fig" / "plan_scores.png",
                              HeatmapConfig(grid=6, continuations=4))
    assert out.stat().st_size > 20_000


def test_heatmaps_redraw_from_their_cache_until_a_snapshot_changes(
        tiny_snapshot: Callable[[Path, str, int], Path],
    tmp_path: Path, count_calls: Callable[[object, str], list[int]]
) -> None:
    import daf.experiments.heatmaps as H

    snaps = {"DAF": [tiny_snapshot(tmp_path / "d200.pt", "tool-use-paper", 200)]}
    cfg = HeatmapConfig(grid=4, continuations=2)
    cache = tmp_path / "plan_scores.npz"
    real = H._panels
    calls = count_calls(H, "_panels")
    plan_score_heatmaps(snaps, tmp_path / "a.png", cfg, cache=cache)
    assert len(calls) == 1 and cache.is_file()
    panels, scenes = real(snaps, cfg)
    key = H._key(snaps, cfg)
    loaded = H.load_panels(cache, key)
    assert loaded is not None
    for got, want in zip(loaded[0], panels, strict=True):
        assert (got.label, got.task, got.episodes) == (want.label, want.task, want.episodes)
        np.testing.assert_allclose(got.scores, want.scores)
    for task, (img, extent, wx, wy) in scenes.items():
        c_img, c_extent, c_wx, c_wy = loaded[1][task]
        assert np.array_equal(c_img, img) and c_extent == pytest.approx(extent)
        np.testing.assert_allclose(c_wx, wx) and np.testing.assert_allclose(c_wy, wy)
    # the same snapshots and settings: drawn from the cache, same picture
    plan_score_heatmaps(snaps, tmp_path / "b.png", cfg, cache=cache)
    assert len(calls) == 1
    assert (tmp_path / "a.png").read_bytes() == (tmp_path / "b.png").read_bytes()
    # asked to, another setting, a changed snapshot file, a torn cache: computed again
    plan_score_heatmaps(snaps, tmp_path / "c.png", cfg, cache=cache, recompute=True)
    assert len(calls) == 2
    plan_score_heatmaps(snaps, tmp_path / "c.png", replace(cfg, continuations=3), cache=cache)
    assert len(calls) == 3 and H.load_panels(cache, key) is None
    tiny_snapshot(tmp_path / "d200.pt", "tool-use-paper", 201)
    plan_score_heatmaps(snaps, tmp_path / "c.png", cfg, cache=cache)
    assert len(calls) == 4
    cache.write_bytes(cache.read_bytes()[:100])
    plan_score_heatmaps(snaps, tmp_path / "c.png", cfg, cache=cache)
    assert len(calls) == 5 and H.load_panels(cache, H._key(snaps, cfg)) is not None
