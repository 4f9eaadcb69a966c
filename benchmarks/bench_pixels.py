"""The learner from pixels on Kitchen (obs="image", 128x128 RGB): what each part costs.

With one torch thread, on the Kitchen env (task "kitchen", the get-tea / get-coffee mixture):

* env: median wall time of the camera render itself (``env.render()``, the call that
  builds ``obs["image"]``, timed at every state an episode visits), of a whole
  ``env.step`` and ``env.reset`` in image mode, and the render's share of a step;
* episode lengths: mean rows per episode (what the replay buffer stores, rejected
  feasibility probes and the goal step included) and env steps, over uniformly random
  episodes and feasible walks (``tries=30``, the seed / exploration policy of the Kitchen
  presets);
* encoder: encoding one frame (batch 1, inference mode: what a planning decision pays
  before its latent rollouts) and forward + backward + Adam of the ResNet encoder alone on
  a batch of 64 frames;
* training: full overshooting updates (window sampling, uint8 frames to tensors, f_enc +
  H-step f_trans rollout, f_A BCE and f_pi NLL, backward, gradient clipping, Adam) at
  B = 64, H = 9 with the default ``ModelConfig(encoder="resnet")`` on windows from a
  buffer filled with the real frames of the random and feasible-walk episodes above; the
  same update on 28-dim state vectors (``encoder="mlp"``) for comparison;
* replay memory: a buffer filled with N of the episodes above (their real frames, cycled),
  in uint8 and in float32 storage; the bytes the buffer stores for observations (distinct
  frames + the per-row frame index) per 1000 episodes, next to what the flat layout of one
  obs row per attempted skill (the buffer before distinct frames) would take.

Writes ``results/bench/pixels.json``.

    python benchmarks/bench_pixels.py [--episodes 10] [--updates 30]
"""

from __future__ import annotations

import argparse
import dataclasses
import json
import os
import platform
import statistics
import time
from collections.abc import Callable
from pathlib import Path

import numpy as np
import torch

import daf
from daf.envs.base import SkillEnv
from daf.errors import run_script
from daf.models import DAFModel, ModelConfig
from daf.planning.explore import FeasibleWalk
from daf.planning.policy import Policy, RandomSkillPolicy
from daf.training.buffer import Episode, ReplayBuffer
from daf.training.collector import SerialCollector
from daf.training.config import OptimConfig
from daf.training.overshooting import TensorBatch, overshooting_loss


def cpu_name() -> str:
    try:
        for line in Path("/proc/cpuinfo").read_text().splitlines():
            if line.startswith("model name"):
                return line.split(":", 1)[1].strip()
    except OSError:
        pass
    return platform.processor() or platform.machine()


def median_ms(times: list[float]) -> float:
    return 1e3 * statistics.median(times)


def timed(fn: Callable[[], object], repeats: int, warmup: int = 3) -> list[float]:
    for _ in range(warmup):
        fn()
    out = []
    for _ in range(repeats):
        t = time.perf_counter()
        fn()
        out.append(time.perf_counter() - t)
    return out


def env_costs(env: SkillEnv, episodes: int, rng: np.random.Generator) -> dict[str, object]:
    """Render / step / reset times over random episodes in image mode."""
    policy = RandomSkillPolicy(env.library, rng)
    render, step, reset = [], [], []
    for ep in range(episodes):
        t = time.perf_counter()
        obs, _ = env.reset(seed=10_000 + ep)
        reset.append(time.perf_counter() - t)
        done = False
        while not done:
            t = time.perf_counter()
            env.render()
            render.append(time.perf_counter() - t)
            action = policy(obs)
            t = time.perf_counter()
            obs, _, term, trunc, _ = env.step(action)
            step.append(time.perf_counter() - t)
            done = term or trunc
    return {
        "render_ms": {"median": median_ms(render), "p90": 1e3 * float(np.percentile(render, 90)),
                      "count": len(render)},
        "step_ms": {"median": median_ms(step), "mean": 1e3 * float(np.mean(step)),
                    "p90": 1e3 * float(np.percentile(step, 90)), "count": len(step)},
        "reset_ms": {"median": median_ms(reset), "count": len(reset)},
        "render_share_of_step": statistics.median(render) / statistics.median(step),
        "render_share_of_reset": statistics.median(render) / statistics.median(reset),
    }


def collect(env: SkillEnv, policy: Policy, episodes: int, seed: int) -> list[Episode]:
    return SerialCollector(env).collect(policy, list(range(seed, seed + episodes)))


