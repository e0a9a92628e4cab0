"""The goal in each hand's frame: due keys land at their offset from the hand, wherever it is."""

import numpy as np
import pytest
import torch

from policies import make_config, make_policy
from policies.checkpoint import load_policy, save_policy
from policies.hand_frame import WHITE_KEY_PITCH, HandFrameGoal, hand_frame_goal
from policies.normalizer import Normalizer
from rp1m_bench.env.observation import LOOKAHEAD, STATE_DIM
from rp1m_bench.env.scene import key_press_points
from rp1m_bench.music.goals import NUM_KEYS

OBS = 1144
W = 5


def raw_obs(key_y, centres, due, step=0, down=()):
    """One raw policy observation: each hand's fingertips on the keys `centres`, keys `due` due
    at goal step `step`, keys `down` pressed."""
    obs = torch.zeros(OBS)
    obs[STATE_DIM + torch.tensor(list(down), dtype=torch.long)] = 1.0
    tips = torch.zeros(2, 5, 3)
    for hand, c in enumerate(centres):
        tips[hand, :, 1] = key_y[c] + torch.linspace(-0.01, 0.01, 5)
    obs[46:STATE_DIM] = tips.flatten()
    goal = torch.zeros(LOOKAHEAD + 1, NUM_KEYS + 1)
    goal[step, list(due)] = 1.0
    obs[STATE_DIM + NUM_KEYS + 1 :] = goal.flatten()
    return obs


def test_due_keys_sit_at_their_offset_from_each_hand_and_move_with_it():
    key_y = torch.as_tensor(key_press_points()[:, 1].copy())
    assert float(np.diff(key_press_points()[[0, 2], 1])[0]) == pytest.approx(WHITE_KEY_PITCH)  # A0 to B0
    frame = HandFrameGoal(W, key_y)
    per_hand = frame.size // 2
    a = frame(raw_obs(key_y, (60, 30), due={62, 27}, step=3))
    b = frame(raw_obs(key_y, (72, 42), due={74, 39}, step=3))  # an octave up: same pitch classes
    torch.testing.assert_close(a, b)
    for hand, offset in ((0, 2), (1, -3)):
        window = a[hand * per_hand : hand * per_hand + (LOOKAHEAD + 2) * (2 * W + 1)].view(LOOKAHEAD + 2, 2 * W + 1)
        assert window[3, W + offset] == 1.0 and (window[3] == 1.0).sum() == 1
        assert (window[[0, 1, 2, 4]] == -1.0).all()  # the other goal steps: nothing due nearby
        pitch = a[hand * per_hand + (LOOKAHEAD + 2) * (2 * W + 1):][:12]
        assert pitch.argmax() == (60, 30)[hand] % 12
    shifted = frame(raw_obs(key_y, (61, 30), due={62, 27}, step=3))  # a semitone: another pitch class
    assert not torch.equal(shifted, a)
    edge = frame(raw_obs(key_y, (1, 86), due=set(), down={3}))
    rows = LOOKAHEAD + 2
    low = edge[: rows * (2 * W + 1)].view(rows, 2 * W + 1)
    high = edge[per_hand : per_hand + rows * (2 * W + 1)].view(rows, 2 * W + 1)
    assert (low[:, : W - 1] == 0).all() and (high[:, W + 2 :] == 0).all()  # beyond the keyboard (88 keys): 0
    assert (low[:LOOKAHEAD + 1, W - 1 :] == -1).all() and (high[:, : W + 2] == -1).all()
    assert low[LOOKAHEAD + 1, W + 2] == 1.0 and (low[LOOKAHEAD + 1] == 1.0).sum() == 1  # key 3 down: the state row
    offsets = edge[per_hand - 5 : per_hand]
    torch.testing.assert_close(offsets, torch.linspace(-0.01, 0.01, 5) / WHITE_KEY_PITCH)


