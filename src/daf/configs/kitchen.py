"""Kitchen configurations: get-tea and get-coffee from 128 x 128 RGB frames (the paper's
Fig. 5), and the transfer from get-tea to get-coffee on the hand-defined features (Fig. 6).

The model, optimizer and planner are the Tool-Use ones (H = 9 covers the 9-step get-coffee
skeleton); the image runs use the ResNet + spatial-softmax encoder and a replay buffer of
100k rows (frames stored as uint8).
"""

from __future__ import annotations

from dataclasses import replace

from daf.configs.tool_use import TOOL_USE_PAPER
from daf.training.config import EnvConfig

from . import NamedConfig

RECONSTRUCTION_WEIGHT = 0.05
"""Weight of the Kitchen decoder term: the bead counts' variance makes the summed squared
error start near 50 where f_A's loss is near 0.01."""

_LOOP = replace(TOOL_USE_PAPER.loop, total_episodes=1500, goal_labels="own")

KITCHEN_PIXELS_PAPER = replace(
    TOOL_USE_PAPER,
    env=EnvConfig(domain="kitchen", task="kitchen", kwargs={"obs": "image"}),
    model=replace(TOOL_USE_PAPER.model, encoder="resnet"),
    loop=replace(_LOOP, buffer_capacity=100_000),
)
KITCHEN_PIXELS = replace(
    KITCHEN_PIXELS_PAPER,
    env=EnvConfig(domain="kitchen", task="kitchen",
                  kwargs={"obs": "image", "camera": "high", "bead_view_scale": 3.0}),
    model=replace(KITCHEN_PIXELS_PAPER.model, obs_decoder=True, decoder_target="state",
                  param_bins=16),
    optim=replace(KITCHEN_PIXELS_PAPER.optim, reconstruction_weight=RECONSTRUCTION_WEIGHT,
                  augment_shift=1),
    planner=replace(KITCHEN_PIXELS_PAPER.planner, param_proposal=0.9),
    loop=replace(KITCHEN_PIXELS_PAPER.loop, goal_labels="every-step", archive_prob=0.5,
                 unsure_below=0.01, unsure_epsilon=1.0, unsure_explorer="affordance",
                 explore_params="afforded"),
)
KITCHEN_PIXELS_GCPLANET = replace(
    KITCHEN_PIXELS_PAPER, method="gc-planet",
    model=replace(KITCHEN_PIXELS_PAPER.model, reward_head=True))

KITCHEN_TEA = replace(
    TOOL_USE_PAPER,
    env=EnvConfig(domain="kitchen", task="get-tea"),
    model=replace(TOOL_USE_PAPER.model, obs_decoder=True),
    optim=replace(TOOL_USE_PAPER.optim, reconstruction_weight=RECONSTRUCTION_WEIGHT),
    loop=replace(_LOOP, total_episodes=600),
)
KITCHEN_COFFEE_SCRATCH = replace(
    KITCHEN_TEA,
    env=EnvConfig(domain="kitchen", task="get-coffee"),
    loop=replace(_LOOP, total_episodes=900, goal_labels="every-step", archive_prob=0.5),
)
KITCHEN_COFFEE_FINETUNE = replace(
    KITCHEN_COFFEE_SCRATCH,
    loop=replace(KITCHEN_COFFEE_SCRATCH.loop, seed_episodes=20, total_episodes=300,
                 eval_every=50),
    init_fresh=("proposal",),
)

CONFIGS = (
    NamedConfig(
        "kitchen-pixels", "recommended",
        "Kitchen get-tea + get-coffee from pixels (Fig. 5): high camera, beads drawn 3x, "
        "archive starts, a state decoder, f_theta, one-pixel shifts, hopeless steps "
        "explored", KITCHEN_PIXELS),
    NamedConfig(
        "kitchen-tea", "recommended",
        "Kitchen get-tea on the hand-defined features with a decoder: the source model of "
        "the transfer (Fig. 6)", KITCHEN_TEA),
    NamedConfig(
        "kitchen-coffee-finetune", "recommended",
        "Kitchen get-coffee fine-tuned from a kitchen-tea model in 300 episodes (Fig. 6), "
        "f_pi fresh; give the source with --config.init-from RUN_DIR", KITCHEN_COFFEE_FINETUNE),
    NamedConfig(
        "kitchen-pixels-paper", "paper",
        "Kitchen get-tea + get-coffee from pixels (Fig. 5): the paper's DAF from the front "
        "camera", KITCHEN_PIXELS_PAPER),
    NamedConfig(
        "kitchen-coffee-scratch", "paper",
        "Kitchen get-coffee from scratch in 900 episodes (Fig. 6): the fine-tuning's "
        "counterpart, same recipe without a source model", KITCHEN_COFFEE_SCRATCH),
    NamedConfig(
        "kitchen-pixels-gcplanet", "baseline",
        "Kitchen get-tea + get-coffee from pixels (Fig. 5): GC-PlaNet from the front camera",
        KITCHEN_PIXELS_GCPLANET),
)
