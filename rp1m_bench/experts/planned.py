"""A training-free expert: a whole-song fingering plan, fingertip IK, dynamics-aware tracking.

1. `plan.make_plan` assigns every note to a hand and finger and places the hands ahead of time;
2. per step, fingertip targets (on the key and below its surface for pressing fingers, hovering
   above their next key for the others) become actuator targets by bounded least-squares IK
   (the forearm free to move where the fingers fit, a finger holding its key in its posture);
3. `tracker.ServoTracker` turns the next few targets into controls with a model of each servo,
   so the slow forearm and wrist servos arrive on time;
4. feedback: a pressing finger that came down beside its key is lifted for a step to strike
   again, and `refine.OneStepRefiner` picks the best of a few corrections by simulating one step.
The sustain pedal follows the score.
"""

from __future__ import annotations

import sys

import numpy as np

from rp1m_bench.env.scene import N_HAND_ACTUATORS
from rp1m_bench.experts import cache, kinematics
from rp1m_bench.experts import plan as plan_module
from rp1m_bench.experts.cache import MODES
from rp1m_bench.experts.kinematics import HandKinematics
from rp1m_bench.experts.plan import Geometry, make_plan
from rp1m_bench.experts.refine import OneStepRefiner, SearchSettings
from rp1m_bench.experts.tracker import ServoTracker
from rp1m_bench.music.goals import BLACK_KEYS

# Geometry of the robopianist piano (metres, world frame; x runs along the keys toward the
# player, the black keys end at x = 0.015 and their tops are at z = 0.035). The fingertip site
# sits about 1 cm above the finger pad.
PRESS_DEPTH = 0.004  # target below the key top: firm enough to hold the key past threshold
MAX_PRESS_DEPTH = 0.02  # m: deeper than any key travels (`press_depth`'s bound)
HOVER_Z = 0.062  # idle fingertip sites at least this high: the pads clear the black keys
WHITE_X_RANGE = (0.038, 0.07)  # press white keys in front of the black keys (which end at 0.015)
BLACK_X_RANGE = (-0.04, 0.008)  # anywhere along a black key, short of its front edge
Y_SLACK = 0.002  # m a pressing fingertip may sit off its key's centre line
MAX_MISS = 0.004  # m: a pressing finger further off its key than this is not used
NEAR_NEXT_KEY = 0.03  # m: an idle finger hovers over its next key when the hand is this close
TX_PRIOR = 0.03  # how softly the IK keeps the forearm where the plan put the hand (it moves to fit the fingers)
PRESS_WEIGHTS = np.array([3.0, 3.0, 3.0])
HOVER_WEIGHTS = np.array([0.3, 0.5, 2.0])  # staying up matters most for an idle finger
RESTRIKE_DY = 0.007  # m: a pressing finger this far off its (unpressed) key lifts and strikes again
RESTRIKE_Z = 0.015  # m above the key top: ... when it is this low (stuck on a neighbour)
HOLD_PRIOR = 0.01  # how firmly a finger holding its key keeps the last step's posture


