"""The training-free expert: it plays, it is reproducible, it respects the embodiment."""

import numpy as np

from rp1m_bench.env import EnvConfig, PianoEnv
from rp1m_bench.evaluation import evaluate_song, make_actor, rollout
from rp1m_bench.experts.kinematics import HandKinematics
from rp1m_bench.experts.plan import Geometry, make_plan

TWINKLE = "robopianist:TwinkleTwinkleRousseau#0"


def test_expert_plays_twinkle_far_above_the_floors():
    expert = evaluate_song("expert", TWINKLE)
    none = evaluate_song("none", TWINKLE)
    assert expert.error is None
    assert expert.metrics["f1"] > 0.6 > none.metrics["f1"] + 0.5
    assert expert.metrics["sustain_f1"] == 1.0


def test_expert_is_reproducible_and_noise_makes_distinct_rollouts():
    env = PianoEnv(TWINKLE, EnvConfig(initial_offset=0.02))
    a = rollout(env, make_actor("expert:noise=0.01"), seed=1)
    b = rollout(env, make_actor("expert:noise=0.01"), seed=1)
    c = rollout(env, make_actor("expert:noise=0.01"), seed=2)
    np.testing.assert_array_equal(a.actions, b.actions)
    assert not np.array_equal(a.actions, c.actions)


def test_plan_respects_disabled_fingers_and_keyboard_order():
    notes = np.zeros((40, 88), dtype=bool)
    for t, keys in enumerate([[39, 43, 46], [41, 45], [27, 31, 51, 55]] * 13 + [[40]]):
        notes[t, keys] = True
    key_y = np.linspace(-0.6, 0.6, 88)
    offsets = np.array([[-0.05, -0.03, 0.0, 0.02, 0.04], [0.05, 0.03, 0.0, -0.02, -0.04]])
    plan = make_plan(notes, Geometry(key_y, offsets), (0.1, -0.1), disabled_fingers=(4, 9))
    used = set(plan.finger_of_key[plan.finger_of_key >= 0].tolist())
    assert 4 not in used and 9 not in used
    for t in range(len(notes)):
        keys = np.flatnonzero(plan.finger_of_key[t] >= 0)
        fingers = plan.finger_of_key[t, keys]
        right = fingers[fingers < 5]
        assert list(right) == sorted(right), "right-hand fingers go up the keyboard thumb first"


def test_ik_reaches_a_key():
    env = PianoEnv(TWINKLE)
    env.reset()
    kin = HandKinematics(env.scene, 0)
    kin.set_base(env.data.qpos)
    key = env.data.geom_xpos[env.scene.key_geom[51]] + env.scene.key_press_offset[51]
    tips = kin.fingertips(np.zeros(19))
    lower, upper = tips.copy(), tips.copy()
    lower[1] = upper[1] = key + np.array([0.0, 0.0, 0.01])
    weights = np.ones((5, 3))
    u, err = kin.solve(lower, upper, weights, np.zeros(19), iterations=20)
    assert np.abs(err[1]).max() < 0.003


def test_ik_stretches_an_octave_between_thumb_and_little_finger():
    """Thumb and little finger on keys an octave apart (C4, C5: 16.5 cm), from the neutral pose.

    The stretch puts joints on their limits; a solver that clips its steps to the limits (the
    earlier damped least squares) stalls there, 1-3 cm off. The bounded trust-region one reaches.
    """
    env = PianoEnv(TWINKLE)
    env.reset()
    kin = HandKinematics(env.scene, 0)
    kin.set_base(env.data.qpos)
    points = env.data.geom_xpos[env.scene.key_geom] + env.scene.key_press_offset
    tips = kin.fingertips(np.zeros(19))
    lower, upper = tips - 1.0, tips + 1.0  # other fingers: anywhere
    for finger, key in ((0, 39), (4, 51)):  # C4 and C5, right hand
        target = points[key] + np.array([0.015, 0.0, -0.004])
        lower[finger] = upper[finger] = target
    u, err = kin.solve(lower, upper, np.ones((5, 3)), np.zeros(19), iterations=40)
    assert np.abs(err[[0, 4], 1]).max() < 0.004, err
    assert np.all(u >= kin.low) and np.all(u <= kin.high)


