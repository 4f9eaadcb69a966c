"""Experiments: named sweeps of methods x seeds, run in worker processes, resumable.

Each run is an ordinary ``daf train`` run folder, ``<runs>/<experiment>/<method>-seed<k>``;
a sweep started again resumes unfinished runs from their checkpoints and skips finished ones.
When runs finish, their scalar logs are copied to ``results/<experiment>/logs/`` and
``results/<experiment>/summary.json`` is rewritten from those logs alone:

    {method: {task: [{"episodes": n, "success": mean, "std": s, "seeds": k}, ...]}}

(mean and standard deviation over the seeds evaluated at ``n`` collected episodes).

For the plan-score and calibration figures, the model snapshots of seed 0 nearest to the
experiment's ``snapshot_episodes`` are copied to ``results/<experiment>/snapshots/<method>/``
with their weights stored as float16 (about 1.2 MB each for the Tool-Use model).
"""

from __future__ import annotations

import csv
import json
import shutil
from collections.abc import Sequence
from concurrent.futures import FIRST_COMPLETED, Future, ProcessPoolExecutor, wait
from dataclasses import dataclass, field, replace
from pathlib import Path

import numpy as np

from daf.errors import DafError
from daf.experiments.derived import atomic_write
from daf.runtime import tune_malloc_from_env
from daf.training.config import SEED_LIMIT


@dataclass(frozen=True)
class Experiment:
    """A sweep: methods (name -> training preset), seeds, and the episode budget."""

    name: str
    methods: dict[str, str]
    seeds: tuple[int, ...] = (0, 1, 2)
    episodes: int = 1000
    description: str = ""
    snapshot_episodes: tuple[int, ...] = (200, 400, 1000)
    """Collected-episode counts whose nearest seed-0 model snapshots are kept in results."""
    budgets: dict[str, int] = field(default_factory=dict)
    """Per-method episode budgets that differ from ``episodes``."""
    sources: dict[str, str] = field(default_factory=dict)
    """Fine-tuning: method -> the method whose final model of the same seed initialises it
    (``RunConfig.init_from``); a run starts only after its source run has finished."""

    def budget(self, method: str) -> int:
        return self.budgets.get(method, self.episodes)


