"""DroQ specialists: training runs, checkpoints round-trip, resume continues, seeds repeat."""

import json

import numpy as np
import pytest
import torch
from torch.nn import functional as F

from rp1m_bench.actors import make_actor
from rp1m_bench.cli import main
from rp1m_bench.env import PianoEnv
from rp1m_bench.evaluation import evaluate_song, rollout_metrics
from rp1m_bench.experts.droq.agent import DroQ, DroQConfig
from rp1m_bench.play import rollout
from rp1m_bench.train.specialist import train_specialist

SONG = "robopianist:TwinkleTwinkleRousseau#0"
TINY = {"hidden_dims": [32, 32], "batch_size": 16, "warmup_steps": 60, "buffer_size": 1000, "compile": False}


def test_config_is_locked():
    with pytest.raises(ValueError, match="unknown DroQ config keys \\['hiden_dims'\\]"):
        DroQConfig.load(overrides={"hiden_dims": [1]})
    c = DroQConfig.load()
    assert (c.discount, c.tau, c.num_critics, c.critic_dropout) == (0.88, 0.05, 2, 0.01)


def test_checkpoint_tensors_round_trip():
    config = DroQConfig.load(overrides=TINY)
    a, b = DroQ(10, 3, config, seed=0), DroQ(10, 3, config, seed=1)
    batch = (torch.rand(16, 10), torch.rand(16, 3) * 2 - 1, torch.rand(16), torch.rand(16, 10), torch.ones(16))
    a.update(*batch)
    b.load_tensors(a.tensors())
    for key, value in a.tensors().items():
        torch.testing.assert_close(b.tensors()[key], value, msg=key)
    obs = np.random.default_rng(0).random(10)
    np.testing.assert_array_equal(a.act(obs, deterministic=True), b.act(obs, deterministic=True))


def _steps(agent: DroQ, start: dict) -> torch.Tensor:
    """Returns how far the actor's and critic's weights moved from `start`, flattened."""
    now = agent.tensors()
    keys = [k for k in start if k.startswith(("actor.", "critic.")) and start[k].is_floating_point()]
    return torch.cat([(now[k] - start[k]).flatten() for k in keys])


@pytest.mark.parametrize("mode, tol", [("fp32", 1e-5), ("bf16", 2e-2)])
def test_compiled_update_computes_the_eager_update(mode, tol):
    """torch.compile changes how the update runs, not what it computes: with the same random
    draws (masks and noise are drawn eagerly either way) the losses agree, to float32 rounding (and
    to bfloat16's, whose kernels round differently when fused). In fp32 the weights agree to 1e-5;
    in bf16, where three Adam steps move each weight by at most ~1e-3 whatever the gradient, the
    steps' directions must agree (99%+; the steps of other batches agree far less, checked too)."""
    config = {**TINY, "precision": mode}
    agents = {c: DroQ(10, 3, DroQConfig.load(overrides={**config, "compile": c}), seed=0) for c in (False, True)}
    start = {k: v.clone() for k, v in agents[False].tensors().items()}
    g = torch.Generator().manual_seed(0)
    batches = [(torch.rand(16, 10, generator=g), torch.rand(16, 3, generator=g) * 2 - 1, torch.rand(16, generator=g),
                torch.rand(16, 10, generator=g), torch.ones(16)) for _ in range(3)]
    logs = {}
    for compiled, agent in agents.items():
        torch.manual_seed(1)
        logs[compiled] = [agent.update(*batch) for batch in batches]
    assert not agents[True]._eager  # it did compile (else it warned and ran eagerly)
    for eager_log, compiled_log in zip(logs[False], logs[True]):
        assert compiled_log == pytest.approx(eager_log, rel=tol, abs=tol)
    if mode == "fp32":
        for key, value in agents[False].tensors().items():
            torch.testing.assert_close(agents[True].tensors()[key], value, atol=tol, rtol=tol, msg=key)
    else:
        eager, compiled = _steps(agents[False], start), _steps(agents[True], start)
        other = DroQ(10, 3, DroQConfig.load(overrides={**config, "compile": False}), seed=0)
        torch.manual_seed(1)
        for batch in batches[::-1]:  # other batches in another order: a different update
            other.update(*(t.roll(1, 0) for t in batch))
        moved = (eager != 0) & (compiled != 0)
        assert (eager.sign() == compiled.sign())[moved].float().mean() > 0.99
        assert (eager.sign() == _steps(other, start).sign())[eager != 0].float().mean() < 0.99
    dropped = agents[False].critic.dropout_masks(16)
    assert [m.shape for m in dropped] == [(2, 16, 32)] * 2 and 0 < sum(int((m == 0).sum()) for m in dropped) < 100


