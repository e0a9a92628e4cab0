"""What every policy is: normalized observations in, a chunk of normalized actions out."""

from __future__ import annotations

import torch
from diffusers.training_utils import EMAModel
from torch import nn

from policies.config import PolicyConfig
from policies.hand_frame import hand_frame_goal
from policies.normalizer import Normalizer
from rp1m_bench.env.observation import ENVIRONMENT_DIM, STATE_DIM


def make_ema(parameters, power: float) -> EMAModel:
    """Returns Diffusion Policy's EMA of `parameters`: diffusers' EMAModel with decay 0.9999 and the
    warmup schedule 1 - (1 + step)^-power (the trainer and the lerobot plugin both use this one)."""
    return EMAModel(parameters, decay=0.9999, min_decay=0.0, use_ema_warmup=True, inv_gamma=1.0, power=power)


class Policy(nn.Module):
    """Base class. Subclasses define `compute_loss` and `sample` on normalized tensors.

    Observations are (B, n_obs_steps, obs_dim), actions (B, horizon, action_dim). `horizon` actions
    start at the first observation step; the ones executed are `n_action_steps` from the current
    step on (Diffusion Policy's convention: with one observation step, all of the first 4 of 4).
    With `goal_window` > 0 the networks read `inputs(obs)`: the observation and its hand-frame goal
    features, `input_dim` wide.
    """

    name = "base"

    def __init__(self, config: PolicyConfig, obs_dim: int, action_dim: int,
                 obs_normalizer: Normalizer, action_normalizer: Normalizer) -> None:
        super().__init__()
        self.config = config
        self.obs_dim, self.action_dim = obs_dim, action_dim
        self.obs_normalizer = obs_normalizer
        self.action_normalizer = action_normalizer
        self.hand_frame = None
        if config.goal_window:
            if obs_dim != STATE_DIM + ENVIRONMENT_DIM:
                raise ValueError(f"{self.name}: goal_window={config.goal_window} needs the "
                                 f"{STATE_DIM + ENVIRONMENT_DIM}-dim piano observation, got {obs_dim} dims")
            self.hand_frame = hand_frame_goal(config.goal_window)
        self.input_dim = obs_dim + (self.hand_frame.size if self.hand_frame is not None else 0)

    def inputs(self, obs: torch.Tensor) -> torch.Tensor:
        """Returns normalized observations (..., obs_dim) with the hand-frame features of their raw
        values appended (..., input_dim): what the networks read."""
        if self.hand_frame is None:
            return obs
        return torch.cat([obs, self.hand_frame(self.obs_normalizer.unnormalize(obs))], dim=-1)

    # -- training ---------------------------------------------------------------------------

    def fit_data(self, actions: torch.Tensor, generator: torch.Generator) -> dict:
        """Fits what is fitted on data before training (BeT's bins), on normalized (N, A) actions."""
        return {}

    def compute_loss(self, obs: torch.Tensor, actions: torch.Tensor) -> tuple[torch.Tensor, dict]:
        """Returns (loss, logs) for normalized observations and the actions that followed them."""
        raise NotImplementedError

    def parameter_groups(self) -> list[dict]:
        """Returns the optimiser's parameter groups (weight decay on all, unless a policy says otherwise)."""
        return [{"params": [p for p in self.parameters() if p.requires_grad], "weight_decay": self.config.weight_decay}]

    # -- acting -----------------------------------------------------------------------------

    def sample(self, obs: torch.Tensor, generator: torch.Generator | None = None) -> torch.Tensor:
        """Returns normalized actions (B, horizon, action_dim) for normalized observations."""
        raise NotImplementedError

    @torch.no_grad()
    def predict_action_chunk(self, obs: torch.Tensor, generator: torch.Generator | None = None) -> torch.Tensor:
        """Returns the actions to execute (B, n_action_steps, action_dim) for raw observations."""
        c = self.config
        actions = self.sample(self.obs_normalizer(obs), generator)
        start = c.n_obs_steps - 1
        return self.action_normalizer.unnormalize(actions[:, start:start + c.n_action_steps])

    def training_batch(self, batch: dict) -> tuple[torch.Tensor, torch.Tensor]:
        """Returns normalized (obs, actions) from a FrameStore batch."""
        obs = torch.cat([batch["observation.state"], batch["observation.environment_state"]], dim=-1)
        return self.obs_normalizer(obs), self.action_normalizer(batch["action"])
