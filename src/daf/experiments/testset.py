"""The numbers of record: test-split evaluations, their summary and the README table.

The test seeds (``daf.training.seeds.TEST``) are played once per final model, after every
choice between variants was made on the validation seeds. Three steps, each reading only
what the previous one wrote:

1. per run, ``daf eval --checkpoint C --split test --episodes 100 --out
   results/<experiment>/test/<config>-seed<k>.json`` (``daf test-eval <experiment>`` does it
   for every run folder of an experiment): the success of each test episode per task;
2. :func:`write_test_summary` (``daf test-eval``, last step) reads only those files and
   writes ``results/<experiment>/test_summary.json``::

       {config: {task: {"success": mean over seeds, "std": std over seeds (ddof=1; null
                        for one seed), "seeds": k, "episodes_per_seed": n,
                        "ci95": [lo, hi], "ci_method": "...", "per_seed": [...],
                        "run_seeds": [...], "episodes": training episodes of the models}}}

   ``ci95`` is a hierarchical (two-stage) percentile bootstrap of the mean: each of
   :data:`RESAMPLES` resamples draws k seeds with replacement, then n episodes with
   replacement within each drawn seed, so the interval holds both the spread between
   training seeds and the binomial noise of n episodes; numpy's ``default_rng``
   (:data:`BOOTSTRAP_SEED`) makes it reproducible. With one seed the first stage is void
   and the interval covers the episodes only, which ``ci_method`` says;
3. :func:`results_table` (``daf table``) turns summaries into the README's Markdown rows.
"""

from __future__ import annotations

import json
import re
from collections.abc import Sequence
from pathlib import Path
from typing import Any

import numpy as np

from daf.errors import DafError
from daf.training.seeds import TEST

TEST_DIR = "test"
SUMMARY_FILE = "test_summary.json"
RESAMPLES = 10_000
BOOTSTRAP_SEED = 0
MIN_SEEDS = 3
"""Configurations with fewer seeds are marked in the table."""
_RUN_FILE = re.compile(r"^(?P<config>.+)-seed(?P<seed>\d+)\.json$")

PAPER: dict[tuple[str, str], str] = {
    # Read off the paper's learning curves at the end of training, as docs/results.md
    # quotes them; the paper prints no table, so these are approximate.
    ("stack", "stack"): "≈0.7 at 1500 episodes (Fig. 3, right)",
    ("kitchen-pixels", "get-coffee"): "≈0.6 at 1500 episodes (Fig. 5)",
}
"""The paper's reported success per (experiment, task); the table writes "—" elsewhere."""


def _read_json(path: Path) -> Any:
    try:
        return json.loads(path.read_text())
    except FileNotFoundError:
        raise DafError(f"no file at {path}") from None
    except (json.JSONDecodeError, UnicodeDecodeError) as err:
        raise DafError(f"{path}: not valid JSON ({str(err).splitlines()[0]})") from None


def read_test_run(path: Path) -> dict[str, Any]:
    """A per-run file of ``daf eval --split test --out``, checked: its config and run seed
    (from the name ``<config>-seed<k>.json``), per-task episode successes, model episodes."""
    m = _RUN_FILE.match(path.name)
    if m is None:
        raise DafError(f"{path}: a test result is named <config>-seed<k>.json")
    raw = _read_json(path)
    if not isinstance(raw, dict):
        raise DafError(f"{path}: not a `daf eval --out` result (a JSON object)")
    if raw.get("split") != "test":
        raise DafError(f"{path}: split is {raw.get('split')!r}, not 'test'; write it with "
                       "`daf eval --split test --out ...`")
    per_task = raw.get("episode_success")
    if not isinstance(per_task, dict) or not per_task or not all(
            isinstance(v, list) and v and all(x in (0, 1) for x in v)
            for v in per_task.values()):
        raise DafError(f"{path}: 'episode_success' must map each task to a list of 0/1")
    seeds = raw.get("seeds")
    n = len(next(iter(per_task.values())))
    if seeds != [TEST.first, TEST.first + n - 1] or any(len(v) != n for v in
                                                        per_task.values()):
        raise DafError(f"{path}: expected {n} episodes per task on test seeds "
                       f"[{TEST.first}, {TEST.first + n - 1}], got seeds {seeds}")
    episodes = raw.get("model_episodes")
    if episodes is not None and not isinstance(episodes, int):
        raise DafError(f"{path}: 'model_episodes' must be an int")
    return {"config": m["config"], "seed": int(m["seed"]), "episode_success": per_task,
            "model_episodes": episodes}


