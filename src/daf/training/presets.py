"""Named run configurations: the paper's Tool-Use runs and a fast synthetic one.

The paper does not list its hyperparameters; the Tool-Use values below are this project's
choices (planning horizon H = 9 covers the 9-step stack skeleton, N = 1000 plans). The
``*-gcplanet`` presets are the same runs with the GC-PlaNet method (reward head, return
planner); everything else, data budget and exploration included, is unchanged.
"""

from __future__ import annotations

from dataclasses import replace
from typing import Literal

from daf.models.config import ModelConfig
from daf.planning.config import PlannerConfig
from daf.training.config import ConfigError, EnvConfig, LoopConfig, OptimConfig, RunConfig

_TOOL_USE_LOOP = LoopConfig(
    seed_episodes=200,
    rollouts_per_iter=10,
    total_episodes=1500,
    explore_epsilon=0.2,
    explorer="feasible-walk",
    seed_policy="feasible-walk",
    eval_every=100,
    eval_episodes=20,
    checkpoint_every=100,
    # every goal skill labelled at the end of each episode: with the goal step alone
    # (results/tool-use-v1/) the model took red on the target for blue's goal too
    goal_labels="all",
)
_TOOL_USE = RunConfig(
    env=EnvConfig(domain="tool-use", task="tool-use"),
    model=ModelConfig(latent_dim=64, hidden_dim=256, num_layers=2, dynamics="recurrent"),
    # K = 300 updates per 10 episodes: with K = 100 the model underfits (measured on a
    # seed-1 checkpoint at 700 episodes: blue success 0.55 as trained, 0.75 after 900 more
    # updates on the same data, `results/tool-use-k100/` holds the K = 100 runs).
    optim=OptimConfig(batch_size=64, overshoot=9, updates_per_iter=300, lr=1e-3),
    planner=PlannerConfig(num_samples=1000, horizon=9, uniform_mix=0.1),
    loop=_TOOL_USE_LOOP,
)
# The paper's "tool-use + stack": red, blue and stack drawn per episode and learned jointly.
# Stack episodes the model cannot plan for yet first plan to red's or blue's goal (whichever
# it can reach) half of the time: feasible walks alone never reach the stack goal. Half of
# the red and blue episodes, once plannable, start with the other's goal too: without them
# (``lead_prob = 0``, results/stack-v1/) blue was never learned from the states red
# leaves behind, and stack stayed at 0.
_STACK = replace(
    _TOOL_USE,
    env=EnvConfig(domain="tool-use", task="tool-use-stack"),
    loop=replace(_TOOL_USE_LOOP, total_episodes=1500, chain_prob=0.5, lead_prob=0.5),
)


# Kitchen on the hand-defined features (object poses and bead counts), the setting of the
# paper's transfer experiment (Fig. 6). H = 9 covers the 9-step get-coffee skeleton. The
# Kitchen runs were measured with the goal step alone (goal_labels="own"), kept here so
# that the committed results are what these presets give.
_KITCHEN_LOOP = replace(_TOOL_USE_LOOP, goal_labels="own")
_KITCHEN_TEA = replace(
    _TOOL_USE,
    env=EnvConfig(domain="kitchen", task="get-tea"),
    loop=replace(_KITCHEN_LOOP, total_episodes=600),
)
_KITCHEN_COFFEE = replace(
    _KITCHEN_TEA, env=EnvConfig(domain="kitchen", task="get-coffee"),
    loop=replace(_KITCHEN_LOOP, total_episodes=900),
)
# Fine-tuning from a get-tea model: the model already knows the shared skills, so the
# 300-episode budget starts with 20 feasible-walk episodes (enough for the first updates)
# instead of 200, and is evaluated every 50 episodes. ``init_from`` is set by the
# experiment (or ``daf train --config.init-from RUN_DIR``).
_KITCHEN_COFFEE_FINETUNE = replace(
    _KITCHEN_COFFEE,
    loop=replace(_KITCHEN_COFFEE.loop, seed_episodes=20, total_episodes=300, eval_every=50),
)


# Kitchen from pixels (the paper's Fig. 5): get-tea and get-coffee drawn per episode, RGB
# 128 x 128 frames from the fixed camera, the ResNet + spatial-softmax encoder. Frames are
# stored as uint8; 100k rows hold about 1500 feasible-walk-rich episodes.
_KITCHEN_PIXELS = replace(
    _KITCHEN_TEA,
    env=EnvConfig(domain="kitchen", task="kitchen", kwargs={"obs": "image"}),
    model=replace(_TOOL_USE.model, encoder="resnet"),
    loop=replace(_KITCHEN_LOOP, total_episodes=1500, buffer_capacity=100_000),
)
# The joint setting on the hand-defined features instead of pixels (a control: which of the
# two, the joint setting or the pixels, stands in get-coffee's way).
_KITCHEN_JOINT_FEATURES = replace(
    _KITCHEN_PIXELS, env=EnvConfig(domain="kitchen", task="kitchen"), model=_TOOL_USE.model)
