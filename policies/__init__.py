"""Imitation-learning policies and their one registry: `bc-mlp`, `bet`, `dp-u`, `dp-t`.

Each name maps to (config dataclass, policy class); hyperparameters are in
`configs/policies/<name>.yaml`. `make_policy` builds one; `checkpoint.save_policy` /
`checkpoint.load_policy` write and read safetensors + JSON.
"""

from __future__ import annotations

from policies.base import Policy
from policies.bc_mlp import BCMLP, BCMLPConfig
from policies.bet import BeT, BeTConfig
from policies.config import PolicyConfig, load_yaml
from policies.diffusion.policy import DPT, DPU, DPTConfig, DPUConfig
from policies.normalizer import Normalizer

REGISTRY: dict[str, tuple[type[PolicyConfig], type[Policy]]] = {
    "bc-mlp": (BCMLPConfig, BCMLP),
    "bet": (BeTConfig, BeT),
    "dp-u": (DPUConfig, DPU),
    "dp-t": (DPTConfig, DPT),
}


class UnknownPolicy(ValueError):
    pass


def get_policy(name: str) -> tuple[type[PolicyConfig], type[Policy]]:
    """Returns (config class, policy class) registered under `name`."""
    if name not in REGISTRY:
        raise UnknownPolicy(f"unknown policy {name!r}; choose one of {sorted(REGISTRY)}")
    return REGISTRY[name]


def make_config(name: str, overrides: dict | None = None) -> PolicyConfig:
    """Returns policy `name`'s config from its YAML file, with `overrides` applied."""
    config_class, _ = get_policy(name)
    data = load_yaml(name)
    data.update(overrides or {})
    return config_class.from_dict(data, name)


def make_policy(name: str, config: PolicyConfig, obs_normalizer: Normalizer,
                action_normalizer: Normalizer) -> Policy:
    """Returns a new policy `name` for the normalizers' observation and action sizes."""
    _, policy_class = get_policy(name)
    return policy_class(config, obs_normalizer.low.numel(), action_normalizer.low.numel(),
                        obs_normalizer, action_normalizer)


__all__ = ["REGISTRY", "Normalizer", "Policy", "PolicyConfig", "UnknownPolicy", "get_policy", "make_config",
           "make_policy"]
