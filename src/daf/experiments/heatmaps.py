"""Plan-score heatmaps over the tool's grasp box (the paper's Fig. 4).

At the initial state of each Tool-Use task (fixed env seed), every cell of a grid over the
(x, y) box of ``grasp(tool)`` (constant z) is the first step of K sampled plans; the rest of
each plan is sampled exactly as the model's planner samples (f_pi mixed with uniform,
uniform theta). A cell's plan score is the best over its K continuations of

* DAF: the approximate completion probability of the goal-directed plan (Eq. 6),
  prod_i sigmoid(f_A(z_i, pi_i, theta_i)), maximised also over where the goal skill g is
  placed (positions 2..H, as :class:`~daf.planning.shooting.ShootingPlanner` does);
* GC-PlaNet: the predicted return (:class:`~daf.baselines.returns.ReturnPlanner`).

Grasp parameters live in the tool's frame, rotated by its yaw (``plan_grasp`` in
:mod:`daf.skills.tool_use`), so the grid is mapped to world coordinates and drawn over the
top-down render (:meth:`~daf.envs.tool_use.ToolUseEnv.render_top_down`; image columns are
world y, rows world x). Each panel is normalised by its own maximum (the paper's
"normalized score"; red high, blue low); the raw maximum is in the panel title.

The scores and the renders are cached in ``plan_scores.npz`` beside the PNG
(:mod:`daf.experiments.derived`), so the figure redraws in seconds from that file alone
(:func:`redraw_heatmaps`, no snapshot read: the settings are in the cache's key).
"""

from __future__ import annotations

import io
import json
import logging
import math
import zipfile
from collections.abc import Mapping, Sequence
from dataclasses import asdict, dataclass
from pathlib import Path
from typing import cast

import numpy as np
import torch

from daf.baselines.returns import ReturnPlanner
from daf.errors import DafError
from daf.experiments.derived import atomic_write, cache_key, save_figure
from daf.models.world_model import LatentModel, RewardModel, obs_tensor
from daf.planning.config import PlannerConfig
from daf.planning.shooting import ShootingPlanner
from daf.skills.library import SkillLibrary
from daf.training.checkpoint import load_policy
from daf.training.evaluate import load_model

log = logging.getLogger(__name__)
CACHE_FORMAT = 1


@dataclass(frozen=True)
class HeatmapConfig:
    """Grid and sampling of the plan-score heatmaps."""

    grid: int = 15
    """Cells per side of the grid over the grasp box's (x, y)."""
    continuations: int = 24
    """K: sampled continuations per grasp cell (the score is the best of them)."""
    z: float = 0.0
    """Constant grasp height, normalised to [-1, 1] of the box's z range."""
    env_seed: int = 0
    """Seed of the initial state of every task."""
    planner_seed: int = 0
    """Seed of the continuation sampler."""
    tasks: tuple[str, ...] = ("red", "blue")
    """Tool-Use tasks, one row of panels per task and method."""
    skill: str = "grasp(tool)"
    """The first skill whose (x, y) parameters the grid spans."""


def grasp_grid(library: SkillLibrary, skill: int, grid: int, z: float) -> np.ndarray:
    """Normalised params ``(grid, grid, P)`` of the cell centres; [i, j] is (x_i, y_j)."""
    centres = (np.arange(grid) + 0.5) / grid * 2.0 - 1.0  # (G,) in (-1, 1)
    params = np.zeros((grid, grid, library.max_params), dtype=np.float32)
    params[..., 0] = centres[:, None]
    params[..., 1] = centres[None, :]
    params[..., 2] = z
    return params * library.param_mask()[skill]


def cell_corners_world(
    library: SkillLibrary, skill: int, grid: int, tool_xy: tuple[float, float], yaw: float
) -> tuple[np.ndarray, np.ndarray]:
    """World (x, y) ``(G + 1, G + 1)`` each of the grid's cell corners.

    The native (x, y) of the grasp box are in the object's frame rotated by its ``yaw``
    about its position ``tool_xy`` (as ``plan_grasp`` maps them).
    """
    spec = library.skills[skill]
    xs = np.linspace(spec.low[0], spec.high[0], grid + 1)
    ys = np.linspace(spec.low[1], spec.high[1], grid + 1)
    lx, ly = np.meshgrid(xs, ys, indexing="ij")  # (G + 1, G + 1)
    c, s = math.cos(yaw), math.sin(yaw)
    return tool_xy[0] + c * lx - s * ly, tool_xy[1] + s * lx + c * ly


