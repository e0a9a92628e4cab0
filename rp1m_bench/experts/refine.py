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
WRIST_STEPS = (0.04, -0.04, 0.12, -0.12)  # rad of wrist pitch tried
TARGETED_ROUNDS = 4  # corrections aimed at the last simulated outcome's mistakes
LATERAL_STEPS = (0.003, -0.003, 0.007, -0.007)  # m of forearm travel tried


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

        deltas += [wrist(a) for a in WRIST_STEPS] + [lateral(a) for a in LATERAL_STEPS]
        deltas += [both(deeper), both(lift_idle)]
        return deltas

    def _simulate(self, data: mujoco.MjData, u: np.ndarray) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
        """Returns (key activations, key depths in [0, 1], fingertips) one step after controls u."""
        m, s = self.model, self.scratch
        mujoco.mj_copyData(s, m, data)
        s.ctrl[self.scene.hand_actuators] = u
        mujoco.mj_step2(m, s)
        mujoco.mj_step(m, s, N_SUBSTEPS - 1)
        mujoco.mj_step1(m, s)
        angle = np.clip(s.qpos[self.scene.key_qpos], 0.0, self._key_max)
        active = np.abs(angle - self._key_max) <= KEY_ACTIVATION_THRESHOLD
        return active, angle / self._key_max, s.site_xpos[self.scene.fingertip_site].copy()

    def _targeted(self, active, goal_keys, tips, key_xy, finger_of_key) -> np.ndarray:
        """Returns a correction aimed at one simulated outcome's mistakes, finger by finger."""
        delta = np.zeros(2 * N_HAND_ACTUATORS)
        for k in np.flatnonzero(goal_keys & ~active):  # a due key not down: push its finger
            f = finger_of_key[k]
            if f >= 0 and f % 5 != 0:
                j3, j0 = FINGER_FLEX[f % 5]
                base = (f // 5) * N_HAND_ACTUATORS
                delta[base + j3] += 0.15
                delta[base + j0] += 0.3
        pressing = set(int(f) for f in finger_of_key[goal_keys] if f >= 0)
        for k in np.flatnonzero(active & ~goal_keys):  # a wrong key down: lift the idle finger on it
            f = int(np.argmin(np.linalg.norm(tips[:, :2] - key_xy[k], axis=1)))
            if f not in pressing and f % 5 != 0:
                j3, j0 = FINGER_FLEX[f % 5]
                base = (f // 5) * N_HAND_ACTUATORS
                delta[base + j3] -= 0.25
                delta[base + j0] -= 0.3
        return delta

    def refine(
        self,
        data: mujoco.MjData,
        u: np.ndarray,
        goal_keys: np.ndarray,
        finger_of_key: np.ndarray,
        split_y: float,
        key_xy: np.ndarray,
    ) -> np.ndarray:
        """Returns u corrected per hand by the candidate that best plays `goal_keys` next step.

        finger_of_key (88,) is the plan's finger for each due key; split_y divides the keys
        between the hands for scoring; key_xy (88, 2) are the keys' press points.
        """
        right_keys = key_xy[:, 1] >= split_y
        pressing = [{int(f) for f in finger_of_key if 0 <= f < 5}, {int(f) - 5 for f in finger_of_key if f >= 5}]
        best = [(-np.inf, None), (-np.inf, None)]
        candidates = self._candidates(pressing)
        targeted_round = 0
        i = 0
        while i < len(candidates):
            delta = candidates[i]
            active, depth, tips = self._simulate(data, np.clip(u + delta, self.low, self.high))
            if i == 0 or (TARGETED_ROUNDS > 1 and i == len(candidates) - 1 and targeted_round < TARGETED_ROUNDS):
                # after seeing an outcome, add a correction aimed at its mistakes
                targeted = delta + self._targeted(active, goal_keys, tips, key_xy, finger_of_key)
                targeted_round += 1
                if not np.array_equal(targeted, delta):
                    candidates.append(targeted)
            i += 1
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
