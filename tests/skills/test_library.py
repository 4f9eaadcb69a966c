from __future__ import annotations

import numpy as np
import pytest

from daf.skills.library import InvalidActionError, SkillLibrary, SkillSpec
from daf.skills.tool_use import SKELETONS, build_library


def small() -> SkillLibrary:
    return SkillLibrary(
        skills=(
            SkillSpec("grasp", "a", (-1.0, 0.0), (1.0, 2.0), ("x", "y")),
            SkillSpec("push", "a", (0.5,), (0.5,), ("d",)),
            SkillSpec("done", "a", goal_for=("t",)),
        ),
        tasks=("t",),
    )


def test_native_round_trip_and_mask() -> None:
    lib = small()
    assert lib.max_params == 2 and lib.num_skills == 3
    u = lib.from_native(0, [0.5, 1.5])
    assert np.allclose(lib.to_native(0, u), [0.5, 1.5])
    assert np.allclose(u, [0.5, 0.5])
    assert np.allclose(lib.to_native(1, np.array([0.3, -0.9])), [0.5])  # a degenerate box
    assert lib.param_mask().tolist() == [[1, 1], [1, 0], [0, 0]]
    assert lib.goal_skill("t") == 2


def test_library_rejects_bad_descriptions() -> None:
    with pytest.raises(ValueError, match="exactly one goal skill"):
        SkillLibrary(skills=(SkillSpec("a", "b", (0.0,), (1.0,), ("x",)),), tasks=("t",))
    with pytest.raises(ValueError, match="unique"):
        SkillLibrary(skills=(SkillSpec("a", "b", goal_for=("t",)),) * 2, tasks=("t",))
    with pytest.raises(ValueError, match="low bound"):
        SkillSpec("a", "b", (1.0,), (0.0,), ("x",))


def test_out_of_box_native_parameters_are_rejected() -> None:
    with pytest.raises(InvalidActionError, match="outside the box"):
        small().from_native(0, [2.0, 1.0])
    with pytest.raises(InvalidActionError, match="unknown skill 'fly\\(a\\)'"):
        small().action("fly(a)")


def test_description_round_trip() -> None:
    lib = build_library()
    again = SkillLibrary.from_description(lib.describe())
    assert again == lib


def test_tool_use_library_covers_the_skeletons() -> None:
    lib = build_library()
    for task, skeleton in SKELETONS.items():
        idx = [lib.index(n) for n in skeleton]
        assert idx[-1] == lib.goal_skill(task)
        assert all(not lib.skills[i].is_goal for i in idx[:-1])
