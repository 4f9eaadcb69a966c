"""Training (Algorithm 1): replay buffer, collection, overshooting loss, loop, checkpoints."""

from daf.training.checkpoint import CheckpointError, load_checkpoint
from daf.training.config import (
    ConfigError,
    EnvConfig,
    LoopConfig,
    OptimConfig,
    RunConfig,
    config_from_dict,
)
from daf.training.evaluate import EvalResult, evaluate, evaluate_checkpoint
from daf.training.loop import Trainer, TrainSummary
from daf.training.runs import resume, train

__all__ = [
    "CheckpointError",
    "ConfigError",
    "EnvConfig",
    "EvalResult",
    "LoopConfig",
    "OptimConfig",
    "RunConfig",
    "TrainSummary",
    "Trainer",
    "config_from_dict",
    "evaluate",
    "evaluate_checkpoint",
    "load_checkpoint",
    "resume",
    "train",
]
