"""Pre/post-processors of the rp1m policies: lerobot's standard rename / batch / device steps.

Normalization happens inside the policies (the project's min–max normalizers, saved with the
weights), so the pipelines carry lerobot's `NormalizerProcessorStep` / `UnnormalizerProcessorStep`
with the configs' all-IDENTITY `normalization_mapping`: they pass data through unchanged, and exist
because lerobot-train's `--resume` and `--policy.path` runs override steps named
`normalizer_processor` / `unnormalizer_processor` and fail on pipelines without them.

lerobot's factory finds `make_<policy type>_pre_post_processors` here by naming convention.
"""

from __future__ import annotations

from typing import Any

import torch
from lerobot.processor import (
    AddBatchDimensionProcessorStep,
    DeviceProcessorStep,
    NormalizerProcessorStep,
    PolicyAction,
    PolicyProcessorPipeline,
    RenameObservationsProcessorStep,
    UnnormalizerProcessorStep,
)
from lerobot.processor.converters import policy_action_to_transition, transition_to_policy_action
from lerobot.utils.constants import POLICY_POSTPROCESSOR_DEFAULT_NAME, POLICY_PREPROCESSOR_DEFAULT_NAME

from lerobot_policy_rp1m.configuration_rp1m import Rp1mConfig


def make_rp1m_pre_post_processors(
    config: Rp1mConfig,
    dataset_stats: dict[str, dict[str, torch.Tensor]] | None = None,
) -> tuple[
    PolicyProcessorPipeline[dict[str, Any], dict[str, Any]],
    PolicyProcessorPipeline[PolicyAction, PolicyAction],
]:
    """Returns (preprocessor, postprocessor); `dataset_stats` are not used (the policy normalizes)."""
    identity = config.normalization_mapping
    input_steps = [
        RenameObservationsProcessorStep(rename_map={}),
        AddBatchDimensionProcessorStep(),
        DeviceProcessorStep(device=config.device),
        NormalizerProcessorStep(features={**config.input_features, **config.output_features}, norm_map=identity),
    ]
    output_steps = [
        UnnormalizerProcessorStep(features=config.output_features, norm_map=identity),
        DeviceProcessorStep(device="cpu"),
    ]
    return (
        PolicyProcessorPipeline[dict[str, Any], dict[str, Any]](
            steps=input_steps,
            name=POLICY_PREPROCESSOR_DEFAULT_NAME,
        ),
        PolicyProcessorPipeline[PolicyAction, PolicyAction](
            steps=output_steps,
            name=POLICY_POSTPROCESSOR_DEFAULT_NAME,
            to_transition=policy_action_to_transition,
            to_output=transition_to_policy_action,
        ),
    )


def make_rp1m_bc_mlp_pre_post_processors(config, dataset_stats=None):
    return make_rp1m_pre_post_processors(config, dataset_stats=dataset_stats)


def make_rp1m_bet_pre_post_processors(config, dataset_stats=None):
    return make_rp1m_pre_post_processors(config, dataset_stats=dataset_stats)


def make_rp1m_dp_u_pre_post_processors(config, dataset_stats=None):
    return make_rp1m_pre_post_processors(config, dataset_stats=dataset_stats)


def make_rp1m_dp_t_pre_post_processors(config, dataset_stats=None):
    return make_rp1m_pre_post_processors(config, dataset_stats=dataset_stats)
