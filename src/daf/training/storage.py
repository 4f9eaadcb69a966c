"""How the replay buffer keeps its arrays.

Layout. Observations are stored once per distinct frame: ``frames`` holds the unique
observations in the order they arrived and each row holds ``frame_index``, the index of
its observation in ``frames``. Infeasible attempts and the rejected probes a feasible walk
records leave the world unchanged, so consecutive rows of an episode often see the same
observation; a row whose observation is byte-for-byte equal to the previous row's of the
same episode reuses that frame (rows of different episodes never share one). A Kitchen
feasible walk records ~36 rows (13 env steps) but only ~10 distinct 128x128 frames, so
this stores ~3.6x fewer bytes (``benchmarks/bench_pixels.py``).
``obs`` still gives the flat ``(rows, *obs_shape)`` view (a copy, ``frames[frame_index]``);
sampling reads the same rows and the same observation values as a flat layout would.
Frame indices are non-decreasing along the rows, so the frames of evicted rows are a
prefix of ``frames``.

Storage. Every array is preallocated with spare room and a used region; an add writes
into the room and grows an array (to twice its size, so n rows cost O(n) copies in all)
only when the room runs out. FIFO eviction of whole episodes beyond ``capacity`` rows
advances the start of the used region of the rows and drops the frames no row refers to
any more; the used region is moved back to the front of its array (in place) when the
room at the end runs out and at least a quarter of the array would be free after the
move, else the array grows. ``len(buffer)`` is the number of rows. Checkpoints
(:meth:`ReplayBuffer.state_arrays`) hold only the used regions: ``frames`` and
``frame_index`` (from 0) plus the per-row arrays; :meth:`ReplayBuffer.load_arrays` also
reads the flat layout of older checkpoints (``obs`` with one row per attempt), merging
repeated frames as :meth:`ReplayBuffer.add` does.
"""

from __future__ import annotations

import numpy as np

_ROW_FIELDS = ("skills", "params", "feasible", "episode", "task", "goals", "states",
               "probe_skills", "probe_params", "probe_labels")
OBS_DTYPES = (np.dtype(np.uint8), np.dtype(np.float32))
_MIN_ROOM = 16
"""Smallest allocation (rows or frames) of a non-empty store."""


def storage_dtype(obs: np.ndarray) -> np.dtype:
    """How observations like ``obs`` are stored: uint8 stays uint8, the rest is float32."""
    return np.dtype(np.uint8) if obs.dtype == np.uint8 else np.dtype(np.float32)


def new_frames(obs: np.ndarray, episode: np.ndarray | None = None) -> np.ndarray:
    """``(T,)`` bool: which rows of ``obs`` need a frame of their own.

    Row t reuses the frame of row t-1 if their observations are equal byte for byte and
    (if ``episode`` ids are given) the two rows belong to the same episode; the first row
    always gets a frame. Bytes, not values, are compared, so a reused frame is exactly the
    array that would have been stored (0.0 and -0.0 stay apart).
    """
    n = int(obs.shape[0])
    new = np.ones(n, dtype=bool)
    if n > 1:
        flat = np.ascontiguousarray(obs).reshape(n, -1).view(np.uint8)
        new[1:] = (flat[1:] != flat[:-1]).any(axis=1)
        if episode is not None:
            new[1:] |= episode[1:] != episode[:-1]
    return new


def step_goal_labels(arrays: dict[str, np.ndarray]) -> np.ndarray | None:
    """The goal labels of every step ``(rows, G)`` of a buffer's saved arrays
    (:meth:`ReplayBuffer.state_arrays`, a checkpoint's ``buffer``), or None for a buffer
    recorded without them (``loop.goal_labels`` other than "every-step")."""
    goals = arrays.get("goals")
    if goals is None or goals.ndim != 2 or goals.shape[1] == 0:
        return None
    return goals


def row_states(arrays: dict[str, np.ndarray], state_dim: int) -> np.ndarray | None:
    """The env's state vector of every row ``(rows, state_dim)`` of a buffer's saved arrays:
    the states recorded beside the frames (``model.decoder_target="state"``), else the
    observations themselves when they are state vectors of that width (``obs="state"``;
    flat, or stored once per distinct frame with a per-row index); None otherwise."""
    states = arrays.get("states")
    if states is not None and states.ndim == 2 and states.shape[1] > 0:
        return states
    obs = arrays["obs"] if "obs" in arrays else arrays["frames"][arrays["frame_index"]]
    if obs.ndim == 2 and obs.shape[1] == state_dim:
        return obs
    return None


class Store:
    """Aligned growable arrays (same first axis) with a used region ``[start, end)``."""

    def __init__(self, columns: dict[str, tuple[tuple[int, ...], np.dtype]]) -> None:
        self.arrays = {name: np.zeros((0, *shape), dtype)
                       for name, (shape, dtype) in columns.items()}
        self.start = 0
        self.end = 0
        self.grown = 0
        """How many times the arrays were reallocated (for tests)."""

    @property
    def allocated(self) -> int:
        return int(next(iter(self.arrays.values())).shape[0])

    def __len__(self) -> int:
        return self.end - self.start

    def view(self, name: str) -> np.ndarray:
        """The used region of one array (a view: valid until the next reserve)."""
        return self.arrays[name][self.start:self.end]

    def reserve(self, k: int) -> int:
        """Make room for ``k`` more rows at ``end``; returns how many positions the used
        region moved towards the front (0 if it stayed)."""
        room = self.allocated
        if self.end + k <= room:
            return 0
        shift, used = self.start, len(self)
        if used + k <= room - room // 4:
            # Move the used region to the front in place, in chunks that do not overlap
            # their source (shift > room / 4 > used / 3 here, so at most three chunks).
            for array in self.arrays.values():
                for i in range(0, used, shift):
                    j = min(i + shift, used)
                    array[i:j] = array[shift + i:shift + j]
        else:
            size = max(2 * room, used + k, _MIN_ROOM)
            for name, array in self.arrays.items():
                grown = np.empty((size, *array.shape[1:]), array.dtype)
                grown[:used] = array[self.start:self.end]
                self.arrays[name] = grown
            self.grown += 1
        self.start, self.end = 0, used
        return shift

    def assign(self, arrays: dict[str, np.ndarray]) -> None:
        """Replace the contents by ``arrays`` (copied; no spare room)."""
        for name in self.arrays:
            self.arrays[name] = np.array(arrays[name], dtype=self.arrays[name].dtype)
        self.start, self.end = 0, len(arrays[next(iter(self.arrays))])
