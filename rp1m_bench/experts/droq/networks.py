"""DroQ's networks: a tanh-Gaussian actor and a Q ensemble fused into batched matmuls."""

from __future__ import annotations

import math

import torch
from torch import nn
from torch.nn import functional as F

LOG_STD_MIN, LOG_STD_MAX = -5.0, 2.0


def sparse_dropout(x: torch.Tensor, p: float, training: bool = True, rescale: bool = True) -> torch.Tensor:
    """Dropout with exactly F.dropout's distribution, drawing ~p·n random numbers instead of n.

    Each element is dropped independently with probability p: hitting K ~ Poisson(−n·ln(1−p))
    uniformly drawn positions misses a given element with probability exp(ln(1−p)) = 1 − p,
    independently across elements (Poisson splitting). For DroQ's p = 0.01 the mask costs ~1% of
    the random numbers; CPU random generation was a sixth of an update. `rescale=False` skips the
    1/(1−p) scaling of the kept elements, for a LayerNorm right after (it undoes any scale).
    """
    if not training or p == 0.0:
        return x
    n = x.numel()
    hits = torch.randint(0, n, (int(torch.poisson(torch.tensor(-n * math.log1p(-p))).item()),))
    if not rescale:
        return x.reshape(-1).index_fill(0, hits, 0.0).view_as(x)
    keep = torch.full((n,), 1.0 / (1.0 - p), dtype=x.dtype)
    keep[hits] = 0.0
    return x * keep.view_as(x)


class EnsembleLinear(nn.Module):
    """`n` independent linear layers applied in one batched matmul: (n, B, in) -> (n, B, out)."""

    def __init__(self, n: int, fan_in: int, fan_out: int) -> None:
        super().__init__()
        bound = 1.0 / math.sqrt(fan_in)  # nn.Linear's default initialisation, per member
        self.weight = nn.Parameter(torch.empty(n, fan_in, fan_out).uniform_(-bound, bound))
        self.bias = nn.Parameter(torch.empty(n, 1, fan_out).uniform_(-bound, bound))

    def forward(self, x: torch.Tensor) -> torch.Tensor:
        return torch.baddbmm(self.bias, x, self.weight)


class EnsembleInput(nn.Module):
    """`n` linear layers of one shared input in a single GEMM: (B, in) -> (n, B, out).

    The weight is stored as (in, n·out), so the ensemble's first layer is one (B, in) × (in, n·out)
    matmul: no copy of the input per member, and one larger GEMM instead of a batch of small ones.
    """

    def __init__(self, n: int, fan_in: int, fan_out: int, bound: float) -> None:
        super().__init__()
        self.n, self.fan_out = n, fan_out
        self.weight = nn.Parameter(torch.empty(fan_in, n * fan_out).uniform_(-bound, bound))
        self.bias = nn.Parameter(torch.empty(n * fan_out).uniform_(-bound, bound))

    def forward(self, x: torch.Tensor) -> torch.Tensor:
        return torch.addmm(self.bias, x, self.weight).view(x.shape[0], self.n, self.fan_out).transpose(0, 1)


