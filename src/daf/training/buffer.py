"""Replay buffer D of skill episodes {(o_t, pi_t, theta_t, a_t)} and window sampling.

Episodes are stored step by step in flat numpy arrays (one row per attempted skill) with the
id of the episode each row belongs to. A training window of length H starts at a uniformly
drawn row t and covers rows t..t+H-1; rows past the end of the episode are masked out, so
short episodes (and the last steps of long ones) still give windows.

Each row also records the task index of its episode (``task``), which the task-conditioned
reward model of GC-PlaNet needs; buffers saved before this field existed load with task -1
("unknown"), which the reward loss masks out.

Observation dtype. Image frames are stored as they arrive, uint8 (one byte per channel,
4x less than float32: ~49 kB per 128x128 RGB row instead of ~197 kB); every other
observation (state vectors) is stored as float32, as before. The storage dtype is fixed by
``obs_dtype`` or, if that is None, by the first episodes added (uint8 if their obs are
uint8, else float32) or the arrays loaded from a checkpoint. Batches carry obs in the
storage dtype; the image encoder converts uint8 to float itself.
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np
from numpy.typing import DTypeLike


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
    """Steps actually taken in the env (T minus the recorded goal step, if any)."""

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


_FIELDS = ("obs", "skills", "params", "feasible", "episode", "task")
OBS_DTYPES = (np.dtype(np.uint8), np.dtype(np.float32))


def storage_dtype(obs: np.ndarray) -> np.dtype:
    """How observations like ``obs`` are stored: uint8 stays uint8, the rest is float32."""
    return np.dtype(np.uint8) if obs.dtype == np.uint8 else np.dtype(np.float32)


class ReplayBuffer:
    """Episodes in flat arrays; FIFO eviction of whole episodes beyond ``capacity`` steps.

    ``obs_dtype`` (uint8 or float32) fixes how observations are stored; None (the default)
    takes it from the first episodes added or the arrays loaded.
    """

    def __init__(self, obs_shape: tuple[int, ...], max_params: int, capacity: int,
                 obs_dtype: DTypeLike | None = None) -> None:
        self.obs_shape = obs_shape
        self.max_params = max_params
        self.capacity = capacity
        self._fixed_dtype = obs_dtype is not None
        dtype = np.dtype(np.float32 if obs_dtype is None else obs_dtype)
        if dtype not in OBS_DTYPES:
            raise ValueError(f"obs_dtype must be uint8 or float32, got {dtype}")
        self.obs = np.zeros((0, *obs_shape), dtype=dtype)
        self.skills = np.zeros(0, dtype=np.int64)
        self.params = np.zeros((0, max_params), dtype=np.float32)
        self.feasible = np.zeros(0, dtype=np.float32)
        self.episode = np.zeros(0, dtype=np.int64)
        self.task = np.zeros(0, dtype=np.int64)
        self.num_episodes = 0
        """Episodes ever added (ids are 0, 1, ...), including evicted ones."""

    def __len__(self) -> int:
        return int(self.skills.shape[0])

    @property
    def obs_dtype(self) -> np.dtype:
        """The dtype observations are stored (and sampled) in."""
        return self.obs.dtype

    def _settle_dtype(self, dtype: np.dtype) -> None:
        """Take ``dtype`` as the storage dtype if none is fixed yet and nothing is stored."""
        if not self._fixed_dtype and len(self) == 0 and dtype != self.obs.dtype:
            self.obs = np.zeros((0, *self.obs_shape), dtype=dtype)

    def add(self, episodes: list[Episode]) -> None:
        """Append episodes, then evict the oldest whole episodes beyond capacity."""
        if not episodes:
            return
        self._settle_dtype(storage_dtype(np.asarray(episodes[0].obs)))
        dtype = self.obs.dtype
        if dtype == np.uint8 and any(np.asarray(e.obs).dtype != np.uint8 for e in episodes):
            raise ValueError("this replay buffer stores uint8 frames; got an episode whose obs "
                             "are not uint8")
        ids = [np.full(len(e), self.num_episodes + i, np.int64) for i, e in enumerate(episodes)]
        self.obs = np.concatenate([self.obs, *(np.asarray(e.obs, dtype) for e in episodes)])
        self.skills = np.concatenate([self.skills, *(e.skills for e in episodes)])
        self.params = np.concatenate([self.params, *(e.params for e in episodes)])
        self.feasible = np.concatenate([self.feasible, *(e.feasible for e in episodes)])
        self.episode = np.concatenate([self.episode, *ids])
        self.task = np.concatenate(
            [self.task, *(np.full(len(e), e.task, np.int64) for e in episodes)])
        self.num_episodes += len(episodes)
        if len(self) > self.capacity:
            # Drop every row of any episode that starts before the cut.
            first_kept = self.episode[len(self) - self.capacity]
            if self.episode[len(self) - self.capacity - 1] == first_kept:
                first_kept += 1
            keep = self.episode >= first_kept
            for name in _FIELDS:
                setattr(self, name, getattr(self, name)[keep])

    def sample(self, batch_size: int, horizon: int, rng: np.random.Generator) -> Batch:
        """B windows of H steps with uniformly drawn start rows."""
        if len(self) == 0:
            raise ValueError("cannot sample from an empty replay buffer")
        start = rng.integers(len(self), size=batch_size)  # (B,)
        idx = start[:, None] + np.arange(horizon)[None, :]  # (B, H)
        inside = idx < len(self)
        idx = np.minimum(idx, len(self) - 1)
        inside &= self.episode[idx] == self.episode[start][:, None]
        return Batch(
            obs=self.obs[start],
            skills=self.skills[idx],
            params=self.params[idx],
            feasible=self.feasible[idx],
            mask=inside.astype(np.float32),
            task=self.task[start],
        )

    # --------------------------------------------------------------- checkpoint
    def state_arrays(self) -> dict[str, np.ndarray]:
        """Every array needed to restore the buffer (for checkpoints)."""
        out = {name: getattr(self, name) for name in _FIELDS}
        out["num_episodes"] = np.array(self.num_episodes, dtype=np.int64)
        return out

    def load_arrays(self, arrays: dict[str, np.ndarray]) -> None:
        """Restore from :meth:`state_arrays`; raises ValueError on mismatched shapes.

        Arrays saved before ``task`` existed load with task -1 (unknown) on every row. The
        obs keep their saved dtype if it is uint8 (else become float32; buffers saved
        before uint8 storage hold float32), unless ``obs_dtype`` was given, in which case
        they are converted to it (float32 to uint8 only if the values are whole 0..255).
        """
        n = len(arrays["skills"])
        if "task" not in arrays:
            arrays = {**arrays, "task": np.full(n, -1, dtype=np.int64)}
        expected = {
            "obs": (n, *self.obs_shape),
            "skills": (n,),
            "params": (n, self.max_params),
            "feasible": (n,),
            "episode": (n,),
            "task": (n,),
        }
        for name, shape in expected.items():
            if tuple(arrays[name].shape) != shape:
                raise ValueError(f"buffer array {name!r} has shape {arrays[name].shape}, "
                                 f"expected {shape}")
        obs = np.asarray(arrays["obs"])
        dtype = self.obs.dtype if self._fixed_dtype else storage_dtype(obs)
        if dtype == np.uint8 and obs.dtype != np.uint8:
            if not np.array_equal(obs, obs.astype(np.uint8)):
                raise ValueError("buffer array 'obs' is not whole numbers in 0..255, cannot "
                                 "be stored as uint8")
        for name in _FIELDS:
            setattr(self, name, np.array(arrays[name]))
        self.obs = self.obs.astype(dtype, copy=False)
        self.num_episodes = int(arrays["num_episodes"])
