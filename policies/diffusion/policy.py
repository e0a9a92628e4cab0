"""Diffusion Policy (Chi et al. 2023) around either noise network: DP-U (1-D U-Net) or DP-T (transformer).

Training adds DDPM noise to normalized action chunks and regresses it (epsilon prediction).
Acting denoises from Gaussian noise: DDPM with all 100 steps (the paper's mode), or DDIM with
few steps (the fast mode), on the same weights. Samples are clipped to [-1, 1], the normalized range.
"""

from __future__ import annotations

from dataclasses import dataclass

import torch
from torch import nn

from policies.base import Policy
from policies.config import PolicyConfig
from policies.diffusion.transformer import TransformerForDiffusion
from policies.diffusion.unet1d import ConditionalUnet1D


@dataclass(kw_only=True)
class DiffusionConfig(PolicyConfig):
    num_train_timesteps: int
    beta_schedule: str
    prediction_type: str
    clip_sample: bool
    inference: str  # ddpm: all training steps; ddim: `inference_steps` of them
    inference_steps: int


@dataclass(kw_only=True)
class DPUConfig(DiffusionConfig):
    down_dims: list[int]
    diffusion_step_embed_dim: int
    kernel_size: int
    n_groups: int


@dataclass(kw_only=True)
class DPTConfig(DiffusionConfig):
    n_layer: int
    n_head: int
    n_emb: int
    p_drop_emb: float
    p_drop_attn: float


class DiffusionPolicy(Policy):
    """The shared diffusion policy; subclasses build the noise network."""

    def __init__(self, config: DiffusionConfig, obs_dim, action_dim, obs_normalizer, action_normalizer) -> None:
        super().__init__(config, obs_dim, action_dim, obs_normalizer, action_normalizer)
        from diffusers import DDPMScheduler

        if config.inference not in ("ddpm", "ddim"):
            raise ValueError(f"inference must be ddpm or ddim, got {config.inference!r}")
        self.noise_scheduler = DDPMScheduler(
            num_train_timesteps=config.num_train_timesteps, beta_schedule=config.beta_schedule,
            clip_sample=config.clip_sample, prediction_type=config.prediction_type,
        )
        self.net = self.build_net()

    def build_net(self) -> nn.Module:
        raise NotImplementedError

    def condition(self, obs: torch.Tensor) -> torch.Tensor:
        return self.inputs(obs)

    def set_inference(self, mode: str, steps: int | None = None) -> None:
        """Chooses how `sample` denoises: `ddpm` (all training steps) or `ddim` with `steps` steps."""
        if mode not in ("ddpm", "ddim"):
            raise ValueError(f"inference must be ddpm or ddim, got {mode!r}")
        self.config.inference = mode
        self.config.inference_steps = steps or (self.config.num_train_timesteps if mode == "ddpm" else 10)

    def _inference_scheduler(self):
        from diffusers import DDIMScheduler

        c = self.config
        if c.inference == "ddpm":
            scheduler, steps = self.noise_scheduler, c.num_train_timesteps
        else:
            scheduler, steps = DDIMScheduler.from_config(self.noise_scheduler.config), c.inference_steps
        scheduler.set_timesteps(steps)
        return scheduler

    def compute_loss(self, obs, actions):
        noise = torch.randn_like(actions)
        t = torch.randint(0, self.config.num_train_timesteps, (len(actions),), device=actions.device)
        noisy = self.noise_scheduler.add_noise(actions, noise, t)
        pred = self.net(noisy, t, self.condition(obs))
        target = noise if self.config.prediction_type == "epsilon" else actions
        loss = nn.functional.mse_loss(pred, target)
        return loss, {"mse": float(loss.detach())}

    def denoiser(self, obs: torch.Tensor):
        """Returns f(x, t) = the noise network's prediction for these observations."""
        cond = self.condition(obs)
        return lambda x, t: self.net(x, t, cond)

    def sample(self, obs, generator=None):
        scheduler = self._inference_scheduler()
        denoise = self.denoiser(obs)
        x = torch.randn((len(obs), self.config.horizon, self.action_dim), generator=generator, device=obs.device)
        for t in scheduler.timesteps:
            out = denoise(x, t.expand(len(obs)).to(obs.device))
            x = scheduler.step(out, t, x, generator=generator).prev_sample
        return x


class DPU(DiffusionPolicy):
    name = "dp-u"

    def build_net(self):
        c = self.config
        return ConditionalUnet1D(self.action_dim, self.input_dim * c.n_obs_steps, c.diffusion_step_embed_dim,
                                 c.down_dims, c.kernel_size, c.n_groups)

    def condition(self, obs):
        return self.inputs(obs).flatten(1)  # global condition: the stacked observations

    def denoiser(self, obs):
        if self.training:
            return super().denoiser(obs)
        cache = self.net.observation_cache(self.condition(obs))  # the observation's FiLM part, once per chunk
        return lambda x, t: self.net(x, t, cache=cache)


class DPT(DiffusionPolicy):
    name = "dp-t"

    def build_net(self):
        c = self.config
        return TransformerForDiffusion(self.action_dim, self.input_dim, c.horizon, c.n_obs_steps, c.n_layer,
                                       c.n_head, c.n_emb, c.p_drop_emb, c.p_drop_attn)

    def parameter_groups(self):
        return self.net.parameter_groups(self.config.weight_decay)