EXPERIMENTS: dict[str, Experiment] = {
    "tool-use": Experiment(
        "tool-use", {"daf": "tool-use-rnn", "daf-no-rnn": "tool-use-mlp",
                     "gc-planet": "tool-use-gcplanet"}, episodes=1000,
        description="red and blue learned jointly (the paper's Fig. 3, left two plots)"),
    **{name: Experiment(name, {"daf": preset}, episodes=1000,
                        description=f"tool-use DAF with {what} (beyond the paper)")
       for name, preset, what in (
           ("tool-use-consistency", "tool-use-rnn-consistency", "the latent consistency term"),
           ("tool-use-follow-ups", "tool-use-rnn-follow-ups",
            "follow-up probes of each plan's second step"),
           ("tool-use-probes", "tool-use-rnn-probes",
            "4 affordance probes per recorded state"),
           ("tool-use-fourier", "tool-use-rnn-fourier",
            "Fourier features of the skill parameters"),
           ("tool-use-decoder", "tool-use-rnn-decoder", "an observation decoder"),
           ("tool-use-relative", "tool-use-rnn-relative",
            "object-relative features of the state"),
           ("tool-use-ensemble", "tool-use-rnn-ensemble",
            "an ensemble of 3 models planned with together"),
           ("tool-use-obs-norm", "tool-use-rnn-obs-norm",
            "state observations standardised by the seed episodes' statistics"),
           ("tool-use-archive", "tool-use-rnn-archive",
            "archive starts (half of the training episodes return to a rare cell first)"),
           ("tool-use-params", "tool-use-rnn-params",
            "a learned proposal of skill parameters, 0.9 of the plan steps drawn from it"),
       )},
    "tool-use-goals": Experiment(
        "tool-use-goals", {"daf-goals": "tool-use-rnn-goals",
                           "daf-params-goal": "tool-use-rnn-params-goal"}, episodes=1000,
        description="tool-use DAF with the goal labels of every step (daf-goals), and with "
                    "a learned parameter proposal fitted with the goal-reaching steps "
                    "weighted on top (daf-params-goal; both beyond the paper), the "
                    "tool-use experiment's daf otherwise"),
    "tool-use-eval-3000": Experiment(
        "tool-use-eval-3000", {"daf-probes-eval-3000": "tool-use-rnn-probes-eval-3000"},
        episodes=1000,
        description="tool-use DAF with 4 affordance probes per recorded state, evaluated "
                    "with 3000 plans per decision instead of the 1000 it collects with "
                    "(the tool-use-probes experiment's daf otherwise)"),
    "tool-use-epsilon": Experiment(
        "tool-use-epsilon", {"daf-epsilon-0.1": "tool-use-rnn-epsilon-0.1",
                             "daf-epsilon-0.4": "tool-use-rnn-epsilon-0.4"}, episodes=1000,
        description="tool-use DAF with a share of exploratory steps of 0.1 or 0.4 instead of "
                    "the preset's 0.2, which is the tool-use experiment's daf"),
    "tool-use-width": Experiment(
        "tool-use-width", {"daf-ensemble-narrow": "tool-use-rnn-ensemble-narrow",
                           "daf-narrow": "tool-use-rnn-narrow", "daf-wide": "tool-use-rnn-wide"},
        episodes=1000,
        description="tool-use DAF with hidden layers and recurrent state 128 wide instead "
                    "of 256 (an ensemble of 3 such models, and one alone) or 384 wide"),
    "tool-use-ema": Experiment(
        "tool-use-ema", {"daf-ema": "tool-use-rnn-ema",
                         "daf-weight-decay": "tool-use-rnn-weight-decay"}, episodes=1000,
        description="tool-use DAF planning with a moving average of its weights (decay "
                    "0.998) or trained with weight decay 0.1 (AdamW), the tool-use "
                    "experiment's daf otherwise"),
    "tool-use-batch": Experiment(
        "tool-use-batch", {"daf-batch-256": "tool-use-rnn-batch-256",
                           "daf-batch-32": "tool-use-rnn-batch-32",
                           "daf-batch-16": "tool-use-rnn-batch-16"}, episodes=1000,
        description="tool-use DAF with 256, 32 or 16 training windows per update instead "
                    "of 64, the tool-use experiment's daf otherwise"),
    "tool-use-lr": Experiment(
        "tool-use-lr", {"daf-lr-3e-4": "tool-use-rnn-lr-3e-4",
                        "daf-lr-3e-3": "tool-use-rnn-lr-3e-3"}, episodes=1000,
        description="tool-use DAF with the Adam learning rate 3e-4 or 3e-3 instead of 1e-3, "
                    "the tool-use experiment's daf otherwise"),
    "tool-use-dropout": Experiment(
        "tool-use-dropout", {"daf-dropout-0.1": "tool-use-rnn-dropout-0.1",
                             "daf-dropout-0.2": "tool-use-rnn-dropout-0.2"}, episodes=1000,
        description="tool-use DAF trained with dropout 0.1 or 0.2 after every hidden layer, "
                    "the tool-use experiment's daf otherwise"),
    "stack": Experiment(
        "stack", {"daf": "stack-rnn", "daf-no-rnn": "stack-mlp",
                  "gc-planet": "stack-gcplanet"}, episodes=1500,
        snapshot_episodes=(200, 400, 1000, 1500),
        description="tool-use + stack (the paper's Fig. 3, right plot)"),
    "stack-decoder": Experiment(
        "stack-decoder", {"daf": "stack-rnn-decoder", "daf-no-rnn": "stack-mlp-decoder"},
        episodes=1500, snapshot_episodes=(200, 400, 1000, 1500),
        description="tool-use + stack with an observation decoder (beyond the paper)"),
    "stack-goals": Experiment(
        "stack-goals", {"daf": "stack-rnn-decoder-goals", "daf-no-rnn": "stack-mlp-decoder-goals",
                        "daf-unsure": "stack-rnn-decoder-goals-unsure",
                        "daf-relative": "stack-rnn-decoder-goals-relative",
                        "daf-scripted": "stack-rnn-decoder-goals-scripted",
                        "daf-ensemble": "stack-rnn-decoder-goals-ensemble",
                        "daf-archive": "stack-rnn-decoder-goals-archive",
                        "daf-archive-relative": "stack-rnn-decoder-goals-archive-relative",
                        "daf-archive-obs-norm": "stack-rnn-decoder-goals-archive-obs-norm",
                        "daf-archive-hopeless-explore":
                            "stack-rnn-decoder-goals-archive-hopeless-explore",
                        "daf-archive-centred": "stack-rnn-decoder-goals-archive-centred",
                        "daf-archive-ensemble": "stack-rnn-decoder-goals-archive-ensemble",
                        "daf-archive-progress": "stack-rnn-decoder-goals-archive-progress",
                        "daf-archive-params": "stack-rnn-decoder-goals-archive-params",
                        "daf-archive-ensemble-params":
                            "stack-rnn-decoder-goals-archive-ensemble-params",
                        "daf-archive-params-goal": "stack-rnn-decoder-goals-archive-params-goal",
                        "gc-planet": "stack-gcplanet"},
        episodes=1500, snapshot_episodes=(200, 400, 1000, 1500),
        description="tool-use + stack with an observation decoder and the goal labels of "
                    "every step (beyond the paper; daf-unsure adds unsure exploration, "
                    "daf-relative object-relative state features, daf-scripted privileged "
                    "scripted red starts in half of the training stack episodes, "
                    "daf-ensemble an ensemble of 3 models, daf-archive archive starts, "
                    "daf-archive-relative archive starts on the object-relative features, "
                    "daf-archive-obs-norm archive starts on standardised observations, "
                    "daf-archive-hopeless-explore archive starts with the hopeless steps "
                    "explored, daf-archive-centred archive starts in the env with the "
                    "reference's fixed centred placement, daf-archive-ensemble archive "
                    "starts with an ensemble of 3 models, daf-archive-progress archive "
                    "starts weighted toward the cells further along the task's plan, "
                    "daf-archive-params archive starts with a learned parameter proposal, "
                    "daf-archive-ensemble-params both with an ensemble of 3 models, "
                    "daf-archive-params-goal the proposal fitted with the goal-reaching "
                    "steps weighted; "
                    "gc-planet is the stack "
                    "experiment's baseline, which learns no affordances to label)"),
    "tool-use-v1": Experiment(
        "tool-use-v1", {"daf": "tool-use-rnn-v1", "daf-no-rnn": "tool-use-mlp-v1",
                        "gc-planet": "tool-use-gcplanet"},
        episodes=1000,
        description="the tool-use runs as first measured: goal step of the own task only "
                    "(GC-PlaNet's preset is unchanged)"),
    "stack-v1": Experiment(
        "stack-v1", {"daf": "stack-rnn-v1", "daf-no-rnn": "stack-mlp-v1",
                     "gc-planet": "stack-gcplanet-v1"}, episodes=1500,
        snapshot_episodes=(200, 400, 1000, 1500),
        description="the stack runs as first measured: goal step of the own task only, "
                    "no stepping stones in front of plannable tasks"),
    "kitchen-pixels": Experiment(
        "kitchen-pixels", {"daf": "kitchen-pixels-rnn", "gc-planet": "kitchen-pixels-gcplanet",
                           "daf-archive-goals": "kitchen-pixels-rnn-archive-goals",
                           "features-archive-goals": "kitchen-features-rnn-archive-goals",
                           "features-archive-goals-task-pi":
                               "kitchen-features-rnn-archive-goals-task-pi",
                           "features-archive-goals-task-pi-unsure":
                               "kitchen-features-rnn-archive-goals-task-pi-unsure",
                           "features-archive-goals-hopeless-explore":
                               "kitchen-features-rnn-archive-goals-hopeless-explore",
                           "features-archive-goals-decoder-hopeless-explore":
                               "kitchen-features-rnn-archive-goals-decoder-hopeless-explore",
                           "daf-archive-goals-hopeless-explore":
                               "kitchen-pixels-rnn-archive-goals-hopeless-explore",
                           "daf-archive-goals-state-decoder-hopeless-explore":
                               "kitchen-pixels-rnn-archive-goals-state-decoder-hopeless-explore",
                           "features-archive-goals-decoder-hopeless-explore-afforded":
                               "kitchen-features-rnn-archive-goals-decoder-hopeless-explore-"
                               "afforded",
                           "daf-archive-goals-state-decoder-hopeless-explore-afforded":
                               "kitchen-pixels-rnn-archive-goals-state-decoder-hopeless-"
                               "explore-afforded"},
        episodes=1500, snapshot_episodes=(300, 900, 1500),
        description="get-tea and get-coffee learned jointly from 128 x 128 RGB frames "
                    "(the paper's Fig. 5); daf-archive-goals adds archive starts and the "
                    "goal labels of every step (beyond the paper), features-archive-goals "
                    "is the same on the hand-defined features (a control), "
                    "features-archive-goals-task-pi that with f_pi conditioned on the task, "
                    "features-archive-goals-task-pi-unsure also with unsure exploration, "
                    "features-archive-goals-hopeless-explore with the hopeless steps "
                    "explored (-decoder-: with the observation decoder too), "
                    "daf-archive-goals-hopeless-explore the same from pixels, and "
                    "daf-archive-goals-state-decoder-hopeless-explore with a decoder of the "
                    "env's state (a privileged training target); -afforded: the explorer "
                    "executes a random afforded parameter draw, not f_A's best"),
    "kitchen-pixels-high": Experiment(
        "kitchen-pixels-high", {"daf": "kitchen-pixels-high-rnn",
                                "gc-planet": "kitchen-pixels-high-gcplanet",
                                "daf-archive-goals": "kitchen-pixels-high-rnn-archive-goals",
                                "daf-archive-goals-hopeless-explore":
                                    "kitchen-pixels-high-rnn-archive-goals-hopeless-explore",
                                "daf-archive-goals-state-decoder-hopeless-explore":
                                    "kitchen-pixels-high-rnn-archive-goals-state-decoder-"
                                    "hopeless-explore",
                                "daf-archive-goals-state-decoder-hopeless-explore-afforded":
                                    "kitchen-pixels-high-rnn-archive-goals-state-decoder-"
                                    "hopeless-explore-afforded",
                                "daf-archive-goals-state-decoder-hopeless-explore-afforded-"
                                "presence":
                                    "kitchen-pixels-high-rnn-archive-goals-state-decoder-"
                                    "hopeless-explore-afforded-presence",
                                "daf-archive-goals-heavy-state-decoder-hopeless-explore-"
                                "afforded":
                                    "kitchen-pixels-high-rnn-archive-goals-heavy-state-"
                                    "decoder-hopeless-explore-afforded",
                                "daf-archive-goals-state-decoder-hopeless-explore-afforded-"
                                "distill":
                                    "kitchen-pixels-high-rnn-archive-goals-state-decoder-"
                                    "hopeless-explore-afforded-distill",
                                "daf-archive-goals-state-decoder-hopeless-explore-afforded-"
                                "big-beads":
                                    "kitchen-pixels-high-rnn-archive-goals-state-decoder-"
                                    "hopeless-explore-afforded-big-beads",
                                "daf-archive-goals-state-decoder-hopeless-explore-afforded-"
                                "big-beads-params":
                                    "kitchen-pixels-high-rnn-archive-goals-state-decoder-"
                                    "hopeless-explore-afforded-big-beads-params",
                                "daf-archive-goals-state-decoder-hopeless-explore-afforded-"
                                "big-beads-params-shift":
                                    "kitchen-pixels-high-rnn-archive-goals-state-decoder-"
                                    "hopeless-explore-afforded-big-beads-params-shift",
                                "daf-archive-goals-state-decoder-hopeless-explore-afforded-"
                                "big-beads-shift":
                                    "kitchen-pixels-high-rnn-archive-goals-state-decoder-"
                                    "hopeless-explore-afforded-big-beads-shift"},
        episodes=1500, snapshot_episodes=(300, 900, 1500),
        description="kitchen-pixels with the frames from the high camera, which shows the "
                    "beads in the mug with more pixels (daf.envs.kitchen.CAMERAS); "
                    "-presence: the encoder's MLP also reads each channel's mean "
                    "activation (model.keypoint_presence); heavy-state-decoder: the state "
                    "decoder weighed 0.5, not 0.05; -distill: the encoder also trained at a "
                    "later frame of each window, pulled to the rollout's latent there "
                    "(optim.distill_weight); -big-beads: the beads drawn at 3 times their "
                    "radius in the frames, physics unchanged (bead_view_scale); -params: that with "
                    "a learned parameter proposal f_theta, 0.9 of the planner's steps "
                    "drawing theta from it (model.param_bins, planner.param_proposal); -shift: "
                    "that with every training frame shifted by up to a pixel "
                    "(optim.augment_shift)"),
    "kitchen-transfer": Experiment(
        "kitchen-transfer", {"get-tea": "kitchen-tea-features",
                             "scratch": "kitchen-coffee-features",
                             "finetune": "kitchen-coffee-finetune",
                             "scratch-archive": "kitchen-coffee-features-archive",
                             "scratch-archive-goals": "kitchen-coffee-features-archive-goals",
                             "finetune-archive": "kitchen-coffee-finetune-archive",
                             "finetune-archive-goals": "kitchen-coffee-finetune-archive-goals",
                             "get-tea-decoder": "kitchen-tea-features-decoder",
                             "finetune-archive-goals-decoder":
                                 "kitchen-coffee-finetune-archive-goals-decoder",
                             "finetune-archive-goals-decoder-unsure":
                                 "kitchen-coffee-finetune-archive-goals-decoder-unsure",
                             "finetune-archive-goals-decoder-fresh-pi":
                                 "kitchen-coffee-finetune-archive-goals-decoder-fresh-pi",
                             "scratch-archive-goals-decoder":
                                 "kitchen-coffee-features-archive-goals-decoder"},
        episodes=900, budgets={"get-tea": 600, "finetune": 300, "finetune-archive": 300,
                               "finetune-archive-goals": 300, "get-tea-decoder": 600,
                               "finetune-archive-goals-decoder": 300,
                               "finetune-archive-goals-decoder-unsure": 300,
                               "finetune-archive-goals-decoder-fresh-pi": 300},
        sources={"finetune": "get-tea", "finetune-archive": "get-tea",
                 "finetune-archive-goals": "get-tea",
                 "finetune-archive-goals-decoder": "get-tea-decoder",
                 "finetune-archive-goals-decoder-unsure": "get-tea-decoder",
                 "finetune-archive-goals-decoder-fresh-pi": "get-tea-decoder"},
        snapshot_episodes=(300, 600, 900),
        description="get-coffee from scratch vs fine-tuned from get-tea, on the hand-defined "
                    "features (the paper's Fig. 6); the *-archive methods add archive starts "
                    "(beyond the paper), finetune-archive-goals also the goal labels of "
                    "every step, *-decoder an observation decoder (source and fine-tuning), "
                    "*-unsure unsure exploration, *-fresh-pi f_pi not taken from the "
                    "source"),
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


def _train_one(preset_name: str, seed: int, episodes: int, run_dir: str,
               init_from: str | None = None, threads: int | None = None) -> dict[str, object]:
    """Worker: start, resume or skip one run; returns what it reached."""
    from daf.training import preset, resume, train
    from daf.training.checkpoint import CHECKPOINT_DIR, CONFIG_FILE, LATEST

    folder = Path(run_dir)
    if (folder / CONFIG_FILE).exists() and (folder / CHECKPOINT_DIR / LATEST).exists():
        # a resumed run stops at this sweep's budget (``--episodes``) where that is below
        # the budget it was started with
        summary = resume(folder, stop_after=episodes, threads=threads)
    else:
        if folder.exists():  # a run that died before its first checkpoint: start over
            shutil.rmtree(folder)
        cfg = preset(preset_name)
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

    def job(method: str, seed: int) -> tuple[str, int, int, str, str | None, int | None]:
        source = exp.sources.get(method)
        init = (str(runs_root / exp.name / run_name(source, seed)) if source else None)
        return (exp.methods[method], seed, episodes or exp.budget(method),
                str(runs_root / exp.name / run_name(method, seed)), init, threads)

    pending = [(m, s) for m in chosen for s in (seeds or exp.seeds)]
    done: set[tuple[str, int]] = set()
    wall: dict[str, float] = {}
    # workers tune malloc as the daf command does, whichever way they are started
    with ProcessPoolExecutor(max_workers=workers, initializer=tune_malloc_from_env) as pool:
        running: dict[Future[dict[str, object]], tuple[str, int]] = {}
        while pending or running:
            for m, s in list(pending):
                source = exp.sources.get(m)
                if source is None or source not in chosen or (source, s) in done:
                    running[pool.submit(_train_one, *job(m, s))] = (m, s)
                    pending.remove((m, s))
            finished, _ = wait(running, return_when=FIRST_COMPLETED)
            for fut in finished:
                done.add(running.pop(fut))
                res = fut.result()
                name = Path(str(res["run_dir"])).name
                wall[name] = float(res["iteration_s"])  # type: ignore[arg-type]
                collect_logs(Path(str(res["run_dir"])), results_root / exp.name / "logs" / name)
                method, seed = name.rsplit("-seed", 1)
                if seed == "0":
                    collect_snapshots(Path(str(res["run_dir"])),
                                      results_root / exp.name / "snapshots" / method,
                                      exp.snapshot_episodes)
                _record_wall(results_root / exp.name, {name: wall[name]})
                write_summary(results_root / exp.name)
                print(f"{exp.name}/{name}: {res['episodes']} episodes, {wall[name]:.0f} s "
                      "of iterations",
                      flush=True)
    return write_summary(results_root / exp.name)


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


def collect_snapshots(run_dir: Path, dest: Path, targets: Sequence[int]) -> list[Path]:
    """Copy the snapshots nearest ``targets`` to ``dest`` with float16 weights."""
    from daf.training.checkpoint import load_policy, save_policy

    out = []
    for path in nearest_snapshots(run_dir, targets).values():
        pol = load_policy(path)
        small = {k: v.half() if v.is_floating_point() else v for k, v in pol.model.items()}
        target = dest / path.name
        save_policy(target, replace(pol, model=small))
        out.append(target)
    return out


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
