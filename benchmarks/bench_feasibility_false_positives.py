"""How often a Kitchen skill judged feasible lacks its effect (false positives of the checker).

    python benchmarks/bench_feasibility_false_positives.py --label after \
        --out results/bench/feasibility_false_positives.json

Random reachable states: episodes from seeded resets, each a walk of up to ``--horizon``
steps. At every state of a walk one measured call is made, open(drawer) and grasp(mug) in
turn, with uniform parameters; when it is judged feasible it is executed (it is then the
walk's step) and its effect checked; when not, a random feasible step (uniform skill and
parameters, up to 20 draws) moves the walk on. Effects:

* open(drawer) with a pull of at least 1 cm: the drawer opens by at least 0.5 cm;
* grasp(mug): the mug is held afterwards and has risen by at least 0.5 cm with the lift.

A false positive is a call judged feasible whose effect is absent; the rate is over the
calls judged feasible (``--calls`` of them per skill, or as many as ``--minutes`` allow).
"true positives" counts the calls judged feasible that had their effect. The result is
merged into ``--out`` under ``--label`` (so a "before" entry measured on older code stays).

``--paired-open N`` measures instead, for N open(drawer) calls (pull of at least 1 cm) from
seeded resets, both decisions on the same state: the current rule and the rule before
7df153c (a grip that closes on nothing counted as feasible; emulated by letting the
planner's overlap query always find the drawer, execution untouched), executing the plan
the old rule accepts: so the opens the fix rejects that would have moved the drawer (true
positives lost; "half pull": by at least half the pull, not merely dragged by the fingers'
tips) are counted, as well as those it rejects rightly.
"""

from __future__ import annotations

import argparse
import json
import platform
import subprocess
import time
from pathlib import Path
from typing import Any

import numpy as np

import daf
from daf.envs.kitchen import KitchenEnv
from daf.errors import run_script

MIN_PULL = 0.01
MIN_MOVE = 0.005


def paired_open(env: KitchenEnv, calls: int, minutes: float) -> dict[str, Any]:
    from daf.skills import kitchen as K

    lib = env.library
    skill = lib.index("open(drawer)")
    rng = np.random.default_rng(5)
    real = K.SkillContext.grasped_at

    def unfixed(self: K.SkillContext, q: np.ndarray, mode: str,
                names: tuple[str, ...]) -> str | None:
        return "drawer" if names == ("drawer",) else real(self, q, mode, names)

    n: dict[str, int] = dict.fromkeys(
        ("calls", "old_feasible", "old_feasible_with_effect", "new_feasible",
         "new_feasible_with_effect", "true_positives_lost", "true_positives_lost_half_pull",
         "new_feasible_not_old"), 0)
    t0, seed = time.perf_counter(), 0
    while n["calls"] < calls and time.perf_counter() - t0 < 60 * minutes:
        env.reset(seed=seed)
        seed += 1
        params = rng.uniform(-1, 1, lib.max_params).astype(np.float32)
        a: dict[str, Any] = {"skill": skill, "params": params}
        if lib.to_native(skill, a["params"])[3] < MIN_PULL:
            continue
        n["calls"] += 1
        new = env.is_feasible(a)
        K.SkillContext.grasped_at = unfixed  # type: ignore[method-assign]
        env._version += 1  # no cached plan across the two rules
        try:
            old = env.is_feasible(a)
            effect = full = False
            if old:
                opening = env.drawer_opening()
                env.step(a)
                moved = env.drawer_opening() - opening
                effect = moved >= MIN_MOVE
                full = bool(moved >= 0.5 * lib.to_native(skill, params)[3])
        finally:
            K.SkillContext.grasped_at = real  # type: ignore[method-assign]
            env._version += 1
        n["old_feasible"] += old
        n["old_feasible_with_effect"] += effect
        n["new_feasible"] += new
        n["new_feasible_with_effect"] += new and effect
        n["true_positives_lost"] += effect and not new
        n["true_positives_lost_half_pull"] += full and not new
        n["new_feasible_not_old"] += new and not old
    return {**n, "seconds": round(time.perf_counter() - t0, 1)}


