"""DroQ: SAC with a small dropout + LayerNorm Q ensemble, learnable temperature."""

from __future__ import annotations

import copy
import os
import shutil
import warnings
from dataclasses import asdict, dataclass
from pathlib import Path

import numpy as np
import torch
from torch.nn import functional as F

from rp1m_bench import precision
from rp1m_bench.checkpoint import load_optimizer, optimizer_tensors, state_tensors
from rp1m_bench.config import configs_dir, load_locked, locked
from rp1m_bench.experts.droq.networks import GaussianActor, QEnsemble


@dataclass(kw_only=True)
class DroQConfig:
    """Hyperparameters, all from configs/droq.yaml (RP1M's values); unknown or missing keys are errors."""

    hidden_dims: list[int]
    activation: str
    critic_dropout: float
    critic_layer_norm: bool
    num_critics: int
    discount: float
    actor_lr: float
    critic_lr: float
    temperature_lr: float
    init_temperature: float
    target_entropy_scale: float
    batch_size: int
    buffer_size: int
    warmup_steps: int
    update_interval: int
    tau: float
    precision: str  # "bf16" matmuls (autocast) where the CPU has AMX, else "fp32"
    compile: bool  # torch.compile the losses (Inductor; eager where it cannot compile)

    def __post_init__(self) -> None:
        if self.activation != "gelu":
            raise ValueError("only activation: gelu is implemented")
        precision.resolve(self.precision)  # rejects unknown values

    @classmethod
    def load(cls, path: Path | None = None, overrides: dict | None = None) -> "DroQConfig":
        """Returns the config in `path` (default configs/droq.yaml) with `overrides` applied."""
        return load_locked(cls, Path(path or configs_dir() / "droq.yaml"), "DroQ config", overrides)

    @classmethod
    def from_dict(cls, data: dict) -> "DroQConfig":
        """Returns the config a checkpoint saved (`to_json`)."""
        return locked(cls, data, "DroQ config")

    def to_json(self) -> dict:
        return asdict(self)


