"""Typed configuration of the learned models f_enc, f_trans, f_A, f_pi."""

from __future__ import annotations

from dataclasses import dataclass
from typing import Literal

from daf.models.errors import ModelConfigError

ENCODERS = ("mlp", "resnet")
DYNAMICS = ("recurrent", "mlp")
DECODER_TARGETS = ("obs", "state")
CONV_STRIDES = (1, 2)


def conv_out(size: int, kernel: int, stride: int) -> int:
    """Output length of a convolution with padding ``kernel // 2`` along one axis."""
    return (size + 2 * (kernel // 2) - kernel) // stride + 1


@dataclass(frozen=True)
class ModelConfig:
    """Sizes and variants of the latent affordance model."""

    encoder: Literal["mlp", "resnet"] = "mlp"
    """Observation encoder f_enc: "mlp" for state vectors, "resnet" for RGB images
    ``(H, W, 3)`` (a small ResNet, spatial softmax and an MLP; see
    :class:`~daf.models.encoder.ResNetEncoder`)."""
    latent_dim: int = 64
    """Size D of the latent state z."""
    hidden_dim: int = 256
    """Width of every hidden layer of f_enc, f_trans, f_A and f_pi."""
    num_layers: int = 2
    """Hidden layers per MLP."""
    dynamics: Literal["recurrent", "mlp"] = "recurrent"
    """f_trans: "recurrent" (GRU h_{t+1} = f(h_t, z_t, pi_t, theta_t), z = f_dec(h); the
    paper's default) or "mlp" (z_{t+1} = f(z_t, pi_t, theta_t))."""
    rnn_dim: int = 256
    """Size of the recurrent state h (recurrent dynamics only)."""
    reward_head: bool = False
    """Also build a task-conditioned reward head (for the GC-PlaNet baseline; unused by DAF)."""
    obs_decoder: bool = False
    """Also build an observation decoder o_hat = g(z) for state-vector observations (beyond
    the paper, which removed PlaNet's observation model; trained with
    ``OptimConfig.reconstruction_weight``). It gives f_trans a dense target at every imagined
    step, the observed state itself, where DAF alone has only the affordance labels of later
    steps."""
    decoder_target: Literal["obs", "state"] = "obs"
    """What the decoder g(z) predicts (with ``obs_decoder``): "obs", the observation (state
    vectors only); "state", the env's low-dimensional state (``SkillEnv.state_vector``),
    which the collector then records on every row. For image observations "state" is an
    asymmetric, privileged training target (beyond the paper): the planner and f_enc still
    read pixels only, but training is told the simulator's state, so it is no longer a run
    from pixels alone (Kitchen: the bead counts of the features, a few pixels of the
    frame)."""
    param_bins: int = 0
    """A learned proposal of skill parameters f_theta(theta | z, pi) (beyond the paper; 0 =
    none, the paper's theta ~ U[-1, 1]): each parameter dimension of the chosen skill is
    split into this many equal bins of [-1, 1] and f_theta gives a categorical over them
    per dimension (factorised over the dimensions), fitted like f_pi by maximum likelihood
    on the parameters of the executed, afforded steps. The continuous counterpart of f_pi:
    the planner can draw theta from it (``PlannerConfig.param_proposal``) instead of
    uniformly, so that more of its N plans carry parameters that work."""

    # ------------------------------------------------ image encoder ("resnet")
    conv_channels: tuple[int, ...] = (16, 32, 32)
    """Output channels of each ResNet stage (the stem conv outputs the first entry)."""
    conv_strides: tuple[int, ...] = (2, 1, 1)
    """Stride (1 or 2) of the first residual block of each stage; one entry per stage."""
    blocks_per_stage: int = 1
    """Residual blocks (two 3x3 convs each) per stage."""
    stem_kernel: int = 5
    """Kernel size of the first (stem) conv, at least ``stem_stride``."""
    stem_stride: int = 4
    """Stride of the stem conv (128x128 frames: 4, then stage strides 2, 1, 1 give 16x16)."""

    def __post_init__(self) -> None:
        # configs read back from JSON carry lists where tuples were written
        for name in ("conv_channels", "conv_strides"):
            value = getattr(self, name)
            if isinstance(value, list):
                object.__setattr__(self, name, tuple(value))

    def validate(self) -> None:
        """Raise :class:`ModelConfigError` naming the first bad field."""
        if self.encoder not in ENCODERS:
            raise ModelConfigError(
                f"model.encoder={self.encoder!r} is unknown; allowed: {', '.join(ENCODERS)}"
            )
        if self.dynamics not in DYNAMICS:
            raise ModelConfigError(
                f"model.dynamics={self.dynamics!r} is unknown; allowed: {', '.join(DYNAMICS)}"
            )
        for name in ("reward_head", "obs_decoder"):
            if not isinstance(getattr(self, name), bool):
                raise ModelConfigError(
                    f"model.{name} must be true or false, got {getattr(self, name)!r}")
        if self.decoder_target not in DECODER_TARGETS:
            raise ModelConfigError(
                f"model.decoder_target={self.decoder_target!r} is unknown; allowed: "
                f"{', '.join(DECODER_TARGETS)}")
        bins = self.param_bins
        if isinstance(bins, bool) or not isinstance(bins, int) or not (bins == 0
                                                                        or 2 <= bins <= 64):
            raise ModelConfigError(f"model.param_bins must be 0 (off) or an int in 2..64, "
                                   f"got {bins!r}")
        for name in ("latent_dim", "hidden_dim", "num_layers", "rnn_dim", "blocks_per_stage",
                     "stem_kernel", "stem_stride"):
            value = getattr(self, name)
            if not _positive_int(value):
                raise ModelConfigError(f"model.{name} must be a positive int, got {value!r}")
        channels, strides = self.conv_channels, self.conv_strides
        if (not isinstance(channels, tuple) or not channels
                or not all(_positive_int(c) for c in channels)):
            raise ModelConfigError(
                f"model.conv_channels must be a non-empty tuple of positive ints, "
                f"got {channels!r}")
        if (not isinstance(strides, tuple) or len(strides) != len(channels)
                or not all(not isinstance(s, bool) and s in CONV_STRIDES for s in strides)):
            raise ModelConfigError(
                f"model.conv_strides must be a tuple of {len(channels)} entries (one per "
                f"conv_channels stage), each 1 or 2, got {strides!r}")
        if self.stem_kernel < self.stem_stride:
            raise ModelConfigError(
                f"model.stem_kernel={self.stem_kernel} must be >= model.stem_stride="
                f"{self.stem_stride} (a smaller kernel skips pixels)")

    def feature_size(self, height: int, width: int) -> tuple[int, int]:
        """Spatial size of the last ResNet feature map for ``height`` x ``width`` frames."""
        h = conv_out(height, self.stem_kernel, self.stem_stride)
        w = conv_out(width, self.stem_kernel, self.stem_stride)
        for s in self.conv_strides:
            h, w = conv_out(h, 3, s), conv_out(w, 3, s)
        return h, w

    def check_obs_shape(self, obs_shape: tuple[int, ...]) -> None:
        """Raise :class:`ModelConfigError` if ``encoder`` cannot read observations of
        ``obs_shape`` (state vectors ``(N,)`` need "mlp", images ``(H, W, 3)`` "resnet")."""
        shape = tuple(obs_shape)
        if self.encoder == "mlp" and len(shape) != 1:
            raise ModelConfigError(
                f"model.encoder='mlp' needs a state vector observation, got shape {shape}; "
                f"use model.encoder='resnet' for images")
        if len(shape) != 1 and self.obs_decoder and self.decoder_target == "obs":
            raise ModelConfigError(
                f"model.decoder_target='obs' decodes state vectors only, got observations "
                f"of shape {shape}; use model.decoder_target='state' or "
                f"model.obs_decoder=False")
        if self.encoder == "resnet":
            if len(shape) != 3 or shape[-1] != 3:
                raise ModelConfigError(
                    f"model.encoder='resnet' needs an RGB image observation (H, W, 3), "
                    f"got shape {shape}; use model.encoder='mlp' for state vectors")
            h, w = self.feature_size(shape[0], shape[1])
            if min(h, w) < 2:
                raise ModelConfigError(
                    f"model.conv_strides={self.conv_strides} with stem_stride="
                    f"{self.stem_stride} shrink {shape[0]}x{shape[1]} images to {h}x{w}; "
                    f"the spatial softmax needs at least 2x2")


def _positive_int(value: object) -> bool:
    return not isinstance(value, bool) and isinstance(value, int) and value >= 1
