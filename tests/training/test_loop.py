from __future__ import annotations

import json
from dataclasses import replace
from pathlib import Path
from typing import Any

import numpy as np
import pytest
import torch

from daf.configs import get_config as preset
from daf.models import DAFModel
from daf.planning import PlannerConfig
from daf.training import (
    CheckpointError,
    RunConfig,
    evaluate_checkpoint,
    load_checkpoint,
    resume,
    train,
)
from daf.training.checkpoint import load_policy
from daf.training.config import ConfigError, LoopConfig, OptimConfig
from daf.training.evaluate import trace_episodes, write_classes
from daf.training.logger import read_csv


def tiny() -> RunConfig:
    cfg = preset("synthetic-fast")
    return replace(
        cfg,
        optim=replace(cfg.optim, batch_size=16, updates_per_iter=4),
        planner=PlannerConfig(num_samples=32, horizon=4),
        loop=LoopConfig(seed_episodes=10, rollouts_per_iter=4, total_episodes=30,
                        explore_epsilon=0.3, eval_every=8, eval_episodes=3,
                        checkpoint_every=8),
    )


def _rows(path: Path) -> list[dict[str, str]]:
    return [{k: v for k, v in r.items() if k != "wall_s"} for r in read_csv(path)]


def _full_and_resumed(cfg: RunConfig, tmp_path: Path) -> Path:
    """Train ``cfg`` uninterrupted and, beside it, stopped after 16 episodes and resumed;
    assert both logged the same rows and return the uninterrupted run's folder."""
    full, cut = tmp_path / "full", tmp_path / "cut"
    train(cfg, full)
    train(cfg, cut, stop_after=16)
    resume(cut)
    assert _rows(cut / "train.csv") == _rows(full / "train.csv")
    return full


def test_run_folder_holds_logs_checkpoint_and_config(tmp_path: Path) -> None:
    run = tmp_path / "run"
    summary = train(tiny(), run)
    assert summary.episodes == 30 and summary.updates == 5 * 4
    assert (run / "config.json").is_file()
    assert any((run / "tb").iterdir())
    train_rows = read_csv(run / "train.csv")
    assert [int(r["episodes"]) for r in train_rows] == [14, 18, 22, 26, 30]
    for r in train_rows:  # success per training task, here the one task
        assert r["train_success/chain"] == r["train_success"]
    eval_rows = read_csv(run / "eval.csv")
    assert [int(r["episodes"]) for r in eval_rows] == [14, 18, 26, 30]
    assert set(eval_rows[0]) == {"episodes", "success/chain", "success/mean"}
    ckpt = load_checkpoint(run / "checkpoints" / "latest.pt")
    assert ckpt.counters["episodes"] == 30 and ckpt.config == tiny()
    result = evaluate_checkpoint(run / "checkpoints" / "latest.pt", episodes=3, seed=1_000_000)
    assert result.success["chain"] == pytest.approx(float(eval_rows[-1]["success/chain"]))
    # the failure probes' traces are the evaluation's episodes, step by step
    traces = trace_episodes(run / "checkpoints" / "latest.pt", episodes=3, seed=1_000_000)
    assert [e.seed for e in traces] == [1_000_000, 1_000_001, 1_000_002]
    assert sum(e.success for e in traces) / 3 == pytest.approx(result.success["chain"])
    for e in traces:
        assert e.task == "chain" and len(e.cells) == len(e.skills) + 1 == len(e.feasible) + 1
    out = tmp_path / "classes.json"
    classes = write_classes(run, traces, lambda cells, ok: "success" if ok else "not", out)
    assert classes["success"] == sum(e.success for e in traces)
    assert json.loads(out.read_text())["classes"] == dict(classes)
    with pytest.raises(Exception, match="already holds a run"):
        train(tiny(), run)


