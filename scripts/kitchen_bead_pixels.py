"""How many pixels of a Kitchen frame show what the get-coffee chain depends on.

Runs the oracle's get-coffee chain for ``--seeds`` seeded episodes and after every skill
counts, for each named camera, the pixels of a 128 x 128 frame that show the beans in the
mug, the beans in the coffee machine's hopper and the coffee in the mug (the pixels that
change when those beads are made invisible, ``daf.sim.camera.pixels_showing``), wherever
the container holds enough of them for the chain (5 beans, 3 coffee). What an image
encoder can read of the state is bounded by this.

    python scripts/kitchen_bead_pixels.py --seeds 10 --out results/probes/bead_pixels/oracle
"""

from __future__ import annotations

import argparse
import json
from pathlib import Path
from typing import Any

import numpy as np

import daf
from daf.agents.kitchen_oracle import KitchenOracle
from daf.envs.kitchen import CAMERAS, MIN_BEANS, KitchenEnv
from daf.envs.kitchen_scene import BEAD_KINDS
from daf.errors import DafError, run_script
from daf.sim.camera import pixels_showing

#: what is looked at: name -> (container of ``KitchenEnv.beads_inside``, bead kind, least
#: count for it to be read)
TARGETS = {"mug beans": ("mug", "bean", MIN_BEANS),
           "hopper beans": ("coffee_machine", "bean", MIN_BEANS),
           "mug coffee": ("mug", "coffee", 3)}


def episode_pixels(env: KitchenEnv, seed: int, cameras: list[str]
                   ) -> dict[str, dict[str, list[int]]]:
    """Per target and camera, the pixels showing it after each skill of one oracle episode
    that leaves enough of it in its container."""
    obs, info = env.reset(seed=seed, options={"task": "get-coffee"})
    oracle = KitchenOracle(seed=seed)
    oracle.reset(env, obs, info)
    out: dict[str, dict[str, list[int]]] = {t: {c: [] for c in cameras} for t in TARGETS}
    done = False
    while not done:
        obs, _, terminated, truncated, info = env.step(oracle.act(obs, info))
        done = terminated or truncated
        inside = env.beads_inside()
        for target, (container, kind, least) in TARGETS.items():
            ids = inside[container][kind]
            if len(ids) >= least:
                for cam in cameras:
                    out[target][cam].append(pixels_showing(env.client, CAMERAS[cam], ids))
    return out


def main() -> None:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--seeds", type=int, default=10, help="episodes, seeded 0..N-1")
    ap.add_argument("--cameras", nargs="+", default=list(CAMERAS), choices=list(CAMERAS))
    ap.add_argument("--bead-view-scale", type=float, default=1.0,
                    help="the env's bead_view_scale: beads drawn at this multiple of their "
                         "radius")
    ap.add_argument("--out", type=Path, help="output stem (.json is added)")
    args = ap.parse_args()
    if args.seeds < 1:
        raise SystemExit(f"--seeds must be >= 1, got {args.seeds}")
    try:
        env: Any = daf.make("kitchen", obs="state", bead_view_scale=args.bead_view_scale)
    except DafError as e:
        raise SystemExit(str(e)) from None
    pooled: dict[str, dict[str, list[int]]] = {t: {c: [] for c in args.cameras}
                                               for t in TARGETS}
    for seed in range(args.seeds):
        for target, per_cam in episode_pixels(env, seed, args.cameras).items():
            for cam, values in per_cam.items():
                pooled[target][cam] += values
    env.close()
    summary = {target: {cam: {"frames": len(v),
                              "median": float(np.median(v)) if v else None,
                              "min": int(min(v)) if v else None,
                              "max": int(max(v)) if v else None}
                        for cam, v in per_cam.items()}
               for target, per_cam in pooled.items()}
    for target, per_cam in summary.items():
        for cam, s in per_cam.items():
            print(f"{target:13s} {cam:6s}: {s['frames']:3d} frames, pixels median "
                  f"{s['median']}, min {s['min']}, max {s['max']}")
    if args.out is not None:
        args.out.parent.mkdir(parents=True, exist_ok=True)
        args.out.with_suffix(".json").write_text(json.dumps(
            {"seeds": args.seeds, "bead_view_scale": args.bead_view_scale,
             "frame": [128, 128], "bead_kinds": list(BEAD_KINDS), "summary": summary,
             "pixels": pooled}, indent=2) + "\n")


if __name__ == "__main__":
    run_script(main)
