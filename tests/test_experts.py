"""The training-free expert: it plays, it is reproducible, it respects the embodiment."""

import mujoco
import numpy as np

from rp1m_bench.actors import make_actor
from rp1m_bench.env import EnvConfig, PianoEnv
from rp1m_bench.env.scene import advance
from rp1m_bench.evaluation import evaluate_song
from rp1m_bench.experts.kinematics import HandKinematics
from rp1m_bench.experts.plan import Geometry, make_plan
from rp1m_bench.play import rollout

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
    from rp1m_bench.experts.planned import PlannedExpert

    env = PianoEnv(TWINKLE)
    env.reset()

    def jumps() -> np.ndarray:
        expert = PlannedExpert()
        expert.reset(env, seed=0)
        out = []
        for t in range(1, len(expert._targets)):
            for hand in (0, 1):
                for f in expert._held_fingers(t, hand):
                    cols = [19 * hand + a for a in env.scene.hand_layout.finger(f % 5)]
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


def test_expert_recovers_after_its_hands_are_pushed_off_the_song():
    """20 steps (1 s) of random actions a third into Twinkle throw the hands centimetres off
    their path; the expert plays the rest from there. Measured (seeds 0-2 of the push): F1 over
    the rest 0.87-0.92 (0.946 unperturbed), 0.92-0.94 from 10 steps (0.5 s) after the push."""
    from rp1m_bench.actors import PushedActor
    from rp1m_bench.evaluation.metrics import key_press_f1

    env = PianoEnv(TWINKLE)
    n = env.song.n_steps
    start, length = n // 3, 20
    clean = rollout(env, make_actor("expert"), seed=0, keep_observations=True)
    pushed = rollout(env, PushedActor(make_actor("expert"), start, length), seed=0, keep_observations=True)
    tips = slice(*_fingertip_columns())
    moved = np.abs(pushed.observations[start + length, tips] - clean.observations[start + length, tips]).max()
    assert moved > 0.02, "the push must move the fingertips off the expert's own path"
    rest, later = slice(start + length, n), slice(start + length + 10, n)
    notes = env.song.notes
    assert key_press_f1(pushed.pressed[rest], notes[rest])["f1"] > 0.85
    assert key_press_f1(pushed.pressed[later], notes[later])["f1"] > 0.90


def _fingertip_columns() -> tuple[int, int]:
    from rp1m_bench.env.piano_env import observation_layout

    layout = observation_layout(10)
    cols = [s for name, s in layout.items() if "fingertip" in name]
    return min(s.start for s in cols), max(s.stop for s in cols)


def test_rollouts_of_a_song_reuse_its_plan_and_targets(monkeypatch, tmp_path):
    """The precompute runs once per song and settings: later resets read it from memory, a new
    process from disk; other settings or another song compute their own; cache=off never stores."""
    from rp1m_bench.experts import cache, planned
    from rp1m_bench.experts.planned import PlannedExpert

    monkeypatch.setenv("RP1M_CACHE", str(tmp_path))
    monkeypatch.delenv("RP1M_EXPERT_CACHE", raising=False)
    cache.clear_memory()
    solves = []
    real = PlannedExpert._solve_targets

    def counted(self, song):
        solves.append(song.id)
        return real(self, song)

    monkeypatch.setattr(PlannedExpert, "_solve_targets", counted)
    env = PianoEnv(TWINKLE)
    env.reset()
    first = PlannedExpert()
    first.reset(env, seed=0)
    PlannedExpert().reset(env, seed=1)  # another rollout, same song: from memory
    assert len(solves) == 1
    cache.clear_memory()  # as in a new worker process: from disk
    again = PlannedExpert()
    again.reset(env, seed=2)
    assert len(solves) == 1 and len(list((tmp_path / "expert").glob("*.npz"))) == 1
    np.testing.assert_array_equal(again._targets, first._targets)
    np.testing.assert_array_equal(again.plan.finger_of_key, first.plan.finger_of_key)
    np.testing.assert_array_equal(again.skipped_keys, first.skipped_keys)
    monkeypatch.setattr(planned, "HOLD_PRIOR", 0.02)  # a setting changed at run time
    PlannedExpert().reset(env, seed=0)
    assert len(solves) == 2
    PlannedExpert(cache="off").reset(env, seed=0)
    PlannedExpert(cache="off").reset(env, seed=0)
    assert len(solves) == 4
    four = PianoEnv(TWINKLE, EnvConfig(disabled_fingers=(4, 9)))
    four.reset()
    PlannedExpert().reset(four, seed=0)
    assert len(solves) == 5