def test_resumed_run_matches_an_uninterrupted_one(tmp_path: Path) -> None:
    full = tmp_path / "full"
    cut = tmp_path / "cut"
    train(tiny(), full)
    train(tiny(), cut, stop_after=16)  # interrupted after the iteration that reaches 18
    assert load_checkpoint(cut / "checkpoints" / "latest.pt").counters["episodes"] == 18
    # asked to stop where it already is, a resumed run returns without another iteration
    rows = _rows(cut / "train.csv")
    assert resume(cut, stop_after=10).episodes == 18
    assert _rows(cut / "train.csv") == rows
    assert load_checkpoint(cut / "checkpoints" / "latest.pt").counters["episodes"] == 18
    # a crash after the checkpoint may leave rows the resumed run will write again
    with (cut / "train.csv").open("a") as f:
        f.write("22,9,9,9,9,9,9,9\n")
    resume(cut)
    assert _rows(cut / "train.csv") == _rows(full / "train.csv")
    assert _rows(cut / "eval.csv") == _rows(full / "eval.csv")
    a = load_checkpoint(full / "checkpoints" / "latest.pt")
    b = load_checkpoint(cut / "checkpoints" / "latest.pt")
    for name, tensor in a.model.items():
        assert torch.equal(tensor, b.model[name]), name
    assert a.counters == b.counters


def test_resume_rejects_folders_that_are_not_runs(tmp_path: Path) -> None:
    with pytest.raises(CheckpointError, match="is not a daf run folder"):
        resume(tmp_path)
    (tmp_path / "config.json").write_text("[]")
    with pytest.raises(CheckpointError, match="config.json is not a daf run config"):
        resume(tmp_path)