class PlannedExpert:
    """Plays any song without learning. `act` reads the simulator state of the env it was reset on."""

    name = "expert"

    def __init__(
        self, *, horizon: int = 3, ik_iterations: int = 12, noise: float = 0.0, refine: bool = True,
        cache: str = "disk", reuse: bool = True, ik: str = "trf", press_depth: float = PRESS_DEPTH, **search,
    ) -> None:
        """`search` are `refine.SearchSettings`' fields (search="every", budget=6, ...); `press_depth`
        (m) is how far below the key top a pressing fingertip is aimed (PRESS_DEPTH)."""
        if ik not in kinematics.SOLVERS:  # HandKinematics checks too; here a bad option fails when the actor is made
            raise ValueError(f"unknown IK solver {ik!r}; known: {', '.join(kinematics.SOLVERS)}")
        if cache not in MODES:
            raise ValueError(f"unknown cache mode {cache!r}; known: {', '.join(MODES)}")
        if not 0.0 <= press_depth <= MAX_PRESS_DEPTH:
            raise ValueError(f"press_depth must be within [0, {MAX_PRESS_DEPTH}] m, got {press_depth}")
        self.press_depth = press_depth
        self.search_settings = SearchSettings(**search)  # how the one-step search searches
        self.cache = cache
        # reuse what was already computed: the search's simulated step (`PianoEnv.offer_step`),
        # and restrike postures solved in earlier rollouts of the song
        self.reuse = reuse
        self.refine = refine
        self.horizon = horizon
        self.ik_iterations = ik_iterations
        self.ik = ik  # "trf" (`trf.solve`) or "scipy" (least_squares itself): the same solutions
        self.noise = noise  # std of gaussian action noise, as a fraction of each action's range
        # a list each step's search is traced into (`OneStepRefiner.trace`), from the next `reset` on
        self.trace: list | None = None
        self._trackers: dict[int, ServoTracker] = {}

    def reset(self, env, seed: int) -> None:
        self.env = env
        self._rng = np.random.default_rng(seed)
        scene, data = env.scene, env.data
        self._kin = [HandKinematics(scene, h, self.ik) for h in (0, 1)]
        for kin in self._kin:
            kin.set_base(data.qpos)
        points = scene.press_points(data)
        tips = data.site_xpos[scene.fingertip_site].reshape(2, 5, 3)
        self._rest_hand_y = tips[:, 2, 1].copy()  # middle fingers
        offsets = tips[:, :, 1] - self._rest_hand_y[:, None]
        offsets[:, 0] = offsets[:, 1] - np.sign(offsets[:, 4]) * 0.024  # thumb: one key inside
        self._offsets = offsets
        self._tx_sign = self._lateral_sign()
        self._points = points
        song = env.song
        disabled = tuple(env.config.disabled_fingers)
        settings = {"ik_iterations": self.ik_iterations, "ik": self.ik, "press_depth": self.press_depth,
                    **cache.constants(sys.modules[__name__], plan_module, kinematics)}
        k = cache.key(song.notes, data.qpos, points, disabled, settings)
        entry = cache.load(k, self.cache)
        if entry is None:
            self.plan = make_plan(song.notes, Geometry(points[:, 1], offsets), tuple(self._rest_hand_y),
                                  disabled_fingers=disabled)
            self._targets = self._solve_targets(song)
            entry = cache.Precompute(self.plan, self._targets, self.skipped_keys)
            cache.store(k, entry, self.cache)
        self.plan, self._targets, self.skipped_keys = entry.plan, entry.targets, entry.skipped_keys
        self._restrikes = entry.restrikes if self.reuse else {}
        if id(scene) not in self._trackers:
            self._trackers = {id(scene): ServoTracker(scene, self.horizon)}
        self.tracker = self._trackers[id(scene)]
        self.tracker.reset()
        self.refiner = OneStepRefiner(scene, self.search_settings)
        self.refiner.trace = self.trace
        self._last_step = -1

    def act(self, observation: np.ndarray) -> np.ndarray:
        env = self.env
        t = env.step_index
        if t != self._last_step + 1:  # steps were played without asking the expert
            self.tracker.forget_prediction()
        self._last_step = t
        end = len(self._targets) - 1
        window = self._targets[[min(t + k, end) for k in range(self.horizon)]]
        if RESTRIKE_DY is not None and t <= end:
            window = self._restrike(t, window)
        u = self.tracker.control(env.data, window)
        if self.refine:
            step = min(t, end)
            split = float(self.plan.hand_y[step].mean())
            u = self.refiner.refine(
                env.data, u, env.song.notes[step], self.plan.finger_of_key[step], split, self._points
            )
        if self.noise > 0:
            span = self.tracker.high - self.tracker.low
            u = np.clip(u + self._rng.normal(0.0, self.noise, len(u)) * span, self.tracker.low, self.tracker.high)
        elif self.refine and self.reuse and self.refiner.outcome is not None:
            env.offer_step(self.refiner.outcome)
        self.tracker.applied(u)
        return np.append(u, float(env.song.sustain[min(t, end)]))

    @property
    def simulated_steps(self) -> int:
        """Control steps the search simulated since `reset` (the evaluator adds the env's own)."""
        return self.refiner.simulated if self.refine else 0

    def executed(self, action: np.ndarray) -> None:
        """Records that `action` (39,), not the one `act` just returned, was executed this step
        (a policy's action, or a perturbation): the servo observer then predicts the next state
        from what the servos were really sent. The plan and IK targets need nothing: they do not
        depend on the state, and each step reads the simulator afresh."""
        self.tracker.applied(np.asarray(action, dtype=float)[: 2 * N_HAND_ACTUATORS])

    # -- internals ---------------------------------------------------------------------------

    def _restrike(self, t: int, window: np.ndarray) -> np.ndarray:
        """Returns the target window with fingers stuck beside their key lifted for this step.

        A finger that came down beside its key rests on the neighbour (a wrong key and a missed
        one) and friction holds it there; lifting it lets the next step's target strike again.
        """
        env, pts = self.env, self._points
        tips = env.data.site_xpos[env.scene.fingertip_site]
        stuck = set()
        for k in np.flatnonzero(env.song.notes[t] & ~env.key_activation):
            f = int(self.plan.finger_of_key[t, k])
            if f < 0 or self.skipped_keys[t, k]:
                continue
            if abs(tips[f, 1] - pts[k, 1]) > RESTRIKE_DY and tips[f, 2] < pts[k, 2] + RESTRIKE_Z:
                stuck.add(f)
        if not stuck:
            return window
        window = window.copy()
        for hand in {f // 5 for f in stuck}:
            sl = slice(hand * N_HAND_ACTUATORS, (hand + 1) * N_HAND_ACTUATORS)
            mine = frozenset(f for f in stuck if f // 5 == hand)
            # the solution depends only on (t, hand, stuck fingers): the warm start is the
            # precomputed target, so it is solved once per song (`cache.Precompute.restrikes`)
            solved = self._restrikes.get((t, hand, mine))
            if solved is None:
                solved, _ = self._solve_hand(t, hand, window[0, sl], mine)
                self._restrikes[(t, hand, mine)] = solved
            window[0, sl] = solved
        return window

    def _lateral_sign(self) -> np.ndarray:
        signs = []
        for kin in self._kin:
            u = np.zeros(N_HAND_ACTUATORS)
            y0 = kin.fingertips(u)[2, 1]
            u[self.env.scene.hand_layout.forearm_tx] = 0.01
            signs.append(np.sign(kin.fingertips(u)[2, 1] - y0))
        return np.array(signs)

    def _finger_boxes(self, t: int, skip: set[int]) -> tuple[np.ndarray, np.ndarray, np.ndarray, set[int]]:
        """Returns (lower, upper, weights), each (10, 3), and the pressing fingers at step t.

        A pressing fingertip goes to its key's line, below the surface, in front of the black
        keys for a white key; an idle one hovers clear of the black keys, over its next key when
        that is near. Fingers in `skip` are treated as idle.
        """
        plan, pts = self.plan, self._points
        lower, upper = np.empty((10, 3)), np.empty((10, 3))
        weights = np.empty((10, 3))
        playing = {int(f): int(k) for k, f in enumerate(plan.finger_of_key[t]) if f >= 0 and f not in skip}
        for f in range(10):
            hand, idx = divmod(f, 5)
            if f in playing:
                k = playing[f]
                x = BLACK_X_RANGE if BLACK_KEYS[k] else WHITE_X_RANGE
                z = pts[k, 2] - self.press_depth
                lower[f] = (x[0], pts[k, 1] - Y_SLACK, z)
                upper[f] = (x[1], pts[k, 1] + Y_SLACK, z)
                weights[f] = PRESS_WEIGHTS
                continue
            y = plan.hand_y[t, hand] + self._offsets[hand, idx]
            x = WHITE_X_RANGE
            nxt = plan.next_key[t, f]
            if nxt >= 0 and abs(pts[nxt, 1] - y) < NEAR_NEXT_KEY:
                y, x = pts[nxt, 1], (BLACK_X_RANGE if BLACK_KEYS[nxt] else WHITE_X_RANGE)
            lower[f] = (x[0], y - 2 * Y_SLACK, HOVER_Z)
            upper[f] = (x[1], y + 2 * Y_SLACK, HOVER_Z + 0.05)
            weights[f] = HOVER_WEIGHTS
        return lower, upper, weights, set(playing)

    def _solve_hand(
        self, t: int, hand: int, u0: np.ndarray, skip: frozenset = frozenset(), boxes=None
    ) -> tuple[np.ndarray, set[int]]:
        """Returns one hand's actuator targets at step t and the pressing fingers it left out.

        Fingers in `skip` hover; `boxes` are `_finger_boxes(t, skip)` when the caller has them. Warm-started from u0 (the last step's solution). Solving a
        stretch the warm start cannot reach from the neutral pose instead was tried: it plays
        more of the notes but strikes more neighbours, and scored lower.
        """
        kin = self._kin[hand]
        tx = self._tx_sign[hand] * (self.plan.hand_y[t, hand] - self._rest_hand_y[hand])
        sl = slice(5 * hand, 5 * hand + 5)
        layout = self.env.scene.hand_layout
        prior = {}
        if HOLD_PRIOR and t > 0:
            for f in self._held_fingers(t, hand):
                prior.update({j: (float(u0[j]), HOLD_PRIOR) for j in layout.finger(f % 5)})
        prior[layout.forearm_tx] = (tx, TX_PRIOR)

        def solve(lower, upper, weights, iterations):
            return kin.solve(lower[sl], upper[sl], weights[sl], u0, iterations=iterations, prior=prior)

        lower, upper, weights, playing = boxes or self._finger_boxes(t, set(skip))
        uh, err = solve(lower, upper, weights, self.ik_iterations * (3 if t == 0 else 1))
        far = {f for f in playing if f // 5 == hand and abs(err[f % 5, 1]) > MAX_MISS}
        if far:  # those fingers hover instead; solve again without them
            lower, upper, weights, _ = self._finger_boxes(t, set(skip) | far)
            uh, _ = solve(lower, upper, weights, self.ik_iterations)
        return uh, far

    def _held_fingers(self, t: int, hand: int) -> set[int]:
        """Returns the fingers of `hand` that press at step t the key they pressed at t - 1."""
        now, before = self.plan.finger_of_key[t], self.plan.finger_of_key[t - 1]
        held = (now >= 0) & (now // 5 == hand) & (before == now) & self.env.song.notes[t - 1].astype(bool)
        return set(now[held].tolist())

    def _solve_targets(self, song) -> np.ndarray:
        """Returns (T, 38) actuator targets: the IK solution of every step's fingertip boxes.

        A pressing finger the IK cannot bring within MAX_MISS of its key would strike a neighbour
        (a wrong key and a missed one); it hovers instead, and the note is left out.
        """
        steps = song.n_steps
        out = np.zeros((steps, 2 * N_HAND_ACTUATORS))
        u = [np.zeros(N_HAND_ACTUATORS), np.zeros(N_HAND_ACTUATORS)]
        self.skipped_keys = np.zeros((steps, 88), dtype=bool)  # planned notes the IK left out
        for t in range(steps):
            boxes = self._finger_boxes(t, set())  # both hands' boxes at once
            for hand in (0, 1):
                uh, left_out = self._solve_hand(t, hand, u[hand], boxes=boxes)
                self.skipped_keys[t] |= np.isin(self.plan.finger_of_key[t], list(left_out))
                u[hand] = uh
                out[t, hand * N_HAND_ACTUATORS : (hand + 1) * N_HAND_ACTUATORS] = uh
        return out
