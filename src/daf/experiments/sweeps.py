"""Experiments: named sweeps of methods x seeds, run in worker processes, resumable.

Each run is an ordinary ``daf train`` run folder, ``<runs>/<experiment>/<method>-seed<k>``;
a sweep started again resumes unfinished runs from their checkpoints and skips finished ones.
When runs finish, their scalar logs are copied to ``results/<experiment>/logs/`` and
``results/<experiment>/summary.json`` is rewritten from those logs alone:

    {method: {task: [{"episodes": n, "success": mean, "std": s, "seeds": k}, ...]}}

(mean and standard deviation over the seeds evaluated at ``n`` collected episodes).

Model snapshots stay in the run folders; the plan-score and calibration figures read the
seed-0 snapshots nearest to the experiment's ``snapshot_episodes`` from there and cache what
they computed beside the figures.
"""

from __future__ import annotations

import csv
import json
import shutil
from collections.abc import Sequence
from concurrent.futures import FIRST_COMPLETED, Future, ProcessPoolExecutor, wait
from concurrent.futures.process import BrokenProcessPool
from dataclasses import dataclass, field, replace
from pathlib import Path
from typing import Any

import numpy as np

from daf.errors import DafError
from daf.experiments.derived import atomic_write
from daf.runtime import tune_malloc_from_env
from daf.training.config import SEED_LIMIT, RunConfig


@dataclass(frozen=True)
class Experiment:
    """A sweep: methods (name -> named configuration), seeds, and the episode budget."""

    name: str
    methods: dict[str, str]
    seeds: tuple[int, ...] = (0, 1, 2)
    episodes: int = 1000
    description: str = ""
    snapshot_episodes: tuple[int, ...] = (200, 400, 1000)
    """Collected-episode counts whose nearest seed-0 model snapshots the figures read."""
    budgets: dict[str, int] = field(default_factory=dict)
    """Per-method episode budgets that differ from ``episodes``."""
    sources: dict[str, str] = field(default_factory=dict)
    """Fine-tuning: method -> the method whose final model of the same seed initialises it
    (``RunConfig.init_from``); a run starts only after its source run has finished."""
    overrides: dict[str, dict[str, Any]] = field(default_factory=dict)
    """Ablations: method -> {dotted field path: value} applied to its named configuration
    (e.g. ``{"loop.affordance_probes": 0}``)."""

    def budget(self, method: str) -> int:
        return self.budgets.get(method, self.episodes)

    def config(self, method: str) -> RunConfig:
        """The run configuration of ``method``: its named configuration and overrides."""
        from daf.configs import get_config, with_overrides

        return with_overrides(get_config(self.methods[method]), self.overrides.get(method, {}))


def _same(*names: str) -> dict[str, str]:
    return {n: n for n in names}


