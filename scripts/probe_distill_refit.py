"""Does the encoder-distillation term close the gap between f_enc and the rollout?

Restores a run with a decoder of the state (``model.decoder_target="state"``) from its full
checkpoint, and from those same weights, optimizer state and buffer goes on training it
for ``--updates`` updates without collecting, once per ``--weights`` value of
``optim.distill_weight`` (0: the run's own objective), each from the run's own generator
state (the later frames' draws shift the minibatches that follow). Then, as
``scripts/probe_rollout_decoder.py`` does, draws windows from the buffer and reports per
window step h the state decoder's squared error and f_A's BCE on the recorded skills,
from the rollout's z_h and from the encoder's f_enc(o_h) of the same frame; and the median
wall time of an update. What the term is meant to do: bring the encoder's column (what MPC
plans from) towards the rollout's. With ``--held-out N`` the buffer's last N episodes are
taken out of it before the refit and the readout draws its windows from them alone: frames
the refitted encoder was never trained on. ``--shift P`` refits with the random-shift
augmentation of ``optim.augment_shift`` = P (the readout's frames are not shifted).
The run's latest weights were trained on its last episodes too; for frames no weights have
seen, ``--weights-from RUN/checkpoints/model_000N.pt`` starts every refit from that
snapshot's weights with a fresh optimizer, and ``--held-out`` then names the episodes
collected after it.

    RUN=runs/kitchen-pixels-high/daf-archive-goals-state-decoder-hopeless-explore-afforded-presence-seed0
    python scripts/probe_distill_refit.py $RUN/checkpoints/latest.pt --updates 900 \\
        --out results/probes/distill_refit/NAME
"""

from __future__ import annotations

import argparse
import json
import sys
import tempfile
import time
from dataclasses import replace
from pathlib import Path
from typing import Any

import numpy as np
import torch

from daf.errors import run_script
from daf.training.buffer import _ROW_FIELDS, ReplayBuffer
from daf.training.checkpoint import load_checkpoint, load_policy
from daf.training.loop import Trainer
from daf.training.overshooting import TensorBatch

sys.path.insert(0, str(Path(__file__).parent))
from probe_rollout_decoder import (  # noqa: E402  (a sibling script)
    affordance_bce,
    decode_errors,
    window_latents,
)


def split_arrays(arrays: dict[str, np.ndarray], held_out: int
                 ) -> tuple[dict[str, np.ndarray], dict[str, np.ndarray]]:
    """A buffer's :meth:`~daf.training.buffer.ReplayBuffer.state_arrays` split into those of
    all but its last ``held_out`` episodes and those of the last ``held_out``."""
    episode = np.asarray(arrays["episode"])
    first = np.unique(episode)[-held_out] if held_out else episode.max() + 1
    k = int(np.searchsorted(episode, first))  # rows are in episode order
    index = np.asarray(arrays["frame_index"])
    f = int(index[k]) if k < len(index) else len(arrays["frames"])
    before = {name: arrays[name][:k] for name in _ROW_FIELDS}
    after = {name: arrays[name][k:] for name in _ROW_FIELDS}
    before.update(frames=arrays["frames"][:f], frame_index=index[:k],
                  num_episodes=np.array(len(np.unique(episode[:k]))))
    after.update(frames=arrays["frames"][f:], frame_index=index[k:] - f,
                 num_episodes=np.array(len(np.unique(episode[k:]))))
    return before, after


