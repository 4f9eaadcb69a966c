from __future__ import annotations

from dataclasses import replace
from pathlib import Path

import pytest

from daf.configs import get_config as preset
from daf.planning import PlannerConfig
from daf.training import ConfigError, RunConfig, config_from_dict, train
from daf.training.config import OptimConfig, config_to_dict
from daf.training.validation import validate


@pytest.mark.parametrize(
    "cfg, message",
    [
        (replace(RunConfig(), optim=OptimConfig(batch_size=-1)), "optim.batch_size"),
        (replace(RunConfig(), optim=OptimConfig(overshoot=0)), "optim.overshoot"),
        (replace(RunConfig(), optim=OptimConfig(lr=0.0)), "optim.lr"),
        (replace(RunConfig(), planner=PlannerConfig(num_samples=-5)), "planner.num_samples"),
    ],
)


def test_bad_sizes_raise_a_config_error_naming_the_field(cfg: RunConfig, message: str) -> None:
    with pytest.raises(ConfigError, match=message):
        validate(cfg)


def test_negative_loop_sizes_are_rejected(tmp_path: Path) -> None:
    cfg = preset("synthetic-fast")
    bad = replace(cfg, loop=replace(cfg.loop, rollouts_per_iter=-2))
    with pytest.raises(ConfigError, match="loop.rollouts_per_iter must be a positive int"):
        train(bad, tmp_path / "run")
    assert not (tmp_path / "run").exists()


def test_planning_horizon_shorter_than_the_skeleton_is_rejected(tmp_path: Path) -> None:
    cfg = preset("synthetic-fast")  # 3 locks: a 4-step skeleton
    short = replace(cfg, planner=replace(cfg.planner, horizon=3))
    with pytest.raises(ConfigError, match="planner.horizon=3 is shorter than the 4-step"):
        train(short, tmp_path / "run")


def test_unknown_env_and_fields_are_reported() -> None:
    cfg = preset("synthetic-fast")
    with pytest.raises(ConfigError, match="unknown env 'mars'"):
        train(replace(cfg, env=replace(cfg.env, domain="mars")), Path("/nonexistent/run"))
    with pytest.raises(ConfigError, match="unknown optim fields"):
        config_from_dict({"optim": {"batch": 3}})


def test_pixel_preset_builds_its_model_on_the_kitchen_frames() -> None:
    import numpy as np
    import torch

    from daf.models import DAFModel
    from daf.training.envs import make_env, obs_shape

    cfg = preset("kitchen-pixels-paper")
    env = make_env(cfg.env)
    try:
        obs, _ = env.reset(seed=0)
        shape = obs_shape(env)
        assert shape == (128, 128, 3) and obs["image"].dtype == np.uint8
        model = DAFModel(env.library, shape, cfg.model)
        with torch.no_grad():
            z = model.encode(torch.from_numpy(obs["image"])[None])
        assert z.shape == (1, cfg.model.latent_dim) and torch.isfinite(z).all()
    finally:
        env.close()


@pytest.mark.parametrize("shift", [-1, 17, 2.5, True])
def test_augment_shift_is_a_whole_number_of_pixels(shift: object) -> None:
    from daf.training.config import OptimConfig

    with pytest.raises(ConfigError, match=r"optim.augment_shift must be a whole number of "
                                          r"pixels in \[0, 16\]"):
        validate(RunConfig(optim=OptimConfig(augment_shift=shift)))  # type: ignore[arg-type]


def test_goal_labels_are_checked_and_gc_planet_keeps_its_goal_step() -> None:
    from daf.training.config import LoopConfig

    with pytest.raises(ConfigError,
                       match="loop.goal_labels must be one of own, all, every-step, got 'x'"):
        validate(RunConfig(loop=LoopConfig(goal_labels="x")))
    gc = preset("tool-use-gcplanet")
    assert gc.loop.goal_labels == "own"
    with pytest.raises(ConfigError, match="use loop.goal_labels='own'"):
        validate(replace(gc, loop=replace(gc.loop, goal_labels="all")))
    with pytest.raises(ConfigError, match="use loop.goal_labels='own'"):
        validate(replace(gc, loop=replace(gc.loop, goal_labels="every-step")))
    assert preset("tool-use-paper").loop.goal_labels == "all"
    assert preset("stack").loop.goal_labels == "every-step"


def test_reconstruction_weight_and_decoder_go_together() -> None:
    from daf.models import ModelConfig
    from daf.training.config import OptimConfig

    with pytest.raises(ConfigError, match="optim.reconstruction_weight must be a number >= 0"):
        validate(RunConfig(optim=OptimConfig(reconstruction_weight=-1.0)))
    with pytest.raises(ConfigError, match="go together.*obs_decoder=False"):
        validate(RunConfig(optim=OptimConfig(reconstruction_weight=1.0)))
    with pytest.raises(ConfigError, match="go together.*reconstruction_weight=0.0"):
        validate(RunConfig(model=ModelConfig(obs_decoder=True)))
    gc = preset("tool-use-gcplanet")
    with pytest.raises(ConfigError, match="reconstruction_weight applies to DAF only"):
        validate(replace(gc, model=replace(gc.model, obs_decoder=True),
                         optim=replace(gc.optim, reconstruction_weight=1.0)))
    validate(preset("stack"))


def test_affordance_probes_are_a_bounded_count_for_daf() -> None:
    from daf.training.config import MAX_PROBES, LoopConfig

    for bad in (-1, 1.5, True, MAX_PROBES + 1):
        with pytest.raises(ConfigError, match="loop.affordance_probes must be"):
            validate(RunConfig(loop=LoopConfig(affordance_probes=bad)))  # type: ignore[arg-type]
    gc = preset("tool-use-gcplanet")
    with pytest.raises(ConfigError, match="affordance_probes applies to DAF only"):
        validate(replace(gc, loop=replace(gc.loop, affordance_probes=2)))
    assert preset("tool-use-paper").loop.affordance_probes == 0
    assert preset("tool-use").loop.affordance_probes == 4


def test_the_evaluation_n_is_a_positive_count_that_replaces_the_planners_alone() -> None:
    from daf.training.config import LoopConfig, eval_planner_config

    for bad in (0, -5, 2.5, True, "3000"):
        with pytest.raises(ConfigError, match="loop.eval_num_samples must be"):
            validate(RunConfig(loop=LoopConfig(eval_num_samples=bad)))  # type: ignore[arg-type]
    base, wide = preset("tool-use-paper"), preset("tool-use")
    assert eval_planner_config(base) == base.planner
    assert eval_planner_config(wide) == replace(base.planner, num_samples=3000)
    assert wide.planner.num_samples == 1000  # collection keeps its N
    assert config_from_dict(config_to_dict(wide)) == wide
