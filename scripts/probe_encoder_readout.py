"""How well image encoders read the Kitchen state, bead counts above all, from single frames.

A supervised probe, apart from any DAF run: frames and state vectors are recorded from
Kitchen episodes (the oracle's get-coffee and get-tea chains, which fill the mug, the hopper
and the mug again, mixed with feasible-walk steps so that empty and full mugs are seen in
the same places), then for each encoder variant f_enc and an MLP g are fitted to
g(f_enc(frame)) = state by the same summed squared error the state decoder of a DAF run is
trained with (``model.decoder_target="state"``), on the frames of the first episodes, and
scored on the frames of the last ones. Separates "the encoder cannot read the beads" from
everything a DAF run adds (dynamics, affordances, exploration).

    python scripts/probe_encoder_readout.py --episodes 40 --updates 2000 \\
        --variants keypoints keypoints+presence --out results/probes/encoder_readout/high
"""

from __future__ import annotations

import argparse
import json
import time
from pathlib import Path
from typing import Any

import numpy as np
import torch

import daf
from daf.agents.kitchen_oracle import KitchenOracle
from daf.envs.kitchen import (
    CAMERAS,
    COUNTED,
    MAX_BEAD_VIEW_SCALE,
    MIN_BEANS,
    POSE_FEATURES,
    STATE_DIM,
    count_column,
)
from daf.envs.kitchen_scene import BEAD_KINDS
from daf.errors import run_script
from daf.models import ModelConfig
from daf.models.encoder import ResNetEncoder
from daf.models.mlp import mlp
from daf.planning.explore import FeasibleWalk

VARIANTS: dict[str, dict[str, Any]] = {
    "keypoints": {},
    "keypoints+presence": {"keypoint_presence": True},
    # a stride-2 3x3 stem: the first stage at 32x32 instead of the stem's output, ~2.3x
    # the cost per update (ResNetEncoder's docstring); the spatial softmax still at 16x16
    "fine-stem": {"stem_kernel": 3, "stem_stride": 2, "conv_strides": (2, 2, 1)},
}


def collect(episodes: int, camera: str, walk_prob: float, seed: int,
            bead_view_scale: float = 1.0) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
    """Frames (N, H, W, 3) uint8, states (N, S) and the episode of each row."""
    env: Any = daf.make("kitchen", obs="image", camera=camera,
                        bead_view_scale=bead_view_scale)
    rng = np.random.default_rng(seed)
    frames, states, episode = [], [], []
    for e in range(episodes):
        task = ("get-coffee", "get-tea")[e % 2]
        obs, info = env.reset(seed=seed + e, options={"task": task})
        oracle = KitchenOracle(seed=seed + e)
        oracle.reset(env, obs, info)
        walk = FeasibleWalk(env.library, rng, env.is_feasible)
        done = False
        while not done:
            frames.append(obs["image"])
            states.append(env.state_vector())
            episode.append(e)
            if rng.random() < walk_prob:
                action = walk(obs)
                action.pop("rejected", None)
            else:
                action = oracle.act(obs, info)
            obs, _, terminated, truncated, info = env.step(action)
            done = terminated or truncated
        frames.append(obs["image"])
        states.append(env.state_vector())
        episode.append(e)
        print(f"episode {e + 1}/{episodes} ({task}): {len(frames)} frames", flush=True)
    env.close()
    return np.stack(frames), np.stack(states).astype(np.float32), np.asarray(episode)


def column_names(width: int) -> list[str]:
    """Names of a state's ``width`` columns: for the Kitchen state, ``pose/i`` for the pose
    and gripper numbers and ``obj/kind`` for each bead count; ``column/i`` otherwise."""
    if width != STATE_DIM:
        return [f"column/{i}" for i in range(width)]
    return [f"pose/{i}" for i in range(POSE_FEATURES)] + [
        f"{obj}/{kind}" for obj in COUNTED for kind in BEAD_KINDS]


