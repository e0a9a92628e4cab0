"""The four policies: they learn a tiny dataset, round-trip through checkpoints, keep their horizons."""

import json

import pytest
import torch

from policies import REGISTRY, UnknownPolicy, make_config, make_policy
from policies.checkpoint import CheckpointError, load_policy, save_policy
from policies.normalizer import Normalizer

SMALL = {  # the paper's architectures, shrunk so that each test trains in seconds
    "bc-mlp": {"hidden_dims": [64, 64]},
    "bet": {"n_layer": 2, "n_head": 2, "n_embd": 32, "n_bins": 8, "dropout": 0.0, "n_obs_steps": 2, "horizon": 2},
    "dp-u": {"down_dims": [32, 64, 128], "diffusion_step_embed_dim": 32, "kernel_size": 3},
    "dp-t": {"n_layer": 2, "n_head": 2, "n_emb": 32, "p_drop_attn": 0.0},
}
OBS, ACT = 12, 5


def tiny_data(config, n=16, seed=0):
    """n windows whose actions are a fixed function of the observation (plus nothing random)."""
    g = torch.Generator().manual_seed(seed)
    obs = torch.rand(n, config.n_obs_steps, OBS, generator=g) * 2 - 1
    w = torch.randn(OBS, ACT * config.horizon, generator=g) / OBS**0.5
    actions = torch.tanh(obs[:, -1] @ w).view(n, config.horizon, ACT)
    return obs, actions


def build(name, **extra):
    config = make_config(name, {**SMALL[name], **extra})
    ones = torch.ones
    policy = make_policy(name, config, Normalizer(-ones(OBS), ones(OBS)), Normalizer(-ones(ACT), ones(ACT)))
    return policy, config


@pytest.mark.parametrize("name", sorted(REGISTRY))
def test_policy_overfits_a_tiny_dataset(name):
    torch.manual_seed(0)
    policy, config = build(name)
    obs, actions = tiny_data(config)
    policy.fit_data(actions.reshape(-1, ACT), torch.Generator().manual_seed(0))
    start = config.n_obs_steps - 1
    seen = actions[:, start:start + config.n_action_steps]

    def sample_error() -> float:
        policy.eval()
        chunk = policy.predict_action_chunk(obs, torch.Generator().manual_seed(1))
        policy.train()
        assert chunk.shape == (len(obs), config.n_action_steps, ACT)
        return float((chunk - seen).abs().mean())

    untrained = sample_error()
    opt = torch.optim.Adam(policy.parameters(), lr=3e-3)
    losses = []
    for _ in range(600 if name == "dp-t" else 300):
        loss, _ = policy.compute_loss(obs, actions)
        opt.zero_grad()
        loss.backward()
        opt.step()
        losses.append(float(loss.detach()))
    first, last = sum(losses[:10]) / 10, sum(losses[-20:]) / 20
    # diffusion's loss averages over noise levels, some of which stay hard: its floor is higher
    assert last < (0.4 if name.startswith("dp") else 0.25) * first, (first, last)
    error = sample_error()
    if name == "bc-mlp":  # it reproduces the actions it saw
        assert error < 0.02, error
    else:  # sampling (denoising, or bins + offsets) moves most of the way to the actions it saw
        assert error < 0.6 * untrained, (untrained, error)


@pytest.mark.parametrize("name", sorted(REGISTRY))
def test_save_load_reproduces_outputs(name, tmp_path):
    policy, config = build(name)
    obs, actions = tiny_data(config, n=4)
    policy.fit_data(actions.reshape(-1, ACT), torch.Generator().manual_seed(0))
    policy.eval()
    save_policy(tmp_path / "ckpt", policy, training_songs=["a#0"])
    loaded, meta = load_policy(tmp_path / "ckpt", expect=name)
    assert meta["training_songs"] == ["a#0"] and meta["policy"] == name
    a = policy.predict_action_chunk(obs, torch.Generator().manual_seed(3))
    b = loaded.predict_action_chunk(obs, torch.Generator().manual_seed(3))
    torch.testing.assert_close(a, b, rtol=0, atol=0)
    assert not list(tmp_path.rglob("*.pt")) and not list(tmp_path.rglob("*.pkl"))


