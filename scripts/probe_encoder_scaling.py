"""Does the pixel encoder read new episodes better when it is fitted on more of them?

A supervised probe on a pixel run's own replay buffer (a run with
``model.decoder_target="state"``, whose buffer records the privileged state beside every
frame): the buffer's last ``--test-episodes`` episodes are held out; for each size K of
``--train-episodes`` an encoder f_enc and an MLP g are fitted from scratch, as
``scripts/probe_encoder_readout.py`` fits them, to g(f_enc(frame)) = state on the frames of
the first K episodes, and scored on the held-out frames: the summed squared error, split
into poses and counts and per state column, and how often each chain threshold (at least
5 beads) is read right. The training rows' mean state is the floor of knowing nothing.

If the held-out error falls steeply with K, the encoder of a DAF run (which sees its own
few hundred episodes) is short of data, and frames from elsewhere (cheap walks with their
state labels) would help; if it stays flat, more of the same frames will not.

    RUN=runs/kitchen-pixels-high/daf-archive-goals-state-decoder-hopeless-explore-afforded-distill-seed0
    python scripts/probe_encoder_scaling.py $RUN/checkpoints/latest.pt --test-episodes 100 \\
        --train-episodes 100 300 600 --updates 3000 --out results/probes/encoder_scaling/NAME
"""

from __future__ import annotations

import argparse
import json
import sys
from pathlib import Path
from typing import Any

import numpy as np
import torch

from daf.errors import run_script
from daf.training.buffer import row_states
from daf.training.checkpoint import load_checkpoint

sys.path.insert(0, str(Path(__file__).parent))
from probe_encoder_readout import VARIANTS, fit, mean_baseline  # noqa: E402  (a sibling script)


def buffer_rows(path: Path) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
    """Frames ``(N, H, W, 3)`` uint8, states ``(N, S)`` and episode ``(N,)`` of every row of
    the buffer saved in checkpoint ``path``."""
    ckpt = load_checkpoint(path)
    arrays = ckpt.buffer
    frames = np.asarray(arrays["frames"])
    if frames.ndim != 4:
        raise SystemExit(f"{path}: the buffer holds observations of shape "
                         f"{frames.shape[1:]}, not image frames; pick a pixel run")
    states = row_states(arrays, 0)  # 0: only the states recorded beside the frames
    if states is None:
        raise SystemExit(f"{path}: the buffer records no states; pick a run with "
                         "model.decoder_target='state'")
    index = np.asarray(arrays["frame_index"])
    return frames[index], np.asarray(states, dtype=np.float32), np.asarray(arrays["episode"])


def split(episode: np.ndarray, test_episodes: int, train_episodes: int
          ) -> tuple[np.ndarray, np.ndarray]:
    """Row indices of the first ``train_episodes`` episodes and of the last
    ``test_episodes``."""
    ids = np.unique(episode)
    test_ids, rest = ids[len(ids) - test_episodes:], ids[: len(ids) - test_episodes]
    return (np.flatnonzero(np.isin(episode, rest[:train_episodes])),
            np.flatnonzero(np.isin(episode, test_ids)))


def main() -> None:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("checkpoint", type=Path, help="a pixel run's checkpoints/latest.pt")
    ap.add_argument("--test-episodes", type=int, default=100)
    ap.add_argument("--train-episodes", type=int, nargs="+", default=[100, 300, 600])
    ap.add_argument("--updates", type=int, default=3000)
    ap.add_argument("--batch", type=int, default=64)
    ap.add_argument("--lr", type=float, default=1e-3)
    ap.add_argument("--fit-seed", type=int, default=0)
    ap.add_argument("--variants", nargs="+", default=["keypoints"], choices=list(VARIANTS),
                    help="encoders of scripts/probe_encoder_readout.py, each fitted per size")
    ap.add_argument("--dropout", type=float, default=0.0,
                    help="model.dropout of the encoder's MLP during the fit")
    ap.add_argument("--out", type=Path, required=True, help="output stem (.json is added)")
    args = ap.parse_args()
    if not args.checkpoint.is_file():
        raise SystemExit(f"checkpoint {args.checkpoint} does not exist")
    if args.test_episodes < 1 or min(args.train_episodes) < 1 or args.updates < 1:
        raise SystemExit("--test-episodes, --train-episodes and --updates must be >= 1")
    if not 0.0 <= args.dropout < 1.0:
        raise SystemExit(f"--dropout must be in [0, 1), got {args.dropout}")
    torch.set_num_threads(1)
    frames, states, episode = buffer_rows(args.checkpoint)
    episodes = len(np.unique(episode))
    if max(args.train_episodes) + args.test_episodes > episodes:
        raise SystemExit(f"the buffer holds {episodes} episodes; --train-episodes "
                         f"{max(args.train_episodes)} + --test-episodes {args.test_episodes} "
                         "do not fit in it")
    results: dict[str, Any] = {"checkpoint": str(args.checkpoint), "episodes": episodes,
                               "test_episodes": args.test_episodes, "updates": args.updates,
                               "batch": args.batch, "lr": args.lr, "variants": args.variants,
                               "dropout": args.dropout, "fits": []}
    overrides = {"dropout": args.dropout} if args.dropout else {}
    for variant, k in ((v, k) for v in args.variants for k in sorted(args.train_episodes)):
        train, test = split(episode, args.test_episodes, k)
        print(f"{variant}, {k} train episodes: {len(train)} rows; {len(test)} held-out rows",
              flush=True)
        r = fit(variant, frames, states, train, test, args.updates, args.batch,
                args.lr, args.fit_seed, overrides)
        r.update(train_episodes=k, train_rows=int(len(train)), test_rows=int(len(test)),
                 train_mean_baseline=mean_baseline(states, train, test))
        results["fits"].append(r)
        b = r["train_mean_baseline"]
        print(f"{variant}, K={k}: held-out loss {r['test_loss']:.2f} (poses "
              f"{r['test_loss_poses']:.2f}, counts {r['test_loss_counts']:.2f}); mean state "
              f"{b['test_loss']:.2f}; on training rows {r['train_loss']:.2f}; "
              f"{r['fit_seconds']:.0f} s",
              flush=True)
        args.out.parent.mkdir(parents=True, exist_ok=True)  # written after every fit
        args.out.with_suffix(".json").write_text(json.dumps(results, indent=2) + "\n")


if __name__ == "__main__":
    run_script(main)
