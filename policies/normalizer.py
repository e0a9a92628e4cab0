"""The one normalizer every policy shares: per-dimension min–max to [-1, 1] (Diffusion Policy's "limits")."""

from __future__ import annotations

import torch
from torch import nn


class Normalizer(nn.Module):
    """Maps each dimension of a feature from [min, max] to [-1, 1]; constant dimensions to 0."""

    def __init__(self, low: torch.Tensor, high: torch.Tensor, eps: float = 1e-4) -> None:
        super().__init__()
        low, high = torch.as_tensor(low, dtype=torch.float32), torch.as_tensor(high, dtype=torch.float32)
        span = high - low
        constant = span < eps
        scale = torch.where(constant, torch.ones_like(span), 2.0 / span.clamp_min(eps))
        offset = torch.where(constant, -low, -1.0 - scale * low)
        self.register_buffer("low", low)
        self.register_buffer("high", high)
        self.register_buffer("scale", scale)
        self.register_buffer("offset", offset)

    @classmethod
    def fit(cls, data: torch.Tensor) -> "Normalizer":
        """Returns the normalizer of `data` (N, D)."""
        return cls(data.min(dim=0).values, data.max(dim=0).values)

    def forward(self, x: torch.Tensor) -> torch.Tensor:
        return x * self.scale + self.offset

    def unnormalize(self, y: torch.Tensor) -> torch.Tensor:
        return (y - self.offset) / self.scale

    def to_json(self) -> dict[str, list[float]]:
        return {"min": self.low.tolist(), "max": self.high.tolist()}

    @classmethod
    def from_json(cls, data: dict[str, list[float]]) -> "Normalizer":
        return cls(torch.tensor(data["min"]), torch.tensor(data["max"]))
