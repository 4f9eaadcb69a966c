from __future__ import annotations

import json
from dataclasses import replace
from pathlib import Path

import pytest

from daf.planning import PlannerConfig
from daf.training import ConfigError, RunConfig, config_from_dict, preset, train
from daf.training.config import OptimConfig, config_to_dict, validate
from daf.training.presets import PRESETS


def test_every_preset_is_valid_and_round_trips_through_json_dicts() -> None:
    assert {"synthetic-fast", "tool-use-rnn", "tool-use-mlp", "stack-rnn", "stack-mlp"} <= set(
        PRESETS
    )
    for name, cfg in PRESETS.items():
        validate(cfg)
        assert config_from_dict(config_to_dict(cfg)) == cfg, name
        # through JSON text, as config.json and checkpoints store it (no tuples there)
        assert config_from_dict(json.loads(json.dumps(config_to_dict(cfg)))) == cfg, name
    assert preset("stack-mlp").model.dynamics == "mlp"
    assert preset("stack-rnn").env.task == "tool-use-stack"
    assert preset("tool-use-rnn").env.task == "tool-use"


def test_unknown_preset_lists_the_allowed_ones() -> None:
    with pytest.raises(ConfigError, match="unknown preset 'nope'; allowed: synthetic-fast"):
        preset("nope")


