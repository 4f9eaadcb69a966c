"""Plan with several trained models at once: does scoring plans by what they agree on help?

The models (checkpoints or policy files of the same env and library, for example the
seed-0 models of several Tool-Use experiments) form an :class:`~daf.models.ensemble.
EnsembleModel`; the planner (the first model's planner config) scores each plan step by
the members' combined f_A (``--combine mean``: geometric mean, ``min``: the least). With
``--combine single`` the first model plans alone, for the baseline on the same episodes.
The models were trained apart, on their own data, so this measures what pessimism over
independent models does to planning, not what a run that trains an ensemble reaches
(``model.ensemble_size``, ``daf experiment tool-use-ensemble``).

With ``--thinned M`` the one model given, trained with dropout (``model.dropout``), plans as
the ensemble of M of its thinned networks (masks fixed per member,
:func:`~daf.models.ensemble.thinned_members`, drawn from ``--mask-seed``): Monte Carlo
dropout as an ensemble at one model's training cost.

    python scripts/ablate_ensemble_planning.py --combine mean --thinned 3 --tasks blue \\
        --episodes 40 runs/tool-use-dropout/daf-dropout-0.1-seed0/checkpoints/model_001000.pt

    python scripts/ablate_ensemble_planning.py --combine mean --tasks blue --episodes 40 \\
        results/tool-use/snapshots/daf/model_001000.pt \\
        results/tool-use-consistency/snapshots/daf/model_001000.pt \\
        results/tool-use-decoder/snapshots/daf/model_001000.pt
"""

from __future__ import annotations

import argparse
import json
import sys
import time
from pathlib import Path

import torch

from daf.errors import run_script
from daf.models.config import ENSEMBLE_COMBINES
from daf.models.ensemble import EnsembleModel, thinned_members
from daf.models.world_model import DAFModel, LatentModel
from daf.planning.shooting import ShootingPlanner
from daf.training.checkpoint import load_policy
from daf.training.envs import make_env
from daf.training.evaluate import evaluate_planner, load_model, task_members


def main() -> None:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("models", type=Path, nargs="+")
    ap.add_argument("--combine", choices=("single", *ENSEMBLE_COMBINES), default="mean")
    ap.add_argument("--episodes", type=int, default=40)
    ap.add_argument("--seed", type=int, default=1_000_000, help="first held-out env seed")
    ap.add_argument("--tasks", default=None,
                    help="comma-separated tasks (default: every task of the first run)")
    ap.add_argument("--out", type=Path, default=None, help="also write the result as JSON")
    ap.add_argument("--thinned", type=int, default=0, metavar="M",
                    help="plan with M thinned networks of the one model (trained with dropout)")
    ap.add_argument("--mask-seed", type=int, default=0, help="seed of the thinned masks")
    args = ap.parse_args()
    if args.thinned < 0 or (args.thinned and len(args.models) != 1):
        sys.exit("ablate_ensemble_planning: --thinned M takes one model and M >= 1")
    missing = [str(p) for p in args.models if not p.is_file()]
    if missing:
        sys.exit(f"ablate_ensemble_planning: no such model file: {', '.join(missing)}")
    torch.set_num_threads(1)
    policies = [load_policy(p) for p in args.models]
    first = policies[0]
    if any(p.library.describe() != first.library.describe() for p in policies):
        sys.exit("ablate_ensemble_planning: the models were trained on different skill libraries")
    members = [load_model(p) for p in policies]
    if args.thinned:
        if not isinstance(members[0], DAFModel) or members[0].cfg.dropout == 0:
            sys.exit(f"ablate_ensemble_planning: --thinned needs one model trained with "
                     f"model.dropout > 0; {args.models[0]} was not")
        members = thinned_members(members[0], args.thinned,  # type: ignore[assignment]
                                  torch.Generator().manual_seed(args.mask_seed))
    model: LatentModel = (members[0] if args.combine == "single"
                          else EnsembleModel(members, args.combine))
    env = make_env(first.config.env)
    try:
        tasks = (args.tasks.split(",") if args.tasks
                 else list(task_members(env, first.config.env.task)))
        unknown = [t for t in tasks if t not in env.library.tasks]
        if unknown:
            sys.exit(f"ablate_ensemble_planning: unknown task {unknown[0]!r}; allowed: "
                     f"{', '.join(env.library.tasks)}")
        start = time.perf_counter()
        planner = ShootingPlanner(model, env.library, first.config.planner)
        result = evaluate_planner(planner, env, tasks, args.episodes, args.seed)
        elapsed = time.perf_counter() - start
    finally:
        env.close()
    record = {"combine": args.combine, "models": [str(p) for p in args.models],
              "thinned": args.thinned, "mask_seed": args.mask_seed,
              "episodes_per_task": args.episodes, "seed": args.seed,
              "success": result.success, "wall_s": round(elapsed, 1)}
    print(json.dumps(record))
    if args.out is not None:
        args.out.parent.mkdir(parents=True, exist_ok=True)
        args.out.write_text(json.dumps(record, indent=2) + "\n")


if __name__ == "__main__":
    run_script(main)
