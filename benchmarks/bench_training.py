"""Training throughput of the overshooting update (Algorithm 1's inner loop).

Times full updates (window sampling from the replay buffer, f_enc + H-step f_trans
rollout, f_A BCE and f_pi NLL, backward, Adam) with the model sizes of a named
configuration and reports sequences (training windows) per second. ``--allocator`` as in
``bench_planner.py``. Writes
``results/bench/training.json`` (``training_default_malloc.json`` with ``--allocator default``).

    python benchmarks/bench_training.py [--config tool-use-paper] [--threads 1] [--updates 50]
"""

from __future__ import annotations

import argparse
import json
import statistics
import time

import numpy as np
import torch

from bench_planner import (  # a sibling script
    OBS_DIM,
    add_allocator_args,
    apply_allocator,
    tool_use_sized_library,
)
from daf.configs import get_config
from daf.errors import run_script
from daf.models import DAFModel
from daf.training.buffer import Episode, ReplayBuffer
from daf.training.overshooting import TensorBatch, overshooting_loss


def random_episodes(n: int, length: int, num_skills: int, max_params: int,
                    rng: np.random.Generator) -> list[Episode]:
    return [
        Episode(
            obs=rng.standard_normal((length, OBS_DIM)).astype(np.float32),
            skills=rng.integers(num_skills, size=length),
            params=rng.uniform(-1, 1, (length, max_params)).astype(np.float32),
            feasible=(rng.random(length) < 0.4).astype(np.float32),
            task=0,
            success=False,
            env_steps=length,
        )
        for _ in range(n)
    ]


def main() -> None:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--config", default="tool-use-paper", help="named configuration")
    ap.add_argument("--threads", type=int, default=1)
    ap.add_argument("--updates", type=int, default=50)
    add_allocator_args(ap, "training")
    args = ap.parse_args()
    tuned = apply_allocator(args, "training")
    torch.set_num_threads(args.threads)
    torch.manual_seed(0)
    cfg = get_config(args.config)
    lib = tool_use_sized_library()
    rng = np.random.default_rng(0)
    buf = ReplayBuffer((OBS_DIM,), lib.max_params, capacity=1_000_000)
    buf.add(random_episodes(1000, 15, lib.num_skills, lib.max_params, rng))
    model = DAFModel(lib, (OBS_DIM,), cfg.model)
    opt = torch.optim.Adam(model.parameters(), lr=cfg.optim.lr)
    b, h = cfg.optim.batch_size, cfg.optim.overshoot

    def update() -> None:
        s = buf.sample(b, h, rng)
        batch = TensorBatch.from_batch(s)
        terms = overshooting_loss(model, batch)
        opt.zero_grad(set_to_none=True)
        terms.total.backward()
        torch.nn.utils.clip_grad_norm_(model.parameters(), cfg.optim.grad_clip)
        opt.step()

    for _ in range(5):
        update()
    times = []
    for _ in range(args.updates):
        t = time.perf_counter()
        update()
        times.append(time.perf_counter() - t)
    per_update = statistics.median(times)
    result = {
        "what": "overshooting updates (sample + forward + backward + Adam)",
        "config": args.config,
        "dynamics": cfg.model.dynamics,
        "batch_size": b,
        "overshoot": h,
        "threads": args.threads,
        "allocator": "tuned" if tuned else "default",
        "updates": args.updates,
        "median_update_ms": per_update * 1e3,
        "parameters": sum(p.numel() for p in model.parameters()),
        "sequences_per_s": b / per_update,
        "steps_per_s": b * h / per_update,
        "torch": torch.__version__,
    }
    args.out.parent.mkdir(parents=True, exist_ok=True)
    args.out.write_text(json.dumps(result, indent=2) + "\n")
    print(json.dumps(result, indent=2))


if __name__ == "__main__":
    run_script(main)