class DroQ:
    """Actor, critic ensemble, target critic, temperature and their optimisers."""

    def __init__(self, obs_dim: int, act_dim: int, config: DroQConfig, seed: int = 0) -> None:
        torch.manual_seed(seed)
        c = self.config = config
        self.actor = GaussianActor(obs_dim, act_dim, c.hidden_dims)
        self.critic = QEnsemble(obs_dim, act_dim, c.hidden_dims, c.num_critics, c.critic_dropout, c.critic_layer_norm)
        self.target_critic = copy.deepcopy(self.critic).requires_grad_(False)
        self.log_alpha = torch.tensor(float(np.log(c.init_temperature)), requires_grad=True)
        self.target_entropy = -c.target_entropy_scale * act_dim
        # fused Adam: one kernel per step instead of a dozen small ops per parameter
        self.actor_opt = torch.optim.Adam(self.actor.parameters(), lr=c.actor_lr, fused=True)
        self.critic_opt = torch.optim.Adam(self.critic.parameters(), lr=c.critic_lr, fused=True)
        self.alpha_opt = torch.optim.Adam([self.log_alpha], lr=c.temperature_lr)
        self._critic_params = list(self.critic.parameters())
        self._target_params = list(self.target_critic.parameters())
        self.precision = precision.resolve(c.precision)
        self._eager = False
        self._critic_loss = self._compiled(self._critic_loss_fn)
        self._actor_loss = self._compiled(self._actor_loss_fn)

    @torch.no_grad()
    def act(self, obs: np.ndarray, deterministic: bool = False) -> np.ndarray:
        """Returns an action in [-1, 1]^A for one observation."""
        action, _ = self.actor(torch.as_tensor(obs, dtype=torch.float32).unsqueeze(0), deterministic)
        return action[0].numpy()

    def update(self, obs, act, rew, next_obs, discount) -> dict[str, float]:
        """One gradient step of critic, actor and temperature on a batch of tensors.

        The random draws (dropout masks, the actor's noise) are made here, eagerly, and passed to
        the loss functions, which are compiled (`config.compile`) or not: both compute the same.
        """
        c = self.config
        alpha = self.log_alpha.exp().detach()
        batch, act_dim = act.shape
        dtype = torch.bfloat16 if self.precision == "bf16" else torch.float32
        target_masks, masks, actor_masks = (
            net.dropout_masks(batch, dtype) if net.training and net.dropout > 0 else None
            for net in (self.target_critic, self.critic, self.critic)
        )
        noise = torch.randn(2, batch, act_dim)
        if self.precision == "bf16":  # cast once: the matmuls of all four forward passes use it
            obs, next_obs = obs.to(torch.bfloat16), next_obs.to(torch.bfloat16)
        critic_loss = self._critic_loss(obs, act, rew, next_obs, discount, alpha, noise[0], target_masks, masks)
        self.critic_opt.zero_grad(set_to_none=True)
        critic_loss.backward()
        self.critic_opt.step()

        self.critic.requires_grad_(False)
        actor_loss, logp = self._actor_loss(obs, alpha, noise[1], actor_masks)
        self.critic.requires_grad_(True)
        self.actor_opt.zero_grad(set_to_none=True)
        actor_loss.backward()
        self.actor_opt.step()

        alpha_loss = -(self.log_alpha * (logp + self.target_entropy)).mean()
        self.alpha_opt.zero_grad(set_to_none=True)
        alpha_loss.backward()
        self.alpha_opt.step()

        with torch.no_grad():
            torch._foreach_lerp_(self._target_params, self._critic_params, c.tau)
        return {
            "critic_loss": float(critic_loss.detach()),
            "actor_loss": float(actor_loss.detach()),
            "temperature": float(alpha),
            "entropy": float(-logp.mean()),
        }

    def _critic_loss_fn(self, obs, act, rew, next_obs, discount, alpha, noise, target_masks, masks):
        """The critics' TD loss (summed over members) against the target critic's soft value."""
        with precision.autocast(self.precision):  # networks return float32
            with torch.no_grad():
                next_act, next_logp = self.actor(next_obs, noise=noise)
                next_q = self.target_critic(next_obs, next_act, target_masks).min(dim=0).values
                target = rew + self.config.discount * discount * (next_q - alpha * next_logp)
            q = self.critic(obs, act, masks)
        return F.mse_loss(q, target.expand_as(q), reduction="none").mean(dim=1).sum()

    def _actor_loss_fn(self, obs, alpha, noise, masks):
        """The actor's loss against the (just updated) critics' mean, and its log-probabilities."""
        with precision.autocast(self.precision):
            new_act, logp = self.actor(obs, noise=noise)
            q_pi = self.critic(obs, new_act, masks).mean(dim=0)
        return (alpha * logp - q_pi).mean(), logp.detach()

    def _compiled(self, fn):
        """Returns `fn` under torch.compile when configured and possible, else `fn` itself.

        Compiling fuses the update's ~2,000 small ops (casts, dropout, LayerNorm, GELU) into a few
        kernels: ~25% less time per update on CPU (`benchmarks/droq_speed.py`). Inductor needs a C++
        compiler; without one, or if compiling fails, the update runs eagerly (with a warning).
        """
        if not self.config.compile:
            return fn
        if shutil.which(os.environ.get("CXX", "g++")) is None and shutil.which("c++") is None:
            warnings.warn("no C++ compiler found: DroQ updates run eagerly (slower); install g++ to compile them")
            return fn
        compiled = None

        def call(*args):
            nonlocal compiled
            if self._eager:
                return fn(*args)
            try:
                if compiled is None:  # Inductor bakes the thread count into its kernels, and its
                    # cache does not key on it: name it, or a 1-thread process loads 2-thread kernels
                    compiled = torch.compile(fn, dynamic=False, options={"cpp.threads": torch.get_num_threads()})
                return compiled(*args)
            except Exception as err:  # noqa: BLE001  (any compiler failure: run eagerly instead)
                warnings.warn(f"torch.compile failed ({type(err).__name__}: {str(err).splitlines()[0][:200]}); "
                              "DroQ updates run eagerly (slower)")
                self._eager = True
                return fn(*args)

        return call

    # -- state for safetensors checkpoints ----------------------------------------------------

    def tensors(self) -> dict[str, torch.Tensor]:
        """Returns every tensor needed to resume: networks, optimiser moments, temperature."""
        out = {}
        for name, module in self._modules().items():
            out.update({f"{name}.{k}": v for k, v in state_tensors(module).items()})
        out["log_alpha"] = self.log_alpha.detach().reshape(1).clone()
        for name, opt in self._optimizers().items():
            out.update(optimizer_tensors(opt, name)[0])
        return out

    def load_tensors(self, tensors: dict[str, torch.Tensor]) -> None:
        """Restores what `tensors` returned."""
        for prefix, module in self._modules().items():
            module.load_state_dict({k[len(prefix) + 1 :]: v for k, v in tensors.items() if k.startswith(prefix + ".")})
        with torch.no_grad():
            self.log_alpha.copy_(tensors["log_alpha"][0])
        for name, opt in self._optimizers().items():
            load_optimizer(opt, tensors, name)

    def _modules(self) -> dict[str, torch.nn.Module]:
        return {"actor": self.actor, "critic": self.critic, "target_critic": self.target_critic}

    def _optimizers(self) -> dict[str, torch.optim.Optimizer]:
        return {"actor_opt": self.actor_opt, "critic_opt": self.critic_opt, "alpha_opt": self.alpha_opt}