def test_restrike_postures_are_solved_once_per_song(monkeypatch, tmp_path):
    """A restrike posture depends only on the step, the hand and its stuck fingers (the warm
    start is the precomputed target): a later rollout of the song reuses the ones solved before
    and plays exactly what solving them afresh plays."""
    from rp1m_bench.experts import cache
    from rp1m_bench.experts.planned import PlannedExpert

    monkeypatch.setenv("RP1M_EXPERT_CACHE", str(tmp_path))
    cache.clear_memory()
    restrikes = []
    real = PlannedExpert._solve_hand

    def counted(self, t, hand, u0, skip=frozenset(), boxes=None):
        if skip:  # the whole-song precompute solves with nothing skipped
            restrikes.append((t, hand))
        return real(self, t, hand, u0, skip, boxes)

    monkeypatch.setattr(PlannedExpert, "_solve_hand", counted)
    env = PianoEnv(TWINKLE)
    spec = "expert:noise=0.08,cache={}"
    rollout(env, make_actor(spec.format("memory")), seed=0, max_steps=150)
    first = len(restrikes)
    warm = rollout(env, make_actor(spec.format("memory")), seed=1, max_steps=150)
    solved_warm = len(restrikes) - first
    cold = rollout(env, make_actor(spec.format("off")), seed=1, max_steps=150)
    solved_cold = len(restrikes) - first - solved_warm
    np.testing.assert_array_equal(warm.actions, cold.actions)
    assert first > 0 and solved_warm < solved_cold


def test_press_depth_is_part_of_the_precompute_key(monkeypatch, tmp_path):
    """A deeper press target is another precompute (its own cache entry, lower pressing targets),
    not the default's reused."""
    from rp1m_bench.experts import cache
    from rp1m_bench.experts.planned import PlannedExpert

    monkeypatch.setenv("RP1M_EXPERT_CACHE", str(tmp_path))
    cache.clear_memory()
    env = PianoEnv(TWINKLE)
    env.reset()
    default, deep = PlannedExpert(), PlannedExpert(press_depth=0.008)
    default.reset(env, seed=0)
    deep.reset(env, seed=0)
    assert len(list(tmp_path.glob("*.npz"))) == 2
    assert not np.array_equal(default._targets, deep._targets)


def test_a_corrupt_cache_entry_is_recomputed(monkeypatch, tmp_path):
    from rp1m_bench.experts import cache
    from rp1m_bench.experts.planned import PlannedExpert

    monkeypatch.setenv("RP1M_CACHE", str(tmp_path))
    monkeypatch.delenv("RP1M_EXPERT_CACHE", raising=False)
    cache.clear_memory()
    env = PianoEnv(TWINKLE)
    env.reset()
    PlannedExpert().reset(env, seed=0)
    (entry,) = (tmp_path / "expert").glob("*.npz")
    entry.write_bytes(entry.read_bytes()[:100])  # a truncated file, as a killed write would leave
    cache.clear_memory()
    expert = PlannedExpert()
    expert.reset(env, seed=0)
    assert expert._targets.shape == (env.song.n_steps, 38)


def test_the_cache_key_names_the_mujoco_release(monkeypatch):
    """The IK reads MuJoCo's kinematics, so another release's precompute is not reused."""
    from rp1m_bench.experts import cache

    here = cache._code_version()
    monkeypatch.setattr(mujoco, "__version__", "0.0.0")
    assert cache._code_version() != here