def test_train_resume_and_seeded_repeat(tmp_path):
    config = DroQConfig.load(overrides=TINY)
    first = train_specialist(SONG, 120, tmp_path / "a", config, seed=3, eval_every=120, checkpoint_every=60,
                             wandb_mode="disabled", progress=False)
    assert first.steps == 120 and first.history[-1]["step"] == 120
    resumed = train_specialist(SONG, 180, tmp_path / "a", config, seed=3, eval_every=60,
                               wandb_mode="disabled", progress=False)
    assert resumed.steps == 180 and [h["step"] for h in resumed.history] == [120, 180]
    state = json.loads((tmp_path / "a" / "checkpoint" / "state.json").read_text())
    assert state["step"] == 180
    again = train_specialist(SONG, 120, tmp_path / "b", config, seed=3, eval_every=120,
                             wandb_mode="disabled", progress=False)
    assert again.history[-1] == first.history[-1]  # same seed: the same return to the last digit
    # the F1 the trainer reports is the evaluator's, for the actor it saved
    env = PianoEnv(SONG)
    episode = rollout(env, make_actor(f"specialist:{tmp_path / 'b'}"), 3)
    assert again.history[-1]["f1"] == rollout_metrics(episode)["f1"]
    result = evaluate_song(f"specialist:{tmp_path / 'a'}", SONG)
    assert result.error is None and result.steps == 197


def test_specialist_errors(tmp_path, capsys):
    assert "no specialist.json" in evaluate_song(f"specialist:{tmp_path}", SONG).error
    assert main(["specialist", "train", "--steps", "10"]) == 2
    assert "needs --song" in capsys.readouterr().err
    (tmp_path / "run").mkdir()
    train_specialist(SONG, 10, tmp_path / "run", DroQConfig.load(overrides=TINY), eval_every=10,
                     wandb_mode="disabled", progress=False)
    with pytest.raises(Exception, match="holds a run of"):
        train_specialist("robopianist:CMajorScaleTwoHands#0", 20, tmp_path / "run",
                         DroQConfig.load(overrides=TINY), wandb_mode="disabled", progress=False)


def test_replay_next_observations_across_episodes_and_wraparound(tmp_path):
    from rp1m_bench.experts.droq.replay import ReplayBuffer

    buf = ReplayBuffer(5, 1, 1)
    # two episodes: observations 0,1,2 (final next 3) then 10,11,... ; capacity 5 wraps around
    stream = [(0, 1, False), (1, 2, False), (2, 3, True), (10, 11, False), (11, 12, False), (12, 13, False), (13, 14, False)]
    for o, n, last in stream:
        buf.add([o], [0.0], 0.0, [n], 1.0, last=last)
    nexts = dict(zip(buf.obs[:, 0].tolist(), buf._next_obs(np.arange(5))[:, 0].tolist()))
    assert nexts == {2: 3, 10: 11, 11: 12, 12: 13, 13: 14}
    buf.save(tmp_path / "r.safetensors")
    other = ReplayBuffer(5, 1, 1)
    other.load(tmp_path / "r.safetensors")
    np.testing.assert_array_equal(other._next_obs(np.arange(5)), buf._next_obs(np.arange(5)))
    # a run resumed to more steps (a larger buffer) or into a smaller one: oldest first, newest kept
    for capacity, expected in ((9, {2: 3, 10: 11, 11: 12, 12: 13, 13: 14}), (3, {11: 12, 12: 13, 13: 14})):
        resized = ReplayBuffer(capacity, 1, 1)
        resized.load(tmp_path / "r.safetensors")
        n = resized.size
        assert n == len(expected) and resized.cursor == n % capacity
        assert dict(zip(resized.obs[:n, 0].tolist(), resized._next_obs(np.arange(n))[:, 0].tolist())) == expected
        resized.add([14], [0.0], 0.0, [15], 1.0, last=True)  # the stream goes on where it stopped
        assert resized._next_obs(np.array([(n - 1) % capacity]))[0, 0] == 14