def readout(model: Any, buffer: ReplayBuffer, windows: int, horizon: int, seed: int,
            batch: int = 64) -> list[dict[str, float]]:
    """Per window step h: the mean state error and f_A BCE of the rollout's latent and of
    the encoder's reading of the same frame, on ``windows`` windows of ``buffer``."""
    rng = np.random.default_rng(seed)
    sums: dict[str, np.ndarray] = {}
    model.eval()
    for _ in range(max(1, windows // batch)):
        b = TensorBatch.from_batch(buffer.sample(batch, horizon, rng, window_obs=True))
        latents = window_latents(model, b)
        rollout, read = decode_errors(model, b, latents)
        bce, enc_bce = affordance_bce(model, b, latents)
        mask = b.mask.numpy()
        for key, value in (("loss", rollout.sum(-1)), ("enc_loss", read.sum(-1)),
                           ("affordance_bce", bce), ("enc_affordance_bce", enc_bce)):
            sums[key] = sums.get(key, np.zeros(horizon)) + (value * mask).sum(0)
        sums["steps"] = sums.get("steps", np.zeros(horizon)) + mask.sum(0)
    steps = sums.pop("steps")
    return [{"h": h + 1, "steps": int(steps[h]),
             **{k: float(v[h] / max(steps[h], 1.0)) for k, v in sums.items()}}
            for h in range(horizon)]


def refit(path: Path, weight: float, updates: int, held_out: int = 0, shift: int = 0,
          weights_from: Path | None = None) -> tuple[Trainer, ReplayBuffer, float]:
    """The run of checkpoint ``path`` restored with ``optim.distill_weight = weight`` (and
    ``optim.augment_shift = shift``) and trained ``updates`` more updates on its buffer
    less the last ``held_out`` episodes; a buffer of those episodes (the whole buffer if
    ``held_out`` is 0); and the median seconds per update. With ``weights_from`` the refit
    starts from that policy file's weights and a fresh optimizer."""
    ckpt = load_checkpoint(path)  # read afresh: no refit starts from what another trained
    cfg = ckpt.config
    rest = None
    if held_out:  # the refit's buffer is the rest; restored once, as the run's
        kept, rest = split_arrays(ckpt.buffer, held_out)
        ckpt = replace(ckpt, buffer=kept)
    per = max(1, min(updates, 50))
    cfg = replace(cfg, optim=replace(cfg.optim, distill_weight=weight, updates_per_iter=per,
                                     augment_shift=shift))
    trainer = Trainer(cfg, Path(tempfile.mkdtemp(prefix="distill-refit-")))
    trainer.restore(ckpt, path)
    if weights_from is not None:
        trainer.model.load_state_dict(load_policy(weights_from).model)
        trainer.optimizer = torch.optim.Adam(trainer.model.parameters(), lr=cfg.optim.lr)
    readable = trainer.buffer
    if rest is not None:
        readable = ReplayBuffer(trainer.obs_shape, trainer.library.max_params,
                                cfg.loop.buffer_capacity, num_tasks=trainer.buffer.num_tasks,
                                state_dim=trainer.buffer.state_dim,
                                num_probes=trainer.buffer.num_probes)
        readable.load_arrays(rest)
    times = []
    for _ in range(max(1, updates // per)):
        start = time.perf_counter()
        trainer.update()
        times.append((time.perf_counter() - start) / per)
    trainer.env.close()
    return trainer, readable, float(np.median(times))


def main() -> None:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("checkpoint", type=Path, help="the run's full checkpoint (its buffer)")
    ap.add_argument("--updates", type=int, default=900, help="updates per weight")
    ap.add_argument("--weights", type=float, nargs="+", default=[0.0, 1.0],
                    help="values of optim.distill_weight to refit with")
    ap.add_argument("--windows", type=int, default=1000, help="windows of the readout")
    ap.add_argument("--seed", type=int, default=0, help="seed of the readout's windows")
    ap.add_argument("--weights-from", type=Path, default=None,
                    help="start each refit from this model snapshot, a fresh optimizer")
    ap.add_argument("--shift", type=int, default=0,
                    help="refit with optim.augment_shift = P (random shifts of P pixels)")
    ap.add_argument("--held-out", type=int, default=0,
                    help="the buffer's last N episodes left out of the refit and read out")
    ap.add_argument("--out", type=Path, default=None, help="write OUT.json")
    args = ap.parse_args()
    if not args.checkpoint.is_file():
        raise SystemExit(f"no checkpoint at {args.checkpoint}")
    if args.updates < 1 or args.windows < 1 or args.held_out < 0:
        raise SystemExit("--updates and --windows must be >= 1, --held-out >= 0")
    torch.set_num_threads(1)
    results = []
    for weight in args.weights:
        trainer, readable, per_update = refit(args.checkpoint, weight, args.updates,
                                              args.held_out, args.shift, args.weights_from)
        if getattr(trainer.model, "decoder_target", None) != "state":
            raise SystemExit(f"{args.checkpoint} has no decoder of the state")
        rows = readout(trainer.model, readable, args.windows, trainer.cfg.optim.overshoot,
                       args.seed)
        results.append({"distill_weight": weight, "median_update_s": per_update,
                        "positions": rows})
        print(f"distill_weight={weight}: {per_update * 1e3:.0f} ms per update; h, state "
              "error rollout (encoder), f_A BCE rollout (encoder)")
        for r in rows:
            print(f"  {r['h']}  {r['loss']:.3f} ({r['enc_loss']:.3f})  "
                  f"{r['affordance_bce']:.4f} ({r['enc_affordance_bce']:.4f})")
    if args.out is not None:
        args.out.parent.mkdir(parents=True, exist_ok=True)
        args.out.with_suffix(".json").write_text(json.dumps(
            {"checkpoint": str(args.checkpoint), "updates": args.updates,
             "windows": args.windows, "seed": args.seed, "held_out": args.held_out,
             "shift": args.shift, "weights_from": None if args.weights_from is None
             else str(args.weights_from),
             "refits": results}, indent=2) + "\n")


if __name__ == "__main__":
    run_script(main)