def test_batched_servo_model_matches_scipy_expm():
    """The tracker discretises all 38 servos at once; scipy's expm on each is the reference."""
    from scipy.linalg import expm

    from rp1m_bench.env.scene import CONTROL_TIMESTEP
    from rp1m_bench.experts.tracker import _discrete

    rng = np.random.default_rng(0)
    stiffness, damping = 10 ** rng.uniform(0, 5, 38), 10 ** rng.uniform(-1, 3, 38)
    a, b = _discrete(stiffness, damping)
    for i in range(38):
        cont = np.array([[0, 1, 0], [-stiffness[i], -damping[i], stiffness[i]], [0, 0, 0]]) * CONTROL_TIMESTEP
        ref = expm(cont)
        np.testing.assert_allclose(a[i], ref[:2, :2], rtol=1e-9, atol=1e-9)
        np.testing.assert_allclose(b[i], ref[:2, 2], rtol=1e-9, atol=1e-9)


def test_batched_tracker_matches_a_per_servo_solve():
    """The tracker's batched horizon solve against the per-servo closed form written out here."""
    from scipy.linalg import expm

    from rp1m_bench.env.scene import CONTROL_TIMESTEP
    from rp1m_bench.experts.tracker import ServoTracker

    env = PianoEnv(TWINKLE)
    env.reset()
    expert = make_actor("expert")
    expert.reset(env, seed=0)
    for _ in range(30):
        env.step(expert.act(None))
    tracker = ServoTracker(env.scene, horizon=3)
    targets = expert._targets[30:33]
    u = tracker.control(env.data, targets)
    m, d, acts = env.model, env.data, env.scene.hand_actuators
    full = np.zeros((m.nv, m.nv))
    mujoco.mj_fullM(m, d, full)
    x, v = d.actuator_length[acts], d.actuator_velocity[acts]
    expected = np.empty(38)
    for i, act in enumerate(acts):
        if m.actuator_trntype[act] == mujoco.mjtTrn.mjTRN_JOINT:
            dofs = [m.jnt_dofadr[m.actuator_trnid[act, 0]]]
        else:
            t = m.actuator_trnid[act, 0]
            dofs = [m.jnt_dofadr[m.wrap_objid[m.tendon_adr[t] + k]] for k in range(m.tendon_num[t])]
        mass = 1.0 / np.sum(1.0 / np.diag(full)[dofs])
        kp, c = m.actuator_gainprm[act, 0] / mass, m.dof_damping[dofs].mean() / mass
        step = expm(np.array([[0, 1, 0], [-kp, -c, kp], [0, 0, 0]]) * CONTROL_TIMESTEP)
        a, b = step[:2, :2], step[:2, 2]
        g, free, state = np.zeros((3, 3)), np.zeros(3), np.array([x[i], v[i]])
        for k in range(3):
            state = a @ state
            free[k] = state[0]
            for j in range(k + 1):
                g[k, j] = (np.linalg.matrix_power(a, k - j) @ b)[0]
        lhs = g.T @ g + tracker.effort * np.eye(3)
        rhs = g.T @ (targets[:, i] - free) + tracker.effort * targets[:, i]
        expected[i] = np.linalg.solve(lhs, rhs)[0]
    np.testing.assert_allclose(u, np.clip(expected, tracker.low, tracker.high), atol=1e-9)


def test_gated_search_simulates_a_fraction_of_the_full_search():
    """search=every simulates ~12 one-step candidates per step (the earlier expert); the gated
    search only where a hand's outcome is unsettled, at most 1 + budget."""
    env = PianoEnv(TWINKLE)
    counts = {}
    for search in ("every", "gated"):
        expert = make_actor(f"expert:search={search}")
        rollout(env, expert, seed=0, max_steps=80)
        counts[search] = expert.refiner.simulated / 80
    assert counts["every"] > 10
    assert 1.0 <= counts["gated"] < 0.5 * counts["every"]
    assert counts["gated"] <= 1 + 8