EXPERIMENTS: dict[str, Experiment] = {
    "tool-use": Experiment(
        "tool-use", _same("tool-use", "tool-use-paper", "tool-use-mlp", "tool-use-gcplanet"),
        episodes=1000,
        description="red and blue learned jointly (the paper's Fig. 3, left two plots; "
                    "plan scores of Fig. 4)"),
    "stack": Experiment(
        "stack", _same("stack", "stack-paper", "stack-mlp", "stack-gcplanet"), episodes=1500,
        snapshot_episodes=(200, 400, 1000, 1500),
        description="tool-use + stack learned jointly (the paper's Fig. 3, right plot)"),
    "kitchen-pixels": Experiment(
        "kitchen-pixels",
        _same("kitchen-pixels", "kitchen-pixels-paper", "kitchen-pixels-gcplanet"),
        episodes=1500, snapshot_episodes=(300, 900, 1500),
        description="get-tea and get-coffee learned jointly from 128 x 128 RGB frames "
                    "(the paper's Fig. 5)"),
    "kitchen-transfer": Experiment(
        "kitchen-transfer",
        _same("kitchen-tea", "kitchen-coffee-finetune", "kitchen-coffee-scratch"),
        episodes=900, budgets={"kitchen-tea": 600, "kitchen-coffee-finetune": 300},
        sources={"kitchen-coffee-finetune": "kitchen-tea"}, snapshot_episodes=(300, 600, 900),
        description="get-coffee fine-tuned from get-tea against from scratch, on the "
                    "hand-defined features (the paper's Fig. 6)"),
    "tool-use-ablations": Experiment(
        "tool-use-ablations", {"no-probes": "tool-use", "eval-n-1000": "tool-use"},
        episodes=1000,
        overrides={"no-probes": {"loop.affordance_probes": 0},
                   "eval-n-1000": {"loop.eval_num_samples": None}},
        description="the tool-use recipe without its affordance probes, and evaluated with "
                    "N = 1000 plans instead of 3000"),
    "stack-ablations": Experiment(
        "stack-ablations", {"no-archive": "stack", "no-param-proposal": "stack"},
        episodes=1500, snapshot_episodes=(200, 400, 1000, 1500),
        overrides={"no-archive": {"loop.archive_prob": 0.0},
                   "no-param-proposal": {"model.param_bins": 0, "planner.param_proposal": 0.0,
                                         "optim.param_goal_weight": 0.0}},
        description="the stack recipe without archive starts, and without the learned "
                    "parameter proposal f_theta"),
    "synthetic": Experiment(
        "synthetic", {"daf": "synthetic-fast"}, seeds=(0, 1), episodes=200,
        description="the lock-chain env; a smoke test of the sweep machinery"),
}

LOG_FILES = ("config.json", "seed.csv", "train.csv", "eval.csv")


def get_experiment(name: str) -> Experiment:
    if name not in EXPERIMENTS:
        raise DafError(f"unknown experiment {name!r}; allowed: {', '.join(EXPERIMENTS)}")
    return EXPERIMENTS[name]


def run_name(method: str, seed: int) -> str:
    return f"{method}-seed{seed}"


def _train_one(cfg: RunConfig, seed: int, episodes: int, run_dir: str,
               init_from: str | None = None, threads: int | None = None) -> dict[str, object]:
    """Worker: start, resume or skip one run; returns what it reached."""
    from daf.training import resume, train
    from daf.training.checkpoint import CHECKPOINT_DIR, CONFIG_FILE, LATEST

    folder = Path(run_dir)
    if (folder / CONFIG_FILE).exists() and (folder / CHECKPOINT_DIR / LATEST).exists():
        # a resumed run stops at this sweep's budget (``--episodes``) where that is below
        # the budget it was started with
        summary = resume(folder, stop_after=episodes, threads=threads)
    else:
        if folder.exists():  # a run that died before its first checkpoint: start over
            shutil.rmtree(folder)
        cfg = replace(cfg, seed=seed, loop=replace(cfg.loop, total_episodes=episodes),
                      init_from=init_from if init_from is not None else cfg.init_from)
        summary = train(cfg, folder, threads=threads)
    return {"run_dir": run_dir, "episodes": summary.episodes,
            "iteration_s": iteration_seconds(folder / "train.csv")}


def iteration_seconds(train_csv: Path) -> float:
    """The sum of a run's logged iteration times (``wall_s`` of every ``train.csv`` row: the
    whole run, across resumes; the seed episodes are not in it)."""
    if not train_csv.exists():
        return 0.0
    with train_csv.open() as f:
        return sum(float(row["wall_s"]) for row in csv.DictReader(f) if row.get("wall_s"))


