"""Policy configs: typed dataclasses filled from `configs/policies/<name>.yaml`, keys locked."""

from __future__ import annotations

import dataclasses
from dataclasses import dataclass
from pathlib import Path
from typing import Any


@dataclass
class PolicyConfig:
    """What every policy has: its horizons and its optimiser."""

    n_obs_steps: int = 1  # observations in, ending now
    horizon: int = 1  # actions predicted, starting at the first observation step
    n_action_steps: int = 1  # of those, executed before predicting again
    batch_size: int = 1024
    optimizer: str = "adam"  # adam | adamw
    lr: float = 1e-4
    weight_decay: float = 0.0
    betas: tuple[float, float] = (0.9, 0.999)
    grad_clip_norm: float = 0.0  # 0: no clipping
    lr_warmup_steps: int = 0
    lr_scheduler: str = "constant"  # any name diffusers.optimization.get_scheduler knows (cosine, ...)
    ema_power: float = 0.0  # > 0: keep an EMA of the weights for acting (Diffusion Policy's 0.75)

    def __post_init__(self) -> None:
        if self.optimizer not in ("adam", "adamw"):
            raise ValueError(f"optimizer must be adam or adamw, got {self.optimizer!r}")
        if not 1 <= self.n_action_steps <= self.horizon - self.n_obs_steps + 1:
            raise ValueError(
                f"n_action_steps={self.n_action_steps} must be between 1 and horizon - n_obs_steps + 1 "
                f"= {self.horizon - self.n_obs_steps + 1}"
            )
        self.betas = tuple(self.betas)

    def to_json(self) -> dict[str, Any]:
        return dataclasses.asdict(self)

    @classmethod
    def from_dict(cls, data: dict[str, Any], name: str = "") -> "PolicyConfig":
        """Returns the config from `data`; unknown keys and wrong types are errors that name them."""
        known = {f.name: f for f in dataclasses.fields(cls)}
        unknown = sorted(set(data) - set(known))
        if unknown:
            raise ValueError(f"unknown {name or cls.__name__} config keys {unknown}; known: {sorted(known)}")
        coerced = {}
        for key, value in data.items():
            kind = known[key].type
            try:
                if kind in ("int", "float") and isinstance(value, bool):
                    raise ValueError
                if kind == "int":
                    if isinstance(value, float) and not value.is_integer():
                        raise ValueError
                    value = int(value)
                elif kind == "float":
                    value = float(value)
                elif kind.startswith("tuple") or kind.startswith("list"):
                    value = list(value)
                elif kind == "str":
                    value = str(value)
                elif kind == "bool" and not isinstance(value, bool):
                    raise ValueError
            except (TypeError, ValueError):
                raise ValueError(f"{name or cls.__name__} config {key}: {value!r} is not a {kind}") from None
            coerced[key] = value
        return cls(**coerced)


def configs_dir() -> Path:
    from rp1m_bench.music.splits import configs_dir as root

    return root() / "policies"


def load_yaml(name: str) -> dict[str, Any]:
    """Returns the YAML hyperparameters of policy `name`."""
    import yaml

    path = configs_dir() / f"{name}.yaml"
    if not path.exists():
        raise ValueError(f"no config file {path} for policy {name!r}")
    return yaml.safe_load(path.read_text()) or {}