def test_reusing_the_searched_step_gives_the_same_bits():
    """With reuse=on the env adopts the one-step search's simulation of the chosen controls
    instead of simulating them again; the episode is bit for bit the one reuse=off plays, and
    a good share of steps (where both hands kept the same candidate) are adopted."""
    env = PianoEnv(TWINKLE)
    episodes, adopted = {}, {}
    for reuse in ("off", "on"):
        episodes[reuse] = rollout(env, make_actor(f"expert:reuse={reuse}"), seed=0, keep_observations=True, max_steps=120)
        adopted[reuse] = env.adopted_steps
    np.testing.assert_array_equal(episodes["on"].actions, episodes["off"].actions)
    np.testing.assert_array_equal(episodes["on"].observations, episodes["off"].observations)
    assert adopted["off"] == 0 and adopted["on"] > 20


def test_a_settled_hand_keeps_its_correction_so_more_steps_reuse_the_search():
    """hold=on: while one hand searches, the settled hand keeps its best correction, so the
    trial that settles the searching hand simulated exactly the chosen controls (adopted)."""
    env = PianoEnv(TWINKLE)
    adopted = {}
    for hold in ("off", "on"):
        rollout(env, make_actor(f"expert:hold={hold}"), seed=0, max_steps=120)
        adopted[hold] = env.adopted_steps
    assert adopted["on"] > adopted["off"]


def test_a_laxer_firmness_settles_hands_sooner():
    """firm=F: a hand whose press is at least F firm and clean settles; firm=0 settles every hand
    that plays its keys right, so the search simulates fewer candidates than at the default."""
    env = PianoEnv(TWINKLE)
    simulated = {}
    for firm in ("0.95", "0"):
        expert = make_actor(f"expert:firm={firm}")
        rollout(env, expert, seed=0, max_steps=120)
        simulated[firm] = expert.refiner.simulated
    assert simulated["0"] < simulated["0.95"]


def test_patience_ends_a_search_that_stops_helping():
    """patience=P: P corrections in a row that improve no unsettled hand end the step's search;
    patience=1 simulates fewer candidates than a search that goes on to its budget, and
    miss_patience=99 (go on while a planned due key is up; the default) lies between the two."""
    env = PianoEnv(TWINKLE)
    simulated = {}
    for spec in ("patience=1,miss_patience=1", "patience=1", "patience=99,miss_patience=99"):
        expert = make_actor(f"expert:{spec}")
        rollout(env, expert, seed=0, max_steps=120)
        assert expert.refiner.settings.patience == int(spec.split(",")[0].split("=")[1])
        simulated[spec] = expert.refiner.simulated
    assert expert.refiner.settings.miss_patience == 99 and make_actor("expert").search_settings.miss_patience == 99
    assert simulated["patience=1,miss_patience=1"] < simulated["patience=1"] < simulated["patience=99,miss_patience=99"]


def test_aimed_sets_how_many_chained_aimed_corrections_the_gated_search_tries():
    """aimed=A: with nothing stopping the search early, each step simulates the tracked controls,
    up to A corrections aimed at the last outcome's mistakes, and the ten fixed corrections; more
    aimed corrections, more simulations, and aimed=0 exactly eleven a step (memo=off: repeats simulated)."""
    env = PianoEnv(TWINKLE)
    simulated = {}
    for aimed in (0, 2, 4):
        expert = make_actor(f"expert:aimed={aimed},firm=9,patience=99,budget=99,memo=off")
        rollout(env, expert, seed=0, max_steps=120)
        assert expert.refiner.settings.aimed == aimed
        simulated[aimed] = expert.refiner.simulated
    assert simulated[0] % 11 == 0
    assert simulated[0] < simulated[2] < simulated[4] <= simulated[0] // 11 * 15


def _traced(spec: str, steps: int = 120):
    env = PianoEnv(TWINKLE)
    expert = make_actor(spec)
    expert.trace = trace = []
    rollout(env, expert, seed=0, max_steps=steps)
    return expert, trace


