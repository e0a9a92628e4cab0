"""Our raw-MuJoCo task reproduces stock robopianist step for step, and our metric its wrapper's."""

import numpy as np
import pytest
from robopianist_reference import our_env_without_sleep, stock_env
from robopianist_reference import rollout as stock_rollout

from rp1m_bench.env import EnvConfig, PianoEnv
from rp1m_bench.evaluation import key_press_f1, sustain_f1

SONG = "robopianist:TwinkleTwinkleRousseau#0"


def pressing_actions(env: PianoEnv, steps: int, seed: int) -> np.ndarray:
    """Actions that sweep the hands and strike with all fingers: many right and wrong presses."""
    spec = env.action_spec()
    lo, hi = spec.minimum, spec.maximum
    rng = np.random.default_rng(seed)
    wrist = np.array([n.endswith("WRJ1") for n in env.scene.actuator_names] + [False])
    actions = np.empty((steps, 39))
    for t in range(steps):
        a = lo + (hi - lo) * rng.uniform(0.3, 0.7, 39)
        if (t // 3) % 2 == 0:  # strike phase: wrists flexed down onto the keys
            a[wrist] = lo[wrist] + (hi[wrist] - lo[wrist]) * rng.uniform(0.8, 1.0, 2)
        a[-1] = float(t % 20 < 10)
        actions[t] = a
    return actions


@pytest.fixture(scope="module")
def both():
    ours = our_env_without_sleep(PianoEnv(SONG, EnvConfig(fingering_reward="none")))
    actions = pressing_actions(ours, ours.song.n_steps, seed=3)
    stock = stock_env()
    observations, rewards, activations = stock_rollout(stock, actions)
    return ours, actions, stock, observations, rewards, activations


def test_observations_rewards_and_presses_match(both):
    ours, actions, _, stock_obs, stock_rewards, stock_act = both
    ours.reset()
    assert len(stock_obs) == ours.song.n_steps
    for t, action in enumerate(actions):
        ts = ours.step(action)
        parts = ours.observation_dict(ts.observation)
        for name, value in parts.items():
            if name == "goal" and t == len(actions) - 1:
                continue  # stock robopianist leaves the goal stale on its final observation
            np.testing.assert_array_equal(value, stock_obs[t][name], err_msg=f"{name} at step {t}")
        assert ts.reward == pytest.approx(stock_rewards[t], abs=1e-12)
        np.testing.assert_array_equal(ours.key_activation, stock_act[t])
    assert stock_act.sum() > 100, "the check needs many presses to mean something"


def test_metric_equals_midi_evaluation_wrapper(both):
    ours, actions, stock, _, _, stock_act = both
    ours.reset()
    pressed, sustain = [], []
    for action in actions:
        ours.step(action)
        pressed.append(ours.key_activation.copy())
        sustain.append(ours.sustain_activation)
    reference = stock.get_musical_metrics()
    mine = {**key_press_f1(np.array(pressed), ours.song.notes), **sustain_f1(np.array(sustain), ours.song.sustain)}
    for key in ("precision", "recall", "f1", "sustain_precision", "sustain_recall", "sustain_f1"):
        assert mine[key] == pytest.approx(reference[key], abs=1e-9), key
    assert 0.05 < reference["f1"] < 0.95


def test_human_fingering_reward_equals_robopianists(both):
    """With the piece's own fingering labels, our reward (`fingering_reward="human"`) is stock
    robopianist 1.0.10's, fingering term included, step for step on the same trajectory."""
    _, actions, _, _, plain_rewards, _ = both
    ours = our_env_without_sleep(PianoEnv(SONG, EnvConfig(fingering_reward="human")))
    assert ours.song.has_fingering
    _, stock_rewards, _ = stock_rollout(stock_env(human_fingering=True), actions)
    ours.reset()
    rewards = np.array([ours.step(a).reward for a in actions])
    np.testing.assert_allclose(rewards, stock_rewards, rtol=0, atol=1e-12)
    assert np.abs(stock_rewards - plain_rewards).max() > 0.05  # the term is there and moves the reward
