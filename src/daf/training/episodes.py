"""The records of the replay buffer: an :class:`Episode` as collected, and a :class:`Batch`
of training windows as sampled (:mod:`daf.training.buffer`)."""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np


@dataclass(frozen=True)
class Episode:
    """One episode: T attempted skills, the observation before each, and the outcomes."""

    obs: np.ndarray
    """``(T, *obs_shape)`` o_t observed before attempting skill t (uint8 frames or float32)."""
    skills: np.ndarray
    """``(T,)`` int64 pi_t."""
    params: np.ndarray
    """``(T, P)`` float32 theta_t in [-1, 1]."""
    feasible: np.ndarray
    """``(T,)`` float32 affordance labels a_t (1 = executed, 0 = infeasible, nothing changed)."""
    task: int
    """Index of the episode's task in the skill library."""
    success: bool
    """Whether the episode reached its goal."""
    env_steps: int
    """Steps actually taken in the env (T minus the recorded goal steps, if any)."""
    goals: np.ndarray | None = None
    """``(T, G)`` float32: whether the goal skill of each library task was afforded at o_t
    (the goal labels of every step, beyond the paper); None where not recorded."""
    states: np.ndarray | None = None
    """``(T, S)`` float32: the env's state vector at o_t (``SkillEnv.state_vector``, the
    target of a decoder of the state; privileged in an image run); None where not
    recorded."""
    probe_skills: np.ndarray | None = None
    """``(T, Q)`` int64: the skills of the affordance probes at o_t (beyond the paper);
    None where not recorded."""
    probe_params: np.ndarray | None = None
    """``(T, Q, P)`` float32: their theta in [-1, 1]."""
    probe_labels: np.ndarray | None = None
    """``(T, Q)`` float32: whether each was afforded at o_t (-1: no probe at this row)."""

    def __len__(self) -> int:
        return int(self.skills.shape[0])


@dataclass(frozen=True)
class Batch:
    """B windows of length H for overshooting."""

    obs: np.ndarray
    """``(B, *obs_shape)`` o_1 of each window, in the buffer's ``obs_dtype``."""
    skills: np.ndarray
    """``(B, H)`` int64."""
    params: np.ndarray
    """``(B, H, P)`` float32."""
    feasible: np.ndarray
    """``(B, H)`` float32 labels a_1..a_H."""
    mask: np.ndarray
    """``(B, H)`` float32: 1 where the step lies inside the window's episode."""
    task: np.ndarray
    """``(B,)`` int64 task index of each window's episode (-1: unknown, an old buffer)."""
    goals: np.ndarray | None = None
    """``(B, H, G)`` float32 goal labels of every task at every step (-1: unknown); None
    for a buffer without them (``num_tasks = 0``)."""
    window_obs: np.ndarray | None = None
    """``(B, H, *obs_shape)`` o_1..o_H of each window, only if asked for (steps outside the
    window's episode hold whatever row lies there; ``mask`` is 0 for them)."""
    states: np.ndarray | None = None
    """``(B, H, S)`` float32 state vectors of every step, as ``window_obs``; None for a
    buffer without them (``state_dim = 0``)."""
    probe_skills: np.ndarray | None = None
    """``(B, H, Q)`` int64 skills of the affordance probes of every step; None for a buffer
    without them (``num_probes = 0``), as are the two fields below."""
    probe_params: np.ndarray | None = None
    """``(B, H, Q, P)`` float32."""
    probe_labels: np.ndarray | None = None
    """``(B, H, Q)`` float32 (-1: no probe)."""
