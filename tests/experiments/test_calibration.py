from __future__ import annotations

import json
from collections.abc import Callable
from dataclasses import replace
from pathlib import Path

import numpy as np
import pytest
import torch

import daf
from daf.configs import get_config as preset
from daf.envs.synthetic import LockChainEnv
from daf.experiments.calibration import (
    CalibrationConfig,
    bootstrap_ece,
    calibration_figure,
    plan_completes,
    reliability,
)
from daf.models import DAFModel
from daf.planning.shooting import Plan
from daf.training.checkpoint import PolicyFile, save_policy


def test_bootstrap_interval_of_the_ece_shrinks_with_more_pairs() -> None:
    rng = np.random.default_rng(0)

    def interval(n: int) -> tuple[float, float]:
        preds = rng.uniform(0, 1, n)
        outs = (rng.uniform(0, 1, n) < preds).astype(float)  # calibrated by construction
        return bootstrap_ece(preds, outs, bins=10, draws=300)

    lo_small, hi_small = interval(50)
    lo_big, hi_big = interval(5000)
    assert 0 <= lo_small < hi_small and 0 <= lo_big < hi_big
    assert hi_big - lo_big < 0.3 * (hi_small - lo_small)
    assert hi_big < 0.05  # a calibrated predictor's ECE goes to 0 with the number of pairs


def test_ece_of_a_hand_made_example() -> None:
    preds = np.array([0.1, 0.1, 0.9, 0.9, 1.0, 0.5])
    outs = np.array([0.0, 1.0, 1.0, 1.0, 1.0, 0.0])
    rel = reliability(preds, outs, bins=2)
    # bin [0, .5): 0.1, 0.1 -> rate .5, gap .4; bin [.5, 1]: .9, .9, 1, .5 -> mean .825,
    # rate .75, gap .075; ECE = 2/6 * .4 + 4/6 * .075 = 0.1833...
    assert rel.counts.tolist() == [2, 4]
    assert rel.mean_prediction == pytest.approx([0.1, 0.825])
    assert rel.completion_rate == pytest.approx([0.5, 0.75])
    assert rel.ece == pytest.approx(2 / 6 * 0.4 + 4 / 6 * 0.075)
    perfect = reliability(np.array([0.0, 1.0, 1.0]), np.array([0.0, 1.0, 1.0]), bins=10)
    assert perfect.ece == 0.0 and np.isnan(perfect.mean_prediction[5])
    with pytest.raises(ValueError, match=r"\[0, 1\]"):
        reliability(np.array([1.5]), np.array([1.0]))


def _env() -> LockChainEnv:
    env = daf.make("synthetic", num_locks=2)
    assert isinstance(env, LockChainEnv)
    return env


def test_plan_completes_checks_every_step_from_the_replayed_state() -> None:
    env = _env()
    lib = env.library
    env.reset(seed=3)
    centres = env.window_centres()
    good = [lib.from_native(k, [centres[k]]) for k in range(2)]
    bad = lib.from_native(1, [float(np.clip(centres[1] + 0.4, 0, 1))])
    goal = lib.goal_skill("chain")
    zero = np.zeros(lib.max_params, dtype=np.float32)

    def plan(skills: tuple[int, ...], params: list[np.ndarray]) -> Plan:
        return Plan(skills[0], params[0], skills, 0.5, np.stack(params))

    assert plan_completes(env, 3, "chain", [], plan((0, 1, goal), [good[0], good[1], zero]))
    assert not plan_completes(env, 3, "chain", [], plan((0, 1, goal), [good[0], bad, zero]))
    assert not plan_completes(env, 3, "chain", [], plan((1, goal), [good[1], zero]))
    # after lock 0 was opened in the episode, the rest of the chain completes
    history = [{"skill": 0, "params": good[0]}]
    assert plan_completes(env, 3, "chain", history, plan((1, goal), [good[1], zero]))
    env.close()


def test_calibration_figure_writes_png_and_json(tmp_path: Path) -> None:
    cfg = preset("synthetic-fast")
    torch.manual_seed(0)
    cfg = replace(cfg, env=replace(cfg.env, kwargs={"num_locks": 2, "window": 0.4}),
                  planner=replace(cfg.planner, num_samples=64, horizon=4))
    env = daf.make("synthetic", num_locks=2, window=0.4)
    shape = (4,)
    model = DAFModel(env.library, shape, cfg.model)
    snap = tmp_path / "model_000100.pt"
    save_policy(snap, PolicyFile(cfg, env.library, shape, model.state_dict(), 100))
    rel = calibration_figure(snap, tmp_path / "cal.png", tmp_path / "cal.json",
                             CalibrationConfig(episodes=2, bins=5))
    assert (tmp_path / "cal.png").stat().st_size > 5000
    record = json.loads((tmp_path / "cal.json").read_text())
    assert record["ece"] == pytest.approx(rel.ece) and 0.0 <= rel.ece <= 1.0
    assert record["pairs"] == int(rel.counts.sum()) >= 2 and record["episodes"] == 100
    env.close()


def test_calibration_redraws_from_its_pairs_until_the_snapshot_changes(
    tmp_path: Path, count_calls: Callable[[object, str], list[int]]
) -> None:
    import daf.experiments.calibration as C

    cfg = preset("synthetic-fast")
    cfg = replace(cfg, env=replace(cfg.env, kwargs={"num_locks": 2, "window": 0.4}),
                  planner=replace(cfg.planner, num_samples=64, horizon=4))
    env = daf.make("synthetic", num_locks=2, window=0.4)
    shape = (4,)
    snap = tmp_path / "model_000100.pt"

    def write(seed: int) -> None:
        torch.manual_seed(seed)
        model = DAFModel(env.library, shape, cfg.model)
        save_policy(snap, PolicyFile(cfg, env.library, shape, model.state_dict(), 100))

    write(0)
    calls = count_calls(C, "collect_pairs")
    small = CalibrationConfig(episodes=2, bins=5)
    out_json = tmp_path / "cal.json"
    first = calibration_figure(snap, tmp_path / "a.png", out_json, small)
    record = json.loads(out_json.read_text())
    assert len(record["predictions"]) == len(record["outcomes"]) == record["pairs"]
    again = calibration_figure(snap, tmp_path / "b.png", out_json, small)
    assert len(calls) == 1 and again.ece == first.ece
    assert (tmp_path / "a.png").read_bytes() == (tmp_path / "b.png").read_bytes()
    calibration_figure(snap, tmp_path / "b.png", out_json, small, recompute=True)
    assert len(calls) == 2
    calibration_figure(snap, tmp_path / "b.png", out_json, replace(small, episodes=1))
    assert len(calls) == 3
    write(1)
    calibration_figure(snap, tmp_path / "b.png", out_json, replace(small, episodes=1))
    assert len(calls) == 4
    out_json.write_text("{not json")
    calibration_figure(snap, tmp_path / "b.png", out_json, replace(small, episodes=1))
    assert len(calls) == 5 and json.loads(out_json.read_text())["pairs"] >= 1
    env.close()
