"""Chi et al.'s transformer noise network: action tokens attend causally to each other and to the
diffusion-step and observation tokens (the condition), through a pre-LN transformer decoder."""

from __future__ import annotations

import torch
from torch import nn

from policies.diffusion.unet1d import SinusoidalPosEmb


class TransformerForDiffusion(nn.Module):
    """Noise network ε(a_k, k, o): (B, T, action_dim), (B,), (B, To, obs_dim) → (B, T, action_dim)."""

    def __init__(self, action_dim: int, obs_dim: int, horizon: int, n_obs_steps: int, n_layer: int = 8,
                 n_head: int = 4, n_emb: int = 156, p_drop_emb: float = 0.0, p_drop_attn: float = 0.3) -> None:
        super().__init__()
        self.input_emb = nn.Linear(action_dim, n_emb)
        self.pos_emb = nn.Parameter(torch.zeros(1, horizon, n_emb))
        self.time_emb = SinusoidalPosEmb(n_emb)
        self.cond_obs_emb = nn.Linear(obs_dim, n_emb)
        self.cond_pos_emb = nn.Parameter(torch.zeros(1, 1 + n_obs_steps, n_emb))
        self.drop = nn.Dropout(p_drop_emb)
        self.encoder = nn.Sequential(nn.Linear(n_emb, 4 * n_emb), nn.Mish(), nn.Linear(4 * n_emb, n_emb))
        layer = nn.TransformerDecoderLayer(n_emb, n_head, 4 * n_emb, p_drop_attn, activation="gelu",
                                           batch_first=True, norm_first=True)
        self.decoder = nn.TransformerDecoder(layer, n_layer)
        self.ln_f = nn.LayerNorm(n_emb)
        self.head = nn.Linear(n_emb, action_dim)
        # action t sees actions ≤ t, the step token and observations up to t (causal in time)
        self.register_buffer("mask", nn.Transformer.generate_square_subsequent_mask(horizon), persistent=False)
        t, s = torch.meshgrid(torch.arange(horizon), torch.arange(1 + n_obs_steps), indexing="ij")
        memory = torch.zeros(horizon, 1 + n_obs_steps).masked_fill(~(t >= s - 1), float("-inf"))
        self.register_buffer("memory_mask", memory, persistent=False)
        self.apply(self._init)
        nn.init.normal_(self.pos_emb, 0.0, 0.02)
        nn.init.normal_(self.cond_pos_emb, 0.0, 0.02)

    @staticmethod
    def _init(module) -> None:
        if isinstance(module, nn.Linear):
            nn.init.normal_(module.weight, 0.0, 0.02)
            if module.bias is not None:
                nn.init.zeros_(module.bias)
        elif isinstance(module, nn.MultiheadAttention):
            nn.init.normal_(module.in_proj_weight, 0.0, 0.02)
            nn.init.zeros_(module.in_proj_bias)

    def forward(self, sample: torch.Tensor, timestep: torch.Tensor, cond: torch.Tensor) -> torch.Tensor:
        time = self.time_emb(timestep)[:, None]
        memory = torch.cat([time, self.cond_obs_emb(cond)], dim=1)
        memory = self.encoder(self.drop(memory + self.cond_pos_emb[:, : memory.shape[1]]))
        t = sample.shape[1]
        x = self.drop(self.input_emb(sample) + self.pos_emb[:, :t])
        x = self.decoder(x, memory, tgt_mask=self.mask[:t, :t], memory_mask=self.memory_mask[:t])
        return self.head(self.ln_f(x))

    def parameter_groups(self, weight_decay: float) -> list[dict]:
        """Returns Chi's optimiser groups: decay on linear and attention weights only."""
        decay, no_decay = [], []
        for module_name, module in self.named_modules():
            for name, param in module.named_parameters(recurse=False):
                weighted = name.endswith("weight") and isinstance(module, (nn.Linear, nn.MultiheadAttention))
                weighted |= name == "in_proj_weight"
                (decay if weighted else no_decay).append(param)
        return [{"params": decay, "weight_decay": weight_decay}, {"params": no_decay, "weight_decay": 0.0}]