# The same from the "high" camera (daf.envs.kitchen.CAMERAS): steeper and nearer, so the
# beads in the mug, a few pixels from the "front" camera above, cover two to six times as
# many.
_KITCHEN_PIXELS_HIGH = replace(
    _KITCHEN_PIXELS,
    env=replace(_KITCHEN_PIXELS.env, kwargs={**_KITCHEN_PIXELS.env.kwargs, "camera": "high"}),
)


# Beyond the paper: the tool-use run with the latent consistency term (rolled-out z_t pulled
# to f_enc(o_t)), aimed at the imagined-vs-observed gap after grasps of the hook
# (scripts/probe_plan_consistency.py); everything else as `tool-use-rnn`.
_TOOL_USE_CONSISTENCY = replace(_TOOL_USE, optim=replace(_TOOL_USE.optim, consistency_weight=1.0))
# Beyond the paper: the tool-use run with follow-up probes (the plan's second step checked
# after each planned step, recorded when infeasible), aimed at the same gap: after a grasp
# that misses the hook, the data then says that poke is not afforded.
_TOOL_USE_FOLLOW_UPS = replace(_TOOL_USE, loop=replace(_TOOL_USE_LOOP, probe_follow_ups=True))
# Beyond the paper: the tool-use run with 4 affordance probes per recorded state (uniform
# skills and parameters put to the env's checker, kept as side labels of f_A at the row's
# rolled-out latent), aimed at the same gap with both outcomes labelled and no row added.
# Measured in `daf experiment tool-use-probes` (3 seeds): blue 0.82 +- 0.06 at 1000 episodes,
# 0.80 on 40 episodes per task, against the preset's 0.83 and 0.84.
_TOOL_USE_PROBES = replace(_TOOL_USE, loop=replace(_TOOL_USE_LOOP, affordance_probes=4))
# Beyond the paper: the probes run evaluated with N = 3000 plans per decision (collection
# keeps N = 1000): on the probes models of 3 seeds, 3000 plans at evaluation gave blue
# 0.83 -> 0.91 over 80 held-out episodes per model (scripts/ablate_num_samples.sh).
# Measured in `daf experiment tool-use-eval-3000` (3 seeds, training bit-identical to the
# probes runs): red 0.98 +- 0.02, blue 0.92 +- 0.06 at 1000 episodes (at N = 1000: 1.00, 0.82);
# seeds 3-5: red 0.93, blue 0.85, and 0.95, 0.92 on 80 held-out episodes per task and model.
_TOOL_USE_PROBES_EVAL_3000 = replace(
    _TOOL_USE_PROBES, loop=replace(_TOOL_USE_PROBES.loop, eval_num_samples=3000))
# Beyond the paper: the tool-use run with Fourier features of the skill parameters (4
# octaves): the 1000-episode models believe grasps of the hook hold it in a band about three
# times wider than the graspable one.
_TOOL_USE_FOURIER = replace(_TOOL_USE, model=replace(_TOOL_USE.model, param_octaves=4))

# Beyond the paper: the tool-use run planning with a moving average of its weights (decay
# 0.998, a window of about 500 updates, the last one to two iterations), aimed at what the
# ensemble of 3 buys (blue 0.90 where one model reaches 0.83) at 2% of an update's cost;
# measured: blue 0.80 +- 0.07 at 1000 episodes (results/tool-use-ema/).
_TOOL_USE_EMA = replace(_TOOL_USE, optim=replace(_TOOL_USE.optim, ema_decay=0.998))
# Beyond the paper: the tool-use run with decoupled weight decay 0.1 (AdamW), the other
# single-model regulariser against the optimistic errors of f_A that the planner finds;
# no gain, as measured in ``OptimConfig.weight_decay``.
_TOOL_USE_WEIGHT_DECAY = replace(_TOOL_USE, optim=replace(_TOOL_USE.optim, weight_decay=0.1))


def _mlp(cfg: RunConfig) -> RunConfig:
    return replace(cfg, model=replace(cfg.model, dynamics="mlp"))


def _decoder(cfg: RunConfig, weight: float = 1.0,
             target: Literal["obs", "state"] = "obs") -> RunConfig:
    """Beyond the paper: the run with an observation decoder (the state reconstructed from
    every latent of the rollout), so that f_trans learns from the state itself what a skill
    did (after a grasp of the hook: whether it holds it; in Kitchen: how many beans a
    placement under the tap put in the mug, and a pour in the hopper).

    ``target="state"`` (privileged, for image runs): the decoder predicts the env's state
    vector (``model.decoder_target="state"``) as an asymmetric training target. The planner
    and f_enc read the frames only, but training is told the simulator's state (in Kitchen
    the bead counts, which cover a few pixels of a frame), so such a run no longer learns
    from pixels alone."""
    return replace(cfg, model=replace(cfg.model, obs_decoder=True, decoder_target=target),
                   optim=replace(cfg.optim, reconstruction_weight=weight))


# The Kitchen features hold bead counts (0-10 per kind and object): their variance over a
# fine-tuning run's buffer sums to 51 against 1.7 for the 16 pose numbers, so the summed
# squared error starts near 50 where f_A's BCE is near 0.01; the Kitchen decoder runs weigh
# it by 0.05 (a choice, not tuned).
KITCHEN_RECONSTRUCTION_WEIGHT = 0.05