def test_corrupt_checkpoint_is_reported(tmp_path: Path) -> None:
    run = tmp_path / "run"
    cfg = replace(tiny(), loop=replace(tiny().loop, total_episodes=14))
    train(cfg, run)
    path = run / "checkpoints" / "latest.pt"
    data = path.read_bytes()
    path.write_bytes(data[: len(data) // 2])
    with pytest.raises(CheckpointError, match="corrupt checkpoint"):
        resume(run)
    path.write_bytes(b"not a checkpoint at all")
    with pytest.raises(CheckpointError, match="corrupt checkpoint"):
        evaluate_checkpoint(path, episodes=1, seed=0)


def test_a_model_snapshot_is_not_taken_for_a_training_checkpoint(tmp_path: Path) -> None:
    run = tmp_path / "run"
    train(replace(tiny(), loop=replace(tiny().loop, total_episodes=14)), run)
    snap = sorted((run / "checkpoints").glob("model_*.pt"))[-1]
    with pytest.raises(CheckpointError, match=r"model-only file .* checkpoints/latest.pt"):
        load_checkpoint(snap)
    assert load_policy(snap).episodes > 0  # what it is for: planning


def test_checkpoint_round_trip_restores_every_rng(tmp_path: Path) -> None:
    from daf.training.loop import Trainer

    run = tmp_path / "run"
    cfg = replace(tiny(), optim=OptimConfig(batch_size=8, updates_per_iter=2, overshoot=3))
    trainer = Trainer(cfg, run)
    trainer.run(stop_after=12)
    path = trainer.checkpoint_path
    again = Trainer(cfg, run)
    again.restore(load_checkpoint(path), path)
    assert again.rng.random() == trainer.rng.random()
    assert torch.equal(torch.rand(3, generator=again.planner_gen),
                       torch.rand(3, generator=trainer.planner_gen))
    assert len(again.buffer) == len(trainer.buffer)
    assert again.counters == trainer.counters
    opt_a, opt_b = again.optimizer.state_dict(), trainer.optimizer.state_dict()
    assert torch.equal(opt_a["state"][0]["exp_avg"], opt_b["state"][0]["exp_avg"])


def test_synthetic_preset_learns_to_succeed(tmp_path: Path) -> None:
    """The honest end-to-end check: the CI-sized preset solves LockChain (3 locks)."""
    summary = train(preset("synthetic-fast"), tmp_path / "run")
    assert summary.last_eval is not None
    assert summary.last_eval.success["chain"] >= 0.9


def test_init_from_starts_from_the_source_weights(tmp_path: Path) -> None:
    from daf.training.checkpoint import load_policy
    from daf.training.loop import Trainer

    src = tmp_path / "src"
    train(tiny(), src)
    snap = load_policy(src / "checkpoints" / "model_000030.pt")
    ft_cfg = replace(tiny(), init_from=str(src), seed=5)
    trainer = Trainer(ft_cfg, tmp_path / "ft")
    fresh = {k: v.clone() for k, v in trainer.model.state_dict().items()}
    trainer.init_weights(src)
    loaded = trainer.model.state_dict()
    assert all(torch.equal(loaded[k], snap.model[k]) for k in snap.model)
    assert not all(torch.equal(fresh[k], snap.model[k]) for k in snap.model)
    # a full fine-tuning run records where it started and trains on from there
    summary = train(ft_cfg, tmp_path / "ft")
    assert summary.episodes == 30
    assert load_checkpoint(tmp_path / "ft" / "checkpoints" / "latest.pt").config.init_from \
        == str(src)


def test_init_fresh_keeps_the_named_parts_at_their_fresh_weights(tmp_path: Path) -> None:
    from daf.training.checkpoint import load_policy
    from daf.training.loop import Trainer

    src = tmp_path / "src"
    train(tiny(), src)
    snap = load_policy(src / "checkpoints" / "model_000030.pt")
    trainer = Trainer(replace(tiny(), init_from=str(src), init_fresh=("proposal",), seed=5),
                      tmp_path / "ft")
    fresh = {k: v.clone() for k, v in trainer.model.state_dict().items()}
    trainer.init_weights(src)
    loaded = trainer.model.state_dict()
    proposal = [k for k in snap.model if k.startswith("proposal.")]
    others = [k for k in snap.model if not k.startswith("proposal.")]
    assert proposal and others
    assert all(torch.equal(loaded[k], fresh[k]) for k in proposal)
    assert not any(torch.equal(loaded[k], snap.model[k]) for k in proposal)
    assert all(torch.equal(loaded[k], snap.model[k]) for k in others)


def test_init_fresh_decoder_is_the_observation_decoder_not_the_dynamics_one(
        tmp_path: Path) -> None:
    from daf.training.checkpoint import load_policy
    from daf.training.loop import Trainer

    base = replace(tiny(), model=replace(tiny().model, obs_decoder=True),
                   optim=replace(tiny().optim, reconstruction_weight=0.05))
    assert base.model.dynamics == "recurrent"  # f_trans has a "decoder" of its own
    src = tmp_path / "src"
    train(base, src)
    snap = load_policy(src / "checkpoints" / "model_000030.pt")
    trainer = Trainer(replace(base, init_from=str(src), init_fresh=("decoder",), seed=5),
                      tmp_path / "ft")
    fresh = {k: v.clone() for k, v in trainer.model.state_dict().items()}
    trainer.init_weights(src)
    loaded = trainer.model.state_dict()
    observation = [k for k in snap.model if k.startswith("decoder.")]
    dynamics = [k for k in snap.model if k.startswith("dynamics.decoder.")]
    assert observation and dynamics
    assert all(torch.equal(loaded[k], fresh[k]) for k in observation)
    assert all(torch.equal(loaded[k], snap.model[k]) for k in dynamics)


def test_init_fresh_rejects_unknown_parts(tmp_path: Path) -> None:
    from daf.training.config import config_from_dict, config_to_dict

    with pytest.raises(ConfigError, match="unknown model parts .'policy'.; allowed: encoder"):
        train(replace(tiny(), init_from="x", init_fresh=("policy",)), tmp_path / "a")
    assert not (tmp_path / "a").exists()
    cfg = replace(tiny(), init_from="x", init_fresh=("proposal", "affordance"))
    assert config_from_dict(config_to_dict(cfg)) == cfg  # the JSON list comes back a tuple


def test_init_from_rejects_missing_and_mismatched_sources(tmp_path: Path) -> None:
    with pytest.raises(CheckpointError, match="does not exist"):
        train(replace(tiny(), init_from=str(tmp_path / "nowhere")), tmp_path / "a")
    src = tmp_path / "src"
    train(tiny(), src)
    wider = replace(tiny(), init_from=str(src),
                    model=replace(tiny().model, hidden_dim=tiny().model.hidden_dim * 2))
    with pytest.raises(ValueError, match="different model config") as err:
        train(wider, tmp_path / "b")
    assert len(str(err.value).splitlines()) == 1
    assert not (tmp_path / "b").exists()


def test_every_step_goal_labels_reach_the_buffer_and_the_loss(tmp_path: Path) -> None:
    cfg = tiny()
    labelled = replace(cfg, loop=replace(cfg.loop, goal_labels="every-step"))
    train(labelled, tmp_path / "goals", stop_after=14)
    ckpt = load_checkpoint(tmp_path / "goals" / "checkpoints" / "latest.pt")
    goals = ckpt.buffer["goals"]
    assert goals.shape == (len(ckpt.buffer["skills"]), 1) and set(goals.ravel()) <= {0.0, 1.0}
    resume(tmp_path / "goals")  # the labels survive the checkpoint and the run goes on
    rows = read_csv(tmp_path / "goals" / "train.csv")
    assert [int(r["episodes"]) for r in rows] == [14, 18, 22, 26, 30]
    assert all(float(r["loss_goal_labels"]) > 0 for r in rows)
    train(cfg, tmp_path / "plain")
    assert "loss_goal_labels" not in read_csv(tmp_path / "plain" / "train.csv")[0]
    plain = load_checkpoint(tmp_path / "plain" / "checkpoints" / "latest.pt")
    assert plain.buffer["goals"].shape == (len(plain.buffer["skills"]), 0)


def test_unsure_steps_are_explored_and_logged(tmp_path: Path) -> None:
    cfg = tiny()
    # every plan of an untrained model is unsure: about half the planned steps explore
    unsure = replace(cfg, loop=replace(cfg.loop, unsure_below=1.0, unsure_epsilon=0.5))
    train(unsure, tmp_path / "unsure")
    steps = [int(r["unsure_steps"]) for r in read_csv(tmp_path / "unsure" / "train.csv")]
    assert sum(steps) > 0
    train(cfg, tmp_path / "plain")
    assert "unsure_steps" not in read_csv(tmp_path / "plain" / "train.csv")[0]


def first_weight(model: DAFModel) -> torch.Tensor:
    layer = model.affordance.net[0]
    assert isinstance(layer, torch.nn.Linear)
    return layer.weight


def test_an_image_run_with_a_state_decoder_records_states_and_resumes(tmp_path: Path) -> None:
    """model.decoder_target="state": the image run's rows carry the env's state vector, the
    decoder's target, through checkpoints; the model files keep its size for planning."""
    from daf.models import ModelConfig, ModelConfigError

    cfg = tiny()
    cfg = replace(
        cfg, env=replace(cfg.env, kwargs={**cfg.env.kwargs, "obs": "image", "image_size": 32}),
        model=ModelConfig(encoder="resnet", latent_dim=16, hidden_dim=32, rnn_dim=32,
                          conv_channels=(8, 16), conv_strides=(2, 1), obs_decoder=True,
                          decoder_target="state"),
        optim=replace(cfg.optim, reconstruction_weight=0.5))
    run = tmp_path / "run"
    train(cfg, run, stop_after=14)
    ckpt = load_checkpoint(run / "checkpoints" / "latest.pt")
    states = ckpt.buffer["states"]
    assert ckpt.state_dim == states.shape[1] and states.shape[0] == len(ckpt.buffer["skills"])
    assert ckpt.buffer["frames"].dtype.name == "uint8"
    resume(run)
    rows = read_csv(run / "train.csv")
    assert [int(r["episodes"]) for r in rows] == [14, 18, 22, 26, 30]
    assert all(float(r["loss_reconstruction"]) > 0 for r in rows)
    result = evaluate_checkpoint(run / "checkpoints" / "model_000030.pt", episodes=2,
                                 seed=1_000_000)
    assert set(result.success) == {"chain"}
    # the decoder of the observation still decodes state vectors only
    with pytest.raises(ModelConfigError, match="decoder_target='obs'"):
        train(replace(cfg, model=replace(cfg.model, decoder_target="obs")), tmp_path / "bad")


def test_a_checkpoint_with_the_removed_updates_generator_still_resumes(tmp_path: Path) -> None:
    """Checkpoints written while model.dropout existed (up to 46cf119) also hold the state
    of the generator its masks drew from; they load, and it is ignored."""
    run = tmp_path / "run"
    train(tiny(), run, stop_after=12)
    path = run / "checkpoints" / "latest.pt"
    raw = torch.load(path, weights_only=True)
    raw["rng"]["updates"] = torch.Generator().manual_seed(7).get_state()
    torch.save(raw, path)
    load_checkpoint(path)
    assert resume(run).episodes == 30


def test_affordance_probes_reach_the_buffer_the_loss_and_the_log_and_resume(
    tmp_path: Path,
) -> None:
    cfg = tiny()
    probed = replace(cfg, loop=replace(cfg.loop, affordance_probes=3))
    full = _full_and_resumed(probed, tmp_path)
    rows = read_csv(full / "train.csv")
    assert all(float(r["loss_probe_labels"]) > 0 for r in rows)
    made = [int(r["probes"]) for r in rows]
    afforded = [int(r["probes_afforded"]) for r in rows]
    assert all(0 <= a <= m for a, m in zip(afforded, made, strict=True)) and sum(afforded) > 0
    assert all(m >= 3 * 4 for m in made)  # at least one state of each of the 4 episodes
    ckpt = load_checkpoint(full / "checkpoints" / "latest.pt")
    labels = ckpt.buffer["probe_labels"]
    assert labels.shape == (len(ckpt.buffer["skills"]), 3)
    assert set(labels.ravel()) <= {-1.0, 0.0, 1.0} and (labels >= 0).any()
    plain = tmp_path / "plain"
    train(cfg, plain)
    assert "loss_probe_labels" not in read_csv(plain / "train.csv")[0]
    assert load_checkpoint(plain / "checkpoints" / "latest.pt").buffer["probe_labels"].shape[1] == 0


def test_the_evaluation_n_plans_the_evaluations_and_daf_eval_but_not_collection(
        tmp_path: Path, monkeypatch: pytest.MonkeyPatch, evaluated_planners: list[Any]) -> None:
    import daf.training.loop as loop_module

    cfg = tiny()
    cfg = replace(cfg, loop=replace(cfg.loop, eval_num_samples=48))
    run = tmp_path / "run"
    trainer_planners: list[int] = []
    real_init = loop_module.Trainer.__init__

    def init(self, *args, **kwargs):  # type: ignore[no-untyped-def]
        real_init(self, *args, **kwargs)
        trainer_planners.append(self.planner.cfg.num_samples)

    monkeypatch.setattr(loop_module.Trainer, "__init__", init)
    train(cfg, run)
    assert trainer_planners == [32]  # collection plans with planner.num_samples
    seen = [p.cfg.num_samples for p in evaluated_planners]
    assert seen and set(seen) == {48}  # every evaluation with loop.eval_num_samples
    evaluated_planners.clear()
    evaluate_checkpoint(run / "checkpoints" / "latest.pt", episodes=1, seed=5)
    evaluate_checkpoint(run / "checkpoints" / "latest.pt", episodes=1, seed=5,
                        planner_overrides={"num_samples": 20})
    # daf eval defaults to the run's evaluation N
    assert [p.cfg.num_samples for p in evaluated_planners] == [48, 20]


def test_random_shifts_reach_the_minibatches_of_an_image_run_only(tmp_path: Path) -> None:
    from daf.models import ModelConfig
    from daf.training.loop import Trainer
    from daf.training.parts import minibatch

    cfg = tiny()
    cfg = replace(
        cfg, env=replace(cfg.env, kwargs={**cfg.env.kwargs, "obs": "image", "image_size": 32}),
        model=ModelConfig(encoder="resnet", latent_dim=16, hidden_dim=32, rnn_dim=32,
                          conv_channels=(8, 16), conv_strides=(2, 1)),
        optim=replace(cfg.optim, augment_shift=3))
    _full_and_resumed(cfg, tmp_path)  # trains, and resumes as if uninterrupted
    plain = Trainer(replace(cfg, optim=replace(cfg.optim, augment_shift=0)), tmp_path / "p")
    shifted = Trainer(cfg, tmp_path / "s")
    shifted.buffer.add(plain._collect(4, seeding=True)[0])  # which plain's buffer holds
    plain.parts.rng, shifted.parts.rng = np.random.default_rng(7), np.random.default_rng(7)
    a, b = minibatch(plain.parts), minibatch(shifted.parts)
    assert torch.equal(a.skills, b.skills)  # the same windows, drawn before the shifts
    assert not torch.equal(a.obs, b.obs)
    with pytest.raises(ConfigError, match="augment_shift applies to image observations"):
        train(replace(tiny(), optim=replace(tiny().optim, augment_shift=2)), tmp_path / "state")
    assert not (tmp_path / "state").exists()
