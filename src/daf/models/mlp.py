"""The multi-layer perceptron every network here is built from."""

from __future__ import annotations

from torch import nn


def mlp(
    in_dim: int, hidden_dim: int, out_dim: int, num_layers: int, dropout: float = 0.0
) -> nn.Sequential:
    """``num_layers`` hidden ReLU layers of width ``hidden_dim``, then a linear output.

    ``dropout > 0`` follows each hidden ReLU with :class:`torch.nn.Dropout` of that rate
    (active in ``train()`` mode only; ``ModelConfig.dropout``). With 0 no dropout layer is
    built, so the layer indices, and the state dicts of saved models, stay as they were.
    """
    layers: list[nn.Module] = []
    width = in_dim
    for _ in range(num_layers):
        layers += [nn.Linear(width, hidden_dim), nn.ReLU(inplace=True)]
        if dropout > 0:
            layers.append(nn.Dropout(dropout))
        width = hidden_dim
    layers.append(nn.Linear(width, out_dim))
    return nn.Sequential(*layers)
