"""lerobot configs of RP1M's policies: one `PreTrainedConfig` per policy, registered by type name.

Defaults are the project's `configs/policies/<name>.yaml` values (tests/test_lerobot_plugin.py
checks that they agree). Field names follow lerobot's conventions for what lerobot itself consumes
(`optimizer_*`, `scheduler_*`) and the project's names for everything else. `project_config()`
turns a config into the project's own dataclass (`policies.REGISTRY[name][0]`), which also
validates the horizons.

What is not here: `batch_size` (lerobot-train's top-level `--batch_size`; the project trains with
1024, BeT with 512) and the training steps (`--steps`).

Normalization: the project's policies normalize inside themselves (`policies.normalizer.Normalizer`,
per-dimension min–max to [-1, 1], constant dimensions shifted rather than divided by ~0). The lerobot
policy builds those normalizers from the dataset stats' min/max and saves them with its weights, so
`normalization_mapping` is IDENTITY for every feature: lerobot's normalizer steps in the processors
pass data through unchanged (they are there so that lerobot-train's `--resume` / `--policy.path`
overrides, which address them by name, apply).
"""

from __future__ import annotations

import dataclasses
from dataclasses import dataclass, field
from typing import ClassVar

from lerobot.configs.policies import PreTrainedConfig
from lerobot.configs.types import FeatureType, NormalizationMode
from lerobot.optim.optimizers import AdamConfig, AdamWConfig
from lerobot.optim.schedulers import DiffuserSchedulerConfig
from lerobot.utils.constants import ACTION, OBS_ENV_STATE, OBS_STATE

# plugin field -> project PolicyConfig field, where the names differ
_RENAMED = {
    "optimizer_name": "optimizer",
    "optimizer_lr": "lr",
    "optimizer_betas": "betas",
    "optimizer_weight_decay": "weight_decay",
    "optimizer_grad_clip_norm": "grad_clip_norm",
    "scheduler_name": "lr_scheduler",
    "scheduler_warmup_steps": "lr_warmup_steps",
}
# project fields that lerobot-train owns instead
_NOT_IN_POLICY_CONFIG = {"batch_size"}


@dataclass
class Rp1mConfig(PreTrainedConfig):
    """What all four share: horizons, optimizer, LR schedule, EMA. Not registered itself."""

    project_policy: ClassVar[str] = ""  # the name in the project's `policies.REGISTRY`

    n_obs_steps: int = 1  # observations in, ending now
    horizon: int = 1  # actions predicted, starting at the first observation step
    n_action_steps: int = 1  # of those, executed before predicting again

    optimizer_name: str = "adam"  # adam | adamw
    optimizer_lr: float = 1e-4
    optimizer_betas: tuple[float, float] = (0.9, 0.999)
    optimizer_eps: float = 1e-8
    optimizer_weight_decay: float = 0.0
    optimizer_grad_clip_norm: float = 0.0  # 0: no clipping (the project's default)
    scheduler_name: str = "constant"  # any name diffusers.optimization.get_scheduler knows
    scheduler_warmup_steps: int = 0
    # > 0: keep an EMA of the weights (diffusers EMAModel's warmup schedule, Diffusion Policy's 0.75);
    # the EMA weights act (select_action / predict_action_chunk), the raw ones train.
    ema_power: float = 0.0

    def __post_init__(self) -> None:
        super().__post_init__()
        self.optimizer_betas = tuple(self.optimizer_betas)
        if self.optimizer_name not in ("adam", "adamw"):
            raise ValueError(f"optimizer_name must be adam or adamw, got {self.optimizer_name!r}")
        self.project_config()  # the project's checks (horizons, inference mode, ...) fail early

    # -- the project's config ---------------------------------------------------------------

    def project_config(self):
        """Returns the project's config dataclass for these values."""
        from policies import get_policy

        config_class, _ = get_policy(self.project_policy)
        ours = {f.name for f in dataclasses.fields(self)}
        values = {}
        for f in dataclasses.fields(config_class):
            if f.name in _NOT_IN_POLICY_CONFIG:
                continue
            if f.name in ours:
                values[f.name] = getattr(self, f.name)
        for mine, theirs in _RENAMED.items():
            values[theirs] = getattr(self, mine)
        for key, value in values.items():
            if isinstance(value, tuple) and key != "betas":
                values[key] = list(value)
        return config_class(**values)

    # -- what lerobot asks of a config ------------------------------------------------------

    @property
    def normalization_mapping(self) -> dict[str, NormalizationMode]:
        """IDENTITY everywhere: the policy normalizes inside itself (see the module docstring)."""
        return {
            FeatureType.STATE.value: NormalizationMode.IDENTITY,
            FeatureType.ENV.value: NormalizationMode.IDENTITY,
            FeatureType.ACTION.value: NormalizationMode.IDENTITY,
        }

    def _horizons(self):
        from rp1m_bench.dataset.frames import Horizons  # the project's own windows

        return Horizons(self.n_obs_steps, self.horizon)

    @property
    def observation_delta_indices(self) -> list[int]:
        return self._horizons().obs_offsets().tolist()

    @property
    def action_delta_indices(self) -> list[int]:
        return self._horizons().action_offsets().tolist()

    @property
    def reward_delta_indices(self) -> None:
        return None

    def get_optimizer_preset(self) -> AdamConfig | AdamWConfig:
        kind = AdamWConfig if self.optimizer_name == "adamw" else AdamConfig
        return kind(
            lr=self.optimizer_lr,
            betas=self.optimizer_betas,
            eps=self.optimizer_eps,
            weight_decay=self.optimizer_weight_decay,
            grad_clip_norm=self.optimizer_grad_clip_norm,
        )

    def get_scheduler_preset(self) -> DiffuserSchedulerConfig:
        return DiffuserSchedulerConfig(name=self.scheduler_name, num_warmup_steps=self.scheduler_warmup_steps)

    def validate_features(self) -> None:
        inputs = self.input_features or {}
        outputs = self.output_features or {}
        expected = {OBS_STATE: FeatureType.STATE, OBS_ENV_STATE: FeatureType.ENV}
        for key, kind in expected.items():
            if key not in inputs or inputs[key].type is not kind:
                raise ValueError(
                    f"{self.type} needs input feature {key!r} ({kind.value}); got {sorted(inputs)}"
                )
        extra = sorted(set(inputs) - set(expected))
        if extra:
            raise ValueError(
                f"{self.type} reads only {sorted(expected)} (concatenated, in that order); "
                f"the dataset also has inputs {extra}, which it would ignore"
            )
        if ACTION not in outputs:
            raise ValueError(f"{self.type} needs output feature {ACTION!r}; got {sorted(outputs)}")