class QEnsemble(nn.Module):
    """Q(s, a) for every member: Linear → Dropout → LayerNorm → GELU per hidden layer (DroQ).

    The first layer keeps its observation and action columns apart (`layers[0]`, one GEMM for
    all members, and `action_in`: together one linear layer of [s, a]), so that the actor's loss,
    which differentiates Q only with respect to the action, does not also compute a gradient for
    the 1144 observation inputs.
    """

    def __init__(self, obs_dim: int, act_dim: int, hidden: list[int], n: int, dropout: float, layer_norm: bool) -> None:
        super().__init__()
        dims = [obs_dim, *hidden]
        bound = 1.0 / math.sqrt(obs_dim + act_dim)  # the initialisation of one layer over [s, a]
        self.layers = nn.ModuleList([EnsembleInput(n, obs_dim, hidden[0], bound)])
        self.layers.extend(EnsembleLinear(n, a, b) for a, b in zip(dims[1:-1], dims[2:]))
        self.action_in = nn.Parameter(torch.empty(n, act_dim, hidden[0]).uniform_(-bound, bound))
        self.norm_weight = nn.ParameterList(nn.Parameter(torch.ones(n, 1, h)) for h in hidden)
        self.norm_bias = nn.ParameterList(nn.Parameter(torch.zeros(n, 1, h)) for h in hidden)
        self.head = EnsembleLinear(n, dims[-1], 1)
        self.n, self.hidden, self.dropout, self.layer_norm = n, list(hidden), dropout, layer_norm

    def dropout_masks(self, batch: int, dtype: torch.dtype = torch.float32) -> list[torch.Tensor]:
        """Returns one forward pass's dropout masks, (n, batch, h) per hidden layer: 0 where an
        element is dropped, else 1 (or 1/(1−p) without a LayerNorm to undo the scale).

        Drawn outside the networks so that a compiled update multiplies them in its fused kernels,
        and with `sparse_dropout`'s ~p·n random numbers (compiled dropout draws all n, slowly on CPU).
        """
        sizes = [self.n * batch * h for h in self.hidden]
        flat = sparse_dropout(torch.ones(sum(sizes), dtype=dtype), self.dropout, rescale=not self.layer_norm)
        return [m.view(self.n, batch, h) for m, h in zip(flat.split(sizes), self.hidden)]

    def forward(self, obs: torch.Tensor, act: torch.Tensor, masks: list[torch.Tensor] | None = None) -> torch.Tensor:
        """Returns (n, B) Q-values; `masks` from `dropout_masks` (drawn here when training without)."""
        if masks is None and self.training and self.dropout > 0:
            masks = self.dropout_masks(obs.shape[0])
        x = obs
        for i, (layer, w, b) in enumerate(zip(self.layers, self.norm_weight, self.norm_bias)):
            x = layer(x)  # bfloat16 under autocast, and so stays until the head
            if i == 0:
                x = torch.baddbmm(x, act.unsqueeze(0).expand(self.n, -1, -1).to(x.dtype), self.action_in.to(x.dtype))
            if masks is not None:
                x = x * masks[i].to(x.dtype)
            if self.layer_norm:
                x = F.layer_norm(x, x.shape[-1:]) * w.to(x.dtype) + b.to(x.dtype)
            x = F.gelu(x)
        return self.head(x).float().squeeze(-1)


class GaussianActor(nn.Module):
    """A tanh-squashed Gaussian policy over actions in [-1, 1]."""

    def __init__(self, obs_dim: int, act_dim: int, hidden: list[int]) -> None:
        super().__init__()
        layers, fan_in = [], obs_dim
        for h in hidden:
            layers += [nn.Linear(fan_in, h), nn.GELU()]
            fan_in = h
        self.body = nn.Sequential(*layers)
        self.mean = nn.Linear(fan_in, act_dim)
        self.log_std = nn.Linear(fan_in, act_dim)

    def forward(
        self, obs: torch.Tensor, deterministic: bool = False, noise: torch.Tensor | None = None
    ) -> tuple[torch.Tensor, torch.Tensor]:
        """Returns (action in [-1, 1], its log-probability); `noise`: the standard normal draw
        (drawn here without), so that a compiled update samples exactly as the eager one."""
        h = self.body(obs)
        mean = self.mean(h).float()  # the distribution in float32, also under autocast
        if deterministic:
            return torch.tanh(mean), torch.zeros(mean.shape[:-1])
        log_std = self.log_std(h).float().clamp(LOG_STD_MIN, LOG_STD_MAX)
        std = log_std.exp()
        pre = mean + std * (torch.randn_like(mean) if noise is None else noise)
        action = torch.tanh(pre)
        log_prob = (-0.5 * ((pre - mean) / std) ** 2 - log_std - 0.5 * math.log(2 * math.pi)).sum(-1)
        # change of variables for tanh, in the numerically stable form
        log_prob = log_prob - (2 * (math.log(2) - pre - F.softplus(-2 * pre))).sum(-1)
        return action, log_prob
