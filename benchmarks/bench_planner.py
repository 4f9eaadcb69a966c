"""One planning decision (Algorithm 2) at N = 1000, H = 9 with Tool-Use-sized dimensions.

Reports the median latency over repeats (after a first decision whose time is reported
too) and the achieved FLOP rate (FLOPs of every matrix product the decision runs, counted by
``torch.utils.flop_counter``) as a fraction of the FLOP rate of a dense float32 1024^3 matmul
measured in the same run (``fraction_of_matmul``), and of a matmul of the planner's own
largest layer shape, with the process's page faults per decision. These roll every plan out
to H (``planner.bound = False``): an untrained model's affordances are all near 0.5, and
branch and bound on them says nothing about a trained one. Branch and bound (the default
planner) is measured on the shipped trained Tool-Use model instead, on the observations of
its own episodes, against the full rollout of the same decisions (``trained``; skipped with
``--no-trained``). ``--allocator tuned``
(the default) first calls :func:`daf.runtime.tune_malloc`, as the ``daf`` command does;
``--allocator default`` leaves glibc's malloc as it is. Writes
``results/bench/planner.json`` (tuned) or ``results/bench/planner_default_malloc.json``.

    python benchmarks/bench_planner.py [--threads 2] [--repeats 30] [--allocator default]
"""

from __future__ import annotations

import argparse
import json
import platform
import resource
import statistics
import time
from dataclasses import replace
from importlib.resources import files
from pathlib import Path

import torch
from torch.utils.flop_counter import FlopCounterMode

from daf.cli import DEMO_CHECKPOINT
from daf.configs import get_config
from daf.errors import run_script
from daf.models import DAFModel
from daf.models.world_model import obs_array, obs_tensor
from daf.planning import PlannerConfig, ShootingPlanner
from daf.planning.methods import make_planner
from daf.planning.policy import PlannerPolicy
from daf.runtime import tune_malloc
from daf.skills.library import SkillLibrary, SkillSpec
from daf.training.checkpoint import PolicyFile, load_policy
from daf.training.envs import make_env
from daf.training.evaluate import load_model

OBS_DIM = 32  # object poses + gripper state, about what the Tool-Use state holds


def tool_use_sized_library() -> SkillLibrary:
    """12 discrete skills with up to 4 parameters and 3 goal skills, like Tool-Use."""
    box4 = ((-1.0,) * 4, (1.0,) * 4, ("a", "b", "c", "d"))
    skills = [SkillSpec("grasp", o, (-1.0,) * 3, (1.0,) * 3, ("x", "y", "z"))
              for o in ("tool", "cube1", "cube2")]
    skills += [SkillSpec("place", o, (-1.0,) * 2, (1.0,) * 2, ("x", "y"))
               for o in ("target", "cube1", "table")]
    skills += [SkillSpec("hook", o, *box4) for o in ("cube1", "cube2")]
    skills += [SkillSpec("poke", "cube2", *box4)]
    skills += [SkillSpec("on_target", "cube1", goal_for=("red",)),
               SkillSpec("on_target", "cube2", goal_for=("blue",)),
               SkillSpec("on_cube1_on_target", "cube2", goal_for=("stack",))]
    return SkillLibrary(skills=tuple(skills), tasks=("red", "blue", "stack"))


def count_flops(run: object) -> int:
    """FLOPs (2 per multiply-add) of every matrix product ``run()`` executes, as counted by
    :class:`torch.utils.flop_counter.FlopCounterMode` (GRU cells included)."""
    with FlopCounterMode(display=False) as counter:
        run()  # type: ignore[operator]
    return int(counter.get_total_flops())


def matmul_rate(m: int, k: int, n: int, repeats: int,
                dtype: torch.dtype = torch.float32) -> float:
    """FLOP/s of a dense (m x k) @ (k x n) matmul in ``dtype``, median over repeats."""
    a, b = torch.randn(m, k, dtype=dtype), torch.randn(k, n, dtype=dtype)
    for _ in range(3):
        a @ b
    times = []
    for _ in range(repeats):
        t = time.perf_counter()
        a @ b
        times.append(time.perf_counter() - t)
    return 2 * m * k * n / statistics.median(times)


