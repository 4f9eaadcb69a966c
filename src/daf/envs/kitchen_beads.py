"""The Kitchen env's beads: what each object contains, the taps that release them into a
mug, and the beads spilled off the table (a mixin of :class:`~daf.envs.kitchen.KitchenEnv`,
which owns the bodies ``beads``, the counters ``released`` and ``spilled``, the simulation
``client``, ``held`` and the pose and physics helpers)."""

from __future__ import annotations

import math
from typing import TYPE_CHECKING

import pybullet as p

from daf.envs.kitchen_layout import COUNTED, MIN_BEANS, TAPS, mug_under_tap
from daf.sim.transforms import Transform, compose, invert
from daf.skills import kitchen as K
from daf.skills import kitchen_scene as S


class KitchenBeads:
    """Bead counting, dispensing and spilling for the Kitchen env."""

    beads: dict[str, list[int]]
    released: dict[str, int]
    spilled: dict[str, list[int]]
    client: int
    held: str | None

    if TYPE_CHECKING:  # the env's own, declared for the type checker only
        def _pose(self, name: str) -> Transform: ...

        def _step_physics(self, steps: int) -> None: ...

        @staticmethod
        def _park_pos(k: int, i: int) -> tuple[float, float, float]: ...

    def bead_counts(self) -> dict[str, dict[str, int]]:
        """How many beads of each kind every counted object contains."""
        out = {name: {kind: 0 for kind in S.BEAD_KINDS} for name in COUNTED}
        out["tea_dispenser"]["tea"] = S.BEADS_PER_SOURCE - self.released["tea"]
        out["bean_dispenser"]["bean"] = S.BEADS_PER_SOURCE - self.released["bean"]
        out["coffee_machine"]["coffee"] = S.BEADS_PER_SOURCE - self.released["coffee"]
        for name, kinds in self.beads_inside().items():
            for kind, ids in kinds.items():
                out[name][kind] += len(ids)
        return out

    def beads_inside(self) -> dict[str, dict[str, list[int]]]:
        """The body ids of the released beads of each kind that the mug and the coffee
        machine's hopper hold (keys ``"mug"`` and ``"coffee_machine"``)."""
        out: dict[str, dict[str, list[int]]] = {
            name: {kind: [] for kind in S.BEAD_KINDS} for name in ("mug", "coffee_machine")}
        mug_inv = invert(self._pose("mug"))
        hx, hy = K.hopper_center()
        c = self.client
        for kind, ids in self.beads.items():
            for b in ids[: self.released[kind]]:
                pos = p.getBasePositionAndOrientation(b, physicsClientId=c)[0]
                local = compose(mug_inv, (pos, (0.0, 0.0, 0.0, 1.0)))[0]
                if (max(abs(local[0]), abs(local[1])) < S.MUG_INNER
                        and -S.MUG_HEIGHT / 2 < local[2] < S.MUG_HEIGHT / 2 + 0.005):
                    out["mug"][kind].append(b)
                elif (max(abs(pos[0] - hx), abs(pos[1] - hy)) < S.HOPPER_INNER
                      and S.HOPPER[2] < pos[2] < S.HOPPER_RIM + 0.01):
                    out["coffee_machine"][kind].append(b)
        return out

    def _under_tap(self, kind: str) -> bool:
        return self.held != "mug" and mug_under_tap(*self._pose("mug"), kind)

    def _dispense(self) -> None:
        for kind in ("tea", "bean", "coffee"):
            if self.released[kind] >= S.BEADS_PER_SOURCE or not self._under_tap(kind):
                continue
            if kind == "coffee" and self.bead_counts()["coffee_machine"]["bean"] < MIN_BEANS:
                continue
            (tx, ty), top = TAPS[kind]
            z = top + S.MUG_HEIGHT + S.NOZZLE_GAP - S.BEAD_RADIUS - 0.002
            for i in range(self.released[kind], S.BEADS_PER_SOURCE):
                r, a = 0.004 * ((i % 3) / 2), 2.4 * i
                b = self.beads[kind][i]
                p.resetBasePositionAndOrientation(
                    b, (tx + r * math.cos(a), ty + r * math.sin(a), z), (0, 0, 0, 1),
                    physicsClientId=self.client)
                p.resetBaseVelocity(b, (0, 0, -0.3), (0, 0, 0), physicsClientId=self.client)
                self.released[kind] = i + 1
                self._step_physics(12)
            self._step_physics(90)

    def _collect_spilled(self) -> None:
        """Move the released beads that fell off the table to the spill tray."""
        c = self.client
        for kind, ids in self.beads.items():
            for b in ids[: self.released[kind]]:
                if b in self.spilled[kind]:
                    continue
                if p.getBasePositionAndOrientation(b, physicsClientId=c)[0][2] < S.SPILL_Z:
                    n = sum(len(v) for v in self.spilled.values())
                    pos = self._park_pos(3 + n // S.BEADS_PER_SOURCE, n % S.BEADS_PER_SOURCE)
                    p.resetBasePositionAndOrientation(b, pos, (0, 0, 0, 1), physicsClientId=c)
                    p.resetBaseVelocity(b, (0, 0, 0), (0, 0, 0), physicsClientId=c)
                    self.spilled[kind].append(b)

    def spilled_counts(self) -> dict[str, int]:
        """How many beads of each kind fell off the table this episode."""
        return {kind: len(self.spilled[kind]) for kind in S.BEAD_KINDS}

