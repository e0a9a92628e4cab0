"""BC-MLP: behaviour cloning with an MLP (3×512, LayerNorm, ELU), mean-squared error on actions.

`goal_window` > 0 (not the paper's: 0 in its config) appends the goal in each hand's frame
(`policies.hand_frame`) to the observation."""

from __future__ import annotations

from dataclasses import dataclass

import torch
from torch import nn

from policies.base import Policy
from policies.config import PolicyConfig
from policies.hand_frame import hand_frame_goal


@dataclass(kw_only=True)
class BCMLPConfig(PolicyConfig):
    hidden_dims: list[int]
    # keys either side of each hand in its frame's goal features (0: none); a default, unlike the
    # other fields, so that checkpoints saved before it existed still load
    goal_window: int = 0

    def __post_init__(self) -> None:
        super().__post_init__()
        if self.goal_window < 0:
            raise ValueError(f"goal_window must be 0 (off) or the keys either side of each hand, got {self.goal_window}")


class BCMLP(Policy):
    name = "bc-mlp"

    def __init__(self, config: BCMLPConfig, obs_dim, action_dim, obs_normalizer, action_normalizer) -> None:
        super().__init__(config, obs_dim, action_dim, obs_normalizer, action_normalizer)
        self.hand_frame = hand_frame_goal(config.goal_window) if config.goal_window else None
        extra = self.hand_frame.size if self.hand_frame is not None else 0
        layers, width = [], (obs_dim + extra) * config.n_obs_steps
        for hidden in config.hidden_dims:
            layers += [nn.Linear(width, hidden), nn.LayerNorm(hidden), nn.ELU()]
            width = hidden
        layers.append(nn.Linear(width, action_dim * config.horizon))
        self.net = nn.Sequential(*layers)

    def sample(self, obs: torch.Tensor, generator=None) -> torch.Tensor:
        if self.hand_frame is not None:
            obs = torch.cat([obs, self.hand_frame(self.obs_normalizer.unnormalize(obs))], dim=-1)
        return self.net(obs.flatten(1)).view(len(obs), self.config.horizon, self.action_dim)

    def compute_loss(self, obs, actions):
        loss = nn.functional.mse_loss(self.sample(obs), actions)
        return loss, {"mse": float(loss.detach())}
