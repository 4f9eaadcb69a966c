"""The Kitchen domain is real: feasibility comes from the drawer, the taps, collisions and
motion plans; beads come from dispensers and the coffee machine under the physics."""

from __future__ import annotations

from collections.abc import Callable, Iterator

import numpy as np
import pybullet as p
import pytest
from gymnasium.utils.env_checker import check_env

import daf
from daf.envs.kitchen import (
    CAMERAS,
    HOLDS_MUG,
    MUG_POSITION,
    MUG_QUATERNION,
    SIDE_MODE,
    KitchenEnv,
    count_column,
    mug_under_tap,
)
from daf.sim.camera import pixels_showing
from daf.skills import kitchen_scene as S
from daf.skills.library import InvalidActionError

OPEN = [0.0, 0.0, 0.03, 0.2]
TOP = [0.01, 4.5]
FRONT = [0.01, 0.5]
POUR = [0.0, 0.04, 2.5]


@pytest.fixture
def env() -> Iterator[KitchenEnv]:
    e = daf.make("kitchen", task="get-tea")
    assert isinstance(e, KitchenEnv)
    yield e
    e.close()


def act(env: KitchenEnv, name: str, native: list[float] | None = None) -> dict:
    return env.library.action(name, native)


def run(env: KitchenEnv, steps: list[tuple[str, list[float]]]) -> None:
    for name, native in steps:
        _, _, _, _, info = env.step(act(env, name, native))
        assert info["feasible"], name


FETCH = [("open(drawer)", OPEN), ("grasp(mug)", TOP), ("place(platform)", [0.0, 0.0]),
         ("grasp(mug)", FRONT)]


def test_mug_cannot_be_grasped_while_the_drawer_is_closed(env: KitchenEnv) -> None:
    for seed in range(2):
        env.reset(seed=seed)
        assert env.drawer_opening() == pytest.approx(0.0, abs=1e-3)
        for gap in (0.005, 0.015, 0.025):
            for o in (0.5, 1.5, 2.5, 3.5, 4.5):
                assert not env.is_feasible(act(env, "grasp(mug)", [gap, o]))
    env.step(act(env, "open(drawer)", OPEN))
    assert env.drawer_opening() == pytest.approx(0.2, abs=0.01)
    assert env.is_feasible(act(env, "grasp(mug)", TOP))
    # the tray's walls leave no room for a side grasp
    for o in (0.5, 1.5, 2.5, 3.5):
        assert not env.is_feasible(act(env, "grasp(mug)", [0.01, o]))


def test_drawer_pulled_too_little_leaves_the_mug_under_the_cabinet(env: KitchenEnv) -> None:
    env.reset(seed=0)
    env.step(act(env, "open(drawer)", [0.0, 0.0, 0.03, 0.05]))
    assert env.drawer_opening() == pytest.approx(0.05, abs=0.01)
    assert not env.is_feasible(act(env, "grasp(mug)", TOP))


def test_pull_past_the_drawer_travel_is_infeasible(env: KitchenEnv) -> None:
    env.reset(seed=0)
    assert not env.is_feasible(act(env, "open(drawer)", [0.0, 0.0, 0.03, 0.3]))
    assert env.is_feasible(act(env, "open(drawer)", [0.0, 0.0, 0.03, 0.25]))


def test_open_whose_grasp_closes_on_nothing_is_infeasible(env: KitchenEnv) -> None:
    """A grip that would close on nothing pulls nothing: not "feasible" (it was, and left
    the drawer unmoved in a fifth of the opens judged feasible)."""
    env.reset(seed=0)
    # palm 6 cm above the bar: the fingers end above it
    _, _, _, _, info = env.step(act(env, "open(drawer)", [0.0, 0.0, 0.06, 0.2]))
    assert not info["feasible"] and env.drawer_opening() == pytest.approx(0.0, abs=1e-3)
    # 4.5 cm above it the fingers reach it: feasible, and the drawer opens
    _, _, _, _, info = env.step(act(env, "open(drawer)", [0.0, 0.0, 0.045, 0.2]))
    assert info["feasible"] and env.drawer_opening() == pytest.approx(0.2, abs=0.01)


@pytest.mark.parametrize("skill", ["place(platform)", "place(tea_tap)", "place(bean_tap)",
                                   "place(machine_platform)", "pour(coffee_machine)"])
def test_skills_needing_the_mug_in_hand_are_infeasible_with_an_empty_hand(
    env: KitchenEnv, skill: str
) -> None:
    env.reset(seed=0)
    env.step(act(env, "open(drawer)", OPEN))
    rng = np.random.default_rng(0)
    i = env.library.index(skill)
    for _ in range(4):
        params = rng.uniform(-1, 1, env.library.max_params).astype(np.float32)
        assert not env.is_feasible({"skill": i, "params": params})


