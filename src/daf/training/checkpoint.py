"""Checkpoints: torch state dicts, numpy arrays (as tensors) and JSON strings in one file.

A checkpoint holds the format version, the run config and skill library as JSON, the model
and optimizer state dicts, the replay buffer arrays, every RNG state (numpy, torch global,
the planner's torch generator, python's ``random``), the loop counters and, for runs with
archive starts, the archive (JSON). It is written to a temporary file and moved into place
with ``os.replace`` (:func:`~daf.training.runfolder.atomic_write`), so a crash never leaves a
half-written checkpoint, and it is read back with ``torch.load(weights_only=True)``, which
refuses anything but tensors and plain containers.
"""

from __future__ import annotations

import json
import pickle
import random
from dataclasses import dataclass
from pathlib import Path
from typing import Any

import numpy as np
import torch

from daf.skills.library import SkillLibrary
from daf.training.config import RunConfig, config_from_dict, config_to_dict
from daf.training.runfolder import atomic_write

FORMAT_VERSION = 1
CHECKPOINT_DIR = "checkpoints"
LATEST = "latest.pt"
CONFIG_FILE = "config.json"


class CheckpointError(ValueError):
    """A run folder or checkpoint that cannot be read (one-line message)."""


@dataclass(frozen=True)
class RngState:
    """Every random number generator a run draws from."""

    numpy: dict[str, Any]
    """``np.random.Generator.bit_generator.state``."""
    torch_global: torch.Tensor
    planner: torch.Tensor
    """State of the planner's ``torch.Generator``."""
    python: tuple[Any, ...]
    """``random.getstate()``."""


def capture_rng(rng: np.random.Generator, planner: torch.Generator) -> RngState:
    return RngState(
        numpy=dict(rng.bit_generator.state),
        torch_global=torch.get_rng_state(),
        planner=planner.get_state(),
        python=random.getstate(),
    )


def restore_rng(state: RngState, rng: np.random.Generator, planner: torch.Generator) -> None:
    rng.bit_generator.state = state.numpy
    torch.set_rng_state(state.torch_global)
    planner.set_state(state.planner)
    random.setstate(state.python)


@dataclass(frozen=True)
class Checkpoint:
    """The decoded contents of a checkpoint file."""

    config: RunConfig
    library: SkillLibrary
    obs_shape: tuple[int, ...]
    model: dict[str, torch.Tensor]
    optimizer: dict[str, Any]
    buffer: dict[str, np.ndarray]
    rng: RngState
    counters: dict[str, int]
    archive: dict[str, Any] | None = None
    """The archive of archive starts (``daf.training.archive``), if the run keeps one."""
    state_dim: int = 0
    """The env's state size (``SkillEnv.state_dim``) a decoder of the state predicts; 0 in
    files written before it was kept (none of which decoded the state)."""


def save_checkpoint(path: Path, ckpt: Checkpoint) -> None:
    """Write ``ckpt`` to ``path`` atomically (tmp file, then ``os.replace``)."""
    payload = {
        "format_version": FORMAT_VERSION,
        "config": json.dumps(config_to_dict(ckpt.config)),
        "library": json.dumps(ckpt.library.describe()),
        "obs_shape": list(ckpt.obs_shape),
        "model": ckpt.model,
        "optimizer": ckpt.optimizer,
        "buffer": {k: torch.from_numpy(np.array(v)) for k, v in ckpt.buffer.items()},
        "rng": {
            "numpy": json.dumps(ckpt.rng.numpy),
            "torch_global": ckpt.rng.torch_global,
            "planner": ckpt.rng.planner,
            "python": json.dumps(ckpt.rng.python),
        },
        "counters": dict(ckpt.counters),
        "archive": "" if ckpt.archive is None else json.dumps(ckpt.archive),
        "state_dim": int(ckpt.state_dim),
    }
    atomic_write(path, lambda f: torch.save(payload, f))