def test_a_finger_beside_its_key_lifts_to_strike_again(monkeypatch):
    from rp1m_bench.experts import planned
    from rp1m_bench.experts.planned import HOVER_Z, PlannedExpert

    env = PianoEnv(TWINKLE)
    env.reset()
    expert = PlannedExpert()
    expert.reset(env, seed=0)
    planned_keys = (expert.plan.finger_of_key >= 0) & ~expert.skipped_keys
    t = int(np.flatnonzero(planned_keys.any(axis=1))[0])
    fingers = {int(expert.plan.finger_of_key[t, k]) for k in np.flatnonzero(planned_keys[t])}
    window = expert._targets[[t, t + 1, t + 2]]
    monkeypatch.setattr(planned, "RESTRIKE_DY", 10.0)  # every finger counts as on its key
    np.testing.assert_array_equal(expert._restrike(t, window), window)
    monkeypatch.setattr(planned, "RESTRIKE_DY", 0.0)  # every finger counts as beside its key...
    monkeypatch.setattr(planned, "RESTRIKE_Z", 10.0)  # ... and low
    lifted = expert._restrike(t, window)
    np.testing.assert_array_equal(lifted[1:], window[1:])  # only this step's targets change
    for hand in (0, 1):
        sl = slice(19 * hand, 19 * hand + 19)
        mine = [f % 5 for f in fingers if f // 5 == hand]
        if not mine:
            np.testing.assert_array_equal(lifted[0, sl], window[0, sl])
        for f in mine:
            assert expert._kin[hand].fingertips(window[0, sl])[f, 2] < HOVER_Z - 0.01
            assert expert._kin[hand].fingertips(lifted[0, sl])[f, 2] > HOVER_Z - 0.002


def test_a_finger_holding_its_key_keeps_its_posture(monkeypatch):
    """The IK has many postures for one fingertip point; a held finger must not switch between
    them mid-note (it lifts off the key on the way)."""
    from rp1m_bench.experts import planned
    from rp1m_bench.experts.planned import FINGER_ACTUATORS, PlannedExpert

    env = PianoEnv(TWINKLE)
    env.reset()

    def jumps() -> np.ndarray:
        expert = PlannedExpert()
        expert.reset(env, seed=0)
        out = []
        for t in range(1, len(expert._targets)):
            for hand in (0, 1):
                for f in expert._held_fingers(t, hand):
                    cols = [19 * hand + a for a in FINGER_ACTUATORS[f % 5]]
                    out.append(np.abs(expert._targets[t, cols] - expert._targets[t - 1, cols]).max())
        return np.array(out)

    held = jumps()
    monkeypatch.setattr(planned, "HOLD_PRIOR", 0.0)
    free = jumps()
    assert len(held) == len(free) > 100
    assert np.mean(held > 0.5) < 0.03 and np.mean(held > 0.5) < 0.5 * np.mean(free > 0.5)


def test_plan_gives_fewer_notes_to_a_costly_finger(monkeypatch):
    from rp1m_bench.experts import plan as plan_module

    notes = np.zeros((60, 88), dtype=bool)
    for t in range(60):  # a melody wandering over a fifth, two steps a note
        notes[t, 44 + [0, 2, 4, 5, 7, 5, 4, 2][(t // 2) % 8]] = True
    key_y = np.linspace(-0.6, 0.6, 88)
    offsets = np.array([[-0.05, -0.03, 0.0, 0.02, 0.04], [0.05, 0.03, 0.0, -0.02, -0.04]])

    def thumb_notes() -> int:
        fingers = make_plan(notes, Geometry(key_y, offsets), (0.0, -0.3)).finger_of_key
        return int(np.sum(fingers % 5 == 0))

    monkeypatch.setattr(plan_module, "FINGER_COST", np.zeros(5))
    free = thumb_notes()
    monkeypatch.setattr(plan_module, "FINGER_COST", np.array([1e-3, 0.0, 0.0, 0.0, 0.0]))
    assert thumb_notes() < free
