"""Where a run's decoder of the state loses the state: in f_enc, or in the imagined steps.

For a run with ``model.decoder_target="state"``: draws ``--windows`` windows of H steps from
the run's buffer as training does, rolls the latents out as the overshooting objective does
(z_1 = f_enc(o_1), z_2..z_H = f_trans on the recorded skills, the state held across
infeasible attempts) with a model snapshot, decodes every g(z_h), and prints per window
position h the summed squared error against the recorded state (all, poses, bead counts)
and the mean absolute error of the mug's bean count where it holds at least 3. Position 1
is what the encoder reads from a frame; positions 2..H add what f_trans predicts. The
``loss_reconstruction`` of ``train.csv`` is the mean over all of them.

    RUN=runs/kitchen-pixels-high/daf-archive-goals-state-decoder-hopeless-explore-afforded-seed0
    python scripts/probe_rollout_decoder.py $RUN/checkpoints/latest.pt \\
        $RUN/checkpoints/model_000800.pt --out results/probes/rollout_decoder/NAME
"""

from __future__ import annotations

import argparse
import json
from pathlib import Path
from typing import Any

import numpy as np
import torch
from torch.nn import functional as F

from daf.envs.kitchen import POSE_FEATURES, count_column
from daf.errors import run_script
from daf.training.buffer import ReplayBuffer
from daf.training.checkpoint import load_checkpoint
from daf.training.evaluate import load_model
from daf.training.overshooting import TensorBatch, rollout_latents


def window_latents(model: Any, batch: TensorBatch) -> tuple[torch.Tensor, torch.Tensor]:
    """The rollout's z_1..z_H ``(B, H, D)`` (z_1 = f_enc(o_1), then f_trans as in training)
    and the encoder's f_enc(o_h) of each step's own frame (``batch.window_obs``)."""
    if batch.window_obs is None:
        raise ValueError("the batch needs the frames of every step")
    with torch.no_grad():
        z = rollout_latents(model, batch)  # (B, H, D)
        b, h, _ = z.shape
        frames = batch.window_obs.reshape(b * h, *batch.window_obs.shape[2:])
        return z, model.encode(frames).reshape(b, h, -1)


def decode_errors(model: Any, batch: TensorBatch, latents: tuple[torch.Tensor, torch.Tensor]
                  ) -> tuple[np.ndarray, np.ndarray]:
    """Squared errors ``(B, H, S)`` against the recorded states of g(z_h) of each of the two
    ``latents`` (:func:`window_latents`: the rollout's, the encoder's)."""
    if batch.states is None:
        raise ValueError("the batch needs the states of every step")
    out = []
    with torch.no_grad():
        for z in latents:
            b, h, d = z.shape
            decoded = model.decode_obs(z.reshape(b * h, d)).reshape(b, h, -1)
            out.append(((decoded - batch.states) ** 2).numpy())
    return out[0], out[1]


def affordance_bce(model: Any, batch: TensorBatch, latents: tuple[torch.Tensor, torch.Tensor]
                   ) -> tuple[np.ndarray, np.ndarray]:
    """f_A's BCE ``(B, H)`` on the recorded skill of every step and whether it was feasible,
    from each of the two ``latents`` (:func:`window_latents`)."""
    out = []
    with torch.no_grad():
        for z in latents:
            b, h, d = z.shape
            logits = model.affordance_logits(z.reshape(b * h, d), batch.skills.reshape(-1),
                                             batch.params.reshape(b * h, -1)).reshape(b, h)
            out.append(F.binary_cross_entropy_with_logits(
                logits, batch.feasible, reduction="none").numpy())
    return out[0], out[1]


