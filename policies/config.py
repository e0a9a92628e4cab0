"""Policy configs: typed dataclasses filled from `configs/policies/<name>.yaml`, keys locked."""

from __future__ import annotations

import dataclasses
from dataclasses import dataclass
from pathlib import Path
from typing import Any

from rp1m_bench.config import configs_dir, locked, read_yaml


@dataclass(kw_only=True)
class PolicyConfig:
    """What every policy has: its horizons and its optimiser. The values are in
    configs/policies/<name>.yaml (or a checkpoint's policy.json), never defaults here (but for
    `goal_window`, which checkpoints saved before it existed lack)."""

    n_obs_steps: int  # observations in, ending now
    horizon: int  # actions predicted, starting at the first observation step
    n_action_steps: int  # of those, executed before predicting again
    batch_size: int
    optimizer: str  # adam | adamw
    lr: float
    weight_decay: float
    betas: tuple[float, float]
    grad_clip_norm: float  # 0: no clipping
    lr_warmup_steps: int
    lr_scheduler: str  # any name diffusers.optimization.get_scheduler knows (cosine, ...)
    ema_power: float  # > 0: keep an EMA of the weights for acting (Diffusion Policy's 0.75)
    # keys either side of each hand in the hand-frame goal features appended to the observation
    # (`policies.hand_frame`; 0: none, the paper's); a default, unlike the other fields, so that
    # checkpoints saved before it existed still load
    goal_window: int = 0

    def __post_init__(self) -> None:
        if self.optimizer not in ("adam", "adamw"):
            raise ValueError(f"optimizer must be adam or adamw, got {self.optimizer!r}")
        if not 1 <= self.n_action_steps <= self.horizon - self.n_obs_steps + 1:
            raise ValueError(
                f"n_action_steps={self.n_action_steps} must be between 1 and horizon - n_obs_steps + 1 "
                f"= {self.horizon - self.n_obs_steps + 1}"
            )
        if self.goal_window < 0:
            raise ValueError(f"goal_window must be 0 (off) or the keys either side of each hand, got {self.goal_window}")
        self.betas = tuple(self.betas)

    def to_json(self) -> dict[str, Any]:
        return dataclasses.asdict(self)

    @classmethod
    def from_dict(cls, data: dict[str, Any], name: str = "") -> "PolicyConfig":
        """Returns the config from `data`; unknown keys and wrong types are errors that name them."""
        return locked(cls, data, f"{name or cls.__name__} config")


def config_path(name: str) -> Path:
    """Returns the YAML file of policy `name`'s hyperparameters."""
    return configs_dir() / "policies" / f"{name}.yaml"


def load_yaml(name: str) -> dict[str, Any]:
    """Returns the YAML hyperparameters of policy `name`."""
    path = config_path(name)
    if not path.exists():
        raise ValueError(f"no config file {path} for policy {name!r}")
    return read_yaml(path) or {}