@torch.inference_mode()
def plan_scores(
    model: LatentModel,
    method: str,
    library: SkillLibrary,
    planner_cfg: PlannerConfig,
    obs: np.ndarray,
    task: str,
    first_skill: int,
    first_params: np.ndarray,
    continuations: int,
    generator: torch.Generator,
) -> np.ndarray:
    """The best plan score over ``continuations`` plans starting with each of the M first
    steps ``(first_skill, first_params[m])``: ``(M, P) -> (M,)``."""
    m, k = first_params.shape[0], continuations
    x = obs_tensor(obs).unsqueeze(0)  # (1, *obs); uint8 frames stay uint8
    skills = torch.full((m * k,), first_skill, dtype=torch.long)
    params = torch.from_numpy(first_params).repeat_interleave(k, dim=0)  # (M * K, P)
    if method == "gc-planet":
        rp = ReturnPlanner(cast(RewardModel, model), library, planner_cfg)
        r = rp.sample_returns(x, library.task_index(task), generator, skills, params)
        return r.returns.reshape(m, k).amax(dim=1).numpy()
    if method != "daf":
        raise DafError(f"unknown method {method!r}; allowed: daf, gc-planet")
    sp = ShootingPlanner(model, library, planner_cfg)
    samples = sp.sample(x, library.goal_skill(task), generator, skills, params)
    # row 0 is the goal skill alone, which does not start with the forced first step
    best = samples.log_scores[1:].amax(dim=0)  # (M * K,)
    return best.reshape(m, k).amax(dim=1).exp().numpy()


@dataclass(frozen=True)
class Panel:
    """One heatmap: scores ``(G, G)`` of a snapshot on a task."""

    label: str
    task: str
    episodes: int
    scores: np.ndarray


Scene = tuple[np.ndarray, tuple[float, ...], np.ndarray, np.ndarray]
"""A task's top-down render, its extent, and the grid's cell corners in world x and y."""


def _panels(
    snapshots: Mapping[str, Sequence[Path]], cfg: HeatmapConfig
) -> tuple[list[Panel], dict[str, Scene]]:
    """Scores of every (method label, snapshot, task) and the render and grid per task."""
    from daf.envs.tool_use import ToolUseEnv
    from daf.skills.tool_use import object_yaw
    from daf.training.envs import make_env

    first = next(p for paths in snapshots.values() for p in paths)
    env = make_env(load_policy(first).config.env)
    if not isinstance(env, ToolUseEnv):
        env.close()
        raise DafError("plan-score heatmaps need a Tool-Use snapshot")
    lib = env.library
    skill = lib.index(cfg.skill)
    grid = grasp_grid(lib, skill, cfg.grid, cfg.z).reshape(-1, lib.max_params)  # (G*G, P)
    scenes, obs_of = {}, {}
    try:
        for task in cfg.tasks:
            obs, _ = env.reset(seed=cfg.env_seed, options={"task": task})
            obs_of[task] = np.asarray(obs["state"])
            pose = env.poses()["tool"]
            img, extent = env.render_top_down(256)
            wx, wy = cell_corners_world(lib, skill, cfg.grid, (pose[0][0], pose[0][1]),
                                        object_yaw("tool", pose))
            scenes[task] = (img, extent, wx, wy)
    finally:
        env.close()
    panels = []
    for label, paths in snapshots.items():
        for path in paths:
            pol = load_policy(path)
            if pol.library.describe() != lib.describe():
                raise DafError(f"snapshot {path} was trained on a different skill library")
            model = load_model(pol)
            for task in cfg.tasks:
                gen = torch.Generator().manual_seed(cfg.planner_seed)
                s = plan_scores(model, pol.config.method, lib, pol.config.planner,
                                obs_of[task], task, skill, grid, cfg.continuations, gen)
                panels.append(Panel(label, task, pol.episodes, s.reshape(cfg.grid, cfg.grid)))
    return panels, scenes


def _key(snapshots: Mapping[str, Sequence[Path]], cfg: HeatmapConfig) -> str:
    return cache_key({"format": CACHE_FORMAT, "heatmaps": asdict(cfg)},
                     {k: list(v) for k, v in snapshots.items()})


def save_panels(path: Path, key: str, panels: Sequence[Panel], scenes: Mapping[str, Scene]
                ) -> None:
    """Write panels and scenes to ``path`` (npz) under ``key``, atomically."""
    tasks = list(scenes)
    arrays: dict[str, np.ndarray] = {
        "scores": np.stack([p.scores for p in panels]).astype(np.float64),
        "meta": np.array(json.dumps({
            "key": key, "tasks": tasks,
            "panels": [[p.label, p.task, p.episodes] for p in panels],
            "extents": [list(map(float, scenes[t][1])) for t in tasks]})),
    }
    for i, t in enumerate(tasks):
        img, _, wx, wy = scenes[t]
        arrays[f"image_{i}"], arrays[f"wx_{i}"], arrays[f"wy_{i}"] = img, wx, wy
    buf = io.BytesIO()
    np.savez_compressed(buf, **arrays)  # type: ignore[arg-type]
    atomic_write(path, buf.getvalue())


UNREADABLE = (OSError, EOFError, ValueError, KeyError, IndexError, TypeError,
               zipfile.BadZipFile)