def _step_goals(cfg: RunConfig) -> RunConfig:
    """Beyond the paper: the run with the goal labels of every step (whether each task's goal
    holds, recorded on every row), so f_A learns goal skills at every rollout position, where
    the planner asks about them, not only in final states."""
    return replace(cfg, loop=replace(cfg.loop, goal_labels="every-step"))


def _unsure(cfg: RunConfig) -> RunConfig:
    """Beyond the paper: unsure exploration, half of the steps whose chosen plan is predicted
    to complete with probability below 0.1 taken by the explorer (from the red-on-target
    states of stack, a goal-labelled model's chosen blue plans score 0.01 in the median,
    ``scripts/probe_blue_after_red.py``; a Kitchen get-coffee fine-tuning that never made
    coffee chose plans predicted at 0.000 at nearly every step and, led by the get-tea
    source, filled the mug with tea in 189 of its 300 episodes; unsure exploration did not
    raise its 3-seed mean, ``docs/results.md``)."""
    return replace(cfg, loop=replace(cfg.loop, unsure_below=0.1, unsure_epsilon=0.5))


def _hopeless_explore(cfg: RunConfig) -> RunConfig:
    """Beyond the paper: every step whose chosen plan is predicted to complete below 0.01
    taken by the affordance explorer (a uniformly random skill with the parameters f_A
    likes best), the epsilon steps left to the run's own explorer. Aimed at the joint
    Kitchen setting, where until coffee has been made once the hopeless get-coffee plans
    are ranked by f_A values near 1e-14, which favour the mug filled with tea
    (``scripts/probe_goal_affordances.py``)."""
    return replace(cfg, loop=replace(cfg.loop, unsure_below=0.01, unsure_epsilon=1.0,
                                     unsure_explorer="affordance"))


def _afforded_params(cfg: RunConfig) -> RunConfig:
    """Beyond the paper: the affordance explorer executes a uniformly random one of its 16
    parameter draws that f_A predicts afforded, not the one it likes best. The best of 16
    sits where f_A peaks, away from the coffee spout's window: at the Kitchen runs' states
    with the hopper filled and the mug held it chose a place under the spout in 0.03-0.06
    of the draws against 0.16 for uniform parameters (``scripts/probe_explorer_params.py``),
    and coffee, whose first brew is what get-coffee waits for, is made only there."""
    return replace(cfg, loop=replace(cfg.loop, explore_params="afforded"))


def _presence(cfg: RunConfig) -> RunConfig:
    """Beyond the paper: the image encoder's MLP also reads each last-stage channel's mean
    activation beside its spatial-softmax keypoints (``model.keypoint_presence``). Aimed at
    the joint Kitchen setting from pixels, where the state decoder's loss stays near 2
    against 0.2 on the hand-defined features: the keypoints say where a channel fires, not
    how many beads fill the mug (``scripts/probe_encoder_readout.py``)."""
    return replace(cfg, model=replace(cfg.model, keypoint_presence=True))


def _distill(cfg: RunConfig, weight: float = 1.0) -> RunConfig:
    """Beyond the paper: the encoder trained at one later frame of every window too, on that
    step's own terms and pulled to the rolled-out latent there (``optim.distill_weight``).
    Aimed at the joint Kitchen setting from pixels, where eight steps into a window the
    rollout decodes the state six times better than f_enc reads it from the same frame
    (``scripts/probe_rollout_decoder.py``), and MPC plans from f_enc. At 500 episodes the
    two latents lie 0.14 to 0.36 apart in mean squared distance per entry (z's own variance
    over a batch 0.19), so a weight of 1 puts the term beside the affordance and decoder terms."""
    return replace(cfg, optim=replace(cfg.optim, distill_weight=weight))


def _big_beads(cfg: RunConfig, scale: float = 3.0) -> RunConfig:
    """Beyond the paper: the beads drawn at ``scale`` times their radius in the frames (the
    Kitchen env's ``bead_view_scale``; physics, counts and features unchanged). Aimed at the
    joint Kitchen setting from pixels, where at the real size the beans in the hopper and
    the coffee in the mug take 7 and 3.5 of a 128 x 128 frame's pixels in the median (30.5
    and 28 at 3; ``scripts/kitchen_bead_pixels.py``), and an encoder fitted to the state on
    600 episodes of a run's frames reads the hopper no better than its mean
    (``scripts/probe_encoder_scaling.py``)."""
    return replace(cfg, env=replace(cfg.env, kwargs={**cfg.env.kwargs,
                                                     "bead_view_scale": scale}))