def decision_latency(planner: ShootingPlanner, obs: object, goal: int,
                     repeats: int) -> tuple[list[float], int]:
    """Seconds per planning decision after 5 warm-up decisions, and the minor page faults
    of the process during the timed ones."""
    gen = torch.Generator().manual_seed(0)
    for _ in range(5):
        planner.plan(obs, goal, gen)  # type: ignore[arg-type]
    times = []
    faults = resource.getrusage(resource.RUSAGE_SELF).ru_minflt
    for _ in range(repeats):
        t = time.perf_counter()
        planner.plan(obs, goal, gen)  # type: ignore[arg-type]
        times.append(time.perf_counter() - t)
    return times, resource.getrusage(resource.RUSAGE_SELF).ru_minflt - faults


def trained_observations(policy: PolicyFile, episodes: int) -> list[tuple[object, int]]:
    """(observation, goal skill) of every decision of the policy's greedy MPC episodes on
    the evaluation seeds 1000000.., ``episodes`` per task of its env."""
    env = make_env(policy.config.env)
    lib = env.library
    planner = make_planner(policy.config.method, load_model(policy), lib, policy.config.planner)
    act = PlannerPolicy(planner, lib, torch.Generator().manual_seed(0))
    out: list[tuple[object, int]] = []
    for j in range(episodes * len(lib.tasks)):
        obs, _ = env.reset(seed=1_000_000 + j)
        done = False
        while not done:
            out.append((obs_array(dict(obs)), lib.goal_skill(lib.tasks[int(obs["task"])])))
            action = act(obs)
            obs, _, terminated, truncated, _ = env.step(
                {"skill": action["skill"], "params": action["params"]})
            done = terminated or truncated
    env.close()
    return out


