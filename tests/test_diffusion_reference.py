"""The diffusion policies' noise networks against the references they follow.

DP-U: our 1-D U-Net and lerobot 0.4.4's `DiffusionConditionalUnet1d` (Chi et al.'s U-Net, FiLM with
scale) with the same weights give the same noise prediction, on the training path and on the two
inference shortcuts (`conv_short`, the observation's FiLM part cached per chunk).

DP-T: Chi et al.'s `TransformerForDiffusion` (diffusion_policy, model/diffusion/
transformer_for_diffusion.py) with causal attention, the time step and observations as the
condition and no condition encoder layers — the configuration Diffusion Policy uses. Its token
layout (memory = [time token, one token per observation step] + learned positions, through an
MLP; the action tokens with learned positions into a pre-LN decoder), its two attention masks
(action t sees actions <= t, and condition tokens s with t >= s - 1), its initialisation and its
weight-decay groups are pinned here; the masks also behaviourally, by perturbing tokens.
"""

from __future__ import annotations

import pytest
import torch
from torch import nn

from policies.diffusion.transformer import TransformerForDiffusion
from policies.diffusion.unet1d import ConditionalUnet1D


def _lerobot_unet(action_dim, obs_dim, step_dim, down_dims, kernel, groups):
    from lerobot.configs.types import FeatureType, PolicyFeature
    from lerobot.policies.diffusion.configuration_diffusion import DiffusionConfig
    from lerobot.policies.diffusion.modeling_diffusion import DiffusionConditionalUnet1d

    config = DiffusionConfig(
        down_dims=tuple(down_dims), kernel_size=kernel, n_groups=groups, diffusion_step_embed_dim=step_dim,
        use_film_scale_modulation=True, horizon=8, n_obs_steps=1, n_action_steps=4,
        input_features={"observation.state": PolicyFeature(type=FeatureType.STATE, shape=(obs_dim,))},
        output_features={"action": PolicyFeature(type=FeatureType.ACTION, shape=(action_dim,))},
    )
    return DiffusionConditionalUnet1d(config, global_cond_dim=obs_dim)


def _to_lerobot(name: str) -> str:
    """Maps one of our U-Net's parameter names to lerobot's."""
    parts = name.split(".")
    top = {"step_encoder": "diffusion_step_encoder", "down": "down_modules", "mid": "mid_modules",
           "up": "up_modules", "final": "final_conv"}[parts[0]]
    rest = parts[1:]
    if parts[0] == "final" and rest[0] == "0":  # Conv1dBlock -> DiffusionConv1dBlock.block
        return ".".join([top, "0", "block", *rest[1:]])
    out, i = [top], 0
    while i < len(rest):
        key = rest[i]
        if key in ("block1", "block2"):
            out += ["conv1" if key == "block1" else "conv2", "block"]
        elif key == "film":
            out.append("cond_encoder")
        elif key == "skip":
            out.append("residual_conv")
        else:
            out.append(key)
        i += 1
    return ".".join(out)


def test_dp_u_noise_network_equals_lerobots_unet_with_the_same_weights():
    torch.manual_seed(0)
    action_dim, obs_dim, step_dim, down, kernel, groups = 39, 20, 32, (32, 64, 128), 5, 8
    ours = ConditionalUnet1D(action_dim, obs_dim, step_dim, down, kernel, groups)
    theirs = _lerobot_unet(action_dim, obs_dim, step_dim, down, kernel, groups)
    mapped = {_to_lerobot(k): v for k, v in ours.state_dict().items()}
    assert set(mapped) == set(theirs.state_dict())  # every parameter has its counterpart
    theirs.load_state_dict(mapped, strict=True)
    with torch.no_grad():  # random weights everywhere, not just the initialisation's
        for p in ours.parameters():
            p.add_(torch.randn_like(p) * 0.05)
        theirs.load_state_dict({_to_lerobot(k): v for k, v in ours.state_dict().items()}, strict=True)
    x, t, cond = torch.randn(3, 4, action_dim), torch.tensor([0, 17, 99]), torch.randn(3, obs_dim)
    ours.train()
    reference = theirs(x, t, global_cond=cond)
    torch.testing.assert_close(ours(x, t, cond), reference, rtol=1e-5, atol=1e-5)
    ours.eval()
    theirs.eval()
    with torch.no_grad():
        reference = theirs(x, t, global_cond=cond)
        torch.testing.assert_close(ours(x, t, cond), reference, rtol=1e-5, atol=1e-5)  # conv_short
        cache = ours.observation_cache(cond)
        torch.testing.assert_close(ours(x, t, cache=cache), reference, rtol=1e-5, atol=1e-5)
    with torch.no_grad():  # and the comparison can fail: one changed weight shows
        next(ours.parameters()).add_(0.1)
        assert not torch.allclose(ours(x, t, cond), reference, atol=1e-3)


