"""Learned models: f_enc, f_trans (MLP or recurrent), f_A, f_pi and a reward head."""

from daf.models.config import ModelConfig
from daf.models.errors import ModelConfigError
from daf.models.world_model import DAFModel, LatentModel, RewardModel

__all__ = ["DAFModel", "LatentModel", "ModelConfig", "ModelConfigError", "RewardModel"]
