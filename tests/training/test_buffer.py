from __future__ import annotations

from dataclasses import fields, replace

import numpy as np
import pytest
import torch

import daf
from daf.planning import RandomSkillPolicy
from daf.training.buffer import Batch, Episode, ReplayBuffer, step_goal_labels
from daf.training.collector import SerialCollector
from daf.training.envs import obs_shape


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
    assert buf.frames.nbytes == 8 * 16 * 16 * 3  # one byte per channel, not four
    assert buf.obs.dtype == np.uint8 and buf.obs.shape == (8, 16, 16, 3)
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
    old = _flat_arrays(buf)  # the one-row-per-attempt layout saved before
    old["obs"] = old["obs"].astype(np.float32)  # as saved before uint8 storage
    del old["task"]  # as saved before the task field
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


# ------------------------------------------------------- distinct frames, growth, layouts
def _flat_arrays(buf: ReplayBuffer) -> dict[str, np.ndarray]:
    """What a checkpoint of the flat layout (one obs row per attempt) held."""
    return {"obs": buf.obs, "skills": buf.skills.copy(), "params": buf.params.copy(),
            "feasible": buf.feasible.copy(), "episode": buf.episode.copy(),
            "task": buf.task.copy(), "num_episodes": np.array(buf.num_episodes)}


class _FlatReference:
    """The flat layout: every array concatenated per add, one obs row per attempt."""

    def __init__(self, capacity: int, dtype: type = np.float32) -> None:
        self.capacity, self.dtype, self.num_episodes = capacity, dtype, 0
        self.arrays: dict[str, list[np.ndarray]] = {}

    def add(self, episodes: list[Episode]) -> None:
        new = {
            "obs": [np.asarray(e.obs, self.dtype) for e in episodes],
            "skills": [e.skills for e in episodes],
            "params": [e.params for e in episodes],
            "feasible": [e.feasible for e in episodes],
            "episode": [np.full(len(e), self.num_episodes + i) for i, e in enumerate(episodes)],
            "task": [np.full(len(e), e.task) for e in episodes],
        }
        for name, parts in new.items():
            self.arrays[name] = [np.concatenate(self.arrays.get(name, []) + parts)]
        self.num_episodes += len(episodes)
        episode = self.arrays["episode"][0]
        n = len(episode)
        if n > self.capacity:
            first_kept = episode[n - self.capacity]
            if episode[n - self.capacity - 1] == first_kept:
                first_kept += 1
            keep = episode >= first_kept
            self.arrays = {name: [a[0][keep]] for name, a in self.arrays.items()}

    def __getitem__(self, name: str) -> np.ndarray:
        return self.arrays[name][0]

    def sample(self, batch_size: int, horizon: int, rng: np.random.Generator) -> Batch:
        n = len(self["skills"])
        start = rng.integers(n, size=batch_size)
        idx = start[:, None] + np.arange(horizon)[None, :]
        inside = idx < n
        idx = np.minimum(idx, n - 1)
        inside &= self["episode"][idx] == self["episode"][start][:, None]
        return Batch(obs=self["obs"][start], skills=self["skills"][idx],
                     params=self["params"][idx], feasible=self["feasible"][idx],
                     mask=inside.astype(np.float32), task=self["task"][start])


def _repeating_episode(ep_id: int, length: int, rng: np.random.Generator,
                       shape: tuple[int, ...] = (3,), image: bool = False) -> Episode:
    """Like :func:`_episode`, but the observation changes only at some steps (as after
    infeasible attempts and rejected probes); the first obs often equals the last one of
    the previous episode."""
    changes = np.r_[0, np.cumsum(rng.random(length - 1) < 0.4)]
    values = (ep_id + changes) % 256
    obs = np.stack([np.full(shape, v) for v in values]).astype(np.uint8 if image else np.float32)
    return replace(_episode(ep_id, length), obs=obs, task=ep_id % 3)


def _assert_batches_equal(a: Batch, b: Batch) -> None:
    for f in fields(Batch):
        x, y = getattr(a, f.name), getattr(b, f.name)
        if x is None or y is None:  # window_obs, only where asked for
            assert x is None and y is None, f.name
            continue
        assert x.dtype == y.dtype and x.shape == y.shape, f.name
        np.testing.assert_array_equal(x, y, err_msg=f.name)


