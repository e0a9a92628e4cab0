"""Shapes, layout, seeding and interfaces of the RP1M environment."""

import gymnasium
import mujoco
import numpy as np
import pytest

import rp1m_bench  # noqa: F401  (registers rp1m/Piano-v0)
from rp1m_bench.env import EnvConfig, PianoEnv, observation_layout, parse_fingers
from rp1m_bench.env.scene import SLEEP_TOLERANCE

SONG = "robopianist:TwinkleTwinkleRousseau#0"


@pytest.fixture(scope="module")
def env():
    return PianoEnv(SONG, seed=0)


def test_rp1m_shapes(env):
    assert env.action_spec().shape == (39,)
    assert env.observation_spec().shape == (1144,)
    layout = observation_layout()
    assert layout["goal"] == slice(0, 979)
    sizes = {k: s.stop - s.start for k, s in layout.items()}
    assert sizes == {
        "goal": 979, "piano/state": 88, "piano/sustain_state": 1,
        "rh_shadow_hand/joints_pos": 23, "lh_shadow_hand/joints_pos": 23,
        "rh_shadow_hand/fingertip_positions": 15, "lh_shadow_hand/fingertip_positions": 15,
    }
    names = env.scene.actuator_names
    assert len(names) == 38 and not any(n.endswith(("A_THJ5", "A_THJ1", "A_LFJ5")) for n in names)
    assert env.model.opt.timestep == 0.005
    assert not env.model.opt.disableflags & mujoco.mjtDisableBit.mjDSBL_ISLAND, "islands: sleep needs them"
    assert env.model.opt.enableflags & mujoco.mjtEnableBit.mjENBL_SLEEP, "keys at rest sleep (scene.set_solver_options)"
    assert env.model.opt.sleep_tolerance == SLEEP_TOLERANCE
    assert env.model.opt.disableflags & mujoco.mjtDisableBit.mjDSBL_SENSOR, "no sensors: nothing reads them"
    assert env.scene.action_high[-1] == 1.0 and env.scene.action_low[-1] == 0.0


def test_a_released_key_does_not_sleep_down():
    """Keys at rest sleep, and a key a finger held still comes back up when the finger leaves: at a
    looser sleep tolerance it falls asleep where it was; at SLEEP_TOLERANCE its spring's first substep
    wakes it. At mujoco's default (1e-3) bwv412's first such key came at step 112 of the expert's
    rollout on AMD family 25 model 17, and none in 550 steps on model 1, where the expert's numerics
    give another trajectory; at 1e-2 the first came at step 20 on model 1, so the check uses 1e-2."""
    from rp1m_bench.actors.expert import make_expert_actor
    from rp1m_bench.play import rollout

    env = PianoEnv("music21:bach/bwv412#0")
    m = env.model
    joint_at = {int(q): j for j, q in enumerate(m.jnt_qposadr)}
    key_tree = m.body_treeid[m.jnt_bodyid[[joint_at[int(q)] for q in env.scene.key_qpos]]]  # each key's tree
    actor = make_expert_actor("cache=memory")

    def stuck_and_asleep(tolerance):
        env.model.opt.sleep_tolerance = tolerance
        stuck, asleep = [], []

        def check(e, t):
            sleeping = e.data.tree_asleep[key_tree] >= 0
            stuck.append(int(np.sum(sleeping & (e.data.qpos[env.scene.key_qpos] > 0.002))))
            asleep.append(int(sleeping.sum()))

        rollout(env, actor, seed=0, on_step=check, max_steps=150)
        return sum(stuck), max(asleep)

    stuck, asleep = stuck_and_asleep(SLEEP_TOLERANCE)
    assert stuck == 0 and asleep > 60, (stuck, asleep)  # most keys sleep; none is left down
    assert stuck_and_asleep(1e-2)[0] > 0  # what the tolerance prevents (the check can fail)


