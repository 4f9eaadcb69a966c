from __future__ import annotations

from dataclasses import replace

import numpy as np
import pytest
import torch

import daf
from daf.planning import RandomSkillPolicy
from daf.training.buffer import Episode, ReplayBuffer
from daf.training.collector import SerialCollector


def _episode(ep_id: int, length: int, p: int = 2) -> Episode:
    t = np.arange(length)
    return Episode(
        obs=np.stack([np.full(3, 100 * ep_id + i, np.float32) for i in t]),
        skills=(100 * ep_id + t).astype(np.int64),
        params=np.stack([np.full(p, i / 10, np.float32) for i in t]),
        feasible=(t % 2).astype(np.float32),
        task=0,
        success=False,
        env_steps=length,
    )


def test_windows_are_consecutive_steps_of_one_episode() -> None:
    buf = ReplayBuffer((3,), 2, capacity=1000)
    buf.add([_episode(0, 5), _episode(1, 2), _episode(2, 7)])
    assert len(buf) == 14 and buf.num_episodes == 3
    batch = buf.sample(256, 4, np.random.default_rng(0))
    assert batch.obs.shape == (256, 3)
    assert batch.skills.shape == batch.feasible.shape == batch.mask.shape == (256, 4)
    assert batch.params.shape == (256, 4, 2)
    lengths = {0: 5, 1: 2, 2: 7}
    for b in range(256):
        start = int(batch.skills[b, 0])
        ep, t0 = divmod(start, 100)
        assert batch.obs[b, 0] == start  # o_1 is the observation before the first skill
        n_valid = min(4, lengths[ep] - t0)
        np.testing.assert_array_equal(batch.mask[b], [1.0] * n_valid + [0.0] * (4 - n_valid))
        np.testing.assert_array_equal(batch.skills[b, :n_valid], start + np.arange(n_valid))
        np.testing.assert_array_equal(batch.feasible[b, :n_valid], (t0 + np.arange(n_valid)) % 2)
    # every start row is drawn
    assert len({int(s) for s in batch.skills[:, 0]}) == 14


def test_capacity_evicts_whole_oldest_episodes() -> None:
    buf = ReplayBuffer((3,), 2, capacity=10)
    buf.add([_episode(0, 5), _episode(1, 4)])
    buf.add([_episode(2, 4)])  # 13 rows > 10: episode 0 goes, 8 rows stay
    assert len(buf) == 8
    assert set(buf.episode.tolist()) == {1, 2}
    buf.add([_episode(3, 3)])  # 11 > 10: cut falls inside episode 1, which goes whole
    assert set(buf.episode.tolist()) == {2, 3} and len(buf) == 7


def test_state_arrays_round_trip() -> None:
    buf = ReplayBuffer((3,), 2, capacity=100)
    buf.add([_episode(0, 3), _episode(1, 4)])
    other = ReplayBuffer((3,), 2, capacity=100)
    other.load_arrays(buf.state_arrays())
    assert other.num_episodes == 2
    a = buf.sample(8, 3, np.random.default_rng(1))
    b = other.sample(8, 3, np.random.default_rng(1))
    np.testing.assert_array_equal(a.skills, b.skills)
    np.testing.assert_array_equal(a.obs, b.obs)


def _frame_episode(ep_id: int, length: int, size: int = 16) -> Episode:
    t = np.arange(length)
    obs = np.stack([np.full((size, size, 3), (10 * ep_id + i) % 256, np.uint8) for i in t])
    return replace(_episode(ep_id, length), obs=obs)


def test_uint8_frames_are_stored_as_uint8() -> None:
    buf = ReplayBuffer((16, 16, 3), 2, capacity=1000)
    buf.add([_frame_episode(0, 5), _frame_episode(1, 3)])
    assert buf.obs_dtype == np.uint8
    assert buf.obs.nbytes == 8 * 16 * 16 * 3  # one byte per channel, not four
    batch = buf.sample(32, 3, np.random.default_rng(0))
    assert batch.obs.dtype == np.uint8 and batch.obs.shape == (32, 16, 16, 3)
    ep, t0 = np.divmod(batch.skills[:, 0], 100)
    np.testing.assert_array_equal(batch.obs[:, 0, 0, 0], 10 * ep + t0)
    with pytest.raises(ValueError, match="uint8"):
        buf.add([replace(_frame_episode(2, 2), obs=np.zeros((2, 16, 16, 3), np.float32))])


def test_state_vectors_stay_float32() -> None:
    buf = ReplayBuffer((3,), 2, capacity=1000)
    buf.add([replace(_episode(0, 4), obs=np.arange(12, dtype=np.float64).reshape(4, 3))])
    assert buf.obs_dtype == np.float32
    fixed = ReplayBuffer((16, 16, 3), 2, capacity=1000, obs_dtype=np.float32)
    fixed.add([_frame_episode(0, 2)])
    assert fixed.obs.dtype == np.float32 and fixed.obs[1, 0, 0, 0] == 1.0


def test_uint8_frames_round_trip_through_a_checkpoint() -> None:
    buf = ReplayBuffer((16, 16, 3), 2, capacity=1000)
    buf.add([_frame_episode(0, 4), _frame_episode(1, 6)])
    # what save_checkpoint / load_checkpoint do with the arrays
    arrays = {k: torch.from_numpy(np.array(v)).numpy() for k, v in buf.state_arrays().items()}
    other = ReplayBuffer((16, 16, 3), 2, capacity=1000)
    other.load_arrays(arrays)
    assert other.obs.dtype == np.uint8 and other.num_episodes == 2
    np.testing.assert_array_equal(other.obs, buf.obs)
    a = buf.sample(8, 3, np.random.default_rng(1))
    b = other.sample(8, 3, np.random.default_rng(1))
    np.testing.assert_array_equal(a.obs, b.obs)
    np.testing.assert_array_equal(a.skills, b.skills)


def test_float32_arrays_of_old_checkpoints_still_load() -> None:
    buf = ReplayBuffer((16, 16, 3), 2, capacity=1000)
    buf.add([_frame_episode(0, 3)])
    old = {**buf.state_arrays(), "obs": buf.obs.astype(np.float32)}  # as saved before
    del old["task"]
    loose = ReplayBuffer((16, 16, 3), 2, capacity=1000)
    loose.load_arrays(old)
    assert loose.obs.dtype == np.float32 and (loose.task == -1).all()
    np.testing.assert_array_equal(loose.obs, buf.obs)
    strict = ReplayBuffer((16, 16, 3), 2, capacity=1000, obs_dtype=np.uint8)
    strict.load_arrays(old)  # whole numbers in 0..255: converted to uint8
    assert strict.obs.dtype == np.uint8
    np.testing.assert_array_equal(strict.obs, buf.obs)
    with pytest.raises(ValueError, match="0..255"):
        strict.load_arrays({**old, "obs": old["obs"] + 0.5})


def test_collector_keeps_image_observations_uint8() -> None:
    env = daf.make("synthetic", num_locks=3, obs="image", image_size=16)
    episodes = SerialCollector(env).collect(
        RandomSkillPolicy(env.library, np.random.default_rng(0)), [0, 1])
    assert all(e.obs.dtype == np.uint8 for e in episodes)
    state_env = daf.make("synthetic", num_locks=3)
    (state,) = SerialCollector(state_env).collect(
        RandomSkillPolicy(state_env.library, np.random.default_rng(0)), [0])
    assert state.obs.dtype == np.float32