def test_top_grasp_cannot_go_under_a_tap_nor_pour(env: KitchenEnv) -> None:
    env.reset(seed=0)
    run(env, FETCH[:2])
    assert env.held == "mug" and env.mode == "top"
    for dx in (-0.01, 0.0, 0.01):
        assert not env.is_feasible(act(env, "place(tea_tap)", [dx, 0.0]))
    assert not env.is_feasible(act(env, "pour(coffee_machine)", POUR))
    assert env.is_feasible(act(env, "place(platform)", [0.0, 0.0]))


def test_get_tea_chain_fills_the_mug(env: KitchenEnv) -> None:
    env.reset(seed=1)
    assert not env.goal_reached("get-tea")
    run(env, FETCH)
    assert env.held == "mug" and env.mode == "side"
    assert not env.goal_reached("get-tea")
    _, reward, term, _, info = env.step(act(env, "place(tea_tap)", [0.0, 0.0]))
    assert info["feasible"] and env.held is None
    assert env.bead_counts()["mug"]["tea"] >= 3
    assert reward == 1.0 and term


def test_mug_beside_the_tap_gets_no_tea(env: KitchenEnv) -> None:
    env.reset(seed=0)
    run(env, [*FETCH, ("place(tea_tap)", [0.045, 0.0])])
    assert env.bead_counts()["mug"]["tea"] == 0
    s = env.state_vector()
    assert not mug_under_tap(s[MUG_POSITION], s[MUG_QUATERNION], "tea")
    assert env.bead_counts()["tea_dispenser"]["tea"] == S.BEADS_PER_SOURCE


def test_beans_poured_into_the_machine_yield_coffee(env: KitchenEnv) -> None:
    env.reset(seed=0, options={"task": "get-coffee"})
    run(env, [*FETCH, ("place(bean_tap)", [0.0, 0.0])])
    assert env.bead_counts()["mug"]["bean"] >= 5
    s = env.state_vector()
    assert mug_under_tap(s[MUG_POSITION], s[MUG_QUATERNION], "bean")
    assert not mug_under_tap(s[MUG_POSITION], s[MUG_QUATERNION], "coffee")
    run(env, [("grasp(mug)", FRONT)])
    s = env.state_vector()
    assert s[HOLDS_MUG] == 1.0 and s[SIDE_MODE] == 1.0
    run(env, [("pour(coffee_machine)", POUR)])
    assert env.bead_counts()["coffee_machine"]["bean"] >= 5
    assert env.state_vector()[count_column("coffee_machine", "bean")] >= 5
    assert not env.goal_reached("get-coffee")
    _, reward, term, _, _ = env.step(act(env, "place(machine_platform)", [0.0, 0.0]))
    assert env.bead_counts()["mug"]["coffee"] >= 3 and reward == 1.0 and term
    s = env.state_vector()
    assert mug_under_tap(s[MUG_POSITION], s[MUG_QUATERNION], "coffee")


def bead_pixels(env: KitchenEnv, camera: str) -> int:
    """Pixels of a 128 x 128 frame from ``camera`` that show any bead."""
    ids = [b for kind in env.beads.values() for b in kind]
    return pixels_showing(env.client, CAMERAS[camera], ids)


def test_high_camera_shows_more_of_the_beads(env: KitchenEnv) -> None:
    env.reset(seed=0, options={"task": "get-coffee"})
    assert bead_pixels(env, "front") == bead_pixels(env, "high") == 0  # all parked, hidden
    counts = []
    for step in [*FETCH, ("place(bean_tap)", [0.0, 0.0]), ("grasp(mug)", FRONT),
                 ("pour(coffee_machine)", POUR), ("place(machine_platform)", [0.0, 0.0])]:
        run(env, [step])
        counts.append((bead_pixels(env, "front"), bead_pixels(env, "high")))
    assert counts[:4] == [(0, 0)] * 4  # no bead released before the bean tap
    # beans in the mug under the tap: both see them, the high camera no fewer pixels
    assert 0 < counts[4][0] <= counts[4][1], counts
    # the mug re-grasped, the beans poured into the hopper, coffee in the mug: at least
    # twice as many bead pixels from the high camera
    for front, high in counts[5:]:
        assert 0 < front and high >= 2 * front, counts
    assert env.bead_counts()["mug"]["coffee"] >= 3