def test_bc_mlp_with_the_hand_frame_learns_and_round_trips(tmp_path):
    torch.manual_seed(0)
    config = make_config("bc-mlp", {"hidden_dims": [64, 64], "goal_window": W})
    key_y = torch.as_tensor(key_press_points()[:, 1].copy())
    obs = torch.stack([raw_obs(key_y, (c, 30), due={c + d}) for c in range(40, 60) for d in (-2, 1)])[:, None]
    actions = torch.stack([torch.tensor([1.0, 0.0]) if d < 0 else torch.tensor([0.0, 1.0])
                           for c in range(40, 60) for d in (-2, 1)])[:, None]
    low, high = obs.flatten(0, 1).min(0).values, obs.flatten(0, 1).max(0).values
    policy = make_policy("bc-mlp", config, Normalizer(low, high), Normalizer(-torch.ones(2), torch.ones(2)))
    assert isinstance(policy.hand_frame, HandFrameGoal)
    norm_obs = policy.obs_normalizer(obs)
    opt = torch.optim.Adam(policy.parameters(), lr=3e-3)
    for _ in range(200):
        loss, _ = policy.compute_loss(norm_obs, actions)
        opt.zero_grad()
        loss.backward()
        opt.step()
    policy.eval()
    assert float((policy.predict_action_chunk(obs) - actions).abs().mean()) < 0.05
    with torch.no_grad():  # the network reads the observation and the hand frame of its raw values
        torch.testing.assert_close(policy.sample(norm_obs),
                                   policy.net(torch.cat([norm_obs, policy.hand_frame(obs)], -1).flatten(1))[:, None])
    save_policy(tmp_path / "ckpt", policy, training_songs=["a#0"])
    loaded, _ = load_policy(tmp_path / "ckpt", expect="bc-mlp")
    torch.testing.assert_close(policy.predict_action_chunk(obs), loaded.predict_action_chunk(obs), rtol=0, atol=0)
    with pytest.raises(ValueError, match="goal_window"):
        hand_frame_goal(0)
    with pytest.raises(ValueError, match="goal_window"):
        make_config("bc-mlp", {"goal_window": -1})
    two = make_config("bc-mlp", {"hidden_dims": [16], "goal_window": W, "n_obs_steps": 2, "horizon": 2})
    policy = make_policy("bc-mlp", two, Normalizer(low, high), Normalizer(-torch.ones(2), torch.ones(2)))
    assert policy.predict_action_chunk(torch.cat([obs[:4], obs[4:8]], dim=1)).shape == (4, 1, 2)


class _Zeros(torch.nn.Module):
    def __init__(self, size):
        super().__init__()
        self.size = size

    def forward(self, raw):
        return raw.new_zeros(*raw.shape[:-1], self.size)


@pytest.mark.parametrize("name, small", [
    ("bet", {"n_layer": 1, "n_head": 2, "n_embd": 16, "n_bins": 4, "n_obs_steps": 2, "horizon": 2}),
    ("dp-u", {"down_dims": [16, 32], "diffusion_step_embed_dim": 16, "kernel_size": 3, "n_groups": 4}),
    ("dp-t", {"n_layer": 1, "n_head": 2, "n_emb": 16}),
])
def test_every_policy_reads_the_hand_frame(name, small, tmp_path):
    """BeT, DP-U and DP-T take the option too: their networks are input_dim wide, train and act on
    the features (zeroing them changes the loss and the actions) and round-trip through checkpoints."""
    torch.manual_seed(0)
    config = make_config(name, {**small, "goal_window": W})
    key_y = torch.as_tensor(key_press_points()[:, 1].copy())
    obs = torch.stack([torch.stack([raw_obs(key_y, (c + s, 30), due={c + 1}) for s in range(config.n_obs_steps)])
                       for c in range(40, 48)])
    low, high = obs.flatten(0, 1).min(0).values - 1, obs.flatten(0, 1).max(0).values + 1
    policy = make_policy(name, config, Normalizer(low, high), Normalizer(-torch.ones(2), torch.ones(2)))
    assert policy.input_dim == OBS + policy.hand_frame.size
    actions = torch.rand(len(obs), config.horizon, 2) * 2 - 1
    policy.fit_data(actions.reshape(-1, 2), torch.Generator().manual_seed(0))
    norm_obs = policy.obs_normalizer(obs)

    def outputs():
        torch.manual_seed(1)
        loss, _ = policy.compute_loss(norm_obs, actions)
        policy.eval()
        chunk = policy.predict_action_chunk(obs, torch.Generator().manual_seed(2))
        policy.train()
        return loss.detach(), chunk

    loss, chunk = outputs()
    assert chunk.shape == (len(obs), config.n_action_steps, 2)
    features = policy.hand_frame
    policy.hand_frame = _Zeros(features.size)
    blind_loss, blind_chunk = outputs()
    policy.hand_frame = features
    assert not torch.equal(loss, blind_loss) and not torch.equal(chunk, blind_chunk)  # same seeds: equal if unread
    save_policy(tmp_path / "ckpt", policy, training_songs=["a#0"])
    loaded, _ = load_policy(tmp_path / "ckpt", expect=name)
    policy.eval()
    torch.testing.assert_close(policy.predict_action_chunk(obs, torch.Generator().manual_seed(2)),
                               loaded.predict_action_chunk(obs, torch.Generator().manual_seed(2)), rtol=0, atol=0)


def test_the_hand_frame_needs_the_piano_observation():
    config = make_config("dp-t", {"n_layer": 1, "n_head": 2, "n_emb": 16, "goal_window": W})
    with pytest.raises(ValueError, match="dp-t: goal_window=5 needs the 1144-dim"):
        make_policy("dp-t", config, Normalizer(-torch.ones(12), torch.ones(12)), Normalizer(-torch.ones(2), torch.ones(2)))