@pytest.mark.parametrize(
    "cfg, message",
    [
        (replace(RunConfig(), optim=OptimConfig(batch_size=-1)), "optim.batch_size"),
        (replace(RunConfig(), optim=OptimConfig(overshoot=0)), "optim.overshoot"),
        (replace(RunConfig(), optim=OptimConfig(lr=0.0)), "optim.lr"),
        (replace(RunConfig(), optim=OptimConfig(ema_decay=1.0)),
         r"optim.ema_decay must be a number in \[0, 1\), got 1.0"),
        (replace(RunConfig(), optim=OptimConfig(ema_decay=-0.5)), "optim.ema_decay"),
        (replace(RunConfig(), optim=OptimConfig(weight_decay=-0.1)),
         "optim.weight_decay must be a number >= 0, got -0.1"),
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

    cfg = preset("kitchen-pixels-rnn")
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
    # the goal-label presets differ from the decoder presets in that field alone
    for dyn in ("rnn", "mlp"):
        goals, base = preset(f"stack-{dyn}-decoder-goals"), preset(f"stack-{dyn}-decoder")
        assert goals == replace(base, loop=replace(base.loop, goal_labels="every-step"))
    goals = preset("stack-rnn-decoder-goals")
    assert preset("stack-rnn-decoder-goals-unsure") == replace(
        goals, loop=replace(goals.loop, unsure_below=0.1, unsure_epsilon=0.5))
    # the first-measured presets reproduce the committed v1 runs
    assert preset("tool-use-rnn").loop.goal_labels == "all"
    v1 = preset("stack-rnn-v1").loop
    assert (v1.goal_labels, v1.lead_prob, v1.chain_prob) == ("own", 0.0, 0.5)
    assert preset("tool-use-rnn-v1") == replace(
        preset("tool-use-rnn"), loop=replace(preset("tool-use-rnn").loop, goal_labels="own"))


def test_follow_up_probes_are_a_switch() -> None:
    from daf.training.config import LoopConfig

    with pytest.raises(ConfigError, match="loop.probe_follow_ups must be true or false"):
        validate(RunConfig(loop=LoopConfig(probe_follow_ups=1)))  # type: ignore[arg-type]
    base, probed = preset("tool-use-rnn"), preset("tool-use-rnn-follow-ups")
    assert not base.loop.probe_follow_ups
    assert probed == replace(base, loop=replace(base.loop, probe_follow_ups=True))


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
    base, decoded = preset("tool-use-rnn"), preset("tool-use-rnn-decoder")
    assert decoded == replace(base, model=replace(base.model, obs_decoder=True),
                              optim=replace(base.optim, reconstruction_weight=1.0))
    validate(decoded)


def test_the_ensemble_preset_differs_in_the_ensemble_alone_and_gc_planet_refuses_one() -> None:
    for name, base_name in (("tool-use-rnn-ensemble", "tool-use-rnn"),
                            ("stack-rnn-decoder-goals-ensemble", "stack-rnn-decoder-goals")):
        base = preset(base_name)
        assert preset(name) == replace(
            base, model=replace(base.model, ensemble_size=3, ensemble_combine="mean"))
    gc = preset("tool-use-gcplanet")
    with pytest.raises(ConfigError, match="model.ensemble_size must be 1"):
        validate(replace(gc, model=replace(gc.model, ensemble_size=2)))


def test_afforded_explorer_presets_differ_from_their_base_in_that_field_alone() -> None:
    for base in ("kitchen-features-rnn-archive-goals-decoder-hopeless-explore",
                 "kitchen-pixels-rnn-archive-goals-state-decoder-hopeless-explore",
                 "kitchen-pixels-high-rnn-archive-goals-state-decoder-hopeless-explore"):
        cfg = preset(base)
        assert cfg.loop.explore_params == "best"
        assert preset(f"{base}-afforded") == replace(
            cfg, loop=replace(cfg.loop, explore_params="afforded"))


def test_the_centred_preset_differs_in_the_env_placement_alone() -> None:
    from daf.training.envs import make_env

    base = preset("stack-rnn-decoder-goals-archive")
    cfg = preset("stack-rnn-decoder-goals-archive-centred")
    assert cfg == replace(base, env=replace(base.env, kwargs={"placement": "centred"}))
    env = make_env(cfg.env)
    assert [s.dim for s in env.library.skills if s.skill_type == "place"] == [0, 0]
    env.close()
    with pytest.raises(ConfigError, match="env: unknown placement 'side'; allowed: offset"):
        make_env(replace(base.env, kwargs={"placement": "side"}))


def test_the_archive_presets_differ_from_their_base_in_the_archive_prob_alone() -> None:
    for name, base_name in (("tool-use-rnn-archive", "tool-use-rnn"),
                            ("stack-rnn-decoder-goals-archive", "stack-rnn-decoder-goals")):
        base = preset(base_name)
        assert base.loop.archive_prob == 0.0
        assert preset(name) == replace(base, loop=replace(base.loop, archive_prob=0.5))


def test_the_epsilon_preset_differs_from_its_base_in_explore_epsilon_alone() -> None:
    base = preset("tool-use-rnn")
    assert base.loop.explore_epsilon == 0.2
    for epsilon in (0.1, 0.4):
        assert preset(f"tool-use-rnn-epsilon-{epsilon}") == replace(
            base, loop=replace(base.loop, explore_epsilon=epsilon))


def test_the_width_presets_differ_from_their_base_in_the_widths_alone() -> None:
    base = preset("tool-use-rnn")
    assert (base.model.hidden_dim, base.model.rnn_dim) == (256, 256)
    narrow = replace(base, model=replace(base.model, hidden_dim=128, rnn_dim=128))
    assert preset("tool-use-rnn-narrow") == narrow
    assert preset("tool-use-rnn-ensemble-narrow") == replace(
        narrow, model=replace(narrow.model, ensemble_size=3, ensemble_combine="mean"))
    assert preset("tool-use-rnn-wide") == replace(
        base, model=replace(base.model, hidden_dim=384, rnn_dim=384))


def test_the_ema_preset_differs_from_its_base_in_the_weight_average_alone() -> None:
    base = preset("tool-use-rnn")
    assert base.optim.ema_decay == 0.0
    assert preset("tool-use-rnn-ema") == replace(
        base, optim=replace(base.optim, ema_decay=0.998))


def test_the_weight_decay_preset_differs_from_its_base_in_the_decay_alone() -> None:
    base = preset("tool-use-rnn")
    assert base.optim.weight_decay == 0.0
    assert preset("tool-use-rnn-weight-decay") == replace(
        base, optim=replace(base.optim, weight_decay=0.1))


@pytest.mark.parametrize("size", [256, 32, 16])
def test_the_batch_presets_differ_from_their_base_in_the_batch_size_alone(size: int) -> None:
    base = preset("tool-use-rnn")
    assert base.optim.batch_size == 64
    assert preset(f"tool-use-rnn-batch-{size}") == replace(
        base, optim=replace(base.optim, batch_size=size))


@pytest.mark.parametrize(("name", "lr"), [("tool-use-rnn-lr-3e-4", 3e-4),
                                         ("tool-use-rnn-lr-3e-3", 3e-3)])
def test_the_learning_rate_presets_differ_from_their_base_in_the_rate_alone(
        name: str, lr: float) -> None:
    base = preset("tool-use-rnn")
    assert base.optim.lr == 1e-3
    assert preset(name) == replace(base, optim=replace(base.optim, lr=lr))


@pytest.mark.parametrize(("name", "rate"), [("tool-use-rnn-dropout-0.1", 0.1),
                                           ("tool-use-rnn-dropout-0.2", 0.2)])
def test_the_dropout_presets_differ_from_their_base_in_the_rate_alone(
        name: str, rate: float) -> None:
    base = preset("tool-use-rnn")
    assert base.model.dropout == 0
    assert preset(name) == replace(base, model=replace(base.model, dropout=rate))


def test_affordance_probes_are_a_bounded_count_for_daf() -> None:
    from daf.training.config import MAX_PROBES, LoopConfig

    for bad in (-1, 1.5, True, MAX_PROBES + 1):
        with pytest.raises(ConfigError, match="loop.affordance_probes must be"):
            validate(RunConfig(loop=LoopConfig(affordance_probes=bad)))  # type: ignore[arg-type]
    gc = preset("tool-use-gcplanet")
    with pytest.raises(ConfigError, match="affordance_probes applies to DAF only"):
        validate(replace(gc, loop=replace(gc.loop, affordance_probes=2)))
    base, probed = preset("tool-use-rnn"), preset("tool-use-rnn-probes")
    assert base.loop.affordance_probes == 0
    assert probed == replace(base, loop=replace(base.loop, affordance_probes=4))


def test_the_evaluation_n_is_a_positive_count_that_replaces_the_planners_alone() -> None:
    from daf.training.config import LoopConfig, eval_planner_config

    for bad in (0, -5, 2.5, True, "3000"):
        with pytest.raises(ConfigError, match="loop.eval_num_samples must be"):
            validate(RunConfig(loop=LoopConfig(eval_num_samples=bad)))  # type: ignore[arg-type]
    base, wide = preset("tool-use-rnn-probes"), preset("tool-use-rnn-probes-eval-3000")
    assert wide == replace(base, loop=replace(base.loop, eval_num_samples=3000))
    assert eval_planner_config(base) == base.planner
    assert eval_planner_config(wide) == replace(base.planner, num_samples=3000)
    assert wide.planner.num_samples == 1000  # collection keeps its N
    assert config_from_dict(config_to_dict(wide)) == wide


def test_distill_weight_is_checked() -> None:
    from daf.training.config import OptimConfig

    with pytest.raises(ConfigError, match="optim.distill_weight must be a number >= 0"):
        validate(RunConfig(optim=OptimConfig(distill_weight=-0.5)))
    with pytest.raises(ConfigError, match="needs optim.overshoot >= 2.*overshoot=1"):
        validate(RunConfig(optim=OptimConfig(distill_weight=1.0, overshoot=1)))
    gc = preset("tool-use-gcplanet")
    with pytest.raises(ConfigError, match="distill_weight applies to DAF only"):
        validate(replace(gc, optim=replace(gc.optim, distill_weight=1.0)))
    name = "kitchen-pixels-high-rnn-archive-goals-state-decoder-hopeless-explore-afforded"
    base, distilled = preset(name), preset(name + "-distill")
    assert distilled == replace(base, optim=replace(base.optim, distill_weight=1.0))
    validate(distilled)


@pytest.mark.parametrize("shift", [-1, 17, 2.5, True])
def test_augment_shift_is_a_whole_number_of_pixels(shift: object) -> None:
    from daf.training.config import OptimConfig

    with pytest.raises(ConfigError, match=r"optim.augment_shift must be a whole number of "
                                          r"pixels in \[0, 16\]"):
        validate(RunConfig(optim=OptimConfig(augment_shift=shift)))  # type: ignore[arg-type]
