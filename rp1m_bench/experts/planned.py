"""A training-free expert: a whole-song fingering plan, fingertip IK, dynamics-aware tracking.

1. `plan.make_plan` assigns every note to a hand and finger and places the hands ahead of time;
2. per step, fingertip targets (on the key and below its surface for pressing fingers, hovering
   above their next key for the others) become actuator targets by damped least-squares IK;
3. `tracker.ServoTracker` turns the next few targets into controls with a model of each servo,
   so the slow forearm and wrist servos arrive on time. The sustain pedal follows the score.
"""

from __future__ import annotations

import numpy as np

from rp1m_bench.experts.kinematics import N_HAND_ACTUATORS, TX, HandKinematics
from rp1m_bench.experts.plan import Geometry, make_plan
from rp1m_bench.experts.tracker import ServoTracker

# Geometry of the robopianist piano (metres, world frame; x runs along the keys toward the
# player, the black keys end at x = 0.015 and their tops are at z = 0.035). The fingertip site
# sits about 1 cm above the finger pad.
PRESS_DEPTH = 0.012  # target below the key's press point: the key bottoms out past threshold
HOVER_Z = 0.062  # idle fingertip sites: the pads clear the black keys by ~1.5 cm
WHITE_X = 0.04  # press white keys in front of the black keys, so as not to catch them
BLACK_X = 0.0  # press black keys near their front end
NEAR_NEXT_KEY = 0.03  # m: an idle finger hovers over its next key when the hand is this close
BLACK = np.array([k % 12 in (1, 4, 6, 9, 11) for k in range(88)])
PRESS_AXES = np.array([1.0, 1.0, 1.0])
HOVER_AXES = np.array([0.3, 0.7, 1.0])  # an idle finger's place along the keys matters least


class PlannedExpert:
    """Plays any song without learning. `act` reads the simulator state of the env it was reset on."""

    name = "expert"

    def __init__(self, horizon: int = 3, ik_iterations: int = 6) -> None:
        self.horizon = horizon
        self.ik_iterations = ik_iterations
        self._trackers: dict[int, ServoTracker] = {}

    def reset(self, env, seed: int) -> None:
        self.env = env
        scene, data = env.scene, env.data
        self._kin = [HandKinematics(scene, h) for h in (0, 1)]
        for kin in self._kin:
            kin.set_base(data.qpos)
        points = data.geom_xpos[scene.key_geom] + scene.key_press_offset
        tips = data.site_xpos[scene.fingertip_site].reshape(2, 5, 3)
        self._rest_hand_y = tips[:, 2, 1].copy()  # middle fingers
        offsets = tips[:, :, 1] - self._rest_hand_y[:, None]
        offsets[:, 0] = offsets[:, 1] - np.sign(offsets[:, 4]) * 0.024  # thumb: one key inside
        self._offsets = offsets
        self._tx_sign = self._lateral_sign()
        self._points = points
        song = env.song
        self.plan = make_plan(song.notes, Geometry(points[:, 1], offsets), tuple(self._rest_hand_y))
        self._targets = self._solve_targets(song)
        if id(scene) not in self._trackers:
            self._trackers = {id(scene): ServoTracker(scene, self.horizon)}
        self.tracker = self._trackers[id(scene)]
        self.tracker.reset()

    def act(self, observation: np.ndarray) -> np.ndarray:
        env = self.env
        t = env.step_index
        end = len(self._targets) - 1
        window = self._targets[[min(t + k, end) for k in range(self.horizon)]]
        u = self.tracker.control(env.data, window)
        return np.append(u, float(env.song.sustain[min(t, end)]))

    # -- internals ---------------------------------------------------------------------------

    def _lateral_sign(self) -> np.ndarray:
        signs = []
        for kin in self._kin:
            u = np.zeros(N_HAND_ACTUATORS)
            y0 = kin.fingertips(u)[2, 1]
            u[TX] = 0.01
            signs.append(np.sign(kin.fingertips(u)[2, 1] - y0))
        return np.array(signs)

    def _finger_targets(self, t: int) -> tuple[np.ndarray, np.ndarray]:
        """Returns (10, 3) fingertip targets and their (10, 3) weights for the end of step t."""
        plan, pts = self.plan, self._points
        targets = np.zeros((10, 3))
        weights = np.ones(10)
        playing = {int(f): int(k) for k, f in enumerate(plan.finger_of_key[t]) if f >= 0}
        hover_z = HOVER_Z
        axes = np.tile(HOVER_AXES, (10, 1))
        for f in range(10):
            hand, idx = divmod(f, 5)
            nominal_y = plan.hand_y[t, hand] + self._offsets[hand, idx]
            if f in playing:
                k = playing[f]
                targets[f] = (BLACK_X if BLACK[k] else WHITE_X, pts[k, 1], pts[k, 2] - PRESS_DEPTH)
                weights[f] = 3.0
                axes[f] = PRESS_AXES
                continue
            nxt = plan.next_key[t, f]
            if nxt >= 0 and abs(pts[nxt, 1] - nominal_y) < NEAR_NEXT_KEY:
                targets[f] = (BLACK_X if BLACK[nxt] else WHITE_X, pts[nxt, 1], hover_z)
            else:
                targets[f] = (WHITE_X, nominal_y, hover_z)
            weights[f] = 0.7
        return targets, weights[:, None] * axes

    def _solve_targets(self, song) -> np.ndarray:
        """Returns (T, 38) actuator targets: the IK solution of every step's fingertip targets."""
        steps = song.n_steps
        out = np.zeros((steps, 2 * N_HAND_ACTUATORS))
        u = [np.zeros(N_HAND_ACTUATORS), np.zeros(N_HAND_ACTUATORS)]
        for t in range(steps):
            targets, weights = self._finger_targets(t)
            for hand, kin in enumerate(self._kin):
                tx = self._tx_sign[hand] * (self.plan.hand_y[t, hand] - self._rest_hand_y[hand])
                sl = slice(5 * hand, 5 * hand + 5)
                iters = self.ik_iterations * (3 if t == 0 else 1)
                u[hand], _ = kin.solve(
                    targets[sl], weights[sl], u[hand], fixed={TX: tx}, iterations=iters
                )
                out[t, hand * N_HAND_ACTUATORS : (hand + 1) * N_HAND_ACTUATORS] = u[hand]
        return out