def test_horizons_follow_diffusion_policy():
    for name in ("dp-u", "dp-t"):
        config = make_config(name)
        assert (config.n_obs_steps, config.horizon, config.n_action_steps) == (1, 4, 4)
    policy, config = build("dp-u")
    obs, _ = tiny_data(config, n=2)
    policy.eval()
    policy.set_inference("ddim", 5)
    assert policy.predict_action_chunk(obs).shape == (2, 4, ACT)  # all 4 predicted actions execute
    with pytest.raises(ValueError, match="n_action_steps"):
        make_config("dp-t", {"n_action_steps": 5})
    policy, config = build("bet")
    assert policy.predict_action_chunk(tiny_data(config, n=2)[0]).shape == (2, 1, ACT)


def test_full_size_networks_match_the_paper():
    ones = torch.ones
    sizes = {}
    for name in ("dp-t", "bet", "bc-mlp"):
        p = make_policy(name, make_config(name), Normalizer(-ones(1144), ones(1144)), Normalizer(-ones(39), ones(39)))
        sizes[name] = sum(x.numel() for x in p.parameters())
    assert 3.3e6 < sizes["dp-t"] < 3.8e6  # Chi's DP-T at 8 layers × 156
    assert sizes["bc-mlp"] == 1144 * 512 + 512 + 2 * (512 * 512 + 512) + 3 * 2 * 512 + 512 * 39 + 39


def test_bad_configs_and_names_fail_clearly():
    with pytest.raises(UnknownPolicy, match="choose one of"):
        make_config("dp-x")
    with pytest.raises(ValueError, match="unknown dp-u config keys \\['down_dim'\\]"):
        make_config("dp-u", {"down_dim": [1]})
    with pytest.raises(ValueError, match="lr: 'fast' is not a float"):
        make_config("bc-mlp", {"lr": "fast"})
    with pytest.raises(ValueError, match="inference must be ddpm or ddim"):
        build("dp-t", inference="euler")


def test_checkpoint_of_another_policy_or_pickle_is_refused(tmp_path):
    policy, _ = build("bc-mlp")
    save_policy(tmp_path / "bc", policy)
    with pytest.raises(CheckpointError, match="is a 'bc-mlp' policy, not 'dp-t'"):
        load_policy(tmp_path / "bc", expect="dp-t")
    (tmp_path / "pickled").mkdir()
    torch.save(policy.state_dict(), tmp_path / "pickled" / "model.pt")
    with pytest.raises(CheckpointError, match="pickle checkpoints are not loaded"):
        load_policy(tmp_path / "pickled")
    meta = json.loads((tmp_path / "bc" / "policy.json").read_text())
    meta["policy"] = "dp-u"
    (tmp_path / "bc" / "policy.json").write_text(json.dumps(meta))
    with pytest.raises((CheckpointError, ValueError)):
        load_policy(tmp_path / "bc")


def test_unet_inference_path_equals_the_training_path():
    """Acting computes the U-Net with short-input convolutions as matrices and the observation's FiLM
    part once per chunk; both are the same sums as the training path, up to float rounding."""
    from policies.diffusion.unet1d import ConditionalUnet1D

    torch.manual_seed(0)
    net = ConditionalUnet1D(5, 12, step_embed_dim=16, down_dims=(16, 32, 64), kernel_size=5, n_groups=8).eval()
    x, t, g = torch.randn(3, 4, 5), torch.tensor([3, 40, 99]), torch.randn(3, 12)
    with torch.enable_grad():
        reference = net(x, t, g).detach()
    with torch.no_grad():
        fast = net(x, t, g)
        cached = net(x, t, cache=net.observation_cache(g))
        net.down[0][0].block1[0].weight.add_(1.0)  # a changed weight invalidates the cached matrices
        changed = net(x, t, g)
    torch.testing.assert_close(fast, reference, rtol=1e-5, atol=1e-5)
    torch.testing.assert_close(cached, reference, rtol=1e-5, atol=1e-5)
    assert not torch.allclose(changed, reference, atol=1e-3)