def lengths(eps: list[Episode]) -> dict[str, float]:
    return {"episodes": len(eps), "mean_rows": float(np.mean([len(e) for e in eps])),
            "mean_env_steps": float(np.mean([e.env_steps for e in eps])),
            "success_rate": float(np.mean([e.success for e in eps]))}


def training_update(model: DAFModel, buf: ReplayBuffer, batch_size: int, horizon: int,
                    rng: np.random.Generator) -> Callable[[], None]:
    o = OptimConfig()
    opt = torch.optim.Adam(model.parameters(), lr=o.lr)

    def update() -> None:  # what Trainer._update does per update
        s = buf.sample(batch_size, horizon, rng)
        batch = TensorBatch.from_batch(s)
        terms = overshooting_loss(model, batch)
        opt.zero_grad(set_to_none=True)
        terms.total.backward()  # type: ignore[no-untyped-call]
        torch.nn.utils.clip_grad_norm_(model.parameters(), o.grad_clip)
        opt.step()

    return update


def buffer_memory(eps: list[Episode], obs_shape: tuple[int, ...], n: int, max_params: int,
                  dtype: type) -> dict[str, int]:
    """What a buffer holding ``n`` of ``eps`` (cycled) stores, in bytes and counts."""
    buf = ReplayBuffer(obs_shape, max_params, capacity=10**9, obs_dtype=dtype)
    for i in range(n):
        buf.add([eps[i % len(eps)]])
    return {"rows": len(buf), "frames": len(buf.frames),
            "obs_bytes": int(buf.frames.nbytes + buf.frame_index.nbytes),
            "flat_obs_bytes": len(buf) * int(np.prod(obs_shape)) * np.dtype(dtype).itemsize,
            "total_bytes": buf.nbytes}


