"""lerobot configs of RP1M's policies: one `PreTrainedConfig` per policy, registered by type name.

The classes are generated from the project's registry (`policies.REGISTRY`), not declared here: for
each policy, every field of its config dataclass (less `batch_size`), with its value in
`configs/policies/<name>.yaml` as the default. Field names follow lerobot's conventions for what
lerobot itself consumes (`optimizer_*`, `scheduler_*`) and the project's names for everything else.
`project_config()` turns a config into the project's own dataclass, which also validates the
horizons. Type `rp1m_bc_mlp` is class `Rp1mBcMlpConfig` (lerobot finds `Rp1mBcMlpPolicy` in
`modeling_rp1m` by that name), and likewise for `bet`, `dp-u`, `dp-t`.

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

import copy
import dataclasses
import functools
import sys
import typing
from dataclasses import dataclass, field
from typing import ClassVar

from lerobot.configs.policies import PreTrainedConfig
from lerobot.configs.types import FeatureType, NormalizationMode
from lerobot.optim.optimizers import AdamConfig, AdamWConfig
from lerobot.optim.schedulers import DiffuserSchedulerConfig
from lerobot.utils.constants import ACTION, OBS_ENV_STATE, OBS_STATE

from policies import get_policy, make_config
from rp1m_bench.config import configs_dir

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


@functools.lru_cache(maxsize=None)
def _yaml_values(project_policy: str, folder: str):
    return make_config(project_policy)  # read once per configs folder: project_config() runs on every config made


def _yaml_value(project_policy: str, name: str):
    return getattr(_yaml_values(project_policy, str(configs_dir())), name)


@dataclass
class Rp1mConfig(PreTrainedConfig):
    """What all four share: the mapping to the project's config and what lerobot asks of a config.
    Not registered itself; the fields come from the project's config classes (`_generate`)."""

    project_policy: ClassVar[str] = ""  # the name in the project's `policies.REGISTRY`

    # lerobot's Adam/AdamW preset reads it; the project's optimisers use torch's default
    optimizer_eps: float = 1e-8

    def __post_init__(self) -> None:
        super().__post_init__()
        self.optimizer_betas = tuple(self.optimizer_betas)
        if self.optimizer_name not in ("adam", "adamw"):
            raise ValueError(f"optimizer_name must be adam or adamw, got {self.optimizer_name!r}")
        self.project_config()  # the project's checks (horizons, inference mode, ...) fail early

    # -- the project's config ---------------------------------------------------------------

    def project_config(self):
        """Returns the project's config dataclass for these values (batch_size, which lerobot-train
        owns, from the project's YAML)."""
        config_class, _ = get_policy(self.project_policy)
        ours = {f.name for f in dataclasses.fields(self)}
        values = {}
        for f in dataclasses.fields(config_class):
            if f.name in _NOT_IN_POLICY_CONFIG:
                values[f.name] = _yaml_value(self.project_policy, f.name)
            elif f.name in ours:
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


_PLUGIN_NAME = {project: plugin for plugin, project in _RENAMED.items()}


def _generate(project_policy: str) -> type[Rp1mConfig]:
    """Returns the registered lerobot config class of one project policy (see the module docstring)."""
    config_class, policy_class = get_policy(project_policy)
    values = make_config(project_policy)  # the YAML's values
    hints = typing.get_type_hints(config_class)
    fields = []
    for f in dataclasses.fields(config_class):
        if f.name in _NOT_IN_POLICY_CONFIG:
            continue
        value = getattr(values, f.name)
        default = (field(default_factory=lambda v=value: copy.deepcopy(v)) if isinstance(value, (list, dict))
                   else field(default=value))
        fields.append((_PLUGIN_NAME.get(f.name, f.name), hints[f.name], default))
    words = project_policy.replace("-", "_").split("_")
    name = "Rp1m" + "".join(w.capitalize() for w in words) + "Config"
    cls = dataclasses.make_dataclass(
        name, fields, bases=(Rp1mConfig,),
        namespace={"project_policy": project_policy, "__doc__": (policy_class.__doc__ or sys.modules[
            policy_class.__module__].__doc__ or "").strip().splitlines()[0], "__module__": __name__},
    )
    cls.__module__ = __name__
    return PreTrainedConfig.register_subclass("rp1m_" + "_".join(words))(cls)


Rp1mBcMlpConfig = _generate("bc-mlp")
Rp1mBetConfig = _generate("bet")
Rp1mDpUConfig = _generate("dp-u")
Rp1mDpTConfig = _generate("dp-t")