def main() -> None:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("checkpoint", type=Path, help="the run's full checkpoint (its buffer)")
    ap.add_argument("model", type=Path, help="the model snapshot to probe")
    ap.add_argument("--windows", type=int, default=2000)
    ap.add_argument("--batch", type=int, default=100)
    ap.add_argument("--horizon", type=int, help="window length H (default: the run's)")
    ap.add_argument("--seed", type=int, default=0)
    ap.add_argument("--out", type=Path, help="also write this stem's .json")
    args = ap.parse_args()
    torch.set_num_threads(1)
    ckpt = load_checkpoint(args.checkpoint)
    cfg = ckpt.config
    if ckpt.state_dim == 0 or not ckpt.buffer.get("states", np.zeros((0, 0))).shape[-1]:
        raise SystemExit(f"{args.checkpoint} records no state vectors "
                         "(model.decoder_target='state')")
    model: Any = load_model(args.model)
    if getattr(model, "decoder_target", None) != "state":
        raise SystemExit(f"{args.model} has no decoder of the state")
    horizon = args.horizon or cfg.optim.overshoot
    buffer = ReplayBuffer(
        ckpt.obs_shape, ckpt.library.max_params, cfg.loop.buffer_capacity,
        num_tasks=len(ckpt.library.tasks) if cfg.loop.goal_labels == "every-step" else 0,
        state_dim=ckpt.state_dim, num_probes=cfg.loop.affordance_probes)
    buffer.load_arrays(ckpt.buffer)
    rng = np.random.default_rng(args.seed)
    mug = count_column("mug", "bean")
    sq, enc_sq, mask, states, bce, enc_bce = [], [], [], [], [], []
    model.eval()
    for _ in range(max(1, args.windows // args.batch)):
        batch = TensorBatch.from_batch(buffer.sample(args.batch, horizon, rng,
                                                     window_obs=True))
        latents = window_latents(model, batch)
        rollout, read = decode_errors(model, batch, latents)
        rollout_bce, read_bce = affordance_bce(model, batch, latents)
        bce.append(rollout_bce)
        enc_bce.append(read_bce)
        sq.append(rollout)
        enc_sq.append(read)
        mask.append(batch.mask.numpy())
        assert batch.states is not None
        states.append(batch.states.numpy())
    err, valid = np.concatenate(sq), np.concatenate(mask) > 0  # (N, H, S), (N, H)
    enc_err = np.concatenate(enc_sq)
    aff, enc_aff = np.concatenate(bce), np.concatenate(enc_bce)
    mug_t = np.concatenate(states)[..., mug]
    mug_e, enc_mug_e = np.sqrt(err[..., mug]), np.sqrt(enc_err[..., mug])
    rows = []
    print(f"{args.model}: {len(err)} windows of {horizon} steps; each row: the rollout's "
          "g(z_h), then the encoder's g(f_enc(o_h)) on the same steps")
    print("h  steps  loss (enc)  poses (enc)  counts (enc)  mug-beans MAE where >= 3 (enc)"
          "  f_A BCE (enc)")
    for h in range(horizon):
        v = valid[:, h]
        e, r = err[v, h], enc_err[v, h]
        full = v & (mug_t[:, h] >= 3)
        row = {"h": h + 1, "steps": int(v.sum()), "loss": float(e.sum(-1).mean()),
               "poses": float(e[:, :POSE_FEATURES].sum(-1).mean()),
               "counts": float(e[:, POSE_FEATURES:].sum(-1).mean()),
               "enc_loss": float(r.sum(-1).mean()),
               "enc_poses": float(r[:, :POSE_FEATURES].sum(-1).mean()),
               "enc_counts": float(r[:, POSE_FEATURES:].sum(-1).mean()),
               "mug_bean_rows": int(full.sum()),
               "mug_bean_mae": float(mug_e[full, h].mean()) if full.any() else None,
               "enc_mug_bean_mae": float(enc_mug_e[full, h].mean()) if full.any() else None,
               "affordance_bce": float(aff[v, h].mean()),
               "enc_affordance_bce": float(enc_aff[v, h].mean())}
        rows.append(row)
        mae = ("n/a" if row["mug_bean_mae"] is None else
               f"{row['mug_bean_mae']:.2f} ({row['enc_mug_bean_mae']:.2f})")
        print(f"{h + 1}  {row['steps']:5d}  {row['loss']:.3f} ({row['enc_loss']:.3f})  "
              f"{row['poses']:.3f} ({row['enc_poses']:.3f})  {row['counts']:.3f} "
              f"({row['enc_counts']:.3f})  {mae}, {row['mug_bean_rows']} rows  "
              f"{row['affordance_bce']:.4f} ({row['enc_affordance_bce']:.4f})")
    every = err[valid].sum(-1).mean()
    print(f"all positions: {every:.3f} (the loss_reconstruction of train.csv, unweighted)")
    if args.out is not None:
        args.out.parent.mkdir(parents=True, exist_ok=True)
        args.out.with_suffix(".json").write_text(json.dumps(
            {"checkpoint": str(args.checkpoint), "model": str(args.model),
             "windows": len(err), "horizon": horizon, "seed": args.seed,
             "all_positions": float(every), "positions": rows}, indent=2) + "\n")


if __name__ == "__main__":
    run_script(main)