def main() -> None:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--episodes", type=int, default=10, help="episodes per policy")
    ap.add_argument("--updates", type=int, default=30)
    ap.add_argument("--fill", type=int, default=20,
                    help="episodes in the memory test (the measured ones, cycled)")
    ap.add_argument("--out", type=Path, default=Path("results/bench/pixels.json"))
    args = ap.parse_args()
    torch.set_num_threads(1)
    torch.manual_seed(0)
    rng = np.random.default_rng(0)
    start = time.perf_counter()
    out: dict[str, object] = {"machine": cpu_name(), "cpu_count": os.cpu_count(),
                              "load_average_1min_at_start": os.getloadavg()[0],
                              "threads": 1, "torch": torch.__version__}

    env = daf.make("kitchen", task="kitchen", obs="image")
    shape = tuple(env.observation_space["image"].shape)  # type: ignore[index]
    out["obs_shape"] = list(shape)
    out["env"] = env_costs(env, args.episodes, rng)

    lib = env.library
    walk = FeasibleWalk(lib, rng, env.is_feasible, tries=30)
    random_eps = collect(env, RandomSkillPolicy(lib, rng), args.episodes, 20_000)
    walk_eps = collect(env, walk, args.episodes, 30_000)
    out["episode_lengths"] = {"random": lengths(random_eps), "feasible_walk": lengths(walk_eps)}

    cfg = ModelConfig(encoder="resnet")
    out["model"] = dataclasses.asdict(cfg)
    model = DAFModel(lib, shape, cfg)
    out["encoder_params"] = sum(p.numel() for p in model.encoder.parameters())
    out["model_params"] = sum(p.numel() for p in model.parameters())
    frame = torch.from_numpy(random_eps[0].obs[:1])  # (1, 128, 128, 3) uint8

    def encode_one() -> None:
        with torch.inference_mode():
            model.encode(frame)

    enc_opt = torch.optim.Adam(model.encoder.parameters())
    frames64 = torch.from_numpy(np.concatenate([e.obs for e in walk_eps])[:64])

    def encoder_step() -> None:
        loss = model.encode(frames64).square().mean()
        enc_opt.zero_grad(set_to_none=True)
        loss.backward()  # type: ignore[no-untyped-call]
        enc_opt.step()

    out["encode_one_frame_ms"] = median_ms(timed(encode_one, 100))
    out["encoder_train_step_b64_ms"] = median_ms(timed(encoder_step, 20))

    b, h = 64, 9
    buf = ReplayBuffer(shape, lib.max_params, capacity=1_000_000)
    buf.add(random_eps + walk_eps)
    model = DAFModel(lib, shape, cfg)
    per_update = statistics.median(timed(training_update(model, buf, b, h, rng), args.updates,
                                         warmup=5))
    state_dim = daf.make("kitchen", task="kitchen").observation_space["state"].shape[0]
    state_buf = ReplayBuffer((state_dim,), lib.max_params, capacity=1_000_000)
    state_buf.add([Episode(obs=rng.standard_normal((len(e), state_dim)).astype(np.float32),
                           skills=e.skills, params=e.params, feasible=e.feasible, task=e.task,
                           success=e.success, env_steps=e.env_steps)
                   for e in random_eps + walk_eps])
    state_model = DAFModel(lib, (state_dim,), ModelConfig())
    state_update = statistics.median(timed(training_update(state_model, state_buf, b, h, rng),
                                           args.updates, warmup=5))
    out["training"] = {
        "what": "overshooting updates (sample + uint8 frames to tensors + forward + backward + "
                "clip + Adam), default ModelConfig(encoder='resnet')",
        "data": f"buffer of the {len(random_eps)} random + {len(walk_eps)} feasible-walk "
                f"Kitchen episodes above ({len(buf)} rows of real 128x128 frames)",
        "batch_size": b, "overshoot": h, "updates": args.updates,
        "median_update_ms": 1e3 * per_update,
        "sequences_per_s": b / per_update,
        "steps_per_s": b * h / per_update,
        "state_mlp_median_update_ms": 1e3 * state_update,
        "state_mlp_sequences_per_s": b / state_update,
    }

    memory: dict[str, object] = {
        "what": f"ReplayBuffer observation storage (distinct frames + int64 frame index per "
                f"row) after adding {args.fill} of the measured episodes (cycled), scaled to "
                "1000 episodes; 'flat' is the one-obs-row-per-attempt layout of the buffer "
                "before distinct frames (rows x bytes per row); 'total' adds the per-row "
                "skill, params, feasible, episode and task arrays",
        "bytes_per_frame_uint8": int(np.prod(shape)),
        "bytes_per_frame_float32": 4 * int(np.prod(shape)),
    }
    per_1000 = 1000 / args.fill / 1e6
    for name, eps in (("random", random_eps), ("feasible_walk", walk_eps)):
        u8 = buffer_memory(eps, shape, args.fill, lib.max_params, np.uint8)
        f32 = buffer_memory(eps, shape, args.fill, lib.max_params, np.float32)
        memory[name] = {
            "rows_per_episode": u8["rows"] / args.fill,
            "frames_per_episode": u8["frames"] / args.fill,
            "uint8_MB_per_1000_episodes": u8["obs_bytes"] * per_1000,
            "float32_MB_per_1000_episodes": f32["obs_bytes"] * per_1000,
            "flat_uint8_MB_per_1000_episodes": u8["flat_obs_bytes"] * per_1000,
            "flat_float32_MB_per_1000_episodes": f32["flat_obs_bytes"] * per_1000,
            "total_uint8_MB_per_1000_episodes": u8["total_bytes"] * per_1000,
            "flat_over_distinct": u8["flat_obs_bytes"] / u8["obs_bytes"],
            "float32_over_uint8": f32["obs_bytes"] / u8["obs_bytes"],
        }
    out["buffer_memory"] = memory
    env.close()
    out["bench_wall_s"] = time.perf_counter() - start

    args.out.parent.mkdir(parents=True, exist_ok=True)
    args.out.write_text(json.dumps(out, indent=2) + "\n")
    e, t = out["env"], out["training"]
    assert isinstance(e, dict) and isinstance(t, dict)
    print(f"render 128x128: {e['render_ms']['median']:.2f} ms "
          f"({100 * e['render_share_of_step']:.0f}% of a {e['step_ms']['median']:.2f} ms step)")
    print(f"encode 1 frame: {out['encode_one_frame_ms']:.2f} ms; ResNet fwd+bwd+Adam B=64: "
          f"{out['encoder_train_step_b64_ms']:.1f} ms")
    print(f"training from pixels B={b} H={h}: {t['median_update_ms']:.1f} ms/update = "
          f"{t['sequences_per_s']:.0f} sequences/s (states: {t['state_mlp_sequences_per_s']:.0f})")
    for name in ("random", "feasible_walk"):
        m = memory[name]
        assert isinstance(m, dict)
        print(f"buffer, {name} episodes ({m['rows_per_episode']:.1f} rows, "
              f"{m['frames_per_episode']:.1f} distinct frames): "
              f"{m['uint8_MB_per_1000_episodes']:.0f} MB / 1000 episodes as uint8 "
              f"(flat layout {m['flat_uint8_MB_per_1000_episodes']:.0f} MB), "
              f"{m['float32_MB_per_1000_episodes']:.0f} MB as float32 "
              f"(flat {m['flat_float32_MB_per_1000_episodes']:.0f} MB)")
    print(f"wrote {args.out} ({out['bench_wall_s']:.0f} s)")


if __name__ == "__main__":
    run_script(main)
