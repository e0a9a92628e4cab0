"""Chi et al.'s conditional 1-D U-Net: temporal convolutions over the action chunk, FiLM-conditioned
on the diffusion step and the observation."""

from __future__ import annotations

import math

import torch
from einops import rearrange
from torch import nn


class SinusoidalPosEmb(nn.Module):
    """Sinusoidal embedding of the diffusion step (B,) -> (B, dim)."""

    def __init__(self, dim: int) -> None:
        super().__init__()
        self.dim = dim

    def forward(self, x: torch.Tensor) -> torch.Tensor:
        half = self.dim // 2
        freq = torch.exp(torch.arange(half, device=x.device) * -(math.log(10000) / (half - 1)))
        angle = x.float()[:, None] * freq[None]
        return torch.cat([angle.sin(), angle.cos()], dim=-1)


def conv_short(conv: nn.Conv1d, x: torch.Tensor) -> torch.Tensor:
    """Returns conv(x) for a zero-padded "same" convolution; at inference, as one matrix product.

    Action chunks are short (4 steps, 1 at the U-Net's bottom), shorter than the kernel: the outer
    taps of a kernel-5 convolution over a length-1 input only ever meet padding. At inference the
    taps that can touch x are kept as a matrix (cached per input length and weight version) and the
    convolution is the same sum without its zero terms; CPU convolutions of batch 1 otherwise spend
    most of their time copying weights.
    """
    if torch.is_grad_enabled() or conv.training:
        return conv(x)
    k, p, length = conv.kernel_size[0], conv.padding[0], x.shape[-1]
    lo, hi = max(0, p - length + 1), min(k - 1, p + length - 1)
    key = (length, conv.weight._version, conv.weight.data_ptr())
    cache = conv.__dict__.setdefault("_rp1m_matrix", {})
    if key not in cache:
        cache.clear()
        cache[key] = conv.weight[:, :, lo:hi + 1].reshape(conv.out_channels, -1).t().contiguous()
    taps = hi - lo + 1
    padded = nn.functional.pad(x, (p - lo, p - lo))
    cols = padded.unfold(-1, taps, 1).transpose(1, 2).reshape(x.shape[0], length, -1)  # (B, L, C_in·taps)
    out = cols @ cache[key]
    if conv.bias is not None:
        out = out + conv.bias
    return out.transpose(1, 2)


class Conv1dBlock(nn.Sequential):
    """Conv1d → GroupNorm → Mish."""

    def __init__(self, c_in: int, c_out: int, kernel: int, groups: int = 8) -> None:
        super().__init__(nn.Conv1d(c_in, c_out, kernel, padding=kernel // 2), nn.GroupNorm(groups, c_out), nn.Mish())

    def forward(self, x: torch.Tensor) -> torch.Tensor:
        conv, norm, act = self
        return act(norm(conv_short(conv, x)))


class ConditionalResidualBlock1D(nn.Module):
    """Two conv blocks; the condition sets a per-channel scale and bias between them (FiLM)."""

    def __init__(self, c_in: int, c_out: int, cond_dim: int, kernel: int, groups: int) -> None:
        super().__init__()
        self.block1 = Conv1dBlock(c_in, c_out, kernel, groups)
        self.block2 = Conv1dBlock(c_out, c_out, kernel, groups)
        self.film = nn.Sequential(nn.Mish(), nn.Linear(cond_dim, 2 * c_out))
        self.skip = nn.Conv1d(c_in, c_out, 1) if c_in != c_out else nn.Identity()

    def forward(self, x: torch.Tensor, cond: torch.Tensor, film: torch.Tensor | None = None) -> torch.Tensor:
        scale, bias = rearrange(self.film(cond) if film is None else film, "b (two c) -> two b c 1", two=2)
        return self.block2(scale * self.block1(x) + bias) + self.skip(x)

    def split_film(self, step_dim: int, global_cond: torch.Tensor):
        """Returns f(step features) = this block's FiLM output, with the observation's part computed now.

        Mish acts elementwise, so Linear(Mish([s, o])) = W_s·Mish(s) + (W_o·Mish(o) + b): the
        observation part is the same at every denoising step of a chunk.
        """
        linear = self.film[1]
        fixed = nn.functional.linear(nn.functional.mish(global_cond), linear.weight[:, step_dim:], linear.bias)
        w_step = linear.weight[:, :step_dim]
        return lambda step: nn.functional.linear(nn.functional.mish(step), w_step) + fixed


class ConditionalUnet1D(nn.Module):
    """Noise network ε(a_k, k, o): (B, T, action_dim) → (B, T, action_dim)."""

    def __init__(self, action_dim: int, global_cond_dim: int, step_embed_dim: int = 256,
                 down_dims=(256, 512, 1024), kernel_size: int = 5, n_groups: int = 8) -> None:
        super().__init__()
        dims = [action_dim, *down_dims]
        cond_dim = step_embed_dim + global_cond_dim
        self.step_encoder = nn.Sequential(
            SinusoidalPosEmb(step_embed_dim), nn.Linear(step_embed_dim, 4 * step_embed_dim), nn.Mish(),
            nn.Linear(4 * step_embed_dim, step_embed_dim),
        )

        def res(a: int, b: int) -> ConditionalResidualBlock1D:
            return ConditionalResidualBlock1D(a, b, cond_dim, kernel_size, n_groups)

        pairs = list(zip(dims[:-1], dims[1:]))
        self.down = nn.ModuleList(
            nn.ModuleList([res(a, b), res(b, b), nn.Conv1d(b, b, 3, 2, 1) if i < len(pairs) - 1 else nn.Identity()])
            for i, (a, b) in enumerate(pairs)
        )
        self.mid = nn.ModuleList([res(dims[-1], dims[-1]), res(dims[-1], dims[-1])])
        self.up = nn.ModuleList(
            nn.ModuleList([res(2 * b, a), res(a, a), nn.ConvTranspose1d(a, a, 4, 2, 1) if i < len(pairs) - 1 else nn.Identity()])
            for i, (a, b) in enumerate(reversed(pairs[1:]))
        )
        self.final = nn.Sequential(Conv1dBlock(down_dims[0], down_dims[0], kernel_size, n_groups),
                                   nn.Conv1d(down_dims[0], action_dim, 1))

    def blocks(self) -> list[ConditionalResidualBlock1D]:
        return [m for m in self.modules() if isinstance(m, ConditionalResidualBlock1D)]

    def observation_cache(self, global_cond: torch.Tensor) -> dict:
        """Returns each block's FiLM with the observation's part precomputed, for a chunk's denoising loop."""
        step_dim = self.step_encoder[0].dim
        return {id(b): b.split_film(step_dim, global_cond) for b in self.blocks()}

    def forward(self, sample: torch.Tensor, timestep: torch.Tensor, global_cond: torch.Tensor | None = None,
                cache: dict | None = None) -> torch.Tensor:
        step = self.step_encoder(timestep)
        cond = torch.cat([step, global_cond], dim=-1) if cache is None else None

        def res(block, x):
            return block(x, cond) if cache is None else block(x, None, film=cache[id(block)](step))

        x = rearrange(sample, "b t a -> b a t")
        skips = []
        for res1, res2, downsample in self.down:
            x = res(res2, res(res1, x))
            skips.append(x)
            x = downsample(x)
        for block in self.mid:
            x = res(block, x)
        for res1, res2, upsample in self.up:
            x = torch.cat([x, skips.pop()], dim=1)
            x = upsample(res(res2, res(res1, x)))
        return rearrange(self.final(x), "b a t -> b t a")