def test_repeated_observations_are_stored_once() -> None:
    frame = np.zeros((16, 16, 3), np.uint8)
    obs = np.stack([frame, frame, frame + 1, frame + 1, frame + 1, frame])  # 3 distinct runs
    ep = replace(_episode(0, 6), obs=obs)
    buf = ReplayBuffer((16, 16, 3), 2, capacity=1000)
    buf.add([ep])
    assert len(buf) == 6 and len(buf.frames) == 3
    assert buf.frames.nbytes == 3 * 16 * 16 * 3  # not 6 rows' worth
    np.testing.assert_array_equal(buf.frame_index, [0, 0, 1, 1, 1, 2])
    np.testing.assert_array_equal(buf.obs, obs)  # the flat view is unchanged
    buf.add([ep])  # an episode never reuses a frame of another one
    assert len(buf) == 12 and len(buf.frames) == 6
    np.testing.assert_array_equal(buf.frame_index[6:], [3, 3, 4, 4, 4, 5])
    # equal values with different bytes are different frames
    signed = ReplayBuffer((2,), 2, capacity=10)
    signed.add([replace(_episode(0, 2), obs=np.array([[0.0, 1.0], [-0.0, 1.0]], np.float32))])
    assert len(signed.frames) == 2


@pytest.mark.parametrize("image", [False, True])
def test_sample_equals_the_flat_layout(image: bool) -> None:
    rng = np.random.default_rng(3)
    shape = (8, 8, 3) if image else (3,)
    buf = ReplayBuffer(shape, 2, capacity=60)
    ref = _FlatReference(60, np.uint8 if image else np.float32)
    ep_id = 0
    for step in range(40):  # fills, then evicts on most adds
        eps = []
        for _ in range(int(rng.integers(1, 4))):
            eps.append(_repeating_episode(ep_id, int(rng.integers(1, 12)), rng, shape, image))
            ep_id += 1
        buf.add(eps)
        ref.add(eps)
        assert len(buf) == len(ref["skills"]) and buf.num_episodes == ref.num_episodes
        np.testing.assert_array_equal(buf.episode, ref["episode"])
        np.testing.assert_array_equal(buf.obs, ref["obs"])
        _assert_batches_equal(buf.sample(64, 5, np.random.default_rng(step)),
                              ref.sample(64, 5, np.random.default_rng(step)))
    assert len(buf.frames) < len(buf)
    # a checkpoint restores the same samples
    other = ReplayBuffer(shape, 2, capacity=60)
    other.load_arrays({k: np.array(v) for k, v in buf.state_arrays().items()})
    _assert_batches_equal(other.sample(64, 5, np.random.default_rng(9)),
                          ref.sample(64, 5, np.random.default_rng(9)))


def test_eviction_drops_unreferenced_frames() -> None:
    rng = np.random.default_rng(0)
    buf = ReplayBuffer((3,), 2, capacity=20)
    eps = [_repeating_episode(i, 8, rng) for i in range(3)]
    buf.add(eps[:2])
    assert len(buf.frames) == sum(len(np.unique(e.obs[:, 0])) for e in eps[:2])
    buf.add(eps[2:])  # 24 rows > 20: episode 0 and its frames go
    assert set(buf.episode.tolist()) == {1, 2}
    kept = np.concatenate([e.obs for e in eps[1:]])
    changed = np.r_[True, (kept[1:] != kept[:-1]).any(axis=1)] | np.r_[True, np.arange(1, 16) == 8]
    np.testing.assert_array_equal(buf.frames, kept[changed])
    assert buf.frame_index[0] == 0 and buf.frame_index[-1] == len(buf.frames) - 1
    np.testing.assert_array_equal(buf.obs, kept)
    # a long run of adds and evictions keeps the storage bounded
    for i in range(3, 2000):
        buf.add([_repeating_episode(i, int(rng.integers(1, 9)), rng)])
        assert len(buf) <= 20
    assert buf.allocated_rows <= 4 * 20 and buf.allocated_frames <= 4 * 20


def test_many_small_adds_grow_the_arrays_geometrically() -> None:
    buf = ReplayBuffer((3,), 2, capacity=10**9)
    sizes = [buf.allocated_rows]
    for i in range(3000):
        skills = buf.skills
        buf.add([_episode(i, 1 + i % 3)])
        if buf.allocated_rows == sizes[-1]:
            # no reallocation: the add wrote into the room already there, no copy
            assert np.shares_memory(skills, buf.skills)
        else:
            sizes.append(buf.allocated_rows)
    assert len(buf) == 6000 and buf.allocated_rows >= len(buf)
    growth = np.array(sizes[2:]) / np.array(sizes[1:-1])
    assert (growth >= 2).all()  # doubling: O(log n) reallocations, O(n) copies in all
    assert len(sizes) - 1 <= np.ceil(np.log2(6000)) + 1
    # the checkpoint holds the used part only
    arrays = buf.state_arrays()
    assert arrays["skills"].shape == (6000,) and len(arrays["frames"]) == 6000
    assert arrays["frame_index"].tolist() == list(range(6000))