def test_goal_is_the_next_eleven_steps(env):
    ts = env.reset()
    goal = env.observation_dict(ts.observation)["goal"].reshape(11, 89)
    np.testing.assert_array_equal(goal[:, :88], env.song.notes[:11])
    np.testing.assert_array_equal(goal[:, 88], env.song.sustain[:11])
    for _ in range(5):
        ts = env.step(env.hold_action())
    goal = env.observation_dict(ts.observation)["goal"].reshape(11, 89)
    np.testing.assert_array_equal(goal[:, :88], env.song.notes[5:16])


def test_episode_is_the_song_and_ends_by_truncation(env):
    ts = env.reset()
    n = 0
    while not ts.last():
        ts = env.step(env.hold_action())
        n += 1
    assert n == env.song.n_steps == 197 and ts.discount == 1.0


def test_same_seed_same_episode():
    config = EnvConfig(initial_offset=0.05)
    a, b = PianoEnv(SONG, config), PianoEnv(SONG, config)
    oa, ob = a.reset(seed=7).observation, b.reset(seed=7).observation
    np.testing.assert_array_equal(oa, ob)
    assert not np.array_equal(oa, a.reset(seed=8).observation)  # the hands start elsewhere
    rng = np.random.default_rng(0)
    spec = a.action_spec()
    a.reset(seed=7), b.reset(seed=7)
    for _ in range(10):
        action = rng.uniform(spec.minimum, spec.maximum)
        np.testing.assert_array_equal(a.step(action).observation, b.step(action).observation)


def test_bad_inputs(env):
    env.reset()
    with pytest.raises(ValueError, match=r"shape \(39,\)"):
        env.step(np.zeros(38))
    with pytest.raises(ValueError, match="fingering_reward"):
        EnvConfig(fingering_reward="greedy")
    with pytest.raises(ValueError, match="unknown finger 'rh_sixth'"):
        parse_fingers("rh_little,rh_sixth")
    assert parse_fingers("rh_little,lh_little") == (4, 9)
    with pytest.raises(ValueError, match="human fingering"):
        PianoEnv("robopianist:CMajorScaleTwoHands#0", EnvConfig(fingering_reward="human"), scene=env.scene).set_song(
            _song_without_fingering()
        )


def _song_without_fingering():
    from dataclasses import replace

    from rp1m_bench.music import load_song

    song = load_song(SONG)
    return replace(song, fingering=np.full_like(song.fingering, -1))


def test_human_fingering_reward_uses_the_labels():
    from rp1m_bench.env.reward import human_fingering

    env = PianoEnv(SONG, EnvConfig(fingering_reward="human"))
    env.reset()
    env.step(env.hold_action())
    keys = np.flatnonzero(env.song.notes[0])
    fingers = env.song.fingering[0, keys]
    assert (fingers >= 0).all() and len(keys) > 0
    d, sc = env.data, env.scene
    points = d.geom_xpos[sc.key_geom[keys]] + sc.key_press_offset[keys]
    expected = human_fingering(points, d.site_xpos[sc.fingertip_site[fingers]])
    assert env.reward_terms["fingering"] == pytest.approx(expected)
    assert expected < 1.0  # the hands start away from the keys


def test_gymnasium_make_and_parallel_vector_env():
    env = gymnasium.make("rp1m/Piano-v0", song=SONG)
    obs, info = env.reset(seed=0)
    assert obs.shape == (1144,) and info["song"] == SONG
    obs, reward, terminated, truncated, info = env.step(env.action_space.sample())
    assert np.isfinite(reward) and not terminated and not truncated
    assert info["fingering"].shape == (10,)

    from rp1m_bench.env.gym_env import make_vector_env

    songs = [SONG, "robopianist:CMajorScaleTwoHands#0"]
    vec = make_vector_env(songs, num_envs=2)
    try:
        obs, info = vec.reset(seed=0)
        assert obs.shape == (2, 1144)
        assert list(info["song"]) == songs
        obs, rewards, *_ = vec.step(vec.action_space.sample())
        assert rewards.shape == (2,)
    finally:
        vec.close()
