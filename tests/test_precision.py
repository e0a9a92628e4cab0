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


def _batch(seed: int) -> tuple:
    g = torch.Generator().manual_seed(seed)
    return (torch.rand(32, 20, generator=g), torch.rand(32, 4, generator=g) * 2 - 1,
            torch.rand(32, generator=g), torch.rand(32, 20, generator=g), torch.ones(32))


def _update(mode: str, batch: tuple) -> tuple[dict, DroQ, torch.Tensor, torch.Tensor]:
    """Returns (logs, agent, critic step, actor step) of one update from the same initial weights."""
    tiny = {"hidden_dims": [64, 64], "batch_size": 32, "compile": False}
    agent = DroQ(20, 4, DroQConfig.load(overrides={**tiny, "precision": mode}), seed=0)
    agent.critic.eval()  # no dropout: the two runs differ only in arithmetic
    flat = lambda m: torch.cat([p.detach().flatten().clone() for p in m.parameters()])  # noqa: E731
    critic, actor = flat(agent.critic), flat(agent.actor)
    torch.manual_seed(1)
    logs = agent.update(*batch)
    return logs, agent, flat(agent.critic) - critic, flat(agent.actor) - actor


def _same_direction(a: torch.Tensor, b: torch.Tensor) -> float:
    """Returns the share of parameters that both steps moved in the same direction."""
    moved = (a != 0) & (b != 0)
    return (torch.sign(a[moved]) == torch.sign(b[moved])).float().mean().item()


def test_droq_update_in_bf16_tracks_fp32():
    """The same update in both precisions: float32 weights and losses, close results.

    Adam's first step moves each weight by about ±lr whatever the gradient's size, so comparing
    weights cannot tell a right update from a wrong one; the step's direction can. bf16 and fp32
    move 99.9% of the weights the same way; the update of another batch (what a wrong loss or a
    wrong target would give) moves only 91% (critic) and 74% (actor) of them the same way."""
    logs32, a32, critic32, actor32 = _update("fp32", _batch(0))
    logs16, a16, critic16, actor16 = _update("bf16", _batch(0))
    assert all(p.dtype == torch.float32 for p in a16.critic.parameters())
    assert logs16["critic_loss"] != logs32["critic_loss"]  # bf16 did run inside the update
    assert logs16["critic_loss"] == pytest.approx(logs32["critic_loss"], rel=0.05)
    assert logs16["actor_loss"] == pytest.approx(logs32["actor_loss"], rel=0.05, abs=0.02)
    assert _same_direction(critic16, critic32) > 0.99 and _same_direction(actor16, actor32) > 0.99
    _, _, critic_other, actor_other = _update("fp32", _batch(5))  # the check can fail: a different update
    assert _same_direction(critic_other, critic32) < 0.99 and _same_direction(actor_other, actor32) < 0.99