def test_beads_inside_and_their_view_scale() -> None:
    """beads_inside names what the counts count; bead_view_scale changes what a camera sees
    of them and nothing else."""
    chain = [*FETCH, ("place(bean_tap)", [0.0, 0.0]), ("grasp(mug)", FRONT),
             ("pour(coffee_machine)", POUR), ("place(machine_platform)", [0.0, 0.0])]
    seen = {}
    for scale in (1.0, 3.0):
        e = daf.make("kitchen", task="get-coffee", obs="image", camera="high",
                     bead_view_scale=scale)
        assert isinstance(e, KitchenEnv)
        first = e.reset(seed=0)[0]["image"]
        run(e, chain)
        inside, counts = e.beads_inside(), e.bead_counts()
        for name, kinds in inside.items():
            assert {k: len(ids) for k, ids in kinds.items()} == counts[name]
        hopper, coffee = inside["coffee_machine"]["bean"], inside["mug"]["coffee"]
        assert len(hopper) >= 5 and len(coffee) >= 3 and not set(hopper) & set(coffee)
        before = e.render()
        shown = [pixels_showing(e.client, CAMERAS["high"], ids) for ids in (hopper, coffee)]
        np.testing.assert_array_equal(e.render(), before)  # the colours are restored
        assert pixels_showing(e.client, CAMERAS["high"], []) == 0
        seen[scale] = (first, e.state_vector(), before, shown)
        e.close()
    (first1, state1, frame1, shown1), (first3, state3, frame3, shown3) = seen[1.0], seen[3.0]
    np.testing.assert_array_equal(first1, first3)  # every bead parked out of view
    np.testing.assert_array_equal(state1, state3)  # the same physics, step for step
    assert not np.array_equal(frame1, frame3)
    # the hopper's beans and the coffee: a few pixels each at 1, at least twice that at 3
    assert all(big >= 2 * small > 0 for small, big in zip(shown1, shown3, strict=True)), seen
    for bad in (0.5, 3.5, "2", True):
        with pytest.raises(InvalidActionError, match=r"bead_view_scale must be a number in "
                                                     r"\[1, 3\], got"):
            daf.make("kitchen", bead_view_scale=bad)


def test_camera_is_named_and_checked() -> None:
    e = daf.make("kitchen", task="get-tea", obs="image", camera="high")
    assert isinstance(e, KitchenEnv) and e.camera == CAMERAS["high"]
    high = e.reset(seed=0)[0]["image"]
    e.close()
    e = daf.make("kitchen", task="get-tea", obs="image")
    assert isinstance(e, KitchenEnv) and e.camera == CAMERAS["front"]  # the default
    assert not np.array_equal(high, e.reset(seed=0)[0]["image"])
    e.close()
    with pytest.raises(InvalidActionError, match="unknown camera 'top'; allowed: front, high"):
        daf.make("kitchen", camera="top")


def test_machine_without_beans_makes_no_coffee(env: KitchenEnv) -> None:
    env.reset(seed=0, options={"task": "get-coffee"})
    run(env, [*FETCH, ("place(machine_platform)", [0.0, 0.0])])
    assert env.bead_counts()["mug"]["coffee"] == 0
    assert not env.goal_reached("get-coffee")


def test_goal_skills_are_afforded_exactly_when_their_bead_count_holds(env: KitchenEnv) -> None:
    env.reset(seed=0)
    lib = env.library
    zero = np.zeros(lib.max_params, np.float32)

    def afforded() -> set[str]:
        return {s.name for i, s in enumerate(lib.skills)
                if s.is_goal and env.is_feasible({"skill": i, "params": zero})}

    mug, _ = env.poses()["mug"]
    for kind, goal in (("tea", "filled_tea(mug)"), ("coffee", "filled_coffee(mug)")):
        for n in range(4):
            env.released[kind] = n
            for i, b in enumerate(env.beads[kind][:n]):
                p.resetBasePositionAndOrientation(
                    b, (mug[0] - 0.015 + 0.015 * i, mug[1], mug[2] - 0.02), (0, 0, 0, 1),
                    physicsClientId=env.client)
            assert (goal in afforded()) == (n >= 3)
        assert env.bead_counts()["mug"][kind] == 3


def test_infeasible_attempt_changes_nothing_but_the_step_count(env: KitchenEnv) -> None:
    obs0, _ = env.reset(seed=0)
    obs1, reward, term, trunc, info = env.step(act(env, "grasp(mug)", TOP))
    assert not info["feasible"] and reward == 0.0 and not term and not trunc
    assert np.array_equal(obs0["state"], obs1["state"]) and env.steps == 1