def _python_state(raw: str) -> tuple[Any, ...]:
    version, internal, gauss = json.loads(raw)
    return (version, tuple(internal), gauss)


def _unpickling_reason(err: Exception) -> str:
    """What torch's refusal of a file under ``weights_only=True`` names as the cause
    ("Unsupported global: ..."), without its advice to load the file unsafely."""
    text = str(err)
    marker = "WeightsUnpickler error:"
    if marker in text:
        lines = [ln.strip() for ln in text.split(marker, 1)[1].splitlines() if ln.strip()]
        if lines:
            return lines[0].split(". ", 1)[0].rstrip(".")[:200]
    return "it holds more than tensors and plain containers"


def _read(path: Path) -> dict[str, Any]:
    """The raw payload of a daf checkpoint or policy file, checked for format and version."""
    if not path.is_file():
        raise CheckpointError(f"no checkpoint at {path}; expected a file written by daf train")
    try:
        raw = torch.load(path, map_location="cpu", weights_only=True)
    except pickle.UnpicklingError as err:
        # torch's message advises weights_only=False, which would run the file's code:
        # only the reason it gives is repeated
        raise CheckpointError(f"corrupt checkpoint {path}: not a file daf writes "
                              f"({_unpickling_reason(err)})") from None
    except (RuntimeError, EOFError, OSError, ValueError) as err:
        first = str(err).strip().splitlines()[0] if str(err).strip() else type(err).__name__
        raise CheckpointError(f"corrupt checkpoint {path}: {first}") from None
    if not isinstance(raw, dict) or "format_version" not in raw:
        raise CheckpointError(f"corrupt checkpoint {path}: not a daf checkpoint")
    if raw["format_version"] != FORMAT_VERSION:
        raise CheckpointError(
            f"checkpoint {path} has format version {raw['format_version']}; "
            f"this daf reads version {FORMAT_VERSION}"
        )
    return raw


def load_checkpoint(path: Path) -> Checkpoint:
    """Read a checkpoint; raises :class:`CheckpointError` if missing, corrupt or foreign."""
    raw = _read(path)
    if raw.get("kind") == POLICY_KIND:
        raise CheckpointError(f"{path} is a model-only file (a model_*.pt snapshot or an "
                              f"export), which holds no buffer or optimiser; pass a full "
                              f"training checkpoint, {CHECKPOINT_DIR}/{LATEST}")
    try:
        rng = raw["rng"]
        return Checkpoint(
            config=config_from_dict(json.loads(raw["config"])),
            library=SkillLibrary.from_description(json.loads(raw["library"])),
            obs_shape=tuple(int(x) for x in raw["obs_shape"]),
            model=raw["model"],
            optimizer=raw["optimizer"],
            buffer={k: v.numpy() for k, v in raw["buffer"].items()},
            rng=RngState(
                numpy=json.loads(rng["numpy"]),
                torch_global=rng["torch_global"],
                planner=rng["planner"],
                python=_python_state(rng["python"]),
            ),
            counters={k: int(v) for k, v in raw["counters"].items()},
            archive=json.loads(raw["archive"]) if raw.get("archive") else None,
            state_dim=int(raw.get("state_dim", 0)),
        )
    except (KeyError, TypeError, ValueError, json.JSONDecodeError) as err:
        raise CheckpointError(f"corrupt checkpoint {path}: bad or missing field {err}") from None


def latest_checkpoint(run_dir: Path) -> Path:
    """The checkpoint a resume reads; raises :class:`CheckpointError` if not a run folder."""
    if not (run_dir / CONFIG_FILE).is_file():
        raise CheckpointError(
            f"{run_dir} is not a daf run folder (no {CONFIG_FILE}); "
            "pass a folder created by daf train"
        )
    path = run_dir / CHECKPOINT_DIR / LATEST
    if not path.is_file():
        raise CheckpointError(f"run folder {run_dir} has no checkpoint {CHECKPOINT_DIR}/{LATEST}")
    return path


