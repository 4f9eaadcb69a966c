"""More model updates on a run's own replay buffer, without collecting: does the model
underfit its data? Loads a full checkpoint (``checkpoints/latest.pt``: model, optimizer,
buffer), runs ``--updates`` more updates of the run's own loss and batch size, and writes a
model file that ``daf eval`` reads. The run folder is not touched.

    python scripts/refit_checkpoint.py \
        runs/kitchen-transfer/finetune-archive-goals-seed0/checkpoints/latest.pt \
        --updates 3000 --out runs/refit/finetune-archive-goals-seed0_k3000.pt
"""

from __future__ import annotations

import argparse
import tempfile
import time
from pathlib import Path

import numpy as np
import torch

from daf.training.checkpoint import PolicyFile, load_checkpoint, save_policy
from daf.training.loop import Trainer


def main() -> None:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("checkpoint", type=Path)
    ap.add_argument("--updates", type=int, default=3000)
    ap.add_argument("--seed", type=int, default=0, help="seeds the minibatch draws")
    ap.add_argument("--out", type=Path, required=True)
    args = ap.parse_args()
    if args.updates < 1:
        raise SystemExit(f"--updates must be a positive int, got {args.updates}")
    ckpt = load_checkpoint(args.checkpoint)
    with tempfile.TemporaryDirectory() as tmp:
        trainer = Trainer(ckpt.config, Path(tmp))
        trainer.restore(ckpt, args.checkpoint)
        trainer.rng = np.random.default_rng(args.seed)
        k = ckpt.config.optim.updates_per_iter
        start = time.perf_counter()
        for done in range(0, args.updates, k):
            parts = trainer.update()  # K updates of the run's own loss
            print(f"{done + k} updates, {time.perf_counter() - start:.0f} s: "
                  + ", ".join(f"{key} {value:.4f}" for key, value in sorted(parts.items())),
                  flush=True)
        trainer.env.close()
    args.out.parent.mkdir(parents=True, exist_ok=True)
    save_policy(args.out, PolicyFile(ckpt.config, ckpt.library, ckpt.obs_shape,
                                     trainer.acting.state_dict(), ckpt.counters["episodes"],
                                     ckpt.state_dim))
    print(f"wrote {args.out}")


if __name__ == "__main__":
    torch.set_num_threads(1)
    main()