def _shift(cfg: RunConfig, pad: int = 1) -> RunConfig:
    """Beyond the paper: every training frame shifted at random by up to ``pad`` pixels
    (``optim.augment_shift``). Aimed at an encoder locked to the pixel grid: the big-beads
    pixel model at 1500 decodes 8.50 beans in mugs that hold 8.67 from the buffer's own
    frames, and 3.80, 1.92 and 0.24 from the same frames moved by one pixel; refitted for
    1500 updates with shifts of 1, it reads 8.15 unmoved and 7.89-8.07 moved
    (``scripts/probe_shift_reading.py``). At the held-out decisions where its sampled pours
    fill an empty hopper most often, f_enc reads beans into the empty mug from the frame as
    rendered and none from it moved by a pixel. One pixel is about a centimetre at the high
    camera's table; the tap fills the mug within 2 cm, so the shift is kept at 1. (The
    refit alone planned get-coffee at 0.00 on the 20 held-out episodes.)"""
    return replace(cfg, optim=replace(cfg.optim, augment_shift=pad))


def _relative(cfg: RunConfig) -> RunConfig:
    """Beyond the paper: the run on the Tool-Use state with object-relative features
    appended (poses in the gripper's, the tool's and the target's frames,
    :mod:`daf.envs.tool_use_features`): at the states stack passes through after red, the
    goal-labelled models believe grasp(cube2), poke(cube2) and place(cube1) unafforded
    although they are (``scripts/probe_blue_belief_after_red.py``), and those states differ
    from blue's own mostly in world coordinates."""
    return replace(cfg, env=replace(cfg.env, kwargs={**cfg.env.kwargs, "features": "relative"}))


def _scripted(cfg: RunConfig) -> RunConfig:
    """Beyond the paper, privileged: half of the training stack episodes start after the
    oracle has put red on the target (:mod:`daf.training.curriculum`), a diagnostic of
    whether the missing experience of stack's second half is what keeps it at 0;
    evaluation starts from the env's start states as always."""
    return replace(cfg, loop=replace(cfg.loop, scripted_start="red",
                                     scripted_start_tasks=("stack",), scripted_start_prob=0.5))


def _ensemble(cfg: RunConfig) -> RunConfig:
    """Beyond the paper: an ensemble of 3 models trained side by side, each plan step scored
    by the geometric mean of their affordances; aimed at the winner's curse of ranking 9000
    candidates by one model's f_A (plans that only one model believes in rank lower).
    Measured on Tool-Use (``daf experiment tool-use-ensemble`` and seeds 3-5 apart,
    ``results/tool-use-ensemble/``): blue 0.89 ± 0.07 at 1000 episodes over 6 seeds, against
    the single model's 0.83 ± 0.02 over 3, at about 3 times its iteration time."""
    return replace(cfg, model=replace(cfg.model, ensemble_size=3, ensemble_combine="mean"))


def _width(cfg: RunConfig, width: int) -> RunConfig:
    """Beyond the paper: every hidden layer and the recurrent state ``width`` wide instead
    of the presets' 256. An overshooting update of a 128-wide model takes 0.45-0.7 times as
    long as a 256-wide one, a 384-wide one 2.3 times (B = 64, H = 9, one thread;
    ``results/bench/training_width_*.json``), so an ensemble of 3 128-wide models trains
    for 1.4-2 times the cost of one 256-wide model, where the 256-wide ensemble costs 3."""
    return replace(cfg, model=replace(cfg.model, hidden_dim=width, rnn_dim=width))


def _batch(cfg: RunConfig, batch_size: int) -> RunConfig:
    """Beyond the paper's unstated choice: ``batch_size`` training windows per update instead
    of ``cfg``'s (the presets': 64), with the same K updates per iteration, so each iteration
    fits that many times more (or fewer) windows of the replay buffer. Measured on Tool-Use
    (``daf experiment tool-use-batch``, 3 seeds each), blue at 1000 episodes against the
    preset's 0.83 +- 0.02: 256 0.67 +- 0.12, 32 0.78 +- 0.05, 16 0.63 +- 0.21."""
    return replace(cfg, optim=replace(cfg.optim, batch_size=batch_size))


def _lr(cfg: RunConfig, lr: float) -> RunConfig:
    """The Adam learning rate ``lr`` instead of ``cfg``'s (the Tool-Use presets': 1e-3, a
    choice the paper does not state), every other field kept; what 3e-3 and 3e-4 measured is
    in ``OptimConfig.lr``."""
    return replace(cfg, optim=replace(cfg.optim, lr=lr))


def _dropout(cfg: RunConfig, rate: float) -> RunConfig:
    """Beyond the paper: dropout of ``rate`` after every hidden layer in training
    (``ModelConfig.dropout``, where what 0.1 and 0.2 measured is), every other field kept."""
    return replace(cfg, model=replace(cfg.model, dropout=rate))


def _archive(cfg: RunConfig) -> RunConfig:
    """Beyond the paper (domain cells): half of the training episodes first return to a
    rarely visited exploration cell by replaying the shortest path that reached it
    (Go-Explore's "return, then explore", ``daf.training.archive``), aimed at goals that
    exploration from the start state never reaches (get-coffee: 0 of 900 episodes)."""
    return replace(cfg, loop=replace(cfg.loop, archive_prob=0.5))