@pytest.mark.slow
def test_specialists_fan_out_over_ray(tmp_path):
    pytest.importorskip("ray")
    from rp1m_bench.train.specialist import train_specialists

    songs = ["robopianist:TwinkleTwinkleRousseau#0", "robopianist:CMajorScaleTwoHands#0"]
    results = train_specialists(songs, 40, tmp_path, overrides={**TINY, "warmup_steps": 20}, eval_every=40,
                              wandb_mode="disabled", ray_address="local")
    assert set(results) == set(songs)
    for song, result in results.items():
        episode = rollout(PianoEnv(song), make_actor(f"specialist:{result['out']}"), 0)
        assert result["steps"] == 40 and result["f1"] == rollout_metrics(episode)["f1"], result


def test_sparse_dropout_matches_bernoulli_dropout():
    """Same drop rate as F.dropout, independent per element, same scaling, off in eval."""
    from rp1m_bench.experts.droq.networks import sparse_dropout

    torch.manual_seed(0)
    x = torch.ones(400, 1000)
    y = sparse_dropout(x, 0.01)
    dropped = (y == 0).float()
    assert dropped.mean().item() == pytest.approx(0.01, abs=0.0006)  # 400k draws: sd 0.00016
    assert y[y != 0].unique().tolist() == [pytest.approx(1 / 0.99)]
    # independence: the drop rate of an element does not depend on its neighbour's fate
    left, right = dropped[:, :-1].flatten(), dropped[:, 1:].flatten()
    assert right[left == 1].mean().item() == pytest.approx(0.01, abs=0.006)
    assert sparse_dropout(x, 0.3).eq(0).float().mean().item() == pytest.approx(0.3, abs=0.005)
    assert torch.equal(sparse_dropout(x, 0.01, training=False), x)
    # without the rescale: the same elements dropped, the rest untouched; a LayerNorm after it
    # (DroQ's order) gives the same result either way
    torch.manual_seed(1)
    scaled = sparse_dropout(x, 0.05)
    torch.manual_seed(1)
    plain = sparse_dropout(x, 0.05, rescale=False)
    assert torch.equal(plain == 0, scaled == 0) and plain[plain != 0].unique().tolist() == [1.0]
    z = torch.randn(64, 256)
    torch.manual_seed(2)
    a = F.layer_norm(sparse_dropout(z, 0.05), (256,))
    torch.manual_seed(2)
    b = F.layer_norm(sparse_dropout(z, 0.05, rescale=False), (256,))
    torch.testing.assert_close(a, b, atol=1e-4, rtol=1e-4)


def test_critic_first_layer_is_one_linear_layer_of_observation_and_action():
    """The split first layer (observation and action columns apart) is a Linear over [s, a]."""
    from rp1m_bench.experts.droq.networks import QEnsemble

    torch.manual_seed(0)
    q = QEnsemble(7, 3, [16, 16], n=2, dropout=0.0, layer_norm=True).eval()
    obs, act = torch.randn(5, 7), torch.randn(5, 3)
    first = q.layers[0]
    per_member = first.weight.view(7, 2, 16).transpose(0, 1)  # (n, 7, 16)
    weight = torch.cat([per_member, q.action_in], dim=1)  # (n, 7 + 3, 16)
    x = torch.baddbmm(first.bias.view(2, 1, 16), torch.cat([obs, act], -1).expand(2, -1, -1), weight)
    for i, layer in enumerate(q.layers):
        if i:
            x = layer(x)
        x = F.gelu(F.layer_norm(x, x.shape[-1:]) * q.norm_weight[i] + q.norm_bias[i])
    torch.testing.assert_close(q(obs, act), q.head(x).squeeze(-1))
    act.requires_grad_(True)
    q(obs, act).sum().backward()
    assert act.grad is not None and act.grad.abs().sum() > 0
