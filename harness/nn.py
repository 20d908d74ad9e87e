"""Network building blocks that both the algorithm plugins and the suites' data-generation code use
(the ant expert's actor is an MLP like the plugins'), so neither has to import the other."""

from __future__ import annotations

from collections.abc import Sequence

import flax.linen as nn
import jax


def default_init(scale: float = 1.0) -> nn.initializers.Initializer:
    return nn.initializers.variance_scaling(scale, "fan_avg", "uniform")


class MLP(nn.Module):
    hidden_dims: Sequence[int]
    activate_final: bool = False
    layer_norm: bool = False

    @nn.compact
    def __call__(self, x: jax.Array) -> jax.Array:
        for i, dim in enumerate(self.hidden_dims):
            x = nn.Dense(dim, kernel_init=default_init())(x)
            if i + 1 < len(self.hidden_dims) or self.activate_final:
                x = nn.gelu(x)
                if self.layer_norm:
                    x = nn.LayerNorm()(x)
        return x
