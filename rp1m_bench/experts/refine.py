"""One-step search in the simulator: try small corrections of the tracked controls, keep the
best per hand under the step's key-press F1.

The plan and the tracker get a finger within millimetres of its key; whether the key goes past
the 0.5° threshold, or a neighbour goes down with it, is decided by contact details no model
here captures. MuJoCo does: each candidate is simulated for one control step from the current
state, and each hand keeps the candidate that scores best on its own keys.
"""

from __future__ import annotations

import mujoco
import numpy as np

from rp1m_bench.env.scene import KEY_ACTIVATION_THRESHOLD, N_SUBSTEPS, Scene
from rp1m_bench.experts.kinematics import N_HAND_ACTUATORS

# Named offsets within one hand's 19 actuators (see scene.actuator_names).
WRJ2, WRJ1, TX = 0, 1, 17
FINGER_FLEX = {0: (3, 4), 1: (6, 7), 2: (9, 10), 3: (12, 13), 4: (15, 16)}  # (J3, J0) / thumb
FINGER_ABDUCT = {0: 2, 1: 5, 2: 8, 3: 11, 4: 14}


class OneStepRefiner:
    """Picks, per hand, the best of a few control corrections by simulating one step."""

    def __init__(self, scene: Scene, data: mujoco.MjData) -> None:
        self.scene = scene
        self.model = scene.model
        self.scratch = mujoco.MjData(scene.model)
        self.low, self.high = scene.action_low[:-1], scene.action_high[:-1]
        self._key_max = scene.key_range[:, 1]

    def _candidates(self, pressing: list[set[int]]) -> list[np.ndarray]:
        """Returns 38-dim control corrections; each changes both hands the same way."""
        deltas = [np.zeros(2 * N_HAND_ACTUATORS)]

        def both(fn) -> np.ndarray:
            d = np.zeros(2 * N_HAND_ACTUATORS)
            for hand in (0, 1):
                fn(d[hand * N_HAND_ACTUATORS : (hand + 1) * N_HAND_ACTUATORS], pressing[hand])
            return d

        def wrist(amount):
            return both(lambda d, p: d.__setitem__(WRJ1, amount))

        def lateral(amount):
            return both(lambda d, p: d.__setitem__(TX, amount))

        def deeper(d, p):
            for f in p:
                j3, j0 = FINGER_FLEX[f]
                d[j3] += 0.15
                d[j0] += 0.3

        def lift_idle(d, p):
            for f in set(range(5)) - p:
                j3, j0 = FINGER_FLEX[f]
                d[j3] -= 0.25
                d[j0] -= 0.3

        deltas += [wrist(0.08), wrist(-0.08), lateral(0.004), lateral(-0.004), both(deeper), both(lift_idle)]
        return deltas

    def refine(self, data: mujoco.MjData, u: np.ndarray, goal_keys: np.ndarray, pressing: list[set[int]], split_y: float, key_y: np.ndarray) -> np.ndarray:
        """Returns u corrected per hand by the candidate that best plays `goal_keys` next step."""
        m, s = self.model, self.scratch
        right_keys = key_y >= split_y
        best = [(-np.inf, None), (-np.inf, None)]
        for delta in self._candidates(pressing):
            candidate = np.clip(u + delta, self.low, self.high)
            mujoco.mj_copyData(s, m, data)
            s.ctrl[self.scene.hand_actuators] = candidate
            mujoco.mj_step2(m, s)
            mujoco.mj_step(m, s, N_SUBSTEPS - 1)
            mujoco.mj_step1(m, s)
            angle = np.clip(s.qpos[self.scene.key_qpos], 0.0, self._key_max)
            depth = angle / self._key_max
            active = np.abs(angle - self._key_max) <= KEY_ACTIVATION_THRESHOLD
            for hand, region in ((0, right_keys), (1, ~right_keys)):
                g, a, dep = goal_keys[region], active[region], depth[region]
                tp, fp, fn = np.sum(g & a), np.sum(~g & a), np.sum(g & ~a)
                f1 = 1.0 if tp + fp + fn == 0 else 2 * tp / (2 * tp + fp + fn)
                shaping = (dep[g].mean() if g.any() else 1.0) - (dep[~g].max() if (~g).any() else 0.0)
                score = f1 + 0.2 * shaping
                if score > best[hand][0] + 1e-9:
                    best[hand] = (score, delta)
        out = u.copy()
        for hand in (0, 1):
            sl = slice(hand * N_HAND_ACTUATORS, (hand + 1) * N_HAND_ACTUATORS)
            out[sl] = np.clip(u[sl] + best[hand][1][sl], self.low[sl], self.high[sl])
        return out
