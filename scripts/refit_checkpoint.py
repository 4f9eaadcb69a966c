"""More model updates on a run's own replay buffer, without collecting: does the model
underfit its data? Loads a full checkpoint (``checkpoints/latest.pt``: model, optimizer,
buffer), runs ``--updates`` more updates of the run's own loss and batch size, and writes a
model file that ``daf eval`` reads. The run folder is not touched.

With ``--fresh PART ...`` (any of ``MODEL_PARTS``: encoder, dynamics, affordance, ...) the
named parts start again from fresh weights drawn with ``--init-seed`` and the optimizer's
moments are cleared, the rest keeps the run's weights: members for an ensemble planned
with ``scripts/ablate_ensemble_planning.py`` that differ where the fresh parts do. With
``--shift P`` the updates read their frames shifted at random by up to P pixels
(``optim.augment_shift``; image runs only).

    python scripts/refit_checkpoint.py \
        runs/kitchen-transfer/finetune-archive-goals-seed0/checkpoints/latest.pt \
        --updates 3000 --out runs/refit/finetune-archive-goals-seed0_k3000.pt
    python scripts/refit_checkpoint.py RUN/checkpoints/latest.pt --fresh dynamics affordance \
        --init-seed 1 --updates 6000 --out runs/refit/RUN_fresh1.pt
"""

from __future__ import annotations

import argparse
import tempfile
import time
from dataclasses import replace
from pathlib import Path

import numpy as np
import torch

from daf.errors import run_script
from daf.models.ensemble import build_model
from daf.training.checkpoint import PolicyFile, load_checkpoint, save_policy
from daf.training.config import MODEL_PARTS, ConfigError, validate
from daf.training.loop import Trainer, part_prefixes


def refresh_parts(trainer: Trainer, parts: tuple[str, ...], seed: int) -> int:
    """Give the model's named ``parts`` fresh weights (drawn with ``seed``) and clear the
    optimizer's moments; returns the number of parameters replaced."""
    model = trainer.model
    torch.manual_seed(seed)
    fresh = build_model(trainer.library, trainer.obs_shape, trainer.cfg.model, trainer.state_dim)
    prefixes = part_prefixes(model, parts)
    new = {k: v for k, v in fresh.state_dict().items() if k.startswith(prefixes)}
    model.load_state_dict({**model.state_dict(), **new})
    if trainer.acting is not model:
        trainer.acting.load_state_dict(model.state_dict())
    trainer.optimizer.state.clear()
    return sum(v.numel() for v in new.values())


def main() -> None:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("checkpoint", type=Path)
    ap.add_argument("--updates", type=int, default=3000)
    ap.add_argument("--seed", type=int, default=0, help="seeds the minibatch draws")
    ap.add_argument("--fresh", nargs="+", default=[], metavar="PART",
                    help=f"parts to start from fresh weights ({', '.join(MODEL_PARTS)})")
    ap.add_argument("--init-seed", type=int, default=1, help="seeds the fresh weights")
    ap.add_argument("--shift", type=int, default=None, metavar="P",
                    help="refit with optim.augment_shift = P (default: the run's own)")
    ap.add_argument("--out", type=Path, required=True)
    args = ap.parse_args()
    if args.updates < 1:
        raise SystemExit(f"--updates must be a positive int, got {args.updates}")
    unknown = [part for part in args.fresh if part not in MODEL_PARTS]
    if unknown:
        raise SystemExit(f"--fresh: unknown parts {unknown}; allowed: {', '.join(MODEL_PARTS)}")
    if args.shift is not None and args.shift < 0:
        raise SystemExit(f"--shift must be 0 or more pixels, got {args.shift}")
    ckpt = load_checkpoint(args.checkpoint)
    cfg = ckpt.config
    if args.shift is not None:
        cfg = replace(cfg, optim=replace(cfg.optim, augment_shift=args.shift))
        try:
            validate(cfg)
        except ConfigError as err:
            raise SystemExit(f"--shift: {err}") from None
    with tempfile.TemporaryDirectory() as tmp:
        trainer = Trainer(cfg, Path(tmp))
        trainer.restore(ckpt, args.checkpoint)
        trainer.rng = np.random.default_rng(args.seed)
        if args.fresh:
            n = refresh_parts(trainer, tuple(args.fresh), args.init_seed)
            print(f"fresh weights for {', '.join(args.fresh)}: {n} parameters", flush=True)
        k = ckpt.config.optim.updates_per_iter
        start = time.perf_counter()
        for done in range(0, args.updates, k):
            parts = trainer.update()  # K updates of the run's own loss
            print(f"{done + k} updates, {time.perf_counter() - start:.0f} s: "
                  + ", ".join(f"{key} {value:.4f}" for key, value in sorted(parts.items())),
                  flush=True)
        trainer.env.close()
    args.out.parent.mkdir(parents=True, exist_ok=True)
    save_policy(args.out, PolicyFile(cfg, ckpt.library, ckpt.obs_shape,
                                     trainer.acting.state_dict(), ckpt.counters["episodes"],
                                     ckpt.state_dim))
    print(f"wrote {args.out}")


if __name__ == "__main__":
    torch.set_num_threads(1)
    run_script(main)
