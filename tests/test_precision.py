"""Mixed precision: what "auto" picks, and that bf16 training computes the same thing, roughly."""

import pytest
import torch

from rp1m_bench import precision
from rp1m_bench.experts.droq.agent import DroQ, DroQConfig


def test_auto_follows_the_hardware(monkeypatch):
    monkeypatch.setattr(precision, "cpu_has_amx", lambda: True)
    assert precision.resolve("auto") == "bf16"
    monkeypatch.setattr(precision, "cpu_has_amx", lambda: False)
    assert precision.resolve("auto") == "fp32"
    assert precision.resolve("bf16") == "bf16" and precision.resolve("fp32") == "fp32"
    with pytest.raises(ValueError, match="precision must be one of"):
        precision.resolve("fp16")
    with pytest.raises(ValueError, match="precision must be one of"):
        DroQConfig.load(overrides={"precision": "half"})


def test_autocast_runs_matmuls_in_bf16_only_when_asked():
    x, w = torch.rand(4, 8), torch.rand(8, 3)
    with precision.autocast("bf16"):
        assert (x @ w).dtype == torch.bfloat16
    with precision.autocast("fp32"):
        assert (x @ w).dtype == torch.float32


def test_droq_update_in_bf16_tracks_fp32():
    """The same update in both precisions: float32 weights and losses, close results."""
    tiny = {"hidden_dims": [64, 64], "batch_size": 32, "compile": False}
    g = torch.Generator().manual_seed(0)
    batch = (torch.rand(32, 20, generator=g), torch.rand(32, 4, generator=g) * 2 - 1,
             torch.rand(32, generator=g), torch.rand(32, 20, generator=g), torch.ones(32))
    out = {}
    for mode in ("fp32", "bf16"):
        agent = DroQ(20, 4, DroQConfig.load(overrides={**tiny, "precision": mode}), seed=0)
        agent.critic.eval()  # no dropout: the two runs differ only in arithmetic
        torch.manual_seed(1)
        out[mode] = (agent.update(*batch), agent)
    (logs32, a32), (logs16, a16) = out["fp32"], out["bf16"]
    assert all(p.dtype == torch.float32 for p in a16.critic.parameters())
    assert logs16["critic_loss"] != logs32["critic_loss"]  # bf16 did run inside the update
    assert logs16["critic_loss"] == pytest.approx(logs32["critic_loss"], rel=0.05)
    assert logs16["actor_loss"] == pytest.approx(logs32["actor_loss"], rel=0.05, abs=0.02)
    for p16, p32 in zip(a16.critic.parameters(), a32.critic.parameters()):
        torch.testing.assert_close(p16, p32, atol=2e-3, rtol=0.05)
