"""Add a learned parameter proposal f_theta to a trained run's model, fitted on the run's
own replay buffer with everything else frozen, so that planning with and without it can be
compared on the very same f_enc, f_trans, f_A and f_pi (``daf eval --param-proposal``).

Loads a full checkpoint (``checkpoints/latest.pt``: model and buffer), builds the same model
with ``model.param_bins = --bins``, copies every trained weight into it, then runs
``--updates`` Adam steps of the f_theta NLL alone (:func:`param_proposal_loss`, the afforded
executed steps of the run's own windows, z from the frozen rollout) and writes a model file.
The run folder is not touched.

    python scripts/fit_param_proposal.py \\
        runs/stack-goals/daf-archive-progress-seed2/checkpoints/latest.pt \\
        --out runs/refit/progress-seed2_params.pt
    daf eval --checkpoint runs/refit/progress-seed2_params.pt --tasks stack --param-proposal 0.5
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
from daf.models.ensemble import DAFEnsemble
from daf.training.checkpoint import PolicyFile, load_checkpoint, save_policy
from daf.training.config import ConfigError, validate
from daf.training.loop import Trainer
from daf.training.overshooting import param_proposal_loss, rollout_latents


def fit(path: Path, bins: int = 16, updates: int = 3000, share: float = 0.5, seed: int = 0,
        log_every: int = 300, goal_weight: float = 0.0) -> tuple[PolicyFile, list[float]]:
    """The checkpoint's model with an f_theta of ``bins`` bins fitted for ``updates`` steps
    on its buffer (everything else frozen; a model that has an f_theta of as many bins
    starts from it), as a policy file whose planner draws ``share`` of its parameters from
    it; and the f_theta NLL of every step (mean over members). ``goal_weight`` is the extra
    weight of the goal-reaching steps (``optim.param_goal_weight``)."""
    ckpt = load_checkpoint(path)
    cfg = replace(ckpt.config, model=replace(ckpt.config.model, param_bins=bins),
                  planner=replace(ckpt.config.planner, param_proposal=share),
                  optim=replace(ckpt.config.optim, param_goal_weight=goal_weight))
    validate(cfg)
    losses: list[float] = []
    with tempfile.TemporaryDirectory() as tmp:
        trainer = Trainer(cfg, Path(tmp))
        missing, unexpected = trainer.model.load_state_dict(ckpt.model, strict=False)
        if unexpected or any("param_proposal" not in k for k in missing):
            raise SystemExit(f"weights do not match: missing {missing}, unexpected {unexpected}")
        trainer.buffer.load_arrays(ckpt.buffer)
        trainer.rng = np.random.default_rng(seed)
        model = trainer.model
        members = model.member_models() if isinstance(model, DAFEnsemble) else [model]
        heads = [m.param_proposal for m in members]
        params = [p for h in heads if h is not None for p in h.parameters()]
        adam = torch.optim.Adam(params, lr=ckpt.config.optim.lr)
        model.train()
        start = time.perf_counter()
        for step in range(1, updates + 1):
            total = torch.zeros(())
            for member in members:
                batch = trainer._sample_batch()
                with torch.no_grad():
                    z = rollout_latents(member, batch)
                b, h, d = z.shape
                target = batch.mask * batch.feasible
                total = total + param_proposal_loss(member, z.reshape(b * h, d), batch, target,
                                                    goal_weight)
            adam.zero_grad(set_to_none=True)
            total.backward()  # type: ignore[no-untyped-call]
            adam.step()
            losses.append(float(total.detach()) / len(members))
            if log_every and (step % log_every == 0 or step == updates):
                print(f"{step} updates, {time.perf_counter() - start:.0f} s: "
                      f"f_theta nll {losses[-1]:.4f}", flush=True)
        model.eval()
        trainer.env.close()
    policy = PolicyFile(cfg, ckpt.library, ckpt.obs_shape, model.state_dict(),
                        ckpt.counters["episodes"], ckpt.state_dim)
    return policy, losses


def main() -> None:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("checkpoint", type=Path)
    ap.add_argument("--bins", type=int, default=16)
    ap.add_argument("--updates", type=int, default=3000)
    ap.add_argument("--share", type=float, default=0.5,
                    help="planner.param_proposal written into the model file's config")
    ap.add_argument("--seed", type=int, default=0, help="seeds the minibatch draws")
    ap.add_argument("--goal-weight", type=float, default=0.0,
                    help="extra weight of the goal-reaching steps (optim.param_goal_weight)")
    ap.add_argument("--out", type=Path, required=True)
    args = ap.parse_args()
    if args.updates < 1:
        raise SystemExit(f"--updates must be a positive int, got {args.updates}")
    try:
        policy, _ = fit(args.checkpoint, args.bins, args.updates, args.share, args.seed,
                        goal_weight=args.goal_weight)
    except ConfigError as err:
        raise SystemExit(f"error: {err}") from None
    args.out.parent.mkdir(parents=True, exist_ok=True)
    save_policy(args.out, policy)
    print(f"wrote {args.out}")


if __name__ == "__main__":
    torch.set_num_threads(1)
    run_script(main)