def test_flat_layout_arrays_of_old_checkpoints_load() -> None:
    rng = np.random.default_rng(1)
    eps = [_repeating_episode(i, 9, rng, (16, 16, 3), image=True) for i in range(4)]
    ref = _FlatReference(1000, np.uint8)
    ref.add(eps)
    old = {name: ref[name] for name in ("obs", "skills", "params", "feasible", "episode")}
    old["num_episodes"] = np.array(4)
    buf = ReplayBuffer((16, 16, 3), 2, capacity=1000)
    buf.load_arrays({**old, "task": ref["task"]})
    assert buf.num_episodes == 4 and buf.obs_dtype == np.uint8
    assert len(buf.frames) < len(buf) == 36
    fresh = ReplayBuffer((16, 16, 3), 2, capacity=1000)
    fresh.add(eps)  # repeats merge as an add merges them
    np.testing.assert_array_equal(buf.frames, fresh.frames)
    np.testing.assert_array_equal(buf.frame_index, fresh.frame_index)
    _assert_batches_equal(buf.sample(32, 4, np.random.default_rng(2)),
                          ref.sample(32, 4, np.random.default_rng(2)))
    no_task = ReplayBuffer((16, 16, 3), 2, capacity=1000)
    no_task.load_arrays(old)
    assert (no_task.task == -1).all()
    with pytest.raises(ValueError, match="'obs' has shape"):
        no_task.load_arrays({**old, "obs": old["obs"][:-1]})


def test_load_rejects_a_frame_index_that_skips_frames() -> None:
    buf = ReplayBuffer((3,), 2, capacity=100)
    buf.add([_episode(0, 4)])
    arrays = dict(buf.state_arrays())
    other = ReplayBuffer((3,), 2, capacity=100)
    with pytest.raises(ValueError, match="frame_index"):
        other.load_arrays({**arrays, "frame_index": np.array([0, 2, 2, 3])})
    with pytest.raises(ValueError, match="'frames' has shape"):
        other.load_arrays({**arrays, "frames": np.zeros((4, 2), np.float32)})