def read_panels(path: Path) -> tuple[str, HeatmapConfig, list[Panel], dict[str, Scene]]:
    """The key, settings, panels and scenes of the cache ``path``; raises on a bad file."""
    with np.load(path, allow_pickle=False) as data:
        meta = json.loads(str(data["meta"]))
        settings = json.loads(meta["key"])["settings"]["heatmaps"]
        cfg = HeatmapConfig(**{**settings, "tasks": tuple(settings["tasks"])})
        scores = data["scores"]
        panels = [Panel(str(label), str(task), int(n), scores[i])
                  for i, (label, task, n) in enumerate(meta["panels"])]
        scenes = {t: (data[f"image_{i}"], tuple(meta["extents"][i]), data[f"wx_{i}"],
                      data[f"wy_{i}"]) for i, t in enumerate(meta["tasks"])}
    return meta["key"], cfg, panels, scenes


def load_panels(path: Path, key: str) -> tuple[list[Panel], dict[str, Scene]] | None:
    """Panels and scenes cached at ``path`` if written under ``key``; None otherwise (no file,
    another key, or an unreadable file, which is then recomputed: it is derived data)."""
    if not path.is_file():
        return None
    try:
        found, _, panels, scenes = read_panels(path)
    except UNREADABLE as err:
        log.warning("ignoring unreadable heatmap cache %s (%s); recomputing", path, err)
        return None
    return (panels, scenes) if found == key else None


def plan_score_heatmaps(
    snapshots: Mapping[str, Sequence[Path]], out: Path, cfg: HeatmapConfig | None = None,
    cache: Path | None = None, recompute: bool = False,
) -> Path:
    """Draw Fig. 4: rows (task, method label), columns the method's snapshots in order of
    collected episodes; writes ``out`` (PNG) and returns it.

    ``snapshots`` maps a method label (e.g. "DAF", "GC-PlaNet") to model snapshot files.
    With ``cache`` (an ``.npz`` path) the scores are read from it when it was written for
    these snapshot files and settings (unless ``recompute``), and written to it otherwise.
    """
    cfg = cfg or HeatmapConfig()
    snapshots = {k: sorted(v, key=lambda p: load_policy(p).episodes)
                 for k, v in snapshots.items() if v}
    if not snapshots:
        raise DafError("no snapshots to draw plan-score heatmaps from")
    if cache is None:
        panels, scenes = _panels(snapshots, cfg)
    else:  # the key hashes every snapshot file: only worth it when there is a cache
        key = _key(snapshots, cfg)
        cached = None if recompute else load_panels(cache, key)
        if cached is None:
            panels, scenes = _panels(snapshots, cfg)
            save_panels(cache, key, panels, scenes)
        else:
            panels, scenes = cached
    return draw_heatmaps(panels, scenes, cfg, out)


def redraw_heatmaps(cache: Path, out: Path) -> Path:
    """Draw Fig. 4 from ``cache`` (a ``plan_scores.npz``) alone, reading no snapshot: the
    settings come from the key it was written under."""
    try:
        _, cfg, panels, scenes = read_panels(cache)
    except UNREADABLE as err:
        raise DafError(f"unreadable heatmap cache {cache} ({err}); recompute it with "
                       "--recompute --runs DIR") from None
    return draw_heatmaps(panels, scenes, cfg, out)


def draw_heatmaps(panels: Sequence[Panel], scenes: Mapping[str, Scene], cfg: HeatmapConfig,
                  out: Path) -> Path:
    """Draw ``panels`` (method labels in order of first appearance, each label's panels in
    order of collected episodes) over ``scenes`` to ``out`` (PNG)."""
    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    labels = list(dict.fromkeys(p.label for p in panels))
    rows = [(task, label) for task in cfg.tasks for label in labels]
    cols = max(sum(p.label == label and p.task == task for p in panels) for task, label in rows)
    fig, axes = plt.subplots(len(rows), cols, figsize=(2.8 * cols, 2.8 * len(rows)),
                             squeeze=False)
    for ax in axes.flat:
        ax.axis("off")
    mesh = None
    for r, (task, label) in enumerate(rows):
        img, extent, wx, wy = scenes[task]
        mine = [p for p in panels if p.task == task and p.label == label]
        for c, panel in enumerate(mine):
            ax = axes[r, c]
            ax.imshow(img, extent=extent)
            peak = float(panel.scores.max())
            norm = panel.scores / peak if peak > 0 else panel.scores
            mesh = ax.pcolormesh(wy, wx, norm, cmap="coolwarm", vmin=0.0, vmax=1.0,
                                 alpha=0.75, shading="flat", edgecolors="none",
                                 antialiased=False)
            pad = 0.3
            ax.set_xlim(wy.min() - pad, wy.max() + pad)
            ax.set_ylim(wx.min() - pad, wx.max() + pad)
            ax.set_title(f"{label} | {task} | {panel.episodes} ep.\nmax score {peak:.2f}",
                         fontsize=8)
    if mesh is not None:
        fig.colorbar(mesh, ax=axes, shrink=0.6, label="plan score / panel max")
    fig.suptitle(f"plan scores of {cfg.skill} at the initial state (env seed {cfg.env_seed})",
                 fontsize=9)
    save_figure(fig, out, dpi=110)
    plt.close(fig)
    return out


def snapshot_files(folder: Path) -> list[Path]:
    """The ``model_*.pt`` files of a snapshots folder, in order of their names."""
    return sorted(folder.glob("model_*.pt"))