def run_experiment(
    exp: Experiment, runs_root: Path, results_root: Path, workers: int = 2,
    methods: Sequence[str] | None = None, seeds: Sequence[int] | None = None,
    episodes: int | None = None, threads: int | None = None,
) -> dict[str, object]:
    """Run (or resume) every run of ``exp`` and write its results; returns the summary.
    ``threads``: torch threads per worker (default: each run's ``loop.torch_threads``)."""
    chosen = list(methods or exp.methods)
    unknown = [m for m in chosen if m not in exp.methods]
    if unknown:
        raise DafError(f"unknown methods {unknown} for {exp.name}; allowed: "
                       f"{', '.join(exp.methods)}")
    if workers < 1:
        raise DafError(f"--workers must be at least 1, got {workers}")
    if threads is not None and (isinstance(threads, bool) or threads < 1):
        raise DafError(f"--threads must be at least 1, got {threads}")
    bad = [s for s in (seeds or exp.seeds) if not 0 <= s < SEED_LIMIT]
    if bad:
        raise DafError(f"--seeds must be ints in [0, 2^32), got {bad}")
    missing = [f"{m} (needs {exp.sources[m]})" for m in chosen
               if m in exp.sources and exp.sources[m] not in chosen
               and not _finished(runs_root / exp.name, exp.sources[m], seeds or exp.seeds,
                                 episodes or exp.budget(exp.sources[m]))]
    if missing:
        raise DafError(f"fine-tuned methods need their source runs: {', '.join(missing)}; "
                       "add the source to --methods")

    def job(method: str, seed: int) -> tuple[RunConfig, int, int, str, str | None, int | None]:
        source = exp.sources.get(method)
        init = (str(runs_root / exp.name / run_name(source, seed)) if source else None)
        return (exp.config(method), seed, episodes or exp.budget(method),
                str(runs_root / exp.name / run_name(method, seed)), init, threads)

    pending = [(m, s) for m in chosen for s in (seeds or exp.seeds)]
    done: set[tuple[str, int]] = set()
    failed: dict[tuple[str, int], str] = {}
    tries: dict[tuple[str, int], int] = {}
    wall: dict[str, float] = {}

    def ready(m: str, s: int) -> bool:
        source = exp.sources.get(m)
        return source is None or source not in chosen or (source, s) in done

    while pending:
        # workers tune malloc as the daf command does, whichever way they are started; a
        # worker that dies breaks the pool: its runs go back to pending, resumed from their
        # last checkpoints in a fresh pool
        with ProcessPoolExecutor(max_workers=workers, initializer=tune_malloc_from_env) as pool:
            running: dict[Future[dict[str, object]], tuple[str, int]] = {}
            broken = False
            while (pending or running) and not broken:
                for m, s in list(pending):
                    if ready(m, s):
                        running[pool.submit(_train_one, *job(m, s))] = (m, s)
                        pending.remove((m, s))
                if not running:
                    break  # what is left waits on a source run that failed
                finished, _ = wait(running, return_when=FIRST_COMPLETED)
                for fut in finished:
                    key = running.pop(fut)
                    try:
                        res = fut.result()
                    except BrokenProcessPool:
                        broken = True
                        _retry(key, "its worker process died", tries, pending, failed)
                        continue
                    except Exception as err:  # a run's own error: report it, go on
                        failed[key] = f"{type(err).__name__}: {err}"
                        print(f"{exp.name}/{run_name(*key)}: failed: {failed[key]}", flush=True)
                        continue
                    done.add(key)
                    _record(exp, results_root, res, wall)
            if broken:  # the runs still in the broken pool are retried too
                for key in running.values():
                    _retry(key, "its pool broke", tries, pending, failed)
        if not any(ready(m, s) for m, s in pending):
            for key in pending:
                failed[key] = f"its source run {exp.sources[key[0]]}-seed{key[1]} failed"
            break
    if failed:
        names = ", ".join(f"{run_name(*k)} ({why})" for k, why in sorted(failed.items()))
        raise DafError(f"{len(failed)} run(s) of {exp.name} failed: {names}; the others "
                       "finished; run the same command again to resume")
    return write_summary(results_root / exp.name)


MAX_RETRIES = 2
"""Restarts of a run whose worker process died before it counts as failed."""


