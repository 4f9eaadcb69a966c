from __future__ import annotations

import numpy as np

import daf.skills.tool_use_scene as S
from daf.sim.collision import CollisionWorld


def test_segments_are_checked_without_jumping_thin_walls() -> None:
    thin = S.BodySpec("wall", (S.BoxPart((0.002, 0.5, 0.5)),))
    world = CollisionWorld({"wall": thin}, S.GRIPPER, margin=0.001)
    world.sync({"wall": ((0.0, 0.0, 0.5), (0, 0, 0, 1))})
    a, b = np.array([-0.3, 0.0, 0.5, 0.0]), np.array([0.3, 0.0, 0.5, 0.0])
    assert world.pose_free(a) and world.pose_free(b)
    assert not world.segment_free(a, b)
    above = np.array([-0.3, 0.0, 1.2, 0.0]), np.array([0.3, 0.0, 1.2, 0.0])
    assert world.segment_free(*above)
    world.close()
