"""The OT fingering reward on hand-computed cases, and in the environment."""

import numpy as np
import pytest

from rp1m_bench.env import EnvConfig, PianoEnv
from rp1m_bench.env.reward import ot_fingering

# dm_control's gaussian tolerance: 1 inside the bounds, 0.1 at one margin (10 cm) beyond them.


def test_ot_assigns_each_key_to_the_nearest_free_finger():
    keys = np.array([[0.0, 0.0, 0.0], [0.0, 0.1, 0.0]])
    tips = np.array([[0.0, 0.105, 0.0], [0.0, 0.0, 0.005], [0.0, 0.3, 0.0]])
    reward, assignment = ot_fingering(keys, tips, finger_ids=np.array([7, 2, 4]))
    assert assignment.tolist() == [2, 7]  # key 0 -> finger 2 (5 mm), key 1 -> finger 7 (5 mm)
    assert reward == pytest.approx(1.0)  # both within the 1 cm bound


def test_ot_reward_is_the_mean_tolerance_of_matched_distances():
    keys = np.array([[0.0, 0.0, 0.0], [1.0, 0.0, 0.0]])
    tips = np.array([[0.0, 0.0, 0.005], [1.11, 0.0, 0.0]])  # 5 mm and 11 cm away
    reward, assignment = ot_fingering(keys, tips, np.array([0, 1]))
    assert assignment.tolist() == [0, 1]
    assert reward == pytest.approx((1.0 + 0.1) / 2)  # 11 cm = bound + one margin -> 0.1


def test_ot_global_optimum_beats_greedy():
    # Greedy would give key A its nearest finger (f0) and force key B onto the far f1.
    keys = np.array([[0.0, 0.0, 0.0], [0.0, 0.02, 0.0]])
    tips = np.array([[0.0, 0.015, 0.0], [0.0, -0.01, 0.0]])
    _, assignment = ot_fingering(keys, tips, np.array([0, 1]))
    assert assignment.tolist() == [1, 0]  # total 1.5 cm instead of 0.5 + 3 cm


def test_ot_no_keys_scores_one_and_extra_keys_stay_unassigned():
    assert ot_fingering(np.zeros((0, 3)), np.zeros((10, 3)), np.arange(10))[0] == 1.0
    keys = np.stack([np.array([i, 0.0, 0.0]) for i in range(3)])
    _, assignment = ot_fingering(keys, np.array([[1.0, 0.0, 0.0]]), np.array([3]))
    assert sorted(assignment.tolist()) == [-1, -1, 3]


def test_env_fingering_matches_the_reward_and_skips_disabled_fingers():
    env = PianoEnv("robopianist:CMajorChordProgressionTwoHands#0", EnvConfig(disabled_fingers=(4, 9)))
    env.reset(seed=0)
    rng = np.random.default_rng(0)
    spec = env.action_spec()
    for t in range(40):
        env.step(rng.uniform(spec.minimum, spec.maximum))
        due = set(np.flatnonzero(env.song.notes[t]))
        assigned = env.fingering[env.fingering >= 0]
        assert set(assigned.tolist()) <= due
        assert len(assigned) == min(len(due), 8)
        assert env.fingering[4] == -1 and env.fingering[9] == -1
        # recompute the OT term from the simulator state and compare
        d, sc = env.data, env.scene
        keys = np.flatnonzero(env.song.notes[t])
        points = d.geom_xpos[sc.key_geom[keys]] + sc.key_press_offset[keys]
        fingers = np.array([f for f in range(10) if f not in (4, 9)])
        expected, _ = ot_fingering(points, d.site_xpos[sc.fingertip_site[fingers]], fingers)
        assert env.reward_terms["fingering"] == pytest.approx(expected)
    assert (env.model.geom_contype[env.scene.finger_geoms[4]] == 0).all()


def test_fast_tolerance_equals_dm_control():
    from dm_control.utils import rewards as dm_rewards

    from rp1m_bench.env.reward import tolerance

    x = np.concatenate([np.linspace(-0.5, 1.5, 401), [0.0, 0.01, 0.05, 0.11]])
    for bounds, margin in [((0, 0.01), 0.1), ((0, 0.05), 0.5)]:
        np.testing.assert_allclose(
            tolerance(x, bounds=bounds, margin=margin),
            dm_rewards.tolerance(x, bounds=bounds, margin=margin, sigmoid="gaussian"),
            rtol=1e-12, atol=1e-15,
        )