def column_losses(err: np.ndarray) -> dict[str, float]:
    """Each column's mean squared error over the rows of ``err`` ``(N, S)``, by name; the
    columns under 1e-3 are left out."""
    return {name: float(v) for name, v in zip(column_names(err.shape[1]), err.mean(0),
                                               strict=True) if v >= 1e-3}


def fit(variant: str, frames: np.ndarray, states: np.ndarray, train: np.ndarray,
        test: np.ndarray, updates: int, batch: int, lr: float, seed: int,
        overrides: dict[str, Any] | None = None) -> dict[str, Any]:
    """Fit f_enc (``VARIANTS[variant]``, then ``overrides`` of ``ModelConfig``) and an MLP to
    the states of the ``train`` rows; the held-out readout on the ``test`` rows."""
    torch.manual_seed(seed)
    cfg = ModelConfig(encoder="resnet", **{**VARIANTS[variant], **(overrides or {})})
    enc = ResNetEncoder(frames.shape[1:], cfg)
    dec = mlp(cfg.latent_dim, cfg.hidden_dim, states.shape[1], cfg.num_layers)
    opt = torch.optim.Adam([*enc.parameters(), *dec.parameters()], lr=lr)
    enc.train()
    dec.train()
    x_all, s_all = torch.from_numpy(frames), torch.from_numpy(states)
    rng = np.random.default_rng(seed)
    t0 = time.perf_counter()
    for u in range(updates):
        idx = torch.from_numpy(rng.choice(train, batch))
        loss = ((dec(enc(x_all[idx])) - s_all[idx]) ** 2).sum(-1).mean()
        opt.zero_grad()
        loss.backward()
        opt.step()
        if (u + 1) % 500 == 0:
            print(f"{variant}: update {u + 1}/{updates}, train loss {loss.item():.3f}",
                  flush=True)
    seconds = time.perf_counter() - t0
    enc.eval()
    dec.eval()

    def predict(rows: np.ndarray) -> np.ndarray:
        with torch.no_grad():
            return torch.cat([dec(enc(x_all[torch.from_numpy(c)]))
                              for c in np.array_split(rows, max(1, len(rows) // 256))]).numpy()

    pred = predict(test)
    truth = states[test]
    # the same readout on (up to len(test)) training rows: what the fit could not even fit
    seen = np.sort(rng.choice(train, min(len(train), len(test)), replace=False))
    seen_err = (predict(seen) - states[seen]) ** 2
    err = (pred - truth) ** 2
    out: dict[str, Any] = {
        "variant": variant, "fit_seed": seed,
        "encoder_params": sum(p.numel() for p in enc.parameters()),
        "fit_seconds": round(seconds, 1), "final_train_loss": float(loss.item()),
        "test_loss": float(err.sum(-1).mean()),
        "test_loss_poses": float(err[:, :POSE_FEATURES].sum(-1).mean()),
        "test_loss_counts": float(err[:, POSE_FEATURES:].sum(-1).mean()),
        "test_loss_columns": column_losses(err),
        "train_rows_read": int(len(seen)),
        "train_loss": float(seen_err.sum(-1).mean()),
        "train_loss_columns": column_losses(seen_err),
    }
    counts: dict[str, Any] = {}
    for obj in COUNTED if states.shape[1] == STATE_DIM else ():
        for kind in BEAD_KINDS:
            c = count_column(obj, kind)
            some = truth[:, c] >= 3
            if some.sum() == 0 or some.all():
                continue
            counts[f"{obj}/{kind}"] = {
                "rows_with_3_or_more": int(some.sum()),
                "mae_there": float(np.abs(pred[some, c] - truth[some, c]).mean()),
                "mae_elsewhere": float(np.abs(pred[~some, c] - truth[~some, c]).mean()),
                # the chain's thresholds: at least MIN_BEANS (5) beans, read as > 4.5
                "threshold_accuracy": float(np.mean((pred[:, c] > MIN_BEANS - 0.5)
                                                    == (truth[:, c] >= MIN_BEANS))),
            }
    out["counts"] = counts
    return out


def mean_baseline(states: np.ndarray, train: np.ndarray, test: np.ndarray) -> dict[str, Any]:
    """The held-out loss of predicting every test row by the training rows' mean state."""
    err = (states[test] - states[train].mean(0)) ** 2
    return {"test_loss": float(err.sum(-1).mean()),
            "test_loss_poses": float(err[:, :POSE_FEATURES].sum(-1).mean()),
            "test_loss_counts": float(err[:, POSE_FEATURES:].sum(-1).mean()),
            "test_loss_columns": column_losses(err)}


def main() -> None:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--episodes", type=int, default=40)
    ap.add_argument("--test-fraction", type=float, default=0.25)
    ap.add_argument("--camera", default="high", choices=list(CAMERAS))
    ap.add_argument("--walk-prob", type=float, default=0.3)
    ap.add_argument("--bead-view-scale", type=float, default=1.0,
                    help="the env's bead_view_scale: beads drawn at this multiple of their "
                         "radius")
    ap.add_argument("--updates", type=int, default=2000)
    ap.add_argument("--batch", type=int, default=64)
    ap.add_argument("--lr", type=float, default=1e-3)
    ap.add_argument("--seed", type=int, default=0, help="seed of the episodes")
    ap.add_argument("--fit-seeds", type=int, nargs="+", default=[0],
                    help="seeds of the fits (initialisation and minibatches), per variant")
    ap.add_argument("--variants", nargs="+", default=list(VARIANTS), choices=list(VARIANTS))
    ap.add_argument("--data", type=Path, help="an .npz of frames to reuse (written if absent)")
    ap.add_argument("--out", type=Path, required=True, help="output stem (.json is added)")
    args = ap.parse_args()
    if not 1.0 <= args.bead_view_scale <= MAX_BEAD_VIEW_SCALE:
        raise SystemExit(f"--bead-view-scale must be in [1, {MAX_BEAD_VIEW_SCALE:g}], got "
                         f"{args.bead_view_scale}")
    torch.set_num_threads(1)
    if args.data is not None and args.data.exists():
        d = np.load(args.data)
        frames, states, episode = d["frames"], d["states"], d["episode"]
    else:
        frames, states, episode = collect(args.episodes, args.camera, args.walk_prob,
                                          args.seed, args.bead_view_scale)
        if args.data is not None:
            args.data.parent.mkdir(parents=True, exist_ok=True)
            np.savez_compressed(args.data, frames=frames, states=states, episode=episode)
    n_test = max(1, round(args.test_fraction * (episode.max() + 1)))
    test_eps = episode.max() + 1 - n_test
    train, test = np.flatnonzero(episode < test_eps), np.flatnonzero(episode >= test_eps)
    print(f"{len(train)} train rows, {len(test)} test rows", flush=True)
    results = {"episodes": int(episode.max() + 1), "test_episodes": int(n_test),
               "train_rows": int(len(train)), "test_rows": int(len(test)),
               "camera": args.camera, "bead_view_scale": args.bead_view_scale,
               "updates": args.updates, "batch": args.batch,
               "lr": args.lr, "seed": args.seed,
               "train_mean_baseline": mean_baseline(states, train, test),
               "variants": [fit(v, frames, states, train, test, args.updates, args.batch,
                                args.lr, s) for v in args.variants for s in args.fit_seeds]}
    args.out.parent.mkdir(parents=True, exist_ok=True)
    args.out.with_suffix(".json").write_text(json.dumps(results, indent=2) + "\n")
    b = results["train_mean_baseline"]
    print(f"the training rows' mean state: test loss {b['test_loss']:.3f} (poses "
          f"{b['test_loss_poses']:.3f}, counts {b['test_loss_counts']:.3f})")
    for r in results["variants"]:
        mug = r["counts"].get("mug/bean", {})
        print(f"{r['variant']} (fit seed {r['fit_seed']}): test loss {r['test_loss']:.3f} (poses "
              f"{r['test_loss_poses']:.3f}, counts {r['test_loss_counts']:.3f}); mug beans "
              f"MAE {mug.get('mae_there', float('nan')):.2f}, >= 5 read right "
              f"{mug.get('threshold_accuracy', float('nan')):.3f}")


if __name__ == "__main__":
    run_script(main)
