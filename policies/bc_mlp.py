"""BC-MLP: behaviour cloning with an MLP (3×512, LayerNorm, ELU), mean-squared error on actions."""

from __future__ import annotations

from dataclasses import dataclass

import torch
from torch import nn

from policies.base import Policy
from policies.config import PolicyConfig


@dataclass(kw_only=True)
class BCMLPConfig(PolicyConfig):
    hidden_dims: list[int]


class BCMLP(Policy):
    name = "bc-mlp"

    def __init__(self, config: BCMLPConfig, obs_dim, action_dim, obs_normalizer, action_normalizer) -> None:
        super().__init__(config, obs_dim, action_dim, obs_normalizer, action_normalizer)
        layers, width = [], self.input_dim * config.n_obs_steps
        for hidden in config.hidden_dims:
            layers += [nn.Linear(width, hidden), nn.LayerNorm(hidden), nn.ELU()]
            width = hidden
        layers.append(nn.Linear(width, action_dim * config.horizon))
        self.net = nn.Sequential(*layers)

    def sample(self, obs: torch.Tensor, generator=None) -> torch.Tensor:
        return self.net(self.inputs(obs).flatten(1)).view(len(obs), self.config.horizon, self.action_dim)

    def compute_loss(self, obs, actions):
        loss = nn.functional.mse_loss(self.sample(obs), actions)
        return loss, {"mse": float(loss.detach())}