def hierarchical_bootstrap(success: np.ndarray, level: float = 0.95,
                           resamples: int = RESAMPLES, seed: int = BOOTSTRAP_SEED,
                           ) -> tuple[float, float]:
    """Percentile interval of the mean of ``success`` (seeds x episodes), resampling seeds,
    then episodes within each drawn seed (one seed: the episodes only)."""
    k, n = success.shape
    rng = np.random.default_rng(seed)
    stats = np.empty(resamples)
    chunk = max(1, 2_000_000 // (k * n))
    for start in range(0, resamples, chunk):
        b = min(chunk, resamples - start)
        rows = rng.integers(k, size=(b, k, 1))
        cols = rng.integers(n, size=(b, k, n))
        stats[start:start + b] = success[rows, cols].mean(axis=(1, 2))
    lo, hi = np.quantile(stats, [(1 - level) / 2, (1 + level) / 2])
    return float(lo), float(hi)


def summarize_runs(runs: Sequence[dict[str, Any]], source: Path) -> dict[str, Any]:
    """The summary of :func:`read_test_run` records (the structure in the module doc)."""
    by_config: dict[str, list[dict[str, Any]]] = {}
    for r in sorted(runs, key=lambda r: (r["config"], r["seed"])):
        by_config.setdefault(r["config"], []).append(r)
    out: dict[str, Any] = {}
    for config, rs in by_config.items():
        tasks = list(rs[0]["episode_success"])
        out[config] = {}
        for r in rs[1:]:
            if list(r["episode_success"]) != tasks:
                raise DafError(f"{source}: {config}-seed{r['seed']} has tasks "
                               f"{list(r['episode_success'])}, seed {rs[0]['seed']} {tasks}")
        for task in tasks:
            lengths = {len(r["episode_success"][task]) for r in rs}
            if len(lengths) > 1:
                raise DafError(f"{source}: {config} runs differ in test episodes per task "
                               f"({sorted(lengths)}); evaluate them alike")
            success = np.array([r["episode_success"][task] for r in rs], dtype=float)
            per_seed = success.mean(axis=1)
            k = len(rs)
            episodes = [r["model_episodes"] for r in rs]
            out[config][task] = {
                "success": float(per_seed.mean()),
                "std": float(per_seed.std(ddof=1)) if k > 1 else None,
                "seeds": k,
                "episodes_per_seed": int(success.shape[1]),
                "ci95": list(hierarchical_bootstrap(success)),
                "ci_method": (f"hierarchical bootstrap: seeds, then episodes within each "
                              f"seed; {RESAMPLES} resamples, numpy seed {BOOTSTRAP_SEED}"
                              if k > 1 else
                              f"bootstrap over episodes only (one seed); {RESAMPLES} "
                              f"resamples, numpy seed {BOOTSTRAP_SEED}"),
                "per_seed": [float(x) for x in per_seed],
                "run_seeds": [r["seed"] for r in rs],
                "episodes": episodes[0] if len(set(episodes)) == 1 else episodes,
            }
    return out


def write_test_summary(folder: Path) -> Path:
    """``folder/test_summary.json`` from the per-run files in ``folder/test/`` alone."""
    from daf.experiments.derived import atomic_write

    files = sorted((folder / TEST_DIR).glob("*.json"))
    if not files:
        raise DafError(f"no test results in {folder / TEST_DIR}; write them with "
                       "`daf eval --split test --out ...` or `daf test-eval`")
    summary = summarize_runs([read_test_run(f) for f in files], folder / TEST_DIR)
    path = folder / SUMMARY_FILE
    atomic_write(path, json.dumps(summary, indent=1) + "\n")
    return path


def _cell(s: dict[str, Any]) -> str:
    std = "—" if s["std"] is None else f"{s['std']:.2f}"
    lo, hi = s["ci95"]
    k = s["seeds"]
    seeds = f"{k} seed{'s' if k != 1 else ''}"
    few = f"; fewer than {MIN_SEEDS} seeds" if k < MIN_SEEDS else ""
    eps = s["episodes"]
    trained = (f"{eps}" if isinstance(eps, int) else
               "?" if eps is None or any(e is None for e in eps) else
               f"{min(eps)}-{max(eps)}")
    return (f"{s['success']:.2f} ± {std} [{lo:.2f}, {hi:.2f}] ({seeds} × "
            f"{s['episodes_per_seed']} episodes, trained {trained}{few})")


def _read_summary(path: Path) -> dict[str, Any]:
    raw = _read_json(path)
    keys = {"success", "std", "seeds", "episodes_per_seed", "ci95", "episodes"}
    if not isinstance(raw, dict) or not raw or not all(
            isinstance(tasks, dict) and tasks and all(
                isinstance(s, dict) and keys <= set(s) for s in tasks.values())
            for tasks in raw.values()):
        raise DafError(f"{path}: not a test summary ({{config: {{task: {{{', '.join(sorted(keys))}"
                       "}}}}); write it with `daf test-eval`")
    return raw


def results_table(paths: Sequence[Path]) -> str:
    """Markdown rows, one per (experiment, task) of the summaries at ``paths``
    (``results/<experiment>/test_summary.json``): the paper's number, then per
    configuration mean ± std over seeds [95% interval] (seeds × test episodes, training
    episodes), and the summary file the row comes from."""
    summaries = [(p, _read_summary(p)) for p in paths]
    configs = list(dict.fromkeys(c for _, s in summaries for c in s))
    lines = ["| experiment | task | paper | " + " | ".join(f"`{c}`" for c in configs)
             + " | source |", "|---|---|---|" + "---|" * len(configs) + "---|"]
    for path, summary in summaries:
        experiment = path.parent.name
        tasks = list(dict.fromkeys(t for c in summary.values() for t in c))
        for task in tasks:
            cells = [_cell(summary[c][task]) if task in summary.get(c, {}) else "—"
                     for c in configs]
            lines.append(f"| {experiment} | {task} | {PAPER.get((experiment, task), '—')} | "
                         + " | ".join(cells) + f" | `{path}` |")
    return "\n".join(lines) + "\n"