def main() -> None:
    ap = argparse.ArgumentParser()
    ap.add_argument("--label", default="after")
    ap.add_argument("--calls", type=int, default=2000,
                    help="calls judged feasible to measure per skill")
    ap.add_argument("--minutes", type=float, default=10.0, help="stop after this long")
    ap.add_argument("--horizon", type=int, default=12)
    ap.add_argument("--seed", type=int, default=0)
    ap.add_argument("--paired-open", type=int, default=0, metavar="N")
    ap.add_argument("--out", type=Path,
                    default=Path("results/bench/feasibility_false_positives.json"))
    args = ap.parse_args()
    env = daf.make("kitchen", task="kitchen")
    assert isinstance(env, KitchenEnv)
    if args.paired_open:
        result = paired_open(env, args.paired_open, args.minutes)
        env.close()
        out: dict[str, Any] = json.loads(args.out.read_text()) if args.out.exists() else {}
        out[args.label] = result
        args.out.parent.mkdir(parents=True, exist_ok=True)
        args.out.write_text(json.dumps(out, indent=2) + "\n")
        print(json.dumps(result, indent=2))
        return
    lib = env.library
    rng = np.random.default_rng(args.seed)
    walk_skills = [i for i, s in enumerate(lib.skills) if not s.is_goal]
    targets = {"open": lib.index("open(drawer)"), "grasp": lib.index("grasp(mug)")}
    stats: dict[str, dict[str, Any]] = {
        k: {"calls": 0, "feasible": 0, "true_positives": 0, "false_positives": 0,
            "examples": []} for k in targets}

    def draw(i: int) -> dict[str, Any]:
        return {"skill": i, "params": rng.uniform(-1, 1, lib.max_params).astype(np.float32)}

    def done() -> bool:
        return all(s["feasible"] >= args.calls for s in stats.values())

    t0 = time.perf_counter()
    episode, turn = 0, 0
    while not done() and time.perf_counter() - t0 < 60 * args.minutes:
        seed = args.seed * 100_000 + episode
        env.reset(seed=seed)
        episode += 1
        for step in range(args.horizon):
            kind = ("open", "grasp")[turn % 2]
            turn += 1
            if stats[kind]["feasible"] >= args.calls:
                kind = "grasp" if kind == "open" else "open"
            a = draw(targets[kind])
            native = lib.to_native(a["skill"], a["params"])
            if kind == "open" and native[3] < MIN_PULL:
                a["params"][3] = rng.uniform(-1, 1)  # redraw a pull, once
                native = lib.to_native(a["skill"], a["params"])
            counted = bool(kind == "grasp" or native[3] >= MIN_PULL)
            s = stats[kind]
            s["calls"] += int(counted)
            if env.is_feasible(a):
                opening = env.drawer_opening()
                mug_z = env.poses()["mug"][0][2]
                env.step(a)
                if not counted:
                    continue
                s["feasible"] += 1
                if kind == "open":
                    ok = env.drawer_opening() - opening >= MIN_MOVE
                else:
                    ok = env.held == "mug" and env.poses()["mug"][0][2] - mug_z >= MIN_MOVE
                s["true_positives" if ok else "false_positives"] += 1
                if not ok and len(s["examples"]) < 20:
                    s["examples"].append({"seed": seed, "step": step,
                                          "native": [round(float(v), 4) for v in native]})
                continue
            for _ in range(20):  # a random feasible step moves the walk on
                w = draw(int(rng.choice(walk_skills)))
                if env.is_feasible(w):
                    env.step(w)
                    break
    env.close()
    for s in stats.values():
        s["false_positive_rate"] = s["false_positives"] / max(1, s["feasible"])
    commit = subprocess.run(["git", "rev-parse", "--short", "HEAD"], capture_output=True,
                            text=True, check=False).stdout.strip()
    entry = {"commit": commit, "machine": platform.processor() or platform.machine(),
             "episodes": episode, "seconds": round(time.perf_counter() - t0, 1),
             "calls_target": args.calls, "open(drawer)": stats["open"],
             "grasp(mug)": stats["grasp"]}
    out = json.loads(args.out.read_text()) if args.out.exists() else {}
    out[args.label] = entry
    args.out.parent.mkdir(parents=True, exist_ok=True)
    args.out.write_text(json.dumps(out, indent=2) + "\n")
    print(json.dumps(entry, indent=2))


if __name__ == "__main__":
    run_script(main)