def test_the_trace_names_each_trial_in_the_order_the_search_tried_them():
    """One trace entry per control step, one trial per simulation; the tracked controls first,
    and lead=L puts the first L of the order before the first aimed correction."""
    from rp1m_bench.experts.refine import CANDIDATE_NAMES, ORDERS

    for lead, order in ((0, "wins"), (2, "wins"), (2, "f1")):
        expert, trace = _traced(f"expert:aimed=2,lead={lead},order={order},firm=9,patience=99,budget=99")
        simulations = sum(not name.endswith("(repeat)") for s in trace for name, *_ in s["trials"])
        assert len(trace) == 120 and simulations == expert.refiner.simulated
        names = [[name.removesuffix(" (repeat)") for name, *_ in s["trials"]] for s in trace]  # memo: a repeat is named so
        assert all(n[0] == "tracked" for n in names)
        searched = [n for n in names if len(n) > 1]
        assert searched
        expected = [CANDIDATE_NAMES[i] for i in ORDERS[order][:lead]]
        assert all(n[1 : 1 + lead] == expected for n in searched)
        assert any(n[1 + lead] == "aimed 1" for n in searched)


def test_order_sets_the_order_of_the_fixed_corrections():
    """order=wins|f1: with no aimed corrections and nothing stopping the search, every searched
    step tries the tracked controls, then the ten fixed corrections in that order."""
    from rp1m_bench.experts.refine import CANDIDATE_NAMES, ORDERS

    for order in ORDERS:
        expert, trace = _traced(f"expert:order={order},aimed=0,firm=9,patience=99,budget=99,memo=off", 30)
        searched = [[name for name, *_ in s["trials"]] for s in trace if len(s["trials"]) > 1]
        assert searched and all(n == ["tracked"] + [CANDIDATE_NAMES[i] for i in ORDERS[order]] for n in searched)
    assert ORDERS["f1"] != ORDERS["wins"] and sorted(ORDERS["f1"]) == sorted(ORDERS["wins"])


def test_memo_reuses_a_repeated_trial_and_changes_no_choice():
    """memo=on (the default): a trial of controls already simulated at this step reuses that
    outcome; the rollout is the same to the bit as memo=off's, in fewer simulations where the
    search repeats itself (chain=best repeats an aimed correction after one that improved nothing)."""
    spec = "expert:aimed=4,hold=off,miss_patience=99,chain=best,lead=1"
    env = PianoEnv(TWINKLE)
    runs = {}
    for memo in ("on", "off"):
        expert = make_actor(f"{spec},memo={memo}")
        episode = rollout(env, expert, seed=0, max_steps=120)
        runs[memo] = (episode.actions, expert.refiner.simulated)
    assert np.array_equal(runs["on"][0], runs["off"][0])
    assert runs["on"][1] < runs["off"][1]


def test_a_due_key_out_of_reach_does_not_keep_the_search_going():
    """reach=on: a planned due key whose finger is far from it after the tracked step (here the lowest
    key, planned for the left thumb an octave or more away) counts as no miss, so with nothing else
    wrong both hands settle on the tracked controls; reach=off searches on to its budget for it
    (miss_patience=99; memo off, so that every correction is simulated)."""
    from rp1m_bench.experts.refine import REACH_DY, _within_reach

    env = PianoEnv(TWINKLE)
    env.reset()
    points = env.scene.press_points(env.data)
    tips = env.data.site_xpos[env.scene.fingertip_site].copy()
    finger_of_key = np.full(88, -1)
    near = int(np.argmin(np.abs(points[:, 1] - tips[2, 1])))  # under the right middle finger
    finger_of_key[[0, near]] = [5, 2]
    reach = _within_reach(finger_of_key, tips, points)
    assert not reach[0] and abs(tips[5, 1] - points[0, 1]) > REACH_DY
    tips[2, 2] = points[near, 2] + 0.01  # a finger just above its key is within reach, one high above it not
    assert _within_reach(finger_of_key, tips, points)[near]
    tips[2, 2] = points[near, 2] + 0.1
    assert not _within_reach(finger_of_key, tips, points)[near]

    goal = np.zeros(88, dtype=bool)
    goal[0] = True
    simulated, settled = {}, {}
    for on in ("off", "on"):
        expert = make_actor(f"expert:reach={on},memo=off")
        expert.trace = trace = []
        expert.reset(env, seed=0)
        u = expert.tracker.control(env.data, expert._targets[:3])
        expert.refiner.refine(env.data, u, goal, finger_of_key, float(points[near, 1]) - 0.3, points)
        simulated[on], settled[on] = expert.refiner.simulated, trace[-1]["settled"]
    assert settled["on"] == [True, True] and settled["off"] == [True, False]  # the left hand misses key 0
    assert simulated["off"] == 1 + make_actor("expert").search_settings.budget
    assert simulated["on"] == 1