def trained_model(repeats: int, matmul_flops: float) -> dict[str, object]:
    """The shipped trained Tool-Use model (``daf demo``'s) at N = 1000, H = 9, on the
    observations of its own episodes: per observation the median decision time with branch
    and bound (``planner.bound``, the default) and without, interleaved; the median over
    observations of each and of their ratio, the share of (plan, position) rows the bound
    evaluates, and the FLOP rate of the bounded decisions."""
    policy = load_policy(Path(str(files("daf") / "assets" / DEMO_CHECKPOINT)))
    cfg = replace(policy.config.planner, num_samples=1000, horizon=9, bound=True)
    model = load_model(policy)
    lib = policy.library
    bounded = ShootingPlanner(model, lib, cfg)
    full = ShootingPlanner(model, lib, replace(cfg, bound=False))
    observations = trained_observations(policy, episodes=2)
    on, off, ratios, rows, flops = [], [], [], [], []
    per = max(1, repeats // 10)
    for obs, goal in observations:
        t_on, t_off = [], []
        for k in range(per):
            for planner, times in ((bounded, t_on), (full, t_off)):
                gen = torch.Generator().manual_seed(k)
                t = time.perf_counter()
                planner.plan(obs, goal, gen)  # type: ignore[arg-type]
                times.append(time.perf_counter() - t)
        on.append(statistics.median(t_on))
        off.append(statistics.median(t_off))
        ratios.append(on[-1] / off[-1])
        x = obs_tensor(obs).unsqueeze(0)  # type: ignore[arg-type]
        scores = bounded.sample(x, goal, torch.Generator().manual_seed(0), bound=True).log_scores
        rows.append(float(torch.isfinite(scores).float().mean()))
        gen = torch.Generator().manual_seed(0)
        flops.append(count_flops(lambda: bounded.plan(obs, goal, gen)))  # noqa: B023
    achieved = statistics.median(f / t for f, t in zip(flops, on, strict=True))
    return {
        "what": "the shipped Tool-Use model (src/daf/assets/tool_use_demo.pt), "
                "the observations of its greedy episodes, 2 per task",
        "decisions": len(observations),
        "repeats_per_decision": per,
        "median_latency_ms_bound": statistics.median(on) * 1e3,
        "median_latency_ms_full": statistics.median(off) * 1e3,
        "median_ratio_bound_to_full": statistics.median(ratios),
        "median_share_of_rows_evaluated": statistics.median(rows),
        "fraction_of_matmul_bound": achieved / matmul_flops,
    }


def add_allocator_args(ap: argparse.ArgumentParser, name: str) -> None:
    """``--out`` and ``--allocator`` of a benchmark writing ``results/bench/<name>.json``."""
    ap.add_argument("--out", type=Path, default=None,
                    help=f"default: results/bench/{name}.json, with --allocator default "
                         f"results/bench/{name}_default_malloc.json")
    ap.add_argument("--allocator", default="tuned", choices=["tuned", "default"],
                    help="tuned: daf.runtime.tune_malloc() first, as the daf command does")


def apply_allocator(args: argparse.Namespace, name: str) -> bool:
    """Tune malloc if ``--allocator tuned`` (True if it was) and fill in the default ``--out``."""
    tuned = args.allocator == "tuned" and tune_malloc()
    if args.out is None:
        suffix = "" if args.allocator == "tuned" else "_default_malloc"
        args.out = Path(f"results/bench/{name}{suffix}.json")
    return tuned


def main() -> None:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--threads", type=int, default=2)
    ap.add_argument("--repeats", type=int, default=30)
    ap.add_argument("--dynamics", default="recurrent", choices=["recurrent", "mlp"])
    ap.add_argument("--no-trained", action="store_true",
                    help="skip the shipped trained model's decisions (branch and bound)")
    add_allocator_args(ap, "planner")
    args = ap.parse_args()
    tuned = apply_allocator(args, "planner")
    torch.set_num_threads(args.threads)
    torch.manual_seed(0)
    lib = tool_use_sized_library()
    cfg = get_config("tool-use-paper").model
    model = DAFModel(lib, (OBS_DIM,), replace(cfg, dynamics=args.dynamics)).eval()
    obs = torch.randn(OBS_DIM).numpy()
    goal = lib.goal_skill("stack")
    # every plan rolled out to H (no branch and bound): the FLOPs of Algorithm 2 itself,
    # whatever the untrained weights predict
    planner = ShootingPlanner(model, lib, PlannerConfig(num_samples=1000, horizon=9,
                                                        bound=False))
    gen = torch.Generator().manual_seed(0)
    flops = count_flops(lambda: planner.plan(obs, goal, gen))
    t = time.perf_counter()
    planner.plan(obs, goal, gen)
    first_s = time.perf_counter() - t
    times, faults = decision_latency(planner, obs, goal, args.repeats)
    peak = matmul_rate(1024, 1024, 1024, args.repeats, torch.float32)
    # the planner's largest layer shape: f_A's hidden layer on the 2N sampled+goal rows
    same_shape = matmul_rate(2000, cfg.hidden_dim, cfg.hidden_dim, args.repeats, torch.float32)
    latency = statistics.median(times)
    achieved = flops / latency
    result = {
        "what": "one planning decision, N=1000 plans, H=9, tool-use-sized dims",
        "num_samples": 1000,
        "horizon": 9,
        "num_skills": lib.num_skills,
        "max_params": lib.max_params,
        "obs_dim": OBS_DIM,
        "model": {"dynamics": args.dynamics, "latent_dim": cfg.latent_dim,
                  "hidden_dim": cfg.hidden_dim, "rnn_dim": cfg.rnn_dim},
        "threads": args.threads,
        "allocator": "tuned" if tuned else "default",
        "repeats": args.repeats,
        "flops_per_decision": flops,
        "float32": {
            "median_latency_ms": latency * 1e3,
            "min_latency_ms": min(times) * 1e3,
            "achieved_gflops": achieved / 1e9,
            "matmul_1024_gflops": peak / 1e9,
            "fraction_of_matmul": achieved / peak,
            "matmul_2000x256x256_gflops": same_shape / 1e9,
            "fraction_of_same_shape_matmul": achieved / same_shape,
            "first_decision_s": first_s,
            "page_faults_per_decision": faults / len(times),
        },
        "torch": torch.__version__,
        "cpu": platform.processor() or platform.machine(),
    }
    if not args.no_trained:
        result["trained"] = trained_model(args.repeats, peak)
    args.out.parent.mkdir(parents=True, exist_ok=True)
    args.out.write_text(json.dumps(result, indent=2) + "\n")
    print(json.dumps(result, indent=2))


if __name__ == "__main__":
    run_script(main)
