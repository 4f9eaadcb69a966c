"""What torch's thread count buys one training run: Algorithm 1's two halves, timed on a
run's own checkpoint at 1 and at more threads.

Restores the run's trainer from ``CHECKPOINT`` (its model, optimiser, replay buffer and
generators; the run folder itself is not touched) and alternates thread counts for
``--rounds`` rounds. Each round times ``--updates`` overshooting updates (the update half
of an iteration: minibatches from the run's buffer, forward, backward, Adam) and the
collection of ``--episodes`` episodes with the run's own exploring MPC policy (the other
half: planning, skills, motion plans, rendering). Reports medians over rounds of ms per
update and s per collected episode, and what an iteration of the run's config
(``optim.updates_per_iter`` updates + ``loop.rollouts_per_iter`` episodes) would take at
each count. The episodes differ between counts (the generators advance), so the
collection figure is a rough one. Run it with nothing else on the machine. Writes
``--out`` (JSON).

    python benchmarks/bench_threads.py RUN/checkpoints/latest.pt [--threads 1 2]
        [--updates 20] [--episodes 3] [--rounds 2] --out results/bench/threads.json
"""

from __future__ import annotations

import argparse
import dataclasses
import json
import os
import statistics
import sys
import tempfile
import time
from pathlib import Path

import torch

from daf.errors import run_script
from daf.training.checkpoint import load_checkpoint
from daf.training.loop import Trainer


def main() -> None:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("checkpoint", type=Path)
    ap.add_argument("--threads", type=int, nargs="+", default=[1, 2])
    ap.add_argument("--updates", type=int, default=20)
    ap.add_argument("--episodes", type=int, default=3)
    ap.add_argument("--rounds", type=int, default=2)
    ap.add_argument("--out", type=Path, required=True)
    args = ap.parse_args()
    for name in ("updates", "episodes", "rounds"):
        if getattr(args, name) < 1:
            sys.exit(f"--{name} must be at least 1, got {getattr(args, name)}")
    if any(t < 1 for t in args.threads):
        sys.exit(f"--threads must all be at least 1, got {args.threads}")
    if not args.checkpoint.is_file():
        sys.exit(f"no checkpoint at {args.checkpoint}")
    ckpt = load_checkpoint(args.checkpoint)
    cfg = ckpt.config
    timed = dataclasses.replace(cfg, optim=dataclasses.replace(
        cfg.optim, updates_per_iter=args.updates))
    load = os.getloadavg()[0]
    update_ms: dict[int, list[float]] = {t: [] for t in args.threads}
    episode_s: dict[int, list[float]] = {t: [] for t in args.threads}
    rows: dict[int, list[int]] = {t: [] for t in args.threads}
    with tempfile.TemporaryDirectory() as scratch:
        trainer = Trainer(timed, Path(scratch))
        trainer.restore(ckpt, args.checkpoint)
        for r in range(args.rounds):
            for t in args.threads:
                torch.set_num_threads(t)
                start = time.perf_counter()
                trainer.update()
                update_ms[t].append(1000 * (time.perf_counter() - start) / args.updates)
                start = time.perf_counter()
                episodes = trainer._collect(args.episodes, seeding=False)[0]
                episode_s[t].append((time.perf_counter() - start) / args.episodes)
                rows[t].append(sum(len(e.skills) for e in episodes))
                print(f"round {r} threads {t}: {update_ms[t][-1]:.0f} ms/update, "
                      f"{episode_s[t][-1]:.2f} s/episode", flush=True)
    k, n = cfg.optim.updates_per_iter, cfg.loop.rollouts_per_iter
    per: dict[str, object] = {}
    for t in args.threads:
        u, e = statistics.median(update_ms[t]), statistics.median(episode_s[t])
        per[str(t)] = {"update_ms": update_ms[t], "episode_s": episode_s[t],
                       "rows_collected": rows[t], "median_update_ms": u,
                       "median_episode_s": e, "iteration_s_estimate": k * u / 1000 + n * e}
    result = {"checkpoint": str(args.checkpoint), "episodes_in_checkpoint":
              ckpt.counters["episodes"], "cpu_count": os.cpu_count(),
              "load_average_1min_at_start": load, "torch": torch.__version__,
              "updates_per_round": args.updates, "episodes_per_round": args.episodes,
              "rounds": args.rounds, "updates_per_iter": k, "rollouts_per_iter": n,
              "threads": per}
    args.out.parent.mkdir(parents=True, exist_ok=True)
    args.out.write_text(json.dumps(result, indent=2) + "\n")
    for t in args.threads:
        d = per[str(t)]
        assert isinstance(d, dict)
        print(f"threads {t}: median {d['median_update_ms']:.0f} ms/update, "
              f"{d['median_episode_s']:.2f} s/episode; an iteration ~"
              f"{d['iteration_s_estimate']:.0f} s", flush=True)


if __name__ == "__main__":
    run_script(main)