POLICY_KIND = "daf-policy"


@dataclass(frozen=True)
class PolicyFile:
    """What planning needs and nothing else: config, skill library, model weights."""

    config: RunConfig
    library: SkillLibrary
    obs_shape: tuple[int, ...]
    model: dict[str, torch.Tensor]
    episodes: int
    """Collected episodes when the model was saved."""
    state_dim: int = 0
    """As :attr:`Checkpoint.state_dim`."""


def save_policy(path: Path, policy: PolicyFile) -> None:
    """Write a model-only file (a few MB at most) atomically."""
    payload = {
        "format_version": FORMAT_VERSION,
        "kind": POLICY_KIND,
        "config": json.dumps(config_to_dict(policy.config)),
        "library": json.dumps(policy.library.describe()),
        "obs_shape": list(policy.obs_shape),
        "model": policy.model,
        "episodes": int(policy.episodes),
        "state_dim": int(policy.state_dim),
    }
    atomic_write(path, lambda f: torch.save(payload, f))


def load_policy(path: Path) -> PolicyFile:
    """Read a policy file, or the model part of a full checkpoint."""
    raw = _read(path)
    try:
        episodes = int(raw["episodes"]) if "episodes" in raw else int(
            raw["counters"]["episodes"])
        return PolicyFile(
            config=config_from_dict(json.loads(raw["config"])),
            library=SkillLibrary.from_description(json.loads(raw["library"])),
            obs_shape=tuple(int(x) for x in raw["obs_shape"]),
            model=raw["model"],
            episodes=episodes,
            state_dim=int(raw.get("state_dim", 0)),
        )
    except (KeyError, TypeError, ValueError, json.JSONDecodeError) as err:
        raise CheckpointError(f"corrupt checkpoint {path}: bad or missing field {err}") from None


def model_source(path: Path) -> Path:
    """The model file named by ``path``: the file itself, or for a run folder its latest
    model snapshot (``checkpoints/model_<episodes>.pt`` with the most episodes)."""
    if path.is_file():
        return path
    if path.is_dir():
        snaps = sorted((path / CHECKPOINT_DIR).glob("model_*.pt"))
        if snaps:
            return snaps[-1]
        raise CheckpointError(f"{path} holds no model snapshot {CHECKPOINT_DIR}/model_*.pt; "
                              "pass a run folder written by daf train or a model file")
    raise CheckpointError(f"init_from {path} does not exist; pass a model file or a run folder")


def load_weights(module: torch.nn.Module, state: dict[str, torch.Tensor], path: Path) -> None:
    """``module.load_state_dict(state)``, a missing, extra or wrongly shaped weight
    raising :class:`CheckpointError` that names the first such weight."""
    own = module.state_dict()
    missing = [k for k in own if k not in state]
    extra = [k for k in state if k not in own]
    if missing or extra:
        what = (f"lacks weight {missing[0]!r}" if missing else f"has unknown weight {extra[0]!r}")
        raise CheckpointError(f"checkpoint {path} does not fit the model its config builds: "
                              f"it {what} ({len(missing)} missing, {len(extra)} unknown)")
    for name, tensor in state.items():
        if not isinstance(tensor, torch.Tensor):
            raise CheckpointError(f"corrupt checkpoint {path}: weight {name!r} is not a tensor")
        if tuple(tensor.shape) != tuple(own[name].shape):
            raise CheckpointError(
                f"checkpoint {path} does not fit the model its config builds: weight "
                f"{name!r} has shape {list(tensor.shape)} in the file, "
                f"{list(own[name].shape)} in the model")
    try:
        module.load_state_dict(state)
    except (RuntimeError, ValueError, KeyError) as err:
        first = str(err).strip().splitlines()[0] if str(err).strip() else type(err).__name__
        raise CheckpointError(f"corrupt checkpoint {path}: {first}") from None