def _chi_masks(horizon: int, n_obs_steps: int) -> tuple[torch.Tensor, torch.Tensor]:
    """Chi et al.'s two additive masks for causal_attn=True, time and observations as condition."""
    mask = (torch.triu(torch.ones(horizon, horizon)) == 1).transpose(0, 1)
    mask = mask.float().masked_fill(mask == 0, float("-inf")).masked_fill(mask == 1, 0.0)
    t, s = torch.meshgrid(torch.arange(horizon), torch.arange(1 + n_obs_steps), indexing="ij")
    memory = t >= (s - 1)  # the time step is the first condition token
    memory = memory.float().masked_fill(memory == 0, float("-inf")).masked_fill(memory == 1, 0.0)
    return mask, memory


@pytest.mark.parametrize("horizon,n_obs_steps", [(4, 1), (6, 3), (16, 2)])
def test_dp_t_token_layout_and_masks_are_chis(horizon, n_obs_steps):
    net = TransformerForDiffusion(39, 20, horizon, n_obs_steps, n_layer=2, n_head=4, n_emb=32)
    mask, memory = _chi_masks(horizon, n_obs_steps)
    torch.testing.assert_close(net.mask, mask, rtol=0, atol=0)
    torch.testing.assert_close(net.memory_mask, memory, rtol=0, atol=0)
    assert net.pos_emb.shape == (1, horizon, 32) and net.cond_pos_emb.shape == (1, 1 + n_obs_steps, 32)
    assert isinstance(net.encoder, nn.Sequential) and [type(m) for m in net.encoder] == [nn.Linear, nn.Mish, nn.Linear]
    layer = net.decoder.layers[0]
    assert layer.norm_first and layer.linear1.out_features == 4 * 32 and layer.self_attn.batch_first
    assert len(net.decoder.layers) == 2 and net.head.out_features == 39


def test_dp_t_attention_follows_the_masks():
    """Changing a later action token, or an observation token a position may not see, leaves that
    position's output alone; changing one it may see changes it."""
    torch.manual_seed(0)
    horizon, n_obs = 6, 3
    net = TransformerForDiffusion(39, 20, horizon, n_obs, n_layer=2, n_head=4, n_emb=32, p_drop_attn=0.0).eval()
    x, t, cond = torch.randn(1, horizon, 39), torch.tensor([5]), torch.randn(1, n_obs, 20)
    with torch.no_grad():
        base = net(x, t, cond)
        later = x.clone()
        later[:, 3:] += 1.0
        out = net(later, t, cond)
        torch.testing.assert_close(out[:, :3], base[:, :3])  # actions 0-2 do not see actions 3+
        assert not torch.allclose(out[:, 3:], base[:, 3:])
        for s in range(n_obs):  # observation s is condition token s + 1: seen by actions t >= s
            changed = cond.clone()
            changed[:, s] += 1.0
            out = net(x, t, changed)
            if s > 0:
                torch.testing.assert_close(out[:, : s], base[:, : s])
            assert not torch.allclose(out[:, s:], base[:, s:])


def test_dp_t_initialisation_and_weight_decay_groups_are_chis():
    net = TransformerForDiffusion(39, 20, 4, 1, n_layer=2, n_head=4, n_emb=32)
    for module in net.modules():
        if isinstance(module, nn.Linear) and module.bias is not None:
            assert torch.count_nonzero(module.bias) == 0
        if isinstance(module, nn.LayerNorm):
            assert torch.all(module.weight == 1) and torch.count_nonzero(module.bias) == 0
    assert 0.015 < net.input_emb.weight.std() < 0.025 and 0.01 < net.pos_emb.std() < 0.03
    # Chi's get_optim_groups: decay the weights of Linear and MultiheadAttention modules, nothing else
    decay = set()
    for module_name, module in net.named_modules():
        for name, _ in module.named_parameters():
            full = f"{module_name}.{name}" if module_name else name
            if name.endswith("weight") and isinstance(module, (nn.Linear, nn.MultiheadAttention)):
                decay.add(full)
    params = dict(net.named_parameters())
    groups = net.parameter_groups(1e-4)
    ours = {n for n, p in params.items() if any(p is q for q in groups[0]["params"])}
    assert ours == decay and groups[0]["weight_decay"] == 1e-4 and groups[1]["weight_decay"] == 0.0
    assert {"pos_emb", "cond_pos_emb"} <= set(params) - ours
    assert sum(len(g["params"]) for g in groups) == len(params)