def _with_goals(ep: Episode, g: int = 2) -> Episode:
    t = np.arange(len(ep))
    goals = np.stack([(t + 100 * int(ep.skills[0] // 100) + k) % 2 for k in range(g)], axis=1)
    return replace(ep, goals=goals.astype(np.float32))


def test_goal_labels_are_sampled_with_their_rows() -> None:
    buf = ReplayBuffer((3,), 2, capacity=1000, num_tasks=2)
    buf.add([_with_goals(_episode(0, 5)), _episode(1, 3), _with_goals(_episode(2, 4))])
    assert buf.goals.shape == (12, 2)
    np.testing.assert_array_equal(buf.goals[5:8], -1.0)  # recorded without: unknown
    batch = buf.sample(64, 3, np.random.default_rng(0))
    assert batch.goals is not None and batch.goals.shape == (64, 3, 2)
    for b in range(64):
        for h in range(3):
            if batch.mask[b, h]:
                ep, t = divmod(int(batch.skills[b, h]), 100)
                expected = [-1, -1] if ep == 1 else [(t + 100 * ep + k) % 2 for k in range(2)]
                np.testing.assert_array_equal(batch.goals[b, h], expected)
    # round trip, and arrays saved before goal labels existed load as unknown
    other = ReplayBuffer((3,), 2, capacity=1000, num_tasks=2)
    other.load_arrays(buf.state_arrays())
    np.testing.assert_array_equal(other.goals, buf.goals)
    old = {k: v for k, v in buf.state_arrays().items() if k != "goals"}
    other.load_arrays(old)
    np.testing.assert_array_equal(other.goals, -1.0)
    # a buffer without goal labels samples none; a label array of the wrong width is refused
    plain = ReplayBuffer((3,), 2, capacity=100)
    plain.add([_episode(0, 3)])
    assert plain.sample(4, 2, np.random.default_rng(0)).goals is None
    with pytest.raises(ValueError, match=r"episode goals has shape \(3, 2\), expected \(3, 0\)"):
        plain.add([_with_goals(_episode(1, 3))])
    with pytest.raises(ValueError, match="buffer array 'goals' has shape"):
        plain.load_arrays(buf.state_arrays())


def test_step_goal_labels_of_saved_arrays() -> None:
    buf = ReplayBuffer((3,), 2, capacity=1000, num_tasks=2)
    buf.add([_with_goals(_episode(0, 5))])
    labels = step_goal_labels(buf.state_arrays())
    assert labels is not None
    np.testing.assert_array_equal(labels, buf.goals)
    plain = ReplayBuffer((3,), 2, capacity=100)  # recorded without goal labels: (rows, 0)
    plain.add([_episode(0, 3)])
    assert step_goal_labels(plain.state_arrays()) is None
    assert step_goal_labels({k: v for k, v in buf.state_arrays().items() if k != "goals"}) is None


def test_state_vectors_are_kept_per_row_sampled_and_restored() -> None:
    env = daf.make("synthetic", num_locks=3, obs="image", image_size=16)
    policy = RandomSkillPolicy(env.library, np.random.default_rng(0))
    episodes = SerialCollector(env, record_states=True).collect(policy, [0, 1, 2])
    plain = SerialCollector(env).collect(policy, [3])
    assert plain[0].states is None
    buf = ReplayBuffer((16, 16, 3), env.library.max_params, capacity=30,
                       state_dim=env.state_dim)
    with pytest.raises(ValueError, match="without them"):
        buf.add(plain)
    buf.add(episodes)
    rows = np.concatenate([e.states for e in episodes if e.states is not None])[-len(buf):]
    np.testing.assert_array_equal(buf.states, rows)  # evicted with their rows
    b = buf.sample(8, 3, np.random.default_rng(1))
    assert b.states is not None and b.states.shape == (8, 3, env.state_dim)
    back = ReplayBuffer((16, 16, 3), env.library.max_params, capacity=30,
                        state_dim=env.state_dim)
    back.load_arrays({k: np.array(v) for k, v in buf.state_arrays().items()})
    np.testing.assert_array_equal(back.states, buf.states)
    arrays = {k: v for k, v in buf.state_arrays().items() if k != "states"}
    with pytest.raises(ValueError, match="'states' is missing"):
        back.load_arrays(arrays)
    # a buffer without state vectors reads arrays saved before they existed
    none = ReplayBuffer((16, 16, 3), env.library.max_params, capacity=30)
    none.load_arrays(arrays)
    assert none.states.shape == (len(buf), 0)


def test_recorded_states_are_the_state_before_each_attempt() -> None:
    env = daf.make("synthetic", num_locks=3, obs="image", image_size=16)
    twin = daf.make("synthetic", num_locks=3)  # the same world, observed as a state
    (ep,) = SerialCollector(env, record_states=True).collect(
        RandomSkillPolicy(env.library, np.random.default_rng(0)), [7])
    (ref,) = SerialCollector(twin).collect(
        RandomSkillPolicy(twin.library, np.random.default_rng(0)), [7])
    np.testing.assert_array_equal(ep.skills, ref.skills)
    assert ep.states is not None
    np.testing.assert_array_equal(ep.states, ref.obs)


def test_affordance_probes_are_kept_per_row_sampled_and_restored() -> None:
    env = daf.make("synthetic", num_locks=3)
    lib = env.library
    policy = RandomSkillPolicy(lib, np.random.default_rng(0))
    episodes = SerialCollector(env, affordance_probes=2).collect(policy, [0, 1, 2])
    (plain,) = SerialCollector(env).collect(policy, [3])
    shape = obs_shape(env)
    buf = ReplayBuffer(shape, lib.max_params, capacity=40, num_probes=2)
    buf.add(episodes + [plain])  # an episode without probes: none at its rows
    labels = np.concatenate([e.probe_labels for e in episodes if e.probe_labels is not None]
                            + [np.full((len(plain), 2), -1.0, np.float32)])[-len(buf):]
    np.testing.assert_array_equal(buf.probe_labels, labels)  # evicted with their rows
    assert buf.probe_params.shape == (len(buf), 2, lib.max_params)
    # a window's probes are those of its rows, as its skills are
    b = buf.sample(8, 3, np.random.default_rng(1))
    start = np.random.default_rng(1).integers(len(buf), size=8)
    assert b.probe_labels is not None and b.probe_skills is not None
    assert b.probe_params is not None and b.probe_params.shape == (8, 3, 2, lib.max_params)
    np.testing.assert_array_equal(b.probe_labels[:, 0], buf.probe_labels[start])
    np.testing.assert_array_equal(b.probe_skills[:, 0], buf.probe_skills[start])
    back = ReplayBuffer(shape, lib.max_params, capacity=40, num_probes=2)
    back.load_arrays({k: np.array(v) for k, v in buf.state_arrays().items()})
    for name in ("probe_skills", "probe_params", "probe_labels"):
        np.testing.assert_array_equal(getattr(back, name), getattr(buf, name))
    # arrays saved before the probes existed load with none made (label -1)
    old = {k: v for k, v in buf.state_arrays().items() if not k.startswith("probe_")}
    back.load_arrays(old)
    assert (back.probe_labels == -1).all() and back.probe_labels.shape == (len(buf), 2)
    none = ReplayBuffer(shape, lib.max_params, capacity=40)
    none.load_arrays(old)
    assert none.probe_labels.shape == (len(buf), 0)
    assert none.sample(4, 2, np.random.default_rng(0)).probe_labels is None
    with pytest.raises(ValueError, match="probe_skills has shape"):
        none.add(episodes[:1])
    with pytest.raises(ValueError, match="come together"):
        buf.add([replace(episodes[0], probe_skills=None)])
