"""Polyak averaging of the weights (``optim.ema_decay``; beyond the paper).

After update t the averaged copy moves toward the trained weights,
theta_avg <- beta_t theta_avg + (1 - beta_t) theta, with beta_t = min(beta, (1 + t) / (10 + t)):
the warm-up keeps the first averages from being held back by the initial weights. Buffers
(the observation standardisation) are copied, not averaged.
"""

from __future__ import annotations

import torch


def ema_beta(decay: float, update: int) -> float:
    """beta_t for update ``update`` (counted from 1 over the whole run)."""
    return min(decay, (1 + update) / (10 + update))


@torch.no_grad()
def update_average(averaged: torch.nn.Module, model: torch.nn.Module, decay: float,
                   update: int) -> None:
    """Move ``averaged`` (a copy of ``model``) one step of the moving average toward it."""
    beta = ema_beta(decay, update)
    for avg, raw in zip(averaged.parameters(), model.parameters(), strict=True):
        avg.lerp_(raw, 1.0 - beta)
    for kept, fitted in zip(averaged.buffers(), model.buffers(), strict=True):
        kept.copy_(fitted)
