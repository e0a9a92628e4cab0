"""BeT (Shafiullah et al. 2022): k-means action bins + a minGPT over the observation window.

The GPT reads the last `n_obs_steps` observations (causal attention) and, for each, predicts a
distribution over the 64 bins (focal loss) and a per-bin offset from the bin's centre (mean-squared
error on the true bin's offset). Acting samples a bin for the newest step and adds its offset.
"""

from __future__ import annotations

from dataclasses import dataclass

import torch
from torch import nn

from policies.base import Policy
from policies.config import PolicyConfig


@dataclass(kw_only=True)
class BeTConfig(PolicyConfig):
    n_bins: int
    n_layer: int
    n_head: int
    n_embd: int
    dropout: float
    focal_gamma: float
    offset_loss_scale: float
    kmeans_samples: int  # k-means runs on a subsample: all N×K distances do not fit
    kmeans_iters: int
    temperature: float


def focal_loss(logits: torch.Tensor, target: torch.Tensor, gamma: float) -> torch.Tensor:
    """Returns the mean focal loss (Lin et al. 2017) of class logits (N, K) against targets (N,)."""
    logp = torch.log_softmax(logits, dim=-1).gather(-1, target[:, None])[:, 0]
    return (-((1 - logp.exp()) ** gamma) * logp).mean()


class BeT(Policy):
    name = "bet"

    def __init__(self, config: BeTConfig, obs_dim, action_dim, obs_normalizer, action_normalizer) -> None:
        super().__init__(config, obs_dim, action_dim, obs_normalizer, action_normalizer)
        if config.horizon != config.n_obs_steps or config.n_action_steps != 1:
            raise ValueError("BeT predicts one action per observation step: horizon = n_obs_steps, n_action_steps = 1")
        c = config
        self.register_buffer("centers", torch.zeros(c.n_bins, action_dim))
        self.register_buffer("fitted", torch.zeros((), dtype=torch.bool))
        self.embed = nn.Linear(self.input_dim, c.n_embd)
        self.pos = nn.Parameter(torch.zeros(1, c.n_obs_steps, c.n_embd))
        self.drop = nn.Dropout(c.dropout)
        layer = nn.TransformerEncoderLayer(
            c.n_embd, c.n_head, 4 * c.n_embd, c.dropout, activation="gelu", batch_first=True, norm_first=True,
        )
        self.gpt = nn.TransformerEncoder(layer, c.n_layer, enable_nested_tensor=False)
        self.ln = nn.LayerNorm(c.n_embd)
        self.head = nn.Linear(c.n_embd, c.n_bins * (1 + action_dim))
        self.register_buffer("mask", nn.Transformer.generate_square_subsequent_mask(c.n_obs_steps), persistent=False)
        self.apply(self._init)

    @staticmethod
    def _init(module) -> None:  # minGPT's initialisation
        if isinstance(module, nn.Linear):
            nn.init.normal_(module.weight, 0.0, 0.02)
            if module.bias is not None:
                nn.init.zeros_(module.bias)

    def fit_data(self, actions: torch.Tensor, generator: torch.Generator) -> dict:
        from scipy.cluster.vq import kmeans2

        c = self.config
        n = min(len(actions), c.kmeans_samples)
        pick = torch.randperm(len(actions), generator=generator)[:n]
        data = actions[pick].double().numpy()
        seed = int(torch.randint(0, 2**31 - 1, (1,), generator=generator))
        centers, _ = kmeans2(data, c.n_bins, iter=c.kmeans_iters, minit="++", seed=seed)
        self.centers.copy_(torch.as_tensor(centers, dtype=torch.float32))
        self.fitted.fill_(True)
        return {"kmeans_samples": n}

    def _forward(self, obs: torch.Tensor) -> tuple[torch.Tensor, torch.Tensor]:
        t = obs.shape[1]
        x = self.drop(self.embed(self.inputs(obs)) + self.pos[:, :t])
        x = self.ln(self.gpt(x, mask=self.mask[:t, :t], is_causal=True))
        out = self.head(x)
        k = self.config.n_bins
        return out[..., :k], out[..., k:].unflatten(-1, (k, self.action_dim))

    def compute_loss(self, obs, actions):
        if not bool(self.fitted):
            raise RuntimeError("BeT's bins are not fitted: call fit_data on the training actions first")
        logits, offsets = self._forward(obs)
        flat = actions.reshape(-1, self.action_dim)
        target = torch.cdist(flat, self.centers).argmin(dim=-1)
        cls = focal_loss(logits.reshape(-1, self.config.n_bins), target, self.config.focal_gamma)
        chosen = offsets.reshape(-1, self.config.n_bins, self.action_dim)[torch.arange(len(flat)), target]
        offset = nn.functional.mse_loss(chosen, flat - self.centers[target])
        loss = cls + self.config.offset_loss_scale * offset
        return loss, {"focal": float(cls.detach()), "offset_mse": float(offset.detach())}

    def sample(self, obs, generator=None):
        logits, offsets = self._forward(obs)
        probs = torch.softmax(logits / self.config.temperature, dim=-1)
        b, t, k = probs.shape
        bins = torch.multinomial(probs.reshape(-1, k), 1, generator=generator)[:, 0]
        chosen = offsets.reshape(-1, k, self.action_dim)[torch.arange(b * t), bins]
        return (self.centers[bins] + chosen).view(b, t, self.action_dim)
