"""The seed ranges: disjoint, and no allowed run's training or validation seeds reach test."""

from __future__ import annotations

from dataclasses import replace
from pathlib import Path

import numpy as np
import pytest

from daf.configs import CONFIGS, get_config
from daf.experiments.calibration import CalibrationConfig
from daf.experiments.sweeps import EXPERIMENTS
from daf.training import ConfigError
from daf.training.config import SEED_LIMIT, LoopConfig
from daf.training.loop import Trainer
from daf.training.seeds import CALIBRATION, SPLITS, TEST, VALIDATION, eval_seed_error
from daf.training.validation import validate


def test_the_ranges_are_disjoint_and_in_order() -> None:
    ranges = [VALIDATION, CALIBRATION, TEST]
    for a, b in zip(ranges, ranges[1:], strict=False):
        assert a.stop <= b.first
    assert TEST.stop <= SEED_LIMIT
    assert SPLITS == {"validation": VALIDATION, "test": TEST}
    assert LoopConfig().eval_seed == VALIDATION.first
    assert CalibrationConfig().seed == CALIBRATION.first
    assert TEST.seeds(3) == [3_000_000, 3_000_001, 3_000_002]
    assert 2_999_999 not in TEST and 3_000_000 in TEST and 4_000_000 not in TEST


def _seed_ranges(cfg_eval_seed: int, eval_episodes: int) -> tuple[range, range]:
    """Training seeds are drawn from [0, eval_seed) (Trainer._train_seeds); validation
    episodes play eval_seed .. eval_seed + eval_episodes - 1."""
    return range(0, cfg_eval_seed), range(cfg_eval_seed, cfg_eval_seed + eval_episodes)


@pytest.mark.parametrize("name", sorted(CONFIGS))
def test_no_named_configuration_reaches_the_test_seeds(name: str) -> None:
    cfg = get_config(name)
    validate(cfg)
    # the largest budget any experiment gives this configuration: the seeds' ranges do not
    # depend on it, the training seeds stay below eval_seed however many are drawn
    budgets = [exp.budget(m) for exp in EXPERIMENTS.values() for m in exp.methods
               if exp.methods[m] == name] or [cfg.loop.total_episodes]
    validate(replace(cfg, loop=replace(cfg.loop, total_episodes=max(budgets))))
    train, valid = _seed_ranges(cfg.loop.eval_seed, cfg.loop.eval_episodes)
    assert train.stop <= TEST.first and valid.stop <= TEST.first
    assert valid.start >= VALIDATION.first and valid.stop <= VALIDATION.stop


@pytest.mark.parametrize("name", sorted(EXPERIMENTS))
def test_no_experiment_run_reaches_the_test_seeds(name: str) -> None:
    exp = EXPERIMENTS[name]
    for method in exp.methods:
        cfg = exp.config(method)  # the named configuration with the experiment's overrides
        validate(replace(cfg, loop=replace(cfg.loop, total_episodes=exp.budget(method))))
        train, valid = _seed_ranges(cfg.loop.eval_seed, cfg.loop.eval_episodes)
        assert train.stop <= TEST.first and valid.stop <= VALIDATION.stop


def test_any_accepted_eval_seed_keeps_training_and_validation_below_test() -> None:
    base = get_config("synthetic-fast")
    rng = np.random.default_rng(0)
    firsts = [*rng.integers(1, SEED_LIMIT, size=200), 1, TEST.first - 20, TEST.first - 19,
              TEST.first, TEST.first + 5, SEED_LIMIT - 1]
    accepted = 0
    for first in firsts:
        for episodes in (0, 1, 20, 1000):
            cfg = replace(base, loop=replace(base.loop, eval_seed=int(first),
                                             eval_episodes=episodes))
            try:
                validate(cfg)
            except ConfigError as err:
                assert "test seeds start there" in str(err) and "\n" not in str(err)
                assert int(first) + episodes > TEST.first
                continue
            accepted += 1
            train, valid = _seed_ranges(int(first), episodes)
            assert max(train) < TEST.first and (not valid or max(valid) < TEST.first)
    assert accepted > 4  # the boundary cases below the test seeds were accepted


def test_refused_eval_seed_is_one_line() -> None:
    assert eval_seed_error(TEST.first - 20, 20) is None
    message = eval_seed_error(TEST.first - 20, 21)
    assert message == ("loop.eval_seed + loop.eval_episodes must be at most 3_000_000 (the "
                       "test seeds start there), got 2999980 + 21")


def test_the_training_seeds_drawn_stay_below_eval_seed(tmp_path: Path) -> None:
    cfg = get_config("synthetic-fast")
    cfg = replace(cfg, loop=replace(cfg.loop, eval_seed=TEST.first - cfg.loop.eval_episodes))
    trainer = Trainer(cfg, tmp_path / "run")
    seeds = trainer._train_seeds(50_000)  # more episodes than any budget
    assert max(seeds) < cfg.loop.eval_seed <= TEST.first - cfg.loop.eval_episodes
    assert max(seeds) > 0.99 * cfg.loop.eval_seed  # the draw does span its range