def test_same_seed_and_actions_give_the_same_observations(
    state_trace: Callable[..., np.ndarray],
) -> None:
    """Also in an env that ran another episode before: every reset builds a fresh world,
    so nothing of the drawer's or the beads' earlier physics carries over."""
    steps = [*FETCH, ("place(tea_tap)", [0.01, 0.0])]
    runs = []
    for again in (False, True):
        e = daf.make("kitchen", task="get-tea")
        assert isinstance(e, KitchenEnv)
        runs.append(state_trace(e, 5, steps))
        if again:
            e.reset(seed=0, options={"task": "get-coffee"})
            run(e, [*FETCH, ("place(bean_tap)", [0.0, 0.0])])
            runs.append(state_trace(e, 5, steps))
        e.close()
    assert np.array_equal(runs[0], runs[1]) and np.array_equal(runs[0], runs[2])
    assert runs[0][-1][18] >= 3  # tea beads in the mug (state index 18)


def test_state_layout_and_reset_ranges(env: KitchenEnv) -> None:
    for seed in range(3):
        obs, _ = env.reset(seed=seed)
        s = obs["state"]
        assert s.shape == (28,) and env.observation_space.contains(obs)
        drawer, _ = env.poses()["drawer"]
        assert np.hypot(s[0] - drawer[0], s[1] - drawer[1]) < 0.012
        assert s[7] == pytest.approx(0.0, abs=1e-3)  # drawer closed
        # per-object counts: mug, machine, tea dispenser, bean dispenser x (coffee, bean, tea)
        assert s[16:].tolist() == [0, 0, 0, 10, 0, 0, 0, 0, 10, 0, 10, 0]


def test_kitchen_mixture_draws_both_tasks() -> None:
    e = daf.make("kitchen")
    tasks = {e.reset(seed=s)[1]["task"] for s in range(12)}
    assert tasks == {"get-tea", "get-coffee"}
    assert e.step_budget in (10, 15)
    e.close()


def test_check_env_passes() -> None:
    e = daf.make("kitchen")
    check_env(e, skip_render_check=False)
    e.close()


def test_image_observations() -> None:
    e = daf.make("kitchen", task="get-tea", obs="image")
    obs, _ = e.reset(seed=0)
    assert obs["image"].shape == (128, 128, 3) and obs["image"].dtype == np.uint8
    assert obs["image"].std() > 5 and e.observation_space.contains(obs)
    e.close()


@pytest.mark.parametrize(
    "action, message",
    [
        ({"skill": 99, "params": np.zeros(4, np.float32)}, "out of range"),
        ({"skill": 0, "params": np.zeros(3, np.float32)}, "shape"),
        ({"skill": 0, "params": np.full(4, 1.5, np.float32)}, "[-1, 1]"),
        ({"skill": 0, "params": np.array([0, np.nan, 0, 0], np.float32)}, "NaN"),
        ({"skill": 0}, "an action is a dict"),
    ],
)
def test_bad_actions_raise_clear_errors(env: KitchenEnv, action: object, message: str) -> None:
    env.reset(seed=0)
    state = env._state().copy()
    with pytest.raises(InvalidActionError) as err:
        env.step(action)  # type: ignore[arg-type]
    assert message in str(err.value)
    assert np.array_equal(state, env._state()) and env.steps == 0


def test_unknown_task_raises_and_gym_registration() -> None:
    import gymnasium as gym

    with pytest.raises(InvalidActionError, match="allowed: get-tea, get-coffee, kitchen"):
        daf.make("kitchen", task="get-milk")
    e = gym.make("daf/Kitchen-v0", task="get-tea")
    obs, info = e.reset(seed=0)
    assert info["task"] == "get-tea" and obs["state"].shape == (28,)
    e.close()


def test_exploration_cells_follow_the_coffee_chain(env: KitchenEnv) -> None:
    """(drawer, hand, where the mug stands, tea / beans in the mug, beans in the hopper,
    coffee in the mug) along the get-coffee skeleton."""
    env.reset(seed=0, options={"task": "get-coffee"})
    cells = [env.exploration_cell()]
    for name, native in [*FETCH, ("place(bean_tap)", [0.0, 0.0]), ("grasp(mug)", FRONT),
                         ("pour(coffee_machine)", POUR), ("place(machine_platform)", [0.0, 0.0])]:
        run(env, [(name, native)])
        cells.append(env.exploration_cell())
    assert cells == [
        (0, 0, 1, 0, 0, 0, 0),  # drawer closed, mug in it
        (2, 0, 1, 0, 0, 0, 0),  # drawer open by 0.2
        (2, 1, 0, 0, 0, 0, 0),  # top grasp
        (2, 0, 2, 0, 0, 0, 0),  # on the platform
        (2, 2, 0, 0, 0, 0, 0),  # side grasp
        (2, 0, 4, 0, 2, 0, 0),  # under the bean tap, 5+ beans in the mug
        (2, 2, 0, 0, 2, 0, 0),
        (2, 2, 0, 0, 0, 2, 0),  # poured: 5+ beans in the hopper
        (2, 0, 5, 0, 0, 2, 2),  # on the machine's platform: coffee in the mug
    ]