def _progress(cfg: RunConfig) -> RunConfig:
    """Beyond the paper (domain knowledge): archive draws weighted by ``exp(0.5 * progress)``
    on top of rarity (``loop.archive_progress``), aimed at stack's last step: with rarity
    alone about 1.4% of training episodes returned to "blue held, red on the target", and
    one run placed blue on red in 10 distinct tries in 700 episodes, none stacking
    (``scripts/stack_place_outcomes.py``). Measured: more stacked training episodes, not
    more stack successes (``docs/results.md``, Stack)."""
    return replace(cfg, loop=replace(cfg.loop, archive_progress=0.5))


def _params(cfg: RunConfig, share: float = 0.9) -> RunConfig:
    """Beyond the paper: a learned proposal of skill parameters f_theta(theta | z, pi), 16 bins
    per dimension, fitted on the afforded executed steps like f_pi (``ModelConfig
    .param_bins``), and ``share`` of the planner's plan steps drawing theta from it instead of
    uniformly (``PlannerConfig.param_proposal``). Aimed at the long skeletons whose plans a
    uniform draw hardly ever fills with working parameters (stack: 4.4e-5 of the plans make
    progress at every step, ``scripts/probe_skeleton_steps.py``). Fitted afterwards onto a
    trained stack model with everything else frozen (``scripts/fit_param_proposal.py``), it
    raised that model's stack success on 40 held-out episodes from 0.20 to 0.50 at a share
    of 0.5 and 0.625 at 0.9."""
    return replace(cfg, model=replace(cfg.model, param_bins=16),
                   planner=replace(cfg.planner, param_proposal=share))


def _params_goal(cfg: RunConfig, weight: float = 10.0) -> RunConfig:
    """Beyond the paper: :func:`_params`, its f_theta fitted with the steps after which a
    task's goal skill became afforded weighing 1 + ``weight`` (``optim.param_goal_weight``;
    hindsight, as in self-imitation). Aimed at stack's last place, where every offset is
    afforded, so plain f_theta stays uniform, but blue rests on red only within about
    1.5 cm of its centre: at 700 episodes, 3 of one run's 37 distinct places of blue over
    red were that close (``scripts/stack_place_outcomes.py``)."""
    cfg = _params(cfg)
    return replace(cfg, optim=replace(cfg.optim, param_goal_weight=weight))


def _epsilon(cfg: RunConfig, epsilon: float) -> RunConfig:
    """The run with another share of exploratory steps: the presets' 0.2 came with the
    feasible-walk explorer, unablated. At 0.1 (the library default) a 5-step blue episode
    runs the planner's own choices throughout 0.59 of the time, at 0.2 0.33, at 0.4 0.08."""
    return replace(cfg, loop=replace(cfg.loop, explore_epsilon=epsilon))


def _centred(cfg: RunConfig) -> RunConfig:
    """The Tool-Use env with the reference environment's fixed centred placement
    (``placement="centred"``: place has no parameters) instead of the paper's 2-D offset.
    Of the offset box [-0.05, 0.05]^2 only the middle quarter leaves blue resting on red's
    0.05 top, so place(cube1) was feasible at every draw of the stack skeleton probe and
    made progress at 0.26 of them (``scripts/probe_skeleton_steps.py tool-use stack``)."""
    return replace(cfg, env=replace(cfg.env, kwargs={**cfg.env.kwargs, "placement": "centred"}))


def _obs_norm(cfg: RunConfig) -> RunConfig:
    """Beyond the paper: state observations standardised per entry by the seed episodes'
    mean and spread before f_enc (``ModelConfig.obs_norm``), aimed at the centimetre-wide
    windows where a grasp of the hook or a poke turns from infeasible to feasible."""
    return replace(cfg, model=replace(cfg.model, obs_norm=True))


def _task_proposal(cfg: RunConfig) -> RunConfig:
    """Beyond the paper: f_pi conditioned on the task, f_pi(pi | z, g), so in a task mixture
    each task's skill proposals are learned from its own episodes (``ModelConfig
    .task_proposal``)."""
    return replace(cfg, model=replace(cfg.model, task_proposal=True))


def _fresh_proposal(cfg: RunConfig) -> RunConfig:
    """Beyond the paper: a fine-tuning that takes everything from its source but f_pi
    (``RunConfig.init_fresh``). Fine-tuned from get-tea, get-coffee chose plans predicted
    at 0.000 at nearly every step until it had made coffee; which of them it ran was up to
    the candidates, which the source's f_pi draws along the tea skeleton (tea in the mug
    in 165 and 189 of 300 episodes for the two seeds that failed)."""
    return replace(cfg, init_fresh=("proposal",))


def _gc_planet(cfg: RunConfig) -> RunConfig:
    """The GC-PlaNet baseline on the same data budget, exploration, sampler, N and H (and
    its sparse reward from the goal step: it learns no affordances to label)."""
    return replace(cfg, method="gc-planet", model=replace(cfg.model, reward_head=True),
                   loop=replace(cfg.loop, goal_labels="own"))


def _v1(cfg: RunConfig) -> RunConfig:
    """A run as first measured: the goal step alone, stepping stones only for tasks that
    cannot be planned for yet (``results/tool-use-v1``, ``results/stack-v1``)."""
    return replace(cfg, loop=replace(cfg.loop, lead_prob=0.0, goal_labels="own"))


