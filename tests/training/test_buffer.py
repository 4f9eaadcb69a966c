from __future__ import annotations

import numpy as np

from daf.training.buffer import Episode, ReplayBuffer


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
