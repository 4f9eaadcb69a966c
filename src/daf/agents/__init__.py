"""Agents: the privileged oracles, the plan-skeleton baseline and the trained DAF agent."""

from __future__ import annotations

import importlib
from typing import Any

ORACLES = {"tool-use": ("daf.agents.oracle", "ToolUseOracle"),
           "kitchen": ("daf.agents.kitchen_oracle", "KitchenOracle")}
"""Domain -> (module, class) of its privileged oracle (imported on demand: physics)."""


def make_oracle(domain: str, seed: int) -> Any:
    """The oracle of ``domain``; a ``KeyError`` names the domains that have one."""
    if domain not in ORACLES:
        raise KeyError(f"no oracle for the {domain} env; oracles exist for "
                       f"{', '.join(ORACLES)}")
    module, cls = ORACLES[domain]
    return getattr(importlib.import_module(module), cls)(seed=seed)
