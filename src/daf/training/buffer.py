"""Replay buffer D of skill episodes {(o_t, pi_t, theta_t, a_t)} and window sampling.

Episodes are stored step by step (one row per attempted skill) with the id of the episode
each row belongs to. A training window of length H starts at a uniformly drawn row t and
covers rows t..t+H-1; rows past the end of the episode are masked out, so short episodes
(and the last steps of long ones) still give windows.

Each row also records the task index of its episode (``task``), which the task-conditioned
reward model of GC-PlaNet needs; buffers saved before this field existed load with task -1
("unknown"), which the reward loss masks out.

Goal labels of every step (``goals``, beyond the paper; ``loop.goal_labels="every-step"``):
a buffer built with ``num_tasks = G > 0`` holds, per row, G labels: whether the goal skill of
each library task was afforded at the row's observation (1, 0, or -1 where unknown: an
episode collected without them, or a buffer saved before the field existed).

Affordance probes (``probe_skills``, ``probe_params``, ``probe_labels``, beyond the paper;
``loop.affordance_probes``): a buffer built with ``num_probes = Q > 0`` holds, per row, Q
(skill, theta) put to the env's feasibility checker at the row's observation and their
labels (1, 0, or -1 where no probe was made: a rejected proposal's row, whose state is the
next row's, or an episode collected without them).

The layout of the arrays (each distinct frame stored once) and their growth and
eviction: :mod:`daf.training.storage`.

Observation dtype. Image frames are stored as they arrive, uint8 (one byte per channel,
4x less than float32: ~49 kB per 128x128 RGB frame instead of ~197 kB); every other
observation (state vectors) is stored as float32, as before. The storage dtype is fixed by
``obs_dtype`` or, if that is None, by the first episodes added (uint8 if their obs are
uint8, else float32) or the arrays loaded from a checkpoint. Batches carry obs in the
storage dtype; the image encoder converts uint8 to float itself.
"""

from __future__ import annotations

from typing import Any

import numpy as np
from numpy.typing import DTypeLike

from daf.training.episodes import Batch, Episode
from daf.training.storage import (
    _ROW_FIELDS,
    OBS_DTYPES,
    Store,
    new_frames,
    row_states,
    step_goal_labels,
    storage_dtype,
)

__all__ = ["OBS_DTYPES", "Batch", "Episode", "ReplayBuffer", "new_frames", "row_states",
           "step_goal_labels", "storage_dtype"]


