"""One planning decision (Algorithm 2) at N = 1000, H = 9 with Tool-Use-sized dimensions.

Reports, for the float32 planner and the bfloat16-autocast one (``planner.precision``), each
eager and compiled (``planner.compile``; all four measured interleaved in the same run, after
a first, compiling decision whose time is reported too), the median latency over repeats and
the achieved FLOP rate (FLOPs of every matrix product the decision runs, counted by
``torch.utils.flop_counter``) as a fraction of the FLOP rate of a dense 1024^3 matmul of the
same dtype measured in the same run (``fraction_of_matmul``), and of a matmul of the planner's own
largest layer shape, with the process's page faults per decision. ``--allocator tuned``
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
from pathlib import Path

import torch
from torch.utils.flop_counter import FlopCounterMode

from daf.models import DAFModel
from daf.planning import PlannerConfig, ShootingPlanner
from daf.runtime import tune_malloc
from daf.skills.library import SkillLibrary, SkillSpec
from daf.training.presets import preset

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
    ap.add_argument("--no-compile", action="store_true",
                    help="skip the torch.compile-d variants (planner.compile)")
    add_allocator_args(ap, "planner")
    args = ap.parse_args()
    tuned = apply_allocator(args, "planner")
    torch.set_num_threads(args.threads)
    torch.manual_seed(0)
    lib = tool_use_sized_library()
    cfg = preset("tool-use-rnn").model
    from dataclasses import replace

    model = DAFModel(lib, (OBS_DIM,), replace(cfg, dynamics=args.dynamics)).eval()
    obs = torch.randn(OBS_DIM).numpy()
    goal = lib.goal_skill("stack")
    variants = {"float32": ("float32", False), "bfloat16": ("bfloat16", False)}
    if not args.no_compile:
        variants.update({"float32_compiled": ("float32", True),
                         "bfloat16_compiled": ("bfloat16", True)})
    planners = {v: ShootingPlanner(model, lib, PlannerConfig(num_samples=1000, horizon=9,
                                                             precision=p, compile=c))
                for v, (p, c) in variants.items()}
    gen = torch.Generator().manual_seed(0)
    flops = count_flops(lambda: planners["float32"].plan(obs, goal, gen))
    compile_s = {}
    for v, planner in planners.items():  # the first decision compiles
        t = time.perf_counter()
        planner.plan(obs, goal, gen)
        compile_s[v] = time.perf_counter() - t
    # interleave the variants so that machine load affects all alike
    times: dict[str, list[float]] = {v: [] for v in planners}
    faults = dict.fromkeys(planners, 0)
    for _ in range(3):
        for v, planner in planners.items():
            t, f = decision_latency(planner, obs, goal, max(1, args.repeats // 3))
            times[v] += t
            faults[v] += f
    dtypes = {"float32": torch.float32, "bfloat16": torch.bfloat16}
    peaks = {p: matmul_rate(1024, 1024, 1024, args.repeats, dtypes[p]) for p in dtypes}
    # the planner's largest layer shape: f_A's hidden layer on the 2N sampled+goal rows
    same_shapes = {p: matmul_rate(2000, cfg.hidden_dim, cfg.hidden_dim, args.repeats, dtypes[p])
                   for p in dtypes}
    per_precision = {}
    for v, (p, _) in variants.items():
        latency = statistics.median(times[v])
        achieved = flops / latency
        peak, same_shape = peaks[p], same_shapes[p]
        per_precision[v] = {
            "median_latency_ms": latency * 1e3,
            "min_latency_ms": min(times[v]) * 1e3,
            "achieved_gflops": achieved / 1e9,
            "matmul_1024_gflops": peak / 1e9,
            "fraction_of_matmul": achieved / peak,
            "matmul_2000x256x256_gflops": same_shape / 1e9,
            "fraction_of_same_shape_matmul": achieved / same_shape,
            "first_decision_s": compile_s[v],
            "page_faults_per_decision": faults[v] / len(times[v]),
        }
    f32, b16 = per_precision["float32"], per_precision["bfloat16"]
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
        **per_precision,
        "bf16_speedup": f32["median_latency_ms"] / b16["median_latency_ms"],
        **({"compiled_speedup_float32": f32["median_latency_ms"]
            / per_precision["float32_compiled"]["median_latency_ms"],
            "compiled_speedup_bfloat16": b16["median_latency_ms"]
            / per_precision["bfloat16_compiled"]["median_latency_ms"]}
           if "float32_compiled" in per_precision else {}),
        "bf16_fraction_of_float32_matmul": b16["achieved_gflops"] / f32["matmul_1024_gflops"],
        "torch": torch.__version__,
        "cpu": platform.processor() or platform.machine(),
    }
    args.out.parent.mkdir(parents=True, exist_ok=True)
    args.out.write_text(json.dumps(result, indent=2) + "\n")
    print(json.dumps(result, indent=2))


if __name__ == "__main__":
    main()