@PreTrainedConfig.register_subclass("rp1m_bc_mlp")
@dataclass
class Rp1mBcMlpConfig(Rp1mConfig):
    """BC-MLP (RP1M, CoRL 2024): 3×512 MLP with LayerNorm and ELU, MSE on actions."""

    project_policy: ClassVar[str] = "bc-mlp"

    hidden_dims: list[int] = field(default_factory=lambda: [512, 512, 512])


@PreTrainedConfig.register_subclass("rp1m_bet")
@dataclass
class Rp1mBetConfig(Rp1mConfig):
    """BeT (Shafiullah et al. 2022): k-means action bins + a minGPT over the observation window.

    The bins are fitted (k-means on the dataset's normalized actions, read from the dataset's
    parquet files) when the policy is built from a dataset for fresh training.
    """

    project_policy: ClassVar[str] = "bet"

    n_obs_steps: int = 5
    horizon: int = 5
    n_action_steps: int = 1
    n_bins: int = 64
    n_layer: int = 8
    n_head: int = 8
    n_embd: int = 120
    dropout: float = 0.1
    focal_gamma: float = 2.0
    offset_loss_scale: float = 1.0
    kmeans_samples: int = 100_000
    kmeans_iters: int = 50
    kmeans_seed: int = 0  # the k-means subsample and initialisation
    temperature: float = 1.0

    optimizer_name: str = "adamw"
    optimizer_lr: float = 1e-4
    optimizer_betas: tuple[float, float] = (0.9, 0.95)
    optimizer_weight_decay: float = 0.1


@dataclass
class _Rp1mDiffusionConfig(Rp1mConfig):
    """Diffusion Policy (Chi et al. 2023): what DP-U and DP-T share."""

    n_obs_steps: int = 1
    horizon: int = 4
    n_action_steps: int = 4
    num_train_timesteps: int = 100
    beta_schedule: str = "squaredcos_cap_v2"
    prediction_type: str = "epsilon"
    clip_sample: bool = True
    inference: str = "ddpm"  # ddpm: all training steps; ddim: `inference_steps` of them (the fast mode)
    inference_steps: int = 100
    ema_power: float = 0.75

    optimizer_name: str = "adamw"
    scheduler_name: str = "cosine"


@PreTrainedConfig.register_subclass("rp1m_dp_u")
@dataclass
class Rp1mDpUConfig(_Rp1mDiffusionConfig):
    """DP-U: Diffusion Policy with a 1-D conditional U-Net noise network."""

    project_policy: ClassVar[str] = "dp-u"

    down_dims: list[int] = field(default_factory=lambda: [256, 512, 1024])
    diffusion_step_embed_dim: int = 256
    kernel_size: int = 5
    n_groups: int = 8

    optimizer_lr: float = 1e-4
    optimizer_betas: tuple[float, float] = (0.95, 0.999)
    optimizer_weight_decay: float = 1e-6
    scheduler_warmup_steps: int = 500


@PreTrainedConfig.register_subclass("rp1m_dp_t")
@dataclass
class Rp1mDpTConfig(_Rp1mDiffusionConfig):
    """DP-T: Diffusion Policy with a transformer noise network."""

    project_policy: ClassVar[str] = "dp-t"

    n_layer: int = 8
    n_head: int = 4
    n_emb: int = 156
    p_drop_emb: float = 0.0
    p_drop_attn: float = 0.3

    optimizer_lr: float = 1e-3
    optimizer_betas: tuple[float, float] = (0.9, 0.95)
    optimizer_weight_decay: float = 1e-4
    scheduler_warmup_steps: int = 1000