def test_chain_best_aims_at_each_hands_best_outcome():
    """chain=best builds each aimed correction on the hands' best corrections so far, so after a
    fixed correction that won, the aimed trial differs from chain=last's (built on the tracked
    controls)."""
    traces = {chain: _traced(f"expert:aimed=1,lead=1,chain={chain},firm=9,patience=99,budget=99", 40)[1]
              for chain in ("last", "best")}
    differ = 0
    for last, best in zip(traces["last"], traces["best"]):  # the same state until a step's trials differ
        won = any(last["trials"][1][1 + h] > last["trials"][0][1 + h] for h in (0, 1))
        if won and len(last["trials"]) > 2 and len(best["trials"]) > 2:
            differ += last["trials"][2][1:] != best["trials"][2][1:]
        if last["trials"] != best["trials"]:
            break  # the rollouts may part here: later steps start from other states
    assert differ > 0


def test_an_offered_step_is_only_adopted_for_its_own_controls_and_state():
    """`offer_step` is a hint: another action, or a state changed after the offer, simulates."""
    env = PianoEnv(TWINKLE)
    env.reset()
    action = (env.scene.action_low + env.scene.action_high) / 2

    def offered(ctrl) -> mujoco.MjData:
        after = mujoco.MjData(env.model)
        mujoco.mj_copyData(after, env.model, env.data)
        after.ctrl[env.scene.hand_actuators] = ctrl
        advance(env.model, after)
        return after

    reference = PianoEnv(TWINKLE)
    reference.reset()
    for step, (offer, changed) in enumerate([(action[:-1], False), (action[:-1] + 0.01, False), (action[:-1], True)]):
        env.offer_step(offered(offer))
        if changed:  # pushed after the offer
            env.data.qvel[env.scene.hand_qpos[0]] += 0.1
            reference.data.qvel[reference.scene.hand_qpos[0]] += 0.1
        env.step(action)
        reference.step(action)
        assert env.adopted_steps == 1, step
        np.testing.assert_array_equal(env.data.qpos, reference.data.qpos)
        np.testing.assert_array_equal(env.data.qvel, reference.data.qvel)


def test_expert_options_are_checked():
    import pytest

    from rp1m_bench.errors import ActorError

    for bad, named in (("expert:speed=2", "speed"), ("expert:search=sometimes", "sometimes"),
                       ("expert:cache=forever", "forever"), ("expert:budget=x", "'x'"),
                       ("expert:reuse=maybe", "maybe"), ("expert:hold=1", "'1'"),
                       ("expert:patience=0.5", "'0.5'"), ("expert:patience=0", "at least 1 .*, got 0"),
                       ("expert:miss_patience=0", "miss_patience must be at least 1"),
                       ("expert:ik=newton", "unknown IK solver 'newton'"),
                       ("expert:chain=sideways", "unknown chain 'sideways'"), ("expert:lead=-1", "lead must be at least 0"),
                       ("expert:order=alphabetical", "unknown order 'alphabetical'"), ("expert:aimed=-1", "aimed must be"),
                       ("expert:press_depth=0.5", r"press_depth must be within \[0, 0.02\] m, got 0.5")):
        with pytest.raises(ActorError, match=named):  # one error, naming the bad value
            make_actor(bad)
    assert make_actor("expert:hold=off,reuse=off").search_settings.hold is False