SYNTHETIC_FAST = RunConfig(
    env=EnvConfig(domain="synthetic", task="chain", kwargs={"num_locks": 3, "window": 0.4},
                  step_budget=12),
    model=ModelConfig(latent_dim=32, hidden_dim=64, num_layers=2, dynamics="recurrent",
                      rnn_dim=64),
    optim=OptimConfig(batch_size=64, overshoot=6, updates_per_iter=30, lr=3e-3),
    planner=PlannerConfig(num_samples=256, horizon=6, uniform_mix=0.2),
    loop=LoopConfig(
        seed_episodes=100,
        rollouts_per_iter=5,
        total_episodes=400,
        explore_epsilon=0.3,
        eval_every=50,
        eval_episodes=20,
        checkpoint_every=100,
    ),
)

# The get-coffee fine-tuning with archive starts, step goal labels and the decoder: the base
# of the fine-tuning variants measured in results/kitchen-transfer/.
_KITCHEN_COFFEE_FINETUNE_DECODER = _archive(_step_goals(
    _decoder(_KITCHEN_COFFEE_FINETUNE, KITCHEN_RECONSTRUCTION_WEIGHT)))
# The joint-setting control on the features with archive starts and step goal labels: the
# base of the variants measured in results/kitchen-pixels/.
_KITCHEN_JOINT_FEATURES_ARCHIVE_GOALS = _archive(_step_goals(_KITCHEN_JOINT_FEATURES))
# The same from pixels (front and high camera): the bases of the pixel variants.
_KITCHEN_PIXELS_ARCHIVE_GOALS = _archive(_step_goals(_KITCHEN_PIXELS))
_KITCHEN_PIXELS_HIGH_ARCHIVE_GOALS = _archive(_step_goals(_KITCHEN_PIXELS_HIGH))
# The afforded pixel run from the high camera (state decoder, hopeless steps explored, the
# explorer's theta any afforded draw): the base its variants below add one choice to.
_KITCHEN_PIXELS_HIGH_AFFORDED = _afforded_params(_hopeless_explore(_decoder(
    _KITCHEN_PIXELS_HIGH_ARCHIVE_GOALS, KITCHEN_RECONSTRUCTION_WEIGHT, "state")))

# The stack-goals experiment's base: the stack preset with the decoder and the goal labels of
# every step; its variants add one choice each.
_STACK_GOALS = _step_goals(_decoder(_STACK))