class ReplayBuffer:
    """Episodes in growable arrays of rows and distinct frames; FIFO eviction of whole
    episodes beyond ``capacity`` rows.

    ``obs_dtype`` (uint8 or float32) fixes how observations are stored; None (the default)
    takes it from the first episodes added or the arrays loaded. ``num_tasks`` is the
    number G of goal labels per row (0: none kept), ``state_dim`` the length S of the state
    vector kept per row (0: none), ``num_probes`` the number Q of affordance probes kept per
    row (0: none).
    """

    def __init__(self, obs_shape: tuple[int, ...], max_params: int, capacity: int,
                 obs_dtype: DTypeLike | None = None, num_tasks: int = 0,
                 state_dim: int = 0, num_probes: int = 0) -> None:
        self.obs_shape = obs_shape
        self.max_params = max_params
        self.capacity = capacity
        self.num_tasks = num_tasks
        self.state_dim = state_dim
        self.num_probes = num_probes
        self._fixed_dtype = obs_dtype is not None
        dtype = np.dtype(np.float32 if obs_dtype is None else obs_dtype)
        if dtype not in OBS_DTYPES:
            raise ValueError(f"obs_dtype must be uint8 or float32, got {dtype}")
        self._frames = self._frame_store(dtype)
        self._rows = Store({
            "frame": ((), np.dtype(np.int64)),
            "skills": ((), np.dtype(np.int64)),
            "params": ((max_params,), np.dtype(np.float32)),
            "feasible": ((), np.dtype(np.float32)),
            "episode": ((), np.dtype(np.int64)),
            "task": ((), np.dtype(np.int64)),
            "goals": ((num_tasks,), np.dtype(np.float32)),
            "states": ((state_dim,), np.dtype(np.float32)),
            "probe_skills": ((num_probes,), np.dtype(np.int64)),
            "probe_params": ((num_probes, max_params), np.dtype(np.float32)),
            "probe_labels": ((num_probes,), np.dtype(np.float32)),
        })
        # A row's "frame" is the frame's serial number (frames ever stored, from 0); the
        # frame sits at position frame - self._frame_base of the frame array.
        self._frame_base = 0
        self.num_episodes = 0
        """Episodes ever added (ids are 0, 1, ...), including evicted ones."""

    def _frame_store(self, dtype: np.dtype) -> Store:
        return Store({"frames": (self.obs_shape, dtype)})

    def __len__(self) -> int:
        return len(self._rows)

    # ----------------------------------------------------------------- arrays
    @property
    def frames(self) -> np.ndarray:
        """``(F, *obs_shape)`` the distinct observations stored, oldest first (a view)."""
        return self._frames.view("frames")

    @property
    def frame_index(self) -> np.ndarray:
        """``(rows,)`` int64: the row's observation is ``frames[frame_index[row]]``."""
        return self._rows.view("frame") - (self._frame_base + self._frames.start)

    @property
    def obs(self) -> np.ndarray:
        """``(rows, *obs_shape)`` the observation of every row (a copy, in the flat layout)."""
        return self.frames[self.frame_index]

    @property
    def skills(self) -> np.ndarray:
        """``(rows,)`` int64 (a view of the used rows, as are the fields below)."""
        return self._rows.view("skills")

    @property
    def params(self) -> np.ndarray:
        return self._rows.view("params")

    @property
    def feasible(self) -> np.ndarray:
        return self._rows.view("feasible")

    @property
    def episode(self) -> np.ndarray:
        return self._rows.view("episode")

    @property
    def task(self) -> np.ndarray:
        return self._rows.view("task")

    @property
    def goals(self) -> np.ndarray:
        """``(rows, G)`` float32 goal labels of every task (-1: unknown)."""
        return self._rows.view("goals")

    @property
    def states(self) -> np.ndarray:
        """``(rows, S)`` float32 state vectors (S = 0: none kept)."""
        return self._rows.view("states")

    @property
    def probe_skills(self) -> np.ndarray:
        """``(rows, Q)`` int64 skills of the affordance probes (Q = 0: none kept)."""
        return self._rows.view("probe_skills")

    @property
    def probe_params(self) -> np.ndarray:
        """``(rows, Q, P)`` float32 their theta."""
        return self._rows.view("probe_params")

    @property
    def probe_labels(self) -> np.ndarray:
        """``(rows, Q)`` float32 their labels (-1: no probe)."""
        return self._rows.view("probe_labels")

    @property
    def obs_dtype(self) -> np.dtype:
        """The dtype observations are stored (and sampled) in."""
        return self._frames.arrays["frames"].dtype

    @property
    def nbytes(self) -> int:
        """Bytes of the stored data: used frames and rows (spare room not counted)."""
        return (self.frames.nbytes
                + sum(self._rows.view(name).nbytes for name in self._rows.arrays))

    @property
    def allocated_rows(self) -> int:
        """Rows the row arrays have room for (used + spare)."""
        return self._rows.allocated

    @property
    def allocated_frames(self) -> int:
        """Frames the frame array has room for (used + spare)."""
        return self._frames.allocated

    # ------------------------------------------------------------------- adds
    def _settle_dtype(self, dtype: np.dtype) -> None:
        """Take ``dtype`` as the storage dtype if none is fixed yet and nothing is stored."""
        if not self._fixed_dtype and len(self) == 0 and dtype != self.obs_dtype:
            self._frames = self._frame_store(dtype)
            self._frame_base = 0

    def _check_episode(self, e: Episode, obs: np.ndarray) -> None:
        t = len(e)
        checks = [("obs", obs, (t, *self.obs_shape)),
                  ("params", np.asarray(e.params), (t, self.max_params)),
                  ("feasible", np.asarray(e.feasible), (t,))]
        if e.goals is not None:
            checks.append(("goals", np.asarray(e.goals), (t, self.num_tasks)))
        if self.state_dim:
            if e.states is None:
                raise ValueError(f"this replay buffer keeps state vectors of size "
                                 f"{self.state_dim}; got an episode without them")
            checks.append(("states", np.asarray(e.states), (t, self.state_dim)))
        probes = (e.probe_skills, e.probe_params, e.probe_labels)
        if any(a is not None for a in probes):
            if any(a is None for a in probes):
                raise ValueError("an episode's probe_skills, probe_params and probe_labels "
                                 "come together")
            q = self.num_probes
            checks += [("probe_skills", np.asarray(e.probe_skills), (t, q)),
                       ("probe_params", np.asarray(e.probe_params), (t, q, self.max_params)),
                       ("probe_labels", np.asarray(e.probe_labels), (t, q))]
        for name, array, shape in checks:
            if tuple(array.shape) != shape:
                raise ValueError(f"episode {name} has shape {array.shape}, expected {shape}")

    def add(self, episodes: list[Episode]) -> None:
        """Append episodes, then evict the oldest whole episodes beyond capacity."""
        if not episodes:
            return
        self._settle_dtype(storage_dtype(np.asarray(episodes[0].obs)))
        dtype = self.obs_dtype
        if dtype == np.uint8 and any(np.asarray(e.obs).dtype != np.uint8 for e in episodes):
            raise ValueError("this replay buffer stores uint8 frames; got an episode whose obs "
                             "are not uint8")
        obs = [np.asarray(e.obs, dtype) for e in episodes]
        for e, o in zip(episodes, obs, strict=True):
            self._check_episode(e, o)
        new = [new_frames(o) for o in obs]
        self._frame_base += self._frames.reserve(sum(int(m.sum()) for m in new))
        self._rows.reserve(sum(len(e) for e in episodes))
        frames, rows = self._frames, self._rows
        for i, (e, o, m) in enumerate(zip(episodes, obs, new, strict=True)):
            f, t = int(m.sum()), len(e)
            serial = self._frame_base + frames.end
            frames.arrays["frames"][frames.end:frames.end + f] = o[m]
            frames.end += f
            r = slice(rows.end, rows.end + t)
            rows.arrays["frame"][r] = serial + np.cumsum(m) - 1
            rows.arrays["skills"][r] = e.skills
            rows.arrays["params"][r] = e.params
            rows.arrays["feasible"][r] = e.feasible
            rows.arrays["episode"][r] = self.num_episodes + i
            rows.arrays["task"][r] = e.task
            rows.arrays["goals"][r] = -1.0 if e.goals is None else e.goals
            if self.state_dim:
                rows.arrays["states"][r] = e.states
            if self.num_probes:
                unlabelled = e.probe_labels is None
                rows.arrays["probe_skills"][r] = 0 if unlabelled else e.probe_skills
                rows.arrays["probe_params"][r] = 0.0 if unlabelled else e.probe_params
                rows.arrays["probe_labels"][r] = -1.0 if unlabelled else e.probe_labels
            rows.end += t
        self.num_episodes += len(episodes)
        self._evict()

    def _evict(self) -> None:
        """Drop every row of any episode that starts before the cut ``capacity`` rows from
        the end, and the frames only those rows referred to."""
        n = len(self)
        if n <= self.capacity:
            return
        episode = self.episode
        first_kept = episode[n - self.capacity]
        if episode[n - self.capacity - 1] == first_kept:
            first_kept += 1
        # episode ids never decrease along the rows: the rows kept are a suffix
        self._rows.start += int(np.searchsorted(episode, first_kept, side="left"))
        if len(self._rows):
            first_frame = int(self._rows.arrays["frame"][self._rows.start])
            self._frames.start = first_frame - self._frame_base
        else:
            self._frames.start = self._frames.end

    # ----------------------------------------------------------------- sample
    def sample(self, batch_size: int, horizon: int, rng: np.random.Generator,
               window_obs: bool = False) -> Batch:
        """B windows of H steps with uniformly drawn start rows (and, with ``window_obs``,
        the observation of every step; the random draws are the same either way)."""
        n = len(self)
        if n == 0:
            raise ValueError("cannot sample from an empty replay buffer")
        start = rng.integers(n, size=batch_size)  # (B,)
        idx = start[:, None] + np.arange(horizon)[None, :]  # (B, H)
        inside = idx < n
        idx = np.minimum(idx, n - 1)
        episode = self.episode
        inside &= episode[idx] == episode[start][:, None]
        frames = self._rows.view("frame")
        frame = frames[start] - self._frame_base
        every = (self._frames.arrays["frames"][frames[idx] - self._frame_base]
                 if window_obs else None)
        return Batch(
            window_obs=every,
            obs=self._frames.arrays["frames"][frame],
            skills=self.skills[idx],
            params=self.params[idx],
            feasible=self.feasible[idx],
            mask=inside.astype(np.float32),
            task=self.task[start],
            goals=self.goals[idx] if self.num_tasks else None,
            states=self.states[idx] if self.state_dim else None,
            probe_skills=self.probe_skills[idx] if self.num_probes else None,
            probe_params=self.probe_params[idx] if self.num_probes else None,
            probe_labels=self.probe_labels[idx] if self.num_probes else None,
        )

    # --------------------------------------------------------------- checkpoint
    def state_arrays(self) -> dict[str, np.ndarray]:
        """Every array needed to restore the buffer (for checkpoints): the used frames,
        ``frame_index`` into them and the used rows (views: copy them before the next add)."""
        out = {"frames": self.frames, "frame_index": self.frame_index}
        out.update({name: getattr(self, name) for name in _ROW_FIELDS})
        out["num_episodes"] = np.array(self.num_episodes, dtype=np.int64)
        return out

    def load_arrays(self, arrays: dict[str, np.ndarray]) -> None:
        """Restore from :meth:`state_arrays`; raises ValueError on mismatched shapes.

        Also reads the flat layout of older checkpoints (``obs``, one row per attempt, in
        place of ``frames`` and ``frame_index``): repeated observations of consecutive rows
        of an episode are merged into one frame, as :meth:`add` does. Arrays saved before
        ``task`` existed load with task -1 (unknown) on every row, and without ``goals`` with
        every goal label -1 (unknown), and without the affordance probes with none (label -1).
        The obs keep their saved
        dtype if it is uint8 (else become float32; buffers saved before uint8 storage hold
        float32), unless ``obs_dtype`` was given, in which case they are converted to it
        (float32 to uint8 only if the values are whole 0..255).
        """
        n = len(arrays["skills"])
        if "task" not in arrays:
            arrays = {**arrays, "task": np.full(n, -1, dtype=np.int64)}
        if "goals" not in arrays:
            arrays = {**arrays, "goals": np.full((n, self.num_tasks), -1.0, dtype=np.float32)}
        if "states" not in arrays and self.state_dim == 0:  # saved before states existed
            arrays = {**arrays, "states": np.zeros((n, 0), dtype=np.float32)}
        if "probe_labels" not in arrays:  # saved before the affordance probes existed
            q, d = self.num_probes, self.max_params
            arrays = {**arrays, "probe_skills": np.zeros((n, q), dtype=np.int64),
                      "probe_params": np.zeros((n, q, d), dtype=np.float32),
                      "probe_labels": np.full((n, q), -1.0, dtype=np.float32)}
        flat = "frames" not in arrays
        obs_name = "obs" if flat else "frames"
        obs = np.asarray(arrays[obs_name])
        expected: dict[str, tuple[int, ...]] = {
            "skills": (n,),
            "params": (n, self.max_params),
            "feasible": (n,),
            "episode": (n,),
            "task": (n,),
            "goals": (n, self.num_tasks),
            "states": (n, self.state_dim),
            "probe_skills": (n, self.num_probes),
            "probe_params": (n, self.num_probes, self.max_params),
            "probe_labels": (n, self.num_probes),
        }
        if flat:
            expected["obs"] = (n, *self.obs_shape)
        else:
            expected["frames"] = (len(obs), *self.obs_shape)
            expected["frame_index"] = (n,)
        for name, shape in expected.items():
            if name not in arrays:
                raise ValueError(f"buffer array {name!r} is missing")
            if tuple(arrays[name].shape) != shape:
                raise ValueError(f"buffer array {name!r} has shape {arrays[name].shape}, "
                                 f"expected {shape}")
        episode = np.asarray(arrays["episode"], dtype=np.int64)
        if n and (np.diff(episode) < 0).any():
            raise ValueError("buffer array 'episode' is not in order")
        dtype = self.obs_dtype if self._fixed_dtype else storage_dtype(obs)
        if dtype == np.uint8 and obs.dtype != np.uint8:
            if not np.array_equal(obs, obs.astype(np.uint8)):
                raise ValueError(f"buffer array {obs_name!r} is not whole numbers in 0..255, "
                                 "cannot be stored as uint8")
        obs = obs.astype(dtype, copy=False)
        if flat:
            new = new_frames(obs, episode)
            frames, index = obs[new], np.cumsum(new) - 1
        else:
            frames, index = obs, np.asarray(arrays["frame_index"], dtype=np.int64)
            steps = np.diff(index)
            if (n and (index[0] != 0 or index[-1] != len(frames) - 1
                       or ((steps != 0) & (steps != 1)).any())) or (not n and len(frames)):
                raise ValueError("buffer array 'frame_index' does not refer to every frame "
                                 "in order")
        self._frames = self._frame_store(dtype)
        self._frames.assign({"frames": frames})
        self._frame_base = 0
        rows: dict[str, Any] = {name: arrays[name] for name in _ROW_FIELDS}
        self._rows.assign({**rows, "frame": index})
        self.num_episodes = int(arrays["num_episodes"])