def test_mug_put_down_over_an_edge_is_at_rest_before_the_next_skill(env: KitchenEnv) -> None:
    """Half over the platform's edge the mug tips over. The step ends with it at rest, lying
    on the table: no grasp of it is judged feasible. (Before the world settled after a
    skill it ended the place still upright by the 0.2 rad rule but turning at 2.3 rad/s,
    and a grasp judged feasible closed on nothing once the mug had fallen.)"""
    env.reset(seed=0)
    run(env, FETCH[:2] + [("place(platform)", [-0.05, 0.0])])
    v, w = p.getBaseVelocity(env.ids["mug"], physicsClientId=env.client)
    assert np.linalg.norm(v) < 0.005 and np.linalg.norm(w) < 0.05
    _, orn = env.poses()["mug"]
    assert p.getMatrixFromQuaternion(orn)[8] < 0.5  # lying on its side
    for o in (0.5, 1.5, 2.5, 3.5, 4.5):
        assert not env.is_feasible(act(env, "grasp(mug)", [0.015, o]))


def release_beads_at(env: KitchenEnv, kind: str, spots: list[tuple[float, float, float]]
                     ) -> list[int]:
    """Release the first beads of ``kind`` at ``spots`` (as a tap would, elsewhere)."""
    ids = env.beads[kind][: len(spots)]
    for b, spot in zip(ids, spots, strict=True):
        p.resetBasePositionAndOrientation(b, spot, (0, 0, 0, 1), physicsClientId=env.client)
    env.released[kind] = len(spots)
    return ids


def test_beads_off_the_table_land_on_the_floor_and_are_counted_as_spilled(
    env: KitchenEnv,
) -> None:
    _, info = env.reset(seed=0)
    assert info["spilled"] == {"coffee": 0, "bean": 0, "tea": 0}
    off = release_beads_at(env, "tea", [(0.7, 0.0, 0.2), (0.0, 0.75, 0.1), (-0.8, -0.3, 0.0)])
    on = release_beads_at(env, "bean", [(0.35, 0.35, 0.02)])[0]
    env._step_physics(480)  # 2 s: they come to rest on the floor, not falling on
    for b in off:
        pos = p.getBasePositionAndOrientation(b, physicsClientId=env.client)[0]
        assert pos[2] == pytest.approx(S.FLOOR_Z + S.BEAD_RADIUS, abs=2e-3)
    snap = env.save_state()
    _, _, _, _, info = env.step(act(env, "open(drawer)", OPEN))  # a skill: spills collected
    assert info["feasible"] and info["spilled"] == {"coffee": 0, "bean": 0, "tea": 3}
    for b in off:  # out of the scene, at rest on the hidden tray
        pos = p.getBasePositionAndOrientation(b, physicsClientId=env.client)[0]
        assert pos[2] < S.PARK[2] + 0.05 and max(abs(pos[0] - S.PARK[0]),
                                                  abs(pos[1] - S.PARK[1])) < 1.0
    assert p.getBasePositionAndOrientation(on, physicsClientId=env.client)[0][2] > 0.0
    counts = env.bead_counts()  # released beads never return to a dispenser
    assert counts["tea_dispenser"]["tea"] == 7 and counts["bean_dispenser"]["bean"] == 9
    _, _, _, _, info = env.step(act(env, "open(drawer)", [0.0, 0.0, 0.03, 0.01]))
    assert info["spilled"]["tea"] == 3  # counted once, over the episode
    env.restore_state(snap)
    assert env.info_extra()["spilled"]["tea"] == 0
    env.discard_state(snap)
    _, info = env.reset(seed=1)
    assert info["spilled"] == {"coffee": 0, "bean": 0, "tea": 0}


def test_a_mug_off_the_table_comes_to_rest_on_the_floor(env: KitchenEnv) -> None:
    env.reset(seed=0)
    p.resetBasePositionAndOrientation(env.ids["mug"], (0.75, 0.0, 0.1), (0, 0, 0, 1),
                                      physicsClientId=env.client)
    env._step_physics(480)
    z = env.poses()["mug"][0][2]
    assert S.FLOOR_Z < z < S.FLOOR_Z + S.MUG_HEIGHT
    assert not env.is_feasible(act(env, "grasp(mug)", TOP))  # below the workspace