def test_fingertip_jacobian_matches_finite_differences():
    """The IK's Jacobian in actuator space (site Jacobians summed over each actuator's joints)
    against central differences of the forward kinematics, at a bent posture."""
    env = PianoEnv(TWINKLE)
    env.reset()
    kin = HandKinematics(env.scene, 0)
    kin.set_base(env.data.qpos)
    u = 0.5 * (kin.low + kin.high) + 0.1 * (kin.high - kin.low)
    kin.fingertips(u)
    jac = kin.jacobian()
    numeric = np.empty_like(jac)
    for i in range(19):
        step = np.zeros(19)
        step[i] = 1e-6
        numeric[:, i] = (kin.fingertips(u + step) - kin.fingertips(u - step)).ravel() / 2e-6
    np.testing.assert_allclose(jac, numeric, atol=1e-6)


def test_trf_solve_is_scipy_least_squares_to_the_bit(monkeypatch):
    """`trf.solve` against `least_squares(method="trf")` on bounded nonlinear problems shaped like
    the IK's (19 variables, fewer or more residuals than that, a start at zero), with bounds tight
    enough that trust-region steps leave the box (the reflected and gradient steps are then
    candidates), a residual that is NaN in part of the box, and the IK's evaluation budgets: the
    same solution to the last bit."""
    from scipy.optimize import least_squares

    from rp1m_bench.experts import trf

    select = trf._select_step
    counts = {"bounded": 0, "not_trust_region": 0}

    def counting(x, J_h, diag_h, g_h, p, p_h, d, delta, lb, ub, theta):
        outside = not np.all((x + p >= lb) & (x + p <= ub))
        step, *rest = select(x, J_h, diag_h, g_h, p, p_h, d, delta, lb, ub, theta)
        counts["bounded"] += outside
        counts["not_trust_region"] += step is not p  # the reflected or the gradient step won
        return (step, *rest)

    monkeypatch.setattr(trf, "_select_step", counting)
    rng = np.random.default_rng(0)
    for case in range(80):
        n, m = 19, 15 + case % 10
        a = rng.normal(size=(m, n))
        b = rng.normal(size=m) * 2
        low = -rng.uniform(0.05, 1.0, n)
        high = rng.uniform(0.05, 1.0, n)
        x0 = np.zeros(n) if case % 5 == 0 else np.clip(rng.normal(size=n) * 0.5, low, high)
        poison = x0[0] + 0.2 * (high[0] - x0[0]) if case % 4 == 3 else np.inf  # NaN beyond, along x[0]

        def fun(x):
            r = a @ np.tanh(x) + 0.3 * np.sin(3 * x).sum() / n - b
            return np.full(m, np.nan) if x[0] > poison else r

        def jac(x):
            return a * (1 - np.tanh(x) ** 2) + 0.9 * np.cos(3 * x) / n

        budget = (12, 36, 100)[case % 3]
        ours = trf.solve(fun, jac, x0, low, high, budget)
        theirs = least_squares(fun, x0, jac=jac, bounds=(low, high), method="trf", max_nfev=budget).x
        assert np.array_equal(ours, theirs), f"case {case}: max difference {np.abs(ours - theirs).max():.3g}"
    assert counts["bounded"] >= 100 and counts["not_trust_region"] >= 20, counts


def test_the_ik_precompute_is_the_same_with_either_solver():
    """A song's whole IK precompute with `expert:ik=scipy` (least_squares itself) and the default
    `trf.solve`: the same targets and left-out notes, bit for bit."""
    env = PianoEnv(TWINKLE)
    out = []
    for ik in ("scipy", "trf"):
        env.reset(seed=0)
        expert = make_actor(f"expert:ik={ik},cache=off")
        expert.reset(env, 0)
        out.append((expert._targets, expert.skipped_keys))
    assert np.array_equal(out[0][0], out[1][0]) and np.array_equal(out[0][1], out[1][1])