def _retry(key: tuple[str, int], why: str, tries: dict[tuple[str, int], int],
           pending: list[tuple[str, int]], failed: dict[tuple[str, int], str]) -> None:
    tries[key] = tries.get(key, 0) + 1
    if tries[key] > MAX_RETRIES:
        failed[key] = f"{why}, {tries[key]} times"
    else:
        print(f"{run_name(*key)}: {why}; resuming it from its last checkpoint", flush=True)
        pending.append(key)


def _record(exp: Experiment, results_root: Path, res: dict[str, object],
            wall: dict[str, float]) -> None:
    """Copy a finished run's logs to the results and rewrite the summary."""
    name = Path(str(res["run_dir"])).name
    wall[name] = float(res["iteration_s"])  # type: ignore[arg-type]
    collect_logs(Path(str(res["run_dir"])), results_root / exp.name / "logs" / name)
    _record_wall(results_root / exp.name, {name: wall[name]})
    write_summary(results_root / exp.name)
    print(f"{exp.name}/{name}: {res['episodes']} episodes, {wall[name]:.0f} s of iterations",
          flush=True)


def _finished(exp_dir: Path, method: str, seeds: Sequence[int], budget: int) -> bool:
    """Whether every seed of ``method`` has saved its model at ``budget`` episodes."""
    return all((exp_dir / run_name(method, s) / "checkpoints" / f"model_{budget:06d}.pt")
               .is_file() for s in seeds)


def collect_logs(run_dir: Path, dest: Path) -> None:
    """Copy a run's scalar logs (small text files) next to the experiment's results."""
    dest.mkdir(parents=True, exist_ok=True)
    for name in LOG_FILES:
        if (run_dir / name).exists():
            shutil.copyfile(run_dir / name, dest / name)


def nearest_snapshots(run_dir: Path, targets: Sequence[int]) -> dict[int, Path]:
    """{episodes: path} of the run's ``checkpoints/model_<episodes>.pt`` nearest to each target
    (ties go to the earlier snapshot; several targets may share one)."""
    found = {int(p.stem.split("_")[1]): p
             for p in (run_dir / "checkpoints").glob("model_*.pt")
             if p.stem.split("_")[1].isdigit()}
    if not found:
        return {}
    chosen = {min(found, key=lambda n: (abs(n - t), n)) for t in targets}
    return {n: found[n] for n in sorted(chosen)}


def _record_wall(folder: Path, wall: dict[str, float]) -> None:
    path = folder / "wall_clock.json"
    old = json.loads(path.read_text()) if path.exists() else {}
    old.update({k: round(v, 1) for k, v in wall.items()})
    atomic_write(path, json.dumps(old, indent=2, sort_keys=True) + "\n")


def read_eval(path: Path) -> dict[str, list[tuple[int, float]]]:
    """``eval.csv`` -> {task: [(episodes, success), ...]}."""
    out: dict[str, list[tuple[int, float]]] = {}
    with path.open() as f:
        for row in csv.DictReader(f):
            n = int(float(row["episodes"]))
            for key, value in row.items():
                if key.startswith("success/") and key != "success/mean" and value != "":
                    out.setdefault(key.split("/", 1)[1], []).append((n, float(value)))
    return out


def write_summary(folder: Path) -> dict[str, object]:
    """Aggregate ``folder/logs/<method>-seed<k>/eval.csv`` into ``folder/summary.json``."""
    per: dict[str, dict[str, dict[int, list[float]]]] = {}
    for log in sorted((folder / "logs").glob("*/eval.csv")):
        method = log.parent.name.rsplit("-seed", 1)[0]
        for task, points in read_eval(log).items():
            for n, s in points:
                per.setdefault(method, {}).setdefault(task, {}).setdefault(n, []).append(s)
    summary: dict[str, object] = {
        method: {
            task: [{"episodes": n, "success": float(np.mean(v)), "std": float(np.std(v)),
                    "seeds": len(v)} for n, v in sorted(points.items())]
            for task, points in tasks.items()
        }
        for method, tasks in per.items()
    }
    atomic_write(folder / "summary.json", json.dumps(summary, indent=2) + "\n")
    return summary