PRESETS: dict[str, RunConfig] = {
    "synthetic-fast": SYNTHETIC_FAST,
    "tool-use-rnn": _TOOL_USE,
    "tool-use-mlp": _mlp(_TOOL_USE),
    "stack-rnn": _STACK,
    "stack-mlp": _mlp(_STACK),
    "tool-use-gcplanet": _gc_planet(_TOOL_USE),
    "tool-use-rnn-consistency": _TOOL_USE_CONSISTENCY,
    "tool-use-rnn-follow-ups": _TOOL_USE_FOLLOW_UPS,
    "tool-use-rnn-probes": _TOOL_USE_PROBES,
    "tool-use-rnn-probes-eval-3000": _TOOL_USE_PROBES_EVAL_3000,
    "tool-use-rnn-fourier": _TOOL_USE_FOURIER,
    "tool-use-rnn-decoder": _decoder(_TOOL_USE),
    "tool-use-rnn-relative": _relative(_TOOL_USE),
    "tool-use-rnn-ensemble": _ensemble(_TOOL_USE),
    "tool-use-rnn-narrow": _width(_TOOL_USE, 128),
    "tool-use-rnn-ensemble-narrow": _ensemble(_width(_TOOL_USE, 128)),
    "tool-use-rnn-wide": _width(_TOOL_USE, 384),
    "tool-use-rnn-batch-256": _batch(_TOOL_USE, 256),
    "tool-use-rnn-batch-32": _batch(_TOOL_USE, 32),
    "tool-use-rnn-batch-16": _batch(_TOOL_USE, 16),
    "tool-use-rnn-lr-3e-4": _lr(_TOOL_USE, 3e-4),
    "tool-use-rnn-lr-3e-3": _lr(_TOOL_USE, 3e-3),
    "tool-use-rnn-dropout-0.1": _dropout(_TOOL_USE, 0.1),
    "tool-use-rnn-dropout-0.2": _dropout(_TOOL_USE, 0.2),
    "tool-use-rnn-ema": _TOOL_USE_EMA,
    "tool-use-rnn-weight-decay": _TOOL_USE_WEIGHT_DECAY,
    "tool-use-rnn-obs-norm": _obs_norm(_TOOL_USE),
    "tool-use-rnn-archive": _archive(_TOOL_USE),
    "tool-use-rnn-params": _params(_TOOL_USE),
    # measured in results/tool-use-goals/: blue 0.83 and 0.67 at 1000 episodes (the preset 0.83)
    "tool-use-rnn-goals": _step_goals(_TOOL_USE),
    "tool-use-rnn-params-goal": _params_goal(_step_goals(_TOOL_USE)),
    "tool-use-rnn-epsilon-0.1": _epsilon(_TOOL_USE, 0.1),
    "tool-use-rnn-epsilon-0.4": _epsilon(_TOOL_USE, 0.4),
    "stack-rnn-decoder": _decoder(_STACK),
    "stack-mlp-decoder": _decoder(_mlp(_STACK)),
    "stack-rnn-decoder-goals": _STACK_GOALS,
    "stack-mlp-decoder-goals": _step_goals(_decoder(_mlp(_STACK))),
    "stack-rnn-decoder-goals-unsure": _unsure(_STACK_GOALS),
    "stack-rnn-decoder-goals-relative": _relative(_STACK_GOALS),
    "stack-rnn-decoder-goals-scripted": _scripted(_STACK_GOALS),
    "stack-rnn-decoder-goals-ensemble": _ensemble(_STACK_GOALS),
    "stack-rnn-decoder-goals-archive": _archive(_STACK_GOALS),
    "stack-rnn-decoder-goals-archive-relative": _relative(_archive(_STACK_GOALS)),
    "stack-rnn-decoder-goals-archive-obs-norm": _obs_norm(_archive(_STACK_GOALS)),
    "stack-rnn-decoder-goals-archive-centred": _centred(_archive(_STACK_GOALS)),
    "stack-rnn-decoder-goals-archive-hopeless-explore":
        _hopeless_explore(_archive(_STACK_GOALS)),
    "stack-rnn-decoder-goals-archive-ensemble": _ensemble(_archive(_STACK_GOALS)),
    "stack-rnn-decoder-goals-archive-progress": _progress(_archive(_STACK_GOALS)),
    "stack-rnn-decoder-goals-archive-params": _params(_archive(_STACK_GOALS)),
    "stack-rnn-decoder-goals-archive-ensemble-params": _params(_ensemble(_archive(_STACK_GOALS))),
    "stack-rnn-decoder-goals-archive-params-goal": _params_goal(_archive(_STACK_GOALS)),
    "stack-gcplanet": _gc_planet(_STACK),
    "tool-use-rnn-v1": _v1(_TOOL_USE),
    "tool-use-mlp-v1": _v1(_mlp(_TOOL_USE)),
    "stack-rnn-v1": _v1(_STACK),
    "stack-mlp-v1": _v1(_mlp(_STACK)),
    "stack-gcplanet-v1": _v1(_gc_planet(_STACK)),
    "kitchen-tea-features": _KITCHEN_TEA,
    "kitchen-coffee-features": _KITCHEN_COFFEE,
    "kitchen-coffee-finetune": _KITCHEN_COFFEE_FINETUNE,
    "kitchen-coffee-features-archive": _archive(_KITCHEN_COFFEE),
    "kitchen-coffee-finetune-archive": _archive(_KITCHEN_COFFEE_FINETUNE),
    "kitchen-coffee-features-archive-goals": _archive(_step_goals(_KITCHEN_COFFEE)),
    "kitchen-coffee-finetune-archive-goals": _archive(_step_goals(_KITCHEN_COFFEE_FINETUNE)),
    "kitchen-tea-features-decoder": _decoder(_KITCHEN_TEA, KITCHEN_RECONSTRUCTION_WEIGHT),
    "kitchen-coffee-finetune-archive-goals-decoder": _KITCHEN_COFFEE_FINETUNE_DECODER,
    "kitchen-coffee-finetune-archive-goals-decoder-unsure":
        _unsure(_KITCHEN_COFFEE_FINETUNE_DECODER),
    "kitchen-coffee-finetune-archive-goals-decoder-fresh-pi":
        _fresh_proposal(_KITCHEN_COFFEE_FINETUNE_DECODER),
    "kitchen-coffee-features-archive-goals-decoder": _archive(_step_goals(
        _decoder(_KITCHEN_COFFEE, KITCHEN_RECONSTRUCTION_WEIGHT))),
    "kitchen-pixels-rnn": _KITCHEN_PIXELS,
    "kitchen-pixels-gcplanet": _gc_planet(_KITCHEN_PIXELS),
    "kitchen-pixels-rnn-archive-goals": _KITCHEN_PIXELS_ARCHIVE_GOALS,
    "kitchen-features-rnn-archive-goals": _KITCHEN_JOINT_FEATURES_ARCHIVE_GOALS,
    "kitchen-features-rnn-archive-goals-task-pi":
        _task_proposal(_KITCHEN_JOINT_FEATURES_ARCHIVE_GOALS),
    "kitchen-features-rnn-archive-goals-task-pi-unsure":
        _unsure(_task_proposal(_KITCHEN_JOINT_FEATURES_ARCHIVE_GOALS)),
    "kitchen-features-rnn-archive-goals-hopeless-explore":
        _hopeless_explore(_KITCHEN_JOINT_FEATURES_ARCHIVE_GOALS),
    "kitchen-features-rnn-archive-goals-decoder-hopeless-explore": _hopeless_explore(
        _decoder(_KITCHEN_JOINT_FEATURES_ARCHIVE_GOALS, KITCHEN_RECONSTRUCTION_WEIGHT)),
    "kitchen-features-rnn-archive-goals-decoder-hopeless-explore-afforded": _afforded_params(
        _hopeless_explore(_decoder(_KITCHEN_JOINT_FEATURES_ARCHIVE_GOALS,
                                   KITCHEN_RECONSTRUCTION_WEIGHT))),
    "kitchen-pixels-high-rnn": _KITCHEN_PIXELS_HIGH,
    "kitchen-pixels-high-gcplanet": _gc_planet(_KITCHEN_PIXELS_HIGH),
    "kitchen-pixels-high-rnn-archive-goals": _KITCHEN_PIXELS_HIGH_ARCHIVE_GOALS,
    "kitchen-pixels-rnn-archive-goals-hopeless-explore":
        _hopeless_explore(_KITCHEN_PIXELS_ARCHIVE_GOALS),
    "kitchen-pixels-high-rnn-archive-goals-hopeless-explore":
        _hopeless_explore(_KITCHEN_PIXELS_HIGH_ARCHIVE_GOALS),
    "kitchen-pixels-rnn-archive-goals-state-decoder-hopeless-explore": _hopeless_explore(
        _decoder(_KITCHEN_PIXELS_ARCHIVE_GOALS, KITCHEN_RECONSTRUCTION_WEIGHT, "state")),
    "kitchen-pixels-high-rnn-archive-goals-state-decoder-hopeless-explore": _hopeless_explore(
        _decoder(_KITCHEN_PIXELS_HIGH_ARCHIVE_GOALS, KITCHEN_RECONSTRUCTION_WEIGHT,
                 "state")),
    "kitchen-pixels-rnn-archive-goals-state-decoder-hopeless-explore-afforded":
        _afforded_params(_hopeless_explore(_decoder(
            _KITCHEN_PIXELS_ARCHIVE_GOALS, KITCHEN_RECONSTRUCTION_WEIGHT, "state"))),
    "kitchen-pixels-high-rnn-archive-goals-state-decoder-hopeless-explore-afforded":
        _KITCHEN_PIXELS_HIGH_AFFORDED,
    "kitchen-pixels-high-rnn-archive-goals-state-decoder-hopeless-explore-afforded-presence":
        _presence(_KITCHEN_PIXELS_HIGH_AFFORDED),
    # the state decoder weighed 10x (0.5): does a latent held harder to the bead counts,
    # predicted latents included, let f_A learn what the coffee chain's steps need?
    "kitchen-pixels-high-rnn-archive-goals-heavy-state-decoder-hopeless-explore-afforded":
        _afforded_params(_hopeless_explore(_decoder(
            _KITCHEN_PIXELS_HIGH_ARCHIVE_GOALS, 10 * KITCHEN_RECONSTRUCTION_WEIGHT, "state"))),
    # the encoder distilled from the rollout at a later frame of every window
    "kitchen-pixels-high-rnn-archive-goals-state-decoder-hopeless-explore-afforded-distill":
        _distill(_KITCHEN_PIXELS_HIGH_AFFORDED),
    # the beads drawn three times their size (what the camera sees only)
    "kitchen-pixels-high-rnn-archive-goals-state-decoder-hopeless-explore-afforded-big-beads":
        _big_beads(_KITCHEN_PIXELS_HIGH_AFFORDED),
    # that with a learned parameter proposal f_theta in training and planning: the coffee
    # chain's skeleton is found with uniform theta in 1e-17..2e-9 of its draws' C
    # (scripts/probe_oracle_plans.py), the stack chain's lever (results/stack-goals/)
    "kitchen-pixels-high-rnn-archive-goals-state-decoder-hopeless-explore-afforded-big-beads"
    "-params": _params(_big_beads(_KITCHEN_PIXELS_HIGH_AFFORDED)),
    # that with every training frame shifted by up to a pixel (an encoder off the pixel grid)
    "kitchen-pixels-high-rnn-archive-goals-state-decoder-hopeless-explore-afforded-big-beads"
    "-params-shift": _shift(_params(_big_beads(_KITCHEN_PIXELS_HIGH_AFFORDED))),
    # the shift without f_theta (which by 800 episodes had put the mug under the spout at 0
    # of 14 feasible places, against 4 of 11 without it; scripts/kitchen_chain_stats.py)
    "kitchen-pixels-high-rnn-archive-goals-state-decoder-hopeless-explore-afforded-big-beads"
    "-shift": _shift(_big_beads(_KITCHEN_PIXELS_HIGH_AFFORDED)),
    "synthetic-gcplanet": _gc_planet(
        replace(SYNTHETIC_FAST, loop=replace(SYNTHETIC_FAST.loop, explorer="feasible-walk"))),
}


def preset(name: str) -> RunConfig:
    """The run configuration named ``name``; raises :class:`ConfigError` if unknown."""
    if name not in PRESETS:
        raise ConfigError(f"unknown preset {name!r}; allowed: {', '.join(PRESETS)}")
    return PRESETS[name]
